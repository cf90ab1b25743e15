//! Planning a run: the context of a run (dataset, reports folder, import folder), each stage's
//! labelled inputs, its fingerprint (over input files, parameters, upstream outputs
//! and the tool version) and why it is stale.

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

use super::config::{Pipeline, Stage, StageKind, StageParams};
use super::lock::{hash_file, hash_strings, LockFile, StageLock};
use super::options::RunOptions;
use crate::dataset::Dataset;
use crate::error::{Error, Result};

/// The tool and its version: part of every fingerprint.
pub(super) const TOOL: &str = concat!("handsyn ", env!("CARGO_PKG_VERSION"));

/// What every stage of one run shares.
pub(super) struct Context {
    pub ds: Dataset,
    /// The dataset's reports folder.
    pub dir: PathBuf,
    /// The import stage's folder, if the pipeline has one.
    pub synergies: Option<PathBuf>,
}

/// The pipeline's dataset (or `options.dataset`), with the ingest stage's posture rule in
/// place of its own where the pipeline gives one.
pub(super) fn load_dataset(pipeline: &Pipeline, options: &RunOptions) -> Result<Dataset> {
    let mut ds = Dataset::load(options.dataset.as_deref().unwrap_or(&pipeline.dataset))?;
    if let Some(StageParams::Ingest(Some(rule))) = pipeline.stage(StageKind::Ingest).map(|s| &s.settings) {
        ds.posture = *rule;
    }
    Ok(ds)
}

pub(super) fn context(pipeline: &Pipeline, options: &RunOptions) -> Result<Context> {
    let ds = load_dataset(pipeline, options)?;
    let dir = options
        .reports
        .as_deref()
        .unwrap_or(&pipeline.reports)
        .join(&ds.name);
    let mut synergies = None;
    if let Some(import) = pipeline
        .stage(StageKind::Import)
        .and_then(|s| s.import())
    {
        let Some(d) = options.synergies.clone().or_else(|| import.dir.clone()) else {
            return Err(Error::config(&pipeline.path, "stage.import.dir", "stage `import` needs a folder: give `--synergies DIR` (with synergies.csv and mean_posture.csv) or `dir = …`"));
        };
        synergies = Some(d);
    }
    Ok(Context { ds, dir, synergies })
}

/// The two files of the import stage.
pub(super) fn import_files(cx: &Context) -> [(String, PathBuf); 2] {
    let d = cx
        .synergies
        .as_deref()
        .expect("import folder resolved by context()");
    [
        ("synergies.csv".into(), d.join("synergies.csv")),
        ("mean_posture.csv".into(), d.join("mean_posture.csv")),
    ]
}

/// The file of a `compare` folder the synergy analysis reads: the import stage's format.
pub const COMPARE_FILE: &str = "synergies.csv";

/// The labelled input files of a stage.
pub(super) fn input_files(stage: &Stage, cx: &Context) -> Vec<(String, PathBuf)> {
    let ds = &cx.ds;
    let f = &ds.files;
    match stage.kind {
        StageKind::Import => import_files(cx).to_vec(),
        StageKind::Ingest => {
            let mut v = vec![f.config.clone(), f.hand.clone(), f.profile.clone()];
            v.extend(f.recordings.iter().cloned());
            v.extend(f.calibration.clone());
            v
        }
        StageKind::Pca => vec![],
        // the hand names the joints; a published matrix to compare with, if any
        StageKind::SynergyAnalysis => {
            let mut v = vec![f.hand.clone()];
            if let Some(d) = stage.analysis().and_then(|a| a.compare.as_ref()) {
                v.push(("compare:synergies.csv".into(), d.join(COMPARE_FILE)));
            }
            v
        }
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

/// What planning a stage gives: the record it would have if it ran now, or why that record
/// cannot be known yet.
#[derive(Debug)]
pub(super) enum Planned {
    /// The record on the current inputs (outputs empty).
    Ready(StageLock),
    /// This upstream stage has not run: there are no upstream outputs to fingerprint.
    UpstreamNotRun(StageKind),
}

impl Planned {
    /// Why the record cannot be known, for the run summary.
    pub(super) fn upstream_not_run(up: StageKind) -> String {
        format!("upstream stage {} has not run", up.name())
    }
}

/// The record a stage would have if it ran now on the current inputs (outputs empty), or the
/// upstream stage that has not run.
pub(super) fn plan(stage: &Stage, cx: &Context, lock: &LockFile) -> Result<Planned> {
    let mut entry = StageLock {
        params: stage.params.clone(),
        ..StageLock::default()
    };
    // output names are part of what a stage is asked to do: renaming one reruns it
    for (key, name) in &stage.outputs {
        entry.params.insert(format!("output.{key}"), name.display().to_string());
    }
    for (label, path) in input_files(stage, cx) {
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
            None => return Ok(Planned::UpstreamNotRun(*up)),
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
    Ok(Planned::Ready(entry))
}

/// Why `stage` is stale against its lock record, or None when it is up to date.
pub(super) fn staleness(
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

pub(super) fn out_path(pipeline: &Pipeline, dir: &Path, kind: StageKind, key: &str) -> PathBuf {
    dir.join(&pipeline.stage(kind).expect("stage configured").outputs[key])
}

/// Where `stage` reads the output `key` of the upstream stage that writes it.
pub(super) fn in_path(pipeline: &Pipeline, dir: &Path, stage: &Stage, key: &str) -> PathBuf {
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
pub(super) fn readable(staged: &[(PathBuf, PathBuf)], dest: PathBuf) -> PathBuf {
    staged
        .iter()
        .find(|(_, d)| *d == dest)
        .map(|(t, _)| t.clone())
        .unwrap_or(dest)
}

/// The lock file as this tool version reads it: records of another version are void.
pub(super) fn lock_of(mut lock: LockFile) -> LockFile {
    if lock.tool != TOOL {
        // a different tool version: every record is void
        lock.stage.clear();
        lock.tool = TOOL.into();
    }
    lock
}
