//! handsyn: postural-synergy models of the human hand from data-glove recordings, and
//! grasp-quality reports (Gabiccini & Bicchi; Han, Trinkle & Li; conventions in SPEC).
//!
//! Layout:
//! - [`hand`]: the hand model as data (fingers, D-H rows, limits, limbs);
//! - [`dataset`]: `dataset.toml`, glove profiles, streaming ingest and posture rules;
//! - [`synergy`]: PCA → the full synergy matrix S̃;
//! - [`stages`]: thin layers from core results to report tables;
//! - [`report`]: atomic Parquet writing;
//! - [`pipeline`]: pipeline files and runs;
//! - [`synth`]: the generator of the embedded synthetic dataset.
//!
//! Units everywhere: mm, N, N·mm, rad (SPEC §1).

pub mod analyze;
pub mod cluster;
pub mod dataset;
pub mod error;
pub mod force;
pub mod grasp;
pub mod hand;
pub mod linalg;
pub mod paths;
pub mod pipeline;
pub mod report;
pub mod stages;
pub mod sweep;
pub mod synergy;
pub mod synth;

pub use error::{Error, Result};
