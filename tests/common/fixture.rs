//! A throw-away project for tests of bad input: hand, profile, a dataset of 20 synthetic
//! trials, a pipeline; edits, runs, and what the run left under reports/.

use std::fs;
use std::path::PathBuf;

/// A throw-away project: hand, profile, a dataset `ds/` of 20 synthetic trials with time, and
/// a pipeline `p.toml` writing to `reports/`.
pub struct Fixture {
    pub dir: tempfile::TempDir,
}

const DATASET_TOML: &str = r#"
name = "bad"
hand = "../paradigmatic.toml"
profile = "../model-15.toml"
recordings = ["rec.csv"]
[posture]
rule = "last-sample"
"#;

impl Fixture {
    pub fn new() -> Fixture {
        let dir = tempfile::tempdir().unwrap();
        let root = super::root();
        fs::copy(
            root.join("datasets/hands/paradigmatic.toml"),
            dir.path().join("paradigmatic.toml"),
        )
        .unwrap();
        fs::copy(
            root.join("datasets/profiles/model-15.toml"),
            dir.path().join("model-15.toml"),
        )
        .unwrap();
        fs::create_dir(dir.path().join("ds")).unwrap();
        fs::write(dir.path().join("ds/dataset.toml"), DATASET_TOML).unwrap();
        // 20 trials of the synthetic data, with a time column added
        let src =
            fs::read_to_string(root.join("datasets/santello-synthetic/recordings.csv")).unwrap();
        let mut lines = src.lines();
        let header = lines
            .next()
            .unwrap()
            .replacen("object,trial,", "object,trial,time_s,", 1);
        let mut csv = header + "\n";
        for (i, l) in lines.take(20).enumerate() {
            let (a, b) = l.split_once(',').unwrap();
            let (t, rest) = b.split_once(',').unwrap();
            csv += &format!("{a},{t},{}.0,{rest}\n", i);
        }
        fs::write(dir.path().join("ds/rec.csv"), csv).unwrap();
        fs::write(dir.path().join("p.toml"), "name = \"t\"\ndataset = \"ds\"\nreports = \"reports\"\n[[stage]]\nname = \"ingest\"\n[[stage]]\nname = \"pca\"\n[[stage]]\nname = \"grasps\"\n").unwrap();
        Fixture { dir }
    }

    pub fn path(&self, rel: &str) -> PathBuf {
        self.dir.path().join(rel)
    }

    /// Replaces `from` by `to` in a file (must occur).
    pub fn edit(&self, rel: &str, from: &str, to: &str) -> &Self {
        let p = self.path(rel);
        let s = fs::read_to_string(&p).unwrap();
        assert!(s.contains(from), "{rel} lacks {from:?}");
        fs::write(&p, s.replacen(from, to, 1)).unwrap();
        self
    }

    /// Replaces field `col` (0-based) of CSV line `line` (1-based, header = 1).
    pub fn set_field(&self, line: usize, col: usize, value: &str) -> &Self {
        let p = self.path("ds/rec.csv");
        let s = fs::read_to_string(&p).unwrap();
        let out: Vec<String> = s
            .lines()
            .enumerate()
            .map(|(i, l)| {
                if i + 1 == line {
                    let mut f: Vec<&str> = l.split(',').collect();
                    f[col] = value;
                    f.join(",")
                } else {
                    l.to_string()
                }
            })
            .collect();
        fs::write(&p, out.join("\n") + "\n").unwrap();
        self
    }

    /// Runs the pipeline; returns (success, stderr).
    pub fn run(&self) -> (bool, String) {
        let out = super::handsyn(self.dir.path(), &["run", "p.toml", "--quiet"]);
        (
            out.status.success(),
            String::from_utf8_lossy(&out.stderr).into_owned(),
        )
    }

    /// Files under reports/ but the run lock (`.handsyn.run`, an empty file the OS locks).
    pub fn reports_left(&self) -> Vec<PathBuf> {
        super::files_below(&self.path("reports"))
            .into_iter()
            .filter(|p| !p.ends_with(".handsyn.run"))
            .collect()
    }
}

/// Runs and checks: failure, every `needle` in the message, no file under reports/.
pub fn fails_with(f: &Fixture, needles: &[&str]) {
    let (ok, err) = f.run();
    assert!(!ok, "expected failure, got success; stderr: {err}");
    for n in needles {
        assert!(err.contains(n), "message lacks {n:?}:\n{err}");
    }
    assert!(
        f.reports_left().is_empty(),
        "reports left behind: {:?}",
        f.reports_left()
    );
}

