// Parameter defaults outside their declared admissible sets, and an ill-formed range.
use crane_derive::CraneModel;

#[derive(CraneModel)]
#[crane(model = "tests/ui/inadmissible_default.ron")]
pub struct Model;

fn main() {}
