//! Microsoft Compound File Binary (OLE) containers: the streams of a file, by name.
//!
//! The layout follows Microsoft's public [MS-CFB] specification: a 512-byte header, sectors of
//! 512 or 4096 bytes chained by a file allocation table (FAT), a directory of 128-byte entries,
//! and a mini stream of 64-byte sectors (chained by the mini FAT) for streams below the cutoff.

use super::bytes::Bytes;
use gfmd::error::{Error, Result};

/// The signature an OLE file begins with.
pub(crate) const SIGNATURE: &[u8] = b"\xd0\xcf\x11\xe0\xa1\xb1\x1a\xe1";

const END_OF_CHAIN: u32 = 0xffff_fffe;
const FREE: u32 = 0xffff_ffff;

/// A stream or storage of the directory.
struct Entry {
    name: String,
    kind: u8,
    start: u32,
    size: u64,
}

/// An opened OLE file: its allocation tables and directory.
pub(crate) struct Ole<'a> {
    data: &'a [u8],
    sector: usize,
    mini_sector: usize,
    cutoff: u64,
    fat: Vec<u32>,
    mini_fat: Vec<u32>,
    entries: Vec<Entry>,
    mini_stream: Vec<u8>,
}

fn u32_at(b: &[u8], at: usize) -> Result<u32> {
    Bytes::new(b).at(at).u32().map_err(|_| Error::input("truncated OLE header"))
}

fn u16_at(b: &[u8], at: usize) -> Result<u16> {
    Bytes::new(b).at(at).u16().map_err(|_| Error::input("truncated OLE header"))
}

/// The little-endian u32s that fill `b` (a trailing part of one left out).
fn u32s(b: &[u8]) -> impl Iterator<Item = u32> + '_ {
    let mut r = Bytes::new(b);
    (0..b.len() / 4).map_while(move |_| r.u32().ok())
}

impl<'a> Ole<'a> {
    /// Read the header, the FAT, the directory, the mini FAT and the mini stream.
    pub(crate) fn open(data: &'a [u8]) -> Result<Ole<'a>> {
        if !data.starts_with(SIGNATURE) || data.len() < 512 {
            return Err(Error::input("not an OLE compound file (or one cut short)"));
        }
        let shift = u16_at(data, 0x1e)?;
        let mini_shift = u16_at(data, 0x20)?;
        if !(shift == 9 || shift == 12) || mini_shift != 6 {
            return Err(Error::input(format!(
                "OLE sector shifts {shift} and {mini_shift} (9 or 12, and 6 expected): corrupt file?"
            )));
        }
        let mut ole = Ole {
            data,
            sector: 1 << shift,
            mini_sector: 1 << mini_shift,
            cutoff: u32_at(data, 0x38)? as u64,
            fat: Vec::new(),
            mini_fat: Vec::new(),
            entries: Vec::new(),
            mini_stream: Vec::new(),
        };
        let fat_sectors = u32_at(data, 0x2c)? as usize;
        // The sectors of the FAT: 109 in the header, the rest in the chain of DIFAT sectors.
        let mut fat_ids: Vec<u32> = Vec::new();
        for k in 0..109 {
            fat_ids.push(u32_at(data, 0x4c + 4 * k)?);
        }
        let (mut difat, mut difat_count) = (u32_at(data, 0x44)?, u32_at(data, 0x48)? as usize);
        let per = ole.sector / 4;
        while difat != END_OF_CHAIN && difat != FREE && difat_count > 0 {
            if fat_ids.len() > data.len() / 4 {
                return Err(Error::input("OLE DIFAT chain loops: corrupt file"));
            }
            let s = ole.sector_data(difat)?;
            for k in 0..per - 1 {
                fat_ids.push(u32_at(s, 4 * k)?);
            }
            difat = u32_at(s, 4 * (per - 1))?;
            difat_count -= 1;
        }
        // No more FAT sectors than the file has: a list that names one sector again and again
        // must not make a table many times the file's size.
        let fat_sectors = fat_sectors.min(data.len() / ole.sector);
        for &id in fat_ids.iter().filter(|&&id| id != FREE).take(fat_sectors) {
            let s = ole.sector_data(id)?;
            ole.fat.extend(u32s(s));
        }
        let dir = ole.chain_bytes(u32_at(data, 0x30)?, None)?;
        for e in dir.chunks_exact(128) {
            let mut b = Bytes::new(e);
            let len = (u16_at(e, 64)? as usize).min(64);
            let units = (0..len / 2).map_while(|_| b.u16().ok());
            let name: String = char::decode_utf16(units)
                .map(|c| c.unwrap_or('\u{fffd}'))
                .take_while(|&c| c != '\0')
                .collect();
            let (start, mut size) = (u32_at(e, 116)?, b.at(120).u64()?);
            if shift == 9 {
                // Version 3 files keep only the low 32 bits.
                size &= 0xffff_ffff;
            }
            ole.entries.push(Entry { name, kind: e[66], start, size });
        }
        let root =
            ole.entries.first().filter(|e| e.kind == 5).ok_or_else(|| {
                Error::input("OLE directory without its root entry: corrupt file")
            })?;
        let (root_start, root_size) = (root.start, root.size);
        if root_size > 0 {
            ole.mini_stream = ole.chain_bytes(root_start, Some(root_size))?;
        }
        let mini_fat_start = u32_at(data, 0x3c)?;
        if mini_fat_start != END_OF_CHAIN && mini_fat_start != FREE {
            let bytes = ole.chain_bytes(mini_fat_start, None)?;
            ole.mini_fat = u32s(&bytes).collect();
        }
        Ok(ole)
    }

    /// The bytes of sector `id` (the last sector of a file may be short).
    fn sector_data(&self, id: u32) -> Result<&'a [u8]> {
        let start = (id as usize + 1)
            .checked_mul(self.sector)
            .filter(|&s| s < self.data.len())
            .ok_or_else(|| {
                Error::input(format!(
                    "truncated: OLE sector {id} lies beyond the end of the file ({} bytes)",
                    self.data.len()
                ))
            })?;
        Ok(&self.data[start..(start + self.sector).min(self.data.len())])
    }

    /// The sectors of a chain from `start`, in order, each visited once.
    fn chain(table: &[u32], start: u32) -> Result<Vec<u32>> {
        let mut ids = Vec::new();
        let mut seen = vec![false; table.len()];
        let mut id = start;
        while id != END_OF_CHAIN {
            if seen.get(id as usize).copied().unwrap_or(false) {
                return Err(Error::input("an OLE sector chain loops: corrupt file"));
            }
            if let Some(s) = seen.get_mut(id as usize) {
                *s = true;
            }
            ids.push(id);
            id = *table.get(id as usize).ok_or_else(|| {
                Error::input(format!(
                    "OLE sector {id} is not in its allocation table: corrupt file"
                ))
            })?;
        }
        Ok(ids)
    }

    /// A chain of regular sectors, cut to `size` bytes where given.
    fn chain_bytes(&self, start: u32, size: Option<u64>) -> Result<Vec<u8>> {
        let ids = Self::chain(&self.fat, start)?;
        let mut out = Vec::new();
        for id in ids {
            out.extend_from_slice(self.sector_data(id)?);
            if size.is_some_and(|n| out.len() as u64 >= n) {
                break;
            }
        }
        if let Some(n) = size {
            if (out.len() as u64) < n {
                return Err(Error::input(format!(
                    "truncated: an OLE stream of {n} bytes holds only {}",
                    out.len()
                )));
            }
            out.truncate(n as usize);
        }
        Ok(out)
    }

    /// The stream named `name` (case-insensitive, as the format compares names), if any.
    pub(crate) fn stream(&self, name: &str) -> Option<Result<Vec<u8>>> {
        let e = self.entries.iter().find(|e| e.kind == 2 && e.name.eq_ignore_ascii_case(name))?;
        if e.size >= self.cutoff {
            return Some(self.chain_bytes(e.start, Some(e.size)));
        }
        let read = || -> Result<Vec<u8>> {
            let mut out = Vec::new();
            for id in Self::chain(&self.mini_fat, e.start)? {
                let at = id as usize * self.mini_sector;
                let s = self.mini_stream.get(at..at + self.mini_sector).ok_or_else(|| {
                    Error::input(format!("OLE mini sector {id} lies beyond the mini stream"))
                })?;
                out.extend_from_slice(s);
                if out.len() as u64 >= e.size {
                    break;
                }
            }
            if (out.len() as u64) < e.size {
                return Err(Error::input(format!(
                    "truncated: the OLE stream '{name}' of {} bytes holds only {}",
                    e.size,
                    out.len()
                )));
            }
            out.truncate(e.size as usize);
            Ok(out)
        };
        Some(read())
    }
}
