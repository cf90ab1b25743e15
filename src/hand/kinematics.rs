//! Forward kinematics and geometric Jacobians of a [`Hand`] (SPEC §3, §7).
//!
//! [`Hand`] is the model (immutable, shared); [`HandPose`] is the per-posture data computed from
//! it, in the palm frame, mm and rad.

use nalgebra::{Matrix3, Vector3};

use super::model::{Finger, Hand};

/// Rotation about z by `q` (rad).
fn rot_z(q: f64) -> Matrix3<f64> {
    let (s, c) = q.sin_cos();
    Matrix3::new(c, -s, 0.0, s, c, 0.0, 0.0, 0.0, 1.0)
}

/// Rotation about x by `a` (rad).
fn rot_x(a: f64) -> Matrix3<f64> {
    let (s, c) = a.sin_cos();
    Matrix3::new(1.0, 0.0, 0.0, 0.0, c, -s, 0.0, s, c)
}

/// A finger's base rotation in the palm frame (the hand file gives its rows).
fn base_rotation(finger: &Finger) -> Matrix3<f64> {
    let b = finger.base_rotation;
    Matrix3::new(b[0][0], b[0][1], b[0][2], b[1][0], b[1][1], b[1][2], b[2][0], b[2][1], b[2][2])
}

/// One limb at a posture: the segment from the frame origin of its joint to the next origin.
#[derive(Debug, Clone, PartialEq)]
pub struct LimbPose {
    /// Limb name (e.g. `index.distal`).
    pub name: String,
    /// Finger index in the hand.
    pub finger: usize,
    /// Index (hand joint order) of the joint that turns this limb.
    pub joint: usize,
    /// Segment start and end in the palm frame, mm.
    pub start: Vector3<f64>,
    pub end: Vector3<f64>,
}

impl LimbPose {
    /// Segment length, mm.
    pub fn length(&self) -> f64 {
        (self.end - self.start).norm()
    }

    /// Point of the segment nearest to `p`, mm.
    pub fn nearest_point(&self, p: &Vector3<f64>) -> Vector3<f64> {
        let d = self.end - self.start;
        let l2 = d.norm_squared();
        if l2 == 0.0 {
            return self.start;
        }
        let s = ((p - self.start).dot(&d) / l2).clamp(0.0, 1.0);
        self.start + d * s
    }
}

/// Joint axes and limbs of a hand at one posture, palm frame.
#[derive(Debug, Clone, PartialEq)]
pub struct HandPose {
    /// Per joint (hand order): the axis z_l (unit) the joint turns about, and a point o_l on it, mm.
    pub axis: Vec<Vector3<f64>>,
    pub origin: Vec<Vector3<f64>>,
    /// Per joint: the index of the first joint of its finger (joints of a finger are contiguous).
    pub finger_start: Vec<usize>,
    /// Limbs in hand joint order (limb l follows joint l).
    pub limbs: Vec<LimbPose>,
}

impl HandPose {
    /// Forward kinematics at posture `q` (rad, hand joint order).
    ///
    /// Each finger's chain is `T_base · A_1(q_1) · A_2(q_2) ⋯`, with
    /// `A_i = Rz(q_i) · Tz(d_i) · Tx(a_i) · Rx(α_i)`; joint i turns about the z axis of the
    /// frame before A_i.
    pub fn new(hand: &Hand, q: &[f64]) -> HandPose {
        let n = hand.n_joints();
        assert_eq!(
            q.len(),
            n,
            "posture has {} angles, the hand {} joints",
            q.len(),
            n
        );
        let mut axis = Vec::with_capacity(n);
        let mut origin = Vec::with_capacity(n);
        let mut finger_start = Vec::with_capacity(n);
        let mut limbs = Vec::with_capacity(n);
        let mut l = 0;
        for (fi, finger) in hand.finger.iter().enumerate() {
            let mut r = base_rotation(finger);
            let t = finger.base_translation;
            let mut o = Vector3::new(t[0], t[1], t[2]);
            let first = l;
            for j in &finger.joint {
                axis.push(r.column(2).into_owned());
                origin.push(o);
                finger_start.push(first);
                let rz = r * rot_z(q[l]);
                let next_o = o + rz * Vector3::new(j.a, 0.0, j.d);
                limbs.push(LimbPose {
                    name: j.limb.clone(),
                    finger: fi,
                    joint: l,
                    start: o,
                    end: next_o,
                });
                r = rz * rot_x(j.alpha);
                o = next_o;
                l += 1;
            }
        }
        HandPose {
            axis,
            origin,
            finger_start,
            limbs,
        }
    }

    /// Index of a limb by name.
    pub fn limb_index(&self, name: &str) -> Option<usize> {
        self.limbs.iter().position(|l| l.name == name)
    }

    /// Geometric Jacobian (6 × n, columns = joints) of the point `p` (mm, palm frame) carried by
    /// limb `limb`: column l is `[z_l × (p − o_l); z_l]` (mm/rad; 1) for the joints of the limb's
    /// finger up to and including the limb's own joint, zero elsewhere. Rows: linear x, y, z,
    /// angular x, y, z.
    pub fn point_jacobian(&self, limb: usize, p: &Vector3<f64>) -> Vec<[f64; 6]> {
        let n = self.axis.len();
        let mut cols = vec![[0.0; 6]; n];
        for l in self.finger_start[limb]..=limb {
            let z = self.axis[l];
            let v = z.cross(&(p - self.origin[l]));
            cols[l] = [v.x, v.y, v.z, z.x, z.y, z.z];
        }
        cols
    }

    /// Index of each finger's last limb (the one whose distal end is the fingertip), in
    /// limb order.
    pub fn fingertip_limbs(&self) -> Vec<usize> {
        (0..self.limbs.len())
            .filter(|&i| {
                self.limbs
                    .get(i + 1)
                    .is_none_or(|next| next.finger != self.limbs[i].finger)
            })
            .collect()
    }

    /// Distal end of each finger's last limb (the fingertips), mm.
    pub fn fingertips(&self) -> Vec<Vector3<f64>> {
        self.fingertip_limbs()
            .into_iter()
            .map(|i| self.limbs[i].end)
            .collect()
    }
}

/// The flat hand, computed from the hand's geometry: the posture at which every link points
/// along the palm's distal axis y (fingers straight, together and in the palm plane; the thumb
/// straight alongside the index), rad, hand joint order. The zero of most gloves.
///
/// Joint by joint from the base, q is the angle about the joint's axis z that turns the link's
/// direction x closest to y: `q = atan2((z × x)·y, x·y)`; 0 when the axis is along y (turning
/// it does not change the link's direction).
pub fn flat_posture(hand: &Hand) -> Vec<f64> {
    let distal = Vector3::new(0.0, 1.0, 0.0);
    let mut q = Vec::with_capacity(hand.n_joints());
    for finger in &hand.finger {
        let mut r = base_rotation(finger);
        for j in &finger.joint {
            let (x, z) = (r.column(0).into_owned(), r.column(2).into_owned());
            let (c, s) = (x.dot(&distal), z.cross(&x).dot(&distal));
            let qi = if c.hypot(s) < 1e-12 { 0.0 } else { s.atan2(c) };
            // −0.0 and rounding noise of an exact zero read as 0
            let qi = if qi.abs() < 1e-15 { 0.0 } else { qi };
            q.push(qi);
            r = r * rot_z(qi) * rot_x(j.alpha);
        }
    }
    q
}
