//! CSV files as ingest, the data check and the calibration read them: fields trimmed, lines
//! bounded, lines counted right in CR LF files, numbers checked where they are parsed.

use std::path::Path;

use crate::error::{Error, Result};
use crate::paths::{open_regular, LineBounded};

/// Longest line a recording may have (a glove row is well under a kilobyte).
const MAX_LINE_BYTES: usize = 1 << 20;

/// A CSV reader (fields trimmed, lines bounded), the file's length in bytes, and what to add
/// to the csv crate's line of a record after the header (see [`crlf_offset`]).
pub(super) fn csv_reader(
    path: &Path,
) -> Result<(csv::Reader<LineBounded<std::io::BufReader<std::fs::File>>>, u64, u64)> {
    use std::io::BufRead;
    let file = open_regular(path)?;
    let len = file.metadata().map(|m| m.len()).unwrap_or(0);
    let mut buffered = std::io::BufReader::with_capacity(1 << 16, file);
    let head = buffered.fill_buf().map_err(|e| Error::io(path, "cannot read", e))?;
    let offset = crlf_offset(head);
    let rdr = csv::ReaderBuilder::new()
        .trim(csv::Trim::All)
        .from_reader(LineBounded::new(buffered, MAX_LINE_BYTES));
    Ok((rdr, len, offset))
}

/// 1 when the file's lines end in CR LF, else 0: the csv crate ends a record at the CR and
/// counts the LF's line only when it reads the next record, so from the second record on
/// (the first after the header) its line is one short in such a file (Windows exports, the
/// West & Hogan recordings).
pub(super) fn crlf_offset(head: &[u8]) -> u64 {
    match head.iter().position(|&b| b == b'\n') {
        Some(i) if i > 0 && head[i - 1] == b'\r' => 1,
        _ => 0,
    }
}

pub(super) fn parse_number(path: &Path, line: u64, column: &str, field: &[u8]) -> Result<f64> {
    let text = std::str::from_utf8(field)
        .map_err(|_| Error::csv(path, line, Some(column), "not valid UTF-8"))?;
    if text.is_empty() {
        return Err(Error::csv(
            path,
            line,
            Some(column),
            "empty value where a number is expected",
        ));
    }
    match text.parse::<f64>() {
        Ok(v) if v.is_finite() => Ok(v),
        Ok(_) => Err(Error::csv(
            path,
            line,
            Some(column),
            format!("`{text}` is not a finite number"),
        )),
        Err(_) => Err(Error::csv(
            path,
            line,
            Some(column),
            format!("`{text}` is not a number"),
        )),
    }
}

/// The csv crate's error at its line (`offset`: [`crlf_offset`] for a record after the
/// header, 0 for the header itself).
pub(super) fn csv_error(path: &Path, e: csv::Error, offset: u64) -> Error {
    let line = e.position().map(|p| p.line() + offset).unwrap_or(0);
    match e.kind() {
        csv::ErrorKind::UnequalLengths {
            expected_len, len, ..
        } => {
            let message = format!("row has {len} fields, the header has {expected_len}");
            Error::csv(path, line, None, message)
        }
        _ => Error::csv(path, line, None, e),
    }
}

