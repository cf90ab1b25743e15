//! How many synergies are enough: each posture rebuilt from the mean and the first k synergies,
//! x̂ₖ = μ + Σ_{j≤k} Sⱼ Sⱼᵀ (x − μ), and the joint-angle error x − x̂ₖ, in sample or with the
//! synergies of the other trials (cross-validation). Angles in rad. No I/O.

use super::pca::{Pca, Scatter};
use crate::error::Result;

/// The reconstruction error with the first `k` synergies over a set of postures.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ReconstructionError {
    /// Synergies used, 1…n.
    pub k: usize,
    /// Root mean square of every joint's error over every posture, rad:
    /// √(Σ ‖x − x̂ₖ‖² / (m n)).
    pub rms: f64,
    /// Largest |error| of any joint in any posture, rad.
    pub worst: f64,
}

/// Running sums of the reconstruction error for k = 1…K at once.
#[derive(Debug, Clone)]
pub struct ErrorSums {
    n: usize,
    /// Σ ‖x − x̂ₖ‖² per k (index k − 1).
    squares: Vec<f64>,
    worst: Vec<f64>,
    postures: usize,
    residual: Vec<f64>,
}

impl ErrorSums {
    /// Sums for postures of `n` joints rebuilt from up to `k_max` synergies.
    pub fn new(n: usize, k_max: usize) -> ErrorSums {
        ErrorSums { n, squares: vec![0.0; k_max], worst: vec![0.0; k_max], postures: 0, residual: vec![0.0; n] }
    }

    /// Adds `postures` (row-major, m × n) rebuilt from `mean` and the first synergies of
    /// `synergies` (orthonormal columns, `synergies[j]` is S_{j+1}).
    pub fn add(&mut self, mean: &[f64], synergies: &[Vec<f64>], postures: &[f64]) {
        let n = self.n;
        let k_max = self.squares.len().min(synergies.len());
        for x in postures.chunks_exact(n) {
            self.postures += 1;
            let r = &mut self.residual;
            r.iter_mut().zip(x).zip(mean).for_each(|((r, x), m)| *r = x - m);
            for (k, s) in synergies.iter().take(k_max).enumerate() {
                // the coordinate along Sₖ of the residual: the same as of x − μ for orthonormal
                // synergies, and what keeps the residual orthogonal to them in rounding too
                let c: f64 = r.iter().zip(s).map(|(r, s)| r * s).sum();
                r.iter_mut().zip(s).for_each(|(r, s)| *r -= c * s);
                self.squares[k] += r.iter().map(|v| v * v).sum::<f64>();
                let w = r.iter().fold(0.0f64, |a, v| a.max(v.abs()));
                self.worst[k] = self.worst[k].max(w);
            }
        }
    }

    /// Postures added so far.
    pub fn postures(&self) -> usize {
        self.postures
    }

    /// The error per k.
    pub fn finish(&self) -> Vec<ReconstructionError> {
        let cells = (self.postures * self.n) as f64;
        self.squares
            .iter()
            .zip(&self.worst)
            .enumerate()
            .map(|(k, (&sq, &worst))| ReconstructionError { k: k + 1, rms: (sq / cells).sqrt(), worst })
            .collect()
    }
}

/// In-sample reconstruction error of `postures` (row-major) by their own PCA `p`.
pub fn in_sample(p: &Pca, postures: &[f64]) -> Vec<ReconstructionError> {
    let n = p.mean.len();
    let mut sums = ErrorSums::new(n, n);
    sums.add(&p.mean, &p.synergies, postures);
    sums.finish()
}

/// Cross-validated reconstruction error: for each fold (a set of trials), the postures of its
/// trials rebuilt from the PCA of every other trial. `trials[t]` holds trial t's postures
/// (row-major) and `scatters[t]` their statistics. A fold whose complement cannot give a PCA
/// (too few postures, all the same) is an error.
pub fn cross_validated(
    n: usize,
    trials: &[&[f64]],
    scatters: &[Scatter],
    folds: &[Vec<usize>],
) -> Result<Vec<ReconstructionError>> {
    let mut sums = ErrorSums::new(n, n);
    let mut held = vec![false; trials.len()];
    for fold in folds {
        fold.iter().for_each(|&t| held[t] = true);
        let train = Scatter::combine(n, scatters.iter().zip(&held).map(|(s, &h)| (s, usize::from(!h))));
        let p = train.pca()?;
        for &t in fold {
            sums.add(&p.mean, &p.synergies, trials[t]);
        }
        fold.iter().for_each(|&t| held[t] = false);
    }
    Ok(sums.finish())
}

/// The smallest k whose RMS error is at most `threshold` (rad), if any.
pub fn enough_synergies(errors: &[ReconstructionError], threshold: f64) -> Option<usize> {
    errors.iter().find(|e| e.rms <= threshold).map(|e| e.k)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::synergy::pca;

    /// Deterministic pseudo-random postures with a few strong directions.
    fn postures(m: usize, n: usize) -> Vec<f64> {
        let mut x = 0.123_f64;
        let mut next = move || {
            x = (x * 3.7 + 0.31).fract();
            x - 0.5
        };
        let mut out = Vec::with_capacity(m * n);
        for _ in 0..m {
            let a = [next() * 2.0, next(), next() * 0.3];
            for j in 0..n {
                let jf = j as f64;
                out.push(0.4 + a[0] * (jf * 0.3).sin() + a[1] * (jf * 0.7).cos() + a[2] * ((j % 3) as f64) + 0.01 * next());
            }
        }
        out
    }

    #[test]
    fn in_sample_squared_error_is_the_discarded_variance() {
        let (m, n) = (40, 6);
        let x = postures(m, n);
        let p = pca(&x, n).unwrap();
        for e in in_sample(&p, &x) {
            // Σ‖x − x̂ₖ‖² = (m − 1) Σ_{j>k} λⱼ: RMS² · m n against the tail of the variances
            let tail: f64 = p.variance[e.k..].iter().sum::<f64>() * (m - 1) as f64;
            let got = e.rms * e.rms * (m * n) as f64;
            assert!((got - tail).abs() <= 1e-10 * (1.0 + tail), "k = {}: {got} vs {tail}", e.k);
        }
    }

    #[test]
    fn leave_one_out_equals_a_pca_of_the_rest_done_from_scratch() {
        let (n, per) = (5, 7);
        let x = postures(6 * per, n);
        let trials: Vec<&[f64]> = x.chunks(per * n).collect();
        let scatters: Vec<Scatter> = trials.iter().map(|t| Scatter::of(t, n)).collect();
        let folds: Vec<Vec<usize>> = (0..trials.len()).map(|t| vec![t]).collect();
        let got = cross_validated(n, &trials, &scatters, &folds).unwrap();
        // the same by brute force: PCA of the other trials' rows, errors summed by hand
        let mut sq = vec![0.0; n];
        let mut worst = vec![0.0f64; n];
        for t in 0..trials.len() {
            let rest: Vec<f64> = (0..trials.len()).filter(|&u| u != t).flat_map(|u| trials[u].to_vec()).collect();
            let p = pca(&rest, n).unwrap();
            for row in trials[t].chunks(n) {
                for k in 1..=n {
                    let d: Vec<f64> = row.iter().zip(&p.mean).map(|(a, b)| a - b).collect();
                    let mut xhat = p.mean.clone();
                    for s in &p.synergies[..k] {
                        let c: f64 = d.iter().zip(s).map(|(a, b)| a * b).sum();
                        xhat.iter_mut().zip(s).for_each(|(h, s)| *h += c * s);
                    }
                    for (a, b) in row.iter().zip(&xhat) {
                        sq[k - 1] += (a - b) * (a - b);
                        worst[k - 1] = worst[k - 1].max((a - b).abs());
                    }
                }
            }
        }
        for e in &got {
            let rms = (sq[e.k - 1] / x.len() as f64).sqrt();
            assert!((e.rms - rms).abs() <= 1e-9 * (1.0 + rms), "k = {}: {} vs {rms}", e.k, e.rms);
            assert!((e.worst - worst[e.k - 1]).abs() <= 1e-9, "k = {}", e.k);
        }
        assert_eq!(enough_synergies(&got, got[2].rms), Some(3));
        assert_eq!(enough_synergies(&got, -1.0), None);
    }
}
