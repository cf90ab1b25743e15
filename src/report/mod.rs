//! Writing reports: Parquet tables, plots and pages, written atomically (temporary file, then
//! rename), one at a time or staged and committed together.

mod parquet;
pub mod plots;

pub use parquet::{commit, discard, read_parquet, write_temp, write_text_atomic, Content, Output};
