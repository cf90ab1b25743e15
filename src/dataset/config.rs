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
    recordings: Vec<PathBuf>,
    objects: Option<Vec<String>>,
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

/// Labelled input files of a dataset: `(label, path)`.
#[derive(Debug, Clone, PartialEq)]
pub struct DatasetFiles {
    pub config: (String, PathBuf),
    pub hand: (String, PathBuf),
    pub profile: (String, PathBuf),
    pub recordings: Vec<(String, PathBuf)>,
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
            existing(format!("recordings[{i}]"), r)?;
        }
        let units = file.units.unwrap_or(profile.units);
        let layouts = Layouts::load(&dir.join("objects.toml"))?;
        let label = |role: &str, rel: &Path| format!("{role} {}", rel.display());
        let files = DatasetFiles {
            config: ("dataset.toml".into(), config_path.clone()),
            hand: (label("hand", &file.hand), hand_path),
            profile: (label("profile", &file.profile), profile_path),
            recordings: file
                .recordings
                .iter()
                .map(|r| (label("recording", r), join_normalized(&dir, r)))
                .collect(),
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
            recordings: file
                .recordings
                .iter()
                .map(|r| join_normalized(&dir, r))
                .collect(),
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
