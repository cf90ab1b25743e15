//! The `handsyn` command line. Reports the library's typed errors; exits non-zero on any.

use std::path::{Path, PathBuf};
use std::process::ExitCode;
use std::time::Duration;

use clap::{Parser, Subcommand};
use indicatif::{ProgressBar, ProgressStyle};

use handsyn::hand::Hand;
use handsyn::pipeline::{self, Pipeline, RunOptions, StageAction, StageKind};
use handsyn::synth;

// the sweep builds and drops many small matrices per subset: mimalloc serves them about 10 %
// faster over the whole sweep than the system allocator (benches/sweep.rs uses it too)
#[global_allocator]
static GLOBAL: mimalloc::MiMalloc = mimalloc::MiMalloc;

/// Postural-synergy models of the human hand from data-glove recordings.
///
/// A run reads a dataset folder (dataset.toml, a glove profile, recordings: CSV, Parquet or MAT-files), takes one
/// posture per trial, and writes Parquet reports under reports/<dataset>/. Units: mm, N, rad.
#[derive(Parser)]
#[command(name = "handsyn", version, about, long_about)]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

/// Which pipeline, on which dataset, writing where.
#[derive(clap::Args)]
struct Target {
    /// Pipeline file (TOML).
    #[arg(default_value = "pipelines/default.toml")]
    pipeline: PathBuf,
    /// Run on this dataset folder (with its dataset.toml) instead of the pipeline's.
    #[arg(long)]
    dataset: Option<PathBuf>,
    /// Write reports under this folder instead of the pipeline's (reports/).
    #[arg(long)]
    reports: Option<PathBuf>,
    /// Folder with synergies.csv and mean_posture.csv, for a pipeline's `import` stage (a
    /// published synergy matrix instead of a PCA).
    #[arg(long, value_name = "DIR")]
    synergies: Option<PathBuf>,
}

impl Target {
    fn load(self) -> handsyn::Result<(Pipeline, RunOptions)> {
        let p = Pipeline::load(&self.pipeline)?;
        Ok((
            p,
            RunOptions {
                dataset: self.dataset,
                reports: self.reports,
                synergies: self.synergies,
                on_wait: Some(say_waiting),
                ..RunOptions::default()
            },
        ))
    }
}

/// Said on stderr when a run or shard starts waiting for another run to finish.
fn say_waiting(dir: &std::path::Path) {
    eprintln!("waiting: another handsyn run holds {}", dir.display());
}

fn parse_stage(p: &Pipeline, name: &str) -> handsyn::Result<StageKind> {
    p.stages
        .iter()
        .map(|s| s.kind)
        .find(|k| k.name() == name)
        .ok_or_else(|| {
            handsyn::Error::config(
                &p.path,
                "stage",
                format!(
                    "--force {name}: no such stage in this pipeline (stages: {})",
                    p.stages
                        .iter()
                        .map(|s| s.kind.name())
                        .collect::<Vec<_>>()
                        .join(" ")
                ),
            )
        })
}

/// The run summary for a person (warnings go to stderr).
fn report_text(r: &pipeline::RunReport, dry: bool) -> String {
    use std::fmt::Write;
    let mut out = String::new();
    for w in &r.warnings {
        eprintln!("warning: {w}");
    }
    let mut ran = 0;
    for s in &r.stages {
        match &s.action {
            StageAction::Skipped => {
                let _ = writeln!(out, "{}: up to date, skipped", s.stage.name());
                for n in &s.notes {
                    let _ = writeln!(out, "  {n}");
                }
            }
            StageAction::Ran(why) => {
                ran += 1;
                let _ = writeln!(out, "{}: ran ({why})", s.stage.name());
                for n in &s.notes {
                    let _ = writeln!(out, "  {n}");
                }
                // files beside the reports one by one; a folder of many (the plots) as a count
                let mut folders: Vec<(PathBuf, usize)> = Vec::new();
                for p in &s.written {
                    let dir = p.parent().map(Path::to_path_buf).unwrap_or_default();
                    if s.written
                        .iter()
                        .filter(|q| q.parent() == Some(&dir))
                        .count()
                        > 8
                    {
                        match folders.iter_mut().find(|f| f.0 == dir) {
                            Some(f) => f.1 += 1,
                            None => folders.push((dir, 1)),
                        }
                    } else {
                        let _ = writeln!(out, "  wrote {}", p.display());
                    }
                }
                for (dir, n) in folders {
                    let _ = writeln!(out, "  wrote {n} files in {}", dir.display());
                }
            }
            StageAction::Stale(why) => {
                ran += 1;
                let _ = writeln!(out, 
                    "{}: {} ({why})",
                    s.stage.name(),
                    if dry { "would run" } else { "stale" }
                );
            }
        }
    }
    if ran == 0 {
        let _ = writeln!(out, 
            "{}: nothing to do, all {} stages up to date",
            r.dataset,
            r.stages.len()
        );
    }
    out
}

#[derive(Subcommand)]
enum Command {
    /// Run a pipeline make-style: only stages whose inputs, parameters or upstream outputs
    /// changed rerun, in dependency order; says which it skipped and why.
    ///
    /// With no PIPELINE, runs pipelines/default.toml (the embedded santello-synthetic dataset),
    /// from the project folder. Reports go to reports/<dataset>/ with a lock file
    /// (handsyn.lock) recording each stage's fingerprint. Every output is written to a
    /// temporary file and renamed into place; a run killed at any moment leaves outputs and lock
    /// consistent, and the next run finishes the work.
    Run {
        #[command(flatten)]
        target: Target,
        /// Rerun STAGE even if up to date (every stage when no STAGE is given).
        #[arg(long, value_name = "STAGE", num_args = 0..=1, default_missing_value = "")]
        force: Option<String>,
        /// Say what would run and why; run and write nothing.
        #[arg(long)]
        dry_run: bool,
        /// If another run holds this dataset, wait for it instead of stopping.
        #[arg(long)]
        wait: bool,
        /// No progress bar.
        #[arg(long, short)]
        quiet: bool,
    },
    /// Check the dataset without running a stage: every file parses and agrees; per channel its
    /// range and use; samples beyond the hand's limits, spikes, units that look wrong,
    /// constant or duplicated channels, short trials, degenerate data. Exit 1 on errors.
    Check {
        #[command(flatten)]
        target: Target,
    },
    /// List each stage as up to date or stale, with the reason (which input or parameter
    /// changed), after the checks of `check` (its errors and warnings). Runs nothing.
    Status {
        #[command(flatten)]
        target: Target,
    },
    /// Print the stage graph: each stage's upstream stages, inputs, parameters and outputs.
    Dag {
        #[command(flatten)]
        target: Target,
    },
    /// Analyse one grasp given explicitly (contacts, load, constraints, objective; no hand).
    ///
    /// Prints rank G, force closure with its margin, and the optimum of the file's objective;
    /// with --json one JSON object. An infeasible problem is a result (status "infeasible").
    Analyze {
        /// Grasp file (TOML); see README and datasets/grasps/.
        grasp: PathBuf,
        /// Print one JSON object instead of a summary.
        #[arg(long)]
        json: bool,
    },
    /// Print each object's grasp: posture, centre, contacts, rank G, c, h, e, p. Writes nothing.
    Inspect {
        /// Dataset folder.
        #[arg(default_value = "datasets/santello-synthetic")]
        dataset: PathBuf,
        /// Only this object.
        object: Option<String>,
        /// Structural stiffness k_stru, N/mm.
        #[arg(long, default_value_t = handsyn::grasp::NOMINAL_K_STRU)]
        k_stru: f64,
        /// Joint stiffness k_ss, N·mm/rad.
        #[arg(long, default_value_t = handsyn::grasp::NOMINAL_K_SS)]
        k_ss: f64,
    },
    /// The sweep stage on a cluster: run the stages before it once (--prepare), one shard of
    /// it (--shard K/N), or merge the shards' parts into the reports (--merge).
    ///
    /// Shard K of N computes a deterministic share of the work units (the grasps: objects ×
    /// stiffness points, each with all its subsets), dealt by estimated cost, and writes
    /// reports/<dataset>/shards/part-K-of-N.parquet with a manifest. The merge checks every part
    /// against the sweep's current fingerprint (refusing missing, duplicated or inconsistent
    /// parts, naming them), writes subsets.parquet and summary.parquet byte-identical to a
    /// single-machine run, then runs the stages after the sweep.
    Sweep {
        #[command(flatten)]
        target: Target,
        /// Compute shard K of N (1 ≤ K ≤ N).
        #[arg(long, value_name = "K/N", value_parser = parse_shard_arg, conflicts_with_all = ["prepare", "merge"])]
        shard: Option<(usize, usize)>,
        /// Run the stages before the sweep (once, before the shards).
        #[arg(long, conflicts_with = "merge")]
        prepare: bool,
        /// Merge the parts in reports/<dataset>/shards/ and run the stages after the sweep.
        #[arg(long)]
        merge: bool,
        /// If a full run holds this dataset, wait for it instead of stopping.
        #[arg(long)]
        wait: bool,
        /// No progress bar.
        #[arg(long, short)]
        quiet: bool,
    },
    /// Submit the sweep to a cluster scheduler.
    Submit {
        #[command(subcommand)]
        scheduler: Scheduler,
    },
    /// Draw a hand's joint conventions: the flat hand, and each joint from it to its limits
    /// (palm-plane and side views, SVG), with a Markdown table of every joint's limits and
    /// what a positive angle does (`<out>/README.md`, images in `<out>/conventions/`).
    Hand {
        /// Hand file.
        #[arg(long, default_value = "datasets/hands/paradigmatic.toml")]
        hand: PathBuf,
        /// Output folder.
        #[arg(long, default_value = "datasets/hands")]
        out: PathBuf,
    },
    /// Write the synthetic santello-synthetic dataset (recordings.csv, catalogue.csv, objects.toml).
    ///
    /// Deterministic: the same seed gives the same bytes. The committed dataset was made with
    /// the default seed and the paradigmatic hand's limits.
    Synth {
        /// Output folder.
        #[arg(long, default_value = "datasets/santello-synthetic")]
        out: PathBuf,
        /// Hand file whose joint limits clamp the postures.
        #[arg(long, default_value = "datasets/hands/paradigmatic.toml")]
        hand: PathBuf,
        /// Random seed.
        #[arg(long, default_value_t = synth::DEFAULT_SEED)]
        seed: u64,
    },
}

#[derive(Subcommand)]
enum Scheduler {
    /// Slurm: a prepare job, the shards as a job array after it, a merge job after every shard
    /// (`--dependency=afterok`). Scripts, logs and the job ids go to reports/<dataset>/slurm/.
    ///
    /// Needs a filesystem shared by this host and the nodes (dataset, reports, this binary at
    /// the same paths). A shard that failed or was cancelled: `--resubmit K` runs it again and
    /// replaces the merge job with one that waits for it.
    Slurm {
        #[command(flatten)]
        target: Target,
        /// Number of shards (array tasks).
        #[arg(long, default_value_t = 4)]
        shards: usize,
        /// Partition (sbatch --partition).
        #[arg(long)]
        partition: Option<String>,
        /// Time limit per job (sbatch --time, e.g. 30:00).
        #[arg(long)]
        time: Option<String>,
        /// CPUs per job (sbatch --cpus-per-task; the shard's threads).
        #[arg(long, default_value_t = 1)]
        cpus: usize,
        /// Print the scripts and the sbatch commands; write and submit nothing.
        #[arg(long)]
        dry_run: bool,
        /// Resubmit shard K of the last submission (and a new merge job waiting for it).
        #[arg(long, value_name = "K", conflicts_with = "dry_run")]
        resubmit: Option<usize>,
    },
}

fn parse_shard_arg(s: &str) -> Result<(usize, usize), String> {
    pipeline::parse_shard(s)
}

fn progress_bar(quiet: bool) -> ProgressBar {
    let bar = if quiet {
        ProgressBar::hidden()
    } else {
        ProgressBar::new(0)
    };
    bar.set_style(
        ProgressStyle::with_template(
            "{bar:30} {percent:>3}% {per_sec} elapsed {elapsed} eta {eta}",
        )
        .expect("valid template"),
    );
    bar.enable_steady_tick(Duration::from_millis(200));
    bar
}

/// Why a command stopped: an error to report, or stdout closed by its reader (`| head`),
/// which ends the command quietly and successfully.
enum Stop {
    Failed(handsyn::Error),
    ClosedPipe,
}

impl From<handsyn::Error> for Stop {
    fn from(e: handsyn::Error) -> Stop {
        Stop::Failed(e)
    }
}

type Outcome = Result<(), Stop>;

/// A check that found errors ends the command with status 1, after its report.
fn failed_checks(report: &handsyn::dataset::CheckReport) -> Outcome {
    match report.errors() {
        0 => Ok(()),
        n => Err(Stop::Failed(handsyn::Error::data(
            report.dataset.clone(),
            format!("check found {n} error(s) in the data (listed above); nothing was run"),
        ))),
    }
}

/// Writes `text` to stdout; a reader that went away ends the command quietly.
fn say(text: &str) -> Outcome {
    use std::io::Write;
    let mut out = std::io::stdout().lock();
    match out.write_all(text.as_bytes()).and_then(|_| out.flush()) {
        Ok(()) => Ok(()),
        Err(e) if e.kind() == std::io::ErrorKind::BrokenPipe => Err(Stop::ClosedPipe),
        Err(e) => Err(Stop::Failed(handsyn::Error::Io {
            path: "stdout".into(),
            action: "cannot write",
            source: e,
        })),
    }
}

fn main() -> ExitCode {
    let cli = Cli::parse();
    match execute(cli.command) {
        Ok(()) | Err(Stop::ClosedPipe) => ExitCode::SUCCESS,
        Err(Stop::Failed(e)) => {
            eprintln!("error: {e}");
            ExitCode::FAILURE
        }
    }
}

fn execute(command: Command) -> Outcome {
    match command {
        Command::Run {
            target,
            force,
            dry_run,
            wait,
            quiet,
        } => run(target, force, dry_run, wait, quiet),
        Command::Sweep {
            target,
            shard,
            prepare,
            merge,
            wait,
            quiet,
        } => sweep(target, shard, prepare, merge, wait, quiet),
        Command::Submit {
            scheduler:
                Scheduler::Slurm {
                    target,
                    shards,
                    partition,
                    time,
                    cpus,
                    dry_run,
                    resubmit,
                },
        } => {
            let jobs = handsyn::cluster::SlurmJobs {
                shards,
                partition,
                time,
                cpus,
            };
            submit_slurm(target, jobs, dry_run, resubmit)
        }
        Command::Check { target } => {
            let (p, options) = target.load()?;
            let report = pipeline::check(&p, &options)?;
            say(&report.to_string())?;
            failed_checks(&report)
        }
        Command::Status { target } => {
            let (p, options) = target.load()?;
            let report = pipeline::check(&p, &options)?;
            let serious: Vec<String> = report
                .findings
                .iter()
                .filter(|f| f.severity != handsyn::dataset::Severity::Note)
                .map(|f| format!("{}: {}", f.severity.as_str(), f.message))
                .collect();
            if !serious.is_empty() {
                say(&format!("check: {}
", serious.join("\ncheck: ")))?;
            }
            failed_checks(&report)?;
            say(&report_text(&pipeline::status(&p, &options)?, false))
        }
        Command::Dag { target } => {
            let (p, options) = target.load()?;
            say(&pipeline::dag(&p, &options)?)
        }
        Command::Analyze { grasp, json } => {
            let a = handsyn::analyze::analyze(&grasp)?;
            if json {
                say(&format!("{}\n", a.to_json()))
            } else {
                say(&a.summary())
            }
        }
        Command::Inspect {
            dataset,
            object,
            k_stru,
            k_ss,
        } => {
            let stiffness = handsyn::grasp::Stiffness::new(k_stru, k_ss).map_err(|e| {
                handsyn::Error::flag(format!("--{}", e.name.replace('_', "-")), e.to_string())
            })?;
            let (joints, grasps) = pipeline::inspect(&dataset, object.as_deref(), stiffness)?;
            for g in &grasps {
                say(&handsyn::stages::grasps::describe(g, &joints))?;
            }
            Ok(())
        }
        Command::Synth { out, hand, seed } => synth_dataset(&out, &hand, seed),
        Command::Hand { hand, out } => draw_hand(&hand, &out),
    }
}

/// `handsyn hand`: the conventions' pictures and their table.
fn draw_hand(hand: &Path, out: &Path) -> Outcome {
    use handsyn::stages::hand_figures::{conventions, conventions_markdown};
    let hand = Hand::load(hand)?;
    let dir = out.join("conventions").join(&hand.name);
    std::fs::create_dir_all(&dir).map_err(|e| handsyn::Error::Io {
        path: dir.clone(),
        action: "cannot create folder",
        source: e,
    })?;
    for (stem, sticks) in conventions(&hand) {
        let (svg, _) = handsyn::report::plots::render(&sticks)
            .map_err(|e| handsyn::Error::data(format!("drawing {stem}"), handsyn::Cause::value(e)))?;
        handsyn::report::write_text_atomic(&dir.join(format!("{stem}.svg")), &svg)?;
    }
    let md = out.join(format!("{}.md", hand.name));
    handsyn::report::write_text_atomic(&md, &conventions_markdown(&hand, &format!("conventions/{}", hand.name)))?;
    say(&format!("wrote {} and {}\n", md.display(), dir.display()))
}

/// `handsyn run`.
fn run(target: Target, force: Option<String>, dry_run: bool, wait: bool, quiet: bool) -> Outcome {
    let (p, mut options) = target.load()?;
    options.dry_run = dry_run;
    options.wait = wait;
    options.force = match force.as_deref() {
        None => None,
        Some("") => Some(vec![]),
        Some(name) => Some(vec![parse_stage(&p, name)?]),
    };
    let bar = progress_bar(quiet || dry_run);
    let report = pipeline::run(&p, &options, &mut |done, total| {
        bar.set_length(total);
        bar.set_position(done);
    });
    bar.finish_and_clear();
    say(&report_text(&report?, dry_run))
}

/// `handsyn sweep --prepare | --shard K/N | --merge`.
fn sweep(
    target: Target,
    shard: Option<(usize, usize)>,
    prepare: bool,
    merge: bool,
    wait: bool,
    quiet: bool,
) -> Outcome {
    let (p, mut options) = target.load()?;
    options.wait = wait;
    let bar = progress_bar(quiet);
    let mut progress = |done, total| {
        bar.set_length(total);
        bar.set_position(done);
    };
    if let Some((k, n)) = shard {
        let r = pipeline::run_shard(&p, &options, k, n, &mut progress);
        bar.finish_and_clear();
        let r = r?;
        let mut text = format!(
            "sweep shard {}/{} of {}: {} work units, {} rows; {} solves settled by clarabel\n",
            r.shard, r.shards, r.dataset, r.units, r.rows, r.fallbacks
        );
        for w in &r.written {
            text += &format!("  wrote {}\n", w.display());
        }
        return say(&text);
    }
    if !prepare && !merge {
        return Err(handsyn::Error::flag(
            "handsyn sweep",
            "say what to do: --prepare, --shard K/N or --merge (or `handsyn run` for the whole pipeline here)",
        )
        .into());
    }
    options.sweep = if prepare {
        pipeline::SweepMode::Prepare
    } else {
        pipeline::SweepMode::Merge
    };
    let report = pipeline::run(&p, &options, &mut progress);
    bar.finish_and_clear();
    say(&report_text(&report?, false))
}

/// `handsyn submit slurm`: the scripts (printed with --dry-run), or submitted.
fn submit_slurm(
    target: Target,
    jobs: handsyn::cluster::SlurmJobs,
    dry_run: bool,
    resubmit: Option<usize>,
) -> Outcome {
    let target = handsyn::cluster::SlurmTarget {
        pipeline: target.pipeline,
        dataset: target.dataset,
        reports: target.reports,
        synergies: target.synergies,
    };
    let spec = handsyn::cluster::SlurmSpec::for_target(&target, jobs)?;
    if dry_run {
        return say(&spec.dry_run_text());
    }
    let text = match resubmit {
        Some(k) => {
            let sub = spec.resubmit(k)?;
            format!(
                "resubmitted shard {k} as job {}; merge is now job {}\n",
                sub.resubmitted.last().map(|x| x.1.as_str()).unwrap_or("?"),
                sub.merge
            )
        }
        None => {
            let sub = spec.submit()?;
            format!(
                "submitted: prepare job {}, shards array job {} (1-{}), merge job {} (afterok)\n",
                sub.prepare, sub.array, sub.shards, sub.merge
            )
        }
    };
    say(&format!(
        "{text}  scripts, logs and job ids in {}\n",
        spec.slurm_dir().display()
    ))
}

/// `handsyn synth`: the synthetic dataset's files into `out`.
fn synth_dataset(out: &Path, hand: &Path, seed: u64) -> Outcome {
    let hand = Hand::load(hand)?;
    std::fs::create_dir_all(out).map_err(|e| handsyn::Error::Io {
        path: out.to_path_buf(),
        action: "cannot create folder",
        source: e,
    })?;
    for (name, text) in [
        ("recordings.csv", synth::recordings_csv(&hand, seed)),
        ("catalogue.csv", synth::catalogue_csv()),
        ("objects.toml", synth::objects_toml()),
    ] {
        let path = out.join(name);
        handsyn::report::write_text_atomic(&path, &text)?;
        say(&format!("wrote {}\n", path.display()))?;
    }
    Ok(())
}
