//! The clarabel backend: a [`ConeProgram`] handed to clarabel (sparse, general; the reference
//! solver, and the one that settles what the dense solver does not end cleanly).

use clarabel::algebra::CscMatrix;
use clarabel::solver::{DefaultSettings, DefaultSolver, IPSolver, SolverStatus, SupportedConeT};

use super::backend::Solver;
use super::program::{ConeProgram, ConeSolution, Kind};
use super::settings::SolverSettings;
use super::status::Status;

impl From<SolverStatus> for Status {
    fn from(s: SolverStatus) -> Status {
        match s {
            SolverStatus::Solved => Status::Optimal,
            SolverStatus::AlmostSolved => Status::AlmostOptimal,
            SolverStatus::PrimalInfeasible => Status::Infeasible,
            SolverStatus::AlmostPrimalInfeasible => Status::AlmostInfeasible,
            SolverStatus::DualInfeasible => Status::Unbounded,
            SolverStatus::AlmostDualInfeasible => Status::AlmostUnbounded,
            SolverStatus::MaxIterations => Status::MaxIterations,
            SolverStatus::MaxTime => Status::MaxTime,
            SolverStatus::NumericalError => Status::NumericalError,
            _ => Status::InsufficientProgress,
        }
    }
}


impl ConeProgram {
    pub(super) fn solve_clarabel(&self, settings: &SolverSettings) -> ConeSolution {
        let m = self.n_rows();
        // clarabel: A x + s = b, s ∈ K; our rows are s = aᵀx + c, so A = −a, b = c
        let mut colptr = Vec::with_capacity(self.n + 1);
        let mut rowval = Vec::new();
        let mut nzval = Vec::new();
        colptr.push(0);
        for j in 0..self.n {
            for i in 0..m {
                let v = self.coeffs[i * self.n + j];
                if v != 0.0 {
                    rowval.push(i);
                    nzval.push(-v);
                }
            }
            colptr.push(rowval.len());
        }
        let a = CscMatrix::new(m, self.n, colptr, rowval, nzval);
        let b: Vec<f64> = self.constants.clone();
        let p = CscMatrix::<f64>::zeros((self.n, self.n));
        let cones: Vec<SupportedConeT<f64>> = self
            .cones
            .iter()
            .map(|&(k, d)| match k {
                Kind::Zero => SupportedConeT::ZeroConeT(d),
                Kind::Nonneg => SupportedConeT::NonnegativeConeT(d),
                Kind::Soc => SupportedConeT::SecondOrderConeT(d),
                Kind::Exp => SupportedConeT::ExponentialConeT(),
            })
            .collect();
        let mut answer = self.run_clarabel(&p, &a, &b, &cones, first_try(settings));
        // clarabel lost its way (numerical error, stall, iteration limit) or met only its
        // reduced tolerances ("almost"): the same program again without equilibration, then
        // with stronger regularisation — each a different route to the same answer, tried only
        // where the first did not meet the tolerances, and kept only where it does better
        for retry in [retry_unequilibrated(settings), retry_regularised(settings)] {
            if settled(answer.status) == 2 {
                break;
            }
            let again = self.run_clarabel(&p, &a, &b, &cones, retry);
            if settled(again.status) > settled(answer.status) {
                answer = ConeSolution { iterations: answer.iterations + again.iterations, ..again };
            }
        }
        answer
    }

    fn run_clarabel(
        &self,
        p: &CscMatrix<f64>,
        a: &CscMatrix<f64>,
        b: &[f64],
        cones: &[SupportedConeT<f64>],
        settings: DefaultSettings<f64>,
    ) -> ConeSolution {
        let m = b.len();
        match DefaultSolver::new(p, &self.q, a, b, cones, settings) {
            Ok(mut solver) => {
                solver.solve();
                let s = &solver.solution;
                ConeSolution {
                    status: s.status.into(),
                    x: s.x.clone(),
                    z: s.z.clone(),
                    objective: s.obj_val,
                    iterations: s.iterations,
                    backend: Solver::Clarabel,
                }
            }
            Err(_) => ConeSolution {
                status: Status::SetupError,
                x: vec![f64::NAN; self.n],
                z: vec![f64::NAN; m],
                objective: f64::NAN,
                iterations: 0,
                backend: Solver::Clarabel,
            },
        }
    }
}

/// How well a solve ended: 2 within the tolerances (an optimum or a certificate), 1 within
/// clarabel's reduced tolerances only, 0 neither.
fn settled(status: Status) -> u8 {
    match status {
        Status::Optimal | Status::Infeasible | Status::Unbounded => 2,
        Status::AlmostOptimal | Status::AlmostInfeasible | Status::AlmostUnbounded => 1,
        _ => 0,
    }
}

/// clarabel's defaults, quiet, with the shared stopping rules.
fn first_try(st: &SolverSettings) -> DefaultSettings<f64> {
    DefaultSettings {
        verbose: false,
        max_iter: st.max_iter,
        tol_feas: st.tol_feas,
        tol_gap_abs: st.tol_gap_abs,
        tol_gap_rel: st.tol_gap_rel,
        tol_infeas_abs: st.tol_infeas,
        tol_infeas_rel: st.tol_infeas,
        ..DefaultSettings::default()
    }
}

/// The first try without equilibration (the scaling that can itself go wrong on badly
/// scaled rows), and four times the iterations.
fn retry_unequilibrated(st: &SolverSettings) -> DefaultSettings<f64> {
    DefaultSettings {
        equilibrate_enable: false,
        max_iter: st.max_iter.saturating_mul(4),
        ..first_try(st)
    }
}

/// The first try with a hundred times the static regularisation and four times the
/// iterations.
fn retry_regularised(st: &SolverSettings) -> DefaultSettings<f64> {
    DefaultSettings {
        static_regularization_constant: 1e-6,
        max_iter: st.max_iter.saturating_mul(4),
        ..first_try(st)
    }
}
