//! A small reader of TIFF directories (IFDs), for the TIFF-based instrument formats: the header,
//! the chain of IFDs and each tag's values, every offset checked against the file. Pixel data
//! are not decoded here; a format reads the strips or private tags it needs.

use super::bytes::{Bytes, Order};
use gfmd::error::{Error, Result};

/// At most this many IFDs are followed (a corrupt chain stops there).
const MAX_IFDS: usize = 4096;

/// Whether `b` starts like a classic TIFF ("II*\0" or "MM\0*").
pub(crate) fn is_tiff(b: &[u8]) -> bool {
    b.starts_with(b"II*\0") || b.starts_with(b"MM\0*")
}

/// One tag of an IFD: where its values are in the file.
#[derive(Clone, Debug)]
pub(crate) struct Entry {
    /// Tag number (256 ImageWidth, …, 50432 and up private).
    pub tag: u16,
    /// TIFF field type (1 BYTE, 2 ASCII, 3 SHORT, 4 LONG, 5 RATIONAL, 7 UNDEFINED, 11 FLOAT,
    /// 12 DOUBLE, …).
    pub kind: u16,
    /// Number of values.
    pub count: u32,
    /// Offset of the values' bytes in the file.
    pub at: usize,
    /// Length of the values' bytes.
    pub len: usize,
}

/// A TIFF file's directories.
pub(crate) struct Tiff<'a> {
    data: &'a [u8],
    order: Order,
    /// The IFDs in chain order, each its entries in file order.
    pub ifds: Vec<Vec<Entry>>,
}

/// Bytes per value of a TIFF field type; None for a type not known.
fn type_size(kind: u16) -> Option<usize> {
    Some(match kind {
        1 | 2 | 6 | 7 => 1,
        3 | 8 => 2,
        4 | 9 | 11 | 13 => 4,
        5 | 10 | 12 | 16 | 17 | 18 => 8,
        _ => return None,
    })
}

impl<'a> Tiff<'a> {
    /// Parse the header and the chain of IFDs.
    pub(crate) fn parse(data: &'a [u8]) -> Result<Tiff<'a>> {
        if !is_tiff(data) {
            return Err(Error::input("not a TIFF file (no II*/MM* header)"));
        }
        let order = if data[0] == b'M' { Order::Big } else { Order::Little };
        let mut t = Tiff { data, order, ifds: Vec::new() };
        let mut next = t.u32_at(4)? as usize;
        // Where each directory lies (start → end): directories that overlap, or a chain that
        // comes back, would let a small file list the same bytes as entries again and again.
        let mut extents = std::collections::BTreeMap::new();
        while next != 0 {
            if t.ifds.len() >= MAX_IFDS {
                return Err(Error::input(format!(
                    "a TIFF of more than {MAX_IFDS} directories: corrupt file"
                )));
            }
            let n = t.u16_at(next)? as usize;
            let end = next + 2 + 12 * n + 4;
            if end > data.len() {
                return Err(Error::input(format!(
                    "truncated: the TIFF directory at offset {next} of {n} entries ends beyond the \
                     file's {} bytes",
                    data.len()
                )));
            }
            let before = extents.range(..=next).next_back().filter(|(_, &e)| e > next);
            let after = extents.range(next..end).next();
            if let Some((&at, _)) = before.or(after) {
                return Err(Error::input(format!(
                    "the TIFF directory at offset {next} overlaps the one at {at} (a loop or \
                     overlapping directories): corrupt file"
                )));
            }
            extents.insert(next, end);
            let mut entries = Vec::with_capacity(n);
            for i in 0..n {
                let e = next + 2 + 12 * i;
                let (tag, kind, count) = (t.u16_at(e)?, t.u16_at(e + 2)?, t.u32_at(e + 4)?);
                // A type not known: its values cannot be located; it is passed over.
                let Some(size) = type_size(kind) else { continue };
                let len = (count as usize).checked_mul(size).ok_or_else(|| {
                    Error::input(format!("TIFF tag {tag}: {count} values overflow"))
                })?;
                let at = if len <= 4 { e + 8 } else { t.u32_at(e + 8)? as usize };
                if at.checked_add(len).is_none_or(|end| end > data.len()) {
                    return Err(Error::input(format!(
                        "truncated: TIFF tag {tag} has {len} bytes at offset {at}, the file has {}",
                        data.len()
                    )));
                }
                entries.push(Entry { tag, kind, count, at, len });
            }
            next = t.u32_at(next + 2 + 12 * n)? as usize;
            t.ifds.push(entries);
        }
        Ok(t)
    }

    /// The entry of `tag` in IFD `ifd`.
    pub(crate) fn entry(&self, ifd: usize, tag: u16) -> Option<&Entry> {
        self.ifds.get(ifd)?.iter().find(|e| e.tag == tag)
    }

    /// The bytes of an entry's values (as stored: byte order not applied).
    pub(crate) fn bytes(&self, e: &Entry) -> &'a [u8] {
        &self.data[e.at..e.at + e.len]
    }

    /// The first value of an unsigned integer tag (BYTE, SHORT, LONG).
    pub(crate) fn uint(&self, ifd: usize, tag: u16) -> Option<u64> {
        let e = self.entry(ifd, tag)?;
        if e.count == 0 {
            return None;
        }
        match e.kind {
            1 | 7 => Some(self.data[e.at] as u64),
            3 => self.u16_at(e.at).ok().map(u64::from),
            4 | 13 => self.u32_at(e.at).ok().map(u64::from),
            _ => None,
        }
    }

    /// The first value of an integer tag, signed or not (BYTE, SHORT, LONG, SBYTE, SSHORT,
    /// SLONG).
    pub(crate) fn int(&self, ifd: usize, tag: u16) -> Option<i64> {
        let e = self.entry(ifd, tag)?;
        if e.count == 0 {
            return None;
        }
        match e.kind {
            6 => Some(self.data[e.at] as i8 as i64),
            8 => self.u16_at(e.at).ok().map(|v| v as i16 as i64),
            9 => self.u32_at(e.at).ok().map(|v| v as i32 as i64),
            _ => self.uint(ifd, tag).map(|v| v as i64),
        }
    }

    /// Every value of an unsigned integer tag (SHORT or LONG), e.g. the strip offsets; the
    /// count is bounded by the file, as the entry's bytes lie in it.
    pub(crate) fn uints(&self, ifd: usize, tag: u16) -> Option<Vec<u64>> {
        let e = self.entry(ifd, tag)?;
        (0..e.count as usize)
            .map(|i| match e.kind {
                3 => self.u16_at(e.at + 2 * i).ok().map(u64::from),
                4 | 13 => self.u32_at(e.at + 4 * i).ok().map(u64::from),
                _ => None,
            })
            .collect()
    }

    /// The first value of a FLOAT or DOUBLE tag (or of an integer tag, as a number).
    pub(crate) fn float(&self, ifd: usize, tag: u16) -> Option<f64> {
        let e = self.entry(ifd, tag)?;
        if e.count == 0 {
            return None;
        }
        match e.kind {
            11 => self.u32_at(e.at).ok().map(|v| f32::from_bits(v) as f64),
            12 => self.at(e.at).f64().ok(),
            _ => self.int(ifd, tag).map(|v| v as f64),
        }
    }

    /// The whole file.
    pub(crate) fn file(&self) -> &'a [u8] {
        self.data
    }

    /// One point of 2 or 4 bytes in the file's byte order, by the TIFF sample format (1
    /// unsigned, 2 signed, 3 float); NaN for a float that is not finite.
    pub(crate) fn sample(&self, b: &[u8], format: u64) -> f64 {
        let mut r = Bytes::with_order(b, self.order);
        let v = match (b.len(), format) {
            (2, 2) => r.i16().map(f64::from),
            (2, _) => r.u16().map(f64::from),
            (4, 2) => r.i32().map(f64::from),
            (4, 3) => r.f32(),
            (4, _) => r.u32().map(f64::from),
            _ => Ok(f64::NAN),
        }
        .unwrap_or(f64::NAN);
        if v.is_finite() {
            v
        } else {
            f64::NAN
        }
    }

    /// An ASCII tag's text, up to its first NUL.
    pub(crate) fn ascii(&self, ifd: usize, tag: u16) -> Option<String> {
        let e = self.entry(ifd, tag).filter(|e| e.kind == 2)?;
        let b = self.bytes(e);
        let b = b.split(|c| *c == 0).next().unwrap_or(b);
        Some(String::from_utf8_lossy(b).trim().to_string())
    }

    /// The file read in its byte order from `at`.
    fn at(&self, at: usize) -> Bytes<'a> {
        Bytes::with_order(self.data, self.order).at(at)
    }

    fn u16_at(&self, at: usize) -> Result<u16> {
        self.at(at).u16()
    }

    fn u32_at(&self, at: usize) -> Result<u32> {
        self.at(at).u32()
    }
}
