//! Glove profiles: how a glove's sensor columns map onto the hand model's joints (each joint
//! a sum of factor × column plus an offset, in the profile's angle unit; the offset includes
//! the flat hand's angle when the glove's zero is the flat hand), the profile's limits per
//! joint and what a sample beyond them does (error or warning).

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

use serde::Deserialize;

use crate::error::{Error, Result};
use crate::paths::read_toml;
use crate::hand::Hand;
use crate::quantity::{ANGLE, COEFFICIENT};

/// Unit of recorded angles.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum AngleUnit {
    Deg,
    Rad,
}

impl AngleUnit {
    /// Factor that converts a value in `self` to rad.
    pub fn to_rad(self) -> f64 {
        match self {
            AngleUnit::Deg => std::f64::consts::PI / 180.0,
            AngleUnit::Rad => 1.0,
        }
    }

    pub fn as_str(self) -> &'static str {
        match self {
            AngleUnit::Deg => "deg",
            AngleUnit::Rad => "rad",
        }
    }
}

/// What ingest does with a mapped angle outside its joint's limits.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Deserialize, Default)]
#[serde(rename_all = "lowercase")]
pub enum OnLimit {
    /// Stop with an error naming file, line, joint and value.
    #[default]
    Error,
    /// Keep the value and report a warning (counted per joint, first occurrence named).
    Warn,
}

/// Which posture the glove reads as all zeros.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Deserialize, Default)]
#[serde(rename_all = "kebab-case")]
pub enum GloveZero {
    /// The hand model's D-H zero (q = 0): offsets are the profile's own.
    #[default]
    Model,
    /// The flat hand (`hand::flat_posture`: fingers straight and together in the palm plane,
    /// the thumb alongside the index), as most gloves are calibrated: each joint's offset is
    /// the flat hand's angle (in the profile's units) plus the profile's own `offset`.
    FlatHand,
}

impl GloveZero {
    pub fn as_str(self) -> &'static str {
        match self {
            GloveZero::Model => "model",
            GloveZero::FlatHand => "flat-hand",
        }
    }
}

/// One term of a joint's linear combination: `factor × column`.
#[derive(Debug, Clone, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Term {
    pub column: String,
    #[serde(default = "one")]
    pub factor: f64,
}

fn one() -> f64 {
    1.0
}

/// How one model joint is computed from recorded columns:
/// `q = offset + Σ factor_k × column_k`, in the profile's units; then converted to rad.
#[derive(Debug, Clone, PartialEq)]
pub struct JointMap {
    pub terms: Vec<Term>,
    pub offset: f64,
    /// Accepted range `[lo, hi]` of the mapped angle, in the profile's units: the hand's
    /// limits, or the profile's own where it narrows them.
    pub limits: [f64; 2],
}

/// A joint's entry as the profile file has it: `limits` optional (the hand's by default).
#[derive(Debug, Clone, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
struct JointMapFile {
    terms: Vec<Term>,
    #[serde(default)]
    offset: f64,
    limits: Option<[f64; 2]>,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct ProfileFile {
    name: String,
    #[serde(default)]
    description: String,
    units: AngleUnit,
    #[serde(default)]
    on_limit: OnLimit,
    #[serde(default)]
    zero: GloveZero,
    /// Why the recordings may leave the hand's limits on some joints (a known calibration
    /// issue), said on the page beside every grasp outside them.
    #[serde(default)]
    limits_note: String,
    /// The glove's channels in its standard order: the names of a MAT-file's sample columns.
    sensors: Option<Vec<String>>,
    joint: BTreeMap<String, JointMapFile>,
}

/// A glove profile: maps recorded columns to the hand's joints, checked against that hand.
#[derive(Debug, Clone, PartialEq)]
pub struct Profile {
    pub path: PathBuf,
    pub name: String,
    pub description: String,
    /// Unit of the glove's columns and of this profile's offsets and limits.
    pub units: AngleUnit,
    pub on_limit: OnLimit,
    /// The posture the glove reads as zeros (its offsets already include it).
    pub zero: GloveZero,
    /// Why recordings may leave the hand's limits, in words ("" when the profile says nothing).
    pub limits_note: String,
    /// The glove's channels in order (`sensors`), naming the columns of a MAT-file's sample
    /// matrix; every term's column is one of them.
    pub sensors: Option<Vec<String>>,
    /// One map per hand joint, in the hand's joint order.
    pub joints: Vec<JointMap>,
}

impl Profile {
    /// Loads a profile and checks it maps every joint of `hand` and no other.
    pub fn load(path: &Path, hand: &Hand) -> Result<Profile> {
        let file: ProfileFile = read_toml(path)?;
        if let Some(sensors) = &file.sensors {
            for (i, s) in sensors.iter().enumerate() {
                if s.is_empty() || sensors[..i].contains(s) {
                    return Err(Error::config(path, format!("sensors[{i}]"), format!("`{s}` is empty or listed twice")));
                }
            }
            for (name, map) in &file.joint {
                for (k, t) in map.terms.iter().enumerate() {
                    if !sensors.contains(&t.column) {
                        return Err(Error::config(path, format!("joint.{name}.terms[{k}].column"), format!(
                            "`{}` is not among the profile's sensors ({})", t.column, sensors.join(" ")
                        )));
                    }
                }
            }
        }
        for (name, map) in &file.joint {
            if hand.joint_index(name).is_none() {
                return Err(Error::config(
                    path,
                    format!("joint.{name}"),
                    format!(
                        "the hand `{}` has no joint `{name}` (its joints: {})",
                        hand.name,
                        hand.joint_names().join(" ")
                    ),
                ));
            }
            if map.terms.is_empty() {
                return Err(Error::config(
                    path,
                    format!("joint.{name}.terms"),
                    "needs at least one term",
                ));
            }
            for (k, t) in map.terms.iter().enumerate() {
                COEFFICIENT.check(t.factor).map_err(|e| {
                    Error::config(path, format!("joint.{name}.terms[{k}].factor"), e)
                })?;
            }
            // offsets and limits are in the profile's unit; their range is the angle's, in rad
            let angle = |field: String, v: f64| {
                ANGLE
                    .check(v * file.units.to_rad())
                    .map_err(|e| Error::config(path, field, format!("{v} {}: {e}", file.units.as_str())))
            };
            if let Some([lo, hi]) = map.limits {
                angle(format!("joint.{name}.limits[0]"), lo)?;
                angle(format!("joint.{name}.limits[1]"), hi)?;
                if !(lo < hi) {
                    return Err(Error::config(
                        path,
                        format!("joint.{name}.limits"),
                        format!("needs lo < hi, got [{lo}, {hi}]"),
                    ));
                }
            }
            angle(format!("joint.{name}.offset"), map.offset)?;
        }
        let zero = match file.zero {
            GloveZero::Model => vec![0.0; hand.n_joints()],
            GloveZero::FlatHand => crate::hand::flat_posture(hand),
        };
        let mut joints = Vec::with_capacity(hand.n_joints());
        for (j, z) in hand.joints().zip(&zero) {
            match file.joint.get(&j.name) {
                Some(m) => joints.push(JointMap {
                    terms: m.terms.clone(),
                    offset: m.offset + z / file.units.to_rad(),
                    limits: narrowed(path, &j.name, m.limits, j.limits, file.units)?,
                }),
                None => {
                    return Err(Error::config(
                        path,
                        format!("joint.{}", j.name),
                        format!(
                            "the hand `{}` has joint `{}` but the profile does not map it",
                            hand.name, j.name
                        ),
                    ))
                }
            }
        }
        Ok(Profile {
            path: path.to_path_buf(),
            name: file.name,
            description: file.description,
            units: file.units,
            on_limit: file.on_limit,
            zero: file.zero,
            limits_note: file.limits_note,
            sensors: file.sensors,
            joints,
        })
    }
}

/// A joint's limits in the profile's units: the hand's `[lo, hi]` (rad) converted, or the
/// profile's own, which may narrow the hand's but not reach beyond them (one set of limits:
/// a sample the hand cannot take is never accepted by its profile).
fn narrowed(path: &Path, joint: &str, own: Option<[f64; 2]>, hand: [f64; 2], units: AngleUnit) -> Result<[f64; 2]> {
    let to_rad = units.to_rad();
    let [lo, hi] = hand;
    let Some([plo, phi]) = own else { return Ok([lo / to_rad, hi / to_rad]) };
    // rounding of a converted limit (a hand's rad as the profile's deg) is not a widening
    let slack = 1e-9 * (hi - lo);
    if plo * to_rad < lo - slack || phi * to_rad > hi + slack {
        return Err(Error::config(
            path,
            format!("joint.{joint}.limits"),
            format!(
                "[{plo}, {phi}] {u} reach beyond the hand's limits [{lo}, {hi}] rad = [{:.6}, {:.6}] {u}: a profile may narrow the hand's limits, not widen them (leave `limits` out to use the hand's)",
                lo / to_rad,
                hi / to_rad,
                u = units.as_str()
            ),
        ));
    }
    Ok([plo, phi])
}
