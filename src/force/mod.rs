//! The conic core: contact models and their cones, conic programs and the two solvers that run
//! them (clarabel, and handsyn's dense interior-point solver), force closure and grasp-force
//! optimization as second-order (and, for the log-det barriers, exponential) cone programs
//! (SPEC §2, §5, §6). Takes plain matrices in N and N·mm; knows nothing of hands or files, and
//! imports nothing from the rest of the crate.
//!
//! Files, bottom up: `status` (how a solve ended), `contact_model` (FPC, PCWF, SFCE, SFCL),
//! `program` (the builder), `settings` (stopping rules and backend, one set for both),
//! `dense/` and `clarabel` (the backends), `solve` (backend choice and fallback), `cones` (contact cones as program rows), `problem` (force closure and the
//! objectives).

mod backend;
mod clarabel;
mod cones;
mod contact_model;
pub mod dense;
mod problem;
mod program;
mod settings;
mod solve;
mod status;

pub use cones::{check_friction, cone_margin, log_det, ContactCone, FrictionError, MAX_FRICTION};
pub use contact_model::ContactModel;
pub use problem::{
    force_closure, force_closure_many, ForceClosure, ForceProblem, ForceSolution, JointLimits,
    Objective, CERTIFIED_F_MIN, FORCE_CLOSURE_TOL,
};
pub use program::{Affine, ConeProgram, ConeSolution};
pub use backend::Solver;
pub use settings::{SolverSettings, MAX_ITER_RANGE, TOLERANCE_RANGE};
pub use status::Status;
