//! Keysight / Agilent (Molecular Imaging) PicoView MI.

use super::bytes::dims;
use super::endian::{Endian, Number};
use super::{grid, metres_per, positive, Channel, Format, Measured};
use gfmd::error::{Error, Result};
use serde_json::{Map, Value};

pub(super) const FORMAT: Format = Format {
    name: "mi",
    description:
        "Keysight / Agilent (Molecular Imaging) PicoView MI AFM image (channels: --list, --channel)",
    extensions: &["mi"],
    detect: |b, _| b.starts_with(b"fileType      "),
    read: |b, _| mi(b),
};

/// Width of the key column of a header line.
const KEY: usize = 14;

/// One `bufferLabel` block of the header: a channel.
struct Buffer {
    label: String,
    keys: Map<String, Value>,
}

/// Keysight / Agilent MI, as Gwyddion's and SurfaceTopography's readers read it: a text header
/// of lines with the key in the first 14 columns and the value after (`fileType Image`, the grid
/// `xPixels`, `yPixels`, the scan size `xLength`, `yLength` in metres, then per channel a
/// `bufferLabel` with `bufferRange` and `bufferUnit`), up to a `data` line that says the
/// encoding (empty or `BINARY`: 16-bit, `BINARY_32`: 32-bit little-endian); then each channel's
/// points, a row per line, the last row of the image first. A point is count / 2^15 (2^31 for
/// 32 bits) × bufferRange, in bufferUnit.
pub fn mi(bytes: &[u8]) -> Result<Measured> {
    let mut meta = Map::new();
    let mut buffers: Vec<Buffer> = Vec::new();
    let mut pos = 0;
    let mut data = None;
    let mut first = true;
    // The header is text of a few kB; a file without a `data` line within 1 MiB is not MI.
    while pos < bytes.len().min(1 << 20) {
        let end = bytes[pos..].iter().position(|&c| c == b'\n').map_or(bytes.len(), |k| pos + k);
        let line: String = bytes[pos..end].iter().map(|&c| c as char).collect();
        let line = line.trim_end_matches('\r');
        pos = (end + 1).min(bytes.len());
        let (key, value) = match line.char_indices().nth(KEY) {
            Some((k, _)) => (line[..k].trim(), line[k..].trim()),
            None => (line.trim(), ""),
        };
        if first {
            first = false;
            match (key, value) {
                ("fileType", "Image") => {}
                ("fileType", "Spectroscopy") => {
                    return Err(Error::input(
                        "holds spectroscopy curves (fileType Spectroscopy), not an image",
                    ))
                }
                _ => {
                    return Err(Error::input(format!(
                        "MI header starts with '{line}', not 'fileType Image'"
                    )))
                }
            }
            continue;
        }
        if key == "data" {
            data = Some((value.to_string(), pos));
            break;
        }
        if line.starts_with(' ') || key.is_empty() {
            continue;
        }
        if key == "bufferLabel" {
            buffers.push(Buffer { label: value.to_string(), keys: Map::new() });
        }
        let v = Value::String(value.to_string());
        match buffers.last_mut() {
            Some(b) => b.keys.insert(key.to_string(), v),
            None => meta.insert(key.to_string(), v),
        };
    }
    let (encoding, start) =
        data.ok_or_else(|| Error::input("MI header without its 'data' line: truncated?"))?;
    let (number, range) = match encoding.as_str() {
        "" | "BINARY" => (Number::I16, 32768.0),
        "BINARY_32" => (Number::I32, 2147483648.0),
        other => {
            return Err(Error::input(format!(
                "MI data encoded '{other}' are not read (BINARY and BINARY_32 are); export the \
                 image as binary"
            )))
        }
    };
    let get = |k: &str| -> Result<f64> {
        meta.get(k)
            .and_then(Value::as_str)
            .and_then(|v| v.parse().ok())
            .ok_or_else(|| Error::input(format!("MI header lacks a number for {k}")))
    };
    let (nx, ny) = dims(get("xPixels")? as i64, get("yPixels")? as i64)?;
    let dx = positive(get("xLength")?, "xLength")? / nx as f64;
    let dy = positive(get("yLength")?, "yLength")? / ny as f64;
    if buffers.is_empty() {
        return Err(Error::input("MI image without channels (no bufferLabel)"));
    }
    let plane = nx * ny;
    let e = Endian { data: bytes, big: false };
    let block = plane * number.size();
    // Check that every channel is there before reading any.
    e.slice(start, block.saturating_mul(buffers.len())).map_err(|_| {
        Error::input(format!(
            "truncated: {} channels of {nx}x{ny} points of {} bytes need {} bytes after the \
             header, the file has {}",
            buffers.len(),
            number.size(),
            block.saturating_mul(buffers.len()),
            bytes.len().saturating_sub(start)
        ))
    })?;
    let mut channels = Vec::with_capacity(buffers.len());
    let mut list = Vec::new();
    for (k, b) in buffers.iter().enumerate() {
        let field = |key: &str| b.keys.get(key).and_then(Value::as_str).unwrap_or("");
        let full = field("bufferRange").parse::<f64>().map_err(|_| {
            Error::input(format!("MI channel {}: no number for bufferRange", b.label))
        })?;
        let unit = field("bufferUnit").to_string();
        let (factor, unit) = match metres_per(&unit) {
            Some(f) => (f, "m".to_string()),
            None if unit.is_empty() => (1.0, "unknown".to_string()),
            None => (1.0, unit),
        };
        let raw = e.numbers(start + k * block, plane, number)?;
        let scale = full / range * factor;
        let mut h = Vec::with_capacity(plane);
        for y in 0..ny {
            let row = &raw[(ny - 1 - y) * nx..(ny - y) * nx];
            h.extend(row.iter().map(|v| v * scale));
        }
        channels.push(Channel { name: b.label.clone(), heights: grid(h, ny, nx)?, dx, dy, unit });
        list.push(Value::Object(b.keys.clone()));
    }
    meta.insert("buffers".into(), Value::Array(list));
    meta.insert("data".into(), Value::String(encoding));
    Ok(Measured { format: "mi", channels, metadata: meta })
}
