//! A .npy array of heights (no pixel size in the file).

use super::{metres_per, positive, Format, Hints, Measured, UNNAMED};
use gfmd::error::{Error, Result};
use serde_json::Map;

pub(super) const FORMAT: Format = Format {
    name: "npy",
    description: "NumPy .npy, float64 or float32 (give --pixel-size and --unit)",
    extensions: &["npy"],
    detect: |b, _| b.starts_with(b"\x93NUMPY"),
    read: npy,
};

/// A .npy array of heights; the pixel size comes from --pixel-size.
pub fn npy(bytes: &[u8], hints: &Hints) -> Result<Measured> {
    let a = gfmd::npy::read_f64(bytes, Some(bytes.len() as u64))?;
    if a.is_empty() {
        return Err(Error::input(format!("the array is empty ({}x{})", a.nrows(), a.ncols())));
    }
    let d = hints.pixel_size.ok_or_else(|| {
        Error::input("a .npy carries no pixel size: give --pixel-size (and --unit)")
    })?;
    let (f, unit) = match &hints.unit {
        Some(u) => (
            metres_per(u).ok_or_else(|| Error::input(format!("unknown unit '{u}'")))?,
            "m".to_string(),
        ),
        None => (1.0, "unknown".to_string()),
    };
    let d = positive(d, "--pixel-size")? * f;
    let heights = a.as_standard_layout().mapv(|v| v * f);
    Ok(Measured::single("npy", UNNAMED, heights, (d, d), &unit, Map::new()))
}
