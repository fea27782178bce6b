//! The Python package's calls into the crane library that are more than a call of one
//! [`AnyModel`] method: the run options from the Python layer's texts (as the command line's
//! `RunArgs` reads its arguments), `crane tune`'s report as JSON, and the Riccati solver on
//! arrays of any size up to [`HINF_MAX_N`]. Every operation on a model (eval, linearize,
//! simulate, compare, Monte Carlo, the control loop) is the library's own function, reached
//! through [`crane::registry::find`].

use crane::error::{clause, failed, input, Error};
use crane::registry::{RunOptions, SensorFaultSpec, StudySource};
use crane::study::{ControllerSpec, FilterSpec, UniqueMap};
use crane_runtime::linalg::{solve_care, RiccatiParams, RiccatiWorkspace};
use nalgebra::{DMatrix, SMatrix};

/// structured options (the Python layer writes its dicts with `json.dumps`), the parameter
/// maps as numbers (read from Python floats exactly, not through a decimal text).
#[derive(Clone, Debug, Default)]
pub struct OptionText {
    /// `--study FILE`.
    pub study: Option<String>,
    /// `--default-study`.
    pub default_study: bool,
    /// `--controller JSON`.
    pub controller: Option<String>,
    /// `--filter JSON`.
    pub filter: Option<String>,
    /// `--params JSON`.
    pub params: UniqueMap<f64>,
    /// `--plant-params JSON`.
    pub plant_params: UniqueMap<f64>,
    /// `--disturbance JSON`.
    pub disturbance: UniqueMap<f64>,
    /// `--sensor-fault JSON`.
    pub sensor_fault: Option<String>,
    /// `--wind JSON`.
    pub wind: Option<String>,
    /// `--delay N`.
    pub delay: usize,
    /// `--seed N`.
    pub seed: u64,
    /// `--delta-mass PCT` (of `crane simulate`).
    pub delta_pct: f64,
}

/// A JSON option, with the command line's sentence when it does not parse.
fn json_arg<T: serde::de::DeserializeOwned>(name: &str, text: &str) -> Result<T, Error> {
    serde_json::from_str(text).map_err(|e| input(format!("--{name}: invalid JSON: {}.", clause(e))))
}

/// The registry's run options from the command line's texts (as `crane`'s `RunArgs`).
pub fn run_options(o: &OptionText) -> Result<RunOptions, Error> {
    let study = match &o.study {
        Some(path) => Some(StudySource {
            path: path.clone(),
            text: std::fs::read_to_string(path)
                .map_err(|e| input(format!("cannot read the study {path}: {e}.")))?,
        }),
        None => None,
    };
    if study.is_some() && o.default_study {
        return Err(input(
            "give a study file or ask for the default study, not both.",
        ));
    }
    let controller: ControllerSpec = match &o.controller {
        Some(t) => json_arg("controller", t)?,
        None => ControllerSpec::default(),
    };
    let filter: FilterSpec = match &o.filter {
        Some(t) => json_arg("filter", t)?,
        None => FilterSpec::default(),
    };
    if !o.delta_pct.is_finite() || o.delta_pct <= -100.0 {
        return Err(input(
            "--delta-mass must be a finite percentage above -100.",
        ));
    }
    Ok(RunOptions {
        study,
        default_study: o.default_study,
        controller,
        filter,
        params: o.params.clone(),
        plant_params: o.plant_params.clone(),
        disturbance: o.disturbance.clone(),
        sensor_fault: o
            .sensor_fault
            .as_deref()
            .map(|t| json_arg::<SensorFaultSpec>("sensor-fault", t))
            .transpose()?,
        wind: o.wind.as_deref().map(|t| json_arg("wind", t)).transpose()?,
        delay: o.delay,
        delta_pct: o.delta_pct,
        seed: o.seed,
        out_dir: None,
    })
}

/// `crane tune`: the report as JSON.
pub fn tune(
    key: &str,
    options: &RunOptions,
    x: Option<&[f64]>,
    u: Option<&[f64]>,
) -> Result<String, Error> {
    let t = crane::registry::find(key)?.tune(options, x, u)?;
    let named = |v: &[(String, f64)]| -> serde_json::Map<String, serde_json::Value> {
        v.iter()
            .map(|(k, x)| (k.clone(), serde_json::json!(x)))
            .collect()
    };
    Ok(serde_json::json!({
        "study": t.study,
        "rho_min": t.rho_min,
        "rho": t.rho,
        "r": t.r,
        "x": t.x,
        "u": t.u,
        "q": named(&t.q),
        "limits": t.limits.iter().map(|(k, lo, hi)| (k.clone(), serde_json::json!([lo, hi]))).collect::<serde_json::Map<_, _>>(),
        "bryson": {"q": named(&t.bryson.q), "r": t.bryson.r, "rho_min": t.bryson.rho_min},
        "controller_section": t.controller_section(crane::study::bryson::RHO_FACTOR),
        "bryson_section": t.bryson_section(crane::study::bryson::RHO_FACTOR),
    })
    .to_string())
}

pub const HINF_MAX_N: usize = 12;

/// `A'P + PA + Q - P((2/r) BB' - (1/rho^2) LL')P = 0` (paper eq. 99) on the project's solver:
/// the stabilizing `P > 0` and `K = (1/r) B'P`. `a`, `l`, `q`: `n x n`, `b`: `n x m`, all
/// row-major; `rho = inf` is the LQR limit.
#[allow(clippy::too_many_arguments)]
pub fn hinf(
    n: usize,
    m: usize,
    a: &[f64],
    b: &[f64],
    l: &[f64],
    q: &[f64],
    r: f64,
    rho: f64,
) -> Result<(Vec<f64>, Vec<f64>), Error> {
    if !(r.is_finite() && r > 0.0) {
        return Err(input(format!("`r` must be finite and > 0, got {r}.")));
    }
    if rho.is_nan() || rho <= 0.0 {
        return Err(input(format!(
            "`rho` must be > 0 (or infinite), got {rho}."
        )));
    }
    let a = DMatrix::from_row_slice(n, n, a);
    let b = DMatrix::from_row_slice(n, m, b);
    let l = DMatrix::from_row_slice(n, n, l);
    let q = DMatrix::from_row_slice(n, n, q);
    // `S` as `hinf_quadratic_term` forms it, symmetrized.
    let mut s = &b * b.transpose() * (2.0 / r) - &l * l.transpose() * (1.0 / (rho * rho));
    for j in 0..n {
        for i in j + 1..n {
            let v = 0.5 * (s[(i, j)] + s[(j, i)]);
            s[(i, j)] = v;
            s[(j, i)] = v;
        }
    }
    let p = solve_dyn(n, &a, &s, &q)?;
    let k = b.transpose() * &p * (1.0 / r);
    let rows = |x: &DMatrix<f64>| -> Vec<f64> {
        (0..x.nrows())
            .flat_map(|i| (0..x.ncols()).map(move |j| (i, j)))
            .map(|(i, j)| x[(i, j)])
            .collect()
    };
    Ok((rows(&p), rows(&k)))
}

fn solve_fixed<const N: usize>(
    a: &DMatrix<f64>,
    s: &DMatrix<f64>,
    q: &DMatrix<f64>,
) -> Result<DMatrix<f64>, Error> {
    let fixed = |x: &DMatrix<f64>| SMatrix::<f64, N, N>::from_fn(|i, j| x[(i, j)]);
    let mut ws = RiccatiWorkspace::<N>::new();
    let mut p = SMatrix::<f64, N, N>::zeros();
    solve_care(
        &fixed(a),
        &fixed(s),
        &fixed(q),
        &RiccatiParams::default(),
        &mut ws,
        &mut p,
    )
    .map_err(|e| failed(e.to_string()))?;
    Ok(DMatrix::from_fn(N, N, |i, j| p[(i, j)]))
}

fn solve_dyn(
    n: usize,
    a: &DMatrix<f64>,
    s: &DMatrix<f64>,
    q: &DMatrix<f64>,
) -> Result<DMatrix<f64>, Error> {
    macro_rules! sizes {
        ($($k:literal)*) => {
            match n {
                $($k => solve_fixed::<$k>(a, s, q),)*
                _ => Err(input(format!(
                    "`A` must be n x n with 1 <= n <= {HINF_MAX_N}, got n = {n}."
                ))),
            }
        };
    }
    sizes!(1 2 3 4 5 6 7 8 9 10 11 12)
}
