//! The conic core: contact cones, force closure and grasp-force optimization as second-order
//! (and, for the log-det barriers, exponential) cone programs solved with clarabel (SPEC §2,
//! §5, §6). Takes plain matrices; knows nothing of hands or files.

mod cones;
pub mod dense;
mod problem;
mod program;

pub use cones::{cone_margin, log_det, ContactCone};
pub use problem::{
    force_closure, force_closure_many, ForceClosure, ForceProblem, ForceSolution, JointLimits,
    Objective, CERTIFIED_F_MIN, FORCE_CLOSURE_TOL,
};
pub use program::{Affine, ConeProgram, ConeSolution, Solver, Status};
