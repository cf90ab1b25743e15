//! A recording's rows whatever its format: its column names, then one row at a time, each
//! field read as text (the key columns) or as a number (sensors, time). Ingest and the data
//! check read every format through this, so the rules past the file format are one.
//!
//! - CSV: the header names the columns; a row is a line.
//! - Parquet: the schema names the columns (the same long form as CSV); read 65,536 rows at a
//!   time.
//! - MAT-file: the samples' columns are the profile's `sensors`, beside the key columns the
//!   `[mat]` layout derives (object, trial, time, subject); a row is a sample not skipped.

use std::borrow::Cow;
use std::path::Path;

use super::config::{Dataset, RecordingFormat};
use super::mat_rows::MatRows;
use super::parquet_rows::ParquetRows;
use super::csv_file::{csv_error, csv_reader, parse_number};
use super::recording::FileLayout;
use crate::error::Result;
use crate::paths::LineBounded;

type CsvReader = csv::Reader<LineBounded<std::io::BufReader<std::fs::File>>>;

/// One open recording.
pub(super) enum Rows {
    /// `offset`: added to the csv crate's line of a record ([`super::csv_file::crlf_offset`]).
    Csv { rdr: CsvReader, record: csv::ByteRecord, offset: u64 },
    Parquet(ParquetRows),
    Mat(MatRows),
}

/// Opens recording `file_idx` of `dataset` in its format and lays out its columns.
pub(super) fn open(dataset: &Dataset, file_idx: usize, joint_names: &[String]) -> Result<(Rows, FileLayout, u64)> {
    let path = &dataset.recordings[file_idx];
    let format = dataset.formats[file_idx];
    let (rows, names, len) = match format {
        RecordingFormat::Csv => {
            let (mut rdr, len, offset) = csv_reader(path)?;
            let header = rdr.byte_headers().map_err(|e| csv_error(path, e, 0))?;
            let names = header.iter().map(|h| String::from_utf8_lossy(h).into_owned()).collect();
            (Rows::Csv { rdr, record: csv::ByteRecord::new(), offset }, names, len)
        }
        RecordingFormat::Parquet => {
            let rows = ParquetRows::open(path)?;
            let (names, len) = (rows.names().to_vec(), rows.file_len());
            (Rows::Parquet(rows), names, len)
        }
        RecordingFormat::Mat => {
            let rows = MatRows::open(dataset, path)?;
            let (names, len) = (rows.names().to_vec(), rows.file_len());
            (Rows::Mat(rows), names, len)
        }
    };
    let layout = FileLayout::new(dataset, path, names, format, joint_names)?;
    Ok((rows, layout, len))
}

impl Rows {
    /// Moves to the next row; false at the end of the file.
    #[inline]
    pub(super) fn advance(&mut self, path: &Path) -> Result<bool> {
        match self {
            Rows::Csv { rdr, record, offset } => rdr.read_byte_record(record).map_err(|e| csv_error(path, e, *offset)),
            Rows::Parquet(p) => p.advance(),
            Rows::Mat(m) => m.advance(),
        }
    }

    /// The row's place: its CSV line (header = 1), Parquet row or MAT-file sample (1-based).
    #[inline]
    pub(super) fn line(&self) -> u64 {
        match self {
            Rows::Csv { record, offset, .. } => record.position().map(|p| p.line() + offset).unwrap_or(0),
            Rows::Parquet(p) => p.line(),
            Rows::Mat(m) => m.line(),
        }
    }

    /// Bytes of the file read so far (for progress).
    pub(super) fn bytes_read(&self) -> u64 {
        match self {
            Rows::Csv { record, .. } => record.position().map(|p| p.byte()).unwrap_or(0),
            Rows::Parquet(p) => p.bytes_read(),
            Rows::Mat(m) => m.bytes_read(),
        }
    }

    /// Field `col` as text (a key column's value; "" where it has none).
    #[inline]
    pub(super) fn text(&self, col: usize) -> Cow<'_, [u8]> {
        match self {
            Rows::Csv { record, .. } => Cow::Borrowed(&record[col]),
            Rows::Parquet(p) => p.text(col),
            Rows::Mat(m) => m.text(col),
        }
    }

    /// Field `col` as a finite number; an error naming the file, row and column otherwise.
    #[inline]
    pub(super) fn number(&self, path: &Path, layout: &FileLayout, col: usize) -> Result<f64> {
        match self {
            Rows::Csv { record, .. } => parse_number(path, self.line(), &layout.names[col], &record[col]),
            Rows::Parquet(p) => p.number(path, layout, col),
            Rows::Mat(m) => m.number(path, layout, col),
        }
    }

    /// Field `col` as a finite number, or None (the data check's count of values that are not).
    #[inline]
    pub(super) fn try_number(&self, col: usize) -> Option<f64> {
        match self {
            Rows::Csv { record, .. } => std::str::from_utf8(&record[col]).ok().and_then(|s| s.parse::<f64>().ok()),
            Rows::Parquet(p) => p.try_number(col),
            Rows::Mat(m) => m.try_number(col),
        }
        .filter(|v| v.is_finite())
    }
}
