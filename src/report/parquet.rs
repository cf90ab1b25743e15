//! Report files written atomically: each output staged in a temporary file beside its place
//! (Parquet, zstd, for tables; bytes for plots and the page), renamed into place only when a
//! whole run has succeeded; Parquet read back for the stages downstream.

use std::fs::File;
use std::io::Write;
use std::path::{Path, PathBuf};

use polars::prelude::*;

use crate::error::{Error, Result};

/// What a report file holds.
#[derive(Debug, Clone)]
pub enum Content {
    /// A table, written as Parquet (zstd).
    Table(DataFrame),
    /// Bytes as they are (a plot, a page).
    File(Vec<u8>),
}

/// A report bound for a file.
#[derive(Debug, Clone)]
pub struct Output {
    pub path: PathBuf,
    pub content: Content,
}

impl Output {
    pub fn table(path: PathBuf, frame: DataFrame) -> Output {
        Output {
            path,
            content: Content::Table(frame),
        }
    }
    pub fn file(path: PathBuf, bytes: Vec<u8>) -> Output {
        Output {
            path,
            content: Content::File(bytes),
        }
    }
}

fn temp_path(path: &Path) -> PathBuf {
    let name = path
        .file_name()
        .map(|n| n.to_string_lossy().into_owned())
        .unwrap_or_default();
    path.with_file_name(format!(".{name}.tmp-{}", std::process::id()))
}

/// Writes `out` to a temporary file beside its destination and returns that file's path;
/// [`commit`] renames it into place, [`discard`] removes it.
pub fn write_temp(out: &mut Output) -> Result<PathBuf> {
    let dir = out.path.parent().unwrap_or(Path::new("."));
    std::fs::create_dir_all(dir).map_err(|e| Error::io(dir, "cannot create folder", e))?;
    let tmp = temp_path(&out.path);
    let result = (|| {
        let mut file = File::create(&tmp).map_err(|e| Error::io(&tmp, "cannot create", e))?;
        match &mut out.content {
            Content::Table(frame) => {
                ParquetWriter::new(&mut file)
                    .with_compression(ParquetCompression::Zstd(None))
                    .finish(frame)
                    .map_err(|e| Error::Parquet {
                        path: out.path.clone(),
                        message: e.to_string(),
                    })?;
            }
            Content::File(bytes) => file
                .write_all(bytes)
                .map_err(|e| Error::io(&tmp, "cannot write", e))?,
        }
        file.flush()
            .map_err(|e| Error::io(&tmp, "cannot write", e))?;
        file.sync_all()
            .map_err(|e| Error::io(&tmp, "cannot sync", e))?;
        Ok(())
    })();
    match result {
        Ok(()) => Ok(tmp),
        Err(e) => {
            let _ = std::fs::remove_file(&tmp);
            Err(e)
        }
    }
}

/// Renames each `(temporary, destination)` into place.
pub fn commit(staged: &[(PathBuf, PathBuf)]) -> Result<()> {
    for (tmp, dest) in staged {
        std::fs::rename(tmp, dest).map_err(|e| Error::io(dest, "cannot rename into place", e))?;
    }
    Ok(())
}

/// Removes temporary files.
pub fn discard(staged: &[(PathBuf, PathBuf)]) {
    for (tmp, _) in staged {
        let _ = std::fs::remove_file(tmp);
    }
}

/// Reads a Parquet report back.
pub fn read_parquet(path: &Path) -> Result<DataFrame> {
    let file = File::open(path).map_err(|e| Error::io(path, "cannot open", e))?;
    ParquetReader::new(file)
        .finish()
        .map_err(|e| Error::Parquet {
            path: path.to_path_buf(),
            message: e.to_string(),
        })
}

/// Writes a text file atomically (temporary file beside it, then rename).
pub fn write_text_atomic(path: &Path, text: &str) -> Result<()> {
    let tmp = temp_path(path);
    let result = std::fs::write(&tmp, text)
        .map_err(|e| Error::io(&tmp, "cannot write", e))
        .and_then(|()| {
            std::fs::rename(&tmp, path).map_err(|e| Error::io(path, "cannot rename into place", e))
        });
    if result.is_err() {
        let _ = std::fs::remove_file(&tmp);
    }
    result
}
