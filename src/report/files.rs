//! Report files written atomically: each output staged in a temporary file beside its place
//! (Parquet, Snappy-compressed, for tables; bytes for plots and the page), renamed into place
//! only when a whole run has succeeded; Parquet read back for the stages downstream.

use std::fs::File;
use std::io::Write;
use std::path::{Path, PathBuf};
use std::sync::Arc;

use ::parquet::basic::{Compression, LogicalType, Repetition, Type as Physical};
use ::parquet::column::reader::ColumnReader;
use ::parquet::data_type::{BoolType, ByteArray, ByteArrayType, DoubleType, Int32Type, Int64Type};
use ::parquet::file::properties::WriterProperties;
use ::parquet::file::reader::{FileReader, SerializedFileReader};
use ::parquet::file::writer::SerializedFileWriter;
use ::parquet::schema::types::{ColumnDescriptor, Type};

use super::table::{Column, Table, Values};
use crate::error::{Error, Result};

/// What a report file holds.
#[derive(Debug)]
pub enum Content {
    /// A table, written as Parquet (Snappy).
    Table(Table),
    /// Bytes as they are (a plot, a page).
    File(Vec<u8>),
    /// A table already written, row group by row group, to its temporary file
    /// ([`TableStream`]).
    Staged(StagedFile),
}

/// A temporary file written beside its destination, removed when dropped unless taken by
/// [`write_temp`] (which hands it on to [`commit`] or [`discard`]).
#[derive(Debug)]
pub struct StagedFile {
    tmp: Option<PathBuf>,
}

impl Drop for StagedFile {
    fn drop(&mut self) {
        if let Some(t) = self.tmp.take() {
            let _ = std::fs::remove_file(t);
        }
    }
}

/// Rows of a Parquet row group as handsyn writes tables: the last group of a table may be
/// shorter. 2¹⁹: the sweep holds one group of `subsets.parquet` before writing it, and at 2²⁰
/// that put the default run's peak at 276–301 MB (204 MB at 2¹⁹), for a file 4 % larger.
pub const ROW_GROUP_ROWS: usize = 1 << 19;

/// A Parquet table written a row group at a time to the temporary file of `path`, with the
/// bytes [`write_temp`] gives the whole table: each [`TableStream::write_group`] is one row
/// group, so a caller that cuts its rows at [`ROW_GROUP_ROWS`] writes the same file while
/// holding one group, not the table. The schema is the first group's. Dropped before
/// [`TableStream::finish`], the temporary file is removed.
pub struct TableStream {
    path: PathBuf,
    // (dropped before `file`, which removes the temporary file)
    writer: Option<SerializedFileWriter<File>>,
    file: StagedFile,
}

impl TableStream {
    pub fn create(path: PathBuf) -> Result<TableStream> {
        let dir = path.parent().unwrap_or(Path::new(".")).to_path_buf();
        std::fs::create_dir_all(&dir).map_err(|e| Error::io(&dir, "cannot create folder", e))?;
        let tmp = temp_path(&path);
        // the file is created when the first group brings the schema
        Ok(TableStream { path, writer: None, file: StagedFile { tmp: Some(tmp) } })
    }

    /// Writes rows `range` of `table` as one row group.
    pub fn write_group(&mut self, table: &Table, range: std::ops::Range<usize>) -> Result<()> {
        let path = self.path.clone();
        let bad = |e: ::parquet::errors::ParquetError| Error::parquet(&path, e);
        if self.writer.is_none() {
            let tmp = self.file.tmp.clone().unwrap_or_default();
            let file = File::create(&tmp).map_err(|e| Error::io(&tmp, "cannot create", e))?;
            self.writer = Some(new_writer(file, table).map_err(bad)?);
        }
        let Some(writer) = self.writer.as_mut() else { return Ok(()) };
        write_group(writer, table, range).map_err(bad)
    }

    /// Closes the file (writing `empty`, a table of the schema without rows, as the one group
    /// when no group was written) and stages it as the output for `path`.
    pub fn finish(mut self, empty: impl FnOnce() -> Table) -> Result<Output> {
        if self.writer.is_none() {
            let t = empty();
            self.write_group(&t, 0..t.height())?;
        }
        let path = self.path.clone();
        let tmp = self.file.tmp.clone().unwrap_or_default();
        if let Some(w) = self.writer.take() {
            let mut file = w.into_inner().map_err(|e| Error::parquet(&path, e))?;
            file.flush().map_err(|e| Error::io(&tmp, "cannot write", e))?;
            file.sync_all().map_err(|e| Error::io(&tmp, "cannot sync", e))?;
        }
        let staged = StagedFile { tmp: self.file.tmp.take() };
        Ok(Output { path, content: Content::Staged(staged) })
    }
}

/// A report bound for a file.
#[derive(Debug)]
pub struct Output {
    pub path: PathBuf,
    pub content: Content,
}

impl Output {
    pub fn table(path: PathBuf, frame: Table) -> Output {
        Output {
            path,
            content: Content::Table(frame),
        }
    }
    pub fn file(path: PathBuf, bytes: Vec<u8>) -> Output {
        Output {
            path,
            content: Content::File(bytes),
        }
    }
}

fn temp_path(path: &Path) -> PathBuf {
    let name = path
        .file_name()
        .map(|n| n.to_string_lossy().into_owned())
        .unwrap_or_default();
    path.with_file_name(format!(".{name}.tmp-{}", std::process::id()))
}

/// Writes `out` to a temporary file beside its destination and returns that file's path;
/// [`commit`] renames it into place, [`discard`] removes it.
pub fn write_temp(out: &mut Output) -> Result<PathBuf> {
    if let Content::Staged(staged) = &mut out.content {
        return staged.tmp.take().ok_or_else(|| Error::internal("reports", format!("{}: staged twice", out.path.display())));
    }
    let dir = out.path.parent().unwrap_or(Path::new("."));
    std::fs::create_dir_all(dir).map_err(|e| Error::io(dir, "cannot create folder", e))?;
    let tmp = temp_path(&out.path);
    let result = (|| {
        let mut file = File::create(&tmp).map_err(|e| Error::io(&tmp, "cannot create", e))?;
        match &mut out.content {
            Content::Table(table) => {
                write_parquet(&mut file, table).map_err(|e| Error::parquet(&out.path, e))?;
            }
            Content::File(bytes) => file
                .write_all(bytes)
                .map_err(|e| Error::io(&tmp, "cannot write", e))?,
            Content::Staged(_) => unreachable!("returned above"),
        }
        file.flush()
            .map_err(|e| Error::io(&tmp, "cannot write", e))?;
        file.sync_all()
            .map_err(|e| Error::io(&tmp, "cannot sync", e))?;
        Ok(())
    })();
    match result {
        Ok(()) => Ok(tmp),
        Err(e) => {
            let _ = std::fs::remove_file(&tmp);
            Err(e)
        }
    }
}

/// Renames each `(temporary, destination)` into place.
pub fn commit(staged: &[(PathBuf, PathBuf)]) -> Result<()> {
    for (tmp, dest) in staged {
        std::fs::rename(tmp, dest).map_err(|e| Error::io(dest, "cannot rename into place", e))?;
    }
    Ok(())
}

/// Removes temporary files.
pub fn discard(staged: &[(PathBuf, PathBuf)]) {
    for (tmp, _) in staged {
        let _ = std::fs::remove_file(tmp);
    }
}

/// Reads a Parquet report back, every column.
pub fn read_parquet(path: &Path) -> Result<Table> {
    read_parquet_columns(path, None)
}

/// Reads a Parquet report back: only the columns named in `only` (in the file's order), or
/// every column. A column of a kind [`Table`] does not hold is an error naming it.
pub fn read_parquet_columns(path: &Path, only: Option<&[&str]>) -> Result<Table> {
    let bad = |cause: crate::Cause| Error::parquet(path, cause);
    let file = File::open(path).map_err(|e| Error::io(path, "cannot open", e))?;
    let reader = SerializedFileReader::new(file).map_err(|e| bad(e.into()))?;
    let meta = reader.metadata();
    let schema = meta.file_metadata().schema_descr();
    let height = usize::try_from(meta.file_metadata().num_rows())
        .map_err(|_| bad("a negative row count".into()))?;
    let mut columns = Vec::new();
    for j in 0..schema.num_columns() {
        let desc = schema.column(j);
        if only.is_some_and(|o| !o.contains(&desc.name())) {
            continue;
        }
        let mut values = empty_values(&desc).map_err(|m| bad(m.in_column(desc.name())))?;
        for g in 0..reader.num_row_groups() {
            let rg = reader.get_row_group(g).map_err(|e| bad(e.into()))?;
            let rows = usize::try_from(rg.metadata().num_rows()).unwrap_or(0);
            let mut col = rg.get_column_reader(j).map_err(|e| bad(e.into()))?;
            read_chunk(&mut col, rows, &mut values)
                .map_err(|m| bad(m.in_column(desc.name())))?;
        }
        if values.len() != height {
            return Err(bad(format!(
                "column `{}` has {} rows, the file {height}",
                desc.name(),
                values.len()
            )
            .into()));
        }
        columns.push(Column::new(desc.name(), values));
    }
    if let Some(o) = only {
        if let Some(m) = o.iter().find(|n| !columns.iter().any(|c| c.name() == **n)) {
            return Err(bad(format!("no column `{m}`").into()));
        }
    }
    Ok(Table::new(height, columns))
}

/// Rows of a batch [`read_parquet_batches`] hands over.
pub const BATCH_ROWS: usize = 1 << 16;

/// Reads a Parquet report [`BATCH_ROWS`] rows at a time (fewer at the end of a row group), the
/// columns named in `only` (in the file's order), handing each batch to `each` as a table of
/// its rows: memory holds one batch, not the file nor a row group. A column missing or of a
/// kind [`Table`] does not hold is an error naming it.
pub fn read_parquet_batches(path: &Path, only: &[&str], mut each: impl FnMut(Table) -> Result<()>) -> Result<()> {
    let bad = |cause: crate::Cause| Error::parquet(path, cause);
    let file = File::open(path).map_err(|e| Error::io(path, "cannot open", e))?;
    let reader = SerializedFileReader::new(file).map_err(|e| bad(e.into()))?;
    let schema = reader.metadata().file_metadata().schema_descr_ptr();
    let picked: Vec<usize> = (0..schema.num_columns()).filter(|&j| only.contains(&schema.column(j).name())).collect();
    if let Some(m) = only.iter().find(|n| !picked.iter().any(|&j| schema.column(j).name() == **n)) {
        return Err(bad(format!("no column `{m}`").into()));
    }
    for g in 0..reader.num_row_groups() {
        let rg = reader.get_row_group(g).map_err(|e| bad(e.into()))?;
        let rows = usize::try_from(rg.metadata().num_rows()).map_err(|_| bad("a negative row count".into()))?;
        // one reader per column, all of this row group, each read a batch at a time
        let mut readers = Vec::with_capacity(picked.len());
        for &j in &picked {
            readers.push(rg.get_column_reader(j).map_err(|e| bad(e.into()))?);
        }
        let mut start = 0;
        while start < rows {
            let n = BATCH_ROWS.min(rows - start);
            let mut columns = Vec::with_capacity(picked.len());
            for (&j, col) in picked.iter().zip(&mut readers) {
                let desc = schema.column(j);
                let mut values = empty_values(&desc).map_err(|m| bad(m.in_column(desc.name())))?;
                read_chunk(col, n, &mut values).map_err(|m| bad(m.in_column(desc.name())))?;
                if values.len() != n {
                    return Err(bad(format!("column `{}`: {} of {n} rows read in row group {g}", desc.name(), values.len()).into()));
                }
                columns.push(Column::new(desc.name(), values));
            }
            each(Table::new(n, columns))?;
            start += n;
        }
    }
    Ok(())
}

/// The empty [`Values`] a Parquet column reads into: its physical type, its logical type
/// (strings, unsigned integers) and whether it may hold nulls.
fn empty_values(desc: &ColumnDescriptor) -> std::result::Result<Values, crate::Cause> {
    if desc.max_rep_level() > 0 {
        return Err("a repeated (list) column, which handsyn does not read".into());
    }
    let optional = desc.max_def_level() > 0;
    let logical = desc.logical_type_ref();
    let unsigned = |bits: i8| {
        matches!(logical, Some(LogicalType::Integer { bit_width, is_signed: false }) if *bit_width == bits)
    };
    Ok(match (desc.physical_type(), optional) {
        (Physical::DOUBLE, false) => Values::F64(Vec::new()),
        (Physical::DOUBLE, true) => Values::OptF64(Vec::new()),
        (Physical::BOOLEAN, false) => Values::Bool(Vec::new()),
        (Physical::BYTE_ARRAY, false) => Values::Str(Default::default()),
        (Physical::BYTE_ARRAY, true) => Values::OptStr(Default::default()),
        (Physical::INT32, false) if unsigned(32) => Values::U32(Vec::new()),
        (Physical::INT32, true) if unsigned(32) => Values::OptU32(Vec::new()),
        (Physical::INT64, false) if unsigned(64) => Values::U64(Vec::new()),
        (Physical::INT64, true) if unsigned(64) => Values::OptU64(Vec::new()),
        (t, o) => {
            return Err(format!(
                "{}{t} values{}, which handsyn does not read",
                if o { "nullable " } else { "" },
                logical.map(|l| format!(" ({l:?})")).unwrap_or_default()
            )
            .into())
        }
    })
}

/// Reads one row group's chunk of a column (`rows` rows) onto the end of `values`; nulls
/// come from the definition levels.
fn read_chunk(col: &mut ColumnReader, rows: usize, values: &mut Values) -> std::result::Result<(), crate::Cause> {
    use crate::parquet_column::{read_records as read, spread};
    fn text(b: &ByteArray) -> std::result::Result<&str, crate::Cause> {
        std::str::from_utf8(b.data()).map_err(|_| "a string that is not UTF-8".into())
    }
    match (col, values) {
        (ColumnReader::DoubleColumnReader(r), Values::F64(v)) => v.extend(read(r, rows, false)?.0),
        (ColumnReader::DoubleColumnReader(r), Values::OptF64(v)) => {
            let (x, d) = read(r, rows, true)?;
            v.extend(spread(x, d.as_deref(), |x| x));
        }
        (ColumnReader::BoolColumnReader(r), Values::Bool(v)) => v.extend(read(r, rows, false)?.0),
        (ColumnReader::ByteArrayColumnReader(r), Values::Str(v)) => {
            for b in &read(r, rows, false)?.0 {
                v.push(Some(text(b)?));
            }
        }
        (ColumnReader::ByteArrayColumnReader(r), Values::OptStr(v)) => {
            let (x, d) = read(r, rows, true)?;
            let mut x = x.iter();
            for &d in d.as_deref().unwrap_or_default() {
                v.push(match (d > 0).then(|| x.next()).flatten() {
                    Some(b) => Some(text(b)?),
                    None => None,
                });
            }
        }
        // unsigned integers travel in Parquet's signed physical types, bit for bit
        (ColumnReader::Int32ColumnReader(r), Values::U32(v)) => {
            v.extend(read(r, rows, false)?.0.into_iter().map(|x| x as u32))
        }
        (ColumnReader::Int32ColumnReader(r), Values::OptU32(v)) => {
            let (x, d) = read(r, rows, true)?;
            v.extend(spread(x, d.as_deref(), |x| x as u32));
        }
        (ColumnReader::Int64ColumnReader(r), Values::U64(v)) => {
            v.extend(read(r, rows, false)?.0.into_iter().map(|x| x as u64))
        }
        (ColumnReader::Int64ColumnReader(r), Values::OptU64(v)) => {
            let (x, d) = read(r, rows, true)?;
            v.extend(spread(x, d.as_deref(), |x| x as u64));
        }
        _ => return Err("a chunk of another type than its schema's".into()),
    }
    Ok(())
}

/// Writes `table` as Parquet (one row group per million rows, Snappy, dictionary-encoded where
/// that is smaller): REQUIRED columns where every row has a value, OPTIONAL where nulls are
/// possible; strings as UTF-8 byte arrays, u32/u64 as unsigned INT32/INT64.
fn write_parquet(file: &mut File, table: &Table) -> ::parquet::errors::Result<()> {
    let mut writer = new_writer(file, table)?;
    let mut start = 0;
    loop {
        let end = (start + ROW_GROUP_ROWS).min(table.height());
        write_group(&mut writer, table, start..end)?;
        start = end;
        if start >= table.height() {
            break;
        }
    }
    writer.close()?;
    Ok(())
}

/// A Parquet writer of `table`'s schema (Snappy).
fn new_writer<W: Write + Send>(file: W, table: &Table) -> ::parquet::errors::Result<SerializedFileWriter<W>> {
    let fields = table
        .columns()
        .iter()
        .map(|c| field(c).map(Arc::new))
        .collect::<::parquet::errors::Result<Vec<_>>>()?;
    let schema = Type::group_type_builder("schema").with_fields(fields).build()?;
    let props = WriterProperties::builder()
        .set_compression(Compression::SNAPPY)
        .build();
    SerializedFileWriter::new(file, Arc::new(schema), Arc::new(props))
}

/// Rows `range` of `table` as one row group.
fn write_group<W: Write + Send>(writer: &mut SerializedFileWriter<W>, table: &Table, range: std::ops::Range<usize>) -> ::parquet::errors::Result<()> {
    let mut rg = writer.next_row_group()?;
    for c in table.columns() {
        let mut col = rg
            .next_column()?
            .ok_or_else(|| ::parquet::errors::ParquetError::General("schema shorter than table".into()))?;
        write_values(&mut col, c.values(), range.clone())?;
        col.close()?;
    }
    rg.close()?;
    Ok(())
}

/// The Parquet field of a column.
fn field(c: &Column) -> ::parquet::errors::Result<Type> {
    let (physical, logical, optional) = match c.values() {
        Values::F64(_) => (Physical::DOUBLE, None, false),
        Values::OptF64(_) => (Physical::DOUBLE, None, true),
        Values::Str(_) => (Physical::BYTE_ARRAY, Some(LogicalType::String), false),
        Values::OptStr(_) => (Physical::BYTE_ARRAY, Some(LogicalType::String), true),
        Values::Bool(_) => (Physical::BOOLEAN, None, false),
        Values::U32(_) => (Physical::INT32, Some(unsigned(32)), false),
        Values::OptU32(_) => (Physical::INT32, Some(unsigned(32)), true),
        Values::U64(_) => (Physical::INT64, Some(unsigned(64)), false),
        Values::OptU64(_) => (Physical::INT64, Some(unsigned(64)), true),
    };
    Type::primitive_type_builder(c.name(), physical)
        .with_repetition(if optional { Repetition::OPTIONAL } else { Repetition::REQUIRED })
        .with_logical_type(logical)
        .build()
}

fn unsigned(bit_width: i8) -> LogicalType {
    LogicalType::Integer {
        bit_width,
        is_signed: false,
    }
}

/// Writes rows `rows` of one column.
fn write_values(
    col: &mut ::parquet::file::writer::SerializedColumnWriter<'_>,
    values: &Values,
    rows: std::ops::Range<usize>,
) -> ::parquet::errors::Result<()> {
    fn dense<T: Copy>(v: &[Option<T>]) -> (Vec<T>, Vec<i16>) {
        let defs = v.iter().map(|x| x.is_some() as i16).collect();
        (v.iter().flatten().copied().collect(), defs)
    }
    let bytes = |s: &str| ByteArray::from(s.as_bytes().to_vec());
    match values {
        Values::F64(v) => col.typed::<DoubleType>().write_batch(&v[rows], None, None)?,
        Values::OptF64(v) => {
            let (x, d) = dense(&v[rows]);
            col.typed::<DoubleType>().write_batch(&x, Some(&d), None)?
        }
        Values::Str(v) | Values::OptStr(v) => {
            // each distinct string's bytes made once, shared by the rows that hold it; rows
            // written a batch at a time so no column of byte arrays is ever whole in memory
            let dict: Vec<ByteArray> = v.dict().iter().map(|s| bytes(s)).collect();
            let optional = matches!(values, Values::OptStr(_));
            let codes: Vec<Option<usize>> = v.codes().skip(rows.start).take(rows.len()).collect();
            let w = col.typed::<ByteArrayType>();
            for batch in codes.chunks(1 << 16) {
                let x: Vec<ByteArray> = batch.iter().flatten().map(|&c| dict[c].clone()).collect();
                let d: Vec<i16> = batch.iter().map(|c| c.is_some() as i16).collect();
                w.write_batch(&x, optional.then_some(&d[..]), None)?;
            }
            codes.len()
        }
        Values::Bool(v) => col.typed::<BoolType>().write_batch(&v[rows], None, None)?,
        Values::U32(v) => {
            let x: Vec<i32> = v[rows].iter().map(|&x| x as i32).collect();
            col.typed::<Int32Type>().write_batch(&x, None, None)?
        }
        Values::OptU32(v) => {
            let (x, d) = dense(&v[rows]);
            let x: Vec<i32> = x.into_iter().map(|x| x as i32).collect();
            col.typed::<Int32Type>().write_batch(&x, Some(&d), None)?
        }
        Values::U64(v) => {
            let x: Vec<i64> = v[rows].iter().map(|&x| x as i64).collect();
            col.typed::<Int64Type>().write_batch(&x, None, None)?
        }
        Values::OptU64(v) => {
            let (x, d) = dense(&v[rows]);
            let x: Vec<i64> = x.into_iter().map(|x| x as i64).collect();
            col.typed::<Int64Type>().write_batch(&x, Some(&d), None)?
        }
    };
    Ok(())
}

/// Writes a text file atomically (temporary file beside it, then rename).
pub fn write_text_atomic(path: &Path, text: &str) -> Result<()> {
    let tmp = temp_path(path);
    let result = std::fs::write(&tmp, text)
        .map_err(|e| Error::io(&tmp, "cannot write", e))
        .and_then(|()| {
            std::fs::rename(&tmp, path).map_err(|e| Error::io(path, "cannot rename into place", e))
        });
    if result.is_err() {
        let _ = std::fs::remove_file(&tmp);
    }
    result
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::report::table::Kind;

    fn write(dir: &Path, name: &str, table: Table) -> PathBuf {
        let mut out = Output::table(dir.join(name), table);
        let tmp = write_temp(&mut out).unwrap();
        commit(&[(tmp, out.path.clone())]).unwrap();
        out.path
    }

    #[test]
    fn every_kind_of_column_reads_back_as_written_nulls_and_extremes_included() {
        let dir = tempfile::tempdir().unwrap();
        let table = Table::new(
            4,
            vec![
                Column::new("f", vec![1.5, -0.0, f64::MAX, f64::MIN_POSITIVE]),
                Column::new("of", vec![None, Some(f64::NAN), Some(-2.25), None]),
                Column::new("s", vec!["", "ä → b", "x", "x"]),
                Column::new("os", vec![Some("a".to_string()), None, Some(String::new()), None]),
                Column::new("b", vec![true, false, false, true]),
                Column::new("u", vec![0u32, 1, u32::MAX, 7]),
                Column::new("ou", vec![Some(u32::MAX), None, Some(0), Some(3)]),
                Column::new("l", vec![0u64, u64::MAX, 1 << 63, 5]),
                Column::new("ol", vec![None, Some(u64::MAX), None, Some(0u64)]),
            ],
        );
        let path = write(dir.path(), "t.parquet", table.clone());
        let back = read_parquet(&path).unwrap();
        assert_eq!(back.height(), 4);
        assert_eq!(back.schema(), table.schema());
        for (a, b) in table.columns().iter().zip(back.columns()) {
            match (a.values(), b.values()) {
                // NaN ≠ NaN: compare bit patterns
                (Values::OptF64(x), Values::OptF64(y)) => assert_eq!(
                    x.iter().map(|v| v.map(f64::to_bits)).collect::<Vec<_>>(),
                    y.iter().map(|v| v.map(f64::to_bits)).collect::<Vec<_>>()
                ),
                (Values::F64(x), Values::F64(y)) => assert_eq!(
                    x.iter().map(|v| v.to_bits()).collect::<Vec<_>>(),
                    y.iter().map(|v| v.to_bits()).collect::<Vec<_>>()
                ),
                (x, y) => assert_eq!(x, y, "column {}", a.name()),
            }
        }
        // only some columns: in the file's order, and a missing one is named
        let some = read_parquet_columns(&path, Some(&["u", "s"])).unwrap();
        assert_eq!(some.schema(), [("s", Kind::Str), ("u", Kind::U32)]);
        let e = read_parquet_columns(&path, Some(&["nope"])).unwrap_err().to_string();
        assert!(e.contains("t.parquet") && e.contains("no column `nope`"), "{e}");
    }

    #[test]
    fn a_table_longer_than_a_row_group_and_an_empty_one_read_back_whole() {
        let dir = tempfile::tempdir().unwrap();
        let n = (1 << 20) + 3;
        let v: Vec<u32> = (0..n as u32).collect();
        let o: Vec<Option<f64>> = (0..n).map(|i| (i % 3 != 0).then_some(i as f64)).collect();
        let path = write(
            dir.path(),
            "long.parquet",
            Table::new(n, vec![Column::new("i", v.clone()), Column::new("o", o.clone())]),
        );
        let back = read_parquet(&path).unwrap();
        assert_eq!(back.column("i").unwrap().values(), &Values::U32(v.clone()));
        assert_eq!(back.column("o").unwrap().values(), &Values::OptF64(o.clone()));
        // batch by batch: 16 full batches of the first row group, then its rest, then the
        // second row group's 3 rows; the batches together are the table
        let (mut sizes, mut is, mut os) = (Vec::new(), Vec::new(), Vec::new());
        read_parquet_batches(&path, &["o", "i"], |t| {
            sizes.push(t.height());
            is.extend(t.column("i").unwrap().u32().unwrap().iter().map(Option::unwrap));
            os.extend(t.column("o").unwrap().f64().unwrap().iter());
            Ok(())
        })
        .unwrap();
        assert_eq!(sizes, [vec![BATCH_ROWS; (1 << 20) / BATCH_ROWS], vec![3]].concat());
        assert_eq!((is, os), (v, o));
        assert!(read_parquet_batches(&path, &["i", "nope"], |_| Ok(())).unwrap_err().to_string().contains("no column `nope`"));
        let empty = write(
            dir.path(),
            "empty.parquet",
            Table::new(0, vec![Column::new("x", Vec::<f64>::new()), Column::new("s", Vec::<String>::new())]),
        );
        let back = read_parquet(&empty).unwrap();
        assert_eq!((back.height(), back.schema()), (0, vec![("x", Kind::F64), ("s", Kind::Str)]));
    }

    #[test]
    fn a_column_of_a_type_handsyn_does_not_read_is_an_error_naming_it_and_the_file() {
        use ::parquet::file::properties::WriterProperties;
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("signed.parquet");
        let field = Type::primitive_type_builder("n", Physical::INT32)
            .with_repetition(Repetition::REQUIRED)
            .build()
            .unwrap();
        let schema = Type::group_type_builder("schema")
            .with_fields(vec![Arc::new(field)])
            .build()
            .unwrap();
        let file = File::create(&path).unwrap();
        let mut w = SerializedFileWriter::new(file, Arc::new(schema), Arc::new(WriterProperties::builder().build())).unwrap();
        let mut rg = w.next_row_group().unwrap();
        let mut col = rg.next_column().unwrap().unwrap();
        col.typed::<Int32Type>().write_batch(&[-1, 2], None, None).unwrap();
        col.close().unwrap();
        rg.close().unwrap();
        w.close().unwrap();
        let e = read_parquet(&path).unwrap_err().to_string();
        assert!(e.contains("signed.parquet") && e.contains("column `n`") && e.contains("INT32"), "{e}");
        std::fs::write(&path, b"PAR1 not really").unwrap();
        assert!(read_parquet(&path).unwrap_err().to_string().contains("signed.parquet"));
    }
}
