//! FRT MicroProf (Fries Research & Technology optical profilometers).

use super::bytes::{dims, Bytes, Number};
use super::{grid, positive, rows_reversed, Channel, Format, Measured};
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
    let number = match bits {
        16 => Number::U16,
        32 => Number::I32,
        other => {
            return Err(Error::input(format!(
                "FRT points of {other} bits are not read (16 and 32 are)"
            )))
        }
    };
    let (size, need) = (number.size(), nx * ny * number.size());
    let raw = Bytes::new(data).numbers(nx * ny, number).map_err(|_| {
        Error::input(format!(
            "truncated: the FRT block holds {} bytes, {nx}x{ny} points of {size} bytes need {need}",
            data.len()
        ))
    })?;
    grid(rows_reversed(&raw, nx, |v| if v == 1.0 { f64::NAN } else { v * scale }), ny, nx)
}

/// FRT MicroProf, as SurfaceTopography's reader describes it: "FRTM_GLIDERV", a version ("1.00":
/// 32-bit block sizes, "1.01": 64-bit), a block count, then blocks of a 16-bit tag, a size and
/// the data. Block 0x0066 holds the grid (nx, ny, bits per point), 0x0067 the physical sizes in
/// metres, 0x006c the height scale (metres per count), 0x000b the topography; files without
/// 0x000b keep their height images in block 0x007d.
pub fn frt(bytes: &[u8]) -> Result<Measured> {
    let (version, blocks) = parse_blocks(bytes)?;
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
    let channel = |name: String, heights: ndarray::Array2<f64>| {
        let (ny, nx) = heights.dim();
        Channel { name, heights, dx: sx / nx as f64, dy: sy / ny as f64, unit: "m".into() }
    };
    let channels = match (block(TOPOGRAPHY), block(IMAGES)) {
        (Some(data), _) => vec![channel("default".into(), raster(data, nx, ny, bits, scale)?)],
        (None, Some(data)) => {
            images(data, scale)?.into_iter().map(|(name, heights)| channel(name, heights)).collect()
        }
        (None, None) => Vec::new(),
    };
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
    instrument(&mut meta, block(0x008e), block(0x0072));
    Ok(Measured { format: "frt", channels, metadata: meta })
}

/// A block of the file: its tag and data.
type Block<'a> = (u16, &'a [u8]);

/// The version and the blocks after the signature.
fn parse_blocks(bytes: &[u8]) -> Result<(String, Vec<Block<'_>>)> {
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
    let mut blocks: Vec<Block> = Vec::new();
    for _ in 0..count {
        let tag = b.u16()?;
        let size = if wide { b.u64()? } else { b.u32()? as u64 };
        let size = usize::try_from(size)
            .map_err(|_| Error::input(format!("FRT block {tag:#06x} of {size} bytes")))?;
        blocks.push((tag, b.take(size)?));
    }
    Ok((version, blocks))
}

/// The height images of block 0x007d (name, heights), each with its own grid.
fn images(data: &[u8], scale: f64) -> Result<Vec<(String, ndarray::Array2<f64>)>> {
    let mut out = Vec::new();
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
        let name = format!("{name} ({sensor} sensor) {}", ((kind & 0x0f00_0000) >> 24) + 1);
        out.push((name, raster(raw, nx, ny, bits, scale)?));
    }
    Ok(out)
}

/// The serial number (block 0x008e: a 32-bit length, then the text) and the start of the
/// measurement (block 0x0072: Unix time), where the file has them.
fn instrument(meta: &mut Map<String, Value>, serial: Option<&[u8]>, started: Option<&[u8]>) {
    if let Some(d) = serial {
        let mut t = Bytes::new(d);
        if let Ok(n) = t.u32() {
            if let Ok(serial) = t.text(n as usize) {
                meta.insert("serial_number".into(), Value::String(serial));
            }
        }
    }
    if let Some(d) = started {
        if let Ok(start) = Bytes::new(d).u32() {
            if start != 0 && start != u32::MAX {
                meta.insert("measurement_started_unix".into(), Value::from(start));
            }
        }
    }
}
