//! Bad input: a clear message naming file, line and field; non-zero exit; no report left behind.

mod common;

use std::fs;

use common::fixture::{fails_with, Fixture};

#[test]
fn the_fixture_itself_runs() {
    let f = Fixture::new();
    let (ok, err) = f.run();
    assert!(ok, "{err}");
    let names: Vec<String> = f
        .reports_left()
        .iter()
        .map(|p| p.file_name().unwrap().to_string_lossy().into_owned())
        .collect();
    assert_eq!(
        names,
        [
            "grasps.parquet",
            "handsyn.lock",
            "postures.parquet",
            "quality.parquet",
            "synergies.parquet",
            "variance.parquet"
        ]
    );
}

#[test]
fn malformed_number() {
    let f = Fixture::new();
    f.set_field(5, 4, "0.1.2");
    fails_with(&f, &["rec.csv:5", "column `TA`", "`0.1.2` is not a number"]);
}

#[test]
fn nan_and_infinity() {
    for bad in ["NaN", "inf", "-Infinity"] {
        let f = Fixture::new();
        f.set_field(7, 6, bad);
        fails_with(&f, &["rec.csv:7", "column `TI`", "is not a finite number"]);
    }
}

#[test]
fn empty_number() {
    let f = Fixture::new();
    f.set_field(3, 10, "");
    fails_with(&f, &["rec.csv:3", "column `MM`", "empty value"]);
}

#[test]
fn missing_column_named_by_the_profile() {
    let f = Fixture::new();
    f.edit("ds/rec.csv", ",IP,", ",IPX,");
    fails_with(
        &f,
        &[
            "model-15.toml",
            "joint.IP.terms[0].column",
            "column `IP` is not in",
            "rec.csv",
        ],
    );
}

#[test]
fn duplicate_column() {
    let f = Fixture::new();
    f.edit("ds/rec.csv", ",LM,", ",LP,");
    fails_with(&f, &["rec.csv:1", "column `LP`", "appears twice"]);
}

#[test]
fn missing_key_column() {
    let f = Fixture::new();
    f.edit("ds/rec.csv", "object,", "thing,");
    fails_with(
        &f,
        &["rec.csv:1", "column `object`", "object column is missing"],
    );
}

#[test]
fn profile_names_a_joint_the_hand_lacks() {
    let f = Fixture::new();
    f.edit("model-15.toml", "TR = {", "TX = {");
    fails_with(&f, &["model-15.toml", "joint.TX", "has no joint `TX`"]);
}

#[test]
fn profile_misses_a_joint_of_the_hand() {
    let f = Fixture::new();
    f.edit("model-15.toml", "LP = {", "# LP = {");
    fails_with(&f, &["model-15.toml", "joint.LP", "does not map it"]);
}

#[test]
fn declared_object_with_no_trials() {
    let f = Fixture::new();
    let objs = r#"objects = ["sewing_needle", "match", "paper_clip", "screw", "unicorn"]"#;
    f.edit(
        "ds/dataset.toml",
        "recordings =",
        &format!("{objs}\nrecordings ="),
    );
    fails_with(
        &f,
        &[
            "dataset.toml",
            "object `unicorn` is declared but has no trials",
        ],
    );
}

#[test]
fn undeclared_object() {
    let f = Fixture::new();
    f.edit(
        "ds/dataset.toml",
        "recordings =",
        "objects = [\"sewing_needle\", \"match\", \"paper_clip\"]\nrecordings =",
    );
    // line 17 is the first trial of the fourth object, `screw`
    fails_with(
        &f,
        &[
            "rec.csv:17",
            "column `object`",
            "object `screw` is not among the objects declared",
        ],
    );
}

#[test]
fn fewer_postures_than_joints() {
    let f = Fixture::new();
    let p = f.path("ds/rec.csv");
    let s = fs::read_to_string(&p).unwrap();
    fs::write(&p, s.lines().take(15).collect::<Vec<_>>().join("\n") + "\n").unwrap();
    fails_with(
        &f,
        &[
            "dataset.toml",
            "stage pca",
            "at least as many postures as joints (15), got 14",
        ],
    );
}

#[test]
fn angle_outside_limits_is_an_error_when_the_profile_says_so() {
    let f = Fixture::new();
    f.set_field(9, 8, "2.5"); // IM, limits [-0.4, 1.7]
    fails_with(
        &f,
        &[
            "rec.csv:9",
            "joint IM = 2.5 rad is outside the limits [-0.4, 1.7]",
        ],
    );
}

#[test]
fn angle_outside_limits_is_a_warning_when_the_profile_says_so() {
    let f = Fixture::new();
    f.set_field(9, 8, "2.5");
    f.edit(
        "model-15.toml",
        "on_limit = \"error\"",
        "on_limit = \"warn\"",
    );
    let (ok, err) = f.run();
    assert!(ok, "{err}");
    assert!(
        err.contains("warning: joint IM: 1 sample(s) outside limits [-0.4, 1.7]; worst at")
            && err.contains("rec.csv:9 (2.5), first at"),
        "{err}"
    );
    assert_eq!(f.reports_left().len(), 6);
}

#[test]
fn row_with_wrong_number_of_fields() {
    let f = Fixture::new();
    let p = f.path("ds/rec.csv");
    let s = fs::read_to_string(&p).unwrap();
    let mut lines: Vec<String> = s.lines().map(String::from).collect();
    lines[3].push_str(",0.5");
    fs::write(&p, lines.join("\n") + "\n").unwrap();
    fails_with(&f, &["rec.csv:4", "row has 19 fields, the header has 18"]);
}

#[test]
fn time_going_backwards_within_a_trial() {
    let f = Fixture::new();
    // make lines 2 and 3 one trial, with time going back
    f.set_field(3, 1, "1").set_field(3, 2, "-1.0");
    fails_with(
        &f,
        &[
            "rec.csv:3",
            "column `time_s`",
            "time goes backwards within trial (object sewing_needle, trial 1)",
        ],
    );
}

#[test]
fn final_window_without_time_column() {
    let f = Fixture::new();
    f.edit(
        "ds/dataset.toml",
        "rule = \"last-sample\"",
        "rule = \"final-window\"\nwindow_s = 0.5",
    );
    f.edit("ds/rec.csv", "time_s", "clock");
    fails_with(&f, &["rec.csv:1", "column `time_s`", "needs a time column"]);
}

#[test]
fn toml_syntax_error_names_file_and_line() {
    let f = Fixture::new();
    f.edit(
        "ds/dataset.toml",
        "rule = \"last-sample\"",
        "rule = last-sample",
    );
    fails_with(&f, &["ds/dataset.toml", "line 7"]);
}

#[test]
fn unknown_posture_rule() {
    let f = Fixture::new();
    f.edit(
        "ds/dataset.toml",
        "rule = \"last-sample\"",
        "rule = \"first-sample\"",
    );
    fails_with(&f, &["ds/dataset.toml", "first-sample"]);
}

#[test]
fn missing_recording_file() {
    let f = Fixture::new();
    f.edit("ds/dataset.toml", "rec.csv", "nope.csv");
    fails_with(&f, &["dataset.toml", "field `recordings[0]`: `nope.csv` does not exist"]);
}

#[test]
fn hand_with_duplicate_joint() {
    let f = Fixture::new();
    f.edit("paradigmatic.toml", "name = \"MP\"", "name = \"MM\"");
    fails_with(
        &f,
        &[
            "paradigmatic.toml",
            "finger[2].joint[1].name",
            "joint `MM` is named twice",
        ],
    );
}

// ---- grasp layouts (objects.toml) ----

impl Fixture {
    fn layouts(&self, toml: &str) -> &Self {
        fs::write(self.path("ds/objects.toml"), toml).unwrap();
        self
    }

    /// Status column of grasps.parquet, per object.
    fn grasp_status(&self) -> std::collections::BTreeMap<String, String> {
        let df = handsyn::report::read_parquet(&self.path("reports/bad/grasps.parquet")).unwrap();
        let o = df.column("object").unwrap().str().unwrap();
        let s = df.column("status").unwrap().str().unwrap();
        (0..df.height())
            .map(|i| (o.get(i).unwrap().to_string(), s.get(i).unwrap().to_string()))
            .collect()
    }
}

#[test]
fn layout_with_unknown_limb() {
    let f = Fixture::new();
    f.layouts("[object.match]\ncontacts = [\"thumb.distal\", \"index.tip\"]\n");
    fails_with(
        &f,
        &[
            "objects.toml",
            "object.match.contacts[1]",
            "no limb `index.tip`",
        ],
    );
}

#[test]
fn layout_with_zero_length_limb() {
    let f = Fixture::new();
    f.layouts("[object.match]\ncontacts = [\"thumb.distal\", \"index.metacarpal\"]\n");
    fails_with(
        &f,
        &[
            "objects.toml",
            "object.match.contacts[1]",
            "`index.metacarpal` has zero length",
        ],
    );
}

#[test]
fn layout_centre_on_a_limb() {
    let f = Fixture::new();
    // one contact limb and centre = its own distal end
    f.layouts("[object.screw]\ncontacts = [\"index.distal\"]\ncenter = \"contact-ends\"\n");
    fails_with(
        &f,
        &[
            "objects.toml",
            "object.screw.center",
            "the centre lies on limb `index.distal`",
        ],
    );
}

#[test]
fn layout_with_two_contacts_at_one_point() {
    let f = Fixture::new();
    // a centre beyond the index PIP joint, on the side where both index limbs are nearest at it
    let ds = handsyn::dataset::Dataset::load(&f.path("ds")).unwrap();
    let ing = handsyn::dataset::ingest(&ds, &mut |_| {}).unwrap();
    let q = ing
        .object_means()
        .into_iter()
        .find(|m| m.object == "match")
        .unwrap()
        .posture;
    let pose = handsyn::hand::HandPose::new(&ds.hand, &q);
    let (prox, dist) = (
        &pose.limbs[pose.limb_index("index.proximal").unwrap()],
        &pose.limbs[pose.limb_index("index.distal").unwrap()],
    );
    let u1 = (prox.end - prox.start).normalize();
    let u2 = (dist.end - dist.start).normalize();
    let g = prox.end + (u1 - u2) * 10.0;
    f.layouts(&format!("[object.match]\ncontacts = [\"index.proximal\", \"index.distal\"]\ncenter = [{}, {}, {}]\n", g.x, g.y, g.z));
    fails_with(
        &f,
        &[
            "objects.toml",
            "object.match.contacts",
            "`index.proximal` and `index.distal` touch the object at one point",
        ],
    );
}

#[test]
fn layout_naming_an_object_the_dataset_lacks() {
    let f = Fixture::new();
    f.layouts("[object.unicorn]\ncontacts = \"fingertips\"\n");
    fails_with(
        &f,
        &[
            "objects.toml",
            "object.unicorn",
            "has no trials in the dataset",
        ],
    );
}

#[test]
fn layout_with_non_positive_friction() {
    let f = Fixture::new();
    f.layouts("[defaults]\nmu = 0.0\n");
    fails_with(&f, &["objects.toml", "defaults.mu", "μ must be > 0"]);
}

#[test]
fn rank_deficient_grasp_is_recorded_not_an_error() {
    let f = Fixture::new();
    // two point contacts cannot resist a torque about the line through them
    f.layouts("[object.match]\ncontacts = [\"thumb.distal\", \"index.distal\"]\ncenter = \"contact-ends\"\n");
    let (ok, err) = f.run();
    assert!(ok, "{err}");
    let status = f.grasp_status();
    assert_eq!(status["match"], "rank G = 5 < 6: cannot be force-closure");
    assert_eq!(status["screw"], "ok");
}

#[test]
fn posture_outside_the_hands_limits_is_recorded() {
    let f = Fixture::new();
    // the hand allows less IP flexion than the recordings hold; the profile keeps them
    // (on_limit = "warn", the hand's limits), so the mean posture is outside too
    f.edit(
        "paradigmatic.toml",
        "limits = [0.0, 2.0],  limb = \"index.distal\"",
        "limits = [0.0, 0.5],  limb = \"index.distal\"",
    );
    f.edit("model-15.toml", "IP = { terms = [{ column = \"IP\" }], limits = [0.0, 2.0] }", "IP = { terms = [{ column = \"IP\" }] }");
    f.edit("model-15.toml", "on_limit = \"error\"", "on_limit = \"warn\"");
    let (ok, err) = f.run();
    assert!(ok, "{err}");
    let status = f.grasp_status();
    assert!(
        status
            .values()
            .all(|s| s.contains("posture outside the hand's limits: IP = ")),
        "{status:?}"
    );
}

#[test]
fn hand_base_rotation_that_is_not_a_rotation() {
    let f = Fixture::new();
    f.edit(
        "paradigmatic.toml",
        "base_rotation = [[0.0, -1.0, 0.0], [1.0, 0.0, 0.0], [0.0, 0.0, 1.0]]",
        "base_rotation = [[0.0, -1.0, 0.0], [1.0, 0.1, 0.0], [0.0, 0.0, 1.0]]",
    );
    fails_with(
        &f,
        &[
            "paradigmatic.toml",
            "finger[0].base_rotation",
            "is not a rotation",
        ],
    );
}

#[test]
fn unknown_key_in_posture_table() {
    // a key meant for the top level but written after [posture] lands in that table
    let f = Fixture::new();
    f.edit(
        "ds/dataset.toml",
        "rule = \"last-sample\"",
        "rule = \"last-sample\"\nobjects = [\"match\"]",
    );
    fails_with(&f, &["ds/dataset.toml", "unknown field `objects`"]);
}

#[test]
fn under_warn_the_warning_points_at_the_worst_sample_not_only_the_first() {
    let f = Fixture::new();
    f.set_field(4, 8, "1.8").set_field(9, 8, "50.0").set_field(12, 8, "-0.5");
    f.edit("model-15.toml", "on_limit = \"error\"", "on_limit = \"warn\"");
    let (ok, err) = f.run();
    assert!(ok, "{err}");
    assert!(err.contains("joint IM: 3 sample(s) outside limits [-0.4, 1.7]; worst at"), "{err}");
    assert!(err.contains("rec.csv:9 (50), first at") && err.contains("rec.csv:4 (1.8)"), "{err}");
}

#[test]
fn numbers_no_arithmetic_survives_are_refused_where_they_enter_naming_file_and_field() {
    // hand file: a NaN rotation (it passes a test of RᵀR = I, every comparison being false),
    // a base translation and a D-H length of 1e300
    for (from, to, needles) in [
        ("base_rotation = [[0.0, -1.0, 0.0]", "base_rotation = [[nan, -1.0, 0.0]", ["paradigmatic.toml", "finger[0].base_rotation[0][0]", "NaN is not a rotation-matrix entry"]),
        ("base_translation = [-37.0, 45.0, 0.0]", "base_translation = [-37.0, 1e300, 0.0]", ["paradigmatic.toml", "finger[0].base_translation[1]", "1e300 is not a length"]),
        ("name = \"TA\", a = 25.0", "name = \"TA\", a = 1e300", ["paradigmatic.toml", "finger[0].joint[1].a", "1e300 is not a length"]),
    ] {
        let f = Fixture::new();
        f.edit("paradigmatic.toml", from, to);
        fails_with(&f, &needles);
    }
    // profile: a factor of 1e308
    let f = Fixture::new();
    f.edit("model-15.toml", "TR = { terms = [{ column = \"TR\" }]", "TR = { terms = [{ column = \"TR\", factor = 1e308 }]");
    fails_with(&f, &["model-15.toml", "joint.TR.terms[0].factor", "1e308 is not a coefficient"]);
    // a recorded cell of 1e300 under on_limit = "warn": an error, not a warning
    let f = Fixture::new();
    f.set_field(6, 8, "1e300");
    f.edit("model-15.toml", "on_limit = \"error\"", "on_limit = \"warn\"");
    fails_with(&f, &["rec.csv:6", "joint IM = 1e300 rad", "is not an angle in [-1e3, 1e3] rad"]);
    // an object centre of 1e300 in the layouts
    let f = Fixture::new();
    f.layouts("[defaults]\ncenter = [0.0, 1e300, 0.0]\n");
    fails_with(&f, &["objects.toml", "defaults.center[1]", "1e300 is not a length"]);
    // pipeline stiffness values that pass a "> 0" test: 1e300 and 1e-300
    let f = Fixture::new();
    f.edit("p.toml", "name = \"grasps\"\n", "name = \"grasps\"\nk_stru = 1e300\n");
    fails_with(&f, &["p.toml", "k_stru = 1e300 N/mm is not a finite number in [1e-6, 1e6]"]);
    let f = Fixture::new();
    f.edit("p.toml", "name = \"grasps\"\n", "name = \"grasps\"\n[[stage]]\nname = \"sweep\"\nk_ss = [100.0, 1e-300]\n");
    fails_with(&f, &["p.toml", "k_ss = 1e-300 N·mm/rad is not a finite number in [1e-6, 1e6]"]);
}

#[test]
fn a_dataset_path_that_leads_nowhere_is_the_dataset_files_error_at_its_field() {
    for (from, to, field) in [
        ("hand = \"../paradigmatic.toml\"", "hand = \"../paradigmatic.tom\"", "field `hand`: `../paradigmatic.tom` does not exist"),
        ("profile = \"../model-15.toml\"", "profile = \"../model-16.toml\"", "field `profile`: `../model-16.toml` does not exist"),
        ("recordings = [\"rec.csv\"]", "recordings = [\"rec.csv\", \"rec2.csv\"]", "field `recordings[1]`: `rec2.csv` does not exist"),
    ] {
        let f = Fixture::new();
        f.edit("ds/dataset.toml", from, to);
        fails_with(&f, &["dataset.toml", field]);
    }
}

#[test]
fn what_is_not_a_regular_file_or_has_an_endless_line_is_refused_at_once() {
    let f = Fixture::new();
    // (a path without an extension says its format)
    f.edit("ds/dataset.toml", "recordings = [\"rec.csv\"]", "recordings = [{ path = \"/dev/zero\", format = \"csv\" }]");
    let t = std::time::Instant::now();
    fails_with(&f, &["/dev/zero", "is not a regular file"]);
    let f = Fixture::new();
    f.edit("ds/dataset.toml", "recordings = [\"rec.csv\"]", "recordings = [{ path = \"/dev/zero\", format = \"parquet\" }]");
    fails_with(&f, &["/dev/zero", "is not a regular file"]);
    assert!(t.elapsed().as_secs() < 60, "took {:?}", t.elapsed());
    let f = Fixture::new();
    f.edit("ds/dataset.toml", "hand = \"../paradigmatic.toml\"", "hand = \"/dev/urandom\"");
    fails_with(&f, &["/dev/urandom", "is not a regular file"]);
    // one line of 2 MiB without a newline
    let f = Fixture::new();
    fs::write(f.path("ds/rec.csv"), "a".repeat(2 << 20)).unwrap();
    fails_with(&f, &["rec.csv", "a line longer than 1048576 bytes"]);
}

#[test]
fn output_names_handsyn_keeps_for_itself_or_that_collide_are_refused_before_anything_runs() {
    for (name, needle) in [
        ("handsyn.lock", "is a name handsyn keeps for itself"),
        (".handsyn.run", "is a name handsyn keeps for itself"),
        ("plots", "is a name handsyn keeps for itself"),
        ("plots/scree.svg", "is a name handsyn keeps for itself"),
        (".checkpoints", "is a name handsyn keeps for itself"),
        ("slurm/x.parquet", "is a name handsyn keeps for itself"),
        ("./postures.parquet", "is also the output ingest.postures"),
        ("a.tmp-1.parquet", "would be taken for a temporary or hidden file"),
        (".hidden.parquet", "would be taken for a temporary or hidden file"),
        ("postures.parquet/x.parquet", "one as a file and one as a folder"),
    ] {
        let f = Fixture::new();
        f.edit("p.toml", "name = \"grasps\"\n", &format!("name = \"grasps\"\noutputs = {{ grasps = \"{name}\" }}\n"));
        fails_with(&f, &["p.toml", "outputs.grasps", needle]);
    }
}

#[test]
fn postures_that_are_all_the_same_are_degenerate_data_not_a_first_synergy_of_100_percent() {
    let f = Fixture::new();
    let p = f.path("ds/rec.csv");
    let s = fs::read_to_string(&p).unwrap();
    let lines: Vec<&str> = s.lines().collect();
    // every trial's angles those of the first trial (object, trial and time kept)
    let first: Vec<&str> = lines[1].split(',').collect();
    let mut out = vec![lines[0].to_string()];
    for l in &lines[1..] {
        let mut f: Vec<&str> = l.split(',').collect();
        f[3..].copy_from_slice(&first[3..]);
        out.push(f.join(","));
    }
    fs::write(&p, out.join("\n") + "\n").unwrap();
    fails_with(&f, &["PCA", "the 20 postures are all the same", "rad²"]);
}

#[test]
fn a_profile_may_narrow_the_hands_limits_but_not_widen_them() {
    // wider than the hand's IM [-0.4, 1.7] rad: an error naming the joint and both ranges
    let f = Fixture::new();
    f.edit("model-15.toml", "IM = { terms = [{ column = \"IM\" }], limits = [-0.4, 1.7] }", "IM = { terms = [{ column = \"IM\" }], limits = [-0.5, 1.7] }");
    fails_with(&f, &["model-15.toml", "field `joint.IM.limits`", "[-0.5, 1.7] rad reach beyond the hand's limits [-0.4, 1.7] rad"]);
    // no limits: the hand's apply (IM = 2.5 > 1.7 is refused as before)
    let f = Fixture::new();
    f.edit("model-15.toml", "IM = { terms = [{ column = \"IM\" }], limits = [-0.4, 1.7] }", "IM = { terms = [{ column = \"IM\" }] }");
    f.set_field(9, 8, "2.5");
    fails_with(&f, &["rec.csv:9", "joint IM = 2.5 rad is outside the limits [-0.4, 1.7]"]);
    // narrower: its own limits apply (IM = 1.2 passes the hand's, not [0, 1])
    let f = Fixture::new();
    f.edit("model-15.toml", "IM = { terms = [{ column = \"IM\" }], limits = [-0.4, 1.7] }", "IM = { terms = [{ column = \"IM\" }], limits = [0.0, 1.0] }");
    f.set_field(9, 8, "1.2");
    fails_with(&f, &["rec.csv:9", "joint IM = 1.2 rad is outside the limits [0, 1]"]);
}

#[test]
fn solver_tolerances_and_iterations_out_of_range_or_unknown_are_refused_naming_the_field() {
    for (setting, needle) in [
        ("tolerances = { feas = 0.0 }", "tolerances.feas"),
        ("tolerances = { gap_rel = 1e-20 }", "1e-20 is not a tolerance in [1e-15, 1e-3]"),
        ("tolerances = { infeas = nan }", "tolerances.infeas"),
        ("tolerances = { gap_abs = 0.5 }", "5e-1 is not a tolerance"),
        ("tolerances = { feasibility = 1e-9 }", "unknown field `feasibility`"),
        ("max_iter = 0", "0 is not an iteration count in [1, 10000]"),
        ("max_iter = -3", "max_iter"),
    ] {
        let f = Fixture::new();
        f.edit(
            "p.toml",
            "name = \"grasps\"\n",
            &format!("name = \"grasps\"\n[[stage]]\nname = \"sweep\"\nsubsets = [\"singles\"]\n{setting}\n"),
        );
        fails_with(&f, &["p.toml", needle]);
    }
}

/// The library keeps the error of the crate that read a file as the `source` of its own
/// (a caller can inspect it), and its message still names the file.
#[test]
fn errors_keep_the_underlying_error_as_their_source() {
    use handsyn::{Cause, Error};
    use std::error::Error as _;
    let dir = tempfile::tempdir().unwrap();
    // TOML that does not parse: the toml crate's error
    fs::create_dir_all(dir.path().join("ds")).unwrap();
    fs::write(dir.path().join("ds/dataset.toml"), "name = \n").unwrap();
    let e = handsyn::dataset::Dataset::load(&dir.path().join("ds")).unwrap_err();
    assert!(matches!(e, Error::Toml { .. }), "{e:?}");
    assert!(e.source().and_then(|s| s.downcast_ref::<toml::de::Error>()).is_some(), "{e:?}");
    assert!(e.to_string().contains("dataset.toml"), "{e}");
    // a CSV record with a field too many: the csv crate's error, at its line
    let joints: Vec<String> = ["A", "B"].iter().map(|s| s.to_string()).collect();
    let csv = dir.path().join("mean_posture.csv");
    fs::write(&csv, "joint,angle_rad\nA,0.1\nB,0.2,0.3\n").unwrap();
    let e = handsyn::synergy::read_posture_csv(&csv, &joints).unwrap_err();
    match &e {
        Error::Csv { line, cause: Cause::Csv(_), .. } => assert_eq!(*line, 3, "{e}"),
        other => panic!("{other:?}"),
    }
    // a file that is not Parquet: the parquet crate's error
    let pq = dir.path().join("postures.parquet");
    fs::write(&pq, b"not parquet at all").unwrap();
    let e = handsyn::report::read_parquet(&pq).unwrap_err();
    assert!(matches!(&e, Error::Parquet { cause: Cause::Parquet(_), .. }), "{e:?}");
    assert!(e.to_string().contains("postures.parquet"), "{e}");
    // a friction coefficient out of range: the friction check's own error
    let layouts = dir.path().join("objects.toml");
    fs::write(&layouts, "[defaults]\nmu = -1.0\n").unwrap();
    let e = handsyn::dataset::Layouts::load(&layouts).unwrap_err();
    match &e {
        Error::Config { cause: Cause::Value(v), .. } => {
            assert!(v.downcast_ref::<handsyn::force::FrictionError>().is_some(), "{e:?}")
        }
        other => panic!("{other:?}"),
    }
    assert!(e.to_string().contains("defaults.mu"), "{e}");
}

/// A recording with Windows line ends (CR LF) is located by its own lines: the csv crate ends
/// a record at the CR and counts the LF's line only with the next record, which put every row
/// after the header one line early (the West & Hogan file's warnings said "recordings.csv:1").
#[test]
fn a_crlf_recording_is_located_by_its_own_lines() {
    let crlf = |f: &Fixture| {
        let p = f.path("ds/rec.csv");
        let s = std::fs::read_to_string(&p).unwrap();
        std::fs::write(&p, s.replace('\n', "\r\n")).unwrap();
    };
    let f = Fixture::new();
    f.set_field(5, 4, "0.1.2");
    crlf(&f);
    fails_with(&f, &["rec.csv:5", "column `TA`", "`0.1.2` is not a number"]);
    // the first data row is line 2, and a row with a field too many is at its line
    let f = Fixture::new();
    f.set_field(2, 8, "2.5");
    crlf(&f);
    fails_with(&f, &["rec.csv:2", "joint IM = 2.5 rad is outside the limits"]);
    let f = Fixture::new();
    f.set_field(6, 3, "0.1,0.2");
    crlf(&f);
    fails_with(&f, &["rec.csv:6", "row has 19 fields, the header has 18"]);
    // under warn, the worst and first samples of the warning
    let f = Fixture::new();
    f.set_field(4, 8, "1.8").set_field(9, 8, "50.0");
    f.edit("model-15.toml", "on_limit = \"error\"", "on_limit = \"warn\"");
    crlf(&f);
    let (ok, err) = f.run();
    assert!(ok, "{err}");
    assert!(err.contains("rec.csv:9 (50), first at") && err.contains("rec.csv:4 (1.8)"), "{err}");
}
