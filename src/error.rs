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

    /// A command-line flag's value is wrong (`flag` as typed, e.g. `--time`).
    #[error("{flag}: {message}")]
    Flag { flag: String, message: String },

    /// The reports folder cannot take this run: another run holds it, another dataset of the
    /// same name claimed it, or the run's outputs collide there (nothing was written).
    #[error("{}: {message}", path.display())]
    ReportsFolder { path: PathBuf, message: String },

    /// A sharded sweep's parts cannot be merged or a shard cannot run: missing, altered,
    /// duplicated or stale parts, or stages not prepared (`context`: the file or folder).
    #[error("{context}: {message}")]
    Shards { context: String, message: String },

    /// Slurm's client is missing or refused a command (`command` as run).
    #[error("{command}: {message}")]
    Slurm { command: String, message: String },

    /// A JSON record handsyn writes and reads (a shard's manifest, a Slurm submission) could
    /// not be written or does not parse (`what` says what the file should have been).
    #[error("{}: {what}{source}", path.display())]
    Json {
        path: PathBuf,
        what: &'static str,
        #[source]
        source: serde_json::Error,
    },

    /// A path handsyn was given to read is not a file it reads (a device, a pipe, a folder, a
    /// configuration file too large to be one).
    #[error("{}: {message}", path.display())]
    NotAFile { path: PathBuf, message: String },

    /// A grasp's matrices cannot be formed (shapes, non-finite entries, a singular compliance):
    /// the source is a `grasp::GraspMatricesError` (boxed: this file sits below `grasp`).
    #[error("grasp of object `{object}`: {source}")]
    Grasp {
        object: String,
        #[source]
        source: Box<dyn std::error::Error + Send + Sync>,
    },

    /// The synergy subsets asked for cannot be enumerated for this hand: the source is a
    /// `sweep::SubsetError`.
    #[error("stage sweep, subsets of hand `{hand}`: {source}")]
    Subsets {
        hand: String,
        #[source]
        source: Box<dyn std::error::Error + Send + Sync>,
    },

    /// Something handsyn itself should have ensured did not hold (a bug, not bad input).
    #[error("{context}: {message} (a bug in handsyn: please report it)")]
    Internal { context: String, message: String },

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

    pub fn flag(flag: impl Into<String>, message: impl Into<String>) -> Self {
        Error::Flag {
            flag: flag.into(),
            message: message.into(),
        }
    }

    pub(crate) fn reports_folder(path: &Path, message: impl Into<String>) -> Self {
        Error::ReportsFolder {
            path: path.to_path_buf(),
            message: message.into(),
        }
    }

    pub(crate) fn shards(context: impl Into<String>, message: impl Into<String>) -> Self {
        Error::Shards {
            context: context.into(),
            message: message.into(),
        }
    }

    pub(crate) fn slurm(command: impl Into<String>, message: impl Into<String>) -> Self {
        Error::Slurm {
            command: command.into(),
            message: message.into(),
        }
    }

    pub(crate) fn json(path: &Path, what: &'static str, source: serde_json::Error) -> Self {
        Error::Json {
            path: path.to_path_buf(),
            what,
            source,
        }
    }

    pub(crate) fn internal(context: impl Into<String>, message: impl Into<String>) -> Self {
        Error::Internal {
            context: context.into(),
            message: message.into(),
        }
    }
}
