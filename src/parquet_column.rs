//! One Parquet column read a batch of records at a time, with its nulls: the loop the report
//! tables' reader (`report/files.rs`) and the Parquet recordings' (`dataset/parquet_rows.rs`)
//! share.

use ::parquet::column::reader::ColumnReaderImpl;
use ::parquet::data_type::DataType;

use crate::error::Cause;

/// The next `rows` records of a column: the values present, and their definition levels when
/// the column is optional (None when every record has a value).
pub fn read_records<T: DataType>(r: &mut ColumnReaderImpl<T>, rows: usize, optional: bool) -> Result<(Vec<T::T>, Option<Vec<i16>>), Cause> {
    let mut vals = Vec::with_capacity(rows);
    let mut defs = optional.then(|| Vec::with_capacity(rows));
    let mut read = 0;
    while read < rows {
        let (n, _, _) = r.read_records(rows - read, defs.as_mut(), None, &mut vals)?;
        if n == 0 {
            return Err(format!("{read} of {rows} rows in a row group").into());
        }
        read += n;
    }
    Ok((vals, defs))
}

/// The values at their records, None at nulls (`defs` None: every record has a value).
pub fn spread<T, U>(vals: Vec<T>, defs: Option<&[i16]>, f: impl Fn(T) -> U) -> Vec<Option<U>> {
    match defs {
        None => vals.into_iter().map(|x| Some(f(x))).collect(),
        Some(defs) => {
            let mut it = vals.into_iter();
            defs.iter().map(|&d| if d > 0 { it.next().map(&f) } else { None }).collect()
        }
    }
}
