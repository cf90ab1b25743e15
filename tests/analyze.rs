//! `handsyn analyze`: the example grasp files, the JSON contract, and bad grasp files.

mod common;

use std::fs;

fn analyze(dir: &std::path::Path, file: &str, json: bool) -> (bool, String, String) {
    let mut args = vec!["analyze", file];
    if json {
        args.push("--json");
    }
    let out = common::handsyn(dir, &args);
    (
        out.status.success(),
        String::from_utf8_lossy(&out.stdout).into_owned(),
        String::from_utf8_lossy(&out.stderr).into_owned(),
    )
}

fn json_of(dir: &std::path::Path, file: &str) -> serde_json::Value {
    let (ok, out, err) = analyze(dir, file, true);
    assert!(ok, "{err}");
    serde_json::from_str(&out).unwrap()
}

#[test]
fn antipodal_example_has_its_closed_form() {
    let v = json_of(&common::root(), "datasets/grasps/antipodal-lift.toml");
    assert_eq!(v["rank_g"], 5);
    assert_eq!(v["status"], "optimal");
    // 5 N shared by two tangents, μ = 0.8: Σ f_n = 5 / 0.8
    assert!((v["objective"].as_f64().unwrap() - 6.25).abs() < 1e-6);
    assert_eq!(v["force_closure"], false);
    assert_eq!(v["forces"].as_array().unwrap().len(), 6);
}

#[test]
fn every_example_solves_and_reports_its_fields() {
    for f in ["antipodal-lift", "tripod-soft", "tetrahedron-maxdet"] {
        let v = json_of(&common::root(), &format!("datasets/grasps/{f}.toml"));
        for key in [
            "rank_g",
            "status",
            "objective",
            "forces",
            "force_closure",
            "margin",
        ] {
            assert!(v.get(key).is_some(), "{f}: no `{key}`");
        }
        assert_eq!(v["status"], "optimal", "{f}");
    }
    let v = json_of(&common::root(), "datasets/grasps/tripod-soft.toml");
    assert_eq!(v["force_closure"], true);
    // the most robust force balances the cone margin against the bound slack: both 40/9
    assert!(
        (v["objective"].as_f64().unwrap() - 40.0 / 9.0).abs() < 1e-5,
        "{}",
        v["objective"]
    );
    let (ok, out, _) = analyze(&common::root(), "datasets/grasps/tripod-soft.toml", false);
    assert!(
        ok && out.contains("force closure: yes") && out.contains("max-margin: optimal"),
        "{out}"
    );
}

const BASE: &str = r#"
[object]
center = [0.0, 0.0, 0.0]
[[contacts]]
point = [30.0, 0.0, 0.0]
normal = [-1.0, 0.0, 0.0]
model = "PCWF"
mu = 0.8
[[contacts]]
point = [-30.0, 0.0, 0.0]
normal = [1.0, 0.0, 0.0]
model = "PCWF"
mu = 0.8
[objective]
kind = "force-norm"
"#;

fn with(edit: &dyn Fn(&str) -> String) -> (tempfile::TempDir, bool, String, String) {
    let dir = tempfile::tempdir().unwrap();
    fs::write(dir.path().join("g.toml"), edit(BASE)).unwrap();
    let (ok, out, err) = analyze(dir.path(), "g.toml", true);
    (dir, ok, out, err)
}

fn fails(edit: &dyn Fn(&str) -> String, needles: &[&str]) {
    let (_d, ok, out, err) = with(edit);
    assert!(!ok, "expected an error, got {out}");
    for n in needles {
        assert!(err.contains(n), "message lacks {n:?}: {err}");
    }
}

#[test]
fn infeasible_is_a_result() {
    let (_d, ok, out, err) =
        with(&|s| s.to_string() + "[constraints]\nf_min = 5.0\nbounds = [-1.0, 1.0]\n");
    assert!(ok, "{err}");
    let v: serde_json::Value = serde_json::from_str(&out).unwrap();
    assert_eq!(v["status"], "infeasible");
    assert!(v["objective"].is_null() && v["forces"].is_null());
}

#[test]
fn bad_grasp_files() {
    fails(
        &|s| s.replacen("point = [30.0, 0.0, 0.0]", "point = [30.0, 0.0]", 1),
        &["g.toml", "point"],
    );
    fails(
        &|s| s.replacen("normal = [-1.0, 0.0, 0.0]", "normal = [0.0, 0.0, 0.0]", 1),
        &["g.toml", "contacts[0].normal", "the normal is zero"],
    );
    fails(
        &|s| {
            s.replacen(
                "model = \"PCWF\"\nmu = 0.8\n[[contacts]]",
                "model = \"PCWF\"\ntangent = [2.0, 0.0, 0.0]\nmu = 0.8\n[[contacts]]",
                1,
            )
        },
        &["contacts[0].tangent", "parallel to the normal"],
    );
    fails(
        &|s| s.replacen("mu = 0.8", "mu = 0.0", 1),
        &["contacts[0].mu", "μ must be > 0"],
    );
    fails(
        &|s| s.replacen("model = \"PCWF\"", "model = \"PCWX\"", 1),
        &["g.toml", "PCWX"],
    );
    fails(
        &|s| s.replacen("model = \"PCWF\"", "model = \"SFCE\"", 1),
        &["contacts[0].mu_torsion", "need mu_torsion"],
    );
    fails(
        &|s| s.to_string() + "[constraints]\ninternal_basis = [[1.0, 0.0, 1.0]]\n",
        &["constraints.internal_basis[0]", "has 3 entries", "c = 6"],
    );
    fails(
        &|s| s.replace("kind = \"force-norm\"", "kind = \"min-torque\""),
        &["g.toml", "min-torque"],
    );
}

#[test]
fn numbers_out_of_range_or_not_finite_are_named_by_field_never_a_panic_or_a_status() {
    // (edit, field named, what the message says)
    let cases: Vec<(Box<dyn Fn(&str) -> String>, &str)> = vec![
        (Box::new(|s: &str| s.replacen("normal = [-1.0, 0.0, 0.0]", "normal = [-1e200, 0.0, 0.0]", 1)), "contacts[0].normal[0]"),
        (Box::new(|s: &str| s.replacen("point = [30.0, 0.0, 0.0]", "point = [1e300, 0.0, 0.0]", 1)), "contacts[0].point[0]"),
        (Box::new(|s: &str| s.replacen("point = [-30.0, 0.0, 0.0]", "point = [-1e300, 0.0, 0.0]", 1)), "contacts[1].point[0]"),
        (Box::new(|s: &str| s.replacen("center = [0.0, 0.0, 0.0]", "center = [nan, 0.0, 0.0]", 1)), "object.center[0]"),
        (Box::new(|s: &str| s.replace("kind = \"force-norm\"", "kind = \"normal-sum\"\nweight = nan")), "objective.weight"),
        (Box::new(|s: &str| s.replace("kind = \"force-norm\"", "kind = \"normal-sum\"\nweight = [1.0, -2.0]")), "objective.weight[1]"),
        (Box::new(|s: &str| s.to_string() + "[constraints]\nf_min = inf\n"), "constraints.f_min"),
        (Box::new(|s: &str| s.to_string() + "[constraints]\ninternal_basis = [[1.0, 0.0, 0.0, 1.0, 0.0, nan]]\n"), "constraints.internal_basis[0][5]"),
        (Box::new(|s: &str| s.to_string() + "[load]\nresultant = [0.0, 1e300, 0.0, 0.0, 0.0, 0.0]\n"), "load.resultant[1]"),
        (Box::new(|s: &str| s.to_string() + "[joints]\njacobian_transpose = [[0.0, 0.0, nan, 0.0, 0.0, 0.0]]\nlower = [-1.0]\nupper = [1.0]\n"), "joints.jacobian_transpose[0][2]"),
        (Box::new(|s: &str| s.to_string() + "[joints]\njacobian_transpose = [[0.0, 0.0, 1.0, 0.0, 0.0, 0.0]]\ntau_ext = [inf]\nlower = [-1.0]\nupper = [1.0]\n"), "joints.tau_ext"),
        (Box::new(|s: &str| s.to_string() + "[joints]\njacobian_transpose = [[0.0, 0.0, 1.0, 0.0, 0.0, 0.0]]\nlower = [1.0]\nupper = [-1.0]\n"), "joints.lower[0]"),
    ];
    for (edit, field) in &cases {
        let (_d, ok, out, err) = with(edit.as_ref());
        assert!(!ok, "{field}: expected an error, got {out}");
        assert!(err.contains("g.toml") && err.contains(&format!("`{field}`")), "{field}: {err}");
        assert!(!err.contains("panicked"), "{field}: {err}");
    }
    let (_d, _, _, err) = with(cases[0].0.as_ref());
    assert!(err.contains("-1e200 is not a direction component in [-1e6, 1e6]"), "{err}");
}

#[test]
fn a_load_the_contacts_cannot_produce_is_infeasible_with_its_residual() {
    // the antipodal pair cannot make a moment about its own contact line (the x axis):
    // G f has a zero 4th row for every f, so 100 N·mm about x leaves a residual of exactly 100
    let (_d, ok, out, err) = with(&|s| {
        s.replace("kind = \"force-norm\"", "kind = \"normal-sum\"")
            + "[load]\nresultant = [0.0, 5.0, 0.0, 100.0, 0.0, 0.0]\n"
    });
    assert!(ok, "{err}");
    let v: serde_json::Value = serde_json::from_str(&out).unwrap();
    assert_eq!(v["status"], "infeasible", "{v}");
    assert!(v["objective"].is_null() && v["forces"].is_null());
    assert!((v["load_residual"].as_f64().unwrap() - 100.0).abs() < 1e-9, "{v}");
    // the same load without the moment: solved, and G f reproduces it
    let (_d, ok, out, err) = with(&|s| {
        s.replace("kind = \"force-norm\"", "kind = \"normal-sum\"")
            + "[load]\nresultant = [0.0, 5.0, 0.0, 0.0, 0.0, 0.0]\n"
    });
    assert!(ok, "{err}");
    let v: serde_json::Value = serde_json::from_str(&out).unwrap();
    assert_eq!(v["status"], "optimal");
    assert!((v["objective"].as_f64().unwrap() - 6.25).abs() < 1e-6);
    assert!(v["load_residual"].as_f64().unwrap() < 1e-9, "{v}");
}
