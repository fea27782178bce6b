//! Tests of the front end: expression parser, loader, error positions, and never panicking.
//!
//! Shared helpers and models live here; the tests are grouped by subject below.

mod expressions;
mod models;
mod properties;
mod reference;

use super::ast::{BinOp, Coriolis, Expr, Frame, Gravity, Model, ModelError, Pos, Symbol};
use super::expr::{parse_expr, print, strip, MAX_DEPTH};
use super::load_model;
use super::resolve::Scope;
use std::panic::{catch_unwind, AssertUnwindSafe};

const TOWER: &str = include_str!("../../../../model/tower_crane.ron");
const PAPER: &str = include_str!("../../../tests/fixtures/paper_as_printed.ron");

/// `a b c x y`: parameters; `q`: coordinate 0 with velocity `dq`.
fn scope() -> Scope {
    let mut s = Scope::new();
    for (i, n) in ["a", "b", "c", "x", "y"].iter().enumerate() {
        s.declare(n, Symbol::Param(i)).unwrap();
    }
    s.declare("q", Symbol::Coord(0)).unwrap();
    s.declare("dq", Symbol::Velocity(0)).unwrap();
    s
}

/// Line 1, column = offset + 1.
fn flat(k: usize) -> Pos {
    Pos {
        line: 1,
        col: k + 1,
    }
}

fn parse(src: &str) -> Result<Expr, Vec<(usize, String)>> {
    parse_expr(src, &scope(), &flat)
        .map_err(|es| es.into_iter().map(|e| (e.at, e.message)).collect())
}

/// Fully parenthesised prefix form, independent of the printer under test.
fn sexp(e: &Expr, s: &Scope) -> String {
    match e {
        Expr::Num(v, _) => format!("{v}"),
        Expr::Sym(sym, _) => s.name(*sym).to_string(),
        Expr::Neg(a, _) => format!("(neg {})", sexp(a, s)),
        Expr::Call(f, a, _) => format!("({} {})", f.name(), sexp(a, s)),
        Expr::Bin(op, a, b, _) => {
            let o = match op {
                BinOp::Add => "+",
                BinOp::Sub => "-",
                BinOp::Mul => "*",
                BinOp::Div => "/",
                BinOp::Pow => "^",
            };
            format!("({o} {} {})", sexp(a, s), sexp(b, s))
        }
    }
}

fn tree(src: &str) -> String {
    sexp(
        &parse(src).unwrap_or_else(|e| panic!("{src}: {e:?}")),
        &scope(),
    )
}

/// Evaluates an expression with `sym` giving each symbol's value.
fn eval(e: &Expr, sym: &dyn Fn(Symbol) -> f64) -> f64 {
    match e {
        Expr::Num(v, _) => *v,
        Expr::Sym(s, _) => sym(*s),
        Expr::Neg(a, _) => -eval(a, sym),
        Expr::Call(f, a, _) => f.eval(eval(a, sym)),
        Expr::Bin(op, a, b, _) => {
            let (a, b) = (eval(a, sym), eval(b, sym));
            match op {
                BinOp::Add => a + b,
                BinOp::Sub => a - b,
                BinOp::Mul => a * b,
                BinOp::Div => a / b,
                BinOp::Pow => a.powf(b),
            }
        }
    }
}

fn load(src: &str) -> Result<Model, Vec<ModelError>> {
    load_model("test.ron", src)
}

fn errors(src: &str) -> Vec<ModelError> {
    match load(src) {
        Ok(_) => panic!("accepted:\n{src}"),
        Err(e) => e,
    }
}

fn scope_of(m: &Model) -> Scope {
    let mut s = Scope::new();
    for (i, p) in m.params.iter().enumerate() {
        s.declare(&p.name, Symbol::Param(i)).unwrap();
    }
    for (i, c) in m.coordinates.iter().enumerate() {
        s.declare(&c.name, Symbol::Coord(i)).unwrap();
        s.declare(&c.velocity, Symbol::Velocity(i)).unwrap();
    }
    s
}

/// The smallest valid model, to which the tests below add one mistake each.
const BASE: &str = r#"Crane(
    name: "pendulum",
    parameters: [
        (name: "m", default: 1.0, unit: "kg", doc: "mass"),
        (name: "L", default: 1.0),
        (name: "g", default: 9.81),
    ],
    coordinates: [(name: "th", unit: "rad", range: (-1.0, 1.0)), (name: "x")],
    inputs: [(name: "F", drives: "x", limits: (-10.0, 10.0))],
    outputs: ["th", "dx"],
    inertia: {"m11": "m*L^2", "m(2,2)": "m", "m12": "m*L*cos(th)"},
    potential: "-m*g*L*cos(th)",
    dissipation: {"x": "0.1*dx"},
)"#;

/// `BASE` with `from` replaced by `to`.
fn with(from: &str, to: &str) -> String {
    assert!(BASE.contains(from), "{from}");
    BASE.replacen(from, to, 1)
}

/// The single error of a modified `BASE`, as `line:col: message`.
fn single(from: &str, to: &str) -> String {
    let errs = errors(&with(from, to));
    let all: Vec<String> = errs
        .iter()
        .map(|e| format!("{}:{}: {}", e.pos.line, e.pos.col, e.message))
        .collect();
    all.join("\n")
}

const GEOMETRY: &str = r#"Crane(
    name: "tower_crane_geometry",
    parameters: [(name: "M", default: 2.0), (name: "m", default: 1.0), (name: "L", default: 1.0),
                 (name: "J", default: 5.0), (name: "g", default: 9.81)],
    coordinates: [(name: "phi"), (name: "eta"), (name: "delta1"), (name: "delta2")],
    energy: (
        bodies: [
            (name: "trolley", mass: "M", position: ("eta", "0", "0"), frame: RotatingZ("phi")),
            (name: "payload", mass: "m", frame: RotatingZ("phi"), position: (
                "eta + L*sin(delta1)*cos(delta2)", "L*sin(delta2)", "-L*cos(delta1)*cos(delta2)")),
            (name: "hook", mass: "0", position: ("0", "0", "1")),
        ],
        kinetic: "J*dphi^2/2",
        gravity: "g",
    ),
)"#;
