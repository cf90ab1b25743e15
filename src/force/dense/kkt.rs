//! Nesterov–Todd scaling and the Newton (KKT) systems, reduced to the normal equations
//! Gᵀ W⁻² G and factored by a Householder QR of W⁻¹G, with iterative refinement.

// index loops are deliberate here: they vectorise where iterator adaptors were not inlined
#![allow(clippy::needless_range_loop)]

use super::cones::*;
use super::lanes::*;
use super::program::Block;
use super::work::{Kkt, Scaling};

impl<const L: usize> Scaling<L> {
    /// Nesterov–Todd scaling W of (s, z), W z = W⁻¹ s = λ, block by block (each kind's
    /// [`ConeKind::nt_scaling`]). False in a lane whose s or z has left the cone's interior.
    #[inline(always)]
    pub(super) fn update(&mut self, blocks: &[Block], s: &[Lanes<L>], z: &[Lanes<L>]) -> Mask<L> {
        let mut ok = [true; L];
        self.eta.clear();
        for (b, o) in block_rows(blocks) {
            let r = o..o + b.dim();
            let (s, z, w) = (&s[r.clone()], &z[r.clone()], &mut self.w[r]);
            let eta = match b {
                Block::Nonneg(_) => Nonneg::nt_scaling(s, z, w, &mut ok),
                Block::Soc(_) => SecondOrder::nt_scaling(s, z, w, &mut ok),
            };
            self.eta.extend(eta);
        }
        ok
    }

    /// out = W v (inverse: W⁻¹ v), blockwise.
    #[inline(always)]
    pub(super) fn apply(&self, blocks: &[Block], v: &[Lanes<L>], out: &mut [Lanes<L>], inverse: bool) {
        let mut soc = 0;
        for (b, o) in block_rows(blocks) {
            let r = o..o + b.dim();
            let (w, v, out) = (&self.w[r.clone()], &v[r.clone()], &mut out[r]);
            match b {
                Block::Nonneg(_) => Nonneg::apply_w(w, Lanes::splat(1.0), v, out, inverse),
                Block::Soc(_) => {
                    SecondOrder::apply_w(w, self.eta[soc], v, out, inverse);
                    soc += 1;
                }
            }
        }
    }
}

impl<const L: usize> Kkt<L> {
    /// gs = W⁻¹ G for G row-major m × n, block by block, whole rows at a time.
    #[inline(always)]
    fn scale_rows(&mut self, sc: &Scaling<L>, g: &[Lanes<L>], blocks: &[Block], n: usize) {
        let mut soc = 0;
        for (b, o) in block_rows(blocks) {
            let (r, rows) = (o..o + b.dim(), o * n..(o + b.dim()) * n);
            let (w, g, gs) = (&sc.w[r], &g[rows.clone()], &mut self.gs[rows]);
            match b {
                Block::Nonneg(_) => Nonneg::scale_rows(w, Lanes::splat(1.0), g, n, gs, &mut self.tmp_n),
                Block::Soc(_) => {
                    SecondOrder::scale_rows(w, sc.eta[soc], g, n, gs, &mut self.tmp_n);
                    soc += 1;
                }
            }
        }
    }

    /// Forms W⁻¹G (W: `sc`) and the factor of Gᵀ W⁻² G. False in a lane with non-finite data.
    #[inline(always)]
    pub(super) fn factor(
        &mut self,
        sc: &Scaling<L>,
        g: &[Lanes<L>],
        blocks: &[Block],
        n: usize,
        m: usize,
    ) -> Mask<L> {
        self.scale_rows(sc, g, blocks, n);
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

    /// Solves [[0, Gᵀ], [G, −W²]] [x; z] = [a; b] with the current factorization: in scaled
    /// form Ĝᵀζ = a, Ĝx − ζ = W⁻¹b (Ĝ = W⁻¹G, ζ = Wz), with `passes` − 1 steps of iterative
    /// refinement (corrected semi-normal equations) on the first equation (the second holds by
    /// construction of ζ).
    #[allow(clippy::too_many_arguments)]
    #[inline(always)]
    pub(super) fn solve(
        &mut self,
        sc: &Scaling<L>,
        blocks: &[Block],
        n: usize,
        a: &[Lanes<L>],
        b: &[Lanes<L>],
        x: &mut [Lanes<L>],
        z: &mut [Lanes<L>],
        passes: usize,
    ) {
        let m = b.len();
        let Kkt { gs, chol, r_inv, tmp_m: t, tmp_m2: zeta, tmp_n: r, .. } = self;
        sc.apply(blocks, b, t, true);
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
                axpy(-zeta[i], &gs[i * n..(i + 1) * n], r);
            }
            solve_normal(chol, r_inv, n, r);
            for j in 0..n {
                x[j] += r[j];
            }
            for i in 0..m {
                zeta[i] = dot(&gs[i * n..(i + 1) * n], x) - t[i];
            }
        }
        sc.apply(blocks, zeta, z, true);
    }
}

/// x ← H⁻¹ x with H = Rᵀ R (R upper triangular, row-major; `inv` its reciprocal diagonal).
#[inline(always)]
fn solve_normal<const L: usize>(r: &[Lanes<L>], inv: &[Lanes<L>], n: usize, x: &mut [Lanes<L>]) {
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
