//! The cone kinds of a dense program: the non-negative orthant and the second-order cone, one
//! implementation of [`ConeKind`] each (step to the boundary, Jordan product and division,
//! minimum eigenvalue, identity element, Nesterov–Todd scaling, W v, rows of W⁻¹G; on one
//! block's rows, lane by lane), and the blockwise
//! functions the interior-point loop calls, which hand each block to its kind.

// index loops are deliberate here: they vectorise where iterator adaptors were not inlined
#![allow(clippy::needless_range_loop)]

use super::lanes::{axpy, dot, norm, Lanes, Mask};
use super::program::Block;

/// Rows of a contact's friction cone, the second-order block most programs are made of (the
/// normal component and two tangential ones): the blockwise functions hand such blocks to a
/// copy of the cone's code in which their length is a constant, its short loops unrolled (the
/// same operations in the same order, so the same bits; 4.5 % fewer instructions over the
/// sweep).
pub(super) const CONTACT_ROWS: usize = 3;

pub(super) fn block_rows(blocks: &[Block]) -> impl Iterator<Item = (Block, usize)> + '_ {
    blocks.iter().scan(0usize, |o, &b| {
        let start = *o;
        *o += b.dim();
        Some((b, start))
    })
}

/// One cone kind's algebra on the rows of one of its blocks (every slice is that block's),
/// lane by lane.
pub(super) trait ConeKind {
    /// min(α, largest step ≥ 0 with u + step·d in the cone), per lane.
    fn max_step<const L: usize>(u: &[Lanes<L>], d: &[Lanes<L>], alpha: Lanes<L>) -> Lanes<L>;
    /// out = u ∘ v.
    fn jordan_product<const L: usize>(u: &[Lanes<L>], v: &[Lanes<L>], out: &mut [Lanes<L>]);
    /// out = the w with u ∘ w = v (u interior).
    fn jordan_divide<const L: usize>(u: &[Lanes<L>], v: &[Lanes<L>], out: &mut [Lanes<L>]);
    /// min(lo, smallest eigenvalue of u), per lane.
    fn min_eig<const L: usize>(u: &[Lanes<L>], lo: Lanes<L>) -> Lanes<L>;
    /// u += α e, e the cone's identity.
    fn add_identity<const L: usize>(u: &mut [Lanes<L>], alpha: Lanes<L>);
    /// The block's Nesterov–Todd scaling of (s, z) into `w`, with its η where the kind has one;
    /// `ok` false in a lane whose s or z has left the cone's interior.
    fn nt_scaling<const L: usize>(
        s: &[Lanes<L>],
        z: &[Lanes<L>],
        w: &mut [Lanes<L>],
        ok: &mut Mask<L>,
    ) -> Option<Lanes<L>>;
    /// out = W v (inverse: W⁻¹ v) on the block, W given by (w, η).
    fn apply_w<const L: usize>(
        w: &[Lanes<L>],
        eta: Lanes<L>,
        v: &[Lanes<L>],
        out: &mut [Lanes<L>],
        inverse: bool,
    );
    /// The block's rows of W⁻¹ G (g: its rows of G, row-major with n columns) into gs; `sum`
    /// is scratch of n.
    fn scale_rows<const L: usize>(
        w: &[Lanes<L>],
        eta: Lanes<L>,
        g: &[Lanes<L>],
        n: usize,
        gs: &mut [Lanes<L>],
        sum: &mut [Lanes<L>],
    );
}

/// The non-negative orthant R₊^k.
pub(super) struct Nonneg;

/// The second-order cone {(u₀, u₁) : ‖u₁‖ ≤ u₀}.
pub(super) struct SecondOrder;

impl ConeKind for Nonneg {
    #[inline(always)]
    fn max_step<const L: usize>(u: &[Lanes<L>], d: &[Lanes<L>], mut alpha: Lanes<L>) -> Lanes<L> {
        for i in 0..u.len() {
            let step = -u[i] / d[i];
            let cut = alpha.min(step);
            for l in 0..L {
                alpha.0[l] = if d[i].0[l] < 0.0 { cut.0[l] } else { alpha.0[l] };
            }
        }
        alpha
    }
    #[inline(always)]
    fn jordan_product<const L: usize>(u: &[Lanes<L>], v: &[Lanes<L>], out: &mut [Lanes<L>]) {
        for i in 0..u.len() {
            out[i] = u[i] * v[i];
        }
    }
    #[inline(always)]
    fn jordan_divide<const L: usize>(u: &[Lanes<L>], v: &[Lanes<L>], out: &mut [Lanes<L>]) {
        for i in 0..u.len() {
            out[i] = v[i] / u[i];
        }
    }
    #[inline(always)]
    fn min_eig<const L: usize>(u: &[Lanes<L>], mut lo: Lanes<L>) -> Lanes<L> {
        u.iter().for_each(|&v| lo = lo.min(v));
        lo
    }
    #[inline(always)]
    fn add_identity<const L: usize>(u: &mut [Lanes<L>], alpha: Lanes<L>) {
        u.iter_mut().for_each(|v| *v += alpha);
    }
    /// W = diag(√(s/z)).
    #[inline(always)]
    fn nt_scaling<const L: usize>(
        s: &[Lanes<L>],
        z: &[Lanes<L>],
        w: &mut [Lanes<L>],
        _ok: &mut Mask<L>,
    ) -> Option<Lanes<L>> {
        for i in 0..s.len() {
            w[i] = (s[i] / z[i]).sqrt();
        }
        None
    }
    #[inline(always)]
    fn apply_w<const L: usize>(
        w: &[Lanes<L>],
        _eta: Lanes<L>,
        v: &[Lanes<L>],
        out: &mut [Lanes<L>],
        inverse: bool,
    ) {
        if inverse {
            for i in 0..v.len() {
                out[i] = v[i] / w[i];
            }
        } else {
            for i in 0..v.len() {
                out[i] = v[i] * w[i];
            }
        }
    }
    #[inline(always)]
    fn scale_rows<const L: usize>(
        w: &[Lanes<L>],
        _eta: Lanes<L>,
        g: &[Lanes<L>],
        n: usize,
        gs: &mut [Lanes<L>],
        _sum: &mut [Lanes<L>],
    ) {
        for i in 0..w.len() {
            let inv = Lanes::splat(1.0) / w[i];
            for j in 0..n {
                gs[i * n + j] = g[i * n + j] * inv;
            }
        }
    }
}

impl ConeKind for SecondOrder {
    #[inline(always)]
    fn max_step<const L: usize>(u: &[Lanes<L>], d: &[Lanes<L>], alpha: Lanes<L>) -> Lanes<L> {
        let k = u.len();
        let (u0, u1, d0, d1) = (u[0], &u[1..k], d[0], &d[1..k]);
        // q(α) = (u0 + α d0)² − ‖u1 + α d1‖² = a α² + b α + c, c > 0 (u interior)
        // the three sums in one pass (the blocks are short)
        let (mut dd, mut ud, mut uu) = (Lanes::default(), Lanes::default(), Lanes::default());
        for i in 0..k - 1 {
            let (x, y) = (u1[i], d1[i]);
            dd += y * y;
            ud += x * y;
            uu += x * x;
        }
        let a = d0 * d0 - dd;
        let bq = (u0 * d0 - ud) * 2.0;
        let cq = (u0 * u0 - uu).map(|v| v.max(0.0));
        alpha.min(soc_root(a, bq, cq, u0, d0))
    }
    #[inline(always)]
    fn jordan_product<const L: usize>(u: &[Lanes<L>], v: &[Lanes<L>], out: &mut [Lanes<L>]) {
        out[0] = dot(u, v);
        for i in 1..u.len() {
            out[i] = u[0] * v[i] + v[0] * u[i];
        }
    }
    #[inline(always)]
    fn jordan_divide<const L: usize>(u: &[Lanes<L>], v: &[Lanes<L>], out: &mut [Lanes<L>]) {
        let k = u.len();
        let (u0, v0) = (u[0], v[0]);
        let u1v1 = dot(&u[1..k], &v[1..k]);
        let det = u0 * u0 - dot(&u[1..k], &u[1..k]);
        let w0 = (u0 * v0 - u1v1) / det;
        out[0] = w0;
        for i in 1..k {
            out[i] = (v[i] - w0 * u[i]) / u0;
        }
    }
    #[inline(always)]
    fn min_eig<const L: usize>(u: &[Lanes<L>], lo: Lanes<L>) -> Lanes<L> {
        lo.min(u[0] - norm(&u[1..]))
    }
    #[inline(always)]
    fn add_identity<const L: usize>(u: &mut [Lanes<L>], alpha: Lanes<L>) {
        u[0] += alpha;
    }
    /// W = η W̄, W̄ = [[w₀, w₁ᵀ], [w₁, I + w₁w₁ᵀ/(1 + w₀)]] with w̄ = (s̄ + J z̄)/(2γ),
    /// s̄ = s/√(sᵀJs), z̄ = z/√(zᵀJz), γ² = (1 + s̄ᵀz̄)/2, η = (sᵀJs / zᵀJz)^{1/4}; then
    /// W̄² = 2w̄w̄ᵀ − J and W² z = s.
    #[inline(always)]
    fn nt_scaling<const L: usize>(
        s: &[Lanes<L>],
        z: &[Lanes<L>],
        w: &mut [Lanes<L>],
        ok: &mut Mask<L>,
    ) -> Option<Lanes<L>> {
        let k = s.len();
        // (u₀ − ‖u₁‖)(u₀ + ‖u₁‖): fewer cancellations than u₀² − ‖u₁‖²
        let (n1s, n1z) = (norm(&s[1..]), norm(&z[1..]));
        let sjs = (s[0] - n1s) * (s[0] + n1s);
        let zjz = (z[0] - n1z) * (z[0] + n1z);
        for l in 0..L {
            ok[l] &= (sjs.0[l] > 0.0) & (zjz.0[l] > 0.0);
        }
        let (ns, nz) = (sjs.sqrt(), zjz.sqrt());
        let sz = dot(s, z) / (ns * nz);
        let two_gamma = ((sz + 1.0) / 2.0).sqrt() * 2.0;
        w[0] = (s[0] / ns + z[0] / nz) / two_gamma;
        for i in 1..k {
            w[i] = (s[i] / ns - z[i] / nz) / two_gamma;
        }
        Some((sjs / zjz).sqrt().sqrt())
    }
    #[inline(always)]
    fn apply_w<const L: usize>(
        w: &[Lanes<L>],
        eta: Lanes<L>,
        v: &[Lanes<L>],
        out: &mut [Lanes<L>],
        inverse: bool,
    ) {
        let k = v.len();
        let scale = if inverse {
            Lanes::splat(1.0) / eta
        } else {
            eta
        };
        // W̄⁻¹ = J W̄ J: flip the sign of w₁
        let w1v1 = dot(&w[1..], &v[1..k]);
        let v0 = v[0];
        let (head, coef) = if inverse {
            (w[0] * v0 - w1v1, -v0 + w1v1 / (w[0] + 1.0))
        } else {
            (w[0] * v0 + w1v1, v0 + w1v1 / (w[0] + 1.0))
        };
        out[0] = scale * head;
        for i in 1..k {
            out[i] = scale * (v[i] + coef * w[i]);
        }
    }
    /// W⁻¹ = (1/η) J W̄ J: row₀ = (w₀ g₀ − Σ wᵢ gᵢ)/η, rowᵢ = (gᵢ + (−g₀ + (Σ wⱼ gⱼ)/(1 + w₀)) wᵢ)/η.
    #[inline(always)]
    fn scale_rows<const L: usize>(
        w: &[Lanes<L>],
        eta: Lanes<L>,
        g: &[Lanes<L>],
        n: usize,
        gs: &mut [Lanes<L>],
        sum: &mut [Lanes<L>],
    ) {
        let k = w.len();
        let inv_eta = Lanes::splat(1.0) / eta;
        sum.iter_mut().for_each(|v| *v = Lanes::default());
        for i in 1..k {
            axpy(w[i], &g[i * n..(i + 1) * n], sum);
        }
        let g0 = &g[..n];
        for j in 0..n {
            gs[j] = inv_eta * (w[0] * g0[j] - sum[j]);
        }
        // sum ← (Σ wⱼ gⱼ)/(1 + w₀) − g₀, the same for every row after the first
        let d = Lanes::splat(1.0) / (w[0] + 1.0);
        for j in 0..n {
            sum[j] = d * sum[j] - g0[j];
        }
        for i in 1..k {
            let gi = &g[i * n..(i + 1) * n];
            for j in 0..n {
                gs[i * n + j] = inv_eta * (gi[j] + sum[j] * w[i]);
            }
        }
    }
}

/// Largest α ≥ 0 (capped at `cap`) with u + α d in the cone, per lane.
#[inline(always)]
pub(super) fn max_step<const L: usize>(
    blocks: &[Block],
    u: &[Lanes<L>],
    d: &[Lanes<L>],
    cap: f64,
) -> Lanes<L> {
    let mut alpha = Lanes::splat(cap);
    for (b, o) in block_rows(blocks) {
        let r = o..o + b.dim();
        alpha = match b {
            Block::Nonneg(_) => Nonneg::max_step(&u[r.clone()], &d[r], alpha),
            Block::Soc(CONTACT_ROWS) => {
                let r = o..o + CONTACT_ROWS;
                SecondOrder::max_step(&u[r.clone()], &d[r], alpha)
            }
            Block::Soc(_) => SecondOrder::max_step(&u[r.clone()], &d[r], alpha),
        };
    }
    alpha.map(|v| v.max(0.0))
}

/// Per lane, the smallest positive root of a α² + b α + c (c ≥ 0), and α ≤ −u₀/d₀ where
/// d₀ < 0. Every case is computed and the right one selected, lane by lane, so that it runs
/// as vector instructions.
#[inline(always)]
pub(super) fn soc_root<const L: usize>(
    a: Lanes<L>,
    bq: Lanes<L>,
    cq: Lanes<L>,
    u0: Lanes<L>,
    d0: Lanes<L>,
) -> Lanes<L> {
    // one pass over the lanes, every case a plain f64 select: masks kept in [bool; L]
    // between passes compiled to scalar code here
    let mut out = [0.0; L];
    for l in 0..L {
        let (a, bq, cq, u0, d0) = (a.0[l], bq.0[l], cq.0[l], u0.0[l], d0.0[l]);
        let disc = bq * bq - a * cq * 4.0;
        // a ≈ 0: the linear root
        let linear = a.abs() <= (bq.abs() + cq) * f64::EPSILON;
        let root_linear = if bq < 0.0 { -cq / bq } else { f64::INFINITY };
        // stable roots of the quadratic, when real
        let sq = disc.max(0.0).sqrt();
        let qq = (bq + bq.signum() * sq) * -0.5;
        let r1 = qq / a;
        let r2 = if qq != 0.0 { cq / qq } else { f64::INFINITY };
        let root_quad = if (r1 > 0.0) & (r1 < f64::INFINITY) { r1 } else { f64::INFINITY };
        let root_quad = if (r2 > 0.0) & (r2 < root_quad) { r2 } else { root_quad };
        let root_quad = if disc >= 0.0 { root_quad } else { f64::INFINITY };
        let root = if linear { root_linear } else { root_quad };
        // the first coordinate must stay non-negative too
        let edge = -u0 / d0;
        out[l] = if d0 < 0.0 { root.min(edge) } else { root };
    }
    Lanes(out)
}

/// Jordan product u ∘ v, blockwise, into out.
#[inline(always)]
pub(super) fn jordan_product<const L: usize>(
    blocks: &[Block],
    u: &[Lanes<L>],
    v: &[Lanes<L>],
    out: &mut [Lanes<L>],
) {
    for (b, o) in block_rows(blocks) {
        let r = o..o + b.dim();
        match b {
            Block::Nonneg(_) => Nonneg::jordan_product(&u[r.clone()], &v[r.clone()], &mut out[r]),
            Block::Soc(CONTACT_ROWS) => {
                let r = o..o + CONTACT_ROWS;
                SecondOrder::jordan_product(&u[r.clone()], &v[r.clone()], &mut out[r])
            }
            Block::Soc(_) => SecondOrder::jordan_product(&u[r.clone()], &v[r.clone()], &mut out[r]),
        }
    }
}

/// Jordan division: the w with u ∘ w = v (u interior), blockwise.
#[inline(always)]
pub(super) fn jordan_divide<const L: usize>(
    blocks: &[Block],
    u: &[Lanes<L>],
    v: &[Lanes<L>],
    out: &mut [Lanes<L>],
) {
    for (b, o) in block_rows(blocks) {
        let r = o..o + b.dim();
        match b {
            Block::Nonneg(_) => Nonneg::jordan_divide(&u[r.clone()], &v[r.clone()], &mut out[r]),
            Block::Soc(CONTACT_ROWS) => {
                let r = o..o + CONTACT_ROWS;
                SecondOrder::jordan_divide(&u[r.clone()], &v[r.clone()], &mut out[r])
            }
            Block::Soc(_) => SecondOrder::jordan_divide(&u[r.clone()], &v[r.clone()], &mut out[r]),
        }
    }
}

/// Smallest "eigenvalue" of u in the cone's Jordan algebra (≥ 0 iff u in the cone).
#[inline(always)]
pub(super) fn min_eig<const L: usize>(blocks: &[Block], u: &[Lanes<L>]) -> Lanes<L> {
    let mut lo = Lanes::splat(f64::INFINITY);
    for (b, o) in block_rows(blocks) {
        let r = o..o + b.dim();
        lo = match b {
            Block::Nonneg(_) => Nonneg::min_eig(&u[r], lo),
            Block::Soc(_) => SecondOrder::min_eig(&u[r], lo),
        };
    }
    lo
}

/// u += α e (e the cone's identity).
#[inline(always)]
pub(super) fn add_identity<const L: usize>(blocks: &[Block], u: &mut [Lanes<L>], alpha: Lanes<L>) {
    for (b, o) in block_rows(blocks) {
        let r = o..o + b.dim();
        match b {
            Block::Nonneg(_) => Nonneg::add_identity(&mut u[r], alpha),
            Block::Soc(_) => SecondOrder::add_identity(&mut u[r], alpha),
        }
    }
}
