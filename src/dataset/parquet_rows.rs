//! A Parquet recording: the long form of a CSV recording (key columns and one column per
//! sensor) in a flat Parquet file, read a batch of rows at a time (whatever the size of the
//! writer's row groups: pyarrow's are a million rows). Numbers may be stored as doubles,
//! floats or integers; key columns as strings or integers. A null is an empty field.

use std::borrow::Cow;
use std::fs::File;
use std::path::{Path, PathBuf};

use ::parquet::basic::{LogicalType, Type as Physical};
use ::parquet::column::reader::{ColumnReader, ColumnReaderImpl};
use ::parquet::data_type::{ByteArray, DataType};
use ::parquet::file::reader::{FileReader, SerializedFileReader};

use super::recording::FileLayout;
use crate::error::{Error, Result};

/// One row group's values of a column.
enum Chunk {
    Text(Vec<Option<ByteArray>>),
    Float(Vec<Option<f64>>),
    Int(Vec<Option<i64>>),
    Unsigned(Vec<Option<u64>>),
    /// A type handsyn does not read (booleans, INT96 timestamps, fixed-length bytes): an
    /// error where a number is needed, nothing as text.
    Other(Physical),
}

/// Rows of a Parquet recording read at a time.
const BATCH: usize = 1 << 16;

/// A column of the current row group, read a batch at a time.
struct ColumnCursor {
    reader: ColumnReader,
    optional: bool,
    unsigned: bool,
    physical: Physical,
}

/// A Parquet recording open at a row.
pub(super) struct ParquetRows {
    path: PathBuf,
    reader: SerializedFileReader<File>,
    names: Vec<String>,
    file_len: u64,
    /// The next row group to open, the current one's columns and its rows not yet read.
    next_group: usize,
    columns: Vec<ColumnCursor>,
    group_left: usize,
    /// The current batch of every column, the row within it, its rows, and the rows of the
    /// batches before it.
    chunks: Vec<Chunk>,
    row: usize,
    batch_rows: usize,
    rows_before: u64,
    started: bool,
}

impl ParquetRows {
    /// Opens the file and reads its schema: flat columns only.
    pub(super) fn open(path: &Path) -> Result<ParquetRows> {
        let file = crate::paths::open_regular(path)?;
        let file_len = file.metadata().map(|m| m.len()).unwrap_or(0);
        let reader = SerializedFileReader::new(file).map_err(|e| Error::recording(path, "not a Parquet file, or a damaged one", None, e))?;
        let schema = reader.metadata().file_metadata().schema_descr_ptr();
        let mut names = Vec::with_capacity(schema.num_columns());
        for j in 0..schema.num_columns() {
            let desc = schema.column(j);
            if desc.max_rep_level() > 0 || desc.path().parts().len() > 1 {
                return Err(Error::recording(path, "schema", Some(&desc.path().string()), "a nested or repeated column: a recording has flat columns only"));
            }
            names.push(desc.name().to_owned());
        }
        Ok(ParquetRows {
            path: path.to_path_buf(),
            reader,
            names,
            file_len,
            next_group: 0,
            columns: Vec::new(),
            group_left: 0,
            chunks: Vec::new(),
            row: 0,
            batch_rows: 0,
            rows_before: 0,
            started: false,
        })
    }

    pub(super) fn names(&self) -> &[String] {
        &self.names
    }

    pub(super) fn file_len(&self) -> u64 {
        self.file_len
    }

    pub(super) fn advance(&mut self) -> Result<bool> {
        if self.started {
            self.row += 1;
        }
        self.started = true;
        while self.row >= self.batch_rows {
            if self.group_left == 0 {
                if self.next_group >= self.reader.num_row_groups() {
                    return Ok(false);
                }
                self.open_group()?;
                continue;
            }
            self.rows_before += self.batch_rows as u64;
            self.read_batch()?;
            self.row = 0;
        }
        Ok(true)
    }

    /// Opens the next row group: a reader per column.
    fn open_group(&mut self) -> Result<()> {
        let g = self.next_group;
        self.next_group += 1;
        let bad = |column: Option<&str>, e: crate::error::Cause| Error::recording(&self.path, format!("row group {g}"), column, e);
        let rg = self.reader.get_row_group(g).map_err(|e| bad(None, e.into()))?;
        let rows = usize::try_from(rg.metadata().num_rows()).map_err(|_| bad(None, "a negative row count".into()))?;
        let mut columns = Vec::with_capacity(self.names.len());
        for (j, name) in self.names.iter().enumerate() {
            let desc = rg.metadata().column(j).column_descr();
            columns.push(ColumnCursor {
                reader: rg.get_column_reader(j).map_err(|e| bad(Some(name), e.into()))?,
                optional: desc.max_def_level() > 0,
                unsigned: matches!(desc.logical_type_ref(), Some(LogicalType::Integer { is_signed: false, .. })),
                physical: desc.physical_type(),
            });
        }
        self.columns = columns;
        self.group_left = rows;
        Ok(())
    }

    /// Reads the next batch of the current row group, every column.
    fn read_batch(&mut self) -> Result<()> {
        let rows = BATCH.min(self.group_left);
        let g = self.next_group - 1;
        let mut chunks = Vec::with_capacity(self.names.len());
        for (c, name) in self.columns.iter_mut().zip(&self.names) {
            let bad = |e: crate::error::Cause| Error::recording(&self.path, format!("row group {g}"), Some(name), e);
            let (optional, unsigned) = (c.optional, c.unsigned);
            let chunk = match &mut c.reader {
                ColumnReader::ByteArrayColumnReader(r) => values(r, rows, optional, |b| b).map(Chunk::Text),
                ColumnReader::DoubleColumnReader(r) => values(r, rows, optional, |x| x).map(Chunk::Float),
                ColumnReader::FloatColumnReader(r) => values(r, rows, optional, f64::from).map(Chunk::Float),
                ColumnReader::Int32ColumnReader(r) if unsigned => values(r, rows, optional, |x| u64::from(x as u32)).map(Chunk::Unsigned),
                ColumnReader::Int32ColumnReader(r) => values(r, rows, optional, i64::from).map(Chunk::Int),
                ColumnReader::Int64ColumnReader(r) if unsigned => values(r, rows, optional, |x| x as u64).map(Chunk::Unsigned),
                ColumnReader::Int64ColumnReader(r) => values(r, rows, optional, |x| x).map(Chunk::Int),
                _ => Ok(Chunk::Other(c.physical)),
            }
            .map_err(bad)?;
            let n = match &chunk {
                Chunk::Text(v) => v.len(),
                Chunk::Float(v) => v.len(),
                Chunk::Int(v) => v.len(),
                Chunk::Unsigned(v) => v.len(),
                Chunk::Other(_) => rows,
            };
            if n != rows {
                return Err(bad(format!("{n} values in a batch of {rows} rows").into()));
            }
            chunks.push(chunk);
        }
        self.chunks = chunks;
        self.batch_rows = rows;
        self.group_left -= rows;
        Ok(())
    }

    /// The row, 1-based over the file.
    pub(super) fn line(&self) -> u64 {
        self.rows_before + self.row as u64 + 1
    }

    pub(super) fn bytes_read(&self) -> u64 {
        let total = self.reader.metadata().file_metadata().num_rows().max(1) as f64;
        (self.file_len as f64 * (self.line() as f64 / total).min(1.0)) as u64
    }

    pub(super) fn text(&self, col: usize) -> Cow<'_, [u8]> {
        let r = self.row;
        match &self.chunks[col] {
            Chunk::Text(v) => v[r].as_ref().map(|b| Cow::Borrowed(b.data())).unwrap_or(Cow::Borrowed(b"")),
            Chunk::Float(v) => v[r].map(|x| Cow::Owned(x.to_string().into_bytes())).unwrap_or(Cow::Borrowed(b"")),
            Chunk::Int(v) => v[r].map(|x| Cow::Owned(x.to_string().into_bytes())).unwrap_or(Cow::Borrowed(b"")),
            Chunk::Unsigned(v) => v[r].map(|x| Cow::Owned(x.to_string().into_bytes())).unwrap_or(Cow::Borrowed(b"")),
            Chunk::Other(_) => Cow::Borrowed(b""),
        }
    }

    pub(super) fn number(&self, path: &Path, layout: &FileLayout, col: usize) -> Result<f64> {
        let (line, name) = (self.line(), layout.names[col].as_str());
        let r = self.row;
        let value = match &self.chunks[col] {
            Chunk::Text(v) => {
                let field = v[r].as_ref().map(|b| b.data()).unwrap_or(b"");
                return super::csv_file::parse_number(path, line, name, field).map_err(|_| {
                    layout.error(path, line, Some(name), format!("`{}` is not a number (a text column)", String::from_utf8_lossy(field)))
                });
            }
            Chunk::Float(v) => v[r],
            Chunk::Int(v) => v[r].map(|x| x as f64),
            Chunk::Unsigned(v) => v[r].map(|x| x as f64),
            Chunk::Other(t) => return Err(layout.error(path, line, Some(name), format!("a column of {t} values, which handsyn does not read as numbers"))),
        };
        match value {
            None => Err(layout.error(path, line, Some(name), "null where a number is expected")),
            Some(x) if !x.is_finite() => Err(layout.error(path, line, Some(name), format!("`{x}` is not a finite number"))),
            Some(x) => Ok(x),
        }
    }

    pub(super) fn try_number(&self, col: usize) -> Option<f64> {
        let r = self.row;
        match &self.chunks[col] {
            Chunk::Text(v) => v[r].as_ref().and_then(|b| std::str::from_utf8(b.data()).ok()?.parse().ok()),
            Chunk::Float(v) => v[r],
            Chunk::Int(v) => v[r].map(|x| x as f64),
            Chunk::Unsigned(v) => v[r].map(|x| x as f64),
            Chunk::Other(_) => None,
        }
    }
}

/// The next `rows` records of a column, at their rows (None at nulls), through `f`.
fn values<T: DataType, U>(r: &mut ColumnReaderImpl<T>, rows: usize, optional: bool, f: impl Fn(T::T) -> U) -> std::result::Result<Vec<Option<U>>, crate::error::Cause> {
    let (vals, defs) = crate::parquet_column::read_records(r, rows, optional)?;
    Ok(crate::parquet_column::spread(vals, defs.as_deref(), f))
}
