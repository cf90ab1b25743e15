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

    /// A TOML file does not parse or does not match its schema (the toml crate's error says
    /// line and key).
    #[error("{}: {}", path.display(), source.to_string().trim_end())]
    Toml {
        path: PathBuf,
        #[source]
        source: toml::de::Error,
    },

    /// A configuration value is wrong: `field` is the TOML key path (e.g. `joint.IA.terms[0].column`).
    #[error("{}: field `{field}`: {cause}", path.display())]
    Config {
        path: PathBuf,
        field: String,
        #[source]
        cause: Cause,
    },

    /// A CSV recording is wrong at a line (1-based, header = line 1) and, where known, a column.
    #[error("{}:{line}{}: {cause}", path.display(), column.as_ref().map(|c| format!(": column `{c}`")).unwrap_or_default())]
    Csv {
        path: PathBuf,
        line: u64,
        column: Option<String>,
        #[source]
        cause: Cause,
    },

    /// A Parquet or MAT-file recording is wrong at a place (`row 12`, `sample 12`, `variable
    /// glove`) and, where known, a column.
    #[error("{}: {place}{}: {cause}", path.display(), column.as_ref().map(|c| format!(": column `{c}`")).unwrap_or_default())]
    Recording {
        path: PathBuf,
        place: String,
        column: Option<String>,
        #[source]
        cause: Cause,
    },

    /// The data as a whole cannot support the computation (too few postures, an object with no trials...).
    #[error("{context}: {cause}")]
    Data {
        context: String,
        #[source]
        cause: Cause,
    },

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
    #[error("{context}: {cause} (a bug in handsyn: please report it)")]
    Internal {
        context: String,
        #[source]
        cause: Cause,
    },

    /// Writing or reading a Parquet report failed, or a report read back is not as handsyn
    /// writes it (a column missing or of another kind, nulls, another hand's joints).
    #[error("{}: parquet: {cause}", path.display())]
    Parquet {
        path: PathBuf,
        #[source]
        cause: Cause,
    },
}

/// What was wrong beneath an error about a file: handsyn's own finding, or the error of the
/// crate that read the file, kept whole so that a caller can inspect it.
#[derive(Debug, thiserror::Error)]
pub enum Cause {
    /// handsyn's own finding, in words.
    #[error("{0}")]
    Finding(String),
    /// A value outside its quantity's range.
    #[error(transparent)]
    Range(#[from] crate::quantity::OutOfRange),
    /// A value refused by a check of a layer above this file (friction, stiffness).
    #[error(transparent)]
    Value(Box<dyn std::error::Error + Send + Sync>),
    /// The csv crate could not read a record.
    #[error(transparent)]
    Csv(#[from] csv::Error),
    /// The parquet crate could not write or read the file.
    #[error(transparent)]
    Parquet(#[from] parquet::errors::ParquetError),
    /// A column missing from a table read back, or holding another kind of values.
    #[error(transparent)]
    Column(#[from] ColumnError),
    /// What was wrong with one column of a table.
    #[error("column `{column}`: {cause}")]
    InColumn {
        column: String,
        #[source]
        cause: Box<Cause>,
    },
}

impl Cause {
    /// A value refused by a check that has its own error type.
    pub fn value(e: impl std::error::Error + Send + Sync + 'static) -> Self {
        Cause::Value(Box::new(e))
    }
}

impl Cause {
    /// This cause, found in column `column` of a table.
    pub fn in_column(self, column: &str) -> Self {
        Cause::InColumn {
            column: column.to_owned(),
            cause: Box::new(self),
        }
    }
}

impl From<String> for Cause {
    fn from(s: String) -> Self {
        Cause::Finding(s)
    }
}

impl From<&str> for Cause {
    fn from(s: &str) -> Self {
        Cause::Finding(s.to_owned())
    }
}

/// A column asked for that a report table does not have, or has with another kind of values.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
pub enum ColumnError {
    #[error("no column `{0}`")]
    Missing(String),
    #[error("column `{name}` holds {found} values, not {wanted}")]
    Kind {
        name: String,
        found: &'static str,
        wanted: &'static str,
    },
}

/// Result with the library's [`Error`].
pub type Result<T, E = Error> = std::result::Result<T, E>;

impl Error {
    /// Whether the error is a full disk (a write refused for want of space).
    pub fn is_disk_full(&self) -> bool {
        match self {
            Error::Io { source, .. } => source.kind() == std::io::ErrorKind::StorageFull,
            Error::Parquet { cause, .. } => {
                // the parquet crate wraps the io::Error of a failed write
                let io_full = match cause {
                    Cause::Parquet(parquet::errors::ParquetError::External(e)) => e
                        .downcast_ref::<std::io::Error>()
                        .is_some_and(|e| e.kind() == std::io::ErrorKind::StorageFull),
                    _ => false,
                };
                io_full || cause.to_string().contains("No space left on device")
            }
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

    /// A configuration value wrong at `field`, for `cause` (a finding in words or a check's error).
    pub fn config(path: &Path, field: impl Into<String>, cause: impl Into<Cause>) -> Self {
        Error::Config {
            path: path.to_path_buf(),
            field: field.into(),
            cause: cause.into(),
        }
    }

    pub(crate) fn csv(
        path: &Path,
        line: u64,
        column: Option<&str>,
        cause: impl Into<Cause>,
    ) -> Self {
        Error::Csv {
            path: path.to_path_buf(),
            line,
            column: column.map(str::to_owned),
            cause: cause.into(),
        }
    }

    pub(crate) fn recording(
        path: &Path,
        place: impl Into<String>,
        column: Option<&str>,
        cause: impl Into<Cause>,
    ) -> Self {
        Error::Recording {
            path: path.to_path_buf(),
            place: place.into(),
            column: column.map(str::to_owned),
            cause: cause.into(),
        }
    }

    pub(crate) fn parquet(path: &Path, cause: impl Into<Cause>) -> Self {
        Error::Parquet {
            path: path.to_path_buf(),
            cause: cause.into(),
        }
    }

    pub fn data(context: impl Into<String>, cause: impl Into<Cause>) -> Self {
        Error::Data {
            context: context.into(),
            cause: cause.into(),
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

    pub(crate) fn internal(context: impl Into<String>, cause: impl Into<Cause>) -> Self {
        Error::Internal {
            context: context.into(),
            cause: cause.into(),
        }
    }
}
