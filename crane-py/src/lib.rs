//! `crane._crane`: the extension module under the Python package `crane`.
//!
//! The functions here are the package's private layer: they take the bytes of C-contiguous
//! `float64` arrays, dicts and JSON text (the Python layer in `python/crane/` checks shapes
//! and dtypes, turns dicts into JSON and builds the result objects) and return arrays as
//! `(bytes, shape)` pairs (the doubles exactly), dicts and JSON text. Every operation is the
//! crane library's own, the command line's: a model picked by key
//! ([`crane::registry::find`]) and one [`AnyModel`] method; [`bridge`] reads the options as
//! the command line reads its arguments. Every failure is one of
//! the two exceptions (`InputError`, a `ValueError`, for invalid input; `ComputationError`, a
//! `RuntimeError`, for a failed computation) with the command line's sentence, and a panic is
//! caught at the boundary and becomes a `ComputationError`.

mod bridge;
mod convert;

use bridge::OptionText;
use convert::{array, doubles, finite, guard, to_py_err};
use crane::control_loop::DrivenLoop;
use crane::registry::AnyModel;
use pyo3::create_exception;
use pyo3::exceptions::{PyRuntimeError, PyValueError};
use pyo3::prelude::*;
use pyo3::types::{PyDict, PyList, PyTuple};

create_exception!(
    crane,
    InputError,
    PyValueError,
    "Invalid input: arguments, model or study files, parameter values (the command line's exit code 2)."
);
create_exception!(
    crane,
    ComputationError,
    PyRuntimeError,
    "A computation failed: a diverged run, a Riccati equation without solution (the command line's exit code 1)."
);

/// The run options of the command line, from the Python layer's dict (see
/// `crane._options`): JSON text for the structured options, dicts of numbers for the maps.
fn options(opts: &Bound<'_, PyDict>) -> PyResult<crane::registry::RunOptions> {
    let text = |k: &str| -> PyResult<Option<String>> {
        opts.get_item(k)?
            .filter(|v| !v.is_none())
            .map(|v| v.extract())
            .transpose()
    };
    let o = OptionText {
        study: text("study")?,
        default_study: opts
            .get_item("default_study")?
            .map_or(Ok(false), |v| v.extract())?,
        controller: text("controller")?,
        filter: text("filter")?,
        params: convert::number_map(opts.get_item("params")?.as_ref(), "params")?,
        plant_params: convert::number_map(opts.get_item("plant_params")?.as_ref(), "plant-params")?,
        disturbance: convert::number_map(opts.get_item("disturbance")?.as_ref(), "disturbance")?,
        sensor_fault: text("sensor_fault")?,
        wind: text("wind")?,
        delay: opts.get_item("delay")?.map_or(Ok(0), |v| v.extract())?,
        seed: opts.get_item("seed")?.map_or(Ok(1), |v| v.extract())?,
        delta_pct: opts
            .get_item("delta_mass")?
            .map_or(Ok(0.0), |v| v.extract())?,
    };
    bridge::run_options(&o).map_err(to_py_err)
}

fn model(key: &str) -> PyResult<&'static dyn AnyModel> {
    crane::registry::find(key).map_err(to_py_err)
}

/// The keys of every model, in the order of `crane models`.
#[pyfunction]
fn _models() -> Vec<&'static str> {
    crane::registry::models().iter().map(|m| m.key()).collect()
}

/// The static description of a model, as a dict.
#[pyfunction]
fn _info<'py>(py: Python<'py>, key: &str) -> PyResult<Bound<'py, PyDict>> {
    let m = model(key)?;
    let info = m.info();
    let d = PyDict::new(py);
    let [nq, nx, nu, ny] = m.dims();
    d.set_item("key", m.key())?;
    d.set_item("name", info.name)?;
    d.set_item("doc", info.doc)?;
    d.set_item("file", m.file())?;
    d.set_item("study", m.study_path())?;
    d.set_item("dims", (nq, nx, nu, ny))?;
    d.set_item("states", info.states.to_vec())?;
    let outputs: Vec<&str> = info
        .outputs
        .iter()
        .filter_map(|&i| info.states.get(i).copied())
        .collect();
    d.set_item("outputs", outputs)?;
    d.set_item("output_indices", info.outputs.to_vec())?;
    d.set_item("points", info.points.to_vec())?;
    let coords = PyList::empty(py);
    for c in info.coordinates {
        let e = PyDict::new(py);
        e.set_item("name", c.name)?;
        e.set_item("velocity", c.velocity)?;
        e.set_item("unit", c.unit)?;
        e.set_item("doc", c.doc)?;
        e.set_item("range", c.range)?;
        coords.append(e)?;
    }
    d.set_item("coordinates", coords)?;
    let inputs = PyList::empty(py);
    for u in info.inputs {
        let e = PyDict::new(py);
        e.set_item("name", u.name)?;
        e.set_item("unit", u.unit)?;
        e.set_item("doc", u.doc)?;
        e.set_item("drives", info.coordinates.get(u.drives).map(|c| c.name))?;
        e.set_item("limits", u.limits)?;
        inputs.append(e)?;
    }
    d.set_item("inputs", inputs)?;
    let params = PyList::empty(py);
    for p in info.params {
        use crane_runtime::model::Admissible;
        let e = PyDict::new(py);
        e.set_item("name", p.name)?;
        e.set_item("default", p.default)?;
        e.set_item("unit", p.unit)?;
        e.set_item("doc", p.doc)?;
        let (kind, lo, hi) = match p.admissible {
            Admissible::Any => ("any", f64::NEG_INFINITY, f64::INFINITY),
            Admissible::Positive => ("positive", 0.0, f64::INFINITY),
            Admissible::Nonnegative => ("nonnegative", 0.0, f64::INFINITY),
            Admissible::Range { lo, hi } => ("range", lo, hi),
        };
        e.set_item("admissible", p.admissible.to_string())?;
        e.set_item("admissible_kind", kind)?;
        e.set_item("bounds", (lo, hi))?;
        params.append(e)?;
    }
    d.set_item("parameters", params)?;
    Ok(d)
}

/// Everything at `n` points: a dict of `(bytes, shape)` arrays with a leading axis `n`.
#[pyfunction]
#[pyo3(signature = (key, params, x, u, n))]
fn _eval<'py>(
    py: Python<'py>,
    key: &str,
    params: Option<Bound<'py, PyAny>>,
    x: &[u8],
    u: &[u8],
    n: usize,
) -> PyResult<Bound<'py, PyDict>> {
    let m = model(key)?;
    let [nq, nx, nu, _] = m.dims();
    let p = convert::number_map(params.as_ref(), "params")?;
    let (xs, us) = (doubles(x, "x", n, nx)?, doubles(u, "u", n, nu)?);
    let out = py.detach(|| {
        guard(|| {
            let mut out = Stacked::default();
            for k in 0..n {
                let e = m
                    .eval(&p, &xs[k * nx..(k + 1) * nx], &us[k * nu..(k + 1) * nu])
                    .map_err(|e| at_row(e, k, n))?;
                out.push("M", e.mass.iter().flatten());
                out.push("Cqd", &e.cqd);
                out.push("G", &e.gravity);
                out.push("f", &e.f);
                out.push("g", e.g.iter().flatten());
                out.push("xdot", &e.xdot);
                out.push("A", e.a.iter().flatten());
                out.push("B", e.b.iter().flatten());
                out.push("points", e.points.iter().flat_map(|(_, r)| r));
            }
            Ok(out)
        })
    })?;
    let np = m.info().points.len();
    let shapes: [(&str, Vec<usize>); 9] = [
        ("M", vec![n, nq, nq]),
        ("Cqd", vec![n, nq]),
        ("G", vec![n, nq]),
        ("f", vec![n, nx]),
        ("g", vec![n, nx, nu]),
        ("xdot", vec![n, nx]),
        ("A", vec![n, nx, nx]),
        ("B", vec![n, nx, nu]),
        ("points", vec![n, np, 3]),
    ];
    let d = PyDict::new(py);
    for (name, shape) in shapes {
        d.set_item(name, array(py, out.get(name), &shape)?)?;
    }
    Ok(d)
}

/// `(A, B)` at `n` points, each with a leading axis `n`.
#[pyfunction]
#[pyo3(signature = (key, params, x, u, n))]
fn _linearize<'py>(
    py: Python<'py>,
    key: &str,
    params: Option<Bound<'py, PyAny>>,
    x: &[u8],
    u: &[u8],
    n: usize,
) -> PyResult<(Bound<'py, PyTuple>, Bound<'py, PyTuple>)> {
    let m = model(key)?;
    let [_, nx, nu, _] = m.dims();
    let p = convert::number_map(params.as_ref(), "params")?;
    let (xs, us) = (doubles(x, "x", n, nx)?, doubles(u, "u", n, nu)?);
    let (a, b) = py.detach(|| {
        guard(|| {
            let (mut a, mut b) = (
                Vec::with_capacity(n * nx * nx),
                Vec::with_capacity(n * nx * nu),
            );
            for k in 0..n {
                let (ak, bk) = m
                    .linearize(&p, &xs[k * nx..(k + 1) * nx], &us[k * nu..(k + 1) * nu])
                    .map_err(|e| at_row(e, k, n))?;
                a.extend(ak.iter().flatten());
                b.extend(bk.iter().flatten());
            }
            Ok((a, b))
        })
    })?;
    Ok((array(py, &a, &[n, nx, nx])?, array(py, &b, &[n, nx, nu])?))
}

/// Arrays of every row of a batch, by name, flat.
#[derive(Default)]
struct Stacked(Vec<(&'static str, Vec<f64>)>);

impl Stacked {
    fn push<'a>(&mut self, name: &'static str, values: impl IntoIterator<Item = &'a f64>) {
        let i = match self.0.iter().position(|(n, _)| *n == name) {
            Some(i) => i,
            None => {
                self.0.push((name, Vec::new()));
                self.0.len() - 1
            }
        };
        self.0[i].1.extend(values);
    }

    fn get(&self, name: &str) -> &[f64] {
        self.0
            .iter()
            .find(|(n, _)| *n == name)
            .map_or(&[], |(_, v)| v.as_slice())
    }
}

/// An error at row `k` of a batch of `n` (the row named when there is more than one).
fn at_row(e: crane::error::Error, k: usize, n: usize) -> crane::error::Error {
    use crane::error::Error;
    if n == 1 {
        return e;
    }
    match e {
        Error::Input(m) => Error::Input(format!("row {k}: {m}")),
        Error::Failed(m) => Error::Failed(format!("row {k}: {m}")),
    }
}

/// Every law on every test (`crane compare`): `(header, [test dict])`, each test with its
/// `runs`, one dict per law (the numbers of `compare.md`) or its error. With `out`, the
/// command line's files are written into that folder too.
#[pyfunction]
#[pyo3(signature = (key, opts, sweep, out=None))]
fn _compare<'py>(
    py: Python<'py>,
    key: &str,
    opts: &Bound<'_, PyDict>,
    sweep: bool,
    out: Option<String>,
) -> PyResult<(String, Bound<'py, PyList>)> {
    let m = model(key)?;
    let o = options(opts)?;
    let (header, tests) = py.detach(|| {
        guard(|| {
            let mut progress = crane::report::Progress::hidden(0);
            let dir = out.map(std::path::PathBuf::from);
            if let Some(dir) = &dir {
                crane::report::publish::prepare_dir(dir)?;
            }
            m.compare_tests(&o, sweep, dir.as_deref(), &mut progress)
        })
    })?;
    Ok((header, convert::comparison_to_py(py, &tests)?))
}

/// What `_compare` runs under the options (see [`convert::compare_plan_to_py`]): the jobs to
/// hand to [`_compare_runs`], anywhere, and then to [`_compare_assemble`].
#[pyfunction]
fn _compare_plan<'py>(
    py: Python<'py>,
    key: &str,
    opts: &Bound<'_, PyDict>,
    sweep: bool,
) -> PyResult<Bound<'py, PyDict>> {
    let m = model(key)?;
    let o = options(opts)?;
    let plan = py.detach(|| guard(|| m.compare_plan(&o, sweep)))?;
    convert::compare_plan_to_py(py, &plan)
}

/// Runs of a comparison (`(test, law, factor)` tuples of the plan), one after the other: a
/// list of dicts, each run the same as in `_compare`.
#[pyfunction]
fn _compare_runs<'py>(
    py: Python<'py>,
    key: &str,
    opts: &Bound<'_, PyDict>,
    jobs: &Bound<'py, PyList>,
) -> PyResult<Bound<'py, PyList>> {
    let m = model(key)?;
    let o = options(opts)?;
    let jobs = convert::compare_jobs_from_py(jobs)?;
    let outcomes = py.detach(|| guard(|| m.compare_runs(&o, &jobs)))?;
    convert::compare_runs_to_py(py, &jobs, &outcomes)
}

/// The comparison of gathered runs (the dicts of `_compare_runs`, every job of the plan once,
/// in any order): `(header, [test dict])`, as `_compare` returns it.
#[pyfunction]
fn _compare_assemble<'py>(
    py: Python<'py>,
    key: &str,
    opts: &Bound<'_, PyDict>,
    sweep: bool,
    runs: &Bound<'py, PyList>,
) -> PyResult<(String, Bound<'py, PyList>)> {
    let m = model(key)?;
    let o = options(opts)?;
    let runs = convert::compare_runs_from_py(runs)?;
    let (plan, tests) = py.detach(|| {
        guard(|| {
            let plan = m.compare_plan(&o, sweep)?;
            let tests = plan.assemble(runs)?;
            Ok((plan, tests))
        })
    })?;
    Ok((plan.header, convert::comparison_to_py(py, &tests)?))
}

/// The study's tests under the options: `[(name, description)]`.
#[pyfunction]
fn _tests(py: Python<'_>, key: &str, opts: &Bound<'_, PyDict>) -> PyResult<Vec<(String, String)>> {
    let m = model(key)?;
    let o = options(opts)?;
    py.detach(|| guard(|| m.tests(&o)))
}

/// One closed-loop test, recorded: a dict of arrays, the summary JSON and the failure.
#[pyfunction]
fn _simulate<'py>(
    py: Python<'py>,
    key: &str,
    test: usize,
    opts: &Bound<'_, PyDict>,
) -> PyResult<Bound<'py, PyDict>> {
    let m = model(key)?;
    let [_, nx, nu, _] = m.dims();
    let mut o = options(opts)?;
    if let Some(dir) = opts.get_item("out")?.filter(|v| !v.is_none()) {
        let dir = std::path::PathBuf::from(dir.extract::<String>()?);
        guard(|| Ok(crane::report::publish::prepare_dir(&dir)?))?;
        o.out_dir = Some(dir);
    }
    let out = py.detach(|| guard(|| m.simulate(test, &o)))?;
    let r = &out.record;
    let n = r.t.len();
    let flat = |rows: &[Vec<f64>]| -> Vec<f64> { rows.iter().flatten().copied().collect() };
    let d = PyDict::new(py);
    d.set_item("t", array(py, &r.t, &[n])?)?;
    d.set_item("x", array(py, &flat(&r.x), &[n, nx])?)?;
    d.set_item("x_hat", array(py, &flat(&r.x_hat), &[n, nx])?)?;
    d.set_item("reference", array(py, &flat(&r.x_d), &[n, nx])?)?;
    d.set_item("u", array(py, &flat(&r.u), &[n, nu])?)?;
    match &r.trace {
        Some((name, v)) => {
            d.set_item("trace_name", name)?;
            d.set_item("trace", array(py, v, &[v.len()])?)?;
        }
        None => {
            d.set_item("trace_name", py.None())?;
            d.set_item("trace", py.None())?;
        }
    }
    d.set_item(
        "summary",
        out.summary.to_json().map_err(|e| to_py_err(e.into()))?,
    )?;
    d.set_item("failure", out.divergence.clone())?;
    d.set_item("test", &r.test)?;
    d.set_item("header", &out.header)?;
    Ok(d)
}

/// Monte Carlo runs `start..stop` of test `test`, one after the other: a list of dicts.
#[pyfunction]
#[allow(clippy::too_many_arguments)]
fn _montecarlo_runs<'py>(
    py: Python<'py>,
    key: &str,
    test: usize,
    spread: f64,
    opts: &Bound<'py, PyDict>,
    start: usize,
    stop: usize,
) -> PyResult<Bound<'py, PyList>> {
    let m = model(key)?;
    let o = options(opts)?;
    let runs = py.detach(|| {
        guard(|| {
            let indices: Vec<usize> = (start..stop).collect();
            m.montecarlo_runs(test, &indices, spread, &o)
        })
    })?;
    convert::mc_runs_to_py(py, &runs)
}

/// The summary of gathered Monte Carlo runs (dicts, any order): `(summary JSON, runs)`.
#[pyfunction]
fn _montecarlo_summary<'py>(
    py: Python<'py>,
    key: &str,
    test: usize,
    spread: f64,
    opts: &Bound<'py, PyDict>,
    runs: &Bound<'py, PyList>,
) -> PyResult<(String, Bound<'py, PyList>)> {
    let m = model(key)?;
    let o = options(opts)?;
    let mut runs = convert::mc_runs_from_py(runs)?;
    crane::montecarlo::check(runs.len(), spread).map_err(to_py_err)?;
    runs.sort_by_key(|r| r.run);
    let summary = py.detach(|| guard(|| m.montecarlo_summary(test, spread, &o, &runs)))?;
    let summary =
        serde_json::to_string(&summary).map_err(|e| ComputationError::new_err(e.to_string()))?;
    Ok((summary, convert::mc_runs_to_py(py, &runs)?))
}

/// `crane montecarlo` on `threads` threads: `(summary JSON, runs)`.
#[pyfunction]
fn _montecarlo<'py>(
    py: Python<'py>,
    key: &str,
    test: usize,
    runs: usize,
    spread: f64,
    threads: usize,
    opts: &Bound<'py, PyDict>,
) -> PyResult<(String, Bound<'py, PyList>)> {
    let m = model(key)?;
    let o = options(opts)?;
    crane::montecarlo::check(runs, spread).map_err(to_py_err)?;
    let out = py.detach(|| guard(|| m.montecarlo(test, runs, spread, threads, &o)))?;
    let summary = serde_json::to_string(&out.summary)
        .map_err(|e| ComputationError::new_err(e.to_string()))?;
    Ok((summary, convert::mc_runs_to_py(py, &out.runs)?))
}

/// The command line's checks of `runs` and `spread`.
#[pyfunction]
fn _check_montecarlo(runs: usize, spread: f64) -> PyResult<()> {
    crane::montecarlo::check(runs, spread).map_err(to_py_err)
}

/// `crane tune`: the report as JSON.
#[pyfunction]
#[pyo3(signature = (key, opts, x=None, u=None))]
fn _tune(
    py: Python<'_>,
    key: &str,
    opts: &Bound<'_, PyDict>,
    x: Option<Vec<f64>>,
    u: Option<Vec<f64>>,
) -> PyResult<String> {
    let o = options(opts)?;
    py.detach(|| guard(|| bridge::tune(key, &o, x.as_deref(), u.as_deref())))
}

/// `--retune`: the closed-loop search, law by law, for weights with which every limited law
/// settles every test on the crane of the options: the weights as `--controller` JSON (the
/// laws whose weights differ in `by_law`), the runs that settled of those made with them, and
/// the sentences of those that did not.
#[pyfunction]
fn _retune(
    py: Python<'_>,
    key: &str,
    opts: &Bound<'_, PyDict>,
) -> PyResult<(String, usize, usize, Vec<String>, usize)> {
    let m = model(key)?;
    let o = options(opts)?;
    py.detach(|| {
        guard(|| {
            let family = crane::study::retune::family();
            let mut progress = crane::report::Progress::hidden(family.len());
            let t = m.retune(&o, &family, &[], &mut progress)?;
            Ok((
                t.controller_json(),
                t.trial.settled,
                t.trial.runs,
                t.trial.failures.clone(),
                t.tried.len(),
            ))
        })
    })
}

/// `A'P + PA + Q - P((2/r) BB' - (1/rho^2) LL')P = 0` for `n` states and `m` inputs:
/// `(P, K)`.
#[pyfunction]
#[allow(clippy::too_many_arguments)]
fn _hinf<'py>(
    py: Python<'py>,
    n: usize,
    m: usize,
    a: &[u8],
    b: &[u8],
    l: &[u8],
    q: &[u8],
    r: f64,
    rho: f64,
) -> PyResult<(Bound<'py, PyTuple>, Bound<'py, PyTuple>)> {
    let a = finite(a, "A", n, n)?;
    let b = finite(b, "B", n, m)?;
    let l = finite(l, "L", n, n)?;
    let q = finite(q, "Q", n, n)?;
    let (p, k) = py.detach(|| guard(|| bridge::hinf(n, m, &a, &b, &l, &q, r, rho)))?;
    Ok((array(py, &p, &[n, n])?, array(py, &k, &[m, n])?))
}

/// The control loop of one test, driven from Python (`crane.Controller`).
#[pyclass(unsendable, module = "crane._crane")]
struct Loop {
    inner: Box<dyn DrivenLoop>,
    ny: usize,
    nx: usize,
}

#[pymethods]
impl Loop {
    #[new]
    fn new(key: &str, test: usize, opts: &Bound<'_, PyDict>) -> PyResult<Self> {
        let m = model(key)?;
        let o = options(opts)?;
        let [_, nx, _, ny] = m.dims();
        let inner = guard(|| m.control_loop(test, &o))?;
        Ok(Loop { inner, ny, nx })
    }

    /// One sampling instant: `(u, x_hat, x_d, rho)`.
    #[pyo3(signature = (y, setpoint=None))]
    fn step<'py>(
        &mut self,
        py: Python<'py>,
        y: &[u8],
        setpoint: Option<&[u8]>,
    ) -> PyResult<Bound<'py, PyDict>> {
        let ys = doubles(y, "y", 1, self.ny)?;
        let sp = setpoint
            .map(|s| doubles(s, "setpoint", 1, self.nx))
            .transpose()?;
        let inner = &mut self.inner;
        let out = guard(|| inner.step(&ys, sp.as_deref()))?;
        let d = PyDict::new(py);
        d.set_item("u", array(py, &out.u, &[out.u.len()])?)?;
        d.set_item("x_hat", array(py, &out.x_hat, &[out.x_hat.len()])?)?;
        d.set_item("x_d", array(py, &out.x_d, &[out.x_d.len()])?)?;
        d.set_item("trace_name", out.trace.map(|(name, _)| name))?;
        d.set_item("trace", out.trace.map(|(_, v)| v))?;
        Ok(d)
    }

    fn reset(&mut self) {
        self.inner.reset();
    }

    #[getter]
    fn t(&self) -> f64 {
        self.inner.time()
    }

    #[getter]
    fn ts(&self) -> f64 {
        self.inner.ts()
    }
}

/// The extension module.
#[pymodule]
fn _crane(m: &Bound<'_, PyModule>) -> PyResult<()> {
    let py = m.py();
    m.add("InputError", py.get_type::<InputError>())?;
    m.add("ComputationError", py.get_type::<ComputationError>())?;
    m.add("HINF_MAX_N", bridge::HINF_MAX_N)?;
    m.add_class::<Loop>()?;
    m.add_function(wrap_pyfunction!(_models, m)?)?;
    m.add_function(wrap_pyfunction!(_info, m)?)?;
    m.add_function(wrap_pyfunction!(_eval, m)?)?;
    m.add_function(wrap_pyfunction!(_linearize, m)?)?;
    m.add_function(wrap_pyfunction!(_tests, m)?)?;
    m.add_function(wrap_pyfunction!(_simulate, m)?)?;
    m.add_function(wrap_pyfunction!(_compare, m)?)?;
    m.add_function(wrap_pyfunction!(_compare_plan, m)?)?;
    m.add_function(wrap_pyfunction!(_compare_runs, m)?)?;
    m.add_function(wrap_pyfunction!(_compare_assemble, m)?)?;
    m.add_function(wrap_pyfunction!(_montecarlo, m)?)?;
    m.add_function(wrap_pyfunction!(_montecarlo_runs, m)?)?;
    m.add_function(wrap_pyfunction!(_montecarlo_summary, m)?)?;
    m.add_function(wrap_pyfunction!(_check_montecarlo, m)?)?;
    m.add_function(wrap_pyfunction!(_tune, m)?)?;
    m.add_function(wrap_pyfunction!(_retune, m)?)?;
    m.add_function(wrap_pyfunction!(_hinf, m)?)?;
    Ok(())
}
