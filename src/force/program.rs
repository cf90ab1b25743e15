//! A small conic-program builder: affine expressions in the variables, grouped into zero,
//! non-negative, second-order and exponential cones. Solving is [`super::solve`]'s.

use std::borrow::Borrow;
use super::backend::Solver;
use super::status::Status;
use smallvec::{smallvec, SmallVec};

/// Variables an [`Affine`] holds without a heap allocation: e_s ≤ 15 force coordinates and the
/// epigraph or margin variable of the sweep's programs.
pub const INLINE_VARS: usize = 18;

/// An affine expression `aᵀ x + c` over the program's variables (dense; problems are small).
#[derive(Debug, Clone, PartialEq)]
pub struct Affine {
    /// Inline up to [`INLINE_VARS`] variables: the sweep builds millions of small programs, and
    /// a heap allocation per row of each was a large part of its allocator time (~11 %).
    pub coeffs: SmallVec<[f64; INLINE_VARS]>,
    pub constant: f64,
}

impl Affine {
    pub fn zero(n: usize) -> Affine {
        Affine {
            coeffs: smallvec![0.0; n],
            constant: 0.0,
        }
    }
    pub fn constant(n: usize, c: f64) -> Affine {
        Affine {
            coeffs: smallvec![0.0; n],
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
pub(super) enum Kind {
    Zero,
    Nonneg,
    Soc,
    Exp,
}

/// Result of [`ConeProgram::solve_with`].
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
    /// The backend whose answer this is (clarabel for what the dense solver handed over).
    pub backend: Solver,
}

/// min qᵀx subject to affine rows lying in cones.
#[derive(Debug, Clone)]
pub struct ConeProgram {
    pub(super) n: usize,
    pub q: Vec<f64>,
    /// The rows' coefficients, row after row, n each: one buffer, so that a row joins the
    /// program as n numbers copied, not as an [`Affine`] moved (the sweep builds millions).
    pub(super) coeffs: Vec<f64>,
    /// The rows' constants.
    pub(super) constants: Vec<f64>,
    pub(super) cones: Vec<(Kind, usize)>,
}

impl ConeProgram {
    pub fn new(n_vars: usize) -> ConeProgram {
        ConeProgram {
            n: n_vars,
            q: vec![0.0; n_vars],
            coeffs: Vec::new(),
            constants: Vec::new(),
            cones: Vec::new(),
        }
    }
    /// [`Self::new`] with room for `rows` rows (a hint: a program may take more), so that the
    /// rows join without the buffer growing (the sweep builds millions of programs).
    pub fn with_rows(n_vars: usize, rows: usize) -> ConeProgram {
        let mut prog = ConeProgram::new(n_vars);
        prog.coeffs.reserve_exact(rows * n_vars);
        prog.constants.reserve_exact(rows);
        prog
    }
    /// A copy with room for `rows` more rows: each buffer allocated once at its final size,
    /// not cloned and then grown (a sweep copies a subset's shared rows for each of its costs).
    pub fn copy_with_room(&self, rows: usize) -> ConeProgram {
        let grown = |v: &[f64], more: usize| {
            let mut out = Vec::with_capacity(v.len() + more);
            out.extend_from_slice(v);
            out
        };
        ConeProgram {
            n: self.n,
            q: self.q.clone(),
            coeffs: grown(&self.coeffs, rows * self.n),
            constants: grown(&self.constants, rows),
            cones: self.cones.clone(),
        }
    }
    pub fn n_vars(&self) -> usize {
        self.n
    }
    /// How many rows the program has.
    pub(super) fn n_rows(&self) -> usize {
        self.constants.len()
    }
    /// Row r's coefficients and constant.
    pub(super) fn row(&self, r: usize) -> (&[f64], f64) {
        (&self.coeffs[r * self.n..(r + 1) * self.n], self.constants[r])
    }
    /// Appends `rows` as one block of `kind` (consecutive zero or non-negative blocks merged);
    /// how many rows it took. Each row's numbers are copied in, from an expression owned or
    /// borrowed.
    fn push<R: Borrow<Affine>>(&mut self, kind: Kind, rows: impl IntoIterator<Item = R>) -> usize {
        let start = self.n_rows();
        for row in rows {
            let row = row.borrow();
            debug_assert_eq!(row.coeffs.len(), self.n);
            self.coeffs.extend_from_slice(&row.coeffs);
            self.constants.push(row.constant);
        }
        let added = self.n_rows() - start;
        if added == 0 {
            return 0;
        }
        // merge consecutive zero / non-negative blocks
        if let Some(last) = self.cones.last_mut() {
            if last.0 == kind && matches!(kind, Kind::Zero | Kind::Nonneg) {
                last.1 += added;
                return added;
            }
        }
        self.cones.push((kind, added));
        added
    }
    /// Each row = 0.
    pub fn equal_zero<R: Borrow<Affine>>(&mut self, rows: impl IntoIterator<Item = R>) {
        self.push(Kind::Zero, rows);
    }
    /// Each row ≥ 0.
    pub fn nonneg<R: Borrow<Affine>>(&mut self, rows: impl IntoIterator<Item = R>) {
        self.push(Kind::Nonneg, rows);
    }
    /// ‖(rows[1..])‖ ≤ rows[0].
    pub fn soc<R: Borrow<Affine>>(&mut self, rows: impl IntoIterator<Item = R>) {
        let added = self.push(Kind::Soc, rows);
        assert!(added >= 2, "a second-order cone has at least two rows");
    }
    /// (a, b, c) in the exponential cone: b·exp(a/b) ≤ c, b > 0.
    pub fn exp(&mut self, a: Affine, b: Affine, c: Affine) {
        self.push(Kind::Exp, [a, b, c]);
    }

    /// Σ_r z_r a_r over the rows r in `rows` (a_r the coefficients of row r): with a solve's dual
    /// z, the combination a Farkas certificate must make vanish.
    pub fn dual_combination(&self, z: &[f64], rows: std::ops::Range<usize>) -> Vec<f64> {
        let mut v = vec![0.0; self.n];
        for r in rows {
            for (vj, a) in v.iter_mut().zip(self.row(r).0) {
                *vj += z[r] * a;
            }
        }
        v
    }
}
