//! Numbers of either byte order at checked offsets of a byte slice, for the formats whose byte
//! order is the writer's (Igor binary waves) or fixed big-endian (NetCDF classic).

use gfmd::error::{Error, Result};

/// A byte slice read in one byte order; every read is bounds-checked and reports truncation.
#[derive(Clone, Copy)]
pub(crate) struct Endian<'a> {
    pub(crate) data: &'a [u8],
    /// Big-endian when true, little-endian otherwise.
    pub(crate) big: bool,
}

impl<'a> Endian<'a> {
    /// The `n` bytes at `at`, or an error saying the file is too short.
    pub(crate) fn slice(&self, at: usize, n: usize) -> Result<&'a [u8]> {
        at.checked_add(n).and_then(|end| self.data.get(at..end)).ok_or_else(|| {
            Error::input(format!(
                "truncated: needs {n} bytes at offset {at}, the file has {}",
                self.data.len()
            ))
        })
    }
    fn array<const N: usize>(&self, at: usize) -> Result<[u8; N]> {
        let mut a: [u8; N] = self.slice(at, N)?.try_into().unwrap_or([0; N]);
        if self.big != cfg!(target_endian = "big") {
            a.reverse();
        }
        Ok(a)
    }
    pub(crate) fn i16(&self, at: usize) -> Result<i16> {
        Ok(i16::from_ne_bytes(self.array(at)?))
    }
    pub(crate) fn u16(&self, at: usize) -> Result<u16> {
        Ok(u16::from_ne_bytes(self.array(at)?))
    }
    pub(crate) fn i32(&self, at: usize) -> Result<i32> {
        Ok(i32::from_ne_bytes(self.array(at)?))
    }
    pub(crate) fn u32(&self, at: usize) -> Result<u32> {
        Ok(u32::from_ne_bytes(self.array(at)?))
    }
    pub(crate) fn i64(&self, at: usize) -> Result<i64> {
        Ok(i64::from_ne_bytes(self.array(at)?))
    }
    pub(crate) fn u64(&self, at: usize) -> Result<u64> {
        Ok(u64::from_ne_bytes(self.array(at)?))
    }
    pub(crate) fn f64(&self, at: usize) -> Result<f64> {
        Ok(f64::from_ne_bytes(self.array(at)?))
    }

    /// `count` numbers of `kind` from `at`, as f64; the whole block is checked against the file
    /// before anything is allocated.
    pub(crate) fn numbers(&self, at: usize, count: usize, kind: Number) -> Result<Vec<f64>> {
        let size = kind.size();
        let n = count.checked_mul(size).ok_or_else(|| Error::input("data size overflows"))?;
        let raw = self.slice(at, n)?;
        let e = Endian { data: raw, big: self.big };
        (0..count).map(|k| e.number(k * size, kind)).collect()
    }

    /// One number of `kind` at `at`, as f64.
    pub(crate) fn number(&self, at: usize, kind: Number) -> Result<f64> {
        Ok(match kind {
            Number::I8 => self.slice(at, 1)?[0] as i8 as f64,
            Number::U8 => self.slice(at, 1)?[0] as f64,
            Number::I16 => self.i16(at)? as f64,
            Number::U16 => self.u16(at)? as f64,
            Number::I32 => self.i32(at)? as f64,
            Number::U32 => self.u32(at)? as f64,
            Number::I64 => self.i64(at)? as f64,
            Number::U64 => self.u64(at)? as f64,
            Number::F32 => f32::from_bits(self.u32(at)?) as f64,
            Number::F64 => self.f64(at)?,
        })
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
