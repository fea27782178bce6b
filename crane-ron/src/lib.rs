//! Source positions of the values of a RON text.
//!
//! serde does not keep spans, so after `ron` has accepted a text this scanner walks the same
//! text once more and records where every value, field, map entry and string character
//! stands ([`scan`]). It understands just enough RON for that (strings with escapes, raw
//! strings, nested comments, structs, tuples, lists, maps); on anything it does not
//! understand it gives up, and callers fall back to a coarser position.
//!
//! Both the model files (the code generator) and the study files (the application) are
//! located with it.

/// A 1-based line and column (in characters) in a RON text.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, PartialOrd, Ord, Hash)]
pub struct Pos {
    /// Line, from 1.
    pub line: usize,
    /// Column in characters, from 1.
    pub col: usize,
}

/// Deepest nesting the scanner follows (ron itself stops at 128).
const MAX_NESTING: usize = 256;

/// A located RON value.
#[derive(Clone, Debug, PartialEq)]
pub enum Node {
    /// A string literal: `at` is its opening quote, `text` the decoded string, `chars[k]`
    /// the place of decoded character `k`, `end` the closing quote.
    Str {
        at: Pos,
        text: String,
        chars: Vec<Pos>,
        end: Pos,
    },
    /// A number, boolean, unit variant or other bare word.
    Atom { at: Pos, text: String },
    /// `(a, b)`, `Name(a, b)` or `[a, b]`.
    Seq {
        at: Pos,
        name: Option<String>,
        items: Vec<Node>,
    },
    /// `(field: v, ...)` or `Name(field: v, ...)`; each field with the place of its name.
    Fields {
        at: Pos,
        name: Option<String>,
        fields: Vec<(String, Pos, Node)>,
    },
    /// `{key: value, ...}`, in file order.
    Map { at: Pos, entries: Vec<(Node, Node)> },
}

impl Node {
    /// Where the value starts.
    pub fn at(&self) -> Pos {
        match self {
            Node::Str { at, .. }
            | Node::Atom { at, .. }
            | Node::Seq { at, .. }
            | Node::Fields { at, .. }
            | Node::Map { at, .. } => *at,
        }
    }

    /// The value inside `Some(...)` (what `implicit_some` makes optional), else itself.
    pub fn unwrap_some(&self) -> &Node {
        match self {
            Node::Seq {
                name: Some(n),
                items,
                ..
            } if n == "Some" && items.len() == 1 => items.first().map_or(self, Node::unwrap_some),
            _ => self,
        }
    }

    /// Field `name` of a struct.
    pub fn field(&self, name: &str) -> Option<&Node> {
        match self.unwrap_some() {
            Node::Fields { fields, .. } => fields
                .iter()
                .find(|(n, _, _)| n == name)
                .map(|(_, _, v)| v.unwrap_some()),
            _ => None,
        }
    }

    /// Item `i` of a list or tuple (also the payload of `Variant(x)`).
    pub fn item(&self, i: usize) -> Option<&Node> {
        match self.unwrap_some() {
            Node::Seq { items, .. } => items.get(i).map(Node::unwrap_some),
            _ => None,
        }
    }

    /// Entry `i` of a map, as (key, value).
    pub fn entry(&self, i: usize) -> Option<(&Node, &Node)> {
        match self.unwrap_some() {
            Node::Map { entries, .. } => entries.get(i).map(|(k, v)| (k, v.unwrap_some())),
            _ => None,
        }
    }

    /// The value of map key `key` (a string key), with the key itself.
    pub fn key(&self, key: &str) -> Option<(&Node, &Node)> {
        match self.unwrap_some() {
            Node::Map { entries, .. } => entries
                .iter()
                .find(|(k, _)| matches!(k, Node::Str { text, .. } if text == key))
                .map(|(k, v)| (k, v.unwrap_some())),
            _ => None,
        }
    }

    /// The node one step down.
    pub fn step(&self, step: Step<'_>) -> Option<&Node> {
        match step {
            Step::Field(name) => self.field(name),
            Step::Item(i) => self.item(i),
            Step::Key(k) => self.key(k).map(|(k, _)| k),
            Step::Value(k) => self.key(k).map(|(_, v)| v),
        }
    }

    /// The node at the end of `path`, or, where the path leads to something absent, the last
    /// node it reaches (an absent field: the struct that lacks it), with the number of steps
    /// taken.
    pub fn walk(&self, path: &[Step<'_>]) -> (&Node, usize) {
        let mut node = self;
        for (taken, s) in path.iter().enumerate() {
            match node.step(*s) {
                Some(next) => node = next,
                None => return (node, taken),
            }
        }
        (node, path.len())
    }

    /// Where decoded character `k` of a string value stands (`k` = length: its closing
    /// quote); for any other value, where it starts.
    pub fn char_pos(&self, k: usize) -> Pos {
        match self.unwrap_some() {
            Node::Str { chars, end, .. } => chars.get(k).copied().unwrap_or(*end),
            other => other.at(),
        }
    }
}

/// One step of a path from a value to a value inside it.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Step<'a> {
    /// A struct's field.
    Field(&'a str),
    /// An item of a list or tuple, or the payload of `Variant(x)`.
    Item(usize),
    /// The string key `k` of a map entry (not its value).
    Key(&'a str),
    /// The value of a map's entry with string key `k`.
    Value(&'a str),
}

/// Converts ron's (line, byte column) into a 1-based character column.
pub fn char_column(source: &str, line: usize, byte_col: usize) -> Pos {
    let text = source.lines().nth(line.saturating_sub(1)).unwrap_or("");
    let byte = byte_col.saturating_sub(1);
    let col = text.char_indices().take_while(|(i, _)| *i < byte).count() + 1;
    Pos {
        line: line.max(1),
        col: if byte > text.len() {
            byte_col.max(1)
        } else {
            col
        },
    }
}

#[derive(Clone, Debug, PartialEq)]
enum Kind {
    Str(String, Vec<Pos>, Pos),
    Word(String),
    Punct(char),
}

#[derive(Clone, Debug)]
struct RTok {
    kind: Kind,
    at: Pos,
}

/// Locates the values of a RON document; `None` if the scanner does not understand it.
pub fn scan(source: &str) -> Option<Node> {
    let toks = lex(source)?;
    let mut p = TreeParser { toks, i: 0 };
    p.skip_attributes();
    let node = p.value(0)?;
    p.toks.get(p.i).is_none().then_some(node)
}

fn lex(source: &str) -> Option<Vec<RTok>> {
    let mut chars = Vec::new();
    let (mut line, mut col) = (1, 1);
    for c in source.chars() {
        chars.push((c, Pos { line, col }));
        if c == '\n' {
            line += 1;
            col = 1;
        } else {
            col += 1;
        }
    }
    let eof = Pos { line, col };
    let ch = |i: usize| chars.get(i).map(|(c, _)| *c);
    let at = |i: usize| chars.get(i).map_or(eof, |(_, p)| *p);
    let mut toks = Vec::new();
    let mut i = 0;
    while let Some(c) = ch(i) {
        let start = at(i);
        if c.is_whitespace() {
            i += 1;
        } else if c == '/' && ch(i + 1) == Some('/') {
            while ch(i).is_some_and(|c| c != '\n') {
                i += 1;
            }
        } else if c == '/' && ch(i + 1) == Some('*') {
            let mut level = 0usize;
            loop {
                match (ch(i), ch(i + 1)) {
                    (Some('/'), Some('*')) => {
                        level += 1;
                        i += 2;
                    }
                    (Some('*'), Some('/')) => {
                        level -= 1;
                        i += 2;
                        if level == 0 {
                            break;
                        }
                    }
                    (Some(_), _) => i += 1,
                    (None, _) => return None,
                }
            }
        } else if c == '"' {
            let mut pos = Vec::new();
            let mut text = String::new();
            i += 1;
            loop {
                match ch(i)? {
                    '"' => break,
                    '\\' => {
                        pos.push(at(i));
                        i += 1;
                        let e = ch(i)?;
                        let hex_from = |from: usize, to: usize| {
                            let digits: String = (from..to).filter_map(ch).collect();
                            u32::from_str_radix(&digits, 16)
                                .ok()
                                .and_then(char::from_u32)
                        };
                        match e {
                            'u' => {
                                let open = i + 1;
                                while ch(i).is_some_and(|c| c != '}') {
                                    i += 1;
                                }
                                text.extend(hex_from(open + 1, i));
                                i += 1;
                            }
                            'x' => {
                                text.extend(hex_from(i + 1, i + 3));
                                i += 3;
                            }
                            _ => {
                                text.push(match e {
                                    'n' => '\n',
                                    't' => '\t',
                                    'r' => '\r',
                                    '0' => '\0',
                                    other => other,
                                });
                                i += 1;
                            }
                        }
                    }
                    c => {
                        pos.push(at(i));
                        text.push(c);
                        i += 1;
                    }
                }
            }
            toks.push(RTok {
                kind: Kind::Str(text, pos, at(i)),
                at: start,
            });
            i += 1;
        } else if c == 'r' && matches!(ch(i + 1), Some('"' | '#')) {
            let mut hashes = 0;
            let mut j = i + 1;
            while ch(j) == Some('#') {
                hashes += 1;
                j += 1;
            }
            if ch(j) != Some('"') {
                return None;
            }
            j += 1;
            let mut pos = Vec::new();
            let mut text = String::new();
            loop {
                let c = ch(j)?;
                if c == '"' && (1..=hashes).all(|h| ch(j + h) == Some('#')) {
                    break;
                }
                pos.push(at(j));
                text.push(c);
                j += 1;
            }
            toks.push(RTok {
                kind: Kind::Str(text, pos, at(j)),
                at: start,
            });
            i = j + 1 + hashes;
        } else if c == '\'' {
            // A char literal: one (possibly escaped) character.
            let mut j = i + 1;
            if ch(j) == Some('\\') {
                j += 1;
            }
            while ch(j).is_some_and(|c| c != '\'') {
                j += 1;
            }
            toks.push(RTok {
                kind: Kind::Word("'".into()),
                at: start,
            });
            i = j + 1;
        } else if "()[]{},:#!".contains(c) {
            toks.push(RTok {
                kind: Kind::Punct(c),
                at: start,
            });
            i += 1;
        } else if c.is_alphanumeric() || "_+-.".contains(c) {
            let mut w = String::new();
            while let Some(c) = ch(i).filter(|c| c.is_alphanumeric() || "_+-.".contains(*c)) {
                w.push(c);
                i += 1;
            }
            toks.push(RTok {
                kind: Kind::Word(w),
                at: start,
            });
        } else {
            return None;
        }
    }
    Some(toks)
}

struct TreeParser {
    toks: Vec<RTok>,
    i: usize,
}

impl TreeParser {
    fn peek(&self, k: usize) -> Option<&Kind> {
        self.toks.get(self.i + k).map(|t| &t.kind)
    }

    fn punct(&self, k: usize, c: char) -> bool {
        self.peek(k) == Some(&Kind::Punct(c))
    }

    fn eat(&mut self, c: char) -> Option<()> {
        self.punct(0, c).then(|| self.i += 1)
    }

    /// Skips `#![enable(...)]` headers.
    fn skip_attributes(&mut self) {
        while self.punct(0, '#') && self.punct(1, '!') && self.punct(2, '[') {
            self.i += 3;
            let mut depth = 1usize;
            while depth > 0 {
                match self.peek(0) {
                    Some(Kind::Punct('[')) => depth += 1,
                    Some(Kind::Punct(']')) => depth -= 1,
                    None => return,
                    _ => {}
                }
                self.i += 1;
            }
        }
    }

    fn value(&mut self, depth: usize) -> Option<Node> {
        if depth > MAX_NESTING {
            return None;
        }
        let t = self.toks.get(self.i)?.clone();
        self.i += 1;
        match t.kind {
            Kind::Str(text, chars, end) => Some(Node::Str {
                at: t.at,
                text,
                chars,
                end,
            }),
            Kind::Word(w) => {
                if self.eat('(').is_some() {
                    self.group(Some(w), t.at, depth)
                } else {
                    Some(Node::Atom { at: t.at, text: w })
                }
            }
            Kind::Punct('(') => self.group(None, t.at, depth),
            Kind::Punct('[') => {
                let items = self.items(']', depth)?;
                Some(Node::Seq {
                    at: t.at,
                    name: None,
                    items,
                })
            }
            Kind::Punct('{') => {
                let mut entries = Vec::new();
                while self.eat('}').is_none() {
                    let k = self.value(depth + 1)?;
                    self.eat(':')?;
                    let v = self.value(depth + 1)?;
                    entries.push((k, v));
                    if self.eat(',').is_none() {
                        self.eat('}')?;
                        break;
                    }
                }
                Some(Node::Map { at: t.at, entries })
            }
            Kind::Punct(_) => None,
        }
    }

    /// Values separated by commas up to `close` (already past the opening bracket).
    fn items(&mut self, close: char, depth: usize) -> Option<Vec<Node>> {
        let mut items = Vec::new();
        while self.eat(close).is_none() {
            items.push(self.value(depth + 1)?);
            if self.eat(',').is_none() {
                self.eat(close)?;
                break;
            }
        }
        Some(items)
    }

    fn group(&mut self, name: Option<String>, at: Pos, depth: usize) -> Option<Node> {
        let is_fields = matches!(self.peek(0), Some(Kind::Word(_))) && self.punct(1, ':');
        if !is_fields {
            let items = self.items(')', depth)?;
            return Some(Node::Seq { at, name, items });
        }
        let mut fields = Vec::new();
        while self.eat(')').is_none() {
            let t = self.toks.get(self.i)?.clone();
            let Kind::Word(f) = t.kind else { return None };
            self.i += 1;
            self.eat(':')?;
            let v = self.value(depth + 1)?;
            fields.push((f, t.at, v));
            if self.eat(',').is_none() {
                self.eat(')')?;
                break;
            }
        }
        Some(Node::Fields { at, name, fields })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn p(line: usize, col: usize) -> Pos {
        Pos { line, col }
    }

    #[test]
    fn locates_fields_entries_and_string_characters() {
        let src = "#![enable(implicit_some)]\n// c\nCrane(\n  name: \"a\\\"b\",\n  /* x /* y */ */ m: {\"m11\": \"J + x\"},\n  l: [1, (2, 3)], o: Some(r#\"q\"#),\n)";
        let n = scan(src).unwrap();
        let name = n.field("name").unwrap();
        assert_eq!(name.at(), p(4, 9));
        // a, \" (one decoded char starting at the backslash), b
        assert_eq!(name.char_pos(0), p(4, 10));
        assert_eq!(name.char_pos(1), p(4, 11));
        assert_eq!(name.char_pos(2), p(4, 13));
        assert_eq!(name.char_pos(3), p(4, 14));
        let (k, v) = n.field("m").unwrap().entry(0).unwrap();
        assert_eq!(k.at(), p(5, 23));
        assert_eq!(v.char_pos(4), p(5, 35));
        assert_eq!(
            n.field("l").unwrap().item(1).unwrap().item(1).unwrap().at(),
            p(6, 14)
        );
        assert_eq!(n.field("o").unwrap().char_pos(0), p(6, 30));
    }

    #[test]
    fn walks_paths_to_values_keys_and_as_far_as_they_lead() {
        let src =
            "S(\n  a: {\"x\\u{79}\": 1, \"z\": (2, 3)},\n  b: [Steps([(0.0, {\"k\": 4})])],\n)";
        let n = scan(src).unwrap();
        let (k, v) = n.field("a").unwrap().key("xy").unwrap();
        assert_eq!((k.at(), v.at()), (p(2, 7), p(2, 18)));
        let (found, taken) = n.walk(&[Step::Field("a"), Step::Value("z"), Step::Item(1)]);
        assert_eq!((found.at(), taken), (p(2, 30), 3));
        let (found, taken) = n.walk(&[Step::Field("a"), Step::Key("z")]);
        assert_eq!((found.at(), taken), (p(2, 21), 2));
        let deep = [
            Step::Field("b"),
            Step::Item(0),
            Step::Item(0),
            Step::Item(0),
            Step::Item(1),
            Step::Value("k"),
        ];
        assert_eq!(n.walk(&deep).0.at(), p(3, 26));
        // An absent field or key: the struct or map that lacks it.
        let (found, taken) = n.walk(&[Step::Field("a"), Step::Value("w")]);
        assert_eq!((found.at(), taken), (p(2, 6), 1));
        let (found, taken) = n.walk(&[Step::Field("c"), Step::Item(0)]);
        assert_eq!((found.at(), taken), (p(1, 1), 0));
    }

    #[test]
    fn strings_are_decoded() {
        let n = scan(r##"["a\"\n\x41\u{e9}", r#"x\y"#]"##).unwrap();
        let text = |i: usize| match n.item(i) {
            Some(Node::Str { text, .. }) => text.clone(),
            other => panic!("{other:?}"),
        };
        assert_eq!(text(0), "a\"\nA\u{e9}");
        assert_eq!(text(1), "x\\y");
    }

    #[test]
    fn gives_up_on_garbage_and_deep_nesting() {
        assert!(scan("(a: ").is_none());
        assert!(scan("\"abc").is_none());
        assert!(scan("/* x").is_none());
        let deep = "[".repeat(10_000) + &"]".repeat(10_000);
        assert!(scan(&deep).is_none());
    }

    #[test]
    fn byte_columns_become_character_columns() {
        assert_eq!(char_column("é = x", 1, 4), p(1, 3));
        assert_eq!(char_column("ab\ncd", 2, 2), p(2, 2));
        assert_eq!(char_column("", 7, 3), p(7, 3));
    }
}
