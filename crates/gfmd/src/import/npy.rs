//! A .npy array of heights (no pixel size in the file).

use super::{metres_per, positive, Channel, Format, Hints, Measured};
use crate::error::{Error, Result};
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
    use ndarray::Array2;
    use ndarray_npy::ReadNpyExt;
    let read = |b: &[u8]| -> Option<Array2<f64>> {
        Array2::<f64>::read_npy(std::io::Cursor::new(b)).ok().or_else(|| {
            Array2::<f32>::read_npy(std::io::Cursor::new(b)).ok().map(|a| a.mapv(f64::from))
        })
    };
    let a = read(bytes).ok_or_else(|| Error::input("not a 2D float64 or float32 .npy array"))?;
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
    Ok(Measured {
        format: "npy",
        channels: vec![Channel { name: "Default".into(), heights, dx: d, dy: d, unit }],
        metadata: Map::new(),
    })
}
