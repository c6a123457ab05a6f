//! The `.npy` reader every tool uses: one strict parser of the header numpy writes, a check of
//! the size it declares against the bytes present before anything is allocated, and the
//! conversion of the data to float64 or to uint32 labels.
//!
//! A header is the Python dict literal `{'descr': '<f8', 'fortran_order': False, 'shape': (6, 5), }`
//! padded with spaces and a newline: the three keys once each, in any order, quoted with `'` or
//! `"`. `descr` is a plain numeric type (float32, float64, integers of 1 to 8 bytes, either byte
//! order); structured and text types are refused. Every refusal is one line naming what is
//! wrong.

use crate::error::{Error, Result};
use ndarray::{Array2, ShapeBuilder};
use std::io::Read;

/// The kind of number an array holds.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Kind {
    /// IEEE floating point (`f4`, `f8`).
    Float,
    /// Two's complement signed integers (`i1` … `i8`).
    Signed,
    /// Unsigned integers (`u1` … `u8`).
    Unsigned,
}

/// The element type a header's `descr` names.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Dtype {
    /// Float, signed or unsigned.
    pub kind: Kind,
    /// Bytes per element.
    pub size: usize,
    /// Whether the bytes are stored most significant first.
    pub big_endian: bool,
}

/// What a `.npy` header declares.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct Header {
    /// The element type.
    pub dtype: Dtype,
    /// Whether the data are stored column by column.
    pub fortran_order: bool,
    /// The array's shape, outermost axis first.
    pub shape: Vec<u64>,
    /// Bytes before the data: magic, version, length and the header text.
    pub data_start: u64,
}

impl Header {
    /// Bytes of data the header declares, `None` beyond 2⁶⁴.
    pub fn data_bytes(&self) -> Option<u64> {
        self.shape.iter().try_fold(self.dtype.size as u64, |acc, &d| acc.checked_mul(d))
    }
}

/// The longest header text accepted (numpy writes well under a kilobyte).
const MAX_HEADER: u64 = 1 << 16;

fn bad(what: impl std::fmt::Display) -> Error {
    Error::input(format!("not a readable .npy array: {what}"))
}

fn io(e: std::io::Error) -> Error {
    Error::Io { what: "cannot read".into(), path: None, source: e }
}

/// Read as many bytes as fill `buf`, or fewer at the end of the input; the count read.
fn read_full(r: &mut impl Read, buf: &mut [u8]) -> Result<usize> {
    let mut n = 0;
    while n < buf.len() {
        match r.read(&mut buf[n..]) {
            Ok(0) => break,
            Ok(k) => n += k,
            Err(e) if e.kind() == std::io::ErrorKind::Interrupted => {}
            Err(e) => return Err(io(e)),
        }
    }
    Ok(n)
}

/// Read and check the magic, version and header of a `.npy`. `total` is the input's size when
/// it is known (a regular file); the data the header declares must then be exactly what follows.
pub fn read_header(r: &mut impl Read, total: Option<u64>) -> Result<Header> {
    let mut head = [0u8; 8];
    if read_full(r, &mut head)? < 8 || &head[..6] != b"\x93NUMPY" {
        return Err(bad("it does not start with the .npy magic \\x93NUMPY"));
    }
    let (len, start) = match head[6] {
        1 => {
            let mut l = [0u8; 2];
            if read_full(r, &mut l)? < 2 {
                return Err(bad("the file ends inside the header length"));
            }
            (u16::from_le_bytes(l) as u64, 10u64)
        }
        2 | 3 => {
            let mut l = [0u8; 4];
            if read_full(r, &mut l)? < 4 {
                return Err(bad("the file ends inside the header length"));
            }
            (u32::from_le_bytes(l) as u64, 12u64)
        }
        v => return Err(bad(format!("format version {v} (1, 2 and 3 are read)"))),
    };
    if len > MAX_HEADER {
        return Err(bad(format!("its header claims {len} bytes (at most {MAX_HEADER} are read)")));
    }
    if let Some(total) = total {
        if start + len > total {
            return Err(bad(format!("its header claims {len} bytes, the file has {total} in all")));
        }
    }
    let mut text = vec![0u8; len as usize];
    if read_full(r, &mut text)? < text.len() {
        return Err(bad(format!("its header claims {len} bytes, the input ends before")));
    }
    let text = std::str::from_utf8(&text).map_err(|_| bad("its header is not text"))?;
    let (dtype, fortran_order, shape) = parse_dict(text).map_err(bad)?;
    let header = Header { dtype, fortran_order, shape, data_start: start + len };
    if let Some(total) = total {
        let have = total - header.data_start;
        match header.data_bytes() {
            Some(need) if need == have => {}
            Some(need) if need < have => {
                return Err(bad(format!(
                    "its header declares shape {} ({need} bytes), but {have} bytes of data follow",
                    shape_text(&header.shape)
                )))
            }
            need => {
                return Err(bad(format!(
                    "truncated: its header declares shape {} of {}-byte values ({}), but only {have} bytes of data follow",
                    shape_text(&header.shape),
                    header.dtype.size,
                    need.map_or("more than 2^64 bytes".to_string(), |n| format!("{n} bytes")),
                )))
            }
        }
    }
    Ok(header)
}

fn shape_text(shape: &[u64]) -> String {
    let dims: Vec<String> = shape.iter().map(u64::to_string).collect();
    match dims.len() {
        1 => format!("({},)", dims[0]),
        _ => format!("({})", dims.join(", ")),
    }
}

/// A cursor over the header text.
struct Text<'a> {
    s: &'a str,
    at: usize,
}

impl<'a> Text<'a> {
    fn rest(&self) -> &'a str {
        &self.s[self.at..]
    }
    fn skip_space(&mut self) {
        let r = self.rest();
        self.at += r.len() - r.trim_start().len();
    }
    fn eat(&mut self, c: char) -> bool {
        self.skip_space();
        if self.rest().starts_with(c) {
            self.at += c.len_utf8();
            true
        } else {
            false
        }
    }
    fn expect(&mut self, c: char, after: &str) -> std::result::Result<(), String> {
        if self.eat(c) {
            Ok(())
        } else {
            Err(format!("its header has no '{c}' {after}"))
        }
    }
    fn string(&mut self, what: &str) -> std::result::Result<&'a str, String> {
        self.skip_space();
        let quote = match self.rest().chars().next() {
            Some(q @ ('\'' | '"')) => q,
            _ => return Err(format!("its header has no quoted {what}")),
        };
        let body = &self.rest()[1..];
        let end =
            body.find(quote).ok_or_else(|| format!("its header's {what} has no closing quote"))?;
        let s = &body[..end];
        if s.contains('\\') {
            return Err(format!("its header's {what} has an escape"));
        }
        let start = self.at + 1;
        self.at = start + end + 1;
        Ok(&self.s[start..start + end])
    }
    fn word(&mut self) -> &'a str {
        self.skip_space();
        let r = self.rest();
        let n = r.find(|c: char| !(c.is_ascii_alphanumeric() || c == '_')).unwrap_or(r.len());
        let start = self.at;
        self.at += n;
        &self.s[start..start + n]
    }
}

fn parse_dict(s: &str) -> std::result::Result<(Dtype, bool, Vec<u64>), String> {
    let mut t = Text { s, at: 0 };
    t.expect('{', "at its start")?;
    let (mut descr, mut fortran, mut shape) = (None, None, None);
    loop {
        if t.eat('}') {
            break;
        }
        let key = t.string("key")?;
        t.expect(':', &format!("after the key '{key}'"))?;
        let slot_taken = match key {
            "descr" => descr.is_some(),
            "fortran_order" => fortran.is_some(),
            "shape" => shape.is_some(),
            other => return Err(format!("its header has an unknown key '{other}'")),
        };
        if slot_taken {
            return Err(format!("its header has the key '{key}' twice"));
        }
        match key {
            "descr" => {
                t.skip_space();
                if t.rest().starts_with('[') {
                    return Err("its descr is a structured type (a list of fields); \
                                only plain float and integer arrays are read"
                        .into());
                }
                descr = Some(parse_descr(t.string("descr")?)?);
            }
            "fortran_order" => {
                fortran = Some(match t.word() {
                    "True" => true,
                    "False" => false,
                    w => return Err(format!("its fortran_order is '{w}', not True or False")),
                });
            }
            _ => shape = Some(parse_shape(&mut t)?),
        }
        if !t.eat(',') {
            t.expect('}', "closing it")?;
            break;
        }
    }
    if !t.rest().trim().is_empty() {
        return Err("its header has text after the closing '}'".into());
    }
    let missing = |k: &str| format!("its header has no '{k}'");
    Ok((
        descr.ok_or_else(|| missing("descr"))?,
        fortran.ok_or_else(|| missing("fortran_order"))?,
        shape.ok_or_else(|| missing("shape"))?,
    ))
}

fn parse_shape(t: &mut Text) -> std::result::Result<Vec<u64>, String> {
    t.expect('(', "opening the shape")?;
    let mut dims = Vec::new();
    loop {
        if t.eat(')') {
            return Ok(dims);
        }
        let w = t.word();
        let digits = w.strip_suffix('L').unwrap_or(w);
        if digits.is_empty() || !digits.bytes().all(|b| b.is_ascii_digit()) {
            return Err(format!("its shape has '{w}' where a size belongs"));
        }
        dims.push(
            digits.parse::<u64>().map_err(|_| format!("its shape has the size {w}, too large"))?,
        );
        if !t.eat(',') {
            t.expect(')', "closing the shape")?;
            return Ok(dims);
        }
    }
}

fn parse_descr(d: &str) -> std::result::Result<Dtype, String> {
    let unsupported = || format!("its dtype '{d}' is not read: float32, float64 and integers are");
    let (order, rest) = match d.chars().next() {
        Some(c @ ('<' | '>' | '|' | '=')) => (c, &d[1..]),
        _ => ('=', d),
    };
    let big_endian = match order {
        '>' => true,
        '<' => false,
        _ => cfg!(target_endian = "big"),
    };
    let mut chars = rest.chars();
    let kind = match chars.next() {
        Some('f') => Kind::Float,
        Some('i') => Kind::Signed,
        Some('u') => Kind::Unsigned,
        _ => return Err(unsupported()),
    };
    let size: usize = chars.as_str().parse().map_err(|_| unsupported())?;
    let fits = match kind {
        Kind::Float => matches!(size, 4 | 8),
        _ => matches!(size, 1 | 2 | 4 | 8),
    };
    if !fits {
        return Err(unsupported());
    }
    Ok(Dtype { kind, size, big_endian })
}

/// One element as read, before conversion.
enum Value {
    Float(f64),
    Signed(i64),
    Unsigned(u64),
}

fn bytes<const N: usize>(c: &[u8], big_endian: bool) -> [u8; N] {
    let mut a = [0u8; N];
    a.copy_from_slice(c);
    if big_endian != cfg!(target_endian = "big") {
        a.reverse();
    }
    a
}

fn element(c: &[u8], d: Dtype) -> Value {
    let be = d.big_endian;
    match (d.kind, d.size) {
        (Kind::Float, 4) => Value::Float(f32::from_ne_bytes(bytes(c, be)) as f64),
        (Kind::Float, _) => Value::Float(f64::from_ne_bytes(bytes(c, be))),
        (Kind::Signed, 1) => Value::Signed(c[0] as i8 as i64),
        (Kind::Signed, 2) => Value::Signed(i16::from_ne_bytes(bytes(c, be)) as i64),
        (Kind::Signed, 4) => Value::Signed(i32::from_ne_bytes(bytes(c, be)) as i64),
        (Kind::Signed, _) => Value::Signed(i64::from_ne_bytes(bytes(c, be))),
        (Kind::Unsigned, 1) => Value::Unsigned(c[0] as u64),
        (Kind::Unsigned, 2) => Value::Unsigned(u16::from_ne_bytes(bytes(c, be)) as u64),
        (Kind::Unsigned, 4) => Value::Unsigned(u32::from_ne_bytes(bytes(c, be)) as u64),
        (Kind::Unsigned, _) => Value::Unsigned(u64::from_ne_bytes(bytes(c, be))),
    }
}

/// Read a whole 2D `.npy` from `r`, converting each element with `convert`. The size the header
/// declares is checked against `total` (when known) before the array is allocated; without it
/// the array grows only as data arrive.
fn read_2d<T>(
    mut r: impl Read,
    total: Option<u64>,
    convert: impl Fn(Value) -> Result<T>,
) -> Result<Array2<T>> {
    let h = read_header(&mut r, total)?;
    let &[ny, nx] = h.shape.as_slice() else {
        return Err(bad(format!(
            "its shape {} has {} axes; a field has two, (ny, nx)",
            shape_text(&h.shape),
            h.shape.len()
        )));
    };
    let need = h.data_bytes().filter(|n| usize::try_from(*n).is_ok()).ok_or_else(|| {
        bad(format!("its shape {} is larger than memory can address", shape_text(&h.shape)))
    })?;
    let count = (need / h.dtype.size as u64) as usize;
    let mut values = Vec::new();
    if total.is_some() {
        values.reserve_exact(count);
    }
    const CHUNK: usize = 1 << 13;
    let size = h.dtype.size;
    let mut buf = vec![0u8; CHUNK * size];
    let mut left = count;
    while left > 0 {
        let k = left.min(CHUNK);
        let got = read_full(&mut r, &mut buf[..k * size])?;
        if got < k * size {
            return Err(bad(format!(
                "truncated: its header declares shape {} ({need} bytes of data), the input ends before",
                shape_text(&h.shape)
            )));
        }
        for c in buf[..k * size].chunks_exact(size) {
            values.push(convert(element(c, h.dtype))?);
        }
        left -= k;
    }
    if total.is_none() && read_full(&mut r, &mut [0u8; 1])? > 0 {
        return Err(bad(format!(
            "more data follow than its header declares (shape {})",
            shape_text(&h.shape)
        )));
    }
    let (ny, nx) = (ny as usize, nx as usize);
    let a = if h.fortran_order {
        Array2::from_shape_vec((ny, nx).f(), values)
    } else {
        Array2::from_shape_vec((ny, nx), values)
    };
    a.map_err(bad)
}

/// Read a 2D `.npy` as float64: float32 and integers are converted, int64 and uint64 only when
/// every value is within ±2⁵³ (exactly representable). `total` is the input's size if known.
pub fn read_f64(r: impl Read, total: Option<u64>) -> Result<Array2<f64>> {
    const EXACT: u64 = 1 << 53;
    read_2d(r, total, |v| match v {
        Value::Float(f) => Ok(f),
        Value::Signed(i) if i.unsigned_abs() <= EXACT => Ok(i as f64),
        Value::Unsigned(u) if u <= EXACT => Ok(u as f64),
        _ => Err(Error::input(
            "integer values beyond 2^53 cannot be converted to float64 without loss",
        )),
    })
}

/// Read a 2D integer `.npy` as uint32 labels; a float array, or a value that does not fit, is
/// refused. `total` is the input's size if known.
pub fn read_u32(r: impl Read, total: Option<u64>) -> Result<Array2<u32>> {
    read_2d(r, total, |v| match v {
        Value::Float(_) => Err(Error::input(
            "labels must be an integer .npy array (uint32); this one holds floats",
        )),
        Value::Signed(i) => {
            u32::try_from(i).map_err(|_| Error::input(format!("label {i} does not fit in uint32")))
        }
        Value::Unsigned(u) => {
            u32::try_from(u).map_err(|_| Error::input(format!("label {u} does not fit in uint32")))
        }
    })
}

/// Write the header of a C-order `.npy` of `descr` ('<u4', '<f8') and `shape`, byte for byte
/// as `ndarray-npy` writes it (format 1.0, the dict padded with spaces to a multiple of 64
/// bytes, a newline last), so that data written after it row by row make the same file as a
/// whole array written at once.
pub fn write_header(
    w: &mut dyn std::io::Write,
    descr: &str,
    shape: &[usize],
) -> std::io::Result<()> {
    let dims: Vec<String> = shape.iter().map(usize::to_string).collect();
    let shape = match dims.len() {
        1 => format!("({},)", dims[0]),
        _ => format!("({})", dims.join(", ")),
    };
    let dict = format!("{{'descr': '{descr}', 'fortran_order': False, 'shape': {shape}}}");
    // Magic (6), version (2), length (2), the dict and the newline, padded up to the next
    // multiple of 64 (64 more when it is one already, as ndarray-npy computes it).
    let unpadded = 10 + dict.len() + 1;
    let total = unpadded + (64 - unpadded % 64);
    let len = u16::try_from(total - 10)
        .map_err(|_| std::io::Error::other("a .npy header longer than format 1.0 holds"))?;
    let mut out = Vec::with_capacity(total);
    out.extend_from_slice(b"\x93NUMPY\x01\x00");
    out.extend_from_slice(&len.to_le_bytes());
    out.extend_from_slice(dict.as_bytes());
    out.resize(total - 1, b' ');
    out.push(b'\n');
    w.write_all(&out)
}
