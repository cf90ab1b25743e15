//! Running a sweep on a Slurm cluster: three batch scripts (the stages before the sweep once, the
//! shards as a job array, the merge), chained by `--dependency=afterok`, submitted with `sbatch`.
//!
//! Assumes a filesystem shared by the submitting host and every node (the dataset, the reports
//! folder and the handsyn binary at the same paths). The scripts call the binary that wrote
//! them, by absolute path.

use std::path::{Path, PathBuf};
use std::process::Command;

use serde::{Deserialize, Serialize};

use crate::dataset::Dataset;
use crate::error::{Error, Result};
use crate::pipeline::Pipeline;

/// Folder of the scripts, logs and submission record, under the dataset's reports folder.
pub use crate::pipeline::SLURM_DIR;

/// What to submit.
#[derive(Debug, Clone)]
pub struct SlurmSpec {
    /// The handsyn binary the jobs run (absolute).
    pub handsyn: PathBuf,
    /// Working folder of the jobs (absolute).
    pub workdir: PathBuf,
    /// Arguments naming the pipeline and its overrides (pipeline, --dataset, --reports,
    /// --synergies), absolute paths.
    pub target_args: Vec<String>,
    /// Dataset name (job names) and its reports folder (absolute).
    pub dataset: String,
    pub reports_dir: PathBuf,
    pub shards: usize,
    pub partition: Option<String>,
    /// Time limit per job, in Slurm's syntax (e.g. `30:00`).
    pub time: Option<String>,
    /// CPUs per shard (rayon threads).
    pub cpus: usize,
}

/// The three batch scripts.
#[derive(Debug, Clone, PartialEq)]
pub struct SlurmScripts {
    pub prepare: String,
    pub shards: String,
    pub merge: String,
}

/// Job ids of one submission (updated by a resubmission), kept in `slurm/submission.json`.
#[derive(Debug, Clone, Serialize, Deserialize, PartialEq)]
pub struct Submission {
    pub shards: usize,
    pub prepare: String,
    pub array: String,
    pub merge: String,
    /// Jobs that re-ran single shards: (shard, job id).
    #[serde(default)]
    pub resubmitted: Vec<(usize, String)>,
}

/// A submission's target as the command line gave it (paths as typed; made absolute here).
#[derive(Debug, Clone)]
pub struct SlurmTarget {
    pub pipeline: PathBuf,
    pub dataset: Option<PathBuf>,
    pub reports: Option<PathBuf>,
    pub synergies: Option<PathBuf>,
}

/// The jobs' shape: shard count and the resources of each job.
#[derive(Debug, Clone)]
pub struct SlurmJobs {
    pub shards: usize,
    pub partition: Option<String>,
    pub time: Option<String>,
    pub cpus: usize,
}

/// A partition name (or a comma-separated list of them) as Slurm spells it: letters, digits,
/// `-`, `_`, `.`; anything else would change the `#SBATCH` line it goes into.
fn check_partition(p: &str) -> Result<()> {
    let ok = p
        .split(',')
        .all(|n| !n.is_empty() && n.chars().all(|c| c.is_ascii_alphanumeric() || "-_.".contains(c)));
    if ok {
        Ok(())
    } else {
        Err(Error::flag("--partition", format!("`{p}` is not a Slurm partition name (letters, digits, '-', '_', '.', comma-separated)")))
    }
}

/// A time limit in one of Slurm's forms: `M`, `M:S`, `H:M:S`, `D-H`, `D-H:M`, `D-H:M:S`, or
/// `UNLIMITED` / `INFINITE`.
fn check_time(t: &str) -> Result<()> {
    let digits = |s: &str| !s.is_empty() && s.len() <= 6 && s.chars().all(|c| c.is_ascii_digit());
    let clock = |s: &str, max_parts: usize| {
        let parts: Vec<&str> = s.split(':').collect();
        parts.len() <= max_parts && parts.iter().all(|p| digits(p))
    };
    let ok = matches!(t, "UNLIMITED" | "INFINITE" | "unlimited" | "infinite")
        || match t.split_once('-') {
            Some((d, rest)) => digits(d) && clock(rest, 3),
            None => clock(t, 3),
        };
    if ok {
        Ok(())
    } else {
        Err(Error::flag("--time", format!("`{t}` is not a Slurm time limit (minutes, M:S, H:M:S, D-H, D-H:M, D-H:M:S or UNLIMITED)")))
    }
}

fn absolute(p: &Path) -> Result<PathBuf> {
    std::path::absolute(p).map_err(|e| Error::io(p, "cannot make absolute", e))
}

impl SlurmSpec {
    /// The spec of a submission from the folder this process runs in: the pipeline and the
    /// dataset loaded (so a broken one fails here, before any script), every path absolute, the
    /// scripts calling this very binary.
    pub fn for_target(target: &SlurmTarget, jobs: SlurmJobs) -> Result<SlurmSpec> {
        if jobs.shards == 0 {
            return Err(Error::flag("--shards", "need at least one shard"));
        }
        if jobs.cpus == 0 {
            return Err(Error::flag("--cpus", "need at least one CPU per job"));
        }
        if let Some(p) = &jobs.partition {
            check_partition(p)?;
        }
        if let Some(t) = &jobs.time {
            check_time(t)?;
        }
        let mut args = vec![absolute(&target.pipeline)?.display().to_string()];
        for (flag, v) in [
            ("--dataset", &target.dataset),
            ("--reports", &target.reports),
            ("--synergies", &target.synergies),
        ] {
            if let Some(v) = v {
                args.push(flag.into());
                args.push(absolute(v)?.display().to_string());
            }
        }
        let p = Pipeline::load(&target.pipeline)?;
        let dataset = Dataset::load(target.dataset.as_deref().unwrap_or(&p.dataset))?;
        let reports_dir = absolute(target.reports.as_deref().unwrap_or(&p.reports))?.join(&dataset.name);
        let handsyn = std::env::current_exe()
            .map_err(|e| Error::io(Path::new("handsyn"), "cannot find its own binary", e))?;
        Ok(SlurmSpec {
            handsyn,
            workdir: absolute(Path::new("."))?,
            target_args: args,
            dataset: dataset.name.clone(),
            reports_dir,
            shards: jobs.shards,
            partition: jobs.partition,
            time: jobs.time,
            cpus: jobs.cpus,
        })
    }
}

fn quote(s: &str) -> String {
    if !s.is_empty()
        && s.chars()
            .all(|c| c.is_ascii_alphanumeric() || "/._-+=:,@%".contains(c))
    {
        s.to_string()
    } else {
        format!("'{}'", s.replace('\'', r"'\''"))
    }
}

impl SlurmSpec {
    fn dir(&self) -> PathBuf {
        self.reports_dir.join(SLURM_DIR)
    }

    fn header(&self, name: &str, log: &str, cpus: usize) -> String {
        let mut h = String::from("#!/bin/bash\n");
        h += &format!("#SBATCH --job-name=handsyn-{}-{name}\n", self.dataset);
        h += &format!("#SBATCH --cpus-per-task={cpus}\n");
        h += "#SBATCH --ntasks=1\n";
        if let Some(p) = &self.partition {
            h += &format!("#SBATCH --partition={p}\n");
        }
        if let Some(t) = &self.time {
            h += &format!("#SBATCH --time={t}\n");
        }
        h += &format!(
            "#SBATCH --output={}\n",
            self.dir().join("logs").join(log).display()
        );
        h
    }

    fn command(&self, extra: &str) -> String {
        let args: Vec<String> = self.target_args.iter().map(|a| quote(a)).collect();
        format!(
            "set -euo pipefail\ncd {}\nexport RAYON_NUM_THREADS=\"${{SLURM_CPUS_PER_TASK:-1}}\"\nexec {} sweep {} {extra} --quiet\n",
            quote(&self.workdir.display().to_string()),
            quote(&self.handsyn.display().to_string()),
            args.join(" ")
        )
    }

    /// What `submit slurm --dry-run` prints: each script under the path it would be written
    /// to, then the sbatch chain.
    pub fn dry_run_text(&self) -> String {
        let s = self.scripts();
        let mut out = String::new();
        for (name, text) in [
            ("prepare.sbatch", &s.prepare),
            ("shards.sbatch", &s.shards),
            ("merge.sbatch", &s.merge),
        ] {
            out += &format!("# {}\n{text}\n", self.dir().join(name).display());
        }
        out += "# submitted as:\n";
        out += "P=$(sbatch --parsable prepare.sbatch)\n";
        out += "A=$(sbatch --parsable --dependency=afterok:$P shards.sbatch)\n";
        out += "sbatch --parsable --dependency=afterok:$A merge.sbatch\n";
        out
    }

    /// Where scripts, logs and job ids go: `reports/<dataset>/slurm/`.
    pub fn slurm_dir(&self) -> PathBuf {
        self.dir()
    }

    /// The scripts: `prepare` runs the stages before the sweep, `shards` is an array job
    /// 1..=N each running `handsyn sweep --shard $SLURM_ARRAY_TASK_ID/N`, `merge` merges the
    /// parts and runs the stages after the sweep.
    pub fn scripts(&self) -> SlurmScripts {
        let n = self.shards;
        SlurmScripts {
            prepare: self.header("prepare", "prepare-%j.out", self.cpus)
                + &self.command("--prepare"),
            shards: self.header("shard", "shard-%a-%A.out", self.cpus)
                + &format!("#SBATCH --array=1-{n}\n")
                + &self.command(&format!("--shard \"$SLURM_ARRAY_TASK_ID/{n}\"")),
            merge: self.header("merge", "merge-%j.out", self.cpus) + &self.command("--merge"),
        }
    }

    /// Writes the scripts under `reports/<dataset>/slurm/` and returns their paths
    /// (prepare, shards, merge).
    pub fn write_scripts(&self) -> Result<[PathBuf; 3]> {
        let dir = self.dir();
        let logs = dir.join("logs");
        std::fs::create_dir_all(&logs).map_err(|e| Error::io(&logs, "cannot create folder", e))?;
        let s = self.scripts();
        let paths = [
            dir.join("prepare.sbatch"),
            dir.join("shards.sbatch"),
            dir.join("merge.sbatch"),
        ];
        for (p, text) in paths.iter().zip([&s.prepare, &s.shards, &s.merge]) {
            crate::report::write_text_atomic(p, text)?;
        }
        Ok(paths)
    }

    /// Submits prepare, then the shards after it, then the merge after every shard
    /// (`afterok`), recording the job ids in `slurm/submission.json`.
    pub fn submit(&self) -> Result<Submission> {
        // before any script is written: without Slurm there is nothing to submit them to
        if !on_path("sbatch") {
            return Err(Error::slurm("sbatch", "not found on PATH: is Slurm's client installed? (nothing was written; `--dry-run` prints the scripts)"));
        }
        let [prepare, shards, merge] = self.write_scripts()?;
        let p = sbatch(&[], &prepare)?;
        let a = sbatch(&[format!("--dependency=afterok:{p}")], &shards)?;
        let m = sbatch(&[format!("--dependency=afterok:{a}")], &merge)?;
        let sub = Submission {
            shards: self.shards,
            prepare: p,
            array: a,
            merge: m,
            resubmitted: vec![],
        };
        self.record(&sub)?;
        Ok(sub)
    }

    fn record(&self, sub: &Submission) -> Result<()> {
        let path = self.dir().join("submission.json");
        let text = serde_json::to_string_pretty(sub)
            .map_err(|e| Error::json(&path, "", e))?;
        crate::report::write_text_atomic(&path, &text)
    }

    /// Reads the last submission's record.
    pub fn submission(&self) -> Result<Submission> {
        let path = self.dir().join("submission.json");
        let text = std::fs::read_to_string(&path).map_err(|e| {
            Error::io(
                &path,
                "cannot read (was the sweep submitted with `handsyn submit slurm`?)",
                e,
            )
        })?;
        serde_json::from_str(&text).map_err(|e| {
            Error::json(&path, "not a submission record: ", e)
        })
    }

    /// Runs shard `k` again (after it failed or was cancelled): cancels what is left of its
    /// old job, submits it as a new one-task array, and replaces the merge job with one that
    /// waits (`afterok`) for the new job and for every shard still pending or running.
    pub fn resubmit(&self, k: usize) -> Result<Submission> {
        let mut sub = self.submission()?;
        if k == 0 || k > sub.shards {
            return Err(Error::flag(
                "handsyn submit slurm --resubmit",
                format!("shard {k} is not in 1..={}", sub.shards),
            ));
        }
        let shards = self.dir().join("shards.sbatch");
        // the old attempts at shard k, if still queued or running, would race the new one
        let mut old = vec![format!("{}_{k}", sub.array)];
        old.extend(
            sub.resubmitted
                .iter()
                .filter(|(s, _)| *s == k)
                .map(|(_, j)| format!("{j}_{k}")),
        );
        run_slurm("scancel", &old)?;
        let new = sbatch(&[format!("--array={k}")], &shards)?;
        let mut jobs = vec![sub.array.clone()];
        jobs.extend(sub.resubmitted.iter().map(|(_, j)| j.clone()));
        let active: Vec<String> = run_slurm(
            "squeue",
            &[
                "-h".into(),
                "-r".into(),
                "-o".into(),
                "%i".into(),
                "-j".into(),
                jobs.join(","),
            ],
        )?
        .lines()
        .map(str::trim)
        .filter(|j| !j.is_empty() && !old.iter().any(|o| o == j))
        .map(String::from)
        .collect();
        run_slurm("scancel", std::slice::from_ref(&sub.merge))?;
        let mut after = vec![new.clone()];
        after.extend(active);
        let merge = sbatch(
            &[format!("--dependency=afterok:{}", after.join(":"))],
            &self.dir().join("merge.sbatch"),
        )?;
        sub.resubmitted.push((k, new));
        sub.merge = merge;
        self.record(&sub)?;
        Ok(sub)
    }
}

/// Whether an executable file `program` is in a folder of PATH.
fn on_path(program: &str) -> bool {
    use std::os::unix::fs::PermissionsExt;
    std::env::var_os("PATH").is_some_and(|paths| {
        std::env::split_paths(&paths).any(|d| {
            std::fs::metadata(d.join(program)).is_ok_and(|m| m.is_file() && m.permissions().mode() & 0o111 != 0)
        })
    })
}

fn run_slurm(program: &str, args: &[String]) -> Result<String> {
    let out = Command::new(program).args(args).output().map_err(|e| {
        Error::io(
            Path::new(program),
            "cannot run (is Slurm's client installed and on PATH?)",
            e,
        )
    })?;
    // scancel of a job that is already gone is fine; anything else non-zero is an error
    if !out.status.success() && program != "scancel" {
        return Err(Error::slurm(
            format!("{program} {}", args.join(" ")),
            format!(
                "exit status {}: {}",
                out.status,
                String::from_utf8_lossy(&out.stderr).trim()
            ),
        ));
    }
    Ok(String::from_utf8_lossy(&out.stdout).into_owned())
}

/// `sbatch --parsable ARGS SCRIPT` → the job id.
fn sbatch(args: &[String], script: &Path) -> Result<String> {
    let mut a = vec!["--parsable".to_string()];
    a.extend(args.iter().cloned());
    a.push(script.display().to_string());
    let out = run_slurm("sbatch", &a)?;
    // --parsable prints "jobid" or "jobid;cluster"
    let id = out.trim().split(';').next().unwrap_or("").to_string();
    if id.is_empty() || !id.chars().all(|c| c.is_ascii_digit()) {
        return Err(Error::slurm(
            format!("sbatch {}", script.display()),
            format!("unexpected output `{}` (expected a job id)", out.trim()),
        ));
    }
    Ok(id)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn spec() -> SlurmSpec {
        SlurmSpec {
            handsyn: "/opt/handsyn/bin/handsyn".into(),
            workdir: "/home/lab/handsyn".into(),
            target_args: vec![
                "/home/lab/handsyn/pipelines/default.toml".into(),
                "--reports".into(),
                "/scratch/my reports".into(),
            ],
            dataset: "santello-synthetic".into(),
            reports_dir: "/scratch/my reports/santello-synthetic".into(),
            shards: 8,
            partition: Some("short".into()),
            time: Some("30:00".into()),
            cpus: 2,
        }
    }

    #[test]
    fn scripts_chain_prepare_array_merge() {
        let s = spec().scripts();
        assert!(s.shards.contains("#SBATCH --array=1-8\n"));
        assert!(s.shards.contains("--shard \"$SLURM_ARRAY_TASK_ID/8\""));
        assert!(s.prepare.contains(" sweep ") && s.prepare.contains("--prepare"));
        assert!(s.merge.contains("--merge"));
        for text in [&s.prepare, &s.shards, &s.merge] {
            assert!(text.starts_with("#!/bin/bash\n"));
            assert!(text.contains("#SBATCH --partition=short\n"));
            assert!(text.contains("#SBATCH --time=30:00\n"));
            assert!(text.contains("#SBATCH --cpus-per-task=2\n"));
            // a path with a space is quoted for the shell
            assert!(text.contains("'/scratch/my reports'"));
            assert!(text.contains("exec /opt/handsyn/bin/handsyn sweep "));
        }
    }

    #[test]
    fn quoting_is_shell_safe() {
        assert_eq!(quote("/a/b-c.toml"), "/a/b-c.toml");
        assert_eq!(quote("it's"), r"'it'\''s'");
        assert_eq!(quote(""), "''");
    }
}
