//! Wyko / Bruker Vision OPD.

use super::bytes::{dims, Bytes, Number};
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
    let head = Header::parse(bytes)?;
    let wavelength =
        head.wavelength.ok_or_else(|| Error::input("OPD file has no Wavelength block"))?;
    if head.raw.is_empty() {
        return Err(Error::input("OPD file has no data block"));
    }
    // Heights come in wavelength/mult units of nm; lengths in mm.
    let z = wavelength / positive(head.mult, "Mult")? * 1e-9;
    let pixel = positive(head.pixel, "Pixel_size")? * 1e-3;
    let mut channels = Vec::new();
    for (name, nx, ny, number, offset) in head.raw {
        let points = Bytes::new(bytes).at(offset).numbers(nx * ny, number)?;
        // The element's maximum marks an undefined point.
        let value = |k: usize| -> f64 {
            let v = points[k];
            let undefined = match number {
                Number::I16 => v >= 32766.0,
                _ => !v.is_finite() || v >= 1e38,
            };
            if undefined {
                f64::NAN
            } else {
                v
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
            dy: pixel * head.aspect,
            unit: "m".into(),
        });
    }
    let mut meta = Map::new();
    meta.insert("wavelength_nm".into(), Value::from(wavelength));
    Ok(Measured { format: "opd", channels, metadata: meta })
}

/// What the directory's blocks say: the wavelength (nm), the Mult divisor, the pixel's aspect
/// ratio and size (mm), and each data block's name, grid, element type and offset.
struct Header {
    wavelength: Option<f64>,
    mult: f64,
    aspect: f64,
    pixel: f64,
    raw: Vec<(String, usize, usize, Number, usize)>,
}

/// A directory entry: the block's name and length.
fn entry(b: &mut Bytes) -> Result<(String, i64)> {
    let name = b.text(16)?;
    let name = name.split('\0').next().unwrap_or("").to_string();
    b.skip(2)?;
    let len = b.i32()? as i64;
    b.skip(2)?;
    Ok((name, len))
}

impl Header {
    fn parse(bytes: &[u8]) -> Result<Header> {
        let mut b = Bytes::new(bytes);
        b.skip(2)?;
        let (dir, dir_len) = entry(&mut b)?;
        if dir != "Directory" || dir_len <= 0 || dir_len % 24 != 0 {
            return Err(Error::input("OPD file without a valid directory block"));
        }
        let blocks: Vec<(String, i64)> =
            (1..dir_len / 24).map(|_| entry(&mut b)).collect::<Result<_>>()?;
        let mut head = Header { wavelength: None, mult: 1.0, aspect: 1.0, pixel: 1.0, raw: vec![] };
        for (name, len) in &blocks {
            if *len <= 0 {
                continue;
            }
            let start = b.pos;
            match name.as_str() {
                "RAW DATA" | "RAW_DATA" | "OPD" | "Raw" => {
                    let (nx, ny, el) = (b.u16()? as usize, b.u16()? as usize, b.u16()? as usize);
                    let (nx, ny) = dims(nx, ny)?;
                    let number = match el {
                        2 => Number::I16,
                        4 => Number::F32,
                        _ => {
                            return Err(Error::input(format!(
                                "OPD elements of {el} bytes are not read (2 and 4 are)"
                            )))
                        }
                    };
                    head.raw.push((name.clone(), nx, ny, number, b.pos));
                    b.skip(nx * ny * el)?;
                }
                "Wavelength" => head.wavelength = Some(b.f32()?),
                "Mult" => head.mult = b.u16()? as f64,
                "Aspect" => head.aspect = b.f32()?,
                "Pixel_size" => head.pixel = b.f32()?,
                _ => b.skip(*len as usize)?,
            }
            // Blocks are laid out back to back: continue after this one whatever was read.
            b.pos = start;
            b.skip(*len as usize)?;
        }
        Ok(head)
    }
}
