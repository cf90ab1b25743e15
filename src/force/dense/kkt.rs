//! Nesterov–Todd scaling and the Newton (KKT) systems, reduced to the normal equations
//! Gᵀ W⁻² G and factored by Cholesky, with iterative refinement on W⁻¹G.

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
                Block::Soc(CONTACT_ROWS) => {
                    let k = CONTACT_ROWS;
                    SecondOrder::nt_scaling(&s[..k], &z[..k], &mut w[..k], &mut ok)
                }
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
                Block::Soc(k) => {
                    if k == CONTACT_ROWS {
                        let k = CONTACT_ROWS;
                        SecondOrder::apply_w(&w[..k], self.eta[soc], &v[..k], &mut out[..k], inverse);
                    } else {
                        SecondOrder::apply_w(w, self.eta[soc], v, out, inverse);
                    }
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
                Block::Soc(k) => {
                    if k == CONTACT_ROWS {
                        let (k, eta) = (CONTACT_ROWS, sc.eta[soc]);
                        SecondOrder::scale_rows(&w[..k], eta, &g[..k * n], n, &mut gs[..k * n], &mut self.tmp_n);
                    } else {
                        SecondOrder::scale_rows(w, sc.eta[soc], g, n, gs, &mut self.tmp_n);
                    }
                    soc += 1;
                }
            }
        }
    }

    /// Forms Ĝ = W⁻¹G (W: `sc`), H = Gᵀ W⁻² G = ĜᵀĜ and its Cholesky factor H = Rᵀ R. False
    /// in a lane with non-finite data.
    ///
    /// Cholesky, not a Householder QR of Ĝ: about half the arithmetic, and fewer solves left to
    /// clarabel on the default sweep (figures in the README). H's condition number is the
    /// square of Ĝ's; the refinement passes of [`Self::solve`] work on Ĝ and recover that.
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
        let r = &mut self.chol;
        // only the upper triangle is formed and read (the lower one never is)
        for j in 0..n {
            for v in &mut r[j * n + j..(j + 1) * n] {
                *v = Lanes::default();
            }
        }
        // not f64::max: its NaN rules cost more than the comparison; a NaN or an infinity
        // shows in R's diagonal, checked below
        let mut scale = Lanes::<L>::default();
        for v in &self.gs[..m * n] {
            for l in 0..L {
                let a = v.0[l].abs();
                if a > scale.0[l] {
                    scale.0[l] = a;
                }
            }
        }
        // row j of H's upper triangle: H_jk = Σ_i g_ij g_ik, i in order
        let gs = &self.gs[..m * n];
        for j in 0..n {
            add_weighted_rows(|i| gs[i * n + j], m, &gs[j..], n, &mut r[j * n + j..(j + 1) * n]);
        }
        let mut ok = [true; L];
        for l in 0..L {
            ok[l] = scale.0[l].is_finite() && scale.0[l] != 0.0;
        }
        // keep H positive definite where Ĝ is (numerically) rank deficient: R_kk ≥ 10⁻¹⁴ max|Ĝ|
        let floor = scale * 1e-14;
        let floor2 = floor * floor;
        for k in 0..n {
            // row k of R: r_kk = sqrt(H_kk − Σ_i<k r_ik²), r_kj = (H_kj − Σ r_ik r_ij) / r_kk
            let mut d = r[k * n + k];
            for i in 0..k {
                let v = r[i * n + k];
                d -= v * v;
            }
            let d = Lanes::select(d.test(floor2, |a, b| a < b), floor2, d);
            let r_kk = d.sqrt();
            for l in 0..L {
                ok[l] &= r_kk.0[l].is_finite();
            }
            let inv = Lanes::splat(1.0) / r_kk;
            r[k * n + k] = r_kk;
            self.r_inv[k] = inv;
            for i in 0..k {
                let f = -r[i * n + k];
                let (head, tail) = r.split_at_mut(k * n);
                axpy(f, &head[i * n + k + 1..(i + 1) * n], &mut tail[k + 1..n]);
            }
            for j in k + 1..n {
                r[k * n + j] *= inv;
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
            add_weighted_rows(|i| -zeta[i], m, gs, n, r);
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
