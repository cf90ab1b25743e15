//! Contacts and their frames (SPEC §1, §2); the contact models themselves are the conic core's
//! ([`crate::force::ContactModel`]), re-exported here.

use nalgebra::{Matrix3, Vector3};

pub use crate::force::ContactModel;
use crate::force::ContactCone;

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

/// The force and the moment about its point (palm frame; N, N·mm) that a contact's block of
/// the contact force vector exerts on the object: `f_i` in C_i, one value per component of its
/// model in [`ContactModel::components`] order (tangent x, tangent y, normal[, normal moment]).
pub fn contact_wrench(contact: &Contact, f_i: &[f64]) -> (Vector3<f64>, Vector3<f64>) {
    let (mut force, mut moment) = (Vector3::zeros(), Vector3::zeros());
    for (&(angular, axis), v) in contact.model.components().iter().zip(f_i) {
        let d = contact.frame.column(axis) * *v;
        if angular {
            moment += d;
        } else {
            force += d;
        }
    }
    (force, moment)
}

impl From<&Contact> for ContactCone {
    /// The friction cone of the contact: its model and coefficients.
    fn from(c: &Contact) -> Self {
        ContactCone {
            model: c.model,
            mu: c.mu,
            mu_torsion: c.mu_torsion,
        }
    }
}
