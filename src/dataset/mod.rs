//! Datasets: `dataset.toml`, glove profiles, and the streaming ingest of recordings (CSV,
//! Parquet, MAT-files) into
//! per-trial postures (SPEC §1 units: every posture leaves here in rad, in the hand's joint order).

mod calibration;
mod check;
mod config;
mod csv_file;
mod ingest;
mod layouts;
mod mat;
mod mat_rows;
mod parquet_rows;
mod posture;
mod profile;
mod recording;
mod rows;
mod trials;

pub use check::{check, Channel, CheckReport, Finding, Location, Severity, PLAUSIBLE_JOINT_RAD};
pub use recording::SPIKE_JUMP_RAD;
pub use calibration::Calibration;
pub use config::{Dataset, DatasetFiles, KeyColumns, MatLabel, MatLayout, PostureRule, RecordingFormat};
pub use mat::{read_mat, MatContents, MatError, MatVariable};
pub use ingest::ingest;
pub use trials::{Ingested, LimitWarning, ObjectMean, Samples, Trial};
pub use layouts::{LayoutSpec, Layouts};
pub use posture::{resample, window_mean};
pub use profile::{AngleUnit, GloveZero, JointMap, OnLimit, Profile, Term};
