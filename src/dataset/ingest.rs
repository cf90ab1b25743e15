//! Streaming ingest: recordings (CSV, Parquet or MAT-file, through [`super::rows`]) →
//! per-trial postures in rad, in the hand's joint order.
//!
//! Rows are read one at a time; memory is bounded by the number of trials (and, for the
//! final-window rule, by the samples inside each trial's window), except under the
//! every-sample rule, whose output is every sample.

use std::collections::HashMap;
use std::path::PathBuf;

use super::config::{Dataset, PostureRule};
use super::posture::TrialAccumulator;
use super::profile::OnLimit;
use super::calibration::{apply, Calibrator};
use super::recording::{spike, FileLayout};
use super::rows::{open, Rows};
use super::trials::{describe_key, Ingested, LimitWarning, Samples, Trials};
use crate::error::{Error, Result};
use crate::quantity::{ANGLE, TIME};

/// Reads every recording of `dataset` and applies its posture rule.
/// `progress` is called now and then with the bytes read so far over all files.
pub fn ingest(dataset: &Dataset, progress: &mut dyn FnMut(u64)) -> Result<Ingested> {
    // a dataset may have none (an `import` pipeline needs only its hand and layouts)
    if dataset.recordings.is_empty() {
        return Err(Error::config(
            &dataset.config_path,
            "recordings",
            "no recording files listed",
        ));
    }
    let joint_names = dataset.hand.joint_names_owned();
    let n = joint_names.len();
    let rule = dataset.posture;
    let mut st = Trials {
        keys: HashMap::new(),
        trial_keys: Vec::new(),
        trial_file: Vec::new(),
        trial_groups: Vec::new(),
        accs: Vec::new(),
        object_order: Vec::new(),
        samples: matches!(rule, PostureRule::EverySample {})
            .then(|| Samples { rows: Vec::new(), trial: Vec::new(), t: Vec::new() }),
        warnings: vec![None; n],
        n_rows: 0,
        dropped: Vec::new(),
    };
    let mut bytes_before = 0u64;
    for (file_idx, path) in dataset.recordings.iter().enumerate() {
        let (mut rows, layout, file_len) = open(dataset, file_idx, &joint_names)?;
        let mut reading = Reading {
            dataset,
            path,
            file_idx,
            layout: &layout,
            joint_names: &joint_names,
            last_key: None,
            spikes: dataset.drop_spikes.then(|| SpikeFilter {
                to_rad: dataset.units.to_rad(),
                before: None,
                held: None,
                spare: Vec::new(),
            }),
            calibrator: dataset.calibration.as_ref().map(|c| {
                Calibrator::new(c, layout.sensor_cols.iter().map(|&c| layout.names[c].as_str()).collect())
            }),
            gains: None,
        };
        let mut values = vec![0.0; layout.sensor_cols.len()];
        let mut q = vec![0.0; n];
        while rows.advance(path)? {
            st.n_rows += 1;
            if st.n_rows % 65_536 == 0 {
                progress(bytes_before + rows.bytes_read());
            }
            reading.row(&rows, &mut values, &mut q, &mut st)?;
        }
        reading.flush(&mut q, &mut st)?;
        bytes_before += file_len;
        progress(bytes_before);
    }
    st.finish(dataset, joint_names)
}

/// Reading the rows of one recording file.
struct Reading<'a> {
    dataset: &'a Dataset,
    path: &'a PathBuf,
    file_idx: usize,
    layout: &'a FileLayout,
    joint_names: &'a [String],
    /// The last row's (subject, object, trial) and trial index: consecutive rows of one trial
    /// skip the hash lookup.
    last_key: Option<(Vec<u8>, Vec<u8>, Vec<u8>, usize)>,
    /// Under `drop_spikes`, the rows not yet taken.
    spikes: Option<SpikeFilter>,
    /// The dataset's calibration for this file's sensor columns, and the current trial's
    /// gains (trial index, gain and offset per sensor slot).
    calibrator: Option<Calibrator<'a>>,
    gains: Option<(usize, std::rc::Rc<[(f64, f64)]>)>,
}

/// Under `drop_spikes = true`: each row waits for the next row of its trial, which tells
/// whether it is a spike on one of the channels the profile reads (far from both neighbours,
/// [`spike`], the data check's rule), to be dropped before the posture rule. A trial's first
/// and last rows have one neighbour only and are always taken.
struct SpikeFilter {
    /// Recorded unit → rad.
    to_rad: f64,
    /// The sensor values of the row before the held one, in the same trial.
    before: Option<Vec<f64>>,
    held: Option<Held>,
    /// A buffer to reuse for the next held row.
    spare: Vec<f64>,
}

/// A row read and not yet taken.
struct Held {
    values: Vec<f64>,
    t: f64,
    trial: usize,
    line: u64,
}

impl Reading<'_> {
    /// One data row: its joint angles (checked against the profile's limits) into its trial;
    /// under `drop_spikes`, the row before it of its trial, unless that one is a spike.
    #[inline]
    fn row(
        &mut self,
        rows: &Rows,
        values: &mut [f64],
        q: &mut [f64],
        st: &mut Trials,
    ) -> Result<()> {
        let (path, layout) = (self.path, self.layout);
        let names = &layout.names;
        let line = rows.line();
        for (v, &col) in values.iter_mut().zip(&layout.sensor_cols) {
            *v = rows.number(path, layout, col)?;
        }
        let t = match layout.time_col {
            Some(col) => {
                let t = rows.number(path, layout, col)?;
                TIME.check(t)
                    .map_err(|e| layout.error(path, line, Some(&names[col]), e))?
            }
            None => f64::NAN,
        };
        let idx = self.trial_of(rows, line, st)?;
        self.calibrate(idx, values, line, st)?;
        if self.spikes.is_none() {
            self.joint_angles(values, q, line, &mut st.warnings)?;
            self.check_time(idx, t, st.accs[idx].t_last(), line, st)?;
            self.take(idx, t, q, st);
            return Ok(());
        }
        let last_t = match self.spikes.as_ref().and_then(|f| f.held.as_ref()) {
            Some(h) if h.trial == idx => Some(h.t),
            _ => st.accs[idx].t_last(),
        };
        self.check_time(idx, t, last_t, line, st)?;
        let Some(mut f) = self.spikes.take() else { return Ok(()) };
        let kept = match f.held.take() {
            Some(h) if h.trial == idx => {
                let is_spike = f.before.as_ref().is_some_and(|b| {
                    (0..values.len()).any(|s| spike(b[s], h.values[s], values[s], f.to_rad).is_some())
                });
                if is_spike {
                    st.dropped.push((self.file_idx, h.line));
                } else {
                    self.take_held(&h, q, st)?;
                }
                // the raw neighbour, as the data check sees it
                f.before.replace(h.values)
            }
            Some(h) => {
                self.take_held(&h, q, st)?;
                f.before.take();
                Some(h.values)
            }
            None => f.before.take(),
        };
        let mut buf = kept.unwrap_or_else(|| std::mem::take(&mut f.spare));
        buf.clear();
        buf.extend_from_slice(values);
        f.held = Some(Held { values: buf, t, trial: idx, line });
        self.spikes = Some(f);
        Ok(())
    }

    /// Raw sensor values through the calibration of trial `idx`'s subject, if the dataset has one.
    #[inline]
    fn calibrate(&mut self, idx: usize, values: &mut [f64], line: u64, st: &Trials) -> Result<()> {
        let Some(cal) = self.calibrator.as_mut() else { return Ok(()) };
        if self.gains.as_ref().map(|g| g.0) != Some(idx) {
            let subject = st.trial_keys[idx].0.as_deref();
            let g = cal.of(subject).map_err(|m| {
                let col = self.layout.subject_col.map(|c| self.layout.names[c].as_str());
                self.layout.error(self.path, line, col, m)
            })?;
            self.gains = Some((idx, g));
        }
        if let Some((_, g)) = &self.gains {
            apply(values, g);
        }
        Ok(())
    }

    /// The end of the file: the held row, the last of its trial, is taken.
    fn flush(&mut self, q: &mut [f64], st: &mut Trials) -> Result<()> {
        if let Some(h) = self.spikes.as_mut().and_then(|f| {
            f.before = None;
            f.held.take()
        }) {
            self.take_held(&h, q, st)?;
        }
        Ok(())
    }

    /// A held row taken: its joint angles, into its trial.
    fn take_held(&self, h: &Held, q: &mut [f64], st: &mut Trials) -> Result<()> {
        self.joint_angles(&h.values, q, h.line, &mut st.warnings)?;
        self.take(h.trial, h.t, q, st);
        Ok(())
    }

    /// The joint angles `q` of a row at time `t` into trial `idx` (and the samples).
    fn take(&self, idx: usize, t: f64, q: &[f64], st: &mut Trials) {
        st.accs[idx].push(t, q);
        if let Some(s) = &mut st.samples {
            s.rows.extend_from_slice(q);
            s.trial.push(idx as u32);
            s.t.push(t);
        }
    }

    /// A trial's group columns (`columns.groups`) keep the values of its first row.
    fn same_groups(&self, rows: &Rows, line: u64, i: usize, st: &Trials) -> Result<()> {
        for (&c, first) in self.layout.group_cols.iter().zip(&st.trial_groups[i]) {
            let value = rows.text(c);
            if value.as_ref() != first.as_bytes() {
                return Err(self.layout.error(self.path, line, Some(&self.layout.names[c]), format!(
                    "`{}` changes within trial {}: `{}` after `{first}`; a group column labels whole trials",
                    self.layout.names[c], describe_key(&st.trial_keys[i]), String::from_utf8_lossy(&value)
                )));
            }
        }
        Ok(())
    }

    /// Time never goes backwards within a trial: `t` after the trial's last time read.
    fn check_time(&self, idx: usize, t: f64, last: Option<f64>, line: u64, st: &Trials) -> Result<()> {
        if let (Some(prev), false) = (last, t.is_nan()) {
            if t < prev {
                let time_name = self.layout.time_col.map(|c| self.layout.names[c].as_str());
                return Err(self.layout.error(
                    self.path,
                    line,
                    time_name,
                    format!(
                        "time goes backwards within trial {}: {t} after {prev}",
                        describe_key(&st.trial_keys[idx])
                    ),
                ));
            }
        }
        Ok(())
    }

    /// The row's joint angles q (rad) from its sensor values; a value outside the profile's
    /// limits is an error or, under on_limit = "warn", counted per joint.
    #[inline]
    fn joint_angles(
        &self,
        values: &[f64],
        q: &mut [f64],
        line: u64,
        warnings: &mut [Option<LimitWarning>],
    ) -> Result<()> {
        let profile = &self.dataset.profile;
        let to_rad = profile.units.to_rad();
        for (j, r) in self.layout.resolved.iter().enumerate() {
            let v = r.angle(values);
            q[j] = v * to_rad;
            if let Err(e) = ANGLE.check(q[j]) {
                // whatever on_limit says: no finite arithmetic survives such a value
                return Err(self.layout.error(
                    self.path,
                    line,
                    None,
                    format!(
                        "joint {} = {v:e} {}: {e} (a glitch? no joint turns this far)",
                        self.joint_names[j],
                        profile.units.as_str(),
                    ),
                ));
            }
            let [lo, hi] = r.limits;
            if !(lo..=hi).contains(&v) {
                match profile.on_limit {
                    OnLimit::Error => {
                        return Err(self.layout.error(
                            self.path,
                            line,
                            None,
                            format!(
                                "joint {} = {v} {} is outside the limits [{lo}, {hi}] of profile {} (set on_limit = \"warn\" there to accept it)",
                                self.joint_names[j],
                                profile.units.as_str(),
                                profile.path.display()
                            ),
                        ))
                    }
                    OnLimit::Warn => match &mut warnings[j] {
                        Some(w) => {
                            w.count += 1;
                            if LimitWarning::beyond(v, [lo, hi]) > LimitWarning::beyond(w.worst_value, [lo, hi]) {
                                w.worst_path = self.path.clone();
                                w.worst_line = line;
                                w.worst_value = v;
                            }
                        }
                        slot @ None => {
                            *slot = Some(LimitWarning {
                                joint: self.joint_names[j].clone(),
                                count: 1,
                                first_path: self.path.clone(),
                                first_line: line,
                                first_value: v,
                                worst_path: self.path.clone(),
                                worst_line: line,
                                worst_value: v,
                                limits: [lo, hi],
                            })
                        }
                    },
                }
            }
        }
        Ok(())
    }

    /// The index of the row's trial, a new trial on its first row; a trial split across files
    /// or an undeclared object is an error.
    #[inline]
    fn trial_of(&mut self, rows: &Rows, line: u64, st: &mut Trials) -> Result<usize> {
        let (path, layout, dataset) = (self.path, self.layout, self.dataset);
        let names = &layout.names;
        let subj = layout.subject_col.map(|c| rows.text(c));
        let obj = rows.text(layout.object_col);
        let tri = rows.text(layout.trial_col);
        let subj_bytes: &[u8] = subj.as_deref().unwrap_or(b"");
        if let Some((s, o, tr, i)) = &self.last_key {
            if subj_bytes == s.as_slice() && *obj == **o && *tri == **tr {
                let i = *i;
                self.same_groups(rows, line, i, st)?;
                return Ok(i);
            }
        }
        let text = |c: usize, b: &[u8]| -> Result<String> {
            let s = std::str::from_utf8(b)
                .map_err(|_| layout.error(path, line, Some(&names[c]), "not valid UTF-8"))?;
            if s.is_empty() {
                return Err(layout.error(path, line, Some(&names[c]), "empty value"));
            }
            Ok(s.to_owned())
        };
        let key = (
            layout.subject_col.map(|c| text(c, subj_bytes)).transpose()?,
            text(layout.object_col, &obj)?,
            text(layout.trial_col, &tri)?,
        );
        let i = match st.keys.get(&key) {
            Some(&i) => {
                if st.trial_file[i] != self.file_idx {
                    return Err(layout.error(
                        path,
                        line,
                        None,
                        format!(
                            "trial {} also appears in {}",
                            describe_key(&key),
                            dataset.recordings[st.trial_file[i]].display()
                        ),
                    ));
                }
                i
            }
            None => {
                if let Some(declared) = &dataset.objects {
                    if !declared.contains(&key.1) {
                        return Err(layout.error(
                            path,
                            line,
                            Some(&names[layout.object_col]),
                            format!(
                                "object `{}` is not among the objects declared in {}",
                                key.1,
                                dataset.config_path.display()
                            ),
                        ));
                    }
                }
                if !st.object_order.contains(&key.1) {
                    st.object_order.push(key.1.clone());
                }
                let i = st.accs.len();
                st.keys.insert(key.clone(), i);
                st.trial_keys.push(key);
                st.trial_file.push(self.file_idx);
                st.trial_groups.push(layout.group_cols.iter().map(|&c| text(c, &rows.text(c))).collect::<Result<_>>()?);
                st.accs.push(TrialAccumulator::new(dataset.posture, self.joint_names.len()));
                i
            }
        };
        self.same_groups(rows, line, i, st)?;
        self.last_key = Some((subj_bytes.to_vec(), obj.to_vec(), tri.to_vec(), i));
        Ok(i)
    }
}
