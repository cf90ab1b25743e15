//! The embedded synthetic dataset: reproducible, and shaped like real grasp data.

mod common;

use handsyn::dataset::{ingest, Dataset};
use handsyn::hand::Hand;
use handsyn::synergy::pca;
use handsyn::synth::{self, GraspKind, CATALOGUE};

fn dataset() -> Dataset {
    Dataset::load(&common::root().join("datasets/santello-synthetic")).unwrap()
}

#[test]
fn committed_files_are_what_the_generator_writes() {
    let root = common::root();
    let hand = Hand::load(&root.join("datasets/hands/paradigmatic.toml")).unwrap();
    let committed =
        std::fs::read_to_string(root.join("datasets/santello-synthetic/recordings.csv")).unwrap();
    assert!(
        committed == synth::recordings_csv(&hand, synth::DEFAULT_SEED),
        "recordings.csv differs from `handsyn synth` output"
    );
    let catalogue =
        std::fs::read_to_string(root.join("datasets/santello-synthetic/catalogue.csv")).unwrap();
    assert_eq!(catalogue, synth::catalogue_csv());
    let objects =
        std::fs::read_to_string(root.join("datasets/santello-synthetic/objects.toml")).unwrap();
    assert_eq!(objects, synth::objects_toml());
    // another seed gives other data
    assert_ne!(committed, synth::recordings_csv(&hand, 1));
}

#[test]
fn fifty_seven_objects_five_trials_within_limits() {
    let ds = dataset();
    let ing = ingest(&ds, &mut |_| {}).unwrap();
    assert_eq!(ing.objects.len(), 57);
    assert_eq!(ing.trials.len(), 57 * 5);
    let limits: Vec<[f64; 2]> = ds.hand.joints().map(|j| j.limits).collect();
    for t in &ing.trials {
        for (q, [lo, hi]) in t.posture.iter().zip(&limits) {
            assert!(
                lo <= q && q <= hi,
                "{} trial {}: {q} outside [{lo}, {hi}]",
                t.object,
                t.trial
            );
        }
    }
    assert!(ing.warnings.is_empty());
}

/// The share of the total variance on the two largest eigenvalues of a covariance matrix.
fn two_largest_share(c: &nalgebra::DMatrix<f64>) -> f64 {
    let mut ev: Vec<f64> = c.clone().symmetric_eigenvalues().iter().copied().collect();
    ev.sort_by(|a, b| b.total_cmp(a));
    (ev[0] + ev[1]) / ev.iter().sum::<f64>()
}

/// The sample covariance (over trials, mean removed) of generated postures.
fn sample_covariance(rows: &[[f64; 15]]) -> nalgebra::DMatrix<f64> {
    let n = rows.len() as f64;
    let mean: [f64; 15] = std::array::from_fn(|j| rows.iter().map(|r| r[j]).sum::<f64>() / n);
    nalgebra::DMatrix::from_fn(15, 15, |i, j| {
        rows.iter().map(|r| (r[i] - mean[i]) * (r[j] - mean[j])).sum::<f64>() / (n - 1.0)
    })
}

#[test]
fn the_first_two_synergies_explain_what_a_second_route_and_the_generator_say() {
    let ing = ingest(&dataset(), &mut |_| {}).unwrap();
    let postures = ing.pca_postures();
    let p = pca(&postures, 15).unwrap();
    let two = p.cumulative()[1];
    // a second route to the same number: the sample covariance and its eigenvalues, here
    let rows: Vec<[f64; 15]> = postures
        .chunks(15)
        .map(|r| std::array::from_fn(|j| r[j]))
        .collect();
    assert_eq!(rows.len(), 57 * 5);
    let here = two_largest_share(&sample_covariance(&rows));
    assert!((two - here).abs() < 1e-12, "PCA {two}, covariance eigenvalues {here}");
    // what datasets of this size from the same generator give (other seeds): the committed one
    // is a typical draw, not an outlier of its seed
    let hand = Hand::load(&common::root().join("datasets/hands/paradigmatic.toml")).unwrap();
    let shares: Vec<f64> = (1..=24u64)
        .map(|seed| {
            let rows: Vec<[f64; 15]> = synth::postures(&hand, seed).into_iter().map(|r| r.2).collect();
            two_largest_share(&sample_covariance(&rows))
        })
        .collect();
    let k = shares.len() as f64;
    let mean = shares.iter().sum::<f64>() / k;
    let sd = (shares.iter().map(|s| (s - mean).powi(2)).sum::<f64>() / (k - 1.0)).sqrt();
    assert!((two - mean).abs() <= 4.0 * sd, "S1+S2 explain {two}; other seeds {mean} ± {sd}");
    // and as in Santello et al. (1998), where the first two explained more than 80 %
    assert!(two > 0.8, "S1+S2 explain {two}");
}

fn pearson(x: &[f64], y: &[f64]) -> f64 {
    let n = x.len() as f64;
    let (mx, my) = (x.iter().sum::<f64>() / n, y.iter().sum::<f64>() / n);
    let sxy: f64 = x.iter().zip(y).map(|(a, b)| (a - mx) * (b - my)).sum();
    let sxx: f64 = x.iter().map(|a| (a - mx).powi(2)).sum();
    let syy: f64 = y.iter().map(|b| (b - my).powi(2)).sum();
    sxy / (sxx * syy).sqrt()
}

#[test]
fn aperture_follows_object_size_and_grasp_kind_shapes_the_hand() {
    let ds = dataset();
    let ing = ingest(&ds, &mut |_| {}).unwrap();
    let idx = |j: &str| ds.hand.joint_index(j).unwrap();
    let means = ing.object_means();
    let flexion = |q: &[f64]| {
        ["IM", "IP", "MM", "MP"]
            .iter()
            .map(|j| q[idx(j)])
            .sum::<f64>()
    };
    for kind in [GraspKind::Precision, GraspKind::Power] {
        let (sizes, flex): (Vec<f64>, Vec<f64>) = CATALOGUE
            .iter()
            .zip(&means)
            .filter(|(c, _)| c.2 == kind)
            .map(|(c, m)| {
                assert_eq!(c.0, m.object);
                (c.1.ln(), flexion(&m.posture))
            })
            .unzip();
        let r = pearson(&sizes, &flex);
        assert!(
            r < -0.7,
            "{kind:?}: finger flexion should fall as objects grow, r = {r}"
        );
    }
    // ring and little wrap around power-grasped objects
    let curl = |kind: GraspKind| {
        let v: Vec<f64> = CATALOGUE
            .iter()
            .zip(&means)
            .filter(|(c, _)| c.2 == kind)
            .map(|(_, m)| m.posture[idx("RM")] + m.posture[idx("LM")])
            .collect();
        v.iter().sum::<f64>() / v.len() as f64
    };
    assert!(curl(GraspKind::Power) > curl(GraspKind::Precision) + 0.3);
}

#[test]
fn trials_scatter_around_their_object() {
    let ing = ingest(&dataset(), &mut |_| {}).unwrap();
    let means = ing.object_means();
    let mut within = 0.0;
    let mut count = 0.0;
    for handsyn::dataset::ObjectMean { object: o, posture: m, .. } in &means {
        for t in ing.trials.iter().filter(|t| &t.object == o) {
            within += t
                .posture
                .iter()
                .zip(m)
                .map(|(a, b)| (a - b).powi(2))
                .sum::<f64>();
            count += 1.0;
        }
    }
    let within_sd = (within / (count * 15.0)).sqrt();
    // E[Σ (x − x̄)²] = (T − 1) σ² for T trials of an object: SD σ_trial √((T − 1)/T); the
    // estimate's relative standard error is 1/√(2 · dof), dof = 57 · 4 · 15
    let t = synth::TRIALS as f64;
    let expected = synth::SIGMA_TRIAL * ((t - 1.0) / t).sqrt();
    let se = 1.0 / (2.0 * means.len() as f64 * (t - 1.0) * 15.0).sqrt();
    assert!(
        (within_sd / expected - 1.0).abs() <= 4.0 * se,
        "within-object SD {within_sd} rad, the generator's {expected} (relative SE {se})"
    );
    let (grand, _) = common::two_pass(
        &means.iter().flat_map(|m| m.posture.clone()).collect::<Vec<_>>(),
        15,
    );
    let between: f64 = means
        .iter()
        .map(|m| {
            m.posture
                .iter()
                .zip(&grand)
                .map(|(a, b)| (a - b).powi(2))
                .sum::<f64>()
        })
        .sum();
    let between_sd = (between / (means.len() as f64 * 15.0)).sqrt();
    assert!(
        between_sd > 3.0 * within_sd,
        "between {between_sd} vs within {within_sd}"
    );
}
