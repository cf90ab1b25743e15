//! Pipelines as files: which dataset, which stages, where reports go.
//!
//! ```toml
//! name = "default"
//! dataset = "../datasets/santello-synthetic"   # relative to this file
//! reports = "../reports"                       # reports go to <reports>/<dataset name>/
//! stages = ["ingest", "pca"]
//! ```

use std::path::{Path, PathBuf};

use serde::Deserialize;

use crate::dataset::{self, Dataset, LimitWarning};
use crate::error::{read_toml, Error, Result};
use crate::paths::join_normalized;
use crate::report::{write_all, Output};
use crate::stages;
use crate::synergy::{self, Pca};

/// A stage of the pipeline, in dependency order.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum Stage {
    /// Recordings → `postures.parquet`.
    Ingest,
    /// Postures → `synergies.parquet`, `variance.parquet`.
    Pca,
}

impl Stage {
    pub fn name(self) -> &'static str {
        match self {
            Stage::Ingest => "ingest",
            Stage::Pca => "pca",
        }
    }
    fn upstream(self) -> &'static [Stage] {
        match self {
            Stage::Ingest => &[],
            Stage::Pca => &[Stage::Ingest],
        }
    }
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct PipelineFile {
    name: String,
    #[serde(default)]
    description: String,
    dataset: PathBuf,
    #[serde(default = "default_reports")]
    reports: PathBuf,
    stages: Vec<Stage>,
}

fn default_reports() -> PathBuf {
    PathBuf::from("../reports")
}

/// A loaded pipeline file; paths resolved against the file's folder.
#[derive(Debug, Clone)]
pub struct Pipeline {
    pub path: PathBuf,
    pub name: String,
    pub description: String,
    pub dataset: PathBuf,
    pub reports: PathBuf,
    pub stages: Vec<Stage>,
}

impl Pipeline {
    pub fn load(path: &Path) -> Result<Pipeline> {
        let file: PipelineFile = read_toml(path)?;
        let dir = path.parent().unwrap_or(Path::new("."));
        for (i, s) in file.stages.iter().enumerate() {
            for up in s.upstream() {
                if !file.stages[..i].contains(up) {
                    return Err(Error::config(
                        path,
                        format!("stages[{i}]"),
                        format!("stage `{}` needs stage `{}` before it", s.name(), up.name()),
                    ));
                }
            }
            if file.stages[..i].contains(s) {
                return Err(Error::config(path, format!("stages[{i}]"), format!("stage `{}` is listed twice", s.name())));
            }
        }
        Ok(Pipeline {
            path: path.to_path_buf(),
            name: file.name,
            description: file.description,
            dataset: join_normalized(dir, &file.dataset),
            reports: join_normalized(dir, &file.reports),
            stages: file.stages,
        })
    }
}

/// What a run did.
#[derive(Debug, Clone)]
pub struct RunSummary {
    pub dataset: String,
    pub reports_dir: PathBuf,
    pub written: Vec<PathBuf>,
    pub n_rows: u64,
    pub n_trials: usize,
    pub n_objects: usize,
    pub pca: Option<Pca>,
    pub warnings: Vec<LimitWarning>,
}

/// Options of one run.
#[derive(Debug, Clone, Default)]
pub struct RunOptions {
    /// Run on this dataset folder instead of the pipeline's.
    pub dataset: Option<PathBuf>,
    /// Write reports under this folder instead of the pipeline's.
    pub reports: Option<PathBuf>,
}

/// Runs every stage of the pipeline, computing all results before writing any report, so a
/// failing stage leaves no partial output. `progress(done, total)` reports ingest bytes.
pub fn run(pipeline: &Pipeline, options: &RunOptions, progress: &mut dyn FnMut(u64, u64)) -> Result<RunSummary> {
    let ds = Dataset::load(options.dataset.as_deref().unwrap_or(&pipeline.dataset))?;
    let reports_dir = options.reports.as_deref().unwrap_or(&pipeline.reports).join(&ds.name);
    let mut outputs: Vec<Output> = Vec::new();
    let mut ingested = None;
    let mut pca_result = None;
    for stage in &pipeline.stages {
        match stage {
            Stage::Ingest => {
                let total: u64 = ds.recordings.iter().filter_map(|p| std::fs::metadata(p).ok()).map(|m| m.len()).sum();
                let ing = dataset::ingest(&ds, &mut |done| progress(done, total))?;
                outputs.push(Output { path: reports_dir.join("postures.parquet"), frame: stages::ingest::postures_table(&ing) });
                ingested = Some(ing);
            }
            Stage::Pca => {
                let ing = ingested.as_ref().expect("pipeline order checked at load");
                let p = synergy::pca(&ing.pca_postures(), ing.joint_names.len())
                    .map_err(|e| Error::data(format!("{}: stage pca", ds.config_path.display()), e.to_string()))?;
                outputs.push(Output { path: reports_dir.join("synergies.parquet"), frame: stages::pca::synergies_table(&p, &ing.joint_names) });
                outputs.push(Output { path: reports_dir.join("variance.parquet"), frame: stages::pca::variance_table(&p) });
                pca_result = Some(p);
            }
        }
    }
    write_all(&mut outputs)?;
    let ing = ingested.expect("every pipeline starts with ingest");
    Ok(RunSummary {
        dataset: ds.name,
        reports_dir,
        written: outputs.into_iter().map(|o| o.path).collect(),
        n_rows: ing.n_rows,
        n_trials: ing.trials.len(),
        n_objects: ing.objects.len(),
        pca: pca_result,
        warnings: ing.warnings,
    })
}
