//! Principal component analysis of postures (SPEC §3): the mean posture, the full synergy
//! matrix S̃ (orthonormal columns by decreasing variance, deterministic signs), variances and
//! explained fractions. Angles in rad. No I/O.

use nalgebra::DMatrix as Mat;

use crate::error::{Error, Result};

/// Principal components of a set of postures.
#[derive(Debug, Clone, PartialEq)]
pub struct Pca {
    /// Number of postures m.
    pub n_postures: usize,
    /// Mean posture, rad (n).
    pub mean: Vec<f64>,
    /// Full synergy matrix S̃, n × n, column-major: `synergies[k]` is column S_{k+1}, a unit
    /// vector in joint space (components dimensionless: rad per unit of synergy amplitude,
    /// with the amplitude in rad). Columns are orthonormal and ordered by decreasing variance.
    ///
    /// Sign rule (deterministic): in every column the component of largest magnitude is
    /// positive; between components of equal magnitude, the first in joint order decides.
    pub synergies: Vec<Vec<f64>>,
    /// Variance along each synergy, rad² (sample variance, divisor m − 1), decreasing.
    pub variance: Vec<f64>,
}

impl Pca {
    /// Fraction of the total variance each synergy explains.
    pub fn explained(&self) -> Vec<f64> {
        let total: f64 = self.variance.iter().sum();
        self.variance
            .iter()
            .map(|v| if total > 0.0 { v / total } else { 0.0 })
            .collect()
    }

    /// Running sum of [`Pca::explained`].
    pub fn cumulative(&self) -> Vec<f64> {
        let mut acc = 0.0;
        self.explained()
            .into_iter()
            .map(|e| {
                acc += e;
                acc
            })
            .collect()
    }
}

/// Total variance (rad²) at or below which the postures count as all the same: a spread of
/// 1e-9 rad, far below any glove's resolution and above the rounding of identical rows.
pub const DEGENERATE_VARIANCE: f64 = 1e-18;

/// The sufficient statistics of a set of postures for PCA: their count m, mean and scatter
/// matrix M₂ = Σ (x − μ)(x − μ)ᵀ (rad², upper triangle, row-major n × n). Sets combine exactly
/// ([`Scatter::combine`]), so PCA of any union of trials (a cross-validation fold, a bootstrap
/// resample) needs no pass over the postures.
#[derive(Debug, Clone, PartialEq)]
pub struct Scatter {
    pub n: usize,
    pub count: usize,
    pub mean: Vec<f64>,
    /// Upper triangle used (i ≤ j), row-major.
    pub m2: Vec<f64>,
}

impl Scatter {
    /// The statistics of `postures` (row-major, m × n): the mean by a first pass, the
    /// scatter of the centred postures by a second (the two-pass form, accurate when the mean
    /// is large against the spread).
    pub fn of(postures: &[f64], n: usize) -> Scatter {
        assert!(n > 0 && postures.len() % n == 0, "postures must be m × n row-major");
        let m = postures.len() / n;
        let mut mean = vec![0.0; n];
        for row in postures.chunks_exact(n) {
            mean.iter_mut().zip(row).for_each(|(a, x)| *a += x);
        }
        if m > 0 {
            mean.iter_mut().for_each(|a| *a /= m as f64);
        }
        // upper triangle of Σ (x − μ)(x − μ)ᵀ
        let mut m2 = vec![0.0; n * n];
        let mut centred = vec![0.0; n];
        for row in postures.chunks_exact(n) {
            centred
                .iter_mut()
                .zip(row)
                .zip(&mean)
                .for_each(|((c, x), mu)| *c = x - mu);
            for i in 0..n {
                let ci = centred[i];
                let dst = &mut m2[i * n..(i + 1) * n];
                for j in i..n {
                    dst[j] += ci * centred[j];
                }
            }
        }
        Scatter { n, count: m, mean, m2 }
    }

    /// The statistics of the union of `parts`, each taken `times` times (a bootstrap
    /// resample draws a trial more than once): N = Σ cₜ mₜ, μ = Σ cₜ mₜ μₜ / N,
    /// M₂ = Σ cₜ (M₂ₜ + mₜ (μₜ − μ)(μₜ − μ)ᵀ) (the parallel-axis rule, exact).
    pub fn combine<'a>(n: usize, parts: impl Iterator<Item = (&'a Scatter, usize)> + Clone) -> Scatter {
        let count: usize = parts.clone().map(|(p, c)| p.count * c).sum();
        let mut mean = vec![0.0; n];
        for (p, c) in parts.clone() {
            let w = (p.count * c) as f64;
            mean.iter_mut().zip(&p.mean).for_each(|(a, x)| *a += w * x);
        }
        if count > 0 {
            mean.iter_mut().for_each(|a| *a /= count as f64);
        }
        let mut m2 = vec![0.0; n * n];
        let mut d = vec![0.0; n];
        for (p, c) in parts {
            if c == 0 || p.count == 0 {
                continue;
            }
            let (cf, w) = (c as f64, (p.count * c) as f64);
            d.iter_mut().zip(&p.mean).zip(&mean).for_each(|((d, x), mu)| *d = x - mu);
            for i in 0..n {
                for j in i..n {
                    m2[i * n + j] += cf * p.m2[i * n + j] + w * d[i] * d[j];
                }
            }
        }
        Scatter { n, count, mean, m2 }
    }

    /// PCA of the postures these statistics describe (see [`pca`]).
    pub fn pca(&self) -> Result<Pca> {
        let (n, m) = (self.n, self.count);
        if m < n {
            return Err(Error::data(
                "PCA",
                format!("needs at least as many postures as joints ({n}), got {m}"),
            ));
        }
        let denom = (m - 1) as f64;
        let cov = &self.m2;
        // trace of the covariance: the total variance, whichever basis
        let total: f64 = (0..n).map(|i| cov[i * n + i] / denom).sum();
        if !(total > DEGENERATE_VARIANCE) {
            return Err(Error::data(
                "PCA",
                format!(
                    "the {m} postures are all the same (total variance {total:.3e} rad²): no synergy can be estimated from them; check the recordings and the posture rule"
                ),
            ));
        }
        let c = Mat::<f64>::from_fn(n, n, |i, j| {
            let (a, b) = if i <= j { (i, j) } else { (j, i) };
            cov[a * n + b] / denom
        });
        let evd = c
            .try_symmetric_eigen(f64::EPSILON, 100_000)
            .ok_or_else(|| Error::data("PCA", "the eigendecomposition of the covariance did not converge"))?;
        let (u, s) = (&evd.eigenvectors, &evd.eigenvalues);

        // synergies go by decreasing variance (nalgebra leaves the eigenvalues unordered)
        let mut order: Vec<usize> = (0..n).collect();
        order.sort_by(|&a, &b| s[b].total_cmp(&s[a]));
        let mut synergies = Vec::with_capacity(n);
        let mut variance = Vec::with_capacity(n);
        for k in order {
            let mut col: Vec<f64> = (0..n).map(|i| u[(i, k)]).collect();
            let mut lead = 0;
            for i in 1..n {
                if col[i].abs() > col[lead].abs() {
                    lead = i;
                }
            }
            if col[lead] < 0.0 {
                col.iter_mut().for_each(|v| *v = -*v);
            }
            synergies.push(col);
            variance.push(s[k].max(0.0));
        }
        Ok(Pca {
            n_postures: m,
            mean: self.mean.clone(),
            synergies,
            variance,
        })
    }
}

/// PCA of `postures` (row-major, m × n, rad).
///
/// Mean by a first pass, the covariance of the centred postures (divisor m − 1) by a second
/// (the two-pass form, accurate when the mean is large against the spread), then the symmetric
/// eigendecomposition of the n × n covariance. Eigenvalues that round below zero are reported as 0.
/// Needs m ≥ n so that every direction's variance is estimated from data, and postures that
/// are not all the same (total variance above [`DEGENERATE_VARIANCE`]).
pub fn pca(postures: &[f64], n: usize) -> Result<Pca> {
    Scatter::of(postures, n).pca()
}
