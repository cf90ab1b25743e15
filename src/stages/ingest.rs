//! Stage `ingest`: recordings → `postures.parquet` (one row per trial and one per object).

use polars::prelude::*;

use super::joint_column;
use crate::dataset::Ingested;

/// `postures.parquet`: rows with `level = "trial"` (one per trial, the posture its rule gives),
/// then rows with `level = "object"` (per-object mean over its trials). Columns documented in
/// `reports/README.md`.
pub fn postures_table(ing: &Ingested) -> DataFrame {
    let means = ing.object_means();
    let rows = ing.trials.len() + means.len();
    let mut level = Vec::with_capacity(rows);
    let mut subject: Vec<Option<String>> = Vec::with_capacity(rows);
    let mut object = Vec::with_capacity(rows);
    let mut trial: Vec<Option<String>> = Vec::with_capacity(rows);
    let mut n_trials: Vec<u32> = Vec::with_capacity(rows);
    let mut n_samples: Vec<u64> = Vec::with_capacity(rows);
    let mut t_start: Vec<Option<f64>> = Vec::with_capacity(rows);
    let mut t_end: Vec<Option<f64>> = Vec::with_capacity(rows);
    let n = ing.joint_names.len();
    let mut angles: Vec<Vec<f64>> = vec![Vec::with_capacity(rows); n];
    for t in &ing.trials {
        level.push("trial");
        subject.push(t.subject.clone());
        object.push(t.object.clone());
        trial.push(Some(t.trial.clone()));
        n_trials.push(1);
        n_samples.push(t.n_samples);
        t_start.push(t.t_start);
        t_end.push(t.t_end);
        angles
            .iter_mut()
            .zip(&t.posture)
            .for_each(|(a, q)| a.push(*q));
    }
    for (o, k, mean) in &means {
        level.push("object");
        subject.push(None);
        object.push(o.clone());
        trial.push(None);
        n_trials.push(*k as u32);
        n_samples.push(
            ing.trials
                .iter()
                .filter(|t| &t.object == o)
                .map(|t| t.n_samples)
                .sum(),
        );
        t_start.push(None);
        t_end.push(None);
        angles.iter_mut().zip(mean).for_each(|(a, q)| a.push(*q));
    }
    let mut cols = vec![
        Column::new("level".into(), level),
        Column::new("subject".into(), subject),
        Column::new("object".into(), object),
        Column::new("trial".into(), trial),
        Column::new("n_trials".into(), n_trials),
        Column::new("n_samples".into(), n_samples),
        Column::new("t_start_s".into(), t_start),
        Column::new("t_end_s".into(), t_end),
    ];
    for (name, a) in ing.joint_names.iter().zip(angles) {
        cols.push(Column::new(joint_column(name).into(), a));
    }
    DataFrame::new(rows, cols).expect("columns have equal length")
}

/// `samples.parquet` (every-sample rule only): one row per sample, `<joint>_rad` columns.
pub fn samples_table(samples: &[f64], joint_names: &[String]) -> DataFrame {
    let n = joint_names.len();
    let rows = samples.len() / n;
    let cols: Vec<Column> = joint_names
        .iter()
        .enumerate()
        .map(|(j, name)| {
            Column::new(
                joint_column(name).into(),
                samples
                    .iter()
                    .skip(j)
                    .step_by(n)
                    .copied()
                    .collect::<Vec<f64>>(),
            )
        })
        .collect();
    DataFrame::new(rows, cols).expect("columns have equal length")
}

/// Joint-angle rows of a report table (`<joint>_rad` columns), row-major, for rows where
/// `keep(row)` holds.
pub fn angle_rows(
    df: &DataFrame,
    path: &std::path::Path,
    joint_names: &[String],
    keep: &dyn Fn(usize) -> bool,
) -> crate::Result<Vec<f64>> {
    let cols: Vec<&Float64Chunked> = joint_names
        .iter()
        .map(|j| {
            df.column(&joint_column(j))
                .and_then(|c| c.f64())
                .map_err(|e| crate::Error::Parquet {
                    path: path.to_path_buf(),
                    message: format!("column {}: {e}", joint_column(j)),
                })
        })
        .collect::<crate::Result<_>>()?;
    let mut out = Vec::new();
    for i in (0..df.height()).filter(|&i| keep(i)) {
        for c in &cols {
            out.push(c.get(i).ok_or_else(|| crate::Error::Parquet {
                path: path.to_path_buf(),
                message: format!("null angle in row {i}"),
            })?);
        }
    }
    Ok(out)
}

/// The postures that enter PCA and the per-object means, read back from `postures.parquet`
/// (and `samples.parquet` under the every-sample rule).
pub struct PostureSet {
    /// Row-major, m × n.
    pub pca_postures: Vec<f64>,
    /// (object, n_trials, mean posture), in report order.
    pub object_means: Vec<(String, usize, Vec<f64>)>,
}

pub fn read_postures(
    postures: &std::path::Path,
    samples: Option<&std::path::Path>,
    joint_names: &[String],
) -> crate::Result<PostureSet> {
    let df = crate::report::read_parquet(postures)?;
    let bad = |e: PolarsError| crate::Error::Parquet {
        path: postures.to_path_buf(),
        message: e.to_string(),
    };
    let level = df
        .column("level")
        .and_then(|c| c.str())
        .map_err(bad)?
        .clone();
    let object = df
        .column("object")
        .and_then(|c| c.str())
        .map_err(bad)?
        .clone();
    let n_trials = df
        .column("n_trials")
        .and_then(|c| c.u32())
        .map_err(bad)?
        .clone();
    let pca_postures = match samples {
        Some(s) => {
            let sdf = crate::report::read_parquet(s)?;
            angle_rows(&sdf, s, joint_names, &|_| true)?
        }
        None => angle_rows(&df, postures, joint_names, &|i| {
            level.get(i) == Some("trial")
        })?,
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
        .map(|((o, k), q)| (o, k, q.to_vec()))
        .collect();
    Ok(PostureSet {
        pca_postures,
        object_means,
    })
}
