//! Grasp layouts: which limbs touch the object, where its centre is, which contact model
//! (SPEC §8). Read from a dataset's `objects.toml`, or the documented automatic rules.
//!
//! Contact point = the point of the limb segment nearest to the centre G; inward normal = unit
//! vector from that point toward G; tangents by [`contact_frame`].

use nalgebra::Vector3;
use serde::Deserialize;

use super::contact::{contact_frame, Contact, ContactModel};
use crate::hand::HandPose;

/// Where the object's centre G is.
#[derive(Debug, Clone, PartialEq, Deserialize)]
#[serde(untagged)]
pub enum CenterRule {
    /// Given, mm, palm frame.
    At([f64; 3]),
    /// `"contact-ends"`: mean of the distal end points of the contact limbs (for fingertip
    /// contacts, the centroid of the fingertips); `"fingertips"`: mean of every finger's tip.
    Rule(CenterKind),
}

#[derive(Debug, Clone, Copy, PartialEq, Eq, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum CenterKind {
    ContactEnds,
    Fingertips,
}

/// Which limbs are in contact.
#[derive(Debug, Clone, PartialEq, Deserialize)]
#[serde(untagged)]
pub enum ContactRule {
    /// Limbs by name, e.g. `["thumb.distal", "index.distal"]`.
    Limbs(Vec<String>),
    /// `"fingertips"`: each finger's last limb; `"all"`: every limb of non-zero length.
    Rule(ContactKind),
    /// `{ within_mm = D }`: every limb of non-zero length whose nearest point to G is within D mm.
    Within { within_mm: f64 },
}

#[derive(Debug, Clone, Copy, PartialEq, Eq, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum ContactKind {
    Fingertips,
    All,
}

/// Default friction coefficient μ (Gabiccini & Bicchi, Table III).
pub const DEFAULT_MU: f64 = 1.5;
/// Default torsional friction μ_t, mm (soft fingers).
pub const DEFAULT_MU_TORSION: f64 = 1.0;

/// A resolved layout for one object.
#[derive(Debug, Clone, PartialEq)]
pub struct Layout {
    pub center: CenterRule,
    pub contacts: ContactRule,
    pub model: ContactModel,
    pub mu: f64,
    pub mu_torsion: f64,
}

impl Default for Layout {
    /// The automatic rules: centre = mean of the fingertips; contacts = the fingertips; PCWF,
    /// μ = 1.5.
    fn default() -> Self {
        Layout {
            center: CenterRule::Rule(CenterKind::Fingertips),
            contacts: ContactRule::Rule(ContactKind::Fingertips),
            model: ContactModel::Pcwf,
            mu: DEFAULT_MU,
            mu_torsion: DEFAULT_MU_TORSION,
        }
    }
}

/// Why a layout cannot be placed: the layout field at fault and what is wrong.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[error("{field}: {message}")]
pub struct LayoutError {
    /// `center`, `contacts`, `contacts[k]` or `contacts.within_mm`.
    pub field: String,
    pub message: String,
}

fn lerr(field: impl Into<String>, message: impl Into<String>) -> LayoutError {
    LayoutError {
        field: field.into(),
        message: message.into(),
    }
}

/// Contacts placed on a posed hand: centre, contacts and the limb of each.
#[derive(Debug, Clone, PartialEq)]
pub struct PlacedGrasp {
    pub center: Vector3<f64>,
    pub contacts: Vec<Contact>,
    /// Limb index (hand joint order) of each contact.
    pub limbs: Vec<usize>,
}

/// Shortest distance (mm) under which a centre counts as lying on a limb, or two contacts as
/// one point.
pub const COINCIDENT_MM: f64 = 1e-6;

/// Places `layout` on `pose`.
pub fn place(layout: &Layout, pose: &HandPose) -> Result<PlacedGrasp, LayoutError> {
    let nonzero = |i: &usize| pose.limbs[*i].length() > 0.0;
    let tips = pose.fingertip_limbs();
    // limbs that do not depend on the centre
    let fixed_limbs = match &layout.contacts {
        ContactRule::Limbs(names) => Some(named_limbs(pose, names)?),
        ContactRule::Rule(ContactKind::Fingertips) => Some(tips.clone()),
        ContactRule::Rule(ContactKind::All) => {
            Some((0..pose.limbs.len()).filter(nonzero).collect())
        }
        ContactRule::Within { .. } => None,
    };
    let mean = |pts: &mut dyn Iterator<Item = Vector3<f64>>| {
        let (s, k) = pts.fold((Vector3::zeros(), 0usize), |(s, k), p| (s + p, k + 1));
        s / k as f64
    };
    let center = match &layout.center {
        CenterRule::At(c) => Vector3::new(c[0], c[1], c[2]),
        CenterRule::Rule(CenterKind::Fingertips) => {
            mean(&mut tips.iter().map(|&i| pose.limbs[i].end))
        }
        CenterRule::Rule(CenterKind::ContactEnds) => match &fixed_limbs {
            Some(l) => mean(&mut l.iter().map(|&i| pose.limbs[i].end)),
            None => {
                return Err(lerr(
                    "center",
                    "\"contact-ends\" needs the contacts named, not found by distance",
                ))
            }
        },
    };
    let limbs = match (fixed_limbs, &layout.contacts) {
        (Some(l), _) => l,
        (None, &ContactRule::Within { within_mm }) => {
            let l: Vec<usize> = (0..pose.limbs.len())
                .filter(nonzero)
                .filter(|&i| (pose.limbs[i].nearest_point(&center) - center).norm() <= within_mm)
                .collect();
            if l.is_empty() {
                return Err(lerr(
                    "contacts.within_mm",
                    format!("no limb within {within_mm} mm of the centre"),
                ));
            }
            l
        }
        (None, _) => return Err(lerr("contacts", "no contact rule")),
    };
    let contacts = contacts_on(layout, pose, &limbs, &center)?;
    Ok(PlacedGrasp {
        center,
        contacts,
        limbs,
    })
}

/// The limbs named in a layout, each in the hand, of non-zero length and listed once.
fn named_limbs(pose: &HandPose, names: &[String]) -> Result<Vec<usize>, LayoutError> {
    let nonzero = |i: &usize| pose.limbs[*i].length() > 0.0;
    let mut out = Vec::new();
    for (k, name) in names.iter().enumerate() {
        let Some(i) = pose.limb_index(name) else {
            let all: Vec<&str> = pose.limbs.iter().map(|l| l.name.as_str()).collect();
            return Err(lerr(
                format!("contacts[{k}]"),
                format!(
                    "no limb `{name}` in the hand (its limbs: {})",
                    all.join(" ")
                ),
            ));
        };
        if !nonzero(&i) {
            return Err(lerr(
                format!("contacts[{k}]"),
                format!("limb `{name}` has zero length and carries no contact"),
            ));
        }
        if out.contains(&i) {
            return Err(lerr(
                format!("contacts[{k}]"),
                format!("limb `{name}` is listed twice"),
            ));
        }
        out.push(i);
    }
    if out.is_empty() {
        return Err(lerr("contacts", "no contacts"));
    }
    Ok(out)
}

/// One contact per limb, at the limb's point nearest the centre, its normal toward the centre;
/// a centre on a limb, or two limbs touching at one point, is an error.
fn contacts_on(
    layout: &Layout,
    pose: &HandPose,
    limbs: &[usize],
    center: &Vector3<f64>,
) -> Result<Vec<Contact>, LayoutError> {
    let center = *center;
    let mut contacts: Vec<Contact> = Vec::with_capacity(limbs.len());
    for &i in limbs {
        let limb = &pose.limbs[i];
        let p = limb.nearest_point(&center);
        let to_center = center - p;
        if to_center.norm() < COINCIDENT_MM {
            return Err(lerr(
                "center",
                format!(
                    "the centre lies on limb `{}`: the inward normal is undefined",
                    limb.name
                ),
            ));
        }
        if let Some((k, _)) = contacts
            .iter()
            .enumerate()
            .find(|(_, c)| (c.point - p).norm() < COINCIDENT_MM)
        {
            return Err(lerr(
                "contacts",
                format!(
                    "limbs `{}` and `{}` touch the object at one point",
                    pose.limbs[limbs[k]].name, limb.name
                ),
            ));
        }
        let Some(frame) = contact_frame(&to_center) else {
            return Err(lerr(
                "center",
                format!(
                    "no inward normal at limb `{}` (the centre or the limb is not finite)",
                    limb.name
                ),
            ));
        };
        contacts.push(Contact {
            point: p,
            frame,
            model: layout.model,
            mu: layout.mu,
            mu_torsion: layout.mu_torsion,
        });
    }
    Ok(contacts)
}
