//! Pipeline files: which dataset, which stages with which parameters and outputs, where
//! reports go; loaded and checked before anything runs.

use std::collections::BTreeMap;
use std::path::{Component, Path, PathBuf};

use serde::Deserialize;

use crate::error::{Error, Result};
use crate::paths::read_toml;
use crate::grasp::{Stiffness, NOMINAL_K_SS, NOMINAL_K_STRU};
use crate::paths::join_normalized;
use super::at::At;
pub use super::sweep_params::{StiffnessGrid, SweepParams, NOMINAL_F_MIN};
use super::sweep_params::{sweep_params, SweepEntry};
pub use super::synergy_params::{AnalysisParams, CrossValidation, PcaParams};
use super::synergy_params::{analysis_params, ingest_params, pca_params, AnalysisEntry, IngestEntry, PcaEntry};

/// A kind of stage, in dependency order.
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum StageKind {
    /// Recordings → `postures.parquet` (+ `samples.parquet` under the every-sample rule).
    Ingest,
    /// A published synergy matrix and posture (CSV) → `synergies.parquet` and
    /// `postures.parquet` (every object at that posture), in place of ingest and PCA.
    Import,
    /// Postures → `synergies.parquet`, `variance.parquet` (and per group, with `group_by`).
    Pca,
    /// Postures and synergies → `reconstruction.parquet`, `similarity.parquet`,
    /// `bootstrap.parquet`.
    SynergyAnalysis,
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
            StageKind::SynergyAnalysis => "synergy-analysis",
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
            StageKind::Sweep | StageKind::SynergyAnalysis => &["postures", "synergies"],
            StageKind::Report => &["postures", "synergies", "grasps", "subsets", "summary", "forces"],
        }
    }
    /// Outputs this stage reads when an earlier stage writes them (and does without otherwise).
    pub fn wants(self) -> &'static [&'static str] {
        match self {
            StageKind::Report => &["variance", "quality", "variance_by_group", "reconstruction", "similarity", "bootstrap"],
            StageKind::SynergyAnalysis => &["synergies_by_group"],
            _ => &[],
        }
    }
    /// Output keys and their default file names.
    pub fn default_outputs(self) -> &'static [(&'static str, &'static str)] {
        match self {
            StageKind::Ingest => &[
                ("postures", "postures.parquet"),
                ("samples", "samples.parquet"),
                ("quality", "quality.parquet"),
            ],
            StageKind::Import => &[
                ("postures", "postures.parquet"),
                ("synergies", "synergies.parquet"),
            ],
            StageKind::Pca => &[
                ("synergies", "synergies.parquet"),
                ("variance", "variance.parquet"),
                ("synergies_by_group", "synergies_by_group.parquet"),
                ("variance_by_group", "variance_by_group.parquet"),
            ],
            StageKind::SynergyAnalysis => &[
                ("reconstruction", "reconstruction.parquet"),
                ("similarity", "similarity.parquet"),
                ("bootstrap", "bootstrap.parquet"),
            ],
            StageKind::Grasps => &[("grasps", "grasps.parquet")],
            StageKind::Sweep => &[
                ("subsets", "subsets.parquet"),
                ("summary", "summary.parquet"),
                ("forces", "forces.parquet"),
            ],
            StageKind::Report => &[("index", "index.html")],
        }
    }
}

/// One `[[stage]]` table of a pipeline file: its `name` picks the variant, and each stage
/// accepts exactly its own parameters (any other key is an error naming it).
#[derive(Debug, Deserialize)]
#[serde(tag = "name", rename_all = "kebab-case", deny_unknown_fields)]
enum StageEntry {
    Ingest(IngestEntry),
    Import {
        #[serde(default)]
        outputs: BTreeMap<String, String>,
        dir: Option<PathBuf>,
        tolerance: Option<f64>,
    },
    Pca(PcaEntry),
    SynergyAnalysis(AnalysisEntry),
    Grasps {
        #[serde(default)]
        outputs: BTreeMap<String, String>,
        k_stru: Option<f64>,
        k_ss: Option<f64>,
    },
    Sweep(SweepEntry),
    Report {
        #[serde(default)]
        outputs: BTreeMap<String, String>,
    },
}

impl StageEntry {
    fn kind(&self) -> StageKind {
        match self {
            StageEntry::Ingest(_) => StageKind::Ingest,
            StageEntry::Import { .. } => StageKind::Import,
            StageEntry::Pca(_) => StageKind::Pca,
            StageEntry::SynergyAnalysis(_) => StageKind::SynergyAnalysis,
            StageEntry::Grasps { .. } => StageKind::Grasps,
            StageEntry::Sweep(_) => StageKind::Sweep,
            StageEntry::Report { .. } => StageKind::Report,
        }
    }
    fn outputs(&self) -> &BTreeMap<String, String> {
        match self {
            StageEntry::Ingest(IngestEntry { outputs, .. })
            | StageEntry::Import { outputs, .. }
            | StageEntry::Pca(PcaEntry { outputs, .. })
            | StageEntry::SynergyAnalysis(AnalysisEntry { outputs, .. })
            | StageEntry::Grasps { outputs, .. }
            | StageEntry::Sweep(SweepEntry { outputs, .. })
            | StageEntry::Report { outputs } => outputs,
        }
    }
}

/// A stage's typed parameters, one variant per stage kind.
#[derive(Debug, Clone, PartialEq)]
pub enum StageParams {
    /// A posture rule in place of the dataset's.
    Ingest(Option<crate::dataset::PostureRule>),
    Import(ImportParams),
    Pca(PcaParams),
    SynergyAnalysis(AnalysisParams),
    /// The one stiffness point of `grasps.parquet`.
    Grasps(Stiffness),
    Sweep(SweepParams),
    Report,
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
    /// The stage's typed parameters.
    pub settings: StageParams,
    /// The earlier stages whose outputs this one reads.
    pub upstream: Vec<StageKind>,
}

impl Stage {
    /// The sweep's parameters, if this is the sweep stage.
    pub fn sweep(&self) -> Option<&SweepParams> {
        match &self.settings {
            StageParams::Sweep(p) => Some(p),
            _ => None,
        }
    }
    /// The import's parameters, if this is the import stage.
    pub fn import(&self) -> Option<&ImportParams> {
        match &self.settings {
            StageParams::Import(p) => Some(p),
            _ => None,
        }
    }
    /// The synergy analysis' parameters, if this is that stage.
    pub fn analysis(&self) -> Option<&AnalysisParams> {
        match &self.settings {
            StageParams::SynergyAnalysis(p) => Some(p),
            _ => None,
        }
    }
    /// The stiffness point of `grasps` (nominal for any other stage).
    pub fn stiffness(&self) -> Stiffness {
        match &self.settings {
            StageParams::Grasps(s) => *s,
            _ => Stiffness::NOMINAL,
        }
    }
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
/// Folder of a Slurm submission's scripts and logs in the reports folder.
pub const SLURM_DIR: &str = "slurm";

/// Names in a dataset's reports folder that handsyn keeps for itself: the lock, the run lock,
/// the commit journal, checkpoints, shard parts, the report stage's plots, Slurm's scripts.
pub const RESERVED_NAMES: [&str; 7] = [
    super::lock::LOCK_NAME,
    super::lock::RUN_LOCK_NAME,
    super::lock::JOURNAL_NAME,
    ".checkpoints",
    "shards",
    "plots",
    SLURM_DIR,
];

/// An output's name as a path inside the reports folder (`./a.parquet` is `a.parquet`), or
/// what is wrong with it: outside the folder, hidden (temporary files are `.NAME.tmp-PID`), or
/// a name handsyn keeps for itself.
fn output_name(p: &str) -> std::result::Result<PathBuf, String> {
    let path = Path::new(p);
    if p.is_empty() || path.components().any(|c| !matches!(c, Component::Normal(_) | Component::CurDir)) {
        return Err(format!("`{p}` is outside the reports folder: outputs are relative paths without `..`"));
    }
    let normal: PathBuf = path.components().filter(|c| matches!(c, Component::Normal(_))).collect();
    let Some(first) = normal.components().next() else {
        return Err(format!("`{p}` names the reports folder itself, not a file in it"));
    };
    let first = first.as_os_str().to_string_lossy();
    if let Some(r) = RESERVED_NAMES.iter().find(|r| **r == first) {
        return Err(format!("`{p}`: `{r}` is a name handsyn keeps for itself in the reports folder (reserved: {})", RESERVED_NAMES.join(" ")));
    }
    for c in normal.components() {
        let c = c.as_os_str().to_string_lossy();
        if c.starts_with('.') || c.contains(".tmp-") {
            return Err(format!("`{p}`: `{c}` would be taken for a temporary or hidden file; outputs are not hidden and have no `.tmp-`"));
        }
    }
    Ok(normal)
}

/// A stage's parameters, checked: the fingerprint's strings and the typed values.
struct Params {
    params: BTreeMap<String, String>,
    settings: StageParams,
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
            let kind = e.kind();
            let at = At { path, i };
            if stages.iter().any(|s| s.kind == kind) {
                return Err(at.err("name", format!("stage `{}` is listed twice", kind.name())));
            }
            let upstream = upstream_of(&at, kind, &stages)?;
            let p = stage_params(&at, e, dir)?;
            let outputs = stage_outputs(&at, e, &mut taken)?;
            stages.push(Stage {
                kind,
                params: p.params,
                outputs,
                settings: p.settings,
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

/// The earlier stages whose outputs the stage at `at` reads; an error when one it needs is
/// missing or when an earlier stage already writes one of its outputs.
fn upstream_of(at: &At, kind: StageKind, stages: &[Stage]) -> Result<Vec<StageKind>> {
    let mut upstream = Vec::new();
    for key in kind.needs() {
        let Some(up) = stages.iter().find(|s| s.outputs.contains_key(*key)) else {
            return Err(at.err(
                "name",
                format!("stage `{}` needs a stage that writes `{key}` before it (ingest or import for postures, pca or import for synergies)", kind.name()),
            ));
        };
        if !upstream.contains(&up.kind) {
            upstream.push(up.kind);
        }
    }
    for key in kind.wants() {
        if let Some(up) = stages.iter().find(|s| s.outputs.contains_key(*key)) {
            if !upstream.contains(&up.kind) {
                upstream.push(up.kind);
            }
        }
    }
    for (key, _) in kind.default_outputs() {
        if let Some(other) = stages
            .iter()
            .find(|s| s.kind.default_outputs().iter().any(|(k, _)| k == key))
        {
            return Err(at.err(
                "name",
                format!(
                    "stages `{}` and `{}` both write `{key}`: keep one",
                    other.kind.name(),
                    kind.name()
                ),
            ));
        }
    }
    Ok(upstream)
}

/// The stage's parameters, each checked where it enters (the file's schema already refused
/// any parameter the stage does not take).
fn stage_params(at: &At, e: &StageEntry, dir: &Path) -> Result<Params> {
    let mut params = BTreeMap::new();
    let settings = match e {
        StageEntry::Ingest(e) => StageParams::Ingest(ingest_params(at, e, &mut params)?),
        StageEntry::Pca(e) => StageParams::Pca(pca_params(at, e, &mut params)?),
        StageEntry::SynergyAnalysis(e) => StageParams::SynergyAnalysis(analysis_params(at, e, dir, &mut params)?),
        StageEntry::Report { .. } => StageParams::Report,
        StageEntry::Import { dir: d, tolerance, .. } => {
            let tolerance = tolerance.unwrap_or(crate::synergy::ORTHONORMALITY_TOL);
            at.positive("tolerance", &[tolerance])?;
            params.insert("tolerance".into(), format!("{tolerance:?}"));
            StageParams::Import(ImportParams {
                dir: d.as_ref().map(|d| join_normalized(dir, d)),
                tolerance,
            })
        }
        StageEntry::Grasps { k_stru, k_ss, .. } => {
            let k_stru = k_stru.unwrap_or(NOMINAL_K_STRU);
            let k_ss = k_ss.unwrap_or(NOMINAL_K_SS);
            at.positive("k_stru", &[k_stru])?;
            at.positive("k_ss", &[k_ss])?;
            let stiffness =
                Stiffness::new(k_stru, k_ss).map_err(|e| at.err(e.name, crate::Cause::value(e)))?;
            params.insert("k_stru".to_string(), format!("{k_stru:?}"));
            params.insert("k_ss".to_string(), format!("{k_ss:?}"));
            StageParams::Grasps(stiffness)
        }
        StageEntry::Sweep(e) => {
            let sweep = sweep_params(at, e)?;
            let costs: Vec<&str> = sweep.costs.iter().map(|c| c.as_str()).collect();
            params.insert("k_ss".into(), format!("{:?}", sweep.k_ss));
            params.insert("k_stru".into(), format!("{:?}", sweep.k_stru));
            params.insert("f_min".into(), format!("{:?}", sweep.f_min));
            params.insert("costs".into(), format!("{costs:?}"));
            params.insert("subsets".into(), format!("{:?}", sweep.subsets));
            params.insert("solver".into(), sweep.solver.backend.as_str().into());
            // the stopping rules too, defaults or not: they decide the numbers, so a change
            // of them (or of their defaults) reruns the sweep
            let st = sweep.solver;
            params.insert("solver_max_iter".into(), st.max_iter.to_string());
            for (name, v) in st.tolerances() {
                params.insert(format!("solver_tol_{name}"), format!("{v:?}"));
            }
            params.insert("stiffness".into(), format!("{:?}", sweep.grid));
            StageParams::Sweep(sweep)
        }
    };
    Ok(Params { params, settings })
}

/// The stage's outputs: defaults, renamed where the entry says, each inside the reports
/// folder and none the output of another stage (`taken` collects them).
fn stage_outputs(
    at: &At,
    e: &StageEntry,
    taken: &mut BTreeMap<PathBuf, String>,
) -> Result<BTreeMap<String, PathBuf>> {
    let mut outputs = BTreeMap::new();
    let kind = e.kind();
    for (key, default) in kind.default_outputs() {
        outputs.insert(key.to_string(), PathBuf::from(default));
    }
    for (key, name) in e.outputs() {
        if !outputs.contains_key(key) {
            let keys: Vec<&str> = kind.default_outputs().iter().map(|k| k.0).collect();
            return Err(at.err(
                &format!("outputs.{key}"),
                format!(
                    "stage `{}` has no output `{key}` (its outputs: {})",
                    kind.name(),
                    keys.join(" ")
                ),
            ));
        }
        let name = output_name(name).map_err(|m| at.err(&format!("outputs.{key}"), m))?;
        outputs.insert(key.clone(), name);
    }
    for (key, name) in &outputs {
        let this = format!("{}.{key}", kind.name());
        // one file per name, and no output inside another's place (`a` and `a/b.parquet`)
        if let Some((other_name, other)) = taken
            .iter()
            .find(|(n, _)| *n == name || n.starts_with(name) || name.starts_with(n))
        {
            return Err(at.err(
                &format!("outputs.{key}"),
                if other_name == name {
                    format!("`{}` is also the output {other}", name.display())
                } else {
                    format!("`{}` and the output {other} (`{}`) would need the same place, one as a file and one as a folder", name.display(), other_name.display())
                },
            ));
        }
        taken.insert(name.clone(), this);
    }
    Ok(outputs)
}
