//! The table of models: every model the command line knows, by key, with its model file, its
//! study file and, where one exists, an independent implementation to check it against. The
//! models are found by `crane-models`' build script: each `model/NAME.ron` becomes a generated
//! type (see [`crate::models`]) registered under the file's `key:` or `NAME` (underscores as
//! hyphens), with `model/NAME.study.ron` as its study when that file exists. Nothing here is
//! edited to add a crane. What can be done with a model picked by key is [`AnyModel`].

pub use crate::any_model::AnyModel;
pub use crate::run::{
    divergence_message, params_from_json, params_from_map, read_study, ModelRef, RunOptions,
    SensorFaultSpec, StudySource,
};
pub use crate::simulate::{Record, RunOutcome};
pub use crate::tune::{BrysonTuning, Retuning, Tuning};

use crate::error::{input, Error};
use crane_runtime::model::CraneModel;
use crane_testkit::{self as testing, CaseComparison};
use std::marker::PhantomData;
use std::path::{Path, PathBuf};

/// An independent implementation to compare against: `(points, seed) -> worst errors`.
pub type ReferenceCheck = fn(usize, u64) -> Result<CaseComparison, String>;

/// Model `M` with its dimensions, key, file and study.
pub struct Registered<M, const NQ: usize, const NX: usize, const NU: usize, const NY: usize> {
    pub(crate) key: &'static str,
    pub(crate) origin: Origin,
    _model: PhantomData<fn() -> M>,
}

/// Where a registered model comes from, and so where its study is.
#[derive(Clone, Copy, Debug)]
pub(crate) enum Origin {
    /// Generated from `file`, whose `study:` field names `study`, if it does.
    File {
        file: &'static str,
        study: Option<&'static str>,
    },
    /// Hand-written, implementing the crane of the model with this key (whose study it uses).
    Implements(&'static str),
}

impl<M, const NQ: usize, const NX: usize, const NU: usize, const NY: usize>
    Registered<M, NQ, NX, NU, NY>
{
    /// Registers model `M` of `file` (relative to the workspace, `model/NAME.ron`) under
    /// `key`, with the study file its `study:` field names, if any (else its study is
    /// `model/NAME.study.ron` when that exists when a command runs).
    pub const fn new(key: &'static str, file: &'static str, study: Option<&'static str>) -> Self {
        Registered {
            key,
            origin: Origin::File { file, study },
            _model: PhantomData,
        }
    }

    /// The model's own study file now (relative to the workspace), if it has one.
    pub(crate) fn own_study(&self) -> Option<String> {
        match self.origin {
            Origin::File { file, study } => study_of(file, study),
            Origin::Implements(key) => find(key).ok()?.study_path(),
        }
    }

    /// The model's key and its own study now, as the operations take them.
    pub fn model_ref(&self) -> ModelRef {
        ModelRef {
            key: self.key,
            study: self.own_study(),
        }
    }

    /// Registers the hand-written model `M` under `key`, implementing the crane of the model
    /// with key `model` (found when a command runs).
    pub const fn implementing(key: &'static str, model: &'static str) -> Self {
        Registered {
            key,
            origin: Origin::Implements(model),
            _model: PhantomData,
        }
    }
}

/// Where the workspace's files are read at run time: the `model/` folder of this checkout.
pub fn workspace_path(relative: &str) -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join(relative)
}

/// The study of a model file `file` (`model/NAME.ron`): `declared` if its `study:` names one,
/// else `model/NAME.study.ron` if that exists now, else none (the default study).
fn study_of(file: &str, declared: Option<&'static str>) -> Option<String> {
    if let Some(d) = declared {
        return Some(d.to_string());
    }
    let own = format!("{}.study.ron", file.strip_suffix(".ron").unwrap_or(file));
    workspace_path(&own).is_file().then_some(own)
}

/// The generated model of key `model` against the hand-written crane `H` at the same
/// parameters (copied by name).
#[cfg_attr(test, allow(dead_code))] // the library's unit tests build without the models
fn against_handwritten<M, H>(points: usize, seed: u64) -> Result<CaseComparison, String>
where
    M: CraneModel<4, 8, 2>,
    H: CraneModel<4, 8, 2>,
{
    testing::compare_models::<M, H, 4, 8, 2>(&Default::default(), points, seed)
}

/// The independent implementation of the crane with command-line key `key`, if there is one:
/// the hand-written tower crane implements the model `tower`.
pub(crate) fn reference_check(key: &str) -> Option<ReferenceCheck> {
    match key {
        "tower" => {
            with_generated_model!("tower", M => Some(against_handwritten::<M, crane_testkit::handwritten::TowerCrane> as ReferenceCheck), else None)
        }
        _ => None,
    }
}

/// The hand-written tower crane: the benchmarks' baseline, with the study of the model `tower`.
static TOWER_HANDWRITTEN: Registered<crane_testkit::handwritten::TowerCrane, 4, 8, 2, 4> =
    Registered::implementing("tower-handwritten", "tower");

/// Every model: one per file in `model/` (found by `crane-models`' build script), then the
/// hand-written tower crane.
pub fn models() -> &'static [&'static dyn AnyModel] {
    static MODELS: std::sync::OnceLock<Vec<&'static dyn AnyModel>> = std::sync::OnceLock::new();
    MODELS.get_or_init(|| {
        let mut all: Vec<&'static dyn AnyModel> = crate::models::REGISTERED.to_vec();
        all.push(&TOWER_HANDWRITTEN);
        all
    })
}

/// Looks a model up by its command-line name.
pub fn find(key: &str) -> Result<&'static dyn AnyModel, Error> {
    models()
        .iter()
        .copied()
        .find(|m| m.key() == key)
        .ok_or_else(|| {
            let known: Vec<_> = models().iter().map(|m| m.key()).collect();
            input(format!(
                "unknown model `{key}` (known: {}).",
                known.join(", ")
            ))
        })
}
