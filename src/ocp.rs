//! `crane ocp`: the NMPC's optimal control problem solved once, to convergence (full
//! Gauss-Newton SQP), for any model `M`; the result as the JSON object the command prints.
//!
//! The weights and limits default to the study's controller section; `--controller` sets
//! any field of [`OcpSpec`].

use crate::error::{failed, input, Error};
use crate::run::{load_study, settings, ModelRef, RunOptions};
use crate::study::UniqueMap;
use crane_runtime::control::nmpc::{
    coordinate_ranges, NmpcMode, NmpcParams, OcpInfo, OcpProblem, OcpSolver, QpSolverKind,
};
use crane_runtime::control::{reference_input, ControllerParams};
use crane_runtime::model::CraneModel;
use nalgebra::{SMatrix, SVector};
use serde_json::{json, Value};

/// The settings `--controller` takes; every field optional.
#[derive(Clone, Debug, Default, serde::Deserialize)]
#[serde(deny_unknown_fields)]
pub struct OcpSpec {
    /// Diagonal of `Q` by state name (states left out keep the study's weight).
    pub q: Option<UniqueMap<f64>>,
    /// Input weight `r > 0`.
    pub r: Option<f64>,
    /// Input limits `[lo, hi]` by input name (inputs left out keep the study's limits).
    pub limits: Option<UniqueMap<(f64, f64)>>,
    /// Horizon, seconds.
    pub horizon: Option<f64>,
    /// Shooting intervals.
    pub intervals: Option<usize>,
    /// SQP iterations at most.
    pub max_iterations: Option<usize>,
    /// KKT tolerance.
    pub tolerance: Option<f64>,
    /// The coordinates' declared ranges as soft bounds.
    pub soft_ranges: Option<bool>,
    /// L1 weight of a range violation.
    pub soft_l1: Option<f64>,
    /// L2 weight of a range violation.
    pub soft_l2: Option<f64>,
    /// `riccati` or `clarabel`.
    pub qp_solver: Option<String>,
    /// Accepted for symmetry with the controller settings; `crane ocp` always iterates to
    /// convergence (`sqp`).
    pub mode: Option<String>,
}

impl OcpSpec {
    /// These settings, with the NMPC fields they leave out taken from a study's controller
    /// section (`q`, `r` and `limits` come from the study's resolved weights instead).
    pub fn under(&self, section: &crate::study::ControllerSpec) -> OcpSpec {
        OcpSpec {
            horizon: self.horizon.or(section.horizon),
            intervals: self.intervals.or(section.intervals),
            max_iterations: self.max_iterations.or(section.max_iterations),
            tolerance: self.tolerance.or(section.tolerance),
            soft_ranges: self.soft_ranges.or(section.soft_ranges),
            qp_solver: self.qp_solver.clone().or_else(|| section.qp_solver.clone()),
            ..self.clone()
        }
    }
}

/// Default SQP iterations of `crane ocp`.
pub const OCP_MAX_ITERATIONS: usize = 100;
/// Default weights of a range violation.
pub const SOFT_L1: f64 = 100.0;
/// Default L2 weight of a range violation.
pub const SOFT_L2: f64 = 1000.0;

/// A state from a map by state name (left out: 0); unknown names and non-finite values are
/// input errors naming the argument.
pub fn state_from_map<M, const NQ: usize, const NX: usize, const NU: usize>(
    what: &str,
    map: &UniqueMap<f64>,
) -> Result<SVector<f64, NX>, Error>
where
    M: CraneModel<NQ, NX, NU>,
{
    let states = M::info().states;
    let mut x = SVector::zeros();
    for (name, v) in map.iter() {
        let i = states.iter().position(|s| s == name).ok_or_else(|| {
            input(format!(
                "--{what} names an unknown state `{name}` (the model's states: {}).",
                states.join(", ")
            ))
        })?;
        if !v.is_finite() {
            return Err(input(format!(
                "--{what}: `{name}` must be finite, got {v}."
            )));
        }
        x[i] = *v;
    }
    Ok(x)
}

/// The NMPC settings: the study's `Q`, `r`, limits and `Ts` under `spec`, the NMPC defaults
/// otherwise, full SQP.
pub fn params_from_spec<M, const NQ: usize, const NX: usize, const NU: usize>(
    study: &ControllerParams<NX, NU>,
    spec: &OcpSpec,
) -> Result<NmpcParams<NX, NU>, Error>
where
    M: CraneModel<NQ, NX, NU>,
{
    let info = M::info();
    let mut p = NmpcParams::<NX, NU> {
        q: study.q,
        r: study.r,
        limits: study.limits,
        ts: study.ts,
        mode: NmpcMode::Sqp,
        max_iterations: OCP_MAX_ITERATIONS,
        ..NmpcParams::default()
    };
    let bad = |m: String| Err(input(format!("--controller: {m}")));
    if let Some(q) = &spec.q {
        let mut diag: SVector<f64, NX> = p.q.diagonal();
        for (name, v) in q.iter() {
            let Some(i) = info.states.iter().position(|s| s == name) else {
                return bad(format!(
                    "`q` names an unknown state `{name}` (the model's states: {}).",
                    info.states.join(", ")
                ));
            };
            if !(v.is_finite() && *v >= 0.0) {
                return bad(format!("`q` of `{name}` must be finite and >= 0, got {v}."));
            }
            diag[i] = *v;
        }
        p.q = SMatrix::from_diagonal(&diag);
    }
    if let Some(r) = spec.r {
        p.r = r;
    }
    if let Some(l) = &spec.limits {
        let mut limits = p.limits.unwrap_or_else(|| {
            core::array::from_fn(|j| {
                info.inputs
                    .get(j)
                    .and_then(|i| i.limits)
                    .unwrap_or((f64::NEG_INFINITY, f64::INFINITY))
            })
        });
        for (name, (lo, hi)) in l.iter() {
            let Some(j) = info.inputs.iter().position(|u| u.name == *name) else {
                let known: Vec<_> = info.inputs.iter().map(|u| u.name).collect();
                return bad(format!(
                    "`limits` names an unknown input `{name}` (the model's inputs: {}).",
                    known.join(", ")
                ));
            };
            limits[j] = (*lo, *hi);
        }
        p.limits = Some(limits);
    }
    if let Some(h) = spec.horizon {
        p.horizon = h;
    }
    if let Some(n) = spec.intervals {
        p.intervals = n;
    }
    if let Some(n) = spec.max_iterations {
        p.max_iterations = n;
    }
    if let Some(t) = spec.tolerance {
        p.tolerance = t;
    }
    if spec.soft_ranges.unwrap_or(false) {
        p.soft = Some(coordinate_ranges::<M, NQ, NX, NU>(
            spec.soft_l1.unwrap_or(SOFT_L1),
            spec.soft_l2.unwrap_or(SOFT_L2),
        ));
    } else if spec.soft_l1.is_some() || spec.soft_l2.is_some() {
        return bad("`soft_l1` and `soft_l2` need `\"soft_ranges\": true`.".into());
    }
    if let Some(name) = &spec.qp_solver {
        p.qp_solver = QpSolverKind::from_name(name).ok_or_else(|| {
            input(format!(
                "--controller: `qp_solver` must be `riccati` or `clarabel`, got `{name}`."
            ))
        })?;
    }
    if let Some(mode) = &spec.mode {
        if NmpcMode::from_name(mode).is_none() {
            return bad(format!("`mode` must be `rti` or `sqp`, got `{mode}`."));
        }
    }
    p.validate::<M, NQ>()
        .map_err(|e| input(format!("--controller: {}.", crate::error::clause(e))))?;
    Ok(p)
}

fn rows<const N: usize>(v: &[SVector<f64, N>]) -> Value {
    Value::from(v.iter().map(|x| x.as_slice().to_vec()).collect::<Vec<_>>())
}

/// Solves the problem from `x0` to `x_d` once with full SQP from a cold start, and returns
/// the JSON of `crane ocp` with whether it converged (an unconverged solve still returns its
/// finite last iterate).
pub fn solve_once<M, const NQ: usize, const NX: usize, const NU: usize>(
    model: &M::Params,
    params: NmpcParams<NX, NU>,
    x0: &SVector<f64, NX>,
    x_d: &SVector<f64, NX>,
) -> Result<(Value, OcpInfo), Error>
where
    M: CraneModel<NQ, NX, NU>,
{
    let u_d = reference_input::<M, NQ, NX, NU>(model, x_d, &SVector::zeros()).map_err(|e| {
        failed(format!(
            "the setpoint's reference input cannot be computed: {}.",
            crate::error::clause(e)
        ))
    })?;
    let prob = OcpProblem {
        x0: *x0,
        x_d: *x_d,
        u_d,
        d: SVector::zeros(),
    };
    let qp_solver = params.qp_solver.name();
    let (horizon, intervals) = (params.horizon, params.intervals);
    let mut solver = OcpSolver::<M, NQ, NX, NU>::new(params)
        .map_err(|e| input(format!("--controller: {}.", crate::error::clause(e))))?;
    let info = solver
        .solve_cold(model, &prob)
        .map_err(|e| failed(format!("the solve failed: {}.", crate::error::clause(e))))?;
    let k = info.kkt;
    let out = json!({
        "model": M::info().name,
        "horizon": horizon,
        "intervals": intervals,
        "qp_solver": qp_solver,
        "u": rows(solver.inputs()),
        "x": rows(solver.states()),
        "u_d": u_d.as_slice(),
        "cost": info.cost,
        "kkt_residual": k.max(),
        "kkt": {
            "stationarity": k.stationarity,
            "equality": k.equality,
            "inequality": k.inequality,
            "complementarity": k.complementarity,
        },
        "iterations": info.iterations,
        "converged": info.converged,
    });
    Ok((out, info))
}

/// `crane ocp` for model `M`: the settings from the study's controller section `study` and
/// `spec`, the states from the maps by state name, one solve. Returns the JSON and whether
/// the SQP converged.
pub fn run<M, const NQ: usize, const NX: usize, const NU: usize>(
    model: &M::Params,
    study: &ControllerParams<NX, NU>,
    x0: &UniqueMap<f64>,
    setpoint: &UniqueMap<f64>,
    spec: &OcpSpec,
) -> Result<(Value, bool), Error>
where
    M: CraneModel<NQ, NX, NU>,
{
    let x0 = state_from_map::<M, NQ, NX, NU>("x0", x0)?;
    let x_d = state_from_map::<M, NQ, NX, NU>("setpoint", setpoint)?;
    let params = params_from_spec::<M, NQ, NX, NU>(study, spec)?;
    let (out, info) = solve_once::<M, NQ, NX, NU>(model, params, &x0, &x_d)?;
    Ok((out, info.converged))
}

/// Solves the NMPC's optimal control problem once from `x0` to `setpoint` (by state name)
/// with the study's weights and limits under `spec`: the JSON `crane ocp` prints, and
/// whether the SQP converged.
pub fn ocp<M, const NQ: usize, const NX: usize, const NU: usize, const NY: usize>(
    model: &ModelRef,
    options: &RunOptions,
    x0: &UniqueMap<f64>,
    setpoint: &UniqueMap<f64>,
    spec: &OcpSpec,
) -> Result<(Value, bool), Error>
where
    M: CraneModel<NQ, NX, NU>,
{
    let study = load_study::<M, NQ, NX, NU, NY>(model, options)?;
    // The study's weights and limits, as every law of the section reads them; the NMPC
    // settings of the section under those of `spec`.
    let mut common = options.clone();
    common.controller.law = Some(crate::study::Law::LqrStep.name().to_string());
    let settings = settings::<M, NQ, NX, NU, NY>(&study, &common)?;
    let base = settings
        .controller
        .params()
        .ok_or_else(|| failed("the study's controller section has no weights.".to_string()))?;
    let section = study.file.controller.overlay(&options.controller);
    let spec = spec.under(&section);
    run::<M, NQ, NX, NU>(&settings.model, base, x0, setpoint, &spec)
}
