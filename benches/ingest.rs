//! Ingest benchmark: a generated 1,000,000-row CyberGlove-layout CSV (23 sensors, 1,000 trials
//! of 1,000 unevenly spaced samples) through the cyberglove-23 profile.
//! Reports time, throughput and peak resident memory (VmHWM), which must stay bounded: rows
//! are streamed, never held as whole-file strings.
//!
//! Then a ~100 MB Ninapro-layout MAT-file (a 500,000 × 22 glove matrix, its labels and an EMG
//! matrix ingest passes over), uncompressed and compressed, through cyberglove-22: time and the
//! growth of peak memory, which is the glove matrix once (the file is read once, the samples
//! are not copied).
//!
//! Run: `cargo bench --bench ingest`

#[path = "../tests/common/mat.rs"]
#[allow(dead_code)]
mod mat;

use std::io::Write;
use std::time::Instant;

use handsyn::dataset::{ingest, Dataset, PostureRule};

const ROWS: usize = 1_000_000;
const SAMPLES_PER_TRIAL: usize = 1_000;
const SENSORS: [&str; 23] = [
    "T_Rot", "T_MCP", "T_IP", "T_ABD", "I_MCP", "I_PIP", "I_DIP", "I_ABD", "M_MCP", "M_PIP",
    "M_DIP", "M_ABD", "R_MCP", "R_PIP", "R_DIP", "R_ABD", "L_MCP", "L_PIP", "L_DIP", "L_ABD", "PA",
    "W_Pitch", "W_Yaw",
];

/// A memory figure of this process's /proc status (`VmHWM`, `VmRSS`), MiB (Linux).
fn status_mib(field: &str) -> f64 {
    let status = std::fs::read_to_string("/proc/self/status").unwrap_or_default();
    status
        .lines()
        .find_map(|l| l.strip_prefix(field)?.strip_prefix(':'))
        .and_then(|v| v.trim().trim_end_matches("kB").trim().parse::<f64>().ok())
        .map_or(f64::NAN, |kb| kb / 1024.0)
}

/// Peak resident set size of this process, MiB.
fn peak_rss_mib() -> f64 {
    status_mib("VmHWM")
}

/// Resident set size now, MiB, after resetting the peak to it (Linux: `clear_refs` 5).
fn reset_peak_rss_mib() -> f64 {
    let _ = std::fs::write("/proc/self/clear_refs", "5");
    status_mib("VmRSS")
}

fn main() {
    let root = std::path::PathBuf::from(env!("CARGO_MANIFEST_DIR"));
    let dir = tempfile::tempdir().unwrap();
    let csv_path = dir.path().join("big.csv");
    let t0 = Instant::now();
    {
        let mut w = std::io::BufWriter::new(std::fs::File::create(&csv_path).unwrap());
        write!(w, "subject,object,trial,time_s").unwrap();
        for s in SENSORS {
            write!(w, ",{s}").unwrap();
        }
        writeln!(w).unwrap();
        let mut t_state: u64 = 1;
        for r in 0..ROWS {
            let trial = r / SAMPLES_PER_TRIAL;
            let k = r % SAMPLES_PER_TRIAL;
            t_state = t_state
                .wrapping_mul(6364136223846793005)
                .wrapping_add(1442695040888963407);
            // uneven sampling: 5–30 ms steps
            let t = k as f64 * 0.0175 + ((t_state >> 40) as f64 / (1u64 << 24) as f64) * 0.0125;
            write!(w, "S{},obj{},{},{t:.4}", trial % 7 + 1, trial % 40, trial).unwrap();
            for (j, _) in SENSORS.iter().enumerate() {
                let v = -0.5 * ((k as f64) / SAMPLES_PER_TRIAL as f64) * (1.0 + 0.02 * j as f64)
                    + 0.01 * ((r + j) % 13) as f64;
                write!(w, ",{v:.6}").unwrap();
            }
            writeln!(w).unwrap();
        }
    }
    let bytes = std::fs::metadata(&csv_path).unwrap().len();
    println!(
        "generated {ROWS} rows, {:.1} MiB, in {:.2} s",
        bytes as f64 / 1048576.0,
        t0.elapsed().as_secs_f64()
    );
    let toml = format!(
        "name = \"bench\"\nhand = {:?}\nprofile = {:?}\nrecordings = [\"big.csv\"]\n[posture]\nrule = \"last-sample\"\n",
        root.join("datasets/hands/paradigmatic.toml"),
        root.join("datasets/profiles/cyberglove-23.toml")
    );
    std::fs::write(dir.path().join("dataset.toml"), toml).unwrap();
    let base = Dataset::load(dir.path()).unwrap();
    let rss_before = peak_rss_mib();
    println!("peak RSS before ingest: {rss_before:.1} MiB");
    for rule in [
        PostureRule::LastSample {},
        PostureRule::FinalWindow { window_s: 0.5 },
        PostureRule::EverySample {},
    ] {
        let mut ds = base.clone();
        ds.posture = rule;
        let t = Instant::now();
        let ing = ingest(&ds, &mut |_| {}).unwrap();
        let s = t.elapsed().as_secs_f64();
        assert_eq!(ing.n_rows as usize, ROWS);
        assert_eq!(ing.trials.len(), ROWS / SAMPLES_PER_TRIAL);
        println!(
            "{:<40} {:.2} s, {:.2} M rows/s, {:.0} MiB/s, peak RSS {:.1} MiB",
            format!("{rule:?}"),
            s,
            ROWS as f64 / s / 1e6,
            bytes as f64 / 1048576.0 / s,
            peak_rss_mib()
        );
        if rule != (PostureRule::EverySample {}) {
            // bounded: far below the file's size
            assert!(
                peak_rss_mib() - rss_before < 64.0,
                "ingest memory grew by {:.1} MiB",
                peak_rss_mib() - rss_before
            );
        }
    }
    println!(
        "(every-sample keeps every posture by design: {} MiB of f64 for {ROWS} × 15)",
        ROWS * 15 * 8 / 1048576
    );
    mat_files(dir.path(), &root);
}

/// The MAT-file part: a Ninapro-layout file of about 100 MB, read as is and compressed.
fn mat_files(dir: &std::path::Path, root: &std::path::Path) {
    const N: usize = 500_000;
    const RUN: usize = 1_000;
    const REST: usize = 100;
    let (mut labels, mut reps) = (Vec::with_capacity(N), Vec::with_capacity(N));
    let mut run = 0usize;
    while labels.len() < N {
        for _ in 0..REST.min(N - labels.len()) {
            labels.push(0.0);
            reps.push(0.0);
        }
        for _ in 0..RUN.min(N - labels.len()) {
            labels.push((run % 17 + 1) as f64);
            reps.push((run / 17 + 1) as f64);
        }
        run += 1;
    }
    let glove: Vec<f64> = (0..22 * N).map(|k| {
        let (j, i) = (k / N, k % N);
        10.0 + 30.0 * ((i % RUN) as f64 / RUN as f64) + 0.5 * (j % 7) as f64 + 0.01 * ((i + j) % 13) as f64
    }).collect();
    let emg = vec![0.5; 2 * N];
    let subject = [1.0];
    let vars = [
        mat::Var::double("emg", [N, 2], &emg),
        mat::Var::double("glove", [N, 22], &glove),
        mat::Var { name: "restimulus", class: 6, dims: [N, 1], values: &labels, stored: mat::Stored::U8, imag: None },
        mat::Var { name: "rerepetition", class: 6, dims: [N, 1], values: &reps, stored: mat::Stored::Double, imag: None },
        mat::Var::double("subject", [1, 1], &subject),
    ];
    let objects: String = (1..=17).map(|l| format!("{l} = \"grasp{l}\"\n")).collect();
    for compressed in [false, true] {
        let path = dir.join(if compressed { "big-v7.mat" } else { "big-v6.mat" });
        mat::write_mat(&path, &vars, compressed, false);
        let bytes = std::fs::metadata(&path).unwrap().len();
        let toml = format!(
            "name = \"bench\"\nhand = {:?}\nprofile = {:?}\nrecordings = [{:?}]\n[posture]\nrule = \"last-sample\"\n[mat]\nsamples = \"glove\"\nobject = \"restimulus\"\ntrial = \"rerepetition\"\nsubject = \"subject\"\nrate_hz = 2000\nskip = [0]\n[mat.objects]\n{objects}",
            root.join("datasets/hands/paradigmatic.toml"),
            root.join("datasets/profiles/cyberglove-22.toml"),
            path,
        );
        std::fs::write(dir.join("dataset.toml"), toml).unwrap();
        let ds = Dataset::load(dir).unwrap();
        let before = reset_peak_rss_mib();
        let t = Instant::now();
        let ing = ingest(&ds, &mut |_| {}).unwrap();
        let s = t.elapsed().as_secs_f64();
        assert_eq!(ing.trials.len(), run);
        let grew = peak_rss_mib() - before;
        let glove_mib = (22 * N * 8) as f64 / 1048576.0;
        println!(
            "MAT-file {} {:.1} MiB, {N} samples × 22: {s:.2} s, {:.0} MiB/s; peak RSS grew {grew:.1} MiB (the glove matrix: {glove_mib:.1} MiB)",
            if compressed { "compressed (v7)" } else { "uncompressed (v6)" },
            bytes as f64 / 1048576.0,
            bytes as f64 / 1048576.0 / s,
        );
        // the samples held once, plus the labels: never the file's bytes beside them
        assert!(grew < glove_mib * 1.25 + 16.0, "MAT ingest grew {grew:.1} MiB");
        std::fs::remove_file(&path).unwrap();
    }
}
