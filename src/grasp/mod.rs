//! Grasps: contacts and their frames, layouts per object, and the grasp matrices with the
//! internal-force subspaces (SPEC §2–§4, §8). Pure science: no I/O.
//! [`optimal_grasp_force`] joins them with the conic core of [`crate::force`].

mod contact;
mod layout;
mod matrices;
mod optimal;
mod stiffness;

pub use contact::{contact_frame, contact_wrench, frame_with_tangent, Contact, ContactModel};
pub use layout::{
    place, CenterKind, CenterRule, ContactKind, ContactRule, Layout, LayoutError, PlacedGrasp,
    COINCIDENT_MM, DEFAULT_MU, DEFAULT_MU_TORSION,
};
pub use matrices::{
    grasp_matrix, hand_jacobian, DerivedMotions, GraspMatrices, GraspMatricesError,
    SynergySubspace,
};
pub use stiffness::{Stiffness, StiffnessError, NOMINAL_K_SS, NOMINAL_K_STRU, STIFFNESS_RANGE};
pub use optimal::{optimal_cost, optimal_costs, optimal_costs_of, optimal_grasp_force, Cost, SynergyOptimum};
