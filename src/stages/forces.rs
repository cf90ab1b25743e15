//! `forces.parquet`: the optimal contact forces of the full synergy set (every synergy, e_s = e)
//! of each grasp at each stiffness point, one row per contact and cost the sweep minimises
//! (SPEC §6). Written by the sweep stage, read back for the page's grasp drawings.

use rayon::prelude::*;

use super::columns::{forces as F, grasps as G, status, sweep as C};
use super::sweep_work::{cones_of, SweepWork};
use crate::force::Status;
use crate::grasp::{contact_wrench, optimal_grasp_force, Cost};
use crate::report::{Column, Table};
use crate::Cause;

/// One contact's share of an optimum.
#[derive(Debug, Clone, PartialEq)]
pub struct ContactForce {
    pub limb: String,
    /// In C_i, [`F::COMPONENTS`] order (N, N·mm); None where the model has no such component
    /// or nothing was solved.
    pub components: [Option<f64>; 4],
    /// The force on the object, palm frame, N; None unless solved.
    pub force: Option<[f64; 3]>,
}

/// The optimum of one cost over the full synergy set of one grasp at one stiffness point.
#[derive(Debug, Clone, PartialEq)]
pub struct FullSetOptimum {
    pub object: String,
    pub k_ss: f64,
    pub k_stru: f64,
    pub cost: Cost,
    /// As the reports spell it (`optimal`, `infeasible`, …).
    pub status: String,
    /// Ψ (N or N·mm); None unless solved.
    pub value: Option<f64>,
    pub contacts: Vec<ContactForce>,
}

/// Each grasp of `work` (points, then objects in dataset order) solved for each cost the sweep
/// asks for, with every synergy: f = E_s y, S = S̃.
pub fn full_set_optima(work: &SweepWork) -> Vec<FullSetOptimum> {
    let grasps: Vec<(usize, usize)> = (0..work.points.len())
        .flat_map(|pi| (0..work.grasps[pi].len()).map(move |oi| (pi, oi)))
        .collect();
    let per_grasp: Vec<Vec<FullSetOptimum>> = grasps
        .par_iter()
        .map(|&(pi, oi)| {
            let g = &work.grasps[pi][oi];
            let (sub, cones) = (g.matrices.synergy_subspace(&work.s_full), cones_of(g));
            work.settings.costs.iter().map(|&cost| full_set_optimum(work, pi, oi, &sub, &cones, cost)).collect()
        })
        .collect();
    per_grasp.into_iter().flatten().collect()
}

/// The optimum of `cost` over the full set `sub` of the grasp of object `oi` at point `pi`.
fn full_set_optimum(
    work: &SweepWork,
    pi: usize,
    oi: usize,
    sub: &crate::grasp::SynergySubspace,
    cones: &[crate::force::ContactCone],
    cost: Cost,
) -> FullSetOptimum {
    let g = &work.grasps[pi][oi];
    let opt = optimal_grasp_force(&g.matrices, sub, cones, cost, work.settings.f_min, &work.settings.solver);
    let mut at = 0;
    let contacts = g
        .placed
        .contacts
        .iter()
        .zip(&g.limb_names)
        .map(|(k, limb)| {
            let dims = k.model.dims();
            let block = opt.f.as_ref().and_then(|f| f.get(at..at + dims));
            at += dims;
            let mut components = [None; 4];
            if let Some(b) = block {
                for (&(angular, axis), v) in k.model.components().iter().zip(b) {
                    components[if angular { 3 } else { axis }] = Some(*v);
                }
            }
            ContactForce {
                limb: limb.clone(),
                components,
                force: block.map(|b| contact_wrench(k, b).0.into()),
            }
        })
        .collect();
    FullSetOptimum {
        object: g.object.clone(),
        k_ss: work.points[pi].k_ss(),
        k_stru: work.points[pi].k_stru(),
        cost,
        status: status::name(solved_or(opt.status, opt.f.is_some())).to_string(),
        value: opt.value.filter(|_| opt.f.is_some()),
        contacts,
    }
}

/// The status as solved; an optimum claimed without forces would be a bug of the backend, so
/// it is reported as a numerical error rather than drawn.
fn solved_or(status: Status, has_forces: bool) -> Status {
    if status.solved() && !has_forces {
        Status::NumericalError
    } else {
        status
    }
}

/// `forces.parquet`: one row per (grasp, stiffness point, cost, contact). Columns in
/// `reports/README.md`.
pub fn forces_table(optima: &[FullSetOptimum]) -> Table {
    let rows: usize = optima.iter().map(|o| o.contacts.len()).sum();
    let (mut object, mut kss, mut kst) = (Vec::with_capacity(rows), Vec::with_capacity(rows), Vec::with_capacity(rows));
    let (mut cost, mut st, mut value) = (Vec::with_capacity(rows), Vec::with_capacity(rows), Vec::with_capacity(rows));
    let (mut contact, mut limb) = (Vec::with_capacity(rows), Vec::with_capacity(rows));
    let mut comps: [Vec<Option<f64>>; 4] = Default::default();
    let mut force: [Vec<Option<f64>>; 3] = Default::default();
    for o in optima {
        for (i, k) in o.contacts.iter().enumerate() {
            object.push(o.object.as_str());
            kss.push(o.k_ss);
            kst.push(o.k_stru);
            cost.push(o.cost.as_str());
            st.push(o.status.as_str());
            value.push(o.value);
            contact.push(i as u32);
            limb.push(k.limb.as_str());
            for (c, v) in comps.iter_mut().zip(k.components) {
                c.push(v);
            }
            for (a, f) in force.iter_mut().enumerate() {
                f.push(k.force.map(|v| v[a]));
            }
        }
    }
    let mut cols = vec![
        Column::new(C::OBJECT, object),
        Column::new(C::K_SS, kss),
        Column::new(C::K_STRU, kst),
        Column::new(F::COST, cost),
        Column::new(F::STATUS, st),
        Column::new(F::VALUE, value),
        Column::new(G::CONTACT, contact),
        Column::new(G::LIMB, limb),
    ];
    cols.extend(F::COMPONENTS.iter().zip(comps).map(|(n, v)| Column::new(*n, v)));
    cols.extend(force.into_iter().enumerate().map(|(a, v)| Column::new(F::force(a), v)));
    Table::new(rows, cols)
}

/// Reads a table written by [`forces_table`] back, its rows gathered per (object, stiffness
/// point, cost) in the table's order.
pub fn read_forces(df: &Table) -> Result<Vec<FullSetOptimum>, Cause> {
    let n = df.height();
    let strs = |name: &str| df.str_values(name);
    let f64s = |name: &str| df.f64_values(name);
    let opt_f64s = |name: &str| -> Result<Vec<Option<f64>>, Cause> {
        let c = df.column(name)?.f64()?;
        Ok((0..n).map(|i| c.get(i)).collect())
    };
    let (object, st, limb) = (strs(C::OBJECT)?, strs(F::STATUS)?, strs(G::LIMB)?);
    let cost: Vec<Cost> = strs(F::COST)?
        .iter()
        .enumerate()
        .map(|(i, c)| {
            Cost::parse(c).ok_or_else(|| Cause::from(format!("row {i}: `{c}` is not psi_f, psi_tau or psi_eta")).in_column(F::COST))
        })
        .collect::<Result<_, _>>()?;
    let (kss, kst, value) = (f64s(C::K_SS)?, f64s(C::K_STRU)?, opt_f64s(F::VALUE)?);
    let comps: Vec<Vec<Option<f64>>> = F::COMPONENTS.iter().map(|c| opt_f64s(c)).collect::<Result<_, _>>()?;
    let force: Vec<Vec<Option<f64>>> = (0..3).map(|a| opt_f64s(&F::force(a))).collect::<Result<_, _>>()?;
    let mut out: Vec<FullSetOptimum> = Vec::new();
    for i in 0..n {
        let same = out.last().is_some_and(|o| {
            o.object == object[i] && o.k_ss == kss[i] && o.k_stru == kst[i] && o.cost == cost[i]
        });
        if !same {
            out.push(FullSetOptimum {
                object: object[i].clone(),
                k_ss: kss[i],
                k_stru: kst[i],
                cost: cost[i],
                status: st[i].clone(),
                value: value[i],
                contacts: Vec::new(),
            });
        }
        let f = [force[0][i], force[1][i], force[2][i]];
        if let Some(o) = out.last_mut() {
            o.contacts.push(ContactForce {
                limb: limb[i].clone(),
                components: std::array::from_fn(|k| comps[k][i]),
                force: match f {
                    [Some(x), Some(y), Some(z)] => Some([x, y, z]),
                    _ => None,
                },
            });
        }
    }
    Ok(out)
}
