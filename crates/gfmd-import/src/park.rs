//! Park Systems TIFF: a TIFF whose private tags hold the measurement. Detection takes every TIFF
//! (TIFF-based formats of other makers go before this one in [`super::FORMATS`]); a TIFF without
//! Park's tags is refused with what it is.

use super::bytes::{dims, Bytes, Number};
use super::limits;
use super::tiff::{is_tiff, Tiff};
use super::{grid, metres_per, positive, Format, Measured};
use gfmd::error::{Error, Result};
use serde_json::{Map, Value};

pub(super) const FORMAT: Format = Format {
    name: "park",
    description: "Park Systems TIFF (the heights in Park's private tags; other TIFFs are refused)",
    extensions: &["tiff", "tif"],
    detect: |b, _| is_tiff(b),
    read: |b, _| park(b),
};

const TAG_MAGIC: u16 = 50432;
const TAG_VERSION: u16 = 50433;
const TAG_DATA: u16 = 50434;
const TAG_HEADER: u16 = 50435;
const MAGIC: u64 = 0x0E03_1301;

/// Little-endian fields of Park's header block at fixed offsets. [`header`] checks the
/// block's length against its version, so that every field read here lies within it (a
/// default would stand in for one that did not).
struct Header<'a>(Bytes<'a>);

impl Header<'_> {
    fn u32(&self, at: usize) -> u32 {
        self.0.at(at).u32().unwrap_or_default()
    }
    fn i32(&self, at: usize) -> i32 {
        self.0.at(at).i32().unwrap_or_default()
    }
    fn f64(&self, at: usize) -> f64 {
        self.0.at(at).f64().unwrap_or_default()
    }
    /// UTF-16LE text of `chars` characters, up to the first NUL.
    fn text(&self, at: usize, chars: usize) -> String {
        let mut b = self.0.at(at);
        let units: Vec<u16> =
            (0..chars).map_while(|_| b.u16().ok()).take_while(|u| *u != 0).collect();
        String::from_utf16_lossy(&units).trim().to_string()
    }
}

/// What the header says of the map: grid, scan size (µm), height scale and data type.
struct Map2d {
    nx: usize,
    ny: usize,
    sx: f64,
    sy: f64,
    gain: f64,
    scale: f64,
    offset: f64,
    unit: String,
    /// 0 int16, 1 int32, 2 float32.
    data_type: u32,
}

/// Park Systems TIFF: tag 50432 holds the magic 0x0E031301, 50433 the version (1 or 2), 50435 a
/// header (image type, source name, grid, scan size in µm, data gain, scale, offset and unit,
/// in v2 the data type), 50434 the points: int16 (v1), int16, int32 or float32 (v2), rows of
/// nx, the first row at the bottom of the image (largest y first in our rows: row 0 is the
/// last stored). Height = gain × (scale × point + offset) in the data unit (µm where it is
/// blank; a scale of 0 means 1), as Gwyddion's psia module reads it.
pub fn park(bytes: &[u8]) -> Result<Measured> {
    let t = Tiff::parse(bytes)?;
    if t.uint(0, TAG_MAGIC) != Some(MAGIC) {
        return Err(Error::input(
            "a TIFF without Park Systems' private tags (50432-50435) or JPK's scan tags: an \
             image, not a height map gfmd reads; export the heights from the instrument's \
             software as a format of --formats (a text matrix, .npy with --pixel-size and \
             --unit, ...)",
        ));
    }
    if t.ifds.len() > 1 {
        return Err(Error::input(format!(
            "a Park Systems TIFF with {} images: only single-image files are read",
            t.ifds.len()
        )));
    }
    let version = t.uint(0, TAG_VERSION).unwrap_or(0);
    let h = header(&t, version)?;
    let m = map(&h, version)?;
    let heights = heights(&t, &m)?;
    let (nx, ny) = (m.nx, m.ny);
    let heights = grid(heights, ny, nx)?;
    let dx = positive(m.sx, "scan size x (µm)")? * 1e-6 / nx as f64;
    let dy = positive(m.sy, "scan size y (µm)")? * 1e-6 / ny as f64;
    let meta = metadata(&t, &h, &m, version);
    Ok(Measured::single("park", &h.text(4, 32), heights, (dx, dy), "m", meta))
}

/// The header block of tag 50435, as long as its version needs.
fn header<'a>(t: &Tiff<'a>, version: u64) -> Result<Header<'a>> {
    let header = t
        .entry(0, TAG_HEADER)
        .map(|e| t.bytes(e))
        .ok_or_else(|| Error::input("Park Systems TIFF without its header tag 50435"))?;
    let need = match version {
        0x100_0001 => 284,
        0x100_0002 => 408,
        v => {
            return Err(Error::input(format!(
                "Park Systems TIFF version {v:#x}: only versions 1 and 2 are read"
            )))
        }
    };
    if header.len() < need {
        return Err(Error::input(format!(
            "truncated: the Park Systems header has {} bytes, version {} needs {need}",
            header.len(),
            version & 0xff
        )));
    }
    Ok(Header(Bytes::new(header)))
}

/// The map the header describes; a line profile or data of an unknown kind is refused.
fn map(h: &Header, version: u64) -> Result<Map2d> {
    let image_type = h.u32(0);
    if image_type != 0 && image_type != 2 {
        let what = match image_type {
            1 => "a line profile",
            _ => "an unknown kind of data",
        };
        return Err(Error::input(format!(
            "this Park Systems TIFF holds {what} (image type {image_type}), not a 2-D map"
        )));
    }
    let (nx, ny) = dims(h.u32(100), h.u32(104))?;
    let scale = h.f64(228);
    let unit = match h.text(244, 8) {
        u if u.is_empty() => "um".to_string(),
        u => u,
    };
    let data_type = if version == 0x100_0002 { h.u32(348) } else { 0 };
    if data_type > 2 {
        return Err(Error::input(format!("Park Systems data type {data_type} is not read")));
    }
    Ok(Map2d {
        nx,
        ny,
        sx: h.f64(140),
        sy: h.f64(148),
        gain: h.f64(220),
        scale: if scale == 0.0 { 1.0 } else { scale },
        offset: h.f64(236),
        unit,
        data_type,
    })
}

/// The heights in metres, rows from the top of the image; a stored value that is not finite
/// is undefined (NaN).
fn heights(t: &Tiff, m: &Map2d) -> Result<Vec<f64>> {
    let (nx, ny, unit) = (m.nx, m.ny, &m.unit);
    let kind = match m.data_type {
        0 => Number::I16,
        1 => Number::I32,
        _ => Number::F32,
    };
    let size = kind.size();
    let metres = metres_per(unit).ok_or_else(|| {
        Error::input(format!("Park Systems data unit '{unit}' is not a length: not a height map"))
    })?;
    let (z, z0) = (metres * m.gain * m.scale, metres * m.gain * m.offset);
    if !z.is_finite() || z == 0.0 || !z0.is_finite() {
        return Err(Error::input(format!(
            "Park Systems height scale (gain {} × scale {}) is not usable",
            m.gain, m.scale
        )));
    }
    let data = t
        .entry(0, TAG_DATA)
        .map(|e| t.bytes(e))
        .ok_or_else(|| Error::input("Park Systems TIFF without its data tag 50434"))?;
    let n = nx * ny;
    let data = data.get(..n * size).ok_or_else(|| {
        Error::input(format!(
            "truncated: the Park Systems data tag has {} bytes, a {nx}x{ny} map needs {}",
            data.len(),
            n * size
        ))
    })?;
    limits::require(limits::grid_bytes(nx, ny, 8), &format!("a {nx}x{ny} Park Systems map"))?;
    Ok(data
        .chunks_exact(size * nx)
        .rev()
        .flat_map(|row| row.chunks_exact(size))
        .map(|c| {
            let v = Bytes::new(c).number(kind).unwrap_or(f64::NAN);
            if v.is_finite() {
                v * z + z0
            } else {
                f64::NAN
            }
        })
        .collect())
}

/// The header's description of the scan, and the TIFF's software and date.
fn metadata(t: &Tiff, h: &Header, m: &Map2d, version: u64) -> Map<String, Value> {
    let mut meta = Map::new();
    let mut put = |k: &str, v: Value| {
        meta.insert(k.to_string(), v);
    };
    put("source_name", h.text(4, 32).into());
    put("image_mode", h.text(68, 8).into());
    put("scan_rate_hz", h.f64(172).into());
    put("set_point", format!("{} {}", h.f64(180), h.text(188, 8)).into());
    put("tip_bias_v", h.f64(204).into());
    put("sample_bias_v", h.f64(212).into());
    put("data_gain", m.gain.into());
    put("data_scale_factor", m.scale.into());
    put("data_offset", m.offset.into());
    put("data_unit", m.unit.clone().into());
    put("forward", (h.u32(128) != 0).into());
    put("scan_up", (h.u32(132) != 0).into());
    put("swap_xy", (h.u32(136) != 0).into());
    put("angle_deg", h.f64(108).into());
    put("x_offset_um", h.f64(156).into());
    put("y_offset_um", h.f64(164).into());
    put("data_min", h.i32(260).into());
    put("data_max", h.i32(264).into());
    if version == 0x100_0002 {
        put("cantilever", h.text(376, 16).into());
        put("ncm_amplitude", h.f64(360).into());
        put("ncm_frequency_hz", h.f64(368).into());
    }
    for (tag, key) in [(305u16, "software"), (306, "date")] {
        if let Some(s) = t.ascii(0, tag) {
            put(key, s.into());
        }
    }
    meta
}
