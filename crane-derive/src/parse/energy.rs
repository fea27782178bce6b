//! The geometry/energy form of a model: point masses, extra kinetic energy, gravity.

use super::ast::{Coordinate, Energy, Expr, Frame, PointMass};
use super::Step::{Field, Item};
use super::{schema, Loader};

impl Loader<'_> {
    /// The geometry/energy block; `None` if any part of it is in error.
    pub(super) fn energy(
        &mut self,
        e: &schema::EnergyDecl,
        coords: &[Coordinate],
    ) -> Option<Energy> {
        let at = self.pos(&[Field("energy")]);
        if e.bodies.is_empty() && e.kinetic.is_none() {
            self.error(
                at,
                "energy: give at least one body or a `kinetic` energy term".into(),
            );
        }
        let mut bodies = Vec::new();
        let before = self.errors.len();
        for (i, b) in e.bodies.iter().enumerate() {
            let what = format!("energy body {}", b.name);
            let bp = |f: &'static str| [Field("energy"), Field("bodies"), Item(i), Field(f)];
            if bodies.iter().any(|o: &PointMass| o.name == b.name) {
                let p = self.pos(&bp("name"));
                self.error(p, format!("{what}: two bodies have this name"));
            }
            let mass = self.static_expr(&format!("{what} mass"), &b.mass, &bp("mass"));
            let comps = [&b.position.0, &b.position.1, &b.position.2];
            let mut position = Vec::new();
            for (k, (src, axis)) in comps.iter().zip(["x", "y", "z"]).enumerate() {
                let path = [
                    Field("energy"),
                    Field("bodies"),
                    Item(i),
                    Field("position"),
                    Item(k),
                ];
                position.push(self.static_expr(&format!("{what} position {axis}"), src, &path));
            }
            let frame = match &b.frame {
                schema::FrameDecl::Inertial => Some(Frame::Inertial),
                schema::FrameDecl::RotatingZ(c) => {
                    let path = [
                        Field("energy"),
                        Field("bodies"),
                        Item(i),
                        Field("frame"),
                        Item(0),
                    ];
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
            if let (Some(mass), Some(frame)) = (mass, frame) {
                bodies.push(PointMass {
                    name: b.name.clone(),
                    mass,
                    position: [x, y, z],
                    frame,
                    pos: self.pos(&bp("name")),
                });
            }
        }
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
}
