//! The geometry/energy form of a model (point masses, extra kinetic energy, gravity) and the
//! `points` section of a model declared by its inertia entries; both list bodies the same way.

use super::ast::{Coordinate, Energy, Expr, Frame, PointMass, PointSection};
use super::Step::{Field, Item};
use super::{schema, Loader, Step};

impl Loader<'_> {
    /// The geometry/energy block; `None` if any part of it is in error.
    pub(super) fn energy(
        &mut self,
        e: &schema::EnergyDecl,
        coords: &[Coordinate],
    ) -> Option<Energy> {
        let at = self.pos(&[Field("energy")]);
        if e.bodies.iter().all(|b| b.mass.is_none()) && e.kinetic.is_none() {
            self.error(
                at,
                "energy: give at least one body with a `mass` or a `kinetic` energy term".into(),
            );
        }
        let before = self.errors.len();
        let bodies = self.bodies(&e.bodies, "energy", "energy body", coords);
        let kinetic = e
            .kinetic
            .as_ref()
            .and_then(|k| self.expr("energy kinetic", k, &[Field("energy"), Field("kinetic")]));
        let gravity = e.gravity.as_ref().and_then(|g| {
            self.static_expr("energy gravity", g, &[Field("energy"), Field("gravity")])
        });
        (self.errors.len() == before).then_some(Energy {
            bodies,
            kinetic,
            gravity,
            pos: at,
        })
    }

    /// The `points` section of a model declared by its inertia entries: its points and the
    /// section (`None` if any part of it is in error).
    pub(super) fn point_section(
        &mut self,
        d: &schema::PointsDecl,
        coords: &[Coordinate],
    ) -> Option<(Vec<PointMass>, PointSection)> {
        let at = self.pos(&[Field("points")]);
        if d.bodies.is_empty() {
            self.error(
                at,
                "points: give at least one point in `bodies` (e.g. `(name: \"payload\", position: (\"x\", \"y\", \"z\"))`)"
                    .into(),
            );
        }
        let before = self.errors.len();
        let points = self.bodies(&d.bodies, "points", "point", coords);
        let kinetic = d
            .kinetic
            .as_ref()
            .and_then(|k| self.expr("points kinetic", k, &[Field("points"), Field("kinetic")]));
        (self.errors.len() == before).then_some((points, PointSection { kinetic, pos: at }))
    }

    /// The bodies listed at `section.bodies`; those in error are left out (and reported).
    fn bodies(
        &mut self,
        decls: &[schema::BodyDecl],
        section: &'static str,
        kind: &str,
        coords: &[Coordinate],
    ) -> Vec<PointMass> {
        let mut bodies = Vec::new();
        let mut names: Vec<&str> = Vec::new();
        for (i, b) in decls.iter().enumerate() {
            let what = format!("{kind} {}", b.name);
            let at = |tail: &[Step<'static>]| {
                let mut p = vec![Field(section), Field("bodies"), Item(i)];
                p.extend_from_slice(tail);
                p
            };
            if names.contains(&b.name.as_str()) {
                let p = self.pos(&at(&[Field("name")]));
                self.error(p, format!("{what}: two {kind}s have this name"));
            } else if b.name.is_empty() {
                let p = self.pos(&at(&[Field("name")]));
                self.error(p, format!("{kind}: the name must not be empty"));
            }
            names.push(&b.name);
            let mass = b
                .mass
                .as_ref()
                .map(|m| self.static_expr(&format!("{what} mass"), m, &at(&[Field("mass")])));
            let comps = [&b.position.0, &b.position.1, &b.position.2];
            let mut position = Vec::new();
            for (k, (src, axis)) in comps.iter().zip(["x", "y", "z"]).enumerate() {
                let path = at(&[Field("position"), Item(k)]);
                position.push(self.static_expr(&format!("{what} position {axis}"), src, &path));
            }
            let frame = match &b.frame {
                schema::FrameDecl::Inertial => Some(Frame::Inertial),
                schema::FrameDecl::RotatingZ(c) => {
                    let path = at(&[Field("frame"), Item(0)]);
                    self.coordinate(&format!("{what} frame"), c, coords, &path)
                        .map(Frame::RotatingZ)
                }
            };
            let [Some(x), Some(y), Some(z)]: [Option<Expr>; 3] = [
                position.first().cloned().flatten(),
                position.get(1).cloned().flatten(),
                position.get(2).cloned().flatten(),
            ] else {
                continue;
            };
            let mass = match mass {
                Some(None) => continue,
                Some(Some(m)) => Some(m),
                None => None,
            };
            if let Some(frame) = frame {
                bodies.push(PointMass {
                    name: b.name.clone(),
                    mass,
                    position: [x, y, z],
                    frame,
                    pos: self.pos(&at(&[Field("name")])),
                });
            }
        }
        bodies
    }
}
