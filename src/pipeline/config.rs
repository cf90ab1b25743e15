//! Pipeline files: which dataset, which stages with which parameters and outputs, where
//! reports go; loaded and checked before anything runs.

use std::collections::BTreeMap;
use std::path::{Component, Path, PathBuf};

use serde::Deserialize;

use crate::error::{Error, Result};
use crate::paths::read_toml;
use crate::force::{Solver, SolverSettings};
use crate::grasp::{Cost, Stiffness, NOMINAL_K_SS, NOMINAL_K_STRU};
use crate::paths::join_normalized;
use crate::sweep::SubsetFamily;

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
            StageKind::Report => &["postures", "synergies", "grasps", "subsets", "summary", "forces"],
        }
    }
    /// Outputs this stage reads when an earlier stage writes them (and does without otherwise).
    pub fn wants(self) -> &'static [&'static str] {
        match self {
            StageKind::Report => &["variance", "quality"],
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
    Ingest {
        #[serde(default)]
        outputs: BTreeMap<String, String>,
    },
    Import {
        #[serde(default)]
        outputs: BTreeMap<String, String>,
        dir: Option<PathBuf>,
        tolerance: Option<f64>,
    },
    Pca {
        #[serde(default)]
        outputs: BTreeMap<String, String>,
    },
    Grasps {
        #[serde(default)]
        outputs: BTreeMap<String, String>,
        k_stru: Option<f64>,
        k_ss: Option<f64>,
    },
    Sweep {
        #[serde(default)]
        outputs: BTreeMap<String, String>,
        k_stru: Option<OneOrMany>,
        k_ss: Option<OneOrMany>,
        f_min: Option<f64>,
        costs: Option<Vec<String>>,
        subsets: Option<Vec<SubsetFamily>>,
        solver: Option<Solver>,
        tolerances: Option<Tolerances>,
        // signed, so that a negative count is our message at its field, not serde's
        max_iter: Option<i64>,
        stiffness: Option<StiffnessGrid>,
    },
    Report {
        #[serde(default)]
        outputs: BTreeMap<String, String>,
    },
}

impl StageEntry {
    fn kind(&self) -> StageKind {
        match self {
            StageEntry::Ingest { .. } => StageKind::Ingest,
            StageEntry::Import { .. } => StageKind::Import,
            StageEntry::Pca { .. } => StageKind::Pca,
            StageEntry::Grasps { .. } => StageKind::Grasps,
            StageEntry::Sweep { .. } => StageKind::Sweep,
            StageEntry::Report { .. } => StageKind::Report,
        }
    }
    fn outputs(&self) -> &BTreeMap<String, String> {
        match self {
            StageEntry::Ingest { outputs }
            | StageEntry::Import { outputs, .. }
            | StageEntry::Pca { outputs }
            | StageEntry::Grasps { outputs, .. }
            | StageEntry::Sweep { outputs, .. }
            | StageEntry::Report { outputs } => outputs,
        }
    }
}

/// A stage's typed parameters, one variant per stage kind.
#[derive(Debug, Clone, PartialEq)]
pub enum StageParams {
    Ingest,
    Import(ImportParams),
    Pca,
    /// The one stiffness point of `grasps.parquet`.
    Grasps(Stiffness),
    Sweep(SweepParams),
    Report,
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

/// The sweep's `tolerances = { … }`: any stopping tolerance of [`SolverSettings`], the rest
/// at their defaults.
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
struct Tolerances {
    feas: Option<f64>,
    gap_abs: Option<f64>,
    gap_rel: Option<f64>,
    infeas: Option<f64>,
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
    /// Backend and stopping rules of every solve (both backends under the same tolerances).
    pub solver: SolverSettings,
    pub grid: StiffnessGrid,
}

impl SweepParams {
    /// The stiffness points, in run order (each value checked at load).
    pub fn points(&self) -> Vec<Stiffness> {
        let pairs: Vec<(f64, f64)> = match self.grid {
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
        };
        pairs
            .into_iter()
            .filter_map(|(k_ss, k_stru)| Stiffness::new(k_stru, k_ss).ok())
            .collect()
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

/// Where in the pipeline file a stage entry is: for error messages and range checks.
struct At<'a> {
    path: &'a Path,
    i: usize,
    kind: StageKind,
}

impl At<'_> {
    fn field(&self, f: &str) -> String {
        format!("stage[{}].{f}", self.i)
    }
    fn err(&self, f: &str, message: impl Into<crate::Cause>) -> Error {
        Error::config(self.path, self.field(f), message)
    }
    /// At least one value, each finite and > 0.
    fn positive(&self, k: &str, vs: &[f64]) -> Result<()> {
        if vs.is_empty() {
            return Err(self.err(k, "needs at least one value"));
        }
        match vs.iter().find(|v| !(**v > 0.0 && v.is_finite())) {
            Some(v) => Err(self.err(k, format!("must be > 0, got {v}"))),
            None => Ok(()),
        }
    }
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
            let at = At { path, i, kind };
            if stages.iter().any(|s| s.kind == kind) {
                return Err(at.err("name", format!("stage `{}` is listed twice", kind.name())));
            }
            let upstream = upstream_of(&at, &stages)?;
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
fn upstream_of(at: &At, stages: &[Stage]) -> Result<Vec<StageKind>> {
    let kind = at.kind;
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
        StageEntry::Ingest { .. } => StageParams::Ingest,
        StageEntry::Pca { .. } => StageParams::Pca,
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
        StageEntry::Sweep { .. } => {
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

/// The sweep's parameters: stiffness grid, f_min, costs (each once), subset families.
fn sweep_params(at: &At, e: &StageEntry) -> Result<SweepParams> {
    let StageEntry::Sweep {
        k_stru,
        k_ss,
        f_min,
        costs: cost_names,
        subsets,
        solver,
        tolerances,
        max_iter,
        stiffness,
        ..
    } = e
    else {
        return Err(at.err("name", "not a sweep stage"));
    };
    let k_ss = k_ss
        .as_ref()
        .map(OneOrMany::values)
        .unwrap_or(vec![NOMINAL_K_SS]);
    let k_stru = k_stru
        .as_ref()
        .map(OneOrMany::values)
        .unwrap_or(vec![NOMINAL_K_STRU]);
    at.positive("k_ss", &k_ss)?;
    at.positive("k_stru", &k_stru)?;
    for (name, values, unit) in [("k_ss", &k_ss, "N·mm/rad"), ("k_stru", &k_stru, "N/mm")] {
        for &v in values.iter() {
            Stiffness::check(name, v, unit).map_err(|e| at.err(name, crate::Cause::value(e)))?;
        }
    }
    let f_min = f_min.unwrap_or(NOMINAL_F_MIN);
    at.positive("f_min", &[f_min])?;
    let mut costs = Vec::new();
    for (k, c) in cost_names
        .clone()
        .unwrap_or_else(|| Cost::ALL.iter().map(|c| c.as_str().to_string()).collect())
        .iter()
        .enumerate()
    {
        match Cost::ALL.into_iter().find(|x| x.as_str() == c) {
            Some(x) if !costs.contains(&x) => costs.push(x),
            Some(_) => return Err(at.err(&format!("costs[{k}]"), format!("`{c}` is listed twice"))),
            None => {
                return Err(at.err(
                    &format!("costs[{k}]"),
                    format!("unknown cost `{c}` (costs: psi_f psi_tau psi_eta)"),
                ))
            }
        }
    }
    let subsets = subsets.clone().unwrap_or(vec![SubsetFamily::All]);
    if subsets.is_empty() {
        return Err(at.err("subsets", "needs at least one family"));
    }
    Ok(SweepParams {
        k_ss,
        k_stru,
        f_min,
        costs,
        subsets,
        solver: solver_settings(at, *solver, tolerances.as_ref(), *max_iter)?,
        grid: stiffness.unwrap_or_default(),
    })
}

/// The sweep's backend and stopping rules: the defaults, with what the entry sets, each checked.
fn solver_settings(
    at: &At,
    backend: Option<Solver>,
    tolerances: Option<&Tolerances>,
    max_iter: Option<i64>,
) -> Result<SolverSettings> {
    let mut st = SolverSettings::with_backend(backend.unwrap_or_default());
    if let Some(t) = tolerances {
        for (slot, v) in [
            (&mut st.tol_feas, t.feas),
            (&mut st.tol_gap_abs, t.gap_abs),
            (&mut st.tol_gap_rel, t.gap_rel),
            (&mut st.tol_infeas, t.infeas),
        ] {
            if let Some(v) = v {
                *slot = v;
            }
        }
    }
    if let Some(n) = max_iter {
        let (lo, hi) = crate::force::MAX_ITER_RANGE;
        st.max_iter = u32::try_from(n)
            .ok()
            .filter(|k| (lo..=hi).contains(k))
            .ok_or_else(|| at.err("max_iter", format!("{n} is not an iteration count in [{lo}, {hi}]")))?;
    }
    match st.check() {
        None => Ok(st),
        Some(("max_iter", why)) => Err(at.err("max_iter", why)),
        Some((name, why)) => Err(at.err(&format!("tolerances.{name}"), why)),
    }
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
