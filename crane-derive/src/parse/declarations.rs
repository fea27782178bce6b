//! Parameters, coordinates (and their velocities), inputs and outputs.

use super::ast::{Admissible, Coordinate, Input, Param, Symbol};
use super::Step::{self, Field, Item};
use super::{expr, resolve, schema, Loader};

impl Loader<'_> {
    /// Parameters: valid, unique names, well-formed admissible sets and finite, admissible
    /// defaults.
    pub(super) fn params(&mut self, decls: &[schema::ParamDecl]) -> Vec<Param> {
        let mut out = Vec::new();
        for (i, d) in decls.iter().enumerate() {
            let what = format!("parameter {}", d.name);
            let name_path = [Field("parameters"), Item(i), Field("name")];
            if self.check_name(&what, &d.name, &name_path) {
                self.declare(&what, &d.name, Symbol::Param(out.len()), &name_path);
            }
            if !d.default.is_finite() {
                let p = self.pos(&[Field("parameters"), Item(i), Field("default")]);
                self.error(
                    p,
                    format!("{what}: default must be a finite number, got {}", d.default),
                );
            }
            let set_path = [Field("parameters"), Item(i), Field("admissible")];
            let admissible = match d.admissible {
                schema::AdmissibleDecl::Any => Admissible::Any,
                schema::AdmissibleDecl::Positive => Admissible::Positive,
                schema::AdmissibleDecl::Nonnegative => Admissible::Nonnegative,
                schema::AdmissibleDecl::Range(lo, hi) => Admissible::Range(lo, hi),
            };
            let well_formed = match admissible {
                Admissible::Range(lo, hi) => {
                    self.range(&format!("{what} admissible range"), (lo, hi), &set_path)
                }
                _ => true,
            };
            if well_formed && d.default.is_finite() && !admissible.contains(d.default) {
                let p = self.pos(&[Field("parameters"), Item(i), Field("default")]);
                self.error(
                    p,
                    format!(
                        "{what}: default {} is not admissible, the parameter must be {admissible}",
                        d.default
                    ),
                );
            }
            out.push(Param {
                name: d.name.clone(),
                default: d.default,
                unit: d.unit.clone(),
                doc: d.doc.clone(),
                admissible,
                pos: self.pos(&name_path),
            });
        }
        out
    }

    /// Coordinates and their velocities `d<name>`, with ranges.
    pub(super) fn coordinates(&mut self, decls: &[schema::CoordDecl]) -> Vec<Coordinate> {
        if decls.is_empty() {
            let p = self.pos(&[Field("coordinates")]);
            self.error(
                p,
                "coordinates: declare at least one generalized coordinate".into(),
            );
        }
        let mut out = Vec::new();
        for (i, d) in decls.iter().enumerate() {
            let what = format!("coordinate {}", d.name);
            let name_path = [Field("coordinates"), Item(i), Field("name")];
            let velocity = format!("d{}", d.name);
            if self.check_name(&what, &d.name, &name_path) {
                let declared = self.declare(&what, &d.name, Symbol::Coord(i), &name_path);
                // A clashing coordinate would report its velocity as a second clash.
                let velocity_clash = match declared {
                    true => self.scope.declare(&velocity, Symbol::Velocity(i)).err(),
                    false => None,
                };
                if let Some(old) = velocity_clash {
                    let p = self.pos(&name_path);
                    let old_name = self.scope.name(old).to_string();
                    self.error(p, format!("{what}: its velocity is named `{velocity}`, which is already the {} `{old_name}`; rename one of them", expr::kind(old)));
                }
            }
            let range = d.range.unwrap_or((-1.0, 1.0));
            if d.range.is_some() {
                self.range(
                    &format!("{what} range"),
                    range,
                    &[Field("coordinates"), Item(i), Field("range")],
                );
            }
            out.push(Coordinate {
                name: d.name.clone(),
                velocity,
                unit: d.unit.clone(),
                doc: d.doc.clone(),
                range,
                pos: self.pos(&name_path),
            });
        }
        out
    }

    /// The index of coordinate `name`, or an error with a suggestion.
    pub(super) fn coordinate(
        &mut self,
        what: &str,
        name: &str,
        coords: &[Coordinate],
        path: &[Step],
    ) -> Option<usize> {
        if let Some(i) = coords.iter().position(|c| c.name == name) {
            return Some(i);
        }
        let hint = match resolve::closest(name, coords.iter().map(|c| c.name.as_str())) {
            Some(s) => format!("; did you mean `{s}`?"),
            None => {
                let all: Vec<&str> = coords.iter().map(|c| c.name.as_str()).collect();
                format!(" (coordinates: {})", all.join(", "))
            }
        };
        let p = self.pos(path);
        self.error(p, format!("{what}: unknown coordinate `{name}`{hint}"));
        None
    }

    /// Inputs and the coordinates they drive (each coordinate by at most one input).
    pub(super) fn inputs(
        &mut self,
        decls: &[schema::InputDecl],
        coords: &[Coordinate],
    ) -> Vec<Input> {
        let mut out: Vec<Input> = Vec::new();
        for (i, d) in decls.iter().enumerate() {
            let what = format!("input {}", d.name);
            let name_path = [Field("inputs"), Item(i), Field("name")];
            if self.check_name(&what, &d.name, &name_path) {
                if let Some(sym) = self.scope.lookup(&d.name) {
                    let p = self.pos(&name_path);
                    self.error(
                        p,
                        format!(
                            "{what}: `{}` is already declared as a {}",
                            d.name,
                            expr::kind(sym)
                        ),
                    );
                } else if out.iter().any(|o| o.name == d.name) {
                    let p = self.pos(&name_path);
                    self.error(p, format!("{what}: input `{}` is declared twice", d.name));
                }
            }
            let drives_path = [Field("inputs"), Item(i), Field("drives")];
            let drives = self.coordinate(&what, &d.drives, coords, &drives_path);
            if let Some(k) = drives {
                if let Some(o) = out.iter().find(|o| o.drives == k) {
                    let (other, p) = (o.name.clone(), self.pos(&drives_path));
                    self.error(
                        p,
                        format!(
                            "{what}: coordinate `{}` is already driven by input `{other}`",
                            d.drives
                        ),
                    );
                }
            }
            if let Some(lim) = d.limits {
                self.range(
                    &format!("{what} limits"),
                    lim,
                    &[Field("inputs"), Item(i), Field("limits")],
                );
            }
            self.scope.forbid(
                &d.name,
                "it is an input; inputs act only through the coordinate they drive",
            );
            out.push(Input {
                name: d.name.clone(),
                drives: drives.unwrap_or(0),
                unit: d.unit.clone(),
                doc: d.doc.clone(),
                limits: d.limits,
                pos: self.pos(&name_path),
            });
        }
        out
    }

    /// Measured outputs by state name: coordinate `i` is state `2i`, its velocity `2i + 1`.
    pub(super) fn outputs(&mut self, names: &[String], coords: &[Coordinate]) -> Vec<usize> {
        let mut out = Vec::new();
        for (i, name) in names.iter().enumerate() {
            let path = [Field("outputs"), Item(i)];
            let state = coords.iter().enumerate().find_map(|(k, c)| {
                if c.name == *name {
                    Some(2 * k)
                } else if c.velocity == *name {
                    Some(2 * k + 1)
                } else {
                    None
                }
            });
            let p = self.pos(&path);
            match state {
                Some(s) if out.contains(&s) => {
                    self.error(p, format!("output {name}: measured twice"))
                }
                Some(s) => out.push(s),
                None => {
                    let states = coords
                        .iter()
                        .flat_map(|c| [c.name.as_str(), c.velocity.as_str()]);
                    let hint = resolve::closest(name, states)
                        .map_or(String::new(), |s| format!("; did you mean `{s}`?"));
                    self.error(p, format!("output {name}: unknown state `{name}` (an output is a coordinate or a velocity){hint}"));
                }
            }
        }
        out
    }
}
