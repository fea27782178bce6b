// A malformed expression.
use crane_derive::CraneModel;

#[derive(CraneModel)]
#[crane(model = "tests/fixtures/syntax_error.ron")]
pub struct Model;

fn main() {}
