//! Writing reports: Parquet tables, written atomically (temporary file, then rename), one at a
//! time or staged and committed together.

mod parquet;

pub use parquet::{commit, discard, read_parquet, write_temp, write_text_atomic, Output};
