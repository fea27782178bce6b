// A model path that does not exist.
use crane_derive::CraneModel;

#[derive(CraneModel)]
#[crane(model = "tests/fixtures/no_such_model.ron")]
pub struct Model;

fn main() {}
