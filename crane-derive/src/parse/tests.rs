//! Tests of the front end: expression parser, loader, error positions, and never panicking.

use super::ast::{BinOp, Coriolis, Expr, Frame, Gravity, Model, ModelError, Pos, Symbol};
use super::expr::{parse_expr, print, strip, MAX_DEPTH};
use super::load_model;
use super::resolve::Scope;
use std::panic::{catch_unwind, AssertUnwindSafe};

const TOWER: &str = include_str!("../../../model/tower_crane.ron");
const PAPER: &str = include_str!("../../tests/fixtures/paper_as_printed.ron");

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

#[test]
fn precedence_and_associativity() {
    let cases = [
        ("1+2*3", "(+ 1 (* 2 3))"),
        ("1*2+3", "(+ (* 1 2) 3)"),
        ("a-b-c", "(- (- a b) c)"),
        ("a-b+c", "(+ (- a b) c)"),
        ("a/b/c", "(/ (/ a b) c)"),
        ("a/b*c", "(* (/ a b) c)"),
        ("2^3^2", "(^ 2 (^ 3 2))"),
        ("-x^2", "(neg (^ x 2))"),
        ("-2^2", "(neg (^ 2 2))"),
        ("x^-2", "(^ x (neg 2))"),
        ("x^-y^2", "(^ x (neg (^ y 2)))"),
        ("-a*b", "(* (neg a) b)"),
        ("a*-b", "(* a (neg b))"),
        ("a - -b", "(- a (neg b))"),
        ("--a", "(neg (neg a))"),
        ("a^b*c", "(* (^ a b) c)"),
        ("c*a^b", "(* c (^ a b))"),
        ("(a+b)*c", "(* (+ a b) c)"),
        ("(a+b)^2", "(^ (+ a b) 2)"),
        ("sin(q)^2", "(^ (sin q) 2)"),
        ("-sin(q)", "(neg (sin q))"),
        ("sqrt(abs(x - 1))", "(sqrt (abs (- x 1)))"),
        ("exp(ln(tan(cos(q))))", "(exp (ln (tan (cos q))))"),
        ("2*dq", "(* 2 dq)"),
        (" a\t+\nb ", "(+ a b)"),
    ];
    for (src, want) in cases {
        assert_eq!(tree(src), want, "{src}");
    }
}

#[test]
fn values_follow_math_conventions() {
    let v = |src: &str| eval(&parse(src).unwrap(), &|_| 3.0);
    assert_eq!(v("2^3^2"), 512.0);
    assert_eq!(v("-2^2"), -4.0);
    assert_eq!(v("2^-1"), 0.5);
    assert_eq!(v("8/4/2"), 1.0);
    assert_eq!(v("1 - 2 - 3"), -4.0);
    assert_eq!(v("pi"), std::f64::consts::PI);
    assert_eq!(v("2*pi"), 2.0 * std::f64::consts::PI);
    assert_eq!(v("a*x^2"), 27.0);
}

#[test]
fn number_formats() {
    for (src, want) in [
        ("1", 1.0),
        ("1.5", 1.5),
        ("1e-3", 1e-3),
        ("2.5E+4", 2.5e4),
        ("6.02e23", 6.02e23),
        ("0.000", 0.0),
        ("007", 7.0),
    ] {
        match parse(src).unwrap() {
            Expr::Num(v, p) => {
                assert_eq!(v, want, "{src}");
                assert_eq!(p, flat(0));
            }
            e => panic!("{src}: {e:?}"),
        }
    }
}

#[test]
fn node_positions() {
    let e = parse("a + sin(-q)").unwrap();
    let Expr::Bin(BinOp::Add, a, call, p) = e else {
        panic!()
    };
    assert_eq!((p, a.pos(), call.pos()), (flat(0), flat(0), flat(4)));
    let Expr::Call(_, neg, _) = *call else {
        panic!()
    };
    assert_eq!(neg.pos(), flat(8));
    let Expr::Neg(q, _) = *neg else { panic!() };
    assert_eq!(q.pos(), flat(9));
}

/// Each error kind, with the offset of the offending token.
#[test]
fn expression_errors_are_located() {
    let cases: [(&str, usize, &str); 16] = [
        ("dleta1 + 1", 0, "unknown identifier `dleta1`"),
        ("a + xx", 4, "did you mean `x`?"),
        ("a + zzzzzz", 4, "(declared: a, b, c, x, y, q, dq)"),
        ("sin(a, b)", 0, "`sin` takes 1 argument, got 2"),
        ("2*cos()", 2, "`cos` takes 1 argument, got 0"),
        ("sine(a)", 0, "unknown function `sine`; did you mean `sin`?"),
        ("max(a)", 0, "unknown function `max` (known: sin, cos"),
        ("a(b)", 0, "`a` is a parameter, not a function"),
        ("a + sin", 4, "`sin` is a function"),
        (
            "a +",
            3,
            "expected a number, a name, `-` or `(`, found the end of the expression",
        ),
        ("a * )", 4, "found `)`"),
        ("(a + b", 6, "expected `)` to close the `(` at 1:1"),
        ("a b", 2, "no implicit multiplication"),
        ("a)", 1, "has no matching `(`"),
        ("a ** 2", 2, "write powers with `^`"),
        ("", 0, "found the end of the expression"),
    ];
    for (src, at, msg) in cases {
        let errs = parse(src).unwrap_err();
        assert_eq!(errs.len(), 1, "{src}: {errs:?}");
        let (got_at, got_msg) = &errs[0];
        assert_eq!(*got_at, at, "{src}: {got_msg}");
        assert!(got_msg.contains(msg), "{src}: {got_msg}");
    }
}

#[test]
fn every_unknown_identifier_is_reported() {
    let errs = parse("foo + a*bar - baz^2").unwrap_err();
    let at: Vec<usize> = errs.iter().map(|e| e.0).collect();
    assert_eq!(at, [0, 8, 14]);
}

#[test]
fn deep_nesting_is_an_error_not_a_stack_overflow() {
    let n = 100_000;
    let inputs = [
        format!("{}1{}", "(".repeat(n), ")".repeat(n)),
        format!("{}1", "-".repeat(n)),
        format!("{}1", "1+".repeat(n)),
        format!("{}2", "2^".repeat(n)),
        format!("{}1{}", "sin(".repeat(n), ")".repeat(n)),
        format!("{}1{}", "(".repeat(n), ")".repeat(n - 1)),
    ];
    for src in &inputs {
        let errs = parse(src).unwrap_err();
        assert!(errs[0].1.contains("nested too deeply"), "{}", errs[0].1);
    }
    // Just inside the bound is fine.
    let ok = format!("{}1", "1+".repeat(MAX_DEPTH - 1));
    assert!(parse(&ok).is_ok());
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

/// One reference case (JSON objects are RON maps, so ron reads the file; values stay generic).
struct Case {
    params: std::collections::BTreeMap<String, f64>,
    x: Vec<f64>,
    m: Vec<Vec<f64>>,
    cqd: Vec<f64>,
    g: Vec<f64>,
    d: Vec<f64>,
}

fn reference_cases() -> Vec<Case> {
    use std::collections::BTreeMap;
    let json = include_str!("../../../tests/data/tower_crane_cases.json");
    let top: BTreeMap<String, ron::Value> = ron::from_str(json).unwrap();
    let cases: Vec<BTreeMap<String, ron::Value>> = top["cases"].clone().into_rust().unwrap();
    fn get<T: serde::de::DeserializeOwned>(c: &BTreeMap<String, ron::Value>, k: &str) -> T {
        c[k].clone().into_rust().unwrap()
    }
    cases
        .iter()
        .map(|c| Case {
            params: get(c, "params"),
            x: get(c, "x"),
            m: get(c, "M"),
            cqd: get(c, "Cqd"),
            g: get(c, "G"),
            d: get(c, "d"),
        })
        .collect()
}

/// Worst relative errors of the evaluated `[M, C q', G, d]` of a loaded tower crane over the
/// 250 reference cases (each vector or matrix row scaled by its largest reference entry).
fn reference_errors(model: &Model) -> [f64; 4] {
    let cases = reference_cases();
    assert_eq!(cases.len(), 250);
    let Coriolis::Explicit(c) = &model.coriolis else {
        panic!("coriolis")
    };
    let Gravity::Explicit(g) = &model.gravity else {
        panic!("gravity")
    };
    let rel = |got: &[f64], want: &[f64]| {
        let scale = want.iter().fold(1e-300_f64, |s, v| s.max(v.abs()));
        got.iter()
            .zip(want)
            .map(|(a, b)| (a - b).abs() / scale)
            .fold(0.0, f64::max)
    };
    let mut worst = [0.0_f64; 4];
    for case in &cases {
        let sym = |s: Symbol| match s {
            Symbol::Param(i) => case.params[&model.params[i].name],
            Symbol::Coord(i) => case.x[2 * i],
            Symbol::Velocity(i) => case.x[2 * i + 1],
        };
        let mut m = [[0.0; 4]; 4];
        for e in &model.inertia {
            assert!(e.row <= e.col);
            m[e.row][e.col] = eval(&e.expr, &sym);
            m[e.col][e.row] = m[e.row][e.col];
        }
        let mut cqd = [0.0; 4];
        for e in c {
            cqd[e.row] += eval(&e.expr, &sym) * case.x[2 * e.col + 1];
        }
        let mut grav = [0.0; 4];
        for e in g {
            grav[e.row] = eval(&e.expr, &sym);
        }
        let d: Vec<f64> = model
            .dissipation
            .iter()
            .map(|e| eval(e.as_ref().unwrap(), &sym))
            .collect();
        for (row, want) in m.iter().zip(&case.m) {
            worst[0] = worst[0].max(rel(row, want));
        }
        worst[1] = worst[1].max(rel(&cqd, &case.cqd));
        worst[2] = worst[2].max(rel(&grav, &case.g));
        worst[3] = worst[3].max(rel(&d, &case.d));
    }
    worst
}

/// The loaded tower crane, evaluated, reproduces M, C q', G and d of all 250 reference cases.
#[test]
fn tower_crane_matches_reference_data() {
    let model = load_model("model/tower_crane.ron", TOWER).unwrap_or_else(|e| panic!("{e:?}"));
    let worst = reference_errors(&model);
    assert!(
        worst.iter().all(|w| *w < 1e-12),
        "worst relative errors {worst:?}"
    );
}

/// Negative control: the paper as printed is wrong in M, C q' and G (not in d).
#[test]
fn paper_as_printed_disagrees_with_reference_data() {
    let model = load_model("paper_as_printed.ron", PAPER).unwrap();
    let [m, cqd, g, d] = reference_errors(&model);
    assert!(m > 0.1 && cqd > 0.1 && g > 0.1, "{m:e} {cqd:e} {g:e}");
    assert!(d < 1e-12);
}

#[test]
fn tower_crane_declarations() {
    let m = load_model("model/tower_crane.ron", TOWER).unwrap();
    let names = |v: Vec<&str>| v.join(" ");
    assert_eq!(m.name, "tower_crane");
    assert_eq!(
        names(m.params.iter().map(|p| p.name.as_str()).collect()),
        "M m L J g w1 w2 w3 w4"
    );
    let defaults: Vec<f64> = m.params.iter().map(|p| p.default).collect();
    assert_eq!(defaults, [2.0, 1.0, 1.0, 5.0, 9.81, 0.5, 0.5, 0.1, 0.1]);
    assert_eq!(
        names(m.coordinates.iter().map(|c| c.velocity.as_str()).collect()),
        "dphi deta ddelta1 ddelta2"
    );
    assert_eq!(m.coordinates[1].range, (0.2, 3.0));
    assert_eq!(m.coordinates[2].range, (-1.2, 1.2));
    assert_eq!(
        m.inputs.iter().map(|i| i.drives).collect::<Vec<_>>(),
        [0, 1]
    );
    assert_eq!(m.outputs, [0, 2, 4, 6]);
    let labels: Vec<&str> = m.inertia.iter().map(|e| e.label.as_str()).collect();
    assert_eq!(
        labels,
        ["m11", "m12", "m13", "m14", "m22", "m23", "m24", "m33", "m44"]
    );
    assert!(m.potential.is_some() && m.energy.is_none());
    assert_eq!(m.checks, super::ast::Checks::default());
    // Entry positions: the first character of the expression string.
    let m33 = m.inertia.iter().find(|e| e.label == "m33").unwrap();
    let line = TOWER.lines().position(|l| l.contains("\"m33\":")).unwrap() + 1;
    let col = TOWER
        .lines()
        .nth(line - 1)
        .unwrap()
        .find("m*L^2*cos(delta2)^2")
        .unwrap()
        + 1;
    assert_eq!(m33.pos, Pos { line, col });
    assert_eq!(m33.expr.pos(), m33.pos);
    assert_eq!(m.params[0].pos, Pos { line: 15, col: 17 });
}

#[test]
fn paper_as_printed_parses_with_merged_triangles() {
    let m = load_model("paper_as_printed.ron", PAPER).unwrap_or_else(|e| panic!("{e:?}"));
    let labels: Vec<&str> = m.inertia.iter().map(|e| e.label.as_str()).collect();
    assert_eq!(
        labels,
        ["m11", "m12", "m13", "m14", "m22", "m23", "m24", "m33", "m34", "m44"]
    );
    let Coriolis::Explicit(c) = &m.coriolis else {
        panic!()
    };
    assert_eq!(c.len(), 16);
    let Gravity::Explicit(g) = &m.gravity else {
        panic!()
    };
    let g3 = g.iter().find(|e| e.label == "G3").unwrap();
    assert_eq!(
        sexp(&g3.expr, &scope_of(&m)),
        "(* (* (* (* g m) L) (sin delta1)) (sin delta2))"
    );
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

/// The front-end fixtures: each is rejected with one error at a hand-checked position.
#[test]
fn fixtures_are_rejected_at_the_right_place() {
    let cases = [
        (include_str!("../../tests/fixtures/unknown_identifier.ron"), 22, 26, "gravity G1: unknown identifier `dleta1`; did you mean `delta1`?"),
        (include_str!("../../tests/fixtures/syntax_error.ron"), 16, 40, "inertia m11: expected a number, a name, `-` or `(`, found `)`"),
        (include_str!("../../tests/fixtures/wrong_arity.ron"), 16, 23, "inertia m11: `cos` takes 1 argument, got 2"),
        (include_str!("../../tests/fixtures/inertia_both_triangles.ron"), 18, 10, "inertia m21: M is symmetric, but m12 (at 17:17) is `m*L*sin(delta1)` and m21 is `m*L*sin(delta2)`"),
        (include_str!("../../tests/fixtures/ron_syntax_error.ron"), 8, 34, "invalid model file: "),
    ];
    for (src, line, col, msg) in cases {
        let errs = errors(src);
        assert_eq!(errs.len(), 1, "{errs:?}");
        assert_eq!(errs[0].pos, Pos { line, col }, "{}", errs[0]);
        assert!(errs[0].message.starts_with(msg), "{}", errs[0]);
        assert_eq!(errs[0].path, "test.ron");
    }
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

#[test]
fn base_model_loads_with_defaults() {
    let m = load(BASE).unwrap_or_else(|e| panic!("{e:?}"));
    assert_eq!(m.coordinates[1].range, (-1.0, 1.0));
    assert_eq!(m.inputs[0].drives, 1);
    assert_eq!(m.inputs[0].limits, Some((-10.0, 10.0)));
    assert_eq!(m.outputs, [0, 3]);
    assert_eq!(m.gravity, Gravity::FromPotential);
    assert_eq!(m.coriolis, Coriolis::Derive);
    assert!(m.dissipation[0].is_none() && m.dissipation[1].is_some());
    let keys: Vec<(usize, usize)> = m.inertia.iter().map(|e| (e.row, e.col)).collect();
    assert_eq!(keys, [(0, 0), (0, 1), (1, 1)]);
}

#[test]
fn declaration_errors() {
    // Expected positions were read off the modified text (first character of the offending
    // string or value).
    let g = "(name: \"g\", default: 9.81),";
    let cases = [
        ((g, "(name: \"g\", default: 9.81), (name: \"m\", default: 3.0),"), "6:45: parameter m: `m` is already declared as a parameter"),
        ((g, "(name: \"g\", default: 9.81), (name: \"dth\", default: 3.0),"), "8:27: coordinate th: its velocity is named `dth`, which is already the parameter `dth`; rename one of them"),
        ((g, "(name: \"g\", default: 9.81), (name: \"sin\", default: 3.0),"), "6:45: parameter sin: `sin` is reserved and cannot be declared"),
        ((g, "(name: \"g\", default: 9.81), (name: \"pi\", default: 3.0),"), "6:45: parameter pi: `pi` is reserved and cannot be declared"),
        ((g, "(name: \"g\", default: 9.81), (name: \"2L\", default: 3.0),"), "6:45: parameter 2L: `2L` is not a valid name (letters, digits and `_`, not starting with a digit)"),
        (("(name: \"x\")", "(name: \"x\"), (name: \"m\")"), "8:87: coordinate m: `m` is already declared as a parameter"),
        (("(name: \"x\")", "(name: \"x\"), (name: \"th\")"), "8:87: coordinate th: `th` is already declared as a coordinate"),
        (("default: 9.81", "default: NaN"), "6:30: parameter g: default must be a finite number, got NaN"),
        (("default: 9.81", "default: inf"), "6:30: parameter g: default must be a finite number, got inf"),
        (("range: (-1.0, 1.0)", "range: (1.0, 1.0)"), "8:52: coordinate th range: lower bound 1 must be below upper bound 1"),
        (("range: (-1.0, 1.0)", "range: (NaN, 1.0)"), "8:52: coordinate th range: bounds must be finite numbers, got (NaN, 1)"),
        (("limits: (-10.0, 10.0)", "limits: (10.0, -10.0)"), "9:47: input F limits: lower bound 10 must be below upper bound -10"),
        (("drives: \"x\"", "drives: \"xx\""), "9:35: input F: unknown coordinate `xx`; did you mean `x`?"),
        (("(name: \"F\",", "(name: \"L\","), "9:22: input L: `L` is already declared as a parameter"),
        (("(name: \"F\", drives: \"x\"", "(name: \"F\", drives: \"x\"), (name: \"F2\", drives: \"x\""), "9:62: input F2: coordinate `x` is already driven by input `F`"),
        (("[\"th\", \"dx\"]", "[\"th\", \"dth\", \"th\"]"), "10:29: output th: measured twice"),
        (("[\"th\", \"dx\"]", "[\"tth\"]"), "10:16: output tth: unknown state `tth` (an output is a coordinate or a velocity); did you mean `th`?"),
        (("\"m11\"", "\"m31\""), "11:16: inertia m31: indices are 1-based and at most 2 (the number of coordinates)"),
        (("\"m11\"", "\"M11\""), "11:16: inertia: key `M11` is not of the form `m23` or `m(2,3)`"),
        (("\"m*L^2\"", "\"m*L^2*dth\""), "11:29: inertia m11: depends on the velocity `dth`, but may only depend on parameters and coordinates"),
        (("\"m12\"", "\"m22\""), "11:47: inertia m22: given twice (first at 11:42)"),
        (("{\"x\": \"0.1*dx\"}", "{\"x\": \"0.1*dx\", \"x\": \"dx\"}"), "13:35: dissipation x: given twice"),
        (("potential: \"-m*g*L*cos(th)\",", "gravity: FromPotential,"), "12:14: gravity: `FromPotential` needs a `potential` (e.g. `potential: \"-m*g*L*cos(delta1)\"`)"),
        (("potential: \"-m*g*L*cos(th)\",", "checks: (samples: 0),"), "12:23: checks: `samples` must be at least 1 (switch a check off with `false` instead)"),
    ];
    let wrong: Vec<String> = cases
        .iter()
        .filter(|((from, to), want)| single(from, to) != *want)
        .map(|((from, to), want)| {
            format!("{from} -> {to}:\n got  {}\n want {want}", single(from, to))
        })
        .collect();
    assert!(wrong.is_empty(), "{}", wrong.join("\n"));
}

#[test]
fn many_errors_are_collected() {
    let src = with("\"m*L^2\"", "\"m*LL^2 + sin(th, th)\"")
        .replace("drives: \"x\"", "drives: \"y\"")
        .replace("-m*g*L*cos(th)", "-m*g*L*cos(thh)");
    let errs = errors(&src);
    let msgs: Vec<String> = errs.iter().map(|e| e.to_string()).collect();
    assert_eq!(errs.len(), 4, "{msgs:#?}");
    assert!(
        msgs[0].starts_with("test.ron:9:35: input F: unknown coordinate `y`"),
        "{msgs:?}"
    );
    assert!(
        msgs[1]
            .starts_with("test.ron:11:25: inertia m11: unknown identifier `LL`; did you mean `L`?"),
        "{msgs:?}"
    );
    assert!(
        msgs[2].starts_with("test.ron:11:32: inertia m11: `sin` takes 1 argument, got 2")
            && msgs[3].starts_with(
                "test.ron:12:28: potential: unknown identifier `thh`; did you mean `th`?"
            ),
        "{msgs:?}"
    );
}

#[test]
fn escapes_in_strings_keep_columns_right() {
    // `\u{61}` is `a`, six characters in the file for one in the expression.
    let errs = errors(&with("\"m*L^2\"", "\"\\u{6d}*Lx^2\""));
    assert_eq!(errs[0].pos, Pos { line: 11, col: 30 }, "{}", errs[0]);
    let errs = errors(&with("\"m*L^2\"", "r#\"m*Lx^2\"#"));
    assert_eq!(errs[0].pos, Pos { line: 11, col: 27 }, "{}", errs[0]);
}

#[test]
fn explicit_entries_and_checks() {
    let src = with(
        "potential: \"-m*g*L*cos(th)\",",
        r#"coriolis: Explicit({"c12": "-m*L*sin(th)*dth", "c(2, 1)": "0"}),
    gravity: Explicit({"G1": "m*g*L*sin(th)"}),
    checks: (skew_symmetry: false, samples: 10),"#,
    );
    let m = load(&src).unwrap_or_else(|e| panic!("{e:?}"));
    let Coriolis::Explicit(c) = &m.coriolis else {
        panic!()
    };
    assert_eq!(
        c.iter().map(|e| (e.row, e.col)).collect::<Vec<_>>(),
        [(0, 1), (1, 0)]
    );
    let Gravity::Explicit(g) = &m.gravity else {
        panic!()
    };
    assert_eq!((g.len(), g[0].row, g[0].label.as_str()), (1, 0, "G1"));
    assert!(!m.checks.skew_symmetry && m.checks.christoffel && m.checks.potential_gradient);
    assert_eq!(m.checks.samples, 10);
    assert!(m.potential.is_none());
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

#[test]
fn geometry_form_loads() {
    let m = load(GEOMETRY).unwrap_or_else(|e| panic!("{e:?}"));
    let e = m.energy.as_ref().unwrap();
    assert_eq!(e.bodies.len(), 3);
    assert_eq!(e.bodies[1].frame, Frame::RotatingZ(0));
    assert_eq!(e.bodies[2].frame, Frame::Inertial);
    assert_eq!(
        sexp(&e.bodies[1].position[2], &scope_of(&m)),
        "(* (* (neg L) (cos delta1)) (cos delta2))"
    );
    assert!(e.kinetic.is_some() && e.gravity.is_some());
    assert!(m.inertia.is_empty());
    assert_eq!(
        (&m.coriolis, &m.gravity),
        (&Coriolis::Derive, &Gravity::FromPotential)
    );
    assert_eq!(e.bodies[1].pos, Pos { line: 9, col: 21 });
}

#[test]
fn geometry_form_errors() {
    let both = GEOMETRY.replace("energy: (", "inertia: {\"m11\": \"J\"},\n    energy: (");
    let errs = errors(&both);
    assert_eq!(errs.len(), 1);
    assert!(
        errs[0]
            .message
            .starts_with("inertia: give either `inertia` entries or an `energy` block"),
        "{}",
        errs[0]
    );
    let both = GEOMETRY.replace(
        "energy: (",
        "coriolis: Explicit({}),\n    gravity: Explicit({}),\n    energy: (",
    );
    let errs = errors(&both);
    assert_eq!(errs.len(), 2, "{errs:?}");
    assert!(errs[0]
        .message
        .starts_with("coriolis: explicit entries cannot be combined"));
    assert!(errs[1]
        .message
        .starts_with("gravity: explicit entries cannot be combined"));
    let bad = GEOMETRY
        .replace(
            "RotatingZ(\"phi\"), position",
            "RotatingZ(\"ph\"), position",
        )
        .replace("\"L*sin(delta2)\"", "\"L*sin(ddelta2)\"");
    let msgs: Vec<String> = errors(&bad).iter().map(|e| e.to_string()).collect();
    assert_eq!(msgs, [
        "test.ron:9:60: energy body payload frame: unknown coordinate `ph`; did you mean `phi`?",
        "test.ron:10:59: energy body payload position y: depends on the velocity `ddelta2`, but may only depend on parameters and coordinates",
    ]);
    let empty = GEOMETRY.replace("energy: (", "energy: (bodies: []),\n    dummy: (");
    assert!(
        errors(&empty)[0].message.contains("unexpected field")
            || errors(&empty)[0].message.contains("dummy"),
        "{:?}",
        errors(&empty)
    );
}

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
        1 => Expr::Call(*rng.pick(&super::ast::Func::ALL), sub(rng), z),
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

#[test]
fn ron_level_messages() {
    let m = load(
        &BASE
            .replace("default: 9.81", "default: 9")
            .replace("(-1.0, 1.0)", "(-1, 1)"),
    )
    .unwrap();
    assert_eq!(
        (m.params[2].default, m.coordinates[0].range),
        (9.0, (-1.0, 1.0))
    );
    // Named struct syntax is accepted, with the names quoted in messages.
    assert!(load(&BASE.replace("(name: \"m\",", "Parameter(name: \"m\",")).is_ok());
    let one = |src: String| {
        let errs = errors(&src);
        assert_eq!(errs.len(), 1, "{errs:?}");
        errs[0].to_string()
    };
    assert_eq!(
        one(BASE.replace("potential:", "potentail:")),
        "test.ron:12:5: unknown field `potentail` in `Crane`; did you mean `potential`?"
    );
    assert_eq!(
        one(BASE.replace("potential: \"-m*g*L*cos(th)\",", "coriolis: Derived,")),
        "test.ron:12:15: unknown variant `Derived` in `Coriolis`; did you mean `Derive`?"
    );
    assert_eq!(
        one(BASE.replace("(name: \"x\")", "(name: \"x\", unti: \"m\")")),
        "test.ron:8:78: unknown field `unti` in `Coordinate`; did you mean `unit`?"
    );
    assert!(one(BASE.replace("    name: \"pendulum\",\n", ""))
        .starts_with("test.ron:13:1: invalid model file: Unexpected missing field `name`"));
    assert!(one(String::new()).starts_with("test.ron:1:1: invalid model file: "));
    assert_eq!(
        one("Crane(name: \"x\", coordinates: [], inertia: {})".into()),
        "test.ron:1:31: coordinates: declare at least one generalized coordinate"
    );
    // Columns count characters, not bytes, also in ron's own errors.
    assert_eq!(
        one(
            "Crane(doc: \"é\", name: \"x\", coordinates: [(name: \"q\")], inertia: {}, x: 1)"
                .into()
        ),
        "test.ron:1:69: unknown field `x` in `Crane`; expected one of `name`, `doc`, `parameters`, `coordinates`, `inputs`, `outputs`, `inertia`, `coriolis`, `gravity`, `potential`, `dissipation`, `energy`, `checks`"
    );
}

/// The complete examples of `model/README.md` load (the `checks:` snippet is not a model).
#[test]
fn readme_examples_load() {
    let readme = include_str!("../../../model/README.md");
    let blocks: Vec<&str> = readme
        .split("```ron\n")
        .skip(1)
        .filter_map(|b| b.split("```").next())
        .filter(|b| b.starts_with("Crane("))
        .collect();
    assert_eq!(blocks.len(), 2);
    for b in blocks {
        let m = load_model("README.md", b).unwrap_or_else(|e| panic!("{e:?}\n{b}"));
        assert!(m.energy.is_some() || !m.inertia.is_empty());
    }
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
