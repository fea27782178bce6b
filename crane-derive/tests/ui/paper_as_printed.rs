// The paper's equations as printed: m33, m34, G3 and Coriolis rows are named.
use crane_derive::CraneModel;

#[derive(CraneModel)]
#[crane(model = "tests/fixtures/paper_as_printed.ron")]
pub struct Model;

fn main() {}
