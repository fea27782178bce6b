//! The built-in models, behind one object-safe interface so the command line can pick one by
//! name. Registering a model is one line in [`models`].

use crane_runtime::model::{split_state, CraneModel, Parameters};
use crane_runtime::testing::{self, BatteryReport, CaseComparison, Worst};
use nalgebra::{SMatrix, SVector};
use serde_json::{json, Map, Value};
use std::marker::PhantomData;

/// What the command line can do with any registered model.
pub trait AnyModel: Sync {
    /// The name used on the command line (`--model tower`).
    fn key(&self) -> &'static str;
    /// The model's static description.
    fn info(&self) -> &'static crane_runtime::ModelInfo;
    /// Evaluates everything at one point: the JSON object of `crane eval`.
    fn eval(&self, params: &Map<String, Value>, x: &[f64], u: &[f64]) -> Result<Value, String>;
    /// Runs the battery (finite differences, identities, energy) at `points` random states.
    fn battery(&self, points: usize) -> Result<BatteryReport, String>;
    /// Compares with an independent implementation of the same crane, if there is one.
    fn compare_with_reference(&self, points: usize) -> Option<Result<CaseComparison, String>>;
}

/// A registered model type with its dimensions.
pub struct Registered<M, const NQ: usize, const NX: usize, const NU: usize> {
    key: &'static str,
    reference: Option<fn(usize, u64) -> Result<CaseComparison, String>>,
    _model: PhantomData<fn() -> M>,
}

impl<M, const NQ: usize, const NX: usize, const NU: usize> Registered<M, NQ, NX, NU> {
    /// Registers `M` under `key`.
    pub const fn new(key: &'static str) -> Self {
        Registered { key, reference: None, _model: PhantomData }
    }

    /// Registers `M` with an independent implementation `R` to compare against.
    pub const fn with_reference(
        key: &'static str,
        reference: fn(usize, u64) -> Result<CaseComparison, String>,
    ) -> Self {
        Registered { key, reference: Some(reference), _model: PhantomData }
    }
}

/// Parameters from defaults overridden by a JSON object of name -> number.
pub fn params_from_json<P: Parameters>(overrides: &Map<String, Value>) -> Result<P, String> {
    let mut p = P::default();
    for (name, value) in overrides {
        let v = value
            .as_f64()
            .ok_or_else(|| format!("parameter `{name}` must be a number, got {value}"))?;
        p.set(name, v).map_err(|e| e.to_string())?;
    }
    Ok(p)
}

fn vector<const N: usize>(name: &str, v: &[f64]) -> Result<SVector<f64, N>, String> {
    if v.len() != N {
        return Err(format!("`{name}` must have {N} entries, got {}", v.len()));
    }
    Ok(SVector::from_column_slice(v))
}

fn matrix_json<const R: usize, const C: usize>(m: &SMatrix<f64, R, C>) -> Value {
    Value::from(
        (0..R)
            .map(|i| (0..C).map(|j| m[(i, j)]).collect::<Vec<_>>())
            .collect::<Vec<_>>(),
    )
}

fn vector_json<const N: usize>(v: &SVector<f64, N>) -> Value {
    Value::from(v.as_slice().to_vec())
}

fn frictionless<P: Parameters>(p: &P, info: &crane_runtime::ModelInfo) -> P {
    // Friction parameters are named w1, w2, ... by convention; the energy test needs them off.
    let mut p = p.clone();
    for param in info.params {
        if param.name.starts_with('w') && param.name[1..].chars().all(|c| c.is_ascii_digit()) {
            let _ = p.set(param.name, 0.0);
        }
    }
    p
}

impl<M, const NQ: usize, const NX: usize, const NU: usize> AnyModel for Registered<M, NQ, NX, NU>
where
    M: CraneModel<NQ, NX, NU>,
{
    fn key(&self) -> &'static str {
        self.key
    }

    fn info(&self) -> &'static crane_runtime::ModelInfo {
        M::info()
    }

    fn eval(&self, params: &Map<String, Value>, x: &[f64], u: &[f64]) -> Result<Value, String> {
        let p: M::Params = params_from_json(params)?;
        let x = vector::<NX>("x", x)?;
        let u = vector::<NU>("u", u)?;
        let (q, qd) = split_state::<NQ, NX>(&x);
        let err = |e: crane_runtime::DynamicsError| e.to_string();
        let lin = M::linearize(&p, &x, &u).map_err(err)?;
        let names = M::info().params.iter().map(|i| i.name);
        let params: Map<String, Value> = names.zip(p.values()).map(|(n, v)| (n.to_string(), json!(v))).collect();
        Ok(json!({
            "model": self.key,
            "params": params,
            "x": vector_json(&x),
            "u": vector_json(&u),
            "M": matrix_json(&M::mass_matrix(&p, &q)),
            "Cqd": vector_json(&M::coriolis_qd(&p, &q, &qd)),
            "G": vector_json(&M::gravity(&p, &q)),
            "f": vector_json(&M::f(&p, &x).map_err(err)?),
            "g": matrix_json(&M::g(&p, &x).map_err(err)?),
            "xdot": vector_json(&lin.xdot),
            "A": matrix_json(&lin.a),
            "B": matrix_json(&lin.b),
        }))
    }

    fn battery(&self, points: usize) -> Result<BatteryReport, String> {
        let p = frictionless(&M::Params::default(), M::info());
        // A swinging start with every coordinate moving, inside the declared ranges.
        let mut rng = testing::SplitMix64(7);
        let x0: SVector<f64, NX> = testing::random_state(M::info(), &mut rng);
        testing::battery::<M, NQ, NX, NU>(&p, points, &x0)
    }

    fn compare_with_reference(&self, points: usize) -> Option<Result<CaseComparison, String>> {
        self.reference.map(|f| f(points, 11))
    }
}

fn tower_vs_handwritten(points: usize, seed: u64) -> Result<CaseComparison, String> {
    testing::compare_models::<crate::models::TowerCrane, crane_runtime::handwritten::TowerCrane, 4, 8, 2>(
        &Default::default(),
        points,
        seed,
    )
}

/// Every built-in model. Add yours here (one line).
pub fn models() -> &'static [&'static dyn AnyModel] {
    static MODELS: [&dyn AnyModel; 2] = [
        &Registered::<crate::models::TowerCrane, 4, 8, 2>::with_reference("tower", tower_vs_handwritten),
        &Registered::<crane_runtime::handwritten::TowerCrane, 4, 8, 2>::new("tower-handwritten"),
    ];
    &MODELS
}

/// Looks a model up by its command-line name.
pub fn find(key: &str) -> Result<&'static dyn AnyModel, String> {
    models().iter().copied().find(|m| m.key() == key).ok_or_else(|| {
        let known: Vec<_> = models().iter().map(|m| m.key()).collect();
        format!("unknown model `{key}` (built-in: {})", known.join(", "))
    })
}

/// Formats a worst error for humans.
pub fn describe(w: &Worst) -> String {
    w.to_string()
}
