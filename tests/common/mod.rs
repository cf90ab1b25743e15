//! Helpers shared by the integration tests.
#![allow(dead_code)]

pub mod fixture;
pub mod mat;

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};
use std::process::{Command, Output};

/// The repository root.
pub fn root() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
}

/// The shared folder beside the repository (CI has it).
pub fn shared() -> PathBuf {
    let p = root().join("../shared");
    assert!(
        p.is_dir(),
        "tests need ../shared beside the repository ({})",
        p.display()
    );
    p
}

/// The pipeline most tests run: the default one with the paper's curves (nested and single
/// subsets) instead of every subset, so that a debug-build run takes seconds, not minutes.
pub const QUICK: &str = "pipelines/quick.toml";

/// Runs the `handsyn` binary with `args` in `dir`.
pub fn handsyn(dir: &Path, args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_handsyn"))
        .args(args)
        .current_dir(dir)
        .output()
        .expect("handsyn runs")
}

/// The standard output of a command that must have succeeded (else both outputs, in the
/// failure message).
pub fn ok(out: std::process::Output) -> String {
    assert!(
        out.status.success(),
        "{}\n{}",
        String::from_utf8_lossy(&out.stdout),
        String::from_utf8_lossy(&out.stderr)
    );
    String::from_utf8_lossy(&out.stdout).into_owned()
}

/// Files below `dir`, recursively, sorted.
pub fn files_below(dir: &Path) -> Vec<PathBuf> {
    let mut out = Vec::new();
    if let Ok(rd) = std::fs::read_dir(dir) {
        for e in rd.flatten() {
            let p = e.path();
            if p.is_dir() {
                out.extend(files_below(&p));
            } else {
                out.push(p);
            }
        }
    }
    out.sort();
    out
}

/// Plain two-pass mean and covariance (divisor m − 1) of row-major m × n data.
pub fn two_pass(data: &[f64], n: usize) -> (Vec<f64>, Vec<Vec<f64>>) {
    let m = data.len() / n;
    let mut mean = vec![0.0; n];
    for r in data.chunks(n) {
        for j in 0..n {
            mean[j] += r[j];
        }
    }
    for v in &mut mean {
        *v /= m as f64;
    }
    let mut cov = vec![vec![0.0; n]; n];
    for r in data.chunks(n) {
        for i in 0..n {
            for j in 0..n {
                cov[i][j] += (r[i] - mean[i]) * (r[j] - mean[j]);
            }
        }
    }
    for row in &mut cov {
        for v in row {
            *v /= (m - 1) as f64;
        }
    }
    (mean, cov)
}

/// Explained-variance fractions from an SVD (nalgebra) of the centred m × n matrix.
pub fn svd_explained(data: &[f64], n: usize) -> Vec<f64> {
    let m = data.len() / n;
    let (mean, _) = two_pass(data, n);
    let x = nalgebra::DMatrix::from_fn(m, n, |i, j| data[i * n + j] - mean[j]);
    let mut s: Vec<f64> = x
        .svd(false, false)
        .singular_values
        .iter()
        .map(|s| s * s)
        .collect();
    s.sort_by(|a, b| b.partial_cmp(a).unwrap());
    let total: f64 = s.iter().sum();
    s.iter().map(|v| v / total).collect()
}

/// A deterministic pseudo-random stream for test data (a 64-bit LCG; not the library's).
pub struct Lcg(pub u64);

impl Lcg {
    /// Uniform on [0, 1).
    pub fn uniform(&mut self) -> f64 {
        self.0 = self
            .0
            .wrapping_mul(6364136223846793005)
            .wrapping_add(1442695040888963407);
        ((self.0 >> 11) as f64) / ((1u64 << 53) as f64)
    }
    /// Uniform on [−0.5, 0.5).
    pub fn centered(&mut self) -> f64 {
        self.uniform() - 0.5
    }
}

/// Column tables of reports/README.md: file → [(column, type)], with `<joint>` and `S<k>` rows
/// expanded for the given hand joints.
pub fn documented(joints: &[&str]) -> BTreeMap<String, Vec<(String, String)>> {
    let text = std::fs::read_to_string(root().join("reports/README.md")).unwrap();
    let mut out: BTreeMap<String, Vec<(String, String)>> = BTreeMap::new();
    let mut current = None;
    for line in text.lines() {
        if let Some(h) = line.strip_prefix("## `") {
            current = Some(h.trim_end_matches('`').to_string());
            out.insert(current.clone().unwrap(), Vec::new());
        } else if let (Some(file), Some(row)) = (&current, line.strip_prefix('|')) {
            let cells: Vec<&str> = row.split('|').map(str::trim).collect();
            if cells.len() < 3 || cells[0] == "column" || cells[0].starts_with("---") {
                continue;
            }
            let (name, ty) = (cells[0], cells[1].to_string());
            let names: Vec<String> = if name.contains("`<joint>`") {
                joints
                    .iter()
                    .map(|j| name.replace("`<joint>`", j))
                    .collect()
            } else if name.contains("`<k>`") {
                (1..=joints.len())
                    .map(|k| name.replace("`<k>`", &k.to_string()))
                    .collect()
            } else {
                vec![name.to_string()]
            };
            out.get_mut(file)
                .unwrap()
                .extend(names.into_iter().map(|n| (n, ty.clone())));
        }
    }
    out
}

/// The documented tables a default (quick) run does not write.
pub const NOT_IN_THE_DEFAULT_RUN: [&str; 6] = [
    "samples.parquet",
    "synergies_by_group.parquet",
    "variance_by_group.parquet",
    "reconstruction.parquet",
    "similarity.parquet",
    "bootstrap.parquet",
];
