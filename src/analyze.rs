//! `handsyn analyze GRASP.toml`: one grasp given explicitly (no hand model): contacts, an
//! optional load and constraints, one objective. Reads the file, builds the conic problem,
//! reports force closure and the optimum.

use std::path::Path;

use nalgebra::DMatrix as Mat;
use nalgebra::Vector3;
use serde::Deserialize;

use crate::error::{Cause, Error, Result};
use crate::paths::read_toml;
use crate::stages::columns::status;
use crate::force::{
    check_friction,
    force_closure, ContactCone, ForceProblem, ForceSolution, JointLimits, Objective, Solver,
    SolverSettings, Status,
};
use crate::grasp::{contact_frame, frame_with_tangent, grasp_matrix, Contact, ContactModel};
use crate::linalg::{null_space, pinv, rank, RANK_RTOL};
use crate::quantity::{Quantity, COEFFICIENT, DIRECTION, FORCE, LENGTH, MOMENT, WEIGHT};

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct GraspFile {
    object: ObjectSpec,
    contacts: Vec<ContactSpec>,
    #[serde(default)]
    load: LoadSpec,
    #[serde(default)]
    constraints: ConstraintSpec,
    joints: Option<JointSpec>,
    objective: ObjectiveSpec,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct ObjectSpec {
    center: [f64; 3],
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct ContactSpec {
    point: [f64; 3],
    normal: [f64; 3],
    tangent: Option<[f64; 3]>,
    model: ContactModel,
    mu: f64,
    mu_torsion: Option<f64>,
}

#[derive(Debug, Deserialize, Default)]
#[serde(deny_unknown_fields)]
struct LoadSpec {
    resultant: Option<[f64; 6]>,
}

#[derive(Debug, Deserialize, Default)]
#[serde(deny_unknown_fields)]
struct ConstraintSpec {
    internal_basis: Option<Vec<Vec<f64>>>,
    bounds: Option<[f64; 2]>,
    f_min: Option<f64>,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct JointSpec {
    /// Rows of Jᵀ (n × c): joint torque per unit contact component, N·mm/N.
    jacobian_transpose: Vec<Vec<f64>>,
    tau_ext: Option<Vec<f64>>,
    lower: Vec<f64>,
    upper: Vec<f64>,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct ObjectiveSpec {
    kind: ObjectiveKind,
    /// One weight for every contact, or one per contact.
    weight: Option<Weight>,
}

#[derive(Debug, Clone, Deserialize)]
#[serde(untagged)]
enum Weight {
    One(f64),
    PerContact(Vec<f64>),
}

/// The objective kinds of a grasp file.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum ObjectiveKind {
    Feasibility,
    NormalSum,
    ForceNorm,
    MaxMargin,
    Maxdet1,
    Maxdet2,
}

impl ObjectiveKind {
    pub fn as_str(self) -> &'static str {
        match self {
            ObjectiveKind::Feasibility => "feasibility",
            ObjectiveKind::NormalSum => "normal-sum",
            ObjectiveKind::ForceNorm => "force-norm",
            ObjectiveKind::MaxMargin => "max-margin",
            ObjectiveKind::Maxdet1 => "maxdet1",
            ObjectiveKind::Maxdet2 => "maxdet2",
        }
    }
}

/// Everything `handsyn analyze` reports.
#[derive(Debug, Clone)]
pub struct Analysis {
    pub contacts: Vec<Contact>,
    pub rank_g: usize,
    pub c: usize,
    /// dim N(G).
    pub h: usize,
    pub kind: ObjectiveKind,
    pub solution: ForceSolution,
    pub force_closure: bool,
    /// Force-closure margin t* (None if that solve did not finish).
    pub margin: Option<f64>,
    pub force_closure_status: &'static str,
    /// ‖G f − resultant‖ (N and N·mm together) at the solution's f, or at the least-squares
    /// f₀ = G⁺ resultant when the load is not in range G (then the status is infeasible).
    pub load_residual: f64,
}

/// ‖G f − w‖.
fn load_residual(g: &Mat<f64>, f: &[f64], w: &[f64; 6]) -> f64 {
    let fm = Mat::from_fn(f.len(), 1, |i, _| f[i]);
    let gf = g * &fm;
    (0..6).map(|i| (gf[(i, 0)] - w[i]).powi(2)).sum::<f64>().sqrt()
}

/// What counts as G f = w in double precision: 1e-9 of the larger of ‖w‖, ‖G‖·‖f‖ and 1.
fn load_tolerance(g: &Mat<f64>, f: &[f64], w: &[f64; 6]) -> f64 {
    let norm = |v: &[f64]| v.iter().map(|x| x * x).sum::<f64>().sqrt();
    1e-9 * norm(w).max(g.norm() * norm(f)).max(1.0)
}

/// Reads, checks and solves a grasp file.
pub fn analyze(path: &Path) -> Result<Analysis> {
    let file: GraspFile = read_toml(path)?;
    let err = |field: String, cause: Cause| Error::config(path, field, cause);
    if file.contacts.is_empty() {
        return Err(err("contacts".into(), "no contacts".into()));
    }
    check_numbers(&file, &err)?;
    let contacts = file
        .contacts
        .iter()
        .enumerate()
        .map(|(i, c)| contact_of(i, c, &err))
        .collect::<Result<Vec<_>>>()?;
    let center = Vector3::from(file.object.center);
    let g = grasp_matrix(&contacts, &center);
    let c = g.ncols();
    let rank_g = rank(&g, RANK_RTOL);
    let resultant = file.load.resultant.unwrap_or([0.0; 6]);
    let w = Mat::from_fn(6, 1, |i, _| resultant[i]);
    let f0m = pinv(&g, RANK_RTOL) * &w;
    let f0: Vec<f64> = (0..c).map(|i| f0m[(i, 0)]).collect();
    // G G⁺ w = w only when w is in range G: a load the contacts cannot produce has no
    // solution of G f = w at all (SPEC §6), whatever the internal forces
    let resists = load_residual(&g, &f0, &resultant) <= load_tolerance(&g, &f0, &resultant);
    let basis = internal_basis(&file, &g, &err)?;
    if let Some([lo, hi]) = file.constraints.bounds {
        if !(lo < hi) {
            return Err(err(
                "constraints.bounds".into(),
                format!("needs lo < hi, got [{lo}, {hi}]").into(),
            ));
        }
    }
    let joints = joint_limits(&file, c, &err)?;
    let weights = weights(&file, contacts.len(), &err)?;
    let kind = file.objective.kind;
    let objective = match kind {
        ObjectiveKind::Feasibility => Objective::Feasibility,
        ObjectiveKind::NormalSum => Objective::NormalSum(weights),
        ObjectiveKind::ForceNorm => Objective::Norm(Mat::identity(c, c)),
        ObjectiveKind::MaxMargin => Objective::MaxMargin,
        ObjectiveKind::Maxdet1 => Objective::MaxDet1(weights),
        ObjectiveKind::Maxdet2 => Objective::MaxDet2(weights),
    };
    let cones: Vec<ContactCone> = contacts.iter().map(ContactCone::from).collect();
    let problem = ForceProblem {
        cones: cones.clone(),
        f0: f0.clone(),
        basis: basis.clone(),
        f_min: file.constraints.f_min,
        bounds: file.constraints.bounds,
        joints,
    };
    let solution = if resists {
        problem.solve(&objective)
    } else {
        ForceSolution {
            status: Status::Infeasible,
            objective: None,
            f: None,
            z: None,
            margin: None,
            iterations: 0,
            backend: Solver::Clarabel,
        }
    };
    let at = solution.f.as_deref().unwrap_or(&f0);
    let residual = load_residual(&g, at, &resultant);
    let fc = force_closure(&cones, &basis, rank_g, &SolverSettings::clarabel());
    Ok(Analysis {
        load_residual: residual,
        h: c - rank_g,
        contacts,
        rank_g,
        c,
        kind,
        solution,
        force_closure: fc.force_closure,
        margin: fc.margin,
        force_closure_status: status::name(fc.status),
    })
}


/// A file error at `field`.
type FieldError<'a> = dyn Fn(String, Cause) -> Error + 'a;

/// Every number of the file finite and in its quantity's range, the first bad one named by
/// its field (`contacts[2].normal[0]`).
fn check_numbers(file: &GraspFile, err: &FieldError) -> Result<()> {
    let check = |field: String, q: Quantity, vs: &[f64]| -> Result<()> {
        q.check_all(vs).map_err(|(i, e)| {
            let field = if vs.len() > 1 { format!("{field}[{i}]") } else { field };
            err(field, e.into())
        })
    };
    check("object.center".into(), LENGTH, &file.object.center)?;
    for (i, c) in file.contacts.iter().enumerate() {
        check(format!("contacts[{i}].point"), LENGTH, &c.point)?;
        check(format!("contacts[{i}].normal"), DIRECTION, &c.normal)?;
        if let Some(t) = &c.tangent {
            check(format!("contacts[{i}].tangent"), DIRECTION, t)?;
        }
    }
    if let Some(r) = &file.load.resultant {
        // (force, N; moment, N·mm)
        FORCE.check_all(&r[..3]).map_err(|(i, e)| err(format!("load.resultant[{i}]"), e.into()))?;
        MOMENT.check_all(&r[3..]).map_err(|(i, e)| err(format!("load.resultant[{}]", i + 3), e.into()))?;
    }
    let k = &file.constraints;
    for (j, v) in k.internal_basis.iter().flatten().enumerate() {
        check(format!("constraints.internal_basis[{j}]"), COEFFICIENT, v)?;
    }
    if let Some(b) = &k.bounds {
        check("constraints.bounds".into(), FORCE, b)?;
    }
    if let Some(f) = k.f_min {
        check("constraints.f_min".into(), FORCE, &[f])?;
    }
    if let Some(j) = &file.joints {
        for (l, row) in j.jacobian_transpose.iter().enumerate() {
            // N·mm per N: a lever arm
            check(format!("joints.jacobian_transpose[{l}]"), LENGTH, row)?;
        }
        check("joints.lower".into(), MOMENT, &j.lower)?;
        check("joints.upper".into(), MOMENT, &j.upper)?;
        if let Some(t) = &j.tau_ext {
            check("joints.tau_ext".into(), MOMENT, t)?;
        }
        if let Some((l, (lo, hi))) = j.lower.iter().zip(&j.upper).enumerate().find(|(_, (lo, hi))| !(lo <= hi)) {
            return Err(err(format!("joints.lower[{l}]"), format!("needs lower ≤ upper, got {lo} > {hi}").into()));
        }
    }
    match &file.objective.weight {
        None => {}
        Some(Weight::One(x)) => check("objective.weight".into(), WEIGHT, &[*x])?,
        Some(Weight::PerContact(v)) => check("objective.weight".into(), WEIGHT, v)?,
    }
    Ok(())
}

/// Contact `i` of the file (its numbers already in range), checked: a frame; μ > 0; μ_t > 0
/// for soft fingers.
fn contact_of(i: usize, c: &ContactSpec, err: &FieldError) -> Result<Contact> {
    let field = |f: &str| format!("contacts[{i}].{f}");
    // components checked finite and below 1e6 (check_numbers): the length cannot overflow
    let n = Vector3::from(c.normal);
    if n.norm() == 0.0 {
        return Err(err(field("normal"), "the normal is zero".into()));
    }
    let frame = match c.tangent {
        Some(t) => frame_with_tangent(&n, &Vector3::from(t)).ok_or_else(|| {
            err(
                field("tangent"),
                "the tangent is zero or parallel to the normal".into(),
            )
        })?,
        None => contact_frame(&n).ok_or_else(|| {
            err(
                field("normal"),
                "the normal's length is not a finite number (too large)".into(),
            )
        })?,
    };
    check_friction("μ", c.mu).map_err(|e| err(field("mu"), Cause::value(e)))?;
    let soft = matches!(c.model, ContactModel::Sfce | ContactModel::Sfcl);
    let mu_torsion = match (soft, c.mu_torsion) {
        (true, None) => {
            return Err(err(
                field("mu_torsion"),
                format!("{} contacts need mu_torsion (mm)", c.model.as_str()).into(),
            ))
        }
        (true, Some(m)) => {
            check_friction("μ_t", m).map_err(|e| err(field("mu_torsion"), Cause::value(e)))?;
            m
        }
        (_, m) => m.unwrap_or(1.0),
    };
    Ok(Contact {
        point: Vector3::from(c.point),
        frame,
        model: c.model,
        mu: c.mu,
        mu_torsion,
    })
}

/// The admissible internal forces: the file's basis (each vector of c entries), else N(G).
fn internal_basis(file: &GraspFile, g: &Mat<f64>, err: &FieldError) -> Result<Mat<f64>> {
    let c = g.ncols();
    Ok(match &file.constraints.internal_basis {
        Some(vs) => {
            for (k, v) in vs.iter().enumerate() {
                if v.len() != c {
                    return Err(err(
                        format!("constraints.internal_basis[{k}]"),
                        format!(
                            "has {} entries, the grasp has c = {c} force components",
                            v.len()
                        ).into(),
                    ));
                }
            }
            Mat::from_fn(c, vs.len(), |i, k| vs[k][i])
        }
        None => null_space(&g, RANK_RTOL),
    })
}

/// The joint effort limits, each list of the right length.
fn joint_limits(file: &GraspFile, c: usize, err: &FieldError) -> Result<Option<JointLimits>> {
    Ok(match &file.joints {
        None => None,
        Some(j) => {
            let n = j.jacobian_transpose.len();
            for (l, row) in j.jacobian_transpose.iter().enumerate() {
                if row.len() != c {
                    return Err(err(
                        format!("joints.jacobian_transpose[{l}]"),
                        format!("has {} entries, expected c = {c}", row.len()).into(),
                    ));
                }
            }
            let tau_ext = j.tau_ext.clone().unwrap_or(vec![0.0; n]);
            for (name, v) in [
                ("lower", &j.lower),
                ("upper", &j.upper),
                ("tau_ext", &tau_ext),
            ] {
                if v.len() != n {
                    return Err(err(
                        format!("joints.{name}"),
                        format!("has {} entries, expected one per joint ({n})", v.len()).into(),
                    ));
                }
            }
            Some(JointLimits {
                jt: Mat::from_fn(n, c, |l, i| j.jacobian_transpose[l][i]),
                tau_ext,
                lower: j.lower.clone(),
                upper: j.upper.clone(),
            })
        }
    })
}

/// The objective's weights: one per contact (1 by default).
fn weights(file: &GraspFile, n_contacts: usize, err: &FieldError) -> Result<Vec<f64>> {
    Ok(match &file.objective.weight {
        None => vec![1.0; n_contacts],
        Some(Weight::One(x)) => vec![*x; n_contacts],
        Some(Weight::PerContact(v)) => {
            if v.len() != n_contacts {
                return Err(err(
                    "objective.weight".into(),
                    format!(
                        "has {} entries, expected one per contact ({})",
                        v.len(),
                        n_contacts
                    ).into(),
                ));
            }
            v.clone()
        }
    })
}

impl Analysis {
    /// One JSON object: rank_g, c, h, objective_kind, status, objective, forces,
    /// force_closure, margin, iterations (null where a value does not exist).
    pub fn to_json(&self) -> serde_json::Value {
        let num = |v: Option<f64>| {
            v.filter(|x| x.is_finite())
                .map(serde_json::Value::from)
                .unwrap_or(serde_json::Value::Null)
        };
        serde_json::json!({
            "rank_g": self.rank_g,
            "c": self.c,
            "h": self.h,
            "objective_kind": self.kind.as_str(),
            "status": status::name(self.solution.status),
            "objective": num(self.solution.objective),
            "forces": self.solution.f.clone(),
            "min_cone_margin": num(self.solution.margin),
            "iterations": self.solution.iterations,
            "force_closure": self.force_closure,
            "margin": num(self.margin),
            "force_closure_status": self.force_closure_status,
            "load_residual": self.load_residual,
        })
    }

    /// A readable summary.
    pub fn summary(&self) -> String {
        use std::fmt::Write;
        let mut s = String::new();
        writeln!(
            s,
            "grasp: {} contacts, c = {}, rank G = {}, h = {}",
            self.contacts.len(),
            self.c,
            self.rank_g,
            self.h
        )
        .unwrap();
        writeln!(
            s,
            "force closure: {} (margin t* = {}, {})",
            if self.force_closure { "yes" } else { "no" },
            self.margin
                .map(|m| format!("{m:.6} N"))
                .unwrap_or("n/a".into()),
            self.force_closure_status
        )
        .unwrap();
        writeln!(
            s,
            "{}: {} after {} iterations",
            self.kind.as_str(),
            status::name(self.solution.status),
            self.solution.iterations
        )
        .unwrap();
        writeln!(s, "  load residual ‖G f − resultant‖ = {:.3e}", self.load_residual).unwrap();
        if self.solution.f.is_none() && self.load_residual > 1e-6 {
            writeln!(s, "  the load is not in the range of G: no contact forces produce it").unwrap();
        }
        if let (Some(v), Some(f)) = (self.solution.objective, &self.solution.f) {
            writeln!(s, "  optimum: {v:.6}").unwrap();
            let mut o = 0;
            for (i, k) in self.contacts.iter().enumerate() {
                let d = k.model.dims();
                let comps: Vec<String> = f[o..o + d].iter().map(|x| format!("{x:9.4}")).collect();
                writeln!(
                    s,
                    "  contact {i} {:<4} f = [{}]",
                    k.model.as_str(),
                    comps.join(", ")
                )
                .unwrap();
                o += d;
            }
        }
        s
    }
}
