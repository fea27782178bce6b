// A malformed RON file.
use crane_derive::CraneModel;

#[derive(CraneModel)]
#[crane(model = "tests/fixtures/ron_syntax_error.ron")]
pub struct Model;

fn main() {}
