//! Committing a run, all or nothing, and keeping the reports folder to what the lock owns.
//!
//! The staged outputs and the new lock move into place together: every destination is
//! checked first (no two outputs in one place, no folder where a file goes), a journal
//! (`.handsyn.commit`) listing each (temporary, destination) pair is written and synced, then
//! the renames run, then the journal goes. A run that finds a journal (a kill, or an OS failure
//! in between) finishes those renames before anything else, so the folder never stays
//! half-committed. After a run the folder holds only what the lock owns: temporary files of
//! killed runs, checkpoints no longer needed and orphans of renamed objects or outputs go.

use std::collections::BTreeSet;
use std::path::{Path, PathBuf};

use super::config::SLURM_DIR;
use super::lock::{LockFile, JOURNAL_NAME, LOCK_NAME, RUN_LOCK_NAME};
use crate::error::{Error, Result};
use crate::report::{discard, Output};

/// The commit journal in the reports folder.
pub const JOURNAL: &str = JOURNAL_NAME;

/// Entries of the reports folder that are handsyn's own, never orphans: the lock, the run
/// lock, the journal, the parts of a sharded sweep (written by cluster jobs between runs) and
/// the Slurm scripts and logs of a submission.
const KEPT: [&str; 5] = [LOCK_NAME, RUN_LOCK_NAME, JOURNAL, super::shards::SHARDS_DIR, SLURM_DIR];

/// Moves `staged` (temporary → destination, all inside `dir`) and then `lock` into place,
/// all or nothing (see the module doc). On an error before the journal is written, nothing
/// has moved and the temporary files are removed.
pub(super) fn commit_run(dir: &Path, staged: &[(PathBuf, PathBuf)], lock: &LockFile) -> Result<()> {
    if let Err(e) = check_destinations(dir, staged) {
        discard(staged);
        return Err(e);
    }
    let mut lock_out = Output::file(dir.join(LOCK_NAME), lock.text()?.into_bytes());
    let lock_tmp = match crate::report::write_temp(&mut lock_out) {
        Ok(t) => t,
        Err(e) => {
            discard(staged);
            return Err(e);
        }
    };
    let mut all = staged.to_vec();
    all.push((lock_tmp, lock_out.path));
    let journal = dir.join(JOURNAL);
    let text = journal_text(dir, &all);
    if let Err(e) = crate::report::write_text_atomic(&journal, &text) {
        discard(&all);
        return Err(e);
    }
    failpoint("journal-written");
    // from here on the journal finishes the commit, whatever happens to this process
    replay(&all)?;
    failpoint("renamed");
    std::fs::remove_file(&journal).map_err(|e| Error::io(&journal, "cannot remove", e))
}

/// Aborts the process (as a kill -9 would stop it) when `HANDSYN_ABORT_AT` names this moment:
/// how the kill tests stop a run exactly where a commit is most fragile. Unset, it does
/// nothing.
pub(super) fn failpoint(moment: &str) {
    if std::env::var_os("HANDSYN_ABORT_AT").is_some_and(|m| m == moment) {
        std::process::abort();
    }
}

/// Finishes the commit a journal in `dir` describes, if there is one (a run was killed or
/// the OS failed it midway): every temporary file still there is renamed into place.
pub(super) fn recover(dir: &Path) -> Result<()> {
    let journal = dir.join(JOURNAL);
    let Ok(text) = std::fs::read_to_string(&journal) else {
        return Ok(());
    };
    let pairs: Vec<(PathBuf, PathBuf)> = text
        .lines()
        .filter_map(|l| l.split_once('\t'))
        .map(|(t, d)| (dir.join(t), dir.join(d)))
        .collect();
    replay(&pairs)?;
    std::fs::remove_file(&journal).map_err(|e| Error::io(&journal, "cannot remove", e))
}

/// One line per pair: temporary and destination relative to `dir`, tab-separated (output
/// names cannot hold a tab or a newline: see [`check_destinations`]).
fn journal_text(dir: &Path, pairs: &[(PathBuf, PathBuf)]) -> String {
    let rel = |p: &Path| p.strip_prefix(dir).unwrap_or(p).display().to_string();
    pairs
        .iter()
        .map(|(t, d)| format!("{}\t{}\n", rel(t), rel(d)))
        .collect()
}

/// The renames of a journal, each done unless already done (its temporary file is gone).
fn replay(pairs: &[(PathBuf, PathBuf)]) -> Result<()> {
    for (i, (tmp, dest)) in pairs.iter().enumerate() {
        if i == pairs.len() / 2 {
            failpoint("half-renamed");
        }
        if tmp.exists() {
            std::fs::rename(tmp, dest).map_err(|e| {
                Error::io(dest, "cannot rename into place (the next run finishes the commit)", e)
            })?;
        }
    }
    Ok(())
}

/// Every destination distinct, inside `dir`, nameable in the journal, and not a folder; each
/// one's folder exists (created now, which changes no report).
fn check_destinations(dir: &Path, staged: &[(PathBuf, PathBuf)]) -> Result<()> {
    let mut seen = BTreeSet::new();
    for (_, dest) in staged {
        let rel = dest.strip_prefix(dir).unwrap_or(dest).display().to_string();
        if !seen.insert(dest.clone()) {
            return Err(Error::reports_folder(
                dir,
                format!("two outputs of this run would both be written to {rel}; nothing was written"),
            ));
        }
        if rel.contains(['\t', '\n', '\r']) {
            return Err(Error::reports_folder(
                dir,
                format!("output {rel:?} has a tab or a line break in its name; nothing was written"),
            ));
        }
        if dest.is_dir() {
            return Err(Error::reports_folder(
                dest,
                "is a folder where this run writes a file; move it away; nothing was written",
            ));
        }
        if let Some(parent) = dest.parent() {
            std::fs::create_dir_all(parent)
                .map_err(|e| Error::io(parent, "cannot create folder", e))?;
        }
    }
    Ok(())
}

/// Removes from `dir`, in every subfolder, what `lock` does not own: temporary files
/// (`.NAME.tmp-PID`) of killed runs, files no stage wrote (plots of renamed objects, an
/// output renamed in the pipeline, `samples.parquet` after another posture rule), the
/// checkpoints unless `keep_checkpoints`, and folders left empty. The parts of a sharded sweep
/// stay.
pub(super) fn remove_unowned(dir: &Path, lock: &LockFile, keep_checkpoints: bool) {
    let owned: BTreeSet<PathBuf> = lock
        .stage
        .values()
        .flat_map(|s| s.outputs.keys())
        .map(|k| dir.join(k))
        .collect();
    let checkpoints = crate::stages::sweep::CHECKPOINTS_DIR;
    let Ok(rd) = std::fs::read_dir(dir) else {
        return;
    };
    for e in rd.flatten() {
        let name = e.file_name().to_string_lossy().into_owned();
        if KEPT.contains(&name.as_str()) || (keep_checkpoints && name == checkpoints) {
            continue;
        }
        remove_unowned_in(&e.path(), &owned);
    }
}

/// `path` removed unless owned; a folder emptied of what is not owned, then removed if empty.
fn remove_unowned_in(path: &Path, owned: &BTreeSet<PathBuf>) {
    let is_dir = std::fs::symlink_metadata(path).is_ok_and(|m| m.is_dir());
    if !is_dir {
        if !owned.contains(path) {
            let _ = std::fs::remove_file(path);
        }
        return;
    }
    if let Ok(rd) = std::fs::read_dir(path) {
        for e in rd.flatten() {
            remove_unowned_in(&e.path(), owned);
        }
    }
    // fails (and is meant to) while the folder still holds an owned file
    let _ = std::fs::remove_dir(path);
}

/// Removes temporary files (`.NAME.tmp-PID`) of killed runs anywhere under `dir`, shard
/// parts' folder included (called with the run lock held exclusively: no shard is writing).
pub(super) fn remove_temps(dir: &Path) {
    let Ok(rd) = std::fs::read_dir(dir) else {
        return;
    };
    for e in rd.flatten() {
        let name = e.file_name().to_string_lossy().into_owned();
        let path = e.path();
        if std::fs::symlink_metadata(&path).is_ok_and(|m| m.is_dir()) {
            remove_temps(&path);
        } else if name.starts_with('.') && name.contains(".tmp-") {
            let _ = std::fs::remove_file(&path);
        }
    }
}

#[cfg(test)]
mod tests {
    /// The names this module keeps, and checkpoints, are the ones a pipeline may not use
    /// (config.rs spells some of them out: it cannot import the modules that define them).
    #[test]
    fn every_name_handsyn_keeps_is_reserved_for_outputs() {
        let reserved = super::super::config::RESERVED_NAMES;
        for name in super::KEPT.iter().chain([&crate::stages::sweep::CHECKPOINTS_DIR]) {
            assert!(reserved.contains(name), "{name} is not reserved");
        }
    }
}
