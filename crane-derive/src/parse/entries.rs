//! Matrix and vector entries keyed `m23` / `c(2,3)` / `G3`, the two triangles of the inertia,
//! and dissipation keyed by coordinate.

use super::ast::{Coordinate, Entry, Expr};
use super::Step::{self, Field, Item, Key, Value};
use super::{expr, print, schema, Loader};

impl Loader<'_> {
    /// Matrix entries `m23` / `m(2,3)`; duplicates are errors.
    pub(super) fn matrix(
        &mut self,
        es: &schema::Entries,
        n: usize,
        prefix: char,
        block: &str,
        base: &[Step],
    ) -> Vec<Entry> {
        let mut out: Vec<Entry> = Vec::new();
        for (i, (key, src)) in es.0.iter().enumerate() {
            let kpath = [base, &[Key(i)]].concat();
            let vpath = [base, &[Value(i)]].concat();
            let Some((r, c)) = self.key(block, key, prefix, n, 2, &kpath) else {
                continue;
            };
            let what = format!("{block} {key}");
            if let Some(o) = out.iter().find(|o| (o.row, o.col) == (r, c)) {
                let (first, p) = (o.pos, self.pos(&kpath));
                self.error(
                    p,
                    format!(
                        "{what}: given twice (first at {}:{})",
                        first.line, first.col
                    ),
                );
                continue;
            }
            if let Some(expr) = self.expr(&what, src, &vpath) {
                out.push(Entry {
                    row: r,
                    col: c,
                    label: key.trim().to_string(),
                    expr,
                    pos: self.pos(&vpath),
                });
            }
        }
        out.sort_by_key(|e| (e.row, e.col));
        out
    }

    /// Parses an entry key: `prefix` then two digits (`m23`), `(i,j)` or, for vectors, digits.
    /// Returns the 0-based (row, column); for vectors the column is 0.
    pub(super) fn key(
        &mut self,
        block: &str,
        key: &str,
        prefix: char,
        n: usize,
        dims: usize,
        path: &[Step],
    ) -> Option<(usize, usize)> {
        let k = key.trim();
        let idx = k.strip_prefix(prefix).and_then(|rest| {
            let nums: Option<Vec<usize>> = if let Some(inner) =
                rest.strip_prefix('(').and_then(|r| r.strip_suffix(')'))
            {
                inner
                    .split(',')
                    .map(|s| s.trim().parse::<usize>().ok())
                    .collect()
            } else if dims == 2 && rest.len() == 2 && rest.chars().all(|c| c.is_ascii_digit()) {
                rest.chars()
                    .map(|c| c.to_digit(10).map(|d| d as usize))
                    .collect()
            } else if dims == 1 && !rest.is_empty() && rest.chars().all(|c| c.is_ascii_digit()) {
                rest.parse::<usize>().ok().map(|v| vec![v])
            } else {
                None
            };
            nums.filter(|v| v.len() == dims)
        });
        let p = self.pos(path);
        let Some(v) = idx else {
            let form = if dims == 2 {
                format!("`{prefix}23` or `{prefix}(2,3)`")
            } else {
                format!("`{prefix}3`")
            };
            self.error(p, format!("{block}: key `{key}` is not of the form {form}"));
            return None;
        };
        if v.iter().any(|&i| i == 0 || i > n) {
            self.error(
                p,
                format!(
                    "{block} {k}: indices are 1-based and at most {n} (the number of coordinates)"
                ),
            );
            return None;
        }
        let r = v.first().copied().unwrap_or(1) - 1;
        let c = v.get(1).copied().unwrap_or(1) - 1;
        Some((r, c))
    }

    /// Gravity entries `G3`; duplicates are errors.
    pub(super) fn vector(&mut self, es: &schema::Entries, n: usize) -> Vec<Entry> {
        let base = [Field("gravity"), Item(0)];
        let mut out: Vec<Entry> = Vec::new();
        for (i, (key, src)) in es.0.iter().enumerate() {
            let kpath = [base[0], base[1], Key(i)];
            let vpath = [base[0], base[1], Value(i)];
            let Some((r, _)) = self.key("gravity", key, 'G', n, 1, &kpath) else {
                continue;
            };
            let what = format!("gravity {}", key.trim());
            if let Some(o) = out.iter().find(|o| o.row == r) {
                let (first, p) = (o.pos, self.pos(&kpath));
                self.error(
                    p,
                    format!(
                        "{what}: given twice (first at {}:{})",
                        first.line, first.col
                    ),
                );
                continue;
            }
            if let Some(expr) = self.static_expr(&what, src, &vpath) {
                out.push(Entry {
                    row: r,
                    col: 0,
                    label: key.trim().to_string(),
                    expr,
                    pos: self.pos(&vpath),
                });
            }
        }
        out.sort_by_key(|e| e.row);
        out
    }

    /// Inertia entries from either triangle, merged into the upper one.
    pub(super) fn inertia(&mut self, es: &schema::Entries, n: usize) -> Vec<Entry> {
        let mut out: Vec<Entry> = Vec::new();
        for (i, (key, src)) in es.0.iter().enumerate() {
            let kpath = [Field("inertia"), Key(i)];
            let vpath = [Field("inertia"), Value(i)];
            let Some((r, c)) = self.key("inertia", key, 'm', n, 2, &kpath) else {
                continue;
            };
            let what = format!("inertia {}", key.trim());
            let Some(expr) = self.static_expr(&what, src, &vpath) else {
                continue;
            };
            let (lo, hi) = (r.min(c), r.max(c));
            let entry = Entry {
                row: lo,
                col: hi,
                label: key.trim().to_string(),
                expr,
                pos: self.pos(&vpath),
            };
            let Some(o) = out.iter().find(|o| (o.row, o.col) == (lo, hi)) else {
                out.push(entry);
                continue;
            };
            let p = self.pos(&kpath);
            if o.label == entry.label || r == c {
                self.error(
                    p,
                    format!(
                        "{what}: given twice (first at {}:{})",
                        o.pos.line, o.pos.col
                    ),
                );
            } else if expr::strip(&o.expr) != expr::strip(&entry.expr) {
                let a = print(&o.expr, &self.scope);
                let b = print(&entry.expr, &self.scope);
                self.error(p, format!("{what}: M is symmetric, but {} (at {}:{}) is `{a}` and {} is `{b}`; give one of them, or the same expression", o.label, o.pos.line, o.pos.col, entry.label));
            }
        }
        out.sort_by_key(|e| (e.row, e.col));
        out
    }

    /// Dissipative forces keyed by coordinate name.
    pub(super) fn dissipation(
        &mut self,
        es: &schema::Entries,
        coords: &[Coordinate],
    ) -> Vec<Option<Expr>> {
        let mut out: Vec<Option<Expr>> = vec![None; coords.len()];
        let mut seen = vec![false; coords.len()];
        for (i, (key, src)) in es.0.iter().enumerate() {
            let what = format!("dissipation {key}");
            let kpath = [Field("dissipation"), Key(i)];
            let Some(k) = self.coordinate(&what, key, coords, &kpath) else {
                continue;
            };
            if seen.get(k).copied().unwrap_or(false) {
                let p = self.pos(&kpath);
                self.error(p, format!("{what}: given twice"));
                continue;
            }
            if let Some(s) = seen.get_mut(k) {
                *s = true;
            }
            let e = self.expr(&what, src, &[Field("dissipation"), Value(i)]);
            if let Some(slot) = out.get_mut(k) {
                *slot = e;
            }
        }
        out
    }
}
