//! The reference cases (`tests/data/tower_crane_cases.json`): independent ground truth.

use serde::Deserialize;
use std::collections::BTreeMap;
use std::fmt;

/// One reference case: a point and the exact values of everything there.
#[allow(non_snake_case)]
#[derive(Clone, Debug, Deserialize)]
pub struct Case {
    /// Parameter values by name.
    pub params: BTreeMap<String, f64>,
    pub x: Vec<f64>,
    pub u: Vec<f64>,
    pub M: Vec<Vec<f64>>,
    pub Cqd: Vec<f64>,
    pub G: Vec<f64>,
    pub f: Vec<f64>,
    pub g: Vec<Vec<f64>>,
    pub xdot: Vec<f64>,
    pub A: Vec<Vec<f64>>,
    pub B: Vec<Vec<f64>>,
}

#[derive(Deserialize)]
struct CaseFile {
    cases: Vec<Case>,
}

/// A reference file that could not be read.
#[derive(Debug)]
pub struct CaseError(pub String);

impl fmt::Display for CaseError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(&self.0)
    }
}

impl std::error::Error for CaseError {}

/// Reads a reference file `{"cases": [...]}`.
pub fn load_cases(path: &str) -> Result<Vec<Case>, CaseError> {
    let text = std::fs::read_to_string(path).map_err(|e| CaseError(format!("{path}: {e}")))?;
    let file: CaseFile =
        serde_json::from_str(&text).map_err(|e| CaseError(format!("{path}: {e}")))?;
    Ok(file.cases)
}
