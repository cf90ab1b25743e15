//! One recording file's layout as ingest and the data check read it (key columns, the
//! profile's joints resolved to its sensor columns, how its errors are located), and what
//! makes a sample a spike.

use std::collections::HashMap;
use std::path::Path;

use super::config::{Dataset, KeyColumns, PostureRule, RecordingFormat};
use crate::error::{Error, Result};

/// A jump, rad, that no joint makes between two samples and back: a spike is a sample this
/// far from both neighbours while they are within half of it of each other.
pub const SPIKE_JUMP_RAD: f64 = 0.5;

/// How far sample `b` jumps (rad, the smaller of its two jumps) when it is a spike between its
/// neighbours `a` and `c` (values times `to_rad` are rad); None when it is not one.
pub(super) fn spike(a: f64, b: f64, c: f64, to_rad: f64) -> Option<f64> {
    let (da, dc, span) = ((b - a).abs() * to_rad, (b - c).abs() * to_rad, (c - a).abs() * to_rad);
    (da > SPIKE_JUMP_RAD && dc > SPIKE_JUMP_RAD && span < SPIKE_JUMP_RAD / 2.0).then(|| da.min(dc))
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

/// Where one recording file keeps what: its header, key columns, and the profile's joints
/// resolved to its sensor columns.
pub(super) struct FileLayout {
    pub(super) format: RecordingFormat,
    pub(super) names: Vec<String>,
    pub(super) subject_col: Option<usize>,
    pub(super) object_col: usize,
    pub(super) trial_col: usize,
    pub(super) time_col: Option<usize>,
    /// The dataset's `columns.groups`, in its order.
    pub(super) group_cols: Vec<usize>,
    /// Sensor columns the profile uses, each parsed once per row.
    pub(super) sensor_cols: Vec<usize>,
    pub(super) resolved: Vec<ResolvedJoint>,
}

impl FileLayout {
    /// The error of a row of this file: at a CSV line (header = 1), or at a Parquet row or a
    /// MAT-file sample (1-based).
    pub(super) fn error(&self, path: &Path, line: u64, column: Option<&str>, cause: impl Into<crate::error::Cause>) -> Error {
        match self.format {
            RecordingFormat::Csv => Error::csv(path, line, column, cause),
            RecordingFormat::Parquet => Error::recording(path, format!("row {line}"), column, cause),
            RecordingFormat::Mat => Error::recording(path, format!("sample {line}"), column, cause),
        }
    }

    /// Checks the header (no empty or repeated names; the key columns the dataset and the
    /// posture rule need) and resolves the profile's terms to its columns.
    pub(super) fn new(
        dataset: &Dataset,
        path: &Path,
        names: Vec<String>,
        format: RecordingFormat,
        joint_names: &[String],
    ) -> Result<FileLayout> {
        // a CSV header is line 1; a Parquet file's columns are its schema
        let header_error = |column: Option<&str>, cause: String| match format {
            RecordingFormat::Csv => Error::csv(path, 1, column, cause),
            _ => Error::recording(path, "schema", column, cause),
        };
        let mut index: HashMap<&str, usize> = HashMap::new();
        for (i, name) in names.iter().enumerate() {
            if name.is_empty() {
                return Err(header_error(None, format!("header field {} is empty", i + 1)));
            }
            if let Some(prev) = index.insert(name.as_str(), i) {
                return Err(header_error(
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
                None if required || explicit => Err(header_error(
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
            c.ok_or_else(|| header_error(Some(what), "column missing".into()))
        };
        let c = &dataset.columns;
        let subject_col = key_col(&c.subject, KeyColumns::DEFAULT_SUBJECT, false, "subject")?;
        let object_col = required(key_col(&c.object, KeyColumns::DEFAULT_OBJECT, true, "object")?, "object")?;
        let trial_col = required(key_col(&c.trial, KeyColumns::DEFAULT_TRIAL, true, "trial")?, "trial")?;
        let time_col = key_col(&c.time, KeyColumns::DEFAULT_TIME, false, "time")?;
        let group_cols = c
            .groups
            .iter()
            .map(|g| index.get(g.as_str()).copied().ok_or_else(|| header_error(Some(g), format!("the column is missing (it is in `columns.groups` of {})", dataset.config_path.display()))))
            .collect::<Result<Vec<usize>>>()?;
        if time_col.is_none() && matches!(dataset.posture, PostureRule::FinalWindow { .. }) {
            return Err(header_error(
                Some(c.time.as_deref().unwrap_or(KeyColumns::DEFAULT_TIME)),
                "the final-window posture rule needs a time column, and this file has none".into(),
            ));
        }
        let (sensor_cols, resolved) = resolve_profile(dataset, path, &names, &index, joint_names)?;
        Ok(FileLayout {
            format,
            names,
            subject_col,
            object_col,
            trial_col,
            time_col,
            group_cols,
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

