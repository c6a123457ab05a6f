//! Zygo MetroPro DAT.

use super::bytes::dims;
use super::bytes::{be_f32, be_u16, be_u32};
use super::{grid, positive, Channel, Format, Measured};
use gfmd::error::{Error, Result};
use serde_json::{Map, Value};

pub(super) const FORMAT: Format = Format {
    name: "metropro",
    description: "Zygo MetroPro DAT",
    extensions: &["dat"],
    detect: |b, _| {
        [&b"\x88\x1b\x03\x6f"[..], b"\x88\x1b\x03\x70", b"\x88\x1b\x03\x71"]
            .iter()
            .any(|m| b.starts_with(m))
    },
    read: |b, _| metropro(b),
};

/// Zygo MetroPro DAT: a big-endian header (offsets of the public format description), the
/// intensity buckets, then 32-bit phase values; heights = phase · S · O · λ / R, where S is the
/// interferometric scale factor, O the obliquity, λ the wavelength and R the phase resolution.
pub fn metropro(bytes: &[u8]) -> Result<Measured> {
    let header_size = be_u32(bytes, 6)? as usize;
    let (ac_w, ac_h, buckets) =
        (be_u16(bytes, 52)? as usize, be_u16(bytes, 54)? as usize, be_u16(bytes, 56)? as usize);
    let (nx, ny) = dims(be_u16(bytes, 68)? as usize, be_u16(bytes, 70)? as usize)?;
    let (scale, wavelength, obliquity) =
        (be_f32(bytes, 164)?, be_f32(bytes, 168)?, be_f32(bytes, 176)?);
    let lateral = positive(be_f32(bytes, 184)?, "lateral resolution")?;
    let resolution = match be_u16(bytes, 218)? {
        0 => 4096.0,
        1 => 32768.0,
        2 => 131072.0,
        r => {
            return Err(Error::input(format!(
                "phase resolution code {r} (0, 1 or 2 expected): corrupt file?"
            )))
        }
    };
    let sign = if be_u16(bytes, 232)? != 0 { -1.0 } else { 1.0 };
    let z = sign * scale * obliquity * wavelength / resolution;
    let start = header_size + 2 * buckets * ac_h * ac_w;
    let data = bytes.get(start..start + 4 * nx * ny).ok_or_else(|| {
        Error::input(format!("truncated: the phase data of {nx}x{ny} points does not fit the file"))
    })?;
    let h: Vec<f64> = data
        .chunks_exact(4)
        .map(|c| {
            let v = i32::from_be_bytes([c[0], c[1], c[2], c[3]]);
            if v >= 2_147_483_640 {
                f64::NAN
            } else {
                v as f64 * z
            }
        })
        .collect();
    let mut meta = Map::new();
    meta.insert("wavelength_m".into(), Value::from(wavelength));
    Ok(Measured {
        format: "metropro",
        channels: vec![Channel {
            name: "Default".into(),
            heights: grid(h, ny, nx)?,
            dx: lateral,
            dy: lateral,
            unit: "m".into(),
        }],
        metadata: meta,
    })
}
