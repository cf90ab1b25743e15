//! The sweep on a real Slurm: `handsyn submit slurm` runs prepare, a 4-shard job array and the
//! merge (afterok) of the quick pipeline, and the merged reports equal a single-machine run's,
//! byte for byte; a cancelled shard, resubmitted, gives the same bytes.
//!
//! Needs a running cluster (`SLURM_CONF` naming its configuration): `.ci/run` starts a
//! single-node one with `.ci/slurm-up` and runs these with `cargo test --test slurm --
//! --ignored --test-threads=1`.

mod common;

use common::ok;

use std::path::{Path, PathBuf};
use std::process::Command;
use std::time::{Duration, Instant};

fn slurm(program: &str, args: &[&str]) -> String {
    ok(Command::new(program)
        .args(args)
        .output()
        .expect("Slurm's client runs"))
}

/// `key=value` of `scontrol show job -o ID`, or None once the job is gone.
fn job_field(id: &str, key: &str) -> Option<String> {
    let out = Command::new("scontrol")
        .args(["show", "job", "-o", id])
        .output()
        .ok()?;
    let text = String::from_utf8_lossy(&out.stdout).into_owned();
    text.split_whitespace()
        .find_map(|kv| kv.strip_prefix(&format!("{key}=")).map(String::from))
}

/// Waits until `done(state, reason)` holds for the job (5 minutes at most).
fn wait_for(id: &str, what: &str, done: &dyn Fn(&str, &str) -> bool, logs: &Path) -> String {
    let t = Instant::now();
    loop {
        let state = job_field(id, "JobState").unwrap_or_default();
        let reason = job_field(id, "Reason").unwrap_or_default();
        if done(&state, &reason) {
            return state;
        }
        if t.elapsed() > Duration::from_secs(300) {
            panic!(
                "job {id} not {what} after 5 min (state {state}, reason {reason}); logs:\n{}",
                dump_logs(logs)
            );
        }
        std::thread::sleep(Duration::from_millis(500));
    }
}

fn finished(state: &str, _: &str) -> bool {
    matches!(
        state,
        "COMPLETED" | "FAILED" | "CANCELLED" | "TIMEOUT" | "NODE_FAIL" | "OUT_OF_MEMORY"
    )
}

fn dump_logs(dir: &Path) -> String {
    common::files_below(dir)
        .iter()
        .map(|p| {
            format!(
                "== {}\n{}",
                p.display(),
                std::fs::read_to_string(p).unwrap_or_default()
            )
        })
        .collect()
}

/// Job ids from the submission record.
fn submission(reports: &Path) -> serde_json::Value {
    let p = reports.join("santello-synthetic/slurm/submission.json");
    serde_json::from_str(&std::fs::read_to_string(&p).unwrap()).unwrap()
}

fn id(v: &serde_json::Value, key: &str) -> String {
    v[key].as_str().unwrap().to_string()
}

fn submit(reports: &Path, extra: &[&str]) -> String {
    let mut args = vec![
        "submit",
        "slurm",
        common::QUICK,
        "--shards",
        "4",
        "--reports",
        reports.to_str().unwrap(),
    ];
    args.extend_from_slice(extra);
    ok(common::handsyn(&common::root(), &args))
}

fn assert_same_reports(single: &Path, cluster: &Path) {
    let rel = |d: &Path| -> Vec<PathBuf> {
        common::files_below(d)
            .into_iter()
            .filter(|p| {
                !p.ends_with(".handsyn.run") && !p.components().any(|c| c.as_os_str() == "slurm")
            })
            .map(|p| p.strip_prefix(d).unwrap().to_path_buf())
            .collect()
    };
    let a = rel(single);
    assert_eq!(a, rel(cluster));
    assert!(a.iter().any(|p| p.ends_with("subsets.parquet")), "{a:?}");
    for r in &a {
        assert_eq!(
            std::fs::read(single.join(r)).unwrap(),
            std::fs::read(cluster.join(r)).unwrap(),
            "{}",
            r.display()
        );
    }
}

fn single_machine() -> tempfile::TempDir {
    let d = tempfile::tempdir().unwrap();
    ok(common::handsyn(
        &common::root(),
        &[
            "run",
            common::QUICK,
            "--quiet",
            "--reports",
            d.path().to_str().unwrap(),
        ],
    ));
    d
}

#[test]
#[ignore = "needs a running Slurm (SLURM_CONF): .ci/run starts one"]
fn job_array_and_merge_give_the_single_machine_bytes() {
    let single = single_machine();
    let cluster = tempfile::tempdir().unwrap();
    let out = submit(cluster.path(), &[]);
    assert!(out.contains("submitted: prepare job"), "{out}");
    let sub = submission(cluster.path());
    let logs = cluster.path().join("santello-synthetic/slurm/logs");
    // the merge waits on the array, which waits on prepare
    let dep = job_field(&id(&sub, "merge"), "Dependency").unwrap_or_default();
    assert!(
        dep.contains(&format!("afterok:{}", id(&sub, "array"))),
        "{dep}"
    );
    let state = wait_for(&id(&sub, "merge"), "finished", &finished, &logs);
    assert_eq!(state, "COMPLETED", "{}", dump_logs(&logs));
    for k in 1..=4 {
        let task = format!("{}_{k}", id(&sub, "array"));
        assert_eq!(
            job_field(&task, "JobState").as_deref(),
            Some("COMPLETED"),
            "{task}"
        );
    }
    assert_same_reports(single.path(), cluster.path());
    assert!(!cluster.path().join("santello-synthetic/shards").exists());
}

#[test]
#[ignore = "needs a running Slurm (SLURM_CONF): .ci/run starts one"]
fn a_cancelled_shard_resubmitted_gives_the_same_bytes() {
    let single = single_machine();
    let cluster = tempfile::tempdir().unwrap();
    submit(cluster.path(), &[]);
    let sub = submission(cluster.path());
    let logs = cluster.path().join("santello-synthetic/slurm/logs");
    let (array, merge) = (id(&sub, "array"), id(&sub, "merge"));
    // shard 2 is cancelled (still waiting for prepare, or running)
    slurm("scancel", &[&format!("{array}_2")]);
    // the other shards finish; the merge can then never start: its dependency failed
    for k in [1, 3, 4] {
        let s = wait_for(&format!("{array}_{k}"), "finished", &finished, &logs);
        assert_eq!(s, "COMPLETED", "{}", dump_logs(&logs));
    }
    wait_for(
        &merge,
        "blocked",
        &|state, reason| state == "PENDING" && reason == "DependencyNeverSatisfied",
        &logs,
    );
    assert!(!cluster
        .path()
        .join("santello-synthetic/subsets.parquet")
        .exists());
    let out = submit(cluster.path(), &["--resubmit", "2"]);
    assert!(out.contains("resubmitted shard 2"), "{out}");
    let sub = submission(cluster.path());
    let new_merge = id(&sub, "merge");
    assert_ne!(new_merge, merge);
    let state = wait_for(&new_merge, "finished", &finished, &logs);
    assert_eq!(state, "COMPLETED", "{}", dump_logs(&logs));
    // the old merge was cancelled, not left pending
    assert!(job_field(&merge, "JobState").is_none_or(|s| s == "CANCELLED"));
    assert_same_reports(single.path(), cluster.path());
}

#[test]
fn dry_run_prints_the_scripts_and_submits_nothing() {
    let d = tempfile::tempdir().unwrap();
    let out = submit(
        d.path(),
        &[
            "--dry-run",
            "--partition",
            "short",
            "--time",
            "10:00",
            "--cpus",
            "2",
        ],
    );
    assert!(out.contains("#SBATCH --array=1-4"), "{out}");
    assert!(out.contains("--shard \"$SLURM_ARRAY_TASK_ID/4\""), "{out}");
    assert!(
        out.contains("--dependency=afterok:$A merge.sbatch"),
        "{out}"
    );
    assert!(out.contains("#SBATCH --partition=short") && out.contains("#SBATCH --time=10:00"));
    assert!(out.contains(env!("CARGO_BIN_EXE_handsyn")), "{out}");
    assert!(
        common::files_below(d.path()).is_empty(),
        "dry run wrote files"
    );
}
