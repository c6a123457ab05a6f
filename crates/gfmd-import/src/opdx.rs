//! Bruker Dektak OPDx ("VCA DATA" files of the Dektak XT stylus profilers).

use super::bytes::{dims, Bytes, Number};
use super::{grid, metres_per, positive, Format, Measured};
use gfmd::error::{Error, Result};
use serde_json::{Map, Value};
use std::collections::HashMap;

const MAGIC: &[u8] = b"VCA DATA\x01\x00\x00\x55";

pub(super) const FORMAT: Format = Format {
    name: "opdx",
    description: "Bruker Dektak OPDx (2-D maps; profiles are refused)",
    extensions: &["opdx"],
    detect: |b, _| b.starts_with(MAGIC),
    read: |b, _| opdx(b),
};

/// Nesting deeper than this is taken for a corrupt file (real files nest three or four deep).
const MAX_DEPTH: usize = 32;

/// One item of the file's tree, by its path ("/MetaData/DataKind").
#[derive(Clone, Debug)]
enum Item {
    Number(f64),
    Text(String),
    Texts(Vec<String>),
    /// A value with a unit symbol ("µm").
    Quantity(f64, String),
    /// A float32 matrix: offset and length of its bytes, columns, rows.
    Matrix {
        at: usize,
        len: usize,
        nx: u64,
        ny: u64,
    },
    Other,
}

/// Bruker Dektak OPDx: a magic, then a tree of named, typed items (containers, numbers, strings,
/// quantities with units, arrays). `/MetaData/DataKind` says what the file holds: "Surface
/// Height" (a 2-D map: float32 rows of `Dimension2Points` along x, `Dimension1Points` rows,
/// scaled by `DataScale`) or "Surface Profile" (a line scan, refused).
pub fn opdx(bytes: &[u8]) -> Result<Measured> {
    let mut b = Bytes::new(bytes);
    if b.take(MAGIC.len())? != MAGIC {
        return Err(Error::input("not a Dektak OPDx file (no VCA DATA magic)"));
    }
    let mut items = HashMap::new();
    while b.pos < bytes.len() && read_item(&mut b, bytes.len(), "", &mut items, 0)? {}
    let text = |k: &str| match items.get(k) {
        Some(Item::Text(s)) => Some(s.clone()),
        _ => None,
    };
    let kind = text("/MetaData/DataKind").ok_or_else(|| {
        Error::input("OPDx file without /MetaData/DataKind: corrupt or not a measurement")
    })?;
    match kind.as_str() {
        "Surface Profile" => Err(profile_refusal(&items)),
        "Surface Height" => map(bytes, &items),
        other => Err(Error::input(format!(
            "OPDx data of kind '{other}' are not read (only 'Surface Height' maps are)"
        ))),
    }
}

fn profile_refusal(items: &HashMap<String, Item>) -> Error {
    let names = match items.get("/MetaData/1D_Channels/Height") {
        Some(Item::Texts(v)) => v.clone(),
        _ => vec![],
    };
    let what = names
        .first()
        .map(|n| {
            let points = match items.get(&format!("/1D_Data/{n}/NumPoints")) {
                Some(Item::Number(v)) => format!(" of {v} points"),
                _ => String::new(),
            };
            let length = match items.get(&format!("/1D_Data/{n}/Extent")) {
                Some(Item::Quantity(v, u)) => format!(" over {v:.6} {u}"),
                _ => String::new(),
            };
            format!("{points}{length}")
        })
        .unwrap_or_default();
    Error::input(format!(
        "this Dektak OPDx file holds a line scan{what} (a stylus profile), not a 2-D map; \
         gfmd needs an areal topography (a Dektak 3-D map, or another instrument's map)"
    ))
}

fn map(bytes: &[u8], items: &HashMap<String, Item>) -> Result<Measured> {
    let primary = match items.get("/MetaData/PrimaryData2D") {
        Some(Item::Text(s)) => s.clone(),
        _ => return Err(Error::input("OPDx map without /MetaData/PrimaryData2D")),
    };
    let p = format!("/2D_Data/{primary}");
    let number = |k: &str| match items.get(&format!("{p}/{k}")) {
        Some(Item::Number(v)) => Ok(*v),
        _ => Err(Error::input(format!("OPDx map lacks {p}/{k}"))),
    };
    let metres = |k: &str| match items.get(&format!("{p}/{k}")) {
        Some(Item::Quantity(v, u)) => metres_per(u).map(|f| v * f).ok_or_else(|| {
            Error::input(format!("OPDx {p}/{k} is in '{u}', not a length unit read here"))
        }),
        _ => Err(Error::input(format!("OPDx map lacks {p}/{k}"))),
    };
    let (ny, nx) = (number("Dimension1Points")?, number("Dimension2Points")?);
    let (nx, ny) = dims(nx as i64, ny as i64)?;
    let (sy, sx) = (metres("Dimension1Extent")?, metres("Dimension2Extent")?);
    let scale = metres("DataScale")?;
    let (at, len, mx, my) = match items.get(&format!("{p}/Matrix")) {
        Some(Item::Matrix { at, len, nx, ny }) => (*at, *len, *nx, *ny),
        _ => return Err(Error::input(format!("OPDx map lacks its matrix {p}/Matrix"))),
    };
    if (mx, my) != (nx as u64, ny as u64) || len != nx * ny * 4 {
        return Err(Error::input(format!(
            "OPDx matrix of {mx}x{my} ({len} bytes) does not match the {nx}x{ny} float32 map the \
             header describes"
        )));
    }
    let raw = Bytes::new(bytes)
        .at(at)
        .numbers(len / 4, Number::F32)
        .map_err(|_| Error::input("truncated OPDx matrix"))?;
    let h = raw.into_iter().map(|v| if v.is_finite() { v * scale } else { f64::NAN }).collect();
    let name = match items.get(&format!("{p}/DataKind")) {
        Some(Item::Text(s)) => s.clone(),
        _ => primary.clone(),
    };
    let spacing = (
        positive(sx, "Dimension2Extent")? / nx as f64,
        positive(sy, "Dimension1Extent")? / ny as f64,
    );
    Ok(Measured::single("opdx", &name, grid(h, ny, nx)?, spacing, "m", metadata(items)))
}

/// The items under /MetaData/ that are numbers, texts or quantities.
fn metadata(items: &HashMap<String, Item>) -> Map<String, Value> {
    let mut meta = Map::new();
    for (k, v) in items {
        if let Some(key) = k.strip_prefix("/MetaData/") {
            let v = match v {
                Item::Number(x) => Value::from(*x),
                Item::Text(s) => Value::String(s.clone()),
                Item::Quantity(x, u) => Value::String(format!("{x} {u}")),
                _ => continue,
            };
            meta.insert(key.to_string(), v);
        }
    }
    meta
}

/// A name: u32 length, UTF-8 bytes.
fn name(b: &mut Bytes) -> Result<String> {
    let n = b.u32()? as usize;
    Ok(String::from_utf8_lossy(b.take(n)?).into_owned())
}

/// A length of 1, 2 or 4 bytes, preceded by its own size.
fn varlen(b: &mut Bytes) -> Result<usize> {
    Ok(match b.take(1)?[0] {
        1 => b.take(1)?[0] as usize,
        2 => b.u16()? as usize,
        4 => b.u32()? as usize,
        n => return Err(Error::input(format!("OPDx length of {n} bytes: corrupt file"))),
    })
}

/// The end of a block of `len` bytes starting here, checked against the file.
fn end_of(b: &Bytes, len: usize, total: usize) -> Result<usize> {
    b.pos.checked_add(len).filter(|e| *e <= total).ok_or_else(|| {
        Error::input(format!(
            "truncated: an OPDx block of {len} bytes at offset {} runs past the end ({total} bytes)",
            b.pos
        ))
    })
}

/// Read the next item below `prefix` into `items`; false at a terminator.
fn read_item(
    b: &mut Bytes,
    total: usize,
    prefix: &str,
    items: &mut HashMap<String, Item>,
    depth: usize,
) -> Result<bool> {
    if depth > MAX_DEPTH {
        return Err(Error::input("OPDx items nested implausibly deep: corrupt file"));
    }
    let key = name(b)?;
    let path = format!("{prefix}/{key}");
    let type_id = b.take(1)?[0];
    let item = match type_id {
        0x7f => return Ok(false),
        0x7d | 0x46 | 0x47 => {
            let len = varlen(b)?;
            let end = end_of(b, len, total)?;
            while read_item(b, total, &path, items, depth + 1)? {}
            b.skip(2)?;
            if b.pos != end {
                return Err(Error::input(format!(
                    "OPDx container {path} ends at offset {}, not at {end} as it says",
                    b.pos
                )));
            }
            return Ok(true);
        }
        0x00 => matrix(b, total, &path)?,
        0x01 => Item::Number(b.number(Number::U8)?),
        0x04 => Item::Number(b.number(Number::I16)?),
        0x05 => Item::Number(b.number(Number::U16)?),
        0x06 => Item::Number(b.number(Number::I32)?),
        0x07 => Item::Number(b.number(Number::U32)?),
        0x0a => Item::Number(b.number(Number::I64)?),
        0x0b => Item::Number(b.number(Number::U64)?),
        0x0c => Item::Number(b.f32()?),
        0x0d => Item::Number(b.f64()?),
        0x12 => {
            let len = varlen(b)?;
            Item::Text(String::from_utf8_lossy(b.take(len)?).into_owned())
        }
        0x13 => quantity(b, total, &path)?,
        0x15 => {
            b.skip(9)?;
            Item::Other
        }
        0x18 => unit(b, total, &path)?,
        0x0e | 0x40 | 0x7c | 0x42 => named_block(b, total, &path, type_id)?,
        t => {
            return Err(Error::input(format!(
                "OPDx item {path} has type {t:#04x}, which is not known: corrupt file or a newer \
                 version"
            )))
        }
    };
    items.insert(path, item);
    Ok(true)
}

/// A matrix item: type name, 4 bytes, element name, block of rows, columns and the values.
fn matrix(b: &mut Bytes, total: usize, path: &str) -> Result<Item> {
    name(b)?;
    b.skip(4)?;
    name(b)?;
    let len = varlen(b)?;
    let end = end_of(b, len, total)?;
    let (ny, nx) = (b.u32()? as u64, b.u32()? as u64);
    let at = b.pos;
    if end < at {
        return Err(Error::input(format!("OPDx matrix {path} shorter than its header")));
    }
    b.pos = end;
    Ok(Item::Matrix { at, len: end - at, nx, ny })
}

/// A quantity item: a block of a value, a name and a unit symbol.
fn quantity(b: &mut Bytes, total: usize, path: &str) -> Result<Item> {
    let len = varlen(b)?;
    let end = end_of(b, len, total)?;
    let v = b.f64()?;
    name(b)?;
    let unit = name(b)?;
    if b.pos > end {
        return Err(Error::input(format!("OPDx quantity {path} overruns its block")));
    }
    b.pos = end;
    Ok(Item::Quantity(v, unit))
}

/// A unit item: a block of a name, a unit symbol, a value and 12 bytes.
fn unit(b: &mut Bytes, total: usize, path: &str) -> Result<Item> {
    let len = varlen(b)?;
    let end = end_of(b, len, total)?;
    name(b)?;
    let unit = name(b)?;
    let v = b.f64()?;
    b.skip(12)?;
    if b.pos != end {
        return Err(Error::input(format!("OPDx unit {path} does not fill its block")));
    }
    Ok(Item::Quantity(v, unit))
}

/// An item of a type name and a block: a list of strings (0x42), else one not read.
fn named_block(b: &mut Bytes, total: usize, path: &str, type_id: u8) -> Result<Item> {
    name(b)?;
    let len = varlen(b)?;
    match type_id {
        0x42 => {
            let end = end_of(b, len, total)?;
            let mut v = Vec::new();
            while b.pos < end {
                v.push(name(b)?);
            }
            if b.pos != end {
                return Err(Error::input(format!("OPDx string list {path} overruns its block")));
            }
            Ok(Item::Texts(v))
        }
        0x7c => {
            b.pos = end_of(b, len, total)?;
            Ok(Item::Other)
        }
        _ => b.skip(len).map(|_| Item::Other),
    }
}
