//! Property tests over malformed and extreme input. Each case changes one input file (grasp
//! files for `analyze`; the hand, profile, dataset and pipeline files; the recordings) in one
//! of two ways: a number replaced by a value drawn from the awkward ones (NaN, ±inf, 1e300,
//! 1e-300, 0, a huge integer, a string, an array), or the text broken (cut short anywhere, a
//! line dropped, doubled or swapped with the next, a byte replaced by NUL, a quote, a bracket
//! or invalid UTF-8). Whatever comes back: no panic; an error names the file it is about; and a
//! failed run leaves the reports folder as it was.
//!
//! A seeded generator (the cases are the same on every run, so a failure reproduces): a
//! bounded number of cases here, `cargo test --test fuzz -- --ignored` for many more.

mod common;

use std::fs;
use std::panic::AssertUnwindSafe;
use std::path::Path;

use common::fixture::Fixture;
use common::Lcg;

/// Values no reader should let through unchecked, or should handle as ordinary numbers.
const AWKWARD: [&str; 16] = [
    "nan", "inf", "-inf", "1e300", "-1e300", "1e-300", "0", "-0.0", "1e308", "-1e308",
    "18446744073709551616", "\"x\"", "[]", "1e6", "-1e6", "3.0e2",
];

/// Byte ranges of the numeric literals of a TOML or CSV text (a run of digits, `.`, `e`, sign
/// that starts after a delimiter), comments skipped.
fn numbers(text: &str) -> Vec<(usize, usize)> {
    let b = text.as_bytes();
    let mut out = Vec::new();
    let mut i = 0;
    let mut in_comment = false;
    let mut in_string = false;
    while i < b.len() {
        let c = b[i];
        if c == b'\n' {
            in_comment = false;
        } else if !in_comment && c == b'"' {
            in_string = !in_string;
        } else if !in_string && c == b'#' {
            in_comment = true;
        }
        let starts = !in_comment
            && !in_string
            && (c.is_ascii_digit() || c == b'-')
            && (i == 0 || b" [=,\n".contains(&b[i - 1]));
        if starts {
            let mut j = i + 1;
            while j < b.len() && (b[j].is_ascii_digit() || b".eE+-".contains(&b[j])) {
                j += 1;
            }
            if b[i..j].iter().any(u8::is_ascii_digit) {
                out.push((i, j));
            }
            i = j;
            continue;
        }
        i += 1;
    }
    out
}

fn pick(rng: &mut Lcg, n: usize) -> usize {
    ((rng.uniform() * n as f64) as usize).min(n.saturating_sub(1))
}

/// `text` broken in one place (chosen by `rng`): cut short, a line dropped, doubled or swapped
/// with the next, or one byte replaced. The bytes may not be UTF-8.
fn break_text(text: &str, rng: &mut Lcg) -> (Vec<u8>, String) {
    let b = text.as_bytes();
    let lines: Vec<&str> = text.split_inclusive('\n').collect();
    let l = pick(rng, lines.len());
    match pick(rng, 5) {
        0 => {
            let at = pick(rng, b.len());
            (b[..at].to_vec(), format!("cut at byte {at}"))
        }
        1 => {
            let mut v = lines.clone();
            v.remove(l);
            (v.concat().into_bytes(), format!("line {} dropped", l + 1))
        }
        2 => {
            let mut v = lines.clone();
            v.insert(l, lines[l]);
            (v.concat().into_bytes(), format!("line {} doubled", l + 1))
        }
        3 if l + 1 < lines.len() => {
            let mut v = lines.clone();
            v.swap(l, l + 1);
            (v.concat().into_bytes(), format!("lines {} and {} swapped", l + 1, l + 2))
        }
        _ => {
            let at = pick(rng, b.len());
            let with = [0u8, b'"', b'[', b']', b',', b'=', 0xff][pick(rng, 7)];
            let with = if with == b[at] { 0xfe } else { with };
            let mut v = b.to_vec();
            v[at] = with;
            (v, format!("byte {at} → {with:#04x}"))
        }
    }
}

/// One case: a number made awkward or the text broken, half of each.
fn mutate_any(text: &str, rng: &mut Lcg) -> Option<(Vec<u8>, String)> {
    if rng.uniform() < 0.5 {
        mutate(text, rng).map(|(t, what)| (t.into_bytes(), what))
    } else {
        Some(break_text(text, rng))
    }
}

/// `text` with one numeric literal (chosen by `rng`) replaced by an awkward value.
fn mutate(text: &str, rng: &mut Lcg) -> Option<(String, String)> {
    let nums = numbers(text);
    if nums.is_empty() {
        return None;
    }
    let (a, b) = nums[(rng.uniform() * nums.len() as f64) as usize];
    let v = AWKWARD[(rng.uniform() * AWKWARD.len() as f64) as usize];
    let what = format!("`{}` → `{v}` at byte {a}", &text[a..b]);
    Some((format!("{}{v}{}", &text[..a], &text[b..]), what))
}

/// Runs `f`, failing the test with `case` if it panics.
fn no_panic<T>(case: &str, f: impl FnOnce() -> T) -> T {
    match std::panic::catch_unwind(AssertUnwindSafe(f)) {
        Ok(v) => v,
        Err(_) => panic!("panicked on {case}"),
    }
}

fn analyze_cases(n: usize, seed: u64) {
    let mut rng = Lcg(seed);
    let root = common::root();
    let dir = tempfile::tempdir().unwrap();
    let files = ["antipodal-lift", "tripod-soft", "tetrahedron-maxdet"];
    for k in 0..n {
        let name = files[k % files.len()];
        let text = fs::read_to_string(root.join(format!("datasets/grasps/{name}.toml"))).unwrap();
        let Some((bad, what)) = mutate_any(&text, &mut rng) else { continue };
        let path = dir.path().join(format!("{name}.toml"));
        fs::write(&path, &bad).unwrap();
        let case = format!("{name}.toml: {what}");
        if let Err(e) = no_panic(&case, || handsyn::analyze::analyze(&path)) {
            assert!(e.to_string().contains(&format!("{name}.toml")), "{case}: {e}");
        }
    }
}

/// Every file of the fixture's project that a run reads, relative to it.
const PROJECT_FILES: [&str; 5] = ["paradigmatic.toml", "model-15.toml", "ds/dataset.toml", "p.toml", "ds/rec.csv"];

fn run_in_process(f: &Fixture) -> handsyn::Result<()> {
    let p = handsyn::pipeline::Pipeline::load(&f.path("p.toml"))?;
    handsyn::pipeline::run(&p, &handsyn::pipeline::RunOptions::default(), &mut |_, _| {})?;
    Ok(())
}

/// Bytes of every file under `dir` (the run lock aside).
fn snapshot(dir: &Path) -> Vec<(std::path::PathBuf, Vec<u8>)> {
    common::files_below(dir)
        .into_iter()
        .filter(|p| !p.ends_with(".handsyn.run"))
        .map(|p| {
            let b = fs::read(&p).unwrap();
            (p, b)
        })
        .collect()
}

fn project_cases(n: usize, seed: u64) {
    let mut rng = Lcg(seed);
    let f = Fixture::new();
    run_in_process(&f).expect("the fixture runs");
    let before = snapshot(&f.path("reports"));
    for k in 0..n {
        let rel = PROJECT_FILES[k % PROJECT_FILES.len()];
        let path = f.path(rel);
        let good = fs::read_to_string(&path).unwrap();
        let Some((bad, what)) = mutate_any(&good, &mut rng) else { continue };
        fs::write(&path, &bad).unwrap();
        let case = format!("{rel}: {what}");
        let result = no_panic(&case, || run_in_process(&f));
        fs::write(&path, &good).unwrap();
        match result {
            Err(e) => {
                let file = Path::new(rel).file_name().unwrap().to_string_lossy().into_owned();
                let msg = e.to_string();
                // an error about the data as a whole names the stage, else the file; a hand
                // that still parses may no longer fit the profile, layouts or recordings
                // checked against it, and the error is then theirs
                let names_a_file = if rel == PROJECT_FILES[0] {
                    PROJECT_FILES.iter().any(|r| msg.contains(Path::new(r).file_name().unwrap().to_str().unwrap()))
                } else {
                    msg.contains(&file)
                };
                assert!(names_a_file || msg.contains("stage") || msg.contains("PCA"), "{case}: {msg}");
                assert!(snapshot(&f.path("reports")) == before, "{case}: a failed run changed the reports ({msg})");
            }
            Ok(()) => {
                // accepted: the run must be sound; put the good reports back for the next case
                run_in_process(&f).expect("the fixture runs again");
                assert!(snapshot(&f.path("reports")) == before, "{case}: the reports did not come back");
            }
        }
    }
}

#[test]
fn malformed_grasp_files_never_panic_and_their_errors_name_the_file() {
    analyze_cases(300, 1);
}

#[test]
fn malformed_project_files_never_panic_name_the_file_and_leave_the_reports_as_they_were() {
    project_cases(80, 2);
}

#[test]
#[ignore = "many cases: cargo test --test fuzz -- --ignored"]
fn many_more_cases() {
    analyze_cases(5_000, 11);
    project_cases(1_000, 12);
}

#[test]
fn the_mutator_finds_the_numbers_and_only_them() {
    let t = "a = 1.5\nb = [-2, 3e4] # 7\nname = \"x9\"\nc,1,2.5\n";
    let got: Vec<&str> = numbers(t).iter().map(|&(a, b)| &t[a..b]).collect();
    assert_eq!(got, ["1.5", "-2", "3e4", "1", "2.5"]);
}

#[test]
fn the_breaker_changes_the_text_in_each_of_its_ways() {
    let t = "a = 1\nb = 2\nc = 3\n";
    let mut rng = Lcg(5);
    let mut kinds = std::collections::BTreeSet::new();
    for _ in 0..200 {
        let (bad, what) = break_text(t, &mut rng);
        assert_ne!(bad, t.as_bytes(), "{what}");
        kinds.insert(what.split(' ').find(|w| ["cut", "dropped", "doubled", "swapped", "→"].contains(w)).map(str::to_string).unwrap_or(what.clone()));
    }
    assert_eq!(kinds.len(), 5, "{kinds:?}");
}
