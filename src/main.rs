//! The `handsyn` command line. Reports the library's typed errors; exits non-zero on any.

use std::path::PathBuf;
use std::process::ExitCode;
use std::time::Duration;

use clap::{Parser, Subcommand};
use indicatif::{ProgressBar, ProgressStyle};

use handsyn::hand::Hand;
use handsyn::pipeline::{self, Pipeline, RunOptions};
use handsyn::synth;

/// Postural-synergy models of the human hand from data-glove recordings.
///
/// A run reads a dataset folder (dataset.toml, a glove profile, CSV recordings), takes one
/// posture per trial, and writes Parquet reports under reports/<dataset>/. Units: mm, N, rad.
#[derive(Parser)]
#[command(name = "handsyn", version, about, long_about)]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Subcommand)]
enum Command {
    /// Run a pipeline: ingest, PCA, grasp matrices; writes reports/<dataset>/*.parquet.
    ///
    /// With no PIPELINE, runs pipelines/default.toml (the embedded santello-synthetic dataset),
    /// from the project folder. Every report is computed before any is written, and each is
    /// written to a temporary file and renamed into place: a failed run leaves no partial output.
    Run {
        /// Pipeline file (TOML).
        #[arg(default_value = "pipelines/default.toml")]
        pipeline: PathBuf,
        /// Run on this dataset folder (with its dataset.toml) instead of the pipeline's.
        #[arg(long)]
        dataset: Option<PathBuf>,
        /// Write reports under this folder instead of the pipeline's (reports/).
        #[arg(long)]
        reports: Option<PathBuf>,
        /// No progress bar.
        #[arg(long, short)]
        quiet: bool,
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

fn main() -> ExitCode {
    let cli = Cli::parse();
    match execute(cli.command) {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("error: {e}");
            ExitCode::FAILURE
        }
    }
}

fn execute(command: Command) -> handsyn::Result<()> {
    match command {
        Command::Run { pipeline, dataset, reports, quiet } => {
            let p = Pipeline::load(&pipeline)?;
            let bar = if quiet { ProgressBar::hidden() } else { ProgressBar::new(0) };
            bar.set_style(
                ProgressStyle::with_template("ingest {bar:30} {binary_bytes}/{binary_total_bytes} {binary_bytes_per_sec} eta {eta}")
                    .expect("valid template"),
            );
            bar.enable_steady_tick(Duration::from_millis(200));
            let summary = pipeline::run(&p, &RunOptions { dataset, reports }, &mut |done, total| {
                bar.set_length(total);
                bar.set_position(done);
            });
            bar.finish_and_clear();
            let summary = summary?;
            for w in &summary.warnings {
                eprintln!("warning: {w}");
            }
            println!(
                "{}: {} rows, {} trials, {} objects",
                summary.dataset, summary.n_rows, summary.n_trials, summary.n_objects
            );
            if let Some(pca) = &summary.pca {
                let cum = pca.cumulative();
                let show: Vec<String> = cum.iter().take(5).enumerate().map(|(k, c)| format!("S1–S{}: {:.1} %", k + 1, 100.0 * c)).collect();
                println!("PCA of {} postures; cumulative variance {}", pca.n_postures, show.join(", "));
            }
            if let Some(g) = &summary.grasps {
                let fc_ready = g.iter().filter(|x| x.matrices.rank_g == 6).count();
                println!("grasps of {} objects; rank G = 6 for {fc_ready}", g.len());
            }
            for path in &summary.written {
                println!("wrote {}", path.display());
            }
            Ok(())
        }
        Command::Analyze { grasp, json } => {
            let a = handsyn::analyze::analyze(&grasp)?;
            if json {
                println!("{}", a.to_json());
            } else {
                print!("{}", a.summary());
            }
            Ok(())
        }
        Command::Inspect { dataset, object, k_stru, k_ss } => {
            let (joints, grasps) = pipeline::inspect(&dataset, object.as_deref(), k_stru, k_ss)?;
            for g in &grasps {
                print!("{}", handsyn::stages::grasps::describe(g, &joints));
            }
            Ok(())
        }
        Command::Synth { out, hand, seed } => {
            let hand = Hand::load(&hand)?;
            std::fs::create_dir_all(&out).map_err(|e| handsyn::Error::Io { path: out.clone(), action: "cannot create folder", source: e })?;
            for (name, text) in [
                ("recordings.csv", synth::recordings_csv(&hand, seed)),
                ("catalogue.csv", synth::catalogue_csv()),
                ("objects.toml", synth::objects_toml()),
            ] {
                let path = out.join(name);
                handsyn::report::write_text_atomic(&path, &text)?;
                println!("wrote {}", path.display());
            }
            Ok(())
        }
    }
}
