//! Where to point a message about an entry.

use crate::parse::ast::{Coriolis, Entry, Gravity, Model, ModelError, Pos};

/// How a matrix's entries are declared.
#[derive(Clone, Copy, PartialEq, Eq)]
pub enum Shape {
    /// Every entry on its own: `(row, col)` is found at `(row, col)` only.
    General,
    /// One triangle of a symmetric matrix: `(row, col)` may be declared as `(col, row)`.
    Symmetric,
}

/// The entry at `(row, col)` of `entries`, of a matrix of the given shape.
pub fn entry(entries: &[Entry], row: usize, col: usize, shape: Shape) -> Option<&Entry> {
    entries.iter().find(|e| {
        (e.row, e.col) == (row, col) || (shape == Shape::Symmetric && (e.col, e.row) == (row, col))
    })
}

/// Inertia entries (empty for geometry-declared models).
pub fn inertia(model: &Model) -> &[Entry] {
    &model.inertia
}

/// Explicit Coriolis entries.
pub fn coriolis(model: &Model) -> &[Entry] {
    match &model.coriolis {
        Coriolis::Explicit(e) => e,
        Coriolis::Derive => &[],
    }
}

/// Explicit gravity entries.
pub fn gravity(model: &Model) -> &[Entry] {
    match &model.gravity {
        Gravity::Explicit(e) => e,
        Gravity::FromPotential => &[],
    }
}

/// A position to fall back on: the energy declaration, else the first inertia entry, else
/// the first coordinate.
pub fn fallback(model: &Model) -> Pos {
    if let Some(e) = &model.energy {
        return e.pos;
    }
    model
        .inertia
        .first()
        .map(|e| e.pos)
        .or_else(|| model.coordinates.first().map(|c| c.pos))
        .unwrap_or(Pos { line: 1, col: 1 })
}

/// `m34` for 0-based `(2, 3)`, with the smaller index first as entries are stored.
pub fn inertia_label(i: usize, j: usize) -> String {
    format!("m{}{}", i.min(j) + 1, i.max(j) + 1)
}

/// The first coordinate's declaration: where messages about the model as a whole point.
pub fn first_coordinate(model: &Model) -> Pos {
    model
        .coordinates
        .first()
        .map_or(Pos { line: 1, col: 1 }, |c| c.pos)
}

/// An error at `pos` of the model file.
pub fn error(model: &Model, pos: Pos, message: String) -> ModelError {
    ModelError {
        path: model.path.clone(),
        pos,
        message,
    }
}
