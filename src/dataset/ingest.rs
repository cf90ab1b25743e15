//! Streaming ingest: CSV recordings → per-trial postures in rad, in the hand's joint order.
//!
//! Rows are read one at a time; memory is bounded by the number of trials (and, for the
//! final-window rule, by the samples inside each trial's window), except under the
//! every-sample rule, whose output is every sample.

use std::collections::HashMap;
use std::path::{Path, PathBuf};

use super::config::{Dataset, KeyColumns, PostureRule};
use super::posture::TrialAccumulator;
use super::profile::OnLimit;
use crate::error::{Error, Result};
use crate::paths::{open_regular, LineBounded};
use crate::quantity::{ANGLE, TIME};

/// Longest line a recording may have (a glove row is well under a kilobyte).
const MAX_LINE_BYTES: usize = 1 << 20;

/// One trial and the posture its rule gives.
#[derive(Debug, Clone, PartialEq)]
pub struct Trial {
    pub subject: Option<String>,
    pub object: String,
    pub trial: String,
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
    fn beyond(v: f64, [lo, hi]: [f64; 2]) -> f64 {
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
    /// Objects in report order (declared order, else first appearance).
    pub objects: Vec<String>,
    /// Trials grouped by object in `objects` order, first appearance within an object.
    pub trials: Vec<Trial>,
    /// Every sample's posture, row-major (rows × n joints), under the every-sample rule.
    pub samples: Option<Vec<f64>>,
    /// Data rows read, over all files.
    pub n_rows: u64,
    pub warnings: Vec<LimitWarning>,
}

impl Ingested {
    /// The postures that enter PCA, row-major: every sample under the every-sample rule,
    /// otherwise one per trial.
    pub fn pca_postures(&self) -> Vec<f64> {
        match &self.samples {
            Some(s) => s.clone(),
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

/// A joint's linear map resolved against one file's header.
pub(super) struct ResolvedJoint {
    /// (index into the row's parsed sensor values, factor in profile units per recorded unit)
    pub(super) terms: Vec<(usize, f64)>,
    pub(super) offset: f64,
    pub(super) limits: [f64; 2],
}

impl ResolvedJoint {
    /// The joint's angle in the profile's units from the row's sensor values.
    #[inline]
    pub(super) fn angle(&self, values: &[f64]) -> f64 {
        self.offset + self.terms.iter().map(|&(s, f)| f * values[s]).sum::<f64>()
    }
}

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
        accs: Vec::new(),
        object_order: Vec::new(),
        samples: matches!(rule, PostureRule::EverySample {}).then(Vec::new),
        warnings: vec![None; n],
        n_rows: 0,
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
        bytes_before += file_len;
        progress(bytes_before);
    }
    st.finish(dataset, joint_names)
}

/// A recording's CSV reader (fields trimmed, lines bounded) and the file's length in bytes.
pub(super) fn csv_reader(
    path: &Path,
) -> Result<(csv::Reader<LineBounded<std::io::BufReader<std::fs::File>>>, u64)> {
    let file = open_regular(path)?;
    let len = file.metadata().map(|m| m.len()).unwrap_or(0);
    let rdr = csv::ReaderBuilder::new()
        .trim(csv::Trim::All)
        .from_reader(LineBounded::new(
            std::io::BufReader::with_capacity(1 << 16, file),
            MAX_LINE_BYTES,
        ));
    Ok((rdr, len))
}

/// The trials found so far, over every recording file.
struct Trials {
    keys: HashMap<(Option<String>, String, String), usize>,
    /// (subject, object, trial) per trial, in order of first appearance.
    trial_keys: Vec<(Option<String>, String, String)>,
    /// The recording file of each trial.
    trial_file: Vec<usize>,
    accs: Vec<TrialAccumulator>,
    object_order: Vec<String>,
    /// Every sample's posture under the every-sample rule, row-major.
    samples: Option<Vec<f64>>,
    /// The first out-of-limit sample per joint and the count (profiles with on_limit = "warn").
    warnings: Vec<Option<LimitWarning>>,
    n_rows: u64,
}

/// Where one recording file keeps what: its header, key columns, and the profile's joints
/// resolved to its sensor columns.
pub(super) struct FileLayout {
    pub(super) names: Vec<String>,
    pub(super) subject_col: Option<usize>,
    pub(super) object_col: usize,
    pub(super) trial_col: usize,
    pub(super) time_col: Option<usize>,
    /// Sensor columns the profile uses, each parsed once per row.
    pub(super) sensor_cols: Vec<usize>,
    pub(super) resolved: Vec<ResolvedJoint>,
}

impl FileLayout {
    /// Checks the header (no empty or repeated names; the key columns the dataset and the
    /// posture rule need) and resolves the profile's terms to its columns.
    pub(super) fn new(
        dataset: &Dataset,
        path: &Path,
        header: &csv::ByteRecord,
        joint_names: &[String],
    ) -> Result<FileLayout> {
        let names: Vec<String> = header
            .iter()
            .map(|h| String::from_utf8_lossy(h).into_owned())
            .collect();
        let mut index: HashMap<&str, usize> = HashMap::new();
        for (i, name) in names.iter().enumerate() {
            if name.is_empty() {
                return Err(Error::csv(
                    path,
                    1,
                    None,
                    format!("header field {} is empty", i + 1),
                ));
            }
            if let Some(prev) = index.insert(name.as_str(), i) {
                return Err(Error::csv(
                    path,
                    1,
                    Some(name),
                    format!("column appears twice (fields {} and {})", prev + 1, i + 1),
                ));
            }
        }
        let key_col = |configured: &Option<String>,
                       default: &str,
                       required: bool,
                       what: &str|
         -> Result<Option<usize>> {
            let explicit = configured.is_some();
            let name = configured.as_deref().unwrap_or(default);
            match index.get(name) {
                Some(&i) => Ok(Some(i)),
                None if required || explicit => Err(Error::csv(
                    path,
                    1,
                    Some(name),
                    format!(
                        "the {what} column is missing (set `columns.{what}` in {})",
                        dataset.config_path.display()
                    ),
                )),
                None => Ok(None),
            }
        };
        let required = |c: Option<usize>, what: &str| {
            c.ok_or_else(|| Error::csv(path, 1, Some(what), "column missing"))
        };
        let c = &dataset.columns;
        let subject_col = key_col(&c.subject, KeyColumns::DEFAULT_SUBJECT, false, "subject")?;
        let object_col = required(key_col(&c.object, KeyColumns::DEFAULT_OBJECT, true, "object")?, "object")?;
        let trial_col = required(key_col(&c.trial, KeyColumns::DEFAULT_TRIAL, true, "trial")?, "trial")?;
        let time_col = key_col(&c.time, KeyColumns::DEFAULT_TIME, false, "time")?;
        if time_col.is_none() && matches!(dataset.posture, PostureRule::FinalWindow { .. }) {
            return Err(Error::csv(
                path,
                1,
                Some(c.time.as_deref().unwrap_or(KeyColumns::DEFAULT_TIME)),
                "the final-window posture rule needs a time column, and this file has none",
            ));
        }
        let (sensor_cols, resolved) = resolve_profile(dataset, path, &names, &index, joint_names)?;
        Ok(FileLayout {
            names,
            subject_col,
            object_col,
            trial_col,
            time_col,
            sensor_cols,
            resolved,
        })
    }
}

/// The profile's joints as sums of terms over sensor slots (each sensor column parsed once per
/// row), with the factor from the recorded unit to the profile's unit folded in.
fn resolve_profile(
    dataset: &Dataset,
    path: &Path,
    names: &[String],
    index: &HashMap<&str, usize>,
    joint_names: &[String],
) -> Result<(Vec<usize>, Vec<ResolvedJoint>)> {
    let profile = &dataset.profile;
    // recorded unit → profile unit, then profile unit → rad
    let unit_factor = dataset.units.to_rad() / profile.units.to_rad();
    let mut sensor_cols: Vec<usize> = Vec::new();
    let mut resolved: Vec<ResolvedJoint> = Vec::with_capacity(joint_names.len());
    for (j, map) in profile.joints.iter().enumerate() {
        let mut terms = Vec::with_capacity(map.terms.len());
        for (k, t) in map.terms.iter().enumerate() {
            let Some(&col) = index.get(t.column.as_str()) else {
                return Err(Error::config(
                    &profile.path,
                    format!("joint.{}.terms[{k}].column", joint_names[j]),
                    format!(
                        "column `{}` is not in {} (its columns: {})",
                        t.column,
                        path.display(),
                        names.join(" ")
                    ),
                ));
            };
            let slot = match sensor_cols.iter().position(|&s| s == col) {
                Some(s) => s,
                None => {
                    sensor_cols.push(col);
                    sensor_cols.len() - 1
                }
            };
            terms.push((slot, t.factor * unit_factor));
        }
        resolved.push(ResolvedJoint {
            terms,
            offset: map.offset,
            limits: map.limits,
        });
    }
    Ok((sensor_cols, resolved))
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
}

impl Reading<'_> {
    /// One data row: its joint angles (checked against the profile's limits) into its trial.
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
        self.joint_angles(values, q, line, &mut st.warnings)?;
        let idx = self.trial_of(record, line, st)?;
        let acc = &mut st.accs[idx];
        if let (Some(prev), false) = (acc.t_last(), t.is_nan()) {
            if t < prev {
                let time_name = layout.time_col.map(|c| names[c].as_str());
                return Err(Error::csv(
                    path,
                    line,
                    time_name,
                    format!(
                        "time goes backwards within trial {}: {t} after {prev}",
                        describe_key(&st.trial_keys[idx])
                    ),
                ));
            }
        }
        acc.push(t, q);
        if let Some(s) = &mut st.samples {
            s.extend_from_slice(q);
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
                return Ok(*i);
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
                st.accs.push(TrialAccumulator::new(dataset.posture, self.joint_names.len()));
                i
            }
        };
        self.last_key = Some((subj.unwrap_or(b"").to_vec(), obj.to_vec(), tri.to_vec(), i));
        Ok(i)
    }
}

impl Trials {
    /// The trials in report order (declared objects first, else order of appearance), each
    /// with its posture by the rule; declared objects without trials and empty recordings
    /// are errors.
    fn finish(self, dataset: &Dataset, joint_names: Vec<String>) -> Result<Ingested> {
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
        for o in &objects {
            for (i, key) in self.trial_keys.iter().enumerate().filter(|(_, k)| &k.1 == o) {
                let acc = &self.accs[i];
                trials.push(Trial {
                    subject: key.0.clone(),
                    object: key.1.clone(),
                    trial: key.2.clone(),
                    file: dataset.recordings[self.trial_file[i]].clone(),
                    n_samples: acc.n_samples,
                    t_start: acc.t_start,
                    t_end: acc.t_last(),
                    posture: acc.posture(),
                });
            }
        }
        Ok(Ingested {
            joint_names,
            objects,
            trials,
            samples: self.samples,
            n_rows: self.n_rows,
            warnings: self.warnings.into_iter().flatten().collect(),
        })
    }
}

fn describe_key(key: &(Option<String>, String, String)) -> String {
    match &key.0 {
        Some(s) => format!("(subject {s}, object {}, trial {})", key.1, key.2),
        None => format!("(object {}, trial {})", key.1, key.2),
    }
}

pub(super) fn parse_number(path: &Path, line: u64, column: &str, field: &[u8]) -> Result<f64> {
    let text = std::str::from_utf8(field)
        .map_err(|_| Error::csv(path, line, Some(column), "not valid UTF-8"))?;
    if text.is_empty() {
        return Err(Error::csv(
            path,
            line,
            Some(column),
            "empty value where a number is expected",
        ));
    }
    match text.parse::<f64>() {
        Ok(v) if v.is_finite() => Ok(v),
        Ok(_) => Err(Error::csv(
            path,
            line,
            Some(column),
            format!("`{text}` is not a finite number"),
        )),
        Err(_) => Err(Error::csv(
            path,
            line,
            Some(column),
            format!("`{text}` is not a number"),
        )),
    }
}

pub(super) fn csv_error(path: &Path, e: csv::Error) -> Error {
    let line = e.position().map(|p| p.line()).unwrap_or(0);
    match e.kind() {
        csv::ErrorKind::UnequalLengths {
            expected_len, len, ..
        } => {
            let message = format!("row has {len} fields, the header has {expected_len}");
            Error::csv(path, line, None, message)
        }
        _ => Error::csv(path, line, None, e),
    }
}
