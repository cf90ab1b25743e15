//! Pipelines as files, run make-style: which dataset, which stages with which parameters and
//! outputs, where reports go; each stage reruns only when its fingerprint changes.
//!
//! ```toml
//! name = "default"
//! dataset = "../datasets/santello-synthetic"   # relative to this file
//! reports = "../reports"                       # reports go to <reports>/<dataset name>/
//!
//! [[stage]]
//! name = "ingest"
//!
//! [[stage]]
//! name = "pca"
//!
//! [[stage]]
//! name = "grasps"
//! k_stru = 1.0                                 # N/mm (default: nominal)
//! k_ss = 100.0                                 # N·mm/rad (default: nominal)
//! # outputs = { grasps = "grasps.parquet" }    # any output may be renamed, inside the reports folder
//! ```

mod engine;
mod lock;

use std::collections::BTreeMap;
use std::path::{Component, Path, PathBuf};

use serde::Deserialize;

use crate::error::{read_toml, Error, Result};
use crate::grasp::{NOMINAL_K_SS, NOMINAL_K_STRU};
use crate::paths::join_normalized;

pub use engine::{dag, inspect, run, status, RunOptions, RunReport, StageAction, StageReport};

/// A kind of stage, in dependency order.
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum StageKind {
    /// Recordings → `postures.parquet` (+ `samples.parquet` under the every-sample rule).
    Ingest,
    /// Postures → `synergies.parquet`, `variance.parquet`.
    Pca,
    /// Per-object mean postures and layouts → `grasps.parquet`.
    Grasps,
}

impl StageKind {
    pub fn name(self) -> &'static str {
        match self {
            StageKind::Ingest => "ingest",
            StageKind::Pca => "pca",
            StageKind::Grasps => "grasps",
        }
    }
    /// Stages whose outputs this one reads.
    pub fn upstream(self) -> &'static [StageKind] {
        match self {
            StageKind::Ingest => &[],
            StageKind::Pca | StageKind::Grasps => &[StageKind::Ingest],
        }
    }
    /// Output keys and their default file names.
    pub fn default_outputs(self) -> &'static [(&'static str, &'static str)] {
        match self {
            StageKind::Ingest => &[("postures", "postures.parquet"), ("samples", "samples.parquet")],
            StageKind::Pca => &[("synergies", "synergies.parquet"), ("variance", "variance.parquet")],
            StageKind::Grasps => &[("grasps", "grasps.parquet")],
        }
    }
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct StageEntry {
    name: StageKind,
    #[serde(default)]
    outputs: BTreeMap<String, String>,
    k_stru: Option<f64>,
    k_ss: Option<f64>,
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
    stage: Vec<StageEntry>,
}

fn default_reports() -> PathBuf {
    PathBuf::from("../reports")
}

/// One configured stage.
#[derive(Debug, Clone, PartialEq)]
pub struct Stage {
    pub kind: StageKind,
    /// Parameters, as `name = value` strings (part of the fingerprint).
    pub params: BTreeMap<String, String>,
    /// Output key → file name relative to the dataset's reports folder.
    pub outputs: BTreeMap<String, PathBuf>,
    /// Grasp stiffness (k_stru N/mm, k_ss N·mm/rad), for `grasps`.
    pub stiffness: (f64, f64),
}

/// A loaded, checked pipeline file; paths resolved against the file's folder.
#[derive(Debug, Clone)]
pub struct Pipeline {
    pub path: PathBuf,
    pub name: String,
    pub description: String,
    pub dataset: PathBuf,
    pub reports: PathBuf,
    pub stages: Vec<Stage>,
}

/// Checks that `p` stays inside the folder it is relative to: not absolute, no `..`, not empty.
fn inside(p: &str) -> bool {
    let path = Path::new(p);
    !p.is_empty() && path.components().all(|c| matches!(c, Component::Normal(_) | Component::CurDir)) && path.components().any(|c| matches!(c, Component::Normal(_)))
}

impl Pipeline {
    /// Loads and checks a pipeline: stage order, parameters, and that every output stays inside
    /// the reports folder. Nothing runs when this fails.
    pub fn load(path: &Path) -> Result<Pipeline> {
        let file: PipelineFile = read_toml(path)?;
        let dir = path.parent().unwrap_or(Path::new("."));
        let mut stages: Vec<Stage> = Vec::new();
        let mut taken: BTreeMap<PathBuf, String> = BTreeMap::new();
        for (i, e) in file.stage.iter().enumerate() {
            let field = |f: &str| format!("stage[{i}].{f}");
            if stages.iter().any(|s| s.kind == e.name) {
                return Err(Error::config(path, field("name"), format!("stage `{}` is listed twice", e.name.name())));
            }
            for up in e.name.upstream() {
                if !stages.iter().any(|s| s.kind == *up) {
                    return Err(Error::config(path, field("name"), format!("stage `{}` needs stage `{}` before it", e.name.name(), up.name())));
                }
            }
            let mut params = BTreeMap::new();
            let mut stiffness = (NOMINAL_K_STRU, NOMINAL_K_SS);
            if e.name == StageKind::Grasps {
                stiffness = (e.k_stru.unwrap_or(NOMINAL_K_STRU), e.k_ss.unwrap_or(NOMINAL_K_SS));
                for (k, v) in [("k_stru", stiffness.0), ("k_ss", stiffness.1)] {
                    if !(v > 0.0 && v.is_finite()) {
                        return Err(Error::config(path, field(k), format!("stiffness must be > 0, got {v}")));
                    }
                    params.insert(k.to_string(), format!("{v:?}"));
                }
            } else if e.k_stru.is_some() || e.k_ss.is_some() {
                return Err(Error::config(path, field("k_stru"), format!("stage `{}` takes no stiffness", e.name.name())));
            }
            let mut outputs = BTreeMap::new();
            for (key, default) in e.name.default_outputs() {
                outputs.insert(key.to_string(), PathBuf::from(default));
            }
            for (key, name) in &e.outputs {
                if !outputs.contains_key(key) {
                    let keys: Vec<&str> = e.name.default_outputs().iter().map(|k| k.0).collect();
                    return Err(Error::config(path, field(&format!("outputs.{key}")), format!("stage `{}` has no output `{key}` (its outputs: {})", e.name.name(), keys.join(" "))));
                }
                if !inside(name) {
                    return Err(Error::config(
                        path,
                        field(&format!("outputs.{key}")),
                        format!("`{name}` is outside the reports folder: outputs are relative paths without `..`"),
                    ));
                }
                outputs.insert(key.clone(), PathBuf::from(name));
            }
            for (key, name) in &outputs {
                if let Some(other) = taken.insert(name.clone(), format!("{}.{key}", e.name.name())) {
                    return Err(Error::config(path, field("outputs"), format!("`{}` is also the output {other}", name.display())));
                }
            }
            stages.push(Stage { kind: e.name, params, outputs, stiffness });
        }
        if stages.is_empty() {
            return Err(Error::config(path, "stage", "a pipeline needs at least one stage"));
        }
        Ok(Pipeline {
            path: path.to_path_buf(),
            name: file.name,
            description: file.description,
            dataset: join_normalized(dir, &file.dataset),
            reports: join_normalized(dir, &file.reports),
            stages,
        })
    }

    pub fn stage(&self, kind: StageKind) -> Option<&Stage> {
        self.stages.iter().find(|s| s.kind == kind)
    }
}
