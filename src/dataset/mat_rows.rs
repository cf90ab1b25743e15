//! A MAT-file recording in the layout `[mat]` describes (the Ninapro databases' layout): the
//! samples matrix and its label vectors, presented as the rows of a long-form table whose
//! columns are the key columns (subject, object, trial, time) and the profile's sensors.
//!
//! A row is a sample whose object label is not skipped (rest). Consecutive samples of one
//! label and repetition are one trial; without a repetition variable, each run of a label is
//! that label's next trial (1, 2, …). Sample i (0-based) is at time i / rate_hz.

use std::borrow::Cow;
use std::path::{Path, PathBuf};

use super::config::{Dataset, KeyColumns, MatLabel, MatLayout};
use super::mat::{dims_text, read_mat, MatContents};
use super::recording::FileLayout;
use crate::error::{Error, Result};

/// Key columns first, then the sensors: their positions in [`MatRows::names`].
const OBJECT: usize = 0;
const TRIAL: usize = 1;
const TIME: usize = 2;
const SUBJECT: usize = 3;

pub(super) struct MatRows {
    path: PathBuf,
    layout: MatLayout,
    names: Vec<String>,
    /// First sensor column in `names`.
    first_sensor: usize,
    file_len: u64,
    /// N samples × k sensors, column-major.
    samples: Vec<f64>,
    n: usize,
    objects: Option<Vec<f64>>,
    trials: Option<Vec<f64>>,
    subject: Option<String>,
    /// The current sample (0-based), once started.
    i: Option<usize>,
    /// The current run's object name and trial, as text.
    object: String,
    trial: String,
    /// Runs seen so far per label (the trial number without a repetition variable).
    runs: std::collections::HashMap<i64, u64>,
    /// Whether the sample before the current one was skipped (a run ends there).
    after_skip: bool,
}

impl MatRows {
    pub(super) fn open(dataset: &Dataset, path: &Path) -> Result<MatRows> {
        let Some(layout) = dataset.mat.clone() else {
            return Err(Error::config(&dataset.config_path, "mat", "a MAT-file recording needs a `[mat]` table"));
        };
        let sensors = dataset.profile.sensors.clone().ok_or_else(|| {
            Error::config(&dataset.profile.path, "sensors", "MAT-file recordings need the profile's `sensors` list")
        })?;
        let wanted: Vec<&str> = [Some(layout.samples.as_str()), layout.object.variable(), layout.trial.as_ref().and_then(MatLabel::variable), layout.subject.as_ref().and_then(MatLabel::variable)]
            .into_iter()
            .flatten()
            .collect();
        // a device or a folder is refused as every recording is, before a byte is read
        drop(crate::paths::open_regular(path)?);
        let mut contents = read_mat(path, &wanted).map_err(|e| Error::recording(path, e.place, None, e.message))?;
        let (samples, dims) = take(path, &mut contents, &layout.samples)?;
        let k = sensors.len();
        if dims.len() != 2 || dims[1] != k {
            let hint = if dims.len() == 2 && dims[0] == k { " (transposed? it needs one row per sample)" } else { "" };
            return Err(Error::recording(path, format!("variable `{}`", layout.samples), None, format!(
                "is {}; the profile {} names {k} sensors, so it must be N×{k}{hint}", dims_text(&dims), dataset.profile.name
            )));
        }
        let n = dims[0];
        let vector = |contents: &mut MatContents, name: &str| -> Result<Vec<f64>> {
            let (v, d) = take(path, contents, name)?;
            let is_vector = d.len() == 2 && (d[0] == 1 || d[1] == 1);
            if !is_vector || v.len() != n {
                return Err(Error::recording(path, format!("variable `{name}`"), None, format!(
                    "is {}; it labels the {n} samples of `{}`, so it must be {n}×1", dims_text(&d), layout.samples
                )));
            }
            Ok(v)
        };
        let objects = layout.object.variable().map(|v| vector(&mut contents, v)).transpose()?;
        let trials = layout.trial.as_ref().and_then(MatLabel::variable).map(|v| vector(&mut contents, v)).transpose()?;
        let subject = match &layout.subject {
            None => None,
            Some(MatLabel::Value(v)) => Some(v.value.clone()),
            Some(MatLabel::Variable(name)) => {
                let (v, d) = take(path, &mut contents, name)?;
                if v.len() != 1 {
                    return Err(Error::recording(path, format!("variable `{name}`"), None, format!(
                        "is {}; a subject is one number (or give `subject = {{ value = \"S1\" }}`)", dims_text(&d)
                    )));
                }
                Some(number_text(v[0]).ok_or_else(|| Error::recording(path, format!("variable `{name}`"), None, format!("{} is not a finite number", v[0])))?)
            }
        };
        let c = &dataset.columns;
        let mut names = vec![
            c.object.clone().unwrap_or_else(|| KeyColumns::DEFAULT_OBJECT.into()),
            c.trial.clone().unwrap_or_else(|| KeyColumns::DEFAULT_TRIAL.into()),
            c.time.clone().unwrap_or_else(|| KeyColumns::DEFAULT_TIME.into()),
        ];
        if subject.is_some() {
            names.push(c.subject.clone().unwrap_or_else(|| KeyColumns::DEFAULT_SUBJECT.into()));
        }
        let first_sensor = names.len();
        names.extend(sensors);
        let file_len = std::fs::metadata(path).map(|m| m.len()).unwrap_or(0);
        Ok(MatRows {
            path: path.to_path_buf(),
            object: match &layout.object {
                MatLabel::Value(v) => v.value.clone(),
                MatLabel::Variable(_) => String::new(),
            },
            layout,
            names,
            first_sensor,
            file_len,
            samples,
            n,
            objects,
            trials,
            subject,
            i: None,
            trial: String::new(),
            runs: Default::default(),
            after_skip: true,
        })
    }

    pub(super) fn names(&self) -> &[String] {
        &self.names
    }

    pub(super) fn file_len(&self) -> u64 {
        self.file_len
    }

    /// The integer label of sample `i` in `values` (variable `name`).
    fn label(&self, values: &[f64], i: usize, name: &str) -> Result<i64> {
        let v = values[i];
        if v.is_finite() && v.fract() == 0.0 && v.abs() < 2f64.powi(53) {
            Ok(v as i64)
        } else {
            Err(Error::recording(&self.path, format!("sample {}", i + 1), Some(name), format!("{v} is not an integer label")))
        }
    }

    pub(super) fn advance(&mut self) -> Result<bool> {
        loop {
            let i = self.i.map_or(0, |i| i + 1);
            self.i = Some(i);
            if i >= self.n {
                return Ok(false);
            }
            let label = match (&self.objects, &self.layout.object) {
                (Some(o), MatLabel::Variable(name)) => Some(self.label(o, i, name)?),
                _ => None,
            };
            if label.is_some_and(|l| self.layout.skip.contains(&l)) {
                self.after_skip = true;
                continue;
            }
            let rep = match (&self.trials, &self.layout.trial) {
                (Some(t), Some(MatLabel::Variable(name))) => Some(self.label(t, i, name)?.to_string()),
                (_, Some(MatLabel::Value(v))) => Some(v.value.clone()),
                _ => None,
            };
            let changed = |v: &Option<Vec<f64>>| v.as_ref().is_some_and(|v| v[i] != v[i - 1]);
            let new_run = self.after_skip || changed(&self.objects) || changed(&self.trials);
            self.after_skip = false;
            if new_run {
                if let (Some(l), MatLabel::Variable(name)) = (label, &self.layout.object) {
                    self.object = self.layout.object_name(l).ok_or_else(|| {
                        Error::recording(&self.path, format!("sample {}", i + 1), Some(name), format!(
                            "label {l} has no name in `[mat.objects]` (name it there, or list it in `mat.skip`)"
                        ))
                    })?;
                }
                self.trial = match rep {
                    Some(r) => r,
                    None => {
                        let runs = self.runs.entry(label.unwrap_or(0)).or_insert(0);
                        *runs += 1;
                        runs.to_string()
                    }
                };
            }
            return Ok(true);
        }
    }

    pub(super) fn line(&self) -> u64 {
        self.i.map_or(0, |i| i as u64 + 1)
    }

    pub(super) fn bytes_read(&self) -> u64 {
        (self.file_len as f64 * (self.line() as f64 / self.n.max(1) as f64).min(1.0)) as u64
    }

    pub(super) fn text(&self, col: usize) -> Cow<'_, [u8]> {
        match col {
            OBJECT => Cow::Borrowed(self.object.as_bytes()),
            TRIAL => Cow::Borrowed(self.trial.as_bytes()),
            SUBJECT if self.first_sensor > SUBJECT => Cow::Borrowed(self.subject.as_deref().unwrap_or("").as_bytes()),
            _ => Cow::Owned(self.try_number(col).map(|v| v.to_string()).unwrap_or_default().into_bytes()),
        }
    }

    fn value(&self, col: usize) -> Option<f64> {
        let i = self.i?;
        if col == TIME {
            return Some(i as f64 / self.layout.rate_hz);
        }
        let j = col.checked_sub(self.first_sensor)?;
        Some(self.samples[j * self.n + i])
    }

    pub(super) fn number(&self, path: &Path, layout: &FileLayout, col: usize) -> Result<f64> {
        let line = self.line();
        match self.value(col) {
            Some(v) if v.is_finite() => Ok(v),
            Some(v) => Err(layout.error(path, line, Some(&layout.names[col]), format!(
                "{v} (column {} of `{}`) is not a finite number", col - self.first_sensor + 1, self.layout.samples
            ))),
            None => Err(layout.error(path, line, Some(&layout.names[col]), "a label where a number is expected")),
        }
    }

    pub(super) fn try_number(&self, col: usize) -> Option<f64> {
        self.value(col)
    }
}

/// The values and dimensions of variable `name`, which must be real and numeric.
fn take(path: &Path, contents: &mut MatContents, name: &str) -> Result<(Vec<f64>, Vec<usize>)> {
    let Some((index, var)) = contents.variable(name).map(|(i, v)| (i, v.clone())) else {
        return Err(Error::recording(path, format!("variable `{name}`"), None, format!(
            "no such variable (the file holds: {})", contents.listing()
        )));
    };
    let bad = |why: String| Error::recording(path, format!("variable `{name}`"), None, why);
    if !var.numeric() {
        return Err(bad(format!("is a {} array ({}), not a numeric matrix", var.class, var.describe())));
    }
    if var.complex {
        return Err(bad(format!("is complex ({}); a recording is real", var.describe())));
    }
    // (`[mat]` names each variable once: checked when the dataset is loaded)
    let values = contents.take_values(index).ok_or_else(|| bad("its data was not read".into()))?;
    Ok((values, var.dims))
}

/// A subject number as text: "3" for 3.0, "2.5" otherwise; None when not finite.
fn number_text(v: f64) -> Option<String> {
    v.is_finite().then(|| if v.fract() == 0.0 && v.abs() < 1e15 { format!("{}", v as i64) } else { v.to_string() })
}
