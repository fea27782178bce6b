//! Weights refit to a crane whose parameters differ from those a study was tuned for (a
//! heavier crane, a longer rope), the third opinion `crane tune` prints.
//!
//! A study's weights `Q`, `r` are tuned for its model's parameters. On another crane the same
//! weights can give a much slower closed loop: the linearized closed loop `A - B K` with the
//! gain `K = (1/r) B'P` of `A'P + PA + Q - P (2/r) B B' P = 0` (the law at `rho -> infinity`)
//! decays as `e^(-sigma t)`, `sigma = -max Re lambda(A - B K)`, and on the tower crane `sigma`
//! drops from 1.1 1/s (the study's crane) to 0.24 1/s with a five times heavier trolley and
//! jib, or 0.20 1/s with a five times longer rope: a settle time of 3-4 time constants
//! becomes 12-15 s. Scaling `Q` and `r` together changes nothing (only `Q / r` shapes the
//! gain); what the heavier or longer crane needs is another balance between the swing and the
//! drives, and between the state and the input.
//!
//! The refit keeps the study's weights as the shape and searches the two ratios that matter:
//!
//! ```text
//! Q'_ii = s Q_ii   for the swing coordinates (those no input drives) and their rates
//! Q'_ii = Q_ii     for the driven coordinates and their rates
//! r'    = t r
//! ```
//!
//! over `s` in [`SWING_SCALES`] and `t` in [`INPUT_SCALES`], aiming at the decay rate
//! `sigma_0` the study's weights give on the crane they were tuned for (the model file's
//! parameters, at the same operating point):
//!
//! - if the study's weights reach [`TIE`] `sigma_0` on this crane, they are kept;
//! - else, of the pairs that reach `sigma_0`, the one with the smallest largest gain
//!   `max |K_ij|` (the least input for the speed asked; a faster loop only saturates the
//!   drives sooner);
//! - else (no pair reaches it), the fastest pair.
//!
//! It is a property of the linearization at one operating point: it says nothing of the input
//! limits or of the trolley's travel. The closed-loop search (`crane tune --retune`,
//! [`crate::tune::retune`]) therefore runs the study's tests: it tries the decay rule's pair
//! first and then every [`Candidate`] of [`family`] (the swing's weights, the driven
//! positions' weights and `r` each scaled) in the order of [`search_order`] and runs every
//! limited law on every test of the study with each; a law keeps the first candidate with
//! which it settles every test, and if none does the one [`select`] prefers of its runs.

use crane_runtime::linalg::{
    real_schur, schur_eigenvalues, solve_care, RiccatiParams, RiccatiWorkspace,
};
use crane_runtime::model::ModelInfo;
use nalgebra::SMatrix;

/// The factors `s` tried on the swing coordinates' weights.
pub const SWING_SCALES: [f64; 6] = [1.0, 2.0, 5.0, 10.0, 20.0, 50.0];
/// The factors `t` tried on the input weight.
pub const INPUT_SCALES: [f64; 4] = [1.0, 0.5, 0.2, 0.1];
/// Decay rates at least this fraction of the fastest count as equally fast.
pub const TIE: f64 = 0.95;

/// The linearized closed loop of one pair of weights.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Decay {
    /// `sigma = -max Re lambda(A - B K)`, 1/s (negative if the closed loop is unstable).
    pub rate: f64,
    /// The largest gain `max |K_ij|`.
    pub max_gain: f64,
}

/// The refit weights and what they give.
#[derive(Clone, Debug, PartialEq)]
pub struct Retuned<const NX: usize> {
    /// The diagonal of the refit `Q`.
    pub q: [f64; NX],
    /// The refit input weight.
    pub r: f64,
    /// The factor `s` on the swing coordinates' weights.
    pub swing_scale: f64,
    /// The factor `t` on `r`.
    pub input_scale: f64,
    /// The closed loop with the refit weights.
    pub decay: Decay,
    /// The closed loop with the study's weights, for comparison.
    pub study: Decay,
}

/// The decay rate and largest gain of the law at `rho -> infinity` with weights `q`, `r` on
/// the linearization `A`, `B`; an error sentence if the Riccati equation or the eigenvalues
/// cannot be solved.
pub fn decay<const NX: usize, const NU: usize>(
    a: &SMatrix<f64, NX, NX>,
    b: &SMatrix<f64, NX, NU>,
    q: &SMatrix<f64, NX, NX>,
    r: f64,
) -> Result<Decay, String> {
    let s = b * b.transpose() * (2.0 / r);
    let mut p = SMatrix::<f64, NX, NX>::zeros();
    let mut ws = RiccatiWorkspace::<NX>::new();
    let params = RiccatiParams {
        warm_start: false,
        ..RiccatiParams::default()
    };
    solve_care::<NX>(a, &s, q, &params, &mut ws, &mut p).map_err(|e| {
        format!(
            "the Riccati equation has no stabilizing solution with these weights: {}",
            crate::error::clause(e)
        )
    })?;
    let k = b.transpose() * p / r;
    let closed = a - b * k;
    let mut t = closed.as_slice().to_vec();
    real_schur(&mut t, None, NX)
        .map_err(|_| "the eigenvalues of the closed loop could not be computed".to_string())?;
    let mut slowest = f64::NEG_INFINITY;
    schur_eigenvalues(&t, NX, |re, _| slowest = slowest.max(re));
    Ok(Decay {
        rate: -slowest,
        max_gain: k.amax(),
    })
}

/// Per coordinate of `info`, whether it is a swing coordinate (one no input drives).
pub fn swing_coordinates(info: &ModelInfo) -> Vec<bool> {
    (0..info.coordinates.len())
        .map(|c| info.inputs.iter().all(|u| u.drives != c))
        .collect()
}

/// The study's weights `q` (diagonal), `r` refit to the linearization `A`, `B` of the crane
/// at hand so that its closed loop decays at `target` 1/s (see the module docs); `swing[c]`
/// says whether coordinate `c` (states `2c`, `2c + 1`) is a swing coordinate.
pub fn refit<const NX: usize, const NU: usize>(
    swing: &[bool],
    a: &SMatrix<f64, NX, NX>,
    b: &SMatrix<f64, NX, NU>,
    q: &SMatrix<f64, NX, NX>,
    r: f64,
    target: f64,
) -> Result<Retuned<NX>, String> {
    let diagonal: [f64; NX] = core::array::from_fn(|i| q[(i, i)]);
    let weights = |s: f64| -> [f64; NX] {
        core::array::from_fn(|i| {
            if swing.get(i / 2).copied().unwrap_or(false) {
                s * diagonal[i]
            } else {
                diagonal[i]
            }
        })
    };
    let study = decay(a, b, q, r)?;
    let chosen = if study.rate >= TIE * target {
        (1.0, 1.0, study)
    } else {
        let mut tried = Vec::with_capacity(SWING_SCALES.len() * INPUT_SCALES.len());
        for &s in &SWING_SCALES {
            let qs = SMatrix::<f64, NX, NX>::from_diagonal(&weights(s).into());
            for &t in &INPUT_SCALES {
                // A pair whose Riccati equation fails is skipped.
                if let Ok(d) = decay(a, b, &qs, t * r) {
                    tried.push((s, t, d));
                }
            }
        }
        let reaching = tried
            .iter()
            .copied()
            .filter(|(_, _, d)| d.rate >= target)
            .min_by(|x, y| x.2.max_gain.total_cmp(&y.2.max_gain));
        let fastest = || {
            tried
                .iter()
                .copied()
                .max_by(|x, y| x.2.rate.total_cmp(&y.2.rate))
        };
        reaching.or_else(fastest).unwrap_or((1.0, 1.0, study))
    };
    let (s, t, d) = chosen;
    Ok(Retuned {
        q: weights(s),
        r: t * r,
        swing_scale: s,
        input_scale: t,
        decay: d,
        study,
    })
}

/// The factors tried on the driven coordinates' position weights by the closed-loop search
/// ([`family`]): a larger one holds the drives nearer their setpoints (the trolley within its
/// travel while it catches a swing).
pub const DRIVE_SCALES: [f64; 3] = [1.0, 3.0, 0.3];

/// One candidate of the closed-loop search: the study's weights with the swing coordinates'
/// weights (positions and rates) times `swing`, the driven coordinates' position weights
/// times `drive` and `r` times `input`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Candidate {
    /// The factor on the swing coordinates' weights.
    pub swing: f64,
    /// The factor on the driven coordinates' position weights.
    pub drive: f64,
    /// The factor on `r`.
    pub input: f64,
}

impl Candidate {
    /// The study's weights unchanged.
    pub const STUDY: Candidate = Candidate {
        swing: 1.0,
        drive: 1.0,
        input: 1.0,
    };

    /// The diagonal of `Q` of this candidate from the study's diagonal `q`; `swing[c]` says
    /// whether coordinate `c` (states `2c`, `2c + 1`) is a swing coordinate.
    pub fn weights<const NX: usize>(&self, swing: &[bool], q: &[f64; NX]) -> [f64; NX] {
        core::array::from_fn(|i| {
            if swing.get(i / 2).copied().unwrap_or(false) {
                self.swing * q[i]
            } else if i % 2 == 0 {
                self.drive * q[i]
            } else {
                q[i]
            }
        })
    }
}

/// Every candidate of the closed-loop search: [`SWING_SCALES`] x [`DRIVE_SCALES`] x
/// [`INPUT_SCALES`].
pub fn family() -> Vec<Candidate> {
    let mut all = Vec::new();
    for &swing in &SWING_SCALES {
        for &drive in &DRIVE_SCALES {
            for &input in &INPUT_SCALES {
                all.push(Candidate {
                    swing,
                    drive,
                    input,
                });
            }
        }
    }
    all
}

/// What the closed-loop runs of one candidate gave.
#[derive(Clone, Debug, PartialEq)]
pub struct Trial {
    /// The weights tried.
    pub candidate: Candidate,
    /// The runs (law and test) that settled.
    pub settled: usize,
    /// The runs made.
    pub runs: usize,
    /// The largest settle time over the runs that settled, s (0 if none settled).
    pub worst_settle: f64,
    /// The largest gain `max |K_ij|` of the linearization the decay rule uses.
    pub max_gain: f64,
    /// One sentence per run that did not settle (law, test and why).
    pub failures: Vec<String>,
    /// The law and test (1-based) of each run that did not settle.
    pub failed: Vec<(&'static str, usize)>,
}

impl Trial {
    /// Every run settled.
    pub fn all_settled(&self) -> bool {
        self.settled == self.runs
    }
}

/// The selection rule of the closed-loop search: the trial with the most runs that settle;
/// of those, the smallest worst settle time (within [`SETTLE_TIE`] s), then the smallest
/// largest gain. `None` if `trials` is empty.
pub fn select(trials: &[Trial]) -> Option<usize> {
    let mut best: Option<usize> = None;
    for (i, t) in trials.iter().enumerate() {
        let better = match best.map(|b| &trials[b]) {
            None => true,
            Some(b) if t.settled != b.settled => t.settled > b.settled,
            Some(b) if (t.worst_settle - b.worst_settle).abs() > SETTLE_TIE => {
                t.worst_settle < b.worst_settle
            }
            Some(b) => t.max_gain < b.max_gain,
        };
        if better {
            best = Some(i);
        }
    }
    best
}

/// Worst settle times closer than this count as equal in [`select`], s (ten sampling periods
/// of the shipped studies).
pub const SETTLE_TIE: f64 = 0.1;

/// The order in which the closed-loop search tries `family`: `first` (the decay rule's
/// choice) first, then the others by their largest gain, smallest first (`gain[i]` of
/// `family[i]`; a candidate without a gain, whose Riccati equation failed, last).
pub fn search_order(family: &[Candidate], gain: &[Option<f64>], first: Candidate) -> Vec<usize> {
    let mut order: Vec<usize> = (0..family.len()).collect();
    order.sort_by(|&a, &b| {
        let key = |i: usize| (family[i] != first, gain[i].unwrap_or(f64::INFINITY));
        let (ka, kb) = (key(a), key(b));
        ka.0.cmp(&kb.0).then(ka.1.total_cmp(&kb.1))
    });
    order
}

#[cfg(test)]
mod tests {
    use super::*;
    use nalgebra::{Matrix2, Matrix4x1};

    /// A cart of mass `mc` under a pendulum of mass `m` and length `l` (positions x, theta),
    /// linearized hanging down: states (x, x', theta, theta'), one input (the cart force).
    fn cart_pendulum(mc: f64, m: f64, l: f64) -> (SMatrix<f64, 4, 4>, Matrix4x1<f64>) {
        let g = 9.81;
        let mut a = SMatrix::<f64, 4, 4>::zeros();
        a[(0, 1)] = 1.0;
        a[(2, 3)] = 1.0;
        a[(1, 2)] = m * g / mc;
        a[(3, 2)] = -(mc + m) * g / (mc * l);
        let b = Matrix4x1::new(0.0, 1.0 / mc, 0.0, -1.0 / (mc * l));
        (a, b)
    }

    #[test]
    fn the_decay_rate_is_that_of_the_closed_loop_eigenvalues() {
        // A double integrator: A - B K has the characteristic polynomial s^2 + k2 s + k1,
        // whose roots give the decay rate independently of the Schur form.
        let a = Matrix2::new(0.0, 1.0, 0.0, 0.0);
        let b = nalgebra::Matrix2x1::new(0.0, 1.0);
        let q = Matrix2::identity();
        let r = 0.5;
        let d = decay(&a, &b, &q, r).unwrap();
        let s = b * b.transpose() * (2.0 / r);
        let mut p = Matrix2::zeros();
        let mut ws = RiccatiWorkspace::<2>::new();
        solve_care::<2>(&a, &s, &q, &RiccatiParams::default(), &mut ws, &mut p).unwrap();
        let k = b.transpose() * p / r;
        let (k1, k2) = (k[0], k[1]);
        let disc = k2 * k2 - 4.0 * k1;
        let slowest = if disc >= 0.0 {
            (-k2 + disc.sqrt()) / 2.0
        } else {
            -k2 / 2.0
        };
        assert!(
            (d.rate + slowest).abs() < 1e-10,
            "{} vs {}",
            d.rate,
            -slowest
        );
        assert!((d.max_gain - k1.abs().max(k2.abs())).abs() < 1e-12);
    }

    #[test]
    fn refitting_restores_the_decay_a_longer_rope_lost() {
        // The cart is driven, the pendulum swings.
        let swing = [false, true];
        let q = SMatrix::<f64, 4, 4>::from_diagonal(&[20.0, 2.0, 40.0, 5.0].into());
        let r = 0.02;
        let (a1, b1) = cart_pendulum(3.0, 1.0, 1.0);
        let (a5, b5) = cart_pendulum(3.0, 1.0, 5.0);
        let target = decay(&a1, &b1, &q, r).unwrap().rate;
        // On the crane the weights were tuned for, they are kept.
        let same = refit(&swing, &a1, &b1, &q, r, target).unwrap();
        assert_eq!((same.swing_scale, same.input_scale), (1.0, 1.0));
        assert_eq!(same.r, r);
        // On the long rope they lose decay; the refit wins it back (or as much as the pairs
        // can) by weighting the swing more, changing only the swing entries.
        let long = refit(&swing, &a5, &b5, &q, r, target).unwrap();
        assert!(long.study.rate < TIE * target, "{long:?} vs {target}");
        assert!(long.decay.rate > long.study.rate, "{long:?}");
        assert!(long.swing_scale > 1.0, "{long:?}");
        assert_eq!(long.q[0], 20.0);
        assert_eq!(long.q[1], 2.0);
        assert_eq!(long.q[2], 40.0 * long.swing_scale);
        assert_eq!(long.q[3], 5.0 * long.swing_scale);
        // The rule's choice, recomputed: of the pairs reaching the target the smallest gain,
        // else the fastest.
        let mut pairs = Vec::new();
        for &s in &SWING_SCALES {
            for &t in &INPUT_SCALES {
                let qs =
                    SMatrix::<f64, 4, 4>::from_diagonal(&[20.0, 2.0, 40.0 * s, 5.0 * s].into());
                pairs.push((s, t, decay(&a5, &b5, &qs, t * r).unwrap()));
            }
        }
        let reaching: Vec<_> = pairs.iter().filter(|p| p.2.rate >= target).collect();
        let expected = if reaching.is_empty() {
            pairs
                .iter()
                .max_by(|x, y| x.2.rate.total_cmp(&y.2.rate))
                .unwrap()
        } else {
            *reaching
                .iter()
                .min_by(|x, y| x.2.max_gain.total_cmp(&y.2.max_gain))
                .unwrap()
        };
        assert_eq!(
            (long.swing_scale, long.input_scale),
            (expected.0, expected.1)
        );
    }

    fn trial(settled: usize, worst_settle: f64, max_gain: f64) -> Trial {
        Trial {
            candidate: Candidate::STUDY,
            settled,
            runs: 4,
            worst_settle,
            max_gain,
            failures: Vec::new(),
            failed: Vec::new(),
        }
    }

    #[test]
    fn the_selection_prefers_more_settled_runs_then_speed_then_the_smaller_gain() {
        assert_eq!(select(&[]), None);
        // More runs that settle wins over speed and gain.
        let t = [trial(3, 2.0, 1.0), trial(4, 9.0, 50.0), trial(2, 1.0, 0.5)];
        assert_eq!(select(&t), Some(1));
        // Equally many: the faster worst run.
        let t = [trial(4, 9.0, 1.0), trial(4, 6.0, 50.0), trial(4, 7.0, 0.5)];
        assert_eq!(select(&t), Some(1));
        // Worst settle times within the tie: the smaller gain, wherever it stands.
        let t = [
            trial(4, 6.0, 5.0),
            trial(4, 6.0 + 0.5 * SETTLE_TIE, 2.0),
            trial(4, 6.0 - 0.5 * SETTLE_TIE, 3.0),
        ];
        assert_eq!(select(&t), Some(1));
        assert!(t[1].all_settled());
        assert!(!trial(3, 1.0, 1.0).all_settled());
    }

    #[test]
    fn the_search_tries_the_first_guess_then_the_smaller_gains() {
        let family = family();
        assert_eq!(
            family.len(),
            SWING_SCALES.len() * DRIVE_SCALES.len() * INPUT_SCALES.len()
        );
        assert!(family.contains(&Candidate::STUDY));
        // Gains in reverse order of the family, one candidate without a gain.
        let mut gain: Vec<Option<f64>> = (0..family.len()).map(|i| Some(-(i as f64))).collect();
        gain[family.len() - 1] = None;
        let first = family[3];
        let order = search_order(&family, &gain, first);
        assert_eq!(order.len(), family.len());
        assert_eq!(order[0], 3);
        assert_eq!(*order.last().unwrap(), family.len() - 1);
        let rest: Vec<f64> = order[1..family.len() - 1]
            .iter()
            .map(|&i| gain[i].unwrap())
            .collect();
        assert!(rest.windows(2).all(|w| w[0] <= w[1]), "{rest:?}");
    }

    #[test]
    fn a_candidate_scales_only_its_own_weights() {
        // Coordinates: driven, swing (states 0, 1 driven; 2, 3 swing).
        let swing = [false, true];
        let q = [20.0, 2.0, 40.0, 5.0];
        let c = Candidate {
            swing: 5.0,
            drive: 3.0,
            input: 0.1,
        };
        assert_eq!(c.weights(&swing, &q), [60.0, 2.0, 200.0, 25.0]);
        assert_eq!(Candidate::STUDY.weights(&swing, &q), q);
    }
}
