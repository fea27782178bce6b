// A coordinate no input drives, pulled by gravity at rest: the rope length without its hoist.
use crane_derive::CraneModel;

#[derive(CraneModel)]
#[crane(model = "tests/ui/undriven_hoist.ron")]
pub struct Model;

fn main() {}
