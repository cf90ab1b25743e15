//! The lock file `reports/<dataset>/handsyn.lock`: what each stage last ran on, human-readable
//! TOML, written atomically after each stage's outputs are in place.

use std::collections::BTreeMap;
use std::io::Read;
use std::path::Path;

use serde::{Deserialize, Serialize};
use sha2::{Digest, Sha256};

use crate::error::{Error, Result};

/// One stage's record.
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
pub struct StageLock {
    /// SHA-256 over the tool version, stage, params, input and upstream hashes.
    pub fingerprint: String,
    /// Input file label → SHA-256 of its contents.
    pub inputs: BTreeMap<String, String>,
    pub params: BTreeMap<String, String>,
    /// `stage:output` of an upstream stage → SHA-256 of that output.
    pub upstream: BTreeMap<String, String>,
    /// Output file (relative to the reports folder) → SHA-256 of what was written.
    pub outputs: BTreeMap<String, String>,
}

#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
pub struct LockFile {
    pub tool: String,
    #[serde(default)]
    pub stage: BTreeMap<String, StageLock>,
}

pub const LOCK_NAME: &str = "handsyn.lock";

/// The run lock's file (an OS lock; its text names the dataset that owns the folder).
pub const RUN_LOCK_NAME: &str = ".handsyn.run";

/// The commit journal (see `commit.rs`).
pub const JOURNAL_NAME: &str = ".handsyn.commit";

impl LockFile {
    /// Reads the lock file; a missing or unreadable one is an empty lock (everything stale).
    pub fn read(path: &Path) -> LockFile {
        std::fs::read_to_string(path)
            .ok()
            .and_then(|s| toml::from_str(&s).ok())
            .unwrap_or_default()
    }

    /// The lock file's text (TOML behind a one-line comment).
    pub fn text(&self) -> Result<String> {
        let body = toml::to_string(self).map_err(|e| Error::internal(LOCK_NAME, crate::Cause::value(e)))?;
        Ok(format!(
            "# Written by `handsyn run`: what each stage last ran on. Do not edit.\n{body}"
        ))
    }

}

/// SHA-256 of a file's contents, hex; streamed.
pub fn hash_file(path: &Path) -> Result<String> {
    let mut f = crate::paths::open_regular(path)?;
    let mut h = Sha256::new();
    let mut buf = vec![0u8; 1 << 16];
    loop {
        let n = f
            .read(&mut buf)
            .map_err(|e| Error::io(path, "cannot read", e))?;
        if n == 0 {
            break;
        }
        h.update(&buf[..n]);
    }
    Ok(hex(&h.finalize()))
}

/// SHA-256 of a sequence of strings (length-prefixed, so boundaries count).
pub fn hash_strings<'a>(parts: impl IntoIterator<Item = &'a str>) -> String {
    let mut h = Sha256::new();
    for p in parts {
        h.update((p.len() as u64).to_le_bytes());
        h.update(p.as_bytes());
    }
    hex(&h.finalize())
}

fn hex(bytes: &[u8]) -> String {
    bytes.iter().map(|b| format!("{b:02x}")).collect()
}
