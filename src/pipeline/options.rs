//! How one run is asked for: dataset and reports overrides, forced stages, dry run, waiting,
//! and how the sweep is treated (computed, left for shards, merged from them).

use std::path::PathBuf;

use super::config::StageKind;

/// Options of one run.
#[derive(Debug, Clone, Default)]
pub struct RunOptions {
    /// Run on this dataset folder instead of the pipeline's.
    pub dataset: Option<PathBuf>,
    /// Write reports under this folder instead of the pipeline's.
    pub reports: Option<PathBuf>,
    /// Rerun these stages even when up to date (`Some(empty)`: every stage).
    pub force: Option<Vec<StageKind>>,
    /// Say what would run; run and write nothing.
    pub dry_run: bool,
    /// When another run holds the dataset, wait for it instead of stopping.
    pub wait: bool,
    /// Called (with the reports folder) just before a run or shard starts to wait for the run
    /// lock, so that the wait is never silent.
    pub on_wait: Option<fn(&std::path::Path)>,
    /// Folder with `synergies.csv` and `mean_posture.csv` for the `import` stage (overrides
    /// the stage's `dir`).
    pub synergies: Option<PathBuf>,
    /// How the sweep stage is run: computed here, not at all (prepare a cluster run), or
    /// merged from the parts of a sharded sweep.
    pub sweep: SweepMode,
}

/// How a run treats the sweep stage (a cluster run splits it into shards, [`run_shard`]).
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub enum SweepMode {
    /// Compute the sweep in this process.
    #[default]
    Compute,
    /// Run only the stages before the sweep (before its shards are submitted).
    Prepare,
    /// Take the sweep's results from the parts in `shards/`, refusing missing, duplicated or
    /// inconsistent ones.
    Merge,
}
