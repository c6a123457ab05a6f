//! Nanosurf easyScan NID / EZD.

use super::bytes::{dims, Bytes, Number, Order};
use super::{grid, metres_per, positive, rows_reversed, value_unit, Channel, Format, Measured};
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
    let (sections, start) = header(bytes)?;
    let head = sections
        .first()
        .filter(|s| s.0 == "DataSet")
        .ok_or_else(|| Error::input("Nanosurf header must start with the [DataSet] section"))?;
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
            let set = DataSet::parse(s, name)?;
            let here = offset;
            offset = offset
                .checked_add(set.nx * set.ny * set.kind.size())
                .ok_or_else(|| Error::input("offsets overflow"))?;
            match set.lateral {
                Some(lateral) if set.nx >= 2 && set.ny >= 2 => {
                    channels.push(set.channel(s, lateral, bytes, here)?)
                }
                // A spectrum or a time series: no lateral lengths.
                _ => skipped.push(Value::String(set.label)),
            }
        }
    }
    if channels.is_empty() {
        return Err(Error::input(if skipped.is_empty() {
            "Nanosurf file without data sets".to_string()
        } else {
            format!("Nanosurf file holds no 2-D map, only {} line scans or spectra", skipped.len())
        }));
    }
    Ok(Measured { format: "nid", channels, metadata: metadata(&sections, skipped) })
}

/// The header's sections and the offset of the first point (after the `#!` line).
fn header(bytes: &[u8]) -> Result<(Vec<Section>, usize)> {
    let mut sections: Vec<Section> = Vec::new();
    let mut pos = 0;
    while pos < bytes.len() {
        if bytes[pos..].starts_with(b"#!") {
            return Ok((sections, pos + 2));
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
    Err(Error::input("Nanosurf header without the '#!' line that starts the data: truncated?"))
}

fn whole(s: &Section, k: &str) -> Result<usize> {
    lookup(s, k)
        .and_then(|v| v.parse().ok())
        .ok_or_else(|| Error::input(format!("Nanosurf [{}] lacks a whole number {k}", s.0)))
}

fn number(s: &Section, k: &str) -> Result<f64> {
    lookup(s, k)
        .and_then(|v| v.parse().ok())
        .ok_or_else(|| Error::input(format!("Nanosurf [{}] lacks a number {k}", s.0)))
}

/// What a data set's section says of its points.
struct DataSet {
    nx: usize,
    ny: usize,
    kind: Number,
    signed: bool,
    /// `Frame (Dim2Name)`, the channel's name.
    label: String,
    /// Metres per lateral unit along x and y; None where a lateral unit is not a length.
    lateral: Option<(f64, f64)>,
}

impl DataSet {
    /// The encoding, grid and lateral units of the data set `name` (its section `s`).
    fn parse(s: &Section, name: &str) -> Result<DataSet> {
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
        let frame = lookup(s, "Frame").unwrap_or("");
        let quantity = lookup(s, "Dim2Name").unwrap_or("");
        let unit = |k: &str| metres_per(lookup(s, k).unwrap_or(""));
        let lateral = unit("Dim0Unit").zip(unit("Dim1Unit"));
        Ok(DataSet { nx, ny, kind, signed, label: format!("{frame} ({quantity})"), lateral })
    }

    /// The data set's points at offset `at` of `bytes`, scaled to their unit and put first row
    /// first.
    fn channel(
        self,
        s: &Section,
        (fx, fy): (f64, f64),
        bytes: &[u8],
        at: usize,
    ) -> Result<Channel> {
        let (nx, ny, kind) = (self.nx, self.ny, self.kind);
        let big = lookup(s, "SaveOrder").is_some_and(|o| o != "Intel");
        let order = if big { Order::Big } else { Order::Little };
        let raw = Bytes::with_order(bytes, order).at(at).numbers(nx * ny, kind)?;
        let range = number(s, "Dim2Range")?;
        let min = number(s, "Dim2Min").unwrap_or(0.0);
        let lowest = if self.signed { -((1u64 << (8 * kind.size() - 1)) as f64) } else { 0.0 };
        let q = range / (1u64 << (8 * kind.size())) as f64;
        let (fz, unit) = value_unit(lookup(s, "Dim2Unit").unwrap_or(""));
        let h = rows_reversed(&raw, nx, |v| (min + (v - lowest) * q) * fz);
        Ok(Channel {
            name: self.label,
            heights: grid(h, ny, nx)?,
            dx: positive(number(s, "Dim0Range")?, "Dim0Range")? * fx / nx as f64,
            dy: positive(number(s, "Dim1Range")?, "Dim1Range")? * fy / ny as f64,
            unit,
        })
    }
}

/// The [DataSet-Info] and [DataSet] keys (not the `--` separators), and the data sets not read.
fn metadata(sections: &[Section], skipped: Vec<Value>) -> Map<String, Value> {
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
    meta
}
