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
//!
//! [[stage]]
//! name = "sweep"
//! k_ss = [100.0]                               # N·mm/rad, a grid
//! k_stru = [1.0]                               # N/mm, a grid
//! f_min = 0.1                                  # N
//! costs = ["psi_f", "psi_tau", "psi_eta"]
//! subsets = ["all"]                            # or "nested-forward", "nested-backward", "singles"
//! solver = "dense"                             # or "clarabel" (the reference; slower)
//! stiffness = "grid"                           # every (k_ss, k_stru) pair; "cross": one varied at a time around nominal
//! ```
//!
//! A published synergy matrix replaces ingest and PCA with
//!
//! ```toml
//! [[stage]]
//! name = "import"          # synergies.csv + mean_posture.csv → synergies.parquet, postures.parquet
//! # dir = "…"              # or `handsyn run … --synergies DIR`
//! # tolerance = 1e-9       # max |SᵀS − I|
//! ```

mod engine;
mod lock;
mod shards;

use std::collections::BTreeMap;
use std::path::{Component, Path, PathBuf};

use serde::Deserialize;

use crate::error::{read_toml, Error, Result};
use crate::force::Solver;
use crate::grasp::{Cost, NOMINAL_K_SS, NOMINAL_K_STRU};
use crate::paths::join_normalized;
use crate::sweep::SubsetFamily;

pub use engine::{
    dag, inspect, run, run_shard, status, RunOptions, RunReport, ShardReport, StageAction,
    StageReport, SweepMode,
};
pub use shards::{parse_shard, part_stem, PartManifest, SHARDS_DIR};

/// A kind of stage, in dependency order.
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum StageKind {
    /// Recordings → `postures.parquet` (+ `samples.parquet` under the every-sample rule).
    Ingest,
    /// A published synergy matrix and posture (CSV) → `synergies.parquet` and
    /// `postures.parquet` (every object at that posture), in place of ingest and PCA.
    Import,
    /// Postures → `synergies.parquet`, `variance.parquet`.
    Pca,
    /// Per-object mean postures and layouts → `grasps.parquet`.
    Grasps,
    /// Synergy subsets × stiffness grid → `subsets.parquet`, `summary.parquet`.
    Sweep,
    /// Every report → plots (`plots/*.svg`, `*.png`) and one offline page, `index.html`.
    Report,
}

impl StageKind {
    pub fn name(self) -> &'static str {
        match self {
            StageKind::Ingest => "ingest",
            StageKind::Import => "import",
            StageKind::Pca => "pca",
            StageKind::Grasps => "grasps",
            StageKind::Sweep => "sweep",
            StageKind::Report => "report",
        }
    }
    /// The outputs (by key) this stage reads, from whichever earlier stage writes them.
    pub fn needs(self) -> &'static [&'static str] {
        match self {
            StageKind::Ingest | StageKind::Import => &[],
            StageKind::Pca | StageKind::Grasps => &["postures"],
            StageKind::Sweep => &["postures", "synergies"],
            StageKind::Report => &["postures", "synergies", "grasps", "subsets", "summary"],
        }
    }
    /// Outputs this stage reads when an earlier stage writes them (and does without otherwise).
    pub fn wants(self) -> &'static [&'static str] {
        match self {
            StageKind::Report => &["variance"],
            _ => &[],
        }
    }
    /// Output keys and their default file names.
    pub fn default_outputs(self) -> &'static [(&'static str, &'static str)] {
        match self {
            StageKind::Ingest => &[
                ("postures", "postures.parquet"),
                ("samples", "samples.parquet"),
            ],
            StageKind::Import => &[
                ("postures", "postures.parquet"),
                ("synergies", "synergies.parquet"),
            ],
            StageKind::Pca => &[
                ("synergies", "synergies.parquet"),
                ("variance", "variance.parquet"),
            ],
            StageKind::Grasps => &[("grasps", "grasps.parquet")],
            StageKind::Sweep => &[
                ("subsets", "subsets.parquet"),
                ("summary", "summary.parquet"),
            ],
            StageKind::Report => &[("index", "index.html")],
        }
    }
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct StageEntry {
    name: StageKind,
    #[serde(default)]
    outputs: BTreeMap<String, String>,
    k_stru: Option<OneOrMany>,
    k_ss: Option<OneOrMany>,
    f_min: Option<f64>,
    costs: Option<Vec<String>>,
    subsets: Option<Vec<SubsetFamily>>,
    solver: Option<Solver>,
    dir: Option<PathBuf>,
    tolerance: Option<f64>,
    stiffness: Option<StiffnessGrid>,
}

#[derive(Debug, Clone, Deserialize)]
#[serde(untagged)]
enum OneOrMany {
    One(f64),
    Many(Vec<f64>),
}

impl OneOrMany {
    fn values(&self) -> Vec<f64> {
        match self {
            OneOrMany::One(v) => vec![*v],
            OneOrMany::Many(v) => v.clone(),
        }
    }
}

/// Which stiffness points the sweep visits.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum StiffnessGrid {
    /// Every (k_ss, k_stru) pair of the two lists.
    #[default]
    Grid,
    /// One stiffness varied at a time around the nominal point (k_ss = 100 N·mm/rad,
    /// k_stru = 1 N/mm), as in the paper's figures: each k_ss at nominal k_stru, each k_stru at
    /// nominal k_ss (the nominal point once).
    Cross,
}

/// Parameters of the `import` stage.
#[derive(Debug, Clone, PartialEq)]
pub struct ImportParams {
    /// Folder with `synergies.csv` and `mean_posture.csv` (resolved against the pipeline file;
    /// `--synergies DIR` overrides it).
    pub dir: Option<PathBuf>,
    /// Orthonormality tolerance, max |SᵀS − I|.
    pub tolerance: f64,
}

/// Parameters of the `sweep` stage.
#[derive(Debug, Clone, PartialEq)]
pub struct SweepParams {
    /// Joint stiffness values k_ss, N·mm/rad.
    pub k_ss: Vec<f64>,
    /// Structural stiffness values k_stru, N/mm.
    pub k_stru: Vec<f64>,
    /// f_min, N.
    pub f_min: f64,
    pub costs: Vec<Cost>,
    pub subsets: Vec<SubsetFamily>,
    pub solver: Solver,
    pub grid: StiffnessGrid,
}

impl SweepParams {
    /// The stiffness points (k_ss N·mm/rad, k_stru N/mm), in run order.
    pub fn points(&self) -> Vec<(f64, f64)> {
        match self.grid {
            StiffnessGrid::Grid => self
                .k_ss
                .iter()
                .flat_map(|&a| self.k_stru.iter().map(move |&b| (a, b)))
                .collect(),
            StiffnessGrid::Cross => {
                let mut v: Vec<(f64, f64)> =
                    self.k_ss.iter().map(|&a| (a, NOMINAL_K_STRU)).collect();
                for &b in &self.k_stru {
                    if !v.contains(&(NOMINAL_K_SS, b)) {
                        v.push((NOMINAL_K_SS, b));
                    }
                }
                v
            }
        }
    }
}

/// Nominal f_min, N (Gabiccini & Bicchi, Table III).
pub const NOMINAL_F_MIN: f64 = 0.1;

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
    /// For `sweep`.
    pub sweep: Option<SweepParams>,
    /// For `import`.
    pub import: Option<ImportParams>,
    /// The earlier stages whose outputs this one reads.
    pub upstream: Vec<StageKind>,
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
    !p.is_empty()
        && path
            .components()
            .all(|c| matches!(c, Component::Normal(_) | Component::CurDir))
        && path.components().any(|c| matches!(c, Component::Normal(_)))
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
                return Err(Error::config(
                    path,
                    field("name"),
                    format!("stage `{}` is listed twice", e.name.name()),
                ));
            }
            let mut upstream = Vec::new();
            for key in e.name.needs() {
                let Some(up) = stages.iter().find(|s| s.outputs.contains_key(*key)) else {
                    return Err(Error::config(
                        path,
                        field("name"),
                        format!("stage `{}` needs a stage that writes `{key}` before it (ingest or import for postures, pca or import for synergies)", e.name.name()),
                    ));
                };
                if !upstream.contains(&up.kind) {
                    upstream.push(up.kind);
                }
            }
            for key in e.name.wants() {
                if let Some(up) = stages.iter().find(|s| s.outputs.contains_key(*key)) {
                    if !upstream.contains(&up.kind) {
                        upstream.push(up.kind);
                    }
                }
            }
            for (key, _) in e.name.default_outputs() {
                if let Some(other) = stages
                    .iter()
                    .find(|s| s.kind.default_outputs().iter().any(|(k, _)| k == key))
                {
                    return Err(Error::config(
                        path,
                        field("name"),
                        format!(
                            "stages `{}` and `{}` both write `{key}`: keep one",
                            other.kind.name(),
                            e.name.name()
                        ),
                    ));
                }
            }
            let mut params = BTreeMap::new();
            let mut stiffness = (NOMINAL_K_STRU, NOMINAL_K_SS);
            let mut sweep = None;
            let positive = |k: &str, vs: &[f64]| -> Result<()> {
                if vs.is_empty() {
                    return Err(Error::config(path, field(k), "needs at least one value"));
                }
                match vs.iter().find(|v| !(**v > 0.0 && v.is_finite())) {
                    Some(v) => Err(Error::config(
                        path,
                        field(k),
                        format!("must be > 0, got {v}"),
                    )),
                    None => Ok(()),
                }
            };
            let takes = |k: &str, present: bool, ok: bool| -> Result<()> {
                if present && !ok {
                    return Err(Error::config(
                        path,
                        field(k),
                        format!("stage `{}` takes no `{k}`", e.name.name()),
                    ));
                }
                Ok(())
            };
            let is_grasps = e.name == StageKind::Grasps;
            let is_sweep = e.name == StageKind::Sweep;
            takes("k_stru", e.k_stru.is_some(), is_grasps || is_sweep)?;
            takes("k_ss", e.k_ss.is_some(), is_grasps || is_sweep)?;
            takes("f_min", e.f_min.is_some(), is_sweep)?;
            takes("costs", e.costs.is_some(), is_sweep)?;
            takes("subsets", e.subsets.is_some(), is_sweep)?;
            takes("solver", e.solver.is_some(), is_sweep)?;
            takes("stiffness", e.stiffness.is_some(), is_sweep)?;
            let is_import = e.name == StageKind::Import;
            takes("dir", e.dir.is_some(), is_import)?;
            takes("tolerance", e.tolerance.is_some(), is_import)?;
            let mut import = None;
            if is_import {
                let tolerance = e.tolerance.unwrap_or(crate::synergy::ORTHONORMALITY_TOL);
                positive("tolerance", &[tolerance])?;
                params.insert("tolerance".into(), format!("{tolerance:?}"));
                import = Some(ImportParams {
                    dir: e.dir.as_ref().map(|d| join_normalized(dir, d)),
                    tolerance,
                });
            }
            if is_grasps {
                let one = |k: &str, v: &Option<OneOrMany>, d: f64| -> Result<f64> {
                    match v {
                        None => Ok(d),
                        Some(OneOrMany::One(x)) => positive(k, &[*x]).map(|_| *x),
                        Some(OneOrMany::Many(_)) => Err(Error::config(
                            path,
                            field(k),
                            "stage `grasps` takes one value (the sweep takes a list)",
                        )),
                    }
                };
                stiffness = (
                    one("k_stru", &e.k_stru, NOMINAL_K_STRU)?,
                    one("k_ss", &e.k_ss, NOMINAL_K_SS)?,
                );
                params.insert("k_stru".to_string(), format!("{:?}", stiffness.0));
                params.insert("k_ss".to_string(), format!("{:?}", stiffness.1));
            }
            if is_sweep {
                let k_ss = e
                    .k_ss
                    .as_ref()
                    .map(OneOrMany::values)
                    .unwrap_or(vec![NOMINAL_K_SS]);
                let k_stru = e
                    .k_stru
                    .as_ref()
                    .map(OneOrMany::values)
                    .unwrap_or(vec![NOMINAL_K_STRU]);
                positive("k_ss", &k_ss)?;
                positive("k_stru", &k_stru)?;
                let f_min = e.f_min.unwrap_or(NOMINAL_F_MIN);
                positive("f_min", &[f_min])?;
                let mut costs = Vec::new();
                for (k, c) in e
                    .costs
                    .clone()
                    .unwrap_or_else(|| Cost::ALL.iter().map(|c| c.as_str().to_string()).collect())
                    .iter()
                    .enumerate()
                {
                    match Cost::ALL.into_iter().find(|x| x.as_str() == c) {
                        Some(x) if !costs.contains(&x) => costs.push(x),
                        Some(_) => {
                            return Err(Error::config(
                                path,
                                field(&format!("costs[{k}]")),
                                format!("`{c}` is listed twice"),
                            ))
                        }
                        None => {
                            return Err(Error::config(
                                path,
                                field(&format!("costs[{k}]")),
                                format!("unknown cost `{c}` (costs: psi_f psi_tau psi_eta)"),
                            ))
                        }
                    }
                }
                let subsets = e.subsets.clone().unwrap_or(vec![SubsetFamily::All]);
                if subsets.is_empty() {
                    return Err(Error::config(
                        path,
                        field("subsets"),
                        "needs at least one family",
                    ));
                }
                params.insert("k_ss".into(), format!("{k_ss:?}"));
                params.insert("k_stru".into(), format!("{k_stru:?}"));
                params.insert("f_min".into(), format!("{f_min:?}"));
                params.insert(
                    "costs".into(),
                    format!("{:?}", costs.iter().map(|c| c.as_str()).collect::<Vec<_>>()),
                );
                params.insert("subsets".into(), format!("{subsets:?}"));
                let solver = e.solver.unwrap_or_default();
                params.insert("solver".into(), solver.as_str().into());
                let grid = e.stiffness.unwrap_or_default();
                params.insert("stiffness".into(), format!("{grid:?}"));
                sweep = Some(SweepParams {
                    k_ss,
                    k_stru,
                    f_min,
                    costs,
                    subsets,
                    solver,
                    grid,
                });
            }
            let mut outputs = BTreeMap::new();
            for (key, default) in e.name.default_outputs() {
                outputs.insert(key.to_string(), PathBuf::from(default));
            }
            for (key, name) in &e.outputs {
                if !outputs.contains_key(key) {
                    let keys: Vec<&str> = e.name.default_outputs().iter().map(|k| k.0).collect();
                    return Err(Error::config(
                        path,
                        field(&format!("outputs.{key}")),
                        format!(
                            "stage `{}` has no output `{key}` (its outputs: {})",
                            e.name.name(),
                            keys.join(" ")
                        ),
                    ));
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
                if let Some(other) = taken.insert(name.clone(), format!("{}.{key}", e.name.name()))
                {
                    return Err(Error::config(
                        path,
                        field("outputs"),
                        format!("`{}` is also the output {other}", name.display()),
                    ));
                }
            }
            stages.push(Stage {
                kind: e.name,
                params,
                outputs,
                stiffness,
                sweep,
                import,
                upstream,
            });
        }
        if stages.is_empty() {
            return Err(Error::config(
                path,
                "stage",
                "a pipeline needs at least one stage",
            ));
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
