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

/// Running state of one trial under a posture rule.
#[derive(Debug)]
pub(crate) struct TrialAccumulator {
    n_joints: usize,
    /// The samples still needed: for the last-sample rules one, for the window rule those in the
    /// window plus the one just before it.
    window: VecDeque<(f64, Vec<f64>)>,
    window_s: Option<f64>,
    pub n_samples: u64,
    pub t_start: Option<f64>,
}

impl TrialAccumulator {
    pub fn new(rule: PostureRule, n_joints: usize) -> Self {
        let window_s = match rule {
            PostureRule::FinalWindow { window_s } => Some(window_s),
            PostureRule::LastSample {} | PostureRule::EverySample {} => None,
        };
        TrialAccumulator {
            n_joints,
            window: VecDeque::new(),
            window_s,
            n_samples: 0,
            t_start: None,
        }
    }

    /// Time of the latest sample, if the recordings have time.
    pub fn t_last(&self) -> Option<f64> {
        self.window.back().map(|(t, _)| *t).filter(|t| !t.is_nan())
    }

    /// Adds a sample (t is NaN when the recordings have no time column).
    pub fn push(&mut self, t: f64, q: &[f64]) {
        debug_assert_eq!(q.len(), self.n_joints);
        if self.n_samples == 0 {
            self.t_start = Some(t).filter(|t| !t.is_nan());
        }
        self.n_samples += 1;
        match self.window_s {
            None => {
                // keep only the latest sample, reusing its buffer
                if let Some((tb, buf)) = self.window.back_mut() {
                    *tb = t;
                    buf.copy_from_slice(q);
                } else {
                    self.window.push_back((t, q.to_vec()));
                }
            }
            Some(w) => {
                let start = t - w;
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
            }
        }
    }

    /// The trial's posture under the rule (rad, hand order).
    pub fn posture(&self) -> Vec<f64> {
        let mut out = vec![0.0; self.n_joints];
        match self.window_s {
            None => out.copy_from_slice(&self.window.back().expect("trial has a sample").1),
            Some(w) => window_mean(
                self.window.iter().map(|(t, q)| (*t, q.as_slice())),
                w,
                &mut out,
            ),
        }
        out
    }
}
