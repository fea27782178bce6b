//! Model loading: declarations, entries, geometry form, fixtures and their error positions.

use super::*;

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
    assert_eq!(m.checks, crate::parse::ast::Checks::default());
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
    // A parameter's position: its name's first character.
    let line = TOWER
        .lines()
        .position(|l| l.contains("(name: \"M\","))
        .unwrap()
        + 1;
    assert_eq!(m.params[0].pos, Pos { line, col: 17 });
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

/// The front-end fixtures: each is rejected with one error at a hand-checked position.
#[test]
fn fixtures_are_rejected_at_the_right_place() {
    let cases = [
        (include_str!("../../../tests/fixtures/unknown_identifier.ron"), 22, 26, "gravity G1: unknown identifier `dleta1`; did you mean `delta1`?"),
        (include_str!("../../../tests/fixtures/syntax_error.ron"), 16, 40, "inertia m11: expected a number, a name, `-` or `(`, found `)`"),
        (include_str!("../../../tests/fixtures/wrong_arity.ron"), 16, 23, "inertia m11: `cos` takes 1 argument, got 2"),
        (include_str!("../../../tests/fixtures/inertia_both_triangles.ron"), 18, 10, "inertia m21: M is symmetric, but m12 (at 17:17) is `m*L*sin(delta1)` and m21 is `m*L*sin(delta2)`"),
        (include_str!("../../../tests/fixtures/ron_syntax_error.ron"), 8, 34, "invalid model file: "),
    ];
    for (src, line, col, msg) in cases {
        let errs = errors(src);
        assert_eq!(errs.len(), 1, "{errs:?}");
        assert_eq!(errs[0].pos, Pos { line, col }, "{}", errs[0]);
        assert!(errs[0].message.starts_with(msg), "{}", errs[0]);
        assert_eq!(errs[0].path, "test.ron");
    }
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
        "test.ron:1:69: unknown field `x` in `Crane`; expected one of `name`, `key`, `study`, `doc`, `parameters`, `coordinates`, `inputs`, `outputs`, `inertia`, `coriolis`, `gravity`, `potential`, `dissipation`, `energy`, `points`, `checks`"
    );
}

/// The complete examples of `model/README.md` load (the `checks:` snippet is not a model).
#[test]
fn readme_examples_load() {
    let blocks = crate::readme_models();
    assert_eq!(blocks.len(), 2);
    for b in blocks {
        let m = load_model("README.md", b).unwrap_or_else(|e| panic!("{e:?}\n{b}"));
        assert!(m.energy.is_some() || !m.inertia.is_empty());
    }
}

#[test]
fn inputs_cannot_appear_in_expressions() {
    let errs = errors(&with("\"0.1*dx\"", "\"0.1*dx - F\""));
    assert_eq!(errs.len(), 1);
    assert_eq!(
        errs[0].to_string(),
        "test.ron:13:34: dissipation x: `F` cannot be used here: it is an input; inputs act only through the coordinate they drive"
    );
}

/// Errors inside `Explicit({...})` blocks and the energy block point into the right string.
#[test]
fn errors_in_nested_blocks_are_located() {
    let cases = [
        (
            "\"m*L*cos(delta2)*dphi\"",
            "\"m*L*cos(delta2)*dphii\"",
            "dphii",
            "coriolis c42: unknown identifier `dphii`; did you mean `dphi`?",
        ),
        (
            "\"m*g*L*cos(delta1)*sin(delta2)\"",
            "\"m*g*L*cos(delta1)*sin(delta2\"",
            "\",\n    }),\n\n    potential",
            "gravity G4: expected `)` to close the `(`",
        ),
        (
            "\"w3*ddelta1\"",
            "\"w3*ddelta1*sinh(eta)\"",
            "sinh",
            "dissipation delta1: unknown function `sinh`; did you mean `sin`?",
        ),
    ];
    for (from, to, marker, msg) in cases {
        assert!(TOWER.contains(from), "{from}");
        let src = TOWER.replacen(from, to, 1);
        let k = src.find(marker).unwrap();
        let line = src[..k].matches('\n').count() + 1;
        let col = src[..k].chars().rev().take_while(|c| *c != '\n').count() + 1;
        let errs = load_model("t.ron", &src).unwrap_err();
        assert_eq!(errs.len(), 1, "{errs:?}");
        assert_eq!(errs[0].pos, Pos { line, col }, "{}", errs[0]);
        assert!(errs[0].message.starts_with(msg), "{}", errs[0]);
    }
}

/// Every model file shipped in `model/` loads.
#[test]
fn every_shipped_model_loads() {
    let dir = concat!(env!("CARGO_MANIFEST_DIR"), "/../model");
    let mut n = 0;
    for entry in std::fs::read_dir(dir).unwrap() {
        let path = entry.unwrap().path();
        if path.extension().is_some_and(|e| e == "ron")
            && !path.to_string_lossy().ends_with(".study.ron")
        {
            let src = std::fs::read_to_string(&path).unwrap();
            let shown = path.display().to_string();
            if let Err(errs) = load_model(&shown, &src) {
                let msgs: Vec<String> = errs.iter().map(|e| e.to_string()).collect();
                panic!("{}", msgs.join("\n"));
            }
            n += 1;
        }
    }
    assert!(n >= 1);
}

/// `model/tower_crane.ron` with `from` replaced by `to` (which must occur).
fn tower_with(from: &str, to: &str) -> String {
    let src = include_str!("../../../../model/tower_crane.ron");
    assert!(src.contains(from), "{from}");
    src.replacen(from, to, 1)
}

/// Line and column (1-based) where `needle` starts in `src`, plus `offset` characters.
fn at(src: &str, needle: &str, offset: usize) -> String {
    let (n, line) = src
        .lines()
        .enumerate()
        .find(|(_, l)| l.contains(needle))
        .unwrap();
    format!(
        "{}:{}",
        n + 1,
        line[..line.find(needle).unwrap()].chars().count() + 1 + offset
    )
}

#[test]
fn points_section_loads() {
    let src = include_str!("../../../../model/tower_crane.ron");
    let m = load_model("tower_crane.ron", src).unwrap_or_else(|e| panic!("{e:?}"));
    let names: Vec<&str> = m.points.iter().map(|p| p.name.as_str()).collect();
    assert_eq!(names, ["trolley", "payload"]);
    assert!(m.points.iter().all(|p| p.mass.is_some()));
    assert!(m.points.iter().all(|p| p.frame == Frame::RotatingZ(0)));
    let section = m.point_section.as_ref().unwrap();
    assert!(section.kinetic.is_some());
    assert_eq!(
        format!("{}:{}", section.pos.line, section.pos.col),
        at(src, "points: (", 8)
    );
    // Geometry models: the points are the bodies, massless ones included.
    let overhead = load_model("o.ron", crate::shipped_model!("overhead_crane.ron")).unwrap();
    let names: Vec<(&str, bool)> = overhead
        .points
        .iter()
        .map(|p| (p.name.as_str(), p.mass.is_some()))
        .collect();
    assert_eq!(names, [("trolley", false), ("payload", true)]);
    assert!(overhead.point_section.is_none());
}

#[test]
fn points_section_errors_are_located() {
    let msgs = |src: &str| -> Vec<String> {
        match load_model("t.ron", src) {
            Ok(_) => Vec::new(),
            Err(e) => e.iter().map(ToString::to_string).collect(),
        }
    };
    let unknown = tower_with("position: (\"eta\", \"0\"", "position: (\"etta\", \"0\"");
    assert_eq!(
        msgs(&unknown),
        [format!(
            "t.ron:{}: point trolley position x: unknown identifier `etta`; did you mean `eta`?",
            at(&unknown, "\"etta\"", 1)
        )]
    );
    let arity = tower_with("\"L*sin(delta2)\", \"-L", "\"L*sin(delta2, phi)\", \"-L");
    let m = msgs(&arity);
    assert_eq!(m.len(), 1, "{m:?}");
    assert!(
        m[0].starts_with(&format!(
            "t.ron:{}: point payload position y: `sin` takes 1 argument, got 2",
            at(&arity, "sin(delta2, phi)", 0)
        )),
        "{m:?}"
    );
    let twice = tower_with(
        "(name: \"payload\", mass: \"m\", frame",
        "(name: \"trolley\", mass: \"m\", frame",
    );
    assert_eq!(
        msgs(&twice),
        [format!(
            "t.ron:{}: point trolley: two points have this name",
            at(&twice, "(name: \"trolley\", mass: \"m\", frame", 8)
        )]
    );
    let frame = tower_with(
        "mass: \"M\", position: (\"eta\", \"0\", \"0\"), frame: RotatingZ(\"phi\")",
        "mass: \"M\", position: (\"eta\", \"0\", \"0\"), frame: RotatingZ(\"psi\")",
    );
    let m = msgs(&frame);
    assert_eq!(m.len(), 1, "{m:?}");
    assert!(
        m[0].contains("point trolley frame: unknown coordinate `psi`"),
        "{m:?}"
    );
    let velocity = tower_with("mass: \"M\"", "mass: \"M*dphi\"");
    assert!(msgs(&velocity)[0].contains("point trolley mass: depends on the velocity `dphi`"));
    // A geometry model's points are its bodies.
    let geometry = crate::shipped_model!("tower_geometry.ron").replacen(
        "energy: (",
        "points: (bodies: [(name: \"tip\", position: (\"1\", \"0\", \"0\"))]),\n    energy: (",
        1,
    );
    let m = msgs(&geometry);
    assert_eq!(m.len(), 1, "{m:?}");
    assert!(
        m[0].contains(
            "points: the named points of a model declared by its geometry are its `energy` bodies"
        ),
        "{m:?}"
    );
}
