//! Stage `grasps`: per-object mean posture + layout → contacts, G, J, K and the counts
//! rank G, c, h, e, p at one stiffness point → `grasps.parquet`.

use crate::report::{Column, Table};

use super::columns::{grasps as G, joint_column};
use super::ingest::read_postures;
use super::stage::{Computed, Stage, StageIo};
use crate::dataset::{Layouts, ObjectMean};
use crate::error::{Error, Result};
use crate::grasp::{grasp_matrix, hand_jacobian, GraspMatrices, PlacedGrasp, Stiffness};
use crate::hand::{Hand, HandPose};
use crate::linalg::RANK_RTOL;

/// How a grasp's status begins each note of a mean posture outside the hand's limits.
pub const OUTSIDE_LIMITS: &str = "posture outside the hand's limits";

/// One object's grasp at its mean posture.
#[derive(Debug, Clone)]
pub struct ObjectGrasp {
    pub object: String,
    /// Posture used: the object's mean posture, rad, hand order.
    pub posture: Vec<f64>,
    pub placed: PlacedGrasp,
    /// Names of the contact limbs.
    pub limb_names: Vec<String>,
    pub matrices: GraspMatrices,
    /// "ok", or the reasons the grasp is unusual, separated by "; " (rank G < 6: it cannot be
    /// force-closure; a posture outside the hand's limits).
    pub status: String,
}

/// Places every object's layout on its mean posture and builds its matrices at the stiffness
/// point. Layouts naming objects the dataset lacks are an error.
pub fn object_grasps(
    hand: &Hand,
    layouts: &Layouts,
    object_means: &[ObjectMean],
    stiffness: Stiffness,
) -> Result<Vec<ObjectGrasp>> {
    if let Some(path) = &layouts.path {
        for o in layouts.named_objects() {
            if !object_means.iter().any(|x| x.object == o) {
                return Err(Error::config(
                    path,
                    format!("object.{o}"),
                    format!("object `{o}` has no trials in the dataset"),
                ));
            }
        }
    }
    let mut out = Vec::with_capacity(object_means.len());
    for ObjectMean { object, posture, .. } in object_means.iter().cloned() {
        let pose = HandPose::new(hand, &posture);
        let placed = layouts.place(&object, &pose)?;
        let g = grasp_matrix(&placed.contacts, &placed.center);
        let j = hand_jacobian(&pose, &placed.contacts, &placed.limbs);
        let matrices = GraspMatrices::new(g, j, stiffness, RANK_RTOL)
            .map_err(|e| Error::Grasp { object: object.clone(), source: Box::new(e) })?;
        let mut notes = Vec::new();
        if matrices.rank_g < 6 {
            notes.push(format!(
                "rank G = {} < 6: cannot be force-closure",
                matrices.rank_g
            ));
        }
        for (jnt, q) in hand.joints().zip(&posture) {
            let [lo, hi] = jnt.limits;
            if !(lo..=hi).contains(q) {
                let (by, side) = if *q < lo { (lo - q, "below") } else { (q - hi, "above") };
                notes.push(format!(
                    "{OUTSIDE_LIMITS}: {} = {q:.4} rad, {by:.4} rad {side} [{lo}, {hi}]",
                    jnt.name
                ));
            }
        }
        let status = if notes.is_empty() {
            "ok".to_string()
        } else {
            notes.join("; ")
        };
        let limb_names = placed
            .limbs
            .iter()
            .map(|&l| pose.limbs[l].name.clone())
            .collect();
        out.push(ObjectGrasp {
            object,
            posture,
            placed,
            limb_names,
            matrices,
            status,
        });
    }
    Ok(out)
}

/// `grasps.parquet`: one row per (object, contact); object-level columns repeat on each of its
/// rows. Columns documented in `reports/README.md`.
pub fn grasps_table(grasps: &[ObjectGrasp], joint_names: &[String]) -> Table {
    let rows: usize = grasps.iter().map(|g| g.placed.contacts.len()).sum();
    let mut object = Vec::with_capacity(rows);
    let mut contact = Vec::with_capacity(rows);
    let mut limb = Vec::with_capacity(rows);
    let mut model = Vec::with_capacity(rows);
    let mut mu = Vec::with_capacity(rows);
    let mut mu_t = Vec::with_capacity(rows);
    let mut pts: [Vec<f64>; 3] = Default::default();
    let mut nrm: [Vec<f64>; 3] = Default::default();
    let mut ctr: [Vec<f64>; 3] = Default::default();
    let (mut rank_g, mut c, mut h, mut e, mut p) = (vec![], vec![], vec![], vec![], vec![]);
    let (mut k_stru, mut k_ss, mut status) = (vec![], vec![], vec![]);
    let mut angles: Vec<Vec<f64>> = vec![Vec::with_capacity(rows); joint_names.len()];
    for g in grasps {
        for (i, k) in g.placed.contacts.iter().enumerate() {
            object.push(g.object.clone());
            contact.push(i as u32);
            limb.push(g.limb_names[i].clone());
            model.push(k.model.as_str());
            mu.push(k.mu);
            mu_t.push(k.mu_torsion);
            for a in 0..3 {
                pts[a].push(k.point[a]);
                nrm[a].push(k.frame[(a, 2)]);
                ctr[a].push(g.placed.center[a]);
            }
            let m = &g.matrices;
            rank_g.push(m.rank_g as u32);
            c.push(m.c() as u32);
            h.push(m.h() as u32);
            e.push(m.e as u32);
            p.push(m.p() as u32);
            k_stru.push(m.k_stru);
            k_ss.push(m.k_ss);
            status.push(g.status.clone());
            angles
                .iter_mut()
                .zip(&g.posture)
                .for_each(|(a, q)| a.push(*q));
        }
    }
    let mut cols = vec![
        Column::new(G::OBJECT, object),
        Column::new(G::CONTACT, contact),
        Column::new(G::LIMB, limb),
    ];
    for (a, v) in pts.into_iter().enumerate() {
        cols.push(Column::new(G::point(a), v));
    }
    for (a, v) in nrm.into_iter().enumerate() {
        cols.push(Column::new(G::normal(a), v));
    }
    cols.push(Column::new(G::MODEL, model));
    cols.push(Column::new(G::MU, mu));
    cols.push(Column::new(G::MU_TORSION, mu_t));
    for (a, v) in ctr.into_iter().enumerate() {
        cols.push(Column::new(G::center(a), v));
    }
    let [n_rank_g, n_c, n_h, n_e, n_p] = G::COUNTS;
    cols.extend([
        Column::new(n_rank_g, rank_g),
        Column::new(n_c, c),
        Column::new(n_h, h),
        Column::new(n_e, e),
        Column::new(n_p, p),
        Column::new(super::columns::sweep::K_STRU, k_stru),
        Column::new(super::columns::sweep::K_SS, k_ss),
        Column::new(G::STATUS, status),
    ]);
    for (name, a) in joint_names.iter().zip(angles) {
        cols.push(Column::new(joint_column(name), a));
    }
    Table::new(rows, cols)
}

/// One contact of a grasp as `grasps.parquet` holds it.
#[derive(Debug, Clone, PartialEq)]
pub struct ContactRecord {
    pub limb: String,
    /// mm, hand base frame.
    pub point: [f64; 3],
    /// The contact frame's z (into the object).
    pub normal: [f64; 3],
    /// `fpc`, `pcwf`, `sfce` or `sfcl`.
    pub model: String,
    pub mu: f64,
    /// mm.
    pub mu_torsion: f64,
}

/// One object's grasp as `grasps.parquet` holds it (its rows gathered).
#[derive(Debug, Clone, PartialEq)]
pub struct GraspRecord {
    pub object: String,
    pub contacts: Vec<ContactRecord>,
    /// mm.
    pub center: [f64; 3],
    /// rank G, c, h, e, p.
    pub counts: [u32; 5],
    /// N/mm.
    pub k_stru: f64,
    /// N·mm/rad.
    pub k_ss: f64,
    pub status: String,
    /// rad, in `joint_names` order.
    pub posture: Vec<f64>,
}

/// Reads a table written by [`grasps_table`] back, one record per object in the table's
/// order; the object-level values are those of the object's first row.
pub fn read_grasps(df: &Table, joint_names: &[String]) -> std::result::Result<Vec<GraspRecord>, crate::Cause> {
    use crate::Cause;
    let n = df.height();
    let f64s = |name: &str| df.f64_values(name);
    let strs = |name: &str| df.str_values(name);
    let u32s = |name: &str| df.u32_values(name);
    let axes = |f: fn(usize) -> String| -> std::result::Result<[Vec<f64>; 3], Cause> {
        Ok([f64s(&f(0))?, f64s(&f(1))?, f64s(&f(2))?])
    };
    let (object, limb, model, status) = (strs(G::OBJECT)?, strs(G::LIMB)?, strs(G::MODEL)?, strs(G::STATUS)?);
    let (mu, mu_t) = (f64s(G::MU)?, f64s(G::MU_TORSION)?);
    let (point, normal, center) = (axes(G::point)?, axes(G::normal)?, axes(G::center)?);
    let counts: Vec<Vec<u32>> = G::COUNTS.iter().map(|c| u32s(c)).collect::<std::result::Result<_, _>>()?;
    let (k_stru, k_ss) = (f64s(super::columns::sweep::K_STRU)?, f64s(super::columns::sweep::K_SS)?);
    let angles: Vec<Vec<f64>> = joint_names
        .iter()
        .map(|j| f64s(&joint_column(j)))
        .collect::<std::result::Result<_, _>>()?;
    let at = |v: &[Vec<f64>; 3], i: usize| [v[0][i], v[1][i], v[2][i]];
    let mut out: Vec<GraspRecord> = Vec::new();
    for i in 0..n {
        if out.last().is_none_or(|g| g.object != object[i]) {
            out.push(GraspRecord {
                object: object[i].clone(),
                contacts: Vec::new(),
                center: at(&center, i),
                counts: std::array::from_fn(|k| counts[k][i]),
                k_stru: k_stru[i],
                k_ss: k_ss[i],
                status: status[i].clone(),
                posture: angles.iter().map(|a| a[i]).collect(),
            });
        }
        if let Some(g) = out.last_mut() {
            g.contacts.push(ContactRecord {
                limb: limb[i].clone(),
                point: at(&point, i),
                normal: at(&normal, i),
                model: model[i].clone(),
                mu: mu[i],
                mu_torsion: mu_t[i],
            });
        }
    }
    Ok(out)
}

/// A person's view of one object's grasp (for `handsyn inspect`).
pub fn describe(g: &ObjectGrasp, joint_names: &[String]) -> String {
    use std::fmt::Write;
    let m = &g.matrices;
    let mut s = String::new();
    writeln!(s, "{}", g.object).unwrap();
    let q: Vec<String> = joint_names
        .iter()
        .zip(&g.posture)
        .map(|(j, q)| format!("{j} {q:.3}"))
        .collect();
    writeln!(s, "  posture (rad): {}", q.join(", ")).unwrap();
    let c = g.placed.center;
    writeln!(s, "  centre (mm): ({:.2}, {:.2}, {:.2})", c.x, c.y, c.z).unwrap();
    writeln!(s, "  contacts:").unwrap();
    for (k, name) in g.placed.contacts.iter().zip(&g.limb_names) {
        let z = k.frame.column(2);
        writeln!(
            s,
            "    {name:<16} {} mu {:<4} point ({:8.2}, {:8.2}, {:8.2}) mm  normal ({:6.3}, {:6.3}, {:6.3})",
            k.model.as_str(),
            k.mu,
            k.point.x,
            k.point.y,
            k.point.z,
            z[0],
            z[1],
            z[2]
        )
        .unwrap();
    }
    writeln!(
        s,
        "  at k_stru = {} N/mm, k_ss = {} N·mm/rad: rank G = {}, c = {}, h = {}, e = {}, p = {}",
        m.k_stru,
        m.k_ss,
        m.rank_g,
        m.c(),
        m.h(),
        m.e,
        m.p()
    )
    .unwrap();
    writeln!(s, "  status: {}", g.status).unwrap();
    s
}

/// Stage `grasps`: every object's grasp at its mean posture, at the stage's stiffness point.
pub struct GraspsStage;

impl Stage for GraspsStage {
    fn compute(&self, io: &mut StageIo) -> Result<Computed> {
        let ds = io.ds;
        let joints = ds.hand.joint_names_owned();
        let set = read_postures(&io.input("postures")?, None, &joints)?;
        let g = object_grasps(&ds.hand, &ds.layouts, &set.object_means, io.config.stiffness())?;
        let full = g.iter().filter(|x| x.matrices.rank_g == 6).count();
        let notes = vec![format!(
            "grasps of {} objects; rank G = 6 for {full}",
            g.len()
        )];
        let outputs = vec![io.table("grasps", grasps_table(&g, &joints))];
        Ok(Computed::new(outputs, notes))
    }
}
