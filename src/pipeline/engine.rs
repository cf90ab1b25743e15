//! Make-style runs: fingerprints, staleness with reasons, the run lock, and stage execution.

use rayon::prelude::*;
use std::collections::BTreeMap;
use std::fs::File;
use std::path::{Path, PathBuf};

use super::lock::{hash_file, hash_strings, LockFile, StageLock, LOCK_NAME};
use super::{Pipeline, Stage, StageKind};
use crate::dataset::{self, Dataset, LimitWarning, PostureRule};
use crate::error::{Error, Result};
use crate::report::{commit, discard, write_temp, Output};
use crate::stages;
use crate::stages::grasps::ObjectGrasp;
use crate::synergy;

/// Options of one run.
#[derive(Debug, Clone, Default)]
pub struct RunOptions {
    /// Run on this dataset folder instead of the pipeline's.
    pub dataset: Option<PathBuf>,
    /// Write reports under this folder instead of the pipeline's.
    pub reports: Option<PathBuf>,
    /// Rerun these stages even when up to date (`Some(empty)`: every stage).
    pub force: Option<Vec<StageKind>>,
    /// Say what would run; run and write nothing.
    pub dry_run: bool,
    /// When another run holds the dataset, wait for it instead of stopping.
    pub wait: bool,
    /// Folder with `synergies.csv` and `mean_posture.csv` for the `import` stage (overrides
    /// the stage's `dir`).
    pub synergies: Option<PathBuf>,
    /// How the sweep stage is run: computed here, not at all (prepare a cluster run), or
    /// merged from the parts of a sharded sweep.
    pub sweep: SweepMode,
}

/// How a run treats the sweep stage (a cluster run splits it into shards, [`run_shard`]).
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub enum SweepMode {
    /// Compute the sweep in this process.
    #[default]
    Compute,
    /// Run only the stages before the sweep (before its shards are submitted).
    Prepare,
    /// Take the sweep's results from the parts in `shards/`, refusing missing, duplicated or
    /// inconsistent ones.
    Merge,
}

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
    pub reports_dir: PathBuf,
    pub stages: Vec<StageReport>,
    pub warnings: Vec<LimitWarning>,
}

const TOOL: &str = concat!("handsyn ", env!("CARGO_PKG_VERSION"));

struct Context {
    ds: Dataset,
    dir: PathBuf,
    /// The import stage's folder, if the pipeline has one.
    synergies: Option<PathBuf>,
}

fn context(pipeline: &Pipeline, options: &RunOptions) -> Result<Context> {
    let ds = Dataset::load(options.dataset.as_deref().unwrap_or(&pipeline.dataset))?;
    let dir = options
        .reports
        .as_deref()
        .unwrap_or(&pipeline.reports)
        .join(&ds.name);
    let mut synergies = None;
    if let Some(import) = pipeline
        .stage(StageKind::Import)
        .and_then(|s| s.import.as_ref())
    {
        let Some(d) = options.synergies.clone().or_else(|| import.dir.clone()) else {
            return Err(Error::config(&pipeline.path, "stage.import.dir", "stage `import` needs a folder: give `--synergies DIR` (with synergies.csv and mean_posture.csv) or `dir = …`"));
        };
        synergies = Some(d);
    }
    Ok(Context { ds, dir, synergies })
}

/// The two files of the import stage.
fn import_files(cx: &Context) -> [(String, PathBuf); 2] {
    let d = cx
        .synergies
        .as_deref()
        .expect("import folder resolved by context()");
    [
        ("synergies.csv".into(), d.join("synergies.csv")),
        ("mean_posture.csv".into(), d.join("mean_posture.csv")),
    ]
}

/// The labelled input files of a stage.
fn input_files(stage: StageKind, cx: &Context) -> Vec<(String, PathBuf)> {
    let ds = &cx.ds;
    let f = &ds.files;
    match stage {
        StageKind::Import => import_files(cx).to_vec(),
        StageKind::Ingest => {
            let mut v = vec![f.config.clone(), f.hand.clone(), f.profile.clone()];
            v.extend(f.recordings.iter().cloned());
            v
        }
        StageKind::Pca => vec![],
        // the hand draws the stick figures; the dataset file names and describes the page
        StageKind::Report => vec![f.config.clone(), f.hand.clone()],
        StageKind::Sweep => {
            let mut v = vec![f.hand.clone()];
            v.extend(f.layouts.clone());
            v
        }
        StageKind::Grasps => {
            let mut v = vec![f.hand.clone()];
            v.extend(f.layouts.clone());
            v
        }
    }
}

/// The record a stage would have if it ran now on the current inputs (outputs empty), or why
/// it cannot be known (an upstream stage has not run).
fn plan(
    stage: &Stage,
    cx: &Context,
    lock: &LockFile,
) -> Result<std::result::Result<StageLock, String>> {
    let mut entry = StageLock {
        params: stage.params.clone(),
        ..StageLock::default()
    };
    for (label, path) in input_files(stage.kind, cx) {
        entry.inputs.insert(label, hash_file(&path)?);
    }
    for up in &stage.upstream {
        match lock.stage.get(up.name()) {
            Some(u) => {
                for (out, h) in &u.outputs {
                    entry
                        .upstream
                        .insert(format!("{}:{out}", up.name()), h.clone());
                }
            }
            None => return Ok(Err(format!("upstream stage {} has not run", up.name()))),
        }
    }
    let mut parts: Vec<String> = vec![TOOL.into(), stage.kind.name().into()];
    for (k, v) in entry
        .params
        .iter()
        .chain(&entry.inputs)
        .chain(&entry.upstream)
    {
        parts.push(format!("{k}={v}"));
    }
    entry.fingerprint = hash_strings(parts.iter().map(String::as_str));
    Ok(Ok(entry))
}

/// Why `stage` is stale against its lock record, or None when it is up to date.
fn staleness(
    planned: &StageLock,
    locked: Option<&StageLock>,
    dir: &Path,
) -> Result<Option<String>> {
    let Some(old) = locked else {
        return Ok(Some("never ran".into()));
    };
    if old.fingerprint != planned.fingerprint {
        let changed = |a: &BTreeMap<String, String>,
                       b: &BTreeMap<String, String>,
                       what: &str|
         -> Option<String> {
            for (k, v) in a {
                match b.get(k) {
                    None => return Some(format!("{what} `{k}` is new")),
                    Some(w) if w != v => return Some(format!("{what} `{k}` changed")),
                    _ => {}
                }
            }
            b.keys()
                .find(|k| !a.contains_key(*k))
                .map(|k| format!("{what} `{k}` is gone"))
        };
        let reason = changed(&planned.inputs, &old.inputs, "input")
            .or_else(|| changed(&planned.params, &old.params, "parameter"))
            .or_else(|| changed(&planned.upstream, &old.upstream, "upstream output"))
            .unwrap_or_else(|| "the tool version changed".into());
        return Ok(Some(reason));
    }
    for (out, h) in &old.outputs {
        let p = dir.join(out);
        if !p.exists() {
            return Ok(Some(format!("output {out} is missing")));
        }
        if &hash_file(&p)? != h {
            return Ok(Some(format!("output {out} was modified")));
        }
    }
    Ok(None)
}

/// Outputs a stage writes, computed from its inputs (read from disk: dataset files and the
/// upstream stages' outputs).
struct Computed {
    outputs: Vec<(String, Output)>,
    notes: Vec<String>,
    warnings: Vec<LimitWarning>,
}

fn out_path(pipeline: &Pipeline, dir: &Path, kind: StageKind, key: &str) -> PathBuf {
    dir.join(&pipeline.stage(kind).expect("stage configured").outputs[key])
}

/// Where `stage` reads the output `key` of the upstream stage that writes it.
fn in_path(pipeline: &Pipeline, dir: &Path, stage: &Stage, key: &str) -> PathBuf {
    let up = stage
        .upstream
        .iter()
        .find(|u| {
            pipeline
                .stage(**u)
                .is_some_and(|s| s.outputs.contains_key(key))
        })
        .expect("checked at load: an upstream stage writes every input");
    out_path(pipeline, dir, *up, key)
}

/// Where an output can be read now: its staged temporary file if this run wrote it, else its
/// place in the reports folder.
fn readable(staged: &[(PathBuf, PathBuf)], dest: PathBuf) -> PathBuf {
    staged
        .iter()
        .find(|(_, d)| *d == dest)
        .map(|(t, _)| t.clone())
        .unwrap_or(dest)
}

/// Folder of a sweep's checkpoints for one stage fingerprint.
fn checkpoint_dir(dir: &Path, fingerprint: &str) -> PathBuf {
    dir.join(".checkpoints")
        .join(&fingerprint[..16.min(fingerprint.len())])
}

/// Everything a sweep's subsets are solved from: the synergy matrix, the subsets, the
/// stiffness points and each point's grasps (objects in dataset order). Immutable, shared by
/// every worker and every shard.
pub(super) struct SweepWork {
    pub s_full: faer::Mat<f64>,
    pub masks: Vec<u32>,
    pub settings: crate::sweep::SweepSettings,
    pub points: Vec<(f64, f64)>,
    pub objects: Vec<String>,
    /// `grasps[point][object]`.
    pub grasps: Vec<Vec<ObjectGrasp>>,
}

impl SweepWork {
    /// Results of `masks` on the grasp of object `oi` at point `pi`.
    pub fn solve(&self, pi: usize, oi: usize, masks: &[u32]) -> Vec<crate::sweep::SubsetResult> {
        let g = &self.grasps[pi][oi];
        let cones = stages::sweep::cones_of(g);
        crate::sweep::sweep_grasp(&g.matrices, &cones, &self.s_full, masks, &self.settings)
    }

    /// The sweep's work units with each one's shard (0-based) among `shards`, balanced by
    /// estimated cost.
    pub fn shard_plan(&self, shards: usize) -> (Vec<crate::sweep::WorkUnit>, Vec<usize>) {
        let sizes: Vec<Vec<(usize, usize)>> = self
            .grasps
            .iter()
            .map(|gs| {
                gs.iter()
                    .map(|g| (g.placed.contacts.len(), g.matrices.e))
                    .collect()
            })
            .collect();
        let units = crate::sweep::work_units(&sizes);
        let costs = crate::sweep::unit_costs(&units, &sizes, &self.masks);
        let of = crate::sweep::assign_shards(&costs, shards);
        (units, of)
    }
}

/// The hand's joint names, owned (report columns, synergy rows).
fn joint_names(ds: &Dataset) -> Vec<String> {
    ds.hand
        .joint_names()
        .iter()
        .map(|s| s.to_string())
        .collect()
}

fn sweep_work(
    stage: &Stage,
    pipeline: &Pipeline,
    cx: &Context,
    staged: &[(PathBuf, PathBuf)],
) -> Result<SweepWork> {
    let ds = &cx.ds;
    let joints = joint_names(ds);
    let postures = readable(staged, in_path(pipeline, &cx.dir, stage, "postures"));
    let set = stages::ingest::read_postures(&postures, None, &joints)?;
    let s_full = stages::sweep::read_synergies(
        &readable(staged, in_path(pipeline, &cx.dir, stage, "synergies")),
        &joints,
    )?;
    let sp = stage
        .sweep
        .as_ref()
        .expect("sweep parameters checked at load");
    let masks = crate::sweep::subsets(s_full.ncols(), &sp.subsets);
    let settings = crate::sweep::SweepSettings {
        costs: sp.costs.clone(),
        f_min: sp.f_min,
        shortcuts: true,
        solver: sp.solver,
    };
    let points = sp.points();
    let grasps = points
        .iter()
        .map(|&(k_ss, k_stru)| {
            stages::grasps::analyse(&ds.hand, &ds.layouts, &set.object_means, k_stru, k_ss)
        })
        .collect::<Result<Vec<_>>>()?;
    let objects = grasps
        .first()
        .map(|g| g.iter().map(|x| x.object.clone()).collect())
        .unwrap_or_default();
    Ok(SweepWork {
        s_full,
        masks,
        settings,
        points,
        objects,
        grasps,
    })
}

fn compute(
    stage: &Stage,
    pipeline: &Pipeline,
    cx: &Context,
    staged: &[(PathBuf, PathBuf)],
    fingerprint: &str,
    mode: SweepMode,
    progress: &mut dyn FnMut(u64, u64),
) -> Result<Computed> {
    let ds = &cx.ds;
    let joints = joint_names(ds);
    let path = |key: &str| out_path(pipeline, &cx.dir, stage.kind, key);
    let rel = |key: &str| stage.outputs[key].display().to_string();
    match stage.kind {
        StageKind::Report => {
            let read = |key: &str| {
                crate::report::read_parquet(&readable(
                    staged,
                    in_path(pipeline, &cx.dir, stage, key),
                ))
            };
            let variance = match stage.upstream.iter().any(|u| {
                pipeline
                    .stage(*u)
                    .is_some_and(|s| s.outputs.contains_key("variance"))
            }) {
                true => Some(read("variance")?),
                false => None,
            };
            let (postures, synergies, grasps, subsets, summary) = (
                read("postures")?,
                read("synergies")?,
                read("grasps")?,
                read("subsets")?,
                read("summary")?,
            );
            let files = stages::report::report_files(&stages::report::ReportInputs {
                dataset: &ds.name,
                description: &ds.description,
                hand: &ds.hand,
                postures: &postures,
                synergies: &synergies,
                variance: variance.as_ref(),
                grasps: &grasps,
                subsets: &subsets,
                summary: &summary,
            })?;
            let index_rel = stage.outputs["index"].clone();
            let base = index_rel
                .parent()
                .map(Path::to_path_buf)
                .unwrap_or_default();
            let notes = vec![format!(
                "{} plots (SVG + PNG) and {}",
                (files.len() - 1) / 2,
                index_rel.display()
            )];
            let outputs = files
                .into_iter()
                .map(|(rel, bytes)| {
                    // the page goes where the pipeline says; plots beside it, as it links them
                    let rel_path = if rel == "index.html" {
                        index_rel.clone()
                    } else {
                        base.join(&rel)
                    };
                    (
                        rel_path.display().to_string(),
                        Output::file(cx.dir.join(&rel_path), bytes),
                    )
                })
                .collect();
            Ok(Computed {
                outputs,
                notes,
                warnings: vec![],
            })
        }
        StageKind::Import => {
            let [(_, s_path), (_, q_path)] = import_files(cx);
            let tol = stage
                .import
                .as_ref()
                .expect("import parameters checked at load")
                .tolerance;
            let s = synergy::read_synergies_csv(&s_path, &joints, tol)?;
            let q = synergy::read_posture_csv(&q_path, &joints)?;
            let columns: Vec<Vec<f64>> = (0..s.ncols())
                .map(|k| (0..s.nrows()).map(|i| s[(i, k)]).collect())
                .collect();
            // every object of the dataset at the one posture
            let Some(objects) = &ds.objects else {
                return Err(Error::config(&ds.config_path, "objects", "stage `import` puts every declared object at the given posture: list them in `objects = [...]`"));
            };
            let rows: Vec<stages::ingest::PostureRow> = objects
                .iter()
                .map(|o| stages::ingest::PostureRow {
                    level: "object",
                    subject: None,
                    object: o.clone(),
                    trial: None,
                    n_trials: 0,
                    n_samples: 0,
                    t_start: None,
                    t_end: None,
                    posture: q.clone(),
                })
                .collect();
            let notes = vec![format!(
                "{} synergies over {} joints; {} objects at the given posture",
                s.ncols(),
                joints.len(),
                rows.len()
            )];
            Ok(Computed {
                outputs: vec![
                    (
                        rel("synergies"),
                        Output::table(
                            path("synergies"),
                            stages::pca::synergies_table(&q, &columns, &joints),
                        ),
                    ),
                    (
                        rel("postures"),
                        Output::table(
                            path("postures"),
                            stages::ingest::posture_frame(&rows, &joints),
                        ),
                    ),
                ],
                notes,
                warnings: vec![],
            })
        }
        StageKind::Ingest => {
            let total: u64 = ds
                .recordings
                .iter()
                .filter_map(|p| std::fs::metadata(p).ok())
                .map(|m| m.len())
                .sum();
            let ing = dataset::ingest(ds, &mut |done| progress(done, total))?;
            let mut outputs = vec![(
                rel("postures"),
                Output::table(path("postures"), stages::ingest::postures_table(&ing)),
            )];
            if let Some(s) = &ing.samples {
                outputs.push((
                    rel("samples"),
                    Output::table(path("samples"), stages::ingest::samples_table(s, &joints)),
                ));
            }
            let notes = vec![format!(
                "{} rows, {} trials, {} objects",
                ing.n_rows,
                ing.trials.len(),
                ing.objects.len()
            )];
            Ok(Computed {
                outputs,
                notes,
                warnings: ing.warnings,
            })
        }
        StageKind::Sweep => {
            let work = sweep_work(stage, pipeline, cx, staged)?;
            let masks = &work.masks;
            let mut sweeps = Vec::new();
            let total = (work.points.len() * work.objects.len()) as u64;
            let mut notes = Vec::new();
            if mode == SweepMode::Merge {
                let (parts, n) = super::shards::gather(&cx.dir, fingerprint, &work)?;
                notes.push(format!(
                    "merged {n} parts from {}",
                    super::shards::SHARDS_DIR
                ));
                sweeps = parts;
                progress(total, total);
            } else {
                // checkpoints: one file per finished (stiffness point, object), keyed by this
                // stage's fingerprint, so an interrupted sweep resumes and stale parts never
                // count
                let parts = checkpoint_dir(&cx.dir, fingerprint);
                let units: Vec<(usize, usize)> = (0..work.points.len())
                    .flat_map(|pi| (0..work.grasps[pi].len()).map(move |oi| (pi, oi)))
                    .collect();
                // a few grasps side by side (each parallel inside): a thread idle at one
                // grasp's small levels helps another, and checkpoints are written in parallel
                let batch = 2 * rayon::current_num_threads();
                let mut resumed = 0usize;
                for (b, chunk) in units.chunks(batch).enumerate() {
                    let results: Vec<(Vec<crate::sweep::SubsetResult>, bool)> = chunk
                        .par_iter()
                        .map(|&(pi, oi)| -> Result<_, Error> {
                            let part = parts.join(format!("{pi}-{oi}.json"));
                            let cached: Option<Vec<crate::sweep::SubsetResult>> =
                                std::fs::read_to_string(&part)
                                    .ok()
                                    .and_then(|t| serde_json::from_str(&t).ok())
                                    .filter(|r: &Vec<crate::sweep::SubsetResult>| {
                                        r.len() == masks.len()
                                            && r.iter().zip(masks).all(|(x, m)| x.mask == *m)
                                    });
                            if let Some(r) = cached {
                                return Ok((r, true));
                            }
                            let r = work.solve(pi, oi, masks);
                            std::fs::create_dir_all(&parts)
                                .map_err(|e| Error::io(&parts, "cannot create folder", e))?;
                            let text = serde_json::to_string(&r).map_err(|e| {
                                Error::data(part.display().to_string(), e.to_string())
                            })?;
                            crate::report::write_text_atomic(&part, &text)?;
                            Ok((r, false))
                        })
                        .collect::<Result<_, Error>>()?;
                    for (&(pi, oi), (results, from_checkpoint)) in chunk.iter().zip(results) {
                        resumed += from_checkpoint as usize;
                        let (k_ss, k_stru) = work.points[pi];
                        sweeps.push(stages::sweep::GraspSweep {
                            object: work.grasps[pi][oi].object.clone(),
                            k_ss,
                            k_stru,
                            results,
                        });
                    }
                    progress(((b * batch + chunk.len()) as u64).min(total), total);
                }
                if resumed > 0 {
                    notes.push(format!(
                        "resumed {resumed} of {total} grasps from checkpoints"
                    ));
                }
            }
            let s_full = &work.s_full;
            let points = &work.points;
            let set_objects = work.objects.len();
            let n_fc = sweeps
                .iter()
                .filter(|s| s.results.iter().any(|r| r.force_closure))
                .count();
            notes.insert(0, format!(
                "{} subsets × {} objects × {} stiffness points; force closure with some subset in {n_fc} of {} grasps",
                masks.len(),
                set_objects,
                points.len(),
                sweeps.len()
            ));
            let n = s_full.ncols();
            let outputs = vec![
                (
                    rel("subsets"),
                    Output::table(path("subsets"), stages::sweep::subsets_table(&sweeps, n)),
                ),
                (
                    rel("summary"),
                    Output::table(path("summary"), stages::sweep::summary_table(&sweeps, n)),
                ),
            ];
            Ok(Computed {
                outputs,
                notes,
                warnings: vec![],
            })
        }
        StageKind::Pca | StageKind::Grasps => {
            let postures = readable(staged, in_path(pipeline, &cx.dir, stage, "postures"));
            let samples = matches!(ds.posture, PostureRule::EverySample {})
                .then(|| readable(staged, in_path(pipeline, &cx.dir, stage, "samples")));
            let set = stages::ingest::read_postures(&postures, samples.as_deref(), &joints)?;
            if stage.kind == StageKind::Pca {
                let p = synergy::pca(&set.pca_postures, joints.len()).map_err(|e| {
                    Error::data(
                        format!("{}: stage pca", ds.config_path.display()),
                        e.to_string(),
                    )
                })?;
                let cum = p.cumulative();
                let show: Vec<String> = cum
                    .iter()
                    .take(5)
                    .enumerate()
                    .map(|(k, c)| format!("S1–S{}: {:.1} %", k + 1, 100.0 * c))
                    .collect();
                let notes = vec![format!(
                    "PCA of {} postures; cumulative variance {}",
                    p.n_postures,
                    show.join(", ")
                )];
                let outputs = vec![
                    (
                        rel("synergies"),
                        Output::table(
                            path("synergies"),
                            stages::pca::synergies_table(&p.mean, &p.synergies, &joints),
                        ),
                    ),
                    (
                        rel("variance"),
                        Output::table(path("variance"), stages::pca::variance_table(&p)),
                    ),
                ];
                Ok(Computed {
                    outputs,
                    notes,
                    warnings: vec![],
                })
            } else {
                let g: Vec<ObjectGrasp> = stages::grasps::analyse(
                    &ds.hand,
                    &ds.layouts,
                    &set.object_means,
                    stage.stiffness.0,
                    stage.stiffness.1,
                )?;
                let full = g.iter().filter(|x| x.matrices.rank_g == 6).count();
                let notes = vec![format!(
                    "grasps of {} objects; rank G = 6 for {full}",
                    g.len()
                )];
                let outputs = vec![(
                    rel("grasps"),
                    Output::table(path("grasps"), stages::grasps::grasps_table(&g, &joints)),
                )];
                Ok(Computed {
                    outputs,
                    notes,
                    warnings: vec![],
                })
            }
        }
    }
}

/// Holds the dataset's run lock (an OS file lock, released if the process dies).
struct RunLock {
    _file: File,
}

/// The dataset's run-lock file (created if missing), not yet locked.
fn open_run_lock(dir: &Path) -> Result<(File, PathBuf)> {
    std::fs::create_dir_all(dir).map_err(|e| Error::io(dir, "cannot create folder", e))?;
    let path = dir.join(".handsyn.run");
    let file = std::fs::OpenOptions::new()
        .create(true)
        .truncate(false)
        .write(true)
        .open(&path)
        .map_err(|e| Error::io(&path, "cannot open run lock", e))?;
    Ok((file, path))
}

fn acquire(dir: &Path, wait: bool) -> Result<RunLock> {
    let (file, path) = open_run_lock(dir)?;
    match file.try_lock() {
        Ok(()) => Ok(RunLock { _file: file }),
        Err(std::fs::TryLockError::WouldBlock) if wait => {
            file.lock().map_err(|e| Error::io(&path, "cannot lock", e))?;
            Ok(RunLock { _file: file })
        }
        Err(std::fs::TryLockError::WouldBlock) => Err(Error::data(
            dir.display().to_string(),
            "another handsyn run is working on this dataset; wait for it to finish (or pass --wait)",
        )),
        Err(std::fs::TryLockError::Error(e)) => Err(Error::io(&path, "cannot lock", e)),
    }
}

/// Removes temporary files a killed run left behind (`.NAME.tmp-PID`).
fn remove_stale_temps(dir: &Path) {
    if let Ok(rd) = std::fs::read_dir(dir) {
        for e in rd.flatten() {
            let name = e.file_name().to_string_lossy().into_owned();
            if name.starts_with('.') && name.contains(".tmp-") {
                let _ = std::fs::remove_file(e.path());
            }
        }
    }
}

fn lock_of(mut lock: LockFile) -> LockFile {
    if lock.tool != TOOL {
        // a different tool version: every record is void
        lock.stage.clear();
        lock.tool = TOOL.into();
    }
    lock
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
        Some(acquire(&cx.dir, options.wait)?)
    };
    if !options.dry_run {
        remove_stale_temps(&cx.dir);
    }
    let lock_path = cx.dir.join(LOCK_NAME);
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
        let forced = options
            .force
            .as_ref()
            .is_some_and(|f| f.is_empty() || f.contains(&stage.kind));
        let planned = plan(stage, &cx, &lock)?;
        let reason = match (
            &planned,
            stage.upstream.iter().find(|u| stale_upstream.contains(u)),
        ) {
            (_, Some(up)) if options.dry_run => {
                Some(format!("upstream stage {} would run", up.name()))
            }
            (Err(why), _) => Some(why.clone()),
            (Ok(p), _) => match staleness(p, lock.stage.get(stage.kind.name()), &cx.dir)? {
                Some(r) => Some(r),
                None if forced => Some("forced".into()),
                None => None,
            },
        };
        let Some(reason) = reason else {
            reports.push(StageReport {
                stage: stage.kind,
                action: StageAction::Skipped,
                notes: vec![],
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
        let fingerprint = planned
            .as_ref()
            .map(|p| p.fingerprint.clone())
            .unwrap_or_default();
        let computed = match compute(
            stage,
            pipeline,
            &cx,
            &staged,
            &fingerprint,
            options.sweep,
            progress,
        ) {
            Ok(c) => c,
            Err(e) => {
                discard(&staged);
                return Err(e);
            }
        };
        // stage this stage's outputs; record their hashes for the stages downstream
        // the plan made above already holds this run's upstream records (upstream stages come
        // first): reuse it rather than hash every input again
        let mut entry = planned.map_err(|why| Error::data(stage.kind.name(), why))?;
        for (rel, mut o) in computed.outputs {
            let tmp = match write_temp(&mut o) {
                Ok(t) => t,
                Err(e) => {
                    discard(&staged);
                    return Err(e);
                }
            };
            entry.outputs.insert(rel, hash_file(&tmp)?);
            staged.push((tmp, o.path));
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
    // every stage succeeded: outputs into place, then the lock (a kill in between only makes
    // the next run redo the work, with the same bytes)
    if !staged.is_empty() {
        if let Err(e) = commit(&staged) {
            discard(&staged);
            return Err(e);
        }
        lock.write(&lock_path)?;
        // committed: checkpoints and merged parts are no longer needed
        let _ = std::fs::remove_dir_all(cx.dir.join(".checkpoints"));
        if options.sweep == SweepMode::Merge {
            let _ = std::fs::remove_dir_all(cx.dir.join(super::shards::SHARDS_DIR));
        }
    }
    Ok(RunReport {
        dataset: cx.ds.name.clone(),
        reports_dir: cx.dir,
        stages: reports,
        warnings,
    })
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
        for (label, _) in input_files(stage.kind, &cx) {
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

/// Ingests `dataset` and analyses its grasps at (k_stru, k_ss), writing nothing; for
/// `handsyn inspect`. With `object`, only that object (an error if the dataset lacks it).
pub fn inspect(
    dataset: &Path,
    object: Option<&str>,
    k_stru: f64,
    k_ss: f64,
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
    let mut g = stages::grasps::analyse(&ds.hand, &ds.layouts, &ing.object_means(), k_stru, k_ss)?;
    if let Some(o) = object {
        g.retain(|x| x.object == o);
    }
    Ok((ing.joint_names, g))
}

/// What one shard did.
#[derive(Debug, Clone)]
pub struct ShardReport {
    pub dataset: String,
    pub shard: usize,
    pub shards: usize,
    /// Work units (pieces of a grasp's subsets) and result rows in this part.
    pub units: usize,
    pub rows: usize,
    /// The part and its manifest.
    pub written: Vec<PathBuf>,
}

/// Computes shard `k` of `n` (1-based) of the pipeline's sweep and writes it as a part under
/// `reports/<dataset>/shards/`, for a later run with [`SweepMode::Merge`]. The stages before the
/// sweep must be up to date (run them once with [`SweepMode::Prepare`]); shards do not change
/// the reports or the lock, so any number run at once (each holds the run lock shared).
/// `progress(done, total)` counts grasps.
pub fn run_shard(
    pipeline: &Pipeline,
    options: &RunOptions,
    k: usize,
    n: usize,
    progress: &mut dyn FnMut(u64, u64),
) -> Result<ShardReport> {
    let cx = context(pipeline, options)?;
    let Some(sweep) = pipeline.stage(StageKind::Sweep) else {
        return Err(Error::config(
            &pipeline.path,
            "stage",
            "this pipeline has no sweep stage to shard",
        ));
    };
    if k == 0 || k > n {
        return Err(Error::data(format!("shard {k}/{n}"), "need 1 ≤ K ≤ N"));
    }
    let _guard = acquire_shared(&cx.dir)?;
    let lock = lock_of(LockFile::read(&cx.dir.join(LOCK_NAME)));
    for stage in pipeline
        .stages
        .iter()
        .take_while(|s| s.kind != StageKind::Sweep)
    {
        let why = match plan(stage, &cx, &lock)? {
            Err(why) => Some(why),
            Ok(p) => staleness(&p, lock.stage.get(stage.kind.name()), &cx.dir)?,
        };
        if let Some(why) = why {
            return Err(Error::data(
                cx.dir.display().to_string(),
                format!(
                    "stage {} is not up to date ({why}): run the stages before the sweep once, with `handsyn sweep --prepare`, before the shards",
                    stage.kind.name()
                ),
            ));
        }
    }
    let fingerprint = match plan(sweep, &cx, &lock)? {
        Ok(p) => p.fingerprint,
        Err(why) => return Err(Error::data(cx.dir.display().to_string(), why)),
    };
    let work = sweep_work(sweep, pipeline, &cx, &[])?;
    let (units, parts) = super::shards::compute_part(&work, k, n, progress);
    let n_syn = work.s_full.ncols();
    let rows: usize = parts.iter().map(|p| p.results.len()).sum();
    let dir = cx.dir.join(super::shards::SHARDS_DIR);
    let stem = super::shards::part_stem(k, n);
    let part_path = dir.join(format!("{stem}.parquet"));
    let mut out = Output::table(
        part_path.clone(),
        stages::sweep::subsets_table(&parts, n_syn),
    );
    let tmp = write_temp(&mut out)?;
    let sha256 = hash_file(&tmp)?;
    commit(&[(tmp, part_path.clone())])?;
    let manifest = super::shards::PartManifest {
        tool: TOOL.into(),
        fingerprint,
        shard: k,
        shards: n,
        units: units.clone(),
        rows,
        part: format!("{stem}.parquet"),
        sha256,
    };
    let manifest_path = dir.join(format!("{stem}.json"));
    let text = serde_json::to_string_pretty(&manifest)
        .map_err(|e| Error::data(manifest_path.display().to_string(), e.to_string()))?;
    crate::report::write_text_atomic(&manifest_path, &text)?;
    Ok(ShardReport {
        dataset: cx.ds.name.clone(),
        shard: k,
        shards: n,
        units: units.len(),
        rows,
        written: vec![part_path, manifest_path],
    })
}

/// The run lock held shared: shards run side by side, never beside a full run.
fn acquire_shared(dir: &Path) -> Result<RunLock> {
    let (file, path) = open_run_lock(dir)?;
    file.lock_shared()
        .map_err(|e| Error::io(&path, "cannot lock", e))?;
    Ok(RunLock { _file: file })
}
