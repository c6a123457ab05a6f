//! Zygo MetroPro DAT.

use super::bytes::{dims, Bytes, Number, Order};
use super::{grid, positive, Format, Measured, UNNAMED};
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
    let b = Bytes::with_order(bytes, Order::Big);
    let truncated = |_| Error::input("truncated MetroPro header");
    let u16_at = |at: usize| b.at(at).u16().map_err(truncated);
    let f32_at = |at: usize| b.at(at).f32().map_err(truncated);
    let header_size = b.at(6).u32().map_err(truncated)? as usize;
    let (ac_w, ac_h, buckets) = (u16_at(52)? as usize, u16_at(54)? as usize, u16_at(56)? as usize);
    let (nx, ny) = dims(u16_at(68)? as usize, u16_at(70)? as usize)?;
    let (scale, wavelength, obliquity) = (f32_at(164)?, f32_at(168)?, f32_at(176)?);
    let lateral = positive(f32_at(184)?, "lateral resolution")?;
    let resolution = match u16_at(218)? {
        0 => 4096.0,
        1 => 32768.0,
        2 => 131072.0,
        r => {
            return Err(Error::input(format!(
                "phase resolution code {r} (0, 1 or 2 expected): corrupt file?"
            )))
        }
    };
    let sign = if u16_at(232)? != 0 { -1.0 } else { 1.0 };
    let z = sign * scale * obliquity * wavelength / resolution;
    let start = header_size + 2 * buckets * ac_h * ac_w;
    let phase = b.at(start).numbers(nx * ny, Number::I32).map_err(|_| {
        Error::input(format!("truncated: the phase data of {nx}x{ny} points does not fit the file"))
    })?;
    // Counts from 2^31 - 8 up mark the points not measured.
    let h =
        phase.into_iter().map(|v| if v >= 2_147_483_640.0 { f64::NAN } else { v * z }).collect();
    let mut meta = Map::new();
    meta.insert("wavelength_m".into(), Value::from(wavelength));
    Ok(Measured::single("metropro", UNNAMED, grid(h, ny, nx)?, (lateral, lateral), "m", meta))
}
