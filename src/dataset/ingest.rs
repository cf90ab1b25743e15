//! Streaming ingest: CSV recordings → per-trial postures in rad, in the hand's joint order.
//!
//! Rows are read one at a time; memory is bounded by the number of trials (and, for the
//! final-window rule, by the samples inside each trial's window), except under the
//! every-sample rule, whose output is every sample.

use std::collections::HashMap;
use std::path::PathBuf;

use super::config::{Dataset, PostureRule};
use super::posture::TrialAccumulator;
use super::profile::OnLimit;
use super::recording::{csv_error, csv_reader, parse_number, spike, FileLayout};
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
        let (mut rdr, file_len) = csv_reader(path)?;
        let header = rdr.byte_headers().map_err(|e| csv_error(path, e))?.clone();
        let layout = FileLayout::new(dataset, path, &header, &joint_names)?;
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
        };
        let mut record = csv::ByteRecord::new();
        let mut values = vec![0.0; layout.sensor_cols.len()];
        let mut q = vec![0.0; n];
        loop {
            match rdr.read_byte_record(&mut record) {
                Ok(false) => break,
                Ok(true) => {}
                Err(e) => return Err(csv_error(path, e)),
            }
            st.n_rows += 1;
            if st.n_rows % 65_536 == 0 {
                progress(bytes_before + record.position().map(|p| p.byte()).unwrap_or(0));
            }
            reading.row(&record, &mut values, &mut q, &mut st)?;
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
        record: &csv::ByteRecord,
        values: &mut [f64],
        q: &mut [f64],
        st: &mut Trials,
    ) -> Result<()> {
        let (path, layout) = (self.path, self.layout);
        let names = &layout.names;
        let line = record.position().map(|p| p.line()).unwrap_or(0);
        for (v, &col) in values.iter_mut().zip(&layout.sensor_cols) {
            *v = parse_number(path, line, &names[col], &record[col])?;
        }
        let t = match layout.time_col {
            Some(col) => {
                let t = parse_number(path, line, &names[col], &record[col])?;
                TIME.check(t)
                    .map_err(|e| Error::csv(path, line, Some(&names[col]), e))?
            }
            None => f64::NAN,
        };
        if self.spikes.is_none() {
            self.joint_angles(values, q, line, &mut st.warnings)?;
            let idx = self.trial_of(record, line, st)?;
            self.check_time(idx, t, st.accs[idx].t_last(), line, st)?;
            self.take(idx, t, q, st);
            return Ok(());
        }
        let idx = self.trial_of(record, line, st)?;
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
    fn same_groups(&self, record: &csv::ByteRecord, line: u64, i: usize, st: &Trials) -> Result<()> {
        for (&c, first) in self.layout.group_cols.iter().zip(&st.trial_groups[i]) {
            if &record[c] != first.as_bytes() {
                return Err(Error::csv(self.path, line, Some(&self.layout.names[c]), format!(
                    "`{}` changes within trial {}: `{}` after `{first}`; a group column labels whole trials",
                    self.layout.names[c], describe_key(&st.trial_keys[i]), String::from_utf8_lossy(&record[c])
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
                return Err(Error::csv(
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
                return Err(Error::csv(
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
                        return Err(Error::csv(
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
    fn trial_of(&mut self, record: &csv::ByteRecord, line: u64, st: &mut Trials) -> Result<usize> {
        let (path, layout, dataset) = (self.path, self.layout, self.dataset);
        let names = &layout.names;
        let subj = layout.subject_col.map(|c| &record[c]);
        let obj = &record[layout.object_col];
        let tri = &record[layout.trial_col];
        if let Some((s, o, tr, i)) = &self.last_key {
            if subj.unwrap_or(b"") == s.as_slice() && obj == o.as_slice() && tri == tr.as_slice() {
                let i = *i;
                self.same_groups(record, line, i, st)?;
                return Ok(i);
            }
        }
        let text = |c: usize, b: &[u8]| -> Result<String> {
            let s = std::str::from_utf8(b)
                .map_err(|_| Error::csv(path, line, Some(&names[c]), "not valid UTF-8"))?;
            if s.is_empty() {
                return Err(Error::csv(path, line, Some(&names[c]), "empty value"));
            }
            Ok(s.to_owned())
        };
        let key = (
            layout.subject_col.map(|c| text(c, &record[c])).transpose()?,
            text(layout.object_col, obj)?,
            text(layout.trial_col, tri)?,
        );
        let i = match st.keys.get(&key) {
            Some(&i) => {
                if st.trial_file[i] != self.file_idx {
                    return Err(Error::csv(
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
                        return Err(Error::csv(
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
                st.trial_groups.push(layout.group_cols.iter().map(|&c| text(c, &record[c])).collect::<Result<_>>()?);
                st.accs.push(TrialAccumulator::new(dataset.posture, self.joint_names.len()));
                i
            }
        };
        self.same_groups(record, line, i, st)?;
        self.last_key = Some((subj.unwrap_or(b"").to_vec(), obj.to_vec(), tri.to_vec(), i));
        Ok(i)
    }
}
