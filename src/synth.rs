//! Generator of `datasets/santello-synthetic/`: a deterministic synthetic stand-in for the
//! glove data of Santello, Flanders & Soechting (1998): 57 everyday objects, 5 mimed static
//! grasps each, on the 15 joints of the paradigmatic hand.
//!
//! It is **synthetic**: no subject wore a glove. Each posture is
//! `q = q̄ + z(size)·d_aperture + (g − ḡ)·d_power + r_object + ε_trial`, clamped to the hand's
//! limits, where
//! - q̄ is SynGrasp's published mean posture of Santello's data (SPEC §7, rounded);
//! - z(size) = ln(size / 30 mm) / ln 5 grows with the object's grasp dimension, and
//!   d_aperture opens the hand (less flexion, wider thumb and spread fingers): the grasp
//!   aperture follows object size;
//! - g ∈ {0, ½, 1} is the grasp kind (precision pinch, intermediate, power wrap) and d_power
//!   flexes the MCPs of all fingers and curls ring and little around the object;
//! - r_object ~ N(0, 0.08² I) is an object's own deviation, ε_trial ~ N(0, 0.04² I) the
//!   trial-to-trial scatter (rad).
//!
//! Random numbers come from SplitMix64 with Box–Muller normals (`crate::random`), so the files are
//! the same on every machine and every version of the dependencies.

use std::fmt::Write as _;

use crate::hand::Hand;

/// Grasp kind of a catalogue object.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum GraspKind {
    /// Pinched with the fingertips.
    Precision,
    /// Between the two: lateral pinches and flat objects held with the whole finger pads.
    Intermediate,
    /// Wrapped by the whole hand.
    Power,
}

impl GraspKind {
    pub fn as_str(self) -> &'static str {
        match self {
            GraspKind::Precision => "precision",
            GraspKind::Intermediate => "intermediate",
            GraspKind::Power => "power",
        }
    }
    /// The grasp-kind coordinate g: 0 precision, ½ intermediate, 1 power.
    pub fn g(self) -> f64 {
        match self {
            GraspKind::Precision => 0.0,
            GraspKind::Intermediate => 0.5,
            GraspKind::Power => 1.0,
        }
    }
}

/// The 57 objects: name, the dimension that sets the grasp aperture (mm), grasp kind.
pub const CATALOGUE: [(&str, f64, GraspKind); 57] = {
    use GraspKind::*;
    [
        ("sewing_needle", 5.0, Precision),
        ("match", 5.0, Precision),
        ("paper_clip", 6.0, Precision),
        ("screw", 6.0, Precision),
        ("key", 8.0, Precision),
        ("coin", 8.0, Precision),
        ("credit_card", 8.0, Precision),
        ("pencil", 8.0, Precision),
        ("pen", 10.0, Precision),
        ("chopsticks", 10.0, Precision),
        ("peanut", 12.0, Precision),
        ("marble", 15.0, Precision),
        ("teacup", 15.0, Precision),
        ("dice", 16.0, Precision),
        ("grape", 18.0, Precision),
        ("cherry", 20.0, Precision),
        ("eraser", 20.0, Precision),
        ("thread_spool", 25.0, Precision),
        ("bottle_cap", 30.0, Precision),
        ("walnut", 30.0, Precision),
        ("strawberry", 30.0, Precision),
        ("golf_ball", 43.0, Precision),
        ("egg", 45.0, Precision),
        ("light_bulb", 60.0, Precision),
        ("jar_lid", 70.0, Precision),
        ("compact_disc", 120.0, Precision),
        ("scissors", 25.0, Intermediate),
        ("wallet", 30.0, Intermediate),
        ("paperback_book", 40.0, Intermediate),
        ("remote_control", 50.0, Intermediate),
        ("calculator", 70.0, Intermediate),
        ("toothbrush", 18.0, Power),
        ("wrench", 20.0, Power),
        ("kitchen_knife", 22.0, Power),
        ("screwdriver", 28.0, Power),
        ("broom", 28.0, Power),
        ("hammer", 30.0, Power),
        ("frying_pan", 30.0, Power),
        ("hairbrush", 35.0, Power),
        ("flashlight", 35.0, Power),
        ("banana", 35.0, Power),
        ("stapler", 40.0, Power),
        ("telephone_receiver", 50.0, Power),
        ("clothes_iron", 60.0, Power),
        ("computer_mouse", 60.0, Power),
        ("water_bottle", 65.0, Power),
        ("soda_can", 66.0, Power),
        ("tennis_ball", 67.0, Power),
        ("drinking_glass", 70.0, Power),
        ("baseball", 73.0, Power),
        ("apple", 75.0, Power),
        ("orange", 75.0, Power),
        ("coffee_mug", 80.0, Power),
        ("softball", 97.0, Power),
        ("milk_jug", 100.0, Power),
        ("ashtray", 120.0, Power),
        ("bowl", 140.0, Power),
    ]
};

/// Trials per object.
pub const TRIALS: usize = 5;

/// Joint order of the vectors below: the paradigmatic hand's.
pub const JOINTS: [&str; 15] = [
    "TR", "TA", "TM", "TI", "IA", "IM", "IP", "MM", "MP", "RA", "RM", "RP", "LA", "LM", "LP",
];

/// q̄, rad: SynGrasp's mean of Santello's data (SPEC §7), 3 decimals.
pub const MEAN: [f64; 15] = [
    -0.983, 1.760, -0.430, 0.092, 0.453, 0.467, 1.060, 0.495, 1.060, -0.223, 0.591, 1.268, -0.528,
    0.839, 1.151,
];
/// d_aperture, rad per unit z: a larger object opens the hand.
pub const D_APERTURE: [f64; 15] = [
    -0.20, -0.25, -0.20, -0.25, 0.15, -0.35, -0.45, -0.35, -0.45, -0.10, -0.30, -0.40, -0.15,
    -0.30, -0.35,
];
/// d_power, rad per unit g: a power wrap flexes the MCPs and curls ring and little.
pub const D_POWER: [f64; 15] = [
    0.30, -0.20, 0.25, -0.20, -0.15, 0.25, -0.10, 0.30, 0.00, 0.10, 0.35, 0.10, 0.20, 0.40, 0.15,
];
/// SD of an object's own offset from the model, per joint, rad (drawn once per object).
pub const SIGMA_OBJECT: f64 = 0.08;
/// SD of a trial's scatter around its object, per joint, rad.
pub const SIGMA_TRIAL: f64 = 0.04;

pub use crate::random::SplitMix64;

/// Aperture coordinate z of an object size (mm).
pub fn aperture(size_mm: f64) -> f64 {
    (size_mm / 30.0).ln() / 5f64.ln()
}

/// The generated dataset: `(object, trial, posture)` rows in catalogue order, rad.
pub fn postures(hand: &Hand, seed: u64) -> Vec<(&'static str, usize, [f64; 15])> {
    let limits: Vec<[f64; 2]> = JOINTS
        .iter()
        .map(|j| {
            let i = hand
                .joint_index(j)
                .unwrap_or_else(|| panic!("the synthetic dataset needs joint {j}"));
            hand.joints().nth(i).unwrap().limits
        })
        .collect();
    let g_mean = CATALOGUE.iter().map(|o| o.2.g()).sum::<f64>() / CATALOGUE.len() as f64;
    let mut rng = SplitMix64(seed);
    let mut rows = Vec::with_capacity(CATALOGUE.len() * TRIALS);
    for &(name, size, kind) in &CATALOGUE {
        let z = aperture(size);
        let g = kind.g() - g_mean;
        let r: [f64; 15] = std::array::from_fn(|_| SIGMA_OBJECT * rng.normal());
        for t in 1..=TRIALS {
            let q: [f64; 15] = std::array::from_fn(|j| {
                let v = MEAN[j]
                    + z * D_APERTURE[j]
                    + g * D_POWER[j]
                    + r[j]
                    + SIGMA_TRIAL * rng.normal();
                v.clamp(limits[j][0], limits[j][1])
            });
            rows.push((name, t, q));
        }
    }
    rows
}

/// `recordings.csv`: `object,trial,TR,…,LP` (rad, 6 decimals).
pub fn recordings_csv(hand: &Hand, seed: u64) -> String {
    let mut s = String::from("object,trial");
    for j in JOINTS {
        s.push(',');
        s.push_str(j);
    }
    s.push('\n');
    for (name, t, q) in postures(hand, seed) {
        write!(s, "{name},{t}").unwrap();
        for v in q {
            // avoid "-0.000000"
            let v = if v.abs() < 5e-7 { 0.0 } else { v };
            write!(s, ",{v:.6}").unwrap();
        }
        s.push('\n');
    }
    s
}

/// `catalogue.csv`: `object,size_mm,grasp` for the later grasp-layout stage.
pub fn catalogue_csv() -> String {
    let mut s = String::from("object,size_mm,grasp\n");
    for (name, size, kind) in CATALOGUE {
        writeln!(s, "{name},{size},{}", kind.as_str()).unwrap();
    }
    s
}

/// The seed the committed dataset was made with.
pub const DEFAULT_SEED: u64 = 1998;

/// Contact limbs of a catalogue object's layout: fingertips for precision grasps (three, or four
/// for objects of 40 mm and more), pads and tips of thumb, index and middle for intermediate
/// grasps, and for power grasps every limb of the palm side: all eleven limbs of non-zero length
/// for objects of 60 mm and more, below that the fingers' two limbs with the thumb's tip (on thin
/// handles the thumb's middle and distal limbs would touch at their shared joint).
pub fn layout_limbs(size_mm: f64, kind: GraspKind) -> &'static [&'static str] {
    const CHERRY: &[&str] = &["thumb.distal", "index.distal", "middle.distal"];
    const FOUR_TIPS: &[&str] = &[
        "thumb.distal",
        "index.distal",
        "middle.distal",
        "ring.distal",
    ];
    const PADS: &[&str] = &[
        "thumb.distal",
        "index.proximal",
        "index.distal",
        "middle.proximal",
        "middle.distal",
    ];
    const HANDLE: &[&str] = &[
        "thumb.distal",
        "index.proximal",
        "index.distal",
        "middle.proximal",
        "middle.distal",
        "ring.proximal",
        "ring.distal",
        "little.proximal",
        "little.distal",
    ];
    const WRAP: &[&str] = &[
        "thumb.proximal",
        "thumb.middle",
        "thumb.distal",
        "index.proximal",
        "index.distal",
        "middle.proximal",
        "middle.distal",
        "ring.proximal",
        "ring.distal",
        "little.proximal",
        "little.distal",
    ];
    match kind {
        GraspKind::Precision if size_mm < 40.0 => CHERRY,
        GraspKind::Precision => FOUR_TIPS,
        GraspKind::Intermediate => PADS,
        GraspKind::Power if size_mm < 60.0 => HANDLE,
        GraspKind::Power => WRAP,
    }
}

/// `objects.toml`: the grasp layout of every catalogue object (see [`layout_limbs`]); centre =
/// mean of the contact limbs' distal ends; PCWF contacts, μ = 1.5 (Gabiccini & Bicchi, Table III).
pub fn objects_toml() -> String {
    let mut s = String::from(
        "# Grasp layouts of santello-synthetic, written by `handsyn synth` (src/synth.rs, layout_limbs).\n\
         # Centre = mean of the distal ends of the contact limbs; PCWF contacts with mu = 1.5.\n\
         [defaults]\nmodel = \"PCWF\"\nmu = 1.5\ncenter = \"contact-ends\"\n",
    );
    for (name, size, kind) in CATALOGUE {
        let limbs: Vec<String> = layout_limbs(size, kind)
            .iter()
            .map(|l| format!("\"{l}\""))
            .collect();
        write!(
            s,
            "\n[object.{name}]  # {} grasp, {size} mm\ncontacts = [{}]\n",
            kind.as_str(),
            limbs.join(", ")
        )
        .unwrap();
    }
    s
}
