//! Postural synergies: PCA of joint-angle postures gives the full synergy matrix S̃ (SPEC §4),
//! or a published one is read from a file.

mod import;
mod pca;

pub use import::{read_posture_csv, read_synergies_csv, ORTHONORMALITY_TOL};
pub use pca::{pca, Pca};
