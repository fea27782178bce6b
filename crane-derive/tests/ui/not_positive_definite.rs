// An inertia matrix that is indefinite at the sampled points.
use crane_derive::CraneModel;

#[derive(CraneModel)]
#[crane(model = "tests/ui/not_positive_definite.ron")]
pub struct Model;

fn main() {}
