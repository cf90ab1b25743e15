//! Dense linear algebra on faer matrices: ranks, null spaces, column bases, pseudo-inverses
//! and principal angles, all through one SVD with one relative tolerance.

use faer::Mat;

/// Relative tolerance of every rank decision: a singular value σ counts as non-zero iff
/// σ > `RANK_RTOL` · σ_max. The one named setting for rank G, e, p, h, e_s (SPEC §4).
pub const RANK_RTOL: f64 = 1e-9;

/// Full SVD: (U, singular values decreasing, V).
fn svd(m: &Mat<f64>) -> (Mat<f64>, Vec<f64>, Mat<f64>) {
    let s = m.svd().expect("SVD converges on finite matrices");
    let sv = s.S().column_vector();
    let vals: Vec<f64> = (0..sv.nrows()).map(|i| sv[i]).collect();
    (s.U().to_owned(), vals, s.V().to_owned())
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
    let (_, s, _) = svd(m);
    count_nonzero(&s, rtol)
}

/// Orthonormal basis of the null space N(m) (ncols × dim).
pub fn null_space(m: &Mat<f64>, rtol: f64) -> Mat<f64> {
    let n = m.ncols();
    if m.nrows() == 0 {
        return Mat::identity(n, n);
    }
    let (_, s, v) = svd(m);
    let r = count_nonzero(&s, rtol);
    v.subcols(r, n - r).to_owned()
}

/// Orthonormal basis of the column space range(m) (nrows × rank).
pub fn column_basis(m: &Mat<f64>, rtol: f64) -> Mat<f64> {
    if m.ncols() == 0 || m.nrows() == 0 {
        return Mat::zeros(m.nrows(), 0);
    }
    let (u, s, _) = svd(m);
    let r = count_nonzero(&s, rtol);
    u.subcols(0, r).to_owned()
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
    let (_, s, _) = svd(&resid);
    s[0].clamp(0.0, 1.0).asin()
}
