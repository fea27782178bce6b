//! Tokens of the expression language (`m*L^2*cos(delta2)^2`), with character offsets.
//!
//! Offsets count characters of the (decoded) expression string, so that [`super::locate`] can
//! map them back to a line and column of the model file.

/// One token kind.
#[derive(Clone, Debug, PartialEq)]
pub enum Tok {
    /// A finite, non-negative literal.
    Num(f64),
    Ident(String),
    Plus,
    Minus,
    Star,
    Slash,
    Caret,
    LParen,
    RParen,
    Comma,
}

impl Tok {
    /// How the token reads in a message: `` `+` ``, `` `delta1` ``, `number 1.5`.
    pub fn describe(&self) -> String {
        match self {
            Tok::Num(v) => format!("number `{v}`"),
            Tok::Ident(s) => format!("`{s}`"),
            Tok::Plus => "`+`".into(),
            Tok::Minus => "`-`".into(),
            Tok::Star => "`*`".into(),
            Tok::Slash => "`/`".into(),
            Tok::Caret => "`^`".into(),
            Tok::LParen => "`(`".into(),
            Tok::RParen => "`)`".into(),
            Tok::Comma => "`,`".into(),
        }
    }
}

/// A token and the character offset where it starts.
#[derive(Clone, Debug, PartialEq)]
pub struct Token {
    pub tok: Tok,
    pub at: usize,
}

/// A lexical error at a character offset.
#[derive(Clone, Debug, PartialEq)]
pub struct LexError {
    pub at: usize,
    pub message: String,
}

/// Splits an expression into tokens; stops at the first lexical error.
pub fn tokenize(src: &str) -> Result<Vec<Token>, LexError> {
    let chars: Vec<char> = src.chars().collect();
    let mut out = Vec::new();
    let mut i = 0;
    while let Some(&c) = chars.get(i) {
        let at = i;
        let single = match c {
            '+' => Some(Tok::Plus),
            '-' => Some(Tok::Minus),
            '/' => Some(Tok::Slash),
            '^' => Some(Tok::Caret),
            '(' => Some(Tok::LParen),
            ')' => Some(Tok::RParen),
            ',' => Some(Tok::Comma),
            '*' => {
                if chars.get(i + 1) == Some(&'*') {
                    return Err(LexError {
                        at,
                        message: "`**` is not an operator; write powers with `^`".into(),
                    });
                }
                Some(Tok::Star)
            }
            _ => None,
        };
        if let Some(tok) = single {
            out.push(Token { tok, at });
            i += 1;
        } else if c.is_whitespace() {
            i += 1;
        } else if c.is_ascii_digit() || c == '.' {
            let (v, next) = number(&chars, i)?;
            out.push(Token {
                tok: Tok::Num(v),
                at,
            });
            i = next;
        } else if c.is_ascii_alphabetic() || c == '_' {
            let mut j = i;
            while chars
                .get(j)
                .is_some_and(|c| c.is_ascii_alphanumeric() || *c == '_')
            {
                j += 1;
            }
            let name: String = chars.get(i..j).unwrap_or_default().iter().collect();
            out.push(Token {
                tok: Tok::Ident(name),
                at,
            });
            i = j;
        } else {
            return Err(LexError {
                at,
                message: if c.is_control() {
                    format!("unexpected character `{}`", c.escape_default())
                } else {
                    format!("unexpected character `{c}`")
                },
            });
        }
    }
    Ok(out)
}

/// Scans `digits [. digits] [(e|E) [+|-] digits]` starting at `start`.
fn number(chars: &[char], start: usize) -> Result<(f64, usize), LexError> {
    let digits = |mut j: usize| {
        while chars.get(j).is_some_and(|c| c.is_ascii_digit()) {
            j += 1;
        }
        j
    };
    let mut i = digits(start);
    if i == start {
        return Err(LexError {
            at: start,
            message: "expected a digit before `.` (write `0.5`, not `.5`)".into(),
        });
    }
    if chars.get(i) == Some(&'.') {
        let j = digits(i + 1);
        if j == i + 1 {
            return Err(LexError {
                at: i,
                message: "expected a digit after `.` (write `1.0` or `1`, not `1.`)".into(),
            });
        }
        i = j;
    }
    if matches!(chars.get(i), Some('e' | 'E')) {
        let mut j = i + 1;
        if matches!(chars.get(j), Some('+' | '-')) {
            j += 1;
        }
        let k = digits(j);
        if k == j {
            return Err(LexError {
                at: i,
                message: "expected the digits of an exponent after `e` (e.g. `1e-3`)".into(),
            });
        }
        i = k;
    }
    if chars
        .get(i)
        .is_some_and(|c| c.is_ascii_alphabetic() || *c == '_' || *c == '.')
    {
        return Err(LexError {
            at: i,
            message: "a number must not run into a name or a second `.`; write `2*x`, not `2x`"
                .into(),
        });
    }
    let text: String = chars.get(start..i).unwrap_or_default().iter().collect();
    match text.parse::<f64>() {
        Ok(v) if v.is_finite() => Ok((v, i)),
        _ => Err(LexError {
            at: start,
            message: format!("number `{text}` is out of range"),
        }),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn nums(src: &str) -> Vec<f64> {
        tokenize(src)
            .unwrap()
            .into_iter()
            .filter_map(|t| match t.tok {
                Tok::Num(v) => Some(v),
                _ => None,
            })
            .collect()
    }

    #[test]
    fn number_formats() {
        assert_eq!(
            nums("1 1.5 1e-3 2.5E+4 7e2 0.25"),
            [1.0, 1.5, 1e-3, 2.5e4, 700.0, 0.25]
        );
    }

    #[test]
    fn bad_numbers_are_located() {
        for (src, at) in [
            (".5", 0),
            ("1.", 1),
            ("1e", 1),
            ("1e+", 1),
            ("2x", 1),
            ("1e999", 0),
        ] {
            let e = tokenize(src).unwrap_err();
            assert_eq!(e.at, at, "{src}: {}", e.message);
        }
    }

    #[test]
    fn offsets_count_characters() {
        let t = tokenize("  ab_1*(c)").unwrap();
        let at: Vec<usize> = t.iter().map(|t| t.at).collect();
        assert_eq!(at, [2, 6, 7, 8, 9]);
        assert_eq!(tokenize("x # y").unwrap_err().at, 2);
        let e = tokenize("é+x").unwrap_err();
        assert_eq!((e.at, e.message.as_str()), (0, "unexpected character `é`"));
        assert!(tokenize("x\u{7}").unwrap_err().message.contains("\\u{7}"));
        assert!(tokenize("x**2").unwrap_err().message.contains('^'));
    }
}
