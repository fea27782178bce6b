//! Small models with known answers for the tests: a linear oscillator with a closed-form
//! transition matrix, a model that loses control authority, and a pendulum on an arm.

use crane_runtime::model::{
    check_inputs, finite_output, Admissible, CoordinateInfo, CraneModel, DynamicsError, InputInfo,
    Linearization, ModelInfo, ParamInfo, Parameters,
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
    fn declared() -> &'static [ParamInfo] {
        OSC_INFO.params
    }
    fn value(&self, index: usize) -> Option<f64> {
        [self.w, self.c].get(index).copied()
    }
    fn value_mut(&mut self, index: usize) -> Option<&mut f64> {
        match index {
            0 => Some(&mut self.w),
            1 => Some(&mut self.c),
            _ => None,
        }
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
            admissible: Admissible::Positive,
        },
        ParamInfo {
            name: "c",
            default: 0.0,
            unit: "1/s",
            doc: "damping",
            admissible: Admissible::Nonnegative,
        },
    ],
    outputs: &[0],
    points: &[],
    source_path: "",
    source: "",
    generated: "",
};

impl CraneModel<1, 2, 1> for Oscillator {
    type Params = OscParams;
    fn info() -> &'static ModelInfo {
        &OSC_INFO
    }
    fn mass_matrix(
        _: &OscParams,
        q: &SVector<f64, 1>,
    ) -> Result<SMatrix<f64, 1, 1>, DynamicsError> {
        check_inputs(q.as_slice())?;
        Ok(SMatrix::identity())
    }
    fn coriolis_qd(
        _: &OscParams,
        q: &SVector<f64, 1>,
        qd: &SVector<f64, 1>,
    ) -> Result<SVector<f64, 1>, DynamicsError> {
        check_inputs(q.as_slice())?;
        check_inputs(qd.as_slice())?;
        Ok(SVector::zeros())
    }
    fn gravity(p: &OscParams, q: &SVector<f64, 1>) -> Result<SVector<f64, 1>, DynamicsError> {
        check_inputs(q.as_slice())?;
        finite_output("G", q * (p.w * p.w))
    }
    fn dissipation(
        p: &OscParams,
        _: &SVector<f64, 1>,
        qd: &SVector<f64, 1>,
    ) -> Result<SVector<f64, 1>, DynamicsError> {
        check_inputs(qd.as_slice())?;
        finite_output("d", qd * p.c)
    }
    fn potential(p: &OscParams, q: &SVector<f64, 1>) -> Result<Option<f64>, DynamicsError> {
        check_inputs(q.as_slice())?;
        let v = 0.5 * p.w * p.w * q[0] * q[0];
        finite_output("V", SVector::<f64, 1>::new(v)).map(|v| Some(v[0]))
    }
    fn input_map() -> SMatrix<f64, 1, 1> {
        SMatrix::identity()
    }
    fn f(p: &OscParams, x: &SVector<f64, 2>) -> Result<SVector<f64, 2>, DynamicsError> {
        check_inputs(x.as_slice())?;
        finite_output(
            "f",
            SVector::<f64, 2>::new(x[1], -p.w * p.w * x[0] - p.c * x[1]),
        )
    }
    fn g(_: &OscParams, x: &SVector<f64, 2>) -> Result<SMatrix<f64, 2, 1>, DynamicsError> {
        check_inputs(x.as_slice())?;
        Ok(SMatrix::<f64, 2, 1>::new(0.0, 1.0))
    }
    fn xdot(
        p: &OscParams,
        x: &SVector<f64, 2>,
        u: &SVector<f64, 1>,
    ) -> Result<SVector<f64, 2>, DynamicsError> {
        check_inputs(u.as_slice())?;
        finite_output("x'", Self::f(p, x)? + Self::g(p, x)? * u)
    }
    fn linearize(
        p: &OscParams,
        x: &SVector<f64, 2>,
        u: &SVector<f64, 1>,
    ) -> Result<Linearization<2, 1>, DynamicsError> {
        let xdot = Self::xdot(p, x, u)?;
        Ok(Linearization {
            xdot,
            a: finite_output("A", SMatrix::<f64, 2, 2>::new(0.0, 1.0, -p.w * p.w, -p.c))?,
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
    points: &[],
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
    fn mass_matrix(
        _: &OscParams,
        q: &SVector<f64, 1>,
    ) -> Result<SMatrix<f64, 1, 1>, DynamicsError> {
        check_inputs(q.as_slice())?;
        Ok(SMatrix::identity())
    }
    fn coriolis_qd(
        _: &OscParams,
        q: &SVector<f64, 1>,
        qd: &SVector<f64, 1>,
    ) -> Result<SVector<f64, 1>, DynamicsError> {
        check_inputs(q.as_slice())?;
        check_inputs(qd.as_slice())?;
        Ok(SVector::zeros())
    }
    fn gravity(_: &OscParams, q: &SVector<f64, 1>) -> Result<SVector<f64, 1>, DynamicsError> {
        check_inputs(q.as_slice())?;
        finite_output("G", -q)
    }
    fn dissipation(
        _: &OscParams,
        _: &SVector<f64, 1>,
        qd: &SVector<f64, 1>,
    ) -> Result<SVector<f64, 1>, DynamicsError> {
        check_inputs(qd.as_slice())?;
        finite_output("d", SVector::zeros())
    }
    fn potential(_: &OscParams, q: &SVector<f64, 1>) -> Result<Option<f64>, DynamicsError> {
        check_inputs(q.as_slice())?;
        let v = -0.5 * q[0] * q[0];
        finite_output("V", SVector::<f64, 1>::new(v)).map(|v| Some(v[0]))
    }
    fn input_map() -> SMatrix<f64, 1, 1> {
        SMatrix::identity()
    }
    fn f(_: &OscParams, x: &SVector<f64, 2>) -> Result<SVector<f64, 2>, DynamicsError> {
        check_inputs(x.as_slice())?;
        finite_output("f", SVector::<f64, 2>::new(x[1], x[0]))
    }
    fn g(_: &OscParams, x: &SVector<f64, 2>) -> Result<SMatrix<f64, 2, 1>, DynamicsError> {
        check_inputs(x.as_slice())?;
        Ok(SMatrix::<f64, 2, 1>::new(0.0, loses_b(x)))
    }
    fn xdot(
        p: &OscParams,
        x: &SVector<f64, 2>,
        u: &SVector<f64, 1>,
    ) -> Result<SVector<f64, 2>, DynamicsError> {
        check_inputs(u.as_slice())?;
        finite_output("x'", Self::f(p, x)? + Self::g(p, x)? * u)
    }
    fn linearize(
        p: &OscParams,
        x: &SVector<f64, 2>,
        u: &SVector<f64, 1>,
    ) -> Result<Linearization<2, 1>, DynamicsError> {
        let xdot = Self::xdot(p, x, u)?;
        Ok(Linearization {
            xdot,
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
            admissible: Admissible::Positive,
        },
        ParamInfo {
            name: "c",
            default: 0.0,
            unit: "N m s",
            doc: "damping",
            admissible: Admissible::Nonnegative,
        },
    ],
    outputs: &[0],
    points: &[],
    source_path: "",
    source: "",
    generated: "",
};

impl CraneModel<1, 2, 1> for ArmPendulum {
    type Params = OscParams;
    fn info() -> &'static ModelInfo {
        &ARM_INFO
    }
    fn mass_matrix(
        _: &OscParams,
        q: &SVector<f64, 1>,
    ) -> Result<SMatrix<f64, 1, 1>, DynamicsError> {
        check_inputs(q.as_slice())?;
        Ok(SMatrix::identity())
    }
    fn coriolis_qd(
        _: &OscParams,
        q: &SVector<f64, 1>,
        qd: &SVector<f64, 1>,
    ) -> Result<SVector<f64, 1>, DynamicsError> {
        check_inputs(q.as_slice())?;
        check_inputs(qd.as_slice())?;
        Ok(SVector::zeros())
    }
    fn gravity(p: &OscParams, q: &SVector<f64, 1>) -> Result<SVector<f64, 1>, DynamicsError> {
        check_inputs(q.as_slice())?;
        finite_output("G", SVector::<f64, 1>::new(p.w * q[0].sin()))
    }
    fn dissipation(
        p: &OscParams,
        _: &SVector<f64, 1>,
        qd: &SVector<f64, 1>,
    ) -> Result<SVector<f64, 1>, DynamicsError> {
        check_inputs(qd.as_slice())?;
        finite_output("d", qd * p.c)
    }
    fn potential(p: &OscParams, q: &SVector<f64, 1>) -> Result<Option<f64>, DynamicsError> {
        check_inputs(q.as_slice())?;
        let v = -p.w * q[0].cos();
        finite_output("V", SVector::<f64, 1>::new(v)).map(|v| Some(v[0]))
    }
    fn input_map() -> SMatrix<f64, 1, 1> {
        SMatrix::identity()
    }
    fn f(p: &OscParams, x: &SVector<f64, 2>) -> Result<SVector<f64, 2>, DynamicsError> {
        check_inputs(x.as_slice())?;
        finite_output(
            "f",
            SVector::<f64, 2>::new(x[1], -p.w * x[0].sin() - p.c * x[1]),
        )
    }
    fn g(_: &OscParams, x: &SVector<f64, 2>) -> Result<SMatrix<f64, 2, 1>, DynamicsError> {
        check_inputs(x.as_slice())?;
        Ok(SMatrix::<f64, 2, 1>::new(0.0, 1.0))
    }
    fn xdot(
        p: &OscParams,
        x: &SVector<f64, 2>,
        u: &SVector<f64, 1>,
    ) -> Result<SVector<f64, 2>, DynamicsError> {
        check_inputs(u.as_slice())?;
        finite_output("x'", Self::f(p, x)? + Self::g(p, x)? * u)
    }
    fn linearize(
        p: &OscParams,
        x: &SVector<f64, 2>,
        u: &SVector<f64, 1>,
    ) -> Result<Linearization<2, 1>, DynamicsError> {
        let xdot = Self::xdot(p, x, u)?;
        Ok(Linearization {
            xdot,
            a: finite_output(
                "A",
                SMatrix::<f64, 2, 2>::new(0.0, 1.0, -p.w * x[0].cos(), -p.c),
            )?,
            b: Self::g(p, x)?,
        })
    }
}
