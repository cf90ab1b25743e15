//! The synergy analysis of pipelines/west-hogan.toml on the real West & Hogan recordings
//! (per subject, resampled whole movements), checked against references written here: a PCA
//! by nalgebra's SVD per subject, the tail-variance identity of the in-sample reconstruction
//! error, the symmetry of principal angles, the optimality of the matching, and the bootstrap's
//! bytes whatever the thread count.

mod common;

use std::path::{Path, PathBuf};
use std::sync::OnceLock;

use handsyn::report::{read_parquet, Table};

/// One run of the pipeline, shared by the tests of this file.
fn run_dir() -> &'static Path {
    static DIR: OnceLock<tempfile::TempDir> = OnceLock::new();
    DIR.get_or_init(|| {
        common::shared();
        let d = tempfile::tempdir().unwrap();
        let reports = d.path().join("r");
        common::ok(common::handsyn(&common::root(), &["run", "pipelines/west-hogan.toml", "--reports", reports.to_str().unwrap(), "-q"]));
        d
    })
    .path()
}

fn report(name: &str) -> PathBuf {
    run_dir().join("r/west-hogan-r2g").join(name)
}

fn table(name: &str) -> Table {
    read_parquet(&report(name)).unwrap()
}

fn f64s(t: &Table, c: &str) -> Vec<f64> {
    let col = t.column(c).unwrap().f64().unwrap();
    (0..t.height()).map(|i| col.get(i).unwrap_or(f64::NAN)).collect()
}
fn strs(t: &Table, c: &str) -> Vec<String> {
    let col = t.column(c).unwrap().str().unwrap();
    (0..t.height()).map(|i| col.get(i).unwrap_or("").to_string()).collect()
}
fn u32s(t: &Table, c: &str) -> Vec<u32> {
    let col = t.column(c).unwrap().u32().unwrap();
    (0..t.height()).map(|i| col.get(i).unwrap()).collect()
}

const JOINTS: [&str; 15] = ["TR", "TA", "TM", "TI", "IA", "IM", "IP", "MM", "MP", "RA", "RM", "RP", "LA", "LM", "LP"];

/// Each subject's postures from samples.parquet, row-major.
fn subject_postures() -> Vec<(String, Vec<f64>)> {
    let s = table("samples.parquet");
    let subject = strs(&s, "subject");
    let cols: Vec<Vec<f64>> = JOINTS.iter().map(|j| f64s(&s, &format!("{j}_rad"))).collect();
    let mut out: Vec<(String, Vec<f64>)> = Vec::new();
    for i in 0..s.height() {
        if out.last().is_none_or(|(g, _)| *g != subject[i]) && !out.iter().any(|(g, _)| *g == subject[i]) {
            out.push((subject[i].clone(), Vec::new()));
        }
        let v = &mut out.iter_mut().find(|(g, _)| *g == subject[i]).unwrap().1;
        v.extend(cols.iter().map(|c| c[i]));
    }
    out
}

#[test]
fn each_subjects_synergies_are_an_svd_of_its_own_centred_postures() {
    let groups = subject_postures();
    assert_eq!(groups.len(), 7);
    let v = table("variance_by_group.parquet");
    let s = table("synergies_by_group.parquet");
    let (vg, sg) = (strs(&v, "group"), strs(&s, "group"));
    assert!(strs(&v, "group_by").iter().all(|c| c == "subject"));
    for (g, x) in &groups {
        assert_eq!(x.len(), 20 * 100 * 15, "subject {g}: 20 trials × 100 resampled postures");
        let m = x.len() / 15;
        let (mean, _) = common::two_pass(x, 15);
        let c = nalgebra::DMatrix::from_fn(m, 15, |i, j| x[i * 15 + j] - mean[j]);
        let svd = c.svd(false, true);
        let vt = svd.v_t.unwrap();
        let mut order: Vec<usize> = (0..15).collect();
        order.sort_by(|&a, &b| svd.singular_values[b].total_cmp(&svd.singular_values[a]));
        let rows: Vec<usize> = (0..v.height()).filter(|&i| vg[i] == *g).collect();
        let var = f64s(&v, "variance_rad2");
        let srows: Vec<usize> = (0..s.height()).filter(|&i| sg[i] == *g).collect();
        let means = f64s(&s, "mean_rad");
        for (j, &r) in srows.iter().enumerate() {
            assert!((means[r] - mean[j]).abs() < 1e-12, "{g} mean of joint {j}");
        }
        for (k, &r) in rows.iter().enumerate() {
            let sigma = svd.singular_values[order[k]];
            let expected = sigma * sigma / (m - 1) as f64;
            assert!((var[r] - expected).abs() < 1e-10 * (1.0 + expected), "{g} S{}: {} vs {expected}", k + 1, var[r]);
            // the first synergies, well separated, are the SVD's directions up to sign
            if k < 3 {
                let col = f64s(&s, &format!("S{}", k + 1));
                let cos: f64 = srows.iter().enumerate().map(|(j, &r)| col[r] * vt[(order[k], j)]).sum();
                assert!((cos.abs() - 1.0).abs() < 1e-8, "{g} S{}: |cos| = {}", k + 1, cos.abs());
            }
        }
    }
}

#[test]
fn the_in_sample_error_is_the_variance_of_the_synergies_left_out() {
    let r = table("reconstruction.parquet");
    let v = table("variance_by_group.parquet");
    let pooled = table("variance.parquet");
    let (scope, group, val) = (strs(&r, "scope"), strs(&r, "group"), strs(&r, "validation"));
    let (k, rms) = (u32s(&r, "k"), f64s(&r, "rms_error_rad"));
    let n_postures = r.column("n_postures").unwrap().u64().unwrap();
    let mut checked = 0;
    for i in 0..r.height() {
        if val[i] != "in-sample" {
            continue;
        }
        let variances: Vec<f64> = if scope[i] == "pooled" {
            f64s(&pooled, "variance_rad2")
        } else {
            let vg = strs(&v, "group");
            let all = f64s(&v, "variance_rad2");
            (0..v.height()).filter(|&j| vg[j] == group[i]).map(|j| all[j]).collect()
        };
        let m = n_postures.get(i).unwrap() as f64;
        // Σ‖x − x̂ₖ‖² = (m − 1) Σ_{j>k} λⱼ, and RMS² = that / (m · 15)
        let tail: f64 = variances[k[i] as usize..].iter().sum::<f64>() * (m - 1.0);
        let got = rms[i] * rms[i] * m * 15.0;
        assert!((got - tail).abs() <= 1e-9 * (1.0 + tail), "{} {} k = {}: {got} vs {tail}", scope[i], group[i], k[i]);
        checked += 1;
    }
    assert_eq!(checked, 8 * 15, "pooled and seven subjects, k = 1…15");
    // pooled: one fold per subject; each subject: one per trial
    let folds = r.column("n_folds").unwrap().u32().unwrap();
    for i in 0..r.height() {
        match (scope[i].as_str(), val[i].as_str()) {
            ("pooled", "leave-one-subject-out") => assert_eq!(folds.get(i), Some(7)),
            ("group", "leave-one-trial-out") => assert_eq!(folds.get(i), Some(20)),
            (_, "in-sample") => assert_eq!(folds.get(i), None),
            other => panic!("unexpected validation {other:?}"),
        }
    }
}

#[test]
fn similarity_angles_are_symmetric_and_the_matching_beats_the_identity() {
    let s = table("similarity.parquet");
    let (a, b) = (strs(&s, "a"), strs(&s, "b"));
    let k = u32s(&s, "k");
    let (cos, angle) = (f64s(&s, "abs_cosine"), f64s(&s, "principal_angle_rad"));
    for i in 0..s.height() {
        let j = (0..s.height()).find(|&j| a[j] == b[i] && b[j] == a[i] && k[j] == k[i]).unwrap();
        assert!((angle[i] - angle[j]).abs() < 1e-9, "{} vs {} k = {}", a[i], b[i], k[i]);
        assert!((0.0..=1.0 + 1e-12).contains(&cos[i]));
    }
    // the published matrix, read here: the pairing's sum of |cos| is at least the identity's
    let pooled = table("synergies.parquet");
    let text = std::fs::read_to_string(common::shared().join("reference/santello-synergies/synergies.csv")).unwrap();
    let mut lines = text.lines().filter(|l| !l.starts_with('#'));
    let header: Vec<&str> = lines.next().unwrap().split(',').collect();
    let published: Vec<Vec<f64>> = lines.map(|l| l.split(',').skip(1).map(|v| v.parse().unwrap()).collect()).collect();
    assert_eq!(published.len(), 15, "{header:?}");
    let cols = published[0].len();
    let dot = |p: usize, q: usize| -> f64 {
        let sp = f64s(&pooled, &format!("S{}", p + 1));
        (0..15).map(|j| sp[j] * published[j][q]).sum::<f64>().abs()
    };
    let rows: Vec<usize> = (0..s.height()).filter(|&i| a[i] == "pooled" && b[i] == "compare:santello-synergies").collect();
    let matched: f64 = rows.iter().map(|&i| cos[i]).filter(|c| c.is_finite()).sum();
    let identity: f64 = (0..cols.min(15)).map(|p| dot(p, p)).sum();
    assert!(matched + 1e-12 >= identity, "matched {matched} < identity {identity}");
    // and each matched cosine is the |cos| of the two synergies it names
    let mt = strs(&s, "b_match");
    for &i in &rows {
        let q: usize = mt[i][1..].parse::<usize>().unwrap() - 1;
        assert!((cos[i] - dot(k[i] as usize - 1, q)).abs() < 1e-12);
    }
}

#[test]
fn the_bootstrap_is_the_same_bytes_on_one_thread_and_its_intervals_hold_the_estimates() {
    let b = table("bootstrap.parquet");
    let (q, scope) = (strs(&b, "quantity"), strs(&b, "scope"));
    let (est, lo, hi) = (f64s(&b, "estimate"), f64s(&b, "ci_low"), f64s(&b, "ci_high"));
    assert!(u32s(&b, "n_resamples").iter().all(|&n| n == 1000));
    let pooled = f64s(&table("variance.parquet"), "explained_fraction");
    let pooled_rows: Vec<usize> = (0..b.height()).filter(|&i| scope[i] == "pooled" && q[i] == "explained_fraction").collect();
    for (k, &i) in pooled_rows.iter().enumerate() {
        assert_eq!(est[i].to_bits(), pooled[k].to_bits(), "pooled S{}'s estimate is variance.parquet's", k + 1);
    }
    for i in 0..b.height() {
        assert!(lo[i] <= hi[i], "row {i}: [{}, {}]", lo[i], hi[i]);
    }
    // a first synergy explaining half of the variance has a narrow interval around it
    let s1 = pooled_rows[0];
    assert!(lo[s1] < est[s1] && est[s1] < hi[s1] && hi[s1] - lo[s1] < 0.2, "[{}, {}] around {}", lo[s1], hi[s1], est[s1]);

    // rerun the analysis on one thread into a copy: the same bytes
    let copy = tempfile::tempdir().unwrap();
    let src = run_dir().join("r");
    for f in common::files_below(&src) {
        let to = copy.path().join(f.strip_prefix(&src).unwrap());
        std::fs::create_dir_all(to.parent().unwrap()).unwrap();
        std::fs::copy(&f, &to).unwrap();
    }
    let out = std::process::Command::new(env!("CARGO_BIN_EXE_handsyn"))
        .args(["run", "pipelines/west-hogan.toml", "--reports", copy.path().to_str().unwrap(), "--force", "synergy-analysis", "-q"])
        .env("RAYON_NUM_THREADS", "1")
        .current_dir(common::root())
        .output()
        .unwrap();
    common::ok(out);
    for name in ["bootstrap.parquet", "reconstruction.parquet", "similarity.parquet"] {
        let a = std::fs::read(report(name)).unwrap();
        let b = std::fs::read(copy.path().join("west-hogan-r2g").join(name)).unwrap();
        assert!(a == b, "{name} differs on one thread");
    }
}

#[test]
fn the_page_shows_the_analysis() {
    let page = std::fs::read_to_string(report("index.html")).unwrap();
    assert!(page.contains("<h2 id=\"synergy-analysis\">Synergy analysis</h2>"));
    for img in ["plots/similarity.svg", "plots/reconstruction.svg", "plots/reconstruction-groups.svg", "plots/scree-subject-S1.svg", "plots/scree-subject-S7.svg"] {
        assert!(page.contains(img), "{img} not on the page");
        assert!(report(img).is_file(), "{img}");
    }
    assert!(page.contains("leave-one-subject-out"));
    // the pooled loadings and shares drawn with their bootstrap intervals
    for plot in ["plots/synergy-S1.svg", "plots/scree.svg"] {
        let svg = std::fs::read_to_string(report(plot)).unwrap();
        assert!(svg.contains("bars: bootstrap interval"), "{plot}");
    }
}

#[test]
fn bad_analysis_parameters_are_refused_at_their_field() {
    let cases = [
        ("[[stage]]\nname = \"pca\"\ngroup_by = \"trial\"\n", "group_by", "cannot group by `trial`"),
        ("[[stage]]\nname = \"pca\"\n[[stage]]\nname = \"synergy-analysis\"\nbootstrap = -1\n", "bootstrap", "-1"),
        ("[[stage]]\nname = \"pca\"\n[[stage]]\nname = \"synergy-analysis\"\nthreshold_deg = 0.0\n", "threshold_deg", "out of range"),
        ("[[stage]]\nname = \"pca\"\n[[stage]]\nname = \"synergy-analysis\"\nconfidence = 1.0\n", "confidence", "(0, 1)"),
    ];
    for (stages, field, why) in cases {
        let d = tempfile::tempdir().unwrap();
        let p = d.path().join("p.toml");
        let ds = common::root().join("datasets/santello-synthetic");
        std::fs::write(&p, format!("name = \"t\"\ndataset = \"{}\"\nreports = \"r\"\n[[stage]]\nname = \"ingest\"\n{stages}", ds.display())).unwrap();
        let out = common::handsyn(d.path(), &["run", p.to_str().unwrap()]);
        let err = String::from_utf8_lossy(&out.stderr);
        assert!(!out.status.success() && err.contains(field) && err.contains(why), "{field}: {err}");
        assert!(!d.path().join("r").exists(), "nothing written");
    }
    // a resample rule of one posture per trial
    let d = tempfile::tempdir().unwrap();
    let p = d.path().join("p.toml");
    let ds = common::root().join("datasets/santello-synthetic");
    std::fs::write(&p, format!("name = \"t\"\ndataset = \"{}\"\nreports = \"r\"\n[[stage]]\nname = \"ingest\"\nposture = {{ rule = \"resample\", samples = 1 }}\n", ds.display())).unwrap();
    let out = common::handsyn(d.path(), &["run", p.to_str().unwrap()]);
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(!out.status.success() && err.contains("posture.samples") && err.contains("2 to"), "{err}");
}

#[test]
fn the_tables_of_the_analysis_are_as_documented() {
    let docs = common::documented(&JOINTS);
    for file in common::NOT_IN_THE_DEFAULT_RUN {
        let t = table(file);
        let actual: Vec<(String, String)> = t.schema().iter().map(|(n, k)| (n.to_string(), k.as_str().to_string())).collect();
        let mut expected = docs[file].clone();
        if file == "bootstrap.parquet" {
            // the joints' loadings are rows (`quantity`), not columns
            expected.retain(|(n, _)| !n.ends_with("_rad") || n.starts_with("rms") || n.starts_with("worst"));
        }
        assert_eq!(actual, expected, "{file}: schema differs from reports/README.md");
    }
}

/// The santello-synthetic recordings with a `session` column (the trial's parity) declared in
/// `columns.groups`, in a folder of their own; `change_at`: a data row whose session is flipped.
fn with_sessions(dir: &Path, change_at: Option<usize>) -> PathBuf {
    let src = common::root().join("datasets/santello-synthetic");
    let text = std::fs::read_to_string(src.join("recordings.csv")).unwrap();
    let mut out = String::new();
    for (i, line) in text.lines().enumerate() {
        let (object, rest) = line.split_once(',').unwrap();
        let (trial, rest) = rest.split_once(',').unwrap();
        let session = if i == 0 { "session".to_string() } else { (trial.parse::<u32>().unwrap() % 2 + u32::from(change_at == Some(i))).to_string() };
        out += &format!("{object},{trial},{session},{rest}\n");
        if change_at == Some(i) {
            // the same trial again, its session unchanged: the row above then changed it
            let session = trial.parse::<u32>().unwrap() % 2;
            out += &format!("{object},{trial},{session},{rest}\n");
        }
    }
    let ds = dir.join("ds");
    std::fs::create_dir_all(&ds).unwrap();
    std::fs::write(ds.join("recordings.csv"), out).unwrap();
    let toml = std::fs::read_to_string(src.join("dataset.toml")).unwrap();
    let toml = toml.replace("../hands/", &format!("{}/", common::root().join("datasets/hands").display()))
        .replace("../profiles/", &format!("{}/", common::root().join("datasets/profiles").display()));
    std::fs::write(ds.join("dataset.toml"), format!("{toml}\n")).unwrap();
    std::fs::copy(src.join("objects.toml"), ds.join("objects.toml")).unwrap();
    let p = dir.join("p.toml");
    std::fs::write(&p, "name = \"t\"\ndataset = \"ds\"\nreports = \"r\"\n[[stage]]\nname = \"ingest\"\n[[stage]]\nname = \"pca\"\ngroup_by = \"session\"\n").unwrap();
    p
}

#[test]
fn pca_groups_by_any_column_the_dataset_declares_and_refuses_one_that_changes_within_a_trial() {
    let d = tempfile::tempdir().unwrap();
    let p = with_sessions(d.path(), None);
    let toml = d.path().join("ds/dataset.toml");
    let text = std::fs::read_to_string(&toml).unwrap();
    std::fs::write(&toml, text.replace("[posture]", "[columns]\ngroups = [\"session\"]\n\n[posture]")).unwrap();
    common::ok(common::handsyn(d.path(), &["run", p.to_str().unwrap(), "-q"]));
    let dir = d.path().join("r/santello-synthetic");
    let postures = read_parquet(&dir.join("postures.parquet")).unwrap();
    let (level, session) = (strs(&postures, "level"), strs(&postures, "group_session"));
    let s = read_parquet(&dir.join("synergies_by_group.parquet")).unwrap();
    let v = read_parquet(&dir.join("variance_by_group.parquet")).unwrap();
    let (vg, var) = (strs(&v, "group"), f64s(&v, "variance_rad2"));
    assert!(strs(&s, "group_by").iter().all(|g| g == "session"));
    for g in ["0", "1"] {
        // the group's postures read here, and a PCA of them by nalgebra's SVD
        let cols: Vec<Vec<f64>> = JOINTS.iter().map(|j| f64s(&postures, &format!("{j}_rad"))).collect();
        let x: Vec<f64> = (0..postures.height()).filter(|&i| level[i] == "trial" && session[i] == g).flat_map(|i| cols.iter().map(move |c| c[i])).collect();
        let m = x.len() / 15;
        assert!(m >= 15, "session {g}: {m} trials");
        let (mean, _) = common::two_pass(&x, 15);
        let c = nalgebra::DMatrix::from_fn(m, 15, |i, j| x[i * 15 + j] - mean[j]);
        let mut sv: Vec<f64> = c.svd(false, false).singular_values.iter().map(|s| s * s / (m - 1) as f64).collect();
        sv.sort_by(|a, b| b.total_cmp(a));
        let got: Vec<f64> = (0..v.height()).filter(|&i| vg[i] == g).map(|i| var[i]).collect();
        for (k, (a, b)) in got.iter().zip(&sv).enumerate() {
            assert!((a - b).abs() < 1e-10 * (1.0 + b), "session {g} S{}: {a} vs {b}", k + 1);
        }
    }
    // object rows carry no session
    assert!((0..postures.height()).filter(|&i| level[i] == "object").all(|i| session[i].is_empty()));

    // a session that changes within a trial: an error at its file, line and column
    let d = tempfile::tempdir().unwrap();
    let p = with_sessions(d.path(), Some(5));
    let toml = d.path().join("ds/dataset.toml");
    let text = std::fs::read_to_string(&toml).unwrap();
    std::fs::write(&toml, text.replace("[posture]", "[columns]\ngroups = [\"session\"]\n\n[posture]")).unwrap();
    let out = common::handsyn(d.path(), &["run", p.to_str().unwrap()]);
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(!out.status.success(), "{err}");
    assert!(err.contains("recordings.csv:7:") && err.contains("session") && err.contains("changes within trial"), "{err}");
    assert!(!d.path().join("r/santello-synthetic/postures.parquet").exists());
}

#[test]
fn an_analysis_without_groups_rebuilds_the_pooled_postures_and_compares_nothing() {
    let d = tempfile::tempdir().unwrap();
    let quick = std::fs::read_to_string(common::root().join(common::QUICK)).unwrap();
    let text = quick.replace("[[stage]]\nname = \"grasps\"", "[[stage]]\nname = \"synergy-analysis\"\nbootstrap = 200\n\n[[stage]]\nname = \"grasps\"");
    assert_ne!(text, quick);
    let p = d.path().join("p.toml");
    let text = text.replace("dataset = \"../datasets/santello-synthetic\"", &format!("dataset = \"{}\"", common::root().join("datasets/santello-synthetic").display()));
    std::fs::write(&p, text).unwrap();
    common::ok(common::handsyn(d.path(), &["run", p.to_str().unwrap(), "--reports", "r", "-q"]));
    let dir = d.path().join("r/santello-synthetic");
    let r = read_parquet(&dir.join("reconstruction.parquet")).unwrap();
    // one subject-less scope: in sample and leave-one-trial-out, k = 1…15
    assert_eq!(r.height(), 2 * 15);
    assert!(strs(&r, "validation").iter().any(|v| v == "leave-one-trial-out"));
    assert_eq!(read_parquet(&dir.join("similarity.parquet")).unwrap().height(), 0);
    let page = std::fs::read_to_string(dir.join("index.html")).unwrap();
    assert!(page.contains("plots/reconstruction.svg") && !page.contains("plots/similarity.svg"));
    let scree = std::fs::read_to_string(dir.join("plots/scree.svg")).unwrap();
    assert!(scree.contains("bars: bootstrap interval"), "the pooled scree plot has its intervals");
}
