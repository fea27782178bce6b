//! `crane eval`: everything the model gives at one point: `M`, `C(q, q') q'`, `G`, `f`, `g`,
//! `x'`, the Jacobians `A`, `B` and the named points, at the model's parameters overridden by
//! name.

use crate::error::{failed, Error};
use crate::run::{params_from_map, vector};
use crate::study::UniqueMap;
use crane_runtime::model::{split_state, CraneModel, Parameters};
use nalgebra::{SMatrix, SVector};

/// The model evaluated at one point; matrices row by row.
#[derive(Clone, Debug, PartialEq)]
pub struct Evaluation {
    /// The model's key.
    pub model: String,
    /// Every parameter's value, in the model's order.
    pub params: Vec<(String, f64)>,
    /// The state.
    pub x: Vec<f64>,
    /// The input.
    pub u: Vec<f64>,
    /// The inertia matrix `M(q)`, `NQ x NQ`.
    pub mass: Vec<Vec<f64>>,
    /// `C(q, q') q'`.
    pub cqd: Vec<f64>,
    /// The gravity vector `G(q)`.
    pub gravity: Vec<f64>,
    /// The drift `f(x)`.
    pub f: Vec<f64>,
    /// The input matrix `g(x)`, `NX x NU`.
    pub g: Vec<Vec<f64>>,
    /// `x' = f(x) + g(x) u`.
    pub xdot: Vec<f64>,
    /// `A = d x' / d x`, `NX x NX`.
    pub a: Vec<Vec<f64>>,
    /// `B = d x' / d u`, `NX x NU`.
    pub b: Vec<Vec<f64>>,
    /// The named points by name, `[x, y, z]` in the world frame, z up.
    pub points: Vec<(String, [f64; 3])>,
}

fn rows<const R: usize, const C: usize>(m: &SMatrix<f64, R, C>) -> Vec<Vec<f64>> {
    (0..R)
        .map(|i| (0..C).map(|j| m[(i, j)]).collect())
        .collect()
}

fn entries<const N: usize>(v: &SVector<f64, N>) -> Vec<f64> {
    v.as_slice().to_vec()
}

/// Evaluates model `M` (key `key`) at `x`, `u` with the parameters `params` over the defaults.
pub fn eval<M, const NQ: usize, const NX: usize, const NU: usize>(
    key: &str,
    params: &UniqueMap<f64>,
    x: &[f64],
    u: &[f64],
) -> Result<Evaluation, Error>
where
    M: CraneModel<NQ, NX, NU>,
{
    let p = params_from_map(&M::Params::default(), params)?;
    let x = vector::<NX>("x", x)?;
    let u = vector::<NU>("u", u)?;
    let (q, qd) = split_state::<NQ, NX>(&x);
    let err = |e: crane_runtime::DynamicsError| failed(e.to_string());
    let lin = M::linearize(&p, &x, &u).map_err(err)?;
    let info = M::info();
    let mut at = vec![[0.0; 3]; info.points.len()];
    M::points(&p, &q, &mut at).map_err(err)?;
    Ok(Evaluation {
        model: key.to_string(),
        params: info
            .params
            .iter()
            .map(|d| (d.name.to_string(), p.get(d.name).unwrap_or(f64::NAN)))
            .collect(),
        x: entries(&x),
        u: entries(&u),
        mass: rows(&M::mass_matrix(&p, &q).map_err(err)?),
        cqd: entries(&M::coriolis_qd(&p, &q, &qd).map_err(err)?),
        gravity: entries(&M::gravity(&p, &q).map_err(err)?),
        f: entries(&M::f(&p, &x).map_err(err)?),
        g: rows(&M::g(&p, &x).map_err(err)?),
        xdot: entries(&lin.xdot),
        a: rows(&lin.a),
        b: rows(&lin.b),
        points: info
            .points
            .iter()
            .zip(at)
            .map(|(name, r)| (name.to_string(), r))
            .collect(),
    })
}

/// The Jacobians `A` and `B` of the model at a point, row by row.
pub type Jacobians = (Vec<Vec<f64>>, Vec<Vec<f64>>);

/// The Jacobians `(A, B)` of model `M` at `x`, `u`, row by row.
pub fn linearize<M, const NQ: usize, const NX: usize, const NU: usize>(
    params: &UniqueMap<f64>,
    x: &[f64],
    u: &[f64],
) -> Result<Jacobians, Error>
where
    M: CraneModel<NQ, NX, NU>,
{
    let p = params_from_map(&M::Params::default(), params)?;
    let x = vector::<NX>("x", x)?;
    let u = vector::<NU>("u", u)?;
    let lin = M::linearize(&p, &x, &u).map_err(|e| failed(e.to_string()))?;
    Ok((rows(&lin.a), rows(&lin.b)))
}
