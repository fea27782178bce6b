use crate::emit::generate;

fn fixture(name: &str) -> (String, String) {
    let path = format!("tests/fixtures/{name}");
    let src = std::fs::read_to_string(format!("{}/{path}", env!("CARGO_MANIFEST_DIR"))).unwrap();
    (path, src)
}

fn errors(path: &str, src: &str) -> Vec<String> {
    match generate("X", path, path, src) {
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
    let dy = crate::derive::derive(&ctx, &model).unwrap();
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
    assert!(super::run(&model, &dy).is_empty());
}
