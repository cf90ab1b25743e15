//! A small conic-program builder over clarabel: affine expressions in the variables, grouped
//! into zero, non-negative, second-order and exponential cones.

use clarabel::algebra::CscMatrix;
use clarabel::solver::{DefaultSettings, DefaultSolver, IPSolver, SolverStatus, SupportedConeT};

use super::dense::{self, Block, DenseProgram, DenseSettings, DenseSolution, DenseWorkspace};

/// An affine expression `aᵀ x + c` over the program's variables (dense; problems are small).
#[derive(Debug, Clone, PartialEq)]
pub struct Affine {
    pub coeffs: Vec<f64>,
    pub constant: f64,
}

impl Affine {
    pub fn zero(n: usize) -> Affine {
        Affine {
            coeffs: vec![0.0; n],
            constant: 0.0,
        }
    }
    pub fn constant(n: usize, c: f64) -> Affine {
        Affine {
            coeffs: vec![0.0; n],
            constant: c,
        }
    }
    /// The variable x_i.
    pub fn var(n: usize, i: usize) -> Affine {
        let mut a = Affine::zero(n);
        a.coeffs[i] = 1.0;
        a
    }
    /// self + k · other.
    pub fn plus(mut self, k: f64, other: &Affine) -> Affine {
        self.coeffs
            .iter_mut()
            .zip(&other.coeffs)
            .for_each(|(a, b)| *a += k * b);
        self.constant += k * other.constant;
        self
    }
    pub fn scaled(mut self, k: f64) -> Affine {
        self.coeffs.iter_mut().for_each(|a| *a *= k);
        self.constant *= k;
        self
    }
    pub fn eval(&self, x: &[f64]) -> f64 {
        self.constant + self.coeffs.iter().zip(x).map(|(a, b)| a * b).sum::<f64>()
    }
}

#[derive(Debug, Clone, Copy, PartialEq)]
enum Kind {
    Zero,
    Nonneg,
    Soc,
    Exp,
}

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
    /// Whether the solution vector is a usable optimum.
    pub fn solved(self) -> bool {
        matches!(self, Status::Optimal | Status::AlmostOptimal)
    }
}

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

/// Result of [`ConeProgram::solve`].
#[derive(Debug, Clone)]
pub struct ConeSolution {
    pub status: Status,
    /// Primal solution x.
    pub x: Vec<f64>,
    /// Dual variables z, one per cone row, in the order the rows were added.
    pub z: Vec<f64>,
    /// Primal objective qᵀx.
    pub objective: f64,
    pub iterations: u32,
}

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

thread_local! {
    // dense programs, workspace and solutions per thread, reused from solve to solve
    static DENSE: std::cell::RefCell<(Vec<DenseProgram>, DenseWorkspace, Vec<DenseSolution>)> = Default::default();
}

/// min qᵀx subject to affine rows lying in cones.
#[derive(Debug, Clone)]
pub struct ConeProgram {
    n: usize,
    pub q: Vec<f64>,
    rows: Vec<Affine>,
    cones: Vec<(Kind, usize)>,
}

impl ConeProgram {
    pub fn new(n_vars: usize) -> ConeProgram {
        ConeProgram {
            n: n_vars,
            q: vec![0.0; n_vars],
            rows: Vec::new(),
            cones: Vec::new(),
        }
    }
    pub fn n_vars(&self) -> usize {
        self.n
    }
    fn push(&mut self, kind: Kind, rows: Vec<Affine>) {
        debug_assert!(rows.iter().all(|r| r.coeffs.len() == self.n));
        if rows.is_empty() {
            return;
        }
        // merge consecutive zero / non-negative blocks
        if let Some(last) = self.cones.last_mut() {
            if last.0 == kind && matches!(kind, Kind::Zero | Kind::Nonneg) {
                last.1 += rows.len();
                self.rows.extend(rows);
                return;
            }
        }
        self.cones.push((kind, rows.len()));
        self.rows.extend(rows);
    }
    /// Each row = 0.
    pub fn equal_zero(&mut self, rows: Vec<Affine>) {
        self.push(Kind::Zero, rows);
    }
    /// Each row ≥ 0.
    pub fn nonneg(&mut self, rows: Vec<Affine>) {
        self.push(Kind::Nonneg, rows);
    }
    /// ‖(rows[1..])‖ ≤ rows[0].
    pub fn soc(&mut self, rows: Vec<Affine>) {
        assert!(rows.len() >= 2);
        self.push(Kind::Soc, rows);
    }
    /// (a, b, c) in the exponential cone: b·exp(a/b) ≤ c, b > 0.
    pub fn exp(&mut self, a: Affine, b: Affine, c: Affine) {
        self.push(Kind::Exp, vec![a, b, c]);
    }

    /// Σ_r z_r a_r over the rows r in `rows` (a_r the coefficients of row r): with a solve's dual
    /// z, the combination a Farkas certificate must make vanish.
    pub fn dual_combination(&self, z: &[f64], rows: std::ops::Range<usize>) -> Vec<f64> {
        let mut v = vec![0.0; self.n];
        for r in rows {
            for (vj, a) in v.iter_mut().zip(&self.rows[r].coeffs) {
                *vj += z[r] * a;
            }
        }
        v
    }

    /// Solves with clarabel (silent, default tolerances). Never panics on the problem's account.
    pub fn solve(&self) -> ConeSolution {
        self.solve_with(Solver::Clarabel)
    }

    /// Solves with the chosen solver (default tolerances of clarabel for both).
    pub fn solve_with(&self, solver: Solver) -> ConeSolution {
        ConeProgram::solve_many(std::slice::from_ref(self), solver)
            .pop()
            .expect("one solution per program")
    }

    /// Solves every program, each answer exactly what [`Self::solve_with`] gives for it alone;
    /// the dense solver runs programs of the same shape in lockstep ([`dense::solve_many`]).
    pub fn solve_many(progs: &[ConeProgram], solver: Solver) -> Vec<ConeSolution> {
        let dense: Vec<usize> = match solver {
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
                dense::solve_many(
                    &refs,
                    ws,
                    &DenseSettings::default(),
                    &mut sols[..dense.len()],
                );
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
            .map(|(i, s)| s.unwrap_or_else(|| progs[i].solve_clarabel()))
            .collect()
    }

    /// Whether the dense solver takes the program (non-negative and second-order cones only).
    fn dense_ok(&self) -> bool {
        self.cones
            .iter()
            .all(|(k, _)| matches!(k, Kind::Nonneg | Kind::Soc))
    }

    /// The program in the dense solver's form, into `prog` (its buffers reused).
    fn to_dense(&self, prog: &mut DenseProgram) {
        prog.reset(self.n);
        prog.c.copy_from_slice(&self.q);
        let mut r = 0;
        for &(k, d) in &self.cones {
            for row in &self.rows[r..r + d] {
                prog.push_row(&row.coeffs, row.constant);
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
        }
    }

    fn solve_clarabel(&self) -> ConeSolution {
        let m = self.rows.len();
        // clarabel: A x + s = b, s ∈ K; our rows are s = aᵀx + c, so A = −a, b = c
        let mut colptr = Vec::with_capacity(self.n + 1);
        let mut rowval = Vec::new();
        let mut nzval = Vec::new();
        colptr.push(0);
        for j in 0..self.n {
            for (i, r) in self.rows.iter().enumerate() {
                let v = r.coeffs[j];
                if v != 0.0 {
                    rowval.push(i);
                    nzval.push(-v);
                }
            }
            colptr.push(rowval.len());
        }
        let a = CscMatrix::new(m, self.n, colptr, rowval, nzval);
        let b: Vec<f64> = self.rows.iter().map(|r| r.constant).collect();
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
        let settings = DefaultSettings {
            verbose: false,
            ..DefaultSettings::default()
        };
        match DefaultSolver::new(&p, &self.q, &a, &b, &cones, settings) {
            Ok(mut solver) => {
                solver.solve();
                let s = &solver.solution;
                ConeSolution {
                    status: s.status.into(),
                    x: s.x.clone(),
                    z: s.z.clone(),
                    objective: s.obj_val,
                    iterations: s.iterations,
                }
            }
            Err(_) => ConeSolution {
                status: Status::SetupError,
                x: vec![f64::NAN; self.n],
                z: vec![f64::NAN; m],
                objective: f64::NAN,
                iterations: 0,
            },
        }
    }
}
