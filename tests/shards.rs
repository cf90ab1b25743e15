//! Sharded sweeps (`handsyn sweep --prepare | --shard K/N | --merge`): the merged reports are
//! the single-machine ones byte for byte, and the merge refuses missing, duplicated, altered or
//! inconsistent parts with a message naming them, writing nothing.

mod common;

use common::ok;

use std::path::{Path, PathBuf};

fn failed(out: std::process::Output) -> String {
    assert!(
        !out.status.success(),
        "expected failure: {}",
        String::from_utf8_lossy(&out.stdout)
    );
    String::from_utf8_lossy(&out.stderr).into_owned()
}

/// `handsyn <args…> PIPELINE --reports DIR --quiet`, from the repository root (the quick
/// pipeline unless another is given).
fn handsyn(args: &[&str], pipeline: Option<&Path>, reports: &Path) -> std::process::Output {
    let mut a: Vec<String> = args.iter().map(|s| s.to_string()).collect();
    a.push(pipeline.map_or(common::QUICK.into(), |p| p.display().to_string()));
    a.extend([
        "--reports".into(),
        reports.display().to_string(),
        "--quiet".into(),
    ]);
    let refs: Vec<&str> = a.iter().map(String::as_str).collect();
    common::handsyn(&common::root(), &refs)
}

fn shard(k: usize, n: usize, pipeline: Option<&Path>, reports: &Path) -> std::process::Output {
    let s = format!("{k}/{n}");
    handsyn(&["sweep", "--shard", &s], pipeline, reports)
}

/// Every file of a run's reports (not the run lock), relative.
fn report_files(dir: &Path) -> Vec<PathBuf> {
    common::files_below(dir)
        .into_iter()
        .filter(|p| !p.ends_with(".handsyn.run"))
        .map(|p| p.strip_prefix(dir).unwrap().to_path_buf())
        .collect()
}

fn prepared_with_parts(n: usize) -> tempfile::TempDir {
    let d = tempfile::tempdir().unwrap();
    ok(handsyn(&["sweep", "--prepare"], None, d.path()));
    for k in 1..=n {
        ok(shard(k, n, None, d.path()));
    }
    d
}

fn shards_dir(d: &tempfile::TempDir) -> PathBuf {
    d.path().join("santello-synthetic/shards")
}

#[test]
fn four_shards_merge_to_the_single_machine_bytes() {
    let single = tempfile::tempdir().unwrap();
    ok(handsyn(&["run"], None, single.path()));
    let sharded = tempfile::tempdir().unwrap();
    let out = ok(handsyn(&["sweep", "--prepare"], None, sharded.path()));
    assert!(
        !out.contains("sweep:") && out.contains("grasps: ran"),
        "{out}"
    );
    // shards in any order, any time: here backwards
    let mut rows = 0;
    for k in (1..=4).rev() {
        let out = ok(shard(k, 4, None, sharded.path()));
        let r: usize = out
            .split(" rows")
            .next()
            .and_then(|s| s.rsplit(' ').next())
            .and_then(|s| s.parse().ok())
            .unwrap_or_else(|| panic!("row count in {out}"));
        assert!(r > 0, "{out}");
        rows += r;
    }
    // the quick pipeline's sweep: 42 subsets of each of 57 objects at one stiffness point
    assert_eq!(rows, 42 * 57);
    let out = ok(handsyn(&["sweep", "--merge"], None, sharded.path()));
    assert!(out.contains("merged 4 parts"), "{out}");
    assert!(out.contains("report: ran"), "{out}");
    assert!(
        !shards_dir(&sharded).exists(),
        "parts are removed once merged"
    );
    let a = report_files(single.path());
    assert_eq!(a, report_files(sharded.path()));
    assert!(a.len() > 100, "{a:?}");
    for rel in &a {
        assert_eq!(
            std::fs::read(single.path().join(rel)).unwrap(),
            std::fs::read(sharded.path().join(rel)).unwrap(),
            "{}",
            rel.display()
        );
    }
    // merged means up to date: a run afterwards does nothing
    let out = ok(handsyn(&["run"], None, sharded.path()));
    assert!(out.contains("nothing to do"), "{out}");
}

#[test]
fn shard_needs_the_stages_before_it() {
    let d = tempfile::tempdir().unwrap();
    let err = failed(shard(1, 2, None, d.path()));
    assert!(
        err.contains("stage ingest is not up to date") && err.contains("--prepare"),
        "{err}"
    );
    for bad in ["0/4", "5/4", "x/4", "3"] {
        let err = failed(handsyn(&["sweep", "--shard", bad], None, d.path()));
        assert!(err.contains("--shard"), "{bad}: {err}");
    }
}

fn merge_refuses(d: &tempfile::TempDir, needle: &str) {
    let err = failed(handsyn(&["sweep", "--merge"], None, d.path()));
    assert!(err.contains(needle), "expected `{needle}` in: {err}");
    // nothing half-written: no sweep reports, parts kept
    let ds = d.path().join("santello-synthetic");
    assert!(!ds.join("subsets.parquet").exists());
    assert!(!ds.join("summary.parquet").exists());
    assert!(shards_dir(d).exists());
}

#[test]
fn merge_refuses_a_missing_part() {
    let d = prepared_with_parts(4);
    std::fs::remove_file(shards_dir(&d).join("part-0003-of-0004.json")).unwrap();
    merge_refuses(&d, "missing parts: shard 3 of 4");
    let d = tempfile::tempdir().unwrap();
    ok(handsyn(&["sweep", "--prepare"], None, d.path()));
    let err = failed(handsyn(&["sweep", "--merge"], None, d.path()));
    assert!(err.contains("no parts to merge"), "{err}");
}

#[test]
fn merge_refuses_a_duplicated_part() {
    let d = prepared_with_parts(3);
    let s = shards_dir(&d);
    std::fs::copy(
        s.join("part-0002-of-0003.json"),
        s.join("part-0002-of-0003 (copy).json"),
    )
    .unwrap();
    merge_refuses(&d, "shard 2 of 3 is duplicated");
}

#[test]
fn merge_refuses_parts_of_another_shard_count() {
    let d = prepared_with_parts(2);
    ok(shard(1, 3, None, d.path()));
    merge_refuses(&d, "parts of different shard counts");
}

#[test]
fn merge_refuses_an_altered_part() {
    let d = prepared_with_parts(2);
    let p = shards_dir(&d).join("part-0001-of-0002.parquet");
    let mut bytes = std::fs::read(&p).unwrap();
    let mid = bytes.len() / 2;
    bytes[mid] ^= 0x55;
    std::fs::write(&p, bytes).unwrap();
    merge_refuses(&d, "does not match the manifest");
}

#[test]
fn merge_refuses_a_part_computed_with_other_parameters() {
    let d = prepared_with_parts(2);
    // the same pipeline with another f_min: same upstream stages, another sweep fingerprint
    let text = std::fs::read_to_string(common::root().join(common::QUICK))
        .unwrap()
        .replace(
            "../datasets/santello-synthetic",
            &common::root()
                .join("datasets/santello-synthetic")
                .display()
                .to_string(),
        )
        .replace("f_min = 0.1 ", "f_min = 0.2 ");
    assert!(text.contains("f_min = 0.2"));
    let other = d.path().join("other.toml");
    std::fs::write(&other, text).unwrap();
    ok(shard(2, 2, Some(&other), d.path()));
    merge_refuses(
        &d,
        "shard 2 of 2 was computed from different inputs or parameters",
    );
    // rerunning that shard with the run's own pipeline repairs it
    ok(shard(2, 2, None, d.path()));
    let out = ok(handsyn(&["sweep", "--merge"], None, d.path()));
    assert!(out.contains("merged 2 parts"), "{out}");
}
