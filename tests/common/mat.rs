//! A MATLAB Level 5 MAT-file writer for tests and benches, from MathWorks' "MAT-File Format"
//! document (not from handsyn's reader): a 128-byte header, then one miMATRIX element per
//! variable, as is or inside an miCOMPRESSED zlib stream, little- or big-endian.

use std::io::Write;
use std::path::Path;

/// How a variable's values are stored in the file: MATLAB keeps a double array whose values
/// are small integers as miUINT8 or miINT16 data (its class stays double).
#[derive(Clone, Copy, PartialEq, Eq, Debug)]
pub enum Stored {
    Double,
    Single,
    U8,
    I16,
    I32,
}

impl Stored {
    fn code(self) -> u32 {
        match self {
            Stored::Double => 9,
            Stored::Single => 7,
            Stored::U8 => 2,
            Stored::I16 => 3,
            Stored::I32 => 5,
        }
    }
}

/// One variable: name, MATLAB class (6 double, 9 uint8, 4 char, 1 cell…), rows × columns,
/// values column-major, their storage, and an imaginary part for a complex one.
pub struct Var<'a> {
    pub name: &'a str,
    pub class: u8,
    pub dims: [usize; 2],
    pub values: &'a [f64],
    pub stored: Stored,
    pub imag: Option<&'a [f64]>,
}

impl<'a> Var<'a> {
    /// A double matrix stored as doubles.
    pub fn double(name: &'a str, dims: [usize; 2], values: &'a [f64]) -> Var<'a> {
        Var { name, class: 6, dims, values, stored: Stored::Double, imag: None }
    }
}

struct Out {
    big: bool,
    bytes: Vec<u8>,
}

impl Out {
    fn u32(&mut self, v: u32) {
        let b = if self.big { v.to_be_bytes() } else { v.to_le_bytes() };
        self.bytes.extend_from_slice(&b);
    }

    fn pad(&mut self) {
        while self.bytes.len() % 8 != 0 {
            self.bytes.push(0);
        }
    }

    fn value(&mut self, stored: Stored, v: f64) {
        macro_rules! put {
            ($x:expr) => {{
                let x = $x;
                let b = if self.big { x.to_be_bytes() } else { x.to_le_bytes() };
                self.bytes.extend_from_slice(&b);
            }};
        }
        match stored {
            Stored::Double => put!(v),
            Stored::Single => put!(v as f32),
            Stored::U8 => self.bytes.push(v as u8),
            Stored::I16 => put!(v as i16),
            Stored::I32 => put!(v as i32),
        }
    }

    /// A sub-element: tag (type, byte count) and data padded to 8 bytes; a name of at most
    /// 4 bytes in the small format, as MATLAB writes it.
    fn element(&mut self, ty: u32, data: &[u8], small_ok: bool) {
        if small_ok && data.len() <= 4 {
            let word = ((data.len() as u32) << 16) | ty;
            self.u32(word);
            let mut inline = [0u8; 4];
            inline[..data.len()].copy_from_slice(data);
            self.bytes.extend_from_slice(&inline);
            return;
        }
        self.u32(ty);
        self.u32(data.len() as u32);
        self.bytes.extend_from_slice(data);
        self.pad();
    }

    fn numbers(&mut self, stored: Stored, values: &[f64]) {
        let size = match stored {
            Stored::Double => 8,
            Stored::Single | Stored::I32 => 4,
            Stored::I16 => 2,
            Stored::U8 => 1,
        };
        let n = values.len() * size;
        // data of at most 4 bytes in the small element format, as MATLAB writes it
        if n <= 4 {
            self.u32(((n as u32) << 16) | stored.code());
            let start = self.bytes.len();
            for &v in values {
                self.value(stored, v);
            }
            self.bytes.resize(start + 4, 0);
            return;
        }
        self.u32(stored.code());
        self.u32(n as u32);
        for &v in values {
            self.value(stored, v);
        }
        self.pad();
    }
}

/// The bytes of one miMATRIX element for `var`.
fn matrix(var: &Var, big: bool) -> Vec<u8> {
    let mut body = Out { big, bytes: Vec::new() };
    let flags = u32::from(var.class) | if var.imag.is_some() { 0x800 } else { 0 };
    let mut f = Out { big, bytes: Vec::new() };
    f.u32(flags);
    f.u32(0);
    body.element(6, &f.bytes, false);
    let mut d = Out { big, bytes: Vec::new() };
    d.u32(var.dims[0] as u32);
    d.u32(var.dims[1] as u32);
    body.element(5, &d.bytes, false);
    body.element(1, var.name.as_bytes(), true);
    match var.class {
        // char: UTF-16 code units in miUINT16; cell and struct: no numeric part (empty here)
        4 => {
            let units: Vec<u8> = var.values.iter().flat_map(|&v| {
                let u = v as u16;
                if big { u.to_be_bytes() } else { u.to_le_bytes() }
            }).collect();
            body.element(4, &units, false);
        }
        1 | 2 => {}
        _ => {
            body.numbers(var.stored, var.values);
            if let Some(im) = var.imag {
                body.numbers(var.stored, im);
            }
        }
    }
    let mut out = Out { big, bytes: Vec::new() };
    out.u32(14);
    out.u32(body.bytes.len() as u32);
    out.bytes.extend_from_slice(&body.bytes);
    out.bytes
}

/// The whole file's bytes.
pub fn mat_bytes(vars: &[Var], compressed: bool, big: bool) -> Vec<u8> {
    let mut out = Out { big, bytes: Vec::new() };
    let mut text = b"MATLAB 5.0 MAT-file, Platform: handsyn tests, Created on: Thu Dec 17 2026".to_vec();
    text.resize(116, b' ');
    out.bytes.extend_from_slice(&text);
    out.bytes.extend_from_slice(&[0u8; 8]);
    let version: u16 = 0x0100;
    out.bytes.extend_from_slice(&if big { version.to_be_bytes() } else { version.to_le_bytes() });
    out.bytes.extend_from_slice(if big { b"MI" } else { b"IM" });
    for v in vars {
        let m = matrix(v, big);
        if compressed {
            let mut z = flate2::write::ZlibEncoder::new(Vec::new(), flate2::Compression::default());
            z.write_all(&m).unwrap();
            let z = z.finish().unwrap();
            out.u32(15);
            out.u32(z.len() as u32);
            out.bytes.extend_from_slice(&z);
        } else {
            out.bytes.extend_from_slice(&m);
        }
    }
    out.bytes
}

pub fn write_mat(path: &Path, vars: &[Var], compressed: bool, big: bool) {
    std::fs::write(path, mat_bytes(vars, compressed, big)).unwrap();
}
