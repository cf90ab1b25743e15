//! How far a conic solve goes and which backend runs it: one set of stopping rules, read by the
//! dense solver and by clarabel alike, so an answer means the same whichever backend gave it.

use super::backend::Solver;

/// Stopping rules and backend of every conic solve (clarabel's meaning for each tolerance).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SolverSettings {
    /// Which interior-point solver runs the programs; with [`Solver::Dense`], what the dense
    /// solver does not end cleanly goes to clarabel under these same rules.
    pub backend: Solver,
    /// Interior-point iterations allowed per solve (clarabel's retries get four times as many).
    pub max_iter: u32,
    /// Primal and dual residuals, relative to max(1, ‖h‖) and max(1, ‖c‖).
    pub tol_feas: f64,
    /// |pcost − dcost| ≤ tol_gap_abs, or ≤ tol_gap_rel · min(|pcost|, |dcost|).
    pub tol_gap_abs: f64,
    pub tol_gap_rel: f64,
    /// Certificate tolerance for infeasibility and unboundedness (absolute and relative).
    pub tol_infeas: f64,
}

/// The range every tolerance must lie in: above it an "optimal" answer would mean little,
/// below it no double-precision solve could meet it.
pub const TOLERANCE_RANGE: (f64, f64) = (1e-15, 1e-3);
/// The range of `max_iter`.
pub const MAX_ITER_RANGE: (u32, u32) = (1, 10_000);

impl Default for SolverSettings {
    fn default() -> Self {
        // tighter than clarabel's own defaults (1e-8): force-closure margins are often ~1e-3,
        // where an absolute 1e-8 would be a relative 1e-5; the last interior-point steps are
        // cheap
        SolverSettings {
            backend: Solver::Dense,
            max_iter: 100,
            tol_feas: 1e-10,
            tol_gap_abs: 1e-11,
            tol_gap_rel: 1e-10,
            tol_infeas: 1e-8,
        }
    }
}

impl SolverSettings {
    /// The default stopping rules with the dense backend (clarabel for what it hands over).
    pub fn dense() -> Self {
        SolverSettings::default()
    }

    /// The default stopping rules with clarabel as the backend.
    pub fn clarabel() -> Self {
        SolverSettings {
            backend: Solver::Clarabel,
            ..SolverSettings::default()
        }
    }

    /// The default stopping rules with this backend.
    pub fn with_backend(backend: Solver) -> Self {
        SolverSettings {
            backend,
            ..SolverSettings::default()
        }
    }

    /// The tolerances by name, in a fixed order (for checks and fingerprints).
    pub fn tolerances(&self) -> [(&'static str, f64); 4] {
        [
            ("feas", self.tol_feas),
            ("gap_abs", self.tol_gap_abs),
            ("gap_rel", self.tol_gap_rel),
            ("infeas", self.tol_infeas),
        ]
    }

    /// The first setting out of range, as (name, what is wrong); `None` when all are fine.
    pub fn check(&self) -> Option<(&'static str, String)> {
        let (lo, hi) = TOLERANCE_RANGE;
        for (name, v) in self.tolerances() {
            if !(v.is_finite() && (lo..=hi).contains(&v)) {
                return Some((name, format!("{v:e} is not a tolerance in [{lo:e}, {hi:e}]")));
            }
        }
        let (lo, hi) = MAX_ITER_RANGE;
        if !(lo..=hi).contains(&self.max_iter) {
            return Some((
                "max_iter",
                format!("{} is not an iteration count in [{lo}, {hi}]", self.max_iter),
            ));
        }
        None
    }
}
