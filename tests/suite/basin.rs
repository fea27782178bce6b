//! `crane basin`: the starts stay in the box the module documents, the outcome does not depend
//! on the number of threads, the counts add up, and a stabilizing law converges from every
//! start of a small box around the range centres (closed-loop convergence).
#![cfg(model = "overhead")]

use crane::registry::{find, RunOptions};
use crane::study::Law;

fn options(seed: u64) -> RunOptions {
    RunOptions {
        seed,
        ..RunOptions::default()
    }
}

#[test]
fn starts_stay_in_the_box_and_the_outcome_does_not_depend_on_threads() {
    let m = find("overhead").unwrap();
    let laws = [Law::Hinf, Law::LqrFixed];
    let one = m.basin(1, &laws, 0..6, 0.5, 1, &options(7)).unwrap();
    let two = m.basin(1, &laws, 0..6, 0.5, 2, &options(7)).unwrap();
    assert_eq!(one.starts, two.starts);
    assert_eq!(one.runs, two.runs);
    assert_eq!(one.summary, two.summary);

    let info = m.info();
    let omega = one.summary.omega;
    assert!(omega.is_finite() && omega > 0.0);
    for x in &one.starts {
        for (i, c) in info.coordinates.iter().enumerate() {
            let centre = 0.5 * (c.range.0 + c.range.1);
            let half = 0.25 * (c.range.1 - c.range.0);
            assert!(
                (x[2 * i] - centre).abs() <= half,
                "{} = {}",
                c.name,
                x[2 * i]
            );
            let driven = info.inputs.iter().any(|u| u.drives == i);
            if driven {
                assert_eq!(x[2 * i + 1], 0.0, "{} starts at rest", c.velocity);
            } else {
                assert!(x[2 * i + 1].abs() <= omega * half, "{}", c.velocity);
            }
        }
    }
    // A start depends on its index and the seed only: a sub-range runs the same starts.
    let part = m.basin(1, &laws, 2..5, 0.5, 2, &options(7)).unwrap();
    assert_eq!(part.first, 2);
    assert_eq!(part.starts[..], one.starts[2..5]);
    assert_eq!(part.runs[..], one.runs[2 * laws.len()..5 * laws.len()]);
    assert_eq!(part.summary.samples, 3);
    // Another seed draws other starts.
    let other = m.basin(1, &laws, 0..6, 0.5, 2, &options(8)).unwrap();
    assert_ne!(one.starts, other.starts);

    for share in &one.summary.laws {
        assert_eq!(share.converged + share.diverged + share.other, 6);
        let runs: Vec<_> = one.runs.iter().filter(|r| r.law == share.law).collect();
        assert_eq!(runs.len(), 6);
        for r in runs {
            assert!(!(r.converged && r.diverged));
            assert_eq!(r.converged, r.settle_time.is_some(), "{r:?}");
            assert_eq!(r.converged, r.reason.is_empty(), "{r:?}");
        }
    }
}

#[test]
fn a_stabilizing_law_converges_from_every_start_near_the_centre() {
    let m = find("overhead").unwrap();
    let out = m.basin(1, &[Law::Hinf], 0..8, 0.1, 2, &options(3)).unwrap();
    let hinf = &out.summary.laws[0];
    assert_eq!(hinf.converged, 8, "{:?}", out.runs);
    assert_eq!(out.summary.all_converged, 8);
    let text = crane::basin::markdown(&out.summary, m.info());
    assert!(text.contains("| hinf | 8 | 100.0 % | 0 | 0 |"), "{text}");
}

/// Sample 10 of the tower's basin (seed 1, as `crane basin --model tower --seed 1`): the
/// payload swings at about 4 rad/s and passes `|delta2| = pi/2`, where the NMPC's predictions
/// through it fail; the failed steps keep the last plan or take the terminal LQR, each next
/// step starts cold, and the NMPC converges (as the H-infinity law does from there).
#[cfg(model = "tower")]
#[test]
fn nmpc_converges_from_a_start_whose_predictions_pass_the_singular_swing() {
    let m = find("tower").unwrap();
    let out = m
        .basin(1, &[Law::Nmpc], 10..11, 1.0, 1, &options(1))
        .unwrap();
    let start = &out.starts[0];
    assert!(start[7].abs() > 4.0, "{start:?}");
    let run = &out.runs[0];
    assert_eq!(run.sample, 10);
    assert!(run.converged, "{run:?}");
}
