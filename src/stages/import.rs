//! Stage `import`: a published synergy matrix and mean posture (CSV) in place of ingest and
//! PCA → `synergies.parquet`, and `postures.parquet` with every declared object at that posture.

use super::ingest::{posture_frame, PostureRow};
use super::pca::synergies_table;
use super::stage::{Computed, Stage, StageIo};
use crate::error::{Error, Result};
use crate::synergy;

/// Stage `import`.
pub struct ImportStage;

impl Stage for ImportStage {
    fn compute(&self, io: &mut StageIo) -> Result<Computed> {
        let ds = io.ds;
        let joints = ds.hand.joint_names_owned();
        let Some(dir) = io.import_dir else {
            return Err(Error::internal("import", "no folder for the import stage"));
        };
        let tol = io
            .config
            .import()
            .map(|p| p.tolerance)
            .ok_or_else(|| Error::internal("import", "no import parameters"))?;
        let s = synergy::read_synergies_csv(&dir.join("synergies.csv"), &joints, tol)?;
        let q = synergy::read_posture_csv(&dir.join("mean_posture.csv"), &joints)?;
        let columns: Vec<Vec<f64>> = (0..s.ncols())
            .map(|k| (0..s.nrows()).map(|i| s[(i, k)]).collect())
            .collect();
        // every object of the dataset at the one posture
        let Some(objects) = &ds.objects else {
            return Err(Error::config(&ds.config_path, "objects", "stage `import` puts every declared object at the given posture: list them in `objects = [...]`"));
        };
        let rows: Vec<PostureRow> = objects
            .iter()
            .map(|o| PostureRow {
                level: "object",
                subject: None,
                object: o.clone(),
                trial: None,
                n_trials: 0,
                n_samples: 0,
                t_start: None,
                t_end: None,
                posture: q.clone(),
                groups: Vec::new(),
            })
            .collect();
        let notes = vec![format!(
            "{} synergies over {} joints; {} objects at the given posture",
            s.ncols(),
            joints.len(),
            rows.len()
        )];
        let outputs = vec![
            io.table("synergies", synergies_table(&q, &columns, &joints)),
            io.table("postures", posture_frame(&rows, &joints, &[])),
        ];
        Ok(Computed::new(outputs, notes))
    }
}
