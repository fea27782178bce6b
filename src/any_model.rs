//! What can be done with a model picked by key ([`crate::registry::find`]): every operation
//! of the library behind one object-safe interface, implemented for every registered model by
//! calling the generic functions ([`mod@crate::eval`], [`mod@crate::simulate`], [`mod@crate::compare`],
//! [`mod@crate::montecarlo`], [`mod@crate::basin`], [`mod@crate::tune`], [`mod@crate::ocp`],
//! [`crate::control_loop`]) with the model's type. The command line and the Python package
//! are both front ends over this.

use crate::basin::BasinOutcome;
use crate::compare::{CompareJob, ComparePlan, CompareReport, Comparer, LawResult, TestComparison};
use crate::control_loop::{ControlLoop, DrivenLoop};
use crate::error::Error;
use crate::eval::{Evaluation, Jacobians};
use crate::montecarlo::{McOutcome, McRun, McSummary, MonteCarlo};
use crate::ocp::OcpSpec;
use crate::registry::{reference_check, Origin, Registered};
use crate::report::{write_comparison, write_run_outputs_of, write_study, Progress};
use crate::run::{load_study, settings, RunOptions};
use crate::simulate::{Record, RunOutcome};
use crate::study::{Law, UniqueMap};
use crate::tune::{Retuning, Tuning};
use crane_runtime::model::{CraneModel, ModelInfo, Parameters};
use crane_testkit::{self as testing, BatteryReport, CaseComparison};
use nalgebra::SVector;
use serde_json::Value;
use std::path::Path;

/// What the command line and the Python package can do with any registered model.
pub trait AnyModel: Sync {
    /// The name used on the command line (`--model tower`) and for `results/<key>/`.
    fn key(&self) -> &'static str;
    /// The model's static description.
    fn info(&self) -> &'static ModelInfo;
    /// `[NQ, NX, NU, NY]`: coordinates, states, inputs and measured outputs.
    fn dims(&self) -> [usize; 4];
    /// The model file, relative to the workspace (`model/NAME.ron`; for a hand-written
    /// model, the file whose crane it implements).
    fn file(&self) -> &'static str;
    /// The path of the model's own study file (relative to the workspace), if it has one now.
    fn study_path(&self) -> Option<String>;
    /// Evaluates everything at one point (`crane eval`).
    fn eval(&self, params: &UniqueMap<f64>, x: &[f64], u: &[f64]) -> Result<Evaluation, Error>;
    /// The Jacobians `(A, B)` at one point, row by row.
    fn linearize(&self, params: &UniqueMap<f64>, x: &[f64], u: &[f64]) -> Result<Jacobians, Error>;
    /// Runs the battery (finite differences, identities, energy) at `points` random states.
    fn battery(&self, points: usize) -> Result<BatteryReport, String>;
    /// Compares with an independent implementation of the same crane, if there is one.
    fn compare_with_reference(&self, points: usize) -> Option<Result<CaseComparison, String>>;
    /// The study's tests: `(name, description)`, test `n` being element `n - 1`.
    fn tests(&self, options: &RunOptions) -> Result<Vec<(String, String)>, Error>;
    /// Runs test `n` (1-based); writes its files into `options.out_dir`, if set.
    fn simulate(&self, n: usize, options: &RunOptions) -> Result<RunOutcome, Error>;
    /// Runs every test and the robustness sweep, writes `dir`, returns the tables as text.
    fn study(
        &self,
        dir: &Path,
        options: &RunOptions,
        progress: &mut Progress,
    ) -> Result<String, Error>;
    /// Number of runs of [`AnyModel::study`] (for the progress display).
    fn study_runs(&self, options: &RunOptions) -> Result<usize, Error>;
    /// Runs every law on every test (`crane compare`); writes `compare.md`,
    /// `compare_timing.md`, and per test a figure, a replay page and (with `sweep`, every law
    /// again with its `r` scaled by [`crate::compare::EFFORT_FACTORS`]) the effort figure into
    /// `dir`; returns the report and how many runs completed.
    fn compare(
        &self,
        dir: &Path,
        options: &RunOptions,
        sweep: bool,
        progress: &mut Progress,
    ) -> Result<CompareReport, Error>;
    /// Every law on every test, as [`AnyModel::compare`] runs them: the settings header and
    /// each test's outcomes; the files of [`AnyModel::compare`] are written into `dir` if
    /// one is given.
    fn compare_tests(
        &self,
        options: &RunOptions,
        sweep: bool,
        dir: Option<&Path>,
        progress: &mut Progress,
    ) -> Result<(String, Vec<TestComparison>), Error>;
    /// What [`AnyModel::compare_tests`] runs under `options`, with the effort sweep or not:
    /// the header, the tests, the laws and the factors of the sweep.
    fn compare_plan(&self, options: &RunOptions, sweep: bool) -> Result<ComparePlan, Error>;
    /// The runs `jobs` of a comparison (of [`ComparePlan::jobs`]; each a pure function of the
    /// options and its job: the same as in [`AnyModel::compare_tests`]), one after the other:
    /// each run's outcome, or why it could not be made. The study is loaded once; an error
    /// is a study that does not load or a job outside it.
    fn compare_runs(
        &self,
        options: &RunOptions,
        jobs: &[CompareJob],
    ) -> Result<Vec<Result<LawResult, String>>, Error>;
    /// `runs` Monte Carlo runs of test `n` with the plant's parameters drawn within
    /// `spread_pct` % of nominal (see [`mod@crate::montecarlo`]), on `threads` threads.
    fn montecarlo(
        &self,
        n: usize,
        runs: usize,
        spread_pct: f64,
        threads: usize,
        options: &RunOptions,
    ) -> Result<McOutcome, Error>;
    /// The Monte Carlo runs of index `runs` of test `n` (each a pure function of its index and
    /// the seed: the same as in [`AnyModel::montecarlo`]), one after the other.
    fn montecarlo_runs(
        &self,
        n: usize,
        runs: &[usize],
        spread_pct: f64,
        options: &RunOptions,
    ) -> Result<Vec<McRun>, Error>;
    /// The summary of Monte Carlo runs of test `n` gathered from anywhere, in run order.
    fn montecarlo_summary(
        &self,
        n: usize,
        spread_pct: f64,
        options: &RunOptions,
        runs: &[McRun],
    ) -> Result<McSummary, Error>;
    /// `crane basin`: every law in `laws` from the starts of index `samples` (`0..N`: the
    /// first `N`) drawn over the declared ranges (scaled by `scale`), towards the setpoint of
    /// test `n` (see [`mod@crate::basin`]).
    fn basin(
        &self,
        n: usize,
        laws: &[Law],
        samples: std::ops::Range<usize>,
        scale: f64,
        threads: usize,
        options: &RunOptions,
    ) -> Result<BasinOutcome, Error>;
    /// `rho_min` at an operating point (see [`mod@crate::tune`]).
    fn tune(
        &self,
        options: &RunOptions,
        x: Option<&[f64]>,
        u: Option<&[f64]>,
    ) -> Result<Tuning, Error>;
    /// The study's weights retuned to the crane of `options` by closed-loop runs of the
    /// study's tests ([`crate::tune::retune_among`]: over the candidates `family`, on the
    /// tests `tests`, 1-based, every test if empty), one item of `progress` per candidate.
    fn retune(
        &self,
        options: &RunOptions,
        family: &[crate::study::retune::Candidate],
        tests: &[usize],
        progress: &mut Progress,
    ) -> Result<Retuning, Error>;
    /// Solves the NMPC's optimal control problem once (`crane ocp`, [`mod@crate::ocp`]): the JSON
    /// it prints, and whether the SQP converged.
    fn ocp(
        &self,
        options: &RunOptions,
        x0: &UniqueMap<f64>,
        setpoint: &UniqueMap<f64>,
        spec: &OcpSpec,
    ) -> Result<(Value, bool), Error>;
    /// The control loop of test `n`, driven from outside ([`crate::control_loop`]).
    fn control_loop(&self, n: usize, options: &RunOptions) -> Result<Box<dyn DrivenLoop>, Error>;
}

/// The parameters with friction switched off, for the energy test. Friction parameters are
/// named `w1`, `w2`, ... by convention in the built-in models.
fn frictionless<P: Parameters>(p: &P, info: &ModelInfo) -> P {
    let mut p = p.clone();
    for param in info.params {
        let digits = param.name.strip_prefix('w').unwrap_or_default();
        if !digits.is_empty() && digits.bytes().all(|c| c.is_ascii_digit()) {
            let _ = p.set(param.name, 0.0);
        }
    }
    p
}

impl<M, const NQ: usize, const NX: usize, const NU: usize, const NY: usize> AnyModel
    for Registered<M, NQ, NX, NU, NY>
where
    // The battery's dual-number path evaluates the model's generic M, C q', G and d.
    M: CraneModel<NQ, NX, NU> + crane_runtime::model::GenericLagrangian<NQ, NX, NU>,
{
    fn key(&self) -> &'static str {
        self.key
    }

    fn info(&self) -> &'static ModelInfo {
        M::info()
    }

    fn dims(&self) -> [usize; 4] {
        [NQ, NX, NU, NY]
    }

    fn file(&self) -> &'static str {
        match self.origin {
            Origin::File { file, .. } => file,
            Origin::Implements(key) => crate::registry::find(key).map_or("", |m| m.file()),
        }
    }

    fn study_path(&self) -> Option<String> {
        self.own_study()
    }

    fn eval(&self, params: &UniqueMap<f64>, x: &[f64], u: &[f64]) -> Result<Evaluation, Error> {
        crate::eval::eval::<M, NQ, NX, NU>(self.key, params, x, u)
    }

    fn linearize(&self, params: &UniqueMap<f64>, x: &[f64], u: &[f64]) -> Result<Jacobians, Error> {
        crate::eval::linearize::<M, NQ, NX, NU>(params, x, u)
    }

    fn battery(&self, points: usize) -> Result<BatteryReport, String> {
        let info = M::info();
        let p = frictionless(&Default::default(), info);
        // A swinging start with every coordinate moving, inside the declared ranges.
        let mut rng = testing::SplitMix64(7);
        let x0: SVector<f64, NX> = testing::random_state(info, &mut rng);
        testing::battery::<M, NQ, NX, NU>(&p, points, &x0)
    }

    fn compare_with_reference(&self, points: usize) -> Option<Result<CaseComparison, String>> {
        match self.origin {
            Origin::File { .. } => reference_check(self.key).map(|f| f(points, 11)),
            Origin::Implements(_) => None,
        }
    }

    fn tests(&self, options: &RunOptions) -> Result<Vec<(String, String)>, Error> {
        let study = load_study::<M, NQ, NX, NU, NY>(&self.model_ref(), options)?;
        // Every section must resolve, so that a bad study is reported before any run.
        settings::<M, NQ, NX, NU, NY>(&study, options)?;
        Ok(study
            .scenarios
            .iter()
            .map(|s| (s.name.clone(), s.description.clone()))
            .collect())
    }

    fn simulate(&self, n: usize, options: &RunOptions) -> Result<RunOutcome, Error> {
        let s = crate::simulate::simulate::<M, NQ, NX, NU, NY>(&self.model_ref(), n, options)?;
        let files = match &options.out_dir {
            Some(dir) => write_run_outputs_of::<M, NQ, NX, NU>(
                &s.plant,
                &s.trajectory,
                dir,
                &s.trajectory.test,
            )?,
            None => Vec::new(),
        };
        Ok(RunOutcome {
            summary: s.summary,
            header: s.header,
            files,
            divergence: s.failure,
            record: Record::of(&s.trajectory),
        })
    }

    fn study_runs(&self, options: &RunOptions) -> Result<usize, Error> {
        crate::simulate::study_runs::<M, NQ, NX, NU, NY>(&self.model_ref(), options)
    }

    fn study(
        &self,
        dir: &Path,
        options: &RunOptions,
        progress: &mut Progress,
    ) -> Result<String, Error> {
        let run =
            crate::simulate::study::<M, NQ, NX, NU, NY>(&self.model_ref(), options, progress)?;
        write_study::<M, NQ, NX, NU>(dir, self.key, &run)
    }

    fn compare(
        &self,
        dir: &Path,
        options: &RunOptions,
        sweep: bool,
        progress: &mut Progress,
    ) -> Result<CompareReport, Error> {
        let c = crate::compare::compare::<M, NQ, NX, NU, NY>(
            &self.model_ref(),
            options,
            sweep,
            progress,
        )?;
        let text = write_comparison::<M, NQ, NX, NU>(dir, self.key, &c)?;
        Ok(CompareReport::new(text, &c.tests))
    }

    fn compare_tests(
        &self,
        options: &RunOptions,
        sweep: bool,
        dir: Option<&Path>,
        progress: &mut Progress,
    ) -> Result<(String, Vec<TestComparison>), Error> {
        let c = crate::compare::compare::<M, NQ, NX, NU, NY>(
            &self.model_ref(),
            options,
            sweep,
            progress,
        )?;
        if let Some(dir) = dir {
            write_comparison::<M, NQ, NX, NU>(dir, self.key, &c)?;
        }
        Ok((c.header, c.tests))
    }

    fn compare_plan(&self, options: &RunOptions, sweep: bool) -> Result<ComparePlan, Error> {
        Comparer::<M, NQ, NX, NU, NY>::new(&self.model_ref(), options, sweep)
            .map(|c| c.plan().clone())
    }

    fn compare_runs(
        &self,
        options: &RunOptions,
        jobs: &[CompareJob],
    ) -> Result<Vec<Result<LawResult, String>>, Error> {
        let c = Comparer::<M, NQ, NX, NU, NY>::new(&self.model_ref(), options, false)?;
        for job in jobs {
            c.check(job)?;
        }
        Ok(jobs
            .iter()
            .map(|&job| c.run(job).map_err(|e| e.to_string()))
            .collect())
    }

    fn montecarlo(
        &self,
        n: usize,
        runs: usize,
        spread_pct: f64,
        threads: usize,
        options: &RunOptions,
    ) -> Result<McOutcome, Error> {
        crate::montecarlo::montecarlo::<M, NQ, NX, NU, NY>(
            &self.model_ref(),
            n,
            runs,
            spread_pct,
            threads,
            options,
        )
    }

    fn montecarlo_runs(
        &self,
        n: usize,
        runs: &[usize],
        spread_pct: f64,
        options: &RunOptions,
    ) -> Result<Vec<McRun>, Error> {
        let mc = MonteCarlo::<M, NQ, NX, NU, NY>::new(&self.model_ref(), n, spread_pct, options)?;
        Ok(runs.iter().map(|&run| mc.run(run)).collect())
    }

    fn montecarlo_summary(
        &self,
        n: usize,
        spread_pct: f64,
        options: &RunOptions,
        runs: &[McRun],
    ) -> Result<McSummary, Error> {
        let mc = MonteCarlo::<M, NQ, NX, NU, NY>::new(&self.model_ref(), n, spread_pct, options)?;
        Ok(mc.summarize(runs))
    }

    fn basin(
        &self,
        n: usize,
        laws: &[Law],
        samples: std::ops::Range<usize>,
        scale: f64,
        threads: usize,
        options: &RunOptions,
    ) -> Result<BasinOutcome, Error> {
        crate::basin::basin::<M, NQ, NX, NU, NY>(
            &self.model_ref(),
            n,
            laws,
            samples,
            scale,
            threads,
            options,
        )
    }

    fn tune(
        &self,
        options: &RunOptions,
        x: Option<&[f64]>,
        u: Option<&[f64]>,
    ) -> Result<Tuning, Error> {
        crate::tune::tune::<M, NQ, NX, NU, NY>(&self.model_ref(), options, x, u)
    }

    fn retune(
        &self,
        options: &RunOptions,
        family: &[crate::study::retune::Candidate],
        tests: &[usize],
        progress: &mut Progress,
    ) -> Result<Retuning, Error> {
        crate::tune::retune_among::<M, NQ, NX, NU, NY>(
            &self.model_ref(),
            options,
            family,
            tests,
            progress,
        )
    }

    fn ocp(
        &self,
        options: &RunOptions,
        x0: &UniqueMap<f64>,
        setpoint: &UniqueMap<f64>,
        spec: &OcpSpec,
    ) -> Result<(Value, bool), Error> {
        crate::ocp::ocp::<M, NQ, NX, NU, NY>(&self.model_ref(), options, x0, setpoint, spec)
    }

    fn control_loop(&self, n: usize, options: &RunOptions) -> Result<Box<dyn DrivenLoop>, Error> {
        Ok(Box::new(ControlLoop::<M, NQ, NX, NU, NY>::new(
            &self.model_ref(),
            n,
            options,
        )?))
    }
}
