//! PCA against independent references.

mod common;

use handsyn::synergy::pca;

use common::Lcg;

/// A random orthonormal n × n basis (columns), from nalgebra's QR.
fn random_basis(n: usize, rng: &mut Lcg) -> nalgebra::DMatrix<f64> {
    let a = nalgebra::DMatrix::from_fn(n, n, |_, _| rng.centered());
    a.qr().q()
}

fn dot(a: &[f64], b: &[f64]) -> f64 {
    a.iter().zip(b).map(|(x, y)| x * y).sum()
}

#[test]
fn recovers_known_axes_and_variances() {
    let n = 15;
    let mut rng = Lcg(7);
    let q = random_basis(n, &mut rng);
    let mu: Vec<f64> = (0..n).map(|j| 0.3 + 0.1 * j as f64).collect();
    // postures μ ± a_k q_k: mean exactly μ, covariance Σ 2 a_k² q_k q_kᵀ / (m − 1)
    let a: Vec<f64> = (0..n).map(|k| 1.0 / (1.0 + k as f64)).collect();
    let m = 2 * n;
    let mut data = Vec::with_capacity(m * n);
    for k in 0..n {
        for sgn in [1.0, -1.0] {
            data.extend((0..n).map(|j| mu[j] + sgn * a[k] * q[(j, k)]));
        }
    }
    let p = pca(&data, n).unwrap();
    for j in 0..n {
        assert!((p.mean[j] - mu[j]).abs() < 1e-14, "mean[{j}]");
    }
    for k in 0..n {
        let expected = 2.0 * a[k] * a[k] / (m - 1) as f64;
        assert!(
            (p.variance[k] - expected).abs() < 1e-12 * expected.max(1e-3),
            "variance[{k}] {} vs {expected}",
            p.variance[k]
        );
        let qk: Vec<f64> = (0..n).map(|j| q[(j, k)]).collect();
        let c = dot(&p.synergies[k], &qk);
        assert!(
            (c.abs() - 1.0).abs() < 1e-10,
            "synergy {k} is not ±q_{k}: |cos| = {}",
            c.abs()
        );
    }
}

fn random_postures(m: usize, n: usize, seed: u64) -> Vec<f64> {
    // correlated data: x = L z with a fixed random L, plus an offset
    let mut rng = Lcg(seed);
    let l: Vec<f64> = (0..n * n).map(|_| rng.centered()).collect();
    let mut data = Vec::with_capacity(m * n);
    for _ in 0..m {
        let z: Vec<f64> = (0..n).map(|_| rng.centered()).collect();
        for i in 0..n {
            data.push(1.0 + dot(&l[i * n..(i + 1) * n], &z) * (1.0 + i as f64 / 4.0));
        }
    }
    data
}

#[test]
fn synergies_are_orthonormal_and_ordered() {
    let n = 15;
    let data = random_postures(400, n, 11);
    let p = pca(&data, n).unwrap();
    for a in 0..n {
        for b in 0..n {
            let expected = if a == b { 1.0 } else { 0.0 };
            assert!(
                (dot(&p.synergies[a], &p.synergies[b]) - expected).abs() < 1e-12,
                "S{a}·S{b}"
            );
        }
    }
    assert!(
        p.variance.windows(2).all(|w| w[0] >= w[1]),
        "variances not decreasing"
    );
    // sign rule: the largest-magnitude component of each column is positive
    for s in &p.synergies {
        let lead = s
            .iter()
            .cloned()
            .fold(0.0f64, |acc, v| if v.abs() > acc.abs() { v } else { acc });
        assert!(lead > 0.0);
    }
    let cum = p.cumulative();
    assert!((cum[n - 1] - 1.0).abs() < 1e-12);
}

#[test]
fn mean_and_variances_match_two_pass_reference() {
    let n = 15;
    let data = random_postures(300, n, 5);
    let p = pca(&data, n).unwrap();
    let (mean, cov) = common::two_pass(&data, n);
    for j in 0..n {
        assert!((p.mean[j] - mean[j]).abs() < 1e-13);
    }
    // variance along each synergy = sᵀ C s, with C from the plain two-pass reference
    for (k, s) in p.synergies.iter().enumerate() {
        let cs: Vec<f64> = (0..n).map(|i| dot(&cov[i], s)).collect();
        let v = dot(s, &cs);
        assert!(
            (p.variance[k] - v).abs() < 1e-12 * p.variance[0],
            "variance {k}: {} vs {v}",
            p.variance[k]
        );
        // and s is an eigenvector: C s = λ s
        for i in 0..n {
            assert!((cs[i] - p.variance[k] * s[i]).abs() < 1e-10 * p.variance[0]);
        }
    }
    // total variance = trace of the reference covariance
    let trace: f64 = (0..n).map(|i| cov[i][i]).sum();
    assert!((p.variance.iter().sum::<f64>() - trace).abs() < 1e-12 * trace);
    // explained fractions equal those of an SVD of the centred matrix
    let svd = common::svd_explained(&data, n);
    for (a, b) in p.explained().iter().zip(&svd) {
        assert!((a - b).abs() < 1e-12);
    }
}

#[test]
fn unchanged_by_row_order() {
    let n = 15;
    let m = 200;
    let data = random_postures(m, n, 3);
    // reverse and interleave the rows
    let mut order: Vec<usize> = (0..m).rev().collect();
    order.sort_by_key(|&i| (i % 7, i));
    let permuted: Vec<f64> = order
        .iter()
        .flat_map(|&i| data[i * n..(i + 1) * n].to_vec())
        .collect();
    let a = pca(&data, n).unwrap();
    let b = pca(&permuted, n).unwrap();
    for j in 0..n {
        assert!((a.mean[j] - b.mean[j]).abs() < 1e-14);
        assert!((a.variance[j] - b.variance[j]).abs() < 1e-12 * a.variance[0]);
        for i in 0..n {
            assert!(
                (a.synergies[j][i] - b.synergies[j][i]).abs() < 1e-9,
                "S{} joint {i}",
                j + 1
            );
        }
    }
}

#[test]
fn fewer_postures_than_joints_is_an_error() {
    let data = vec![0.5; 14 * 15];
    let err = pca(&data, 15).unwrap_err().to_string();
    assert!(
        err.contains("at least as many postures as joints (15), got 14"),
        "{err}"
    );
}
