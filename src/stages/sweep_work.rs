//! Everything a sweep's subsets are solved from, built once per run and shared (immutable) by
//! every worker and every shard: the synergy matrix, the subsets, the stiffness points and each
//! point's grasps.

use std::path::Path;

use nalgebra::DMatrix as Mat;

use super::grasps::{object_grasps, ObjectGrasp};
use super::ingest::read_postures;
use super::pca::read_synergies;
use crate::dataset::Dataset;
use crate::error::{Error, Result};
use crate::force::ContactCone;
use crate::grasp::Stiffness;
use crate::pipeline::Stage as StageConfig;
use crate::sweep::{self, Mask, SubsetResult, SweepSettings, WorkUnit};

/// The sweep's model: S̃, the subsets (bit masks over its columns), the settings, the
/// stiffness points and `grasps[point][object]` (objects in
/// dataset order).
pub struct SweepWork {
    pub s_full: Mat<f64>,
    pub masks: Vec<Mask>,
    pub settings: SweepSettings,
    pub points: Vec<Stiffness>,
    pub objects: Vec<String>,
    /// `grasps[point][object]`.
    pub grasps: Vec<Vec<ObjectGrasp>>,
}

/// Contact cones of a grasp.
pub fn cones_of(g: &ObjectGrasp) -> Vec<ContactCone> {
    g.placed.contacts.iter().map(ContactCone::from).collect()
}

impl SweepWork {
    /// The sweep of `config` on dataset `ds`, from the postures and synergies at these paths.
    pub fn new(
        ds: &Dataset,
        config: &StageConfig,
        postures: &Path,
        synergies: &Path,
    ) -> Result<SweepWork> {
        let joints = ds.hand.joint_names_owned();
        let set = read_postures(postures, None, &joints)?;
        let s_full = read_synergies(synergies, &joints)?;
        let sp = config
            .sweep()
            .ok_or_else(|| Error::internal("sweep", "no sweep parameters"))?;
        let masks = sweep::subsets(s_full.ncols(), &sp.subsets)
            .map_err(|e| Error::Subsets { hand: ds.hand.name.clone(), source: Box::new(e) })?;
        let settings = SweepSettings {
            costs: sp.costs.clone(),
            f_min: sp.f_min,
            shortcuts: true,
            solver: sp.solver,
        };
        let points = sp.points();
        let grasps = points
            .iter()
            .map(|&point| object_grasps(&ds.hand, &ds.layouts, &set.object_means, point))
            .collect::<Result<Vec<_>>>()?;
        let objects = grasps
            .first()
            .map(|g| g.iter().map(|x| x.object.clone()).collect())
            .unwrap_or_default();
        Ok(SweepWork {
            s_full,
            masks,
            settings,
            points,
            objects,
            grasps,
        })
    }

    /// Results of `masks` on the grasp of object `oi` at point `pi`.
    pub fn solve(&self, pi: usize, oi: usize, masks: &[Mask]) -> Vec<SubsetResult> {
        let g = &self.grasps[pi][oi];
        let cones = cones_of(g);
        sweep::sweep_grasp(&g.matrices, &cones, &self.s_full, masks, &self.settings)
    }

    /// The sweep's work units with each one's shard (0-based) among `shards`, balanced by
    /// estimated cost.
    pub fn shard_plan(&self, shards: usize) -> (Vec<WorkUnit>, Vec<usize>) {
        let sizes: Vec<Vec<(usize, usize)>> = self
            .grasps
            .iter()
            .map(|gs| {
                gs.iter()
                    .map(|g| (g.placed.contacts.len(), g.matrices.e))
                    .collect()
            })
            .collect();
        let units = sweep::work_units(&sizes);
        let costs = sweep::unit_costs(&units, &sizes, &self.masks);
        let of = sweep::assign_shards(&costs, shards);
        (units, of)
    }
}
