//! Small models with known answers for the tests: a linear oscillator with a closed-form
//! transition matrix, a model that loses control authority, and a pendulum on an arm.

use crane_runtime::model::{
    CoordinateInfo, CraneModel, DynamicsError, InputInfo, Linearization, ModelInfo, ParamInfo,
    Parameters, UnknownParameter,
};
use nalgebra::{SMatrix, SVector};

/// Parameters of the oscillator `q'' + c q' + w^2 q = u`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct OscParams {
    pub w: f64,
    pub c: f64,
}

impl Default for OscParams {
    fn default() -> Self {
        OscParams { w: 2.0, c: 0.0 }
    }
}

impl Parameters for OscParams {
    fn values(&self) -> Vec<f64> {
        vec![self.w, self.c]
    }
    fn get(&self, name: &str) -> Option<f64> {
        match name {
            "w" => Some(self.w),
            "c" => Some(self.c),
            _ => None,
        }
    }
    fn set(&mut self, name: &str, value: f64) -> Result<(), UnknownParameter> {
        match name {
            "w" => self.w = value,
            "c" => self.c = value,
            _ => {
                return Err(UnknownParameter {
                    name: name.to_string(),
                    known: vec!["w", "c"],
                })
            }
        }
        Ok(())
    }
}

/// A unit mass on a spring: linear, so the filter's nonlinear propagation is `Phi x + Gamma u`.
#[derive(Clone, Copy, Debug, Default)]
pub struct Oscillator;

static OSC_INFO: ModelInfo = ModelInfo {
    name: "oscillator",
    doc: "unit mass on a linear spring",
    coordinates: &[CoordinateInfo {
        name: "q",
        velocity: "dq",
        unit: "m",
        doc: "position",
        range: (-1.0, 1.0),
    }],
    states: &["q", "dq"],
    inputs: &[InputInfo {
        name: "u",
        drives: 0,
        unit: "N",
        doc: "force",
        limits: None,
    }],
    params: &[
        ParamInfo {
            name: "w",
            default: 2.0,
            unit: "rad/s",
            doc: "natural frequency",
        },
        ParamInfo {
            name: "c",
            default: 0.0,
            unit: "1/s",
            doc: "damping",
        },
    ],
    outputs: &[0],
    source_path: "",
    source: "",
    generated: "",
};

impl CraneModel<1, 2, 1> for Oscillator {
    type Params = OscParams;
    fn info() -> &'static ModelInfo {
        &OSC_INFO
    }
    fn mass_matrix(_: &OscParams, _: &SVector<f64, 1>) -> SMatrix<f64, 1, 1> {
        SMatrix::identity()
    }
    fn coriolis_qd(_: &OscParams, _: &SVector<f64, 1>, _: &SVector<f64, 1>) -> SVector<f64, 1> {
        SVector::zeros()
    }
    fn gravity(p: &OscParams, q: &SVector<f64, 1>) -> SVector<f64, 1> {
        q * (p.w * p.w)
    }
    fn dissipation(p: &OscParams, _: &SVector<f64, 1>, qd: &SVector<f64, 1>) -> SVector<f64, 1> {
        qd * p.c
    }
    fn potential(p: &OscParams, q: &SVector<f64, 1>) -> Option<f64> {
        Some(0.5 * p.w * p.w * q[0] * q[0])
    }
    fn input_map() -> SMatrix<f64, 1, 1> {
        SMatrix::identity()
    }
    fn f(p: &OscParams, x: &SVector<f64, 2>) -> Result<SVector<f64, 2>, DynamicsError> {
        if !x.iter().all(|v| v.is_finite()) {
            return Err(DynamicsError::NonFinite);
        }
        Ok(SVector::<f64, 2>::new(x[1], -p.w * p.w * x[0] - p.c * x[1]))
    }
    fn g(_: &OscParams, _: &SVector<f64, 2>) -> Result<SMatrix<f64, 2, 1>, DynamicsError> {
        Ok(SMatrix::<f64, 2, 1>::new(0.0, 1.0))
    }
    fn xdot(
        p: &OscParams,
        x: &SVector<f64, 2>,
        u: &SVector<f64, 1>,
    ) -> Result<SVector<f64, 2>, DynamicsError> {
        Ok(Self::f(p, x)? + Self::g(p, x)? * u)
    }
    fn linearize(
        p: &OscParams,
        x: &SVector<f64, 2>,
        u: &SVector<f64, 1>,
    ) -> Result<Linearization<2, 1>, DynamicsError> {
        Ok(Linearization {
            xdot: Self::xdot(p, x, u)?,
            a: SMatrix::<f64, 2, 2>::new(0.0, 1.0, -p.w * p.w, -p.c),
            b: Self::g(p, x)?,
        })
    }
}

/// Exact ZOH discretization of the undamped oscillator: `(Phi, Gamma)`.
pub fn oscillator_zoh(w: f64, ts: f64) -> (SMatrix<f64, 2, 2>, SVector<f64, 2>) {
    let (s, c) = (w * ts).sin_cos();
    (
        SMatrix::<f64, 2, 2>::new(c, s / w, -w * s, c),
        SVector::<f64, 2>::new((1.0 - c) / (w * w), s / w),
    )
}

/// `q'' = q + b(q) u` with `b = 1` for `q < 1` and `b = 0` beyond: unstable, and not
/// stabilizable once `q >= 1`, so the Riccati equation has no stabilizing solution there.
#[derive(Clone, Copy, Debug, Default)]
pub struct LosesControl;

static LOSES_INFO: ModelInfo = ModelInfo {
    name: "loses_control",
    doc: "unstable point mass whose actuator stops acting beyond q = 1",
    coordinates: &[CoordinateInfo {
        name: "q",
        velocity: "dq",
        unit: "m",
        doc: "position",
        range: (-1.0, 2.0),
    }],
    states: &["q", "dq"],
    inputs: &[InputInfo {
        name: "u",
        drives: 0,
        unit: "N",
        doc: "force",
        limits: Some((-5.0, 5.0)),
    }],
    params: &[],
    outputs: &[0],
    source_path: "",
    source: "",
    generated: "",
};

fn loses_b(x: &SVector<f64, 2>) -> f64 {
    if x[0] < 1.0 {
        1.0
    } else {
        0.0
    }
}

impl CraneModel<1, 2, 1> for LosesControl {
    type Params = OscParams;
    fn info() -> &'static ModelInfo {
        &LOSES_INFO
    }
    fn mass_matrix(_: &OscParams, _: &SVector<f64, 1>) -> SMatrix<f64, 1, 1> {
        SMatrix::identity()
    }
    fn coriolis_qd(_: &OscParams, _: &SVector<f64, 1>, _: &SVector<f64, 1>) -> SVector<f64, 1> {
        SVector::zeros()
    }
    fn gravity(_: &OscParams, q: &SVector<f64, 1>) -> SVector<f64, 1> {
        -q
    }
    fn dissipation(_: &OscParams, _: &SVector<f64, 1>, _: &SVector<f64, 1>) -> SVector<f64, 1> {
        SVector::zeros()
    }
    fn potential(_: &OscParams, q: &SVector<f64, 1>) -> Option<f64> {
        Some(-0.5 * q[0] * q[0])
    }
    fn input_map() -> SMatrix<f64, 1, 1> {
        SMatrix::identity()
    }
    fn f(_: &OscParams, x: &SVector<f64, 2>) -> Result<SVector<f64, 2>, DynamicsError> {
        if !x.iter().all(|v| v.is_finite()) {
            return Err(DynamicsError::NonFinite);
        }
        Ok(SVector::<f64, 2>::new(x[1], x[0]))
    }
    fn g(_: &OscParams, x: &SVector<f64, 2>) -> Result<SMatrix<f64, 2, 1>, DynamicsError> {
        Ok(SMatrix::<f64, 2, 1>::new(0.0, loses_b(x)))
    }
    fn xdot(
        p: &OscParams,
        x: &SVector<f64, 2>,
        u: &SVector<f64, 1>,
    ) -> Result<SVector<f64, 2>, DynamicsError> {
        Ok(Self::f(p, x)? + Self::g(p, x)? * u)
    }
    fn linearize(
        p: &OscParams,
        x: &SVector<f64, 2>,
        u: &SVector<f64, 1>,
    ) -> Result<Linearization<2, 1>, DynamicsError> {
        Ok(Linearization {
            xdot: Self::xdot(p, x, u)?,
            a: SMatrix::<f64, 2, 2>::new(0.0, 1.0, 1.0, 0.0),
            b: Self::g(p, x)?,
        })
    }
}

/// An actuated pendulum `m l^2 q'' + c q' + m g l sin q = u` (parameters: `w` = m g l,
/// `c`; m l^2 = 1): its actuated joint carries gravity, so `u_eq(q_d) = w sin q_d`.
#[derive(Clone, Copy, Debug, Default)]
pub struct ArmPendulum;

static ARM_INFO: ModelInfo = ModelInfo {
    name: "arm_pendulum",
    doc: "actuated pendulum",
    coordinates: &[CoordinateInfo {
        name: "q",
        velocity: "dq",
        unit: "rad",
        doc: "angle from hanging",
        range: (-1.0, 1.0),
    }],
    states: &["q", "dq"],
    inputs: &[InputInfo {
        name: "tau",
        drives: 0,
        unit: "N m",
        doc: "torque",
        limits: None,
    }],
    params: &[
        ParamInfo {
            name: "w",
            default: 2.0,
            unit: "N m",
            doc: "m g l",
        },
        ParamInfo {
            name: "c",
            default: 0.0,
            unit: "N m s",
            doc: "damping",
        },
    ],
    outputs: &[0],
    source_path: "",
    source: "",
    generated: "",
};

impl CraneModel<1, 2, 1> for ArmPendulum {
    type Params = OscParams;
    fn info() -> &'static ModelInfo {
        &ARM_INFO
    }
    fn mass_matrix(_: &OscParams, _: &SVector<f64, 1>) -> SMatrix<f64, 1, 1> {
        SMatrix::identity()
    }
    fn coriolis_qd(_: &OscParams, _: &SVector<f64, 1>, _: &SVector<f64, 1>) -> SVector<f64, 1> {
        SVector::zeros()
    }
    fn gravity(p: &OscParams, q: &SVector<f64, 1>) -> SVector<f64, 1> {
        SVector::<f64, 1>::new(p.w * q[0].sin())
    }
    fn dissipation(p: &OscParams, _: &SVector<f64, 1>, qd: &SVector<f64, 1>) -> SVector<f64, 1> {
        qd * p.c
    }
    fn potential(p: &OscParams, q: &SVector<f64, 1>) -> Option<f64> {
        Some(-p.w * q[0].cos())
    }
    fn input_map() -> SMatrix<f64, 1, 1> {
        SMatrix::identity()
    }
    fn f(p: &OscParams, x: &SVector<f64, 2>) -> Result<SVector<f64, 2>, DynamicsError> {
        if !x.iter().all(|v| v.is_finite()) {
            return Err(DynamicsError::NonFinite);
        }
        Ok(SVector::<f64, 2>::new(x[1], -p.w * x[0].sin() - p.c * x[1]))
    }
    fn g(_: &OscParams, _: &SVector<f64, 2>) -> Result<SMatrix<f64, 2, 1>, DynamicsError> {
        Ok(SMatrix::<f64, 2, 1>::new(0.0, 1.0))
    }
    fn xdot(
        p: &OscParams,
        x: &SVector<f64, 2>,
        u: &SVector<f64, 1>,
    ) -> Result<SVector<f64, 2>, DynamicsError> {
        Ok(Self::f(p, x)? + Self::g(p, x)? * u)
    }
    fn linearize(
        p: &OscParams,
        x: &SVector<f64, 2>,
        u: &SVector<f64, 1>,
    ) -> Result<Linearization<2, 1>, DynamicsError> {
        Ok(Linearization {
            xdot: Self::xdot(p, x, u)?,
            a: SMatrix::<f64, 2, 2>::new(0.0, 1.0, -p.w * x[0].cos(), -p.c),
            b: Self::g(p, x)?,
        })
    }
}
