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
        angles.iter_mut().zip(&t.posture).for_each(|(a, q)| a.push(*q));
    }
    for (o, k, mean) in &means {
        level.push("object");
        subject.push(None);
        object.push(o.clone());
        trial.push(None);
        n_trials.push(*k as u32);
        n_samples.push(ing.trials.iter().filter(|t| &t.object == o).map(|t| t.n_samples).sum());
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
