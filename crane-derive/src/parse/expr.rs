//! Precedence-climbing parser of the expression language, and its printer.
//!
//! Grammar, loosest first (`^` binds tighter than unary minus, so `-x^2 = -(x^2)`, and is
//! right-associative, so `2^3^2 = 2^9`; its exponent may carry a sign: `x^-1`):
//!
//! ```text
//! sum     = product (("+" | "-") product)*
//! product = unary (("*" | "/") unary)*
//! unary   = "-" unary | power
//! power   = atom ("^" unary)?
//! atom    = number | "pi" | name | func "(" sum ")" | "(" sum ")"
//! ```

use super::ast::{BinOp, Expr, Func, Pos, Symbol};
use super::lexer::{tokenize, Tok, Token};
use super::resolve::{suggest_function, Scope};

/// Deepest nesting accepted; deeper input is rejected instead of overflowing the stack of
/// the parser or of any later recursive pass over the tree.
pub const MAX_DEPTH: usize = 128;

/// An error at a character offset of the expression string.
#[derive(Clone, Debug, PartialEq)]
pub struct ExprError {
    pub at: usize,
    pub message: String,
}

/// Parses and resolves one expression; `pos` maps a character offset of `src` to its place
/// in the model file. Unknown names are all reported; a syntax error ends the parse.
pub fn parse_expr(
    src: &str,
    scope: &Scope,
    pos: &dyn Fn(usize) -> Pos,
) -> Result<Expr, Vec<ExprError>> {
    let toks = tokenize(src).map_err(|e| {
        vec![ExprError {
            at: e.at,
            message: e.message,
        }]
    })?;
    let mut p = Parser {
        toks,
        i: 0,
        end: src.chars().count(),
        scope,
        pos,
        errors: Vec::new(),
        nesting: 0,
    };
    let parsed = p.sum().and_then(|(e, _)| match p.peek() {
        None => Ok(e),
        Some(t) => Err(p.trailing(t)),
    });
    match parsed {
        Ok(e) if p.errors.is_empty() => Ok(e),
        Ok(_) => Err(p.errors),
        Err(e) => {
            p.errors.push(e);
            Err(p.errors)
        }
    }
}

/// Tree depth of a node (1 for a leaf).
type Depth = usize;

struct Parser<'a> {
    toks: Vec<Token>,
    i: usize,
    /// Length of the expression in characters (the offset of "end of expression").
    end: usize,
    scope: &'a Scope,
    pos: &'a dyn Fn(usize) -> Pos,
    /// Non-fatal errors (unknown names), reported together.
    errors: Vec<ExprError>,
    nesting: usize,
}

impl Parser<'_> {
    fn peek(&self) -> Option<&Token> {
        self.toks.get(self.i)
    }

    fn peek_tok(&self) -> Option<&Tok> {
        self.peek().map(|t| &t.tok)
    }

    fn bump(&mut self) -> Option<Token> {
        let t = self.toks.get(self.i).cloned();
        if t.is_some() {
            self.i += 1;
        }
        t
    }

    fn err(&self, at: usize, message: String) -> ExprError {
        ExprError { at, message }
    }

    fn found(&self) -> (usize, String) {
        match self.peek() {
            Some(t) => (t.at, t.tok.describe()),
            None => (self.end, "the end of the expression".into()),
        }
    }

    fn trailing(&self, t: &Token) -> ExprError {
        let hint = match t.tok {
            Tok::Ident(_) | Tok::Num(_) | Tok::LParen => {
                " (there is no implicit multiplication: write `*`)"
            }
            Tok::RParen => " (this `)` has no matching `(`)",
            _ => "",
        };
        self.err(
            t.at,
            format!(
                "expected an operator or the end of the expression, found {}{hint}",
                t.tok.describe()
            ),
        )
    }

    fn binary(
        &self,
        op: BinOp,
        a: Expr,
        da: Depth,
        b: Expr,
        db: Depth,
        at: usize,
    ) -> Result<(Expr, Depth), ExprError> {
        let d = da.max(db) + 1;
        if d > MAX_DEPTH {
            return Err(self.err(
                at,
                format!("expression nested too deeply (more than {MAX_DEPTH} levels)"),
            ));
        }
        let p = a.pos();
        Ok((Expr::Bin(op, Box::new(a), Box::new(b), p), d))
    }

    fn sum(&mut self) -> Result<(Expr, Depth), ExprError> {
        let (mut e, mut d) = self.product()?;
        while let Some(op) = match self.peek_tok() {
            Some(Tok::Plus) => Some(BinOp::Add),
            Some(Tok::Minus) => Some(BinOp::Sub),
            _ => None,
        } {
            let at = self.bump().map_or(self.end, |t| t.at);
            let (r, dr) = self.product()?;
            (e, d) = self.binary(op, e, d, r, dr, at)?;
        }
        Ok((e, d))
    }

    fn product(&mut self) -> Result<(Expr, Depth), ExprError> {
        let (mut e, mut d) = self.unary()?;
        while let Some(op) = match self.peek_tok() {
            Some(Tok::Star) => Some(BinOp::Mul),
            Some(Tok::Slash) => Some(BinOp::Div),
            _ => None,
        } {
            let at = self.bump().map_or(self.end, |t| t.at);
            let (r, dr) = self.unary()?;
            (e, d) = self.binary(op, e, d, r, dr, at)?;
        }
        Ok((e, d))
    }

    /// Every recursive path goes through here, so this is where nesting is bounded.
    fn unary(&mut self) -> Result<(Expr, Depth), ExprError> {
        self.nesting += 1;
        let r = if self.nesting > MAX_DEPTH {
            let (at, _) = self.found();
            Err(self.err(
                at,
                format!("expression nested too deeply (more than {MAX_DEPTH} levels)"),
            ))
        } else if matches!(self.peek_tok(), Some(Tok::Minus)) {
            let at = self.bump().map_or(self.end, |t| t.at);
            match self.unary() {
                Ok((_, d)) if d + 1 > MAX_DEPTH => Err(self.err(
                    at,
                    format!("expression nested too deeply (more than {MAX_DEPTH} levels)"),
                )),
                Ok((e, d)) => Ok((Expr::Neg(Box::new(e), (self.pos)(at)), d + 1)),
                Err(e) => Err(e),
            }
        } else {
            self.power()
        };
        self.nesting -= 1;
        r
    }

    fn power(&mut self) -> Result<(Expr, Depth), ExprError> {
        let (base, db) = self.atom()?;
        if matches!(self.peek_tok(), Some(Tok::Caret)) {
            let at = self.bump().map_or(self.end, |t| t.at);
            let (exp, de) = self.unary()?;
            return self.binary(BinOp::Pow, base, db, exp, de, at);
        }
        Ok((base, db))
    }

    fn atom(&mut self) -> Result<(Expr, Depth), ExprError> {
        let (at, found) = self.found();
        let Some(t) = self.bump() else {
            return Err(self.err(
                at,
                format!("expected a number, a name, `-` or `(`, found {found}"),
            ));
        };
        match t.tok {
            Tok::Num(v) => Ok((Expr::Num(v, (self.pos)(at)), 1)),
            Tok::LParen => {
                let inner = self.sum()?;
                self.close(at)?;
                Ok(inner)
            }
            Tok::Ident(name) => {
                if matches!(self.peek_tok(), Some(Tok::LParen)) {
                    self.bump();
                    return self.call(&name, at);
                }
                if name == "pi" {
                    return Ok((Expr::Num(std::f64::consts::PI, (self.pos)(at)), 1));
                }
                if Func::from_name(&name).is_some() {
                    return Err(
                        self.err(at, format!("`{name}` is a function: write `{name}(...)`"))
                    );
                }
                Ok((self.symbol(&name, at), 1))
            }
            _ => Err(self.err(
                at,
                format!("expected a number, a name, `-` or `(`, found {found}"),
            )),
        }
    }

    /// Expects the `)` matching the `(` at offset `open`.
    fn close(&mut self, open: usize) -> Result<(), ExprError> {
        if matches!(self.peek_tok(), Some(Tok::RParen)) {
            self.bump();
            return Ok(());
        }
        let (at, found) = self.found();
        let p = (self.pos)(open);
        Err(self.err(
            at,
            format!(
                "expected `)` to close the `(` at {}:{}, found {found}",
                p.line, p.col
            ),
        ))
    }

    /// `name(` has been read: arguments, `)`, then the function's arity.
    fn call(&mut self, name: &str, at: usize) -> Result<(Expr, Depth), ExprError> {
        let open = self.i.saturating_sub(1);
        let open_at = self.toks.get(open).map_or(at, |t| t.at);
        let mut args = Vec::new();
        if !matches!(self.peek_tok(), Some(Tok::RParen)) {
            args.push(self.sum()?);
            while matches!(self.peek_tok(), Some(Tok::Comma)) {
                self.bump();
                args.push(self.sum()?);
            }
        }
        self.close(open_at)?;
        let Some(f) = Func::from_name(name) else {
            let message = if let Some(sym) = self.scope.lookup(name) {
                format!(
                    "`{name}` is a {}, not a function (for a product write `{name}*(...)`)",
                    kind(sym)
                )
            } else {
                let known: Vec<&str> = Func::ALL.iter().map(|f| f.name()).collect();
                match suggest_function(name) {
                    Some(s) => format!("unknown function `{name}`; did you mean `{s}`?"),
                    None => format!("unknown function `{name}` (known: {})", known.join(", ")),
                }
            };
            return Err(self.err(at, message));
        };
        if args.len() != 1 {
            return Err(self.err(at, format!("`{name}` takes 1 argument, got {}", args.len())));
        }
        let Some((arg, d)) = args.pop() else {
            return Err(self.err(at, format!("`{name}` takes 1 argument, got 0")));
        };
        if d + 1 > MAX_DEPTH {
            return Err(self.err(
                at,
                format!("expression nested too deeply (more than {MAX_DEPTH} levels)"),
            ));
        }
        Ok((Expr::Call(f, Box::new(arg), (self.pos)(at)), d + 1))
    }

    /// Resolves a name; an unknown one is recorded and parsing goes on with a placeholder.
    fn symbol(&mut self, name: &str, at: usize) -> Expr {
        let p = (self.pos)(at);
        if let Some(sym) = self.scope.lookup(name) {
            return Expr::Sym(sym, p);
        }
        let message = if let Some(why) = self.scope.unusable(name) {
            format!("`{name}` cannot be used here: {why}")
        } else {
            match self.scope.suggest(name) {
                Some(s) => format!("unknown identifier `{name}`; did you mean `{s}`?"),
                None => {
                    let known: Vec<&str> = self.scope.names().collect();
                    format!(
                        "unknown identifier `{name}` (declared: {})",
                        if known.is_empty() {
                            "none".to_string()
                        } else {
                            known.join(", ")
                        }
                    )
                }
            }
        };
        self.errors.push(ExprError { at, message });
        Expr::Num(0.0, p)
    }
}

/// What a symbol is, for messages.
pub fn kind(sym: Symbol) -> &'static str {
    match sym {
        Symbol::Param(_) => "parameter",
        Symbol::Coord(_) => "coordinate",
        Symbol::Velocity(_) => "velocity",
    }
}

/// Prints an expression in the model language with only the parentheses it needs; parsing
/// the result gives the same tree (up to positions).
pub fn print(e: &Expr, scope: &Scope) -> String {
    let mut s = String::new();
    write(e, scope, &mut s);
    s
}

/// Binding strength: sum 1, product 2, unary minus 3, power 4, atom 5.
fn strength(e: &Expr) -> u8 {
    match e {
        Expr::Bin(BinOp::Add | BinOp::Sub, ..) => 1,
        Expr::Bin(BinOp::Mul | BinOp::Div, ..) => 2,
        Expr::Neg(..) => 3,
        Expr::Bin(BinOp::Pow, ..) => 4,
        Expr::Num(..) | Expr::Sym(..) | Expr::Call(..) => 5,
    }
}

fn write_min(e: &Expr, min: u8, scope: &Scope, s: &mut String) {
    if strength(e) < min {
        s.push('(');
        write(e, scope, s);
        s.push(')');
    } else {
        write(e, scope, s);
    }
}

fn write(e: &Expr, scope: &Scope, s: &mut String) {
    match e {
        Expr::Num(v, _) => s.push_str(&format!("{v}")),
        Expr::Sym(sym, _) => s.push_str(scope.name(*sym)),
        Expr::Neg(a, _) => {
            s.push('-');
            // `- -x` rather than `--x`: same tree, easier to read.
            if matches!(**a, Expr::Neg(..)) {
                s.push(' ');
            }
            write_min(a, 3, scope, s);
        }
        Expr::Call(f, a, _) => {
            s.push_str(f.name());
            s.push('(');
            write(a, scope, s);
            s.push(')');
        }
        Expr::Bin(op, a, b, _) => {
            let (sym, left, right) = match op {
                BinOp::Add => (" + ", 1, 2),
                BinOp::Sub => (" - ", 1, 2),
                BinOp::Mul => ("*", 2, 3),
                BinOp::Div => ("/", 2, 3),
                BinOp::Pow => ("^", 5, 3),
            };
            write_min(a, left, scope, s);
            s.push_str(sym);
            write_min(b, right, scope, s);
        }
    }
}

/// The tree with every position zeroed, to compare trees up to positions.
pub fn strip(e: &Expr) -> Expr {
    let z = Pos::default();
    match e {
        Expr::Num(v, _) => Expr::Num(*v, z),
        Expr::Sym(s, _) => Expr::Sym(*s, z),
        Expr::Neg(a, _) => Expr::Neg(Box::new(strip(a)), z),
        Expr::Call(f, a, _) => Expr::Call(*f, Box::new(strip(a)), z),
        Expr::Bin(op, a, b, _) => Expr::Bin(*op, Box::new(strip(a)), Box::new(strip(b)), z),
    }
}
