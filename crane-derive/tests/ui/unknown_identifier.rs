// An undeclared name in an expression, with a did-you-mean suggestion.
use crane_derive::CraneModel;

#[derive(CraneModel)]
#[crane(model = "tests/fixtures/unknown_identifier.ron")]
pub struct Model;

fn main() {}
