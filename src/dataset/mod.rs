//! Datasets: `dataset.toml`, glove profiles, and the streaming ingest of CSV recordings into
//! per-trial postures (SPEC §1 units: every posture leaves here in rad, in the hand's joint order).

mod check;
mod config;
mod ingest;
mod layouts;
mod posture;
mod profile;
mod recording;
mod trials;

pub use check::{check, Channel, CheckReport, Finding, Location, Severity, PLAUSIBLE_JOINT_RAD};
pub use recording::SPIKE_JUMP_RAD;
pub use config::{Dataset, DatasetFiles, KeyColumns, PostureRule};
pub use ingest::ingest;
pub use trials::{Ingested, LimitWarning, ObjectMean, Samples, Trial};
pub use layouts::{LayoutSpec, Layouts};
pub use posture::{resample, window_mean};
pub use profile::{AngleUnit, GloveZero, JointMap, OnLimit, Profile, Term};
