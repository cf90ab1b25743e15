//! Solving a [`ConeProgram`]: the choice of backend, the dense solver's fast path (programs of
//! one shape in lockstep) and the fallback to clarabel for what it does not settle cleanly.

use super::dense::{self, Block, DenseProgram, DenseSolution, DenseWorkspace};
use super::settings::SolverSettings;
use super::program::{ConeProgram, ConeSolution, Kind};
use super::backend::Solver;
use super::status::Status;

thread_local! {
    // dense programs, workspace and solutions per thread, reused from solve to solve
    static DENSE: std::cell::RefCell<(Vec<DenseProgram>, DenseWorkspace, Vec<DenseSolution>)> = Default::default();
}

impl ConeProgram {
    /// Solves with `settings`' backend and stopping rules: the dense solver, and clarabel for
    /// what it hands over, under the same tolerances; or clarabel alone (retried with other
    /// internal settings where the first attempt fails: see `solve_clarabel`).
    pub fn solve_with(&self, settings: &SolverSettings) -> ConeSolution {
        ConeProgram::solve_many(std::slice::from_ref(self), settings)
            .pop()
            .expect("one solution per program")
    }

    /// Solves every program, each answer exactly what [`Self::solve_with`] gives for it alone;
    /// the dense solver runs programs of the same shape in lockstep ([`dense::solve_many`]).
    pub fn solve_many(progs: &[ConeProgram], settings: &SolverSettings) -> Vec<ConeSolution> {
        let dense: Vec<usize> = match settings.backend {
            Solver::Dense => (0..progs.len()).filter(|&i| progs[i].dense_ok()).collect(),
            Solver::Clarabel => Vec::new(),
        };
        let mut out: Vec<Option<ConeSolution>> = vec![None; progs.len()];
        if !dense.is_empty() {
            DENSE.with(|cell| {
                let (dps, ws, sols) = &mut *cell.borrow_mut();
                dps.resize_with(dense.len().max(dps.len()), Default::default);
                sols.resize_with(dense.len().max(sols.len()), Default::default);
                for (d, &i) in dps.iter_mut().zip(&dense) {
                    progs[i].to_dense(d);
                }
                let refs: Vec<&DenseProgram> = dps[..dense.len()].iter().collect();
                dense::solve_many(&refs, ws, settings, &mut sols[..dense.len()]);
                for (sol, &i) in sols.iter().zip(&dense) {
                    let status = sol.status.unwrap_or(Status::NumericalError);
                    // the fast path answers the well-posed programs of the sweep; anything it
                    // cannot settle cleanly (rank-deficient data, stalls) is handed to the
                    // reference solver
                    if matches!(
                        status,
                        Status::Optimal | Status::Infeasible | Status::Unbounded
                    ) {
                        out[i] = Some(progs[i].dense_solution(status, sol));
                    }
                }
            });
        }
        out.into_iter()
            .enumerate()
            .map(|(i, s)| s.unwrap_or_else(|| progs[i].solve_clarabel(settings)))
            .collect()
    }

    /// Whether the dense solver takes the program: at least one variable (its factorisation
    /// has no zero-width case), non-negative and second-order cones only.
    fn dense_ok(&self) -> bool {
        self.n > 0
            && self
                .cones
                .iter()
                .all(|(k, _)| matches!(k, Kind::Nonneg | Kind::Soc))
    }

    /// The program in the dense solver's form, into `prog` (its buffers reused).
    fn to_dense(&self, prog: &mut DenseProgram) {
        prog.reset(self.n);
        prog.c.copy_from_slice(&self.q);
        let mut r = 0;
        for &(k, d) in &self.cones {
            for i in r..r + d {
                let (coeffs, constant) = self.row(i);
                prog.push_row(coeffs, constant);
            }
            r += d;
            prog.close_block(if k == Kind::Soc {
                Block::Soc(d)
            } else {
                Block::Nonneg(d)
            });
        }
    }

    fn dense_solution(&self, status: Status, sol: &DenseSolution) -> ConeSolution {
        let objective = if status.solved() {
            self.q.iter().zip(&sol.x).map(|(a, b)| a * b).sum()
        } else {
            f64::NAN
        };
        ConeSolution {
            status,
            x: sol.x.clone(),
            z: sol.z.clone(),
            objective,
            iterations: sol.iterations,
            backend: Solver::Dense,
        }
    }
}
