//! Stages: thin layers that turn core results into report tables. No science here.
//!
//! Each stage is a pure function of its inputs; [`crate::pipeline`] decides where tables go.

pub mod grasps;
pub mod ingest;
pub mod pca;
pub mod report;
pub mod sweep;

/// Column name of a joint angle in reports: `<joint>_rad`.
pub fn joint_column(joint: &str) -> String {
    format!("{joint}_rad")
}
