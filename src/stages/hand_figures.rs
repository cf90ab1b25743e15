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
        undotted: Vec::new(),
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
/// contact's inward normal from its point ([`NORMAL_MM`] long, into the object), the object's
/// centre and, given an optimum of forces.parquet, each contact's force on the object as an
/// arrow from its point, `mm_per_n` mm per N.
pub fn grasp_sticks(
    hand: &Hand,
    g: &super::grasps::GraspRecord,
    forces: Option<(&super::forces::FullSetOptimum, f64)>,
) -> Sticks {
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
    if let Some((opt, mm_per_n)) = forces {
        let arrows = s.figures.len();
        s.undotted.push(arrows);
        s.figures.push(format!("optimal contact forces, {} ({} mm per N)", opt.cost.symbol(), fmt_scale(mm_per_n)));
        for (k, f) in g.contacts.iter().zip(&opt.contacts) {
            let Some(f) = f.force else { continue };
            let p = k.point;
            let end: [f64; 3] = std::array::from_fn(|a| p[a] + mm_per_n * f[a]);
            for (panel, (u, v)) in s.panels.iter_mut().zip([(0, 1), (1, 2)]) {
                arrow(&mut panel.segments, [p[u], p[v]], [end[u], end[v]], arrows);
            }
        }
    }
    s
}

/// A scale without trailing zeros (20, 2.5, 0.5).
fn fmt_scale(v: f64) -> String {
    let s = format!("{v:.3}");
    s.trim_end_matches('0').trim_end_matches('.').to_string()
}

/// The scale (mm per N, 1, 2 or 5 times a power of ten) that draws the largest of `forces`
/// (N) at most [`ARROW_MM`] long; None when there is no force to draw.
pub fn arrow_scale(forces: impl IntoIterator<Item = [f64; 3]>) -> Option<f64> {
    let largest = forces
        .into_iter()
        .map(|f| (f[0] * f[0] + f[1] * f[1] + f[2] * f[2]).sqrt())
        .fold(0.0, f64::max);
    if !(largest > 0.0 && largest.is_finite()) {
        return None;
    }
    let raw = ARROW_MM / largest;
    let decade = 10f64.powf(raw.log10().floor());
    [5.0, 2.0, 1.0].into_iter().map(|m| m * decade).find(|&v| v <= raw)
}

/// Length of the largest drawn contact force, at most, mm.
pub const ARROW_MM: f64 = 25.0;

/// A shaft from `a` to `b` and, when it is long enough to see, a head of two strokes at ±25°.
fn arrow(segments: &mut Vec<([f64; 2], [f64; 2], usize)>, a: [f64; 2], b: [f64; 2], figure: usize) {
    segments.push((a, b, figure));
    let (dx, dy) = (b[0] - a[0], b[1] - a[1]);
    let len = (dx * dx + dy * dy).sqrt();
    if len < 1.0 {
        return;
    }
    let head = (0.3 * len).min(4.0);
    let (ux, uy) = (dx / len, dy / len);
    for t in [25f64.to_radians(), -25f64.to_radians()] {
        let (c, s) = (t.cos(), t.sin());
        let back = [-(ux * c - uy * s), -(ux * s + uy * c)];
        segments.push((b, [b[0] + head * back[0], b[1] + head * back[1]], figure));
    }
}
