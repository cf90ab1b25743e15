//! Pipelines as files: which dataset, which stages, where reports go.
//!
//! ```toml
//! name = "default"
//! dataset = "../datasets/santello-synthetic"   # relative to this file
//! reports = "../reports"                       # reports go to <reports>/<dataset name>/
//! stages = ["ingest", "pca", "grasps"]
//! [grasps]                                     # optional; nominal stiffness by default
//! k_stru = 1.0                                 # N/mm
//! k_ss = 100.0                                 # N·mm/rad
//! ```

use std::path::{Path, PathBuf};

use serde::Deserialize;

use crate::dataset::{self, Dataset, LimitWarning};
use crate::error::{read_toml, Error, Result};
use crate::grasp::{NOMINAL_K_SS, NOMINAL_K_STRU};
use crate::stages::grasps::ObjectGrasp;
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
    /// Per-object mean postures and layouts → `grasps.parquet`.
    Grasps,
}

impl Stage {
    pub fn name(self) -> &'static str {
        match self {
            Stage::Ingest => "ingest",
            Stage::Pca => "pca",
            Stage::Grasps => "grasps",
        }
    }
    fn upstream(self) -> &'static [Stage] {
        match self {
            Stage::Ingest => &[],
            Stage::Pca | Stage::Grasps => &[Stage::Ingest],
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
    #[serde(default)]
    grasps: GraspParams,
}

/// Parameters of the `grasps` stage (`[grasps]` in a pipeline file).
#[derive(Debug, Clone, Copy, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct GraspParams {
    /// Structural stiffness k_stru, N/mm.
    pub k_stru: f64,
    /// Joint stiffness k_ss, N·mm/rad.
    pub k_ss: f64,
}

impl Default for GraspParams {
    fn default() -> Self {
        GraspParams { k_stru: NOMINAL_K_STRU, k_ss: NOMINAL_K_SS }
    }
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
    pub grasps: GraspParams,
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
        for (field, v) in [("grasps.k_stru", file.grasps.k_stru), ("grasps.k_ss", file.grasps.k_ss)] {
            if !(v > 0.0 && v.is_finite()) {
                return Err(Error::config(path, field, format!("stiffness must be > 0, got {v}")));
            }
        }
        Ok(Pipeline {
            path: path.to_path_buf(),
            grasps: file.grasps,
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
    pub grasps: Option<Vec<ObjectGrasp>>,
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
    let mut grasps = None;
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
            Stage::Grasps => {
                let ing = ingested.as_ref().expect("pipeline order checked at load");
                let g = stages::grasps::analyse(&ds.hand, &ds.layouts, ing, pipeline.grasps.k_stru, pipeline.grasps.k_ss)?;
                outputs.push(Output { path: reports_dir.join("grasps.parquet"), frame: stages::grasps::grasps_table(&g, &ing.joint_names) });
                grasps = Some(g);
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
        grasps,
        warnings: ing.warnings,
    })
}

/// Ingests `dataset` and analyses its grasps at (k_stru, k_ss), writing nothing; for
/// `handsyn inspect`. With `object`, only that object (an error if the dataset lacks it).
pub fn inspect(dataset: &Path, object: Option<&str>, k_stru: f64, k_ss: f64) -> Result<(Vec<String>, Vec<ObjectGrasp>)> {
    let ds = Dataset::load(dataset)?;
    let ing = dataset::ingest(&ds, &mut |_| {})?;
    if let Some(o) = object {
        if !ing.objects.iter().any(|x| x == o) {
            return Err(Error::data(ds.config_path.display().to_string(), format!("no object `{o}` (objects: {})", ing.objects.join(" "))));
        }
    }
    let mut g = stages::grasps::analyse(&ds.hand, &ds.layouts, &ing, k_stru, k_ss)?;
    if let Some(o) = object {
        g.retain(|x| x.object == o);
    }
    Ok((ing.joint_names, g))
}
