//! What ingest produces: trials with their postures, per-object means, the limit warnings;
//! and the trials gathered while the recordings are read, put in report order at the end.

use std::collections::HashMap;
use std::path::PathBuf;

use super::config::Dataset;
use super::posture::TrialAccumulator;
use crate::error::{Error, Result};

/// One trial and the posture its rule gives.
#[derive(Debug, Clone, PartialEq)]
pub struct Trial {
    pub subject: Option<String>,
    pub object: String,
    pub trial: String,
    /// The trial's value of each of the dataset's `columns.groups`, in that order.
    pub groups: Vec<String>,
    /// Recording file the trial came from.
    pub file: PathBuf,
    pub n_samples: u64,
    /// Time of the first and last samples, s (when the recordings have time).
    pub t_start: Option<f64>,
    pub t_end: Option<f64>,
    /// Posture, rad, hand joint order.
    pub posture: Vec<f64>,
}

/// Mapped angles outside a joint's profile limits (when the profile says `on_limit = "warn"`).
#[derive(Debug, Clone, PartialEq)]
pub struct LimitWarning {
    pub joint: String,
    /// Samples outside the limits.
    pub count: u64,
    /// The first such sample: file, line, value and the limits, in the profile's units.
    pub first_path: PathBuf,
    pub first_line: u64,
    pub first_value: f64,
    /// The sample farthest outside the limits (the first of equals).
    pub worst_path: PathBuf,
    pub worst_line: u64,
    pub worst_value: f64,
    pub limits: [f64; 2],
}

impl LimitWarning {
    /// How far `v` lies outside `[lo, hi]` (0 inside).
    pub(super) fn beyond(v: f64, [lo, hi]: [f64; 2]) -> f64 {
        (lo - v).max(v - hi).max(0.0)
    }
}

impl std::fmt::Display for LimitWarning {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(
            f,
            "joint {}: {} sample(s) outside limits [{}, {}]; worst at {}:{} ({}), first at {}:{} ({})",
            self.joint,
            self.count,
            self.limits[0],
            self.limits[1],
            self.worst_path.display(),
            self.worst_line,
            self.worst_value,
            self.first_path.display(),
            self.first_line,
            self.first_value
        )
    }
}

/// An object's mean grasp posture over its trials (SPEC §8).
#[derive(Debug, Clone, PartialEq)]
pub struct ObjectMean {
    pub object: String,
    /// Trials averaged.
    pub n_trials: usize,
    /// rad, hand joint order.
    pub posture: Vec<f64>,
}

/// What ingest produces for a dataset.
#[derive(Debug, Clone, PartialEq)]
pub struct Ingested {
    pub joint_names: Vec<String>,
    /// The dataset's group columns (`columns.groups`), in order.
    pub group_names: Vec<String>,
    /// Objects in report order (declared order, else first appearance).
    pub objects: Vec<String>,
    /// Trials grouped by object in `objects` order, first appearance within an object.
    pub trials: Vec<Trial>,
    /// The postures PCA takes under the every-sample and resample rules, each labelled with
    /// its trial.
    pub samples: Option<Samples>,
    /// Data rows read, over all files.
    pub n_rows: u64,
    pub warnings: Vec<LimitWarning>,
    /// Rows dropped as spikes before the posture rule (`drop_spikes = true`), in reading
    /// order: (index into the dataset's recordings, line).
    pub dropped: Vec<(usize, u64)>,
}

impl Ingested {
    /// The postures that enter PCA, row-major: every sample under the every-sample rule,
    /// otherwise one per trial.
    pub fn pca_postures(&self) -> Vec<f64> {
        match &self.samples {
            Some(s) => s.rows.clone(),
            None => self
                .trials
                .iter()
                .flat_map(|t| t.posture.iter().copied())
                .collect(),
        }
    }

    /// Per-object mean posture (arithmetic mean over the object's trials, SPEC §8), with the
    /// number of trials, in `objects` order.
    pub fn object_means(&self) -> Vec<ObjectMean> {
        let n = self.joint_names.len();
        self.objects
            .iter()
            .map(|o| {
                let mut mean = vec![0.0; n];
                let mut k = 0usize;
                for t in self.trials.iter().filter(|t| &t.object == o) {
                    k += 1;
                    mean.iter_mut().zip(&t.posture).for_each(|(m, q)| *m += q);
                }
                mean.iter_mut().for_each(|m| *m /= k as f64);
                ObjectMean {
                    object: o.clone(),
                    n_trials: k,
                    posture: mean,
                }
            })
            .collect()
    }
}

/// Postures of many per trial (every-sample: every sample, in reading order; resample: each
/// trial's resampled postures, trial by trial in report order).
#[derive(Debug, Clone, PartialEq)]
pub struct Samples {
    /// Row-major, one row of n joint angles (rad) per posture.
    pub rows: Vec<f64>,
    /// Each row's trial: an index into [`Ingested::trials`].
    pub trial: Vec<u32>,
    /// Each row's time, s (NaN where the recordings have no time; under the resample rule
    /// without time, the sample index the trial was resampled by).
    pub t: Vec<f64>,
}

/// The trials found so far, over every recording file.
pub(super) struct Trials {
    pub(super) keys: HashMap<(Option<String>, String, String), usize>,
    /// (subject, object, trial) per trial, in order of first appearance.
    pub(super) trial_keys: Vec<(Option<String>, String, String)>,
    /// The recording file of each trial.
    pub(super) trial_file: Vec<usize>,
    /// Each trial's values of the dataset's `columns.groups`.
    pub(super) trial_groups: Vec<Vec<String>>,
    pub(super) accs: Vec<TrialAccumulator>,
    pub(super) object_order: Vec<String>,
    /// Under the every-sample rule, every sample as read, its trial an index into
    /// `trial_keys` (made report order by `finish`).
    pub(super) samples: Option<Samples>,
    /// The first out-of-limit sample per joint and the count (profiles with on_limit = "warn").
    pub(super) warnings: Vec<Option<LimitWarning>>,
    pub(super) n_rows: u64,
    /// Rows dropped as spikes (`drop_spikes = true`): (index into the recordings, line).
    pub(super) dropped: Vec<(usize, u64)>,
}

impl Trials {
    /// The trials in report order (declared objects first, else order of appearance), each
    /// with its posture by the rule; declared objects without trials and empty recordings
    /// are errors.
    pub(super) fn finish(self, dataset: &Dataset, joint_names: Vec<String>) -> Result<Ingested> {
        let objects = match &dataset.objects {
            Some(declared) => {
                for o in declared {
                    if !self.object_order.contains(o) {
                        return Err(Error::data(
                            dataset.config_path.display().to_string(),
                            format!("object `{o}` is declared but has no trials in the recordings"),
                        ));
                    }
                }
                declared.clone()
            }
            None => self.object_order,
        };
        if self.accs.is_empty() {
            return Err(Error::data(
                dataset.config_path.display().to_string(),
                "the recordings hold no data rows",
            ));
        }
        let mut trials: Vec<Trial> = Vec::with_capacity(self.accs.len());
        // reading order → report order of the trials
        let mut report_index = vec![0u32; self.accs.len()];
        let mut samples = self.samples;
        let resampling = matches!(dataset.posture, super::PostureRule::Resample { .. });
        if resampling {
            samples = Some(Samples { rows: Vec::new(), trial: Vec::new(), t: Vec::new() });
        }
        for o in &objects {
            for (i, key) in self.trial_keys.iter().enumerate().filter(|(_, k)| &k.1 == o) {
                let acc = &self.accs[i];
                report_index[i] = trials.len() as u32;
                if let (Some(s), Some((t, rows))) = (samples.as_mut().filter(|_| resampling), acc.resampled()) {
                    s.trial.extend(std::iter::repeat(trials.len() as u32).take(t.len()));
                    s.t.extend(t);
                    s.rows.extend(rows);
                }
                trials.push(Trial {
                    subject: key.0.clone(),
                    object: key.1.clone(),
                    trial: key.2.clone(),
                    groups: self.trial_groups[i].clone(),
                    file: dataset.recordings[self.trial_file[i]].clone(),
                    n_samples: acc.n_samples,
                    t_start: acc.t_start,
                    t_end: acc.t_last(),
                    posture: acc.posture(),
                });
            }
        }
        if let Some(s) = samples.as_mut().filter(|_| !resampling) {
            s.trial.iter_mut().for_each(|i| *i = report_index[*i as usize]);
        }
        Ok(Ingested {
            joint_names,
            group_names: dataset.columns.groups.clone(),
            objects,
            trials,
            samples,
            n_rows: self.n_rows,
            warnings: self.warnings.into_iter().flatten().collect(),
            dropped: self.dropped,
        })
    }
}

pub(super) fn describe_key(key: &(Option<String>, String, String)) -> String {
    match &key.0 {
        Some(s) => format!("(subject {s}, object {}, trial {})", key.1, key.2),
        None => format!("(object {}, trial {})", key.1, key.2),
    }
}
