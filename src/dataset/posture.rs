//! Per-trial posture rules, computed while streaming (memory bounded by the samples in a window).

use std::collections::VecDeque;

use super::config::PostureRule;

/// Time-weighted mean of a piecewise-linear signal over its final `window_s` seconds.
///
/// `samples` are `(t, q)` with non-decreasing t; the signal is the linear interpolation between
/// samples (trapezoidal rule), so unevenly sampled stretches count by duration, not by sample
/// count. The window is `[max(t_last − window_s, t_first), t_last]`, with the value at its start
/// interpolated. A window of zero length (window_s = 0, a single sample, or all samples at one
/// time) gives the last sample.
pub fn window_mean<'a, I>(samples: I, window_s: f64, out: &mut [f64])
where
    I: IntoIterator<Item = (f64, &'a [f64])>,
    I::IntoIter: DoubleEndedIterator + Clone,
{
    let it = samples.into_iter();
    let (t_end, last) = it
        .clone()
        .next_back()
        .expect("window_mean needs at least one sample");
    let t_first = it.clone().next().map(|(t, _)| t).unwrap();
    let a = (t_end - window_s).max(t_first);
    let span = t_end - a;
    if span <= 0.0 {
        out.copy_from_slice(last);
        return;
    }
    out.iter_mut().for_each(|v| *v = 0.0);
    let mut prev: Option<(f64, &[f64])> = None;
    for (t, q) in it {
        if let Some((t0, q0)) = prev {
            if t > a && t > t0 {
                // segment [t0, t] clipped to [a, t]; value at the clipped start interpolated
                let s = a.max(t0);
                let w = (s - t0) / (t - t0);
                let dt = t - s;
                for ((o, &x0), &x1) in out.iter_mut().zip(q0).zip(q) {
                    let xs = x0 + w * (x1 - x0);
                    *o += 0.5 * (xs + x1) * dt;
                }
            }
        }
        prev = Some((t, q));
    }
    out.iter_mut().for_each(|v| *v /= span);
}

/// `samples` postures evenly spaced in time from the first of `times` to the last, by linear
/// interpolation between the samples (`rows`: row-major, one row of `n` per time; times
/// non-decreasing). The last posture is the last sample itself; a trial of zero span (one
/// sample, or all at one time) gives its last sample every time. Returns the times and the
/// postures, row-major.
pub fn resample(times: &[f64], rows: &[f64], n: usize, samples: usize) -> (Vec<f64>, Vec<f64>) {
    assert!(!times.is_empty() && rows.len() == times.len() * n && samples >= 2);
    let last = times.len() - 1;
    let (t0, t1) = (times[0], times[last]);
    let mut out_t = Vec::with_capacity(samples);
    let mut out = Vec::with_capacity(samples * n);
    let mut i = 0; // segment [times[i], times[i + 1]]
    for j in 0..samples {
        let t = if j + 1 == samples { t1 } else { t0 + (t1 - t0) * (j as f64 / (samples - 1) as f64) };
        out_t.push(t);
        if t >= t1 || t1 <= t0 {
            out.extend_from_slice(&rows[last * n..]);
            continue;
        }
        while i + 1 < last && times[i + 1] <= t {
            i += 1;
        }
        let (ta, tb) = (times[i], times[i + 1]);
        let (a, b) = (&rows[i * n..(i + 1) * n], &rows[(i + 1) * n..(i + 2) * n]);
        if tb > ta {
            let w = (t - ta) / (tb - ta);
            out.extend(a.iter().zip(b).map(|(x, y)| x + w * (y - x)));
        } else {
            out.extend_from_slice(b);
        }
    }
    (out_t, out)
}

/// What a trial keeps of its samples, by rule.
#[derive(Debug)]
enum Kept {
    /// The latest sample only (last-sample, every-sample).
    Last,
    /// The samples inside the final window plus the one just before it.
    Window(f64),
    /// The running trapezoidal integral over the trial (trial-mean).
    Integral(Vec<f64>),
    /// Every sample (resample): times and row-major postures.
    All { samples: usize, times: Vec<f64>, rows: Vec<f64> },
}

/// Running state of one trial under a posture rule.
#[derive(Debug)]
pub(crate) struct TrialAccumulator {
    n_joints: usize,
    /// The latest samples: for most rules one, for the window rule those in the window plus
    /// the one just before it. Time is the sample's index where the recordings have none
    /// under the trial-mean and resample rules.
    window: VecDeque<(f64, Vec<f64>)>,
    kept: Kept,
    /// The first sample's time (or index), for the trial-mean rule's span.
    t_first: f64,
    pub n_samples: u64,
    pub t_start: Option<f64>,
    /// Whether the recordings have time (the first sample's time was a number).
    timed: bool,
}

impl TrialAccumulator {
    pub fn new(rule: PostureRule, n_joints: usize) -> Self {
        let kept = match rule {
            PostureRule::FinalWindow { window_s } => Kept::Window(window_s),
            PostureRule::LastSample {} | PostureRule::EverySample {} => Kept::Last,
            PostureRule::TrialMean {} => Kept::Integral(vec![0.0; n_joints]),
            PostureRule::Resample { samples } => Kept::All { samples: samples as usize, times: Vec::new(), rows: Vec::new() },
        };
        TrialAccumulator {
            n_joints,
            window: VecDeque::new(),
            kept,
            t_first: 0.0,
            n_samples: 0,
            t_start: None,
            timed: false,
        }
    }

    /// Time of the latest sample, if the recordings have time.
    pub fn t_last(&self) -> Option<f64> {
        self.window.back().map(|(t, _)| *t).filter(|_| self.timed)
    }

    /// Adds a sample (t is NaN when the recordings have no time column).
    pub fn push(&mut self, t: f64, q: &[f64]) {
        debug_assert_eq!(q.len(), self.n_joints);
        if self.n_samples == 0 {
            self.timed = !t.is_nan();
            self.t_start = Some(t).filter(|_| self.timed);
        }
        // without time, the trial-mean and resample rules go by sample index
        let t = if self.timed { t } else { self.n_samples as f64 };
        if self.n_samples == 0 {
            self.t_first = t;
        }
        self.n_samples += 1;
        match &mut self.kept {
            Kept::Window(w) => {
                let start = t - *w;
                let recycled = if self.window.len() >= 2 && self.window[1].0 <= start {
                    self.window.pop_front()
                } else {
                    None
                };
                while self.window.len() >= 2 && self.window[1].0 <= start {
                    self.window.pop_front();
                }
                match recycled {
                    Some((_, mut buf)) => {
                        buf.copy_from_slice(q);
                        self.window.push_back((t, buf));
                    }
                    None => self.window.push_back((t, q.to_vec())),
                }
                return;
            }
            Kept::Integral(sum) => {
                if let Some((t0, q0)) = self.window.back() {
                    let dt = t - t0;
                    sum.iter_mut().zip(q0).zip(q).for_each(|((s, a), b)| *s += 0.5 * (a + b) * dt);
                }
            }
            Kept::All { times, rows, .. } => {
                times.push(t);
                rows.extend_from_slice(q);
            }
            Kept::Last => {}
        }
        // keep only the latest sample, reusing its buffer
        if let Some((tb, buf)) = self.window.back_mut() {
            *tb = t;
            buf.copy_from_slice(q);
        } else {
            self.window.push_back((t, q.to_vec()));
        }
    }

    /// The trial's posture under the rule (rad, hand order).
    pub fn posture(&self) -> Vec<f64> {
        let mut out = vec![0.0; self.n_joints];
        let (t_end, last) = self.window.back().expect("trial has a sample");
        match &self.kept {
            Kept::Window(w) => window_mean(
                self.window.iter().map(|(t, q)| (*t, q.as_slice())),
                *w,
                &mut out,
            ),
            Kept::Integral(sum) if *t_end > self.t_first => {
                let span = t_end - self.t_first;
                out.iter_mut().zip(sum).for_each(|(o, s)| *o = s / span);
            }
            _ => out.copy_from_slice(last),
        }
        out
    }

    /// Under the resample rule, the trial's resampled times (s, or sample index without time)
    /// and postures (row-major); `None` under the other rules.
    pub fn resampled(&self) -> Option<(Vec<f64>, Vec<f64>)> {
        match &self.kept {
            Kept::All { samples, times, rows } => Some(resample(times, rows, self.n_joints, *samples)),
            _ => None,
        }
    }
}
