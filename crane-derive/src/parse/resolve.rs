//! Names an expression may use (parameters, coordinates, velocities) and "did you mean".

use super::ast::{Func, Symbol};

/// The declared identifiers of one model, in declaration order.
#[derive(Clone, Debug, Default)]
pub struct Scope {
    names: Vec<(String, Symbol)>,
    /// Declared names that expressions may not use, with the reason (inputs).
    unusable: Vec<(String, String)>,
}

impl Scope {
    /// An empty scope.
    pub fn new() -> Self {
        Scope::default()
    }

    /// Declares `name`; returns the symbol it already had if it is taken.
    pub fn declare(&mut self, name: &str, sym: Symbol) -> Result<(), Symbol> {
        match self.lookup(name) {
            Some(old) => Err(old),
            None => {
                self.names.push((name.to_string(), sym));
                Ok(())
            }
        }
    }

    /// Records a name that exists in the model but may not appear in expressions.
    pub fn forbid(&mut self, name: &str, why: &str) {
        self.unusable.push((name.to_string(), why.to_string()));
    }

    /// Why `name` may not appear in an expression, if it is such a name.
    pub fn unusable(&self, name: &str) -> Option<&str> {
        self.unusable
            .iter()
            .find(|(n, _)| n == name)
            .map(|(_, w)| w.as_str())
    }

    /// The symbol of a declared name.
    pub fn lookup(&self, name: &str) -> Option<Symbol> {
        self.names.iter().find(|(n, _)| n == name).map(|(_, s)| *s)
    }

    /// The name of a symbol (`?` if it was never declared).
    pub fn name(&self, sym: Symbol) -> &str {
        self.names
            .iter()
            .find(|(_, s)| *s == sym)
            .map_or("?", |(n, _)| n.as_str())
    }

    /// The declared name closest to `name`, if one is close enough to be a plausible typo.
    pub fn suggest(&self, name: &str) -> Option<&str> {
        closest(name, self.names.iter().map(|(n, _)| n.as_str()))
    }

    /// Every declared name, in declaration order.
    pub fn names(&self) -> impl Iterator<Item = &str> {
        self.names.iter().map(|(n, _)| n.as_str())
    }
}

/// The function name closest to `name`, if plausible.
pub fn suggest_function(name: &str) -> Option<&'static str> {
    closest(name, Func::ALL.iter().map(|f| f.name()))
}

/// The candidate with the smallest edit distance to `name`, within a third of its length
/// (at least 1, so `dleta1` -> `delta1`) and short of rewriting all of it; a match up to
/// case wins outright (`l` -> `L`); ties go to the first declared.
pub fn closest<'a>(name: &str, candidates: impl Iterator<Item = &'a str>) -> Option<&'a str> {
    let len = name.chars().count();
    let limit = (len / 3).max(1);
    let mut best: Option<(usize, &str)> = None;
    for c in candidates {
        if c.eq_ignore_ascii_case(name) {
            return Some(c);
        }
        let d = edit_distance(name, c);
        // Replacing every character of a short name is no typo (`L` is not a typo of `m`).
        if d >= len {
            continue;
        }
        let better = match best {
            None => true,
            Some((bd, _)) => d < bd,
        };
        if d <= limit && better {
            best = Some((d, c));
        }
    }
    best.map(|(_, c)| c)
}

/// Optimal string alignment distance: insertions, deletions, substitutions and swaps of two
/// adjacent characters each cost 1 (a swap is the commonest typo: `dleta1`).
pub fn edit_distance(a: &str, b: &str) -> usize {
    let a: Vec<char> = a.chars().collect();
    let b: Vec<char> = b.chars().collect();
    let w = b.len() + 1;
    // Rows i-2, i-1, i of the dynamic programme.
    let mut rows = vec![vec![0usize; w]; 3];
    for (j, cell) in rows[2].iter_mut().enumerate() {
        *cell = j;
    }
    for i in 1..=a.len() {
        rows.rotate_left(1);
        rows[2][0] = i;
        for j in 1..w {
            let cost = usize::from(a[i - 1] != b[j - 1]);
            let mut d = (rows[1][j] + 1)
                .min(rows[2][j - 1] + 1)
                .min(rows[1][j - 1] + cost);
            if i > 1 && j > 1 && a[i - 1] == b[j - 2] && a[i - 2] == b[j - 1] {
                d = d.min(rows[0][j - 2] + 1);
            }
            rows[2][j] = d;
        }
    }
    if a.is_empty() {
        b.len()
    } else {
        rows[2][w - 1]
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn distances() {
        assert_eq!(edit_distance("", ""), 0);
        assert_eq!(edit_distance("", "abc"), 3);
        assert_eq!(edit_distance("abc", ""), 3);
        assert_eq!(edit_distance("dleta1", "delta1"), 1);
        assert_eq!(edit_distance("kitten", "sitting"), 3);
        assert_eq!(edit_distance("delta1", "delta2"), 1);
        assert_eq!(edit_distance("phi", "dphi"), 1);
    }

    #[test]
    fn suggestions() {
        let mut s = Scope::new();
        for (i, n) in ["phi", "eta", "delta1", "delta2"].iter().enumerate() {
            s.declare(n, Symbol::Coord(i)).unwrap();
        }
        assert_eq!(s.suggest("dleta1"), Some("delta1"));
        assert_eq!(s.suggest("delta3"), Some("delta1"));
        assert_eq!(s.suggest("ph"), Some("phi"));
        assert_eq!(s.suggest("xyz"), None);
        assert_eq!(s.declare("eta", Symbol::Param(0)), Err(Symbol::Coord(1)));
        assert_eq!(suggest_function("sine"), Some("sin"));
        assert_eq!(suggest_function("log"), None);
        assert_eq!(s.suggest("y"), None);
        assert_eq!(s.suggest("ETA"), Some("eta"));
    }
}
