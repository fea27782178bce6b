//! The subcommands of `crane`, one file each, and the options they share.

pub mod basin;
pub mod check;
pub mod codegen;
pub mod compare;
pub mod eval;
pub mod models;
pub mod montecarlo;
pub mod ocp;
pub mod simulate;
pub mod study;
pub mod tune;

use crane::error::input;
pub use crane::error::Error as CliError;
use crane::registry::{params_from_json, RunOptions, StudySource};
use crane::study::{ControllerSpec, FilterSpec, UniqueMap};
use std::path::PathBuf;

/// Shorthand: an invalid-input error.
pub fn usage(msg: impl Into<String>) -> CliError {
    input(msg)
}

/// Looks up `--model`.
pub fn model(key: &str) -> Result<&'static dyn crane::registry::AnyModel, CliError> {
    crane::registry::find(key)
}

/// Parses a JSON argument, naming the argument in the error.
pub fn json_arg<T: serde::de::DeserializeOwned>(name: &str, text: &str) -> Result<T, CliError> {
    serde_json::from_str(text).map_err(|e| {
        usage(format!(
            "--{name}: invalid JSON: {}.",
            crane::error::clause(e)
        ))
    })
}

/// `options` with the study's weights retuned to the crane of `options` (`--retune`, see
/// `crane tune --retune`): the weights laid over the controller settings, and a note on
/// standard error of what the search found.
pub fn retuned(
    m: &dyn crane::registry::AnyModel,
    mut options: RunOptions,
) -> Result<RunOptions, CliError> {
    crane::report::stdout::note(
        "--retune: running every limited law on every test of the study with each candidate weight until it settles them all ...\n",
    );
    let family = crane::study::retune::family();
    let mut progress = crane::report::Progress::new(family.len());
    let t = m.retune(&options, &family, &[], &mut progress)?;
    crane::report::stdout::note(&format!("{}\n", describe_retuning(&t)));
    options.controller = t.controller(&options.controller);
    Ok(options)
}

/// What the closed-loop search of `crane tune --retune` found, in sentences.
pub fn describe_retuning(t: &crane::registry::Retuning) -> String {
    let per_law: Vec<String> = t
        .laws
        .iter()
        .map(|l| {
            let k = l.candidate;
            format!(
                "`{}` swing x {}, driven positions x {}, r x {}{}: {} of {} settle{}",
                l.law.name(),
                k.swing,
                k.drive,
                k.input,
                [
                    l.shaper
                        .map(|k| format!(", its shaper {}", k.to_uppercase())),
                    l.shaper_modes
                        .map(|_| ", its shaper designed for the closed loop's modes".to_string()),
                    l.error_limits
                        .as_ref()
                        .map(|_| format!(", its error bound x {}", crane::tune::ERROR_BOUND_SCALE)),
                ]
                .into_iter()
                .flatten()
                .collect::<String>(),
                l.trial.settled,
                l.trial.runs,
                if l.trial.settled > 0 {
                    format!(" (slowest {:.2} s)", l.trial.worst_settle)
                } else {
                    String::new()
                }
            )
        })
        .collect();
    let mut s = format!(
        "retuned weights, each law its own (decay rule's first guess swing x {}, r x {}; {} candidate(s) tried): {}; {} of {} runs settle; as a controller: --controller '{}'",
        t.first_guess.swing,
        t.first_guess.input,
        t.tried.len(),
        per_law.join("; "),
        t.trial.settled,
        t.trial.runs,
        t.controller_json()
    );
    for f in &t.trial.failures {
        s.push_str(&format!("\n  does not settle: {f}"));
    }
    s
}

/// One line per candidate the closed-loop search tried: its factors, how many runs settled
/// and which did not (law and test).
pub fn describe_trials(t: &crane::registry::Retuning) -> String {
    t.tried
        .iter()
        .map(|k| {
            let c = k.candidate;
            let failed: Vec<String> = k.failed.iter().map(|(l, n)| format!("{l} {n}")).collect();
            format!(
                "swing x {}, driven positions x {}, r x {}: {} of {} settle (slowest {:.2} s){}{}\n",
                c.swing,
                c.drive,
                c.input,
                k.settled,
                k.runs,
                k.worst_settle,
                if failed.is_empty() { "" } else { "; not: " },
                failed.join(", ")
            )
        })
        .collect()
}

/// The options of a closed-loop run that `simulate`, `run` and `tune` share.
#[derive(clap::Args, Clone, Debug, Default)]
pub struct RunArgs {
    /// A study file replacing the model's own (`model/NAME.study.ron` format).
    #[arg(long)]
    pub study: Option<PathBuf>,
    /// The default study (tests and Bryson's-rule tuning from the model file) instead of the
    /// model's own.
    #[arg(long, conflicts_with = "study")]
    pub default_study: bool,
    /// Controller settings over the study's, as JSON: any field of the study's controller
    /// section, e.g. law ("hinf", "paper", "lqr-step", "lqr", "shaped", "nmpc"), q (by
    /// state), r, rho, rho_factor, limits (by input, [lo, hi]), feedforward, error_limits,
    /// shaper, shaper_modes, by_law (settings of one law only, by law name).
    #[arg(long)]
    pub controller: Option<String>,
    /// Filter settings over the study's, as JSON: any of q_f, p0, r, theta,
    /// existence_margin, theta_backoff, max_backoffs, substeps.
    #[arg(long)]
    pub filter: Option<String>,
    /// Parameter values of the model and the plant, as a JSON object, e.g. '{"m": 1.5}'.
    #[arg(long)]
    pub params: Option<String>,
    /// Parameter values of the plant only, on top of --params (a model mismatch).
    #[arg(long)]
    pub plant_params: Option<String>,
    /// A constant disturbance on the plant's inputs, by input name, e.g. '{"tau1": 1.0}'.
    #[arg(long)]
    pub disturbance: Option<String>,
    /// A sensor fault to inject, e.g. '{"output": "eta", "kind": "stuck", "start": 2.0}'
    /// (kinds: stuck, dead, spike with "size").
    #[arg(long)]
    pub sensor_fault: Option<String>,
    /// Wind on a named point, added to every test, e.g. '{"steady": [2, 0, 0], "gusts":
    /// [{"start": 5, "duration": 2, "peak": [4, 0, 0]}], "turbulence": {"intensity": [0.5,
    /// 0.5, 0], "time_constant": 2, "seed": 3}}' (world-frame forces in N; "point" defaults
    /// to "payload").
    #[arg(long)]
    pub wind: Option<String>,
    /// Measurements delivered this many whole sampling periods late.
    #[arg(long, default_value_t = 0)]
    pub delay: usize,
    /// Seed of the measurement noise.
    #[arg(long, default_value_t = 1)]
    pub seed: u64,
}

impl RunArgs {
    /// The registry's run options (no output folder).
    pub fn options(&self) -> Result<RunOptions, CliError> {
        let study = match &self.study {
            Some(path) => Some(StudySource {
                path: path.display().to_string(),
                text: std::fs::read_to_string(path).map_err(|e| {
                    usage(format!("cannot read the study {}: {e}.", path.display()))
                })?,
            }),
            None => None,
        };
        let controller: ControllerSpec = match &self.controller {
            Some(t) => json_arg("controller", t)?,
            None => ControllerSpec::default(),
        };
        let filter: FilterSpec = match &self.filter {
            Some(t) => json_arg("filter", t)?,
            None => FilterSpec::default(),
        };
        let map = |name: &str, t: &Option<String>| -> Result<UniqueMap<f64>, CliError> {
            t.as_deref()
                .map_or(Ok(UniqueMap::new()), |t| params_from_json(name, t))
        };
        Ok(RunOptions {
            study,
            default_study: self.default_study,
            controller,
            filter,
            params: map("params", &self.params)?,
            plant_params: map("plant-params", &self.plant_params)?,
            disturbance: map("disturbance", &self.disturbance)?,
            sensor_fault: self
                .sensor_fault
                .as_deref()
                .map(|t| json_arg("sensor-fault", t))
                .transpose()?,
            wind: self
                .wind
                .as_deref()
                .map(|t| json_arg("wind", t))
                .transpose()?,
            delay: self.delay,
            delta_pct: 0.0,
            seed: self.seed,
            out_dir: None,
        })
    }
}
