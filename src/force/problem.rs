//! Force closure (SPEC §5) and grasp-force optimization (SPEC §6): Gabiccini's Ψ_f, Ψ_τ, Ψ_η
//! and Han's feasibility, normal-sum, max-min margin, maxdet1 and maxdet2, over contact forces
//! f = f₀ + V z (a particular solution plus a combination of admissible internal forces).

use nalgebra::DMatrix as Mat;

use super::cones::{add_log_det, add_margin, cone_margin, log_det, margin_rows, ContactCone};
use smallvec::SmallVec;

use super::program::{Affine, ConeProgram, ConeSolution, INLINE_VARS};
use super::backend::Solver;
use super::settings::SolverSettings;
use super::status::Status;
use super::contact_model::ContactModel;

/// Force-closure margin tolerance: force closure iff t* > `FORCE_CLOSURE_TOL` (N, with the
/// normal forces normalised to Σ f_n ≤ 1 N).
pub const FORCE_CLOSURE_TOL: f64 = 1e-7;

/// Joint effort limits τ_L ≤ Jᵀ f + τ_ext ≤ τ_U (N·mm).
#[derive(Debug, Clone)]
pub struct JointLimits {
    /// Jᵀ, n × c.
    pub jt: Mat<f64>,
    pub tau_ext: Vec<f64>,
    pub lower: Vec<f64>,
    pub upper: Vec<f64>,
}

/// The admissible contact forces: f = f₀ + V z inside every contact's cone, with optional
/// f_n ≥ f_min, bounds on every component, and joint effort limits.
#[derive(Debug, Clone)]
pub struct ForceProblem {
    pub cones: Vec<ContactCone>,
    /// f₀, c (N, contact frames), e.g. G⁺ w for a resultant w; zeros for pure internal forces.
    pub f0: Vec<f64>,
    /// V, c × m: the admissible internal forces (E_s, a basis of N(G), or any given basis).
    pub basis: Mat<f64>,
    /// Every normal component ≥ f_min (N).
    pub f_min: Option<f64>,
    /// lo ≤ every component ≤ hi (N, N·mm for soft-finger moments).
    pub bounds: Option<[f64; 2]>,
    pub joints: Option<JointLimits>,
}

/// What to optimize over the admissible forces.
#[derive(Debug, Clone)]
pub enum Objective {
    /// Force feasibility (H Problem 2): any admissible f.
    Feasibility,
    /// Σ_i w_i f_n,i (H-38), one weight per contact.
    NormalSum(Vec<f64>),
    /// ‖M f‖₂: M = I gives Ψ_f, M = Jᵀ gives Ψ_τ, M = Sᵀ Jᵀ gives Ψ_η (SPEC §6).
    Norm(Mat<f64>),
    /// Maximize the smallest of every cone margin and every linear slack (H-47, the "most
    /// robust" force). Unbounded unless bounds or joint limits cap the forces.
    MaxMargin,
    /// Σ w_i f_n,i − Σ log det P_i, linear constraints hard (H-42, maxdet1).
    MaxDet1(Vec<f64>),
    /// Σ w_i f_n,i − Σ log det P_i − Σ log(linear slacks) (H-43, maxdet2).
    MaxDet2(Vec<f64>),
}

/// Solution of one problem. Infeasible and other outcomes are results, with `f` = None.
#[derive(Debug, Clone)]
pub struct ForceSolution {
    pub status: Status,
    /// The objective's value at f, evaluated from f (None unless solved; 0 for feasibility).
    pub objective: Option<f64>,
    /// Contact forces f (c), contact frames.
    pub f: Option<Vec<f64>>,
    /// Coefficients z (m).
    pub z: Option<Vec<f64>>,
    /// Smallest cone margin of f (N).
    pub margin: Option<f64>,
    pub iterations: u32,
    /// The backend whose answer this is.
    pub backend: Solver,
}

impl ForceProblem {
    fn c(&self) -> usize {
        self.f0.len()
    }

    /// Affine expressions of every component of f in the first m variables.
    fn force_exprs(&self, n_vars: usize) -> Vec<Affine> {
        let (c, m) = self.basis.shape();
        // row i of V, read down V's columns (nalgebra stores them contiguous)
        let v = self.basis.as_slice();
        debug_assert_eq!(c, self.c(), "V has one row per force component");
        let mut out = Vec::with_capacity(c);
        for (i, &f0) in self.f0.iter().enumerate() {
            let mut coeffs: SmallVec<[f64; INLINE_VARS]> = (0..m).map(|k| v[k * c + i]).collect();
            coeffs.resize(n_vars, 0.0);
            out.push(Affine { coeffs, constant: f0 });
        }
        out
    }

    /// Offsets of each contact's block in f.
    fn offsets(&self) -> Vec<usize> {
        let mut off = Vec::with_capacity(self.cones.len());
        let mut o = 0;
        for k in &self.cones {
            off.push(o);
            o += k.dims();
        }
        off
    }

    /// The linear inequalities "expr ≥ 0" (f_n ≥ f_min, bounds, joint limits).
    fn linear_slacks(&self, f: &[Affine], n_vars: usize) -> Vec<Affine> {
        let mut rows = Vec::with_capacity(self.n_linear_slacks());
        if let Some(fmin) = self.f_min {
            for (k, o) in self.cones.iter().zip(self.offsets()) {
                // f_n − f_min: only the constant moves
                let mut row = f[o + k.model.normal_index()].clone();
                row.constant -= fmin;
                rows.push(row);
            }
        }
        if let Some([lo, hi]) = self.bounds {
            let one = Affine::constant(n_vars, 1.0);
            for fi in f {
                rows.push(fi.clone().plus(-lo, &one));
                rows.push(Affine::constant(n_vars, hi).plus(-1.0, fi));
            }
        }
        if let Some(j) = &self.joints {
            for l in 0..j.jt.nrows() {
                let mut tau = Affine::constant(n_vars, j.tau_ext[l]);
                for (i, fi) in f.iter().enumerate() {
                    tau = tau.plus(j.jt[(l, i)], fi);
                }
                rows.push(
                    tau.clone()
                        .plus(-j.lower[l], &Affine::constant(n_vars, 1.0)),
                );
                rows.push(Affine::constant(n_vars, j.upper[l]).plus(-1.0, &tau));
            }
        }
        rows
    }

    /// How many rows [`Self::linear_slacks`] gives.
    fn n_linear_slacks(&self) -> usize {
        self.f_min.map_or(0, |_| self.cones.len())
            + self.bounds.map_or(0, |_| 2 * self.c())
            + self.joints.as_ref().map_or(0, |j| 2 * j.jt.nrows())
    }

    fn f_of(&self, z: &[f64]) -> Vec<f64> {
        (0..self.c())
            .map(|i| self.f0[i] + (0..z.len()).map(|k| self.basis[(i, k)] * z[k]).sum::<f64>())
            .collect()
    }

    /// Smallest cone margin of f.
    pub fn min_margin(&self, f: &[f64]) -> f64 {
        self.cones
            .iter()
            .zip(self.offsets())
            .map(|(k, o)| cone_margin(k, &f[o..o + k.dims()]))
            .fold(f64::INFINITY, f64::min)
    }

    /// Σ log det P_i at f.
    pub fn sum_log_det(&self, f: &[f64]) -> f64 {
        self.cones
            .iter()
            .zip(self.offsets())
            .map(|(k, o)| log_det(k, &f[o..o + k.dims()]))
            .sum()
    }

    /// Σ w_i f_n,i.
    pub fn normal_sum(&self, w: &[f64], f: &[f64]) -> f64 {
        self.cones
            .iter()
            .zip(self.offsets())
            .zip(w)
            .map(|((k, o), wi)| wi * f[o + k.model.normal_index()])
            .sum()
    }

    /// Solves `objective` over the admissible forces with clarabel (the default stopping rules).
    pub fn solve(&self, objective: &Objective) -> ForceSolution {
        self.solve_with(objective, &SolverSettings::clarabel())
    }

    /// Solves `objective` over the admissible forces with `settings`' backend and rules.
    pub fn solve_with(&self, objective: &Objective, settings: &SolverSettings) -> ForceSolution {
        let sol = self.program(objective).solve_with(settings);
        self.solution(objective, sol)
    }

    /// Solves each (problem, objective), every answer exactly what [`Self::solve_with`] gives
    /// for it alone; same-shaped programs run in lockstep ([`ConeProgram::solve_many`]).
    pub fn solve_many(
        items: &[(&ForceProblem, &Objective)],
        settings: &SolverSettings,
    ) -> Vec<ForceSolution> {
        let progs: Vec<ConeProgram> = items.iter().map(|(p, o)| p.program(o)).collect();
        ForceProblem::solve_programs(items, &progs, settings)
    }

    /// [`Self::solve_many`] with each item's program given, as [`Self::programs`] builds it.
    pub fn solve_programs(
        items: &[(&ForceProblem, &Objective)],
        progs: &[ConeProgram],
        settings: &SolverSettings,
    ) -> Vec<ForceSolution> {
        debug_assert_eq!(items.len(), progs.len(), "one program per item");
        ConeProgram::solve_many(progs, settings)
            .into_iter()
            .zip(items)
            .map(|(sol, (p, o))| p.solution(o, sol))
            .collect()
    }

    /// The cone program of `objective` over the admissible forces.
    fn program(&self, objective: &Objective) -> ConeProgram {
        let m = self.basis.ncols();
        match objective {
            Objective::Feasibility | Objective::NormalSum(_) => {
                let (mut prog, f) = self.membership(m, 0);
                if let Objective::NormalSum(w) = objective {
                    let mut obj = Affine::zero(m);
                    for ((k, &o), wi) in self.cones.iter().zip(&self.offsets()).zip(w) {
                        obj = obj.plus(*wi, &f[o + k.model.normal_index()]);
                    }
                    prog.q = obj.coeffs.into_vec();
                }
                return prog;
            }
            Objective::Norm(mat) => {
                let (mut prog, _) = self.membership(m + 1, m + 2);
                self.add_norm(&mut prog, mat);
                return prog;
            }
            Objective::MaxMargin | Objective::MaxDet1(_) | Objective::MaxDet2(_) => {}
        }
        let extras_logdet: usize = self
            .cones
            .iter()
            .map(|k| match k.model {
                ContactModel::Fpc => 1,
                ContactModel::Pcwf | ContactModel::Sfce => 3,
                ContactModel::Sfcl => 6,
            })
            .sum();
        let n_lin = self.n_linear_slacks();
        let n_vars = match objective {
            Objective::MaxDet1(_) => m + extras_logdet,
            Objective::MaxDet2(_) => m + extras_logdet + n_lin,
            _ => m + 1,
        };
        let cone_rows: usize = self.cones.iter().map(margin_rows).sum();
        let mut prog = ConeProgram::with_rows(n_vars, cone_rows + n_lin);
        let f = self.force_exprs(n_vars);
        let offsets = self.offsets();
        let lin = self.linear_slacks(&f, n_vars);
        debug_assert_eq!(lin.len(), n_lin);
        let mut next = m;
        let mut alloc = || {
            next += 1;
            next - 1
        };
        if let Objective::MaxMargin = objective {
            let t = Affine::var(n_vars, m);
            for (k, &o) in self.cones.iter().zip(&offsets) {
                add_margin(&mut prog, k, &f[o..o + k.dims()], Some(&t));
            }
            prog.nonneg(lin.into_iter().map(|r| r.plus(-1.0, &t)));
            prog.q[m] = -1.0;
        } else if let Objective::MaxDet1(w) | Objective::MaxDet2(w) = objective {
            let mut obj = Affine::zero(n_vars);
            for ((k, &o), wi) in self.cones.iter().zip(&offsets).zip(w) {
                obj = obj.plus(*wi, &f[o + k.model.normal_index()]);
                let l = add_log_det(&mut prog, k, &f[o..o + k.dims()], &mut alloc);
                obj = obj.plus(-1.0, &l);
            }
            if matches!(objective, Objective::MaxDet2(_)) {
                let one = Affine::constant(n_vars, 1.0);
                for r in lin {
                    let u = Affine::var(n_vars, alloc());
                    prog.exp(u.clone(), one.clone(), r);
                    obj = obj.plus(-1.0, &u);
                }
            } else {
                prog.nonneg(lin);
            }
            prog.q = obj.coeffs.into_vec();
        }
        prog
    }

    /// The programs of several objectives over these forces, each bit for bit what
    /// [`Self::program`] builds for it alone; the rows the norm objectives share (every cone
    /// and the linear slacks) formed once.
    pub fn programs(&self, objectives: &[&Objective]) -> Vec<ConeProgram> {
        let m = self.basis.ncols();
        let norms = objectives.iter().filter(|o| matches!(o, Objective::Norm(_))).count();
        let shared = (norms > 1).then(|| self.membership(m + 1, 0).0);
        objectives
            .iter()
            .map(|o| match (o, shared.as_ref()) {
                (Objective::Norm(mat), Some(shared)) => {
                    let mut prog = shared.copy_with_room(m + 2);
                    self.add_norm(&mut prog, mat);
                    prog
                }
                _ => self.program(o),
            })
            .collect()
    }

    /// Every cone's rows (plain membership) and the linear slacks, in `n_vars` variables, with
    /// room for `extra` more rows; and the force components' expressions.
    fn membership(&self, n_vars: usize, extra: usize) -> (ConeProgram, Vec<Affine>) {
        let n_lin = self.n_linear_slacks();
        let cone_rows: usize = self.cones.iter().map(margin_rows).sum();
        let mut prog = ConeProgram::with_rows(n_vars, cone_rows + n_lin + extra);
        let f = self.force_exprs(n_vars);
        let lin = self.linear_slacks(&f, n_vars);
        debug_assert_eq!(lin.len(), n_lin);
        for (k, &o) in self.cones.iter().zip(&self.offsets()) {
            add_margin(&mut prog, k, &f[o..o + k.dims()], None);
        }
        prog.nonneg(lin);
        (prog, f)
    }

    /// minimize ‖M f‖₂ over a program of [`Self::membership`] in m + 1 variables (the last
    /// one the bound t): at most m + 2 rows more.
    fn add_norm(&self, prog: &mut ConeProgram, mat: &Mat<f64>) {
        let m = self.basis.ncols();
        let n_vars = m + 1;
        // ‖M (f₀ + V z)‖ = ‖R (z; 1)‖ with Q R = [M V, M f₀] (Q orthonormal
        // columns): the same cone, at most m + 2 rows instead of rows(M) + 1
        // M = I (Ψ_f) and f₀ = 0 (no external wrench), the sweep's usual case:
        // the products are V and 0 exactly, without forming them
        let identity = mat.is_square() && mat.nrows() == self.c() && mat.is_identity(0.0);
        let product;
        let mv = if identity {
            &self.basis
        } else {
            product = mat * &self.basis;
            &product
        };
        let mf0 = if self.f0.iter().all(|&v| v == 0.0) {
            Mat::zeros(mat.nrows(), 1)
        } else {
            mat * Mat::from_fn(self.c(), 1, |i, _| self.f0[i])
        };
        let stacked = Mat::from_fn(mat.nrows(), m + 1, |i, k| {
            if k < m {
                mv[(i, k)]
            } else {
                mf0[(i, 0)]
            }
        });
        let reduced = if mat.nrows() > m + 1 {
            stacked.qr().r()
        } else {
            stacked
        };
        let mut rows = vec![Affine::var(n_vars, m)];
        for a in 0..reduced.nrows() {
            let mut e = Affine::constant(n_vars, reduced[(a, m)]);
            for k in 0..m {
                e.coeffs[k] = reduced[(a, k)];
            }
            rows.push(e);
        }
        prog.soc(rows);
        prog.q[m] = 1.0;
    }

    /// The forces and objective value of a solution of [`Self::program`].
    fn solution(&self, objective: &Objective, sol: ConeSolution) -> ForceSolution {
        let m = self.basis.ncols();
        if !sol.status.solved() {
            return ForceSolution {
                status: sol.status,
                objective: None,
                f: None,
                z: None,
                margin: None,
                iterations: sol.iterations,
                backend: sol.backend,
            };
        }
        let z: Vec<f64> = sol.x[..m].to_vec();
        let fv = self.f_of(&z);
        let value = match objective {
            Objective::Feasibility => 0.0,
            Objective::NormalSum(w) => self.normal_sum(w, &fv),
            Objective::Norm(mat) => {
                let fm = Mat::from_fn(fv.len(), 1, |i, _| fv[i]);
                let v = mat * &fm;
                (0..v.nrows())
                    .map(|i| v[(i, 0)] * v[(i, 0)])
                    .sum::<f64>()
                    .sqrt()
            }
            Objective::MaxMargin => sol.x[m],
            Objective::MaxDet1(w) => self.normal_sum(w, &fv) - self.sum_log_det(&fv),
            Objective::MaxDet2(w) => {
                let lin_vals: f64 = self
                    .linear_slacks(&self.force_exprs(m), m)
                    .iter()
                    .map(|r| r.eval(&z).ln())
                    .sum();
                self.normal_sum(w, &fv) - self.sum_log_det(&fv) - lin_vals
            }
        };
        ForceSolution {
            status: sol.status,
            objective: Some(value),
            margin: Some(self.min_margin(&fv)),
            f: Some(fv),
            z: Some(z),
            iterations: sol.iterations,
            backend: sol.backend,
        }
    }
}

/// Result of a force-closure test.
#[derive(Debug, Clone)]
pub struct ForceClosure {
    /// rank G = 6 and t* > [`FORCE_CLOSURE_TOL`].
    pub force_closure: bool,
    /// t*: the largest t with every cone margin ≥ t and every f_n ≥ t, Σ f_n ≤ 1 (N); None when
    /// the solver did not finish.
    pub margin: Option<f64>,
    /// The internal force attaining t*.
    pub f: Option<Vec<f64>>,
    pub status: Status,
    pub iterations: u32,
    /// The backend whose answer this is.
    pub backend: Solver,
    /// The solution's dual certifies that no admissible force has every normal component
    /// positive, so every program asking f_n ≥ f_min > 0 of these forces is infeasible: cone
    /// and normal-row multipliers z with Σ zᵢ aᵢ = 0 over the basis coefficients and weight
    /// w = Σ z_normal > 0 on the normal rows (Farkas), to the solvers' infeasibility tolerance
    /// ‖Σ zᵢ aᵢ‖ ≤ tol_infeas · f_min · w ([`SolverSettings::tol_infeas`], 1e-8), checked for f_min = [`CERTIFIED_F_MIN`] and hence for any
    /// larger f_min.
    pub normal_forces_infeasible: bool,
}

/// The smallest f_min for which [`ForceClosure::normal_forces_infeasible`] is certified (N).
pub const CERTIFIED_F_MIN: f64 = 0.1;

/// Force closure (SPEC §5) of a grasp with rank G = `rank_g` and admissible internal forces
/// spanned by the columns of `basis` (c × m, e.g. E_s).
pub fn force_closure(
    cones: &[ContactCone],
    basis: &Mat<f64>,
    rank_g: usize,
    settings: &SolverSettings,
) -> ForceClosure {
    force_closure_many(cones, &[basis], rank_g, settings)
        .pop()
        .expect("one answer per basis")
}

/// [`force_closure`] for each basis in `bases`, every answer exactly what it gives alone; the
/// programs run in lockstep where they have the same shape ([`ConeProgram::solve_many`]).
pub fn force_closure_many(
    cones: &[ContactCone],
    bases: &[&Mat<f64>],
    rank_g: usize,
    settings: &SolverSettings,
) -> Vec<ForceClosure> {
    let c: usize = cones.iter().map(|k| k.dims()).sum();
    let solved: Vec<usize> = (0..bases.len()).filter(|&i| bases[i].ncols() > 0).collect();
    let (problems, progs): (Vec<ForceProblem>, Vec<ConeProgram>) = solved
        .iter()
        .map(|&i| force_closure_program(cones, bases[i]))
        .unzip();
    let mut sols = ConeProgram::solve_many(&progs, settings)
        .into_iter()
        .zip(progs.iter().zip(&problems));
    let mut out = Vec::with_capacity(bases.len());
    for basis in bases {
        if basis.ncols() == 0 {
            // f = 0 is the only internal force: t* = 0, never interior
            out.push(ForceClosure {
                force_closure: false,
                margin: Some(0.0),
                f: Some(vec![0.0; c]),
                status: Status::Optimal,
                iterations: 0,
                // nothing to solve: no backend ran, none fell back
                backend: settings.backend,
                normal_forces_infeasible: true,
            });
            continue;
        }
        let (sol, (prog, problem)) = sols.next().expect("one solution per program");
        out.push(force_closure_answer(problem, rank_g, prog, sol, settings.tol_infeas));
    }
    out
}

/// max t: every cone margin ≥ t, every f_n ≥ t, Σ f_n ≤ 1, over f = V y (variables y, t); with
/// the internal forces it ranges over.
fn force_closure_program(cones: &[ContactCone], basis: &Mat<f64>) -> (ForceProblem, ConeProgram) {
    let c: usize = cones.iter().map(|k| k.dims()).sum();
    let m = basis.ncols();
    let problem = internal_forces(cones, basis, c);
    let n_vars = m + 1;
    // every cone's rows, a normal row per contact and the normalisation
    let rows = cones.iter().map(margin_rows).sum::<usize>() + cones.len() + 1;
    let mut prog = ConeProgram::with_rows(n_vars, rows);
    let f = problem.force_exprs(n_vars);
    let t = Affine::var(n_vars, m);
    let mut normals = Vec::with_capacity(cones.len() + 1);
    let mut sum = Affine::constant(n_vars, 1.0);
    for (k, o) in cones.iter().zip(problem.offsets()) {
        let block = &f[o..o + k.dims()];
        add_margin(&mut prog, k, block, Some(&t));
        let fnrm = block[k.model.normal_index()].clone();
        normals.push(fnrm.clone().plus(-1.0, &t));
        sum = sum.plus(-1.0, &fnrm);
    }
    normals.push(sum);
    prog.nonneg(normals);
    prog.q[m] = -1.0;
    (problem, prog)
}

/// The pure internal forces f = V y in the cones, as a [`ForceProblem`].
fn internal_forces(cones: &[ContactCone], basis: &Mat<f64>, c: usize) -> ForceProblem {
    ForceProblem {
        cones: cones.to_vec(),
        f0: vec![0.0; c],
        basis: basis.clone(),
        f_min: None,
        bounds: None,
        joints: None,
    }
}

/// The verdict, margin and certificate of a solution of [`force_closure_program`].
fn force_closure_answer(
    problem: &ForceProblem,
    rank_g: usize,
    prog: &ConeProgram,
    sol: ConeSolution,
    tol_infeas: f64,
) -> ForceClosure {
    let m = problem.basis.ncols();
    if !sol.status.solved() {
        return ForceClosure {
            force_closure: false,
            margin: None,
            f: None,
            status: sol.status,
            iterations: sol.iterations,
            backend: sol.backend,
            normal_forces_infeasible: false,
        };
    }
    let y = &sol.x[..m];
    let fv = problem.f_of(y);
    let t_star = sol.x[m];
    // rows: every cone's margin rows, then the k normal rows f_n − t ≥ 0, then Σ f_n ≤ 1; the
    // first two groups with their multipliers are a Farkas certificate for "f_n ≥ f_min" when
    // their combination vanishes on the basis coefficients
    let rows = sol.z.len();
    let k = problem.cones.len();
    let w: f64 = sol.z[rows - 1 - k..rows - 1].iter().sum();
    let combination = prog.dual_combination(&sol.z, 0..rows - 1);
    let residual = combination[..m].iter().map(|v| v * v).sum::<f64>().sqrt();
    let normal_forces_infeasible = w > 0.0 && residual <= tol_infeas * CERTIFIED_F_MIN * w;
    ForceClosure {
        force_closure: rank_g == 6 && t_star > FORCE_CLOSURE_TOL,
        margin: Some(t_star),
        f: Some(fv),
        status: sol.status,
        iterations: sol.iterations,
        backend: sol.backend,
        normal_forces_infeasible,
    }
}
