//! Arrays and errors across the boundary: shapes checked, numpy arrays built from flat
//! row-major data, the library's errors as the package's exceptions, panics caught.

use crate::{ComputationError, InputError};
use crane::compare::{CompareJob, ComparePlan, LawResult, TestComparison, TimeQuantiles};
use crane::error::Error;
use crane::montecarlo::McRun;
use crane::study::{Law, UniqueMap};
use pyo3::prelude::*;
use pyo3::types::{PyBool, PyBytes, PyDict, PyFloat, PyInt, PyList, PyTuple};
use std::panic::{catch_unwind, AssertUnwindSafe};

/// The library's error as the package's exception, with the same sentence.
pub fn to_py_err(e: Error) -> PyErr {
    match e {
        Error::Input(m) => InputError::new_err(m),
        Error::Failed(m) => ComputationError::new_err(m),
    }
}

/// Runs `f`, mapping its error to an exception and a panic to a `ComputationError` (a panic
/// is a bug of the library; it must not take the interpreter down).
pub fn guard<T>(f: impl FnOnce() -> Result<T, Error>) -> PyResult<T> {
    match catch_unwind(AssertUnwindSafe(f)) {
        Ok(r) => r.map_err(to_py_err),
        Err(payload) => {
            let why = payload
                .downcast_ref::<&str>()
                .map(|s| s.to_string())
                .or_else(|| payload.downcast_ref::<String>().cloned())
                .unwrap_or_else(|| "no message".to_string());
            Err(ComputationError::new_err(format!(
                "internal error (a panic in the crane library): {why}."
            )))
        }
    }
}

/// A flat row-major array and its shape, as the Python layer rebuilds it
/// (`numpy.frombuffer(data).reshape(shape)`): the bytes of the doubles, exactly.
pub fn array<'py>(py: Python<'py>, v: &[f64], shape: &[usize]) -> PyResult<Bound<'py, PyTuple>> {
    let mut bytes = Vec::with_capacity(v.len() * 8);
    for x in v {
        bytes.extend_from_slice(&x.to_ne_bytes());
    }
    (PyBytes::new(py, &bytes), PyTuple::new(py, shape)?).into_pyobject(py)
}

/// The doubles of a C-contiguous float64 array's bytes, `n x cols` of them.
pub fn doubles(data: &[u8], name: &str, n: usize, cols: usize) -> PyResult<Vec<f64>> {
    if data.len() != n * cols * 8 {
        return Err(InputError::new_err(format!(
            "`{name}` must hold {} doubles ({n} x {cols}), got {} bytes.",
            n * cols,
            data.len()
        )));
    }
    Ok(data
        .chunks_exact(8)
        .map(|c| f64::from_ne_bytes(c.try_into().expect("chunks of 8 bytes")))
        .collect())
}

/// [`doubles`] of a matrix that must be finite.
pub fn finite(data: &[u8], name: &str, rows: usize, cols: usize) -> PyResult<Vec<f64>> {
    let v = doubles(data, name, rows, cols)?;
    if let Some(bad) = v.iter().find(|x| !x.is_finite()) {
        return Err(InputError::new_err(format!(
            "`{name}` must be finite, got {bad}."
        )));
    }
    Ok(v)
}

/// A dict of numbers (parameters, disturbances) read exactly from Python floats and ints;
/// `None` is the empty map.
pub fn number_map(d: Option<&Bound<'_, PyAny>>, name: &str) -> PyResult<UniqueMap<f64>> {
    let mut map = UniqueMap::new();
    let Some(d) = d.filter(|d| !d.is_none()) else {
        return Ok(map);
    };
    let d = d.cast::<PyDict>().map_err(|_| {
        InputError::new_err(format!(
            "--{name} must be a JSON object of numbers: got a {}.",
            type_name(d)
        ))
    })?;
    for (k, v) in d.iter() {
        let key: String = k.extract().map_err(|_| {
            InputError::new_err(format!(
                "--{name} must be a JSON object of numbers: a key is not a string."
            ))
        })?;
        let number = !v.is_instance_of::<PyBool>()
            && (v.is_instance_of::<PyFloat>() || v.is_instance_of::<PyInt>());
        let value: f64 = if number { v.extract().ok() } else { None }.ok_or_else(|| {
            InputError::new_err(format!(
                "--{name} must be a JSON object of numbers: `{key}` is a {}.",
                type_name(&v)
            ))
        })?;
        map.insert(key, value);
    }
    Ok(map)
}

fn type_name(v: &Bound<'_, PyAny>) -> String {
    v.get_type()
        .name()
        .map_or("value".to_string(), |n| n.to_string())
}

/// Monte Carlo runs as Python dicts (exact floats; pickled between processes as they are).
pub fn mc_runs_to_py<'py>(py: Python<'py>, runs: &[McRun]) -> PyResult<Bound<'py, PyList>> {
    let list = PyList::empty(py);
    for r in runs {
        let d = PyDict::new(py);
        d.set_item("run", r.run)?;
        d.set_item("params", r.params.clone())?;
        d.set_item("converged", r.converged)?;
        d.set_item("diverged", r.diverged)?;
        d.set_item("settle_time", r.settle_time)?;
        d.set_item("reason", &r.reason)?;
        list.append(d)?;
    }
    Ok(list)
}

/// Monte Carlo runs from the dicts of [`mc_runs_to_py`].
pub fn mc_runs_from_py(list: &Bound<'_, PyList>) -> PyResult<Vec<McRun>> {
    let bad = |what: String| InputError::new_err(format!("invalid Monte Carlo runs: {what}."));
    list.iter()
        .map(|item| {
            let d = item
                .cast::<PyDict>()
                .map_err(|_| bad("a run is not a dict".into()))?;
            let field = |k: &str| {
                d.get_item(k)?
                    .ok_or_else(|| bad(format!("a run has no `{k}`")))
            };
            Ok(McRun {
                run: field("run")?.extract()?,
                params: field("params")?.extract()?,
                converged: field("converged")?.extract()?,
                diverged: field("diverged")?.extract()?,
                settle_time: field("settle_time")?.extract()?,
                reason: field("reason")?.extract()?,
            })
        })
        .collect()
}

/// The comparison of every law on every test as Python dicts: per test its `test`,
/// `description` and `runs`, one dict per law with the numbers of `compare.md` (`settle`
/// `None` when a coordinate never settled) or the `error` of a run that could not be made.
pub fn comparison_to_py<'py>(
    py: Python<'py>,
    tests: &[TestComparison],
) -> PyResult<Bound<'py, PyList>> {
    let list = PyList::empty(py);
    for t in tests {
        let d = PyDict::new(py);
        d.set_item("test", &t.test)?;
        d.set_item("description", &t.description)?;
        let runs = PyList::empty(py);
        for run in &t.runs {
            let r = PyDict::new(py);
            r.set_item("law", run.law.name())?;
            match &run.outcome {
                Ok(m) => {
                    set_law_result(py, &r, m)?;
                    let sweep = PyList::empty(py);
                    for p in &m.sweep {
                        sweep.append((p.factor, p.excess_energy, p.settle))?;
                    }
                    r.set_item("effort_sweep", sweep)?;
                }
                Err(e) => {
                    r.set_item("error", e)?;
                }
            }
            runs.append(r)?;
        }
        d.set_item("runs", runs)?;
        list.append(d)?;
    }
    Ok(list)
}

/// The numbers of one run of a comparison (the columns of `compare.md`), `error` `None`.
fn set_law_result(py: Python<'_>, r: &Bound<'_, PyDict>, m: &LawResult) -> PyResult<()> {
    r.set_item("settle_time", m.settle)?;
    r.set_item("position_rmse", m.position_rmse)?;
    r.set_item("peak_swing", m.peak_swing)?;
    r.set_item("peak_input", m.peak_input)?;
    r.set_item("control_energy", m.control_energy)?;
    r.set_item("excess_energy", m.excess_energy)?;
    r.set_item("limit_violations", m.limit_violations)?;
    r.set_item("unlimited", m.unlimited)?;
    r.set_item("riccati_failures", m.failed_solves)?;
    r.set_item("rho_backoff_steps", m.backed_off)?;
    r.set_item("stale_gain_steps", m.stale)?;
    r.set_item("diverged", m.diverged.clone())?;
    r.set_item("error", py.None())?;
    Ok(())
}

/// The runs of a comparison, one `(test, law, factor)` tuple each (`test` 0-based, the
/// law's name, the factor of `r`), as [`compare_plan_to_py`] lists them.
pub fn compare_jobs_from_py(list: &Bound<'_, PyList>) -> PyResult<Vec<CompareJob>> {
    list.iter().map(|item| compare_job(&item)).collect()
}

fn compare_job(item: &Bound<'_, PyAny>) -> PyResult<CompareJob> {
    let (test, law, factor): (usize, String, f64) = item.extract().map_err(|_| {
        bad_run(
            "a run must be a (test, law, factor) tuple of an integer >= 0, a law's name \
             and a number"
                .into(),
        )
    })?;
    job_of(test, &law, factor)
}

fn job_of(test: usize, law: &str, factor: f64) -> PyResult<CompareJob> {
    let law = Law::from_name(law)
        .ok_or_else(|| bad_run(format!("unknown law `{law}` (one of {})", Law::names())))?;
    Ok(CompareJob { test, law, factor })
}

/// The plan of a comparison: a dict of its `header`, `tests` (`(name, description)`),
/// `laws` (names), `factors` (of the sweep, but 1) and `jobs` (`(test, law, factor)`).
pub fn compare_plan_to_py<'py>(
    py: Python<'py>,
    plan: &ComparePlan,
) -> PyResult<Bound<'py, PyDict>> {
    let d = PyDict::new(py);
    d.set_item("header", &plan.header)?;
    d.set_item("tests", plan.tests.clone())?;
    d.set_item(
        "laws",
        plan.laws.iter().map(|l| l.name()).collect::<Vec<_>>(),
    )?;
    d.set_item("factors", plan.factors.clone())?;
    let jobs = PyList::empty(py);
    for j in plan.jobs() {
        jobs.append((j.test, j.law.name(), j.factor))?;
    }
    d.set_item("jobs", jobs)?;
    Ok(d)
}

/// The outcomes of runs of a comparison as Python dicts (exact floats; pickled between
/// processes as they are): the job's `test`, `law` and `factor`, then the numbers of
/// [`comparison_to_py`] and the controller's computation time per period `control_time`
/// (`(median, p99, max)` seconds, or `None`), or the `error` of a run that could not be made.
pub fn compare_runs_to_py<'py>(
    py: Python<'py>,
    jobs: &[CompareJob],
    outcomes: &[Result<LawResult, String>],
) -> PyResult<Bound<'py, PyList>> {
    let list = PyList::empty(py);
    for (job, outcome) in jobs.iter().zip(outcomes) {
        let d = PyDict::new(py);
        d.set_item("test", job.test)?;
        d.set_item("law", job.law.name())?;
        d.set_item("factor", job.factor)?;
        match outcome {
            Ok(m) => {
                set_law_result(py, &d, m)?;
                d.set_item(
                    "control_time",
                    m.control_time.map(|q| (q.median, q.p99, q.max)),
                )?;
            }
            Err(e) => d.set_item("error", e)?,
        }
        list.append(d)?;
    }
    Ok(list)
}

/// The outcomes of [`compare_runs_to_py`], back.
pub fn compare_runs_from_py(
    list: &Bound<'_, PyList>,
) -> PyResult<Vec<(CompareJob, Result<LawResult, String>)>> {
    list.iter()
        .map(|item| {
            let d = item
                .cast::<PyDict>()
                .map_err(|_| bad_run("a run is not a dict".into()))?;
            let job = job_of(
                field(d, "test", "an integer >= 0")?,
                &field::<String>(d, "law", "a law's name")?,
                field(d, "factor", "a number")?,
            )?;
            if let Some(e) = d.get_item("error")?.filter(|e| !e.is_none()) {
                let e: String = e
                    .extract()
                    .map_err(|_| bad_run("the `error` of a run is not a string".into()))?;
                return Ok((job, Err(e)));
            }
            let control_time: Option<(f64, f64, f64)> =
                field(d, "control_time", "three numbers or None")?;
            let result = LawResult {
                settle: field(d, "settle_time", "a number or None")?,
                position_rmse: field(d, "position_rmse", "a number")?,
                peak_swing: field(d, "peak_swing", "a number")?,
                peak_input: field(d, "peak_input", "a number")?,
                control_energy: field(d, "control_energy", "a number")?,
                failed_solves: field(d, "riccati_failures", "a count or None")?,
                backed_off: field(d, "rho_backoff_steps", "a count or None")?,
                stale: field(d, "stale_gain_steps", "a count or None")?,
                diverged: field(d, "diverged", "a string or None")?,
                excess_energy: field(d, "excess_energy", "a number")?,
                limit_violations: field(d, "limit_violations", "a count")?,
                unlimited: field(d, "unlimited", "a bool")?,
                control_time: control_time.map(|(median, p99, max)| TimeQuantiles {
                    median,
                    p99,
                    max,
                }),
                sweep: Vec::new(),
            };
            Ok((job, Ok(result)))
        })
        .collect()
}

fn bad_run(what: String) -> PyErr {
    InputError::new_err(format!("invalid comparison runs: {what}."))
}

/// Field `k` of a run's dict, as `T` (`what` names the type for the message).
fn field<'py, T>(d: &Bound<'py, PyDict>, k: &str, what: &str) -> PyResult<T>
where
    T: for<'a> FromPyObject<'a, 'py>,
{
    let v = d
        .get_item(k)?
        .ok_or_else(|| bad_run(format!("a run has no `{k}`")))?;
    v.extract::<T>()
        .map_err(|_| bad_run(format!("the `{k}` of a run is not {what}")))
}
