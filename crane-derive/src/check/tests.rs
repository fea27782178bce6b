use crate::generate::generate;

fn fixture(name: &str) -> (String, String) {
    let path = format!("tests/fixtures/{name}");
    let src = std::fs::read_to_string(format!("{}/{path}", env!("CARGO_MANIFEST_DIR"))).unwrap();
    (path, src)
}

fn errors(path: &str, src: &str) -> Vec<String> {
    // As if the file stood in the workspace's `model/` (where a `study:` it names is found).
    let name = std::path::Path::new(path)
        .file_name()
        .unwrap()
        .to_string_lossy();
    let abs = format!("{}/../model/{name}", env!("CARGO_MANIFEST_DIR"));
    match generate("X", path, &abs, src) {
        Ok(_) => Vec::new(),
        Err(e) => e.iter().map(ToString::to_string).collect(),
    }
}

#[test]
fn the_corrected_tower_crane_passes_every_check() {
    let src = include_str!("../../../model/tower_crane.ron");
    assert!(errors("model/tower_crane.ron", src).is_empty());
}

#[test]
fn the_paper_as_printed_is_rejected_naming_the_slips() {
    let (path, src) = fixture("paper_as_printed.ron");
    let errs = errors(&path, &src);
    for e in &errs {
        eprintln!("{e}");
    }
    let all = errs.join("\n");
    for needle in [
        "m33",
        "m34",
        "G3",
        "Coriolis row 1",
        "Coriolis row 3",
        "Coriolis row 4",
    ] {
        assert!(all.contains(needle), "no message names {needle}:\n{all}");
    }
    // Row 2 of C is printed right; it differs from the Christoffel row of the printed inertia
    // only through m11 (dm11/deta), and the message must say so.
    let row2 = errs.iter().find(|e| e.contains("Coriolis row 2"));
    if let Some(r) = row2 {
        assert!(r.contains("m11"), "{r}");
    }
    let pd = errs
        .iter()
        .find(|e| e.contains("not positive definite"))
        .expect("PD fails");
    assert!(pd.contains("m34"), "{pd}");
    assert!(
        !all.contains("gravity entry G4"),
        "G4 is right as printed:\n{all}"
    );
    assert!(errs.iter().all(|e| e.starts_with(&format!("{path}:"))));
}

#[test]
fn each_check_can_be_switched_off() {
    use crate::ir::{Ctx, Graph};
    let (path, src) = fixture("paper_as_printed.ron");
    let mut model = crate::parse::load_model(&path, &src).expect("well-formed");
    let ctx = Ctx::new(Graph::new());
    let dy = crate::derive::derive(&ctx, &model);
    let count = |m: &crate::parse::ast::Model, what: &str| {
        super::run(m, &dy)
            .iter()
            .filter(|e| e.message.contains(what))
            .count()
    };
    assert!(count(&model, "positive definite") > 0);
    model.checks.positive_definite = false;
    assert_eq!(count(&model, "positive definite"), 0);
    assert!(count(&model, "Christoffel") > 0);
    model.checks.christoffel = false;
    assert_eq!(count(&model, "Christoffel"), 0);
    assert!(count(&model, "skew-symmetric") > 0);
    model.checks.skew_symmetry = false;
    assert_eq!(count(&model, "skew-symmetric"), 0);
    assert!(count(&model, "gradient of the potential") > 0);
    model.checks.potential_gradient = false;
    // The printed G3 = m g L sin(delta1) sin(delta2) has no restoring force on delta1 at rest.
    assert!(count(&model, "has no input and nothing holds it") > 0);
    model.checks.undriven_held = false;
    assert!(super::run(&model, &dy).is_empty());
}

/// `src` (`model/tower_hoist.ron`) with the lines of `input` deleted.
fn hoist_without(src: &str, input: &str) -> String {
    assert!(
        src.contains(input),
        "{input} is declared in tower_hoist.ron"
    );
    src.lines()
        .filter(|l| !l.contains(&format!("(name: \"{input}\"")))
        .collect::<Vec<_>>()
        .join("\n")
}

/// Line and column (1-based) of the first `needle` in `src`.
fn position_of(src: &str, needle: &str) -> (usize, usize) {
    let (n, line) = src
        .lines()
        .enumerate()
        .find(|(_, l)| l.contains(needle))
        .expect("needle in source");
    (
        n + 1,
        line[..line.find(needle).unwrap()].chars().count() + 1,
    )
}

#[test]
fn an_undriven_rope_length_is_refused_with_its_weight() {
    let path = "model/tower_hoist.ron";
    let src = hoist_without(crate::shipped_model!("tower_hoist.ron"), "F3");
    let errs = errors(path, &src);
    assert_eq!(errs.len(), 1, "{errs:#?}");
    // The coordinate's name string, after `(name: "`.
    let (line, col) = position_of(&src, "(name: \"l\"");
    let at = format!("{path}:{line}:{}: coordinate `l` has no input", col + 8);
    assert!(
        errs[0].starts_with(&at),
        "{} does not start with {at}",
        errs[0]
    );
    // At rest with both swing angles 0 the rope carries the payload's weight: G_l = -m g.
    let (m, g) = (1.0, 9.81);
    assert!(
        errs[0].contains(&format!("G_l = {} N", -m * g)),
        "{}",
        errs[0]
    );
    // The same file with the check switched off generates.
    let off = src.replacen("Crane(", "Crane(\n    checks: (undriven_held: false),", 1);
    assert!(errors(path, &off).is_empty());
}

#[test]
fn an_undriven_coordinate_without_restoring_force_is_refused() {
    // The tower crane with the slewing input deleted: phi feels no gravity at all.
    let src = crate::shipped_model!("tower_geometry.ron")
        .lines()
        .filter(|l| !l.contains("(name: \"tau1\""))
        .collect::<Vec<_>>()
        .join("\n");
    let errs = errors("t.ron", &src);
    assert_eq!(errs.len(), 1, "{errs:#?}");
    assert!(
        errs[0].contains("coordinate `phi` has no input")
            && errs[0].contains("no restoring force")
            && errs[0].contains("dG_phi/dphi = 0"),
        "{}",
        errs[0]
    );
}

#[test]
fn every_model_in_the_model_folder_passes_every_check() {
    // Listed now, so that an added, renamed or removed model file is covered as it is.
    let dir = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../model");
    let mut checked = 0;
    for entry in std::fs::read_dir(&dir).unwrap() {
        let name = entry.unwrap().file_name().to_string_lossy().into_owned();
        if !name.ends_with(".ron") || name.ends_with(".study.ron") {
            continue;
        }
        let src = std::fs::read_to_string(dir.join(&name)).unwrap();
        let errs = errors(&format!("model/{name}"), &src);
        assert!(errs.is_empty(), "{name}: {errs:#?}");
        checked += 1;
    }
    assert!(checked > 0, "no model files in {}", dir.display());
}

#[test]
fn point_masses_that_disagree_with_the_inertia_are_refused() {
    let path = "model/tower_crane.ron";
    let src = include_str!("../../../model/tower_crane.ron");
    // The tower crane's inertia is that of its two point masses and the jib.
    assert!(errors(path, src).is_empty());
    // Without the jib's rotation, m11 lacks J = 5 everywhere, and only m11.
    let no_jib = src.replace("kinetic: \"1/2*J*dphi^2\",", "");
    let errs = errors(path, &no_jib);
    assert_eq!(errs.len(), 1, "{errs:#?}");
    let (line, col) = position_of(src, "\"m11\": \"");
    assert!(
        errs[0].starts_with(&format!("{path}:{line}:{}: inertia entry m11 is", col + 8)),
        "{}",
        errs[0]
    );
    let number = |after: &str| -> f64 {
        let rest = &errs[0][errs[0].find(after).unwrap() + after.len()..];
        rest.split([' ', ',']).next().unwrap().parse().unwrap()
    };
    let (declared, points) = (number("m11 is "), number(" give "));
    assert!((declared - points - 5.0).abs() < 1e-9, "{}", errs[0]);
    // A payload mass of 2 m changes every entry the payload enters, reported at each.
    let heavy = src.replace(
        "(name: \"payload\", mass: \"m\"",
        "(name: \"payload\", mass: \"2*m\"",
    );
    let errs = errors(path, &heavy);
    for label in [
        "m11", "m12", "m13", "m14", "m22", "m23", "m24", "m33", "m44",
    ] {
        assert!(
            errs.iter()
                .any(|e| e.contains(&format!("inertia entry {label} is"))),
            "{label}: {errs:#?}"
        );
    }
    // Masses on points that are not the crane's: switched off, the file generates.
    let off = heavy.replace(
        "checks: (samples: 64)",
        "checks: (samples: 64, point_inertia: false)",
    );
    assert!(errors(path, &off).is_empty());
}

#[test]
fn the_readme_examples_pass_every_check() {
    let blocks = crate::readme_models();
    assert_eq!(blocks.len(), 2);
    for b in blocks {
        assert!(
            errors("README.md", b).is_empty(),
            "{:#?}\n{b}",
            errors("README.md", b)
        );
    }
}

#[test]
fn a_study_or_key_that_cannot_be_used_is_refused_at_its_value() {
    let src = crate::shipped_model!("tower_geometry.ron");
    let at = |needle: &str, text: &str| {
        let line = text.lines().position(|l| l.contains(needle)).unwrap();
        // The first character inside the string's quotes.
        let col = text.lines().nth(line).unwrap().find(needle).unwrap() + needle.len() + 2;
        format!("t.ron:{}:{col}: ", line + 1)
    };
    let missing = src.replace("\"tower_crane.study.ron\"", "\"no_such.study.ron\"");
    let errs = errors("t.ron", &missing);
    assert_eq!(
        errs,
        [format!(
            "{}study: there is no file `no_such.study.ron` beside the model file",
            at("study: ", &missing)
        )]
    );
    let elsewhere = src.replace("\"tower_crane.study.ron\"", "\"../tower_crane.study.ron\"");
    let errs = errors("t.ron", &elsewhere);
    assert_eq!(errs.len(), 1, "{errs:?}");
    assert!(errs[0].starts_with(&at("study: ", &elsewhere)), "{errs:?}");
    let key = src.replace("study: \"tower_crane.study.ron\",", "key: \"Tower Crane\",");
    let errs = errors("t.ron", &key);
    assert_eq!(errs.len(), 1, "{errs:?}");
    assert!(
        errs[0].starts_with(&at("key: ", &key)) && errs[0].contains("not a valid command-line key"),
        "{errs:?}"
    );
}

/// What the derivation shows exactly is refused before any sample is drawn, at the first
/// coordinate: here a constant inertia entry that is not finite.
#[test]
fn a_constant_that_is_not_finite_is_refused_at_the_first_coordinate() {
    let path = "model/tower_crane.ron";
    let src = include_str!("../../../model/tower_crane.ron")
        .replace("\"m22\": \"m + M\"", "\"m22\": \"1/0\"");
    let errs = errors(path, &src);
    let (line, col) = position_of(&src, "(name: \"phi\"");
    assert_eq!(
        errs,
        [format!(
            "{path}:{line}:{}: the dynamics contain a constant that is not finite (a division \
             by zero?)",
            col + 8
        )]
    );
}
