//! The dataset's run lock (an OS file lock on `.handsyn.run`, released if the process dies):
//! exclusive for a run, shared for shards; and the removal of temporary files a killed run left.

use std::fs::File;
use std::path::{Path, PathBuf};

use crate::error::{Error, Result};

/// Holds the dataset's run lock (an OS file lock, released if the process dies).
pub(super) struct RunLock {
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

/// The run lock held exclusively: one full run per dataset (waiting for it with `wait`).
pub(super) fn acquire(dir: &Path, wait: bool) -> Result<RunLock> {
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
pub(super) fn remove_stale_temps(dir: &Path) {
    if let Ok(rd) = std::fs::read_dir(dir) {
        for e in rd.flatten() {
            let name = e.file_name().to_string_lossy().into_owned();
            if name.starts_with('.') && name.contains(".tmp-") {
                let _ = std::fs::remove_file(e.path());
            }
        }
    }
}

/// The run lock held shared: shards run side by side, never beside a full run.
pub(super) fn acquire_shared(dir: &Path) -> Result<RunLock> {
    let (file, path) = open_run_lock(dir)?;
    file.lock_shared()
        .map_err(|e| Error::io(&path, "cannot lock", e))?;
    Ok(RunLock { _file: file })
}
