//! Nanotec WSxM images (.stp, .top, …).

use super::bytes::dims;
use super::{grid, metres_per, positive, Channel, Format, Measured};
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
            break;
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
    let get = |s: &str, k: &str| -> Result<&str> {
        sections
            .get(s)
            .and_then(|m| m.get(k))
            .map(String::as_str)
            .ok_or_else(|| Error::input(format!("WSxM header lacks [{s}] {k}")))
    };
    let int = |s: &str, k: &str| -> Result<i64> {
        get(s, k)?.parse().map_err(|_| Error::input(format!("WSxM [{s}] {k} is not a number")))
    };
    // "600 nm" → (600, metres per nm)
    let amount = |v: &str, what: &str| -> Result<(f64, f64)> {
        let mut it = v.split_whitespace();
        let x: f64 = it
            .next()
            .and_then(|x| x.parse().ok())
            .ok_or_else(|| Error::input(format!("WSxM {what} '{v}' is not a number")))?;
        let unit = it.next_back().unwrap_or("");
        let f = metres_per(unit).ok_or_else(|| {
            Error::input(format!("WSxM {what} '{v}': '{unit}' is not a length unit"))
        })?;
        Ok((x, f))
    };
    let (nx, ny) =
        dims(int("General Info", "Number of columns")?, int("General Info", "Number of rows")?)?;
    let kind = get("General Info", "Image Data Type")?;
    let size = match kind {
        "short" | "integer" => 2,
        "float" => 4,
        "double" => 8,
        k => return Err(Error::input(format!("WSxM image data type '{k}' is not read"))),
    };
    let x_amp = get("Control", "X Amplitude")?;
    let (sx, fx) = amount(x_amp, "X Amplitude")?;
    let (sy, fy) = amount(get("Control", "Y Amplitude").unwrap_or(x_amp), "Y Amplitude")?;
    let (z_amp, fz) = amount(get("General Info", "Z Amplitude")?, "Z Amplitude")?;
    let z = if size == 2 {
        let num = |k: &str| -> Result<f64> {
            get("Miscellaneous", k)?
                .parse()
                .map_err(|_| Error::input(format!("WSxM [Miscellaneous] {k} is not a number")))
        };
        let range = num("Maximum")? - num("Minimum")?;
        if range > 0.0 {
            z_amp / range * fz
        } else {
            fz
        }
    } else {
        fz
    };
    let n = nx * ny;
    let raw = bytes.get(lines.pos..).unwrap_or_default();
    let raw = raw.get(..n * size).ok_or_else(|| {
        Error::input(format!(
            "truncated: a {nx}x{ny} WSxM image of {kind} needs {} bytes after the header, the file \
             has {}",
            n * size,
            raw.len()
        ))
    })?;
    let h: Vec<f64> = raw
        .chunks_exact(size)
        .rev()
        .map(|c| {
            let v = match size {
                2 => i16::from_le_bytes([c[0], c[1]]) as f64,
                4 => f32::from_le_bytes([c[0], c[1], c[2], c[3]]) as f64,
                _ => f64::from_le_bytes(c.try_into().unwrap_or_default()),
            };
            if v.is_finite() {
                v * z
            } else {
                f64::NAN
            }
        })
        .collect();
    Ok(Measured {
        format: "wsxm",
        channels: vec![Channel {
            name: "Default".into(),
            heights: grid(h, ny, nx)?,
            dx: positive(sx * fx, "X Amplitude")? / nx as f64,
            dy: positive(sy * fy, "Y Amplitude")? / ny as f64,
            unit: "m".into(),
        }],
        metadata: meta,
    })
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
