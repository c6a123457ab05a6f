//! The one reader of binary numbers: a byte slice read in either byte order, every read
//! bounds-checked so that a short file is reported instead of panicking, shared by every binary
//! format. Sequential reads move [`Bytes::pos`]; a read at a given offset starts from
//! [`Bytes::at`].

use gfmd::error::{Error, Result};

/// The byte order of a file's numbers.
#[derive(Clone, Copy, Debug, PartialEq)]
pub(crate) enum Order {
    /// Least significant byte first (Intel).
    Little,
    /// Most significant byte first (Motorola, network order).
    Big,
}

/// A byte slice read in one byte order from a position that each read moves on.
#[derive(Clone)]
pub(crate) struct Bytes<'a> {
    data: &'a [u8],
    /// Offset of the next read.
    pub(crate) pos: usize,
    order: Order,
}

impl<'a> Bytes<'a> {
    /// Little-endian, from the start.
    pub(crate) fn new(data: &'a [u8]) -> Self {
        Bytes { data, pos: 0, order: Order::Little }
    }
    /// In `order`, from the start.
    pub(crate) fn with_order(data: &'a [u8], order: Order) -> Self {
        Bytes { data, pos: 0, order }
    }
    /// The same bytes in the same order, read from `pos` (which may lie beyond the end: the
    /// first read then reports the truncation).
    pub(crate) fn at(&self, pos: usize) -> Self {
        Bytes { data: self.data, pos, order: self.order }
    }
    /// The next `n` bytes, or an error that says the file is too short.
    pub(crate) fn take(&mut self, n: usize) -> Result<&'a [u8]> {
        let end = self.pos.checked_add(n).filter(|e| *e <= self.data.len()).ok_or_else(|| {
            Error::input(format!(
                "truncated: needs {n} bytes at offset {}, the file has {}",
                self.pos,
                self.data.len()
            ))
        })?;
        let s = &self.data[self.pos..end];
        self.pos = end;
        Ok(s)
    }
    pub(crate) fn skip(&mut self, n: usize) -> Result<()> {
        self.take(n).map(|_| ())
    }
    /// The length of the whole slice, read or not.
    pub(crate) fn size(&self) -> usize {
        self.data.len()
    }
    /// The bytes up to the next NUL, without it; the NUL is passed over.
    pub(crate) fn cstr(&mut self) -> Result<&'a [u8]> {
        let rest = self.data.get(self.pos..).unwrap_or_default();
        let end = rest.iter().position(|&c| c == 0).ok_or_else(|| {
            Error::input(format!("truncated: a string at offset {} without its end", self.pos))
        })?;
        self.pos += end + 1;
        Ok(&rest[..end])
    }
    /// The next `N` bytes in native order, ready for `from_ne_bytes`.
    fn array<const N: usize>(&mut self) -> Result<[u8; N]> {
        let mut a: [u8; N] = self.take(N)?.try_into().unwrap_or([0; N]);
        if (self.order == Order::Big) != cfg!(target_endian = "big") {
            a.reverse();
        }
        Ok(a)
    }
    pub(crate) fn i16(&mut self) -> Result<i16> {
        Ok(i16::from_ne_bytes(self.array()?))
    }
    pub(crate) fn u16(&mut self) -> Result<u16> {
        Ok(u16::from_ne_bytes(self.array()?))
    }
    pub(crate) fn i32(&mut self) -> Result<i32> {
        Ok(i32::from_ne_bytes(self.array()?))
    }
    pub(crate) fn u32(&mut self) -> Result<u32> {
        Ok(u32::from_ne_bytes(self.array()?))
    }
    pub(crate) fn i64(&mut self) -> Result<i64> {
        Ok(i64::from_ne_bytes(self.array()?))
    }
    pub(crate) fn u64(&mut self) -> Result<u64> {
        Ok(u64::from_ne_bytes(self.array()?))
    }
    /// A 32-bit float, widened.
    pub(crate) fn f32(&mut self) -> Result<f64> {
        Ok(f32::from_ne_bytes(self.array()?) as f64)
    }
    pub(crate) fn f64(&mut self) -> Result<f64> {
        Ok(f64::from_ne_bytes(self.array()?))
    }
    /// `n` bytes as text, NULs and white space trimmed from both ends.
    pub(crate) fn text(&mut self, n: usize) -> Result<String> {
        Ok(String::from_utf8_lossy(self.take(n)?)
            .trim_matches(|c: char| c == '\0' || c.is_whitespace())
            .to_string())
    }
    /// One number of `kind`, as f64.
    pub(crate) fn number(&mut self, kind: Number) -> Result<f64> {
        Ok(match kind {
            Number::I8 => self.take(1)?[0] as i8 as f64,
            Number::U8 => self.take(1)?[0] as f64,
            Number::I16 => self.i16()? as f64,
            Number::U16 => self.u16()? as f64,
            Number::I32 => self.i32()? as f64,
            Number::U32 => self.u32()? as f64,
            Number::I64 => self.i64()? as f64,
            Number::U64 => self.u64()? as f64,
            Number::F32 => self.f32()?,
            Number::F64 => self.f64()?,
        })
    }
    /// `count` numbers of `kind`, as f64; the whole block is checked against the file before
    /// anything is allocated.
    pub(crate) fn numbers(&mut self, count: usize, kind: Number) -> Result<Vec<f64>> {
        let n =
            count.checked_mul(kind.size()).ok_or_else(|| Error::input("data size overflows"))?;
        let mut block = Bytes::with_order(self.take(n)?, self.order);
        (0..count).map(|_| block.number(kind)).collect()
    }
}

/// A stored number type.
#[derive(Clone, Copy, Debug, PartialEq)]
pub(crate) enum Number {
    I8,
    U8,
    I16,
    U16,
    I32,
    U32,
    I64,
    U64,
    F32,
    F64,
}

impl Number {
    /// Bytes per number.
    pub(crate) fn size(self) -> usize {
        match self {
            Number::I8 | Number::U8 => 1,
            Number::I16 | Number::U16 => 2,
            Number::I32 | Number::U32 | Number::F32 => 4,
            Number::I64 | Number::U64 | Number::F64 => 8,
        }
    }
}

/// `count` values of a type named by its letter in SUR, SDF, TMD and X3P files (I: 16-bit,
/// L: 32-bit integers, F: 32-bit, D: 64-bit floats), in the reader's byte order, with the
/// integer `invalid_int` (the type's "undefined" marker) → NaN.
pub(crate) fn values(
    b: &mut Bytes,
    count: usize,
    kind: char,
    invalid_int: Option<i64>,
) -> Result<Vec<f64>> {
    let (number, integer) = match kind {
        'I' => (Number::I16, true),
        'L' => (Number::I32, true),
        'F' => (Number::F32, false),
        'D' => (Number::F64, false),
        _ => return Err(Error::input(format!("unsupported data type '{kind}'"))),
    };
    let n = count.checked_mul(number.size()).ok_or_else(|| Error::input("grid size overflows"))?;
    let mut block = Bytes::with_order(b.take(n)?, b.order);
    // An integer type's values are whole numbers below 2^31, exact as f64.
    let invalid = invalid_int.filter(|_| integer).map(|v| v as f64);
    (0..count)
        .map(|_| block.number(number).map(|v| if Some(v) == invalid { f64::NAN } else { v }))
        .collect()
}

/// A grid size read from a header, checked before anything is allocated for it.
pub(crate) fn dims<T: TryInto<i64> + Copy + std::fmt::Display>(
    nx: T,
    ny: T,
) -> Result<(usize, usize)> {
    let ok = |v: T| v.try_into().ok().filter(|v| (1..=1 << 20).contains(v));
    match (ok(nx), ok(ny)) {
        (Some(x), Some(y)) => Ok((x as usize, y as usize)),
        _ => Err(Error::input(format!("implausible grid size {nx}x{ny}"))),
    }
}
