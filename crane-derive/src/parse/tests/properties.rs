//! Property tests: no panic on random or mutated input; printed expressions round-trip.

use super::*;

/// A small deterministic PRNG (xorshift64*), so failures reproduce.
struct Rng(u64);

impl Rng {
    fn next(&mut self) -> u64 {
        self.0 ^= self.0 >> 12;
        self.0 ^= self.0 << 25;
        self.0 ^= self.0 >> 27;
        self.0.wrapping_mul(0x2545_F491_4F6C_DD1D)
    }
    fn below(&mut self, n: usize) -> usize {
        (self.next() % n.max(1) as u64) as usize
    }
    fn pick<'a, T>(&mut self, xs: &'a [T]) -> &'a T {
        &xs[self.below(xs.len())]
    }
}

/// Runs `f`, failing the test (with the input) if it panics.
fn no_panic(what: &str, input: &str, f: impl FnOnce()) {
    if catch_unwind(AssertUnwindSafe(f)).is_err() {
        panic!("{what} panicked on {input:?}");
    }
}

#[test]
fn never_panics_on_random_bytes_and_token_soup() {
    let mut rng = Rng(0x9E37_79B9_7F4A_7C15);
    let s = scope();
    let soup = [
        "a", "dq", "q", "sin", "cos(", "pi", "1", "1e", "2.5E+4", ".", "e", "+", "-", "*", "/",
        "^", "(", ")", ",", " ", "**", "\"", "\\", "é", "∑", "\n", "0x1", "1e999", "abs", "ln(",
        "_",
    ];
    for i in 0..4000 {
        let src: String = if i % 2 == 0 {
            let bytes: Vec<u8> = (0..rng.below(40)).map(|_| rng.next() as u8).collect();
            String::from_utf8_lossy(&bytes).into_owned()
        } else {
            (0..rng.below(30)).map(|_| *rng.pick(&soup)).collect()
        };
        no_panic("parse_expr", &src, || {
            let _ = parse_expr(&src, &s, &flat);
        });
        no_panic("load_model", &src, || {
            let _ = load_model("x.ron", &src);
        });
    }
}

#[test]
fn never_panics_on_mutated_model_files() {
    let mut rng = Rng(42);
    let pieces = [
        "\"",
        "(",
        ")",
        "[",
        "]",
        "{",
        "}",
        ",",
        ":",
        "NaN",
        "inf",
        "-",
        "1e400",
        "//",
        "/*",
        "*/",
        "\\",
        "r#\"",
        "\"#",
        "Some(",
        "Explicit(",
        "\"m11\"",
        "\"x\"",
        "dleta1",
        "é",
        "\n",
        "^",
        "0",
    ];
    let sources = [TOWER, PAPER, BASE, GEOMETRY];
    let mut loaded = 0;
    for i in 0..3000 {
        let base = sources[i % sources.len()];
        let mut chars: Vec<char> = base.chars().collect();
        for _ in 0..1 + rng.below(3) {
            let at = rng.below(chars.len() + 1);
            match rng.below(4) {
                0 => {
                    let end = (at + rng.below(20)).min(chars.len());
                    chars.drain(at..end);
                }
                1 => {
                    let p: Vec<char> = rng.pick(&pieces).chars().collect();
                    chars.splice(at..at, p);
                }
                2 => {
                    if at < chars.len() {
                        chars[at] = *rng.pick(&['"', '(', ')', 'x', '1', ',', '\\', '#']);
                    }
                }
                _ => {
                    let end = (at + rng.below(40)).min(chars.len());
                    let dup: Vec<char> = chars[at..end].to_vec();
                    chars.splice(at..at, dup);
                }
            }
        }
        let src: String = chars.into_iter().collect();
        no_panic("load_model", &src, || {
            if let Err(errs) = load_model("m.ron", &src) {
                for e in errs {
                    assert!(e.pos.line >= 1 && e.pos.col >= 1, "{e}");
                    assert!(e.pos.line <= src.lines().count() + 1, "{e}");
                }
            } else {
                loaded += 1;
            }
        });
    }
    // Some mutations hit comments or docs and leave a valid model: the loader's full path ran.
    assert!(loaded > 100, "only {loaded} mutated files loaded");
}

/// A random well-formed expression over the test scope.
fn random_expr(rng: &mut Rng, depth: usize) -> Expr {
    let z = Pos::default();
    let leaf = depth == 0 || rng.below(4) == 0;
    if leaf {
        return match rng.below(3) {
            0 => {
                let v = *rng.pick(&[0.0, 1.0, 2.5, 1e-3, 12345.678, 6.02e23, 1e-300, 0.1]);
                Expr::Num(v, z)
            }
            _ => Expr::Sym(
                *rng.pick(&[
                    Symbol::Param(0),
                    Symbol::Param(3),
                    Symbol::Coord(0),
                    Symbol::Velocity(0),
                ]),
                z,
            ),
        };
    }
    let sub = |rng: &mut Rng| Box::new(random_expr(rng, depth - 1));
    match rng.below(8) {
        0 => Expr::Neg(sub(rng), z),
        1 => Expr::Call(*rng.pick(&crate::parse::ast::Func::ALL), sub(rng), z),
        k => {
            let op = [
                BinOp::Add,
                BinOp::Sub,
                BinOp::Mul,
                BinOp::Div,
                BinOp::Pow,
                BinOp::Pow,
            ][k - 2];
            Expr::Bin(op, sub(rng), sub(rng), z)
        }
    }
}

#[test]
fn printed_expressions_round_trip() {
    let mut rng = Rng(7);
    let s = scope();
    for _ in 0..5000 {
        let e = random_expr(&mut rng, 6);
        let text = print(&e, &s);
        let back = parse_expr(&text, &s, &flat).unwrap_or_else(|err| panic!("{text}: {err:?}"));
        assert_eq!(strip(&back), e, "{text}");
    }
    assert_eq!(
        print(&parse("-(a*b)^2 - -(c - x)/(y*q)").unwrap(), &s),
        "-(a*b)^2 - -(c - x)/(y*q)"
    );
}

/// Every entry of the real model prints and parses back to the same tree; mutations of the
/// printed text never make the parser panic.
#[test]
fn real_expressions_round_trip_and_survive_mutation() {
    let m = load_model("tower_crane.ron", TOWER).unwrap();
    let s = scope_of(&m);
    let Coriolis::Explicit(c) = &m.coriolis else {
        panic!()
    };
    let Gravity::Explicit(g) = &m.gravity else {
        panic!()
    };
    let mut exprs: Vec<&Expr> = m
        .inertia
        .iter()
        .chain(c)
        .chain(g)
        .map(|e| &e.expr)
        .collect();
    exprs.extend(m.potential.iter());
    exprs.extend(m.dissipation.iter().flatten());
    assert_eq!(exprs.len(), 9 + 13 + 2 + 1 + 4);
    let mut rng = Rng(2024);
    let junk = [
        '(', ')', '^', '*', '-', ',', ' ', 'x', '1', '.', 'e', '\u{e9}',
    ];
    for e in exprs {
        let text = print(e, &s);
        let back = parse_expr(&text, &s, &flat).unwrap();
        assert_eq!(strip(&back), strip(e), "{text}");
        for _ in 0..200 {
            let mut chars: Vec<char> = text.chars().collect();
            let at = rng.below(chars.len());
            match rng.below(3) {
                0 => {
                    chars.remove(at);
                }
                1 => chars.insert(at, *rng.pick(&junk)),
                _ => chars[at] = *rng.pick(&junk),
            }
            let src: String = chars.into_iter().collect();
            no_panic("parse_expr", &src, || {
                if let Err(errs) = parse_expr(&src, &s, &flat) {
                    assert!(!errs.is_empty());
                    let len = src.chars().count();
                    assert!(errs.iter().all(|e| e.at <= len), "{src}: {errs:?}");
                }
            });
        }
    }
}
