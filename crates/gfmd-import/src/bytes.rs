//! Little-endian and big-endian readers over a byte slice that report truncation instead of
//! panicking, shared by the binary formats.

use gfmd::error::{Error, Result};

/// Little-endian reader over a byte slice that reports truncation instead of panicking.
pub(crate) struct Bytes<'a> {
    data: &'a [u8],
    pub(crate) pos: usize,
}

impl<'a> Bytes<'a> {
    pub(crate) fn new(data: &'a [u8]) -> Self {
        Bytes { data, pos: 0 }
    }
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
    pub(crate) fn u16(&mut self) -> Result<u16> {
        Ok(u16::from_le_bytes(self.take(2)?.try_into().unwrap_or_default()))
    }
    pub(crate) fn i32(&mut self) -> Result<i32> {
        Ok(i32::from_le_bytes(self.take(4)?.try_into().unwrap_or_default()))
    }
    pub(crate) fn u32(&mut self) -> Result<u32> {
        Ok(u32::from_le_bytes(self.take(4)?.try_into().unwrap_or_default()))
    }
    pub(crate) fn f32(&mut self) -> Result<f64> {
        Ok(f32::from_le_bytes(self.take(4)?.try_into().unwrap_or_default()) as f64)
    }
    pub(crate) fn f64(&mut self) -> Result<f64> {
        Ok(f64::from_le_bytes(self.take(8)?.try_into().unwrap_or_default()))
    }
    pub(crate) fn text(&mut self, n: usize) -> Result<String> {
        Ok(String::from_utf8_lossy(self.take(n)?)
            .trim_matches(|c: char| c == '\0' || c.is_whitespace())
            .to_string())
    }
}

/// `count` values of a stored type, little-endian, with the type's "undefined" marker → NaN.
pub(crate) fn values(
    b: &mut Bytes,
    count: usize,
    kind: char,
    invalid_int: Option<i64>,
) -> Result<Vec<f64>> {
    let size = match kind {
        'I' => 2,
        'L' | 'F' => 4,
        'D' => 8,
        _ => return Err(Error::input(format!("unsupported data type '{kind}'"))),
    };
    let raw =
        b.take(count.checked_mul(size).ok_or_else(|| Error::input("grid size overflows"))?)?;
    Ok(raw
        .chunks_exact(size)
        .map(|c| {
            let (v, int) = match kind {
                'I' => {
                    let v = i16::from_le_bytes([c[0], c[1]]) as i64;
                    (v as f64, Some(v))
                }
                'L' => {
                    let v = i32::from_le_bytes([c[0], c[1], c[2], c[3]]) as i64;
                    (v as f64, Some(v))
                }
                'F' => (f32::from_le_bytes([c[0], c[1], c[2], c[3]]) as f64, None),
                _ => (f64::from_le_bytes(c.try_into().unwrap_or_default()), None),
            };
            if int.is_some() && int == invalid_int {
                f64::NAN
            } else {
                v
            }
        })
        .collect())
}

pub(crate) fn be_u16(b: &[u8], at: usize) -> Result<u16> {
    b.get(at..at + 2)
        .map(|s| u16::from_be_bytes([s[0], s[1]]))
        .ok_or_else(|| Error::input("truncated MetroPro header"))
}
pub(crate) fn be_u32(b: &[u8], at: usize) -> Result<u32> {
    b.get(at..at + 4)
        .map(|s| u32::from_be_bytes([s[0], s[1], s[2], s[3]]))
        .ok_or_else(|| Error::input("truncated MetroPro header"))
}
pub(crate) fn be_f32(b: &[u8], at: usize) -> Result<f64> {
    be_u32(b, at).map(|v| f32::from_bits(v) as f64)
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
