//! The two interior-point backends a conic program can be solved with.

/// Which interior-point solver runs a [`ConeProgram`].
#[derive(
    Debug, Clone, Copy, PartialEq, Eq, Hash, Default, serde::Serialize, serde::Deserialize,
)]
#[serde(rename_all = "kebab-case")]
pub enum Solver {
    /// clarabel (sparse, general; the reference).
    Clarabel,
    /// handsyn's small dense solver ([`super::dense`]) for programs with only non-negative and
    /// second-order cones; programs with other cones, and any it does not end as optimal,
    /// infeasible or unbounded, go to clarabel.
    #[default]
    Dense,
}

impl Solver {
    pub fn as_str(self) -> &'static str {
        match self {
            Solver::Clarabel => "clarabel",
            Solver::Dense => "dense",
        }
    }
}
