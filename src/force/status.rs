//! How a conic solve ended, whichever backend ran it. (How reports spell a status is the
//! reports' business: `stages::columns::status`.)

/// Outcome of a conic solve, as the solver reports it.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, serde::Serialize, serde::Deserialize)]
pub enum Status {
    Optimal,
    AlmostOptimal,
    Infeasible,
    AlmostInfeasible,
    Unbounded,
    AlmostUnbounded,
    MaxIterations,
    MaxTime,
    NumericalError,
    InsufficientProgress,
    /// The solver refused the problem data (should not happen; recorded, never a panic).
    SetupError,
}

impl Status {
    /// Every status, in declaration order.
    pub const ALL: [Status; 11] = [
        Status::Optimal,
        Status::AlmostOptimal,
        Status::Infeasible,
        Status::AlmostInfeasible,
        Status::Unbounded,
        Status::AlmostUnbounded,
        Status::MaxIterations,
        Status::MaxTime,
        Status::NumericalError,
        Status::InsufficientProgress,
        Status::SetupError,
    ];
    /// Whether the solver gave neither an answer nor a certificate (it ran out of iterations
    /// or time, lost accuracy, or refused the data): a failure to count and show.
    pub fn failed(self) -> bool {
        matches!(
            self,
            Status::MaxIterations
                | Status::MaxTime
                | Status::NumericalError
                | Status::InsufficientProgress
                | Status::SetupError
        )
    }
    /// Whether the solution vector is a usable optimum.
    pub fn solved(self) -> bool {
        matches!(self, Status::Optimal | Status::AlmostOptimal)
    }
}
