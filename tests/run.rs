//! `handsyn run` end to end on the embedded default dataset: reports exist, the `parquet`
//! crate reads them back, their schemas match reports/README.md, their numbers match the library, and a second
//! run in another folder writes the same bytes (lock file included).

mod common;

use std::collections::BTreeMap;
use std::path::Path;

use handsyn::dataset::{ingest, Dataset};
use handsyn::report::read_parquet;
use handsyn::synergy::pca;
use handsyn::report::Kind;

fn type_name(kind: &Kind) -> String {
    kind.as_str().to_string()
}

/// The default dataset through the quick pipeline (the default one, fewer subsets).
fn run_default(reports: &Path) {
    let out = common::handsyn(
        &common::root(),
        &[
            "run",
            common::QUICK,
            "--quiet",
            "--reports",
            reports.to_str().unwrap(),
        ],
    );
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let stdout = String::from_utf8_lossy(&out.stdout);
    assert!(
        stdout.contains("285 rows, 285 trials, 57 objects"),
        "{stdout}"
    );
    // the run summary says which solver answered and how many solves fell back to clarabel
    let fallbacks: u64 = stdout
        .lines()
        .find_map(|l| l.trim().strip_prefix("solver: dense; "))
        .and_then(|rest| rest.split(' ').next())
        .and_then(|n| n.parse().ok())
        .unwrap_or_else(|| panic!("no solver line in the run summary:\n{stdout}"));
    // at most every solve of the 2,394 subset rows (force closure and three costs each)
    assert!(fallbacks <= 4 * 2394, "{fallbacks}");
}

#[test]
fn default_run_writes_documented_reports_that_read_back() {
    let tmp = tempfile::tempdir().unwrap();
    run_default(tmp.path());
    let dir = tmp.path().join("santello-synthetic");
    let ds = Dataset::load(&common::root().join("datasets/santello-synthetic")).unwrap();
    let joints = ds.hand.joint_names();
    let docs = common::documented(&joints);
    assert_eq!(
        docs.keys().collect::<Vec<_>>(),
        [
            "bootstrap.parquet",
            "forces.parquet",
            "grasps.parquet",
            "handsyn.lock",
            "postures.parquet",
            "quality.parquet",
            "reconstruction.parquet",
            "samples.parquet",
            "similarity.parquet",
            "subsets.parquet",
            "summary.parquet",
            "synergies.parquet",
            "synergies_by_group.parquet",
            "variance.parquet",
            "variance_by_group.parquet"
        ]
    );
    // every Parquet file written is documented
    for f in common::files_below(&dir) {
        let name = f.file_name().unwrap().to_string_lossy().into_owned();
        if name.ends_with(".parquet") {
            assert!(
                docs.contains_key(&name),
                "{name} is not documented in reports/README.md"
            );
        }
    }
    // (samples.parquet appears under the every-sample and resample rules only, the synergy
    // analysis' tables with its stage: tests/synergy_analysis.rs checks them)
    for (file, cols) in docs
        .iter()
        .filter(|(f, _)| f.ends_with(".parquet") && !common::NOT_IN_THE_DEFAULT_RUN.contains(&f.as_str()))
    {
        let df = read_parquet(&dir.join(file)).unwrap();
        let actual: Vec<(String, String)> = df
            .schema()
            .iter()
            .map(|(n, t)| (n.to_string(), type_name(t)))
            .collect();
        assert_eq!(
            &actual, cols,
            "{file}: schema differs from reports/README.md"
        );
    }

    // the numbers are the library's, through a second look from the raw data
    let ing = ingest(&ds, &mut |_| {}).unwrap();
    let p = pca(&ing.pca_postures(), 15).unwrap();
    let syn = read_parquet(&dir.join("synergies.parquet")).unwrap();
    for k in 0..15 {
        let col = syn.column(&format!("S{}", k + 1)).unwrap().f64().unwrap();
        for j in 0..15 {
            assert_eq!(col.get(j), Some(p.synergies[k][j]));
        }
    }
    let var = read_parquet(&dir.join("variance.parquet")).unwrap();
    let cum = var.column("cumulative_fraction").unwrap().f64().unwrap();
    let svd = common::svd_explained(&ing.pca_postures(), 15);
    let mut acc = 0.0;
    for k in 0..15 {
        acc += svd[k];
        assert!((cum.get(k).unwrap() - acc).abs() < 1e-12);
    }
    let post = read_parquet(&dir.join("postures.parquet")).unwrap();
    assert_eq!(post.height(), 285 + 57);
    // object rows are the means of their trial rows
    let level = post.column("level").unwrap().str().unwrap();
    let object = post.column("object").unwrap().str().unwrap();
    let ip = post.column("IP_rad").unwrap().f64().unwrap();
    let mut sums: BTreeMap<String, (f64, usize)> = BTreeMap::new();
    for i in 0..post.height() {
        if level.get(i) == Some("trial") {
            let e = sums.entry(object.get(i).unwrap().to_string()).or_default();
            e.0 += ip.get(i).unwrap();
            e.1 += 1;
        }
    }
    for i in 0..post.height() {
        if level.get(i) == Some("object") {
            let (s, n) = sums[object.get(i).unwrap()];
            assert_eq!(n, 5);
            assert!((ip.get(i).unwrap() - s / n as f64).abs() < 1e-14);
        }
    }
}

#[test]
fn second_run_writes_identical_bytes() {
    let a = tempfile::tempdir().unwrap();
    let b = tempfile::tempdir().unwrap();
    run_default(a.path());
    run_default(b.path());
    let fa: Vec<_> = common::files_below(a.path())
        .into_iter()
        .filter(|p| !p.ends_with(".handsyn.run"))
        .collect();
    // 8 tables, the quality table and the lock, the page, and its plots (SVG + PNG each)
    let plots = fa
        .iter()
        .filter(|p| p.parent().is_some_and(|d| d.ends_with("plots")))
        .count();
    assert!(
        plots > 100 && plots % 2 == 0 && fa.len() == 10 + plots,
        "{} files, {plots} plots",
        fa.len()
    );
    for f in fa {
        let rel = f.strip_prefix(a.path()).unwrap();
        assert_eq!(
            std::fs::read(&f).unwrap(),
            std::fs::read(b.path().join(rel)).unwrap(),
            "{}",
            rel.display()
        );
    }
}

#[test]
fn default_run_has_the_papers_counts_for_cherry_and_ashtray() {
    let tmp = tempfile::tempdir().unwrap();
    run_default(tmp.path());
    let df = read_parquet(&tmp.path().join("santello-synthetic/grasps.parquet")).unwrap();
    let object = df.column("object").unwrap().str().unwrap();
    let get = |name: &str, i: usize| df.column(name).unwrap().u32().unwrap().get(i).unwrap();
    let mut seen = std::collections::BTreeSet::new();
    for i in 0..df.height() {
        let o = object.get(i).unwrap();
        let counts = (
            get("rank_g", i),
            get("c", i),
            get("h", i),
            get("e", i),
            get("p", i),
        );
        // h = e + p and h = c − rank G for every object
        assert_eq!(counts.2, counts.3 + counts.4, "{o}");
        assert_eq!(counts.2, counts.1 - counts.0, "{o}");
        match o {
            "cherry" => assert_eq!(counts, (6, 9, 3, 3, 0)),
            "ashtray" => assert_eq!(counts, (6, 33, 27, 15, 12)),
            _ => {}
        }
        seen.insert(o.to_string());
    }
    assert_eq!(seen.len(), 57);
    let status = df.column("status").unwrap().str().unwrap();
    assert!((0..df.height()).all(|i| status.get(i) == Some("ok")));
}

#[test]
fn every_sample_rule_writes_documented_samples() {
    let tmp = tempfile::tempdir().unwrap();
    let root = common::root();
    let ds = tmp.path().join("ds");
    std::fs::create_dir_all(&ds).unwrap();
    // the default dataset's recordings, as a time series of one sample per trial
    std::fs::copy(
        root.join("datasets/santello-synthetic/recordings.csv"),
        ds.join("recordings.csv"),
    )
    .unwrap();
    std::fs::write(
        ds.join("dataset.toml"),
        format!(
            "name = \"series\"\nhand = {:?}\nprofile = {:?}\nrecordings = [\"recordings.csv\"]\n[posture]\nrule = \"every-sample\"\n",
            root.join("datasets/hands/paradigmatic.toml"),
            root.join("datasets/profiles/model-15.toml")
        ),
    )
    .unwrap();
    let out = common::handsyn(
        &root,
        &[
            "run",
            common::QUICK,
            "--quiet",
            "--dataset",
            ds.to_str().unwrap(),
            "--reports",
            tmp.path().to_str().unwrap(),
        ],
    );
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let df = read_parquet(&tmp.path().join("series/samples.parquet")).unwrap();
    let hand = handsyn::hand::Hand::load(&root.join("datasets/hands/paradigmatic.toml")).unwrap();
    let docs = common::documented(&hand.joint_names());
    let actual: Vec<(String, String)> = df
        .schema()
        .iter()
        .map(|(n, t)| (n.to_string(), type_name(t)))
        .collect();
    assert_eq!(&actual, &docs["samples.parquet"]);
    assert_eq!(df.height(), 285);
    // PCA ran on the samples: the same numbers as on the trials, one sample each
    let var = read_parquet(&tmp.path().join("series/variance.parquet")).unwrap();
    assert_eq!(
        var.column("n_postures").unwrap().u64().unwrap().get(0),
        Some(285)
    );
    // and the page says so
    let page = std::fs::read_to_string(tmp.path().join("series/index.html")).unwrap();
    assert!(page.contains("<th class=\"l\">postures in PCA</th><td class=\"l\">285 (every sample)</td>"));
}

#[test]
fn a_reader_that_closes_the_pipe_ends_the_command_quietly() {
    use std::process::{Command, Stdio};
    // `handsyn inspect … | head -c 0`: stdout closed before handsyn (which ingests first)
    // writes a byte
    let mut child = Command::new(env!("CARGO_BIN_EXE_handsyn"))
        .args(["inspect", "datasets/santello-synthetic"])
        .current_dir(common::root())
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    drop(child.stdout.take());
    let out = child.wait_with_output().unwrap();
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(out.status.success(), "{:?}: {err}", out.status);
    assert!(!err.contains("panicked"), "{err}");
}

#[test]
fn a_stiffness_out_of_range_is_an_error_naming_the_flag_not_a_panic() {
    for flag in ["--k-stru=0", "--k-ss=-5", "--k-ss=inf", "--k-stru=NaN", "--k-stru=1e300"] {
        let out = common::handsyn(
            &common::root(),
            &["inspect", "datasets/santello-synthetic", "cherry", flag],
        );
        let err = String::from_utf8_lossy(&out.stderr);
        assert_eq!(out.status.code(), Some(1), "{flag}: {err}");
        let name = flag.split('=').next().unwrap();
        assert!(err.contains(name) && err.contains("not a finite number in"), "{flag}: {err}");
    }
}

#[test]
fn a_submission_with_bad_job_settings_or_without_slurm_writes_nothing() {
    let dir = tempfile::tempdir().unwrap();
    let reports = dir.path().join("reports");
    let r = reports.to_str().unwrap();
    let q = common::root().join(common::QUICK);
    let q = q.to_str().unwrap();
    for (extra, needle) in [
        (vec!["--time", "forever"], "`forever` is not a Slurm time limit"),
        (vec!["--partition", "short;rm -rf /"], "is not a Slurm partition name"),
        (vec!["--cpus", "0"], "need at least one CPU per job"),
    ] {
        let mut args = vec!["submit", "slurm", q, "--reports", r, "--dry-run"];
        args.extend(extra);
        let out = common::handsyn(dir.path(), &args);
        let err = String::from_utf8_lossy(&out.stderr);
        assert!(!out.status.success() && err.contains(needle), "{needle}: {err}");
    }
    for ok_time in ["30", "30:00", "1:30:00", "2-0", "2-12:30", "1-00:00:00", "UNLIMITED"] {
        let out = common::handsyn(dir.path(), &["submit", "slurm", q, "--reports", r, "--dry-run", "--time", ok_time]);
        assert!(out.status.success(), "{ok_time}: {}", String::from_utf8_lossy(&out.stderr));
    }
    // no sbatch on PATH: refused before a script is written
    let out = std::process::Command::new(env!("CARGO_BIN_EXE_handsyn"))
        .args(["submit", "slurm", q, "--reports", r])
        .env("PATH", dir.path())
        .current_dir(dir.path())
        .output()
        .unwrap();
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(!out.status.success() && err.contains("sbatch") && err.contains("not found on PATH"), "{err}");
    assert!(!reports.join("santello-synthetic/slurm").exists(), "scripts written before the error");
}
