//! Postural synergies: PCA of joint-angle postures gives the full synergy matrix S̃ (SPEC §4),
//! or a published one is read from a file; and the analyses motor-control studies report of
//! them: reconstruction error per number of synergies, similarity between sets of synergies,
//! bootstrap confidence intervals.

mod bootstrap;
mod import;
mod pca;
mod reconstruction;
mod similarity;

pub use bootstrap::{bootstrap, quantile, BootstrapIntervals, Interval};
pub use import::{read_posture_csv, read_synergies_csv, ORTHONORMALITY_TOL};
pub use pca::{pca, Pca, Scatter, DEGENERATE_VARIANCE};
pub use reconstruction::{cross_validated, enough_synergies, in_sample, ErrorSums, ReconstructionError};
pub use similarity::{best_assignment, matched_cosines, principal_angles};
