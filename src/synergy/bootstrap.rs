//! Are the synergies stable? Trials resampled with replacement, PCA of each resample, and
//! percentile confidence intervals of each component's variance explained and of each
//! synergy's loadings. Seeded and deterministic whatever the thread count: resample b draws
//! from its own generator, seeded from (seed, b). No I/O.

use rayon::prelude::*;

use super::pca::{Pca, Scatter};
use super::similarity::matched_cosines;
use crate::random::SplitMix64;

/// The `q` quantile (0 ≤ q ≤ 1) of sorted values, linear between order statistics
/// (Hyndman & Fan's type 7, the default of R and NumPy).
pub fn quantile(sorted: &[f64], q: f64) -> f64 {
    let h = (sorted.len() - 1) as f64 * q;
    let lo = h.floor() as usize;
    let hi = (lo + 1).min(sorted.len() - 1);
    sorted[lo] + (h - lo as f64) * (sorted[hi] - sorted[lo])
}

/// A confidence interval, [low, high].
pub type Interval = [f64; 2];

/// Percentile intervals over the resamples.
#[derive(Debug, Clone, PartialEq)]
pub struct BootstrapIntervals {
    /// Resamples drawn, and those whose PCA failed (too few or identical postures drawn):
    /// the intervals come from the others.
    pub resamples: usize,
    pub failed: usize,
    /// Per component k: the interval of its fraction of variance explained.
    pub explained: Vec<Interval>,
    /// Per synergy k and joint i: the interval of loading i of the resample's synergy matched
    /// to the estimate's Sₖ (by [`matched_cosines`]) and signed to agree with it.
    pub loadings: Vec<Vec<Interval>>,
}

/// Bootstrap of the PCA of `trials` (each trial's statistics): `resamples` draws of as many
/// trials as there are, with replacement; intervals at `confidence` (e.g. 0.95) around the
/// estimate `estimate` (the PCA of all of them, whose synergies the resamples are matched to).
pub fn bootstrap(trials: &[Scatter], estimate: &Pca, resamples: usize, seed: u64, confidence: f64) -> BootstrapIntervals {
    let n = estimate.mean.len();
    let t = trials.len() as u64;
    let draws: Vec<Option<(Vec<f64>, Vec<Vec<f64>>)>> = (0..resamples)
        .into_par_iter()
        .map(|b| {
            let mut rng = SplitMix64::new(seed ^ (b as u64).wrapping_mul(0xD1B5_4A32_D192_ED03));
            let mut times = vec![0usize; trials.len()];
            for _ in 0..t {
                times[rng.below(t) as usize] += 1;
            }
            let p = Scatter::combine(n, trials.iter().zip(times.iter().copied())).pca().ok()?;
            let matched = matched_cosines(&estimate.synergies, &p.synergies);
            let loadings = estimate
                .synergies
                .iter()
                .zip(matched)
                .map(|(s, m)| {
                    let (j, _) = m.expect("as many synergies as the estimate");
                    let sign = if s.iter().zip(&p.synergies[j]).map(|(a, b)| a * b).sum::<f64>() < 0.0 { -1.0 } else { 1.0 };
                    p.synergies[j].iter().map(|v| sign * v).collect()
                })
                .collect();
            Some((p.explained(), loadings))
        })
        .collect();
    let ok: Vec<&(Vec<f64>, Vec<Vec<f64>>)> = draws.iter().flatten().collect();
    let alpha = (1.0 - confidence) / 2.0;
    let interval = |mut v: Vec<f64>| -> Interval {
        if v.is_empty() {
            return [f64::NAN, f64::NAN];
        }
        v.sort_by(f64::total_cmp);
        [quantile(&v, alpha), quantile(&v, 1.0 - alpha)]
    };
    BootstrapIntervals {
        resamples,
        failed: resamples - ok.len(),
        explained: (0..n).map(|k| interval(ok.iter().map(|d| d.0[k]).collect())).collect(),
        loadings: (0..n)
            .map(|k| (0..n).map(|i| interval(ok.iter().map(|d| d.1[k][i]).collect())).collect())
            .collect(),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn quantiles_are_type_7() {
        let v = [1.0, 2.0, 4.0, 8.0];
        assert_eq!(quantile(&v, 0.0), 1.0);
        assert_eq!(quantile(&v, 1.0), 8.0);
        // h = 3 × 0.5 = 1.5: halfway between 2 and 4
        assert_eq!(quantile(&v, 0.5), 3.0);
    }
}
