//! A study for any model that has none of its own: what `crane simulate` and `crane run` use
//! for a newly added crane until its author writes a tuned [`Study`].
//!
//! Scenarios: (1) positioning, each actuated coordinate from the middle of its declared range
//! by a fifth of the range; (2) swing suppression, each unactuated coordinate released from
//! 0.2 (clamped into its range) at the middle of the ranges. Tuning: `Q` weights positions
//! 20, their rates 2, swing angles 40 and their rates 5; `r = 0.02`; `rho = 3 rho_min` at the
//! setpoint of test 1 (found by bisection when the study is built); the model's own input
//! limits; the filter of the tower study generalized to any outputs.

use crate::study::{Scenario, Study};
use crane_runtime::control::ControllerParams;
use crane_runtime::estimate::HinfFilterParams;
use crane_runtime::linalg::{rho_min, RhoMinParams};
use crane_runtime::simulate::Reference;
use crane_runtime::CraneModel;
use nalgebra::{SMatrix, SVector};
use std::marker::PhantomData;

/// The default study of model `M` (see the module docs).
pub struct DefaultStudy<M>(PhantomData<M>);

fn actuated<M, const NQ: usize, const NX: usize, const NU: usize>() -> [bool; NQ]
where
    M: CraneModel<NQ, NX, NU>,
{
    let mut a = [false; NQ];
    for input in M::info().inputs {
        if let Some(slot) = a.get_mut(input.drives) {
            *slot = true;
        }
    }
    a
}

fn middle<M, const NQ: usize, const NX: usize, const NU: usize>() -> [f64; NX]
where
    M: CraneModel<NQ, NX, NU>,
{
    let mut x = [0.0; NX];
    let act = actuated::<M, NQ, NX, NU>();
    for (i, c) in M::info().coordinates.iter().enumerate().take(NQ) {
        // Swing angles hang at rest at 0 when 0 is in range; positions start mid-range.
        x[2 * i] = if !act[i] && c.range.0 < 0.0 && c.range.1 > 0.0 {
            0.0
        } else {
            0.5 * (c.range.0 + c.range.1)
        };
    }
    x
}

fn positioning_setpoint<M, const NQ: usize, const NX: usize, const NU: usize>() -> [f64; NX]
where
    M: CraneModel<NQ, NX, NU>,
{
    let mut x = middle::<M, NQ, NX, NU>();
    let act = actuated::<M, NQ, NX, NU>();
    for (i, c) in M::info().coordinates.iter().enumerate().take(NQ) {
        if act[i] {
            x[2 * i] += 0.2 * (c.range.1 - c.range.0);
        }
    }
    x
}

impl<M, const NQ: usize, const NX: usize, const NU: usize, const NY: usize> Study<NQ, NX, NU, NY>
    for DefaultStudy<M>
where
    M: CraneModel<NQ, NX, NU>,
{
    type Model = M;

    fn name() -> &'static str {
        M::info().name
    }

    fn scenarios() -> Vec<Scenario<NQ, NX>> {
        let act = actuated::<M, NQ, NX, NU>();
        let mut swinging = middle::<M, NQ, NX, NU>();
        for (i, c) in M::info().coordinates.iter().enumerate().take(NQ) {
            if !act[i] {
                swinging[2 * i] = 0.2f64.clamp(c.range.0, c.range.1);
            }
        }
        vec![
            Scenario {
                name: "test1",
                description: "positioning: actuated coordinates by a fifth of their range",
                duration: 30.0,
                x0: middle::<M, NQ, NX, NU>(),
                reference: Reference::Constant(positioning_setpoint::<M, NQ, NX, NU>()),
                disturbances: vec![],
            },
            Scenario {
                name: "test2",
                description: "swing suppression: swing angles released from 0.2 rad",
                duration: 30.0,
                x0: swinging,
                reference: Reference::Constant(middle::<M, NQ, NX, NU>()),
                disturbances: vec![],
            },
        ]
    }

    fn controller_params() -> ControllerParams<NX, NU> {
        let act = actuated::<M, NQ, NX, NU>();
        let q = SMatrix::from_diagonal(&SVector::<f64, NX>::from_fn(|k, _| {
            match (act.get(k / 2).copied().unwrap_or(true), k % 2) {
                (true, 0) => 20.0,
                (true, _) => 2.0,
                (false, 0) => 40.0,
                (false, _) => 5.0,
            }
        }));
        let r = 0.02;
        let l = SMatrix::identity();
        let x = SVector::from(positioning_setpoint::<M, NQ, NX, NU>());
        // rho_min at the setpoint; if the model cannot even be linearized there, a large rho
        // (an LQR-like design) is the safe default and the run reports what fails.
        let rho = M::linearize(&Default::default(), &x, &SVector::zeros())
            .ok()
            .and_then(|lin| rho_min(&lin.a, &lin.b, &q, r, &l, &RhoMinParams::default()).ok())
            .map_or(50.0, |rho| 3.0 * rho);
        let mut limits = [(f64::NEG_INFINITY, f64::INFINITY); NU];
        for (slot, input) in limits.iter_mut().zip(M::info().inputs) {
            if let Some(l) = input.limits {
                *slot = l;
            }
        }
        ControllerParams {
            q,
            r,
            rho,
            l,
            limits: Some(limits),
            feedforward: true,
            ..ControllerParams::default()
        }
    }

    fn filter_params() -> HinfFilterParams<NX, NY> {
        let by_kind =
            |pos: f64, rate: f64| std::array::from_fn(|k| if k % 2 == 0 { pos } else { rate });
        HinfFilterParams::diagonal(
            by_kind(1e-10, 1e-7),
            <Self as Study<NQ, NX, NU, NY>>::noise_sigma(),
            by_kind(1e-6, 0.1),
        )
    }

    fn noise_sigma() -> [f64; NY] {
        [1e-4; NY]
    }

    fn robustness_parameter() -> &'static str {
        let params = M::info().params;
        params
            .iter()
            .find(|p| p.unit == "kg")
            .or(params.first())
            .map_or("", |p| p.name)
    }

    fn sweep_test() -> usize {
        1
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::report::{Metrics, MetricsParams};
    use crate::study::{run_study_test, StudyOptions};

    /// The default study must bring a model it was not tuned for to rest at its setpoints.
    fn converges<M: CraneModel<4, 8, 2>>() {
        for n in 1..=2 {
            let traj = run_study_test::<DefaultStudy<M>, 4, 8, 2, 4>(n, &StudyOptions::default())
                .unwrap_or_else(|e| panic!("{} test {n}: {e}", M::info().name));
            let m = Metrics::compute(&traj, &MetricsParams::for_model(M::info())).unwrap();
            assert!(
                m.settle_time.iter().all(Option::is_some),
                "{} test {n}: settle {:?}",
                M::info().name,
                m.settle_time
            );
            assert!(
                m.final_error.iter().all(|e| *e < 5e-3),
                "{:?}",
                m.final_error
            );
        }
    }

    #[test]
    fn default_study_converges_on_the_tower_crane() {
        converges::<crate::models::TowerCrane>();
    }

    #[test]
    fn default_study_converges_on_the_overhead_crane() {
        converges::<crate::models::OverheadCrane>();
    }
}
