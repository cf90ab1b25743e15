//! Recordings as researchers have them: MATLAB MAT-files in the Ninapro layout (Level 5,
//! compressed or not, either byte order, MATLAB's compact storage of integral doubles),
//! Parquet, and CSV, give the same reports; raw sensor values through a per-subject
//! calibration file give the reports of the calibrated angles; and every bad file is a clear
//! error naming the file and the variable, with nothing written.
//!
//! Two independent writers make the MAT-files: SciPy's `savemat` (the committed fixtures under
//! datasets/ninapro-example, made by make.py there, with their CSV twin written by Python), and the
//! test writer in tests/common/mat.rs.

mod common;

use std::fs;
use std::path::{Path, PathBuf};

use common::mat::{write_mat, Stored, Var};
use handsyn::report::table::{Column, Table};

const SENSORS: [&str; 22] = [
    "T_ROT", "T_MCP", "T_IP", "TI_ABD", "I_MCP", "I_PIP", "I_DIP", "M_MCP", "M_PIP", "M_DIP", "MI_ABD", "R_MCP",
    "R_PIP", "R_DIP", "RM_ABD", "L_MCP", "L_PIP", "L_DIP", "LR_ABD", "PALM_ARCH", "W_PITCH", "W_YAW",
];

/// The `[mat]` table of the Ninapro layout, with datasets/ninapro-example's grasp names.
const MAT_LAYOUT: &str = r#"
[mat]
samples = "glove"
object = "restimulus"
trial = "rerepetition"
subject = "subject"
rate_hz = 100
skip = [0]
[mat.objects]
1 = "large_diameter"
2 = "small_diameter"
3 = "medium_wrap"
4 = "tripod"
5 = "lateral"
"#;

/// A project folder: `ds/dataset.toml` over `recordings` (paths relative to ds/), with the
/// repository's hand and the cyberglove-22 profile, `extra` appended; an ingest-only pipeline
/// `ingest.toml` and the quick pipeline's stages in `p.toml`.
fn project(dir: &Path, recordings: &[&str], posture: &str, extra: &str) {
    let root = common::root();
    fs::create_dir_all(dir.join("ds")).unwrap();
    let list: Vec<String> = recordings.iter().map(|r| format!("{r:?}")).collect();
    let toml = format!(
        "name = \"np\"\nhand = {:?}\nprofile = {:?}\nrecordings = [{}]\n[posture]\n{posture}\n{extra}",
        root.join("datasets/hands/paradigmatic.toml"),
        root.join("datasets/profiles/cyberglove-22.toml"),
        list.join(", ")
    );
    fs::write(dir.join("ds/dataset.toml"), toml).unwrap();
    fs::write(dir.join("ingest.toml"), "name = \"i\"\ndataset = \"ds\"\nreports = \"reports\"\n[[stage]]\nname = \"ingest\"\n").unwrap();
    let quick = fs::read_to_string(root.join(common::QUICK)).unwrap();
    let stages = &quick[quick.find("[[stage]]").unwrap()..];
    fs::write(dir.join("p.toml"), format!("name = \"q\"\ndataset = \"ds\"\nreports = \"reports\"\n{stages}")).unwrap();
}

fn run(dir: &Path, pipeline: &str) -> (bool, String) {
    let out = common::handsyn(dir, &["run", pipeline, "--quiet"]);
    (out.status.success(), String::from_utf8_lossy(&out.stderr).into_owned())
}

fn read(path: PathBuf) -> Vec<u8> {
    fs::read(&path).unwrap_or_else(|e| panic!("{}: {e}", path.display()))
}

/// Every report file (relative path → bytes) but those that name the recordings: the lock
/// (fingerprints of the input files), the data check's locations and the page that shows them.
fn reports(dir: &Path) -> Vec<(String, Vec<u8>)> {
    let base = dir.join("reports/np");
    let mut out: Vec<(String, Vec<u8>)> = common::files_below(&base)
        .into_iter()
        .map(|p| (p.strip_prefix(&base).unwrap().display().to_string(), p))
        .filter(|(rel, _)| !["handsyn.lock", ".handsyn.run", "quality.parquet", "index.html"].contains(&rel.as_str()))
        .map(|(rel, p)| (rel, read(p)))
        .collect();
    out.sort();
    out
}

fn assert_same_reports(a: &Path, b: &Path, what: &str) {
    let (ra, rb) = (reports(a), reports(b));
    assert!(ra.len() > 10, "{what}: only {} report files", ra.len());
    let names = |r: &[(String, Vec<u8>)]| r.iter().map(|x| x.0.clone()).collect::<Vec<_>>();
    assert_eq!(names(&ra), names(&rb), "{what}: the report files differ");
    for ((name, x), (_, y)) in ra.iter().zip(&rb) {
        assert!(x == y, "{what}: {name} differs");
    }
}

#[test]
fn scipy_written_mat_files_and_a_pyarrow_parquet_file_read_as_their_csv_twin() {
    let data = common::root().join("datasets/ninapro-example");
    let tmp = tempfile::tempdir().unwrap();
    let mut outputs = Vec::new();
    for (name, rec, extra) in [
        ("csv", "S1_E3_A1.csv", ""),
        ("mat", "S1_E3_A1.mat", MAT_LAYOUT),
        ("v6", "S1_E3_A1_v6.mat", MAT_LAYOUT),
        // pyarrow's: integer subject and trial, dictionary-coded objects, 3 row groups
        ("parquet", "S1_E3_A1.parquet", ""),
    ] {
        let dir = tmp.path().join(name);
        project(&dir, &[data.join(rec).to_str().unwrap()], "rule = \"every-sample\"", extra);
        let (ok, err) = run(&dir, "ingest.toml");
        assert!(ok, "{name}: {err}");
        let samples = read(dir.join("reports/np/samples.parquet"));
        let postures = read(dir.join("reports/np/postures.parquet"));
        outputs.push((name, samples, postures));
    }
    for (name, samples, postures) in &outputs[1..] {
        assert!(samples == &outputs[0].1, "{name}: samples.parquet differs from the CSV's");
        // (postures.parquet's bytes equal too: the same trials, postures and names)
        assert!(postures == &outputs[0].2, "{name}: postures.parquet differs from the CSV's");
    }
    // and what they hold: 15 trials of 20 samples, subject "1", the grasp names, time i / 100 s
    let t = handsyn::report::read_parquet(&tmp.path().join("mat/reports/np/samples.parquet")).unwrap();
    assert_eq!(t.height(), 300);
    let trials = handsyn::report::read_parquet(&tmp.path().join("mat/reports/np/postures.parquet")).unwrap();
    let objects: Vec<String> = trials.column("object").unwrap().str().unwrap().iter().flatten().map(str::to_owned).collect();
    assert!(objects.contains(&"large_diameter".to_string()) && objects.contains(&"small_diameter".to_string()), "{objects:?}");
    let time = t.column("t_s").unwrap().f64().unwrap();
    // the first grasp sample is sample 8 (after 8 rest samples): 0.08 s
    assert_eq!(time.get(0), Some(8.0 / 100.0));
}

/// One subject's generated recording: per (label, repetition) run, `LEN` samples of 22
/// sensors in degrees, after `REST` rest samples; values column-major (N × 22).
struct Recording {
    subject: u32,
    glove: Vec<f64>,
    labels: Vec<f64>,
    reps: Vec<f64>,
    n: usize,
}

const LEN: usize = 12;
const REST: usize = 5;

fn generate(subject: u32, seed: u64) -> Recording {
    let mut rng = handsyn::random::SplitMix64::new(seed);
    let mut rows: Vec<[f64; 22]> = Vec::new();
    let (mut labels, mut reps) = (Vec::new(), Vec::new());
    // a mid-range hand in cyberglove-22's convention (deg), inside the paradigmatic limits
    let base = [40.0, 10.0, 20.0, -20.0, 40.0, 50.0, 30.0, 45.0, 55.0, 35.0, 15.0, 45.0, 50.0, 30.0, 10.0, 40.0, 45.0, 30.0, 10.0, 10.0, 5.0, 2.0];
    let rest = |rows: &mut Vec<[f64; 22]>, labels: &mut Vec<f64>, reps: &mut Vec<f64>, rng: &mut handsyn::random::SplitMix64| {
        for _ in 0..REST {
            rows.push(std::array::from_fn(|j| base[j] * 0.2 + rng.uniform()));
            labels.push(0.0);
            reps.push(0.0);
        }
    };
    rest(&mut rows, &mut labels, &mut reps, &mut rng);
    for rep in 1..=3 {
        for label in 1..=5 {
            let posture: [f64; 22] = std::array::from_fn(|j| base[j] * (0.7 + 0.1 * label as f64) + 10.0 * (rng.uniform() - 0.5));
            for _ in 0..LEN {
                // two decimals, as a glove's driver prints them
                rows.push(std::array::from_fn(|j| ((posture[j] + rng.uniform() - 0.5) * 100.0).round() / 100.0));
                labels.push(label as f64);
                reps.push(rep as f64);
            }
            rest(&mut rows, &mut labels, &mut reps, &mut rng);
        }
    }
    let n = rows.len();
    let glove = (0..22).flat_map(|j| rows.iter().map(move |r| r[j])).collect();
    Recording { subject, glove, labels, reps, n }
}

/// The grasp names of `MAT_LAYOUT` (and of datasets/ninapro-example), by label.
const NAMES: [&str; 5] = ["large_diameter", "small_diameter", "medium_wrap", "tripod", "lateral"];

impl Recording {
    fn value(&self, i: usize, j: usize) -> f64 {
        self.glove[j * self.n + i]
    }

    /// The grasp samples as long-form rows: subject, object, trial, time, 22 sensors.
    fn rows(&self) -> impl Iterator<Item = (usize, String, u32, f64)> + '_ {
        (0..self.n).filter(|&i| self.labels[i] != 0.0).map(|i| {
            (i, NAMES[self.labels[i] as usize - 1].to_string(), self.reps[i] as u32, i as f64 / 100.0)
        })
    }

    fn csv(&self, header: bool) -> String {
        let mut s = String::new();
        if header {
            s += &format!("subject,object,trial,time_s,{}\n", SENSORS.join(","));
        }
        for (i, object, trial, t) in self.rows() {
            s += &format!("{},{object},{trial},{t}", self.subject);
            for j in 0..22 {
                s += &format!(",{}", self.value(i, j));
            }
            s += "\n";
        }
        s
    }

    fn parquet(&self, path: &Path) {
        let rows: Vec<_> = self.rows().collect();
        let mut cols = vec![
            Column::new("subject", rows.iter().map(|_| Some(self.subject.to_string())).collect::<Vec<_>>()),
            Column::new("object", rows.iter().map(|r| Some(r.1.clone())).collect::<Vec<_>>()),
            // an integer key column: its text is the number's
            Column::new("trial", rows.iter().map(|r| r.2).collect::<Vec<u32>>()),
            Column::new("time_s", rows.iter().map(|r| r.3).collect::<Vec<f64>>()),
        ];
        for (j, s) in SENSORS.iter().enumerate() {
            cols.push(Column::new(*s, rows.iter().map(|r| self.value(r.0, j)).collect::<Vec<f64>>()));
        }
        let mut out = handsyn::report::Output::table(path.to_path_buf(), Table::new(rows.len(), cols));
        let tmp = handsyn::report::write_temp(&mut out).unwrap();
        fs::rename(tmp, path).unwrap();
    }

    /// As a MAT-file; `compact`: labels stored as MATLAB stores integral doubles (miUINT8,
    /// miINT16) and the subject as an int32 scalar.
    fn mat(&self, path: &Path, compressed: bool, big: bool, compact: bool) {
        let subject = [self.subject as f64];
        let emg = vec![0.25; self.n * 4];
        let (label_store, rep_store) = if compact { (Stored::U8, Stored::I16) } else { (Stored::Double, Stored::Double) };
        let vars = [
            Var::double("emg", [self.n, 4], &emg),
            Var::double("glove", [self.n, 22], &self.glove),
            Var { name: "restimulus", class: 6, dims: [self.n, 1], values: &self.labels, stored: label_store, imag: None },
            Var { name: "rerepetition", class: 6, dims: [self.n, 1], values: &self.reps, stored: rep_store, imag: None },
            Var { name: "subject", class: if compact { 12 } else { 6 }, dims: [1, 1], values: &subject, stored: if compact { Stored::I32 } else { Stored::Double }, imag: None },
        ];
        write_mat(path, &vars, compressed, big);
    }
}

#[test]
fn the_same_recordings_as_csv_parquet_and_mat_files_give_byte_identical_reports() {
    let tmp = tempfile::tempdir().unwrap();
    let subjects = [generate(1, 11), generate(2, 22)];
    let posture = "rule = \"last-sample\"";
    // CSV: one long file
    let csv_dir = tmp.path().join("csv");
    fs::create_dir_all(&csv_dir).unwrap();
    let text = subjects[0].csv(true) + &subjects[1].csv(false);
    fs::create_dir_all(csv_dir.join("ds")).unwrap();
    fs::write(csv_dir.join("ds/rec.csv"), text).unwrap();
    project(&csv_dir, &["rec.csv"], posture, "");
    let (ok, err) = run(&csv_dir, "p.toml");
    assert!(ok, "csv: {err}");
    // Parquet, MAT compressed, MAT uncompressed big-endian with MATLAB's compact storage
    type Writer = fn(&Recording, &Path);
    let forms: [(&str, &str, Writer, &str); 4] = [
        ("parquet", "parquet", |r, p| r.parquet(p), ""),
        ("mat-compressed", "mat", |r, p| r.mat(p, true, false, false), MAT_LAYOUT),
        ("mat-v6-big-endian-compact", "mat", |r, p| r.mat(p, false, true, true), MAT_LAYOUT),
        ("mat-compressed-compact", "mat", |r, p| r.mat(p, true, false, true), MAT_LAYOUT),
    ];
    for (name, ext, write, extra) in forms {
        let dir = tmp.path().join(name);
        fs::create_dir_all(dir.join("ds")).unwrap();
        let files: Vec<String> = subjects.iter().map(|s| format!("S{}_E3_A1.{ext}", s.subject)).collect();
        for (s, f) in subjects.iter().zip(&files) {
            write(s, &dir.join("ds").join(f));
        }
        let refs: Vec<&str> = files.iter().map(String::as_str).collect();
        project(&dir, &refs, posture, extra);
        let (ok, err) = run(&dir, "p.toml");
        assert!(ok, "{name}: {err}");
        assert_same_reports(&csv_dir, &dir, name);
        // the page says what was read
        let page = fs::read_to_string(dir.join("reports/np/index.html")).unwrap();
        let said = if ext == "mat" {
            "2 MAT-files (S1_E3_A1.mat, S2_E3_A1.mat); MAT samples `glove` at 100 Hz, objects by `restimulus` (labels 0 skipped), trials by `rerepetition`, subject `subject`"
        } else {
            "2 Parquet files (S1_E3_A1.parquet, S2_E3_A1.parquet)"
        };
        assert!(page.contains(said), "{name}: the page does not say {said:?}");
    }
    let page = fs::read_to_string(csv_dir.join("reports/np/index.html")).unwrap();
    assert!(page.contains("<th class=\"l\">recordings</th><td class=\"l\">1 CSV file (rec.csv)</td>"), "the CSV page");
    // and the postures are the profile's map of each trial's last sample, worked here:
    // TR = TI_ABD, TA = T_ROT, RA = -RM_ABD, LA = -RM_ABD - LR_ABD, flexions as read; deg → rad
    let t = handsyn::report::read_parquet(&csv_dir.join("reports/np/postures.parquet")).unwrap();
    let rad = std::f64::consts::PI / 180.0;
    let col = |name: &str| t.column(name).unwrap().f64().unwrap();
    let text = |name: &str| t.column(name).unwrap().str().unwrap();
    let (level, subject, object, trial) = (text("level"), text("subject"), text("object"), text("trial"));
    let mut checked = 0;
    for i in 0..t.height() {
        if level.get(i) != Some("trial") {
            continue;
        }
        let s = &subjects[subject.get(i).unwrap().parse::<usize>().unwrap() - 1];
        let label = NAMES.iter().position(|n| Some(*n) == object.get(i)).unwrap() as f64 + 1.0;
        let rep: f64 = trial.get(i).unwrap().parse().unwrap();
        let last = (0..s.n).rev().find(|&k| s.labels[k] == label && s.reps[k] == rep).unwrap();
        let v = |name: &str| s.value(last, SENSORS.iter().position(|x| *x == name).unwrap());
        let expect = [
            ("TR_rad", v("TI_ABD")), ("TA_rad", v("T_ROT")), ("TM_rad", v("T_MCP")), ("TI_rad", v("T_IP")),
            ("IA_rad", v("MI_ABD")), ("IM_rad", v("I_MCP")), ("IP_rad", v("I_PIP")), ("MM_rad", v("M_MCP")),
            ("MP_rad", v("M_PIP")), ("RA_rad", -v("RM_ABD")), ("RM_rad", v("R_MCP")), ("RP_rad", v("R_PIP")),
            ("LA_rad", -v("RM_ABD") - v("LR_ABD")), ("LM_rad", v("L_MCP")), ("LP_rad", v("L_PIP")),
        ];
        for (c, deg) in expect {
            let got = col(c).get(i).unwrap();
            assert!((got - deg * rad).abs() < 1e-12, "{c} of trial {i}: {got} vs {}", deg * rad);
        }
        checked += 1;
    }
    assert_eq!(checked, 30, "2 subjects × 5 grasps × 3 repetitions");
}

/// A project over subject 1's generated recording written by `write` as `file` (in ds/),
/// with `extra` in dataset.toml.
fn single(dir: &Path, file: &str, write: impl FnOnce(&Path), extra: &str) {
    fs::create_dir_all(dir.join("ds")).unwrap();
    write(&dir.join("ds").join(file));
    project(dir, &[file], "rule = \"last-sample\"", extra);
}

/// The run fails, its message has every needle, and nothing is under reports/.
fn fails(dir: &Path, needles: &[&str]) {
    let (ok, err) = run(dir, "ingest.toml");
    assert!(!ok, "expected a failure; stderr: {err}");
    for n in needles {
        assert!(err.contains(n), "message lacks {n:?}:\n{err}");
    }
    let left: Vec<_> = common::files_below(&dir.join("reports")).into_iter().filter(|p| !p.ends_with(".handsyn.run")).collect();
    assert!(left.is_empty(), "reports left behind: {left:?}");
}

fn layout_with(from: &str, to: &str) -> String {
    assert!(MAT_LAYOUT.contains(from));
    MAT_LAYOUT.replacen(from, to, 1)
}

#[test]
fn a_mat_variable_missing_of_the_wrong_kind_or_shape_is_named_with_what_the_file_holds() {
    let tmp = tempfile::tempdir().unwrap();
    let fixture = common::root().join("datasets/ninapro-example/S1_E3_A1.mat");
    let copy = |p: &Path| {
        fs::copy(&fixture, p).unwrap();
    };
    let cases: [(&str, String, &[&str]); 7] = [
        ("missing", layout_with("samples = \"glove\"", "samples = \"glov\""), &["S1_E3_A1.mat", "variable `glov`", "no such variable", "glove 428×22 double", "restimulus 428×1 uint8"]),
        ("cell", layout_with("samples = \"glove\"", "samples = \"cells\""), &["variable `cells`", "is a cell array"]),
        ("char", layout_with("samples = \"glove\"", "samples = \"info\""), &["variable `info`", "is a char array"]),
        ("struct", layout_with("samples = \"glove\"", "samples = \"meta\""), &["variable `meta`", "is a struct array"]),
        ("complex", layout_with("samples = \"glove\"", "samples = \"cplx\""), &["variable `cplx`", "is complex"]),
        ("width", layout_with("samples = \"glove\"", "samples = \"emg\""), &["variable `emg`", "is 428×2", "names 22 sensors", "N×22"]),
        ("length", layout_with("object = \"restimulus\"", "object = \"exercise\""), &["variable `exercise`", "is 1×1", "must be 428×1"]),
    ];
    for (name, layout, needles) in cases {
        let dir = tmp.path().join(name);
        single(&dir, "S1_E3_A1.mat", copy, &layout);
        fails(&dir, needles);
    }
}

#[test]
fn nan_non_integer_or_unnamed_labels_in_a_mat_file_are_errors_at_their_sample() {
    let tmp = tempfile::tempdir().unwrap();
    let mut s = generate(1, 5);
    // sample 8 (1-based) is the first grasp's 3rd sample: REST = 5 rest samples before it
    let (i, j) = (7, 4);
    s.glove[j * s.n + i] = f64::NAN;
    let dir = tmp.path().join("nan");
    single(&dir, "S1.mat", |p| s.mat(p, true, false, false), MAT_LAYOUT);
    fails(&dir, &["S1.mat: sample 8: column `I_MCP`", "NaN (column 5 of `glove`) is not a finite number"]);

    let mut s = generate(1, 5);
    s.labels[7] = 1.5;
    let dir = tmp.path().join("fraction");
    single(&dir, "S1.mat", |p| s.mat(p, false, false, false), MAT_LAYOUT);
    fails(&dir, &["S1.mat: sample 8: column `restimulus`", "1.5 is not an integer label"]);

    let mut s = generate(1, 5);
    for l in s.labels.iter_mut().filter(|l| **l == 2.0) {
        *l = 9.0;
    }
    let dir = tmp.path().join("unnamed");
    single(&dir, "S1.mat", |p| s.mat(p, false, false, false), MAT_LAYOUT);
    fails(&dir, &["S1.mat: sample 23", "label 9 has no name in `[mat.objects]`"]);

    // a MAT-file without a `[mat]` table, and a group column with MAT-files
    let s = generate(1, 5);
    let dir = tmp.path().join("no-layout");
    single(&dir, "S1.mat", |p| s.mat(p, false, false, false), "");
    fails(&dir, &["dataset.toml: field `mat`", "recordings[0] is a MAT-file"]);
    let dir = tmp.path().join("groups");
    single(&dir, "S1.mat", |p| s.mat(p, false, false, false), &format!("[columns]\ngroups = [\"session\"]\n{MAT_LAYOUT}"));
    fails(&dir, &["field `columns.groups`", "MAT-file recordings have no group columns"]);
}

#[test]
fn a_truncated_corrupt_v73_or_foreign_mat_file_is_refused_and_the_reports_stay() {
    let tmp = tempfile::tempdir().unwrap();
    let s = generate(1, 5);
    let bytes = common::mat::mat_bytes(
        &[Var::double("emg", [s.n, 1], &vec![0.0; s.n]), Var::double("glove", [s.n, 22], &s.glove), Var::double("restimulus", [s.n, 1], &s.labels), Var::double("rerepetition", [s.n, 1], &s.reps), Var::double("subject", [1, 1], &[1.0])],
        true,
        false,
    );
    let cut = bytes[..bytes.len() / 2].to_vec();
    let mut flipped = bytes.clone();
    let mid = bytes.len() / 2;
    for b in &mut flipped[mid..mid + 16] {
        *b ^= 0x5a;
    }
    let mut v73 = b"MATLAB 7.3 MAT-file, Platform: GLNXA64, Created on: Thu Dec 17 09:00:00 2026 HDF5 schema 1.00 .".to_vec();
    v73.resize(512, b' ');
    v73.extend_from_slice(b"\x89HDF\r\n\x1a\n");
    v73.resize(4096, 0);
    let foreign = b"subject,object,trial\n".repeat(20);
    let cases: [(&str, Vec<u8>, &[&str]); 4] = [
        ("truncated", cut, &["S1.mat: variable `glove` (byte", "truncated"]),
        ("corrupt", flipped, &["S1.mat:", "corrupt"]),
        ("v73", v73, &["S1.mat: header", "MATLAB 7.3 MAT-file (HDF5)", "save(file, '-v7')"]),
        ("foreign", foreign, &["S1.mat: header", "not a Level 5 MAT-file"]),
    ];
    for (name, data, needles) in cases {
        let dir = tmp.path().join(name);
        single(&dir, "S1.mat", |p| fs::write(p, &data).unwrap(), MAT_LAYOUT);
        fails(&dir, needles);
    }
    // after a good run, a damaged file fails and leaves the previous reports as they were
    let dir = tmp.path().join("kept");
    single(&dir, "S1.mat", |p| fs::write(p, &bytes).unwrap(), MAT_LAYOUT);
    let (ok, err) = run(&dir, "ingest.toml");
    assert!(ok, "{err}");
    let before: Vec<_> = common::files_below(&dir.join("reports")).into_iter().map(|p| (p.clone(), fs::read(&p).unwrap())).collect();
    fs::write(dir.join("ds/S1.mat"), &bytes[..bytes.len() - 7]).unwrap();
    let (ok, err) = run(&dir, "ingest.toml");
    assert!(!ok && err.contains("truncated"), "{err}");
    let after: Vec<_> = common::files_below(&dir.join("reports")).into_iter().map(|p| (p.clone(), fs::read(&p).unwrap())).collect();
    assert!(before == after, "the previous reports changed");
}

#[test]
fn a_parquet_recording_with_a_null_or_a_file_that_is_not_parquet_is_refused_at_the_row() {
    let tmp = tempfile::tempdir().unwrap();
    let s = generate(1, 5);
    let dir = tmp.path().join("null");
    single(&dir, "S1.parquet", |p| {
        let rows: Vec<_> = s.rows().collect();
        let mut cols = vec![
            Column::new("object", rows.iter().map(|r| Some(r.1.clone())).collect::<Vec<_>>()),
            Column::new("trial", rows.iter().map(|r| r.2).collect::<Vec<u32>>()),
        ];
        for (j, name) in SENSORS.iter().enumerate() {
            cols.push(Column::new(*name, rows.iter().enumerate().map(|(k, r)| (k != 2 || j != 4).then(|| s.value(r.0, j))).collect::<Vec<Option<f64>>>()));
        }
        let mut out = handsyn::report::Output::table(p.to_path_buf(), Table::new(rows.len(), cols));
        fs::rename(handsyn::report::write_temp(&mut out).unwrap(), p).unwrap();
    }, "");
    fails(&dir, &["S1.parquet: row 3: column `I_MCP`: null where a number is expected"]);
    let dir = tmp.path().join("foreign");
    single(&dir, "S1.parquet", |p| fs::write(p, s.csv(true)).unwrap(), "");
    fails(&dir, &["S1.parquet: not a Parquet file"]);
    // a format the extension does not tell
    let dir = tmp.path().join("dat");
    single(&dir, "S1.dat", |p| fs::write(p, s.csv(true)).unwrap(), "");
    fails(&dir, &["field `recordings[0]`", "cannot tell the format of `S1.dat`", "format = \"csv\""]);
    let ds = dir.join("ds/dataset.toml");
    let text = fs::read_to_string(&ds).unwrap().replace("[\"S1.dat\"]", "[{ path = \"S1.dat\", format = \"csv\" }]");
    fs::write(&ds, text).unwrap();
    let (ok, err) = run(&dir, "ingest.toml");
    assert!(ok, "an explicit format: {err}");
}

/// Raw 8-bit sensor counts of a subject, and the calibrated angles (deg) a calibration of
/// gain g and offset o per sensor makes of them: g × raw + o, computed here.
fn raw_and_calibrated(subject: u32, seed: u64) -> (Recording, Recording, Vec<(f64, f64)>) {
    let angles = generate(subject, seed);
    // per sensor: a gain near 0.9 deg per count and an offset, different for each subject
    let gains: Vec<(f64, f64)> = (0..22).map(|j| (0.8 + 0.01 * j as f64 + 0.05 * subject as f64, -30.0 + j as f64 - 3.0 * subject as f64)).collect();
    let raw: Vec<f64> = angles.glove.iter().enumerate().map(|(k, &a)| {
        let (g, o) = gains[k / angles.n];
        ((a - o) / g).round().clamp(0.0, 255.0)
    }).collect();
    let calibrated: Vec<f64> = raw.iter().enumerate().map(|(k, &r)| gains[k / angles.n].0 * r + gains[k / angles.n].1).collect();
    let make = |glove: Vec<f64>| Recording { subject, glove, labels: angles.labels.clone(), reps: angles.reps.clone(), n: angles.n };
    (make(raw), make(calibrated), gains)
}

#[test]
fn raw_mat_files_through_a_per_subject_calibration_file_give_the_calibrated_angles_reports() {
    let tmp = tempfile::tempdir().unwrap();
    let made = [raw_and_calibrated(1, 31), raw_and_calibrated(2, 32)];
    let posture = "rule = \"last-sample\"";
    let cal_dir = tmp.path().join("calibrated");
    fs::create_dir_all(cal_dir.join("ds")).unwrap();
    fs::write(cal_dir.join("ds/rec.csv"), made[0].1.csv(true) + &made[1].1.csv(false)).unwrap();
    project(&cal_dir, &["rec.csv"], posture, "");
    let (ok, err) = run(&cal_dir, "p.toml");
    assert!(ok, "calibrated: {err}");

    let raw_dir = tmp.path().join("raw");
    fs::create_dir_all(raw_dir.join("ds")).unwrap();
    let mut table = String::from("subject,sensor,gain,offset\n");
    for (raw, _, gains) in &made {
        raw.mat(&raw_dir.join(format!("ds/S{}.mat", raw.subject)), true, false, false);
        for (s, (g, o)) in SENSORS.iter().zip(gains) {
            table += &format!("{},{s},{g},{o}\n", raw.subject);
        }
    }
    fs::write(raw_dir.join("ds/calibration.csv"), &table).unwrap();
    project(&raw_dir, &["S1.mat", "S2.mat"], posture, &format!("calibration = \"calibration.csv\"\n{MAT_LAYOUT}"));
    // (`calibration` must come before the tables: it is a top-level key)
    let ds = raw_dir.join("ds/dataset.toml");
    let text = fs::read_to_string(&ds).unwrap();
    let text = text.replace("calibration = \"calibration.csv\"\n", "").replace("recordings = ", "calibration = \"calibration.csv\"\nrecordings = ");
    fs::write(&ds, text).unwrap();
    let (ok, err) = run(&raw_dir, "p.toml");
    assert!(ok, "raw + calibration: {err}");
    assert_same_reports(&cal_dir, &raw_dir, "raw through the calibration");
    let page = fs::read_to_string(raw_dir.join("reports/np/index.html")).unwrap();
    assert!(page.contains("; raw sensors calibrated by calibration.csv, per subject"), "the page names the calibration");

    // subject 2 left out of the file: an error at its first sample; a gain of 0 at its line
    let only_one: String = table.lines().filter(|l| !l.starts_with("2,")).map(|l| format!("{l}\n")).collect();
    fs::write(raw_dir.join("ds/calibration.csv"), only_one).unwrap();
    let (ok, err) = run(&raw_dir, "p.toml");
    assert!(!ok && err.contains("S2.mat: sample 6") && err.contains("subject 2 is not in the calibration file"), "{err}");
    let zero_gain: String = table.lines().enumerate().map(|(k, l)| {
        let mut f: Vec<&str> = l.split(',').collect();
        if k == 1 {
            f[2] = "0";
        }
        f.join(",") + "\n"
    }).collect();
    fs::write(raw_dir.join("ds/calibration.csv"), zero_gain).unwrap();
    let (ok, err) = run(&raw_dir, "p.toml");
    assert!(!ok && err.contains("calibration.csv:2: column `gain`: a gain of 0"), "{err}");
}

/// MAT-files cut, with bytes flipped or overwritten, anywhere: each read ends in a result or an
/// error, never a panic, and never asks for memory its bytes do not hold.
#[test]
fn damaged_mat_files_are_errors_never_panics() {
    let tmp = tempfile::tempdir().unwrap();
    let s = generate(1, 5);
    let subject = [1.0];
    let vars = [
        Var::double("glove", [s.n, 22], &s.glove),
        Var { name: "restimulus", class: 6, dims: [s.n, 1], values: &s.labels, stored: Stored::U8, imag: None },
        Var::double("rerepetition", [s.n, 1], &s.reps),
        Var { name: "subject", class: 12, dims: [1, 1], values: &subject, stored: Stored::I32, imag: None },
    ];
    let wanted = ["glove", "restimulus", "rerepetition", "subject"];
    let mut rng = handsyn::random::SplitMix64::new(2026);
    let path = tmp.path().join("f.mat");
    let (mut errors, mut reads) = (0, 0);
    for compressed in [false, true] {
        for big in [false, true] {
            let good = common::mat::mat_bytes(&vars, compressed, big);
            let contents = handsyn::dataset::read_mat(&{
                fs::write(&path, &good).unwrap();
                path.clone()
            }, &wanted).unwrap();
            assert_eq!(contents.variables.len(), 4);
            for case in 0..150 {
                let mut b = good.clone();
                let at = rng.below(b.len() as u64) as usize;
                match case % 3 {
                    0 => b.truncate(at),
                    1 => b[at] ^= 1 << rng.below(8),
                    _ => b[at..(at + 4).min(good.len())].iter_mut().for_each(|x| *x = 0xff),
                }
                fs::write(&path, &b).unwrap();
                match handsyn::dataset::read_mat(&path, &wanted) {
                    Ok(_) => reads += 1,
                    Err(e) => {
                        assert!(!e.message.is_empty() && !e.place.is_empty());
                        errors += 1;
                    }
                }
            }
        }
    }
    // most damage is seen; a flipped bit in a sample's value is not damage a reader can see
    assert!(errors > 200, "{errors} errors, {reads} clean reads");
}

/// A file of one object (object = { value }), its trials by a variable or one value.
#[test]
fn a_mat_files_object_or_trial_may_be_one_value_for_the_file() {
    let tmp = tempfile::tempdir().unwrap();
    let s = generate(1, 5);
    let keep: Vec<usize> = (0..s.n).filter(|&i| s.labels[i] == 1.0).collect();
    let n = keep.len();
    let glove: Vec<f64> = (0..22).flat_map(|j| keep.iter().map(|&i| s.value(i, j)).collect::<Vec<_>>()).collect();
    let reps: Vec<f64> = keep.iter().map(|&i| s.reps[i]).collect();
    for (name, trial, expect) in [("by-variable", "trial = \"rerepetition\"", vec!["1", "2", "3"]), ("one-value", "trial = { value = \"7\" }", vec!["7"])] {
        let dir = tmp.path().join(name);
        let layout = format!("[mat]\nsamples = \"glove\"\nobject = {{ value = \"mug\" }}\n{trial}\nrate_hz = 50\n");
        single(&dir, "mug.mat", |p| write_mat(p, &[Var::double("glove", [n, 22], &glove), Var::double("rerepetition", [n, 1], &reps)], true, false), &layout);
        let (ok, err) = run(&dir, "ingest.toml");
        assert!(ok, "{name}: {err}");
        let t = handsyn::report::read_parquet(&dir.join("reports/np/postures.parquet")).unwrap();
        let level = t.column("level").unwrap().str().unwrap();
        let rows: Vec<usize> = (0..t.height()).filter(|&i| level.get(i) == Some("trial")).collect();
        let trials: Vec<&str> = rows.iter().map(|&i| t.column("trial").unwrap().str().unwrap().get(i).unwrap()).collect();
        assert_eq!(trials, expect, "{name}");
        assert!(rows.iter().all(|&i| t.column("object").unwrap().str().unwrap().get(i) == Some("mug")));
        // the last sample of the last trial, at (n - 1) / 50 s
        let t_end = t.column("t_end_s").unwrap().f64().unwrap().get(*rows.last().unwrap()).unwrap();
        assert_eq!(t_end, (n - 1) as f64 / 50.0, "{name}");
    }
}

/// A Parquet recording longer than a read batch (65,536 rows) within one row group reads as
/// its CSV twin: batches join up row for row.
#[test]
fn a_long_parquet_recording_read_in_batches_is_its_csv_twin() {
    let tmp = tempfile::tempdir().unwrap();
    let (trials, len) = (500usize, 200usize);
    let mut rng = handsyn::random::SplitMix64::new(99);
    let n = trials * len;
    let mut sensors = vec![0.0f64; n * 22];
    for (k, v) in sensors.iter_mut().enumerate() {
        let j = k % 22;
        *v = ((10.0 + 2.0 * j as f64 + 20.0 * rng.uniform()) * 100.0).round() / 100.0;
    }
    let object = |i: usize| NAMES[(i / len) % 5].to_string();
    let trial = |i: usize| (i / len / 5 + 1) as u32;
    let mut csv = format!("object,trial,time_s,{}\n", SENSORS.join(","));
    for i in 0..n {
        csv += &format!("{},{},{}", object(i), trial(i), (i % len) as f64 / 100.0);
        for j in 0..22 {
            csv += &format!(",{}", sensors[i * 22 + j]);
        }
        csv += "\n";
    }
    let csv_dir = tmp.path().join("csv");
    single(&csv_dir, "rec.csv", |p| fs::write(p, &csv).unwrap(), "");
    let pq_dir = tmp.path().join("parquet");
    single(&pq_dir, "rec.parquet", |p| {
        let mut cols = vec![
            Column::new("object", (0..n).map(|i| Some(object(i))).collect::<Vec<_>>()),
            Column::new("trial", (0..n).map(trial).collect::<Vec<u32>>()),
            Column::new("time_s", (0..n).map(|i| (i % len) as f64 / 100.0).collect::<Vec<f64>>()),
        ];
        for (j, s) in SENSORS.iter().enumerate() {
            cols.push(Column::new(*s, (0..n).map(|i| sensors[i * 22 + j]).collect::<Vec<f64>>()));
        }
        let mut out = handsyn::report::Output::table(p.to_path_buf(), Table::new(n, cols));
        fs::rename(handsyn::report::write_temp(&mut out).unwrap(), p).unwrap();
    }, "");
    for dir in [&csv_dir, &pq_dir] {
        let ds = dir.join("ds/dataset.toml");
        let text = fs::read_to_string(&ds).unwrap().replace("rule = \"last-sample\"", "rule = \"trial-mean\"");
        fs::write(&ds, text).unwrap();
        let (ok, err) = run(dir, "ingest.toml");
        assert!(ok, "{err}");
    }
    let a = read(csv_dir.join("reports/np/postures.parquet"));
    let b = read(pq_dir.join("reports/np/postures.parquet"));
    assert!(a == b, "postures.parquet differs between the CSV and the Parquet recording");
    let t = handsyn::report::read_parquet(&pq_dir.join("reports/np/postures.parquet")).unwrap();
    let level = t.column("level").unwrap().str().unwrap();
    assert_eq!(level.iter().filter(|l| *l == Some("trial")).count(), trials);
}
