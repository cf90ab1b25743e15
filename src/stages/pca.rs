//! Stage `pca`: postures → `synergies.parquet` and `variance.parquet`.

use polars::prelude::*;

use crate::synergy::Pca;

/// Name of synergy k (0-based): `S{k+1}`.
pub fn synergy_name(k: usize) -> String {
    format!("S{}", k + 1)
}

/// `synergies.parquet`: one row per joint (hand order): `joint`, `mean_rad` (the mean
/// posture), then S1…Sk (the columns of the synergy matrix S̃, dimensionless unit-vector
/// components; `synergies[k]` is column k).
pub fn synergies_table(mean: &[f64], synergies: &[Vec<f64>], joint_names: &[String]) -> DataFrame {
    let n = joint_names.len();
    let mut cols = vec![
        Column::new("joint".into(), joint_names.to_vec()),
        Column::new("mean_rad".into(), mean.to_vec()),
    ];
    for (k, s) in synergies.iter().enumerate() {
        cols.push(Column::new(synergy_name(k).into(), s.clone()));
    }
    DataFrame::new(n, cols).expect("columns have equal length")
}

/// `variance.parquet`: one row per synergy: `synergy`, `component`, `variance_rad2`, `std_rad`,
/// `explained_fraction`, `cumulative_fraction`, `n_postures`.
pub fn variance_table(pca: &Pca) -> DataFrame {
    let n = pca.variance.len();
    let cols = vec![
        Column::new(
            "synergy".into(),
            (0..n).map(synergy_name).collect::<Vec<_>>(),
        ),
        Column::new("component".into(), (1..=n as u32).collect::<Vec<_>>()),
        Column::new("variance_rad2".into(), pca.variance.clone()),
        Column::new(
            "std_rad".into(),
            pca.variance.iter().map(|v| v.sqrt()).collect::<Vec<_>>(),
        ),
        Column::new("explained_fraction".into(), pca.explained()),
        Column::new("cumulative_fraction".into(), pca.cumulative()),
        Column::new("n_postures".into(), vec![pca.n_postures as u64; n]),
    ];
    DataFrame::new(n, cols).expect("columns have equal length")
}
