//! The real West & Hogan CyberGlove recordings through the cyberglove-23 profile, checked
//! against a straightforward reading of the same CSV written here.

mod common;

use std::collections::BTreeMap;

use handsyn::dataset::{ingest, Dataset, PostureRule};
use handsyn::synergy::pca;

type Key = (String, String, String);

/// (time, 15 model joints) per trial, mapped by hand as the profile documents it:
/// flexions negated, TR = T_ABD, TA = −T_Rot (the glove's zero and the hand's are both the flat
/// hand), abductions relative to the middle (little to ring).
fn read_by_hand() -> BTreeMap<Key, Vec<(f64, [f64; 15])>> {
    let path = common::shared().join("datasets/west-hogan-r2g/recordings.csv");
    let mut rdr = csv::Reader::from_path(path).unwrap();
    let h: Vec<String> = rdr.headers().unwrap().iter().map(String::from).collect();
    let col = |name: &str| h.iter().position(|c| c == name).unwrap();
    let c: Vec<usize> = [
        "T_Rot", "T_ABD", "T_MCP", "T_IP", "I_ABD", "M_ABD", "I_MCP", "I_PIP", "M_MCP", "M_PIP",
        "R_ABD", "R_MCP", "R_PIP", "L_ABD", "L_MCP", "L_PIP",
    ]
    .iter()
    .map(|n| col(n))
    .collect();
    let mut trials: BTreeMap<Key, Vec<(f64, [f64; 15])>> = BTreeMap::new();
    for rec in rdr.records() {
        let r = rec.unwrap();
        let v = |i: usize| -> f64 { r[c[i]].parse().unwrap() };
        let q = [
            v(1),
            -v(0),
            -v(2),
            -v(3),
            v(4) - v(5),
            -v(6),
            -v(7),
            -v(8),
            -v(9),
            v(10) - v(5),
            -v(11),
            -v(12),
            v(13) - v(10),
            -v(14),
            -v(15),
        ];
        let t: f64 = r[3].parse().unwrap();
        trials
            .entry((r[0].to_string(), r[1].to_string(), r[2].to_string()))
            .or_default()
            .push((t, q));
    }
    trials
}

fn load(rule: PostureRule) -> Dataset {
    let mut ds = Dataset::load(&common::root().join("datasets/west-hogan-r2g")).unwrap();
    ds.posture = rule;
    ds
}

fn key(t: &handsyn::dataset::Trial) -> Key {
    (
        t.subject.clone().unwrap(),
        t.object.clone(),
        t.trial.clone(),
    )
}

/// Mean over [T − w, T] by a second route: cumulative trapezoid integral I(t), then
/// (I(T) − I(T − w)) / w with I interpolated linearly... exactly, since I is piecewise quadratic
/// we evaluate the partial segment directly.
fn window_reference(s: &[(f64, [f64; 15])], w: f64, j: usize) -> f64 {
    let mut cum = vec![0.0; s.len()];
    for k in 1..s.len() {
        cum[k] = cum[k - 1] + 0.5 * (s[k].1[j] + s[k - 1].1[j]) * (s[k].0 - s[k - 1].0);
    }
    let t_end = s.last().unwrap().0;
    let a = (t_end - w).max(s[0].0);
    // integral from s[0].0 to a
    let mut below = 0.0;
    for k in 1..s.len() {
        if s[k].0 >= a {
            let (t0, t1) = (s[k - 1].0, s[k].0);
            let f = if t1 > t0 { (a - t0) / (t1 - t0) } else { 0.0 };
            let qa = s[k - 1].1[j] + f * (s[k].1[j] - s[k - 1].1[j]);
            below = cum[k - 1] + 0.5 * (s[k - 1].1[j] + qa) * (a - t0);
            break;
        }
    }
    (cum[s.len() - 1] - below) / (t_end - a)
}

#[test]
fn ingests_all_trials_with_each_posture_rule() {
    let reference = read_by_hand();
    assert_eq!(reference.len(), 140);

    let last = ingest(&load(PostureRule::LastSample {}), &mut |_| {}).unwrap();
    assert_eq!(last.n_rows, 165_174);
    assert_eq!(last.trials.len(), 140);
    assert_eq!(
        last.objects,
        [
            "scissors",
            "zip_tie",
            "screwdriver",
            "harness_tied",
            "harness_untied"
        ]
    );
    for t in &last.trials {
        let s = &reference[&key(t)];
        assert_eq!(t.n_samples as usize, s.len());
        assert_eq!(t.t_end, Some(s.last().unwrap().0));
        for j in 0..15 {
            assert_eq!(
                t.posture[j],
                s.last().unwrap().1[j],
                "last sample {:?} joint {j}",
                key(t)
            );
        }
    }

    let w = 0.5;
    let window = ingest(&load(PostureRule::FinalWindow { window_s: w }), &mut |_| {}).unwrap();
    assert_eq!(window.trials.len(), 140);
    for t in &window.trials {
        let s = &reference[&key(t)];
        for j in 0..15 {
            let r = window_reference(s, w, j);
            assert!(
                (t.posture[j] - r).abs() < 1e-12,
                "window {:?} joint {j}: {} vs {r}",
                key(t),
                t.posture[j]
            );
        }
    }
    // the window rule differs from the last sample somewhere (the hand still moves at the end)
    let max_diff = last
        .trials
        .iter()
        .zip(&window.trials)
        .flat_map(|(a, b)| a.posture.iter().zip(&b.posture).map(|(x, y)| (x - y).abs()))
        .fold(0.0, f64::max);
    assert!(
        max_diff > 1e-3,
        "window and last-sample postures coincide: {max_diff}"
    );

    // per-object mean over the object's trials
    for handsyn::dataset::ObjectMean { object: o, n_trials: k, posture: mean } in window.object_means() {
        let ts: Vec<_> = window.trials.iter().filter(|t| t.object == o).collect();
        assert_eq!(k, ts.len());
        assert_eq!(k, 28);
        for j in 0..15 {
            let m = ts.iter().map(|t| t.posture[j]).sum::<f64>() / k as f64;
            assert!((mean[j] - m).abs() < 1e-14);
        }
    }

    // the profile warns (ring MCP beyond anatomical range) but does not reject
    assert!(window.warnings.iter().any(|w| w.joint == "RM"));
}

#[test]
fn explained_variance_equals_svd_of_centred_matrix() {
    for rule in [
        PostureRule::LastSample {},
        PostureRule::FinalWindow { window_s: 0.5 },
        PostureRule::EverySample {},
    ] {
        let ing = ingest(&load(rule), &mut |_| {}).unwrap();
        let x = ing.pca_postures();
        let expected_rows = if rule == (PostureRule::EverySample {}) {
            165_174
        } else {
            140
        };
        assert_eq!(x.len(), expected_rows * 15);
        let p = pca(&x, 15).unwrap();
        let svd = common::svd_explained(&x, 15);
        for (k, (a, b)) in p.explained().iter().zip(&svd).enumerate() {
            assert!((a - b).abs() < 1e-10, "{rule:?} S{}: {a} vs SVD {b}", k + 1);
        }
    }
}

#[test]
fn a_dataset_without_objects_toml_runs_on_the_automatic_layout() {
    let ds = load(PostureRule::FinalWindow { window_s: 0.5 });
    assert!(
        ds.layouts.path.is_none(),
        "west-hogan-r2g has no objects.toml"
    );
    let ing = ingest(&ds, &mut |_| {}).unwrap();
    let grasps =
        handsyn::stages::grasps::object_grasps(&ds.hand, &ds.layouts, &ing.object_means(), handsyn::grasp::Stiffness::NOMINAL)
            .unwrap();
    assert_eq!(grasps.len(), 5);
    for g in &grasps {
        // centre = mean of the five fingertips; contacts = the fingertips, PCWF
        assert_eq!(
            g.limb_names,
            [
                "thumb.distal",
                "index.distal",
                "middle.distal",
                "ring.distal",
                "little.distal"
            ]
        );
        let pose = handsyn::hand::HandPose::new(&ds.hand, &g.posture);
        let tips = pose.fingertips();
        let centroid = tips.iter().fold(nalgebra::Vector3::zeros(), |a, t| a + t) / 5.0;
        assert!((centroid - g.placed.center).norm() < 1e-12);
        let m = &g.matrices;
        assert_eq!((m.rank_g, m.c(), m.h()), (6, 15, 9), "{}", g.object);
        assert_eq!(m.h(), m.e + m.p(), "{}", g.object);
        // the thumb, mapped from the glove's flat-hand zero (TA = -T_Rot, TR = T_ABD), is
        // within the hand's limits on every grasp, and opposes: its tip on the palm side
        for (jnt, q) in ds.hand.joints().zip(&g.posture).take(4) {
            let [lo, hi] = jnt.limits;
            assert!((lo..=hi).contains(q), "{}: {} = {q}", g.object, jnt.name);
        }
        assert!(!g.status.contains(": TR =") && !g.status.contains(": TA ="), "{}: {}", g.object, g.status);
        assert!(tips[0].z < -20.0, "{}: thumb tip {:?}", g.object, tips[0]);
        // what remains outside is the ring finger, whose glove gains the profile explains
        for note in g.status.split("; ").filter(|n| *n != "ok") {
            assert!(note.starts_with("posture outside the hand's limits: R"), "{}: {note}", g.object);
        }
    }
    assert!(!ds.profile.limits_note.is_empty());
}

/// The resample rule against interpolation written here: at t_j = t₀ + j (t₁ − t₀)/(N − 1),
/// the straight line between the last sample at or before t_j and the next one.
fn resampled_by_hand(s: &[(f64, [f64; 15])], samples: usize) -> Vec<[f64; 15]> {
    let (t0, t1) = (s[0].0, s.last().unwrap().0);
    (0..samples)
        .map(|j| {
            let t = if j + 1 == samples { t1 } else { t0 + (t1 - t0) * j as f64 / (samples - 1) as f64 };
            let idx = s.partition_point(|x| x.0 <= t);
            if idx == s.len() {
                return s[idx - 1].1;
            }
            let (a, b) = (&s[idx - 1], &s[idx]);
            let w = (t - a.0) / (b.0 - a.0);
            std::array::from_fn(|k| a.1[k] + w * (b.1[k] - a.1[k]))
        })
        .collect()
}

#[test]
fn resample_and_trial_mean_rules_against_the_csv_read_by_hand() {
    let reference = read_by_hand();
    let n = 100;
    let ing = ingest(&load(PostureRule::Resample { samples: n as u32 }), &mut |_| {}).unwrap();
    let s = ing.samples.as_ref().expect("the resample rule gives PCA many postures per trial");
    assert_eq!(s.rows.len(), 140 * n * 15);
    for (ti, t) in ing.trials.iter().enumerate() {
        let by_hand = resampled_by_hand(&reference[&key(t)], n);
        let rows: Vec<usize> = (0..s.trial.len()).filter(|&r| s.trial[r] as usize == ti).collect();
        assert_eq!(rows.len(), n, "{:?}", key(t));
        for (r, q) in rows.iter().zip(&by_hand) {
            for j in 0..15 {
                let got = s.rows[r * 15 + j];
                assert!((got - q[j]).abs() < 1e-12, "{:?} row {r} joint {j}: {got} vs {}", key(t), q[j]);
            }
        }
        // the trial's own posture (for the grasps) is its last sample
        assert_eq!(t.posture, reference[&key(t)].last().unwrap().1.to_vec());
    }
    // each trial weighs the same: PCA takes n postures of each
    assert_eq!(ing.pca_postures().len(), 140 * n * 15);

    let mean = ingest(&load(PostureRule::TrialMean {}), &mut |_| {}).unwrap();
    assert!(mean.samples.is_none());
    for t in &mean.trials {
        let s = &reference[&key(t)];
        let span = s.last().unwrap().0 - s[0].0;
        for j in 0..15 {
            let integral: f64 = s.windows(2).map(|w| 0.5 * (w[0].1[j] + w[1].1[j]) * (w[1].0 - w[0].0)).sum();
            let r = integral / span;
            assert!((t.posture[j] - r).abs() < 1e-12, "{:?} joint {j}: {} vs {r}", key(t), t.posture[j]);
        }
    }
}
