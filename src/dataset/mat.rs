//! MATLAB Level 5 MAT-files (the format of `save -v6` and `save -v7`, compressed or not), read
//! as MathWorks' "MAT-File Format" document describes them: a 128-byte header, then data
//! elements, each a tag (type, byte count) and its data padded to 8 bytes; a variable is an
//! `miMATRIX` element (array flags, dimensions, name, real part, imaginary part), stored as is
//! or inside an `miCOMPRESSED` element (a zlib stream of one element).
//!
//! Only the variables asked for are decoded; every other one is passed over after its name,
//! class and dimensions are read (for a compressed one, by inflating its first few bytes
//! only). Numeric data of any stored type (MATLAB keeps integral doubles as small integers)
//! comes back as f64, column-major as MATLAB holds it. Version 7.3 files (HDF5) are refused
//! with how to re-save them; so are files that are not MAT-files, truncated or corrupt.

use std::fs::File;
use std::io::{BufReader, Read, Seek, SeekFrom};
use std::path::Path;

/// A variable of a MAT-file as its header describes it.
#[derive(Debug, Clone, PartialEq)]
pub struct MatVariable {
    pub name: String,
    /// MATLAB's class: "double", "uint8", "cell", "struct", "char", "sparse", …
    pub class: &'static str,
    pub dims: Vec<usize>,
    pub complex: bool,
    /// Byte offset of its element in the file.
    pub offset: u64,
}

impl MatVariable {
    /// Whether MATLAB holds it as a dense numeric array (or a logical one).
    pub fn numeric(&self) -> bool {
        NUMERIC_CLASSES.contains(&self.class)
    }

    /// "glove 1000×22 double".
    pub fn describe(&self) -> String {
        format!("{} {} {}{}", self.name, dims_text(&self.dims), if self.complex { "complex " } else { "" }, self.class)
    }
}

/// A variable's size as MATLAB prints it: "1000×22".
pub fn dims_text(dims: &[usize]) -> String {
    dims.iter().map(usize::to_string).collect::<Vec<_>>().join("×")
}

/// The variables of a MAT-file, and the data of those asked for (real part, column-major).
#[derive(Debug, Clone, PartialEq)]
pub struct MatContents {
    pub variables: Vec<MatVariable>,
    /// `(index into variables, values)` of each variable asked for that is numeric and real.
    pub data: Vec<(usize, Vec<f64>)>,
}

impl MatContents {
    pub fn variable(&self, name: &str) -> Option<(usize, &MatVariable)> {
        self.variables.iter().enumerate().find(|(_, v)| v.name == name)
    }

    /// Takes the decoded values of variable `index` out (None when they were not decoded).
    pub fn take_values(&mut self, index: usize) -> Option<Vec<f64>> {
        let k = self.data.iter().position(|(i, _)| *i == index)?;
        Some(self.data.swap_remove(k).1)
    }

    /// Every variable, described, for messages.
    pub fn listing(&self) -> String {
        if self.variables.is_empty() {
            return "none".into();
        }
        self.variables.iter().map(MatVariable::describe).collect::<Vec<_>>().join(", ")
    }
}

/// What was wrong with a MAT-file, and where (a byte offset, or a variable).
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[error("{place}: {message}")]
pub struct MatError {
    pub place: String,
    pub message: String,
}

fn err(place: impl Into<String>, message: impl Into<String>) -> MatError {
    MatError { place: place.into(), message: message.into() }
}

/// Most bytes of a matrix's flags, dimensions or name sub-element.
const MAX_HEADER_PART: u64 = 4096;

/// Most a zlib stream inflates per byte (deflate's limit is about 1032): bounds what a
/// compressed variable's header may claim.
const MAX_INFLATION: u64 = 1100;

const MI_INT8: u32 = 1;
const MI_INT32: u32 = 5;
const MI_UINT32: u32 = 6;
const MI_MATRIX: u32 = 14;
const MI_COMPRESSED: u32 = 15;

const CLASSES: [&str; 19] = [
    "unknown", "cell", "struct", "object", "char", "sparse", "double", "single", "int8", "uint8",
    "int16", "uint16", "int32", "uint32", "int64", "uint64", "function", "opaque", "object",
];
const NUMERIC_CLASSES: [&str; 10] = ["double", "single", "int8", "uint8", "int16", "uint16", "int32", "uint32", "int64", "uint64"];

/// Bytes per value of a numeric data type (miINT8 … miUINT64), None for others.
fn value_size(ty: u32) -> Option<usize> {
    match ty {
        1 | 2 => Some(1),
        3 | 4 => Some(2),
        5..=7 => Some(4),
        9 | 12 | 13 => Some(8),
        _ => None,
    }
}

#[derive(Clone, Copy)]
struct Endian {
    big: bool,
}

impl Endian {
    fn u32(self, b: [u8; 4]) -> u32 {
        if self.big { u32::from_be_bytes(b) } else { u32::from_le_bytes(b) }
    }

    /// One value of numeric data type `ty` from its bytes, as f64.
    fn value(self, ty: u32, b: &[u8]) -> f64 {
        macro_rules! num {
            ($t:ty, $n:expr) => {{
                let mut a = [0u8; $n];
                a.copy_from_slice(&b[..$n]);
                (if self.big { <$t>::from_be_bytes(a) } else { <$t>::from_le_bytes(a) }) as f64
            }};
        }
        match ty {
            1 => b[0] as i8 as f64,
            2 => b[0] as f64,
            3 => num!(i16, 2),
            4 => num!(u16, 2),
            5 => num!(i32, 4),
            6 => num!(u32, 4),
            7 => num!(f32, 4),
            9 => num!(f64, 8),
            12 => num!(i64, 8),
            _ => num!(u64, 8),
        }
    }
}

/// Reads the variables of the MAT-file at `path`, decoding the numeric data of those named in
/// `wanted` (a variable asked for that is not numeric and real is listed but not decoded).
pub fn read_mat(path: &Path, wanted: &[&str]) -> Result<MatContents, MatError> {
    let file = File::open(path).map_err(|e| err("file", format!("cannot open: {e}")))?;
    let len = file.metadata().map(|m| m.len()).unwrap_or(0);
    let mut f = BufReader::with_capacity(1 << 16, file);
    let endian = header(&mut f, len)?;
    let mut contents = MatContents { variables: Vec::new(), data: Vec::new() };
    let mut pos = 128u64;
    while pos < len {
        if len - pos < 8 {
            return Err(err(format!("byte {pos}"), format!("truncated: {} stray byte(s) after the last variable", len - pos)));
        }
        f.seek(SeekFrom::Start(pos)).map_err(|e| err(format!("byte {pos}"), e.to_string()))?;
        let mut tag = [0u8; 8];
        f.read_exact(&mut tag).map_err(|e| err(format!("byte {pos}"), e.to_string()))?;
        let ty = endian.u32([tag[0], tag[1], tag[2], tag[3]]);
        let nbytes = u64::from(endian.u32([tag[4], tag[5], tag[6], tag[7]]));
        let end = pos + 8 + nbytes;
        if end > len {
            // say which variable, when the bytes there still tell its name
            let name = variable_name(&mut f, endian, ty, len - pos - 8, pos);
            let place = match name {
                Some(n) => format!("variable `{n}` (byte {pos})"),
                None => format!("byte {pos}"),
            };
            return Err(err(place, format!(
                "truncated: its element of {nbytes} bytes starts at byte {pos} and the file ends {} bytes on (an interrupted copy or download?)", len - pos - 8
            )));
        }
        let place = format!("byte {pos}");
        match ty {
            MI_MATRIX => {
                let mut body = (&mut f).take(nbytes);
                matrix(&mut body, endian, nbytes, pos, wanted, &mut contents)?;
            }
            MI_COMPRESSED => {
                let mut z = flate2::read::ZlibDecoder::new((&mut f).take(nbytes));
                let mut inner = [0u8; 8];
                z.read_exact(&mut inner).map_err(|e| err(&place, format!("corrupt compressed variable: {e}")))?;
                let ity = endian.u32([inner[0], inner[1], inner[2], inner[3]]);
                let inbytes = u64::from(endian.u32([inner[4], inner[5], inner[6], inner[7]]));
                if ity == MI_MATRIX {
                    let decoded = contents.data.len();
                    let inbytes = inbytes.min(nbytes.saturating_mul(MAX_INFLATION));
                    let mut body = (&mut z).take(inbytes);
                    matrix(&mut body, endian, inbytes, pos, wanted, &mut contents)?;
                    // a variable read in full: the stream's end, and its checksum, are read too
                    if contents.data.len() > decoded {
                        std::io::copy(&mut z, &mut std::io::sink())
                            .map_err(|e| err(format!("variable `{}`", contents.variables.last().map_or("", |v| v.name.as_str())), io_message(&e)))?;
                    }
                }
            }
            // other top-level elements (e.g. the subsystem's data) hold no variables
            _ => {}
        }
        pos = if ty == MI_COMPRESSED { end } else { (end + 7) & !7 };
    }
    Ok(contents)
}

/// The name of the variable whose element (of type `ty`) starts just before the reader, from
/// the `available` bytes the file still has of it; None when they do not tell.
fn variable_name(f: &mut (impl Read + Seek), endian: Endian, ty: u32, available: u64, offset: u64) -> Option<String> {
    let mut scratch = MatContents { variables: Vec::new(), data: Vec::new() };
    match ty {
        MI_MATRIX => matrix(&mut f.take(available), endian, available, offset, &[], &mut scratch).ok()?,
        MI_COMPRESSED => {
            let mut z = flate2::read::ZlibDecoder::new(f.take(available));
            let mut inner = [0u8; 8];
            z.read_exact(&mut inner).ok()?;
            let inbytes = u64::from(endian.u32([inner[4], inner[5], inner[6], inner[7]]));
            matrix(&mut z.take(inbytes), endian, inbytes, offset, &[], &mut scratch).ok()?
        }
        _ => return None,
    }
    scratch.variables.pop().map(|v| v.name)
}

/// Checks the 128-byte header and returns the byte order.
fn header(f: &mut impl Read, len: u64) -> Result<Endian, MatError> {
    let mut h = [0u8; 128];
    if len < 128 || f.read_exact(&mut h).is_err() {
        return Err(err("header", format!("{len} bytes: too short for a MAT-file (its header alone is 128 bytes)")));
    }
    let text = String::from_utf8_lossy(&h[..116]);
    if text.starts_with("MATLAB 7.3") {
        return Err(err("header", "a MATLAB 7.3 MAT-file (HDF5), which handsyn does not read: re-save it in MATLAB with `save(file, '-v7')` (compressed Level 5; variables under 2 GB), or write its variables to Parquet"));
    }
    let endian = match &h[126..128] {
        b"IM" => Endian { big: false },
        b"MI" => Endian { big: true },
        _ => {
            return Err(err("header", if text.starts_with("MATLAB") {
                "a MAT-file header without its byte-order mark: the file is damaged".to_string()
            } else {
                "not a Level 5 MAT-file (no `MATLAB 5.0 MAT-file` header; a Level 4 file? re-save it in MATLAB with `save(file, '-v7')`)".to_string()
            }))
        }
    };
    let version = if endian.big { u16::from_be_bytes([h[124], h[125]]) } else { u16::from_le_bytes([h[124], h[125]]) };
    if version != 0x0100 {
        return Err(err("header", format!("MAT-file version {version:#06x}, not the Level 5 version 0x0100")));
    }
    Ok(endian)
}

/// One sub-element of a matrix: its data type and bytes (small ones inline in their tag).
fn sub_element(r: &mut impl Read, endian: Endian, what: &str, place: &str, limit: u64) -> Result<(u32, Vec<u8>), MatError> {
    let io = |e: std::io::Error| err(place, format!("reading the {what}: {}", io_message(&e)));
    let mut tag = [0u8; 8];
    r.read_exact(&mut tag).map_err(io)?;
    let first = endian.u32([tag[0], tag[1], tag[2], tag[3]]);
    // the small data element format: byte count in the upper half of the first word
    let small = first >> 16;
    if small != 0 {
        let n = small as usize;
        if n > 4 {
            return Err(err(place, format!("the {what} claims {n} bytes in a 4-byte small element")));
        }
        return Ok((first & 0xffff, tag[4..4 + n].to_vec()));
    }
    let n = u64::from(endian.u32([tag[4], tag[5], tag[6], tag[7]]));
    // flags, dimensions and a name are a few bytes (MATLAB's names: at most 63 characters)
    if n > limit || n > MAX_HEADER_PART {
        return Err(err(place, format!("the {what} claims {n} bytes, more than a variable's header holds (a damaged file)")));
    }
    let mut data = vec![0u8; n as usize];
    r.read_exact(&mut data).map_err(io)?;
    skip(r, (8 - n % 8) % 8).map_err(io)?;
    Ok((first, data))
}

fn io_message(e: &std::io::Error) -> String {
    if e.kind() == std::io::ErrorKind::UnexpectedEof {
        "the data ends early (a truncated file)".into()
    } else {
        format!("corrupt data ({e}; a damaged deflate stream?)")
    }
}

fn skip(r: &mut impl Read, n: u64) -> std::io::Result<()> {
    let copied = std::io::copy(&mut r.take(n), &mut std::io::sink())?;
    if copied < n {
        return Err(std::io::ErrorKind::UnexpectedEof.into());
    }
    Ok(())
}

/// One miMATRIX element's body (`nbytes` bytes): its header always, its data when wanted.
fn matrix(r: &mut impl Read, endian: Endian, nbytes: u64, offset: u64, wanted: &[&str], contents: &mut MatContents) -> Result<(), MatError> {
    let place = format!("byte {offset}");
    if nbytes == 0 {
        return Ok(()); // an empty placeholder element
    }
    let (fty, flags) = sub_element(r, endian, "array flags", &place, nbytes)?;
    if fty != MI_UINT32 || flags.len() < 4 {
        return Err(err(&place, "a variable without its array flags (a damaged file)"));
    }
    let word = endian.u32([flags[0], flags[1], flags[2], flags[3]]);
    let class = CLASSES.get((word & 0xff) as usize).copied().unwrap_or("unknown");
    let complex = word & 0x800 != 0;
    let (dty, dims) = sub_element(r, endian, "dimensions", &place, nbytes)?;
    if dty != MI_INT32 || dims.len() % 4 != 0 || dims.is_empty() {
        return Err(err(&place, "a variable without its dimensions (a damaged file)"));
    }
    let dims: Vec<usize> = dims
        .chunks_exact(4)
        .map(|c| endian.u32([c[0], c[1], c[2], c[3]]) as i32)
        .map(|d| usize::try_from(d).map_err(|_| err(&place, format!("a negative dimension {d}"))))
        .collect::<Result<_, _>>()?;
    let (nty, name) = sub_element(r, endian, "name", &place, nbytes)?;
    if nty != MI_INT8 {
        return Err(err(&place, "a variable without its name (a damaged file)"));
    }
    let name = String::from_utf8_lossy(&name).into_owned();
    let var = MatVariable { name: name.clone(), class, dims: dims.clone(), complex, offset };
    contents.variables.push(var.clone());
    if !wanted.contains(&name.as_str()) || !var.numeric() || complex {
        return Ok(());
    }
    let place = format!("variable `{name}`");
    let count = dims.iter().try_fold(1usize, |a, &d| a.checked_mul(d)).ok_or_else(|| err(&place, "dimensions too large"))?;
    let values = real_part(r, endian, &place, count, nbytes)?;
    contents.data.push((contents.variables.len() - 1, values));
    Ok(())
}

/// The real part of a numeric matrix: `count` values of any stored type, as f64, read in
/// blocks so that the bytes are never held beside the values.
fn real_part(r: &mut impl Read, endian: Endian, place: &str, count: usize, limit: u64) -> Result<Vec<f64>, MatError> {
    let io = |e: std::io::Error| err(place, io_message(&e));
    let mut tag = [0u8; 8];
    r.read_exact(&mut tag).map_err(io)?;
    let first = endian.u32([tag[0], tag[1], tag[2], tag[3]]);
    let (ty, n, inline) = if first >> 16 != 0 {
        (first & 0xffff, u64::from(first >> 16), Some([tag[4], tag[5], tag[6], tag[7]]))
    } else {
        (first, u64::from(endian.u32([tag[4], tag[5], tag[6], tag[7]])), None)
    };
    let size = value_size(ty).ok_or_else(|| err(place, format!("its data has type {ty}, not a numeric type")))?;
    if n > limit || n != (count * size) as u64 {
        return Err(err(place, format!("its data holds {n} bytes; its dimensions need {} values of {size} byte(s)", count)));
    }
    // capacity grows with the data read, not with what a (possibly damaged) header claims
    let mut values = Vec::with_capacity(count.min(1 << 20));
    if let Some(b) = inline {
        values.extend(b[..n as usize].chunks_exact(size).map(|c| endian.value(ty, c)));
        return Ok(values);
    }
    let mut buf = vec![0u8; (1 << 16) / size * size];
    let mut left = n as usize;
    while left > 0 {
        let k = left.min(buf.len());
        r.read_exact(&mut buf[..k]).map_err(io)?;
        values.extend(buf[..k].chunks_exact(size).map(|c| endian.value(ty, c)));
        left -= k;
    }
    Ok(values)
}
