//! ISO 25178-71 surface data files (SDF), ASCII and binary.

use super::bytes::{dims, values, Bytes};
use super::text::{number, split};
use super::{grid, positive, Format, Measured, UNNAMED};
use gfmd::error::{Error, Result};
use serde_json::{Map, Value};

pub(super) const FORMAT: Format = Format {
    name: "sdf",
    description: "ISO 25178-71 / ASME B46.1 surface data file, ASCII or binary",
    extensions: &["sdf"],
    detect: |b, _| b.starts_with(b"aISO") || b.starts_with(b"bISO"),
    read: |b, _| if b.starts_with(b"bISO") { sdf_binary(b) } else { sdf_ascii(b) },
};

/// ISO 25178-71 ASCII: `aISO-1.0`, `Key = value` lines up to `*`, NumPoints·NumProfiles values
/// up to the next `*`, then optional trailer.
pub fn sdf_ascii(bytes: &[u8]) -> Result<Measured> {
    let s =
        std::str::from_utf8(bytes).map_err(|_| Error::input("ASCII SDF with non-text bytes"))?;
    let mut sections = s.splitn(3, '*');
    let header = sections.next().unwrap_or("");
    let data = sections.next().ok_or_else(|| Error::input("SDF header has no closing '*'"))?;
    let mut meta = Map::new();
    for line in header.lines().skip(1) {
        if let Some((k, v)) = line.split_once('=') {
            meta.insert(k.trim().to_string(), Value::String(v.trim().to_string()));
        }
    }
    let key = |k: &str| -> Result<f64> {
        meta.get(k)
            .and_then(Value::as_str)
            .and_then(|v| v.parse::<f64>().ok())
            .ok_or_else(|| Error::input(format!("SDF header lacks {k}")))
    };
    let (nx, ny) = (key("NumPoints")? as usize, key("NumProfiles")? as usize);
    let (sx, sy, sz) =
        (positive(key("Xscale")?, "Xscale")?, positive(key("Yscale")?, "Yscale")?, key("Zscale")?);
    let values: Vec<f64> = split(data).map(number).collect::<Result<_>>()?;
    if values.len() != nx * ny {
        return Err(Error::input(format!(
            "SDF header promises {nx}x{ny} = {} values, the data section holds {}",
            nx * ny,
            values.len()
        )));
    }
    let heights = grid(values.into_iter().map(|v| v * sz).collect(), ny, nx)?;
    Ok(Measured::single("sdf", UNNAMED, heights, (sx, sy), "m", meta))
}

/// ISO 25178-71 binary SDF: an 81-byte header, then the points (profiles of NumPoints).
pub fn sdf_binary(bytes: &[u8]) -> Result<Measured> {
    let mut b = Bytes::new(bytes);
    b.skip(8)?;
    let manufacturer = b.text(10)?;
    let created = b.text(12)?;
    b.skip(12)?;
    let (nx, ny) = dims(b.u16()? as i64, b.u16()? as i64)?;
    let (sx, sy, sz) = (positive(b.f64()?, "Xscale")?, positive(b.f64()?, "Yscale")?, b.f64()?);
    b.skip(8 + 1)?;
    let (kind, invalid) = match b.take(1)?[0] {
        5 => ('I', Some(i16::MIN as i64)),
        6 => ('L', Some(i32::MIN as i64)),
        7 => ('D', None),
        t => {
            return Err(Error::input(format!("unsupported SDF DataType {t} (5, 6 and 7 are read)")))
        }
    };
    b.skip(1)?;
    let v = values(&mut b, nx * ny, kind, invalid)?;
    let heights = grid(v.into_iter().map(|v| v * sz).collect(), ny, nx)?;
    let mut meta = Map::new();
    meta.insert("ManufacID".into(), Value::String(manufacturer));
    meta.insert("CreateDate".into(), Value::String(created));
    Ok(Measured::single("sdf", UNNAMED, heights, (sx, sy), "m", meta))
}
