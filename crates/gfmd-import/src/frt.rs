//! FRT MicroProf (Fries Research & Technology optical profilometers).

use super::bytes::{dims, Bytes};
use super::{grid, positive, Channel, Format, Measured};
use gfmd::error::{Error, Result};
use serde_json::{Map, Value};

pub(super) const FORMAT: Format = Format {
    name: "frt",
    description: "FRT MicroProf (Fries Research & Technology)",
    extensions: &["frt"],
    detect: |b, _| b.starts_with(b"FRTM_GLIDERV"),
    read: |b, _| frt(b),
};

/// Block holding the topography.
const TOPOGRAPHY: u16 = 0x000b;
/// Block holding several images, each with its own header (files without block 0x000b).
const IMAGES: u16 = 0x007d;
/// Image types of block 0x007d that are heights: topography, thickness, sample thickness, AFM.
const HEIGHT_TYPES: u32 = 0x0004 | 0x0080 | 0x0800 | 0x1000;

/// A raster of `bits`-bit points (16: unsigned, 32: signed), stored row by row from the bottom
/// line of the image up; 1 marks an undefined point. Our row 0 is the image's top line.
fn raster(
    data: &[u8],
    nx: usize,
    ny: usize,
    bits: u32,
    scale: f64,
) -> Result<ndarray::Array2<f64>> {
    let size = match bits {
        16 => 2,
        32 => 4,
        other => {
            return Err(Error::input(format!(
                "FRT points of {other} bits are not read (16 and 32 are)"
            )))
        }
    };
    let need = nx * ny * size;
    if data.len() < need {
        return Err(Error::input(format!(
            "truncated: the FRT block holds {} bytes, {nx}x{ny} points of {size} bytes need {need}",
            data.len()
        )));
    }
    let mut h = Vec::with_capacity(nx * ny);
    for y in (0..ny).rev() {
        for c in data[y * nx * size..(y + 1) * nx * size].chunks_exact(size) {
            let v = if size == 2 {
                u16::from_le_bytes([c[0], c[1]]) as i64
            } else {
                i32::from_le_bytes([c[0], c[1], c[2], c[3]]) as i64
            };
            h.push(if v == 1 { f64::NAN } else { v as f64 * scale });
        }
    }
    grid(h, ny, nx)
}

/// FRT MicroProf, as SurfaceTopography's reader describes it: "FRTM_GLIDERV", a version ("1.00":
/// 32-bit block sizes, "1.01": 64-bit), a block count, then blocks of a 16-bit tag, a size and
/// the data. Block 0x0066 holds the grid (nx, ny, bits per point), 0x0067 the physical sizes in
/// metres, 0x006c the height scale (metres per count), 0x000b the topography; files without
/// 0x000b keep their height images in block 0x007d.
pub fn frt(bytes: &[u8]) -> Result<Measured> {
    let mut b = Bytes::new(bytes);
    b.skip(12)?;
    let version = b.text(4)?;
    let wide = match version.as_str() {
        "1.00" => false,
        "1.01" => true,
        v => {
            return Err(Error::input(format!("FRT version '{v}' is not read (1.00 and 1.01 are)")))
        }
    };
    let count = b.u16()?;
    let mut blocks: Vec<(u16, &[u8])> = Vec::new();
    for _ in 0..count {
        let tag = b.u16()?;
        let size = if wide {
            let lo = b.u32()? as u64;
            lo | (b.u32()? as u64) << 32
        } else {
            b.u32()? as u64
        };
        let size = usize::try_from(size)
            .map_err(|_| Error::input(format!("FRT block {tag:#06x} of {size} bytes")))?;
        blocks.push((tag, b.take(size)?));
    }
    let block = |tag: u16| blocks.iter().find(|(t, _)| *t == tag).map(|(_, d)| *d);
    let need = |tag: u16, what: &str| {
        block(tag)
            .ok_or_else(|| Error::input(format!("FRT file without its {what} (block {tag:#06x})")))
    };
    let mut g = Bytes::new(need(0x0066, "grid")?);
    let (nx, ny) = dims(g.u32()?, g.u32()?)?;
    let bits = g.u32()?;
    let mut s = Bytes::new(need(0x0067, "physical sizes")?);
    let (sx, sy) = (positive(s.f64()?, "FRT x size")?, positive(s.f64()?, "FRT y size")?);
    let (ox, oy) = (s.f64()?, s.f64()?);
    let mut z = Bytes::new(need(0x006c, "height scale")?);
    z.skip(4)?;
    let scale = z.f64()?;
    if !scale.is_finite() || scale == 0.0 {
        return Err(Error::input(format!("FRT height scale {scale}: corrupt file?")));
    }
    let mut channels = Vec::new();
    if let Some(data) = block(TOPOGRAPHY) {
        channels.push(Channel {
            name: "default".into(),
            heights: raster(data, nx, ny, bits, scale)?,
            dx: sx / nx as f64,
            dy: sy / ny as f64,
            unit: "m".into(),
        });
    } else if let Some(data) = block(IMAGES) {
        let mut m = Bytes::new(data);
        m.skip(8)?;
        while m.pos < data.len() {
            let kind = m.u32()?;
            let (nx, ny) = dims(m.u32()?, m.u32()?)?;
            let bits = m.u32()?;
            let size = if bits == 16 { 2 } else { 4 };
            let raw =
                m.take(nx.checked_mul(ny).and_then(|n| n.checked_mul(size)).unwrap_or(usize::MAX))?;
            if kind & HEIGHT_TYPES == 0 {
                continue;
            }
            let name = match kind & 0xffdf {
                4 => "Topography",
                128 => "Thickness",
                2048 => "Sample thickness",
                4096 => "AFM",
                _ => "Unknown",
            };
            let sensor = if kind & 0x1000_0000 != 0 { "bottom" } else { "top" };
            channels.push(Channel {
                name: format!("{name} ({sensor} sensor) {}", ((kind & 0x0f00_0000) >> 24) + 1),
                heights: raster(raw, nx, ny, bits, scale)?,
                dx: sx / nx as f64,
                dy: sy / ny as f64,
                unit: "m".into(),
            });
        }
    }
    if channels.is_empty() {
        return Err(Error::input(
            "the FRT file holds no topography (no block 0x000b, no height image in block 0x007d)",
        ));
    }
    let mut meta = Map::new();
    meta.insert("version".into(), Value::String(version));
    meta.insert("x_offset_m".into(), Value::from(ox));
    meta.insert("y_offset_m".into(), Value::from(oy));
    meta.insert("height_scale_m".into(), Value::from(scale));
    if let Some(d) = block(0x008e) {
        // Serial number: a 32-bit length, then the text.
        let mut t = Bytes::new(d);
        if let Ok(n) = t.u32() {
            if let Ok(serial) = t.text(n as usize) {
                meta.insert("serial_number".into(), Value::String(serial));
            }
        }
    }
    if let Some(d) = block(0x0072) {
        if let Ok(start) = Bytes::new(d).u32() {
            if start != 0 && start != u32::MAX {
                meta.insert("measurement_started_unix".into(), Value::from(start));
            }
        }
    }
    Ok(Measured { format: "frt", channels, metadata: meta })
}
