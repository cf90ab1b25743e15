//! `dataset.toml`: a dataset's name, hand, glove profile, recordings, key columns, declared
//! objects, angle unit and posture rule, loaded with every path resolved against its folder.

use std::path::{Path, PathBuf};

use serde::Deserialize;

use super::layouts::Layouts;
use super::profile::{AngleUnit, Profile};
use crate::error::{Error, Result};
use crate::paths::read_toml;
use crate::hand::Hand;
use crate::paths::join_normalized;

/// How a trial's posture is taken from its samples (`[posture]` in `dataset.toml`).
#[derive(Debug, Clone, Copy, PartialEq, Deserialize)]
#[serde(tag = "rule", rename_all = "kebab-case", deny_unknown_fields)]
pub enum PostureRule {
    /// The trial's last sample (in file order; time, if present, must not decrease).
    // (struct variants, so that unknown keys in `[posture]` are rejected)
    LastSample {},
    /// Time-weighted mean over the final `window_s` seconds of the trial
    /// (see [`super::window_mean`]). Needs a time column.
    FinalWindow { window_s: f64 },
    /// Every sample is a posture (time-series PCA); each sample weighs the same. The trial's own
    /// posture, used for the per-object mean, is its last sample.
    EverySample {},
    /// Time-weighted mean over the whole trial (the trapezoidal rule in time, as
    /// [`super::window_mean`] over the trial's span; by sample index where the recordings have
    /// no time column).
    TrialMean {},
    /// Every trial resampled to `samples` postures evenly spaced in time from its first sample
    /// to its last, by linear interpolation (by sample index where the recordings have no time
    /// column): time-normalised time-series PCA, each trial weighing the same. The trial's own
    /// posture, used for the per-object mean, is its last sample.
    Resample { samples: u32 },
}

impl PostureRule {
    /// The rule in words, for the page.
    pub fn describe(&self) -> String {
        match self {
            PostureRule::LastSample {} => "the last sample of each trial".into(),
            PostureRule::FinalWindow { window_s } => {
                format!("the time-weighted mean of each trial's final {window_s} s")
            }
            PostureRule::EverySample {} => "every sample (time-series PCA)".into(),
            PostureRule::TrialMean {} => "the time-weighted mean of each whole trial".into(),
            PostureRule::Resample { samples } => format!(
                "each trial resampled to {samples} postures evenly spaced in time (time-series PCA, every trial weighing the same; a trial's own posture, for the grasps, is its last sample)"
            ),
        }
    }

    /// Whether the rule gives PCA many postures per trial (`samples.parquet`) rather than one.
    pub fn samples_per_trial(&self) -> bool {
        matches!(self, PostureRule::EverySample {} | PostureRule::Resample { .. })
    }

    /// Checks the rule's numbers; `field` names the table they came from (e.g. `posture`).
    pub fn check(&self, path: &Path, field: &str) -> Result<()> {
        match *self {
            PostureRule::FinalWindow { window_s } => crate::quantity::DURATION
                .check(window_s)
                .map(|_| ())
                .map_err(|e| Error::config(path, format!("{field}.window_s"), e)),
            PostureRule::Resample { samples } if !(2..=MAX_RESAMPLE).contains(&samples) => Err(Error::config(
                path,
                format!("{field}.samples"),
                format!("{samples} is out of range: a trial is resampled to 2 to {MAX_RESAMPLE} postures"),
            )),
            _ => Ok(()),
        }
    }
}

/// Most postures a trial may be resampled to.
pub const MAX_RESAMPLE: u32 = 100_000;

/// Names of the key columns in the recordings. `subject` and `time` may be absent from the file
/// unless named explicitly here.
#[derive(Debug, Clone, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct KeyColumns {
    pub subject: Option<String>,
    pub object: Option<String>,
    pub trial: Option<String>,
    pub time: Option<String>,
    /// More columns that label trials (e.g. a session or a hand): each constant within a
    /// trial, carried into the reports so that PCA may group by them.
    #[serde(default)]
    pub groups: Vec<String>,
}

impl KeyColumns {
    pub const DEFAULT_SUBJECT: &'static str = "subject";
    pub const DEFAULT_OBJECT: &'static str = "object";
    pub const DEFAULT_TRIAL: &'static str = "trial";
    pub const DEFAULT_TIME: &'static str = "time_s";
}

/// The file format of a recording.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum RecordingFormat {
    /// Long-form CSV with a header: key columns and one column per sensor.
    Csv,
    /// The same long form as a Parquet file (flat columns: strings, integers or floats).
    Parquet,
    /// A MATLAB v5/v7 MAT-file (compressed or not) in the layout `[mat]` describes.
    Mat,
}

impl RecordingFormat {
    /// The format a file's extension says (case ignored): `.csv`, `.parquet` or `.pq`, `.mat`.
    pub fn from_extension(path: &Path) -> Option<RecordingFormat> {
        let ext = path.extension()?.to_str()?.to_ascii_lowercase();
        match ext.as_str() {
            "csv" => Some(RecordingFormat::Csv),
            "parquet" | "pq" => Some(RecordingFormat::Parquet),
            "mat" => Some(RecordingFormat::Mat),
            _ => None,
        }
    }

    pub fn as_str(self) -> &'static str {
        match self {
            RecordingFormat::Csv => "csv",
            RecordingFormat::Parquet => "parquet",
            RecordingFormat::Mat => "mat",
        }
    }
}

/// A `recordings` entry: a path (format by extension) or `{ path, format }`.
#[derive(Debug, Clone, Deserialize)]
#[serde(untagged)]
enum RecordingEntry {
    Path(PathBuf),
    Table(RecordingTable),
}

#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
struct RecordingTable {
    path: PathBuf,
    format: RecordingFormat,
}

impl RecordingEntry {
    fn path(&self) -> &Path {
        match self {
            RecordingEntry::Path(p) | RecordingEntry::Table(RecordingTable { path: p, .. }) => p,
        }
    }
}

/// Where a MAT-file's trial labels come from: a variable of the file, or one value for the
/// whole file (`{ value = "mug" }`).
#[derive(Debug, Clone, PartialEq, Deserialize)]
#[serde(untagged)]
pub enum MatLabel {
    Variable(String),
    Value(MatValue),
}

/// One label for a whole file: `{ value = "mug" }`.
#[derive(Debug, Clone, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct MatValue {
    pub value: String,
}

impl MatLabel {
    /// The variable's name, None for a value.
    pub fn variable(&self) -> Option<&str> {
        match self {
            MatLabel::Variable(v) => Some(v),
            MatLabel::Value(_) => None,
        }
    }
}

/// How MAT-file recordings hold their samples (`[mat]` in `dataset.toml`), as the Ninapro
/// databases do: an N × k matrix of samples whose k columns are the profile's `sensors` in
/// order, an N-vector labelling each sample with its object (0 = rest) and one with its
/// repetition. Consecutive samples of one label and repetition are one trial.
#[derive(Debug, Clone, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct MatLayout {
    /// The variable holding the samples (N × k, k = the profile's sensors), e.g. `glove`.
    pub samples: String,
    /// The object label of each sample (an integer N-vector, e.g. `restimulus`) or a value.
    pub object: MatLabel,
    /// The repetition of each sample (an integer N-vector, e.g. `rerepetition`) or one value
    /// for the file (`{ value = "3" }`: a file per trial); without it, each run of
    /// consecutive samples of one label is the next trial of that label (1, 2, …).
    pub trial: Option<MatLabel>,
    /// The subject: a scalar variable (e.g. `subject`) or a value; none when absent.
    pub subject: Option<MatLabel>,
    /// Sampling rate, Hz: sample i of a file (0-based) is at time i / rate_hz s.
    pub rate_hz: f64,
    /// Object labels that are not grasps (their samples are skipped), e.g. `[0]` for rest.
    #[serde(default)]
    pub skip: Vec<i64>,
    /// Object label → object name (`[mat.objects]`, e.g. `1 = "large_diameter"`); without
    /// it an object is named by its label's number. A label missing from a given table is an
    /// error.
    #[serde(default)]
    pub objects: std::collections::BTreeMap<String, String>,
}

/// Highest sampling rate accepted, Hz.
pub const MAX_RATE_HZ: f64 = 1e6;

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct DatasetFile {
    name: String,
    #[serde(default)]
    description: String,
    hand: PathBuf,
    profile: PathBuf,
    units: Option<AngleUnit>,
    #[serde(default)]
    recordings: Vec<RecordingEntry>,
    objects: Option<Vec<String>>,
    /// How `.mat` recordings are read (needed when one is listed).
    mat: Option<MatLayout>,
    /// Per-subject gains and offsets of raw sensor values (a CSV file in the dataset folder).
    calibration: Option<PathBuf>,
    #[serde(default)]
    columns: Option<KeyColumns>,
    posture: PostureRule,
    #[serde(default)]
    drop_spikes: bool,
}

/// A dataset folder, loaded: its `dataset.toml`, the hand model and the glove profile.
/// Paths in `dataset.toml` are relative to the dataset folder.
#[derive(Debug, Clone)]
pub struct Dataset {
    /// The dataset folder.
    pub dir: PathBuf,
    /// Path of `dataset.toml`.
    pub config_path: PathBuf,
    pub name: String,
    pub description: String,
    pub hand: Hand,
    pub profile: Profile,
    /// Unit of the recorded angle columns (the profile's unless `units` overrides it).
    pub units: AngleUnit,
    pub recordings: Vec<PathBuf>,
    /// Each recording's format, in `recordings` order.
    pub formats: Vec<RecordingFormat>,
    /// How `.mat` recordings are read (checked present when one is listed).
    pub mat: Option<MatLayout>,
    /// Per-subject sensor calibration (`calibration` in `dataset.toml`).
    pub calibration: Option<super::calibration::Calibration>,
    /// Declared objects, in report order; `None`: objects in order of first appearance.
    pub objects: Option<Vec<String>>,
    pub columns: KeyColumns,
    pub posture: PostureRule,
    /// Rows with a spike on a channel the profile reads are dropped before the posture rule.
    pub drop_spikes: bool,
    /// Grasp layouts from `objects.toml` in the dataset folder (automatic rules without it).
    pub layouts: Layouts,
    /// The files this dataset is made of, each with a stable label (its role and its path as
    /// written in `dataset.toml`, relative to the dataset folder), for fingerprints.
    pub files: DatasetFiles,
}

/// Each recording's format (its extension's, or the one written beside it), checked against
/// the dataset: MAT-files need a `[mat]` table and take no group columns.
fn recording_formats(file: &DatasetFile, config_path: &Path, profile: &Profile) -> Result<Vec<RecordingFormat>> {
    let mut formats = Vec::with_capacity(file.recordings.len());
    for (i, r) in file.recordings.iter().enumerate() {
        formats.push(match r {
            RecordingEntry::Table(t) => t.format,
            RecordingEntry::Path(p) => RecordingFormat::from_extension(p).ok_or_else(|| {
                Error::config(config_path, format!("recordings[{i}]"), format!(
                    "cannot tell the format of `{}` from its extension (.csv, .parquet or .mat): write {{ path = \"{}\", format = \"csv\" }} (or \"parquet\", \"mat\")",
                    p.display(), p.display()
                ))
            })?,
        });
    }
    if let Some(mat) = &file.mat {
        mat.check(config_path, profile)?;
    }
    if let Some(i) = formats.iter().position(|f| *f == RecordingFormat::Mat) {
        if file.mat.is_none() {
            return Err(Error::config(config_path, "mat", format!(
                "recordings[{i}] is a MAT-file: add a `[mat]` table saying which variables hold the samples and the labels (datasets/README.md)"
            )));
        }
        if let Some(g) = file.columns.as_ref().and_then(|c| c.groups.first()) {
            return Err(Error::config(config_path, "columns.groups", format!(
                "group column `{g}`: MAT-file recordings have no group columns (label them per subject, or use CSV or Parquet)"
            )));
        }
    }
    Ok(formats)
}

/// Labelled input files of a dataset: `(label, path)`.
#[derive(Debug, Clone, PartialEq)]
pub struct DatasetFiles {
    pub config: (String, PathBuf),
    pub hand: (String, PathBuf),
    pub profile: (String, PathBuf),
    pub recordings: Vec<(String, PathBuf)>,
    /// The calibration file, when the dataset has one.
    pub calibration: Option<(String, PathBuf)>,
    /// `objects.toml`, when the dataset has one.
    pub layouts: Option<(String, PathBuf)>,
}

impl Dataset {
    /// Loads `DIR/dataset.toml` (or the file itself if `path` is a file), its hand and its profile.
    pub fn load(path: &Path) -> Result<Dataset> {
        let (dir, config_path) = if path.is_dir() {
            (path.to_path_buf(), path.join("dataset.toml"))
        } else {
            (
                path.parent().unwrap_or(Path::new(".")).to_path_buf(),
                path.to_path_buf(),
            )
        };
        let file: DatasetFile = read_toml(&config_path)?;
        if file.name.is_empty()
            || !file
                .name
                .chars()
                .all(|c| c.is_ascii_alphanumeric() || c == '-' || c == '_' || c == '.')
            || file.name.starts_with('.')
        {
            return Err(Error::config(
                &config_path,
                "name",
                format!("`{}` is not a valid dataset name (letters, digits, '-', '_', '.'; it names the reports folder)", file.name),
            ));
        }
        file.posture.check(&config_path, "posture")?;
        if let Some(c) = &file.columns {
            let keys = [&c.subject, &c.object, &c.trial, &c.time];
            for (i, g) in c.groups.iter().enumerate() {
                let is_key = keys.iter().any(|k| k.as_deref() == Some(g.as_str()))
                    || [KeyColumns::DEFAULT_SUBJECT, KeyColumns::DEFAULT_OBJECT, KeyColumns::DEFAULT_TRIAL, KeyColumns::DEFAULT_TIME].contains(&g.as_str());
                if g.is_empty() || is_key || c.groups[..i].contains(g) {
                    return Err(Error::config(&config_path, format!("columns.groups[{i}]"), format!("`{g}` is empty, a key column or listed twice: a group column is another column that labels trials")));
                }
            }
        }
        if let Some(objects) = &file.objects {
            let mut seen = std::collections::HashSet::new();
            for (i, o) in objects.iter().enumerate() {
                if !seen.insert(o) {
                    return Err(Error::config(
                        &config_path,
                        format!("objects[{i}]"),
                        format!("object `{o}` is listed twice"),
                    ));
                }
            }
        }
        // a path that leads nowhere is the dataset file's error, at the field that holds it
        let existing = |field: String, rel: &Path| -> Result<PathBuf> {
            let path = join_normalized(&dir, rel);
            if path.exists() {
                Ok(path)
            } else {
                Err(Error::config(
                    &config_path,
                    field,
                    format!("`{}` does not exist (looked for {})", rel.display(), path.display()),
                ))
            }
        };
        let hand_path = existing("hand".into(), &file.hand)?;
        let hand = Hand::load(&hand_path)?;
        let profile_path = existing("profile".into(), &file.profile)?;
        let profile = Profile::load(&profile_path, &hand)?;
        for (i, r) in file.recordings.iter().enumerate() {
            existing(format!("recordings[{i}]"), r.path())?;
        }
        let formats = recording_formats(&file, &config_path, &profile)?;
        let recordings: Vec<PathBuf> = file.recordings.iter().map(|r| r.path().to_path_buf()).collect();
        let calibration_path = match &file.calibration {
            Some(c) => Some(existing("calibration".into(), c)?),
            None => None,
        };
        let calibration = match &calibration_path {
            Some(p) => Some(super::calibration::Calibration::load(p, &profile)?),
            None => None,
        };
        let units = file.units.unwrap_or(profile.units);
        let layouts = Layouts::load(&dir.join("objects.toml"))?;
        let label = |role: &str, rel: &Path| format!("{role} {}", rel.display());
        let files = DatasetFiles {
            config: ("dataset.toml".into(), config_path.clone()),
            hand: (label("hand", &file.hand), hand_path),
            profile: (label("profile", &file.profile), profile_path),
            recordings: recordings
                .iter()
                .map(|r| (label("recording", r), join_normalized(&dir, r)))
                .collect(),
            calibration: file.calibration.as_ref().zip(calibration_path).map(|(rel, p)| (label("calibration", rel), p)),
            layouts: layouts
                .path
                .clone()
                .map(|p| ("objects.toml".to_string(), p)),
        };
        Ok(Dataset {
            config_path,
            name: file.name,
            description: file.description,
            hand,
            profile,
            units,
            recordings: recordings.iter().map(|r| join_normalized(&dir, r)).collect(),
            formats,
            mat: file.mat,
            calibration,
            objects: file.objects,
            columns: file.columns.unwrap_or(KeyColumns {
                subject: None,
                object: None,
                trial: None,
                time: None,
                groups: Vec::new(),
            }),
            posture: file.posture,
            drop_spikes: file.drop_spikes,
            layouts,
            files,
            dir,
        })
    }
}

impl Dataset {
    /// The recordings in words, for the page: how many files of which format (their names),
    /// where a MAT-file keeps what, and the calibration.
    pub fn recordings_in_words(&self) -> String {
        let mut parts = Vec::new();
        for format in [RecordingFormat::Csv, RecordingFormat::Parquet, RecordingFormat::Mat] {
            let names: Vec<String> = self
                .recordings
                .iter()
                .zip(&self.formats)
                .filter(|(_, f)| **f == format)
                .map(|(p, _)| p.file_name().map(|n| n.to_string_lossy().into_owned()).unwrap_or_default())
                .collect();
            if names.is_empty() {
                continue;
            }
            let kind = match (format, names.len()) {
                (RecordingFormat::Csv, 1) => "CSV file",
                (RecordingFormat::Csv, _) => "CSV files",
                (RecordingFormat::Parquet, 1) => "Parquet file",
                (RecordingFormat::Parquet, _) => "Parquet files",
                (RecordingFormat::Mat, 1) => "MAT-file",
                (RecordingFormat::Mat, _) => "MAT-files",
            };
            let shown = if names.len() > 4 { format!("{}, …", names[..3].join(", ")) } else { names.join(", ") };
            parts.push(format!("{} {kind} ({shown})", names.len()));
        }
        if parts.is_empty() {
            return "none (the pipeline reads no recordings)".into();
        }
        let mut text = parts.join(", ");
        if let (Some(m), true) = (&self.mat, self.formats.contains(&RecordingFormat::Mat)) {
            let label = |l: &MatLabel| match l {
                MatLabel::Variable(v) => format!("`{v}`"),
                MatLabel::Value(v) => format!("\"{}\"", v.value),
            };
            let skip: Vec<String> = m.skip.iter().map(i64::to_string).collect();
            text += &format!(
                "; MAT samples `{}` at {} Hz, objects by {}{}, trials by {}{}",
                m.samples,
                m.rate_hz,
                label(&m.object),
                if skip.is_empty() { String::new() } else { format!(" (labels {} skipped)", skip.join(", ")) },
                m.trial.as_ref().map_or("each run of a label".to_string(), label),
                m.subject.as_ref().map_or(String::new(), |s| format!(", subject {}", label(s))),
            );
        }
        if let Some(c) = &self.calibration {
            text += &format!(
                "; raw sensors calibrated by {}{}",
                c.path.file_name().map(|n| n.to_string_lossy().into_owned()).unwrap_or_default(),
                if c.per_subject { ", per subject" } else { "" }
            );
        }
        text
    }
}

impl MatLayout {
    /// Checks the layout's numbers and names, and that the profile names the samples' columns.
    fn check(&self, path: &Path, profile: &Profile) -> Result<()> {
        if !(self.rate_hz.is_finite() && self.rate_hz > 0.0 && self.rate_hz <= MAX_RATE_HZ) {
            return Err(Error::config(path, "mat.rate_hz", format!(
                "{} is not a sampling rate: it must be above 0 and at most {MAX_RATE_HZ} Hz", self.rate_hz
            )));
        }
        let named = [
            ("mat.samples", Some(self.samples.as_str())),
            ("mat.trial", self.trial.as_ref().and_then(MatLabel::variable)),
            ("mat.object", self.object.variable()),
            ("mat.subject", self.subject.as_ref().and_then(MatLabel::variable)),
        ];
        for (i, (field, v)) in named.iter().enumerate() {
            let Some(v) = v else { continue };
            if v.is_empty() {
                return Err(Error::config(path, *field, "the variable name is empty"));
            }
            if let Some((other, _)) = named[..i].iter().find(|(_, o)| o == &Some(*v)) {
                return Err(Error::config(path, *field, format!("`{v}` is also `{other}`: one variable cannot hold two things")));
            }
        }
        for (field, label) in [("mat.object", Some(&self.object)), ("mat.trial", self.trial.as_ref()), ("mat.subject", self.subject.as_ref())] {
            if let Some(MatLabel::Value(MatValue { value })) = label {
                if value.is_empty() {
                    return Err(Error::config(path, format!("{field}.value"), "is empty"));
                }
            }
        }
        for (key, name) in &self.objects {
            if key.trim().parse::<i64>().is_err() {
                return Err(Error::config(path, format!("mat.objects.{key}"), format!("`{key}` is not an integer label")));
            }
            if name.is_empty() {
                return Err(Error::config(path, format!("mat.objects.{key}"), "the object name is empty"));
            }
        }
        if profile.sensors.is_none() {
            return Err(Error::config(&profile.path, "sensors", format!(
                "MAT-file recordings need the profile to name the columns of `{}` in order (a `sensors = [...]` list)", self.samples
            )));
        }
        Ok(())
    }

    /// The object name of label `label`: the `[mat.objects]` entry, or the number itself
    /// without a table; None when a table is given and does not name it.
    pub fn object_name(&self, label: i64) -> Option<String> {
        if self.objects.is_empty() {
            return Some(label.to_string());
        }
        self.objects.iter().find(|(k, _)| k.trim().parse::<i64>() == Ok(label)).map(|(_, v)| v.clone())
    }
}
