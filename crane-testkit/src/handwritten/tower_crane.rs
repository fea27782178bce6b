//! The 4-DOF tower crane of the paper (Section 2), written by hand with nalgebra.
//!
//! This is what a user would write without the generator, and the baseline of the benches.
//! The entries are derived from the geometry (jib frame turning by `phi`, trolley at
//! `(eta, 0, 0)`, payload at `(eta + L s1 c2, L s2, -L c1 c2)`), which corrects the printed
//! slips of the paper's eqs. (2)-(5) (m13, m14, m33, m34, G3 and the Coriolis rows).
//!
//! Generic over [`Real`], so `f64` gives values and [`Dual`] gives the Jacobian.

use super::cholesky::cholesky_solve;
use crane_runtime::dual::{seed, unseed, Dual, Real};
use crane_runtime::model::{
    check_inputs, finite_output, join_state, split_state, Admissible, CoordinateInfo, CraneModel,
    DynamicsError, GenericLagrangian, InputInfo, Linearization, ModelInfo, ParamInfo, Parameters,
};
use nalgebra::{Matrix4, SMatrix, SVector, Vector4};

/// Parameters of the tower crane (SI units).
#[allow(non_snake_case)]
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct TowerCraneParams {
    /// Trolley mass, kg.
    pub M: f64,
    /// Payload mass, kg.
    pub m: f64,
    /// Rope length, m.
    pub L: f64,
    /// Jib inertia about the tower axis, kg m^2.
    pub J: f64,
    /// Gravitational acceleration, m/s^2.
    pub g: f64,
    /// Viscous friction of the slew, N m s.
    pub w1: f64,
    /// Viscous friction of the trolley, N s/m.
    pub w2: f64,
    /// Viscous damping of the swing delta1, N m s.
    pub w3: f64,
    /// Viscous damping of the swing delta2, N m s.
    pub w4: f64,
}

impl Default for TowerCraneParams {
    fn default() -> Self {
        TowerCraneParams {
            M: 2.0,
            m: 1.0,
            L: 1.0,
            J: 5.0,
            g: 9.81,
            w1: 0.5,
            w2: 0.5,
            w3: 0.1,
            w4: 0.1,
        }
    }
}

impl TowerCraneParams {
    fn field_mut(&mut self, index: usize) -> Option<&mut f64> {
        Some(match index {
            0 => &mut self.M,
            1 => &mut self.m,
            2 => &mut self.L,
            3 => &mut self.J,
            4 => &mut self.g,
            5 => &mut self.w1,
            6 => &mut self.w2,
            7 => &mut self.w3,
            8 => &mut self.w4,
            _ => return None,
        })
    }
}

impl Parameters for TowerCraneParams {
    fn declared() -> &'static [ParamInfo] {
        &PARAMS
    }
    fn value(&self, index: usize) -> Option<f64> {
        self.clone().field_mut(index).map(|v| *v)
    }
    fn value_mut(&mut self, index: usize) -> Option<&mut f64> {
        self.field_mut(index)
    }
}

/// The hand-written tower crane.
#[derive(Clone, Copy, Debug, Default)]
pub struct TowerCrane;

/// `M(q)` (paper eq. 2, corrected).
pub fn mass_matrix<T: Real + nalgebra::Scalar>(p: &TowerCraneParams, q: &Vector4<T>) -> Matrix4<T> {
    let c = |v: f64| T::from(v);
    let (eta, d1, d2) = (q[1], q[2], q[3]);
    let (s1, c1, s2, c2) = (d1.sin(), d1.cos(), d2.sin(), d2.cos());
    let (m, l) = (c(p.m), c(p.L));
    let reach = eta + l * s1 * c2;
    let m11 = c(p.J) + c(p.M) * eta.sq() + m * (l.sq() * s2.sq() + reach.sq());
    let m12 = -m * l * s2;
    let m13 = -m * l.sq() * c1 * s2 * c2;
    let m14 = m * l * (eta * c2 + l * s1);
    let m22 = c(p.M) + m;
    let m23 = m * l * c1 * c2;
    let m24 = -m * l * s1 * s2;
    let m33 = m * l.sq() * c2.sq();
    let m34 = c(0.0);
    let m44 = m * l.sq();
    Matrix4::new(
        m11, m12, m13, m14, //
        m12, m22, m23, m24, //
        m13, m23, m33, m34, //
        m14, m24, m34, m44,
    )
}

/// `dM/dq_k` for `k = 0..4` (`dM/dphi = 0`): the input of the Christoffel symbols.
fn mass_matrix_partials<T: Real + nalgebra::Scalar>(
    p: &TowerCraneParams,
    q: &Vector4<T>,
) -> [Matrix4<T>; 4] {
    let c = |v: f64| T::from(v);
    let z = c(0.0);
    let (eta, d1, d2) = (q[1], q[2], q[3]);
    let (s1, c1, s2, c2) = (d1.sin(), d1.cos(), d2.sin(), d2.cos());
    let (m, l) = (c(p.m), c(p.L));
    let reach = eta + l * s1 * c2;
    let sym = |e: [[T; 4]; 4]| Matrix4::from_fn(|i, j| if i <= j { e[i][j] } else { e[j][i] });
    let d_eta = sym([
        [c(2.0) * (c(p.M) * eta + m * reach), z, z, m * l * c2],
        [z, z, z, z],
        [z, z, z, z],
        [z, z, z, z],
    ]);
    let d_d1 = sym([
        [
            c(2.0) * m * reach * l * c1 * c2,
            z,
            m * l.sq() * s1 * s2 * c2,
            m * l.sq() * c1,
        ],
        [z, z, -m * l * s1 * c2, -m * l * c1 * s2],
        [z, z, z, z],
        [z, z, z, z],
    ]);
    let d_d2 = sym([
        [
            c(2.0) * m * (l.sq() * s2 * c2 - reach * l * s1 * s2),
            -m * l * c2,
            -m * l.sq() * c1 * (c2.sq() - s2.sq()),
            -m * l * eta * s2,
        ],
        [z, z, -m * l * c1 * s2, -m * l * s1 * c2],
        [z, z, c(-2.0) * m * l.sq() * s2 * c2, z],
        [z, z, z, z],
    ]);
    [Matrix4::from_element(z), d_eta, d_d1, d_d2]
}

/// `C(q, q') q' = M' q' - 1/2 [q' (dM/dq_k) q']_k` (Christoffel symbols of the first kind).
pub fn coriolis_qd<T: Real + nalgebra::Scalar>(
    p: &TowerCraneParams,
    q: &Vector4<T>,
    qd: &Vector4<T>,
) -> Vector4<T> {
    let dm = mass_matrix_partials(p, q);
    let mdot =
        Matrix4::from_fn(|i, j| (0..4).fold(T::from(0.0), |acc, k| acc + dm[k][(i, j)] * qd[k]));
    let mdot_qd = matvec(&mdot, qd);
    Vector4::from_fn(|k, _| mdot_qd[k] - T::from(0.5) * dot(qd, &matvec(&dm[k], qd)))
}

fn matvec<T: Real + nalgebra::Scalar>(m: &Matrix4<T>, v: &Vector4<T>) -> Vector4<T> {
    Vector4::from_fn(|i, _| (0..4).fold(T::from(0.0), |acc, j| acc + m[(i, j)] * v[j]))
}

fn dot<T: Real + nalgebra::Scalar>(a: &Vector4<T>, b: &Vector4<T>) -> T {
    (0..4).fold(T::from(0.0), |acc, i| acc + a[i] * b[i])
}

/// `G(q) = dV/dq`, `V = -m g L cos(delta1) cos(delta2)`.
pub fn gravity<T: Real + nalgebra::Scalar>(p: &TowerCraneParams, q: &Vector4<T>) -> Vector4<T> {
    let mgl = T::from(p.m * p.g * p.L);
    let (d1, d2) = (q[2], q[3]);
    let z = T::from(0.0);
    Vector4::new(z, z, mgl * d1.sin() * d2.cos(), mgl * d1.cos() * d2.sin())
}

/// Viscous friction `d = [w1 phi', w2 eta', w3 delta1', w4 delta2']`.
pub fn dissipation<T: Real + nalgebra::Scalar>(
    p: &TowerCraneParams,
    qd: &Vector4<T>,
) -> Vector4<T> {
    let w = [p.w1, p.w2, p.w3, p.w4];
    Vector4::from_fn(|i, _| T::from(w[i]) * qd[i])
}

/// `x' = f(x) + g(x) u`: `q'' = M^-1 (S u - C q' - G - d)` by a Cholesky solve.
pub fn xdot<T: Real + nalgebra::Scalar>(
    p: &TowerCraneParams,
    x: &SVector<T, 8>,
    u: &SVector<T, 2>,
) -> Result<SVector<T, 8>, DynamicsError> {
    let q = Vector4::from_fn(|i, _| x[2 * i]);
    let qd = Vector4::from_fn(|i, _| x[2 * i + 1]);
    let z = T::from(0.0);
    let (cqd, grav, diss) = (coriolis_qd(p, &q, &qd), gravity(p, &q), dissipation(p, &qd));
    let applied = [u[0], u[1], z, z];
    let forces = Vector4::from_fn(|i, _| applied[i] - cqd[i] - grav[i] - diss[i]);
    let qdd = cholesky_solve(&mass_matrix(p, &q), &forces)?;
    Ok(SVector::<T, 8>::from_fn(|i, _| {
        if i % 2 == 0 {
            qd[i / 2]
        } else {
            qdd[i / 2]
        }
    }))
}

static COORDINATES: [CoordinateInfo; 4] = [
    CoordinateInfo {
        name: "phi",
        velocity: "dphi",
        unit: "rad",
        doc: "slew angle of the jib",
        range: (-std::f64::consts::PI, std::f64::consts::PI),
    },
    CoordinateInfo {
        name: "eta",
        velocity: "deta",
        unit: "m",
        doc: "trolley position along the jib",
        range: (0.2, 3.0),
    },
    CoordinateInfo {
        name: "delta1",
        velocity: "ddelta1",
        unit: "rad",
        doc: "payload swing in the jib plane",
        range: (-1.2, 1.2),
    },
    CoordinateInfo {
        name: "delta2",
        velocity: "ddelta2",
        unit: "rad",
        doc: "payload swing across the jib",
        range: (-1.2, 1.2),
    },
];

static INPUTS: [InputInfo; 2] = [
    InputInfo {
        name: "tau1",
        drives: 0,
        unit: "N m",
        doc: "slew torque",
        limits: None,
    },
    InputInfo {
        name: "tau2",
        drives: 1,
        unit: "N",
        doc: "trolley force",
        limits: None,
    },
];

static PARAMS: [ParamInfo; 9] = [
    ParamInfo {
        name: "M",
        default: 2.0,
        unit: "kg",
        doc: "trolley mass",
        admissible: Admissible::Positive,
    },
    ParamInfo {
        name: "m",
        default: 1.0,
        unit: "kg",
        doc: "payload mass",
        admissible: Admissible::Positive,
    },
    ParamInfo {
        name: "L",
        default: 1.0,
        unit: "m",
        doc: "rope length",
        admissible: Admissible::Positive,
    },
    ParamInfo {
        name: "J",
        default: 5.0,
        unit: "kg m^2",
        doc: "jib inertia",
        admissible: Admissible::Positive,
    },
    ParamInfo {
        name: "g",
        default: 9.81,
        unit: "m/s^2",
        doc: "gravitational acceleration",
        admissible: Admissible::Positive,
    },
    ParamInfo {
        name: "w1",
        default: 0.5,
        unit: "N m s",
        doc: "slew friction",
        admissible: Admissible::Nonnegative,
    },
    ParamInfo {
        name: "w2",
        default: 0.5,
        unit: "N s/m",
        doc: "trolley friction",
        admissible: Admissible::Nonnegative,
    },
    ParamInfo {
        name: "w3",
        default: 0.1,
        unit: "N m s",
        doc: "swing damping delta1",
        admissible: Admissible::Nonnegative,
    },
    ParamInfo {
        name: "w4",
        default: 0.1,
        unit: "N m s",
        doc: "swing damping delta2",
        admissible: Admissible::Nonnegative,
    },
];

static INFO: ModelInfo = ModelInfo {
    name: "tower_crane_handwritten",
    doc: "4-DOF tower crane, hand-written with nalgebra (benchmark baseline)",
    coordinates: &COORDINATES,
    states: &[
        "phi", "dphi", "eta", "deta", "delta1", "ddelta1", "delta2", "ddelta2",
    ],
    inputs: &INPUTS,
    params: &PARAMS,
    outputs: &[0, 2, 4, 6],
    points: &["trolley", "payload"],
    source_path: file!(),
    source: "",
    generated: "",
};

impl CraneModel<4, 8, 2> for TowerCrane {
    type Params = TowerCraneParams;

    fn info() -> &'static ModelInfo {
        &INFO
    }

    fn mass_matrix(p: &Self::Params, q: &Vector4<f64>) -> Result<Matrix4<f64>, DynamicsError> {
        check_inputs(q.as_slice())?;
        finite_output("M", mass_matrix(p, q))
    }

    fn coriolis_qd(
        p: &Self::Params,
        q: &Vector4<f64>,
        qd: &Vector4<f64>,
    ) -> Result<Vector4<f64>, DynamicsError> {
        check_inputs(q.as_slice())?;
        check_inputs(qd.as_slice())?;
        finite_output("C q'", coriolis_qd(p, q, qd))
    }

    fn gravity(p: &Self::Params, q: &Vector4<f64>) -> Result<Vector4<f64>, DynamicsError> {
        check_inputs(q.as_slice())?;
        finite_output("G", gravity(p, q))
    }

    fn dissipation(
        p: &Self::Params,
        q: &Vector4<f64>,
        qd: &Vector4<f64>,
    ) -> Result<Vector4<f64>, DynamicsError> {
        check_inputs(q.as_slice())?;
        check_inputs(qd.as_slice())?;
        finite_output("d", dissipation(p, qd))
    }

    fn potential(p: &Self::Params, q: &Vector4<f64>) -> Result<Option<f64>, DynamicsError> {
        check_inputs(q.as_slice())?;
        let v = -p.m * p.g * p.L * q[2].cos() * q[3].cos();
        match v.is_finite() {
            true => Ok(Some(v)),
            false => Err(DynamicsError::NonFiniteOutput { what: "V" }),
        }
    }

    fn input_map() -> SMatrix<f64, 4, 2> {
        SMatrix::<f64, 4, 2>::new(1.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 0.0)
    }

    fn f(p: &Self::Params, x: &SVector<f64, 8>) -> Result<SVector<f64, 8>, DynamicsError> {
        check_inputs(x.as_slice())?;
        finite_output("f", xdot(p, x, &SVector::zeros())?)
    }

    fn g(p: &Self::Params, x: &SVector<f64, 8>) -> Result<SMatrix<f64, 8, 2>, DynamicsError> {
        check_inputs(x.as_slice())?;
        let (q, _qd): (Vector4<f64>, Vector4<f64>) = split_state(x);
        let m = mass_matrix(p, &q);
        let mut g = SMatrix::<f64, 8, 2>::zeros();
        for j in 0..2 {
            let col = cholesky_solve(&m, &Self::input_map().column(j).into_owned())?;
            let zero = Vector4::zeros();
            g.set_column(j, &join_state::<4, 8>(&zero, &col));
        }
        finite_output("g", g)
    }

    fn xdot(
        p: &Self::Params,
        x: &SVector<f64, 8>,
        u: &SVector<f64, 2>,
    ) -> Result<SVector<f64, 8>, DynamicsError> {
        check_inputs(x.as_slice())?;
        check_inputs(u.as_slice())?;
        finite_output("x'", xdot(p, x, u)?)
    }

    fn linearize(
        p: &Self::Params,
        x: &SVector<f64, 8>,
        u: &SVector<f64, 2>,
    ) -> Result<Linearization<8, 2>, DynamicsError> {
        check_inputs(u.as_slice())?;
        let b = Self::g(p, x)?;
        let xd = SVector::<Dual<8>, 8>::from(seed(x));
        let ud = u.map(Dual::<8>::constant);
        let out = xdot(p, &xd, &ud)?;
        let (xdot, a) = unseed(&out.into());
        Ok(Linearization {
            xdot: finite_output("x'", xdot)?,
            a: finite_output("A", a)?,
            b: finite_output("B", b)?,
        })
    }

    fn points(
        p: &Self::Params,
        q: &Vector4<f64>,
        out: &mut [[f64; 3]],
    ) -> Result<(), DynamicsError> {
        check_inputs(q.as_slice())?;
        let (r, _) = points(p, q);
        write_points(&r, out, "points", |v| v.iter().all(|x| x.is_finite()))
    }

    fn point_jacobian(
        p: &Self::Params,
        q: &Vector4<f64>,
        out: &mut [[[f64; 4]; 3]],
    ) -> Result<(), DynamicsError> {
        check_inputs(q.as_slice())?;
        let (_, j) = points(p, q);
        write_points(&j, out, "point Jacobian", |v| {
            v.iter().flatten().all(|x| x.is_finite())
        })
    }
}

/// The trolley and the payload in the world frame (z up) and their Jacobians w.r.t.
/// `q = [phi, eta, delta1, delta2]`, written out from the geometry: in the jib frame the
/// trolley is at `(eta, 0, 0)` and the payload at `(a, b, z) = (eta + L s1 c2, L s2, -L c1 c2)`;
/// the jib frame turns by `phi` about z, so a point `(a, b, z)` is at
/// `(a cos phi - b sin phi, a sin phi + b cos phi, z)`.
#[allow(clippy::type_complexity)]
fn points(p: &TowerCraneParams, q: &Vector4<f64>) -> ([[f64; 3]; 2], [[[f64; 4]; 3]; 2]) {
    let (sp, cp) = q[0].sin_cos();
    let eta = q[1];
    let (s1, c1) = q[2].sin_cos();
    let (s2, c2) = q[3].sin_cos();
    let l = p.L;
    let (a, b, z) = (eta + l * s1 * c2, l * s2, -l * c1 * c2);
    let world = |a: f64, b: f64, z: f64| [a * cp - b * sp, a * sp + b * cp, z];
    // d(world)/d(phi) of a point fixed in the jib frame.
    let turn = |a: f64, b: f64| [-a * sp - b * cp, a * cp - b * sp, 0.0];
    // The turn is linear, so for the other coordinates the world-frame partials are the
    // jib-frame partials (da, db, dz) turned: `world(da, db, dz)`.
    let transpose = |cols: [[f64; 3]; 4]| -> [[f64; 4]; 3] {
        core::array::from_fn(|r| core::array::from_fn(|j| cols[j][r]))
    };
    let trolley = world(eta, 0.0, 0.0);
    let payload = world(a, b, z);
    let j_trolley = transpose([turn(eta, 0.0), world(1.0, 0.0, 0.0), [0.0; 3], [0.0; 3]]);
    let j_payload = transpose([
        turn(a, b),
        world(1.0, 0.0, 0.0),
        world(l * c1 * c2, 0.0, l * s1 * c2),
        world(-l * s1 * s2, l * c2, l * c1 * s2),
    ]);
    ([trolley, payload], [j_trolley, j_payload])
}

/// Copies `values` into `out`, which must have the same length, checking them finite.
fn write_points<T: Copy>(
    values: &[T],
    out: &mut [T],
    what: &'static str,
    finite: impl Fn(&T) -> bool,
) -> Result<(), DynamicsError> {
    if out.len() != values.len() {
        return Err(DynamicsError::OutputLength {
            expected: values.len(),
            got: out.len(),
        });
    }
    if !values.iter().all(finite) {
        return Err(DynamicsError::NonFiniteOutput { what });
    }
    out.copy_from_slice(values);
    Ok(())
}

/// The generic functions above on arrays (what the battery's dual path evaluates).
impl GenericLagrangian<4, 8, 2> for TowerCrane {
    fn mass_matrix_generic<T: Real>(p: &TowerCraneParams, q: &[T; 4]) -> [[T; 4]; 4] {
        mass_matrix(p, &Vector4::from(*q)).transpose().into()
    }

    fn coriolis_qd_generic<T: Real>(p: &TowerCraneParams, q: &[T; 4], qd: &[T; 4]) -> [T; 4] {
        coriolis_qd(p, &Vector4::from(*q), &Vector4::from(*qd)).into()
    }

    fn gravity_generic<T: Real>(p: &TowerCraneParams, q: &[T; 4]) -> [T; 4] {
        gravity(p, &Vector4::from(*q)).into()
    }

    fn dissipation_generic<T: Real>(p: &TowerCraneParams, _q: &[T; 4], qd: &[T; 4]) -> [T; 4] {
        dissipation(p, &Vector4::from(*qd)).into()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The Christoffel C must make M' - 2C skew: q' (M' - 2C) q' = 0, i.e. q' M' q' = 2 q' C q'.
    #[test]
    fn coriolis_power_identity() {
        let p = TowerCraneParams::default();
        let q = Vector4::new(0.3, 1.4, -0.5, 0.7);
        let qd = Vector4::new(0.4, -0.2, 0.9, -1.1);
        let dm = mass_matrix_partials(&p, &q);
        let mdot: Matrix4<f64> = (0..4).map(|k| dm[k] * qd[k]).sum();
        let lhs = qd.dot(&(mdot * qd));
        let rhs = 2.0 * qd.dot(&coriolis_qd(&p, &q, &qd));
        assert!((lhs - rhs).abs() < 1e-12 * lhs.abs().max(1.0));
    }

    /// The hand-coded partials of M against central differences.
    #[test]
    fn mass_partials_match_finite_differences() {
        let p = TowerCraneParams::default();
        let q = Vector4::new(0.3, 1.4, -0.5, 0.7);
        let dm = mass_matrix_partials(&p, &q);
        for k in 0..4 {
            let h = 1e-6;
            let mut qp = q;
            let mut qm = q;
            qp[k] += h;
            qm[k] -= h;
            let fd = (mass_matrix(&p, &qp) - mass_matrix(&p, &qm)) / (2.0 * h);
            assert!((fd - dm[k]).amax() < 1e-8, "dM/dq{k}");
        }
    }
}
