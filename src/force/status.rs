//! How a conic solve ended, whichever backend ran it.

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
    /// Spelled out, as reports write it.
    pub fn as_str(self) -> &'static str {
        match self {
            Status::Optimal => "optimal",
            Status::AlmostOptimal => "almost-optimal",
            Status::Infeasible => "infeasible",
            Status::AlmostInfeasible => "almost-infeasible",
            Status::Unbounded => "unbounded",
            Status::AlmostUnbounded => "almost-unbounded",
            Status::MaxIterations => "max-iterations",
            Status::MaxTime => "max-time",
            Status::NumericalError => "numerical-error",
            Status::InsufficientProgress => "insufficient-progress",
            Status::SetupError => "setup-error",
        }
    }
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
    /// The status spelled `s` (as [`Status::as_str`] writes it).
    pub fn parse(s: &str) -> Option<Status> {
        Status::ALL.into_iter().find(|x| x.as_str() == s)
    }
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
