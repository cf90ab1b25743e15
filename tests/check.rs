//! `handsyn check`: a dataset validated without running a stage. Each case writes recordings
//! whose faults it placed itself (an unused channel at 179°, degrees declared as radians, a
//! one-sample spike of 50 rad, a dead and a doubled channel, a trial shorter than the posture
//! window, too few postures, a layout for an absent object) and requires check to report each
//! with its location and value, and to exit non-zero exactly when there is an error.

mod common;

use std::fs;

use common::fixture::Fixture;

/// 20 trials (the fixture's postures) of `SAMPLES` samples 10 ms apart, each sample the trial's
/// posture moved 1 mrad per sample toward the middle of every joint's limits; `extra` adds
/// columns (name, value of trial t at sample i). Returns the CSV and the line (1-based, header
/// = 1) of trial t's sample i: 2 + t·SAMPLES + i.
const SAMPLES: usize = 10;

fn recordings(f: &Fixture, scale: f64, extra: &[(&str, &dyn Fn(usize, usize) -> f64)]) -> String {
    let src = fs::read_to_string(common::root().join("datasets/santello-synthetic/recordings.csv")).unwrap();
    let limits = |j: usize| -> (f64, f64) {
        [(-2.0, 0.6), (-0.35, 2.6), (-1.2, 0.9), (-0.6, 1.5), (-0.3, 1.0), (-0.4, 1.7), (0.0, 2.0), (-0.4, 1.7), (0.0, 2.0), (-0.9, 0.4), (-0.4, 1.7), (0.0, 2.0), (-1.3, 0.3), (-0.4, 1.7), (0.0, 2.0)][j]
    };
    let mut lines = src.lines();
    let header = lines.next().unwrap().replacen("object,trial,", "object,trial,time_s,", 1);
    let mut csv = header;
    for (name, _) in extra {
        csv += &format!(",{name}");
    }
    csv.push('\n');
    for (t, l) in lines.take(20).enumerate() {
        let f: Vec<&str> = l.split(',').collect();
        let q: Vec<f64> = f[2..].iter().map(|v| v.parse().unwrap()).collect();
        for i in 0..SAMPLES {
            let row: Vec<String> = q
                .iter()
                .enumerate()
                .map(|(j, &v)| {
                    let (lo, hi) = limits(j);
                    let toward = if v < (lo + hi) / 2.0 { 1.0 } else { -1.0 };
                    format!("{:.6}", scale * (v + toward * 1e-3 * i as f64))
                })
                .collect();
            csv += &format!("{},{},{:.2},{}", f[0], f[1], i as f64 * 0.01, row.join(","));
            for (_, value) in extra {
                csv += &format!(",{}", value(t, i));
            }
            csv.push('\n');
        }
    }
    fs::write(f.path("ds/rec.csv"), &csv).unwrap();
    csv
}

fn line_of(t: usize, i: usize) -> usize {
    2 + t * SAMPLES + i
}

/// `handsyn check` on the fixture: (exit code, stdout, stderr).
fn check(f: &Fixture, command: &str) -> (i32, String, String) {
    let out = common::handsyn(f.dir.path(), &[command, "p.toml"]);
    (
        out.status.code().unwrap_or(-1),
        String::from_utf8_lossy(&out.stdout).into_owned(),
        String::from_utf8_lossy(&out.stderr).into_owned(),
    )
}

/// The finding line of `kind` (exactly one), from check's report.
fn finding<'a>(out: &'a str, severity: &str, kind: &str) -> &'a str {
    let found: Vec<&str> = out
        .lines()
        .filter(|l| {
            let w: Vec<&str> = l.split_whitespace().collect();
            w.len() > 2 && w[0] == severity && w[1] == kind
        })
        .collect();
    assert_eq!(found.len(), 1, "one {severity} {kind} expected:\n{out}");
    found[0]
}

#[test]
fn clean_data_passes_with_every_channel_listed() {
    let f = Fixture::new();
    recordings(&f, 1.0, &[]);
    let (code, out, err) = check(&f, "check");
    assert_eq!(code, 0, "{out}{err}");
    assert!(out.contains("bad: 1 recording file(s), 200 rows, 20 trials"), "{out}");
    assert!(out.contains("findings: 0 error(s), 0 warning(s)"), "{out}");
    for j in ["TR", "TA", "LP"] {
        assert!(out.lines().any(|l| l.trim_start().starts_with(&format!("{j} ")) && l.contains(&format!("→ {j}"))), "{out}");
    }
}

#[test]
fn an_unused_channel_at_179_degrees_is_a_warning_naming_where() {
    let f = Fixture::new();
    f.edit("ds/dataset.toml", "recordings =", "units = \"deg\"\nrecordings =");
    // a degrees file (every angle ×180/π) with a little-finger DIP the profile does not read
    let dip = |t: usize, i: usize| if (t, i) == (7, 4) { 179.0 } else { 10.0 * i as f64 };
    recordings(&f, 180.0 / std::f64::consts::PI, &[("L_DIP", &dip)]);
    let (code, out, err) = check(&f, "check");
    assert_eq!(code, 0, "a warning is not an error: {out}{err}");
    let w = finding(&out, "warning", "unused-channel");
    assert!(w.contains("channel L_DIP is not used by the profile; range [0, 179] deg"), "{w}");
    assert!(w.contains(&format!("rec.csv:{} (object", line_of(7, 4))) && w.ends_with("(179)"), "{w}");
    assert!(out.contains("findings: 0 error(s), 1 warning(s)"), "{out}");
}

#[test]
fn degrees_declared_as_radians_is_an_error_and_the_reverse_too() {
    let f = Fixture::new();
    recordings(&f, 180.0 / std::f64::consts::PI, &[]);
    let (code, out, _) = check(&f, "check");
    assert_eq!(code, 1, "{out}");
    let e = finding(&out, "error", "units");
    assert!(e.contains("they look like degrees, but the dataset declares rad"), "{e}");
    // radians declared as degrees: no angle beyond 2π "degrees" anywhere
    let f = Fixture::new();
    f.edit("ds/dataset.toml", "recordings =", "units = \"deg\"\nrecordings =");
    recordings(&f, 1.0, &[]);
    let (code, out, _) = check(&f, "check");
    assert_eq!(code, 1, "{out}");
    assert!(finding(&out, "error", "units").contains("the values look like radians, but the dataset declares deg"), "{out}");
}

#[test]
fn a_one_sample_spike_of_50_rad_is_found_where_it_is() {
    let f = Fixture::new();
    recordings(&f, 1.0, &[]);
    // IM (field 8: object, trial, time, TR…) of trial 3, sample 5
    f.set_field(line_of(3, 5), 8, "50.0");
    let (code, out, _) = check(&f, "check");
    // on_limit = "error": beyond the hand's limits is an error
    assert_eq!(code, 1, "{out}");
    let at = format!("rec.csv:{} (object sewing_needle, trial 4)", line_of(3, 5));
    let spike = finding(&out, "warning", "spike");
    assert!(spike.contains("1 sample(s) of channel IM jump more than 0.5 rad") && spike.contains(&at) && spike.ends_with("(50)"), "{spike}");
    let beyond = finding(&out, "error", "beyond-limits");
    assert!(beyond.contains("1 sample(s) of joint IM outside the hand's limits [-0.4, 1.7] rad") && beyond.contains(&at), "{beyond}");
    // under on_limit = "warn" both are warnings, and check passes
    f.edit("model-15.toml", "on_limit = \"error\"", "on_limit = \"warn\"");
    let (code, out, _) = check(&f, "check");
    assert_eq!(code, 0, "{out}");
    finding(&out, "warning", "beyond-limits");
    // many spikes: counted, the worst shown, the first 20 listed one by one
    let g = Fixture::new();
    let glitch = |_t: usize, i: usize| if i % 3 == 2 { 3.0 } else { 0.0 };
    recordings(&g, 1.0, &[("GL", &glitch)]);
    let (_, many, _) = check(&g, "check");
    assert!(finding(&many, "warning", "spike").contains("60 sample(s) of channel GL jump"), "{many}");
    let listed: Vec<&str> = many.lines().filter(|l| l.trim_start().starts_with("note    spike-sample")).collect();
    assert_eq!(listed.len(), 20, "{many}");
    assert!(listed[0].contains(&format!("rec.csv:{} (object sewing_needle, trial 1) (3)", line_of(0, 2))), "{}", listed[0]);
    assert!(listed[19].contains("spike 20 of 60"), "{}", listed[19]);
    // status runs the same checks: it shows the warnings, then the stages
    let (code, out, _) = check(&f, "status");
    assert_eq!(code, 0, "{out}");
    assert!(out.contains("check: warning: 1 sample(s) of joint IM outside") && out.contains("ingest"), "{out}");
}

#[test]
fn status_stops_on_the_errors_check_finds() {
    let f = Fixture::new();
    recordings(&f, 180.0 / std::f64::consts::PI, &[]);
    let (code, out, err) = check(&f, "status");
    assert_eq!(code, 1, "{out}");
    assert!(out.contains("check: error:") && err.contains("check found"), "{out}{err}");
    assert!(!out.contains("stale"), "status went on: {out}");
}

#[test]
fn dead_and_doubled_channels_short_trials_too_few_postures_and_a_stray_layout() {
    let f = Fixture::new();
    let varying = |t: usize, i: usize| (t * SAMPLES + i) as f64 * 0.01;
    recordings(&f, 1.0, &[("DEAD", &|_, _| 0.25), ("X1", &varying), ("X2", &varying)]);
    f.edit("ds/dataset.toml", "rule = \"last-sample\"", "rule = \"final-window\"\nwindow_s = 0.5");
    fs::write(f.path("ds/objects.toml"), "[object.teapot]\ncontacts = [\"thumb.distal\", \"index.distal\"]\n").unwrap();
    let (code, out, err) = check(&f, "check");
    assert_eq!(code, 0, "{out}{err}");
    assert!(finding(&out, "warning", "constant-channel").contains("channel DEAD holds 0.25 on every sample"), "{out}");
    assert!(finding(&out, "warning", "duplicate-channel").contains("channels X1 and X2 are equal on every sample"), "{out}");
    // every trial lasts 0.09 s (10 samples, 10 ms apart) < 0.5 s
    let short = finding(&out, "warning", "short-trial");
    assert!(short.contains("20 trial(s) last less than the posture window of 0.5 s"), "{short}");
    assert!(finding(&out, "warning", "layout-without-trials").contains("object `teapot`"), "{out}");
    // the four objects of the recordings have no entry: defaults place them, said as notes
    let defaulted: Vec<&str> = out.lines().filter(|l| l.trim_start().starts_with("note    layout-default")).collect();
    assert_eq!(defaulted.len(), 4, "{out}");
    assert!(defaulted.iter().any(|l| l.contains("object `sewing_needle` has no entry in")), "{out}");
    // the three unused channels, within what a joint reaches, are notes, not warnings
    assert_eq!(out.lines().filter(|l| l.trim_start().starts_with("note    unused-channel")).count(), 3, "{out}");

    // 3 trials: 3 postures for 15 joints span at most 2 directions about their mean
    let f = Fixture::new();
    let csv = recordings(&f, 1.0, &[]);
    let kept: Vec<&str> = csv.lines().take(1 + 3 * SAMPLES).collect();
    fs::write(f.path("ds/rec.csv"), kept.join("\n") + "\n").unwrap();
    let (code, out, _) = check(&f, "check");
    assert_eq!(code, 0, "{out}");
    assert!(finding(&out, "warning", "degenerate").contains("the 3 postures that enter PCA span 2 of the hand's 15 joint directions"), "{out}");
}

#[test]
fn a_run_keeps_the_findings_in_quality_parquet_and_shows_them_and_every_grasp_on_the_page() {
    let f = Fixture::new();
    recordings(&f, 1.0, &[]);
    f.set_field(line_of(3, 5), 8, "50.0");
    f.edit("model-15.toml", "on_limit = \"error\"", "on_limit = \"warn\"");
    let p = fs::read_to_string(f.path("p.toml")).unwrap()
        + "[[stage]]\nname = \"sweep\"\nk_ss = [100.0]\nk_stru = [1.0]\nf_min = 0.1\ncosts = [\"psi_f\"]\nsubsets = [\"nested-forward\"]\n[[stage]]\nname = \"report\"\n";
    fs::write(f.path("p.toml"), p).unwrap();
    let (ok, err) = f.run();
    assert!(ok, "{err}");
    let dir = f.path("reports/bad");
    let q = handsyn::report::read_parquet(&dir.join("quality.parquet")).unwrap();
    let col = |c: &str| q.column(c).unwrap().clone();
    let kinds: Vec<String> = (0..q.height()).map(|i| col("kind").str().unwrap().get(i).unwrap().to_string()).collect();
    assert_eq!(kinds, ["beyond-limits", "spike", "spike-sample"], "warnings by kind, then the spike listed");
    assert_eq!(col("severity").str().unwrap().get(2), Some("note"));
    assert_eq!(col("line").u64().unwrap().get(2), Some(line_of(3, 5) as u64));
    for i in 0..2 {
        assert_eq!(col("severity").str().unwrap().get(i), Some("warning"));
        assert_eq!(col("joint").str().unwrap().get(i), Some("IM"));
        assert_eq!(col("count").u64().unwrap().get(i), Some(1));
        assert_eq!(col("line").u64().unwrap().get(i), Some(line_of(3, 5) as u64));
        assert_eq!(col("worst_value").f64().unwrap().get(i), Some(50.0));
        assert_eq!(col("object").str().unwrap().get(i), Some("sewing_needle"));
        assert_eq!(col("trial").str().unwrap().get(i), Some("4"));
        assert!(col("file").str().unwrap().get(i).unwrap().ends_with("rec.csv"));
        assert_eq!(col("stage").str().unwrap().get(i), Some("ingest"));
    }
    // a run that finds everything up to date still says what is on record
    let again = common::ok(common::handsyn(f.dir.path(), &["run", "p.toml", "--quiet"]));
    assert!(again.contains("ingest: up to date, skipped\n  data check on record: 2 warning(s), 1 note(s) in quality.parquet"), "{again}");
    let page = fs::read_to_string(dir.join("index.html")).unwrap();
    assert!(page.contains("<h2 id=\"quality\">Data quality</h2>") && page.contains("2 warning(s), 1 note(s)"), "page lacks the quality section");
    assert!(page.contains(&format!("rec.csv:{} (object sewing_needle, trial 4)", line_of(3, 5))));
    // every grasp in the Grasps table, with its status and counts as grasps.parquet has them
    let g = handsyn::report::read_parquet(&dir.join("grasps.parquet")).unwrap();
    let object = g.column("object").unwrap().str().unwrap().clone();
    let status = g.column("status").unwrap().str().unwrap().clone();
    let rank = g.column("rank_g").unwrap().u32().unwrap().clone();
    let e = g.column("e").unwrap().u32().unwrap().clone();
    let grasps_section = &page[page.find("<h2 id=\"grasps\">").unwrap()..];
    let table = &grasps_section[..grasps_section.find("</table>").unwrap()];
    let mut objects: Vec<&str> = (0..g.height()).map(|i| object.get(i).unwrap()).collect();
    objects.dedup();
    assert_eq!(table.matches("<tr><td class=\"l\">").count(), objects.len());
    for i in 0..g.height() {
        let o = object.get(i).unwrap();
        // the object's cell links to its drawing
        let row = table
            .lines()
            .find(|l| l.starts_with("<tr><td class=\"l\"><a href=\"#grasp-") && l.contains(&format!("\">{o}</a></td>")))
            .unwrap_or_else(|| panic!("no row for {o}"));
        let st = status.get(i).unwrap();
        assert!(row.contains(&format!("<td>{}</td>", rank.get(i).unwrap())) && row.contains(&format!("<td>{}</td>", e.get(i).unwrap())), "{row}");
        assert!(if st == "ok" { row.ends_with("<td class=\"l\">ok</td></tr>") } else { row.contains("<b>") }, "{o}: {st} → {row}");
    }
}

#[test]
fn the_degrees_profile_reads_a_degrees_file_into_the_same_postures_as_the_radians_file() {
    let rad = Fixture::new();
    recordings(&rad, 1.0, &[]);
    let deg = Fixture::new();
    recordings(&deg, 180.0 / std::f64::consts::PI, &[]);
    fs::copy(common::root().join("datasets/profiles/angles-15-deg.toml"), deg.path("angles-15-deg.toml")).unwrap();
    deg.edit("ds/dataset.toml", "profile = \"../model-15.toml\"", "profile = \"../angles-15-deg.toml\"");
    let (code, out, err) = check(&deg, "check");
    assert_eq!(code, 0, "{out}{err}");
    assert!(out.contains("units deg") && out.contains("findings: 0 error(s), 0 warning(s)"), "{out}");
    for f in [&rad, &deg] {
        let (ok, err) = f.run();
        assert!(ok, "{err}");
    }
    let read = |f: &Fixture| handsyn::report::read_parquet(&f.path("reports/bad/postures.parquet")).unwrap();
    let (a, b) = (read(&rad), read(&deg));
    assert_eq!(a.height(), b.height());
    for j in ["TR", "TA", "IM", "LP"] {
        let (x, y) = (a.column(&format!("{j}_rad")).unwrap().f64().unwrap().clone(), b.column(&format!("{j}_rad")).unwrap().f64().unwrap().clone());
        for i in 0..a.height() {
            // the degrees file holds 6 decimals of degrees: 1e-6° ≈ 1.7e-8 rad
            assert!((x.get(i).unwrap() - y.get(i).unwrap()).abs() < 2e-8, "{j} row {i}");
        }
    }
}

/// `drop_spikes = true`: the 50-rad sample is dropped before the posture rule, so the run gives
/// exactly the reports of the same recordings without that row, and says so (a note in check
/// and in quality.parquet, with the line); a spike on a trial's first sample, which has one
/// neighbour only, is not dropped and stays an error.
#[test]
fn drop_spikes_removes_the_spike_before_the_posture_rule_and_says_so() {
    let every = |f: &Fixture| {
        f.edit("ds/dataset.toml", "rule = \"last-sample\"", "rule = \"every-sample\"");
    };
    let spiked = Fixture::new();
    let csv = recordings(&spiked, 1.0, &[]);
    every(&spiked);
    spiked.set_field(line_of(3, 5), 8, "50.0");
    spiked.edit("ds/dataset.toml", "[posture]", "drop_spikes = true\n[posture]");
    let (code, out, _) = check(&spiked, "check");
    assert_eq!(code, 0, "the dropped sample is not held against the limits:\n{out}");
    finding(&out, "warning", "spike");
    let dropped = finding(&out, "note", "spikes-dropped");
    assert!(dropped.contains("1 row(s) with a spike") && dropped.contains(&format!("rec.csv:{} (object sewing_needle, trial 4)", line_of(3, 5))), "{dropped}");
    let (ok, err) = spiked.run();
    assert!(ok, "{err}");
    // the reference: the same recordings with the spike's row taken out, and no dropping
    let clean = Fixture::new();
    let lines: Vec<&str> = csv.lines().collect();
    let without: Vec<&str> = lines.iter().enumerate().filter(|(i, _)| i + 1 != line_of(3, 5)).map(|(_, l)| *l).collect();
    fs::write(clean.path("ds/rec.csv"), without.join("\n") + "\n").unwrap();
    every(&clean);
    let (ok, err) = clean.run();
    assert!(ok, "{err}");
    for table in ["postures.parquet", "samples.parquet", "synergies.parquet", "grasps.parquet"] {
        let a = handsyn::report::read_parquet(&spiked.path("reports/bad").join(table)).unwrap();
        let b = handsyn::report::read_parquet(&clean.path("reports/bad").join(table)).unwrap();
        assert!(a == b, "{table} differs from the recordings without the spike's row");
    }
    let q = handsyn::report::read_parquet(&spiked.path("reports/bad/quality.parquet")).unwrap();
    let kind = q.column("kind").unwrap().str().unwrap().clone();
    let row = (0..q.height()).find(|&i| kind.get(i) == Some("spikes-dropped")).expect("a spikes-dropped row");
    assert_eq!(q.column("count").unwrap().u64().unwrap().get(row), Some(1));
    assert_eq!(q.column("line").unwrap().u64().unwrap().get(row), Some(line_of(3, 5) as u64));
    assert_eq!(q.column("worst_value").unwrap().f64().unwrap().get(row), None);
    // a trial's first sample has one neighbour: never dropped
    let first = Fixture::new();
    recordings(&first, 1.0, &[]);
    first.set_field(line_of(3, 0), 8, "50.0");
    first.edit("ds/dataset.toml", "[posture]", "drop_spikes = true\n[posture]");
    let (code, out, _) = check(&first, "check");
    assert_eq!(code, 1, "{out}");
    finding(&out, "error", "beyond-limits");
    assert!(!out.contains("spikes-dropped"), "{out}");
}
