//! The closed-loop search of `crane tune --retune` and `crane compare --retune`: the study's
//! weights retuned to another crane by closed-loop runs of the study's tests, each law its own.

use super::named;
use crate::error::{failed, Error};
use crate::report::Progress;
use crate::run::{
    divergence_message, load_study, metrics, params, run, settings, unsettled_message, ModelRef,
    RunOptions,
};
use crate::study::{bryson, retune, ControllerSpec, Law, Study};
use crane_runtime::control::equilibrium_input;
use crane_runtime::model::CraneModel;
use nalgebra::{SMatrix, SVector};
use rayon::prelude::*;

/// The laws the closed-loop search retunes: every law held to the input limits (`paper`,
/// the unlimited law of the paper, is left out).
pub const RETUNE_LAWS: [Law; 5] = [
    Law::Hinf,
    Law::LqrStep,
    Law::LqrFixed,
    Law::Shaped,
    Law::Nmpc,
];

/// The modes the search also designs the input shaper for, where the study leaves them to
/// the default (see [`crate::study::ControllerSpec::shaper_modes`]).
pub const SHAPER_MODES_TRIED: &str = "closed_loop";

/// The shaper the search also tries where the study leaves it to the default (ZVD): ZV, half
/// as long, for a swing period that is long against the time between setpoint jumps.
pub const SHAPER_TRIED: &str = "zv";

/// The factor the search also tries on the study's error bound (`error_limits`) for the
/// fixed-gain laws (`lqr`, `shaped`). The bound keeps the per-step laws' saturated input from
/// flipping through the `u(t_{k-1})` their linearization depends on; a fixed gain has no such
/// dependence, and the bound only slows its approach to a distant setpoint.
pub const ERROR_BOUND_SCALE: f64 = 4.0;

/// What the closed-loop search chose for one law.
#[derive(Clone, Debug)]
pub struct LawRetuning {
    /// The law.
    pub law: Law,
    /// The weights chosen.
    pub candidate: retune::Candidate,
    /// The modes its shaper is designed for (`shaped` only; `None`: the study's).
    pub shaper_modes: Option<&'static str>,
    /// Its shaper (`shaped` only; `None`: the study's).
    pub shaper: Option<&'static str>,
    /// The error bound by state name, where the search relaxed it ([`ERROR_BOUND_SCALE`];
    /// `None`: the study's).
    pub error_limits: Option<Vec<(String, f64)>>,
    /// The diagonal of `Q` by state name.
    pub q: Vec<(String, f64)>,
    /// The input weight.
    pub r: f64,
    /// The law's runs with these settings, one per test.
    pub trial: retune::Trial,
}

/// The study's weights retuned to the crane of the run options by closed-loop runs, each law
/// its own ([`retune()`]; `crane tune --retune`, `crane compare --retune`).
#[derive(Clone, Debug)]
pub struct Retuning {
    /// The study in force (a path, or `default study`).
    pub study: String,
    /// The law whose weights become the section's own (the study's law if it is retuned,
    /// else `hinf`); the others differ from it in `by_law` entries.
    pub base: Law,
    /// The diagonal of `Q` of the base law by state name.
    pub q: Vec<(String, f64)>,
    /// The input weight of the base law.
    pub r: f64,
    /// The decay rule's pair ([`retune::refit`]), tried first.
    pub first_guess: retune::Candidate,
    /// Every law's runs with its own settings together (`candidate`: the base law's).
    pub trial: retune::Trial,
    /// Per law, what was chosen, in the order of [`RETUNE_LAWS`].
    pub laws: Vec<LawRetuning>,
    /// The candidates tried, in order, each with the runs of the laws still searching.
    pub tried: Vec<retune::Trial>,
}

impl Retuning {
    /// The laws run, by name.
    pub fn law_names(&self) -> Vec<&'static str> {
        self.laws.iter().map(|l| l.law.name()).collect()
    }

    /// The chosen settings of `law`.
    pub fn of(&self, law: Law) -> Option<&LawRetuning> {
        self.laws.iter().find(|l| l.law == law)
    }

    /// The laws whose settings differ from the base law's (a `by_law` entry each).
    fn own_entries(&self) -> impl Iterator<Item = &LawRetuning> {
        let key = |l: &LawRetuning| {
            (
                l.candidate,
                l.shaper_modes,
                l.shaper,
                l.error_limits.is_some(),
            )
        };
        let base = self.of(self.base).map(key);
        self.laws.iter().filter(move |l| Some(key(l)) != base)
    }

    /// The controller settings with these weights (the base law's, and a `by_law` entry for
    /// every law whose weights differ) and `rho = RHO_FACTOR rho_min`, laid over `base` (the
    /// run options' own).
    pub fn controller(&self, base: &ControllerSpec) -> ControllerSpec {
        let entries: crate::study::UniqueMap<ControllerSpec> = self
            .own_entries()
            .map(|l| {
                let spec = ControllerSpec {
                    q: Some(l.q.iter().cloned().collect()),
                    r: Some(l.r),
                    shaper_modes: l.shaper_modes.map(str::to_string),
                    shaper: l.shaper.map(str::to_string),
                    error_limits: l.error_limits.as_ref().map(|e| e.iter().cloned().collect()),
                    ..ControllerSpec::default()
                };
                (l.law.name().to_string(), spec)
            })
            .collect();
        let over = ControllerSpec {
            q: Some(self.q.iter().cloned().collect()),
            r: Some(self.r),
            rho_factor: Some(bryson::RHO_FACTOR),
            by_law: (!entries.is_empty()).then_some(entries),
            ..ControllerSpec::default()
        };
        base.overlay(&over)
    }

    /// The same settings as a `--controller` argument.
    pub fn controller_json(&self) -> String {
        let entries: Vec<String> = self
            .own_entries()
            .map(|l| format!("\"{}\": {{{}}}", l.law.name(), entry_fields(l, true)))
            .collect();
        let by_law = if entries.is_empty() {
            String::new()
        } else {
            format!(", \"by_law\": {{{}}}", entries.join(", "))
        };
        format!(
            "{{\"q\": {{{}}}, \"r\": {:?}, \"rho_factor\": {:?}{by_law}}}",
            pairs(&self.q),
            self.r,
            bryson::RHO_FACTOR
        )
    }

    /// The `by_law` entries as the field of a study's controller section (empty if every
    /// law runs with the base law's weights).
    pub fn by_law_field(&self) -> String {
        let entries: Vec<String> = self
            .own_entries()
            .map(|l| {
                format!(
                    "            \"{}\": ({}),\n",
                    l.law.name(),
                    entry_fields(l, false)
                )
            })
            .collect();
        if entries.is_empty() {
            String::new()
        } else {
            format!("        by_law: {{\n{}        }},\n", entries.concat())
        }
    }
}

/// The settings of `l`'s `by_law` entry as `name: value` fields, comma-separated: with
/// quoted names (JSON) if `json`, else bare (a RON struct).
fn entry_fields(l: &LawRetuning, json: bool) -> String {
    let name = |n: &str| {
        if json {
            format!("\"{n}\"")
        } else {
            n.to_string()
        }
    };
    let mut fields = vec![
        format!("{}: {{{}}}", name("q"), pairs(&l.q)),
        format!("{}: {:?}", name("r"), l.r),
    ];
    if let Some(m) = l.shaper_modes {
        fields.push(format!("{}: \"{m}\"", name("shaper_modes")));
    }
    if let Some(k) = l.shaper {
        fields.push(format!("{}: \"{k}\"", name("shaper")));
    }
    if let Some(e) = &l.error_limits {
        fields.push(format!("{}: {{{}}}", name("error_limits"), pairs(e)));
    }
    fields.join(", ")
}

/// `"name": value` pairs, comma-separated (a map's entries in JSON and RON alike).
fn pairs(map: &[(String, f64)]) -> String {
    let p: Vec<String> = map.iter().map(|(k, v)| format!("\"{k}\": {v:?}")).collect();
    p.join(", ")
}

/// One run of the search: its unit and test, and its settle time or why it did not settle.
type RunOutcome<'a> = (&'a (Unit, usize), &'a Result<f64, String>);

/// One setting the search runs every candidate with: a law, for `shaped` the modes its
/// shaper is designed for, and for the fixed-gain laws whether the error bound is relaxed.
#[derive(Clone, Copy, Debug, PartialEq)]
struct Unit {
    law: Law,
    shaper_modes: Option<&'static str>,
    shaper: Option<&'static str>,
    /// The error bound times [`ERROR_BOUND_SCALE`].
    relaxed: bool,
    /// The name in the list of runs that did not settle.
    label: &'static str,
}

/// The name of a unit in the lists of runs that did not settle (the factor on the error
/// bound is [`ERROR_BOUND_SCALE`]).
fn unit_label(law: Law, closed_loop_modes: bool, zv: bool, relaxed: bool) -> &'static str {
    match (law, closed_loop_modes, zv, relaxed) {
        (Law::Shaped, false, false, false) => "shaped",
        (Law::Shaped, true, false, false) => "shaped (closed-loop modes)",
        (Law::Shaped, false, true, false) => "shaped (zv)",
        (Law::Shaped, true, true, false) => "shaped (zv, closed-loop modes)",
        (Law::Shaped, false, false, true) => "shaped (error bound x 4)",
        (Law::Shaped, true, false, true) => "shaped (closed-loop modes, error bound x 4)",
        (Law::Shaped, false, true, true) => "shaped (zv, error bound x 4)",
        (Law::Shaped, true, true, true) => "shaped (zv, closed-loop modes, error bound x 4)",
        (Law::LqrFixed, _, _, true) => "lqr (error bound x 4)",
        (law, _, _, _) => law.name(),
    }
}

/// The closed-loop search of [`retune()`]: the decay rule's pair first, then every candidate of
/// [`retune::family`] by its largest gain; each candidate is run with every law of
/// [`RETUNE_LAWS`] still searching on every test of the study, in parallel. The fixed-gain
/// laws also run in variants where the study leaves the setting to its default: `lqr` and
/// `shaped` with the error bound times [`ERROR_BOUND_SCALE`], `shaped` with a ZV shaper
/// ([`SHAPER_TRIED`]) and with closed-loop modes ([`SHAPER_MODES_TRIED`]); the study's own
/// settings come first. A law stops at the first candidate with which one of its variants
/// settles every test, else it keeps the run [`retune::select`] prefers.
pub fn retune<M, const NQ: usize, const NX: usize, const NU: usize, const NY: usize>(
    model: &ModelRef,
    options: &RunOptions,
) -> Result<Retuning, Error>
where
    M: CraneModel<NQ, NX, NU>,
{
    let family = retune::family();
    let mut progress = Progress::hidden(family.len());
    retune_among::<M, NQ, NX, NU, NY>(model, options, &family, &[], &mut progress)
}

/// [`retune()`] over the candidates `family` (tried in the order of [`retune::search_order`];
/// the decay rule's pair first if `family` has it) and the tests `tests` (1-based; empty:
/// every test of the study); each candidate is an item of `progress` (of `family.len()`),
/// finished with what settled and the laws still searching.
pub fn retune_among<M, const NQ: usize, const NX: usize, const NU: usize, const NY: usize>(
    model: &ModelRef,
    options: &RunOptions,
    family: &[retune::Candidate],
    tests: &[usize],
    progress: &mut Progress,
) -> Result<Retuning, Error>
where
    M: CraneModel<NQ, NX, NU>,
{
    let study = load_study::<M, NQ, NX, NU, NY>(model, options)?;
    let (p, _) = params::<M, NQ, NX, NU>(options)?;
    let own = settings::<M, NQ, NX, NU, NY>(&study, options)?;
    let (q0, r0) = own.controller.weights();
    let (q0, r0) = (*q0, r0);
    let base = Some(own.controller.law())
        .filter(|l| RETUNE_LAWS.contains(l))
        .unwrap_or(Law::Hinf);
    let info = M::info();
    let swing = retune::swing_coordinates(info);
    let x = study.scenario(1)?.reference.at(0.0).0;
    let linearized = |p: &M::Params, what: &str| {
        equilibrium_input::<M, NQ, NX, NU>(p, &x)
            .and_then(|u| M::linearize(p, &x, &u))
            .map_err(|e| {
                failed(format!(
                    "the model {what} cannot be linearized at the setpoint of test 1: {}.",
                    crate::error::clause(e)
                ))
            })
    };
    let lin = linearized(&p, "with these parameters")?;
    let lin0 = linearized(&M::Params::default(), "with its file's parameters")?;
    let target = retune::decay(&lin0.a, &lin0.b, &q0, r0).map_err(|m| {
        failed(format!(
            "the study's weights do not stabilize the model with its file's parameters: {m}."
        ))
    })?;
    let fit = retune::refit(&swing, &lin.a, &lin.b, &q0, r0, target.rate)
        .map_err(|m| failed(format!("the study's weights cannot be refit here: {m}.")))?;
    let first = retune::Candidate {
        swing: fit.swing_scale,
        drive: 1.0,
        input: fit.input_scale,
    };
    let diagonal: [f64; NX] = core::array::from_fn(|i| q0[(i, i)]);
    let gain: Vec<Option<f64>> = family
        .iter()
        .map(|k| {
            let q = SMatrix::from_diagonal(&SVector::<f64, NX>::from(k.weights(&swing, &diagonal)));
            retune::decay(&lin.a, &lin.b, &q, k.input * r0)
                .ok()
                .map(|d| d.max_gain)
        })
        .collect();
    // A candidate's weights by state name, and its input weight.
    let weights_of = |k: retune::Candidate| -> (Vec<(String, f64)>, f64) {
        (named(info, &k.weights(&swing, &diagonal)), k.input * r0)
    };
    let tests: Vec<usize> = if tests.is_empty() {
        (1..=study.scenarios.len()).collect()
    } else {
        for &n in tests {
            crate::run::check_test(model.key, &study, n)?;
        }
        tests.to_vec()
    };
    // A test the crane cannot even start (its holding input beyond the limits) fails with
    // any weights: said at once rather than after every candidate.
    for &n in &tests {
        crate::study::run_setup::<M, NQ, NX, NU, NY>(
            &study,
            n,
            &own,
            crate::study::LoopOverrides::default(),
        )
        .and_then(|s| s.check_feasible())
        .map_err(|e| {
            failed(format!(
                "no weights can settle this crane: {}",
                crate::error::clause(e)
            ))
        })?;
    }
    let variants = Variants::of(&study.file.controller, &options.controller);
    let mut search = Search::new();
    for i in retune::search_order(family, &gain, first) {
        let k = family[i];
        let (q, r) = weights_of(k);
        let active = search.active(&variants.units);
        progress.start(&format!(
            "candidate swing x {}, driven positions x {}, r x {}:",
            k.swing, k.drive, k.input
        ));
        let jobs: Vec<(Unit, usize)> = active
            .iter()
            .flat_map(|&u| tests.iter().map(move |&n| (u, n)))
            .collect();
        let outcomes: Vec<Result<f64, String>> = jobs
            .par_iter()
            .map(|&(unit, n)| {
                let opts = variants.candidate_options(options, unit, &q, r);
                settle_time::<M, NQ, NX, NU, NY>(model, &study, &opts, n).map_err(|why| {
                    format!(
                        "`{}` on test {n} ({}): {why}",
                        unit.label,
                        study.scenarios[n - 1].name
                    )
                })
            })
            .collect();
        search.record(k, gain[i], &active, &jobs, &outcomes, progress);
        if search.is_done() {
            break;
        }
    }
    search.retuning(study.path.clone(), base, first, &variants, &weights_of)
}

/// The time test `n` of `study` takes to settle under the settings of `options`, or why it
/// does not.
fn settle_time<M, const NQ: usize, const NX: usize, const NU: usize, const NY: usize>(
    model: &ModelRef,
    study: &Study<NQ, NX, NU, NY>,
    options: &RunOptions,
    n: usize,
) -> Result<f64, String>
where
    M: CraneModel<NQ, NX, NU>,
{
    let info = M::info();
    use crate::error::clause;
    let s = settings::<M, NQ, NX, NU, NY>(study, options).map_err(clause)?;
    let traj = run::<M, NQ, NX, NU, NY>(model.key, study, n, &s).map_err(clause)?;
    if let Some(d) = &traj.divergence {
        return Err(clause(divergence_message(info, d)));
    }
    let m = metrics::<M, NQ, NX, NU>(&traj).map_err(clause)?;
    m.convergence_time().ok_or_else(|| {
        clause(unsettled_message(info, &m).unwrap_or_else(|| "it did not settle".into()))
    })
}

/// The settings every candidate runs with ([`Unit`]s), and the relaxed error bound of each
/// law of [`RETUNE_LAWS`] that has one.
struct Variants {
    units: Vec<Unit>,
    /// Per law of [`RETUNE_LAWS`]: the error bound times [`ERROR_BOUND_SCALE`], for the
    /// fixed-gain laws where the study (or the options) bound the error.
    bounds: Vec<Option<Vec<(String, f64)>>>,
}

impl Variants {
    /// The variants for the controller section `file` of the study with the options'
    /// `over` laid over it. The shaper's modes and kind are searched only where neither sets
    /// them; the fixed-gain laws also run with the error bound relaxed, where there is one.
    fn of(file: &ControllerSpec, over: &ControllerSpec) -> Self {
        let spec_of = |law: Law| file.overlay(over).for_law(law.name());
        let shaped_spec = spec_of(Law::Shaped);
        let modes_free = shaped_spec.shaper_modes.is_none();
        let kind_free = shaped_spec.shaper.is_none();
        let relaxed_bound = |law: Law| -> Option<Vec<(String, f64)>> {
            let bound = spec_of(law).error_limits.filter(|b| !b.is_empty())?;
            Some(
                bound
                    .iter()
                    .map(|(k, v)| (k.clone(), v * ERROR_BOUND_SCALE))
                    .collect(),
            )
        };
        let bounds: Vec<Option<Vec<(String, f64)>>> = RETUNE_LAWS
            .iter()
            .map(|&law| {
                matches!(law, Law::LqrFixed | Law::Shaped)
                    .then(|| relaxed_bound(law))
                    .flatten()
            })
            .collect();
        let units: Vec<Unit> = RETUNE_LAWS
            .iter()
            .zip(&bounds)
            .flat_map(|(&law, bound)| {
                let modes: &[Option<&'static str>] = if law == Law::Shaped && modes_free {
                    &[None, Some(SHAPER_MODES_TRIED)]
                } else {
                    &[None]
                };
                let kinds: &[Option<&'static str>] = if law == Law::Shaped && kind_free {
                    &[None, Some(SHAPER_TRIED)]
                } else {
                    &[None]
                };
                let relax: &[bool] = if bound.is_some() {
                    &[false, true]
                } else {
                    &[false]
                };
                let mut all = Vec::new();
                for &relaxed in relax {
                    for &shaper in kinds {
                        for &shaper_modes in modes {
                            all.push(Unit {
                                law,
                                shaper_modes,
                                shaper,
                                relaxed,
                                label: unit_label(
                                    law,
                                    shaper_modes.is_some(),
                                    shaper.is_some(),
                                    relaxed,
                                ),
                            });
                        }
                    }
                }
                all
            })
            .collect();
        Variants { units, bounds }
    }

    /// `options` for one run of `unit` with the weights `q`, `r`: the candidate as the law's
    /// own `by_law` entry, which replaces what the study's and the options' entries of that
    /// law set, and no output folder.
    fn candidate_options(
        &self,
        options: &RunOptions,
        unit: Unit,
        q: &[(String, f64)],
        r: f64,
    ) -> RunOptions {
        let mut opts = options.clone();
        opts.out_dir = None;
        let candidate = ControllerSpec {
            q: Some(q.iter().cloned().collect()),
            r: Some(r),
            rho_factor: Some(bryson::RHO_FACTOR),
            shaper_modes: unit.shaper_modes.map(str::to_string),
            shaper: unit.shaper.map(str::to_string),
            error_limits: unit
                .relaxed
                .then(|| self.bounds[slot(unit.law)].as_ref())
                .flatten()
                .map(|b| b.iter().cloned().collect()),
            ..ControllerSpec::default()
        };
        let name = unit.law.name();
        opts.controller.law = Some(name.to_string());
        opts.controller = opts.controller.overlay(&ControllerSpec {
            by_law: Some([(name.to_string(), candidate)].into_iter().collect()),
            ..ControllerSpec::default()
        });
        opts
    }
}

/// The index of `law` in [`RETUNE_LAWS`].
fn slot(law: Law) -> usize {
    RETUNE_LAWS.iter().position(|l| *l == law).unwrap_or(0)
}

/// The state of the search between candidates.
struct Search {
    /// Per law of [`RETUNE_LAWS`]: its runs so far (one trial per candidate and unit).
    runs_of: Vec<Vec<(Unit, retune::Trial)>>,
    /// Per law: the first unit and trial with which it settled every test.
    done: Vec<Option<(Unit, retune::Trial)>>,
    /// Every candidate's runs together, in the order tried.
    tried: Vec<retune::Trial>,
}

impl Search {
    fn new() -> Self {
        Search {
            runs_of: vec![Vec::new(); RETUNE_LAWS.len()],
            done: vec![None; RETUNE_LAWS.len()],
            tried: Vec::new(),
        }
    }

    /// The units of the laws still searching.
    fn active(&self, units: &[Unit]) -> Vec<Unit> {
        units
            .iter()
            .copied()
            .filter(|u| self.done[slot(u.law)].is_none())
            .collect()
    }

    /// True once every law has settled every test.
    fn is_done(&self) -> bool {
        self.done.iter().all(Option::is_some)
    }

    /// Records candidate `k`'s runs `jobs` (of the units `active`) with their `outcomes`,
    /// and finishes its item of `progress`.
    fn record(
        &mut self,
        k: retune::Candidate,
        max_gain: Option<f64>,
        active: &[Unit],
        jobs: &[(Unit, usize)],
        outcomes: &[Result<f64, String>],
        progress: &mut Progress,
    ) {
        let all: Vec<RunOutcome<'_>> = jobs.iter().zip(outcomes.iter()).collect();
        for &unit in active {
            let mine: Vec<_> = all
                .iter()
                .copied()
                .filter(|((u, _), _)| *u == unit)
                .collect();
            let t = trial_of(k, max_gain, &mine);
            let l = slot(unit.law);
            if t.all_settled() && self.done[l].is_none() {
                self.done[l] = Some((unit, t.clone()));
            }
            self.runs_of[l].push((unit, t));
        }
        let trial = trial_of(k, max_gain, &all);
        let searching: Vec<&str> = RETUNE_LAWS
            .iter()
            .zip(&self.done)
            .filter(|(_, d)| d.is_none())
            .map(|(l, _)| l.name())
            .collect();
        progress.finish(&format!(
            "{} of {} runs settle; {}",
            trial.settled,
            trial.runs,
            if searching.is_empty() {
                "every law settles every test".to_string()
            } else {
                format!("still searching: {}", searching.join(", "))
            }
        ));
        self.tried.push(trial);
    }

    /// What the search chose: per law, the first settings with which it settled every test,
    /// else the run [`retune::select`] prefers; the section's own weights are `base`'s.
    fn retuning(
        self,
        study: String,
        base: Law,
        first_guess: retune::Candidate,
        variants: &Variants,
        weights_of: &dyn Fn(retune::Candidate) -> (Vec<(String, f64)>, f64),
    ) -> Result<Retuning, Error> {
        let mut laws = Vec::with_capacity(RETUNE_LAWS.len());
        for (l, &law) in RETUNE_LAWS.iter().enumerate() {
            let (unit, trial) = match self.done[l].clone() {
                Some(found) => found,
                None => {
                    let trials: Vec<retune::Trial> =
                        self.runs_of[l].iter().map(|(_, t)| t.clone()).collect();
                    let best = retune::select(&trials).ok_or_else(|| {
                        failed("no candidate weights could be tried.".to_string())
                    })?;
                    self.runs_of[l][best].clone()
                }
            };
            let k = trial.candidate;
            let (q, r) = weights_of(k);
            laws.push(LawRetuning {
                law,
                candidate: k,
                shaper_modes: unit.shaper_modes,
                shaper: unit.shaper,
                error_limits: unit.relaxed.then(|| variants.bounds[l].clone()).flatten(),
                q,
                r,
                trial,
            });
        }
        let own_law = &laws[slot(base)];
        let trial = retune::Trial {
            candidate: own_law.candidate,
            settled: laws.iter().map(|l| l.trial.settled).sum(),
            runs: laws.iter().map(|l| l.trial.runs).sum(),
            worst_settle: laws
                .iter()
                .map(|l| l.trial.worst_settle)
                .fold(0.0, f64::max),
            max_gain: own_law.trial.max_gain,
            failed: laws.iter().flat_map(|l| l.trial.failed.clone()).collect(),
            failures: laws.iter().flat_map(|l| l.trial.failures.clone()).collect(),
        };
        Ok(Retuning {
            study,
            base,
            q: own_law.q.clone(),
            r: own_law.r,
            first_guess,
            trial,
            laws,
            tried: self.tried,
        })
    }
}

/// The trial of candidate `k` made of the runs `pairs`.
fn trial_of(
    k: retune::Candidate,
    max_gain: Option<f64>,
    pairs: &[RunOutcome<'_>],
) -> retune::Trial {
    let settled: Vec<f64> = pairs
        .iter()
        .filter_map(|(_, o)| o.as_ref().ok())
        .copied()
        .collect();
    retune::Trial {
        candidate: k,
        settled: settled.len(),
        runs: pairs.len(),
        worst_settle: settled.iter().copied().fold(0.0, f64::max),
        max_gain: max_gain.unwrap_or(f64::INFINITY),
        failed: pairs
            .iter()
            .filter(|(_, o)| o.is_err())
            .map(|((u, n), _)| (u.label, *n))
            .collect(),
        failures: pairs
            .iter()
            .filter_map(|(_, o)| o.as_ref().err().cloned())
            .collect(),
    }
}
