//! The hand model as data (SPEC §7): fingers of revolute joints, each a standard D-H row
//! (lengths in mm, angles in rad) with its limits, the base transform of each finger and the
//! limbs that can carry contacts; loaded from a hand file and checked.

use std::collections::HashSet;
use std::path::Path;

use serde::Deserialize;

use crate::error::{Error, Result};
use crate::paths::read_toml;
use crate::quantity::{Quantity, ANGLE, LENGTH};

/// One revolute joint with its standard D-H row `A = Rz(q) Tz(d) Tx(a) Rx(alpha)` (SPEC §7).
#[derive(Debug, Clone, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct DhJoint {
    /// Joint name, unique in the hand (e.g. `IM`).
    pub name: String,
    /// Link length a, mm.
    #[serde(default)]
    pub a: f64,
    /// Link twist alpha, rad.
    #[serde(default)]
    pub alpha: f64,
    /// Link offset d, mm.
    #[serde(default)]
    pub d: f64,
    /// Anatomical range `[lo, hi]`, rad.
    pub limits: [f64; 2],
    /// Name of the limb that follows this joint (e.g. `index.proximal`).
    pub limb: String,
    /// What a positive angle does, in anatomical words (e.g. "flexion of the index MCP: the
    /// proximal phalanx toward the palm"); shown wherever the hand's conventions are.
    #[serde(default)]
    pub positive: String,
}

/// A finger: its base transform in the palm frame and its chain of joints.
#[derive(Debug, Clone, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Finger {
    pub name: String,
    /// Base origin in the palm frame, mm.
    pub base_translation: [f64; 3],
    /// Base rotation in the palm frame, rows of a 3×3 matrix.
    pub base_rotation: [[f64; 3]; 3],
    /// Joints in chain order, base to tip.
    pub joint: Vec<DhJoint>,
}

/// A hand model: fingers with their joints. Joint order = fingers in file order, each finger's
/// joints base to tip; this is the order of every joint-space vector in handsyn.
#[derive(Debug, Clone, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Hand {
    pub name: String,
    #[serde(default)]
    pub description: String,
    pub finger: Vec<Finger>,
}

/// An entry of a rotation matrix: finite and, for a rotation, within [−1, 1] up to rounding.
const ROTATION_ENTRY: Quantity = Quantity {
    what: "a rotation-matrix entry",
    unit: "",
    lo: -1.0 - 1e-9,
    hi: 1.0 + 1e-9,
};

impl Hand {
    /// Loads and validates a hand file.
    pub fn load(path: &Path) -> Result<Hand> {
        let hand: Hand = read_toml(path)?;
        hand.validate(path)?;
        Ok(hand)
    }

    fn validate(&self, path: &Path) -> Result<()> {
        if self.finger.is_empty() {
            return Err(Error::config(
                path,
                "finger",
                "a hand needs at least one finger",
            ));
        }
        let mut names = HashSet::new();
        let mut limbs = HashSet::new();
        let check = |field: String, q: Quantity, v: f64| {
            q.check(v).map(|_| ()).map_err(|e| Error::config(path, field, e))
        };
        for (fi, finger) in self.finger.iter().enumerate() {
            let r = finger.base_rotation;
            for (i, row) in r.iter().enumerate() {
                for (k, &v) in row.iter().enumerate() {
                    // a NaN would pass the rotation test below (every comparison false)
                    check(format!("finger[{fi}].base_rotation[{i}][{k}]"), ROTATION_ENTRY, v)?;
                }
            }
            for (i, &v) in finger.base_translation.iter().enumerate() {
                check(format!("finger[{fi}].base_translation[{i}]"), LENGTH, v)?;
            }
            let mut worst = 0.0f64;
            for a in 0..3 {
                for b in 0..3 {
                    let d: f64 = (0..3).map(|k| r[k][a] * r[k][b]).sum::<f64>()
                        - if a == b { 1.0 } else { 0.0 };
                    worst = worst.max(d.abs());
                }
            }
            let det = r[0][0] * (r[1][1] * r[2][2] - r[1][2] * r[2][1])
                - r[0][1] * (r[1][0] * r[2][2] - r[1][2] * r[2][0])
                + r[0][2] * (r[1][0] * r[2][1] - r[1][1] * r[2][0]);
            if worst > 1e-9 || det < 0.0 {
                return Err(Error::config(
                    path,
                    format!("finger[{fi}].base_rotation"),
                    format!("base rotation of `{}` is not a rotation (|RᵀR − I| = {worst:.3e}, det = {det:.6})", finger.name),
                ));
            }
            if finger.joint.is_empty() {
                return Err(Error::config(
                    path,
                    format!("finger[{fi}].joint"),
                    format!("finger `{}` has no joints", finger.name),
                ));
            }
            for (ji, j) in finger.joint.iter().enumerate() {
                let field = format!("finger[{fi}].joint[{ji}]");
                if !names.insert(j.name.as_str()) {
                    return Err(Error::config(
                        path,
                        field + ".name",
                        format!("joint `{}` is named twice", j.name),
                    ));
                }
                if !limbs.insert(j.limb.as_str()) {
                    return Err(Error::config(
                        path,
                        field + ".limb",
                        format!("limb `{}` is named twice", j.limb),
                    ));
                }
                check(format!("{field}.a"), LENGTH, j.a)?;
                check(format!("{field}.d"), LENGTH, j.d)?;
                check(format!("{field}.alpha"), ANGLE, j.alpha)?;
                let [lo, hi] = j.limits;
                check(format!("{field}.limits[0]"), ANGLE, lo)?;
                check(format!("{field}.limits[1]"), ANGLE, hi)?;
                if !(lo < hi) {
                    return Err(Error::config(
                        path,
                        field + ".limits",
                        format!(
                            "limits of `{}` need lo < hi, got [{lo}, {hi}]",
                            j.name
                        ),
                    ));
                }
            }
        }
        Ok(())
    }

    /// Joint names in the hand's joint order.
    pub fn joint_names(&self) -> Vec<&str> {
        self.joints().map(|j| j.name.as_str()).collect()
    }

    /// The joint names, owned (report columns, synergy rows).
    pub fn joint_names_owned(&self) -> Vec<String> {
        self.joints().map(|j| j.name.clone()).collect()
    }

    /// All joints in the hand's joint order.
    pub fn joints(&self) -> impl Iterator<Item = &DhJoint> {
        self.finger.iter().flat_map(|f| f.joint.iter())
    }

    /// Number of joints n (degrees of freedom).
    pub fn n_joints(&self) -> usize {
        self.joints().count()
    }

    /// Index of a joint by name.
    pub fn joint_index(&self, name: &str) -> Option<usize> {
        self.joints().position(|j| j.name == name)
    }
}
