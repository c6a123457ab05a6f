//! Nanosurf easyScan NID / EZD.

use super::bytes::dims;
use super::endian::{Endian, Number};
use super::{grid, metres_per, positive, Channel, Format, Measured};
use gfmd::error::{Error, Result};
use serde_json::{Map, Value};

pub(super) const FORMAT: Format = Format {
    name: "nid",
    description: "Nanosurf easyScan NID / EZD AFM (channels: --list, --channel)",
    extensions: &["nid", "ezd"],
    detect: |b, _| b.starts_with(b"[DataSet]"),
    read: |b, _| nid(b),
};

/// A header section: its name and its `key=value` lines in order.
type Section = (String, Vec<(String, String)>);

fn lookup<'a>(s: &'a Section, k: &str) -> Option<&'a str> {
    s.1.iter().find(|(key, _)| key == k).map(|(_, v)| v.trim())
}

/// Nanosurf easyScan NID / EZD, as Gwyddion's and SurfaceTopography's readers read it: an INI-like
/// text header (`[Section]`, `key=value`) up to a line that starts with `#!`, then the points of
/// every data set back to back. `[DataSet]` lists groups (`GroupCount`, `Gr<i>-Count`) and their
/// channels (`Gr<i>-Ch<j>` names a section); a channel's section gives the grid (`Points` per
/// line, `Lines`), the encoding (`SaveMode=Binary`, `SaveBits`, `SaveSign`, `SaveOrder`), the
/// lateral ranges and units (`Dim0…`, `Dim1…`) and the value's name, unit, minimum and range
/// (`Dim2…`): a point is `Dim2Min + (count − lowest count) / 2^bits · Dim2Range`. Lines are
/// stored last one first. Channels are named `Frame (Dim2Name)`, e.g. `Scan forward (Z-Axis)`.
pub fn nid(bytes: &[u8]) -> Result<Measured> {
    let mut sections: Vec<Section> = Vec::new();
    let mut pos = 0;
    let mut start = None;
    while pos < bytes.len() {
        if bytes[pos..].starts_with(b"#!") {
            start = Some(pos + 2);
            break;
        }
        let end = bytes[pos..].iter().position(|&c| c == b'\n').map_or(bytes.len(), |k| pos + k);
        // UTF-8 where it is (newer files spell µ so), else one character per byte.
        let line = match std::str::from_utf8(&bytes[pos..end]) {
            Ok(t) => t.to_string(),
            Err(_) => bytes[pos..end].iter().map(|&c| c as char).collect(),
        };
        let line = line.trim();
        pos = end + 1;
        if line.starts_with('[') && line.ends_with(']') && line.len() >= 2 {
            sections.push((line[1..line.len() - 1].to_string(), Vec::new()));
        } else if let Some((k, v)) = line.split_once('=') {
            if let Some(s) = sections.last_mut() {
                s.1.push((k.trim().to_string(), v.trim().to_string()));
            }
        }
    }
    let start = start.ok_or_else(|| {
        Error::input("Nanosurf header without the '#!' line that starts the data: truncated?")
    })?;
    let head = sections
        .first()
        .filter(|s| s.0 == "DataSet")
        .ok_or_else(|| Error::input("Nanosurf header must start with the [DataSet] section"))?;
    let whole = |s: &Section, k: &str| -> Result<usize> {
        lookup(s, k)
            .and_then(|v| v.parse().ok())
            .ok_or_else(|| Error::input(format!("Nanosurf [{}] lacks a whole number {k}", s.0)))
    };
    let number = |s: &Section, k: &str| -> Result<f64> {
        lookup(s, k)
            .and_then(|v| v.parse().ok())
            .ok_or_else(|| Error::input(format!("Nanosurf [{}] lacks a number {k}", s.0)))
    };
    let e = Endian { data: bytes, big: false };
    let groups = whole(head, "GroupCount")?;
    let mut offset = start;
    let mut channels = Vec::new();
    let mut skipped = Vec::new();
    for g in 0..groups.min(1 << 16) {
        let count = whole(head, &format!("Gr{g}-Count")).unwrap_or(0);
        for c in 0..count.min(1 << 16) {
            let Some(name) = lookup(head, &format!("Gr{g}-Ch{c}")) else { continue };
            let s = sections.iter().find(|s| s.0 == name).ok_or_else(|| {
                Error::input(format!("Nanosurf header names a section [{name}] it lacks"))
            })?;
            let mode = lookup(s, "SaveMode").unwrap_or("");
            if mode != "Binary" {
                return Err(Error::input(format!(
                    "Nanosurf data set [{name}] is saved as '{mode}', not 'Binary': not read"
                )));
            }
            let signed = lookup(s, "SaveSign") != Some("Unsigned");
            let kind = match (whole(s, "SaveBits")?, signed) {
                (8, true) => Number::I8,
                (8, false) => Number::U8,
                (16, true) => Number::I16,
                (16, false) => Number::U16,
                (32, true) => Number::I32,
                (32, false) => Number::U32,
                (b, _) => {
                    return Err(Error::input(format!(
                        "Nanosurf data set [{name}]: {b}-bit points are not read (8, 16, 32 are)"
                    )))
                }
            };
            let (points, lines) = (whole(s, "Points")?, whole(s, "Lines")?);
            let (nx, ny) = dims(points as i64, lines as i64)?;
            let size = nx * ny * kind.size();
            let here = offset;
            offset = offset.checked_add(size).ok_or_else(|| Error::input("offsets overflow"))?;
            let frame = lookup(s, "Frame").unwrap_or("");
            let quantity = lookup(s, "Dim2Name").unwrap_or("");
            let label = format!("{frame} ({quantity})");
            let lateral = (
                metres_per(lookup(s, "Dim0Unit").unwrap_or("")),
                metres_per(lookup(s, "Dim1Unit").unwrap_or("")),
            );
            let (Some(fx), Some(fy)) = lateral else {
                // A spectrum or a time series: no lateral lengths.
                skipped.push(Value::String(label));
                continue;
            };
            if nx < 2 || ny < 2 {
                skipped.push(Value::String(label));
                continue;
            }
            let big = lookup(s, "SaveOrder").is_some_and(|o| o != "Intel");
            let raw = Endian { data: e.data, big }.numbers(here, nx * ny, kind)?;
            let range = number(s, "Dim2Range")?;
            let min = number(s, "Dim2Min").unwrap_or(0.0);
            let lowest = if signed { -((1u64 << (8 * kind.size() - 1)) as f64) } else { 0.0 };
            let q = range / (1u64 << (8 * kind.size())) as f64;
            let unit = lookup(s, "Dim2Unit").unwrap_or("").to_string();
            let (fz, unit) = match metres_per(&unit) {
                Some(f) => (f, "m".to_string()),
                None if unit.is_empty() => (1.0, "unknown".to_string()),
                None => (1.0, unit),
            };
            let mut h = Vec::with_capacity(nx * ny);
            for y in 0..ny {
                let row = &raw[(ny - 1 - y) * nx..(ny - y) * nx];
                h.extend(row.iter().map(|v| (min + (v - lowest) * q) * fz));
            }
            channels.push(Channel {
                name: label,
                heights: grid(h, ny, nx)?,
                dx: positive(number(s, "Dim0Range")?, "Dim0Range")? * fx / nx as f64,
                dy: positive(number(s, "Dim1Range")?, "Dim1Range")? * fy / ny as f64,
                unit,
            });
        }
    }
    if channels.is_empty() {
        return Err(Error::input(if skipped.is_empty() {
            "Nanosurf file without data sets".to_string()
        } else {
            format!("Nanosurf file holds no 2-D map, only {} line scans or spectra", skipped.len())
        }));
    }
    let mut meta = Map::new();
    for s in sections.iter().filter(|s| s.0 == "DataSet-Info" || s.0 == "DataSet") {
        for (k, v) in &s.1 {
            if !k.starts_with("--") {
                meta.entry(k.clone()).or_insert_with(|| Value::String(v.clone()));
            }
        }
    }
    if !skipped.is_empty() {
        meta.insert("data sets not read (no lateral lengths)".into(), Value::Array(skipped));
    }
    Ok(Measured { format: "nid", channels, metadata: meta })
}
