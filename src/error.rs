//! Typed errors of the library. The CLI reports them; the library never prints.
//!
//! Every error that comes from an input file names the file and, where it has them, the
//! line and the field (CSV column or TOML key) and says what was wrong.

use std::path::{Path, PathBuf};

/// Anything that can go wrong in handsyn.
#[derive(Debug, thiserror::Error)]
pub enum Error {
    /// A file could not be read, written or renamed.
    #[error("{path}: {action}: {source}")]
    Io {
        path: PathBuf,
        action: &'static str,
        #[source]
        source: std::io::Error,
    },

    /// A TOML file does not parse or does not match its schema (the message has line and key).
    #[error("{path}: {message}")]
    Toml { path: PathBuf, message: String },

    /// A configuration value is wrong: `field` is the TOML key path (e.g. `joint.IA.terms[0].column`).
    #[error("{path}: field `{field}`: {message}")]
    Config {
        path: PathBuf,
        field: String,
        message: String,
    },

    /// A CSV recording is wrong at a line (1-based, header = line 1) and, where known, a column.
    #[error("{path}:{line}{}: {message}", column.as_ref().map(|c| format!(": column `{c}`")).unwrap_or_default())]
    Csv {
        path: PathBuf,
        line: u64,
        column: Option<String>,
        message: String,
    },

    /// The data as a whole cannot support the computation (too few postures, an object with no trials...).
    #[error("{context}: {message}")]
    Data { context: String, message: String },

    /// Writing or reading a Parquet report failed.
    #[error("{path}: parquet: {message}")]
    Parquet { path: PathBuf, message: String },
}

/// Result with the library's [`Error`].
pub type Result<T, E = Error> = std::result::Result<T, E>;

impl Error {
    /// Whether the error is a full disk (a write refused for want of space).
    pub fn is_disk_full(&self) -> bool {
        match self {
            Error::Io { source, .. } => source.kind() == std::io::ErrorKind::StorageFull,
            Error::Parquet { message, .. } => message.contains("No space left on device"),
            _ => false,
        }
    }

    pub(crate) fn io(path: &Path, action: &'static str, source: std::io::Error) -> Self {
        Error::Io {
            path: path.to_path_buf(),
            action,
            source,
        }
    }

    pub(crate) fn config(
        path: &Path,
        field: impl Into<String>,
        message: impl Into<String>,
    ) -> Self {
        Error::Config {
            path: path.to_path_buf(),
            field: field.into(),
            message: message.into(),
        }
    }

    pub(crate) fn csv(
        path: &Path,
        line: u64,
        column: Option<&str>,
        message: impl Into<String>,
    ) -> Self {
        Error::Csv {
            path: path.to_path_buf(),
            line,
            column: column.map(str::to_owned),
            message: message.into(),
        }
    }

    pub fn data(context: impl Into<String>, message: impl Into<String>) -> Self {
        Error::Data {
            context: context.into(),
            message: message.into(),
        }
    }
}
