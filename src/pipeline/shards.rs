//! Sharded sweeps: shard K of N computes its share of the sweep's work units and writes it as a
//! part (`shards/part-K-of-N.parquet` with a manifest beside it); the merge checks every part
//! against the sweep's current fingerprint and the shard plan, and puts the results back in
//! report order, so the merged reports are the single-machine ones, byte for byte.

use std::path::{Path, PathBuf};

use serde::{Deserialize, Serialize};

use super::config::{Pipeline, StageKind};
use super::lock::{hash_file, LockFile, LOCK_NAME};
use super::options::RunOptions;
use super::plan::{context, lock_of, plan, staleness, Planned, TOOL};
use super::run_lock::acquire_shared;
use crate::error::{Error, Result};
use crate::report::{commit, write_temp, Output};
use crate::stages::sweep_tables::{count_fallbacks, read_results, subsets_table, GraspSweep, Merged};
use crate::stages::sweep_work::SweepWork;
use crate::sweep::{SubsetResult, WorkUnit};

/// Folder of the parts, under the dataset's reports folder.
pub const SHARDS_DIR: &str = "shards";

/// What a part holds and what it was computed from; written after its Parquet file.
#[derive(Debug, Clone, Serialize, Deserialize, PartialEq)]
pub struct PartManifest {
    /// handsyn version that wrote it.
    pub tool: String,
    /// The sweep stage's fingerprint (inputs, parameters, upstream outputs, tool version).
    pub fingerprint: String,
    /// 1-based shard index, of `shards`.
    pub shard: usize,
    pub shards: usize,
    /// The work units, in the order their rows follow each other in the part.
    pub units: Vec<WorkUnit>,
    pub rows: usize,
    /// File name of the Parquet part beside this manifest, and its SHA-256.
    pub part: String,
    pub sha256: String,
    /// Solves of this shard the dense solver handed to clarabel.
    #[serde(default)]
    pub fallbacks: u64,
}

/// File stem of shard `k` of `n`: `part-0003-of-0004`.
pub fn part_stem(k: usize, n: usize) -> String {
    format!("part-{k:04}-of-{n:04}")
}

/// "K/N" → (K, N), 1 ≤ K ≤ N.
pub fn parse_shard(s: &str) -> std::result::Result<(usize, usize), String> {
    let (k, n) = s
        .split_once('/')
        .ok_or_else(|| format!("`{s}`: expected K/N, e.g. 3/8"))?;
    let k: usize = k
        .trim()
        .parse()
        .map_err(|_| format!("`{s}`: K is not a whole number"))?;
    let n: usize = n
        .trim()
        .parse()
        .map_err(|_| format!("`{s}`: N is not a whole number"))?;
    if n == 0 || k == 0 || k > n {
        return Err(format!("`{s}`: need 1 ≤ K ≤ N"));
    }
    Ok((k, n))
}

/// The results of shard `k` of `n` (1-based): its units in plan order, each with its rows.
pub(super) fn compute_part(
    work: &SweepWork,
    k: usize,
    n: usize,
    progress: &mut dyn FnMut(u64, u64),
) -> (Vec<WorkUnit>, Vec<GraspSweep>) {
    let (units, of) = work.shard_plan(n);
    let mine: Vec<WorkUnit> = units
        .iter()
        .zip(&of)
        .filter(|(_, s)| **s == k - 1)
        .map(|(u, _)| *u)
        .collect();
    let total = mine.len() as u64;
    let mut done = 0;
    let parts = mine
        .iter()
        .map(|u| {
            let (k_ss, k_stru) = (work.points[u.point].k_ss(), work.points[u.point].k_stru());
            let results = work.solve(u.point, u.object, &work.masks);
            done += 1;
            progress(done, total);
            GraspSweep {
                object: work.objects[u.object].clone(),
                k_ss,
                k_stru,
                results,
            }
        })
        .collect();
    (mine, parts)
}

fn manifests(dir: &Path) -> Result<Vec<(PathBuf, PartManifest)>> {
    let shards = dir.join(SHARDS_DIR);
    let rd = match std::fs::read_dir(&shards) {
        Ok(rd) => rd,
        Err(e) if e.kind() == std::io::ErrorKind::NotFound => return Ok(vec![]),
        Err(e) => return Err(Error::io(&shards, "cannot list", e)),
    };
    let mut paths: Vec<PathBuf> = rd
        .flatten()
        .map(|e| e.path())
        .filter(|p| {
            p.extension().is_some_and(|x| x == "json")
                && !p
                    .file_name()
                    .is_some_and(|n| n.to_string_lossy().starts_with('.'))
        })
        .collect();
    paths.sort();
    paths
        .into_iter()
        .map(|p| {
            let text = std::fs::read_to_string(&p).map_err(|e| Error::io(&p, "cannot read", e))?;
            let m: PartManifest = serde_json::from_str(&text)
                .map_err(|e| Error::json(&p, "not a part manifest: ", e))?;
            Ok((p, m))
        })
        .collect()
}

/// The sweep's results from the parts in `dir/shards/`, in report order, and how many parts
/// there were. Refuses (naming the part and what to do) parts computed from different inputs or
/// parameters than `fingerprint`, parts of different shard counts, missing and duplicated
/// shards, parts whose units or rows are not what the plan gives them, and altered files.
pub(super) fn gather(dir: &Path, fingerprint: &str, work: &SweepWork) -> Result<Merged> {
    let shards_dir = dir.join(SHARDS_DIR);
    let found = manifests(dir)?;
    let by_shard = one_part_per_shard(&found, fingerprint, &shards_dir.display().to_string())?;
    let n = by_shard.len();
    let (units, of) = work.shard_plan(n);
    // results of every unit, in plan order
    let mut unit_results: Vec<Option<Vec<SubsetResult>>> = vec![None; units.len()];
    for (k, (mpath, m)) in by_shard.iter().enumerate() {
        // the plan's units of this shard, by index into `units`
        let mine: Vec<usize> = (0..units.len()).filter(|&i| of[i] == k).collect();
        let expected: Vec<WorkUnit> = mine.iter().map(|&i| units[i]).collect();
        let bad = |msg: String| Error::shards(mpath.display().to_string(), msg);
        if m.units != expected {
            return Err(bad(format!(
                "shard {} of {n} holds other work units than the plan gives it: rerun it",
                k + 1
            )));
        }
        let rows = part_rows(&shards_dir, k, m, &bad)?;
        let mut at = 0;
        for (&idx, u) in mine.iter().zip(&m.units) {
            let take = work.masks.len();
            let (k_ss, k_stru) = (work.points[u.point].k_ss(), work.points[u.point].k_stru());
            let slice = rows
                .get(at..at + take)
                .ok_or_else(|| bad(format!("{} rows, fewer than its units need", rows.len())))?;
            for (r, &mask) in slice.iter().zip(&work.masks) {
                if r.object != work.objects[u.object]
                    || r.k_ss != k_ss
                    || r.k_stru != k_stru
                    || r.result.mask != mask
                {
                    return Err(bad(format!(
                        "row for {} at (k_ss {}, k_stru {}) mask {} is out of place: rerun shard {}",
                        r.object,
                        r.k_ss,
                        r.k_stru,
                        r.result.mask,
                        k + 1
                    )));
                }
            }
            unit_results[idx] = Some(slice.iter().map(|r| r.result.clone()).collect());
            at += take;
        }
    }
    units
        .iter()
        .zip(unit_results)
        .map(|(u, r)| {
            let (k_ss, k_stru) = (work.points[u.point].k_ss(), work.points[u.point].k_stru());
            Ok(GraspSweep {
                object: work.objects[u.object].clone(),
                k_ss,
                k_stru,
                results: r.ok_or_else(|| Error::internal(SHARDS_DIR, "a work unit has no part"))?,
            })
        })
        .collect::<Result<Vec<_>>>()
        .map(|sweeps| Merged {
            sweeps,
            parts: n,
            fallbacks: by_shard.iter().map(|(_, m)| m.fallbacks).sum(),
        })
}

/// The parts found, one per shard of one shard count, all of this `fingerprint`; in shard
/// order.
fn one_part_per_shard<'a>(
    found: &'a [(PathBuf, PartManifest)],
    fingerprint: &str,
    context: &str,
) -> Result<Vec<&'a (PathBuf, PartManifest)>> {
    let Some((_, first)) = found.first() else {
        return Err(Error::shards(
            context,
            "no parts to merge: run the shards first (`handsyn sweep --shard K/N`, or `handsyn submit slurm`)",
        ));
    };
    let n = first.shards;
    for (p, m) in found {
        if m.fingerprint != fingerprint {
            return Err(Error::shards(
                p.display().to_string(),
                format!(
                    "shard {} of {} was computed from different inputs or parameters than this run's sweep (fingerprint {}…, now {}…): rerun it with `handsyn sweep --shard {}/{}`",
                    m.shard,
                    m.shards,
                    &m.fingerprint[..12.min(m.fingerprint.len())],
                    &fingerprint[..12.min(fingerprint.len())],
                    m.shard,
                    m.shards
                ),
            ));
        }
        if m.shards != n {
            return Err(Error::shards(
                context,
                format!(
                    "parts of different shard counts ({} of {n}, {} of {}): remove the parts of the run you do not want",
                    found[0].0.display(),
                    p.display(),
                    m.shards
                ),
            ));
        }
    }
    let mut by_shard: Vec<Option<&(PathBuf, PartManifest)>> = vec![None; n];
    for f in found {
        let k = f.1.shard;
        if k == 0 || k > n {
            return Err(Error::shards(
                f.0.display().to_string(),
                format!("shard index {k} is not in 1..={n}"),
            ));
        }
        if let Some(other) = by_shard[k - 1] {
            return Err(Error::shards(
                context,
                format!(
                    "shard {k} of {n} is duplicated: {} and {}; keep one",
                    other.0.display(),
                    f.0.display()
                ),
            ));
        }
        by_shard[k - 1] = Some(f);
    }
    let missing: Vec<String> = (1..=n)
        .filter(|k| by_shard[k - 1].is_none())
        .map(|k| k.to_string())
        .collect();
    if !missing.is_empty() {
        return Err(Error::shards(
            context,
            format!(
                "missing parts: shard {} of {n}; run `handsyn sweep --shard K/{n}` for each (or resubmit them)",
                missing.join(", ")
            ),
        ));
    }
    Ok(by_shard.into_iter().flatten().collect())
}

/// The rows of shard `k`'s (0-based) part, checked against its manifest: present, unaltered,
/// as many rows as it says.
fn part_rows(
    shards_dir: &Path,
    k: usize,
    m: &PartManifest,
    bad: &dyn Fn(String) -> Error,
) -> Result<Vec<crate::stages::sweep_tables::ResultRow>> {
    let part = shards_dir.join(&m.part);
    if !part.exists() {
        return Err(bad(format!(
            "its part {} is missing: rerun shard {}",
            m.part,
            k + 1
        )));
    }
    if hash_file(&part)? != m.sha256 {
        return Err(bad(format!(
            "its part {} does not match the manifest (changed or half-written): rerun shard {}",
            m.part,
            k + 1
        )));
    }
    let rows = read_results(&part)?;
    if rows.len() != m.rows {
        return Err(bad(format!(
            "{} rows, the manifest says {}",
            rows.len(),
            m.rows
        )));
    }
    Ok(rows)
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
    /// Solves the dense solver handed to clarabel.
    pub fallbacks: u64,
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
        return Err(Error::flag(format!("shard {k}/{n}"), "need 1 ≤ K ≤ N"));
    }
    let mut guard = acquire_shared(&cx.dir, options.wait, options.on_wait)?;
    guard.claim(&cx.dir, &cx.ds.name, &cx.ds.config_path, false)?;
    let lock = lock_of(LockFile::read(&cx.dir.join(LOCK_NAME)));
    for stage in pipeline
        .stages
        .iter()
        .take_while(|s| s.kind != StageKind::Sweep)
    {
        let why = match plan(stage, &cx, &lock)? {
            Planned::UpstreamNotRun(up) => Some(Planned::upstream_not_run(up)),
            Planned::Ready(p) => staleness(&p, lock.stage.get(stage.kind.name()), &cx.dir)?,
        };
        if let Some(why) = why {
            return Err(Error::shards(
                cx.dir.display().to_string(),
                format!(
                    "stage {} is not up to date ({why}): run the stages before the sweep once, with `handsyn sweep --prepare`, before the shards",
                    stage.kind.name()
                ),
            ));
        }
    }
    let fingerprint = match plan(sweep, &cx, &lock)? {
        Planned::Ready(p) => p.fingerprint,
        Planned::UpstreamNotRun(up) => {
            return Err(Error::shards(cx.dir.display().to_string(), Planned::upstream_not_run(up)))
        }
    };
    let upstream_output = |key: &str| -> Result<PathBuf> {
        let up = sweep
            .upstream
            .iter()
            .filter_map(|u| pipeline.stage(*u))
            .find(|s| s.outputs.contains_key(key))
            .ok_or_else(|| Error::internal("sweep", format!("no earlier stage writes `{key}`")))?;
        Ok(cx.dir.join(&up.outputs[key]))
    };
    let work = SweepWork::new(&cx.ds, sweep, &upstream_output("postures")?, &upstream_output("synergies")?)?;
    let (units, parts) = compute_part(&work, k, n, progress);
    let n_syn = work.s_full.ncols();
    let rows: usize = parts.iter().map(|p| p.results.len()).sum();
    let dir = cx.dir.join(SHARDS_DIR);
    let stem = part_stem(k, n);
    let part_path = dir.join(format!("{stem}.parquet"));
    let mut out = Output::table(
        part_path.clone(),
        subsets_table(&parts, n_syn),
    );
    let tmp = write_temp(&mut out)?;
    let sha256 = hash_file(&tmp)?;
    commit(&[(tmp, part_path.clone())])?;
    let manifest = PartManifest {
        tool: TOOL.into(),
        fingerprint,
        shard: k,
        shards: n,
        units: units.clone(),
        rows,
        part: format!("{stem}.parquet"),
        sha256,
        fallbacks: count_fallbacks(&parts),
    };
    let manifest_path = dir.join(format!("{stem}.json"));
    let text = serde_json::to_string_pretty(&manifest)
        .map_err(|e| Error::json(&manifest_path, "", e))?;
    crate::report::write_text_atomic(&manifest_path, &text)?;
    Ok(ShardReport {
        dataset: cx.ds.name.clone(),
        shard: k,
        shards: n,
        units: units.len(),
        rows,
        fallbacks: manifest.fallbacks,
        written: vec![part_path, manifest_path],
    })
}

