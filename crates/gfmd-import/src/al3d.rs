//! Alicona AL3D.

use super::bytes::{dims, Bytes, Number};
use super::{grid, positive, Format, Measured, UNNAMED};
use gfmd::error::{Error, Result};
use serde_json::{Map, Value};

pub(super) const FORMAT: Format = Format {
    name: "al3d",
    description: "Alicona AL3D",
    extensions: &["al3d"],
    detect: |b, _| b.starts_with(b"AliconaImaging"),
    read: |b, _| al3d(b),
};

/// Alicona AL3D: a magic line, then 52-byte tags (20-byte key, 30-byte value, CR LF); the
/// depth image is float32 in metres at DepthImageOffset, rows padded to 8 bytes.
pub fn al3d(bytes: &[u8]) -> Result<Measured> {
    let mut b = Bytes::new(bytes);
    b.skip(17)?;
    let mut tags = Map::new();
    let read_tag = |b: &mut Bytes| -> Result<(String, String)> {
        let (k, v) = (b.text(20)?, b.text(30)?);
        if b.take(2)? != b"\r\n" {
            return Err(Error::input("AL3D tag not terminated by CR LF: corrupt header"));
        }
        Ok((k, v))
    };
    let (k, _) = read_tag(&mut b)?;
    if k != "Version" {
        return Err(Error::input("AL3D header lacks its Version tag"));
    }
    let (k, count) = read_tag(&mut b)?;
    let count: usize = if k == "TagCount" {
        count.parse().map_err(|_| Error::input("unreadable AL3D TagCount"))?
    } else {
        0
    };
    for _ in 0..count.min(10_000) {
        let (k, v) = read_tag(&mut b)?;
        tags.insert(k, Value::String(v));
    }
    let get = |k: &str| -> Result<f64> {
        tags.get(k)
            .and_then(Value::as_str)
            .and_then(|v| v.trim().parse().ok())
            .ok_or_else(|| Error::input(format!("AL3D header lacks {k}")))
    };
    let (nx, ny) = dims(get("Cols")? as usize, get("Rows")? as usize)?;
    let (dx, dy) = (
        positive(get("PixelSizeXMeter")?, "PixelSizeXMeter")?,
        positive(get("PixelSizeYMeter")?, "PixelSizeYMeter")?,
    );
    let invalid = get("InvalidPixelValue").unwrap_or(f64::NAN);
    let offset = get("DepthImageOffset")? as usize;
    let stride = (nx * 4).div_ceil(8) * 8;
    let data = bytes
        .get(offset..offset + stride * (ny - 1) + nx * 4)
        .ok_or_else(|| Error::input("truncated: the depth image does not fit the file"))?;
    let mut h = Vec::with_capacity(nx * ny);
    for y in 0..ny {
        for v in Bytes::new(data).at(y * stride).numbers(nx, Number::F32)? {
            let bad =
                v.is_nan() || (invalid.is_finite() && (v - invalid).abs() < 1.5e-7 * invalid.abs());
            h.push(if bad { f64::NAN } else { v });
        }
    }
    Ok(Measured::single("al3d", UNNAMED, grid(h, ny, nx)?, (dx, dy), "m", tags))
}
