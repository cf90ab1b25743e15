//! Writing reports: Parquet tables, written atomically (temporary file, then rename).

mod parquet;

pub use parquet::{read_parquet, write_all, write_text_atomic, Output};
