//! NanoFocus µsurf NMS (confocal microscope), version OM_MS_2.0.

use super::bytes::{dims, Bytes, Number};
use super::{grid, positive, Format, Measured, UNNAMED};
use gfmd::error::{Error, Result};
use serde_json::{Map, Value};

pub(super) const FORMAT: Format = Format {
    name: "nms",
    description: "NanoFocus µsurf NMS, OM_MS_2.0 (no signature: recognised by its extension only)",
    extensions: &["nms"],
    detect: |_, ext| ext == "nms",
    read: |b, _| nms(b),
};

/// Where the points begin.
const DATA: usize = 3468;

fn u32_at(b: &[u8], at: usize) -> Result<u32> {
    Bytes::new(b).at(at).u32()
}
fn f64_at(b: &[u8], at: usize) -> Result<f64> {
    Bytes::new(b).at(at).f64()
}

/// NanoFocus NMS: a 3468-byte header at fixed offsets (data type at 0, 2 = uint16; dimension
/// type at 4, 1 = area, 0 = profile; counts n_low, n_high at 8, 12 and heights f_low, f_high
/// in µm at 16, 24 that they map to; version "OM_MS_2.0" at 32; nx, ny at 1368; spacing in nm
/// at 1376; an intensity flag at 1416), then nx·ny uint16 points in rows of nx and, with the
/// flag, nx·ny bytes of intensity, 0 where nothing was measured (undefined points).
pub fn nms(bytes: &[u8]) -> Result<Measured> {
    let head = Header::parse(bytes)?;
    let (nx, ny) = (head.nx, head.ny);
    let n = nx * ny;
    let need = n * if head.intensity { 3 } else { 2 };
    let mut data = Bytes::new(bytes).at(DATA);
    data.skip(need).map_err(|_| {
        Error::input(format!(
            "truncated: a {nx}x{ny} NMS map{} needs {need} bytes after the header, the file has {}",
            if head.intensity { " with intensities" } else { "" },
            bytes.len() - DATA
        ))
    })?;
    let mut data = data.at(DATA);
    let points = data.numbers(n, Number::U16)?;
    let light = data.take(if head.intensity { n } else { 0 })?;
    let (f_low, n_low, step) = (head.f_low, head.n_low, head.step);
    let h: Vec<f64> = points
        .into_iter()
        .enumerate()
        .map(|(i, v)| {
            if head.intensity && light[i] == 0 {
                f64::NAN
            } else {
                (f_low + (v - n_low) * step) * 1e-6
            }
        })
        .collect();
    let mut meta = Map::new();
    let text = |at: usize, len: usize| {
        let s = &bytes[at..at + len];
        let s = s.split(|c| *c == 0).next().unwrap_or(s);
        String::from_utf8_lossy(s).trim().to_string()
    };
    meta.insert("version".into(), Value::String(VERSION.into()));
    meta.insert("image".into(), Value::String(text(52, 64)));
    meta.insert("date".into(), Value::String(text(1076, 20)));
    meta.insert("z_range_um".into(), Value::from(vec![f_low, head.f_high]));
    let spacing = (
        positive(head.dx, "NMS x spacing (nm)")? * 1e-9,
        positive(head.dy, "NMS y spacing (nm)")? * 1e-9,
    );
    Ok(Measured::single("nms", UNNAMED, grid(h, ny, nx)?, spacing, "m", meta))
}

/// The only version read.
const VERSION: &str = "OM_MS_2.0";

/// The header's fields: the grid, the counts `n_low` and the heights `f_low`, `f_high` (µm)
/// they map to with `step` µm per count, the spacings (nm) and whether intensities follow.
struct Header {
    nx: usize,
    ny: usize,
    n_low: f64,
    f_low: f64,
    f_high: f64,
    step: f64,
    dx: f64,
    dy: f64,
    intensity: bool,
}

impl Header {
    fn parse(bytes: &[u8]) -> Result<Header> {
        if bytes.len() < DATA {
            return Err(Error::input(format!(
                "truncated: an NMS header has {DATA} bytes, the file {}",
                bytes.len()
            )));
        }
        let version = String::from_utf8_lossy(&bytes[32..41]).to_string();
        if version != VERSION {
            return Err(Error::input(format!(
                "not an NMS file of version OM_MS_2.0 (the only layout read): the version field \
                 says {version:?}"
            )));
        }
        if bytes[0] != 2 {
            return Err(Error::input(format!(
                "NMS data type {} is not read (2, 16-bit points, is)",
                bytes[0]
            )));
        }
        let (nx, ny) = dims(u32_at(bytes, 1368)?, u32_at(bytes, 1372)?)?;
        if bytes[4] != 1 {
            return Err(Error::input(format!(
                "this NMS file holds a line scan (a profile of {nx} points, dimension type {}), \
                 not a 2-D map; gfmd needs an areal topography",
                bytes[4]
            )));
        }
        let (n_low, n_high) = (u32_at(bytes, 8)? as f64, u32_at(bytes, 12)? as f64);
        let (f_low, f_high) = (f64_at(bytes, 16)?, f64_at(bytes, 24)?);
        let (dx, dy) = (f64_at(bytes, 1376)?, f64_at(bytes, 1384)?);
        let intensity = u32_at(bytes, 1416)? as i32 > 0;
        let step = (f_high - f_low) / (n_high - n_low);
        if !step.is_finite() || !f_low.is_finite() {
            return Err(Error::input(format!(
                "NMS height scale is not usable: counts {n_low}..{n_high} map to {f_low}..{f_high} µm"
            )));
        }
        Ok(Header { nx, ny, n_low, f_low, f_high, step, dx, dy, intensity })
    }
}
