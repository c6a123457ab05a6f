//! Keysight / Agilent (Molecular Imaging) PicoView MI.

use super::bytes::{dims, Bytes, Number};
use super::{grid, positive, rows_reversed, value_unit, Channel, Format, Measured};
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
    let Header { mut meta, buffers, encoding, start } = header(bytes)?;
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
    let block = nx * ny * number.size();
    // Check that every channel is there before reading any.
    Bytes::new(bytes).at(start).skip(block.saturating_mul(buffers.len())).map_err(|_| {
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
    for (k, b) in buffers.iter().enumerate() {
        let raw = Bytes::new(bytes).at(start + k * block).numbers(nx * ny, number)?;
        let (scale, unit) = b.scale(range)?;
        let h = rows_reversed(&raw, nx, |v| v * scale);
        channels.push(Channel { name: b.label.clone(), heights: grid(h, ny, nx)?, dx, dy, unit });
    }
    let list = buffers.into_iter().map(|b| Value::Object(b.keys)).collect();
    meta.insert("buffers".into(), Value::Array(list));
    meta.insert("data".into(), Value::String(encoding));
    Ok(Measured { format: "mi", channels, metadata: meta })
}

impl Buffer {
    /// The channel's unit, and the factor from a count to a value in it: bufferRange over
    /// the count of full scale `range`, in metres where bufferUnit is a length.
    fn scale(&self, range: f64) -> Result<(f64, String)> {
        let field = |key: &str| self.keys.get(key).and_then(Value::as_str).unwrap_or("");
        let full = field("bufferRange").parse::<f64>().map_err(|_| {
            Error::input(format!("MI channel {}: no number for bufferRange", self.label))
        })?;
        let (factor, unit) = value_unit(field("bufferUnit"));
        Ok((full / range * factor, unit))
    }
}

/// The text header: its keys before the first channel, the channels, the `data` line's
/// encoding and the offset of the first point.
struct Header {
    meta: Map<String, Value>,
    buffers: Vec<Buffer>,
    encoding: String,
    start: usize,
}

fn header(bytes: &[u8]) -> Result<Header> {
    let mut meta = Map::new();
    let mut buffers: Vec<Buffer> = Vec::new();
    let mut pos = 0;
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
            file_type(line, key, value)?;
            continue;
        }
        if key == "data" {
            return Ok(Header { meta, buffers, encoding: value.to_string(), start: pos });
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
    Err(Error::input("MI header without its 'data' line: truncated?"))
}

/// The first line must say `fileType Image`.
fn file_type(line: &str, key: &str, value: &str) -> Result<()> {
    match (key, value) {
        ("fileType", "Image") => Ok(()),
        ("fileType", "Spectroscopy") => {
            Err(Error::input("holds spectroscopy curves (fileType Spectroscopy), not an image"))
        }
        _ => Err(Error::input(format!("MI header starts with '{line}', not 'fileType Image'"))),
    }
}
