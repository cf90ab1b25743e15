//! Postural synergies: PCA of joint-angle postures gives the full synergy matrix S̃ (SPEC §4).

mod pca;

pub use pca::{pca, Pca};
