//! `handsyn analyze GRASP.toml`: one grasp given explicitly (no hand model): contacts, an
//! optional load and constraints, one objective. Reads the file, builds the conic problem,
//! reports force closure and the optimum.

use std::path::Path;

use faer::Mat;
use nalgebra::Vector3;
use serde::Deserialize;

use crate::error::{read_toml, Error, Result};
use crate::force::{
    check_friction,
    force_closure, ContactCone, ForceProblem, ForceSolution, JointLimits, Objective, Solver,
};
use crate::grasp::{contact_frame, frame_with_tangent, grasp_matrix, Contact, ContactModel};
use crate::linalg::{null_space, pinv, rank, RANK_RTOL};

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
}

/// Reads, checks and solves a grasp file.
pub fn analyze(path: &Path) -> Result<Analysis> {
    let file: GraspFile = read_toml(path)?;
    let err = |field: String, msg: String| Error::config(path, field, msg);
    if file.contacts.is_empty() {
        return Err(err("contacts".into(), "no contacts".into()));
    }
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
    if !resultant.iter().all(|v| v.is_finite()) {
        return Err(err("load.resultant".into(), "must be finite".into()));
    }
    let w = Mat::from_fn(6, 1, |i, _| resultant[i]);
    let f0m = pinv(&g, RANK_RTOL) * &w;
    let f0: Vec<f64> = (0..c).map(|i| f0m[(i, 0)]).collect();
    let basis = internal_basis(&file, &g, &err)?;
    if let Some([lo, hi]) = file.constraints.bounds {
        if !(lo < hi) {
            return Err(err(
                "constraints.bounds".into(),
                format!("needs lo < hi, got [{lo}, {hi}]"),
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
        f0,
        basis: basis.clone(),
        f_min: file.constraints.f_min,
        bounds: file.constraints.bounds,
        joints,
    };
    let solution = problem.solve(&objective);
    let fc = force_closure(&cones, &basis, rank_g, Solver::Clarabel);
    Ok(Analysis {
        h: c - rank_g,
        contacts,
        rank_g,
        c,
        kind,
        solution,
        force_closure: fc.force_closure,
        margin: fc.margin,
        force_closure_status: fc.status.as_str(),
    })
}


/// A file error at `field`.
type FieldError<'a> = dyn Fn(String, String) -> Error + 'a;

/// Contact `i` of the file, checked: finite point, normal and tangent; a frame; μ > 0; μ_t > 0
/// for soft fingers.
fn contact_of(i: usize, c: &ContactSpec, err: &FieldError) -> Result<Contact> {
    let field = |f: &str| format!("contacts[{i}].{f}");
    let all_finite = c
        .point
        .iter()
        .chain(&c.normal)
        .chain(c.tangent.iter().flatten())
        .all(|v| v.is_finite());
    if !all_finite {
        return Err(err(
            field("point"),
            "point, normal and tangent must be finite".into(),
        ));
    }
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
    check_friction("μ", c.mu).map_err(|e| err(field("mu"), e.to_string()))?;
    let soft = matches!(c.model, ContactModel::Sfce | ContactModel::Sfcl);
    let mu_torsion = match (soft, c.mu_torsion) {
        (true, None) => {
            return Err(err(
                field("mu_torsion"),
                format!("{} contacts need mu_torsion (mm)", c.model.as_str()),
            ))
        }
        (true, Some(m)) => {
            check_friction("μ_t", m).map_err(|e| err(field("mu_torsion"), e.to_string()))?;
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
                        ),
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
                        format!("has {} entries, expected c = {c}", row.len()),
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
                        format!("has {} entries, expected one per joint ({n})", v.len()),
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
                    ),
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
            "status": self.solution.status.as_str(),
            "objective": num(self.solution.objective),
            "forces": self.solution.f.clone(),
            "min_cone_margin": num(self.solution.margin),
            "iterations": self.solution.iterations,
            "force_closure": self.force_closure,
            "margin": num(self.margin),
            "force_closure_status": self.force_closure_status,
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
            self.solution.status.as_str(),
            self.solution.iterations
        )
        .unwrap();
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
