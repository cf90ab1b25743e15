//! The hand model as data: fingers, joints in chain order, D-H rows, limits and limb names,
//! and its kinematics.
//!
//! A hand is a TOML file (see `datasets/hands/paradigmatic.toml`); another hand is another
//! file, never code. [`Hand`] is immutable once loaded and shared by every stage; a
//! [`HandPose`] holds what one posture gives.

mod kinematics;
mod model;

pub use kinematics::{flat_posture, HandPose, LimbPose};
pub use model::{DhJoint, Finger, Hand};
