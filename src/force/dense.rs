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
//! predictor, which only sets the centring, nor for the embedding's (−c, h) solve). The workspace's buffers are owned by the caller and reused from problem to
//! problem: a solve allocates nothing once they have grown. Checked against clarabel on every
//! problem type in `tests/dense_solver.rs`.

use super::program::Status;

/// One cone block of the rows, in row order.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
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

/// Per-solve buffers (the "data" of a solve; the program is the "model").
#[derive(Debug, Default)]
pub struct DenseWorkspace {
    x: Vec<f64>,
    s: Vec<f64>,
    z: Vec<f64>,
    lambda: Vec<f64>,
    /// Nesterov–Todd scaling: per non-negative row √(s/z); per second-order block its
    /// normalised scaling point w̄ (w̄ᵀJw̄ = 1) in the rows, and η per block in `eta`.
    w: Vec<f64>,
    eta: Vec<f64>,
    /// W⁻¹ G, row-major m × n.
    gs: Vec<f64>,
    /// Upper factor R of Gᵀ W⁻² G = Rᵀ R, row-major n × n.
    chol: Vec<f64>,
    /// 1 / R_kk: the solves multiply instead of divide.
    r_inv: Vec<f64>,
    /// Householder QR of W⁻¹G, column-major.
    qr: Vec<f64>,
    x1: Vec<f64>,
    z1: Vec<f64>,
    dx: Vec<f64>,
    dz: Vec<f64>,
    ds: Vec<f64>,
    dx_a: Vec<f64>,
    dz_a: Vec<f64>,
    ds_a: Vec<f64>,
    rx: Vec<f64>,
    rz: Vec<f64>,
    r4: Vec<f64>,
    tmp_m: Vec<f64>,
    tmp_m2: Vec<f64>,
    tmp_n: Vec<f64>,
    d_s: Vec<f64>,
    // right-hand sides and products of one iteration, kept so a solve allocates nothing
    r1: Vec<f64>,
    r2: Vec<f64>,
    wr4: Vec<f64>,
    a1: Vec<f64>,
    a2: Vec<f64>,
    corr: Vec<f64>,
    neg_c: Vec<f64>,
    zeros_n: Vec<f64>,
    zeros_m: Vec<f64>,
    xd: Vec<f64>,
}

/// aᵀb with four independent partial sums (a fixed order, so results do not depend on
/// threads, and one the compiler can vectorise).
#[inline]
fn dot(a: &[f64], b: &[f64]) -> f64 {
    let n = a.len().min(b.len());
    let (a, b) = (&a[..n], &b[..n]);
    if n < 4 {
        // the second-order cones of contacts have 2 or 3 tangential rows: the same sum as
        // below (all of it in the tail), without the chunking
        let mut tail = 0.0;
        for i in 0..n {
            tail += a[i] * b[i];
        }
        return tail;
    }
    let mut acc = [0.0f64; 4];
    let (ca, cb) = (a.chunks_exact(4), b.chunks_exact(4));
    let (ra, rb) = (ca.remainder(), cb.remainder());
    for (x, y) in ca.zip(cb) {
        for k in 0..4 {
            acc[k] += x[k] * y[k];
        }
    }
    let mut tail = 0.0;
    for (x, y) in ra.iter().zip(rb) {
        tail += x * y;
    }
    (acc[0] + acc[1]) + (acc[2] + acc[3]) + tail
}

/// y += α x.
fn axpy(alpha: f64, x: &[f64], y: &mut [f64]) {
    for (yi, xi) in y.iter_mut().zip(x) {
        *yi += alpha * xi;
    }
}

fn norm(a: &[f64]) -> f64 {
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

/// Largest α ≥ 0 (capped at `cap`) with u + α d in the cone.
fn max_step(blocks: &[Block], u: &[f64], d: &[f64], cap: f64) -> f64 {
    let mut alpha = cap;
    for (b, o) in block_rows(blocks) {
        match b {
            Block::Nonneg(k) => {
                for i in o..o + k {
                    if d[i] < 0.0 {
                        alpha = alpha.min(-u[i] / d[i]);
                    }
                }
            }
            Block::Soc(k) => {
                let (u0, u1, d0, d1) = (u[o], &u[o + 1..o + k], d[o], &d[o + 1..o + k]);
                // q(α) = (u0 + α d0)² − ‖u1 + α d1‖² = a α² + b α + c, c > 0 (u interior)
                // the three sums in one pass (the blocks are short)
                let (mut dd, mut ud, mut uu) = (0.0, 0.0, 0.0);
                for (x, y) in u1.iter().zip(d1) {
                    dd += y * y;
                    ud += x * y;
                    uu += x * x;
                }
                let a = d0 * d0 - dd;
                let bq = 2.0 * (u0 * d0 - ud);
                let cq = (u0 * u0 - uu).max(0.0);
                let mut root = f64::INFINITY;
                let disc = bq * bq - 4.0 * a * cq;
                if a.abs() <= f64::EPSILON * (bq.abs() + cq) {
                    if bq < 0.0 {
                        root = -cq / bq;
                    }
                } else if disc >= 0.0 {
                    // stable roots
                    let sq = disc.sqrt();
                    let qq = -0.5 * (bq + bq.signum() * sq);
                    let r1 = qq / a;
                    let r2 = if qq != 0.0 { cq / qq } else { f64::INFINITY };
                    for r in [r1, r2] {
                        if r > 0.0 && r < root {
                            root = r;
                        }
                    }
                }
                // the first coordinate must stay non-negative too
                if d0 < 0.0 {
                    root = root.min(-u0 / d0);
                }
                alpha = alpha.min(root);
            }
        }
    }
    alpha.max(0.0)
}

/// Jordan product u ∘ v, blockwise, into out.
fn jordan_product(blocks: &[Block], u: &[f64], v: &[f64], out: &mut [f64]) {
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
fn jordan_divide(blocks: &[Block], u: &[f64], v: &[f64], out: &mut [f64]) {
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
fn min_eig(blocks: &[Block], u: &[f64]) -> f64 {
    let mut lo = f64::INFINITY;
    for (b, o) in block_rows(blocks) {
        match b {
            Block::Nonneg(k) => u[o..o + k].iter().for_each(|&v| lo = lo.min(v)),
            Block::Soc(k) => lo = lo.min(u[o] - norm(&u[o + 1..o + k])),
        }
    }
    lo
}

/// u += α e (e the cone's identity).
fn add_identity(blocks: &[Block], u: &mut [f64], alpha: f64) {
    for (b, o) in block_rows(blocks) {
        match b {
            Block::Nonneg(k) => u[o..o + k].iter_mut().for_each(|v| *v += alpha),
            Block::Soc(_) => u[o] += alpha,
        }
    }
}

impl DenseWorkspace {
    fn resize(&mut self, n: usize, m: usize) {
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
        ] {
            v.clear();
            v.resize(n, 0.0);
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
        ] {
            v.clear();
            v.resize(m, 0.0);
        }
        self.gs.clear();
        self.gs.resize(m * n, 0.0);
        self.chol.clear();
        self.chol.resize(n * n, 0.0);
        self.r_inv.clear();
        self.r_inv.resize(n, 0.0);
        self.eta.clear();
    }

    /// Nesterov–Todd scaling W of (s, z): W z = W⁻¹ s = λ. Nonneg: W = diag(√(s/z)).
    /// Second-order: W = η W̄, W̄ = [[w₀, w₁ᵀ], [w₁, I + w₁w₁ᵀ/(1 + w₀)]] with
    /// w̄ = (s̄ + J z̄)/(2γ), s̄ = s/√(sᵀJs), z̄ = z/√(zᵀJz), γ² = (1 + s̄ᵀz̄)/2,
    /// η = (sᵀJs / zᵀJz)^{1/4}; then W̄² = 2w̄w̄ᵀ − J and W² z = s.
    fn nt_scaling(&mut self, blocks: &[Block]) -> bool {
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
                    if !(sjs > 0.0 && zjz > 0.0) {
                        return false;
                    }
                    let (ns, nz) = (sjs.sqrt(), zjz.sqrt());
                    let sz = dot(s, z) / (ns * nz);
                    let gamma = ((1.0 + sz) / 2.0).sqrt();
                    self.w[o] = (s[0] / ns + z[0] / nz) / (2.0 * gamma);
                    for i in 1..k {
                        self.w[o + i] = (s[i] / ns - z[i] / nz) / (2.0 * gamma);
                    }
                    self.eta.push((sjs / zjz).sqrt().sqrt());
                }
            }
        }
        true
    }

    /// out = W v (inverse: W⁻¹ v), blockwise.
    fn apply_w(&self, blocks: &[Block], v: &[f64], out: &mut [f64], inverse: bool) {
        let mut soc = 0;
        for (b, o) in block_rows(blocks) {
            match b {
                Block::Nonneg(k) => {
                    for i in o..o + k {
                        out[i] = if inverse {
                            v[i] / self.w[i]
                        } else {
                            v[i] * self.w[i]
                        };
                    }
                }
                Block::Soc(k) => {
                    let eta = self.eta[soc];
                    soc += 1;
                    let w = &self.w[o..o + k];
                    let sign = if inverse { -1.0 } else { 1.0 };
                    let scale = if inverse { 1.0 / eta } else { eta };
                    // W̄⁻¹ = J W̄ J: flip the sign of w₁
                    let w1v1 = dot(&w[1..], &v[o + 1..o + k]);
                    let v0 = v[o];
                    out[o] = scale * (w[0] * v0 + sign * w1v1);
                    let coef = sign * v0 + w1v1 / (1.0 + w[0]);
                    for i in 1..k {
                        out[o + i] = scale * (v[o + i] + coef * w[i]);
                    }
                }
            }
        }
    }

    /// gs = W⁻¹ G for G row-major m × n, whole rows at a time.
    fn scale_rows(&mut self, blocks: &[Block], g: &[f64], n: usize) {
        let mut soc = 0;
        for (b, o) in block_rows(blocks) {
            match b {
                Block::Nonneg(k) => {
                    for i in o..o + k {
                        let inv = 1.0 / self.w[i];
                        for j in 0..n {
                            self.gs[i * n + j] = g[i * n + j] * inv;
                        }
                    }
                }
                Block::Soc(k) => {
                    // W⁻¹ = (1/η) J W̄ J: row₀ = (w₀ g₀ − Σ wᵢ gᵢ)/η,
                    // rowᵢ = (gᵢ + (−g₀ + (Σ wⱼ gⱼ)/(1 + w₀)) wᵢ)/η
                    let inv_eta = 1.0 / self.eta[soc];
                    soc += 1;
                    let w = &self.w[o..o + k];
                    let mut sum = std::mem::take(&mut self.tmp_n);
                    sum.iter_mut().for_each(|v| *v = 0.0);
                    for i in 1..k {
                        axpy(w[i], &g[(o + i) * n..(o + i + 1) * n], &mut sum);
                    }
                    let g0 = &g[o * n..(o + 1) * n];
                    for j in 0..n {
                        self.gs[o * n + j] = inv_eta * (w[0] * g0[j] - sum[j]);
                    }
                    let d = 1.0 / (1.0 + w[0]);
                    for i in 1..k {
                        let gi = &g[(o + i) * n..(o + i + 1) * n];
                        for j in 0..n {
                            self.gs[(o + i) * n + j] =
                                inv_eta * (gi[j] + (-g0[j] + d * sum[j]) * w[i]);
                        }
                    }
                    self.tmp_n = sum;
                }
            }
        }
    }

    /// Forms W⁻¹G and the factor of Gᵀ W⁻² G. False on non-finite data.
    fn factor(&mut self, p: &DenseProgram) -> bool {
        let (n, m) = (p.n, p.m());
        self.scale_rows(&p.blocks, &p.g, n);
        // H = Gᵀ W⁻² G = (W⁻¹G)ᵀ (W⁻¹G) = Rᵀ R from a Householder QR of W⁻¹G: the factor of H
        // without forming H, whose condition number is the square of W⁻¹G's
        let qr = &mut self.qr;
        qr.clear();
        qr.resize(m * n, 0.0);
        let mut scale = 0.0f64;
        for (i, row) in self.gs.chunks_exact(n).enumerate() {
            for (j, &v) in row.iter().enumerate() {
                qr[j * m + i] = v;
                // not f64::max: its NaN rules cost more than the comparison; a NaN or an
                // infinity shows in R's diagonal, checked below
                let a = v.abs();
                if a > scale {
                    scale = a;
                }
            }
        }
        if !(scale.is_finite()) || scale == 0.0 {
            return false;
        }
        let l = &mut self.chol;
        for k in 0..n {
            let (head, tail) = qr.split_at_mut((k + 1) * m);
            let col = &mut head[k * m..];
            let nrm = norm(&col[k..]);
            let alpha = if col[k] > 0.0 { -nrm } else { nrm };
            // R_kk = α; keep H positive definite when W⁻¹G is (numerically) rank deficient
            let r_kk = if alpha.abs() < 1e-14 * scale {
                1e-14 * scale
            } else {
                alpha
            };
            if alpha != 0.0 {
                col[k] -= alpha;
                let vv = dot(&col[k..], &col[k..]);
                if vv > 0.0 {
                    let v = &col[k..m];
                    for jj in 0..n - k - 1 {
                        let other = &mut tail[jj * m + k..(jj + 1) * m];
                        let f = 2.0 * dot(v, other) / vv;
                        axpy(-f, v, other);
                    }
                }
            }
            // R row-major: the solves then run along contiguous rows
            if !r_kk.is_finite() {
                return false;
            }
            l[k * n + k] = r_kk;
            self.r_inv[k] = 1.0 / r_kk;
            for jj in 0..n - k - 1 {
                l[k * n + k + 1 + jj] = tail[jj * m + k];
            }
        }
        true
    }

    /// x ← H⁻¹ x with H = Rᵀ R (R upper triangular, row-major).
    fn solve_normal(&self, n: usize, x: &mut [f64]) {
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
    /// form Ĝᵀζ = a, Ĝx − ζ = W⁻¹b (Ĝ = W⁻¹G, ζ = Wz), then one step of iterative refinement (corrected semi-normal equations)
    /// on the first equation (the second holds by construction of ζ).
    fn solve_kkt(&mut self, p: &DenseProgram, a: &[f64], b: &[f64], x: &mut [f64], z: &mut [f64]) {
        self.solve_kkt_passes(p, a, b, x, z, 2);
    }

    /// [`Self::solve_kkt`] with `passes` − 1 refinement steps.
    fn solve_kkt_passes(
        &mut self,
        p: &DenseProgram,
        a: &[f64],
        b: &[f64],
        x: &mut [f64],
        z: &mut [f64],
        passes: usize,
    ) {
        let (n, m) = (p.n, p.m());
        let mut t = std::mem::take(&mut self.tmp_m);
        let mut zeta = std::mem::take(&mut self.tmp_m2);
        let mut r = std::mem::take(&mut self.tmp_n);
        self.apply_w(&p.blocks, b, &mut t, true);
        for j in 0..n {
            x[j] = 0.0;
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
        self.apply_w(&p.blocks, &zeta, z, true);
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
    let (n, m) = (p.n, p.m());
    ws.resize(n, m);
    out.x.clear();
    out.s.clear();
    out.z.clear();
    out.iterations = 0;
    let status = run(p, ws, settings, &mut out.iterations);
    out.status = Some(status);
    out.x.extend_from_slice(&ws.x);
    out.s.extend_from_slice(&ws.s);
    out.z.extend_from_slice(&ws.z);
}

fn run(p: &DenseProgram, ws: &mut DenseWorkspace, st: &DenseSettings, iters: &mut u32) -> Status {
    let (n, m) = (p.n, p.m());
    let blocks = &p.blocks;
    if p.g.len() != m * n
        || p.c.len() != n
        || p.g.iter().chain(&p.h).chain(&p.c).any(|v| !v.is_finite())
    {
        return Status::SetupError;
    }
    let degree: usize = blocks.iter().map(|b| b.degree()).sum();

    // start: W = I; x = argmin ‖Gx − h‖, s = h − Gx; z = least-norm solution of Gᵀz = −c;
    // then both pushed into the cone's interior
    ws.w.iter_mut().for_each(|v| *v = 1.0);
    ws.eta.clear();
    ws.eta.extend(
        blocks
            .iter()
            .filter(|b| matches!(b, Block::Soc(_)))
            .map(|_| 1.0),
    );
    // with W = I the SOC w̄ must be e
    for (b, o) in block_rows(blocks) {
        if let Block::Soc(k) = b {
            ws.w[o] = 1.0;
            ws.w[o + 1..o + k].iter_mut().for_each(|v| *v = 0.0);
        }
    }
    if !ws.factor(p) {
        return Status::NumericalError;
    }
    let zeros_n = std::mem::take(&mut ws.zeros_n);
    let zeros_m = std::mem::take(&mut ws.zeros_m);
    let mut neg_c = std::mem::take(&mut ws.neg_c);
    let mut xd = std::mem::take(&mut ws.xd);
    let mut x = std::mem::take(&mut ws.x);
    let mut z = std::mem::take(&mut ws.z);
    ws.solve_kkt(p, &zeros_n, &p.h, &mut x, &mut z);
    // [0 Gᵀ; G −I][x; z] = [0; h] gives Gᵀz = 0, Gx − z = h: x least squares, s = −z = h − Gx
    let mut s = std::mem::take(&mut ws.s);
    for i in 0..m {
        s[i] = -z[i];
    }
    for (a, v) in neg_c.iter_mut().zip(&p.c) {
        *a = -v;
    }
    ws.solve_kkt(p, &neg_c, &zeros_m, &mut xd, &mut z);
    ws.zeros_n = zeros_n;
    ws.zeros_m = zeros_m;
    ws.xd = xd;
    ws.neg_c = neg_c;
    for (u, scale) in [(&mut s, norm(&p.h)), (&mut z, norm(&p.c))] {
        let lo = min_eig(blocks, u);
        if lo <= 1e-8 * scale.max(1.0) {
            add_identity(blocks, u, 1.0 - lo);
        }
    }
    ws.x = x;
    ws.s = s;
    ws.z = z;
    let (mut tau, mut kappa) = (1.0f64, 1.0f64);

    for it in 0..=st.max_iter {
        *iters = it;
        let (rt, mu) = residuals(p, ws, tau, kappa, degree);
        if let Some(status) = assess(p, ws, tau, st, 1.0) {
            return finish(p, ws, tau, status);
        }
        if it == st.max_iter {
            break;
        }
        // a step that cannot be taken: accept the iterate if it meets 100× looser tolerances
        let give_up =
            move |ws: &mut DenseWorkspace, failure: Status| match assess(p, ws, tau, st, 100.0) {
                Some(status) => finish(p, ws, tau, status),
                None => failure,
            };

        if !ws.nt_scaling(blocks) {
            return give_up(ws, Status::NumericalError);
        }
        let mut lambda = std::mem::take(&mut ws.lambda);
        ws.apply_w(blocks, &ws.z, &mut lambda, false);
        if !ws.factor(p) {
            return give_up(ws, Status::NumericalError);
        }
        // [x1; z1] solves K [x1; z1] = [−c; h]
        let (mut x1, mut z1) = (std::mem::take(&mut ws.x1), std::mem::take(&mut ws.z1));
        let neg_c = std::mem::take(&mut ws.neg_c);
        ws.solve_kkt_passes(p, &neg_c, &p.h, &mut x1, &mut z1, 1);
        ws.neg_c = neg_c;
        let denom = kappa - tau * (dot(&p.c, &x1) + dot(&p.h, &z1));

        // one Newton direction for a given centring: η (residual reduction), d_s, r5
        let direction = |ws: &mut DenseWorkspace,
                         passes: usize,
                         eta: f64,
                         d_s: &[f64],
                         r5: f64,
                         dx: &mut [f64],
                         dz: &mut [f64],
                         ds: &mut [f64]|
         -> (f64, f64) {
            let mut r4 = std::mem::take(&mut ws.r4);
            jordan_divide(blocks, &lambda, d_s, &mut r4);
            let mut r1 = std::mem::take(&mut ws.r1);
            let mut r2 = std::mem::take(&mut ws.r2);
            let mut wr4 = std::mem::take(&mut ws.wr4);
            for (a, v) in r1.iter_mut().zip(&ws.rx) {
                *a = -eta * v;
            }
            ws.apply_w(blocks, &r4, &mut wr4, false);
            for i in 0..m {
                r2[i] = -eta * ws.rz[i] - wr4[i];
            }
            let r3 = -eta * rt;
            ws.solve_kkt_passes(p, &r1, &r2, dx, dz, passes);
            let dtau = (r5 - tau * r3 + tau * (dot(&p.c, dx) + dot(&p.h, dz))) / denom;
            for j in 0..n {
                dx[j] += dtau * x1[j];
            }
            for i in 0..m {
                dz[i] += dtau * z1[i];
            }
            // ds from the linearised primal residual, G dx + ds − h dτ = −η r_z, exactly (not
            // from W (r4 − W dz): with extreme scalings that loses the primal residual)
            for i in 0..m {
                ds[i] = -eta * ws.rz[i] - dot(&p.g[i * n..(i + 1) * n], dx) + p.h[i] * dtau;
            }
            let dkappa = r3 - dot(&p.c, dx) - dot(&p.h, dz);
            ws.r4 = r4;
            ws.r1 = r1;
            ws.r2 = r2;
            ws.wr4 = wr4;
            (dtau, dkappa)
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
            direction(ws, 1, 1.0, &d_s, -tau * kappa, &mut dx_a, &mut dz_a, &mut ds_a);
        let mut alpha_a =
            max_step(blocks, &ws.s, &ds_a, 1.0).min(max_step(blocks, &ws.z, &dz_a, 1.0));
        if dtau_a < 0.0 {
            alpha_a = alpha_a.min(-tau / dtau_a);
        }
        if dkappa_a < 0.0 {
            alpha_a = alpha_a.min(-kappa / dkappa_a);
        }
        let sigma = (1.0 - alpha_a).clamp(0.0, 1.0).powi(3);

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
        let (dtau, dkappa) = direction(ws, 2, 1.0 - sigma, &d_s, r5, &mut dx, &mut dz, &mut ds);
        let mut alpha = max_step(blocks, &ws.s, &ds, f64::INFINITY).min(max_step(
            blocks,
            &ws.z,
            &dz,
            f64::INFINITY,
        ));
        if dtau < 0.0 {
            alpha = alpha.min(-tau / dtau);
        }
        if dkappa < 0.0 {
            alpha = alpha.min(-kappa / dkappa);
        }
        let alpha = (0.99 * alpha).min(1.0);
        for j in 0..n {
            ws.x[j] += alpha * dx[j];
        }
        for i in 0..m {
            ws.s[i] += alpha * ds[i];
            ws.z[i] += alpha * dz[i];
        }
        tau += alpha * dtau;
        kappa += alpha * dkappa;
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
        if !(tau.is_finite() && kappa.is_finite()) || alpha < 1e-12 {
            // judge the iterate just reached, with its own residuals and τ
            if tau.is_finite() && kappa.is_finite() {
                residuals(p, ws, tau, kappa, degree);
                if let Some(status) = assess(p, ws, tau, st, 100.0) {
                    return finish(p, ws, tau, status);
                }
            }
            return Status::InsufficientProgress;
        }
    }
    match assess(p, ws, tau, st, 100.0) {
        Some(status) => finish(p, ws, tau, status),
        None => Status::MaxIterations,
    }
}

/// The embedding's residuals into ws.rx = Gᵀz + cτ, ws.rz = s + Gx − hτ; returns
/// (r_τ = κ + cᵀx + hᵀz, μ = (sᵀz + τκ)/(degree + 1)).
fn residuals(
    p: &DenseProgram,
    ws: &mut DenseWorkspace,
    tau: f64,
    kappa: f64,
    degree: usize,
) -> (f64, f64) {
    let (n, m) = (p.n, p.m());
    for j in 0..n {
        ws.rx[j] = p.c[j] * tau;
    }
    for i in 0..m {
        let row = &p.g[i * n..(i + 1) * n];
        for j in 0..n {
            ws.rx[j] += row[j] * ws.z[i];
        }
        ws.rz[i] = ws.s[i] + dot(row, &ws.x) - p.h[i] * tau;
    }
    let rt = kappa + dot(&p.c, &ws.x) + dot(&p.h, &ws.z);
    let mu = (dot(&ws.s, &ws.z) + tau * kappa) / (degree as f64 + 1.0);
    (rt, mu)
}

/// Whether the current iterate (residuals in ws) is optimal or a certificate, with the
/// tolerances multiplied by `relax` (> 1 gives the "almost" statuses). Normalisations as
/// clarabel's: primal residual by max(1, ‖h‖ + ‖x‖ + ‖s‖), dual by max(1, ‖c‖ + ‖x‖ + ‖z‖).
fn assess(
    p: &DenseProgram,
    ws: &DenseWorkspace,
    tau: f64,
    st: &DenseSettings,
    relax: f64,
) -> Option<Status> {
    let (n, m) = (p.n, p.m());
    let (nx, ns, nz) = (norm(&ws.x) / tau, norm(&ws.s) / tau, norm(&ws.z) / tau);
    let cx = dot(&p.c, &ws.x);
    let hz = dot(&p.h, &ws.z);
    let pres = norm(&ws.rz) / tau;
    let dres = norm(&ws.rx) / tau;
    let (pcost, dcost) = (cx / tau, -hz / tau);
    let gap = (pcost - dcost).abs();
    let gap_ok = gap <= relax * st.tol_gap_abs
        || gap <= relax * st.tol_gap_rel * pcost.abs().min(dcost.abs());
    let almost = relax > 1.0;
    if pres <= relax * st.tol_feas * (1.0 + norm(&p.h) + nx + ns)
        && dres <= relax * st.tol_feas * (1.0 + norm(&p.c) + nx + nz)
        && gap_ok
    {
        return Some(if almost {
            Status::AlmostOptimal
        } else {
            Status::Optimal
        });
    }
    // certificates: Gᵀz = 0, hᵀz < 0 (primal infeasible); Gx + s = 0, cᵀx < 0 (unbounded)
    // Gᵀz = r_x − cτ and Gx + s = r_z + hτ, from the residuals already formed
    if hz < 0.0 {
        let gz: f64 = (0..n)
            .map(|j| (ws.rx[j] - p.c[j] * tau).powi(2))
            .sum::<f64>()
            .sqrt();
        if gz / -hz <= relax * st.tol_infeas * norm(&p.c).max(1.0) {
            return Some(if almost {
                Status::AlmostInfeasible
            } else {
                Status::Infeasible
            });
        }
    }
    if cx < 0.0 {
        let gxs: f64 = (0..m)
            .map(|i| (ws.rz[i] + p.h[i] * tau).powi(2))
            .sum::<f64>()
            .sqrt();
        if gxs / -cx <= relax * st.tol_infeas * norm(&p.h).max(1.0) {
            return Some(if almost {
                Status::AlmostUnbounded
            } else {
                Status::Unbounded
            });
        }
    }
    None
}

/// Scales the iterate into the answer `status` stands for.
fn finish(p: &DenseProgram, ws: &mut DenseWorkspace, tau: f64, status: Status) -> Status {
    match status {
        Status::Optimal | Status::AlmostOptimal => {
            for v in
                ws.x.iter_mut()
                    .chain(ws.s.iter_mut())
                    .chain(ws.z.iter_mut())
            {
                *v /= tau;
            }
        }
        Status::Infeasible | Status::AlmostInfeasible => {
            let k = -1.0 / dot(&p.h, &ws.z);
            ws.z.iter_mut().for_each(|v| *v *= k);
        }
        Status::Unbounded | Status::AlmostUnbounded => {
            let k = -1.0 / dot(&p.c, &ws.x);
            ws.x.iter_mut().for_each(|v| *v *= k);
        }
        _ => {}
    }
    status
}
