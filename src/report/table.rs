//! A report table in memory: named, typed columns of equal length — what a stage builds for
//! a Parquet report and what it reads back. Pure data; `parquet.rs` writes and reads files.

/// One column's cells. Optional variants hold nulls (a Parquet OPTIONAL column); the others
/// have a value in every row (REQUIRED).
#[derive(Debug, Clone, PartialEq)]
pub enum Values {
    F64(Vec<f64>),
    OptF64(Vec<Option<f64>>),
    Str(Vec<String>),
    OptStr(Vec<Option<String>>),
    Bool(Vec<bool>),
    U32(Vec<u32>),
    OptU32(Vec<Option<u32>>),
    U64(Vec<u64>),
    OptU64(Vec<Option<u64>>),
}

/// The kind of a column's values, as `reports/README.md` names it.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Kind {
    F64,
    Str,
    Bool,
    U32,
    U64,
}

impl Kind {
    /// "f64", "str", "bool", "u32", "u64".
    pub fn as_str(self) -> &'static str {
        match self {
            Kind::F64 => "f64",
            Kind::Str => "str",
            Kind::Bool => "bool",
            Kind::U32 => "u32",
            Kind::U64 => "u64",
        }
    }
}

impl Values {
    pub fn len(&self) -> usize {
        match self {
            Values::F64(v) => v.len(),
            Values::OptF64(v) => v.len(),
            Values::Str(v) => v.len(),
            Values::OptStr(v) => v.len(),
            Values::Bool(v) => v.len(),
            Values::U32(v) => v.len(),
            Values::OptU32(v) => v.len(),
            Values::U64(v) => v.len(),
            Values::OptU64(v) => v.len(),
        }
    }

    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }

    pub fn kind(&self) -> Kind {
        match self {
            Values::F64(_) | Values::OptF64(_) => Kind::F64,
            Values::Str(_) | Values::OptStr(_) => Kind::Str,
            Values::Bool(_) => Kind::Bool,
            Values::U32(_) | Values::OptU32(_) => Kind::U32,
            Values::U64(_) | Values::OptU64(_) => Kind::U64,
        }
    }
}

macro_rules! values_from {
    ($($t:ty => $variant:ident),* $(,)?) => {
        $(impl From<Vec<$t>> for Values {
            fn from(v: Vec<$t>) -> Values {
                Values::$variant(v)
            }
        })*
    };
}
values_from!(f64 => F64, Option<f64> => OptF64, String => Str, Option<String> => OptStr,
    bool => Bool, u32 => U32, Option<u32> => OptU32, u64 => U64, Option<u64> => OptU64);

impl From<Vec<&str>> for Values {
    fn from(v: Vec<&str>) -> Values {
        Values::Str(v.into_iter().map(str::to_string).collect())
    }
}

/// A named column.
#[derive(Debug, Clone, PartialEq)]
pub struct Column {
    name: String,
    values: Values,
}

/// A column asked for that the table does not have, or has with another kind of values.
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

/// A column's cells of one kind, with or without nulls; `get` reads a row either way.
#[derive(Debug, Clone, Copy)]
pub enum Cells<'a, T> {
    Required(&'a [T]),
    Optional(&'a [Option<T>]),
}

impl<'a, T: Copy> Cells<'a, T> {
    /// Row `i`'s value; None for a null or a row past the end.
    pub fn get(&self, i: usize) -> Option<T> {
        match self {
            Cells::Required(v) => v.get(i).copied(),
            Cells::Optional(v) => v.get(i).copied().flatten(),
        }
    }

    pub fn len(&self) -> usize {
        match self {
            Cells::Required(v) => v.len(),
            Cells::Optional(v) => v.len(),
        }
    }

    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }

    /// Every row's value (None for nulls), in order.
    pub fn iter(&self) -> impl Iterator<Item = Option<T>> + 'a {
        let cells = *self;
        (0..cells.len()).map(move |i| cells.get(i))
    }
}

/// A column of strings, with or without nulls.
#[derive(Debug, Clone, Copy)]
pub enum StrCells<'a> {
    Required(&'a [String]),
    Optional(&'a [Option<String>]),
}

impl<'a> StrCells<'a> {
    /// Row `i`'s string; None for a null or a row past the end.
    pub fn get(&self, i: usize) -> Option<&'a str> {
        match *self {
            StrCells::Required(v) => v.get(i).map(String::as_str),
            StrCells::Optional(v) => v.get(i).and_then(|s| s.as_deref()),
        }
    }

    pub fn len(&self) -> usize {
        match self {
            StrCells::Required(v) => v.len(),
            StrCells::Optional(v) => v.len(),
        }
    }

    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }

    /// Every row's string (None for nulls), in order.
    pub fn iter(&self) -> impl Iterator<Item = Option<&'a str>> + 'a {
        let cells = *self;
        (0..cells.len()).map(move |i| cells.get(i))
    }
}

impl Column {
    pub fn new(name: impl Into<String>, values: impl Into<Values>) -> Column {
        Column {
            name: name.into(),
            values: values.into(),
        }
    }

    pub fn name(&self) -> &str {
        &self.name
    }

    pub fn values(&self) -> &Values {
        &self.values
    }

    pub fn len(&self) -> usize {
        self.values.len()
    }

    pub fn is_empty(&self) -> bool {
        self.values.is_empty()
    }

    fn wrong(&self, wanted: Kind) -> ColumnError {
        ColumnError::Kind {
            name: self.name.clone(),
            found: self.values.kind().as_str(),
            wanted: wanted.as_str(),
        }
    }

    pub fn f64(&self) -> Result<Cells<'_, f64>, ColumnError> {
        match &self.values {
            Values::F64(v) => Ok(Cells::Required(v)),
            Values::OptF64(v) => Ok(Cells::Optional(v)),
            _ => Err(self.wrong(Kind::F64)),
        }
    }

    pub fn u32(&self) -> Result<Cells<'_, u32>, ColumnError> {
        match &self.values {
            Values::U32(v) => Ok(Cells::Required(v)),
            Values::OptU32(v) => Ok(Cells::Optional(v)),
            _ => Err(self.wrong(Kind::U32)),
        }
    }

    pub fn u64(&self) -> Result<Cells<'_, u64>, ColumnError> {
        match &self.values {
            Values::U64(v) => Ok(Cells::Required(v)),
            Values::OptU64(v) => Ok(Cells::Optional(v)),
            _ => Err(self.wrong(Kind::U64)),
        }
    }

    pub fn bool(&self) -> Result<Cells<'_, bool>, ColumnError> {
        match &self.values {
            Values::Bool(v) => Ok(Cells::Required(v)),
            _ => Err(self.wrong(Kind::Bool)),
        }
    }

    pub fn str(&self) -> Result<StrCells<'_>, ColumnError> {
        match &self.values {
            Values::Str(v) => Ok(StrCells::Required(v)),
            Values::OptStr(v) => Ok(StrCells::Optional(v)),
            _ => Err(self.wrong(Kind::Str)),
        }
    }
}

/// Columns of equal length, in order.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct Table {
    height: usize,
    columns: Vec<Column>,
}

impl Table {
    /// A table of `height` rows. Every column must have `height` cells: the stages build
    /// their columns from the same rows, so a mismatch is a bug in the program, not in its
    /// input.
    pub fn new(height: usize, columns: Vec<Column>) -> Table {
        for c in &columns {
            assert_eq!(c.len(), height, "column `{}` of a {height}-row table", c.name);
        }
        Table { height, columns }
    }

    /// Rows.
    pub fn height(&self) -> usize {
        self.height
    }

    pub fn columns(&self) -> &[Column] {
        &self.columns
    }

    pub fn column(&self, name: &str) -> Result<&Column, ColumnError> {
        self.columns
            .iter()
            .find(|c| c.name == name)
            .ok_or_else(|| ColumnError::Missing(name.to_string()))
    }

    /// (name, kind) of every column, in order.
    pub fn schema(&self) -> Vec<(&str, Kind)> {
        self.columns
            .iter()
            .map(|c| (c.name.as_str(), c.values.kind()))
            .collect()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn cells_read_rows_with_and_without_nulls_and_a_wrong_kind_is_named() {
        let t = Table::new(
            3,
            vec![
                Column::new("a", vec![1.0, 2.0, 3.0]),
                Column::new("b", vec![Some(1.5), None, Some(-0.0)]),
                Column::new("s", vec!["x", "y", "z"]),
                Column::new("o", vec![None, Some("q".to_string()), None]),
            ],
        );
        let a = t.column("a").unwrap().f64().unwrap();
        assert_eq!(a.iter().collect::<Vec<_>>(), [Some(1.0), Some(2.0), Some(3.0)]);
        assert_eq!(a.get(3), None);
        let b = t.column("b").unwrap().f64().unwrap();
        assert_eq!(b.iter().collect::<Vec<_>>(), [Some(1.5), None, Some(-0.0)]);
        assert_eq!(t.column("s").unwrap().str().unwrap().get(2), Some("z"));
        assert_eq!(t.column("o").unwrap().str().unwrap().iter().collect::<Vec<_>>(), [None, Some("q"), None]);
        assert_eq!(
            t.column("a").unwrap().str().unwrap_err().to_string(),
            "column `a` holds f64 values, not str"
        );
        assert_eq!(t.column("zz").unwrap_err(), ColumnError::Missing("zz".into()));
        assert_eq!(t.schema(), [("a", Kind::F64), ("b", Kind::F64), ("s", Kind::Str), ("o", Kind::Str)]);
    }
}
