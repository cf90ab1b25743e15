//! A small dense interior-point solver for the sweep's many tiny conic programs: linear
//! objective, non-negative and second-order cones only (every problem of SPEC §5–§6 except the
//! log-det barriers), at most a few dozen rows and variables.
//!
//! Problem (the same standard form as clarabel's): minimize cᵀx subject to Gx + s = h,
//! s ∈ K = R₊^l × Q^{q₁} × ⋯ (Q^q = {(s₀, s₁) : ‖s₁‖ ≤ s₀}). Dual: maximize −hᵀz subject to
//! Gᵀz + c = 0, z ∈ K.
//!
//! Method: the homogeneous self-dual embedding (Gᵀz + cτ = 0, s = hτ − Gx, κ = −cᵀx − hᵀz,
//! (s, z, τ, κ) ⪰ 0), so infeasible and unbounded problems end with a certificate instead of
//! diverging; Nesterov–Todd scaling recomputed from (s, z) every iteration; Mehrotra
//! predictor–corrector steps; each Newton system reduced to the normal equations
//! Gᵀ W⁻² G (n × n), factored as Rᵀ R from a Householder QR of W⁻¹G, with one step of
//! iterative refinement for the direction taken and the starting point (none for the
//! predictor, which only sets the centring, nor for the embedding's (−c, h) solve).
//!
//! Lockstep: [`solve_many`] runs programs of the same shape (variables and cone blocks) [`LANES`]
//! at a time, one per SIMD lane. Every operation is lane by lane and one generic code serves
//! every lane count, so a program's iterates, status and iteration count are exactly, bit for
//! bit, those of solving it alone with [`solve`]; a lane that has finished keeps its answer and
//! stops moving while the others go on; a shape's last few programs fill a batch padded with
//! copies of the last one (lanes being independent, the copies change nothing). The lockstep
//! code is compiled a second time for AVX2 and chosen at run time. The workspace's buffers are
//! owned by the caller and reused from problem to problem: a solve allocates nothing once they
//! have grown. Checked against clarabel on every problem type in `tests/dense_solver.rs`.

// index loops are deliberate here: they vectorise where iterator adaptors were not inlined
#![allow(clippy::needless_range_loop)]

use std::ops::{Add, AddAssign, Div, Mul, MulAssign, Neg, Sub, SubAssign};

use super::program::Status;

/// Programs solved side by side by [`solve_many`]: two 256-bit vector registers of four f64
/// (eight lanes measured 4 % faster than four on the sweep: two independent chains per step).
pub const LANES: usize = 8;

/// One f64 per lane; arithmetic lane by lane.
#[derive(Debug, Clone, Copy, PartialEq)]
struct Lanes<const L: usize>([f64; L]);

impl<const L: usize> Default for Lanes<L> {
    fn default() -> Self {
        Lanes([0.0; L])
    }
}

macro_rules! lane_op {
    ($tr:ident, $f:ident, $op:tt) => {
        impl<const L: usize> $tr for Lanes<L> {
            type Output = Self;
            #[inline(always)]
            fn $f(self, o: Self) -> Self {
                let mut r = self.0;
                for l in 0..L {
                    r[l] = self.0[l] $op o.0[l];
                }
                Lanes(r)
            }
        }
        impl<const L: usize> $tr<f64> for Lanes<L> {
            type Output = Self;
            #[inline(always)]
            fn $f(self, o: f64) -> Self {
                let mut r = self.0;
                for l in 0..L {
                    r[l] = self.0[l] $op o;
                }
                Lanes(r)
            }
        }
    };
}
macro_rules! lane_assign {
    ($tr:ident, $f:ident, $op:tt) => {
        impl<const L: usize> $tr for Lanes<L> {
            #[inline(always)]
            fn $f(&mut self, o: Self) {
                for l in 0..L {
                    self.0[l] = self.0[l] $op o.0[l];
                }
            }
        }
    };
}
lane_op!(Add, add, +);
lane_op!(Sub, sub, -);
lane_op!(Mul, mul, *);
lane_op!(Div, div, /);
lane_assign!(AddAssign, add_assign, +);
lane_assign!(SubAssign, sub_assign, -);
lane_assign!(MulAssign, mul_assign, *);

impl<const L: usize> Sub<Lanes<L>> for f64 {
    type Output = Lanes<L>;
    #[inline(always)]
    fn sub(self, o: Lanes<L>) -> Lanes<L> {
        o.map(|v| self - v)
    }
}

impl<const L: usize> Neg for Lanes<L> {
    type Output = Self;
    #[inline(always)]
    fn neg(self) -> Self {
        self.map(|v| -v)
    }
}

/// One flag per lane.
type Mask<const L: usize> = [bool; L];

impl<const L: usize> Lanes<L> {
    #[inline(always)]
    fn splat(v: f64) -> Self {
        Lanes([v; L])
    }
    #[inline(always)]
    fn map(self, f: impl Fn(f64) -> f64) -> Self {
        let mut r = self.0;
        for v in &mut r {
            *v = f(*v);
        }
        Lanes(r)
    }
    #[inline(always)]
    fn zip(self, o: Self, f: impl Fn(f64, f64) -> f64) -> Self {
        let mut r = self.0;
        for l in 0..L {
            r[l] = f(self.0[l], o.0[l]);
        }
        Lanes(r)
    }
    #[inline(always)]
    fn test(self, o: Self, f: impl Fn(f64, f64) -> bool) -> Mask<L> {
        let mut r = [false; L];
        for l in 0..L {
            r[l] = f(self.0[l], o.0[l]);
        }
        r
    }
    #[inline(always)]
    fn sqrt(self) -> Self {
        self.map(f64::sqrt)
    }
    #[inline(always)]
    fn min(self, o: Self) -> Self {
        self.zip(o, f64::min)
    }
    /// Lane by lane: `if mask { self } else { other }`.
    #[inline(always)]
    fn select(mask: Mask<L>, a: Self, b: Self) -> Self {
        let mut r = b.0;
        for l in 0..L {
            if mask[l] {
                r[l] = a.0[l];
            }
        }
        Lanes(r)
    }
}
/// One cone block of the rows, in row order.
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord)]
pub enum Block {
    /// `dim` rows, each ≥ 0.
    Nonneg(usize),
    /// `dim` rows (s₀, s₁…): ‖s₁‖ ≤ s₀.
    Soc(usize),
}

impl Block {
    fn dim(self) -> usize {
        match self {
            Block::Nonneg(d) | Block::Soc(d) => d,
        }
    }
    /// Degree of the block (its barrier parameter): d for R₊^d, 1 for a second-order cone.
    fn degree(self) -> usize {
        match self {
            Block::Nonneg(d) => d,
            Block::Soc(_) => 1,
        }
    }
}

/// min cᵀx s.t. G x + s = h, s in the cone blocks (dense, G row-major m × n).
#[derive(Debug, Clone, Default)]
pub struct DenseProgram {
    pub n: usize,
    pub c: Vec<f64>,
    /// G, m × n, row-major.
    pub g: Vec<f64>,
    pub h: Vec<f64>,
    pub blocks: Vec<Block>,
}

impl DenseProgram {
    pub fn m(&self) -> usize {
        self.h.len()
    }
    /// Empties the program for `n` variables, keeping its buffers.
    pub fn reset(&mut self, n: usize) {
        self.n = n;
        self.c.clear();
        self.c.resize(n, 0.0);
        self.g.clear();
        self.h.clear();
        self.blocks.clear();
    }
    /// Appends the row s = aᵀx + b (so G's row is −a and h = b).
    pub fn push_row(&mut self, a: &[f64], b: f64) {
        debug_assert_eq!(a.len(), self.n);
        self.g.extend(a.iter().map(|v| -v));
        self.h.push(b);
    }
    /// Declares that the last `dim` rows pushed form a block of this kind.
    pub fn close_block(&mut self, block: Block) {
        let rows: usize = self.blocks.iter().map(|b| b.dim()).sum::<usize>() + block.dim();
        debug_assert_eq!(rows, self.m());
        // merge consecutive non-negative blocks
        if let (Block::Nonneg(d), Some(Block::Nonneg(last))) = (block, self.blocks.last_mut()) {
            *last += d;
            return;
        }
        self.blocks.push(block);
    }
}

/// Stopping tolerances (the same meaning as clarabel's).
#[derive(Debug, Clone, Copy)]
pub struct DenseSettings {
    pub max_iter: u32,
    /// Primal and dual residuals, relative to max(1, ‖h‖) and max(1, ‖c‖).
    pub tol_feas: f64,
    /// |pcost − dcost| ≤ tol_gap_abs, or ≤ tol_gap_rel · min(|pcost|, |dcost|).
    pub tol_gap_abs: f64,
    pub tol_gap_rel: f64,
    /// Certificate tolerance for infeasibility and unboundedness.
    pub tol_infeas: f64,
}

impl Default for DenseSettings {
    fn default() -> Self {
        // tighter than clarabel's 1e-8: force-closure margins are often ~1e-3, where an
        // absolute 1e-8 would be a relative 1e-5; the last interior-point steps are cheap
        DenseSettings {
            max_iter: 100,
            tol_feas: 1e-10,
            tol_gap_abs: 1e-11,
            tol_gap_rel: 1e-10,
            tol_infeas: 1e-8,
        }
    }
}

/// Result of [`solve`]: the primal x and dual z (one per row) when solved; for an infeasible
/// problem z is the certificate (Gᵀz = 0, hᵀz = −1), for an unbounded one x is (cᵀx = −1).
#[derive(Debug, Clone, Default)]
pub struct DenseSolution {
    pub status: Option<Status>,
    pub x: Vec<f64>,
    pub s: Vec<f64>,
    pub z: Vec<f64>,
    pub iterations: u32,
}

/// Per-solve buffers (the "data" of a solve; the program is the "model"), for one program
/// ([`solve`]) and for [`LANES`] programs in lockstep ([`solve_many`]).
#[derive(Debug, Default)]
pub struct DenseWorkspace {
    one: Work<1>,
    /// A group's last two to four programs.
    few: Work<FEW>,
    many: Work<LANES>,
    /// Programs of [`solve_many`] by shape, reused.
    order: Vec<usize>,
    /// Solutions of the lanes (the callers' lent in, those of padding lanes kept here).
    lanes_few: [DenseSolution; FEW],
    lanes_many: [DenseSolution; LANES],
}

/// The lanes of a small batch: what is left of a shape after its batches of [`LANES`].
const FEW: usize = 4;

/// The buffers of L programs solved in lockstep, lane l holding program l.
#[derive(Debug, Default)]
struct Work<const L: usize> {
    // the programs, interleaved: G row-major m × n
    c: Vec<Lanes<L>>,
    g: Vec<Lanes<L>>,
    h: Vec<Lanes<L>>,
    x: Vec<Lanes<L>>,
    s: Vec<Lanes<L>>,
    z: Vec<Lanes<L>>,
    lambda: Vec<Lanes<L>>,
    /// Nesterov–Todd scaling: per non-negative row √(s/z); per second-order block its
    /// normalised scaling point w̄ (w̄ᵀJw̄ = 1) in the rows, and η per block in `eta`.
    w: Vec<Lanes<L>>,
    eta: Vec<Lanes<L>>,
    /// W⁻¹ G, row-major m × n.
    gs: Vec<Lanes<L>>,
    /// Upper factor R of Gᵀ W⁻² G = Rᵀ R, row-major n × n.
    chol: Vec<Lanes<L>>,
    /// 1 / R_kk: the solves multiply instead of divide.
    r_inv: Vec<Lanes<L>>,
    /// Householder QR of W⁻¹G, column-major.
    qr: Vec<Lanes<L>>,
    x1: Vec<Lanes<L>>,
    z1: Vec<Lanes<L>>,
    dx: Vec<Lanes<L>>,
    dz: Vec<Lanes<L>>,
    ds: Vec<Lanes<L>>,
    dx_a: Vec<Lanes<L>>,
    dz_a: Vec<Lanes<L>>,
    ds_a: Vec<Lanes<L>>,
    rx: Vec<Lanes<L>>,
    rz: Vec<Lanes<L>>,
    r4: Vec<Lanes<L>>,
    tmp_m: Vec<Lanes<L>>,
    tmp_m2: Vec<Lanes<L>>,
    tmp_n: Vec<Lanes<L>>,
    d_s: Vec<Lanes<L>>,
    // right-hand sides and products of one iteration, kept so a solve allocates nothing
    r1: Vec<Lanes<L>>,
    r2: Vec<Lanes<L>>,
    wr4: Vec<Lanes<L>>,
    a1: Vec<Lanes<L>>,
    a2: Vec<Lanes<L>>,
    corr: Vec<Lanes<L>>,
    neg_c: Vec<Lanes<L>>,
    zeros_n: Vec<Lanes<L>>,
    zeros_m: Vec<Lanes<L>>,
    xd: Vec<Lanes<L>>,
}

/// aᵀb with four independent partial sums (a fixed order, so results do not depend on
/// threads, and one the compiler can vectorise).
#[inline(always)]
fn dot<const L: usize>(a: &[Lanes<L>], b: &[Lanes<L>]) -> Lanes<L> {
    let n = a.len().min(b.len());
    let (a, b) = (&a[..n], &b[..n]);
    if n < 4 {
        // the second-order cones of contacts have 2 or 3 tangential rows: the same sum as
        // below (all of it in the tail), without the chunking
        let mut tail = Lanes::default();
        for i in 0..n {
            tail += a[i] * b[i];
        }
        return tail;
    }
    let mut acc = [Lanes::default(); 4];
    let whole = n - n % 4;
    // index loops, not chunk iterators: the iterator adaptors are not always inlined
    let mut i = 0;
    while i < whole {
        for k in 0..4 {
            acc[k] += a[i + k] * b[i + k];
        }
        i += 4;
    }
    let mut tail = Lanes::default();
    for i in whole..n {
        tail += a[i] * b[i];
    }
    (acc[0] + acc[1]) + (acc[2] + acc[3]) + tail
}

/// y += α x.
#[inline(always)]
fn axpy<const L: usize>(alpha: Lanes<L>, x: &[Lanes<L>], y: &mut [Lanes<L>]) {
    for (yi, xi) in y.iter_mut().zip(x) {
        *yi += alpha * *xi;
    }
}

#[inline(always)]
fn norm<const L: usize>(a: &[Lanes<L>]) -> Lanes<L> {
    dot(a, a).sqrt()
}

/// Iterates over blocks as (block, first row).
fn block_rows(blocks: &[Block]) -> impl Iterator<Item = (Block, usize)> + '_ {
    blocks.iter().scan(0usize, |o, &b| {
        let start = *o;
        *o += b.dim();
        Some((b, start))
    })
}

/// Largest α ≥ 0 (capped at `cap`) with u + α d in the cone, per lane.
#[inline(always)]
fn max_step<const L: usize>(
    blocks: &[Block],
    u: &[Lanes<L>],
    d: &[Lanes<L>],
    cap: f64,
) -> Lanes<L> {
    let mut alpha = Lanes::splat(cap);
    for (b, o) in block_rows(blocks) {
        match b {
            Block::Nonneg(k) => {
                for i in o..o + k {
                    let step = -u[i] / d[i];
                    alpha = Lanes::select(
                        d[i].test(Lanes::default(), |a, b| a < b),
                        alpha.min(step),
                        alpha,
                    );
                }
            }
            Block::Soc(k) => {
                let (u0, u1, d0, d1) = (u[o], &u[o + 1..o + k], d[o], &d[o + 1..o + k]);
                // q(α) = (u0 + α d0)² − ‖u1 + α d1‖² = a α² + b α + c, c > 0 (u interior)
                // the three sums in one pass (the blocks are short)
                let (mut dd, mut ud, mut uu) =
                    (Lanes::default(), Lanes::default(), Lanes::default());
                for i in 0..k - 1 {
                    let (x, y) = (u1[i], d1[i]);
                    dd += y * y;
                    ud += x * y;
                    uu += x * x;
                }
                let a = d0 * d0 - dd;
                let bq = (u0 * d0 - ud) * 2.0;
                let cq = (u0 * u0 - uu).map(|v| v.max(0.0));
                alpha = alpha.min(soc_root(a, bq, cq, u0, d0));
            }
        }
    }
    alpha.map(|v| v.max(0.0))
}

/// Per lane, the smallest positive root of a α² + b α + c (c ≥ 0), and α ≤ −u₀/d₀ where
/// d₀ < 0. Every case is computed and the right one selected, lane by lane, so that it runs
/// as vector instructions.
#[inline(always)]
fn soc_root<const L: usize>(
    a: Lanes<L>,
    bq: Lanes<L>,
    cq: Lanes<L>,
    u0: Lanes<L>,
    d0: Lanes<L>,
) -> Lanes<L> {
    let zero = Lanes::default();
    let inf = Lanes::splat(f64::INFINITY);
    let disc = bq * bq - a * cq * 4.0;
    // a ≈ 0: the linear root
    let linear = a
        .map(f64::abs)
        .test((bq.map(f64::abs) + cq) * f64::EPSILON, |x, y| x <= y);
    let root_linear = Lanes::select(bq.test(zero, |x, y| x < y), -cq / bq, inf);
    // stable roots of the quadratic, when real
    let sq = disc.map(|v| v.max(0.0)).sqrt();
    let qq = (bq + bq.map(f64::signum) * sq) * -0.5;
    let r1 = qq / a;
    let r2 = Lanes::select(qq.test(zero, |x, y| x != y), cq / qq, inf);
    let positive_below = |r: Lanes<L>, than: Lanes<L>| {
        let mut m = [false; L];
        for l in 0..L {
            m[l] = r.0[l] > 0.0 && r.0[l] < than.0[l];
        }
        m
    };
    let root_quad = Lanes::select(positive_below(r1, inf), r1, inf);
    let root_quad = Lanes::select(positive_below(r2, root_quad), r2, root_quad);
    let root_quad = Lanes::select(disc.test(zero, |x, y| x >= y), root_quad, inf);
    let root = Lanes::select(linear, root_linear, root_quad);
    // the first coordinate must stay non-negative too
    Lanes::select(d0.test(zero, |x, y| x < y), root.min(-u0 / d0), root)
}

/// Jordan product u ∘ v, blockwise, into out.
#[inline(always)]
fn jordan_product<const L: usize>(
    blocks: &[Block],
    u: &[Lanes<L>],
    v: &[Lanes<L>],
    out: &mut [Lanes<L>],
) {
    for (b, o) in block_rows(blocks) {
        match b {
            Block::Nonneg(k) => {
                for i in o..o + k {
                    out[i] = u[i] * v[i];
                }
            }
            Block::Soc(k) => {
                out[o] = dot(&u[o..o + k], &v[o..o + k]);
                for i in o + 1..o + k {
                    out[i] = u[o] * v[i] + v[o] * u[i];
                }
            }
        }
    }
}

/// Jordan division: the w with u ∘ w = v (u interior), blockwise.
#[inline(always)]
fn jordan_divide<const L: usize>(
    blocks: &[Block],
    u: &[Lanes<L>],
    v: &[Lanes<L>],
    out: &mut [Lanes<L>],
) {
    for (b, o) in block_rows(blocks) {
        match b {
            Block::Nonneg(k) => {
                for i in o..o + k {
                    out[i] = v[i] / u[i];
                }
            }
            Block::Soc(k) => {
                let (u0, v0) = (u[o], v[o]);
                let u1v1 = dot(&u[o + 1..o + k], &v[o + 1..o + k]);
                let det = u0 * u0 - dot(&u[o + 1..o + k], &u[o + 1..o + k]);
                let w0 = (u0 * v0 - u1v1) / det;
                out[o] = w0;
                for i in o + 1..o + k {
                    out[i] = (v[i] - w0 * u[i]) / u0;
                }
            }
        }
    }
}

/// Smallest "eigenvalue" of u in the cone's Jordan algebra (≥ 0 iff u in the cone).
#[inline(always)]
fn min_eig<const L: usize>(blocks: &[Block], u: &[Lanes<L>]) -> Lanes<L> {
    let mut lo = Lanes::splat(f64::INFINITY);
    for (b, o) in block_rows(blocks) {
        match b {
            Block::Nonneg(k) => u[o..o + k].iter().for_each(|&v| lo = lo.min(v)),
            Block::Soc(k) => lo = lo.min(u[o] - norm(&u[o + 1..o + k])),
        }
    }
    lo
}

/// u += α e (e the cone's identity).
#[inline(always)]
fn add_identity<const L: usize>(blocks: &[Block], u: &mut [Lanes<L>], alpha: Lanes<L>) {
    for (b, o) in block_rows(blocks) {
        match b {
            Block::Nonneg(k) => u[o..o + k].iter_mut().for_each(|v| *v += alpha),
            Block::Soc(_) => u[o] += alpha,
        }
    }
}

/// Lane l of each element of `v`, appended to `out`.
fn lane_of<const L: usize>(v: &[Lanes<L>], l: usize, out: &mut Vec<f64>) {
    out.extend(v.iter().map(|x| x.0[l]));
}

impl<const L: usize> Work<L> {
    /// Sizes every buffer for `n` variables and `m` rows and copies the programs in, one per
    /// lane (all of the same shape).
    fn load(&mut self, progs: &[&DenseProgram]) {
        debug_assert_eq!(progs.len(), L);
        let (n, m) = (progs[0].n, progs[0].m());
        for v in [
            &mut self.x,
            &mut self.x1,
            &mut self.dx,
            &mut self.dx_a,
            &mut self.rx,
            &mut self.tmp_n,
            &mut self.r1,
            &mut self.neg_c,
            &mut self.zeros_n,
            &mut self.xd,
            &mut self.c,
        ] {
            v.clear();
            v.resize(n, Lanes::default());
        }
        for v in [
            &mut self.s,
            &mut self.z,
            &mut self.lambda,
            &mut self.w,
            &mut self.z1,
            &mut self.dz,
            &mut self.ds,
            &mut self.dz_a,
            &mut self.ds_a,
            &mut self.rz,
            &mut self.r4,
            &mut self.tmp_m,
            &mut self.tmp_m2,
            &mut self.d_s,
            &mut self.r2,
            &mut self.wr4,
            &mut self.a1,
            &mut self.a2,
            &mut self.corr,
            &mut self.zeros_m,
            &mut self.h,
        ] {
            v.clear();
            v.resize(m, Lanes::default());
        }
        for v in [&mut self.gs, &mut self.g] {
            v.clear();
            v.resize(m * n, Lanes::default());
        }
        self.chol.clear();
        self.chol.resize(n * n, Lanes::default());
        self.r_inv.clear();
        self.r_inv.resize(n, Lanes::default());
        self.eta.clear();
        for (l, p) in progs.iter().enumerate() {
            for (d, v) in self.c.iter_mut().zip(&p.c) {
                d.0[l] = *v;
            }
            for (d, v) in self.h.iter_mut().zip(&p.h) {
                d.0[l] = *v;
            }
            for (d, v) in self.g.iter_mut().zip(&p.g) {
                d.0[l] = *v;
            }
        }
    }

    /// Nesterov–Todd scaling W of (s, z): W z = W⁻¹ s = λ. Nonneg: W = diag(√(s/z)).
    /// Second-order: W = η W̄, W̄ = [[w₀, w₁ᵀ], [w₁, I + w₁w₁ᵀ/(1 + w₀)]] with
    /// w̄ = (s̄ + J z̄)/(2γ), s̄ = s/√(sᵀJs), z̄ = z/√(zᵀJz), γ² = (1 + s̄ᵀz̄)/2,
    /// η = (sᵀJs / zᵀJz)^{1/4}; then W̄² = 2w̄w̄ᵀ − J and W² z = s. False in a lane whose s or
    /// z has left the cone's interior.
    #[inline(always)]
    fn nt_scaling(&mut self, blocks: &[Block]) -> Mask<L> {
        let mut ok = [true; L];
        self.eta.clear();
        for (b, o) in block_rows(blocks) {
            match b {
                Block::Nonneg(k) => {
                    for i in o..o + k {
                        self.w[i] = (self.s[i] / self.z[i]).sqrt();
                    }
                }
                Block::Soc(k) => {
                    let (s, z) = (&self.s[o..o + k], &self.z[o..o + k]);
                    // (u₀ − ‖u₁‖)(u₀ + ‖u₁‖): fewer cancellations than u₀² − ‖u₁‖²
                    let (n1s, n1z) = (norm(&s[1..]), norm(&z[1..]));
                    let sjs = (s[0] - n1s) * (s[0] + n1s);
                    let zjz = (z[0] - n1z) * (z[0] + n1z);
                    for l in 0..L {
                        ok[l] &= sjs.0[l] > 0.0 && zjz.0[l] > 0.0;
                    }
                    let (ns, nz) = (sjs.sqrt(), zjz.sqrt());
                    let sz = dot(s, z) / (ns * nz);
                    let two_gamma = ((sz + 1.0) / 2.0).sqrt() * 2.0;
                    self.w[o] = (s[0] / ns + z[0] / nz) / two_gamma;
                    for i in 1..k {
                        self.w[o + i] = (s[i] / ns - z[i] / nz) / two_gamma;
                    }
                    self.eta.push((sjs / zjz).sqrt().sqrt());
                }
            }
        }
        ok
    }

    /// out = W v (inverse: W⁻¹ v), blockwise.
    #[inline(always)]
    fn apply_w(&self, blocks: &[Block], v: &[Lanes<L>], out: &mut [Lanes<L>], inverse: bool) {
        let mut soc = 0;
        for (b, o) in block_rows(blocks) {
            match b {
                Block::Nonneg(k) => {
                    if inverse {
                        for i in o..o + k {
                            out[i] = v[i] / self.w[i];
                        }
                    } else {
                        for i in o..o + k {
                            out[i] = v[i] * self.w[i];
                        }
                    }
                }
                Block::Soc(k) => {
                    let eta = self.eta[soc];
                    soc += 1;
                    let w = &self.w[o..o + k];
                    let scale = if inverse {
                        Lanes::splat(1.0) / eta
                    } else {
                        eta
                    };
                    // W̄⁻¹ = J W̄ J: flip the sign of w₁
                    let w1v1 = dot(&w[1..], &v[o + 1..o + k]);
                    let v0 = v[o];
                    let (head, coef) = if inverse {
                        (w[0] * v0 - w1v1, -v0 + w1v1 / (w[0] + 1.0))
                    } else {
                        (w[0] * v0 + w1v1, v0 + w1v1 / (w[0] + 1.0))
                    };
                    out[o] = scale * head;
                    for i in 1..k {
                        out[o + i] = scale * (v[o + i] + coef * w[i]);
                    }
                }
            }
        }
    }

    /// gs = W⁻¹ G for G row-major m × n, whole rows at a time.
    #[inline(always)]
    fn scale_rows(&mut self, blocks: &[Block], n: usize) {
        let g = &self.g;
        let mut soc = 0;
        for (b, o) in block_rows(blocks) {
            match b {
                Block::Nonneg(k) => {
                    for i in o..o + k {
                        let inv = Lanes::splat(1.0) / self.w[i];
                        for j in 0..n {
                            self.gs[i * n + j] = g[i * n + j] * inv;
                        }
                    }
                }
                Block::Soc(k) => {
                    // W⁻¹ = (1/η) J W̄ J: row₀ = (w₀ g₀ − Σ wᵢ gᵢ)/η,
                    // rowᵢ = (gᵢ + (−g₀ + (Σ wⱼ gⱼ)/(1 + w₀)) wᵢ)/η
                    let inv_eta = Lanes::splat(1.0) / self.eta[soc];
                    soc += 1;
                    let w = &self.w[o..o + k];
                    let sum = &mut self.tmp_n;
                    sum.iter_mut().for_each(|v| *v = Lanes::default());
                    for i in 1..k {
                        axpy(w[i], &g[(o + i) * n..(o + i + 1) * n], sum);
                    }
                    let g0 = &g[o * n..(o + 1) * n];
                    for j in 0..n {
                        self.gs[o * n + j] = inv_eta * (w[0] * g0[j] - sum[j]);
                    }
                    let d = Lanes::splat(1.0) / (w[0] + 1.0);
                    for i in 1..k {
                        let gi = &g[(o + i) * n..(o + i + 1) * n];
                        for j in 0..n {
                            self.gs[(o + i) * n + j] =
                                inv_eta * (gi[j] + (d * sum[j] - g0[j]) * w[i]);
                        }
                    }
                }
            }
        }
    }

    /// Forms W⁻¹G and the factor of Gᵀ W⁻² G. False in a lane with non-finite data.
    #[inline(always)]
    fn factor(&mut self, blocks: &[Block], n: usize, m: usize) -> Mask<L> {
        self.scale_rows(blocks, n);
        // H = Gᵀ W⁻² G = (W⁻¹G)ᵀ (W⁻¹G) = Rᵀ R from a Householder QR of W⁻¹G: the factor of H
        // without forming H, whose condition number is the square of W⁻¹G's
        let qr = &mut self.qr;
        qr.clear();
        qr.resize(m * n, Lanes::default());
        let mut scale = Lanes::<L>::default();
        for (i, row) in self.gs.chunks_exact(n).enumerate() {
            for (j, &v) in row.iter().enumerate() {
                qr[j * m + i] = v;
                // not f64::max: its NaN rules cost more than the comparison; a NaN or an
                // infinity shows in R's diagonal, checked below
                for l in 0..L {
                    let a = v.0[l].abs();
                    if a > scale.0[l] {
                        scale.0[l] = a;
                    }
                }
            }
        }
        let mut ok = [true; L];
        for l in 0..L {
            ok[l] = scale.0[l].is_finite() && scale.0[l] != 0.0;
        }
        let floor = scale * 1e-14;
        let r = &mut self.chol;
        for k in 0..n {
            let (head, tail) = qr.split_at_mut((k + 1) * m);
            let col = &mut head[k * m..];
            let nrm = norm(&col[k..]);
            let alpha = Lanes::select(col[k].test(Lanes::default(), |a, b| a > b), -nrm, nrm);
            // R_kk = α; keep H positive definite when W⁻¹G is (numerically) rank deficient
            let r_kk = Lanes::select(alpha.map(f64::abs).test(floor, |a, b| a < b), floor, alpha);
            col[k] -= alpha;
            let vv = dot(&col[k..], &col[k..]);
            // reflect the other columns, in each lane with a reflector (α ≠ 0, vᵀv > 0)
            let mut two_over = Lanes::default();
            for l in 0..L {
                if alpha.0[l] != 0.0 && vv.0[l] > 0.0 {
                    two_over.0[l] = 2.0 / vv.0[l];
                }
            }
            let v = &col[k..m];
            for jj in 0..n - k - 1 {
                let other = &mut tail[jj * m + k..(jj + 1) * m];
                let f = dot(v, other) * two_over;
                axpy(-f, v, other);
            }
            // R row-major: the solves then run along contiguous rows
            for l in 0..L {
                ok[l] &= r_kk.0[l].is_finite();
            }
            r[k * n + k] = r_kk;
            self.r_inv[k] = Lanes::splat(1.0) / r_kk;
            for jj in 0..n - k - 1 {
                r[k * n + k + 1 + jj] = tail[jj * m + k];
            }
        }
        ok
    }

    /// x ← H⁻¹ x with H = Rᵀ R (R upper triangular, row-major).
    #[inline(always)]
    fn solve_normal(&self, n: usize, x: &mut [Lanes<L>]) {
        let (r, inv) = (&self.chol, &self.r_inv);
        // Rᵀ y = x, by columns of Rᵀ = rows of R
        for k in 0..n {
            let row = &r[k * n..(k + 1) * n];
            let y = x[k] * inv[k];
            x[k] = y;
            axpy(-y, &row[k + 1..], &mut x[k + 1..]);
        }
        // R x = y, by rows
        for i in (0..n).rev() {
            let row = &r[i * n..(i + 1) * n];
            x[i] = (x[i] - dot(&row[i + 1..], &x[i + 1..])) * inv[i];
        }
    }

    /// Solves [[0, Gᵀ], [G, −W²]] [x; z] = [a; b] with the current factorization: in scaled
    /// form Ĝᵀζ = a, Ĝx − ζ = W⁻¹b (Ĝ = W⁻¹G, ζ = Wz), with `passes` − 1 steps of iterative
    /// refinement (corrected semi-normal equations) on the first equation (the second holds by
    /// construction of ζ).
    #[allow(clippy::too_many_arguments)]
    #[inline(always)]
    fn solve_kkt(
        &mut self,
        blocks: &[Block],
        n: usize,
        a: &[Lanes<L>],
        b: &[Lanes<L>],
        x: &mut [Lanes<L>],
        z: &mut [Lanes<L>],
        passes: usize,
    ) {
        let m = b.len();
        let mut t = std::mem::take(&mut self.tmp_m);
        let mut zeta = std::mem::take(&mut self.tmp_m2);
        let mut r = std::mem::take(&mut self.tmp_n);
        self.apply_w(blocks, b, &mut t, true);
        for xj in x.iter_mut() {
            *xj = Lanes::default();
        }
        for i in 0..m {
            zeta[i] = -t[i];
        }
        for _ in 0..passes {
            // r = a − Ĝᵀζ; x += H⁻¹ r; ζ = Ĝx − t
            r.copy_from_slice(a);
            for i in 0..m {
                axpy(-zeta[i], &self.gs[i * n..(i + 1) * n], &mut r);
            }
            self.solve_normal(n, &mut r);
            for j in 0..n {
                x[j] += r[j];
            }
            for i in 0..m {
                zeta[i] = dot(&self.gs[i * n..(i + 1) * n], x) - t[i];
            }
        }
        self.apply_w(blocks, &zeta, z, true);
        self.tmp_m = t;
        self.tmp_m2 = zeta;
        self.tmp_n = r;
    }
}

/// Solves `p` (see the module doc). Never panics on the problem's account: a failure is a status.
pub fn solve(
    p: &DenseProgram,
    ws: &mut DenseWorkspace,
    settings: &DenseSettings,
    out: &mut DenseSolution,
) {
    ws.one.load(&[p]);
    run_fastest(
        &p.blocks,
        p.n,
        &mut ws.one,
        settings,
        std::slice::from_mut(out),
    );
}

/// Solves every program of `progs` into `outs` (same order), those of the same shape [`LANES`]
/// at a time in lockstep; each answer is bit for bit what [`solve`] gives for it alone.
pub fn solve_many(
    progs: &[&DenseProgram],
    ws: &mut DenseWorkspace,
    settings: &DenseSettings,
    outs: &mut [DenseSolution],
) {
    assert_eq!(progs.len(), outs.len(), "one solution per program");
    let order = &mut ws.order;
    order.clear();
    order.extend(0..progs.len());
    // same shape next to each other, in input order within a shape
    order.sort_by(|&a, &b| {
        let (pa, pb) = (progs[a], progs[b]);
        (pa.n, pa.m(), &pa.blocks)
            .cmp(&(pb.n, pb.m(), &pb.blocks))
            .then(a.cmp(&b))
    });
    let mut start = 0;
    while start < ws.order.len() {
        let first = progs[ws.order[start]];
        let mut end = start + 1;
        while end < ws.order.len() && end - start < LANES && same_shape(progs[ws.order[end]], first)
        {
            end += 1;
        }
        let chunk = &ws.order[start..end];
        // a full batch; what is left of a shape in a batch padded with copies of its last
        // program (lanes are independent, so the copies change nothing), or alone
        match chunk.len() {
            1 => {
                let i = chunk[0];
                ws.one.load(&[progs[i]]);
                let out = std::slice::from_mut(&mut outs[i]);
                run_fastest(&first.blocks, first.n, &mut ws.one, settings, out);
            }
            2..=FEW => batch(&mut ws.few, progs, chunk, settings, outs, &mut ws.lanes_few),
            _ => batch(
                &mut ws.many,
                progs,
                chunk,
                settings,
                outs,
                &mut ws.lanes_many,
            ),
        }
        start = end;
    }
}

/// Programs `chunk` (indices into `progs`, at most L, of one shape) in one lockstep batch, the
/// lanes beyond them padded with the last one; answers into `outs`.
fn batch<const L: usize>(
    work: &mut Work<L>,
    progs: &[&DenseProgram],
    chunk: &[usize],
    settings: &DenseSettings,
    outs: &mut [DenseSolution],
    lanes: &mut [DenseSolution; L],
) {
    let group: [&DenseProgram; L] = std::array::from_fn(|k| progs[chunk[k.min(chunk.len() - 1)]]);
    // the callers' buffers are lent to the lanes and handed back filled
    for (k, &i) in chunk.iter().enumerate() {
        std::mem::swap(&mut lanes[k], &mut outs[i]);
    }
    work.load(&group);
    run_fastest(&group[0].blocks, group[0].n, work, settings, lanes);
    for (k, &i) in chunk.iter().enumerate() {
        std::mem::swap(&mut lanes[k], &mut outs[i]);
    }
}

fn same_shape(a: &DenseProgram, b: &DenseProgram) -> bool {
    a.n == b.n && a.blocks == b.blocks
}

/// [`run`], compiled for AVX2 where the processor has it (the same IEEE operations, so the
/// same bits, on any processor: Rust never fuses a multiply and an add on its own).
fn run_fastest<const L: usize>(
    blocks: &[Block],
    n: usize,
    ws: &mut Work<L>,
    st: &DenseSettings,
    outs: &mut [DenseSolution],
) {
    #[cfg(target_arch = "x86_64")]
    if std::arch::is_x86_feature_detected!("avx2") {
        // SAFETY: the processor has AVX2, checked just above
        unsafe { run_avx2(blocks, n, ws, st, outs) };
        return;
    }
    run(blocks, n, ws, st, outs)
}

#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2")]
unsafe fn run_avx2<const L: usize>(
    blocks: &[Block],
    n: usize,
    ws: &mut Work<L>,
    st: &DenseSettings,
    outs: &mut [DenseSolution],
) {
    run(blocks, n, ws, st, outs)
}

/// The interior-point iterations of L programs of one shape (`blocks`, `n` variables) loaded
/// in `ws`, lane l's answer into `outs[l]` when it finishes.
#[inline(always)]
fn run<const L: usize>(
    blocks: &[Block],
    n: usize,
    ws: &mut Work<L>,
    st: &DenseSettings,
    outs: &mut [DenseSolution],
) {
    let m = ws.h.len();
    let degree: usize = blocks.iter().map(|b| b.degree()).sum();
    let mut done = [false; L];
    let mut iters = [0u32; L];
    // a lane ends: its answer out, its iterate frozen from then on
    let end = |ws: &Work<L>,
               l: usize,
               status: Status,
               tau: f64,
               it: u32,
               out: &mut DenseSolution,
               done: &mut bool| {
        finish(ws, l, tau, status, out);
        out.iterations = it;
        *done = true;
    };
    for l in 0..L {
        let finite = |v: &[Lanes<L>]| v.iter().all(|x| x.0[l].is_finite());
        if !(finite(&ws.g) && finite(&ws.h) && finite(&ws.c)) {
            end(
                ws,
                l,
                Status::SetupError,
                1.0,
                0,
                &mut outs[l],
                &mut done[l],
            );
        }
    }

    // start: W = I; x = argmin ‖Gx − h‖, s = h − Gx; z = least-norm solution of Gᵀz = −c;
    // then both pushed into the cone's interior
    ws.w.iter_mut().for_each(|v| *v = Lanes::splat(1.0));
    ws.eta.clear();
    ws.eta.extend(
        blocks
            .iter()
            .filter(|b| matches!(b, Block::Soc(_)))
            .map(|_| Lanes::splat(1.0)),
    );
    // with W = I the SOC w̄ must be e
    for (b, o) in block_rows(blocks) {
        if let Block::Soc(k) = b {
            ws.w[o] = Lanes::splat(1.0);
            ws.w[o + 1..o + k]
                .iter_mut()
                .for_each(|v| *v = Lanes::default());
        }
    }
    let ok = ws.factor(blocks, n, m);
    for l in 0..L {
        if !ok[l] && !done[l] {
            end(
                ws,
                l,
                Status::NumericalError,
                1.0,
                0,
                &mut outs[l],
                &mut done[l],
            );
        }
    }
    if done.iter().all(|&d| d) {
        return;
    }
    let zeros_n = std::mem::take(&mut ws.zeros_n);
    let zeros_m = std::mem::take(&mut ws.zeros_m);
    let mut neg_c = std::mem::take(&mut ws.neg_c);
    let mut xd = std::mem::take(&mut ws.xd);
    let mut x = std::mem::take(&mut ws.x);
    let mut z = std::mem::take(&mut ws.z);
    let h = std::mem::take(&mut ws.h);
    ws.solve_kkt(blocks, n, &zeros_n, &h, &mut x, &mut z, 2);
    // [0 Gᵀ; G −I][x; z] = [0; h] gives Gᵀz = 0, Gx − z = h: x least squares, s = −z = h − Gx
    let mut s = std::mem::take(&mut ws.s);
    for i in 0..m {
        s[i] = -z[i];
    }
    for (a, v) in neg_c.iter_mut().zip(&ws.c) {
        *a = -*v;
    }
    ws.solve_kkt(blocks, n, &neg_c, &zeros_m, &mut xd, &mut z, 2);
    ws.h = h;
    ws.zeros_n = zeros_n;
    ws.zeros_m = zeros_m;
    ws.xd = xd;
    ws.neg_c = neg_c;
    for (u, scale) in [(&mut s, norm(&ws.h)), (&mut z, norm(&ws.c))] {
        let lo = min_eig(blocks, u);
        let push = lo.test(scale.map(|v| v.max(1.0)) * 1e-8, |a, b| a <= b);
        add_identity(blocks, u, Lanes::select(push, 1.0 - lo, Lanes::default()));
    }
    ws.x = x;
    ws.s = s;
    ws.z = z;
    let (mut tau, mut kappa) = (Lanes::<L>::splat(1.0), Lanes::<L>::splat(1.0));
    // lanes whose last step could not be taken: judged at the top of the next iteration
    let mut stalled = [false; L];

    for it in 0..=st.max_iter {
        let (rt, mu) = residuals(ws, n, tau, kappa, degree);
        let verdict = assess(ws, n, tau, st, 1.0);
        // the 100× looser verdict, only when a lane needs it (same iterate until the step)
        let needs_relaxed = it == st.max_iter || (0..L).any(|l| stalled[l] && !done[l]);
        let mut relaxed = needs_relaxed.then(|| assess(ws, n, tau, st, 100.0));
        for l in 0..L {
            if done[l] {
                continue;
            }
            if stalled[l] {
                // judge the iterate just reached, with its own residuals and τ
                let status = if tau.0[l].is_finite() && kappa.0[l].is_finite() {
                    relaxed.expect("computed for stalled lanes")[l]
                        .unwrap_or(Status::InsufficientProgress)
                } else {
                    Status::InsufficientProgress
                };
                end(
                    ws,
                    l,
                    status,
                    tau.0[l],
                    iters[l],
                    &mut outs[l],
                    &mut done[l],
                );
                continue;
            }
            iters[l] = it;
            if let Some(status) = verdict[l] {
                end(ws, l, status, tau.0[l], it, &mut outs[l], &mut done[l]);
            } else if it == st.max_iter {
                let status = relaxed.expect("computed at the last iteration")[l]
                    .unwrap_or(Status::MaxIterations);
                end(ws, l, status, tau.0[l], it, &mut outs[l], &mut done[l]);
            }
        }
        if done.iter().all(|&d| d) {
            return;
        }
        // a step that cannot be taken: accept the iterate if it meets 100× looser tolerances
        let mut give_up = |ws: &Work<L>, ok: Mask<L>, done: &mut Mask<L>| {
            for l in 0..L {
                if !ok[l] && !done[l] {
                    let r = *relaxed.get_or_insert_with(|| assess(ws, n, tau, st, 100.0));
                    let status = r[l].unwrap_or(Status::NumericalError);
                    end(ws, l, status, tau.0[l], it, &mut outs[l], &mut done[l]);
                }
            }
        };

        let ok = ws.nt_scaling(blocks);
        give_up(ws, ok, &mut done);
        let mut lambda = std::mem::take(&mut ws.lambda);
        ws.apply_w(blocks, &ws.z, &mut lambda, false);
        let ok = ws.factor(blocks, n, m);
        give_up(ws, ok, &mut done);
        if done.iter().all(|&d| d) {
            ws.lambda = lambda;
            return;
        }
        // [x1; z1] solves K [x1; z1] = [−c; h]
        let (mut x1, mut z1) = (std::mem::take(&mut ws.x1), std::mem::take(&mut ws.z1));
        let neg_c = std::mem::take(&mut ws.neg_c);
        let h = std::mem::take(&mut ws.h);
        ws.solve_kkt(blocks, n, &neg_c, &h, &mut x1, &mut z1, 1);
        ws.neg_c = neg_c;
        ws.h = h;
        let denom = kappa - tau * (dot(&ws.c, &x1) + dot(&ws.h, &z1));

        let step = Step {
            blocks,
            n,
            lambda: &lambda,
            x1: &x1,
            z1: &z1,
            rt,
            tau,
            kappa,
            denom,
        };

        // predictor
        let mut d_s = std::mem::take(&mut ws.d_s);
        jordan_product(blocks, &lambda, &lambda, &mut d_s);
        d_s.iter_mut().for_each(|v| *v = -*v);
        let (mut dx_a, mut dz_a, mut ds_a) = (
            std::mem::take(&mut ws.dx_a),
            std::mem::take(&mut ws.dz_a),
            std::mem::take(&mut ws.ds_a),
        );
        let (dtau_a, dkappa_a) =
            // the predictor only sets the centring and the second-order term: no refinement
            step.direction(ws, 1, Lanes::splat(1.0), &d_s, -tau * kappa, &mut dx_a, &mut dz_a, &mut ds_a);
        let alpha_a = step.to_boundary(ws, &ds_a, &dz_a, dtau_a, dkappa_a, 1.0);
        let sigma = alpha_a.map(|a| (1.0 - a).clamp(0.0, 1.0).powi(3));

        // corrector: d_s = −λ∘λ + σμe − (W⁻¹Δs_a)∘(WΔz_a)
        let mut a1 = std::mem::take(&mut ws.a1);
        let mut a2 = std::mem::take(&mut ws.a2);
        let mut corr = std::mem::take(&mut ws.corr);
        ws.apply_w(blocks, &ds_a, &mut a1, true);
        ws.apply_w(blocks, &dz_a, &mut a2, false);
        jordan_product(blocks, &a1, &a2, &mut corr);
        add_identity(blocks, &mut d_s, sigma * mu);
        for i in 0..m {
            d_s[i] -= corr[i];
        }
        ws.a1 = a1;
        ws.a2 = a2;
        let r5 = -tau * kappa + sigma * mu - dtau_a * dkappa_a;
        let (mut dx, mut dz, mut ds) = (
            std::mem::take(&mut ws.dx),
            std::mem::take(&mut ws.dz),
            std::mem::take(&mut ws.ds),
        );
        let (dtau, dkappa) =
            step.direction(ws, 2, 1.0 - sigma, &d_s, r5, &mut dx, &mut dz, &mut ds);
        let alpha = step.to_boundary(ws, &ds, &dz, dtau, dkappa, f64::INFINITY);
        // a finished lane does not move
        let alpha = Lanes::select(done, Lanes::default(), (alpha * 0.99).map(|a| a.min(1.0)));
        for l in 0..L {
            if done[l] {
                continue;
            }
            let a = alpha.0[l];
            for j in 0..n {
                ws.x[j].0[l] += a * dx[j].0[l];
            }
            for i in 0..m {
                ws.s[i].0[l] += a * ds[i].0[l];
                ws.z[i].0[l] += a * dz[i].0[l];
            }
            tau.0[l] += a * dtau.0[l];
            kappa.0[l] += a * dkappa.0[l];
            stalled[l] = !(tau.0[l].is_finite() && kappa.0[l].is_finite()) || a < 1e-12;
        }
        ws.corr = corr;
        ws.lambda = lambda;
        ws.x1 = x1;
        ws.z1 = z1;
        ws.d_s = d_s;
        ws.dx_a = dx_a;
        ws.dz_a = dz_a;
        ws.ds_a = ds_a;
        ws.dx = dx;
        ws.dz = dz;
        ws.ds = ds;
    }
}

/// What one iteration's Newton directions share: the scaled point λ, the solution (x1, z1) of
/// K [x1; z1] = [−c; h], r_τ, τ, κ and the denominator of Δτ.
struct Step<'a, const L: usize> {
    blocks: &'a [Block],
    n: usize,
    lambda: &'a [Lanes<L>],
    x1: &'a [Lanes<L>],
    z1: &'a [Lanes<L>],
    rt: Lanes<L>,
    tau: Lanes<L>,
    kappa: Lanes<L>,
    denom: Lanes<L>,
}

impl<const L: usize> Step<'_, L> {
    /// One Newton direction for a given centring: η (residual reduction), d_s, r5; returns
    /// (Δτ, Δκ).
    #[allow(clippy::too_many_arguments)]
    #[inline(always)]
    fn direction(
        &self,
        ws: &mut Work<L>,
        passes: usize,
        eta: Lanes<L>,
        d_s: &[Lanes<L>],
        r5: Lanes<L>,
        dx: &mut [Lanes<L>],
        dz: &mut [Lanes<L>],
        ds: &mut [Lanes<L>],
    ) -> (Lanes<L>, Lanes<L>) {
        let (blocks, n, m, tau) = (self.blocks, self.n, ws.h.len(), self.tau);
        let mut r4 = std::mem::take(&mut ws.r4);
        jordan_divide(blocks, self.lambda, d_s, &mut r4);
        let mut r1 = std::mem::take(&mut ws.r1);
        let mut r2 = std::mem::take(&mut ws.r2);
        let mut wr4 = std::mem::take(&mut ws.wr4);
        for (a, v) in r1.iter_mut().zip(&ws.rx) {
            *a = -eta * *v;
        }
        ws.apply_w(blocks, &r4, &mut wr4, false);
        for i in 0..m {
            r2[i] = -eta * ws.rz[i] - wr4[i];
        }
        let r3 = -eta * self.rt;
        ws.solve_kkt(blocks, n, &r1, &r2, dx, dz, passes);
        let dtau = (r5 - tau * r3 + tau * (dot(&ws.c, dx) + dot(&ws.h, dz))) / self.denom;
        for j in 0..n {
            dx[j] += dtau * self.x1[j];
        }
        for i in 0..m {
            dz[i] += dtau * self.z1[i];
        }
        // ds from the linearised primal residual, G dx + ds − h dτ = −η r_z, exactly (not
        // from W (r4 − W dz): with extreme scalings that loses the primal residual)
        for i in 0..m {
            ds[i] = -eta * ws.rz[i] - dot(&ws.g[i * n..(i + 1) * n], dx) + ws.h[i] * dtau;
        }
        let dkappa = r3 - dot(&ws.c, dx) - dot(&ws.h, dz);
        ws.r4 = r4;
        ws.r1 = r1;
        ws.r2 = r2;
        ws.wr4 = wr4;
        (dtau, dkappa)
    }

    /// The step to the boundary of the cone along (ds, dz, Δτ, Δκ), capped at `cap`, per lane.
    #[inline(always)]
    fn to_boundary(
        &self,
        ws: &Work<L>,
        ds: &[Lanes<L>],
        dz: &[Lanes<L>],
        dtau: Lanes<L>,
        dkappa: Lanes<L>,
        cap: f64,
    ) -> Lanes<L> {
        let blocks = self.blocks;
        let mut alpha = max_step(blocks, &ws.s, ds, cap).min(max_step(blocks, &ws.z, dz, cap));
        for l in 0..L {
            if dtau.0[l] < 0.0 {
                alpha.0[l] = alpha.0[l].min(-self.tau.0[l] / dtau.0[l]);
            }
            if dkappa.0[l] < 0.0 {
                alpha.0[l] = alpha.0[l].min(-self.kappa.0[l] / dkappa.0[l]);
            }
        }
        alpha
    }
}

/// The embedding's residuals into ws.rx = Gᵀz + cτ, ws.rz = s + Gx − hτ; returns
/// (r_τ = κ + cᵀx + hᵀz, μ = (sᵀz + τκ)/(degree + 1)).
#[inline(always)]
fn residuals<const L: usize>(
    ws: &mut Work<L>,
    n: usize,
    tau: Lanes<L>,
    kappa: Lanes<L>,
    degree: usize,
) -> (Lanes<L>, Lanes<L>) {
    let m = ws.h.len();
    for j in 0..n {
        ws.rx[j] = ws.c[j] * tau;
    }
    for i in 0..m {
        let row = &ws.g[i * n..(i + 1) * n];
        let zi = ws.z[i];
        for j in 0..n {
            ws.rx[j] += row[j] * zi;
        }
        ws.rz[i] = ws.s[i] + dot(row, &ws.x) - ws.h[i] * tau;
    }
    let rt = kappa + dot(&ws.c, &ws.x) + dot(&ws.h, &ws.z);
    let mu = (dot(&ws.s, &ws.z) + tau * kappa) / (degree as f64 + 1.0);
    (rt, mu)
}

/// Per lane, whether the current iterate (residuals in ws) is optimal or a certificate, with
/// the tolerances multiplied by `relax` (> 1 gives the "almost" statuses). Normalisations as
/// clarabel's: primal residual by max(1, ‖h‖ + ‖x‖ + ‖s‖), dual by max(1, ‖c‖ + ‖x‖ + ‖z‖).
#[inline(always)]
fn assess<const L: usize>(
    ws: &Work<L>,
    n: usize,
    tau: Lanes<L>,
    st: &DenseSettings,
    relax: f64,
) -> [Option<Status>; L] {
    let m = ws.h.len();
    let (nx, ns, nz) = (norm(&ws.x) / tau, norm(&ws.s) / tau, norm(&ws.z) / tau);
    let cx = dot(&ws.c, &ws.x);
    let hz = dot(&ws.h, &ws.z);
    let pres = norm(&ws.rz) / tau;
    let dres = norm(&ws.rx) / tau;
    let (nh, nc) = (norm(&ws.h), norm(&ws.c));
    // certificates: Gᵀz = 0, hᵀz < 0 (primal infeasible); Gx + s = 0, cᵀx < 0 (unbounded)
    // Gᵀz = r_x − cτ and Gx + s = r_z + hτ, from the residuals already formed
    let mut gz = Lanes::<L>::default();
    for j in 0..n {
        let v = ws.rx[j] - ws.c[j] * tau;
        gz += v * v;
    }
    let gz = gz.sqrt();
    let mut gxs = Lanes::<L>::default();
    for i in 0..m {
        let v = ws.rz[i] + ws.h[i] * tau;
        gxs += v * v;
    }
    let gxs = gxs.sqrt();
    let almost = relax > 1.0;
    let mut out = [None; L];
    for l in 0..L {
        let (pcost, dcost) = (cx.0[l] / tau.0[l], -hz.0[l] / tau.0[l]);
        let gap = (pcost - dcost).abs();
        let gap_ok = gap <= relax * st.tol_gap_abs
            || gap <= relax * st.tol_gap_rel * pcost.abs().min(dcost.abs());
        if pres.0[l] <= relax * st.tol_feas * (1.0 + nh.0[l] + nx.0[l] + ns.0[l])
            && dres.0[l] <= relax * st.tol_feas * (1.0 + nc.0[l] + nx.0[l] + nz.0[l])
            && gap_ok
        {
            out[l] = Some(if almost {
                Status::AlmostOptimal
            } else {
                Status::Optimal
            });
        } else if hz.0[l] < 0.0 && gz.0[l] / -hz.0[l] <= relax * st.tol_infeas * nc.0[l].max(1.0) {
            out[l] = Some(if almost {
                Status::AlmostInfeasible
            } else {
                Status::Infeasible
            });
        } else if cx.0[l] < 0.0 && gxs.0[l] / -cx.0[l] <= relax * st.tol_infeas * nh.0[l].max(1.0) {
            out[l] = Some(if almost {
                Status::AlmostUnbounded
            } else {
                Status::Unbounded
            });
        }
    }
    out
}

/// Lane l's iterate, scaled into the answer `status` stands for, into `out`.
fn finish<const L: usize>(
    ws: &Work<L>,
    l: usize,
    tau: f64,
    status: Status,
    out: &mut DenseSolution,
) {
    out.status = Some(status);
    for v in [&mut out.x, &mut out.s, &mut out.z] {
        v.clear();
    }
    lane_of(&ws.x, l, &mut out.x);
    lane_of(&ws.s, l, &mut out.s);
    lane_of(&ws.z, l, &mut out.z);
    match status {
        Status::Optimal | Status::AlmostOptimal => {
            for v in out
                .x
                .iter_mut()
                .chain(out.s.iter_mut())
                .chain(out.z.iter_mut())
            {
                *v /= tau;
            }
        }
        Status::Infeasible | Status::AlmostInfeasible => {
            let k = -1.0 / dot(&ws.h, &ws.z).0[l];
            out.z.iter_mut().for_each(|v| *v *= k);
        }
        Status::Unbounded | Status::AlmostUnbounded => {
            let k = -1.0 / dot(&ws.c, &ws.x).0[l];
            out.x.iter_mut().for_each(|v| *v *= k);
        }
        _ => {}
    }
}
