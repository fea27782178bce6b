//! Prints the trolley mass default and `m22` at one state of the model derived from
//! `CRANE_MODEL_DIR/model/tower_crane.ron` (the suite's copy, which it edits), or from the
//! shipped `model/tower_crane.ron` when the variable is not set.

use crane_derive::CraneModel;
use crane_runtime::CraneModel as _;

#[derive(CraneModel)]
#[crane(model = "model/tower_crane.ron")]
pub struct Probe;

/// The derive looks the model file up in `CRANE_MODEL_DIR` first, but cargo does not see what
/// a derive reads from the environment: naming the variable here makes the crate rebuild when
/// it changes, so a build with another model directory never reuses one made without it.
const MODEL_DIR: Option<&str> = option_env!("CRANE_MODEL_DIR");

fn main() {
    let _ = MODEL_DIR;
    let p = ProbeParams::default();
    let q = crane_runtime::nalgebra::Vector4::new(0.1, 1.0, 0.2, 0.3);
    let m = Probe::mass_matrix(&p, &q).expect("M at a finite state");
    println!("{} {}", p.M, m[(1, 1)]);
}
