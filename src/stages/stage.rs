//! The one interface every stage implements: [`Stage::compute`] turns resolved inputs (the
//! dataset, the stage's parameters, the readable paths of upstream outputs) into the outputs
//! it writes and lines for a person. The engine ([`crate::pipeline`]) plans, fingerprints,
//! stages and commits; it knows nothing of what a stage computes.

use std::path::{Path, PathBuf};

use crate::report::Table;

use crate::dataset::{Dataset, LimitWarning};
use crate::error::{Error, Result};
use crate::pipeline::{Stage as StageConfig, SweepMode};
use crate::report::Output;

/// What a stage computed: outputs keyed by their file name relative to the dataset's reports
/// folder, notes for the run summary, and data warnings.
pub struct Computed {
    pub outputs: Vec<(String, Output)>,
    pub notes: Vec<String>,
    pub warnings: Vec<LimitWarning>,
}

impl Computed {
    /// Outputs and notes, no warnings.
    pub fn new(outputs: Vec<(String, Output)>, notes: Vec<String>) -> Computed {
        Computed {
            outputs,
            notes,
            warnings: Vec::new(),
        }
    }
}

/// Everything a stage computes from, resolved by the engine.
pub struct StageIo<'a> {
    pub ds: &'a Dataset,
    /// The stage as the pipeline configures it: parameters and output names.
    pub config: &'a StageConfig,
    /// The dataset's reports folder.
    pub dir: &'a Path,
    /// The stage's fingerprint (keys its checkpoints).
    pub fingerprint: &'a str,
    pub mode: SweepMode,
    /// The import stage's folder (`synergies.csv`, `mean_posture.csv`), if configured.
    pub import_dir: Option<&'a Path>,
    /// Where the upstream output `key` can be read now (this run's staged file or the reports
    /// folder); None when no upstream stage writes it.
    pub input: &'a dyn Fn(&str) -> Option<PathBuf>,
    /// `progress(done, total)`: ingest bytes, sweep grasps.
    pub progress: &'a mut dyn FnMut(u64, u64),
}

impl StageIo<'_> {
    /// The readable path of the upstream output `key`, which the pipeline's check at load
    /// guarantees for every key the stage needs.
    pub fn input(&self, key: &str) -> Result<PathBuf> {
        (self.input)(key).ok_or_else(|| {
            Error::internal(
                self.config.kind.name(),
                format!("no earlier stage writes `{key}`"),
            )
        })
    }

    /// The output `key` as (file name relative to the reports folder, path).
    pub fn output(&self, key: &str) -> (String, PathBuf) {
        let rel = &self.config.outputs[key];
        (rel.display().to_string(), self.dir.join(rel))
    }

    /// The output `key` holding `frame`.
    pub fn table(&self, key: &str, frame: Table) -> (String, Output) {
        let (rel, path) = self.output(key);
        (rel, Output::table(path, frame))
    }
}

/// A stage of the pipeline.
pub trait Stage {
    /// The outputs of the stage, computed from `io` alone.
    fn compute(&self, io: &mut StageIo) -> Result<Computed>;
}
