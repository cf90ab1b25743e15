//! Stages: thin layers between the files of a run and the science. Each implements
//! [`Stage`]: it computes its outputs (report tables, plots, the page) from resolved inputs
//! alone; [`crate::pipeline`] decides when it runs and where its outputs go. No science here.
//!
//! Files: `stage` (the trait and what a stage computes from), one file per stage (`ingest`,
//! `import`, `pca`, `grasps`, `sweep`, `report`), the tables they write and read back
//! (`ingest`'s postures, `pca`'s synergies, `grasps`, `sweep_tables`), the sweep's shared model
//! (`sweep_work`), the page (`page`; `names` for its file stems and labels) and shared column
//! names (`columns`).

pub mod columns;
pub mod grasps;
mod figures;
pub mod forces;
pub mod hand_figures;
pub mod import;
mod names;
pub mod ingest;
pub mod page;
mod page_analysis;
mod page_tables;
pub mod pca;
pub mod quality;
pub mod report;
pub mod stage;
pub mod subset_digest;
pub mod sweep;
pub mod sweep_tables;
pub mod sweep_work;
pub mod synergy_analysis;

pub use columns::joint_column;
pub use stage::{Computed, Stage, StageIo};
