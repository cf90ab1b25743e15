//! Per-subject calibration of raw glove sensors (`calibration = "calibration.csv"` in
//! `dataset.toml`): each sensor value becomes `gain × raw + offset`, in the dataset's angle
//! unit, before the profile maps sensors to joints. Raw CyberGlove values are 8-bit sensor
//! counts; a calibration session gives each subject's gain and offset per sensor.
//!
//! The file is CSV with the columns `sensor`, `gain`, `offset` and, optionally, `subject`:
//! without `subject` its rows apply to every recording; with it, each trial takes its own
//! subject's rows, and a subject the file does not calibrate is an error.

use std::collections::HashMap;
use std::path::{Path, PathBuf};

use super::profile::Profile;
use super::csv_file::{csv_error, csv_reader, parse_number};
use crate::error::{Error, Result};
use crate::quantity::COEFFICIENT;

/// Gains and offsets per subject and sensor.
#[derive(Debug, Clone, PartialEq)]
pub struct Calibration {
    pub path: PathBuf,
    /// Whether the file has a `subject` column (rows per subject) or applies to everyone.
    pub per_subject: bool,
    /// (subject, or "" without a subject column) → sensor → (gain, offset).
    entries: HashMap<String, HashMap<String, (f64, f64)>>,
}

impl Calibration {
    /// Reads and checks a calibration file: finite gains (non-zero, within ±1e6) and offsets,
    /// no sensor twice for one subject, every sensor a profile term reads calibrated for every
    /// subject, and, when the profile lists its sensors, only those.
    pub fn load(path: &Path, profile: &Profile) -> Result<Calibration> {
        let (mut rdr, _, offset) = csv_reader(path)?;
        let header = rdr.headers().map_err(|e| csv_error(path, e, 0))?.clone();
        let col = |name: &str| header.iter().position(|h| h == name);
        let need = |name: &str| col(name).ok_or_else(|| Error::csv(path, 1, Some(name), "column missing (a calibration file has the columns subject (optional), sensor, gain, offset)"));
        let (sensor_c, gain_c, offset_c) = (need("sensor")?, need("gain")?, need("offset")?);
        let subject_c = col("subject");
        let mut entries: HashMap<String, HashMap<String, (f64, f64)>> = HashMap::new();
        let mut record = csv::ByteRecord::new();
        loop {
            match rdr.read_byte_record(&mut record) {
                Ok(false) => break,
                Ok(true) => {}
                Err(e) => return Err(csv_error(path, e, offset)),
            }
            let line = record.position().map(|p| p.line() + offset).unwrap_or(0);
            let text = |c: usize, name: &str| -> Result<String> {
                match std::str::from_utf8(&record[c]) {
                    Ok("") => Err(Error::csv(path, line, Some(name), "empty value")),
                    Ok(s) => Ok(s.to_owned()),
                    Err(_) => Err(Error::csv(path, line, Some(name), "not valid UTF-8")),
                }
            };
            let subject = subject_c.map(|c| text(c, "subject")).transpose()?.unwrap_or_default();
            let sensor = text(sensor_c, "sensor")?;
            if let Some(known) = &profile.sensors {
                if !known.contains(&sensor) {
                    return Err(Error::csv(path, line, Some("sensor"), format!(
                        "`{sensor}` is not a sensor of profile {} ({})", profile.name, known.join(" ")
                    )));
                }
            }
            let gain = parse_number(path, line, "gain", &record[gain_c])?;
            let gain = COEFFICIENT.check(gain).map_err(|e| Error::csv(path, line, Some("gain"), e))?;
            if gain == 0.0 {
                return Err(Error::csv(path, line, Some("gain"), "a gain of 0 maps every reading to the offset"));
            }
            let offset = parse_number(path, line, "offset", &record[offset_c])?;
            let offset = COEFFICIENT.check(offset).map_err(|e| Error::csv(path, line, Some("offset"), e))?;
            let of_subject = entries.entry(subject.clone()).or_default();
            if of_subject.insert(sensor.clone(), (gain, offset)).is_some() {
                return Err(Error::csv(path, line, Some("sensor"), format!(
                    "sensor `{sensor}` is calibrated twice{}", if subject.is_empty() { String::new() } else { format!(" for subject {subject}") }
                )));
            }
        }
        if entries.is_empty() {
            return Err(Error::csv(path, 1, None, "the calibration file has no rows"));
        }
        let mut subjects: Vec<&String> = entries.keys().collect();
        subjects.sort();
        for s in subjects {
            for j in &profile.joints {
                for t in &j.terms {
                    if !entries[s].contains_key(&t.column) {
                        return Err(Error::csv(path, 1, Some("sensor"), format!(
                            "sensor `{}`, which profile {} reads, is not calibrated{}", t.column, profile.name,
                            if s.is_empty() { String::new() } else { format!(" for subject {s}") }
                        )));
                    }
                }
            }
        }
        Ok(Calibration { path: path.to_path_buf(), per_subject: subject_c.is_some(), entries })
    }

    /// The (gain, offset) of each of `columns` for `subject` (1, 0 where a column is not
    /// calibrated: an unused channel); None when the file calibrates per subject and not
    /// this one.
    pub fn gains(&self, subject: Option<&str>, columns: &[&str]) -> Option<Vec<(f64, f64)>> {
        let key = if self.per_subject { subject? } else { "" };
        let of = self.entries.get(key)?;
        Some(columns.iter().map(|c| of.get(*c).copied().unwrap_or((1.0, 0.0))).collect())
    }

    /// The error of a trial whose subject this file does not calibrate.
    pub fn missing(&self, subject: Option<&str>) -> String {
        let mut known: Vec<&str> = self.entries.keys().map(String::as_str).collect();
        known.sort();
        match subject {
            Some(s) => format!("subject {s} is not in the calibration file {} (its subjects: {})", self.path.display(), known.join(" ")),
            None => format!("the calibration file {} calibrates per subject and this trial has no subject", self.path.display()),
        }
    }
}

/// One file's calibration per trial: each trial's gains for the file's sensor columns, taken
/// once per trial.
pub(super) struct Calibrator<'a> {
    calibration: &'a Calibration,
    columns: Vec<&'a str>,
    by_subject: HashMap<String, std::rc::Rc<[(f64, f64)]>>,
}

impl<'a> Calibrator<'a> {
    pub(super) fn new(calibration: &'a Calibration, columns: Vec<&'a str>) -> Self {
        Calibrator { calibration, columns, by_subject: HashMap::new() }
    }

    /// The gains of `subject` for the columns, or the error message when it has none.
    pub(super) fn of(&mut self, subject: Option<&str>) -> std::result::Result<std::rc::Rc<[(f64, f64)]>, String> {
        let key = subject.unwrap_or("");
        if let Some(g) = self.by_subject.get(key) {
            return Ok(g.clone());
        }
        let g: std::rc::Rc<[(f64, f64)]> = self
            .calibration
            .gains(subject, &self.columns)
            .ok_or_else(|| self.calibration.missing(subject))?
            .into();
        self.by_subject.insert(key.to_owned(), g.clone());
        Ok(g)
    }
}

/// `values[i] = gain_i × values[i] + offset_i`.
#[inline]
pub(super) fn apply(values: &mut [f64], gains: &[(f64, f64)]) {
    for (v, &(g, o)) in values.iter_mut().zip(gains) {
        *v = g * *v + o;
    }
}
