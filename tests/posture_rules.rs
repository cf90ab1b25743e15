//! The final-window rule against closed forms.

use handsyn::dataset::window_mean;

fn wm(samples: &[(f64, f64)], w: f64) -> f64 {
    let qs: Vec<[f64; 1]> = samples.iter().map(|s| [s.1]).collect();
    let mut out = [0.0];
    window_mean(
        samples.iter().zip(&qs).map(|(s, q)| (s.0, &q[..])),
        w,
        &mut out,
    );
    out[0]
}

#[test]
fn linear_signal_unevenly_sampled_gives_its_midpoint_value() {
    // q = 2t + 1; the mean over [2.5, 4] is q(3.25) = 7.5 however it is sampled
    let ts = [0.0, 0.1, 0.5, 0.55, 2.0, 3.7, 3.71, 3.72, 4.0];
    let s: Vec<(f64, f64)> = ts.iter().map(|&t| (t, 2.0 * t + 1.0)).collect();
    assert!((wm(&s, 1.5) - 7.5).abs() < 1e-14);
}

#[test]
fn piecewise_linear_by_hand() {
    // ∫_{0.5}^{1} t dt = 0.375, ∫_{1}^{3} 1 dt = 2; mean over 2.5 s = 0.95
    let s = [(0.0, 0.0), (1.0, 1.0), (3.0, 1.0)];
    assert!((wm(&s, 2.5) - 0.95).abs() < 1e-14);
}

#[test]
fn dense_samples_do_not_outweigh_sparse_ones() {
    // 0 for the first half of the window, then a jump to 1 held for the second half:
    // many samples in the first half must not pull the mean toward 0
    let mut s: Vec<(f64, f64)> = (0..=100).map(|i| (i as f64 * 0.01, 0.0)).collect();
    s.push((1.0 + 1e-9, 1.0));
    s.push((2.0, 1.0));
    assert!((wm(&s, 2.0) - 0.5).abs() < 1e-8);
}

#[test]
fn window_longer_than_trial_covers_the_trial() {
    let s = [(5.0, 0.0), (7.0, 2.0)];
    assert!((wm(&s, 10.0) - 1.0).abs() < 1e-14);
}

#[test]
fn zero_window_or_single_sample_gives_the_last_sample() {
    let s = [(0.0, 3.0), (1.0, 4.0)];
    assert_eq!(wm(&s, 0.0), 4.0);
    assert_eq!(wm(&[(2.0, -1.5)], 0.5), -1.5);
}

#[test]
fn resampling_a_linear_signal_gives_it_back_at_even_times() {
    use handsyn::dataset::resample;
    // q = (3t − 1, −t) sampled unevenly, with a repeated time: resampled at 0, 0.5, …, 4
    let ts = [0.0, 0.1, 0.5, 0.5, 2.0, 3.7, 3.71, 4.0];
    let rows: Vec<f64> = ts.iter().flat_map(|&t| [3.0 * t - 1.0, -t]).collect();
    let (t, q) = resample(&ts, &rows, 2, 9);
    for (j, &tj) in t.iter().enumerate() {
        assert!((tj - 0.5 * j as f64).abs() < 1e-15);
        assert!((q[2 * j] - (3.0 * tj - 1.0)).abs() < 1e-14, "t = {tj}: {}", q[2 * j]);
        assert!((q[2 * j + 1] + tj).abs() < 1e-14);
    }
    // a single sample (a trial of no duration) is every resampled posture
    let (t, q) = resample(&[1.5], &[0.25], 1, 3);
    assert_eq!((t, q), (vec![1.5; 3], vec![0.25; 3]));
}
