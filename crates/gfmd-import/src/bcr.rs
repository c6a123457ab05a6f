//! Image Metrology BCR-STM and BCRF (text header, then 16-bit integers or float32).

use super::bytes::{dims, Bytes, Number, Order};
use super::{grid, metres_per, positive, Format, Measured, UNNAMED};
use gfmd::error::{Error, Result};
use serde_json::{Map, Value};

const MAGIC: &str = "fileformat = bcr";

pub(super) const FORMAT: Format = Format {
    name: "bcr",
    description: "Image Metrology BCR-STM / BCRF (16-bit integers or float32)",
    extensions: &["bcr", "bcrf"],
    detect: |b, _| encoding(b).is_some(),
    read: |b, _| bcr(b),
};

/// How the header's text is stored.
#[derive(Clone, Copy, PartialEq)]
enum Text {
    Latin1,
    Utf16Le,
    Utf16Be,
}

/// The header's encoding, from how the magic is spelled; the offset of the text (past a byte
/// order mark).
fn encoding(b: &[u8]) -> Option<(Text, usize)> {
    let utf16 = |b: &[u8], be: bool| -> String {
        decode(
            b.get(..2 * MAGIC.len()).unwrap_or(&[]),
            if be { Text::Utf16Be } else { Text::Utf16Le },
        )
    };
    if b.starts_with(MAGIC.as_bytes()) {
        Some((Text::Latin1, 0))
    } else if utf16(b, false) == MAGIC {
        Some((Text::Utf16Le, 0))
    } else if b.starts_with(&[0xff, 0xfe]) && utf16(&b[2..], false) == MAGIC {
        Some((Text::Utf16Le, 2))
    } else if b.starts_with(&[0xfe, 0xff]) && utf16(&b[2..], true) == MAGIC {
        Some((Text::Utf16Be, 2))
    } else {
        None
    }
}

fn decode(b: &[u8], text: Text) -> String {
    match text {
        Text::Latin1 => b.iter().map(|&c| c as char).collect(),
        Text::Utf16Le | Text::Utf16Be => {
            let order = if text == Text::Utf16Le { Order::Little } else { Order::Big };
            let mut r = Bytes::with_order(b, order);
            let units = (0..b.len() / 2).map_while(|_| r.u16().ok());
            char::decode_utf16(units).map(|c| c.unwrap_or('\u{fffd}')).collect()
        }
    }
}

/// `key = value` lines of a header text (`%` and `#` begin comments); keys in lower case.
fn parse_header(text: &str) -> Map<String, Value> {
    let mut keys = Map::new();
    for line in text.split(['\n', '\r']) {
        let line = line.trim_matches(|c: char| c == '\0' || c.is_whitespace());
        if line.is_empty() || line.starts_with('%') || line.starts_with('#') {
            continue;
        }
        if let Some((k, v)) = line.split_once('=') {
            keys.insert(k.trim().to_lowercase(), Value::String(v.trim().to_string()));
        }
    }
    keys
}

/// BCR-STM / BCRF, as Image Metrology describes it: a text header of 2048 characters (or
/// `headersize`) of `key = value` lines, Latin-1 or (the `_unicode` flavours) UTF-16, then
/// `ypixels` rows of `xpixels` values, x fastest: 16-bit integers (bcrstm; times `bit2nm` to
/// `zunit`) or float32 in `zunit` (bcrf), little-endian unless `intelmode = 0`. The type's
/// maximum (32767, above 1.7e38 for floats) marks an undefined point. Units default to nm.
pub fn bcr(bytes: &[u8]) -> Result<Measured> {
    let (keys, header_end) = header(bytes)?;
    let get = |k: &str| keys.get(k).and_then(Value::as_str);
    let fileformat = get("fileformat").unwrap_or("").to_lowercase();
    let number = match fileformat.as_str() {
        "bcrstm" | "bcrstm_unicode" => Number::I16,
        "bcrf" | "bcrf_unicode" => Number::F32,
        other => {
            return Err(Error::input(format!(
                "BCR fileformat '{other}' is not read (bcrstm, bcrf and their _unicode forms are)"
            )))
        }
    };
    let (nx, ny) = dims(count(&keys, "xpixels")?, count(&keys, "ypixels")?)?;
    let (fx, fy, fz) = (unit(&keys, "xunit")?, unit(&keys, "yunit")?, unit(&keys, "zunit")?);
    let (lx, ly) = (
        positive(real(&keys, "xlength")?, "BCR xlength")?,
        positive(real(&keys, "ylength")?, "BCR ylength")?,
    );
    let order = match get("intelmode") {
        None => Order::Little,
        Some(v) => {
            match v.parse::<i64>().map_err(|_| Error::input(format!("BCR intelmode '{v}'")))? {
                0 => Order::Big,
                _ => Order::Little,
            }
        }
    };
    let scale = match (number, get("bit2nm")) {
        (Number::I16, Some(_)) => real(&keys, "bit2nm")?,
        _ => 1.0,
    } * fz;
    let size = number.size();
    let raw = nx
        .checked_mul(ny)
        .ok_or_else(|| Error::input("grid size overflows"))
        .and_then(|n| Bytes::with_order(bytes, order).at(header_end).numbers(n, number))
        .map_err(|_| {
            Error::input(format!(
                "truncated: {nx}x{ny} points of {size} bytes after the {header_end}-byte header \
                 do not fit the file of {} bytes",
                bytes.len()
            ))
        })?;
    // The type's maximum marks an undefined point.
    let undefined = |v: f64| match number {
        Number::I16 => v == i16::MAX as f64,
        _ => v.is_nan() || v > 1.7e38,
    };
    let h = raw.into_iter().map(|v| if undefined(v) { f64::NAN } else { v * scale }).collect();
    let spacing = (lx * fx / nx as f64, ly * fy / ny as f64);
    Ok(Measured::single("bcr", UNNAMED, grid(h, ny, nx)?, spacing, "m", keys))
}

/// The header's keys, and the offset of the first point: the header holds 2048 characters, or
/// as many as its `headersize` says.
fn header(bytes: &[u8]) -> Result<(Map<String, Value>, usize)> {
    let (text, bom) = encoding(bytes).ok_or_else(|| {
        Error::input("not a BCR-STM/BCRF file: it does not begin with 'fileformat = bcr...'")
    })?;
    let per_char = if text == Text::Latin1 { 1 } else { 2 };
    let probe = bytes.get(bom..(bom + 2048 * per_char).min(bytes.len())).unwrap_or(&[]);
    let probed = parse_header(&decode(probe, text));
    let chars: usize =
        match probed.get("headersize").and_then(Value::as_str) {
            Some(s) => s.parse().ok().filter(|n| (1..=1 << 20).contains(n)).ok_or_else(|| {
                Error::input(format!("BCR headersize '{s}' is not a plausible size"))
            })?,
            None => 2048,
        };
    let header_end = chars
        .checked_mul(per_char)
        .and_then(|n| n.checked_add(bom))
        .filter(|&e| e <= bytes.len())
        .ok_or_else(|| {
            Error::input(format!(
                "truncated: the BCR header of {chars} characters does not fit the file of {} bytes",
                bytes.len()
            ))
        })?;
    Ok((parse_header(&decode(&bytes[bom..header_end], text)), header_end))
}

fn text<'a>(keys: &'a Map<String, Value>, k: &str) -> Result<&'a str> {
    keys.get(k).and_then(Value::as_str).ok_or_else(|| Error::input(format!("BCR header lacks {k}")))
}

fn real(keys: &Map<String, Value>, k: &str) -> Result<f64> {
    let v = text(keys, k)?;
    v.parse().map_err(|_| Error::input(format!("BCR {k} '{v}' is not a number")))
}

fn count(keys: &Map<String, Value>, k: &str) -> Result<i64> {
    let v = text(keys, k)?;
    v.parse().map_err(|_| Error::input(format!("BCR {k} '{v}' is not a whole number")))
}

/// Metres per unit of the length unit `k` (nm where the header gives none).
fn unit(keys: &Map<String, Value>, k: &str) -> Result<f64> {
    let u = keys.get(k).and_then(Value::as_str).unwrap_or("nm");
    metres_per(u).ok_or_else(|| {
        Error::input(format!(
            "BCR {k} '{u}' is not a length: the file holds no topography (heights in lengths)"
        ))
    })
}
