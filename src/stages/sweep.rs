//! Stage `sweep`: every chosen synergy subset of every object at every stiffness point →
//! `subsets.parquet` and `summary.parquet`, and the full set's optimal contact forces →
//! `forces.parquet`. Computed here with checkpoints per grasp (an
//! interrupted sweep resumes), or merged from the parts of a sharded sweep.

use std::path::Path;

use rayon::prelude::*;

use super::stage::{Computed, Stage, StageIo};
use super::sweep_tables::{
    count_fallbacks, read_results, status_counts, subsets_table, summary_table, GraspSweep,
    Merged, SubsetsStream,
};
use super::sweep_work::SweepWork;
use crate::error::{Error, Result};
use crate::force::{Solver, Status};
use crate::pipeline::SweepMode;
use crate::report::{commit, write_temp, Output, Table};
use crate::sweep::{Mask, SubsetResult};

/// The merge of a sharded sweep's parts.
pub type MergeParts<'a> = dyn Fn(&SweepWork) -> Result<Merged> + 'a;

/// Folder under the reports folder that holds a sweep's checkpoints.
pub const CHECKPOINTS_DIR: &str = ".checkpoints";

/// Stage `sweep`; `merge` gathers a sharded sweep's parts (needed in `SweepMode::Merge`).
pub struct SweepStage<'a> {
    pub merge: Option<&'a MergeParts<'a>>,
}

impl Stage for SweepStage<'_> {
    fn compute(&self, io: &mut StageIo) -> Result<Computed> {
        let work = SweepWork::new(
            io.ds,
            io.config,
            &io.input("postures")?,
            &io.input("synergies")?,
        )?;
        let total = (work.points.len() * work.objects.len()) as u64;
        let n = work.s_full.ncols();
        let mut notes = Vec::new();
        // each grasp's rows go to subsets.parquet as it is solved (or merged), and the grasp
        // is let go: only a row group's rows are ever held, not every result
        let rows = work.masks.len() * work.grasps.iter().map(Vec::len).sum::<usize>();
        let mut tally = Tally::new(SubsetsStream::create(io.output("subsets").1, n, rows)?, n);
        match (io.mode, self.merge) {
            (SweepMode::Merge, Some(merge)) => {
                let m = merge(&work)?;
                notes.push(format!("merged {} parts from {}", m.parts, crate::pipeline::SHARDS_DIR));
                (io.progress)(total, total);
                for s in m.sweeps {
                    tally.take(s)?;
                }
            }
            _ => {
                let parts = checkpoint_dir(io.dir, io.fingerprint);
                let resumed = solve_with_checkpoints(&work, &parts, io.progress, &mut |s| tally.take(s))?;
                if resumed > 0 {
                    notes.push(format!(
                        "resumed {resumed} of {total} grasps from checkpoints"
                    ));
                }
            }
        };
        notes.push(fallback_note(tally.fallbacks, work.settings.solver.backend));
        notes.push(status_note(&tally.counts)?);
        notes.insert(0, format!(
            "{} subsets × {} objects × {} stiffness points; force closure with some subset in {} of {} grasps",
            work.masks.len(),
            work.objects.len(),
            work.points.len(),
            tally.with_force_closure,
            tally.grasps
        ));
        let optima = super::forces::full_set_optima(&work);
        let summary = match tally.summary.is_empty() {
            true => summary_table(&[], n),
            false => Table::concat(&tally.summary),
        };
        let (rel, _) = io.output("subsets");
        let outputs = vec![
            (rel, tally.subsets.finish()?),
            io.table("summary", summary),
            io.table("forces", super::forces::forces_table(&optima)),
        ];
        Ok(Computed::new(outputs, notes))
    }
}

/// What the stage keeps of the grasps as they come, in (point, object) order: their rows in
/// the stream, their summary rows, how their solves ended.
struct Tally {
    subsets: SubsetsStream,
    n: usize,
    summary: Vec<Table>,
    counts: [u64; Status::ALL.len()],
    fallbacks: u64,
    with_force_closure: usize,
    grasps: usize,
}

impl Tally {
    fn new(subsets: SubsetsStream, n: usize) -> Tally {
        Tally { subsets, n, summary: Vec::new(), counts: [0; Status::ALL.len()], fallbacks: 0, with_force_closure: 0, grasps: 0 }
    }

    fn take(&mut self, s: GraspSweep) -> Result<()> {
        let one = std::slice::from_ref(&s);
        self.summary.push(summary_table(one, self.n));
        for (c, k) in self.counts.iter_mut().zip(status_counts(one)) {
            *c += k;
        }
        self.fallbacks += count_fallbacks(one);
        self.with_force_closure += usize::from(s.results.iter().any(|r| r.force_closure));
        self.grasps += 1;
        self.subsets.push(&s)
    }
}

/// The run summary's line on the solvers: which backend, and how many solves fell back.
fn fallback_note(fallbacks: u64, solver: Solver) -> String {
    match solver {
        Solver::Dense => format!(
            "solver: dense; {fallbacks} solves not ended cleanly by it were settled by clarabel"
        ),
        Solver::Clarabel => "solver: clarabel".to_string(),
    }
}

/// The run summary's line on how the solves ended (every status met, with its count); an
/// error when every solve failed, since such a sweep has nothing to report.
fn status_note(counts: &[u64; Status::ALL.len()]) -> Result<String> {
    let total: u64 = counts.iter().sum();
    let failed: u64 = Status::ALL
        .iter()
        .zip(counts)
        .filter(|(s, _)| s.failed())
        .map(|(_, c)| c)
        .sum();
    let by_status: Vec<String> = Status::ALL
        .iter()
        .zip(counts)
        .filter(|(_, &c)| c > 0)
        .map(|(s, c)| format!("{c} {}", super::columns::status::name(*s)))
        .collect();
    let by_status = by_status.join(", ");
    if total > 0 && failed == total {
        return Err(Error::data(
            "sweep",
            format!("every one of the {total} solves failed ({by_status}): the grasps' numbers are out of the solvers' reach; check the layouts and stiffness"),
        ));
    }
    Ok(if failed == 0 {
        format!("solves: {by_status}; none failed")
    } else {
        format!("solves: {by_status}; {failed} failed (neither an answer nor a certificate; listed on the page under Solves)")
    })
}

/// Folder of a sweep's checkpoints for one stage fingerprint.
pub fn checkpoint_dir(dir: &Path, fingerprint: &str) -> std::path::PathBuf {
    dir.join(CHECKPOINTS_DIR)
        .join(&fingerprint[..16.min(fingerprint.len())])
}

/// Every grasp of `work` solved, a few side by side (each parallel inside: a thread idle at
/// one grasp's small levels helps another), each written as a checkpoint in `parts` when done
/// and read back from there instead when a checkpoint of the same grasp and subsets exists.
/// A checkpoint is a `subsets.parquet` of its one grasp, written and read by the same code as
/// the final table and a shard's part. Hands each grasp's results to `take` in (point, object)
/// order and returns how many came from checkpoints.
fn solve_with_checkpoints(
    work: &SweepWork,
    parts: &Path,
    progress: &mut dyn FnMut(u64, u64),
    take: &mut dyn FnMut(GraspSweep) -> Result<()>,
) -> Result<usize> {
    let masks = &work.masks;
    let n = work.s_full.ncols();
    let total = (work.points.len() * work.objects.len()) as u64;
    let units: Vec<(usize, usize)> = (0..work.points.len())
        .flat_map(|pi| (0..work.grasps[pi].len()).map(move |oi| (pi, oi)))
        .collect();
    let batch = 2 * rayon::current_num_threads();
    let solve_chunk = |chunk: &[(usize, usize)]| -> Result<Vec<(GraspSweep, bool)>> {
        chunk
            .par_iter()
            .map(|&(pi, oi)| -> Result<_, Error> {
                let part = parts.join(format!("{pi}-{oi}.parquet"));
                let mut sweep = GraspSweep {
                    object: work.grasps[pi][oi].object.clone(),
                    k_ss: work.points[pi].k_ss(),
                    k_stru: work.points[pi].k_stru(),
                    results: Vec::new(),
                };
                if let Some(r) = read_checkpoint(&part, &sweep, masks) {
                    sweep.results = r;
                    return Ok((sweep, true));
                }
                sweep.results = work.solve(pi, oi, masks);
                std::fs::create_dir_all(parts)
                    .map_err(|e| Error::io(parts, "cannot create folder", e))?;
                let mut out = Output::table(part.clone(), subsets_table(std::slice::from_ref(&sweep), n));
                let tmp = write_temp(&mut out)?;
                commit(&[(tmp, part)])?;
                Ok((sweep, false))
            })
            .collect::<Result<_, Error>>()
    };
    let chunks: Vec<&[(usize, usize)]> = units.chunks(batch).collect();
    let (mut resumed, mut done) = (0usize, 0u64);
    // the next chunk is solved while this one's results are taken (the table's row groups
    // are encoded on this thread): the pool does not wait for the writer
    let mut results = match chunks.first() {
        Some(first) => solve_chunk(first)?,
        None => Vec::new(),
    };
    for b in 0..chunks.len() {
        let (taken, next) = std::thread::scope(|scope| {
            let solving = chunks.get(b + 1).map(|&chunk| scope.spawn(move || solve_chunk(chunk)));
            let taken = std::mem::take(&mut results).into_iter().try_for_each(|(sweep, from_checkpoint)| {
                resumed += from_checkpoint as usize;
                take(sweep)
            });
            (taken, solving.map(|h| h.join()))
        });
        taken?;
        done += chunks[b].len() as u64;
        progress(done.min(total), total);
        results = match next {
            Some(Ok(r)) => r?,
            Some(Err(_)) => return Err(Error::internal("stage sweep", "a thread solving the sweep stopped")),
            None => Vec::new(),
        };
    }
    Ok(resumed)
}

/// A grasp's checkpoint, if it exists, reads and holds exactly this grasp's `masks` (anything
/// else — missing, unreadable, another grasp or other subsets — is solved again).
fn read_checkpoint(part: &Path, sweep: &GraspSweep, masks: &[Mask]) -> Option<Vec<SubsetResult>> {
    let rows = read_results(part).ok()?;
    let same = rows.len() == masks.len()
        && rows.iter().zip(masks).all(|(x, m)| {
            x.result.mask == *m
                && x.object == sweep.object
                && x.k_ss == sweep.k_ss
                && x.k_stru == sweep.k_stru
        });
    same.then(|| rows.into_iter().map(|x| x.result).collect())
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::grasp::Cost;
    use crate::sweep::{CostOutcome, Costs};

    fn grasp(statuses: &[(Status, Option<Status>)]) -> GraspSweep {
        GraspSweep {
            object: "o".into(),
            k_ss: 100.0,
            k_stru: 1.0,
            results: statuses
                .iter()
                .enumerate()
                .map(|(i, &(fc, cost))| SubsetResult {
                    mask: i as u64 + 1,
                    e_s: 1,
                    force_closure: false,
                    margin: None,
                    fc_status: fc,
                    costs: Costs::from_fn(|c| {
                        cost.filter(|_| c == Cost::Force)
                            .map(|status| CostOutcome { value: None, status })
                    }),
                    iterations: 0,
                    fallbacks: 0,
                })
                .collect(),
        }
    }

    #[test]
    fn the_status_line_counts_every_solve_and_a_sweep_of_failures_only_is_an_error() {
        let mixed = [grasp(&[
            (Status::Optimal, Some(Status::Optimal)),
            (Status::Infeasible, Some(Status::NumericalError)),
            (Status::MaxIterations, None),
        ])];
        assert_eq!(
            status_note(&status_counts(&mixed)).unwrap(),
            "solves: 2 optimal, 1 infeasible, 1 max-iterations, 1 numerical-error; 2 failed (neither an answer nor a certificate; listed on the page under Solves)"
        );
        let clean = [grasp(&[(Status::Optimal, Some(Status::AlmostOptimal))])];
        assert_eq!(status_note(&status_counts(&clean)).unwrap(), "solves: 1 optimal, 1 almost-optimal; none failed");
        let failed = [grasp(&[(Status::NumericalError, Some(Status::InsufficientProgress))])];
        let e = status_note(&status_counts(&failed)).unwrap_err().to_string();
        assert!(e.contains("every one of the 2 solves failed"), "{e}");
    }
}
