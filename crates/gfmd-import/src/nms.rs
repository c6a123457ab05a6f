//! NanoFocus µsurf NMS (confocal microscope), version OM_MS_2.0.

use super::bytes::dims;
use super::{grid, positive, Channel, Format, Measured};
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

fn u32_at(b: &[u8], at: usize) -> u32 {
    u32::from_le_bytes(b[at..at + 4].try_into().unwrap_or_default())
}
fn f64_at(b: &[u8], at: usize) -> f64 {
    f64::from_le_bytes(b[at..at + 8].try_into().unwrap_or_default())
}

/// NanoFocus NMS: a 3468-byte header at fixed offsets (data type at 0, 2 = uint16; dimension
/// type at 4, 1 = area, 0 = profile; counts n_low, n_high at 8, 12 and heights f_low, f_high
/// in µm at 16, 24 that they map to; version "OM_MS_2.0" at 32; nx, ny at 1368; spacing in nm
/// at 1376; an intensity flag at 1416), then nx·ny uint16 points in rows of nx and, with the
/// flag, nx·ny bytes of intensity, 0 where nothing was measured (undefined points).
pub fn nms(bytes: &[u8]) -> Result<Measured> {
    if bytes.len() < DATA {
        return Err(Error::input(format!(
            "truncated: an NMS header has {DATA} bytes, the file {}",
            bytes.len()
        )));
    }
    let version = String::from_utf8_lossy(&bytes[32..41]).to_string();
    if version != "OM_MS_2.0" {
        return Err(Error::input(format!(
            "not an NMS file of version OM_MS_2.0 (the only layout read): the version field says \
             {version:?}"
        )));
    }
    if bytes[0] != 2 {
        return Err(Error::input(format!(
            "NMS data type {} is not read (2, 16-bit points, is)",
            bytes[0]
        )));
    }
    let (nx, ny) = dims(u32_at(bytes, 1368), u32_at(bytes, 1372))?;
    if bytes[4] != 1 {
        return Err(Error::input(format!(
            "this NMS file holds a line scan (a profile of {nx} points, dimension type {}), not a \
             2-D map; gfmd needs an areal topography",
            bytes[4]
        )));
    }
    let (n_low, n_high) = (u32_at(bytes, 8) as f64, u32_at(bytes, 12) as f64);
    let (f_low, f_high) = (f64_at(bytes, 16), f64_at(bytes, 24));
    let (dx, dy) = (f64_at(bytes, 1376), f64_at(bytes, 1384));
    let intensity = u32_at(bytes, 1416) as i32 > 0;
    let step = (f_high - f_low) / (n_high - n_low);
    if !step.is_finite() || !f_low.is_finite() {
        return Err(Error::input(format!(
            "NMS height scale is not usable: counts {n_low}..{n_high} map to {f_low}..{f_high} µm"
        )));
    }
    let n = nx * ny;
    let need = n * if intensity { 3 } else { 2 };
    let data = bytes.get(DATA..DATA + need).ok_or_else(|| {
        Error::input(format!(
            "truncated: a {nx}x{ny} NMS map{} needs {need} bytes after the header, the file has {}",
            if intensity { " with intensities" } else { "" },
            bytes.len() - DATA
        ))
    })?;
    let (points, light) = data.split_at(2 * n);
    let h: Vec<f64> = points
        .chunks_exact(2)
        .enumerate()
        .map(|(i, c)| {
            if intensity && light[i] == 0 {
                f64::NAN
            } else {
                (f_low + (u16::from_le_bytes([c[0], c[1]]) as f64 - n_low) * step) * 1e-6
            }
        })
        .collect();
    let mut meta = Map::new();
    let text = |at: usize, len: usize| {
        let s = &bytes[at..at + len];
        let s = s.split(|c| *c == 0).next().unwrap_or(s);
        String::from_utf8_lossy(s).trim().to_string()
    };
    meta.insert("version".into(), Value::String(version));
    meta.insert("image".into(), Value::String(text(52, 64)));
    meta.insert("date".into(), Value::String(text(1076, 20)));
    meta.insert("z_range_um".into(), Value::from(vec![f_low, f_high]));
    Ok(Measured {
        format: "nms",
        channels: vec![Channel {
            name: "Default".into(),
            heights: grid(h, ny, nx)?,
            dx: positive(dx, "NMS x spacing (nm)")? * 1e-9,
            dy: positive(dy, "NMS y spacing (nm)")? * 1e-9,
            unit: "m".into(),
        }],
        metadata: meta,
    })
}
