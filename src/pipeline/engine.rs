//! Make-style runs: each stale stage, in dependency order, computed through its [`Stage`]
//! implementation, its outputs staged in temporary files and committed with the lock when
//! every stage has succeeded; `status`, `dag` and `inspect` beside them.

use std::path::{Path, PathBuf};

use super::config::{Pipeline, Stage as StageConfig, StageKind};
use super::lock::{hash_file, LockFile, LOCK_NAME, RUN_LOCK_NAME};
use super::options::{RunOptions, SweepMode};
use super::plan::{context, in_path, input_files, lock_of, plan, readable, staleness, Context, Planned};
use super::commit::{commit_run, failpoint, recover, remove_temps, remove_unowned};
use super::run_lock::acquire;
use super::shards::{gather, SHARDS_DIR};
use crate::dataset::{self, Dataset, LimitWarning};
use crate::error::{Error, Result};
use crate::grasp::Stiffness;
use crate::report::{discard, write_temp};
use crate::stages::grasps::{object_grasps, GraspsStage, ObjectGrasp};
use crate::stages::import::ImportStage;
use crate::stages::ingest::IngestStage;
use crate::stages::pca::PcaStage;
use crate::stages::report::ReportStage;
use crate::stages::stage::{Computed, Stage as StageImpl, StageIo};
use crate::stages::sweep::{SweepStage, CHECKPOINTS_DIR};
use crate::stages::sweep_work::SweepWork;
use crate::stages::synergy_analysis::SynergyAnalysisStage;

/// What happened to a stage.
#[derive(Debug, Clone, PartialEq)]
pub enum StageAction {
    /// Up to date: skipped.
    Skipped,
    /// Ran, for this reason.
    Ran(String),
    /// Stale for this reason (status, dry run).
    Stale(String),
}

#[derive(Debug, Clone)]
pub struct StageReport {
    pub stage: StageKind,
    pub action: StageAction,
    /// Lines for a person (counts, variance), when the stage ran.
    pub notes: Vec<String>,
    pub written: Vec<PathBuf>,
}

#[derive(Debug, Clone)]
pub struct RunReport {
    pub dataset: String,
    pub stages: Vec<StageReport>,
    pub warnings: Vec<LimitWarning>,
}

/// Runs the stale stages of `pipeline` in dependency order (all of them under `force`), each
/// computed from its inputs. Outputs are staged in temporary files and renamed into place only
/// when every stage has succeeded, then recorded in the lock file: a failed run writes nothing.
/// `progress(done, total)` reports ingest bytes.
pub fn run(
    pipeline: &Pipeline,
    options: &RunOptions,
    progress: &mut dyn FnMut(u64, u64),
) -> Result<RunReport> {
    let cx = context(pipeline, options)?;
    let _guard = if options.dry_run {
        None
    } else {
        let mut guard = acquire(&cx.dir, options.wait, options.on_wait)?;
        guard.claim(&cx.dir, &cx.ds.name, &cx.ds.config_path, true)?;
        Some(guard)
    };
    let result = run_stages(pipeline, options, &cx, progress);
    if result.as_ref().is_err_and(Error::is_disk_full) {
        // checkpoints would let a rerun resume, but they are what fills the disk
        let _ = std::fs::remove_dir_all(cx.dir.join(CHECKPOINTS_DIR));
    }
    result
}

/// [`run`] with the run lock held.
fn run_stages(
    pipeline: &Pipeline,
    options: &RunOptions,
    cx: &Context,
    progress: &mut dyn FnMut(u64, u64),
) -> Result<RunReport> {
    let lock_path = cx.dir.join(LOCK_NAME);
    // a folder handsyn has committed to before, or a new one: only there is tidying safe
    let ours = lock_path.exists() || std::fs::read_dir(&cx.dir).map_or(true, |mut d| d.all(|e| e.is_ok_and(|e| e.file_name() == RUN_LOCK_NAME)));
    if !options.dry_run {
        recover(&cx.dir)?;
        remove_temps(&cx.dir);
    }
    let mut lock = lock_of(LockFile::read(&lock_path));
    let mut reports = Vec::new();
    let mut warnings = Vec::new();
    let mut stale_upstream: Vec<StageKind> = Vec::new();
    let mut staged: Vec<(PathBuf, PathBuf)> = Vec::new();
    let mut first_new = 0;
    for stage in &pipeline.stages {
        if options.sweep == SweepMode::Prepare && stage.kind == StageKind::Sweep {
            break;
        }
        let planned = plan(stage, cx, &lock)?;
        let reason = why_run(stage, options, &planned, &lock, &stale_upstream, &cx.dir)?;
        let Some(reason) = reason else {
            // what the data check found stays said, however many runs find nothing to do
            let notes = match stage.outputs.get("quality") {
                Some(rel) => crate::stages::quality::on_record(&cx.dir.join(rel)).into_iter().collect(),
                None => vec![],
            };
            reports.push(StageReport {
                stage: stage.kind,
                action: StageAction::Skipped,
                notes,
                written: vec![],
            });
            continue;
        };
        if options.dry_run {
            stale_upstream.push(stage.kind);
            reports.push(StageReport {
                stage: stage.kind,
                action: StageAction::Stale(reason),
                notes: vec![],
                written: vec![],
            });
            continue;
        }
        let fingerprint = match &planned {
            Planned::Ready(p) => p.fingerprint.clone(),
            Planned::UpstreamNotRun(_) => String::new(),
        };
        let computed = match compute(stage, pipeline, cx, &staged, &fingerprint, options.sweep, progress) {
            Ok(c) => c,
            Err(e) => {
                discard(&staged);
                return Err(e);
            }
        };
        // stage this stage's outputs; record their hashes for the stages downstream
        // the plan made above already holds this run's upstream records (upstream stages come
        // first): reuse it rather than hash every input again
        let mut entry = match planned {
            Planned::Ready(p) => p,
            Planned::UpstreamNotRun(up) => {
                return Err(Error::internal(stage.kind.name(), Planned::upstream_not_run(up)))
            }
        };
        for (i, (rel, mut o)) in computed.outputs.into_iter().enumerate() {
            if i == 10 {
                failpoint("staging");
            }
            let tmp = match write_temp(&mut o) {
                Ok(t) => t,
                Err(e) => {
                    discard(&staged);
                    return Err(e);
                }
            };
            staged.push((tmp.clone(), o.path));
            match hash_file(&tmp) {
                Ok(h) => entry.outputs.insert(rel, h),
                Err(e) => {
                    discard(&staged);
                    return Err(e);
                }
            };
        }
        lock.stage.insert(stage.kind.name().to_string(), entry);
        warnings.extend(computed.warnings);
        let written = staged[first_new..].iter().map(|(_, d)| d.clone()).collect();
        first_new = staged.len();
        reports.push(StageReport {
            stage: stage.kind,
            action: StageAction::Ran(reason),
            notes: computed.notes,
            written,
        });
    }
    if !options.dry_run {
        if !staged.is_empty() {
            commit_run(&cx.dir, &staged, &lock)?;
        }
        if options.sweep == SweepMode::Merge {
            let _ = std::fs::remove_dir_all(cx.dir.join(SHARDS_DIR));
        }
        if ours {
            // checkpoints serve a sweep still to be computed: kept only when this run left it so
            remove_unowned(&cx.dir, &lock, options.sweep == SweepMode::Prepare);
        }
    }
    Ok(RunReport {
        dataset: cx.ds.name.clone(),
        stages: reports,
        warnings,
    })
}

/// Why `stage` runs now (stale, forced, or an upstream stage would run in a dry run), or None
/// when it is up to date.
fn why_run(
    stage: &StageConfig,
    options: &RunOptions,
    planned: &Planned,
    lock: &LockFile,
    stale_upstream: &[StageKind],
    dir: &Path,
) -> Result<Option<String>> {
    let forced = options
        .force
        .as_ref()
        .is_some_and(|f| f.is_empty() || f.contains(&stage.kind));
    Ok(
        match (planned, stage.upstream.iter().find(|u| stale_upstream.contains(u))) {
            (_, Some(up)) if options.dry_run => {
                Some(format!("upstream stage {} would run", up.name()))
            }
            (Planned::UpstreamNotRun(up), _) => Some(Planned::upstream_not_run(*up)),
            (Planned::Ready(p), _) => match staleness(p, lock.stage.get(stage.kind.name()), dir)? {
                Some(r) => Some(r),
                None if forced => Some("forced".into()),
                None => None,
            },
        },
    )
}

/// Computes one stage through its [`Stage`] implementation, its inputs resolved to this run's
/// staged files or the reports folder.
fn compute(
    stage: &StageConfig,
    pipeline: &Pipeline,
    cx: &Context,
    staged: &[(PathBuf, PathBuf)],
    fingerprint: &str,
    mode: SweepMode,
    progress: &mut dyn FnMut(u64, u64),
) -> Result<Computed> {
    let input = |key: &str| -> Option<PathBuf> {
        let writes = |u: &&StageKind| pipeline.stage(**u).is_some_and(|s| s.outputs.contains_key(key));
        stage.upstream.iter().find(writes)?;
        Some(readable(staged, in_path(pipeline, &cx.dir, stage, key)))
    };
    let merge = |work: &SweepWork| gather(&cx.dir, fingerprint, work);
    let sweep = SweepStage { merge: Some(&merge) };
    let implementation: &dyn StageImpl = match stage.kind {
        StageKind::Ingest => &IngestStage,
        StageKind::Import => &ImportStage,
        StageKind::Pca => &PcaStage,
        StageKind::SynergyAnalysis => &SynergyAnalysisStage,
        StageKind::Grasps => &GraspsStage,
        StageKind::Sweep => &sweep,
        StageKind::Report => &ReportStage,
    };
    let mut io = StageIo {
        ds: &cx.ds,
        config: stage,
        dir: &cx.dir,
        fingerprint,
        mode,
        import_dir: cx.synergies.as_deref(),
        input: &input,
        progress,
    };
    implementation.compute(&mut io)
}

/// Every stage with whether it is up to date and, if not, why; runs and writes nothing.
pub fn status(pipeline: &Pipeline, options: &RunOptions) -> Result<RunReport> {
    run(
        pipeline,
        &RunOptions {
            dry_run: true,
            force: None,
            ..options.clone()
        },
        &mut |_, _| {},
    )
}

/// `handsyn check`: the pipeline's dataset (or `options.dataset`) validated without running a
/// stage (see [`dataset::check`]).
pub fn check(pipeline: &Pipeline, options: &RunOptions) -> Result<dataset::CheckReport> {
    let ds = super::plan::load_dataset(pipeline, options)?;
    dataset::check(&ds, None)
}

/// The stage graph, for a person: each stage with its inputs, parameters and outputs.
pub fn dag(pipeline: &Pipeline, options: &RunOptions) -> Result<String> {
    use std::fmt::Write;
    let cx = context(pipeline, options)?;
    let mut s = String::new();
    writeln!(
        s,
        "pipeline {} on dataset {} → {}",
        pipeline.name,
        cx.ds.name,
        cx.dir.display()
    )
    .unwrap();
    for stage in &pipeline.stages {
        let ups: Vec<&str> = stage.upstream.iter().map(|u| u.name()).collect();
        writeln!(
            s,
            "{}{}",
            stage.kind.name(),
            if ups.is_empty() {
                String::new()
            } else {
                format!("  ← {}", ups.join(", "))
            }
        )
        .unwrap();
        for (label, _) in input_files(stage, &cx) {
            writeln!(s, "    in:    {label}").unwrap();
        }
        for (k, v) in &stage.params {
            writeln!(s, "    param: {k} = {v}").unwrap();
        }
        for (k, v) in &stage.outputs {
            writeln!(s, "    out:   {k} = {}", v.display()).unwrap();
        }
    }
    Ok(s)
}

/// Ingests `dataset` and analyses its grasps at `stiffness`, writing nothing; for
/// `handsyn inspect`. With `object`, only that object (an error if the dataset lacks it).
pub fn inspect(
    dataset: &Path,
    object: Option<&str>,
    stiffness: Stiffness,
) -> Result<(Vec<String>, Vec<ObjectGrasp>)> {
    let ds = Dataset::load(dataset)?;
    let ing = dataset::ingest(&ds, &mut |_| {})?;
    if let Some(o) = object {
        if !ing.objects.iter().any(|x| x == o) {
            return Err(Error::data(
                ds.config_path.display().to_string(),
                format!("no object `{o}` (objects: {})", ing.objects.join(" ")),
            ));
        }
    }
    let mut g = object_grasps(&ds.hand, &ds.layouts, &ing.object_means(), stiffness)?;
    if let Some(o) = object {
        g.retain(|x| x.object == o);
    }
    Ok((ing.joint_names, g))
}
