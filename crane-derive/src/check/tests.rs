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
