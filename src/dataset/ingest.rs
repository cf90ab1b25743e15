//! Streaming ingest: CSV recordings → per-trial postures in rad, in the hand's joint order.
//!
//! Rows are read one at a time; memory is bounded by the number of trials (and, for the
//! final-window rule, by the samples inside each trial's window), except under the
//! every-sample rule, whose output is every sample.

use std::collections::HashMap;
use std::fs::File;
use std::path::{Path, PathBuf};

use super::config::{Dataset, KeyColumns, PostureRule};
use super::posture::TrialAccumulator;
use super::profile::OnLimit;
use crate::error::{Error, Result};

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
    pub limits: [f64; 2],
}

impl std::fmt::Display for LimitWarning {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(
            f,
            "joint {}: {} sample(s) outside limits [{}, {}]; first at {}:{} ({})",
            self.joint,
            self.count,
            self.limits[0],
            self.limits[1],
            self.first_path.display(),
            self.first_line,
            self.first_value
        )
    }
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
    pub fn object_means(&self) -> Vec<(String, usize, Vec<f64>)> {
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
                (o.clone(), k, mean)
            })
            .collect()
    }
}

/// A joint's linear map resolved against one file's header.
struct ResolvedJoint {
    /// (index into the row's parsed sensor values, factor in profile units per recorded unit)
    terms: Vec<(usize, f64)>,
    offset: f64,
    limits: [f64; 2],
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
    let profile = &dataset.profile;
    let joint_names: Vec<String> = dataset
        .hand
        .joint_names()
        .iter()
        .map(|s| s.to_string())
        .collect();
    let n = joint_names.len();
    let rule = dataset.posture;
    // recorded unit → profile unit, then profile unit → rad
    let unit_factor = dataset.units.to_rad() / profile.units.to_rad();
    let to_rad = profile.units.to_rad();

    let mut keys: HashMap<(Option<String>, String, String), usize> = HashMap::new();
    let mut trial_keys: Vec<(Option<String>, String, String)> = Vec::new();
    let mut trial_file: Vec<usize> = Vec::new();
    let mut accs: Vec<TrialAccumulator> = Vec::new();
    let mut object_order: Vec<String> = Vec::new();
    let mut samples: Option<Vec<f64>> = matches!(rule, PostureRule::EverySample {}).then(Vec::new);
    let mut warnings: Vec<Option<LimitWarning>> = vec![None; n];
    let mut n_rows = 0u64;
    let mut bytes_before = 0u64;

    for (file_idx, path) in dataset.recordings.iter().enumerate() {
        let file = File::open(path).map_err(|e| Error::io(path, "cannot open recording", e))?;
        let file_len = file.metadata().map(|m| m.len()).unwrap_or(0);
        let mut rdr = csv::ReaderBuilder::new()
            .trim(csv::Trim::All)
            .from_reader(std::io::BufReader::with_capacity(1 << 16, file));
        let header = rdr.byte_headers().map_err(|e| csv_error(path, e))?.clone();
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
        let c = &dataset.columns;
        let subject_col = key_col(&c.subject, KeyColumns::DEFAULT_SUBJECT, false, "subject")?;
        let object_col = key_col(&c.object, KeyColumns::DEFAULT_OBJECT, true, "object")?.unwrap();
        let trial_col = key_col(&c.trial, KeyColumns::DEFAULT_TRIAL, true, "trial")?.unwrap();
        let time_col = key_col(&c.time, KeyColumns::DEFAULT_TIME, false, "time")?;
        if time_col.is_none() && matches!(rule, PostureRule::FinalWindow { .. }) {
            return Err(Error::csv(
                path,
                1,
                Some(c.time.as_deref().unwrap_or(KeyColumns::DEFAULT_TIME)),
                "the final-window posture rule needs a time column, and this file has none",
            ));
        }

        // sensor columns the profile uses, each parsed once per row
        let mut sensor_cols: Vec<usize> = Vec::new();
        let mut resolved: Vec<ResolvedJoint> = Vec::with_capacity(n);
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

        let mut record = csv::ByteRecord::new();
        let mut values = vec![0.0; sensor_cols.len()];
        let mut q = vec![0.0; n];
        let mut last_key: Option<(Vec<u8>, Vec<u8>, Vec<u8>, usize)> = None;
        loop {
            match rdr.read_byte_record(&mut record) {
                Ok(false) => break,
                Ok(true) => {}
                Err(e) => return Err(csv_error(path, e)),
            }
            n_rows += 1;
            let line = record.position().map(|p| p.line()).unwrap_or(0);
            if n_rows % 65_536 == 0 {
                progress(bytes_before + record.position().map(|p| p.byte()).unwrap_or(0));
            }
            for (v, &col) in values.iter_mut().zip(&sensor_cols) {
                *v = parse_number(path, line, &names[col], &record[col])?;
            }
            let t = match time_col {
                Some(col) => parse_number(path, line, &names[col], &record[col])?,
                None => f64::NAN,
            };
            for (j, r) in resolved.iter().enumerate() {
                let v = r.offset + r.terms.iter().map(|&(s, f)| f * values[s]).sum::<f64>();
                q[j] = v * to_rad;
                let [lo, hi] = r.limits;
                if !(lo..=hi).contains(&v) {
                    match profile.on_limit {
                        OnLimit::Error => {
                            return Err(Error::csv(
                                path,
                                line,
                                None,
                                format!(
                                    "joint {} = {v} {} is outside the limits [{lo}, {hi}] of profile {} (set on_limit = \"warn\" there to accept it)",
                                    joint_names[j],
                                    profile.units.as_str(),
                                    profile.path.display()
                                ),
                            ))
                        }
                        OnLimit::Warn => match &mut warnings[j] {
                            Some(w) => w.count += 1,
                            slot @ None => {
                                *slot = Some(LimitWarning {
                                    joint: joint_names[j].clone(),
                                    count: 1,
                                    first_path: path.clone(),
                                    first_line: line,
                                    first_value: v,
                                    limits: [lo, hi],
                                })
                            }
                        },
                    }
                }
            }

            // find the trial; consecutive rows of one trial skip the hash lookup
            let subj = subject_col.map(|c| &record[c]);
            let obj = &record[object_col];
            let tri = &record[trial_col];
            let idx = match &last_key {
                Some((s, o, tr, i))
                    if subj.unwrap_or(b"") == s.as_slice()
                        && obj == o.as_slice()
                        && tri == tr.as_slice() =>
                {
                    *i
                }
                _ => {
                    let text = |c: usize, b: &[u8]| -> Result<String> {
                        let s = std::str::from_utf8(b).map_err(|_| {
                            Error::csv(path, line, Some(&names[c]), "not valid UTF-8")
                        })?;
                        if s.is_empty() {
                            return Err(Error::csv(path, line, Some(&names[c]), "empty value"));
                        }
                        Ok(s.to_owned())
                    };
                    let key = (
                        subject_col.map(|c| text(c, &record[c])).transpose()?,
                        text(object_col, obj)?,
                        text(trial_col, tri)?,
                    );
                    let i = match keys.get(&key) {
                        Some(&i) => {
                            if trial_file[i] != file_idx {
                                return Err(Error::csv(
                                    path,
                                    line,
                                    None,
                                    format!(
                                        "trial {} also appears in {}",
                                        describe_key(&key),
                                        dataset.recordings[trial_file[i]].display()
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
                                        Some(&names[object_col]),
                                        format!(
                                            "object `{}` is not among the objects declared in {}",
                                            key.1,
                                            dataset.config_path.display()
                                        ),
                                    ));
                                }
                            }
                            if !object_order.contains(&key.1) {
                                object_order.push(key.1.clone());
                            }
                            let i = accs.len();
                            keys.insert(key.clone(), i);
                            trial_keys.push(key);
                            trial_file.push(file_idx);
                            accs.push(TrialAccumulator::new(rule, n));
                            i
                        }
                    };
                    last_key = Some((subj.unwrap_or(b"").to_vec(), obj.to_vec(), tri.to_vec(), i));
                    i
                }
            };
            let acc = &mut accs[idx];
            if let (Some(prev), false) = (acc.t_last(), t.is_nan()) {
                if t < prev {
                    return Err(Error::csv(
                        path,
                        line,
                        Some(&names[time_col.unwrap()]),
                        format!(
                            "time goes backwards within trial {}: {t} after {prev}",
                            describe_key(&trial_keys[idx])
                        ),
                    ));
                }
            }
            acc.push(t, &q);
            if let Some(s) = &mut samples {
                s.extend_from_slice(&q);
            }
        }
        bytes_before += file_len;
        progress(bytes_before);
    }

    let objects = match &dataset.objects {
        Some(declared) => {
            for o in declared {
                if !object_order.contains(o) {
                    return Err(Error::data(
                        dataset.config_path.display().to_string(),
                        format!("object `{o}` is declared but has no trials in the recordings"),
                    ));
                }
            }
            declared.clone()
        }
        None => object_order,
    };
    if accs.is_empty() {
        return Err(Error::data(
            dataset.config_path.display().to_string(),
            "the recordings hold no data rows",
        ));
    }
    let mut trials: Vec<Trial> = Vec::with_capacity(accs.len());
    for o in &objects {
        for (i, key) in trial_keys.iter().enumerate().filter(|(_, k)| &k.1 == o) {
            let acc = &accs[i];
            trials.push(Trial {
                subject: key.0.clone(),
                object: key.1.clone(),
                trial: key.2.clone(),
                file: dataset.recordings[trial_file[i]].clone(),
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
        samples,
        n_rows,
        warnings: warnings.into_iter().flatten().collect(),
    })
}

fn describe_key(key: &(Option<String>, String, String)) -> String {
    match &key.0 {
        Some(s) => format!("(subject {s}, object {}, trial {})", key.1, key.2),
        None => format!("(object {}, trial {})", key.1, key.2),
    }
}

fn parse_number(path: &Path, line: u64, column: &str, field: &[u8]) -> Result<f64> {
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

fn csv_error(path: &Path, e: csv::Error) -> Error {
    let line = e.position().map(|p| p.line()).unwrap_or(0);
    let message = match e.kind() {
        csv::ErrorKind::UnequalLengths {
            expected_len, len, ..
        } => {
            format!("row has {len} fields, the header has {expected_len}")
        }
        _ => e.to_string(),
    };
    Error::csv(path, line, None, message)
}
