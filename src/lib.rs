//! handsyn: postural-synergy models of the human hand from data-glove recordings, and
//! grasp-quality reports (Gabiccini & Bicchi; Han, Trinkle & Li; conventions in SPEC).
//!
//! Layout (ARCHITECTURE.md has the layers and the rule at each boundary):
//! - [`force`]: the conic core: contact models and cones, programs, the dense and clarabel
//!   solvers, force closure and grasp-force optimization; imports nothing of the crate;
//! - [`linalg`]: ranks, null spaces, pseudo-inverses;
//! - [`hand`]: the hand model as data (fingers, D-H rows, limits, limbs) and its kinematics;
//! - [`grasp`]: contacts, layouts, G, J, K, F and the internal-force subspaces;
//! - [`sweep`]: synergy subsets and the sweep over them;
//! - [`synergy`]: PCA → the full synergy matrix S̃, and published matrices from CSV;
//! - [`dataset`]: `dataset.toml`, glove profiles, streaming ingest and posture rules;
//! - [`report`]: atomic writing of Parquet tables and files, the plots;
//! - [`stages`]: the `Stage` trait, one implementation per stage, the report tables;
//! - [`pipeline`]: pipeline files and make-style runs, shards and their merge;
//! - [`cluster`]: Slurm submission; [`analyze`]: `handsyn analyze`;
//! - [`synth`]: the generator of the embedded synthetic dataset;
//! - [`quantity`]: the range every number read from a file or flag must lie in.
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
pub mod parquet_column;
pub mod paths;
pub mod pipeline;
pub mod quantity;
pub mod random;
pub mod report;
pub mod stages;
pub mod sweep;
pub mod synergy;
pub mod synth;

pub use error::{Cause, Error, Result};
