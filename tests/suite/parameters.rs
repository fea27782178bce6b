//! Parameters of the generated models: checked against the sets the model files declare.

//!
//! The tests that name a crane's parameters run where `model/` has that crane (by key).

#![cfg(model = "tower")]

use crane::models::Tower as TowerCrane;
use crane_runtime::{Admissible, CraneModel, ParamError, Parameters};

type Tower = <TowerCrane as CraneModel<4, 8, 2>>::Params;

#[test]
fn inadmissible_values_are_typed_errors_naming_parameter_value_and_set() {
    let mut p = Tower::default();
    let e = p.set("L", -1.0).unwrap_err();
    assert!(matches!(
        e,
        ParamError::Inadmissible { name: "L", value, admissible: Admissible::Positive } if value == -1.0
    ));
    assert_eq!(e.to_string(), "parameter `L` must be positive, got -1");

    let e = p.set("w1", -100.0).unwrap_err();
    assert_eq!(
        e.to_string(),
        "parameter `w1` must be nonnegative, got -100"
    );

    let e = p.set("m", f64::NAN).unwrap_err();
    assert!(matches!(e, ParamError::NonFinite { name: "m", .. }));
    assert_eq!(
        e.to_string(),
        "parameter `m` must be finite and positive, got NaN"
    );
    let e = p.set("g", f64::INFINITY).unwrap_err();
    assert_eq!(
        e.to_string(),
        "parameter `g` must be finite and positive, got inf"
    );
    // A refused value leaves the parameter as it was.
    assert_eq!(p, Tower::default());
    assert!(p.validate().is_ok());
}

#[test]
fn unknown_names_list_the_known_ones() {
    let mut p = Tower::default();
    let e = p.set("length", 2.0).unwrap_err();
    let ParamError::Unknown { name, known } = e else {
        panic!("{e:?}")
    };
    assert_eq!(name.as_str(), "length");
    assert_eq!(known.len(), 9);
    assert_eq!(
        e.to_string(),
        "the model has no parameter `length`; its parameters are `M`, `m`, `L`, `J`, `g`, `w1`, `w2`, `w3`, `w4`"
    );
    // Long names are kept without allocating, cut at a character boundary.
    let long = "é".repeat(40);
    let e = p.set(&long, 1.0).unwrap_err();
    let ParamError::Unknown { name, .. } = e else {
        panic!("{e:?}")
    };
    assert!(long.starts_with(name.as_str()) && name.as_str().len() < long.len());
    assert!(e.to_string().contains("..."));
}

#[test]
fn admissible_values_are_set_and_validate_checks_every_field() {
    let mut p = Tower::default();
    p.set("L", 2.5).unwrap();
    p.set("w1", 0.0).unwrap();
    assert_eq!(p.get("L"), Some(2.5));
    assert_eq!(p.value(2), Some(2.5));
    assert_eq!(p.value(9), None);
    assert!(p.validate().is_ok());
    // The fields are plain data; `validate` finds what `set` would have refused.
    p.J = -5.0;
    assert_eq!(
        p.validate().unwrap_err().to_string(),
        "parameter `J` must be positive, got -5"
    );
}

#[test]
fn built_in_models_declare_their_sets() {
    let sets = |info: &crane_runtime::ModelInfo| {
        info.params
            .iter()
            .map(|p| (p.name, p.admissible))
            .collect::<Vec<_>>()
    };
    // The shipped cranes (a user's own model may declare other sets).
    let shipped = [
        "tower",
        "overhead",
        "boom",
        "tower-hoist",
        "double-pendulum",
    ];
    let models = crane::registry::models();
    for m in models.iter().filter(|m| shipped.contains(&m.key())) {
        let (model, params) = (m.key(), sets(m.info()));
        for (name, set) in params {
            let friction = name.starts_with('w');
            let want = if friction {
                Admissible::Nonnegative
            } else {
                Admissible::Positive
            };
            assert_eq!(set, want, "{model}: {name}");
        }
    }
    assert_eq!(TowerCrane::NY, 4);
    assert_eq!(
        Admissible::Range { lo: 0.0, hi: 5.0 }.to_string(),
        "in [0, 5]"
    );
}
