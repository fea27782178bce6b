//! The study of a model that has no study file: what `crane simulate` and `crane run` use for
//! a newly added crane until its author writes `model/NAME.study.ron`.
//!
//! Tests: (1) positioning, each actuated coordinate from the middle of its declared range by a
//! fifth of the range; (2) swing suppression, each unactuated coordinate released from 0.2
//! (clamped into its range) at the middle of the ranges. Tuning: `Q` and `r` by Bryson's rule
//! ([`super::bryson`]) from the coordinates' ranges, the model file's input limits and the
//! natural frequency of the linearization at the setpoint of test 1, with the model parameters
//! of the run, so the weights follow the crane (a longer rope, a heavier payload);
//! `rho = 3 rho_min` there; the model's own input limits; reference feedforward on,
//! linearized at the setpoint's reference input; the filter's defaults with `R` from 1e-4
//! noise on every output, rate process noise 1e-6 and an input-disturbance estimate (0.1 % of
//! each input's Bryson scale per square root of a second). The sweep changes the first
//! parameter measured in kg by 0..60 % on test 2.

use super::bryson::{self, RHO_FACTOR};

/// Growth of the input-disturbance estimate's standard deviation per square root of a second,
/// as a fraction of each input's Bryson scale (the tuned studies use 0.03-0.3 % of their
/// limits: faster puts the estimate's noise on the inputs).
const DISTURBANCE_RATE: f64 = 1e-3;
/// Initial standard deviation of the disturbance estimate, as a fraction of the input scale
/// (a load present from the start is taken up before it trips the sensor-fault gate).
const DISTURBANCE_INITIAL: f64 = 0.1;
use super::file::{ControllerSpec, FilterSpec, ReferenceSpec, StudyFile, SweepSpec, TestSpec};
use super::unique::UniqueMap;
use crane_runtime::CraneModel;
use nalgebra::SVector;

/// The default study of model `M` with parameters `params` (see the module docs); an error
/// says why Bryson's rule has no weights at the setpoint of test 1.
pub fn default_study<M, const NQ: usize, const NX: usize, const NU: usize>(
    params: &M::Params,
) -> Result<StudyFile, String>
where
    M: CraneModel<NQ, NX, NU>,
{
    let info = M::info();
    let nq = info.coordinates.len();
    let actuated: Vec<bool> = (0..nq)
        .map(|i| info.inputs.iter().any(|u| u.drives == i))
        .collect();
    let position = |i: usize| info.states[2 * i].to_string();
    let middle = |i: usize| {
        let (lo, hi) = info.coordinates[i].range;
        // Swing angles hang at rest at 0 when 0 is in range; positions start mid-range.
        if !actuated[i] && lo < 0.0 && hi > 0.0 {
            0.0
        } else {
            0.5 * (lo + hi)
        }
    };
    let rest: UniqueMap<f64> = (0..nq).map(|i| (position(i), middle(i))).collect();
    let moved: UniqueMap<f64> = (0..nq)
        .map(|i| {
            let (lo, hi) = info.coordinates[i].range;
            let step = if actuated[i] { 0.2 * (hi - lo) } else { 0.0 };
            (position(i), middle(i) + step)
        })
        .collect();
    let swinging: UniqueMap<f64> = (0..nq)
        .map(|i| {
            let (lo, hi) = info.coordinates[i].range;
            let v = if actuated[i] {
                middle(i)
            } else {
                0.2f64.clamp(lo, hi)
            };
            (position(i), v)
        })
        .collect();
    // The operating point of the tuning: the setpoint of test 1, at rest.
    let x_op = SVector::<f64, NX>::from_fn(|k, _| {
        if k % 2 == 0 {
            moved.get(&position(k / 2)).copied().unwrap_or(0.0)
        } else {
            0.0
        }
    });
    let weights = bryson::at_operating_point::<M, NQ, NX, NU>(params, &x_op, None)?;
    // The disturbance estimate in units of each input's Bryson scale.
    let by_input = |fraction: f64| -> UniqueMap<f64> {
        info.inputs
            .iter()
            .zip(weights.input.iter())
            .map(|(u, ubar)| (u.name.to_string(), fraction * ubar))
            .collect()
    };
    let noise: UniqueMap<f64> = info
        .outputs
        .iter()
        .map(|&s| (info.states[s].to_string(), 1e-4))
        .collect();
    let sweep = info
        .params
        .iter()
        .find(|p| p.unit == "kg")
        .map(|p| SweepSpec {
            parameter: p.name.to_string(),
            test: 2,
            deltas: (0..=6).map(|i| 10.0 * i as f64).collect(),
        });
    Ok(StudyFile {
        doc: format!(
            "Default study of {}: positioning and swing suppression",
            info.name
        ),
        ts: 0.01,
        plant_substeps: 2,
        noise,
        initial_estimate: Default::default(),
        controller: ControllerSpec {
            law: Some("hinf".into()),
            q: Some(weights.q_map(info)),
            r: Some(weights.r),
            rho_factor: Some(RHO_FACTOR),
            feedforward: Some(true),
            linearize_at: Some("reference".into()),
            ..ControllerSpec::default()
        },
        filter: FilterSpec {
            q_f: Some(
                (0..NX)
                    .map(|k| {
                        (
                            info.states[k].to_string(),
                            if k % 2 == 0 { 1e-10 } else { 1e-6 },
                        )
                    })
                    .collect(),
            ),
            disturbance: Some(by_input(DISTURBANCE_RATE)),
            disturbance_initial: Some(by_input(DISTURBANCE_INITIAL)),
            ..FilterSpec::default()
        },
        sweep,
        tests: vec![
            TestSpec {
                name: "test1".into(),
                description: "positioning: actuated coordinates by a fifth of their range".into(),
                duration: 30.0,
                x0: rest.clone(),
                reference: ReferenceSpec::Constant(moved),
                disturbances: vec![],
                load: None,
                sensor_fault: None,
                wind: None,
                delay: None,
                plant: None,
            },
            TestSpec {
                name: "test2".into(),
                description: "swing suppression: swing coordinates released from 0.2".into(),
                duration: 30.0,
                x0: swinging,
                reference: ReferenceSpec::Constant(rest),
                disturbances: vec![],
                load: None,
                sensor_fault: None,
                wind: None,
                delay: None,
                plant: None,
            },
        ],
    })
}
