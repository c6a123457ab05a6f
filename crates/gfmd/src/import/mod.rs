//! Measured topographies in: instrument files → heights in metres on a regular grid.
//!
//! The format is recognised from the file's content (the extension is only a hint for text and
//! `.npy`). Readers return every channel the file holds; undefined points are NaN.
//! The layouts were read from the public specifications (ISO 25178-71 SDF, ISO 25178-72 X3P)
//! and from the documented behaviour of public readers; the code here is our own.

mod binary;
mod text;
mod vendor;
pub mod prepare;

use crate::error::{Error, Result};
use ndarray::Array2;
use serde_json::{Map, Value};
use std::path::Path;

/// One channel of a measured file.
#[derive(Clone, Debug)]
pub struct Channel {
    pub name: String,
    /// Heights, shape (ny, nx), in `unit`; NaN where undefined.
    pub heights: Array2<f64>,
    pub dx: f64,
    pub dy: f64,
    /// "m" when the file says what its lengths are; otherwise "unknown" (values as stored).
    pub unit: String,
}

#[derive(Clone, Debug)]
pub struct Measured {
    pub format: &'static str,
    pub channels: Vec<Channel>,
    /// Metadata the file carries (instrument, dates, ...), as found.
    pub metadata: Map<String, Value>,
}

/// Formats `import-surface` reads, for messages.
pub const SUPPORTED: &str = "X3P (ISO 25178-72), SDF (ISO 25178-71, ASCII and binary), Digital Surf SUR, \
Wyko OPD, Bruker/DI Nanoscope, Sensofar PLU (.plu), Zygo MetroPro DAT, Alicona AL3D, text matrix with a Gwyddion header, XYZ text on a regular grid, CSV or whitespace matrix, .npy";

/// What a reader needs besides the bytes: a pixel size for formats that carry none.
#[derive(Clone, Debug, Default)]
pub struct Hints {
    pub pixel_size: Option<f64>,
    pub unit: Option<String>,
}

/// Metres per unit of a length unit as instruments spell it.
pub fn metres_per(unit: &str) -> Option<f64> {
    let u = unit.trim().trim_matches('\0').trim();
    Some(match u {
        "m" => 1.0,
        "dm" => 1e-1,
        "cm" => 1e-2,
        "mm" => 1e-3,
        "µm" | "um" | "μm" | "micron" | "microns" => 1e-6,
        "nm" => 1e-9,
        "Å" | "A" | "angstrom" => 1e-10,
        "pm" => 1e-12,
        _ => return None,
    })
}

pub fn read(path: &Path, hints: &Hints) -> Result<Measured> {
    let bytes = std::fs::read(path).map_err(|e| Error::io("cannot read", path, e))?;
    read_bytes(&bytes, path, hints).map_err(|e| e.at(path))
}

pub fn read_bytes(bytes: &[u8], path: &Path, hints: &Hints) -> Result<Measured> {
    let ext = path.extension().map(|e| e.to_string_lossy().to_lowercase()).unwrap_or_default();
    if bytes.is_empty() {
        return Err(Error::input("the file is empty"));
    }
    if bytes.starts_with(b"PK\x03\x04") {
        return binary::x3p(bytes);
    }
    if bytes.starts_with(b"aISO") {
        return text::sdf_ascii(bytes);
    }
    if bytes.starts_with(b"bISO") {
        return binary::sdf_binary(bytes);
    }
    if bytes.starts_with(b"DIGITAL SURF") {
        return binary::sur(bytes);
    }
    if bytes.len() > 11 && &bytes[2..11] == b"Directory" {
        return vendor::opd(bytes);
    }
    if bytes.starts_with(b"\\*File list") {
        return vendor::nanoscope(bytes);
    }
    if bytes.starts_with(b"\x88\x1b\x03\x6f") || bytes.starts_with(b"\x88\x1b\x03\x70") || bytes.starts_with(b"\x88\x1b\x03\x71") {
        return vendor::metropro(bytes);
    }
    if bytes.starts_with(b"AliconaImaging") {
        return vendor::al3d(bytes);
    }
    if ext == "plu" || ext == "apx" {
        // Sensofar PLU has no magic number: trust the extension.
        return vendor::plu(bytes);
    }
    if bytes.starts_with(b"\x93NUMPY") {
        return binary::npy(bytes, hints);
    }
    if let Ok(s) = std::str::from_utf8(bytes) {
        return text::text(s, &ext, hints);
    }
    Err(Error::input(format!("unsupported format (not recognised from its content); supported: {SUPPORTED}")))
}

/// The channel to use when none is asked for: the first one measured in lengths (a height
/// channel; on an AFM the closed-loop height sensor comes before the piezo height), else the first.
pub fn default_channel(m: &Measured) -> usize {
    m.channels.iter().position(|c| c.unit == "m").unwrap_or(0)
}

pub(crate) fn grid(values: Vec<f64>, ny: usize, nx: usize) -> Result<Array2<f64>> {
    Array2::from_shape_vec((ny, nx), values).map_err(|_| Error::input(format!("the data do not fill a {ny}x{nx} grid")))
}

pub(crate) fn positive(v: f64, what: &str) -> Result<f64> {
    if v.is_finite() && v > 0.0 {
        Ok(v)
    } else {
        Err(Error::input(format!("{what} must be positive and finite, the file says {v}")))
    }
}
