//! Writing reports: tables (`table.rs`, in memory) as Parquet, plots and pages, written
//! atomically (temporary file, then rename), one at a time or staged and committed together
//! (`files.rs`); Parquet tables read back.

mod files;
mod glyphs;
pub mod plots;
pub mod table;

pub use files::{
    commit, discard, read_parquet, read_parquet_batches, read_parquet_columns, write_temp,
    write_text_atomic, Content, Output, StagedFile, TableStream, BATCH_ROWS, ROW_GROUP_ROWS,
};
pub use table::{Cells, Column, ColumnError, Kind, StrCells, Strings, Table, Values};
