//! Stage `ingest`: recordings → `postures.parquet` (one row per trial and one per object).

use crate::report::{Column, Table};

use super::columns::{joint_column, postures as P};
use super::stage::{Computed, Stage, StageIo};
use crate::dataset::{self, Ingested, ObjectMean};
use super::quality::quality_table;
use crate::error::{Error, Result};

/// One row of `postures.parquet`.
pub struct PostureRow {
    /// "trial" or "object".
    pub level: &'static str,
    pub subject: Option<String>,
    pub object: String,
    pub trial: Option<String>,
    pub n_trials: u32,
    pub n_samples: u64,
    pub t_start: Option<f64>,
    pub t_end: Option<f64>,
    /// rad, hand joint order.
    pub posture: Vec<f64>,
    /// The trial's values of the dataset's group columns (empty for object rows).
    pub groups: Vec<String>,
}

/// `postures.parquet`: rows with `level = "trial"` (one per trial, the posture its rule gives),
/// then rows with `level = "object"` (per-object mean over its trials). Columns documented in
/// `reports/README.md`.
pub fn postures_table(ing: &Ingested) -> Table {
    let mut rows: Vec<PostureRow> = ing
        .trials
        .iter()
        .map(|t| PostureRow {
            level: "trial",
            subject: t.subject.clone(),
            object: t.object.clone(),
            trial: Some(t.trial.clone()),
            n_trials: 1,
            n_samples: t.n_samples,
            t_start: t.t_start,
            t_end: t.t_end,
            posture: t.posture.clone(),
            groups: t.groups.clone(),
        })
        .collect();
    for ObjectMean { object: o, n_trials: k, posture: mean } in ing.object_means() {
        let n_samples = ing
            .trials
            .iter()
            .filter(|t| t.object == o)
            .map(|t| t.n_samples)
            .sum();
        rows.push(PostureRow {
            level: "object",
            subject: None,
            object: o,
            trial: None,
            n_trials: k as u32,
            n_samples,
            t_start: None,
            t_end: None,
            posture: mean,
            groups: Vec::new(),
        });
    }
    posture_frame(&rows, &ing.joint_names, &ing.group_names)
}

/// The `postures.parquet` table of these rows.
pub fn posture_frame(rows: &[PostureRow], joint_names: &[String], group_names: &[String]) -> Table {
    let mut cols = vec![
        Column::new(P::LEVEL,
            rows.iter().map(|r| r.level).collect::<Vec<_>>(),
        ),
        Column::new(P::SUBJECT,
            rows.iter().map(|r| r.subject.clone()).collect::<Vec<_>>(),
        ),
        Column::new(P::OBJECT,
            rows.iter().map(|r| r.object.clone()).collect::<Vec<_>>(),
        ),
        Column::new(P::TRIAL,
            rows.iter().map(|r| r.trial.clone()).collect::<Vec<_>>(),
        ),
        Column::new(P::N_TRIALS,
            rows.iter().map(|r| r.n_trials).collect::<Vec<_>>(),
        ),
        Column::new(P::N_SAMPLES,
            rows.iter().map(|r| r.n_samples).collect::<Vec<_>>(),
        ),
        Column::new(P::T_START,
            rows.iter().map(|r| r.t_start).collect::<Vec<_>>(),
        ),
        Column::new(P::T_END,
            rows.iter().map(|r| r.t_end).collect::<Vec<_>>(),
        ),
    ];
    for (g, name) in group_names.iter().enumerate() {
        cols.push(Column::new(format!("{}{name}", P::GROUP_PREFIX), rows.iter().map(|r| r.groups.get(g).cloned()).collect::<Vec<Option<String>>>()));
    }
    for (j, name) in joint_names.iter().enumerate() {
        cols.push(Column::new(joint_column(name),
            rows.iter().map(|r| r.posture[j]).collect::<Vec<f64>>(),
        ));
    }
    Table::new(rows.len(), cols)
}

/// `samples.parquet` (every-sample and resample rules): one row per posture PCA takes, with
/// its trial's `subject`, `object` and `trial`, its time `t_s` (null without a time column;
/// under the resample rule without time, the sample index) and `<joint>_rad` columns.
pub fn samples_table(ing: &Ingested, samples: &dataset::Samples) -> Table {
    let n = ing.joint_names.len();
    let rows = samples.trial.len();
    let mut labels: [crate::report::Strings; 3] = Default::default();
    for &i in &samples.trial {
        let t = &ing.trials[i as usize];
        labels[0].push(t.subject.as_deref());
        labels[1].push(Some(&t.object));
        labels[2].push(Some(&t.trial));
    }
    let [subject, object, trial] = labels;
    let mut cols = vec![
        Column::new(P::SUBJECT, subject),
        Column::new(P::OBJECT, object),
        Column::new(P::TRIAL, trial),
        Column::new(P::T, samples.t.iter().map(|t| Some(*t).filter(|t| !t.is_nan())).collect::<Vec<Option<f64>>>()),
    ];
    for (j, name) in ing.joint_names.iter().enumerate() {
        cols.push(Column::new(joint_column(name),
            samples.rows.iter().skip(j).step_by(n).copied().collect::<Vec<f64>>(),
        ));
    }
    Table::new(rows, cols)
}

/// Joint-angle rows of a report table (`<joint>_rad` columns), row-major, for rows where
/// `keep(row)` holds.
pub fn angle_rows(
    df: &Table,
    path: &std::path::Path,
    joint_names: &[String],
    keep: &dyn Fn(usize) -> bool,
) -> crate::Result<Vec<f64>> {
    let cols: Vec<crate::report::Cells<f64>> = joint_names
        .iter()
        .map(|j| {
            df.column(&joint_column(j))
                .and_then(|c| c.f64())
                .map_err(|e| crate::Error::parquet(path, e))
        })
        .collect::<crate::Result<_>>()?;
    let mut out = Vec::new();
    for i in (0..df.height()).filter(|&i| keep(i)) {
        for c in &cols {
            out.push(c.get(i).ok_or_else(|| {
                crate::Error::parquet(path, format!("null angle in row {i}"))
            })?);
        }
    }
    Ok(out)
}

/// A trial as the reports name it.
#[derive(Debug, Clone, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub struct TrialLabel {
    pub subject: Option<String>,
    pub object: String,
    pub trial: String,
    /// (column, value) of each group column of the dataset.
    pub groups: Vec<(String, String)>,
}

impl TrialLabel {
    /// The value of a recordings column PCA may group by: `subject`, `object` or `trial`
    /// (the trial's name within its subject and object).
    pub fn key(&self, column: &str) -> Option<&str> {
        match column {
            P::SUBJECT => self.subject.as_deref(),
            P::OBJECT => Some(&self.object),
            P::TRIAL => Some(&self.trial),
            other => self.groups.iter().find(|(c, _)| c == other).map(|(_, v)| v.as_str()),
        }
    }
}

/// The postures that enter PCA and the per-object means, read back from `postures.parquet`
/// (and `samples.parquet` under the every-sample and resample rules).
pub struct PostureSet {
    /// Row-major, m × n.
    pub pca_postures: Vec<f64>,
    /// Each PCA posture's trial, an index into `trials`.
    pub pca_trial: Vec<u32>,
    /// The trials, in report order.
    pub trials: Vec<TrialLabel>,
    /// (object, n_trials, mean posture), in report order.
    pub object_means: Vec<ObjectMean>,
}

/// The (subject, object, trial) labels of a table's rows where `keep(row)` holds.
fn trial_labels(df: &Table, path: &std::path::Path, keep: &dyn Fn(usize) -> bool) -> crate::Result<Vec<TrialLabel>> {
    let bad = |e: crate::report::ColumnError| crate::Error::parquet(path, e);
    let subject = df.column(P::SUBJECT).and_then(|c| c.str()).map_err(bad)?;
    let object = df.column(P::OBJECT).and_then(|c| c.str()).map_err(bad)?;
    let trial = df.column(P::TRIAL).and_then(|c| c.str()).map_err(bad)?;
    let groups: Vec<(&str, crate::report::StrCells)> = df
        .columns()
        .iter()
        .filter_map(|c| Some((c.name().strip_prefix(P::GROUP_PREFIX)?, c)))
        .map(|(g, c)| Ok((g, c.str().map_err(bad)?)))
        .collect::<crate::Result<_>>()?;
    (0..df.height())
        .filter(|&i| keep(i))
        .map(|i| match (object.get(i), trial.get(i)) {
            (Some(o), Some(t)) => Ok(TrialLabel {
                subject: subject.get(i).map(str::to_string),
                object: o.into(),
                trial: t.into(),
                groups: groups.iter().filter_map(|(g, c)| Some((g.to_string(), c.get(i)?.to_string()))).collect(),
            }),
            _ => Err(crate::Error::parquet(path, format!("row {i}: null object or trial"))),
        })
        .collect()
}

pub fn read_postures(
    postures: &std::path::Path,
    samples: Option<&std::path::Path>,
    joint_names: &[String],
) -> crate::Result<PostureSet> {
    let df = crate::report::read_parquet(postures)?;
    let bad = |e: crate::report::ColumnError| crate::Error::parquet(postures, e);
    let level = df
        .column(P::LEVEL)
        .and_then(|c| c.str())
        .map_err(bad)?
        .clone();
    let object = df
        .column(P::OBJECT)
        .and_then(|c| c.str())
        .map_err(bad)?
        .clone();
    let n_trials = df
        .column(P::N_TRIALS)
        .and_then(|c| c.u32())
        .map_err(bad)?
        .clone();
    let is_trial = |i: usize| level.get(i) == Some("trial");
    let trials = trial_labels(&df, postures, &is_trial)?;
    let (pca_postures, pca_trial) = match samples {
        Some(s) => {
            let sdf = crate::report::read_parquet(s)?;
            let index: std::collections::HashMap<&TrialLabel, u32> =
                trials.iter().enumerate().map(|(i, t)| (t, i as u32)).collect();
            let of_row = trial_labels(&sdf, s, &|_| true)?
                .iter()
                .enumerate()
                .map(|(i, t)| {
                    index.get(t).copied().ok_or_else(|| {
                        crate::Error::parquet(s, format!("row {i}: trial {t:?} is not in {}", postures.display()))
                    })
                })
                .collect::<crate::Result<Vec<u32>>>()?;
            (angle_rows(&sdf, s, joint_names, &|_| true)?, of_row)
        }
        None => (angle_rows(&df, postures, joint_names, &is_trial)?, (0..trials.len() as u32).collect()),
    };
    let n = joint_names.len();
    let means = angle_rows(&df, postures, joint_names, &|i| {
        level.get(i) == Some("object")
    })?;
    let names: Vec<(String, usize)> = (0..df.height())
        .filter(|&i| level.get(i) == Some("object"))
        .map(|i| {
            (
                object.get(i).unwrap_or_default().to_string(),
                n_trials.get(i).unwrap_or(0) as usize,
            )
        })
        .collect();
    let object_means = names
        .into_iter()
        .zip(means.chunks(n))
        .map(|((object, n_trials), q)| ObjectMean { object, n_trials, posture: q.to_vec() })
        .collect();
    Ok(PostureSet {
        pca_postures,
        pca_trial,
        trials,
        object_means,
    })
}

/// Stage `ingest`: the dataset's recordings through its glove profile and posture rule.
pub struct IngestStage;

impl Stage for IngestStage {
    fn compute(&self, io: &mut StageIo) -> Result<Computed> {
        let ds = io.ds;
        let total: u64 = ds
            .recordings
            .iter()
            .filter_map(|p| std::fs::metadata(p).ok())
            .map(|m| m.len())
            .sum();
        let progress = &mut *io.progress;
        let ing = dataset::ingest(ds, &mut |done| progress(done, total))?;
        // what `handsyn check` finds (on the postures just read): an error stops the run, the
        // rest goes into the reports
        let quality = dataset::check(ds, Some(&ing))?;
        if let Some(e) = quality.findings.iter().find(|f| f.severity == dataset::Severity::Error) {
            return Err(Error::data(
                "stage ingest",
                format!(
                    "the data check found {} error(s), first: {} (`handsyn check` lists them all)",
                    quality.errors(),
                    e.message
                ),
            ));
        }
        let mut outputs = vec![io.table("postures", postures_table(&ing))];
        if let Some(s) = &ing.samples {
            outputs.push(io.table("samples", samples_table(&ing, s)));
        }
        outputs.push(io.table("quality", quality_table(&quality)));
        let count = |s: dataset::Severity| quality.findings.iter().filter(|f| f.severity == s).count();
        let mut notes = vec![
            format!(
                "{} rows, {} trials, {} objects",
                ing.n_rows,
                ing.trials.len(),
                ing.objects.len()
            ),
            format!(
                "data check: {} warning(s), {} note(s), in {} and on the page (`handsyn check` prints them)",
                count(dataset::Severity::Warning),
                count(dataset::Severity::Note),
                io.config.outputs.get("quality").map(|p| p.display().to_string()).unwrap_or_default()
            ),
        ];
        if matches!(ds.posture, dataset::PostureRule::Resample { .. } | dataset::PostureRule::TrialMean {}) && ing.trials.iter().all(|t| t.t_start.is_none()) {
            notes.push("the recordings have no time column: the posture rule went by sample index instead of time".into());
        }
        if ds.drop_spikes {
            notes.push(format!("drop_spikes: {} row(s) with a spike dropped before the posture rule", ing.dropped.len()));
        }
        Ok(Computed {
            outputs,
            notes,
            warnings: ing.warnings,
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::report::{commit, write_temp, Output};

    #[test]
    fn postures_come_back_as_written_trials_for_pca_and_objects_for_the_grasps() {
        let joints: Vec<String> = ["A", "B"].iter().map(|s| s.to_string()).collect();
        let row = |level, object: &str, trial: Option<&str>, posture: Vec<f64>| PostureRow {
            level,
            subject: None,
            object: object.into(),
            trial: trial.map(str::to_string),
            n_trials: if level == "object" { 2 } else { 1 },
            n_samples: 7,
            t_start: Some(0.5),
            t_end: None,
            posture,
            groups: Vec::new(),
        };
        let rows = [
            row("trial", "cup", Some("1"), vec![0.1, 0.2]),
            row("trial", "cup", Some("2"), vec![0.3, -0.4]),
            row("object", "cup", None, vec![0.2, -0.1]),
        ];
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("postures.parquet");
        let mut out = Output::table(path.clone(), posture_frame(&rows, &joints, &[]));
        let tmp = write_temp(&mut out).unwrap();
        commit(&[(tmp, path.clone())]).unwrap();
        let set = read_postures(&path, None, &joints).unwrap();
        let bits = |v: &[f64]| v.iter().map(|x| x.to_bits()).collect::<Vec<_>>();
        assert_eq!(bits(&set.pca_postures), bits(&[0.1, 0.2, 0.3, -0.4]));
        assert_eq!(set.object_means.len(), 1);
        let m = &set.object_means[0];
        assert_eq!((m.object.as_str(), m.n_trials), ("cup", 2));
        assert_eq!(bits(&m.posture), bits(&[0.2, -0.1]));
    }
}
