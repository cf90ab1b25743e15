//! Dense linear algebra on nalgebra matrices: ranks, null spaces, column bases, pseudo-inverses
//! and principal angles, all through one SVD with one relative tolerance.

use nalgebra::DMatrix as Mat;

/// Relative tolerance of every rank decision: a singular value σ counts as non-zero iff
/// σ > `RANK_RTOL` · σ_max. The one named setting for rank G, e, p, h, e_s (SPEC §4).
pub const RANK_RTOL: f64 = 1e-9;

/// Most sweeps of the Jacobi rotations; small matrices converge in well under ten.
const MAX_SWEEPS: usize = 60;

/// One-sided Jacobi (Hestenes): rotates the columns of `w` in pairs until every pair is
/// orthogonal to rounding, applying the same rotations to the columns of `v` when given, so
/// that w_final = w V with V the product of the rotations.
fn orthogonalize_columns(w: &mut Mat<f64>, mut v: Option<&mut Mat<f64>>) {
    let (r, c) = w.shape();
    for _ in 0..MAX_SWEEPS {
        let mut rotated = false;
        for p in 0..c {
            for q in p + 1..c {
                let (alpha, beta, gamma) = {
                    let data = w.as_slice();
                    let (a, b) = (&data[p * r..(p + 1) * r], &data[q * r..(q + 1) * r]);
                    a.iter().zip(b).fold((0.0, 0.0, 0.0), |(s, t, u), (x, y)| (s + x * x, t + y * y, u + x * y))
                };
                if alpha == 0.0 || beta == 0.0 || gamma.abs() <= f64::EPSILON * (alpha * beta).sqrt() {
                    continue;
                }
                // the rotation that makes columns p and q orthogonal, the smaller of the two angles
                let zeta = (beta - alpha) / (2.0 * gamma);
                let t = zeta.signum() / (zeta.abs() + (1.0 + zeta * zeta).sqrt());
                let cs = 1.0 / (1.0 + t * t).sqrt();
                let sn = cs * t;
                rotate_columns(w, p, q, cs, sn);
                if let Some(v) = v.as_deref_mut() {
                    rotate_columns(v, p, q, cs, sn);
                }
                rotated = true;
            }
        }
        if !rotated {
            break;
        }
    }
}

/// Columns p < q of `m` ← (cs · col p − sn · col q, sn · col p + cs · col q).
fn rotate_columns(m: &mut Mat<f64>, p: usize, q: usize, cs: f64, sn: f64) {
    let r = m.nrows();
    let (left, right) = m.as_mut_slice().split_at_mut(q * r);
    for (x, y) in left[p * r..(p + 1) * r].iter_mut().zip(&mut right[..r]) {
        let (a, b) = (*x, *y);
        *x = cs * a - sn * b;
        *y = sn * a + cs * b;
    }
}

/// Column norms of `w` and the column order by decreasing norm (ties in column order, so the
/// same bits on every machine).
fn by_norm(w: &Mat<f64>) -> (Vec<f64>, Vec<usize>) {
    let norms: Vec<f64> = (0..w.ncols()).map(|j| w.column(j).norm()).collect();
    let mut order: Vec<usize> = (0..w.ncols()).collect();
    order.sort_by(|&a, &b| norms[b].total_cmp(&norms[a]).then(a.cmp(&b)));
    (norms, order)
}

/// The columns `order[..k]` of `w`, each divided by its norm (a zero column stays zero).
fn normalized(w: &Mat<f64>, norms: &[f64], order: &[usize], k: usize) -> Mat<f64> {
    Mat::from_fn(w.nrows(), k, |i, j| {
        let col = order[j];
        if norms[col] > 0.0 {
            w[(i, col)] / norms[col]
        } else {
            0.0
        }
    })
}

/// SVD by one-sided Jacobi rotations: (U, r × min(r, c), the columns of the min(r, c) largest
/// singular values, a zero column where the value is 0; those values, decreasing; V, c × c,
/// complete whatever the shape, its columns in the same order, so its trailing ones span the
/// null space).
///
/// Our own rather than a library's: every rank decision of the tool (rank G, e, e_s, h, p)
/// rests on it, and the matrices are small (at most a few dozen on a side), where Jacobi's
/// accuracy is the best known. nalgebra 0.35's Golub–Kahan SVD returned a wrong Σ
/// (‖U Σ Vᵀ − M‖ = 8 % of ‖M‖) for a rank-3 F of the paper's cherry grasp.
fn svd(m: &Mat<f64>) -> (Mat<f64>, Vec<f64>, Mat<f64>) {
    let (r, c) = m.shape();
    let mut w = m.clone();
    let mut v = Mat::<f64>::identity(c, c);
    orthogonalize_columns(&mut w, Some(&mut v));
    let (norms, order) = by_norm(&w);
    let k = r.min(c);
    let u = normalized(&w, &norms, &order, k);
    let vals = order[..k].iter().map(|&j| norms[j]).collect();
    (u, vals, Mat::from_fn(c, c, |i, j| v[(i, order[j])]))
}

/// [`svd`]'s U and singular values without V: what ranks and column bases need, once per
/// synergy subset in a sweep. A wide matrix is orthogonalised through its transpose (fewer,
/// longer columns): Mᵀ V' = W' orthogonal gives M = V' Σ Ŵ'ᵀ, so U = V'.
fn svd_left(m: &Mat<f64>) -> (Mat<f64>, Vec<f64>) {
    let (r, c) = m.shape();
    if r >= c {
        let mut w = m.clone();
        orthogonalize_columns(&mut w, None);
        let (norms, order) = by_norm(&w);
        let u = normalized(&w, &norms, &order, c);
        (u, order.iter().map(|&j| norms[j]).collect())
    } else {
        let mut w = m.transpose();
        let mut v = Mat::<f64>::identity(r, r);
        orthogonalize_columns(&mut w, Some(&mut v));
        let (norms, order) = by_norm(&w);
        let u = Mat::from_fn(r, r, |i, j| v[(i, order[j])]);
        (u, order.iter().map(|&j| norms[j]).collect())
    }
}

/// The singular values of `m`, decreasing (min(rows, columns) of them).
pub fn singular_values(m: &Mat<f64>) -> Vec<f64> {
    svd_left(m).1
}

fn count_nonzero(vals: &[f64], rtol: f64) -> usize {
    let max = vals.iter().cloned().fold(0.0, f64::max);
    if max == 0.0 {
        return 0;
    }
    vals.iter().filter(|&&v| v > rtol * max).count()
}

/// Numerical rank.
pub fn rank(m: &Mat<f64>, rtol: f64) -> usize {
    if m.nrows() == 0 || m.ncols() == 0 {
        return 0;
    }
    count_nonzero(&singular_values(m), rtol)
}

/// Orthonormal basis of the null space N(m) (ncols × dim).
pub fn null_space(m: &Mat<f64>, rtol: f64) -> Mat<f64> {
    let n = m.ncols();
    if m.nrows() == 0 {
        return Mat::identity(n, n);
    }
    let (_, s, v) = svd(m);
    let r = count_nonzero(&s, rtol);
    v.columns(r, n - r).into_owned()
}

/// Orthonormal basis of the column space range(m) (nrows × rank).
pub fn column_basis(m: &Mat<f64>, rtol: f64) -> Mat<f64> {
    if m.ncols() == 0 || m.nrows() == 0 {
        return Mat::zeros(m.nrows(), 0);
    }
    let (u, s) = svd_left(m);
    let r = count_nonzero(&s, rtol);
    u.columns(0, r).into_owned()
}

/// Moore–Penrose pseudo-inverse, singular values below the tolerance treated as zero.
pub fn pinv(m: &Mat<f64>, rtol: f64) -> Mat<f64> {
    if m.nrows() == 0 || m.ncols() == 0 {
        return Mat::zeros(m.ncols(), m.nrows());
    }
    let (u, s, v) = svd(m);
    let r = count_nonzero(&s, rtol);
    let mut out = Mat::<f64>::zeros(m.ncols(), m.nrows());
    for k in 0..r {
        let inv = 1.0 / s[k];
        for i in 0..m.ncols() {
            for j in 0..m.nrows() {
                out[(i, j)] += v[(i, k)] * inv * u[(j, k)];
            }
        }
    }
    out
}

/// Largest principal angle (rad) between the column spaces of two orthonormal bases of equal
/// width; π/2 when the widths differ.
pub fn largest_principal_angle(a: &Mat<f64>, b: &Mat<f64>) -> f64 {
    if a.ncols() != b.ncols() {
        return std::f64::consts::FRAC_PI_2;
    }
    if a.ncols() == 0 {
        return 0.0;
    }
    // sin of the largest angle = ‖(I − A Aᵀ) B‖₂ (accurate for small angles, unlike acos)
    let resid = b - a * (a.transpose() * b);
    singular_values(&resid)[0].clamp(0.0, 1.0).asin()
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::random::SplitMix64;

    fn random(r: usize, c: usize, rng: &mut SplitMix64) -> Mat<f64> {
        Mat::from_fn(r, c, |_, _| rng.uniform() - 0.5)
    }

    /// U Σ Vᵀ = M, U and V orthonormal, V complete, values decreasing, for every shape and
    /// rank, including exactly rank-deficient products and a graded spectrum.
    #[test]
    fn the_svd_reconstructs_and_its_factors_are_orthonormal_for_every_shape_and_rank() {
        let mut rng = SplitMix64::new(7);
        for (r, c, rank) in [(9, 15, 3), (15, 9, 3), (6, 33, 6), (33, 6, 5), (33, 33, 27), (1, 5, 1), (5, 1, 1), (15, 15, 15), (4, 4, 0)] {
            let m = if rank == 0 { Mat::zeros(r, c) } else { random(r, rank, &mut rng) * random(rank, c, &mut rng) };
            let (u, s, v) = svd(&m);
            let k = r.min(c);
            assert_eq!((u.shape(), s.len(), v.shape()), ((r, k), k, (c, c)));
            assert!(s.windows(2).all(|w| w[0] >= w[1]));
            let sigma = Mat::from_fn(k, k, |i, j| if i == j { s[i] } else { 0.0 });
            let back = &u * sigma * v.columns(0, k).transpose();
            let scale = m.norm().max(1.0);
            assert!((&back - &m).norm() <= 1e-14 * scale, "{r}×{c}: ‖UΣVᵀ − M‖ = {:e}", (&back - &m).norm());
            assert!((v.transpose() * &v - Mat::<f64>::identity(c, c)).norm() <= 1e-14 * c as f64);
            let nz = count_nonzero(&s, RANK_RTOL);
            assert_eq!(nz, rank, "{r}×{c}");
            let un = u.columns(0, nz);
            assert!((un.transpose() * un - Mat::<f64>::identity(nz, nz)).norm() <= 1e-14 * (nz.max(1)) as f64);
            // the left-only route (through Mᵀ when wide): the same values, a basis of range M
            let (ul, sl) = svd_left(&m);
            assert!(s.iter().zip(&sl).all(|(a, b)| (a - b).abs() <= 1e-14 * scale), "{r}×{c}: {s:?} vs {sl:?}");
            let basis = ul.columns(0, nz);
            assert!((basis.transpose() * basis - Mat::<f64>::identity(nz, nz)).norm() <= 1e-14 * (nz.max(1)) as f64);
            assert!((&m - basis * (basis.transpose() * &m)).norm() <= 1e-14 * scale, "{r}×{c}: range");
            let n = null_space(&m, RANK_RTOL);
            assert_eq!(n.ncols(), c - rank);
            assert!((&m * &n).norm() <= 1e-14 * scale);
        }
    }

    /// Closed forms: [[3, 0], [4, 5]] has σ = 3√5 and √5; Q₁ D Q₂ᵀ with D graded from 1 to
    /// 1e-10 gives back each value of D to 2e-15 (forming the product rounds at ~1e-16, which
    /// bounds what any method can recover).
    #[test]
    fn the_svd_matches_closed_forms() {
        let m = Mat::from_row_slice(2, 2, &[3.0, 0.0, 4.0, 5.0]);
        let s = singular_values(&m);
        assert!((s[0] - 3.0 * 5f64.sqrt()).abs() <= 1e-15 * s[0] && (s[1] - 5f64.sqrt()).abs() <= 1e-15 * s[0]);
        let mut rng = SplitMix64::new(11);
        let q1 = random(8, 8, &mut rng).qr().q();
        let q2 = random(6, 6, &mut rng).qr().q();
        let graded = [1.0, 1e-2, 1e-4, 1e-6, 1e-8, 1e-10];
        let d = Mat::from_fn(8, 6, |i, j| if i == j { graded[i] } else { 0.0 });
        let s = singular_values(&(&q1 * d * q2.transpose()));
        for (got, want) in s.iter().zip(graded) {
            assert!((got - want).abs() <= 2e-15, "{got:e} vs {want:e}");
        }
    }
}
