//! Stage `pca`: postures → `synergies.parquet` and `variance.parquet`.

use crate::report::{Column, Table};

use super::ingest::read_postures;
use super::stage::{Computed, Stage, StageIo};
use crate::dataset::PostureRule;
use crate::error::{Error, Result};
use crate::synergy::{self, Pca};

/// Name of synergy k (0-based): `S{k+1}`.
pub fn synergy_name(k: usize) -> String {
    format!("S{}", k + 1)
}

/// `synergies.parquet`: one row per joint (hand order): `joint`, `mean_rad` (the mean
/// posture), then S1…Sk (the columns of the synergy matrix S̃, dimensionless unit-vector
/// components; `synergies[k]` is column k).
pub fn synergies_table(mean: &[f64], synergies: &[Vec<f64>], joint_names: &[String]) -> Table {
    let n = joint_names.len();
    let mut cols = vec![
        Column::new("joint", joint_names.to_vec()),
        Column::new("mean_rad", mean.to_vec()),
    ];
    for (k, s) in synergies.iter().enumerate() {
        cols.push(Column::new(synergy_name(k), s.clone()));
    }
    Table::new(n, cols)
}

/// `variance.parquet`: one row per synergy: `synergy`, `component`, `variance_rad2`, `std_rad`,
/// `explained_fraction`, `cumulative_fraction`, `n_postures`.
pub fn variance_table(pca: &Pca) -> Table {
    let n = pca.variance.len();
    let cols = vec![
        Column::new("synergy",
            (0..n).map(synergy_name).collect::<Vec<_>>(),
        ),
        Column::new("component", (1..=n as u32).collect::<Vec<_>>()),
        Column::new("variance_rad2", pca.variance.clone()),
        Column::new("std_rad",
            pca.variance.iter().map(|v| v.sqrt()).collect::<Vec<_>>(),
        ),
        Column::new("explained_fraction", pca.explained()),
        Column::new("cumulative_fraction", pca.cumulative()),
        Column::new("n_postures", vec![pca.n_postures as u64; n]),
    ];
    Table::new(n, cols)
}

/// Stage `pca`: the postures (every sample under the every-sample rule) → S̃ and variances.
pub struct PcaStage;

impl Stage for PcaStage {
    fn compute(&self, io: &mut StageIo) -> Result<Computed> {
        let ds = io.ds;
        let joints = ds.hand.joint_names_owned();
        let samples = match ds.posture {
            PostureRule::EverySample {} => Some(io.input("samples")?),
            _ => None,
        };
        let set = read_postures(&io.input("postures")?, samples.as_deref(), &joints)?;
        let p = synergy::pca(&set.pca_postures, joints.len()).map_err(|e| {
            Error::data(
                format!("{}: stage pca", ds.config_path.display()),
                e.to_string(),
            )
        })?;
        let show: Vec<String> = p
            .cumulative()
            .iter()
            .take(5)
            .enumerate()
            .map(|(k, c)| format!("S1–S{}: {:.1} %", k + 1, 100.0 * c))
            .collect();
        let mut notes = vec![format!(
            "PCA of {} postures; cumulative variance {}",
            p.n_postures,
            show.join(", ")
        )];
        // directions with no variance of their own: any orthonormal completion would do
        let carrying = p.explained().iter().filter(|&&e| e > 1e-12).count();
        if carrying < joints.len() {
            notes.push(format!(
                "warning: only S1–S{carrying} carry variance; S{}–S{} are arbitrary directions of a subspace the postures never visit",
                carrying + 1,
                joints.len()
            ));
        }
        let outputs = vec![
            io.table("synergies", synergies_table(&p.mean, &p.synergies, &joints)),
            io.table("variance", variance_table(&p)),
        ];
        Ok(Computed::new(outputs, notes))
    }
}
