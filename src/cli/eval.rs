//! `crane eval`: every quantity of a model at one point, as JSON.

use super::{json_arg, model, usage, CliError};
use crane::study::UniqueMap;
use serde::Deserialize;
use serde_json::Value;

/// Arguments of `crane eval`.
#[derive(clap::Args)]
pub struct Args {
    /// Model name (see `crane models`).
    #[arg(long, default_value = "tower")]
    model: String,
    /// Parameter overrides as a JSON object, e.g. '{"m": 1.5}'.
    #[arg(long)]
    params: Option<String>,
    /// The state as a JSON list.
    #[arg(long, required_unless_present = "cases", conflicts_with = "cases")]
    x: Option<String>,
    /// The input as a JSON list.
    #[arg(long, required_unless_present = "cases", conflicts_with = "cases")]
    u: Option<String>,
    /// A JSON file with a list of {"params"?: {...}, "x": [...], "u": [...]}.
    #[arg(long)]
    cases: Option<String>,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct Point {
    #[serde(default)]
    params: UniqueMap<f64>,
    x: Vec<f64>,
    u: Vec<f64>,
}

/// Runs `crane eval`.
pub fn run(args: &Args) -> Result<(), CliError> {
    let m = model(&args.model)?;
    let base: UniqueMap<f64> = match &args.params {
        Some(text) => crane::registry::params_from_json("params", text)?,
        None => UniqueMap::new(),
    };
    let eval = |params: &UniqueMap<f64>, x: &[f64], u: &[f64]| {
        let mut all = base.clone();
        for (k, v) in params.iter() {
            all.insert(k.clone(), *v);
        }
        m.eval(&all, x, u)
    };
    let out = if let Some(path) = &args.cases {
        let text = std::fs::read_to_string(path).map_err(|e| usage(format!("{path}: {e}")))?;
        let points: Vec<Point> = serde_json::from_str(&text)
            .map_err(|e| usage(format!("{path}: invalid cases: {e}")))?;
        let results = points
            .iter()
            .enumerate()
            .map(|(k, p)| {
                eval(&p.params, &p.x, &p.u).map_err(|e| match e {
                    CliError::Input(m) => usage(format!("{path}: case {k}: {m}")),
                    CliError::Failed(m) => CliError::Failed(format!("{path}: case {k}: {m}")),
                })
            })
            .collect::<Result<Vec<_>, _>>()?;
        Value::from(results)
    } else {
        let x: Vec<f64> = json_arg("x", args.x.as_deref().unwrap_or_default())?;
        let u: Vec<f64> = json_arg("u", args.u.as_deref().unwrap_or_default())?;
        eval(&UniqueMap::new(), &x, &u)?
    };
    println!(
        "{}",
        serde_json::to_string_pretty(&out).map_err(|e| CliError::Failed(e.to_string()))?
    );
    Ok(())
}
