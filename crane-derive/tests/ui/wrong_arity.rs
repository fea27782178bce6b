// A function called with two arguments.
use crane_derive::CraneModel;

#[derive(CraneModel)]
#[crane(model = "tests/fixtures/wrong_arity.ron")]
pub struct Model;

fn main() {}
