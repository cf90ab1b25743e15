//! Contacts, their models and frames (SPEC §1, §2).

use nalgebra::{Matrix3, Vector3};

/// Contact model (SPEC §2). Components per contact, in its frame C_i:
/// (tangent x, tangent y, normal[, normal moment]).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, serde::Deserialize)]
pub enum ContactModel {
    /// Frictionless point contact: f_n only.
    #[serde(rename = "FPC")]
    Fpc,
    /// Point contact with friction: (f_x, f_y, f_n), ‖(f_x, f_y)‖ ≤ μ f_n.
    #[serde(rename = "PCWF")]
    Pcwf,
    /// Soft finger, elliptic: (f_x, f_y, f_n, m_n), ‖(f_x/μ, f_y/μ, m_n/μ_t)‖ ≤ f_n.
    #[serde(rename = "SFCE")]
    Sfce,
    /// Soft finger, linearized: ‖(f_x, f_y)‖/μ + |m_n|/μ_t ≤ f_n.
    #[serde(rename = "SFCL")]
    Sfcl,
}

impl ContactModel {
    /// Number of force components c_i.
    pub fn dims(self) -> usize {
        match self {
            ContactModel::Fpc => 1,
            ContactModel::Pcwf => 3,
            ContactModel::Sfce | ContactModel::Sfcl => 4,
        }
    }

    pub fn as_str(self) -> &'static str {
        match self {
            ContactModel::Fpc => "FPC",
            ContactModel::Pcwf => "PCWF",
            ContactModel::Sfce => "SFCE",
            ContactModel::Sfcl => "SFCL",
        }
    }

    /// Index of the normal component within a contact's block.
    pub fn normal_index(self) -> usize {
        match self {
            ContactModel::Fpc => 0,
            _ => 2,
        }
    }

    /// The constrained directions, as (is_angular, axis of C_i) per component.
    pub(crate) fn components(self) -> &'static [(bool, usize)] {
        match self {
            ContactModel::Fpc => &[(false, 2)],
            ContactModel::Pcwf => &[(false, 0), (false, 1), (false, 2)],
            ContactModel::Sfce | ContactModel::Sfcl => {
                &[(false, 0), (false, 1), (false, 2), (true, 2)]
            }
        }
    }
}

/// A contact: point and frame in the palm frame, model and friction.
#[derive(Debug, Clone, PartialEq)]
pub struct Contact {
    /// Contact point p_i, mm.
    pub point: Vector3<f64>,
    /// Frame rotation R_i: columns are C_i's x, y (tangents) and z (inward normal).
    pub frame: Matrix3<f64>,
    pub model: ContactModel,
    /// Friction coefficient μ (dimensionless).
    pub mu: f64,
    /// Torsional friction coefficient μ_t, mm (soft fingers only).
    pub mu_torsion: f64,
}

/// Contact frame for an inward normal `normal`, with the deterministic tangent rule: x is the
/// palm-frame axis least aligned with the normal (smallest |e_k · z|, the first on ties),
/// projected onto the tangent plane and normalised; y = z × x. `None` for a zero normal.
pub fn contact_frame(normal: &Vector3<f64>) -> Option<Matrix3<f64>> {
    let n = normal.norm();
    if !(n > 0.0 && n.is_finite()) {
        return None;
    }
    let z = normal / n;
    let mut k = 0;
    for i in 1..3 {
        if z[i].abs() < z[k].abs() {
            k = i;
        }
    }
    let e = Vector3::ith(k, 1.0);
    frame_with_tangent(&z, &e)
}

/// Contact frame with z along `normal` and x along `tangent` projected onto the tangent plane;
/// `None` when the normal is zero or the tangent (nearly) parallel to it.
pub fn frame_with_tangent(normal: &Vector3<f64>, tangent: &Vector3<f64>) -> Option<Matrix3<f64>> {
    let n = normal.norm();
    if !(n > 0.0 && n.is_finite()) {
        return None;
    }
    let z = normal / n;
    let xt = tangent - z * tangent.dot(&z);
    let xn = xt.norm();
    if !(xn > 1e-9 * tangent.norm().max(f64::MIN_POSITIVE)) {
        return None;
    }
    let x = xt / xn;
    let y = z.cross(&x);
    Some(Matrix3::from_columns(&[x, y, z]))
}
