//! Input shaping against independent references: the closed-form ZV and ZVD sequences, the
//! residual vibration of a linear damped oscillator simulated by RK4, the analytic pendulum
//! frequencies of the tower crane, and the closed loop on the hand-written tower crane (peak
//! swing against the unshaped fixed-gain LQR, and no allocation in the control step).

use crane_runtime::control::shaping::{
    held_modes, oscillatory_modes, rest_linearization, setpoint_modes, DelayLine, Mode, ModeSource,
    ShapedReference, Shaper, ShaperKind, ShaperParams,
};
use crane_runtime::control::{
    Controller, ControllerParams, FixedGainLqr, LinearizationInput, ShapedLqr,
};
use crane_runtime::model::CraneModel;
use crane_runtime::simulate::Plant;
use crane_testkit::handwritten::{TowerCrane, TowerCraneParams};

use crate::frictionless;
use nalgebra::{SMatrix, SVector, Vector4};
use std::f64::consts::PI;

use crate::counting_allocator::allocations;

// ---------------------------------------------------------------------------------------------
// Shapers

fn k_of(zeta: f64) -> f64 {
    (-zeta * PI / (1.0 - zeta * zeta).sqrt()).exp()
}

#[test]
fn zv_and_zvd_have_the_closed_form_amplitudes_and_times() {
    for (omega, zeta) in [(3.13, 0.0), (2.0, 0.05), (5.0, 0.3), (0.7, 0.6)] {
        let mode = Mode { omega, zeta };
        let k = k_of(zeta);
        let td = 2.0 * PI / (omega * (1.0 - zeta * zeta).sqrt());
        assert!((mode.damped_period() - td).abs() < 1e-12 * td);
        let zv: Vec<_> = Shaper::zv(mode).unwrap().impulses().collect();
        let want = [(0.0, 1.0 / (1.0 + k)), (td / 2.0, k / (1.0 + k))];
        assert_eq!(zv.len(), 2);
        for ((t, a), (tw, aw)) in zv.iter().zip(want) {
            assert!(
                (t - tw).abs() < 1e-12 && (a - aw).abs() < 1e-14,
                "{zv:?} {want:?}"
            );
        }
        let zvd: Vec<_> = Shaper::zvd(mode).unwrap().impulses().collect();
        let d = (1.0 + k) * (1.0 + k);
        let want = [(0.0, 1.0 / d), (td / 2.0, 2.0 * k / d), (td, k * k / d)];
        assert_eq!(zvd.len(), 3);
        for ((t, a), (tw, aw)) in zvd.iter().zip(want) {
            assert!(
                (t - tw).abs() < 1e-12 && (a - aw).abs() < 1e-14,
                "{zvd:?} {want:?}"
            );
        }
        for s in [&zv, &zvd] {
            let sum: f64 = s.iter().map(|(_, a)| a).sum();
            assert!((sum - 1.0).abs() < 1e-14);
        }
    }
}

#[test]
fn invalid_modes_are_typed_errors() {
    for (omega, zeta) in [
        (0.0, 0.1),
        (-1.0, 0.1),
        (f64::NAN, 0.1),
        (1.0, 1.0),
        (1.0, -0.1),
    ] {
        assert!(Shaper::zv(Mode { omega, zeta }).is_err());
        assert!(Shaper::zvd(Mode { omega, zeta }).is_err());
    }
    let m = Mode {
        omega: 1.0,
        zeta: 0.0,
    };
    assert!(Shaper::for_modes(ShaperKind::Zvd, &[m; 5]).is_err());
}

/// `x'' + 2 zeta omega x' + omega^2 x = omega^2 r(t)` with `r` the shaped unit step, by RK4 with
/// `h = 1e-4` s (the steps land on every impulse time), from rest at 0; returns the largest
/// `|x - 1|` over three damped periods after the last impulse, divided by
/// `exp(-zeta omega (t - t_n))` so that it compares with the unshaped step's first overshoot.
fn simulated_residual(shaper: &Shaper, plant: Mode) -> f64 {
    let (w, z) = (plant.omega, plant.zeta);
    let impulses: Vec<(f64, f64)> = shaper.impulses().collect();
    let r_at = |t: f64| -> f64 {
        impulses
            .iter()
            .filter(|(ti, _)| *ti <= t + 1e-12)
            .map(|(_, a)| a)
            .sum()
    };
    let f = |x: [f64; 2], r: f64| [x[1], w * w * (r - x[0]) - 2.0 * z * w * x[1]];
    let tn = shaper.duration();
    let t_end = tn + 3.0 * plant.damped_period();
    let mut x = [0.0, 0.0];
    let mut t = 0.0;
    let mut worst: f64 = 0.0;
    // Fixed step, with each impulse time a step boundary.
    let mut breaks: Vec<f64> = impulses.iter().map(|(t, _)| *t).collect();
    breaks.push(t_end);
    for &stop in &breaks {
        while t < stop - 1e-12 {
            let h = (1e-4f64).min(stop - t);
            let r = r_at(t);
            let k1 = f(x, r);
            let k2 = f([x[0] + 0.5 * h * k1[0], x[1] + 0.5 * h * k1[1]], r);
            let k3 = f([x[0] + 0.5 * h * k2[0], x[1] + 0.5 * h * k2[1]], r);
            let k4 = f([x[0] + h * k3[0], x[1] + h * k3[1]], r);
            x[0] += h / 6.0 * (k1[0] + 2.0 * k2[0] + 2.0 * k3[0] + k4[0]);
            x[1] += h / 6.0 * (k1[1] + 2.0 * k2[1] + 2.0 * k3[1] + k4[1]);
            t += h;
            if t >= tn - 1e-12 {
                let decay = (-z * w * (t - tn)).exp();
                worst = worst.max((x[0] - 1.0).abs() / decay);
            }
        }
    }
    worst
}

/// The amplitude of the unshaped step's residual oscillation: `1 / sqrt(1 - zeta^2)` times the
/// decay over the envelope's phase; measured the same way as the shaped one.
fn unshaped_residual(plant: Mode) -> f64 {
    simulated_residual(&Shaper::identity(), plant)
}

#[test]
fn shaped_steps_leave_no_residual_vibration_at_the_design_mode() {
    for (omega, zeta) in [(3.13, 0.0), (2.0, 0.05), (4.0, 0.2)] {
        let mode = Mode { omega, zeta };
        let plain = unshaped_residual(mode);
        assert!(plain > 0.9, "the unshaped step rings: {plain}");
        for kind in [ShaperKind::Zv, ShaperKind::Zvd] {
            let s = Shaper::of_kind(kind, mode).unwrap();
            let v = simulated_residual(&s, mode);
            assert!(v < 1e-6, "{kind:?} at {mode:?}: residual {v}");
            assert!(s.residual_vibration(mode) < 1e-12);
        }
    }
}

#[test]
fn residual_vibration_formula_matches_the_simulated_oscillator() {
    let design = Mode {
        omega: 3.0,
        zeta: 0.05,
    };
    for kind in [ShaperKind::Zv, ShaperKind::Zvd] {
        let s = Shaper::of_kind(kind, design).unwrap();
        for ratio in [0.7, 0.9, 1.15, 1.4] {
            let plant = Mode {
                omega: design.omega * ratio,
                zeta: design.zeta,
            };
            let simulated = simulated_residual(&s, plant) / unshaped_residual(plant);
            let formula = s.residual_vibration(plant);
            assert!(
                (simulated - formula).abs() < 2e-3 + 1e-2 * formula,
                "{kind:?} ratio {ratio}: simulated {simulated}, formula {formula}"
            );
        }
    }
}

#[test]
fn zvd_is_less_sensitive_to_a_frequency_error_than_zv() {
    let design = Mode {
        omega: 3.13,
        zeta: 0.01,
    };
    let zv = Shaper::zv(design).unwrap();
    let zvd = Shaper::zvd(design).unwrap();
    for ratio in [0.8, 0.9, 1.1, 1.2] {
        let plant = Mode {
            omega: design.omega * ratio,
            zeta: design.zeta,
        };
        let plain = unshaped_residual(plant);
        let v_zv = simulated_residual(&zv, plant) / plain;
        let v_zvd = simulated_residual(&zvd, plant) / plain;
        assert!(
            v_zvd < v_zv,
            "ratio {ratio}: ZVD {v_zvd} not below ZV {v_zv}"
        );
        assert!(
            v_zv < 1.0,
            "ratio {ratio}: ZV {v_zv} not below the unshaped step"
        );
    }
    // At +-20 % ZVD keeps the residual below 10 %, ZV does not (about 31 %).
    for ratio in [0.8, 1.2] {
        let plant = Mode {
            omega: design.omega * ratio,
            zeta: design.zeta,
        };
        let plain = unshaped_residual(plant);
        assert!(simulated_residual(&zvd, plant) / plain < 0.1);
        assert!(simulated_residual(&zv, plant) / plain > 0.25);
    }
}

#[test]
fn convolved_shapers_cancel_every_mode() {
    let a = Mode {
        omega: 3.8,
        zeta: 0.02,
    };
    let b = Mode {
        omega: 2.4,
        zeta: 0.05,
    };
    for kind in [ShaperKind::Zv, ShaperKind::Zvd] {
        let s = Shaper::for_modes(kind, &[a, b]).unwrap();
        let n = if kind == ShaperKind::Zv { 4 } else { 9 };
        assert_eq!(s.len(), n);
        let sum: f64 = s.impulses().map(|(_, a)| a).sum();
        assert!((sum - 1.0).abs() < 1e-14);
        let times: Vec<f64> = s.impulses().map(|(t, _)| t).collect();
        assert!(times.windows(2).all(|w| w[0] < w[1]), "{times:?}");
        let per = |m: Mode| {
            if kind == ShaperKind::Zv {
                0.5 * m.damped_period()
            } else {
                m.damped_period()
            }
        };
        assert!((s.duration() - per(a) - per(b)).abs() < 1e-12);
        for m in [a, b] {
            let v = simulated_residual(&s, m);
            assert!(v < 1e-6, "{kind:?} mode {m:?}: residual {v}");
        }
        // A single-mode shaper leaves the other mode ringing.
        let only_a = Shaper::of_kind(kind, a).unwrap();
        assert!(simulated_residual(&only_a, b) > 0.1);
    }
    // Equal modes merge coincident impulses: ZV * ZV of one mode is ZVD's times.
    let zz = Shaper::for_modes(ShaperKind::Zv, &[a, a]).unwrap();
    let zvd = Shaper::zvd(a).unwrap();
    assert_eq!(zz.len(), 3);
    for ((t, x), (tw, xw)) in zz.impulses().zip(zvd.impulses()) {
        assert!((t - tw).abs() < 1e-12 && (x - xw).abs() < 1e-14);
    }
}

// ---------------------------------------------------------------------------------------------
// Modes

fn setpoint(phi: f64, eta: f64) -> SVector<f64, 8> {
    SVector::from([phi, 0.0, eta, 0.0, 0.0, 0.0, 0.0, 0.0])
}

#[test]
fn free_modes_of_the_tower_crane_are_its_pendulum_frequencies() {
    // Frictionless, at rest: delta1 swings against the trolley (M + m, coupled by m L),
    // omega^2 = g/L (1 + m/M); delta2 against the jib (I = J + (m + M) eta^2, coupled by
    // m L eta), omega^2 = g/L I / (I - m eta^2).
    for (l, eta, m_t) in [(1.0, 1.0, 2.0), (3.0, 2.5, 1.0), (0.5, 0.4, 5.0)] {
        let p = TowerCraneParams {
            L: l,
            M: m_t,
            ..frictionless()
        };
        let x_d = setpoint(0.3, eta);
        let modes = setpoint_modes::<TowerCrane, 4, 8, 2>(&p, &x_d, ModeSource::Free, 0.5).unwrap();
        let inertia = p.J + (p.m + p.M) * eta * eta;
        let mut want = [
            (p.g / l * (1.0 + p.m / p.M)).sqrt(),
            (p.g / l * inertia / (inertia - p.m * eta * eta)).sqrt(),
        ];
        want.sort_by(f64::total_cmp);
        let got: Vec<f64> = modes.as_slice().iter().map(|m| m.omega).collect();
        assert_eq!(got.len(), 2, "{modes:?}");
        for (g, w) in got.iter().zip(want) {
            assert!((g - w).abs() < 1e-9 * w, "{got:?} vs {want:?}");
        }
        assert!(modes.as_slice().iter().all(|m| m.zeta.abs() < 1e-9));
    }
}

#[test]
fn held_modes_are_the_simple_pendulum() {
    // The drives held: each swing angle is a pendulum m L^2 d'' + w d' + m g L d = 0,
    // omega = sqrt(g/L), zeta = w / (2 m L^2 omega), whatever the trolley and jib.
    for (l, eta, w3, w4) in [
        (1.0, 1.0, 0.1, 0.1),
        (4.0, 2.5, 0.3, 0.05),
        (0.6, 0.3, 0.0, 0.0),
    ] {
        let p = TowerCraneParams {
            L: l,
            w3,
            w4,
            ..TowerCraneParams::default()
        };
        let x_d = setpoint(-0.7, eta);
        let modes =
            setpoint_modes::<TowerCrane, 4, 8, 2>(&p, &x_d, ModeSource::DrivenHeld, 0.5).unwrap();
        let omega = (p.g / l).sqrt();
        let mut zetas = [
            w3 / (2.0 * p.m * l * l * omega),
            w4 / (2.0 * p.m * l * l * omega),
        ];
        zetas.sort_by(f64::total_cmp);
        let mut got: Vec<Mode> = modes.as_slice().to_vec();
        got.sort_by(|a, b| a.zeta.total_cmp(&b.zeta));
        assert_eq!(got.len(), 2, "{modes:?}");
        for (m, z) in got.iter().zip(zetas) {
            assert!((m.omega - omega).abs() < 1e-9 * omega, "{got:?}");
            assert!((m.zeta - z).abs() < 1e-9, "{got:?} vs {zetas:?}");
        }
    }
}

#[test]
fn modes_of_a_known_matrix_and_the_damping_bound() {
    // Block diagonal: a pair at -0.3 +- 2i, a pair at -4 +- 1i (zeta 0.97), two real poles.
    let mut a = SMatrix::<f64, 6, 6>::zeros();
    a.fixed_view_mut::<2, 2>(0, 0)
        .copy_from(&nalgebra::Matrix2::new(-0.3, 2.0, -2.0, -0.3));
    a.fixed_view_mut::<2, 2>(2, 2)
        .copy_from(&nalgebra::Matrix2::new(-4.0, 1.0, -1.0, -4.0));
    a[(4, 4)] = -1.0;
    a[(5, 5)] = 0.0;
    // A similarity transform hides the structure.
    let t = SMatrix::<f64, 6, 6>::from_fn(|i, j| {
        if i == j {
            2.0
        } else {
            0.1 * (i + 2 * j) as f64
        }
    });
    let a = t * a * t.try_inverse().unwrap();
    let modes = oscillatory_modes(&a, 0.5).unwrap();
    assert_eq!(modes.as_slice().len(), 1);
    let m = modes.as_slice()[0];
    let w = (0.09f64 + 4.0).sqrt();
    assert!(
        (m.omega - w).abs() < 1e-9 && (m.zeta - 0.3 / w).abs() < 1e-9,
        "{m:?}"
    );
    let both = oscillatory_modes(&a, 0.99).unwrap();
    assert_eq!(both.as_slice().len(), 2);
    assert!(both.as_slice()[0].omega < both.as_slice()[1].omega);
    // held_modes with nothing free has no mode.
    let mass = SMatrix::<f64, 3, 3>::identity();
    assert!(held_modes(&a, &mass, &[], 0.5)
        .unwrap()
        .as_slice()
        .is_empty());
}

// ---------------------------------------------------------------------------------------------
// Delay line and shaped reference

#[test]
fn a_shaped_setpoint_step_is_the_shaper_staircase() {
    let ts = 0.01;
    let mode = Mode {
        omega: 3.0,
        zeta: 0.1,
    };
    let shaper = Shaper::zvd(mode).unwrap();
    let mut r = ShapedReference::<2>::new(ts, 5.0);
    let shaped = [true, true];
    r.restart(&SVector::from([0.0, 0.0]));
    let x_d = SVector::from([2.0, 0.0]);
    let zero = SVector::zeros();
    let imp: Vec<(f64, f64)> = shaper.impulses().collect();
    for k in 0..600 {
        let t = k as f64 * ts;
        let (x_s, _) = r.update(&x_d, &zero, &shaper, &shaped).unwrap();
        // Away from the impulses (the interpolated period), the staircase 2 sum_{t_i <= t} A_i.
        let near = imp.iter().any(|(ti, _)| (t - ti).abs() < ts);
        if !near {
            let want: f64 = 2.0
                * imp
                    .iter()
                    .filter(|(ti, _)| *ti <= t)
                    .map(|(_, a)| a)
                    .sum::<f64>();
            assert!((x_s[0] - want).abs() < 1e-12, "t {t}: {} vs {want}", x_s[0]);
        }
        assert!(x_s[1].abs() < 1e-15);
    }
}

#[test]
fn a_smoothly_moving_reference_passes_unshaped() {
    let ts = 0.01;
    let shaper = Shaper::zv(Mode {
        omega: 2.0,
        zeta: 0.0,
    })
    .unwrap();
    let mut r = ShapedReference::<2>::new(ts, 5.0);
    let shaped = [true, false];
    let at = |t: f64| {
        let w = 2.0 * PI / 20.0;
        (
            SVector::from([0.5 * (w * t).sin(), 7.0]),
            SVector::from([0.5 * w * (w * t).cos(), 0.0]),
        )
    };
    r.restart(&at(0.0).0);
    for k in 0..4000 {
        let (x, v) = at(k as f64 * ts);
        let (x_s, v_s) = r.update(&x, &v, &shaper, &shaped).unwrap();
        assert!((x_s - x).amax() < 1e-6, "k {k}: {x_s} vs {x}");
        assert_eq!(v_s, v);
    }
}

#[test]
fn the_delay_line_reads_the_past_and_refuses_beyond_it() {
    let mut line = DelayLine::<1>::new(0.1, 1.0);
    assert!((line.max_delay() - 1.0).abs() < 1e-12);
    line.fill(&SVector::from([-1.0]));
    for k in 0..30 {
        line.push(&SVector::from([k as f64]));
    }
    // Newest is 29 at t; 0.25 s before lies between 27 (0.2 s) and 26 (0.3 s).
    assert!((line.delayed(0.0).unwrap()[0] - 29.0).abs() < 1e-12);
    assert!((line.delayed(0.25).unwrap()[0] - 26.5).abs() < 1e-12);
    assert!((line.delayed(1.0).unwrap()[0] - 19.0).abs() < 1e-12);
    assert!(line.delayed(1.2).is_err());
    assert!(line.delayed(-0.1).is_err());
}

// ---------------------------------------------------------------------------------------------
// Closed loop on the hand-written tower crane

fn tower_lqr_params() -> ControllerParams<8, 2> {
    ControllerParams {
        q: SMatrix::from_diagonal(&SVector::from([20.0, 2.0, 20.0, 2.0, 40.0, 5.0, 40.0, 5.0])),
        r: 0.02,
        rho: f64::INFINITY,
        limits: Some([(-10.0, 10.0), (-10.0, 10.0)]),
        feedforward: true,
        error_limits: Some([0.5, 1.0, 0.5, 1.0, 1.0, 10.0, 1.0, 10.0]),
        linearize_at: LinearizationInput::Reference,
        ..ControllerParams::default()
    }
}

struct Run {
    peak_swing: f64,
    settle: f64,
    energy: f64,
    final_error: f64,
}

/// The crane from rest at `(phi, eta) = (0, eta0)` to `x_d`, state feedback on the true
/// state, 30 s. Settle: the last time any position error is above 2 % of its jump or a swing
/// above 0.005 rad.
fn run(
    controller: &mut dyn Controller<TowerCrane, 4, 8, 2>,
    eta0: f64,
    x_d: SVector<f64, 8>,
) -> Run {
    let p = TowerCraneParams::default();
    let ts = 0.01;
    let x0 = setpoint(0.0, eta0);
    let mut plant = Plant::<TowerCrane, 4, 8, 2>::new(p, x0, 4);
    controller.reset(&SVector::zeros());
    let zero = SVector::zeros();
    let (mut peak, mut settle, mut energy) = (0.0f64, 0.0, 0.0);
    let jump = [(x_d[0] - x0[0]).abs(), (x_d[2] - x0[2]).abs()];
    for k in 0..3000 {
        let x = *plant.state();
        let t = k as f64 * ts;
        let u = controller.step(&p, &x, &x_d, &zero).unwrap().u;
        energy += u.norm_squared() * ts;
        let swing = x[4].abs().max(x[6].abs());
        peak = peak.max(swing);
        let out = (x[0] - x_d[0]).abs() > 0.02 * jump[0]
            || (x[2] - x_d[2]).abs() > 0.02 * jump[1]
            || swing > 0.005;
        if out {
            settle = t + ts;
        }
        plant.step(&u, &Vector4::zeros(), ts).unwrap();
    }
    Run {
        peak_swing: peak,
        settle,
        energy,
        final_error: (plant.state() - x_d).amax(),
    }
}

#[test]
fn shaping_lowers_the_peak_swing_of_a_large_move_on_the_tower_crane() {
    let x_d = setpoint(1.2, 2.0);
    let mut lqr = FixedGainLqr::<TowerCrane, 4, 8, 2>::new(tower_lqr_params()).unwrap();
    let plain = run(&mut lqr, 0.6, x_d);
    assert!(plain.final_error < 1e-4, "lqr: {}", plain.final_error);
    // The closed loop's own modes (A - B K) are damped (zeta 0.26-0.63 here): shaping them
    // shortens the move but does not lower the swing, so they are measured, not asserted.
    for source in [
        ModeSource::Free,
        ModeSource::DrivenHeld,
        ModeSource::ClosedLoop,
    ] {
        for kind in [ShaperKind::Zv, ShaperKind::Zvd] {
            let params = ShaperParams {
                kind,
                source,
                max_damping: 0.7,
                ..ShaperParams::default()
            };
            let mut shaped =
                ShapedLqr::<TowerCrane, 4, 8, 2>::new(tower_lqr_params(), params).unwrap();
            let s = run(&mut shaped, 0.6, x_d);
            eprintln!(
                "{source:?} {kind:?}: peak swing {:.4} (lqr {:.4}), settle {:.2} s (lqr {:.2}), energy {:.2} (lqr {:.2}), modes {:?}",
                s.peak_swing, plain.peak_swing, s.settle, plain.settle, s.energy, plain.energy,
                shaped.modes()
            );
            assert!(
                s.final_error < 1e-4,
                "{source:?} {kind:?}: {}",
                s.final_error
            );
            if source == ModeSource::ClosedLoop {
                continue;
            }
            assert!(
                s.peak_swing < 0.8 * plain.peak_swing,
                "{source:?} {kind:?}: peak swing {} not below lqr's {}",
                s.peak_swing,
                plain.peak_swing
            );
        }
    }
}

#[test]
fn the_shaped_control_step_does_not_allocate() {
    let p = TowerCraneParams::default();
    let x_d = setpoint(0.8, 1.6);
    let zero = SVector::zeros();
    let x0 = setpoint(0.0, 1.0);
    let before = allocations();
    let v = vec![1u8; 16];
    assert!(
        allocations() > before,
        "the counting allocator does not count"
    );
    drop(v);
    for source in [
        ModeSource::Free,
        ModeSource::DrivenHeld,
        ModeSource::ClosedLoop,
    ] {
        let params = ShaperParams {
            source,
            ..ShaperParams::default()
        };
        let mut c = ShapedLqr::<TowerCrane, 4, 8, 2>::new(tower_lqr_params(), params).unwrap();
        c.reset(&SVector::zeros());
        let mut plant = Plant::<TowerCrane, 4, 8, 2>::new(p, x0, 2);
        let start = allocations();
        for k in 0..400 {
            // A setpoint change half-way redesigns the shaper inside a step.
            let target = if k < 200 { x_d } else { setpoint(-0.2, 0.9) };
            let u = c.step(&p, plant.state(), &target, &zero).unwrap().u;
            plant.step(&u, &Vector4::zeros(), 0.01).unwrap();
        }
        assert_eq!(allocations(), start, "{source:?}: the step allocated");
        assert!(c.shaper().len() > 1);
    }
}

#[test]
fn a_shaper_longer_than_the_delay_line_is_a_typed_error() {
    let p = TowerCraneParams {
        L: 50.0,
        ..TowerCraneParams::default()
    };
    let params = ShaperParams {
        max_duration: 2.0,
        ..ShaperParams::default()
    };
    let mut c = ShapedLqr::<TowerCrane, 4, 8, 2>::new(tower_lqr_params(), params).unwrap();
    c.reset(&SVector::zeros());
    let e = c.step(
        &p,
        &setpoint(0.0, 1.0),
        &setpoint(0.5, 1.5),
        &SVector::zeros(),
    );
    assert!(e.is_err(), "{e:?}");
    let bad = ShaperParams {
        max_damping: 1.0,
        ..ShaperParams::default()
    };
    assert!(ShapedLqr::<TowerCrane, 4, 8, 2>::new(tower_lqr_params(), bad).is_err());
    let bad = ShaperParams {
        max_duration: f64::NAN,
        ..ShaperParams::default()
    };
    assert!(ShapedLqr::<TowerCrane, 4, 8, 2>::new(tower_lqr_params(), bad).is_err());
    // The rest linearization is the model's at the setpoint with its rates zeroed.
    let x = SVector::from([0.1, 0.5, 1.0, -0.2, 0.0, 0.0, 0.0, 0.0]);
    let (rest, lin) = rest_linearization::<TowerCrane, 4, 8, 2>(&p, &x).unwrap();
    assert_eq!(rest, setpoint(0.1, 1.0));
    let direct = TowerCrane::linearize(&p, &rest, &SVector::zeros()).unwrap();
    assert!((lin.a - direct.a).amax() < 1e-12);
}
