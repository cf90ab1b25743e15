//! Stick figures of a hand (palm-plane and side views, mm): the page's hand along a synergy,
//! and the hand's joint conventions (the flat hand and each joint at its limits) that
//! `handsyn hand` draws for datasets/hands/README.md.

use std::fmt::Write;

use crate::hand::{flat_posture, Hand, HandPose};
use crate::report::plots::{Panel, Sticks};

/// The hand at each named posture (rad, hand order), drawn in the palm plane (x, y) and from
/// the side (y, z); limbs of zero length are not drawn, postures with a non-finite angle skipped.
pub fn hand_sticks(hand: &Hand, title: String, postures: Vec<(String, Vec<f64>)>) -> Sticks {
    let mut panels = vec![
        Panel {
            title: "palm plane".into(),
            x_label: "x (mm)".into(),
            y_label: "y (mm)".into(),
            segments: vec![],
        },
        Panel {
            title: "side view".into(),
            x_label: "y (mm)".into(),
            y_label: "z (mm)".into(),
            segments: vec![],
        },
    ];
    for (f, (_, q)) in postures.iter().enumerate() {
        if q.iter().any(|v| !v.is_finite()) {
            continue;
        }
        let pose = HandPose::new(hand, q);
        for l in pose.limbs.iter().filter(|l| l.length() > 0.0) {
            panels[0].segments.push(([l.start.x, l.start.y], [l.end.x, l.end.y], f));
            panels[1].segments.push(([l.start.y, l.start.z], [l.end.y, l.end.z], f));
        }
    }
    Sticks {
        title,
        figures: postures.into_iter().map(|p| p.0).collect(),
        panels,
    }
}

/// The hand's conventions as figures (file stem, figure): `flat`, the flat hand alone; then
/// per joint the flat hand with that joint at its lower and at its upper limit.
pub fn conventions(hand: &Hand) -> Vec<(String, Sticks)> {
    let flat = flat_posture(hand);
    let mut out = vec![(
        "flat".to_string(),
        hand_sticks(hand, format!("{}: the flat hand", hand.name), vec![("flat hand".into(), flat.clone())]),
    )];
    for (i, j) in hand.joints().enumerate() {
        let at = |v: f64| {
            let mut q = flat.clone();
            q[i] = v;
            q
        };
        let [lo, hi] = j.limits;
        out.push((
            j.name.clone(),
            hand_sticks(
                hand,
                format!("{}: {} from the flat hand to its limits", hand.name, j.name),
                vec![
                    ("flat hand".into(), flat.clone()),
                    (format!("{} = {lo} rad", j.name), at(lo)),
                    (format!("{} = {hi} rad", j.name), at(hi)),
                ],
            ),
        ));
    }
    out
}

/// A Markdown table of the hand's joints (limits in rad and degrees, the flat hand's angle,
/// what a positive angle does) with the pictures of [`conventions`] under `images` (a path
/// relative to where the Markdown is read).
pub fn conventions_markdown(hand: &Hand, images: &str) -> String {
    let flat = flat_posture(hand);
    let mut s = String::new();
    let _ = writeln!(s, "# {}: joint conventions\n", hand.name);
    let _ = writeln!(s, "Drawn by `handsyn hand --hand <file>` from the hand file itself; do not edit by hand.\n");
    let _ = writeln!(s, "{}\n", hand.description);
    let _ = writeln!(s, "Palm frame: x toward the little-finger side, y toward the fingers, z out of the back of the hand (the palm faces −z). The flat hand (fingers straight and together in the palm plane, the thumb straight alongside the index) is computed from the geometry: each link turned toward y.\n");
    let _ = writeln!(s, "![the flat hand]({images}/flat.svg)\n");
    let _ = writeln!(s, "| joint | flat hand (rad) | limits (rad) | limits (deg) | a positive angle | picture |");
    let _ = writeln!(s, "|---|---|---|---|---|---|");
    for (j, f) in hand.joints().zip(&flat) {
        let [lo, hi] = j.limits;
        let _ = writeln!(
            s,
            "| {} | {f} | [{lo}, {hi}] | [{:.1}, {:.1}] | {} | [{}]({images}/{}.svg) |",
            j.name,
            lo.to_degrees(),
            hi.to_degrees(),
            if j.positive.is_empty() { "(not described in the hand file)" } else { &j.positive },
            j.name,
            j.name
        );
    }
    s
}

/// Length of a drawn contact normal, mm.
pub const NORMAL_MM: f64 = 15.0;

/// One object's grasp as grasps.parquet holds it: the hand at the object's mean posture, each
/// contact's inward normal from its point ([`NORMAL_MM`] long, into the object), and the
/// object's centre.
pub fn grasp_sticks(hand: &Hand, g: &super::grasps::GraspRecord) -> Sticks {
    let mut s = hand_sticks(
        hand,
        format!("the grasp of {}", g.object),
        vec![("hand at the mean posture".into(), g.posture.clone())],
    );
    let normals = s.figures.len();
    let centre = normals + 1;
    s.figures.push(format!("contact normals ({NORMAL_MM} mm)"));
    s.figures.push("object centre".into());
    let c = g.center;
    for k in &g.contacts {
        let (p, n) = (k.point, k.normal);
        let end = [p[0] + NORMAL_MM * n[0], p[1] + NORMAL_MM * n[1], p[2] + NORMAL_MM * n[2]];
        s.panels[0].segments.push(([p[0], p[1]], [end[0], end[1]], normals));
        s.panels[1].segments.push(([p[1], p[2]], [end[1], end[2]], normals));
    }
    // the centre as a dot: a segment of no length
    s.panels[0].segments.push(([c[0], c[1]], [c[0], c[1]], centre));
    s.panels[1].segments.push(([c[1], c[2]], [c[1], c[2]], centre));
    s
}
