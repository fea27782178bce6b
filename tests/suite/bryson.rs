//! Bryson's rule (`crane::study::bryson`) and the default study it tunes: the weights follow
//! the model file's ranges and limits and the crane's physics (pendulum frequency, the force
//! that tilts the payload), the normalization leaves the law's gain unchanged, the default
//! study of every registered model converges, and `crane tune`'s sections read back as study
//! controller sections.

// Measured on the overhead and boom cranes: compiled where `model/` has both.
#![cfg(all(model = "overhead", model = "boom"))]

use crane::models::{Boom, Overhead};
use crane::registry::{find, models, RunOptions, StudySource};
use crane::report::Progress;
use crane::study::bryson::{self, Bryson, Frequency, InputScale, DEVIATION_FRACTION};
use crane::study::{parse, UniqueMap};
use crane_runtime::control::equilibrium_input;
use crane_runtime::linalg::{
    hinf_quadratic_term, rho_min, solve_care, RhoMinParams, RiccatiParams, RiccatiWorkspace,
};
use crane_runtime::model::{CoordinateInfo, InputInfo, ModelInfo};
use crane_runtime::{CraneModel, Parameters};
use nalgebra::{SMatrix, SVector};
use std::process::Command;

type OverheadParams = <Overhead as CraneModel<4, 8, 2>>::Params;
type BoomParams = <Boom as CraneModel<4, 8, 2>>::Params;

fn params<P: Parameters>(values: &[(&str, f64)]) -> P {
    let mut p = P::default();
    for &(name, v) in values {
        p.set(name, v).unwrap();
    }
    p
}

fn relative(a: f64, b: f64) -> f64 {
    (a - b).abs() / b.abs()
}

/// `info` with coordinate `i`'s range scaled by `factor` about its middle.
fn with_range(info: &ModelInfo, i: usize, factor: f64) -> ModelInfo {
    let mut coords: Vec<CoordinateInfo> = info.coordinates.to_vec();
    let (lo, hi) = coords[i].range;
    let (mid, half) = (0.5 * (lo + hi), 0.5 * (hi - lo) * factor);
    coords[i].range = (mid - half, mid + half);
    ModelInfo {
        coordinates: Box::leak(coords.into_boxed_slice()),
        ..*info
    }
}

/// `info` with the given input limits.
fn with_limits(info: &ModelInfo, limits: &[(f64, f64)]) -> ModelInfo {
    let inputs: Vec<InputInfo> = info
        .inputs
        .iter()
        .zip(limits)
        .map(|(i, l)| InputInfo {
            limits: Some(*l),
            ..*i
        })
        .collect();
    ModelInfo {
        inputs: Box::leak(inputs.into_boxed_slice()),
        ..*info
    }
}

/// Bryson's rule for the overhead crane described by `info`, at rest at `x = y = 0`.
fn overhead(info: &ModelInfo, p: &OverheadParams) -> Bryson<8, 2> {
    let x = SVector::<f64, 8>::zeros();
    let u = equilibrium_input::<Overhead, 4, 8, 2>(p, &x).unwrap();
    let lin = Overhead::linearize(p, &x, &u).unwrap();
    bryson::from_linearization(info, &lin.a, &lin.b, &u, &bryson::declared_limits(info)).unwrap()
}

#[test]
fn q_scales_as_one_over_the_range_squared() {
    let p = OverheadParams::default();
    // With limits r does not depend on the ranges: doubling a range divides that coordinate's
    // position and rate weights by 4 and leaves every other weight as it was.
    let limited = with_limits(Overhead::info(), &[(-20.0, 20.0), (-10.0, 10.0)]);
    let base = overhead(&limited, &p);
    for coordinate in 0..4 {
        let doubled = overhead(&with_range(&limited, coordinate, 2.0), &p);
        for i in 0..8 {
            let expected = if i / 2 == coordinate {
                base.q[i] / 4.0
            } else {
                base.q[i]
            };
            assert!(
                relative(doubled.q[i], expected) < 1e-12,
                "range of coordinate {coordinate} doubled: q[{i}] = {} vs {expected}",
                doubled.q[i]
            );
        }
        assert_eq!(doubled.r, base.r, "coordinate {coordinate}");
    }
    // Without limits the input scales follow the ranges too: every range doubled divides Q
    // and r alike, so Q / r (what shapes the gain) is unchanged.
    let plain = overhead(Overhead::info(), &p);
    let mut all = *Overhead::info();
    for coordinate in 0..4 {
        all = with_range(&all, coordinate, 2.0);
    }
    let doubled = overhead(&all, &p);
    assert!(relative(doubled.r, plain.r / 4.0) < 1e-12);
    for i in 0..8 {
        assert!(relative(doubled.q[i], plain.q[i] / 4.0) < 1e-12, "q[{i}]");
    }
}

#[test]
fn the_deviation_scales_are_fractions_of_the_ranges() {
    let info = Overhead::info();
    let b = overhead(info, &OverheadParams::default());
    for (i, c) in info.coordinates.iter().enumerate() {
        let xbar = DEVIATION_FRACTION * (c.range.1 - c.range.0);
        assert!(relative(b.deviation[2 * i], xbar) < 1e-12, "{}", c.name);
        assert!(relative(b.deviation[2 * i + 1], b.omega * xbar) < 1e-12);
        assert!(relative(b.q[2 * i], 1.0 / (xbar * xbar)) < 1e-12);
    }
}

#[test]
fn omega_is_the_pendulum_frequency() {
    // Without friction the linearization at rest has the undamped modes of a pendulum under a
    // cart: omega^2 = g (Mc + m) / (Mc L) for the cart Mc it swings under; the slower of the
    // bridge (Mx) and trolley (My) directions is the bridge's, the heavier cart.
    for (m, l) in [(1.0, 1.0), (3.0, 1.0), (1.0, 0.5), (1.0, 3.0), (0.4, 2.2)] {
        let p: OverheadParams = params(&[
            ("m", m),
            ("L", l),
            ("w1", 0.0),
            ("w2", 0.0),
            ("w3", 0.0),
            ("w4", 0.0),
        ]);
        let (g, mx) = (p.get("g").unwrap(), p.get("Mx").unwrap());
        let b = overhead(Overhead::info(), &p);
        assert_eq!(b.frequency, Frequency::Oscillation);
        let expected = (g * (mx + m) / (mx * l)).sqrt();
        assert!(
            relative(b.omega, expected) < 1e-9,
            "m {m}, L {l}: omega {} vs {expected}",
            b.omega
        );
    }
}

#[test]
fn without_limits_the_input_scale_is_the_force_that_tilts_the_payload() {
    // A held force F on a cart Mc under a payload m accelerates both at F / (Mc + m) and tilts
    // the rope to F / ((Mc + m) g): the force for the swing scale xbar is g (Mc + m) xbar,
    // whatever the rope's length. r comes from the smaller one.
    let info = Overhead::info();
    let xbar_swing =
        DEVIATION_FRACTION * (info.coordinates[2].range.1 - info.coordinates[2].range.0);
    for (m, l) in [(1.0, 1.0), (3.0, 1.0), (1.0, 0.5), (1.0, 3.0)] {
        let p: OverheadParams = params(&[("m", m), ("L", l)]);
        let (g, mx, my) = (
            p.get("g").unwrap(),
            p.get("Mx").unwrap(),
            p.get("My").unwrap(),
        );
        let b = overhead(info, &p);
        assert_eq!(b.input_scale, [InputScale::Swing; 2]);
        let expected = [g * (mx + m) * xbar_swing, g * (my + m) * xbar_swing];
        for (got, want) in b.input.iter().zip(expected) {
            assert!(
                relative(*got, want) < 1e-9,
                "m {m}, L {l}: ubar {got} vs {want}"
            );
        }
        let smallest = expected[0].min(expected[1]);
        assert!(relative(b.r, 1.0 / (smallest * smallest)) < 1e-9);
    }
}

#[test]
fn r_comes_from_the_limits_less_the_holding_input() {
    // Symmetric limits at rest: the smaller limit.
    let p = OverheadParams::default();
    let b = overhead(
        &with_limits(Overhead::info(), &[(-20.0, 20.0), (-10.0, 10.0)]),
        &p,
    );
    assert_eq!(b.input_scale, [InputScale::Limits; 2]);
    assert_eq!(b.input, [20.0, 10.0]);
    assert_eq!(b.reference_input, 1);
    assert!(relative(b.r, 1.0 / 100.0) < 1e-15);
    // Asymmetric limits: the nearer one.
    let b = overhead(
        &with_limits(Overhead::info(), &[(-4.0, 30.0), (-10.0, 10.0)]),
        &p,
    );
    assert_eq!(b.input, [4.0, 10.0]);
    assert!(relative(b.r, 1.0 / 16.0) < 1e-15);

    // The boom at luff angle beta holds its own weight and the payload's with
    // tau2 = (mb lb / 2 + m lb) g cos(beta); the headroom left below the upper limit is the
    // scale.
    let p = BoomParams::default();
    let v = |n: &str| p.get(n).unwrap();
    for beta in [0.4, 1.01, 1.3] {
        let mut x = SVector::<f64, 8>::zeros();
        x[2] = beta;
        let holding = (v("mb") * v("lb") / 2.0 + v("m") * v("lb")) * v("g") * beta.cos();
        let u = SVector::<f64, 2>::new(0.0, holding);
        let lin = Boom::linearize(&p, &x, &u).unwrap();
        let limits = [Some((-10.0, 10.0)), Some((-45.0, 45.0))];
        let b = bryson::from_linearization(Boom::info(), &lin.a, &lin.b, &u, &limits).unwrap();
        assert!(relative(b.input[1], 45.0 - holding) < 1e-12, "beta {beta}");
        let smallest = 10.0f64.min(45.0 - holding);
        assert!(relative(b.r, 1.0 / (smallest * smallest)) < 1e-12);
        // Limits that cannot hold the boom are refused, naming the input.
        let weak = [Some((-10.0, 10.0)), Some((-0.5 * holding, 0.5 * holding))];
        let err = bryson::from_linearization(Boom::info(), &lin.a, &lin.b, &u, &weak).unwrap_err();
        assert!(err.contains("tau2"), "{err}");
    }
}

#[test]
fn scaling_q_and_r_together_leaves_the_gain_unchanged() {
    // The normalization the module relies on: (c Q, c r) gives rho_min times sqrt(c) and, at
    // 3 rho_min, the same gain K = (1/r) B'P.
    let p = OverheadParams::default();
    let b = overhead(Overhead::info(), &p);
    let x = SVector::<f64, 8>::zeros();
    let lin = Overhead::linearize(&p, &x, &SVector::zeros()).unwrap();
    let l = SMatrix::<f64, 8, 8>::identity();
    let gain = |c: f64| {
        let q = SMatrix::from_diagonal(&SVector::<f64, 8>::from(b.q)) * c;
        let r = b.r * c;
        let level = rho_min(&lin.a, &lin.b, &q, r, &l, &RhoMinParams::default()).unwrap();
        let s = hinf_quadratic_term(&lin.b, r, &l, 3.0 * level);
        let mut p = SMatrix::zeros();
        solve_care(
            &lin.a,
            &s,
            &q,
            &RiccatiParams::default(),
            &mut RiccatiWorkspace::new(),
            &mut p,
        )
        .unwrap();
        (level, lin.b.transpose() * p / r)
    };
    let (level, k) = gain(1.0);
    for c in [1e-3, 0.25, 50.0] {
        let (level_c, k_c) = gain(c);
        assert!(relative(level_c, c.sqrt() * level) < 1e-6, "c {c}");
        assert!((k_c - k).amax() < 1e-6 * k.amax(), "c {c}: {k_c} vs {k}");
    }
}

#[test]
fn the_default_study_follows_the_rope() {
    // The default study's weights come from the run's parameters: a rope 4 times longer halves
    // the pendulum frequency, so the rate weights (1 / (omega xbar)^2) grow 4 times; the
    // positions' weights and r (the force that tilts the payload) stay.
    let m = find("overhead").unwrap();
    let tune = |l: f64| {
        let frictionless: UniqueMap<f64> =
            [("L", l), ("w1", 0.0), ("w2", 0.0), ("w3", 0.0), ("w4", 0.0)]
                .into_iter()
                .map(|(k, v)| (k.to_string(), v))
                .collect();
        let o = RunOptions {
            default_study: true,
            params: frictionless,
            ..RunOptions::default()
        };
        m.tune(&o, None, None).unwrap()
    };
    let (short, long) = (tune(1.0), tune(4.0));
    assert_eq!(short.study, "default study");
    for (i, ((name, a), (_, b))) in short.q.iter().zip(&long.q).enumerate() {
        let expected = if i % 2 == 1 { 4.0 * a } else { *a };
        assert!(relative(*b, expected) < 1e-9, "{name}: {b} vs {expected}");
    }
    assert!(relative(long.r, short.r) < 1e-9);
    // The study's weights are Bryson's, which tune prints rounded to 6 digits.
    for ((_, a), (_, b)) in short.q.iter().zip(&short.bryson.q) {
        assert!(relative(*b, *a) < 1e-5);
    }
}

/// Every registered model's default study (Bryson's weights, `rho = 3 rho_min`), not its
/// own study file, converges on every test: every state settles, the final error is small,
/// no Riccati solve fails, nothing diverges.
#[test]
fn every_registered_models_default_study_converges() {
    let options = RunOptions {
        default_study: true,
        seed: 1,
        ..RunOptions::default()
    };
    for m in models() {
        let tests = m.tests(&options).unwrap();
        assert_eq!(tests.len(), 2, "{}", m.key());
        for (n, (name, _)) in tests.iter().enumerate() {
            let at = format!("{} {name} (default study)", m.key());
            let run = m
                .simulate(n + 1, &options)
                .unwrap_or_else(|e| panic!("{at}: {e}"));
            assert!(run.divergence.is_none(), "{at}: {:?}", run.divergence);
            let s = run.summary;
            assert!(
                s.settle_time.iter().all(Option::is_some),
                "{at}: settle {:?}",
                s.settle_time
            );
            // Positions to 1 mm / 1 mrad, rates to 5e-3: the noise floor is ~1e-4.
            for (i, e) in s.final_error.iter().enumerate() {
                let tol = if i % 2 == 0 { 1e-3 } else { 5e-3 };
                assert!(*e < tol, "{at}: final error of state {i} is {e:e}");
            }
            assert_eq!(s.count("riccati_failures").unwrap(), 0, "{at}");
            assert!(s.count("riccati_solves").unwrap() > 0, "{at}");
        }
    }
}

#[test]
fn the_default_study_is_refused_together_with_a_study_file() {
    let m = find("tower").unwrap();
    let o = RunOptions {
        default_study: true,
        study: Some(StudySource {
            path: "other.study.ron".into(),
            text: String::new(),
        }),
        ..RunOptions::default()
    };
    let err = m.tests(&o).unwrap_err();
    assert_eq!(err.exit_code(), 2, "{err}");
}

/// The `controller: ( ... ),` block that follows `marker` in `text`.
fn section_after<'a>(text: &'a str, marker: &str) -> &'a str {
    let from = text
        .find(marker)
        .unwrap_or_else(|| panic!("no `{marker}` in\n{text}"));
    let start = from + text[from..].find("    controller: (").unwrap();
    let end = start + text[start..].find("\n    ),\n").unwrap() + "\n    ),\n".len();
    &text[start..end]
}

/// `study` with its controller section replaced by `section`.
fn replace_controller(study: &str, section: &str) -> String {
    let start = study.find("    controller: (").unwrap();
    let end = start + study[start..].find("\n    ),\n").unwrap() + "\n    ),\n".len();
    format!("{}{}{}", &study[..start], section, &study[end..])
}

#[test]
fn the_sections_crane_tune_prints_read_back_as_study_sections() {
    for key in ["tower", "overhead", "boom"] {
        let m = find(key).unwrap();
        let out = Command::new(env!("CARGO_BIN_EXE_crane"))
            .args(["tune", "--model", key])
            .output()
            .unwrap();
        assert!(out.status.success(), "{key}: {out:?}");
        let text = String::from_utf8(out.stdout).unwrap();
        let t = m.tune(&RunOptions::default(), None, None).unwrap();
        let own = std::fs::read_to_string(m.study_path().unwrap()).unwrap();
        for (marker, q, r, level) in [
            ("// The study's weights", &t.q, t.r, t.rho_min),
            (
                "// Bryson's rule at the same point",
                &t.bryson.q,
                t.bryson.r,
                t.bryson.rho_min,
            ),
            (
                "// The study's weights refit to this crane",
                &t.refit.q,
                t.refit.r,
                t.refit.rho_min,
            ),
        ] {
            let section = section_after(&text, marker);
            let study = replace_controller(&own, section);
            let file = parse("tuned.study.ron", &study)
                .unwrap_or_else(|e| panic!("{key} {marker}: {e}\n{section}"));
            let c = &file.controller;
            assert_eq!(c.law.as_deref(), Some("hinf"));
            let parsed = c.q.as_ref().unwrap();
            assert_eq!(parsed.len(), q.len());
            for (name, w) in q {
                let got = *parsed.get(name).unwrap();
                assert!(relative(got, *w) < 1e-12, "{key} {marker} {name}");
            }
            assert!(relative(c.r.unwrap(), r) < 1e-12, "{key} {marker}");
            // rho is printed to 4 decimals.
            assert!(
                (c.rho.unwrap() - 3.0 * level).abs() <= 5e-5,
                "{key} {marker}"
            );
        }
        // Bryson's section, as printed, runs the model's first test to convergence.
        let study = replace_controller(&own, section_after(&text, "// Bryson's rule"));
        let o = RunOptions {
            study: Some(StudySource {
                path: "bryson.study.ron".into(),
                text: study,
            }),
            seed: 1,
            ..RunOptions::default()
        };
        let run = m.simulate(1, &o).unwrap();
        assert!(run.divergence.is_none(), "{key}: {:?}", run.divergence);
        assert_eq!(run.summary.count("riccati_failures").unwrap(), 0, "{key}");
    }
}

#[test]
fn the_sections_crane_tune_prints_keep_the_study_s_law_and_feedforward() {
    let m = find("tower").unwrap();
    let own = std::fs::read_to_string(m.study_path().unwrap()).unwrap();
    assert!(own.contains("law: \"hinf\",") && own.contains("feedforward: true,"));
    for (law, feedforward) in [("paper", true), ("lqr-step", false), ("lqr", true)] {
        let study = own
            .replacen("law: \"hinf\",", &format!("law: \"{law}\","), 1)
            .replacen(
                "feedforward: true,",
                &format!("feedforward: {feedforward},"),
                1,
            );
        let o = RunOptions {
            study: Some(StudySource {
                path: "law.study.ron".into(),
                text: study.clone(),
            }),
            ..RunOptions::default()
        };
        let t = m.tune(&o, None, None).unwrap();
        for section in [
            t.controller_section(3.0),
            t.bryson_section(3.0),
            t.refit_section(3.0),
        ] {
            let file = parse("tuned.study.ron", &replace_controller(&study, &section))
                .unwrap_or_else(|e| panic!("{law}: {e}\n{section}"));
            assert_eq!(file.controller.law.as_deref(), Some(law), "{section}");
            // The bare law of the paper has no feedforward, whatever its section says.
            let expected = feedforward && law != "paper";
            assert_eq!(file.controller.feedforward, Some(expected), "{section}");
        }
    }
}

/// The tower crane five times heavier (trolley, payload, jib), without drive friction.
const HEAVY_TOWER: &str = r#"{"M": 10, "m": 2.5, "L": 3, "J": 6, "w1": 0, "w2": 0}"#;

#[test]
fn the_refit_weights_bring_back_the_speed_a_heavier_crane_lost() {
    // On the crane the study was tuned for, the refit keeps the study's weights.
    let m = find("tower").unwrap();
    let nominal = m.tune(&RunOptions::default(), None, None).unwrap();
    assert_eq!(
        (nominal.refit.swing_scale, nominal.refit.input_scale),
        (1.0, 1.0)
    );
    assert_eq!(nominal.refit.q, nominal.q);
    assert!(relative(nominal.refit.target, nominal.refit.study.rate) < 1e-12);
    // Five times the masses: the study's weights decay at a quarter of the rate, the refit
    // weights recover most of it.
    let heavy = RunOptions {
        params: crane::run::params_from_json("--params", HEAVY_TOWER).unwrap(),
        seed: 1,
        ..RunOptions::default()
    };
    let t = m.tune(&heavy, None, None).unwrap();
    assert!(t.refit.study.rate < 0.4 * t.refit.target, "{:?}", t.refit);
    assert!(
        t.refit.decay.rate > 2.0 * t.refit.study.rate,
        "{:?}",
        t.refit
    );
    // And in closed loop on the nonlinear plant with its limits: the setpoint jumps of test
    // 6 come every 10 s; with the study's weights the heavy crane's swing does not settle
    // between them, with the refit weights laid over the study's controller it does.
    let q: Vec<String> = t
        .refit
        .q
        .iter()
        .map(|(k, v)| format!("\"{k}\": {v:?}"))
        .collect();
    let refit = format!(
        r#"{{"q": {{{}}}, "r": {:?}, "rho_factor": 3}}"#,
        q.join(", "),
        t.refit.r
    );
    let out_dir = std::env::temp_dir().join(format!("crane-refit-{}", std::process::id()));
    let run = |controller: Option<&str>| {
        let mut c = Command::new(env!("CARGO_BIN_EXE_crane"));
        c.args([
            "simulate",
            "--model",
            "tower",
            "--test",
            "6",
            "--params",
            HEAVY_TOWER,
        ]);
        c.arg("--out").arg(&out_dir);
        if let Some(json) = controller {
            c.args(["--controller", json]);
        }
        c.output().unwrap()
    };
    let study = run(None);
    assert_eq!(study.status.code(), Some(1), "{study:?}");
    assert!(String::from_utf8_lossy(&study.stderr).contains("never settled"));
    let fit = run(Some(&refit));
    assert!(fit.status.success(), "{refit}: {fit:?}");
    let _ = std::fs::remove_dir_all(&out_dir);
}

/// The closed-loop search (`crane tune --retune`) on the crane the study was tuned for, on
/// test 1: the decay rule keeps the study's weights, the search tries them first, every cheap
/// law settles test 1 with them, so it stops there; and its section reads back as a study
/// section.
#[test]
fn the_closed_loop_search_stops_at_the_study_weights_where_they_settle() {
    use crane::study::retune::{family, Candidate};
    let m = find("tower").unwrap();
    let o = RunOptions {
        seed: 1,
        ..RunOptions::default()
    };
    let r = m
        .retune(&o, &family(), &[1], &mut Progress::hidden(1))
        .unwrap();
    assert_eq!(r.first_guess, Candidate::STUDY);
    assert_eq!(r.tried.len(), 1, "{:?}", r.tried);
    assert_eq!(r.trial.candidate, Candidate::STUDY);
    assert!(r.trial.all_settled(), "{:?}", r.trial.failures);
    assert_eq!(r.trial.runs, r.laws.len());
    let t = m.tune(&o, None, None).unwrap();
    assert_eq!(r.q, t.q);
    assert_eq!(r.r, t.r);
    // The section, as printed, is a study's controller section with these weights.
    let own = std::fs::read_to_string(m.study_path().unwrap()).unwrap();
    let section = t.retuned_section(&r, 3.0);
    let study = replace_controller(&own, &section);
    let file = parse("retuned.study.ron", &study).unwrap_or_else(|e| panic!("{e}\n{section}"));
    assert_eq!(file.controller.rho_factor, Some(3.0));
    assert_eq!(file.controller.r, Some(r.r));
}

#[test]
fn the_closed_loop_search_settles_the_jumps_of_a_heavier_crane() {
    use crane::study::retune::Candidate;
    let m = find("tower").unwrap();
    let heavy = RunOptions {
        params: crane::run::params_from_json("--params", HEAVY_TOWER).unwrap(),
        seed: 1,
        ..RunOptions::default()
    };
    // Three candidates of the search's family: the decay rule's pair (swing x 2, r x 0.1
    // here, `crane tune`), the study's weights, and the swing weighed twice with the driven
    // positions' weights times 0.3 and r halved (the choice of `lqr-step` and `nmpc` in the
    // whole family on this crane, `crane tune --retune`). The search is run on test 6
    // (setpoint jumps every 10 s) only, to stay cheap.
    let guess = Candidate {
        swing: 2.0,
        drive: 1.0,
        input: 0.1,
    };
    let looser = Candidate {
        swing: 2.0,
        drive: 0.3,
        input: 0.5,
    };
    let r = m
        .retune(
            &heavy,
            &[Candidate::STUDY, looser, guess],
            &[6],
            &mut Progress::hidden(3),
        )
        .unwrap();
    let of = |name: &str| r.laws.iter().find(|l| l.law.name() == name).unwrap();
    assert_eq!(r.first_guess, guess);
    // The decay rule's pair is tried first.
    assert_eq!(r.tried[0].candidate, guess);
    // Every limited law settles test 6 with its own weights.
    assert!(r.trial.all_settled(), "{:?}", r.trial.failures);
    assert_eq!(r.trial.runs, r.laws.len());
    // Each law keeps the first candidate with which it settled: with every candidate tried
    // before its own, every run of it failed. A law runs in several variants: `lqr` also with
    // the error bound relaxed, `shaped` with each of ZVD and ZV, free and closed-loop modes,
    // and the study's and the relaxed error bound (the tower study sets neither the shaper
    // nor its modes, and has an error bound).
    let variants = |law: &str| match law {
        "lqr" => 2,
        "shaped" => 8,
        _ => 1,
    };
    for l in &r.laws {
        let name = l.law.name();
        let at = r
            .tried
            .iter()
            .position(|t| t.candidate == l.candidate)
            .unwrap();
        for earlier in &r.tried[..at] {
            let failed = earlier
                .failed
                .iter()
                .filter(|(label, n)| {
                    *n == 6 && (*label == name || label.starts_with(&format!("{name} (")))
                })
                .count();
            assert_eq!(failed, variants(name), "{name}: {earlier:?}");
        }
    }
    // The search stopped with the last law settled: no candidate is tried after that.
    let last = r
        .laws
        .iter()
        .map(|l| {
            r.tried
                .iter()
                .position(|t| t.candidate == l.candidate)
                .unwrap()
        })
        .max()
        .unwrap();
    assert_eq!(last + 1, r.tried.len(), "{:?}", r.tried);
    // With the study's weights the heavy crane's swing is still outside its band when the
    // next jump comes, with the per-step LQR.
    let study = r
        .tried
        .iter()
        .find(|t| t.candidate == Candidate::STUDY)
        .unwrap();
    assert!(study.failed.contains(&("lqr-step", 6)), "{study:?}");
    // The weights, given to `crane simulate` as the search prints them (the laws whose
    // weights differ in `by_law` entries), settle test 6 through the command line with the
    // base law and every law that has an entry but the NMPC (whose run costs as much as the
    // others together; its entry is read back below).
    let json = r.controller_json();
    let entries: Vec<&str> = r
        .laws
        .iter()
        .filter(|l| {
            l.candidate != of(r.base.name()).candidate
                || l.shaper_modes.is_some()
                || l.shaper.is_some()
                || l.error_limits.is_some()
        })
        .map(|l| l.law.name())
        .collect();
    assert_eq!(json.contains("by_law"), !entries.is_empty(), "{json}");
    for law in entries
        .iter()
        .filter(|l| **l != "nmpc")
        .chain(std::iter::once(&r.base.name()))
    {
        let out_dir =
            std::env::temp_dir().join(format!("crane-retune-{law}-{}", std::process::id()));
        let controller = json.replacen('{', &format!("{{\"law\": \"{law}\", "), 1);
        let out = Command::new(env!("CARGO_BIN_EXE_crane"))
            .args(["simulate", "--model", "tower", "--test", "6"])
            .args(["--params", HEAVY_TOWER, "--controller", &controller])
            .arg("--out")
            .arg(&out_dir)
            .output()
            .unwrap();
        let _ = std::fs::remove_dir_all(&out_dir);
        assert!(out.status.success(), "{law}: {controller}: {out:?}");
    }
    // And the section, as printed, is a study's controller section with the same entries.
    let t = m.tune(&heavy, None, None).unwrap();
    let own = std::fs::read_to_string(m.study_path().unwrap()).unwrap();
    let section = t.retuned_section(&r, 3.0);
    let file = parse("retuned.study.ron", &replace_controller(&own, &section))
        .unwrap_or_else(|e| panic!("{e}\n{section}"));
    let by_law = file.controller.by_law.unwrap_or_default();
    assert_eq!(by_law.len(), entries.len(), "{section}");
    for law in &entries {
        let l = of(law);
        let entry = by_law.get(law).unwrap();
        assert_eq!(entry.r, Some(l.r), "{section}");
        assert_eq!(entry.shaper_modes.as_deref(), l.shaper_modes, "{section}");
        assert_eq!(entry.shaper.as_deref(), l.shaper, "{section}");
        assert_eq!(
            entry.error_limits.is_some(),
            l.error_limits.is_some(),
            "{section}"
        );
    }
}

/// A crane that cannot hold the start of a test within its limits (a payload too heavy for
/// the boom's luffing drive) fails the search at once, with the input and its limits: no
/// weights change a holding input.
#[test]
fn the_closed_loop_search_refuses_a_crane_that_cannot_hold_its_tests() {
    use crane::study::retune::family;
    let m = find("boom").unwrap();
    let heavy = RunOptions {
        params: crane::run::params_from_json("--params", r#"{"m": 3}"#).unwrap(),
        ..RunOptions::default()
    };
    let e = m
        .retune(&heavy, &family(), &[], &mut Progress::hidden(72))
        .unwrap_err();
    let msg = e.to_string();
    assert!(
        msg.contains("no weights can settle") && msg.contains("tau2") && msg.contains("limits"),
        "{msg}"
    );
    assert_eq!(e.exit_code(), 1, "{msg}");
}
