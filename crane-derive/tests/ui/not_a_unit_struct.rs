// The derive only applies to unit structs.
use crane_derive::CraneModel;

#[derive(CraneModel)]
#[crane(model = "model/tower_crane.ron")]
pub struct Model {
    pub x: f64,
}

fn main() {}
