//! A report table in memory: named, typed columns of equal length — what a stage builds for
//! a Parquet report and what it reads back. Pure data; `parquet.rs` writes and reads files.

/// One column's cells. Optional variants hold nulls (a Parquet OPTIONAL column); the others
/// have a value in every row (REQUIRED).
#[derive(Debug, Clone, PartialEq)]
pub enum Values {
    F64(Vec<f64>),
    OptF64(Vec<Option<f64>>),
    /// Strings without nulls.
    Str(Strings),
    /// Strings, some rows null.
    OptStr(Strings),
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
values_from!(f64 => F64, Option<f64> => OptF64,
    bool => Bool, u32 => U32, Option<u32> => OptU32, u64 => U64, Option<u64> => OptU64);

impl From<Vec<&str>> for Values {
    fn from(v: Vec<&str>) -> Values {
        Values::Str(v.into_iter().map(Some).collect())
    }
}

impl From<Vec<String>> for Values {
    fn from(v: Vec<String>) -> Values {
        Values::Str(v.iter().map(|s| Some(s.as_str())).collect())
    }
}

impl From<Vec<Option<String>>> for Values {
    fn from(v: Vec<Option<String>>) -> Values {
        Values::OptStr(v.iter().map(|s| s.as_deref()).collect())
    }
}

impl From<Strings> for Values {
    /// `Str` when no row is null, `OptStr` otherwise.
    fn from(s: Strings) -> Values {
        if s.codes.contains(&Strings::NULL) {
            Values::OptStr(s)
        } else {
            Values::Str(s)
        }
    }
}

/// A column of strings, each distinct string stored once: row i is `dict[codes[i]]` (or null).
/// Report columns repeat a few strings over millions of rows (objects, statuses, subset
/// names), so this takes 4 bytes a row where a `String` per row takes 24 and an allocation.
#[derive(Debug, Clone, Default)]
pub struct Strings {
    dict: Vec<String>,
    codes: Vec<u32>,
    index: std::collections::HashMap<String, u32, std::hash::BuildHasherDefault<Fnv1a>>,
    /// The code of each key [`Strings::push_keyed`] has seen.
    keyed: std::collections::HashMap<u64, u32, std::hash::BuildHasherDefault<Fnv1a>>,
}

/// FNV-1a, 64-bit: for the strings of a report column, many short ones, where the standard
/// SipHash showed in the profiles (a lookup per row of millions); the dictionary keeps
/// insertion order, so the hash never shows in a report.
struct Fnv1a(u64);

impl Default for Fnv1a {
    fn default() -> Self {
        Fnv1a(0xcbf2_9ce4_8422_2325)
    }
}

impl std::hash::Hasher for Fnv1a {
    fn write(&mut self, bytes: &[u8]) {
        let mut h = self.0;
        for &b in bytes {
            h = (h ^ b as u64).wrapping_mul(0x0100_0000_01b3);
        }
        self.0 = h;
    }
    fn finish(&self) -> u64 {
        self.0
    }
}

impl Strings {
    const NULL: u32 = u32::MAX;

    /// Appends a row (None: null).
    pub fn push(&mut self, s: Option<&str>) {
        let code = self.code(s);
        self.codes.push(code);
    }

    /// The code of `s` (None: null), entered in the dictionary if it is new.
    fn code(&mut self, s: Option<&str>) -> u32 {
        match s {
            None => Self::NULL,
            // the row before's string, without hashing: report columns come in runs (an
            // object's rows, a solve status), and the subsets table has millions of rows
            Some(s) if self.codes.last().is_some_and(|&c| c != Self::NULL && self.dict[c as usize] == s) => {
                self.codes[self.codes.len() - 1]
            }
            Some(s) => match self.index.get(s) {
                Some(&c) => c,
                None => {
                    let c = self.dict.len() as u32;
                    self.dict.push(s.to_string());
                    self.index.insert(s.to_string(), c);
                    c
                }
            },
        }
    }

    /// Appends the row `string()` spells, where the same `key` always spells the same string:
    /// the string made and looked up only the first time its key comes (the subsets table
    /// names each of its millions of rows by its mask, and every grasp has the same masks).
    pub fn push_keyed(&mut self, key: u64, string: impl FnOnce() -> String) {
        let code = match self.keyed.get(&key) {
            Some(&code) => code,
            None => {
                let code = self.code(Some(&string()));
                self.keyed.insert(key, code);
                code
            }
        };
        self.codes.push(code);
    }

    pub fn len(&self) -> usize {
        self.codes.len()
    }

    pub fn is_empty(&self) -> bool {
        self.codes.is_empty()
    }

    /// Row `i`'s string; None for a null or a row past the end.
    pub fn get(&self, i: usize) -> Option<&str> {
        self.place(i).map(|c| self.dict[c].as_str())
    }

    /// Row `i`'s index into [`Strings::dict`]; None for a null or a row past the end.
    pub fn place(&self, i: usize) -> Option<usize> {
        match self.codes.get(i) {
            Some(&c) if c != Self::NULL => Some(c as usize),
            _ => None,
        }
    }

    /// The distinct strings, in order of first appearance.
    pub fn dict(&self) -> &[String] {
        &self.dict
    }

    /// Each row's index into [`Strings::dict`], or None for a null.
    pub fn codes(&self) -> impl Iterator<Item = Option<usize>> + '_ {
        self.codes
            .iter()
            .map(|&c| (c != Self::NULL).then_some(c as usize))
    }
}

impl<'a> FromIterator<Option<&'a str>> for Strings {
    fn from_iter<I: IntoIterator<Item = Option<&'a str>>>(iter: I) -> Strings {
        let mut s = Strings::default();
        for x in iter {
            s.push(x);
        }
        s
    }
}

impl PartialEq for Strings {
    /// Row by row: the same strings in the same rows, however they are coded.
    fn eq(&self, other: &Strings) -> bool {
        self.len() == other.len() && (0..self.len()).all(|i| self.get(i) == other.get(i))
    }
}

/// A named column.
#[derive(Debug, Clone, PartialEq)]
pub struct Column {
    name: String,
    values: Values,
}

pub use crate::error::ColumnError;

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
pub struct StrCells<'a>(&'a Strings);

impl<'a> StrCells<'a> {
    /// Row `i`'s string; None for a null or a row past the end.
    pub fn get(&self, i: usize) -> Option<&'a str> {
        self.0.get(i)
    }

    pub fn len(&self) -> usize {
        self.0.len()
    }

    pub fn is_empty(&self) -> bool {
        self.0.is_empty()
    }

    /// Every row's string (None for nulls), in order.
    pub fn iter(&self) -> impl Iterator<Item = Option<&'a str>> + 'a {
        let cells = *self;
        (0..cells.len()).map(move |i| cells.get(i))
    }

    /// The distinct strings ([`Strings::dict`]): with [`StrCells::place`], for a reader that
    /// decides once per distinct string what it would otherwise decide for every row.
    pub fn dict(&self) -> &'a [String] {
        self.0.dict()
    }

    /// Row `i`'s index into [`StrCells::dict`]; None for a null or a row past the end.
    pub fn place(&self, i: usize) -> Option<usize> {
        self.0.place(i)
    }
}

impl std::ops::Index<usize> for StrCells<'_> {
    type Output = str;
    /// Row `i`'s string, "" for a null; panics past the end, as a slice does.
    fn index(&self, i: usize) -> &str {
        assert!(i < self.len(), "row {i} of a column of {}", self.len());
        self.0.get(i).unwrap_or_default()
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

    /// The columns' cells one after the other, under `name`. The parts hold values of one
    /// variant (the same table's column of several tables); the first part's variant decides,
    /// and a part of another variant is a bug.
    pub fn concat<'a>(name: &str, parts: impl Iterator<Item = &'a Column> + Clone) -> Column {
        fn all<'a, T: Clone + 'a>(parts: impl Iterator<Item = &'a Column>, get: impl Fn(&'a Values) -> Option<&'a Vec<T>>) -> Vec<T> {
            parts.flat_map(|c| get(&c.values).expect("parts of one variant").iter().cloned()).collect()
        }
        let first = parts.clone().next().map(|c| &c.values);
        let values = match first {
            None => Values::F64(Vec::new()),
            Some(Values::F64(_)) => Values::F64(all(parts, |v| if let Values::F64(x) = v { Some(x) } else { None })),
            Some(Values::OptF64(_)) => Values::OptF64(all(parts, |v| if let Values::OptF64(x) = v { Some(x) } else { None })),
            Some(Values::Bool(_)) => Values::Bool(all(parts, |v| if let Values::Bool(x) = v { Some(x) } else { None })),
            Some(Values::U32(_)) => Values::U32(all(parts, |v| if let Values::U32(x) = v { Some(x) } else { None })),
            Some(Values::OptU32(_)) => Values::OptU32(all(parts, |v| if let Values::OptU32(x) = v { Some(x) } else { None })),
            Some(Values::U64(_)) => Values::U64(all(parts, |v| if let Values::U64(x) = v { Some(x) } else { None })),
            Some(Values::OptU64(_)) => Values::OptU64(all(parts, |v| if let Values::OptU64(x) = v { Some(x) } else { None })),
            Some(Values::Str(_) | Values::OptStr(_)) => {
                let mut s = Strings::default();
                for c in parts {
                    match &c.values {
                        Values::Str(x) | Values::OptStr(x) => (0..x.len()).for_each(|i| s.push(x.get(i))),
                        _ => panic!("parts of one variant"),
                    }
                }
                s.into()
            }
        };
        Column { name: name.into(), values }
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
            Values::Str(v) | Values::OptStr(v) => Ok(StrCells(v)),
            _ => Err(self.wrong(Kind::Str)),
        }
    }
}

/// Every row's value, `get(i)` for row i, a null refused as a finding in column `name`.
fn every<T>(name: &str, n: usize, get: impl Fn(usize) -> Option<T>) -> Result<Vec<T>, crate::Cause> {
    (0..n)
        .map(|i| get(i).ok_or_else(|| crate::Cause::from(format!("row {i}: null")).in_column(name)))
        .collect()
}

/// Columns of equal length, in order.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct Table {
    height: usize,
    columns: Vec<Column>,
}

impl Table {
    /// Every row's value of the f64 column `name`; a missing column, another type or a null
    /// (naming its row) refused.
    pub fn f64_values(&self, name: &str) -> Result<Vec<f64>, crate::Cause> {
        let c = self.column(name)?.f64()?;
        every(name, self.height(), |i| c.get(i))
    }

    /// [`Table::f64_values`] for a u32 column.
    pub fn u32_values(&self, name: &str) -> Result<Vec<u32>, crate::Cause> {
        let c = self.column(name)?.u32()?;
        every(name, self.height(), |i| c.get(i))
    }

    /// [`Table::f64_values`] for a string column.
    pub fn str_values(&self, name: &str) -> Result<Vec<String>, crate::Cause> {
        let c = self.column(name)?.str()?;
        every(name, self.height(), |i| c.get(i).map(str::to_owned))
    }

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
    /// The rows of `parts` one after the other (tables of one schema).
    pub fn concat(parts: &[Table]) -> Table {
        let Some(first) = parts.first() else { return Table::new(0, Vec::new()) };
        let columns = (0..first.columns.len())
            .map(|j| Column::concat(first.columns[j].name(), parts.iter().map(|t| &t.columns[j])))
            .collect();
        Table::new(parts.iter().map(Table::height).sum(), columns)
    }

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

    /// Rows pushed by key are coded exactly as the same strings pushed one by one (the same
    /// dictionary, in the same order, and the same codes), mixed with plain pushes and nulls.
    #[test]
    fn keyed_rows_are_coded_as_their_strings_pushed() {
        let spell = |k: u64| format!("S{}", k % 7);
        let keys = [3u64, 10, 3, 4, 17, 10, 0, 3, 24, 11];
        let (mut keyed, mut plain) = (Strings::default(), Strings::default());
        for (i, &k) in keys.iter().enumerate() {
            keyed.push_keyed(k, || spell(k));
            plain.push(Some(&spell(k)));
            if i % 4 == 1 {
                for s in [&mut keyed, &mut plain] {
                    s.push(None);
                    s.push(Some("S3"));
                }
            }
        }
        assert_eq!(keyed.dict(), plain.dict());
        assert_eq!(keyed.codes().collect::<Vec<_>>(), plain.codes().collect::<Vec<_>>());
        assert_eq!(keyed.len(), keys.len() + 2 * 3);
    }
}
