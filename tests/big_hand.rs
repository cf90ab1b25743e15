//! A hand is data, with no hidden size limit: a hand of 32 joints (8 fingers × 4 joints), one
//! more synergy than a 32-bit subset mask holds, runs end to end (ingest, PCA, grasps, the sweep
//! of the nested and single families, the report), and every subset in subsets.parquet is the
//! one its mask, name and flags say, up to S32 alone and the full set of 32.

mod common;

use std::f64::consts::FRAC_PI_2;
use std::fmt::Write as _;
use std::fs;
use std::path::Path;

use handsyn::report::read_parquet;

const FINGERS: usize = 8;
const JOINTS: usize = FINGERS * 4;

/// 8 fingers on a circle of radius 30 mm in the palm plane, each pointing outward: a spread
/// joint, then three flexions (40, 30, 20 mm) that curl the finger toward +z.
fn hand_toml() -> String {
    let mut s = String::from("name = \"octopus\"\ndescription = \"8 fingers × 4 joints\"\n");
    for f in 0..FINGERS {
        let phi = f as f64 * std::f64::consts::TAU / FINGERS as f64;
        let (c, sn) = (phi.cos(), phi.sin());
        writeln!(
            s,
            "[[finger]]\nname = \"f{f}\"\nbase_translation = [{:.17}, {:.17}, 0.0]\n\
             base_rotation = [[{c:.17}, {:.17}, 0.0], [{sn:.17}, {c:.17}, 0.0], [0.0, 0.0, 1.0]]\n\
             joint = [\n  {{ name = \"J{f}S\", a = 0.0, alpha = {:.17}, limits = [-0.3, 0.3], limb = \"f{f}.base\" }},\n  \
             {{ name = \"J{f}P\", a = 40.0, alpha = 0.0, limits = [0.0, 1.6], limb = \"f{f}.proximal\" }},\n  \
             {{ name = \"J{f}M\", a = 30.0, alpha = 0.0, limits = [0.0, 1.6], limb = \"f{f}.middle\" }},\n  \
             {{ name = \"J{f}D\", a = 20.0, alpha = 0.0, limits = [0.0, 1.2], limb = \"f{f}.distal\" }},\n]",
            30.0 * c,
            30.0 * sn,
            -sn,
            FRAC_PI_2,
        )
        .unwrap();
    }
    s
}

fn joint_names() -> Vec<String> {
    (0..FINGERS)
        .flat_map(|f| ["S", "P", "M", "D"].map(|j| format!("J{f}{j}")))
        .collect()
}

fn limits(name: &str) -> (f64, f64) {
    match name.as_bytes()[2] {
        b'S' => (-0.3, 0.3),
        b'D' => (0.0, 1.2),
        _ => (0.0, 1.6),
    }
}

/// The project: hand, identity profile, 2 objects × 40 trials of postures drawn (seeded)
/// inside the limits around a curled posture, a pipeline of every stage.
fn project(dir: &Path, subsets: &str) {
    let names = joint_names();
    fs::write(dir.join("hand.toml"), hand_toml()).unwrap();
    let mut profile = String::from("name = \"id-32\"\nunits = \"rad\"\non_limit = \"error\"\n[joint]\n");
    for n in &names {
        let (lo, hi) = limits(n);
        writeln!(profile, "{n} = {{ terms = [{{ column = \"{n}\" }}], limits = [{lo}, {hi}] }}").unwrap();
    }
    fs::write(dir.join("profile.toml"), profile).unwrap();
    fs::create_dir_all(dir.join("ds")).unwrap();
    fs::write(
        dir.join("ds/dataset.toml"),
        "name = \"octopus\"\nhand = \"../hand.toml\"\nprofile = \"../profile.toml\"\nunits = \"rad\"\n\
         recordings = [\"rec.csv\"]\n[posture]\nrule = \"last-sample\"\n",
    )
    .unwrap();
    let mut contacts = String::new();
    for f in (0..FINGERS).step_by(2) {
        write!(contacts, "\"f{f}.distal\", ").unwrap();
    }
    fs::write(
        dir.join("ds/objects.toml"),
        format!(
            "[defaults]\nmodel = \"PCWF\"\nmu = 1.0\ncenter = \"contact-ends\"\n\
             [object.ball]\ncontacts = [{contacts}]\n[object.disc]\ncontacts = [{contacts}\"f1.distal\"]\n"
        ),
    )
    .unwrap();
    let mut rec = format!("object,trial,{}\n", names.join(","));
    let mut state = 0x2545_f491_4f6c_dd1du64;
    let mut uniform = || {
        state ^= state << 13;
        state ^= state >> 7;
        state ^= state << 17;
        (state >> 11) as f64 / (1u64 << 53) as f64
    };
    for object in ["ball", "disc"] {
        for trial in 1..=40 {
            let row: Vec<String> = names
                .iter()
                .map(|n| {
                    let (lo, hi) = limits(n);
                    let mid = if lo < 0.0 { 0.0 } else { 0.6 * hi };
                    let q = mid + (uniform() - 0.5) * 0.4 * (hi - lo);
                    format!("{:.12}", q.clamp(lo, hi))
                })
                .collect();
            writeln!(rec, "{object},{trial},{}", row.join(",")).unwrap();
        }
    }
    fs::write(dir.join("ds/rec.csv"), rec).unwrap();
    fs::write(
        dir.join("p.toml"),
        format!(
            "name = \"big\"\ndataset = \"ds\"\nreports = \"reports\"\n\
             [[stage]]\nname = \"ingest\"\n[[stage]]\nname = \"pca\"\n\
             [[stage]]\nname = \"grasps\"\nk_stru = 1.0\nk_ss = 100.0\n\
             [[stage]]\nname = \"sweep\"\nk_ss = [100.0]\nk_stru = [1.0]\nf_min = 0.1\n\
             costs = [\"psi_f\", \"psi_tau\"]\nsubsets = [{subsets}]\n\
             [[stage]]\nname = \"report\"\n"
        ),
    )
    .unwrap();
}

#[test]
fn a_hand_of_32_joints_sweeps_its_nested_and_single_subsets_up_to_s32() {
    let tmp = tempfile::tempdir().unwrap();
    project(tmp.path(), "\"nested-forward\", \"nested-backward\", \"singles\"");
    let printed = common::ok(common::handsyn(tmp.path(), &["run", "p.toml"]));
    if std::env::var_os("BIG_HAND_SHOW").is_some() {
        eprintln!("{printed}");
    }
    let reports = tmp.path().join("reports/octopus");
    assert!(reports.join("index.html").is_file());

    let syn = read_parquet(&reports.join("synergies.parquet")).unwrap();
    assert!(syn.column(&format!("S{JOINTS}")).is_ok(), "{JOINTS} synergies");

    let df = read_parquet(&reports.join("subsets.parquet")).unwrap();
    // per object: 32 forward + 32 backward + 32 singles, of which the full set, S1 and S32
    // are shared
    assert_eq!(df.height(), 2 * (3 * JOINTS - 3));
    let mask = df.column("mask").unwrap().u64().unwrap().clone();
    let name = df.column("synergies").unwrap().str().unwrap().clone();
    let size = df.column("size").unwrap().u32().unwrap().clone();
    let e_s = df.column("e_s").unwrap().u32().unwrap().clone();
    let fwd = df.column("nested_forward").unwrap().bool().unwrap().clone();
    let bwd = df.column("nested_backward").unwrap().bool().unwrap().clone();
    let single = df.column("single").unwrap().bool().unwrap().clone();
    let grasps = read_parquet(&reports.join("grasps.parquet")).unwrap();
    let e_of = |i: usize| {
        let object = df.column("object").unwrap().str().unwrap().get(i).unwrap().to_string();
        let objects = grasps.column("object").unwrap().str().unwrap().clone();
        let row = (0..grasps.height())
            .find(|&r| objects.get(r) == Some(object.as_str()))
            .unwrap();
        grasps.column("e").unwrap().u32().unwrap().get(row).unwrap()
    };
    let mut seen_s32 = 0;
    for i in 0..df.height() {
        let m = mask.get(i).unwrap();
        // the name, written from the mask's bits here
        let bits: Vec<String> = (0..64)
            .filter(|k| m >> k & 1 == 1)
            .map(|k| format!("S{}", k + 1))
            .collect();
        assert_eq!(name.get(i).unwrap(), bits.join("+"));
        let k = bits.len() as u32;
        assert_eq!(size.get(i).unwrap(), k);
        let first_k = (1u64 << k) - 1; // k ≤ 32 here
        let last_k = first_k << (JOINTS as u32 - k);
        assert_eq!(fwd.get(i).unwrap(), m == first_k, "row {i}");
        assert_eq!(bwd.get(i).unwrap(), m == last_k, "row {i}");
        assert_eq!(single.get(i).unwrap(), k == 1, "row {i}");
        assert!(fwd.get(i).unwrap() || bwd.get(i).unwrap() || single.get(i).unwrap());
        assert!(e_s.get(i).unwrap() <= k.min(e_of(i)), "row {i}");
        if m == 1 << 31 {
            assert_eq!(name.get(i).unwrap(), "S32");
            seen_s32 += 1;
        }
        if m == u32::MAX as u64 {
            // the full set: its active internal forces are all of the grasp's, e_s = e
            assert_eq!(e_s.get(i).unwrap(), e_of(i), "row {i}");
        }
    }
    assert_eq!(seen_s32, 2, "S32 alone, once per object");

    // every subset of 32 synergies is refused before anything runs, and the message says what
    // to choose instead
    let snapshot = || -> Vec<(std::path::PathBuf, Vec<u8>)> {
        common::files_below(&reports)
            .into_iter()
            .map(|p| (p.clone(), fs::read(&p).unwrap()))
            .collect()
    };
    let before = snapshot();
    project(tmp.path(), "\"all\"");
    let out = common::handsyn(tmp.path(), &["run", "p.toml", "-q"]);
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(!out.status.success());
    assert_eq!(out.status.code(), Some(1), "{err}");
    assert!(err.contains("2^32") && err.contains("nested-forward"), "{err}");
    assert!(before == snapshot(), "a refused run changed the reports");
}
