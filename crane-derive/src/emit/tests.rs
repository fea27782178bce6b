use super::body::element;
use super::function::{render, Body, Guard, Output, Scalar, Write};
use super::*;
use crate::generate::generate;

/// A rendered body as formatted text, whitespace runs (line breaks included) made single
/// spaces and the trailing comma of a broken struct literal dropped, so that an expression
/// reads the same wherever the formatter breaks it.
fn body_text(body: TokenStream) -> String {
    let text = pretty(&quote!(fn f() { #body }));
    let inner = text
        .trim()
        .strip_prefix("fn f() {")
        .unwrap()
        .strip_suffix('}')
        .unwrap();
    inner
        .split_whitespace()
        .collect::<Vec<_>>()
        .join(" ")
        .replace(", }", " }")
}

const TOWER: &str = include_str!("../../../model/tower_crane.ron");

fn tower() -> Emitted {
    generate(
        "TowerCrane",
        "model/tower_crane.ron",
        "/abs/model/tower_crane.ron",
        TOWER,
    )
    .expect("the tower crane generates")
}

#[test]
fn emitted_code_is_valid_rust_items() {
    let e = tower();
    std::fs::write(
        std::env::temp_dir().join("crane_tower_generated.rs"),
        &e.code,
    )
    .unwrap();
    syn::parse_file(&e.code).expect("code parses");
    syn::parse_file(&e.info).expect("info parses");
    eprintln!("generated lines: {}", e.lines);
}

#[test]
fn emitted_code_is_straight_line_and_checked() {
    let e = tower();
    for banned in [
        "for ", "while ", "loop ", "unwrap", "expect(", "panic!", "Vec::new", "vec![",
    ] {
        let hits: Vec<&str> = e
            .code
            .lines()
            .map(str::trim_start)
            .filter(|l| l.starts_with(banned) || (banned.len() > 5 && l.contains(banned)))
            .collect();
        assert!(hits.is_empty(), "`{banned}` in generated code: {hits:?}");
    }
    assert!(
        e.code.contains("::crane_runtime::math::sin_cos("),
        "sin and cos of one angle are not fused"
    );
    assert!(e.code.contains("SingularInertia"));
    assert!(e.code.contains("DynamicsError::NonFiniteInput"));
    assert!(e.code.contains("DynamicsError::NonFiniteOutput"));
    // M is factored, never inverted: the linearization has one division per pivot at most.
    let lin = e
        .code
        .split("fn core_linearize(")
        .nth(1)
        .unwrap()
        .split("\n    }\n")
        .next()
        .unwrap();
    let divisions = lin.matches(" / ").count();
    assert!(divisions <= 4, "{divisions} divisions in the linearization");
    assert!(
        lin.contains("SingularInertia"),
        "not the body of the linearization"
    );
}

/// The emitted code needs `core` only: no `std`, no allocation, no formatting, and every
/// elementary function goes through `::crane_runtime::math`.
#[test]
fn emitted_code_builds_without_std() {
    let e = tower();
    for banned in [
        "std::",
        "Vec<",
        "Vec::",
        "String",
        "format!",
        "vec!",
        "to_string",
        "Box<",
        ".sin()",
        ".cos()",
        ".sqrt()",
        ".powi(",
        ".sin_cos()",
    ] {
        // The generic path calls `Real` methods on `T`; only the f64 code is checked here.
        let f64_code = e
            .code
            .split("impl ::crane_runtime::model::GenericLagrangian")
            .next();
        assert!(
            !f64_code.unwrap().contains(banned),
            "`{banned}` in the generated f64 code"
        );
    }
    assert!(e.code.contains("::crane_runtime::math::sin_cos("));
    let info = e.info.split("generated: ").next().unwrap();
    for banned in ["std::", "vec!", "Vec<", "String"] {
        assert!(!info.contains(banned), "`{banned}` in the info static");
    }
}

/// A checked body tests its inputs first, each pivot finite and positive when computed, and
/// its outputs (one sum, then per quantity) before writing any of them.
#[test]
fn checked_rendering_guards_inputs_pivots_and_outputs() {
    use crate::ir::{Ctx, Graph, Sym, Var};
    use crane_math::rules::RuleScalar;
    let ctx = Ctx::new(Graph::new());
    let a = Sym::var(&ctx, Var::Coord(0));
    let b = Sym::var(&ctx, Var::Coord(1));
    let pivot = a.mul(&a).add(&b);
    let outs = [(pivot, "M"), (b.div(&pivot), "A"), (a.sub(&b), "A")];
    let outputs = outs
        .iter()
        .enumerate()
        .map(|(i, (s, what))| Output {
            write: Write::call("out", &[i]),
            root: s.id(&ctx),
            what,
        })
        .collect();
    let text = body_text(render(
        &ctx.borrow(),
        &Body {
            leaf: &|v| match v {
                Var::Coord(i) => element("x", i),
                _ => unreachable!(),
            },
            leaf_name: &|v| match v {
                Var::Coord(i) => format_ident!("{}", ["a", "b"][i]),
                _ => unreachable!(),
            },
            outputs,
            guard: Guard::Checked {
                finite: vec![element("x", 0), element("x", 1)],
                pivots: vec![(0, pivot.id(&ctx))],
            },
            tail: Some(quote!(Ok(()))),
            scalar: Scalar::F64,
        },
    ));
    let at = |needle: &str| {
        text.find(needle)
            .unwrap_or_else(|| panic!("no `{needle}` in\n{text}"))
    };
    assert!(at("if !(x[0].is_finite() & x[1].is_finite())") < at("let a = x[0];"));
    let p = at("> 0.0 && t");
    assert!(at("SingularInertia { index: 0") > p);
    // One sum of the three outputs, then one test per quantity, then the writes.
    let sum = at(".is_finite() {");
    assert!(text[sum - 40..sum].contains(" + "), "{text}");
    assert!(at("NonFiniteOutput { what: \"M\" }") > sum);
    assert!(at("NonFiniteOutput { what: \"A\" }") > at("NonFiniteOutput { what: \"M\" }"));
    assert_eq!(text.matches("NonFiniteOutput").count(), 2, "{text}");
    assert!(at("out(0, ") > at("NonFiniteOutput { what: \"A\" }"));
    assert!(text.trim_end().ends_with("Ok(())"));
}

#[test]
fn every_model_file_generates_valid_rust() {
    let dir = concat!(env!("CARGO_MANIFEST_DIR"), "/../model");
    let mut n = 0;
    for entry in std::fs::read_dir(dir).unwrap() {
        let path = entry.unwrap().path();
        if path.extension().and_then(|e| e.to_str()) != Some("ron")
            || path.to_string_lossy().ends_with(".study.ron")
        {
            continue;
        }
        let src = std::fs::read_to_string(&path).unwrap();
        let name = path.display().to_string();
        let e = match generate("Model", &name, &name, &src) {
            Ok(e) => e,
            Err(errs) => panic!(
                "{}",
                errs.iter()
                    .map(|e| e.to_string())
                    .collect::<Vec<_>>()
                    .join("\n")
            ),
        };
        syn::parse_file(&e.code).unwrap_or_else(|err| panic!("{name}: {err}"));
        eprintln!("{name}: {} lines", e.lines);
        n += 1;
    }
    assert!(n >= 1);
}

#[test]
fn rendering_keeps_precedence_and_binds_shared_nodes() {
    use crate::ir::{Ctx, Graph, Sym, Var};
    use crate::parse::ast::Func;
    use crane_math::rules::RuleScalar;
    let ctx = Ctx::new(Graph::new());
    let v = |i| Sym::var(&ctx, Var::Coord(i));
    let (a, b, c) = (v(0), v(1), v(2));
    let outs = [
        a.sub(&b.sub(&c)),
        a.div(&b.mul(&c)),
        a.add(&b).neg(),
        a.mul(&b.neg()).powi(3),
        c.apply(Func::Sin).mul(&c.apply(Func::Cos)),
    ];
    let outputs = outs
        .iter()
        .enumerate()
        .map(|(i, s)| Output {
            write: Write::call("out", &[i]),
            root: s.id(&ctx),
            what: "y",
        })
        .collect();
    let names = |v: Var| match v {
        Var::Coord(i) => format_ident!("{}", ["a", "b", "c"][i]),
        _ => unreachable!(),
    };
    let text = body_text(render(
        &ctx.borrow(),
        &Body {
            leaf: &|v| {
                element(
                    "q",
                    match v {
                        Var::Coord(i) => i,
                        _ => 0,
                    },
                )
            },
            leaf_name: &names,
            outputs,
            guard: Guard::Unchecked,
            tail: None,
            scalar: Scalar::F64,
        },
    ));
    assert!(text.contains("out(0, a - (b - c));"), "{text}");
    assert!(text.contains("out(1, a / (b * c));"), "{text}");
    assert!(text.contains("out(2, -(a + b));"), "{text}");
    assert!(
        text.contains("out(3, -::crane_runtime::math::powi(a * b, 3));"),
        "{text}"
    );
    assert!(
        text.contains(" = ::crane_runtime::math::sin_cos(c);"),
        "{text}"
    );
    assert!(text.contains("let a = q[0];"), "{text}");
}

/// Every model file gets the generic-scalar path: `M`, `C q'`, `G`, `d` over `T: Real`, as
/// straight-line code with no `f64` in it and none of the derived quantities (no pivots, no
/// solve, no fused `sin_cos`), one assignment per non-zero entry of the declared dynamics.
#[test]
fn every_model_file_gets_the_generic_lagrangian() {
    let dir = concat!(env!("CARGO_MANIFEST_DIR"), "/../model");
    let mut n = 0;
    for entry in std::fs::read_dir(dir).unwrap() {
        let path = entry.unwrap().path();
        if path.extension().and_then(|e| e.to_str()) != Some("ron")
            || path.to_string_lossy().ends_with(".study.ron")
        {
            continue;
        }
        let src = std::fs::read_to_string(&path).unwrap();
        let name = path.display().to_string();
        let e = generate("Model", &name, &name, &src).unwrap_or_else(|_| panic!("{name}"));
        let model = crate::parse::load_model(&name, &src).unwrap_or_else(|_| panic!("{name}"));
        let ctx = crate::ir::Ctx::new(crate::ir::Graph::new());
        let dy = crate::derive::derive(&ctx, &model);
        let (nq, nu) = (dy.nq, dy.nu);
        let head = format!(
            "impl ::crane_runtime::model::GenericLagrangian<{nq}, {}, {nu}> for Model {{",
            2 * nq
        );
        let generic = e
            .code
            .split(&head)
            .nth(1)
            .unwrap_or_else(|| panic!("{name}: no GenericLagrangian impl"));
        let file = syn::parse_file(&format!("{head}{generic}"))
            .unwrap_or_else(|err| panic!("{name}: {err}"));
        let syn::Item::Impl(imp) = &file.items[0] else {
            panic!("{name}: not an impl")
        };
        let fns: Vec<String> = imp
            .items
            .iter()
            .filter_map(|i| match i {
                syn::ImplItem::Fn(f) => {
                    assert_eq!(
                        f.sig.generics.params.len(),
                        1,
                        "{name}: one scalar parameter"
                    );
                    Some(f.sig.ident.to_string())
                }
                _ => None,
            })
            .collect();
        assert_eq!(
            fns,
            [
                "mass_matrix_generic",
                "coriolis_qd_generic",
                "gravity_generic",
                "dissipation_generic"
            ],
            "{name}"
        );
        for banned in [
            "f64",
            "sin_cos",
            "SingularInertia",
            "NonFinite",
            "for ",
            "while ",
        ] {
            assert!(
                !generic.contains(banned),
                "{name}: `{banned}` in the generic path"
            );
        }
        let nonzero = |v: &[crate::ir::Sym]| v.iter().filter(|s| !s.is_zero()).count();
        let mass: usize = dy.mass.iter().map(|r| nonzero(r)).sum();
        let expected = mass + nonzero(&dy.cqd) + nonzero(&dy.gravity) + nonzero(&dy.dissipation);
        let assignments = generic
            .lines()
            .filter(|l| l.trim_start().starts_with("out["))
            .count();
        assert_eq!(assignments, expected, "{name}");
        eprintln!("{name}: generic path {} lines", generic.lines().count() + 1);
        n += 1;
    }
    assert!(n >= 4, "tower, geometry, overhead and boom");
}

#[test]
fn generic_rendering_uses_the_scalar_parameter() {
    use crate::ir::{Ctx, Graph, Sym, Var};
    use crate::parse::ast::Func;
    use crane_math::rules::RuleScalar;
    let ctx = Ctx::new(Graph::new());
    let a = Sym::var(&ctx, Var::Coord(0));
    let p = Sym::var(&ctx, Var::Param(0));
    let outs = [
        a.mul(&Sym::Const(-3.5)).add(&p),
        a.apply(Func::Sin).mul(&a.apply(Func::Cos)),
        a.apply(Func::Tan).sub(&a.apply(Func::Abs)),
        p.div(&a.powi(3)),
    ];
    let outputs = outs
        .iter()
        .enumerate()
        .map(|(i, s)| Output {
            write: Write::Assign({
                let i = super::lit::index(i);
                quote!(out[#i])
            }),
            root: s.id(&ctx),
            what: "",
        })
        .collect();
    let text = body_text(render(
        &ctx.borrow(),
        &Body {
            leaf: &|v| match v {
                Var::Coord(_) => element("q", 0),
                _ => quote!(T::from(p.k)),
            },
            leaf_name: &|v| match v {
                Var::Coord(_) => format_ident!("a"),
                _ => format_ident!("k"),
            },
            outputs,
            guard: Guard::Unchecked,
            tail: Some(quote!(out)),
            scalar: Scalar::Generic,
        },
    ));
    assert!(text.contains("let k = T::from(p.k);"), "{text}");
    assert!(text.contains("T::from(-3.5)"), "{text}");
    assert!(text.contains("out[1] = a.sin() * a.cos();"), "{text}");
    assert!(
        text.contains("a.apply(::crane_runtime::dual::rules::Func::Tan) - a.apply(::crane_runtime::dual::rules::Func::Abs)"),
        "{text}"
    );
    assert!(text.contains("out[3] = k / a.powi(3);"), "{text}");
    assert!(!text.contains("sin_cos") && !text.contains("f64"), "{text}");
}

/// Every finite constant is written so that it reads back as the same `f64`, in the
/// shortest form (`{:?}`), whatever its size; the rest by name.
#[test]
fn literals_round_trip_exactly() {
    let values = [
        0.0,
        -0.0,
        0.1,
        1.0 / 3.0,
        -2.5,
        1e-7,
        6.02214076e23,
        1e300,
        f64::MAX,
        f64::MIN_POSITIVE,
        5e-324,
        -f64::MAX,
    ];
    for c in values {
        let text: String = super::lit::number(c)
            .to_string()
            .chars()
            .filter(|ch| !ch.is_whitespace())
            .collect();
        assert_eq!(text, format!("{c:?}"), "{c:e}");
        let back: f64 = text.parse().unwrap();
        assert_eq!(back.to_bits(), c.to_bits(), "{text}");
    }
    assert_eq!(super::lit::number(f64::NAN).to_string(), "f64 :: NAN");
    assert_eq!(
        super::lit::number(f64::NEG_INFINITY).to_string(),
        "f64 :: NEG_INFINITY"
    );
}
