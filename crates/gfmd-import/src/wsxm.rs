//! Nanotec WSxM images (.stp, .top, …).

use super::bytes::{dims, Bytes, Number};
use super::{grid, metres_per, positive, Format, Measured, UNNAMED};
use gfmd::error::{Error, Result};
use serde_json::{Map, Value};
use std::collections::HashMap;

const MAGIC: &[u8] = b"WSxM file copyright";

/// Header sections about the display only, left out of the metadata.
const DISPLAY: &[&str] = &[
    "3D Representation Params",
    "Blue Info",
    "Green Info",
    "Red Info",
    "Palette Generation Settings",
    "Graphic Layers",
];

pub(super) const FORMAT: Format = Format {
    name: "wsxm",
    description: "Nanotec WSxM image (SPM)",
    extensions: &["stp", "top", "tom", "cur"],
    detect: |b, _| b.starts_with(MAGIC),
    read: |b, _| wsxm(b),
};

/// Nanotec WSxM image: three lines (copyright, "SxM Image file", "Image header size: N"),
/// `[Section]` headers with `key: value` lines up to `[Header end]`, then the points: short,
/// integer (int16), float or double, little-endian, `Number of rows` lines of `Number of
/// columns`, stored rotated by 180° (the last point is our first). Floating-point points are
/// heights in the unit of `Z Amplitude`; integer points span it from `Minimum` to `Maximum`.
pub fn wsxm(bytes: &[u8]) -> Result<Measured> {
    let (head, meta, start) = header(bytes)?;
    let (nx, ny) = dims(
        head.int("General Info", "Number of columns")?,
        head.int("General Info", "Number of rows")?,
    )?;
    let kind = head.get("General Info", "Image Data Type")?;
    let number = match kind {
        "short" | "integer" => Number::I16,
        "float" => Number::F32,
        "double" => Number::F64,
        k => return Err(Error::input(format!("WSxM image data type '{k}' is not read"))),
    };
    let x_amp = head.get("Control", "X Amplitude")?;
    let (sx, fx) = amount(x_amp, "X Amplitude")?;
    let (sy, fy) = amount(head.get("Control", "Y Amplitude").unwrap_or(x_amp), "Y Amplitude")?;
    let z = head.z_scale(number)?;
    let n = nx * ny;
    let left = bytes.len().saturating_sub(start);
    let raw = Bytes::new(bytes).at(start).numbers(n, number).map_err(|_| {
        Error::input(format!(
            "truncated: a {nx}x{ny} WSxM image of {kind} needs {} bytes after the header, the file \
             has {left}",
            n * number.size(),
        ))
    })?;
    // Rotated by 180°: the last point stored is the first of the grid.
    let h = raw.into_iter().rev().map(|v| if v.is_finite() { v * z } else { f64::NAN }).collect();
    let spacing = (
        positive(sx * fx, "X Amplitude")? / nx as f64,
        positive(sy * fy, "Y Amplitude")? / ny as f64,
    );
    Ok(Measured::single("wsxm", UNNAMED, grid(h, ny, nx)?, spacing, "m", meta))
}

/// The header's sections (name → key → value).
struct Header(HashMap<String, HashMap<String, String>>);

impl Header {
    fn get(&self, s: &str, k: &str) -> Result<&str> {
        self.0
            .get(s)
            .and_then(|m| m.get(k))
            .map(String::as_str)
            .ok_or_else(|| Error::input(format!("WSxM header lacks [{s}] {k}")))
    }
    fn int(&self, s: &str, k: &str) -> Result<i64> {
        self.get(s, k)?.parse().map_err(|_| Error::input(format!("WSxM [{s}] {k} is not a number")))
    }
    /// Metres per stored value: floating-point values are in the unit of `Z Amplitude`;
    /// integers span it from `Minimum` to `Maximum`.
    fn z_scale(&self, number: Number) -> Result<f64> {
        let (z_amp, fz) = amount(self.get("General Info", "Z Amplitude")?, "Z Amplitude")?;
        if number != Number::I16 {
            return Ok(fz);
        }
        let num = |k: &str| -> Result<f64> {
            self.get("Miscellaneous", k)?
                .parse()
                .map_err(|_| Error::input(format!("WSxM [Miscellaneous] {k} is not a number")))
        };
        let range = num("Maximum")? - num("Minimum")?;
        Ok(if range > 0.0 { z_amp / range * fz } else { fz })
    }
}

/// "600 nm" → (600, metres per nm).
fn amount(v: &str, what: &str) -> Result<(f64, f64)> {
    let mut it = v.split_whitespace();
    let x: f64 = it
        .next()
        .and_then(|x| x.parse().ok())
        .ok_or_else(|| Error::input(format!("WSxM {what} '{v}' is not a number")))?;
    let unit = it.next_back().unwrap_or("");
    let f = metres_per(unit)
        .ok_or_else(|| Error::input(format!("WSxM {what} '{v}': '{unit}' is not a length unit")))?;
    Ok((x, f))
}

/// The three first lines, then the sections up to `[Header end]`: the header, the metadata
/// (sections about the display left out) and the offset of the first point.
fn header(bytes: &[u8]) -> Result<(Header, Map<String, Value>, usize)> {
    let mut lines = Lines { b: bytes, pos: 0 };
    let first = lines.next().unwrap_or_default();
    if !first.starts_with("WSxM file copyright") {
        return Err(Error::input("not a WSxM file (no 'WSxM file copyright' line)"));
    }
    if lines.next().as_deref().map(str::trim) != Some("SxM Image file") {
        return Err(Error::input(
            "a WSxM file that is not an image ('SxM Image file'): curves and other kinds are not read",
        ));
    }
    if !lines.next().unwrap_or_default().trim().starts_with("Image header size:") {
        return Err(Error::input("corrupt WSxM header: no 'Image header size:' line"));
    }
    let mut sections: HashMap<String, HashMap<String, String>> = HashMap::new();
    let mut meta = Map::new();
    let mut section: Option<String> = None;
    loop {
        let line = lines
            .next()
            .ok_or_else(|| Error::input("truncated: the WSxM header has no '[Header end]' line"))?;
        let line = line.trim();
        if line == "[Header end]" {
            return Ok((Header(sections), meta, lines.pos));
        }
        if line.is_empty() {
            continue;
        }
        if line.starts_with('[') && line.ends_with(']') {
            let name = line[1..line.len() - 1].to_string();
            sections.entry(name.clone()).or_default();
            section = Some(name);
            continue;
        }
        let s = section.as_ref().ok_or_else(|| {
            Error::input(format!("corrupt WSxM header: '{line}' before any [section]"))
        })?;
        let (k, v) = line.split_once(':').ok_or_else(|| {
            Error::input(format!("corrupt WSxM header: '{line}' is not 'key: value'"))
        })?;
        let (k, v) = (k.trim().to_string(), v.trim().to_string());
        if !DISPLAY.contains(&s.as_str()) {
            meta.insert(format!("{s}/{k}"), Value::String(v.clone()));
        }
        sections.entry(s.clone()).or_default().insert(k, v);
    }
}

/// Lines of a Latin-1 header, each without its line end; `pos` is after the last one read.
struct Lines<'a> {
    b: &'a [u8],
    pos: usize,
}

impl Iterator for Lines<'_> {
    type Item = String;
    fn next(&mut self) -> Option<String> {
        let rest = self.b.get(self.pos..).filter(|r| !r.is_empty())?;
        let end = rest.iter().position(|c| *c == b'\n').map(|i| i + 1).unwrap_or(rest.len());
        self.pos += end;
        Some(rest[..end].iter().map(|c| *c as char).collect::<String>().trim_end().to_string())
    }
}
