//! The dataset's run lock (an OS file lock on `.handsyn.run`, released if the process dies):
//! exclusive for a run, shared for shards.

use std::fs::File;
use std::path::{Path, PathBuf};

use crate::error::{Error, Result};

/// Holds the dataset's run lock (an OS file lock, released if the process dies).
pub(super) struct RunLock {
    file: File,
    path: PathBuf,
}

impl RunLock {
    /// Claims the reports folder for the dataset whose `dataset.toml` is `config`: the run
    /// lock file names the dataset that last ran there. Another dataset of the same name
    /// (its `dataset.toml` still there and naming it so) is refused; a dataset that moved
    /// takes its folder with it. `write` is false under a shared lock (shards only check).
    pub(super) fn claim(&mut self, dir: &Path, name: &str, config: &Path, write: bool) -> Result<()> {
        use std::io::{Read, Seek, Write};
        let here = std::path::absolute(config).unwrap_or_else(|_| config.to_path_buf());
        let mut before = String::new();
        let _ = (&self.file).read_to_string(&mut before);
        let before = before.trim();
        if !before.is_empty() && Path::new(before) != here {
            let other = Path::new(before);
            let same_name = crate::dataset::Dataset::load(other)
                .is_ok_and(|d| d.name == name);
            if same_name {
                return Err(Error::reports_folder(
                    dir,
                    format!("holds the reports of another dataset named `{name}` ({}); two datasets of one name would overwrite each other's reports: rename one (`name` in its dataset.toml) or give --reports", other.display()),
                ));
            }
        }
        if write && before != here.display().to_string() {
            let f = &mut self.file;
            f.set_len(0)
                .and_then(|()| f.seek(std::io::SeekFrom::Start(0)).map(|_| ()))
                .and_then(|()| writeln!(f, "{}", here.display()))
                .map_err(|e| Error::io(&self.path, "cannot write", e))?;
        }
        Ok(())
    }
}

/// The dataset's run-lock file (created if missing), not yet locked.
fn open_run_lock(dir: &Path) -> Result<(File, PathBuf)> {
    std::fs::create_dir_all(dir).map_err(|e| Error::io(dir, "cannot create folder", e))?;
    let path = dir.join(super::lock::RUN_LOCK_NAME);
    let file = std::fs::OpenOptions::new()
        .create(true)
        .truncate(false)
        .read(true)
        .write(true)
        .open(&path)
        .map_err(|e| Error::io(&path, "cannot open run lock", e))?;
    Ok((file, path))
}

/// The run lock held exclusively: one full run per dataset (waiting for it with `wait`, after
/// calling `on_wait`).
pub(super) fn acquire(dir: &Path, wait: bool, on_wait: Option<fn(&Path)>) -> Result<RunLock> {
    take(dir, wait, on_wait, false, "another handsyn run is working on this dataset; wait for it to finish (or pass --wait)")
}

/// The run lock held shared: shards run side by side, never beside a full run (waiting for it
/// with `wait`, after calling `on_wait`; refused without).
pub(super) fn acquire_shared(dir: &Path, wait: bool, on_wait: Option<fn(&Path)>) -> Result<RunLock> {
    take(dir, wait, on_wait, true, "a full handsyn run is working on this dataset and a shard cannot run beside it; wait for it to finish (or pass --wait)")
}

/// The run lock, `shared` or exclusive; when another holds it, refused with `busy` or, with
/// `wait`, waited for after saying so.
fn take(dir: &Path, wait: bool, on_wait: Option<fn(&Path)>, shared: bool, busy: &str) -> Result<RunLock> {
    let (file, path) = open_run_lock(dir)?;
    let tried = if shared { file.try_lock_shared() } else { file.try_lock() };
    match tried {
        Ok(()) => Ok(RunLock { file, path }),
        Err(std::fs::TryLockError::WouldBlock) if wait => {
            if let Some(say) = on_wait {
                say(dir);
            }
            let locked = if shared { file.lock_shared() } else { file.lock() };
            locked.map_err(|e| Error::io(&path, "cannot lock", e))?;
            Ok(RunLock { file, path })
        }
        Err(std::fs::TryLockError::WouldBlock) => Err(Error::reports_folder(dir, busy)),
        Err(std::fs::TryLockError::Error(e)) => Err(Error::io(&path, "cannot lock", e)),
    }
}
