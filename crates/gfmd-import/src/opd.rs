//! Wyko / Bruker Vision OPD.

use super::bytes::{dims, Bytes};
use super::{grid, positive, Channel, Format, Measured};
use gfmd::error::{Error, Result};
use serde_json::{Map, Value};

pub(super) const FORMAT: Format = Format {
    name: "opd",
    description: "Wyko / Bruker Vision OPD",
    extensions: &["opd"],
    detect: |b, _| b.len() > 11 && &b[2..11] == b"Directory",
    read: |b, _| opd(b),
};

/// Wyko / Bruker Vision OPD: a directory of named blocks; the "RAW DATA" (or "OPD", "Raw")
/// block holds nx, ny, element size and the points, stored column by column (y fastest, last
/// row first); heights in wavelengths/mult, undefined at or above the element's maximum.
pub fn opd(bytes: &[u8]) -> Result<Measured> {
    let mut b = Bytes::new(bytes);
    b.skip(2)?;
    let block = |b: &mut Bytes| -> Result<(String, i64)> {
        let name = b.text(16)?;
        let name = name.split('\0').next().unwrap_or("").to_string();
        b.skip(2)?;
        let len = b.i32()? as i64;
        b.skip(2)?;
        Ok((name, len))
    };
    let (dir, dir_len) = block(&mut b)?;
    if dir != "Directory" || dir_len <= 0 || dir_len % 24 != 0 {
        return Err(Error::input("OPD file without a valid directory block"));
    }
    let blocks: Vec<(String, i64)> =
        (1..dir_len / 24).map(|_| block(&mut b)).collect::<Result<_>>()?;
    let (mut wavelength, mut mult, mut aspect, mut pixel) = (None, 1.0, 1.0, 1.0);
    let mut raw: Vec<(String, usize, usize, usize, usize)> = Vec::new();
    for (name, len) in &blocks {
        if *len <= 0 {
            continue;
        }
        let start = b.pos;
        match name.as_str() {
            "RAW DATA" | "RAW_DATA" | "OPD" | "Raw" => {
                let (nx, ny, el) = (b.u16()? as usize, b.u16()? as usize, b.u16()? as usize);
                let (nx, ny) = dims(nx, ny)?;
                if el != 2 && el != 4 {
                    return Err(Error::input(format!(
                        "OPD elements of {el} bytes are not read (2 and 4 are)"
                    )));
                }
                raw.push((name.clone(), nx, ny, el, b.pos));
                b.skip(nx * ny * el)?;
            }
            "Wavelength" => wavelength = Some(b.f32()?),
            "Mult" => mult = b.u16()? as f64,
            "Aspect" => aspect = b.f32()?,
            "Pixel_size" => pixel = b.f32()?,
            _ => b.skip(*len as usize)?,
        }
        // Blocks are laid out back to back: continue after this one whatever was read.
        b.pos = start;
        b.skip(*len as usize)?;
    }
    let wavelength = wavelength.ok_or_else(|| Error::input("OPD file has no Wavelength block"))?;
    if raw.is_empty() {
        return Err(Error::input("OPD file has no data block"));
    }
    // Heights come in wavelength/mult units of nm; lengths in mm.
    let z = wavelength / positive(mult, "Mult")? * 1e-9;
    let pixel = positive(pixel, "Pixel_size")? * 1e-3;
    let mut channels = Vec::new();
    for (name, nx, ny, el, offset) in raw {
        let data = &bytes[offset..offset + nx * ny * el];
        let value = |k: usize| -> f64 {
            if el == 2 {
                let v = i16::from_le_bytes([data[2 * k], data[2 * k + 1]]) as f64;
                if v >= 32766.0 {
                    f64::NAN
                } else {
                    v
                }
            } else {
                let v = f32::from_le_bytes([
                    data[4 * k],
                    data[4 * k + 1],
                    data[4 * k + 2],
                    data[4 * k + 3],
                ]) as f64;
                if !v.is_finite() || v >= 1e38 {
                    f64::NAN
                } else {
                    v
                }
            }
        };
        let mut h = Vec::with_capacity(nx * ny);
        for y in 0..ny {
            for x in 0..nx {
                h.push(value(x * ny + (ny - 1 - y)) * z);
            }
        }
        channels.push(Channel {
            name,
            heights: grid(h, ny, nx)?,
            dx: pixel,
            dy: pixel * aspect,
            unit: "m".into(),
        });
    }
    let mut meta = Map::new();
    meta.insert("wavelength_nm".into(), Value::from(wavelength));
    Ok(Measured { format: "opd", channels, metadata: meta })
}
