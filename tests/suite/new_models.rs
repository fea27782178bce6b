//! The geometry-declared models `model/double_pendulum.ron` and `model/tower_hoist.ron` against
//! dynamics derived by hand in this file, without any of the generator's code:
//!
//! - the cart with a two-link pendulum (absolute angles) in closed form: `M(q)`, `C(q, q') q'`,
//!   `G(q)`;
//! - the tower crane with hoisting from hand-written body positions in the fixed frame:
//!   `M = sum_b m_b J_b' J_b` (+ `J` on `phi`, + `mh` on `l`) with `J_b` the position Jacobian by
//!   central differences, `G = dV/dq` by central differences of a hand-written `V`, and the
//!   Christoffel `C q'` from central differences of that `M`;
//!
//! then `x' = f + g u` and `linearize` against these, and energy conservation without friction.
//!
//! And every shipped crane's named points against their positions written out here from the
//! geometry in the model files' comments: the points themselves, their Jacobian against
//! differences of these positions, and the kinetic energy `1/2 q' M q'` against
//! `sum 1/2 m_i |J_i q'|^2` plus the rigid bodies' energy written out here.

// These cranes are checked against their hand derivations where `model/` has all of them.
#![cfg(all(
    model = "boom",
    model = "double-pendulum",
    model = "overhead",
    model = "tower",
    model = "tower-geometry",
    model = "tower-hoist"
))]

use crane::models::{
    Boom, DoublePendulum, Overhead, Tower as TowerCrane, TowerGeometry, TowerHoist,
};
use crane_runtime::simulate::{rk4_step, Xoshiro256StarStar};
use crane_runtime::{CraneModel, Parameters};
use nalgebra::{DMatrix, SMatrix, SVector, Vector3};
use std::ops::{Add, Mul, Sub};

type DpParams = <DoublePendulum as CraneModel<3, 6, 1>>::Params;
type HoistParams = <TowerHoist as CraneModel<5, 10, 3>>::Params;
type TowerParams = <TowerCrane as CraneModel<4, 8, 2>>::Params;

// ----------------------------------------------------------------------------------------------
// Numerical helpers

/// Normwise relative difference `max|a - b| / max|b|`, with `b` the reference.
fn rel<const R: usize, const C: usize>(a: &SMatrix<f64, R, C>, b: &SMatrix<f64, R, C>) -> f64 {
    (a - b).amax() / b.amax().max(f64::MIN_POSITIVE)
}

/// Fourth-order central difference of `f` at `x` along coordinate `k` with step `h`:
/// `(f(x - 2h) - 8 f(x - h) + 8 f(x + h) - f(x + 2h)) / 12h`, truncation error `O(h^4)`.
fn diff4<const N: usize, T>(
    f: impl Fn(&SVector<f64, N>) -> T,
    x: &SVector<f64, N>,
    k: usize,
    h: f64,
) -> T
where
    T: Add<Output = T> + Sub<Output = T> + Mul<f64, Output = T>,
{
    let at = |s: f64| {
        let mut y = *x;
        y[k] += s * h;
        f(&y)
    };
    (at(-2.0) - at(2.0) + (at(1.0) - at(-1.0)) * 8.0) * (1.0 / (12.0 * h))
}

/// Interleaves `(q, q')` into the state `[q1, q1', q2, q2', ...]`.
fn join<const NQ: usize, const NX: usize>(
    q: &SVector<f64, NQ>,
    qd: &SVector<f64, NQ>,
) -> SVector<f64, NX> {
    SVector::from_fn(|i, _| if i % 2 == 0 { q[i / 2] } else { qd[i / 2] })
}

/// Splits an interleaved state into `(q, q')`.
fn split<const NQ: usize, const NX: usize>(
    x: &SVector<f64, NX>,
) -> (SVector<f64, NQ>, SVector<f64, NQ>) {
    (
        SVector::from_fn(|i, _| x[2 * i]),
        SVector::from_fn(|i, _| x[2 * i + 1]),
    )
}

/// `m^-1 rhs` by nalgebra's LU with partial pivoting (on dynamic matrices, whose LU needs no
/// dimension bounds in generic code).
fn lu_solve<const N: usize, const C: usize>(
    m: &SMatrix<f64, N, N>,
    rhs: &SMatrix<f64, N, C>,
) -> SMatrix<f64, N, C> {
    let lu = DMatrix::from_column_slice(N, N, m.as_slice()).lu();
    let sol = lu
        .solve(&DMatrix::from_column_slice(N, C, rhs.as_slice()))
        .expect("M is invertible");
    SMatrix::from_column_slice(sol.as_slice())
}

fn uniform(rng: &mut Xoshiro256StarStar, lo: f64, hi: f64) -> f64 {
    lo + (hi - lo) * rng.uniform_open()
}

/// Generated parameters with the given values, set by name.
fn generated_params<P: Parameters>(values: &[(&str, f64)]) -> P {
    let mut p = P::default();
    for &(name, value) in values {
        p.set(name, value).unwrap();
    }
    p
}

// ----------------------------------------------------------------------------------------------
// The hand-derived models

/// A model derived by hand, paired with the generated model it is compared with.
trait Hand<const NQ: usize, const NX: usize, const NU: usize> {
    type Model: CraneModel<NQ, NX, NU>;
    /// The generated model's parameters with this model's values.
    fn params(&self) -> <Self::Model as CraneModel<NQ, NX, NU>>::Params;
    fn mass(&self, q: &SVector<f64, NQ>) -> SMatrix<f64, NQ, NQ>;
    fn coriolis_qd(&self, q: &SVector<f64, NQ>, qd: &SVector<f64, NQ>) -> SVector<f64, NQ>;
    fn gravity(&self, q: &SVector<f64, NQ>) -> SVector<f64, NQ>;
    fn dissipation(&self, qd: &SVector<f64, NQ>) -> SVector<f64, NQ>;
    fn potential(&self, q: &SVector<f64, NQ>) -> f64;
    fn input_map(&self) -> SMatrix<f64, NQ, NU>;

    /// `q'' = M^-1 (S u - C q' - G - d)`, by LU.
    fn qdd(
        &self,
        q: &SVector<f64, NQ>,
        qd: &SVector<f64, NQ>,
        u: &SVector<f64, NU>,
    ) -> SVector<f64, NQ> {
        let rhs =
            self.input_map() * u - self.coriolis_qd(q, qd) - self.gravity(q) - self.dissipation(qd);
        lu_solve(&self.mass(q), &rhs)
    }

    /// `T + V` with `T = 1/2 q'^T M q'`.
    fn energy(&self, q: &SVector<f64, NQ>, qd: &SVector<f64, NQ>) -> f64 {
        0.5 * qd.dot(&(self.mass(q) * qd)) + self.potential(q)
    }
}

/// The cart with a hook on a rope and a payload on rigging below it, both angles absolute
/// from the downward vertical. Hook at `(x + L1 sin th1, -L1 cos th1)`, payload a further
/// `(L2 sin th2, -L2 cos th2)` below it, in the vertical plane of the rail.
#[derive(Clone, Copy, Debug)]
struct CartDoublePendulum {
    m_cart: f64,
    m1: f64,
    m2: f64,
    l1: f64,
    l2: f64,
    g: f64,
    w: [f64; 3],
}

impl CartDoublePendulum {
    const DEFAULT: Self = CartDoublePendulum {
        m_cart: 2.0,
        m1: 0.5,
        m2: 1.0,
        l1: 1.0,
        l2: 0.5,
        g: 9.81,
        w: [0.5, 0.05, 0.05],
    };

    fn frictionless(self) -> Self {
        CartDoublePendulum {
            w: [0.0; 3],
            ..self
        }
    }
}

impl Hand<3, 6, 1> for CartDoublePendulum {
    type Model = DoublePendulum;

    fn params(&self) -> DpParams {
        generated_params(&[
            ("M", self.m_cart),
            ("m1", self.m1),
            ("m2", self.m2),
            ("L1", self.l1),
            ("L2", self.l2),
            ("g", self.g),
            ("w1", self.w[0]),
            ("w2", self.w[1]),
            ("w3", self.w[2]),
        ])
    }

    // T = 1/2 (M + m1 + m2) x'^2 + (m1 + m2) L1 cos th1 x' th1' + m2 L2 cos th2 x' th2'
    //   + 1/2 (m1 + m2) L1^2 th1'^2 + m2 L1 L2 cos(th1 - th2) th1' th2' + 1/2 m2 L2^2 th2'^2
    fn mass(&self, q: &SVector<f64, 3>) -> SMatrix<f64, 3, 3> {
        let (th1, th2) = (q[1], q[2]);
        let (m12, l1, l2) = (self.m1 + self.m2, self.l1, self.l2);
        let a = m12 * l1 * th1.cos();
        let b = self.m2 * l2 * th2.cos();
        let c = self.m2 * l1 * l2 * (th1 - th2).cos();
        SMatrix::<f64, 3, 3>::new(
            self.m_cart + m12,
            a,
            b,
            a,
            m12 * l1 * l1,
            c,
            b,
            c,
            self.m2 * l2 * l2,
        )
    }

    // d/dt dT/dq' - dT/dq minus the M q'' part.
    fn coriolis_qd(&self, q: &SVector<f64, 3>, qd: &SVector<f64, 3>) -> SVector<f64, 3> {
        let (th1, th2) = (q[1], q[2]);
        let (w1, w2) = (qd[1], qd[2]);
        let (m12, l1, l2) = (self.m1 + self.m2, self.l1, self.l2);
        let s12 = self.m2 * l1 * l2 * (th1 - th2).sin();
        SVector::<f64, 3>::new(
            -m12 * l1 * th1.sin() * w1 * w1 - self.m2 * l2 * th2.sin() * w2 * w2,
            s12 * w2 * w2,
            -s12 * w1 * w1,
        )
    }

    fn gravity(&self, q: &SVector<f64, 3>) -> SVector<f64, 3> {
        SVector::<f64, 3>::new(
            0.0,
            (self.m1 + self.m2) * self.g * self.l1 * q[1].sin(),
            self.m2 * self.g * self.l2 * q[2].sin(),
        )
    }

    fn dissipation(&self, qd: &SVector<f64, 3>) -> SVector<f64, 3> {
        SVector::<f64, 3>::new(self.w[0] * qd[0], self.w[1] * qd[1], self.w[2] * qd[2])
    }

    fn potential(&self, q: &SVector<f64, 3>) -> f64 {
        -(self.m1 + self.m2) * self.g * self.l1 * q[1].cos()
            - self.m2 * self.g * self.l2 * q[2].cos()
    }

    fn input_map(&self) -> SMatrix<f64, 3, 1> {
        SMatrix::<f64, 3, 1>::new(1.0, 0.0, 0.0)
    }
}

/// Step of the position Jacobian (fourth-order differences: truncation `~h^4`, rounding
/// `~eps/h`, both near 1e-12 at `h = 1e-3`).
const H_POSITION: f64 = 1e-3;
/// Step of `dM/dq` for the Christoffel symbols: rounding in `M` (`~1e-12`) is amplified by
/// `1/h`, so this step is not smaller than `H_POSITION`.
const H_INERTIA: f64 = 2e-3;

/// The tower crane with hoisting, `q = [phi, eta, l, delta1, delta2]`, from the positions of
/// its two point masses in the fixed frame (z up): the trolley at `(eta cos phi, eta sin phi, 0)`
/// and the payload at the jib-frame point `(eta + l sin d1 cos d2, l sin d2, -l cos d1 cos d2)`
/// turned by `phi` about the vertical. The jib adds `1/2 J phi'^2`, the hoist drum
/// `1/2 mh l'^2`.
#[derive(Clone, Copy, Debug)]
struct HoistHand {
    m_trolley: f64,
    m: f64,
    j: f64,
    mh: f64,
    g: f64,
    /// Friction per coordinate, in coordinate order: `[w1, w2, w5, w3, w4]`.
    w: [f64; 5],
}

impl HoistHand {
    const DEFAULT: Self = HoistHand {
        m_trolley: 2.0,
        m: 1.0,
        j: 5.0,
        mh: 1.0,
        g: 9.81,
        w: [0.5, 0.5, 0.5, 0.1, 0.1],
    };

    fn frictionless(self) -> Self {
        HoistHand {
            w: [0.0; 5],
            ..self
        }
    }

    /// Masses and fixed-frame positions of the trolley and the payload.
    fn bodies(&self, q: &SVector<f64, 5>) -> [(f64, Vector3<f64>); 2] {
        let (phi, eta, l, d1, d2) = (q[0], q[1], q[2], q[3], q[4]);
        let (s, c) = phi.sin_cos();
        let jib = Vector3::new(
            eta + l * d1.sin() * d2.cos(),
            l * d2.sin(),
            -l * d1.cos() * d2.cos(),
        );
        let payload = Vector3::new(c * jib.x - s * jib.y, s * jib.x + c * jib.y, jib.z);
        [
            (self.m_trolley, Vector3::new(eta * c, eta * s, 0.0)),
            (self.m, payload),
        ]
    }

    /// `dM/dq_k`.
    fn mass_derivative(&self, q: &SVector<f64, 5>, k: usize) -> SMatrix<f64, 5, 5> {
        diff4(|y| self.mass(y), q, k, H_INERTIA)
    }
}

impl Hand<5, 10, 3> for HoistHand {
    type Model = TowerHoist;

    fn params(&self) -> HoistParams {
        generated_params(&[
            ("M", self.m_trolley),
            ("m", self.m),
            ("J", self.j),
            ("mh", self.mh),
            ("g", self.g),
            ("w1", self.w[0]),
            ("w2", self.w[1]),
            ("w5", self.w[2]),
            ("w3", self.w[3]),
            ("w4", self.w[4]),
        ])
    }

    // T = sum_b 1/2 m_b |J_b q'|^2 + 1/2 J phi'^2 + 1/2 mh l'^2.
    fn mass(&self, q: &SVector<f64, 5>) -> SMatrix<f64, 5, 5> {
        let mut mass = SMatrix::<f64, 5, 5>::zeros();
        for b in 0..2 {
            let jac = SMatrix::<f64, 3, 5>::from_columns(&core::array::from_fn::<_, 5, _>(|k| {
                diff4(|y| self.bodies(y)[b].1, q, k, H_POSITION)
            }));
            mass += jac.transpose() * jac * self.bodies(q)[b].0;
        }
        mass[(0, 0)] += self.j;
        mass[(2, 2)] += self.mh;
        mass
    }

    // (C q')_k = sum_ij 1/2 (dm_kj/dq_i + dm_ki/dq_j - dm_ij/dq_k) q'_i q'_j.
    fn coriolis_qd(&self, q: &SVector<f64, 5>, qd: &SVector<f64, 5>) -> SVector<f64, 5> {
        let dm: [SMatrix<f64, 5, 5>; 5] = core::array::from_fn(|i| self.mass_derivative(q, i));
        SVector::from_fn(|k, _| {
            let mut c = 0.0;
            for i in 0..5 {
                for j in 0..5 {
                    c += 0.5 * (dm[i][(k, j)] + dm[j][(k, i)] - dm[k][(i, j)]) * qd[i] * qd[j];
                }
            }
            c
        })
    }

    fn gravity(&self, q: &SVector<f64, 5>) -> SVector<f64, 5> {
        SVector::from_fn(|k, _| diff4(|y| self.potential(y), q, k, H_POSITION))
    }

    fn dissipation(&self, qd: &SVector<f64, 5>) -> SVector<f64, 5> {
        SVector::from_fn(|k, _| self.w[k] * qd[k])
    }

    // V = sum_b m_b g z_b.
    fn potential(&self, q: &SVector<f64, 5>) -> f64 {
        self.bodies(q).iter().map(|(m, p)| m * self.g * p.z).sum()
    }

    fn input_map(&self) -> SMatrix<f64, 5, 3> {
        let mut s = SMatrix::<f64, 5, 3>::zeros();
        s[(0, 0)] = 1.0; // tau1 -> phi
        s[(1, 1)] = 1.0; // tau2 -> eta
        s[(2, 2)] = 1.0; // F3 -> l
        s
    }
}

/// Non-default parameter sets: light and heavy payloads, short and long links, other `g`.
fn double_pendulum_sets() -> Vec<CartDoublePendulum> {
    let d = CartDoublePendulum::DEFAULT;
    vec![
        d,
        CartDoublePendulum {
            m_cart: 5.0,
            m1: 0.2,
            m2: 3.0,
            l1: 2.0,
            l2: 0.3,
            g: 9.81,
            w: [1.0, 0.2, 0.01],
        },
        CartDoublePendulum {
            m_cart: 0.8,
            m1: 1.5,
            m2: 0.4,
            l1: 0.6,
            l2: 1.4,
            g: 1.62,
            w: [0.1, 0.0, 0.3],
        },
        CartDoublePendulum {
            m_cart: 12.0,
            m1: 0.05,
            m2: 8.0,
            l1: 3.5,
            l2: 0.1,
            g: 24.8,
            w: [2.0, 0.5, 0.0],
        },
    ]
}

fn hoist_sets() -> Vec<HoistHand> {
    let d = HoistHand::DEFAULT;
    vec![
        d,
        HoistHand {
            m_trolley: 4.0,
            m: 0.3,
            j: 12.0,
            mh: 0.2,
            g: 9.81,
            w: [0.1, 1.0, 2.0, 0.0, 0.3],
        },
        HoistHand {
            m_trolley: 0.7,
            m: 5.0,
            j: 1.5,
            mh: 3.0,
            g: 1.62,
            w: [0.0, 0.2, 0.1, 0.5, 0.05],
        },
        HoistHand {
            m_trolley: 1.0,
            m: 2.0,
            j: 30.0,
            mh: 8.0,
            g: 24.8,
            w: [1.0, 0.0, 0.0, 0.0, 1.0],
        },
    ]
}

// ----------------------------------------------------------------------------------------------
// Comparisons

/// Worst normwise relative differences between a generated model and its hand derivation.
#[derive(Debug, Default)]
struct Errors {
    mass: f64,
    coriolis: f64,
    gravity: f64,
    dissipation: f64,
    /// `f + g u` from the trait against `[q', M^-1 (S u - C q' - G - d)]`.
    xdot: f64,
    /// `g` against `[0; M^-1 S]`.
    input: f64,
    /// `linearize().xdot` against the hand `x'`.
    linearize_xdot: f64,
    /// `A`, `B` of `linearize` against central differences of the trait's `xdot`.
    a: f64,
    b: f64,
}

/// Random state in the model's coordinate ranges, velocities in (-1.5, 1.5).
fn random_state<Md: CraneModel<NQ, NX, NU>, const NQ: usize, const NX: usize, const NU: usize>(
    rng: &mut Xoshiro256StarStar,
) -> (SVector<f64, NQ>, SVector<f64, NQ>) {
    let coords = Md::info().coordinates;
    let q = SVector::from_fn(|i, _| uniform(rng, coords[i].range.0, coords[i].range.1));
    let qd = SVector::from_fn(|_, _| uniform(rng, -1.5, 1.5));
    (q, qd)
}

fn compare<H, const NQ: usize, const NX: usize, const NU: usize>(
    hand: &H,
    states: usize,
    seed: u64,
) -> Errors
where
    H: Hand<NQ, NX, NU>,
{
    // Central differences of xdot: truncation ~h^2, rounding ~eps/h, both ~1e-10 at h = 1e-6.
    const H_LIN: f64 = 1e-6;
    let p = hand.params();
    let mut rng = Xoshiro256StarStar::seed_from_u64(seed);
    let mut e = Errors::default();
    let xdot = |x: &SVector<f64, NX>, u: &SVector<f64, NU>| H::Model::xdot(&p, x, u).unwrap();
    for _ in 0..states {
        let (q, qd) = random_state::<H::Model, NQ, NX, NU>(&mut rng);
        let u = SVector::<f64, NU>::from_fn(|_, _| uniform(&mut rng, -5.0, 5.0));
        let x: SVector<f64, NX> = join(&q, &qd);

        let mass = hand.mass(&q);
        e.mass = e
            .mass
            .max(rel(&H::Model::mass_matrix(&p, &q).unwrap(), &mass));
        e.coriolis = e.coriolis.max(rel(
            &H::Model::coriolis_qd(&p, &q, &qd).unwrap(),
            &hand.coriolis_qd(&q, &qd),
        ));
        e.gravity = e
            .gravity
            .max(rel(&H::Model::gravity(&p, &q).unwrap(), &hand.gravity(&q)));
        e.dissipation = e.dissipation.max(rel(
            &H::Model::dissipation(&p, &q, &qd).unwrap(),
            &hand.dissipation(&qd),
        ));

        let xdot_hand: SVector<f64, NX> = join(&qd, &hand.qdd(&q, &qd, &u));
        let f = H::Model::f(&p, &x).unwrap();
        let g = H::Model::g(&p, &x).unwrap();
        e.xdot = e.xdot.max(rel(&(f + g * u), &xdot_hand));
        e.xdot = e.xdot.max(rel(&xdot(&x, &u), &xdot_hand));
        let acc_input = lu_solve(&mass, &hand.input_map());
        let g_hand = SMatrix::<f64, NX, NU>::from_fn(|r, c| {
            if r % 2 == 1 {
                acc_input[(r / 2, c)]
            } else {
                0.0
            }
        });
        e.input = e.input.max(rel(&g, &g_hand));

        let lin = H::Model::linearize(&p, &x, &u).unwrap();
        e.linearize_xdot = e.linearize_xdot.max(rel(&lin.xdot, &xdot_hand));
        let a_fd = SMatrix::<f64, NX, NX>::from_columns(&core::array::from_fn::<_, NX, _>(|j| {
            let mut step = SVector::<f64, NX>::zeros();
            step[j] = H_LIN;
            (xdot(&(x + step), &u) - xdot(&(x - step), &u)) / (2.0 * H_LIN)
        }));
        let b_fd = SMatrix::<f64, NX, NU>::from_columns(&core::array::from_fn::<_, NU, _>(|j| {
            // x' is affine in u: a central difference is exact for any step, so take a
            // unit step and keep rounding (~eps |x'| / step) small.
            let mut step = SVector::<f64, NU>::zeros();
            step[j] = 1.0;
            (xdot(&x, &(u + step)) - xdot(&x, &(u - step))) / 2.0
        }));
        e.a = e.a.max(rel(&lin.a, &a_fd));
        e.b = e.b.max(rel(&lin.b, &b_fd));
    }
    e
}

/// Largest `|E(t) - E(0)| / (T(0) + |V(0)|)` over 5 s of RK4 at `dt = 1e-3` from `x0` with the
/// constant input `u`, where `E = T + V - (S u)' q` (a constant generalized force `S u` has the
/// potential `-(S u)' q`). The energy is the hand model's, the trajectory the generated one's.
/// RK4's error at this step is ~1e-10 of the energy for these cranes; a wrong term in the
/// dynamics (one the energy does not account for) shows as a drift many orders larger.
fn energy_drift<H, const NQ: usize, const NX: usize, const NU: usize>(
    hand: &H,
    x0: &SVector<f64, NX>,
    u: &SVector<f64, NU>,
) -> (f64, SVector<f64, NX>)
where
    H: Hand<NQ, NX, NU>,
{
    let p = hand.params();
    let force = hand.input_map() * u;
    let energy = |x: &SVector<f64, NX>| {
        let (q, qd) = split::<NQ, NX>(x);
        hand.energy(&q, &qd) - force.dot(&q)
    };
    let (q0, qd0) = split::<NQ, NX>(x0);
    let scale = 0.5 * qd0.dot(&(hand.mass(&q0) * qd0)) + hand.potential(&q0).abs();
    let e0 = energy(x0);
    let no_disturbance = SVector::<f64, NQ>::zeros();
    let mut x = *x0;
    let mut drift = 0.0_f64;
    for _ in 0..5000 {
        x = rk4_step::<H::Model, NQ, NX, NU>(&p, &x, u, &no_disturbance, 1e-3).unwrap();
        drift = drift.max((energy(&x) - e0).abs() / scale);
    }
    (drift, x)
}

// ----------------------------------------------------------------------------------------------
// Double pendulum

#[test]
fn double_pendulum_matches_the_closed_form_dynamics() {
    for (n, hand) in double_pendulum_sets().iter().enumerate() {
        let e = compare(hand, 300, 100 + n as u64);
        // Closed form against generated closed form: only rounding differs.
        let tol = 1e-12;
        assert!(e.mass <= tol, "set {n}: {e:#?}");
        assert!(e.coriolis <= tol, "set {n}: {e:#?}");
        assert!(e.gravity <= tol, "set {n}: {e:#?}");
        assert!(e.dissipation <= tol, "set {n}: {e:#?}");
        // Through a 3x3 solve: the condition number of M (up to ~1e3 here) enters.
        assert!(e.xdot <= 1e-10, "set {n}: {e:#?}");
        assert!(e.input <= 1e-10, "set {n}: {e:#?}");
        assert!(e.linearize_xdot <= 1e-10, "set {n}: {e:#?}");
        // A by central differences with h = 1e-6 (error ~1e-8); a wrong entry would be O(1).
        assert!(e.a <= 1e-6, "set {n}: {e:#?}");
        assert!(e.b <= 1e-10, "set {n}: {e:#?}");
        eprintln!("double pendulum, set {n}: {e:?}");
    }
}

#[test]
fn double_pendulum_conserves_energy_without_friction() {
    let hand = CartDoublePendulum::DEFAULT.frictionless();
    let x0 = SVector::<f64, 6>::from([0.0, 0.3, 0.5, 0.8, -0.4, -1.0]);
    let (drift, _) = energy_drift(&hand, &x0, &SVector::<f64, 1>::zeros());
    eprintln!("double pendulum energy drift: {drift:e}");
    assert!(drift < 1e-8, "relative energy drift {drift:e}");
}

// ----------------------------------------------------------------------------------------------
// Tower crane with hoisting

#[test]
fn tower_hoist_matches_the_dynamics_of_its_body_positions() {
    for (n, hand) in hoist_sets().iter().enumerate() {
        let e = compare(hand, 300, 200 + n as u64);
        // M and G from fourth-order differences of positions: error ~1e-12.
        assert!(e.mass <= 1e-10, "set {n}: {e:#?}");
        assert!(e.gravity <= 1e-10, "set {n}: {e:#?}");
        assert!(e.input <= 1e-10, "set {n}: {e:#?}");
        assert!(e.dissipation <= 1e-12, "set {n}: {e:#?}");
        // C q' from differences of the differenced M: error ~1e-9, and so x'.
        assert!(e.coriolis <= 1e-7, "set {n}: {e:#?}");
        assert!(e.xdot <= 1e-7, "set {n}: {e:#?}");
        assert!(e.linearize_xdot <= 1e-7, "set {n}: {e:#?}");
        // A by central differences with h = 1e-6 (error ~1e-8); a wrong entry would be O(1).
        assert!(e.a <= 1e-6, "set {n}: {e:#?}");
        assert!(e.b <= 1e-10, "set {n}: {e:#?}");
        eprintln!("tower hoist, set {n}: {e:?}");
    }
}

/// With `l` frozen at `L` (and `l' = 0`), rows and columns `phi, eta, delta1, delta2` of the
/// hoisting model are the 4-DOF tower crane of `model/tower_crane.ron`, whose entries were written
/// out by hand: `M`, `C q'`, `G` and `d`.
#[test]
fn tower_hoist_with_frozen_rope_is_the_tower_crane() {
    const KEEP: [usize; 4] = [0, 1, 3, 4];
    let mut rng = Xoshiro256StarStar::seed_from_u64(300);
    let mut worst = [0.0_f64; 4];
    for hand in hoist_sets() {
        let p = hand.params();
        for _ in 0..300 {
            let (q, mut qd) = random_state::<TowerHoist, 5, 10, 3>(&mut rng);
            qd[2] = 0.0;
            let tp: TowerParams = generated_params(&[
                ("M", hand.m_trolley),
                ("m", hand.m),
                ("L", q[2]),
                ("J", hand.j),
                ("g", hand.g),
                ("w1", hand.w[0]),
                ("w2", hand.w[1]),
                ("w3", hand.w[3]),
                ("w4", hand.w[4]),
            ]);
            let q4 = SVector::<f64, 4>::from_fn(|i, _| q[KEEP[i]]);
            let qd4 = SVector::<f64, 4>::from_fn(|i, _| qd[KEEP[i]]);

            let m5 = TowerHoist::mass_matrix(&p, &q).unwrap();
            let m5 = SMatrix::<f64, 4, 4>::from_fn(|r, c| m5[(KEEP[r], KEEP[c])]);
            worst[0] = worst[0].max(rel(&m5, &TowerCrane::mass_matrix(&tp, &q4).unwrap()));
            let pick = |v: SVector<f64, 5>| SVector::<f64, 4>::from_fn(|i, _| v[KEEP[i]]);
            worst[1] = worst[1].max(rel(
                &pick(TowerHoist::coriolis_qd(&p, &q, &qd).unwrap()),
                &TowerCrane::coriolis_qd(&tp, &q4, &qd4).unwrap(),
            ));
            worst[2] = worst[2].max(rel(
                &pick(TowerHoist::gravity(&p, &q).unwrap()),
                &TowerCrane::gravity(&tp, &q4).unwrap(),
            ));
            worst[3] = worst[3].max(rel(
                &pick(TowerHoist::dissipation(&p, &q, &qd).unwrap()),
                &TowerCrane::dissipation(&tp, &q4, &qd4).unwrap(),
            ));
        }
    }
    eprintln!("hoist vs tower crane [M, Cq', G, d]: {worst:?}");
    for (what, w) in ["M", "C q'", "G", "d"].iter().zip(worst) {
        assert!(w <= 1e-12, "{what}: {w:e}");
    }
}

/// The weight of the payload alone on `l`: at rest, hanging straight, the rope pays out with
/// `l'' = m g / (m + mh)`, and `F3 = -m g` holds it.
#[test]
fn tower_hoist_gravity_pulls_the_rope_out() {
    let hand = HoistHand::DEFAULT;
    let p = hand.params();
    let x = SVector::<f64, 10>::from([0.4, 0.0, 1.5, 0.0, 1.2, 0.0, 0.0, 0.0, 0.0, 0.0]);
    let g_l = TowerHoist::gravity(&p, &split::<5, 10>(&x).0).unwrap()[2];
    assert!((g_l + hand.m * hand.g).abs() < 1e-12, "G_l = {g_l}");
    let free = TowerHoist::xdot(&p, &x, &SVector::zeros()).unwrap();
    let expected = hand.m * hand.g / (hand.m + hand.mh);
    assert!((free[5] - expected).abs() < 1e-12, "l'' = {}", free[5]);
    let held = TowerHoist::xdot(&p, &x, &SVector::from([0.0, 0.0, -hand.m * hand.g])).unwrap();
    assert!(held.amax() < 1e-12, "{held}");
}

#[test]
fn tower_hoist_conserves_energy_without_friction() {
    let hand = HoistHand::DEFAULT.frictionless();
    // Slewing, trolley moving, rope paying out, payload swinging in both directions.
    let x0 = SVector::<f64, 10>::from([0.0, 0.4, 1.2, -0.3, 1.0, 0.2, 0.3, 0.5, -0.2, -0.4]);
    // u = 0: the payload's weight pulls the rope out (l grows to tens of metres in 5 s).
    let (drift, x) = energy_drift(&hand, &x0, &SVector::<f64, 3>::zeros());
    eprintln!(
        "tower hoist energy drift, u = 0: {drift:e}, final l = {}",
        x[4]
    );
    assert!(x[4] > 10.0, "the rope should pay out, l = {}", x[4]);
    assert!(drift < 1e-8, "relative energy drift {drift:e}");
    // The hoist holding the load against its weight: l stays near its start.
    let u = SVector::<f64, 3>::from([0.0, 0.0, -hand.m * hand.g]);
    let (drift, x) = energy_drift(&hand, &x0, &u);
    eprintln!(
        "tower hoist energy drift, F3 = -m g: {drift:e}, final l = {}",
        x[4]
    );
    assert!(drift < 1e-8, "relative energy drift {drift:e}");
}

// ----------------------------------------------------------------------------------------------
// Named points

/// One named point written out by hand: name, mass (0 for a point without one) and position
/// in the fixed frame, z up.
type HandPoint = (&'static str, f64, Vector3<f64>);

/// The point `(a, b, z)` of a frame turned by `phi` about the vertical, in the fixed frame.
fn turned(phi: f64, a: f64, b: f64, z: f64) -> Vector3<f64> {
    let (s, c) = phi.sin_cos();
    Vector3::new(c * a - s * b, s * a + c * b, z)
}

/// Worst errors of a model's named points at random states (default parameters).
#[derive(Debug)]
struct PointErrors {
    /// `points` against the hand-written positions, relative to the largest coordinate.
    position: f64,
    /// `point_jacobian` against fourth-order differences of the hand-written positions.
    jacobian: f64,
    /// `1/2 q' M q'` against `sum 1/2 m_i |J_i q'|^2 + extra`, with the model's `J_i`.
    kinetic: f64,
}

/// Compares `Md`'s named points with `hand(q)` and its inertia with the points' masses and
/// the extra kinetic energy `extra(q, q')`.
fn point_errors<Md, const NQ: usize, const NX: usize, const NU: usize>(
    hand: impl Fn(&SVector<f64, NQ>) -> Vec<HandPoint>,
    extra: impl Fn(&SVector<f64, NQ>, &SVector<f64, NQ>) -> f64,
    states: usize,
) -> PointErrors
where
    Md: CraneModel<NQ, NX, NU>,
{
    let p = Md::Params::default();
    let mut rng = Xoshiro256StarStar::seed_from_u64(17);
    let names: Vec<&str> = hand(&SVector::zeros()).iter().map(|h| h.0).collect();
    assert_eq!(Md::info().points, &names[..], "{}", Md::info().name);
    let n = names.len();
    let mut e = PointErrors {
        position: 0.0,
        jacobian: 0.0,
        kinetic: 0.0,
    };
    for _ in 0..states {
        let (q, qd) = random_state::<Md, NQ, NX, NU>(&mut rng);
        let expected = hand(&q);
        let mut r = vec![[0.0; 3]; n];
        Md::points(&p, &q, &mut r).unwrap();
        let mut j = vec![[[0.0; NQ]; 3]; n];
        Md::point_jacobian(&p, &q, &mut j).unwrap();
        let scale = expected.iter().fold(1e-300f64, |s, h| s.max(h.2.amax()));
        let mut kinetic = extra(&q, &qd);
        for (i, (_, mass, at)) in expected.iter().enumerate() {
            let got = Vector3::from(r[i]);
            e.position = e.position.max((got - at).amax() / scale);
            let jac = SMatrix::<f64, 3, NQ>::from_fn(|a, k| j[i][a][k]);
            let fd = SMatrix::<f64, 3, NQ>::from_fn(|a, k| {
                diff4(|y| hand(y)[i].2[a], &q, k, H_POSITION)
            });
            e.jacobian = e.jacobian.max(rel(&jac, &fd));
            kinetic += 0.5 * mass * (jac * qd).norm_squared();
        }
        let m = Md::mass_matrix(&p, &q).unwrap();
        let t = 0.5 * qd.dot(&(m * qd));
        e.kinetic = e.kinetic.max((t - kinetic).abs() / t.abs().max(1e-300));
    }
    e
}

fn assert_points_match(e: PointErrors, name: &str) {
    // Positions: rounding only. The Jacobian: the error of the fourth-order differences.
    assert!(
        e.position < 1e-14 && e.jacobian < 1e-9 && e.kinetic < 1e-12,
        "{name}: {e:?}"
    );
}

/// The tower crane (defaults of `model/tower_crane.ron`): trolley at `(eta, 0, 0)` and payload at
/// `(eta + L s1 c2, L s2, -L c1 c2)` in the jib frame turned by `phi`; the jib `1/2 J phi'^2`.
fn tower_points(q: &SVector<f64, 4>) -> Vec<HandPoint> {
    let (m_trolley, m, l) = (2.0, 1.0, 1.0);
    let (phi, eta, d1, d2) = (q[0], q[1], q[2], q[3]);
    vec![
        ("trolley", m_trolley, turned(phi, eta, 0.0, 0.0)),
        (
            "payload",
            m,
            turned(
                phi,
                eta + l * d1.sin() * d2.cos(),
                l * d2.sin(),
                -l * d1.cos() * d2.cos(),
            ),
        ),
    ]
}

fn tower_jib(_: &SVector<f64, 4>, qd: &SVector<f64, 4>) -> f64 {
    0.5 * 5.0 * qd[0] * qd[0]
}

#[test]
fn tower_crane_points_are_its_geometry() {
    assert_points_match(
        point_errors::<TowerCrane, 4, 8, 2>(tower_points, tower_jib, 200),
        "tower",
    );
    assert_points_match(
        point_errors::<TowerGeometry, 4, 8, 2>(tower_points, tower_jib, 200),
        "tower_geometry",
    );
    // The hand-written model's hand-written points and Jacobian.
    assert_points_match(
        point_errors::<crane_testkit::handwritten::TowerCrane, 4, 8, 2>(
            tower_points,
            tower_jib,
            200,
        ),
        "tower (hand-written)",
    );
}

#[test]
fn tower_hoist_points_are_its_geometry() {
    let hand = HoistHand::DEFAULT;
    let points = |q: &SVector<f64, 5>| -> Vec<HandPoint> {
        let [(mt, trolley), (m, payload)] = hand.bodies(q);
        vec![("trolley", mt, trolley), ("payload", m, payload)]
    };
    let extra = |_: &SVector<f64, 5>, qd: &SVector<f64, 5>| {
        0.5 * hand.j * qd[0] * qd[0] + 0.5 * hand.mh * qd[2] * qd[2]
    };
    assert_points_match(
        point_errors::<TowerHoist, 5, 10, 3>(points, extra, 200),
        "tower_hoist",
    );
}

#[test]
fn overhead_crane_points_are_its_geometry() {
    // Fixed frame: trolley at (x, y, 0), the payload on a rope of length L below it with the
    // swing angles theta1 (in the x-z plane) and theta2 (out of it); bridge and trolley as
    // translating masses Mx (along x) and My (along y).
    let (mx, my, m, l) = (5.0, 2.0, 1.0, 1.0);
    let points = |q: &SVector<f64, 4>| -> Vec<HandPoint> {
        let (x, y, t1, t2) = (q[0], q[1], q[2], q[3]);
        vec![
            ("trolley", 0.0, Vector3::new(x, y, 0.0)),
            (
                "payload",
                m,
                Vector3::new(
                    x + l * t1.sin() * t2.cos(),
                    y + l * t2.sin(),
                    -l * t1.cos() * t2.cos(),
                ),
            ),
        ]
    };
    let extra = |_: &SVector<f64, 4>, qd: &SVector<f64, 4>| {
        0.5 * mx * qd[0] * qd[0] + 0.5 * my * qd[1] * qd[1]
    };
    assert_points_match(
        point_errors::<Overhead, 4, 8, 2>(points, extra, 200),
        "overhead",
    );
}

#[test]
fn boom_crane_points_are_its_geometry() {
    // The structure turned by phi; in its frame the boom tip at (lb cos beta, 0, lb sin beta)
    // and the payload on a rope of length L below the tip, swing angles delta1 (in the boom
    // plane) and delta2 (across it). The structure J0 phi'^2 / 2 and the boom as a slender rod
    // about its pivot, Jb (beta'^2 + cos^2 beta phi'^2) / 2.
    let (j0, jb, m, lb, l) = (2.0, 2.6666666666666665, 1.0, 2.0, 1.0);
    let points = |q: &SVector<f64, 4>| -> Vec<HandPoint> {
        let (phi, beta, d1, d2) = (q[0], q[1], q[2], q[3]);
        let (a, z) = (lb * beta.cos(), lb * beta.sin());
        vec![
            ("boom_tip", 0.0, turned(phi, a, 0.0, z)),
            (
                "payload",
                m,
                turned(
                    phi,
                    a + l * d1.sin() * d2.cos(),
                    l * d2.sin(),
                    z - l * d1.cos() * d2.cos(),
                ),
            ),
        ]
    };
    let extra = |q: &SVector<f64, 4>, qd: &SVector<f64, 4>| {
        let cb = q[1].cos();
        0.5 * j0 * qd[0] * qd[0] + 0.5 * jb * (qd[1] * qd[1] + cb * cb * qd[0] * qd[0])
    };
    assert_points_match(point_errors::<Boom, 4, 8, 2>(points, extra, 200), "boom");
}

#[test]
fn double_pendulum_points_are_its_geometry() {
    let hand = CartDoublePendulum::DEFAULT;
    let points = |q: &SVector<f64, 3>| -> Vec<HandPoint> {
        let (x, t1, t2) = (q[0], q[1], q[2]);
        let hook = Vector3::new(x + hand.l1 * t1.sin(), 0.0, -hand.l1 * t1.cos());
        let payload = hook + Vector3::new(hand.l2 * t2.sin(), 0.0, -hand.l2 * t2.cos());
        vec![
            ("trolley", 0.0, Vector3::new(x, 0.0, 0.0)),
            ("hook", hand.m1, hook),
            ("payload", hand.m2, payload),
        ]
    };
    let extra = |_: &SVector<f64, 3>, qd: &SVector<f64, 3>| 0.5 * hand.m_cart * qd[0] * qd[0];
    assert_points_match(
        point_errors::<DoublePendulum, 3, 6, 1>(points, extra, 200),
        "double_pendulum",
    );
}
