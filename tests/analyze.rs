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
