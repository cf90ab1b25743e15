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
//! # group_by = "subject"                      # also a PCA per subject (or object)
//!
//! # [[stage]]                                 # optional: how many synergies, how alike, how stable
//! # name = "synergy-analysis"
//! # threshold_deg = 5.0                       # RMS error a reader accepts (the page's pick of k)
//! # cross_validation = "auto"                 # or "leave-one-trial-out", "leave-one-subject-out", "none"
//! # bootstrap = 1000                          # resamples of trials (0: none)
//! # confidence = 0.95
//! # seed = 1
//! # compare = "DIR"                           # a published synergies.csv to compare with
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
//! # tolerances = { feas = 1e-10, gap_abs = 1e-11, gap_rel = 1e-10, infeas = 1e-8 }  # both backends
//! # max_iter = 100                             # per solve (clarabel's retries: 4×)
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

mod at;
mod commit;
mod config;
mod engine;
mod lock;
mod options;
mod plan;
mod run_lock;
mod shards;
mod sweep_params;
mod synergy_params;

pub use config::{
    AnalysisParams, CrossValidation, ImportParams, PcaParams, Pipeline, Stage, StageKind, StageParams, StiffnessGrid, SweepParams,
    NOMINAL_F_MIN, RESERVED_NAMES, SLURM_DIR,
};
pub use engine::{check, dag, inspect, run, status, RunReport, StageAction, StageReport};
pub use options::{RunOptions, SweepMode};
pub use plan::COMPARE_FILE;
pub use shards::{parse_shard, part_stem, run_shard, PartManifest, ShardReport, SHARDS_DIR};
