// m12 and m21 given with different expressions.
use crane_derive::CraneModel;

#[derive(CraneModel)]
#[crane(model = "tests/fixtures/inertia_both_triangles.ron")]
pub struct Model;

fn main() {}
