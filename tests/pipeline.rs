//! Make-style runs: exactly the stale stages rerun, for the right reasons; a killed run leaves
//! outputs and lock consistent and the next run ends with the same bytes; concurrent runs on
//! one dataset do not corrupt it; outputs cannot escape the reports folder.

mod common;

use std::fs;
use std::path::{Path, PathBuf};
use std::process::{Command, Stdio};
use std::time::Duration;

/// A throw-away project: datasets/{hands,profiles,santello-synthetic} and pipelines/default.toml.
struct Project {
    dir: tempfile::TempDir,
}

fn copy_dir(from: &Path, to: &Path) {
    fs::create_dir_all(to).unwrap();
    for e in fs::read_dir(from).unwrap().flatten() {
        let p = e.path();
        if p.is_dir() {
            copy_dir(&p, &to.join(e.file_name()));
        } else {
            fs::copy(&p, to.join(e.file_name())).unwrap();
        }
    }
}

impl Project {
    fn new() -> Project {
        let dir = tempfile::tempdir().unwrap();
        let root = common::root();
        for d in ["hands", "profiles", "santello-synthetic"] {
            copy_dir(
                &root.join("datasets").join(d),
                &dir.path().join("datasets").join(d),
            );
        }
        fs::create_dir_all(dir.path().join("pipelines")).unwrap();
        // the quick pipeline as the project's default: the same stages, fewer subsets
        fs::copy(
            root.join(common::QUICK),
            dir.path().join("pipelines/default.toml"),
        )
        .unwrap();
        Project { dir }
    }
    fn path(&self, rel: &str) -> PathBuf {
        self.dir.path().join(rel)
    }
    fn handsyn(&self, args: &[&str]) -> (bool, String, String) {
        let out = common::handsyn(self.dir.path(), args);
        (
            out.status.success(),
            String::from_utf8_lossy(&out.stdout).into_owned(),
            String::from_utf8_lossy(&out.stderr).into_owned(),
        )
    }
    fn run(&self, extra: &[&str]) -> String {
        let mut args = vec!["run", "--quiet"];
        args.extend(extra);
        let (ok, out, err) = self.handsyn(&args);
        assert!(ok, "run failed: {err}\n{out}");
        out
    }
    fn edit(&self, rel: &str, from: &str, to: &str) {
        let p = self.path(rel);
        let s = fs::read_to_string(&p).unwrap();
        assert!(s.contains(from), "{rel} lacks {from:?}");
        fs::write(&p, s.replacen(from, to, 1)).unwrap();
    }
    fn reports(&self) -> PathBuf {
        self.path("reports/santello-synthetic")
    }
    /// Bytes of every report file (lock included), by path inside the reports folder.
    fn snapshot(&self) -> Vec<(String, Vec<u8>)> {
        let mut v: Vec<(String, Vec<u8>)> = common::files_below(&self.reports())
            .into_iter()
            .filter(|p| !p.ends_with(".handsyn.run"))
            .map(|p| {
                (
                    p.strip_prefix(self.reports()).unwrap().to_string_lossy().into_owned(),
                    fs::read(&p).unwrap(),
                )
            })
            .collect();
        v.sort();
        v
    }
}

fn ran(out: &str, stage: &str) -> bool {
    out.lines().any(|l| l.starts_with(&format!("{stage}: ran")))
}
fn skipped(out: &str, stage: &str) -> bool {
    out.lines()
        .any(|l| l == format!("{stage}: up to date, skipped"))
}

#[test]
fn second_run_does_nothing_and_says_so() {
    let p = Project::new();
    let first = p.run(&[]);
    assert!(
        ["ingest", "pca", "grasps", "sweep"]
            .iter()
            .all(|s| ran(&first, s)),
        "{first}"
    );
    let before = p.snapshot();
    let second = p.run(&[]);
    assert!(
        second.contains("santello-synthetic: nothing to do, all 5 stages up to date"),
        "{second}"
    );
    assert_eq!(p.snapshot(), before);
}

#[test]
fn touching_a_file_without_changing_it_reruns_nothing() {
    let p = Project::new();
    p.run(&[]);
    std::thread::sleep(Duration::from_millis(20));
    for f in [
        "datasets/santello-synthetic/recordings.csv",
        "datasets/santello-synthetic/objects.toml",
        "datasets/hands/paradigmatic.toml",
    ] {
        let bytes = fs::read(p.path(f)).unwrap();
        fs::write(p.path(f), bytes).unwrap();
    }
    let out = p.run(&[]);
    assert!(out.contains("nothing to do"), "{out}");
}

/// A column of a report table, as f64.
fn f64_column(path: &Path, column: &str) -> Vec<Option<f64>> {
    let df = handsyn::report::read_parquet(path).unwrap();
    let values = df.column(column).unwrap().f64().unwrap().clone();
    (0..values.len()).map(|i| values.get(i)).collect()
}

#[test]
fn changing_mu_reruns_grasps_and_sweep_with_the_new_mu() {
    let p = Project::new();
    p.run(&[]);
    let grasps = p.reports().join("grasps.parquet");
    let subsets = p.reports().join("subsets.parquet");
    assert!(f64_column(&grasps, "mu").iter().all(|m| *m == Some(1.5)));
    let before = f64_column(&subsets, "fc_margin_N");
    // the [defaults] value, not the comment above it that also says "mu = 1.5"
    p.edit(
        "datasets/santello-synthetic/objects.toml",
        "\nmu = 1.5",
        "\nmu = 1.2",
    );
    let status = p.handsyn(&["status"]).1;
    assert!(
        status.contains("grasps: stale (input `objects.toml` changed)"),
        "{status}"
    );
    let out = p.run(&[]);
    assert!(skipped(&out, "ingest") && skipped(&out, "pca"), "{out}");
    assert!(
        out.contains("grasps: ran (input `objects.toml` changed)"),
        "{out}"
    );
    assert!(
        out.contains("sweep: ran (input `objects.toml` changed)"),
        "{out}"
    );
    // the new μ reached the grasps table
    let mu = f64_column(&grasps, "mu");
    assert!(!mu.is_empty() && mu.iter().all(|m| *m == Some(1.2)), "{mu:?}");
    // and the sweep: a narrower friction cone never enlarges the force-closure margin t*
    // (every admissible force of μ = 1.2 is admissible for μ = 1.5), and here shrinks some
    let after = f64_column(&subsets, "fc_margin_N");
    assert_eq!(before.len(), after.len());
    let mut smaller = 0;
    for (b, a) in before.iter().zip(&after) {
        if let (Some(b), Some(a)) = (b, a) {
            assert!(*a <= b + 1e-7, "margin grew from {b} to {a} with a smaller μ");
            if *a < b - 1e-6 {
                smaller += 1;
            }
        }
    }
    assert!(smaller > 0, "no margin changed with μ 1.5 → 1.2");
}

#[test]
fn changing_one_recording_reruns_everything_downstream_of_ingest() {
    let p = Project::new();
    p.run(&[]);
    p.edit(
        "datasets/santello-synthetic/recordings.csv",
        "cherry,3,-0.",
        "cherry,3,-0.5",
    );
    let out = p.run(&[]);
    assert!(
        out.contains("ingest: ran (input `recording recordings.csv` changed)"),
        "{out}"
    );
    assert!(
        out.contains("pca: ran (upstream output `ingest:postures.parquet` changed)"),
        "{out}"
    );
    assert!(
        out.contains("grasps: ran (upstream output `ingest:postures.parquet` changed)"),
        "{out}"
    );
}

#[test]
fn changing_only_one_layout_reruns_grasps_and_what_follows() {
    let p = Project::new();
    p.run(&[]);
    p.edit(
        "datasets/santello-synthetic/objects.toml",
        "[object.cherry]  # precision grasp, 20 mm\ncontacts = [",
        "[object.cherry]  # precision grasp, 20 mm\ncontacts = [\"ring.distal\", ",
    );
    let out = p.run(&[]);
    assert!(
        skipped(&out, "ingest")
            && skipped(&out, "pca")
            && ran(&out, "grasps")
            && ran(&out, "sweep"),
        "{out}"
    );
}

#[test]
fn status_and_dry_run_run_nothing() {
    let p = Project::new();
    let (_, out, _) = p.handsyn(&["status"]);
    assert!(out.contains("ingest: stale (never ran)"), "{out}");
    assert!(!p.reports().join("postures.parquet").exists());
    p.run(&[]);
    p.edit("pipelines/default.toml", "k_ss = 100.0", "k_ss = 50.0");
    let before = p.snapshot();
    let (ok, out, err) = p.handsyn(&["run", "--dry-run"]);
    assert!(ok, "{err}");
    assert!(
        out.contains("grasps: would run (parameter `k_ss` changed)") && skipped(&out, "pca"),
        "{out}"
    );
    let (_, st, _) = p.handsyn(&["status"]);
    assert!(
        st.contains("grasps: stale (parameter `k_ss` changed)"),
        "{st}"
    );
    assert_eq!(p.snapshot(), before, "status / dry run wrote something");
    let out = p.run(&[]);
    assert!(
        out.contains("grasps: ran (parameter `k_ss` changed)"),
        "{out}"
    );
}

#[test]
fn force_reruns_a_stage_and_only_what_its_new_outputs_change() {
    let p = Project::new();
    p.run(&[]);
    let before = p.snapshot();
    let out = p.run(&["--force", "pca"]);
    assert!(
        out.contains("pca: ran (forced)")
            && skipped(&out, "ingest")
            && skipped(&out, "grasps")
            && skipped(&out, "sweep"),
        "{out}"
    );
    let out = p.run(&["--force"]);
    assert!(
        ["ingest", "pca", "grasps", "sweep"]
            .iter()
            .all(|s| out.contains(&format!("{s}: ran (forced)"))),
        "{out}"
    );
    assert_eq!(
        p.snapshot(),
        before,
        "a forced rerun on the same inputs writes the same bytes"
    );
    let (ok, _, err) = p.handsyn(&["run", "--force", "plots"]);
    assert!(!ok && err.contains("--force plots: no such stage"), "{err}");
}

#[test]
fn a_modified_or_missing_output_is_rebuilt() {
    let p = Project::new();
    p.run(&[]);
    fs::remove_file(p.reports().join("variance.parquet")).unwrap();
    let out = p.run(&[]);
    assert!(
        out.contains("pca: ran (output variance.parquet is missing)"),
        "{out}"
    );
    fs::write(p.reports().join("grasps.parquet"), b"garbage").unwrap();
    let out = p.run(&[]);
    assert!(
        out.contains("grasps: ran (output grasps.parquet was modified)"),
        "{out}"
    );
}

#[test]
fn dag_shows_stages_inputs_and_outputs() {
    let p = Project::new();
    let (ok, out, _) = p.handsyn(&["dag"]);
    assert!(ok);
    for line in [
        "pca  ← ingest",
        "grasps  ← ingest",
        "    in:    recording recordings.csv",
        "    param: k_stru = 1.0",
        "    out:   grasps = grasps.parquet",
    ] {
        assert!(out.contains(line), "dag lacks {line:?}:\n{out}");
    }
}

#[test]
fn outputs_outside_the_reports_folder_are_rejected_before_anything_runs() {
    for bad in ["../escape.parquet", "/tmp/abs.parquet", "a/../../b.parquet"] {
        let p = Project::new();
        p.edit(
            "pipelines/default.toml",
            "k_ss = 100.0     # N·mm/rad, nominal",
            &format!("k_ss = 100.0\noutputs = {{ grasps = \"{bad}\" }}"),
        );
        let (ok, _, err) = p.handsyn(&["run"]);
        assert!(
            !ok && err.contains("stage[2].outputs.grasps")
                && err.contains("is outside the reports folder"),
            "{bad}: {err}"
        );
        assert!(!p.path("reports").exists(), "something ran for {bad}");
    }
}

#[test]
fn the_same_pipeline_runs_on_another_dataset() {
    let p = Project::new();
    copy_dir(
        &p.path("datasets/santello-synthetic"),
        &p.path("datasets/other"),
    );
    p.edit(
        "datasets/other/dataset.toml",
        "name = \"santello-synthetic\"",
        "name = \"other\"",
    );
    let out = p.run(&["--dataset", "datasets/other"]);
    assert!(ran(&out, "grasps"), "{out}");
    assert!(p.path("reports/other/grasps.parquet").exists());
    assert!(!p.reports().exists());
}

/// A larger dataset (57 objects × 5 trials × 1,400 samples, with time) so runs take a while.
fn big_project() -> Project {
    let p = Project::new();
    let src = fs::read_to_string(p.path("datasets/santello-synthetic/recordings.csv")).unwrap();
    let mut lines = src.lines();
    let header = lines
        .next()
        .unwrap()
        .replacen("object,trial,", "object,trial,time_s,", 1);
    let mut csv = String::with_capacity(60 << 20);
    csv.push_str(&header);
    csv.push('\n');
    for l in lines {
        let (a, rest) = l.split_once(',').unwrap();
        let (t, q) = rest.split_once(',').unwrap();
        for k in 0..1400 {
            csv.push_str(&format!("{a},{t},{:.3},{q}\n", k as f64 * 0.01));
        }
    }
    fs::write(p.path("datasets/santello-synthetic/recordings.csv"), csv).unwrap();
    p.edit(
        "datasets/santello-synthetic/dataset.toml",
        "rule = \"last-sample\"",
        "rule = \"final-window\"\nwindow_s = 0.5",
    );
    p
}

fn spawn_run(p: &Project, extra: &[&str]) -> std::process::Child {
    Command::new(env!("CARGO_BIN_EXE_handsyn"))
        .args(["run", "--quiet"])
        .args(extra)
        .current_dir(p.dir.path())
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap()
}

/// The lock lists only outputs that exist with the recorded hash.
fn assert_consistent(p: &Project) {
    let lock = p.reports().join("handsyn.lock");
    if !lock.exists() {
        return;
    }
    let text = fs::read_to_string(&lock).unwrap();
    let v: toml::Value = toml::from_str(&text).expect("lock parses");
    for (_, st) in v["stage"].as_table().unwrap() {
        for (out, h) in st["outputs"].as_table().unwrap() {
            let bytes = fs::read(p.reports().join(out))
                .unwrap_or_else(|_| panic!("lock lists missing output {out}"));
            use sha2::Digest;
            let got: String = sha2::Sha256::digest(&bytes)
                .iter()
                .map(|b| format!("{b:02x}"))
                .collect();
            assert_eq!(
                got,
                h.as_str().unwrap(),
                "{out} differs from its lock record"
            );
        }
    }
}

#[test]
fn a_killed_run_leaves_things_consistent_and_the_next_run_finishes_identically() {
    let reference = big_project();
    reference.run(&[]);
    let expected = reference.snapshot();

    let p = big_project();
    let mut interrupted = 0;
    // kill -9, and Ctrl-C (SIGINT, sent by the shell's kill) in turn
    for (i, delay_ms) in [30u64, 150, 400, 900, 1600, 250, 700].into_iter().enumerate() {
        let mut child = spawn_run(&p, &["--force"]);
        std::thread::sleep(Duration::from_millis(delay_ms));
        if child.try_wait().unwrap().is_none() {
            interrupted += 1;
        }
        if i % 2 == 0 {
            let _ = child.kill();
        } else {
            let sent = Command::new("sh")
                .args(["-c", &format!("kill -INT {}", child.id())])
                .status()
                .unwrap();
            assert!(sent.success() || child.try_wait().unwrap().is_some());
        }
        let _ = child.wait();
        assert_consistent(&p);
    }
    assert!(
        interrupted >= 4,
        "only {interrupted} kills landed mid-run: make the dataset bigger"
    );
    p.run(&[]);
    assert_consistent(&p);
    assert_eq!(
        p.snapshot(),
        expected,
        "after kills, outputs and lock differ from an uninterrupted run"
    );
    let temps: Vec<_> = common::files_below(&p.reports())
        .into_iter()
        .filter(|f| f.to_string_lossy().contains(".tmp-"))
        .collect();
    assert!(temps.is_empty(), "temporary files left: {temps:?}");
    // no checkpoints, no journal, no orphan: exactly the files of the uninterrupted run
    assert_eq!(all_files(&p), all_files(&reference), "leftovers after the kills");
}

#[test]
fn a_concurrent_run_stops_with_a_clear_message_or_waits() {
    let p = big_project();
    let mut first = spawn_run(&p, &[]);
    // wait until the first run holds the lock (its run-lock file exists and ingest is under way)
    let lockfile = p.reports().join(".handsyn.run");
    for _ in 0..200 {
        if lockfile.exists() {
            break;
        }
        std::thread::sleep(Duration::from_millis(5));
    }
    std::thread::sleep(Duration::from_millis(50));
    let (ok, _, err) = p.handsyn(&["run", "--quiet"]);
    // a shard beside a full run: refused, not left waiting in silence
    let (shard_ok, _, shard_err) = p.handsyn(&["sweep", "--shard", "1/2", "--quiet"]);
    let first_status = first.wait().unwrap();
    assert!(!shard_ok, "a shard went ahead beside a full run");
    assert!(shard_err.contains("a shard cannot run beside it") && shard_err.contains("--wait"), "{shard_err}");
    assert!(first_status.success());
    assert!(
        !ok,
        "a second run went ahead while the first held the dataset"
    );
    assert!(
        err.contains("another handsyn run is working on this dataset"),
        "{err}"
    );
    // with --wait, a second run waits for the first and then finds nothing to do
    let mut first = spawn_run(&p, &["--force"]);
    std::thread::sleep(Duration::from_millis(100));
    let second = p.run(&["--wait"]);
    assert!(first.wait().unwrap().success());
    assert!(second.contains("nothing to do"), "{second}");
    assert_consistent(&p);
}

#[test]
fn an_interrupted_sweep_resumes_from_its_checkpoints() {
    let p = Project::new();
    p.run(&[]);
    let lock: toml::Value =
        toml::from_str(&fs::read_to_string(p.reports().join("handsyn.lock")).unwrap()).unwrap();
    let fp = lock["stage"]["sweep"]["fingerprint"]
        .as_str()
        .unwrap()
        .to_string();
    assert!(
        !p.reports().join(".checkpoints").exists(),
        "checkpoints are removed once the run is committed"
    );
    // a checkpoint as an interrupted run of this very stage would have left it for the first
    // grasp, with one value marked so that its use shows in the report
    let out = p.run(&["--force", "sweep"]);
    assert!(!out.contains("resumed"), "{out}");
    let ds = handsyn::dataset::Dataset::load(&p.path("datasets/santello-synthetic")).unwrap();
    let ing = handsyn::dataset::ingest(&ds, &mut |_| {}).unwrap();
    let pca = handsyn::synergy::pca(&ing.pca_postures(), 15).unwrap();
    let s = nalgebra::DMatrix::from_fn(15, 15, |i, k| pca.synergies[k][i]);
    let g =
        &handsyn::stages::grasps::object_grasps(&ds.hand, &ds.layouts, &ing.object_means(), handsyn::grasp::Stiffness::NOMINAL)
            .unwrap()[0];
    let masks = handsyn::sweep::subsets(
        15,
        &[
            handsyn::sweep::SubsetFamily::NestedForward,
            handsyn::sweep::SubsetFamily::NestedBackward,
            handsyn::sweep::SubsetFamily::Singles,
        ],
    )
    .unwrap();
    let settings = handsyn::sweep::SweepSettings {
        costs: handsyn::grasp::Cost::ALL.to_vec(),
        f_min: 0.1,
        shortcuts: true,
        solver: handsyn::force::SolverSettings::dense(),
    };
    let mut r = handsyn::sweep::sweep_grasp(
        &g.matrices,
        &handsyn::stages::sweep_work::cones_of(g),
        &s,
        &masks,
        &settings,
    );
    r[0].margin = Some(12345.0);
    let dir = p.reports().join(".checkpoints").join(&fp[..16]);
    fs::create_dir_all(&dir).unwrap();
    // written as the sweep writes it: a subsets table of that one grasp; the same results under
    // the name of the second grasp are another grasp's, and are not taken
    let grasp = handsyn::stages::sweep_tables::GraspSweep {
        object: g.object.clone(),
        k_ss: 100.0,
        k_stru: 1.0,
        results: r,
    };
    for name in ["0-0.parquet", "0-1.parquet"] {
        let table = handsyn::stages::sweep_tables::subsets_table(std::slice::from_ref(&grasp), 15);
        let mut out = handsyn::report::Output::table(dir.join(name), table);
        let tmp = handsyn::report::write_temp(&mut out).unwrap();
        handsyn::report::commit(&[(tmp, dir.join(name))]).unwrap();
    }
    let out = p.run(&["--force", "sweep"]);
    assert!(
        out.contains("resumed 1 of 57 grasps from checkpoints"),
        "{out}"
    );
    let df = handsyn::report::read_parquet(&p.reports().join("subsets.parquet")).unwrap();
    assert_eq!(
        df.column("fc_margin_N").unwrap().f64().unwrap().get(0),
        Some(12345.0)
    );
    assert!(!p.reports().join(".checkpoints").exists());
}

/// Every file under the reports folder (hidden ones too, the run lock aside), relative.
fn all_files(p: &Project) -> Vec<String> {
    let mut v: Vec<String> = common::files_below(&p.reports())
        .into_iter()
        .filter(|f| !f.ends_with(".handsyn.run"))
        .map(|f| f.strip_prefix(p.reports()).unwrap().display().to_string())
        .collect();
    v.sort();
    v
}

#[test]
fn a_run_aborted_at_each_fragile_moment_of_its_commit_ends_after_one_rerun_as_if_never_aborted() {
    let p = Project::new();
    p.run(&[]);
    let expected = p.snapshot();
    let expected_files = all_files(&p);
    // μ changed, so that the aborted run's outputs differ from the ones in place
    let reference = Project::new();
    reference.edit("datasets/santello-synthetic/objects.toml", "\nmu = 1.5", "\nmu = 1.2");
    reference.run(&[]);
    let changed = reference.snapshot();
    assert_ne!(changed, expected);
    // staging: killed while the report's plots are written; journal-written, half-renamed,
    // renamed: killed inside the commit
    for moment in ["staging", "journal-written", "half-renamed", "renamed"] {
        let q = Project::new();
        q.run(&[]);
        q.edit("datasets/santello-synthetic/objects.toml", "\nmu = 1.5", "\nmu = 1.2");
        let out = Command::new(env!("CARGO_BIN_EXE_handsyn"))
            .args(["run", "--quiet"])
            .env("HANDSYN_ABORT_AT", moment)
            .current_dir(q.dir.path())
            .output()
            .unwrap();
        assert!(!out.status.success(), "{moment}: the run was not aborted");
        if moment == "staging" {
            // its temporary files and checkpoints aside, the folder is as it was
            let reports: Vec<_> = q
                .snapshot()
                .into_iter()
                .filter(|(name, _)| !name.contains(".tmp-") && !name.contains(".checkpoints"))
                .collect();
            assert!(reports == expected, "staging: the aborted run changed a report");
        }
        let again = q.run(&[]);
        if moment != "staging" {
            // the journal finished the commit before anything else: nothing left to compute
            assert!(again.contains("nothing to do"), "{moment}: {again}");
        }
        assert_consistent(&q);
        assert!(q.snapshot() == changed, "{moment}: reports differ from an unaborted run");
        assert_eq!(all_files(&q), expected_files, "{moment}: leftovers");
    }
}

#[test]
fn a_run_removes_what_the_lock_does_not_own_and_keeps_what_it_does() {
    let p = Project::new();
    p.run(&[]);
    let expected_files = all_files(&p);
    let dir = p.reports();
    for f in ["plots/.psi_f-x.svg.tmp-4242", ".subsets.parquet.tmp-77", "plots/psi_f-gone.svg", "old.parquet", ".checkpoints/0123456789abcdef/0-0.parquet"] {
        fs::create_dir_all(dir.join(f).parent().unwrap()).unwrap();
        fs::write(dir.join(f), "x").unwrap();
    }
    fs::create_dir_all(dir.join("slurm/logs")).unwrap();
    fs::write(dir.join("slurm/logs/shard-1.out"), "kept").unwrap();
    let out = p.run(&[]);
    assert!(out.contains("nothing to do"), "{out}");
    let mut with_slurm = expected_files.clone();
    with_slurm.push("slurm/logs/shard-1.out".into());
    with_slurm.sort();
    assert_eq!(all_files(&p), with_slurm);
}

#[test]
fn renaming_an_output_reruns_its_stage_writes_the_new_name_and_removes_the_old_one() {
    let p = Project::new();
    p.run(&[]);
    p.edit(
        "pipelines/default.toml",
        "name = \"sweep\"",
        "name = \"sweep\"\noutputs = { subsets = \"subsets-v2.parquet\" }",
    );
    let out = p.run(&[]);
    assert!(ran(&out, "sweep"), "{out}");
    assert!(out.contains("parameter `output.subsets` changed"), "{out}");
    assert!(p.reports().join("subsets-v2.parquet").exists());
    assert!(!p.reports().join("subsets.parquet").exists(), "the old name stays as an orphan");
    assert_consistent(&p);
}

#[test]
fn two_datasets_of_one_name_cannot_share_a_reports_folder_but_a_moved_dataset_keeps_its_own() {
    let p = Project::new();
    p.run(&[]);
    copy_dir(&p.path("datasets/santello-synthetic"), &p.path("datasets/twin"));
    let (ok, _, err) = p.handsyn(&["run", "--quiet", "--dataset", "datasets/twin"]);
    assert!(!ok, "a second dataset named santello-synthetic wrote into the first one's reports");
    assert!(err.contains("holds the reports of another dataset named `santello-synthetic`"), "{err}");
    // the first one moved away: its reports follow it
    fs::rename(p.path("datasets/santello-synthetic"), p.path("datasets/moved")).unwrap();
    p.run(&["--dataset", "datasets/twin"]);
    assert_consistent(&p);
}

/// A tmpfs mounted on a folder for the life of the value.
struct Tmpfs(PathBuf);

impl Tmpfs {
    fn mount(at: &Path, bytes: u64) -> Tmpfs {
        fs::create_dir_all(at).unwrap();
        let ok = Command::new("mount")
            .args(["-t", "tmpfs", "-o", &format!("size={bytes}"), "tmpfs"])
            .arg(at)
            .status()
            .unwrap()
            .success();
        assert!(ok, "cannot mount a tmpfs (this test needs root)");
        Tmpfs(at.to_path_buf())
    }
    fn resize(&self, bytes: u64) {
        let ok = Command::new("mount")
            .args(["-o", &format!("remount,size={bytes}")])
            .arg(&self.0)
            .status()
            .unwrap()
            .success();
        assert!(ok, "cannot resize the tmpfs");
    }
}

impl Drop for Tmpfs {
    fn drop(&mut self) {
        let _ = Command::new("umount").arg(&self.0).status();
    }
}

#[test]
#[ignore = "needs root (mounts a tmpfs); .ci/run runs it when it is root"]
fn a_run_that_fills_the_disk_fails_clearly_and_leaves_the_reports_and_no_checkpoints() {
    let reference = Project::new();
    reference.edit("datasets/santello-synthetic/objects.toml", "\nmu = 1.5", "\nmu = 1.2");
    reference.run(&[]);
    let changed = reference.snapshot();
    let changed_files = all_files(&reference);

    let p = Project::new();
    let disk = Tmpfs::mount(&p.path("reports"), 64 << 20);
    p.run(&[]);
    let before = p.snapshot();
    let before_files = all_files(&p);
    // room for about a fifth of what the next run stages
    let used: u64 = common::files_below(&p.path("reports"))
        .iter()
        .map(|f| fs::metadata(f).unwrap().len().div_ceil(4096) * 4096)
        .sum();
    disk.resize(used + (1 << 20));
    p.edit("datasets/santello-synthetic/objects.toml", "\nmu = 1.5", "\nmu = 1.2");
    let (ok, out, err) = p.handsyn(&["run", "--quiet"]);
    assert!(!ok, "the run fitted: {out}");
    assert!(err.contains("No space left on device"), "{err}");
    assert!(p.snapshot() == before, "a run that filled the disk changed the reports");
    assert_eq!(all_files(&p), before_files, "temporary files or checkpoints left: {err}");

    disk.resize(64 << 20);
    p.run(&[]);
    assert!(p.snapshot() == changed, "after room is made, the rerun differs from a clean run");
    assert_eq!(all_files(&p), changed_files);
}

#[test]
fn the_pipelines_solver_tolerances_reach_every_solve_and_rerun_the_sweep() {
    let f = common::fixture::Fixture::new();
    // force closure alone: the costs' solves depend on the force-closure duals' certificates,
    // so their count would move with the tolerances too
    let sweep = "name = \"grasps\"\n[[stage]]\nname = \"sweep\"\ncosts = []\nsubsets = [\"singles\", \"nested-forward\"]\n";
    f.edit("p.toml", "name = \"grasps\"\n", sweep);
    let iterations = |f: &common::fixture::Fixture| -> (u64, usize) {
        let t = handsyn::report::read_parquet(&f.path("reports/bad/subsets.parquet")).unwrap();
        let it = t.column("iterations").unwrap().u32().unwrap().clone();
        let st = t.column("fc_status").unwrap().str().unwrap().clone();
        let solved = (0..t.height()).filter(|&i| st.get(i) == Some("optimal")).count();
        ((0..t.height()).map(|i| it.get(i).unwrap() as u64).sum(), solved)
    };
    let (ok, err) = f.run();
    assert!(ok, "{err}");
    let (tight, solved) = iterations(&f);
    assert!(solved > 0, "no force-closure program solved");
    // looser stopping rules: the sweep reruns (its fingerprint holds them) and every solve
    // stops earlier, with the same statuses
    f.edit(
        "p.toml",
        "subsets = [\"singles\", \"nested-forward\"]\n",
        "subsets = [\"singles\", \"nested-forward\"]\ntolerances = { feas = 1e-5, gap_abs = 1e-5, gap_rel = 1e-5 }\n",
    );
    let (ok, err) = f.run();
    assert!(ok, "{err}");
    let (loose, solved_loose) = iterations(&f);
    assert_eq!(solved_loose, solved);
    assert!(loose < tight, "{loose} iterations at 1e-5 against {tight} at the defaults");
}
