//! Vendor binary formats: Wyko OPD, Bruker/DI Nanoscope, Sensofar PLU, Zygo MetroPro, Alicona
//! AL3D. Layouts as documented by their vendors' descriptions and public readers; our code.

use super::binary::Bytes;
use super::{grid, metres_per, positive, Channel, Measured};
use crate::error::{Error, Result};
use serde_json::{Map, Value};

fn dims(nx: usize, ny: usize) -> Result<(usize, usize)> {
    if nx == 0 || ny == 0 || nx > 1 << 20 || ny > 1 << 20 {
        return Err(Error::input(format!("implausible grid size {nx}x{ny}")));
    }
    Ok((nx, ny))
}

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
    let blocks: Vec<(String, i64)> = (1..dir_len / 24).map(|_| block(&mut b)).collect::<Result<_>>()?;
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
                    return Err(Error::input(format!("OPD elements of {el} bytes are not read (2 and 4 are)")));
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
                if v >= 32766.0 { f64::NAN } else { v }
            } else {
                let v = f32::from_le_bytes([data[4 * k], data[4 * k + 1], data[4 * k + 2], data[4 * k + 3]]) as f64;
                if !v.is_finite() || v >= 1e38 { f64::NAN } else { v }
            }
        };
        let mut h = Vec::with_capacity(nx * ny);
        for y in 0..ny {
            for x in 0..nx {
                h.push(value(x * ny + (ny - 1 - y)) * z);
            }
        }
        channels.push(Channel { name, heights: grid(h, ny, nx)?, dx: pixel, dy: pixel * aspect, unit: "m".into() });
    }
    let mut meta = Map::new();
    meta.insert("wavelength_nm".into(), Value::from(wavelength));
    Ok(Measured { format: "opd", channels, metadata: meta })
}

/// Bruker / Digital Instruments Nanoscope: a text header of `\*Section` and `\key: value`
/// lines up to `\*File list end`; each `\*Ciao image list` section describes one channel (grid,
/// scan size, data offset, bytes per pixel, z scale that refers to a sensitivity of the scanner).
pub fn nanoscope(bytes: &[u8]) -> Result<Measured> {
    let text: String = bytes.iter().take(1 << 20).map(|&c| c as char).collect();
    let mut sections: Vec<(String, Vec<(String, String)>)> = Vec::new();
    for line in text.split('\n').map(|l| l.trim_end_matches('\r').trim()) {
        if line.eq_ignore_ascii_case("\\*File list end") {
            break;
        }
        if let Some(name) = line.strip_prefix("\\*") {
            sections.push((name.to_lowercase(), Vec::new()));
        } else if let Some(kv) = line.strip_prefix('\\') {
            let (k, v) = kv.split_once(": ").unwrap_or((kv.trim_end_matches(':'), ""));
            if let Some(s) = sections.last_mut() {
                s.1.push((k.trim().to_lowercase(), v.trim().to_string()));
            }
        }
    }
    if sections.first().map(|s| s.0.as_str()) != Some("file list") {
        return Err(Error::input("Nanoscope header must start with the 'File list' section"));
    }
    let mut scanner: Vec<(String, String)> = Vec::new();
    for (name, kv) in &sections {
        if name == "scanner list" || name == "ciao scan list" {
            scanner.extend(kv.iter().cloned());
        }
    }
    let lookup = |kv: &[(String, String)], k: &str| kv.iter().find(|(key, _)| key == k).map(|(_, v)| v.clone());
    let length_unit = |u: &str| metres_per(&u.replace('~', "µ"));
    let mut channels = Vec::new();
    for (name, kv) in sections.iter().filter(|s| s.0 == "ciao image list") {
        let need = |k: &str| lookup(kv, k).ok_or_else(|| Error::input(format!("{name} section lacks '{k}'")));
        let int = |k: &str| -> Result<usize> { need(k)?.trim().parse().map_err(|_| Error::input(format!("'{k}' is not a whole number"))) };
        let image = need("@2:image data")?;
        let channel = image.split('[').nth(1).and_then(|s| s.split(']').next()).unwrap_or("Default").to_string();
        let (nx, ny) = dims(int("samps/line")?, int("number of lines")?)?;
        let size = need("scan size")?;
        let parts: Vec<&str> = size.split_whitespace().collect();
        let (sx, sy, su) = match parts.as_slice() {
            [x, y, u] => (x.parse::<f64>().ok(), y.parse::<f64>().ok(), *u),
            [x, u] => (x.parse::<f64>().ok(), x.parse::<f64>().ok(), *u),
            _ => (None, None, ""),
        };
        let fxy = length_unit(su).ok_or_else(|| Error::input(format!("scan size '{size}' has no known length unit")))?;
        let (sx, sy) = (sx.zip(sy).ok_or_else(|| Error::input(format!("unreadable scan size '{size}'")))?).clone();
        let (offset, length, el) = (int("data offset")?, int("data length")?, int("bytes/pixel")?);
        if el != 2 && el != 4 {
            return Err(Error::input(format!("Nanoscope data of {el} bytes per pixel are not read")));
        }
        if nx * ny * el > length || offset + nx * ny * el > bytes.len() {
            return Err(Error::input(format!("channel {channel}: {nx}x{ny} points of {el} bytes do not fit the data block or the file")));
        }
        // "V [Sens. Zsens] (0.006713867 V/LSB) 439.9 V": the hard scale is the full-range value
        // over 2^16; the bracketed name points at a scanner sensitivity "V 34.55 nm/V".
        let zscale = need("@2:z scale")?;
        let quantity = zscale.split('[').nth(1).and_then(|s| s.split(']').next()).map(str::to_lowercase);
        let after = zscale.rsplit(')').next().unwrap_or("").split_whitespace().collect::<Vec<_>>();
        let hard = after.first().and_then(|v| v.parse::<f64>().ok()).ok_or_else(|| Error::input(format!("unreadable z scale '{zscale}'")))? / 65536.0;
        let (mut factor, mut unit) = (hard, after.get(1).map_or("V".to_string(), |s| s.to_string()));
        if let Some(q) = quantity {
            let sens = lookup(&scanner, &format!("@{q}")).ok_or_else(|| Error::input(format!("no scanner sensitivity '{q}'")))?;
            let s: Vec<&str> = sens.split_whitespace().collect();
            if s.first() != Some(&"V") || s.len() < 2 {
                return Err(Error::input(format!("malformed sensitivity '{sens}'")));
            }
            factor *= s[1].parse::<f64>().map_err(|_| Error::input(format!("malformed sensitivity '{sens}'")))?;
            if let Some(u) = s.get(2) {
                unit = u.split('/').next().unwrap_or("").to_string();
            }
        }
        if el == 4 {
            factor /= 65536.0;
        }
        let (z, unit) = match length_unit(&unit) {
            Some(m) => (factor * m, "m".to_string()),
            None => (factor, unit),
        };
        let data = &bytes[offset..offset + nx * ny * el];
        let mut h = Vec::with_capacity(nx * ny);
        // Rows are stored last line first.
        for y in 0..ny {
            let row = ny - 1 - y;
            for x in 0..nx {
                let k = row * nx + x;
                let v = if el == 2 {
                    i16::from_le_bytes([data[2 * k], data[2 * k + 1]]) as f64
                } else {
                    i32::from_le_bytes([data[4 * k], data[4 * k + 1], data[4 * k + 2], data[4 * k + 3]]) as f64
                };
                h.push(v * z);
            }
        }
        channels.push(Channel { name: channel, heights: grid(h, ny, nx)?, dx: sx * fxy / nx as f64, dy: sy * fxy / ny as f64, unit });
    }
    if channels.is_empty() {
        return Err(Error::input("Nanoscope file without image channels"));
    }
    let mut meta = Map::new();
    if let Some(v) = sections.first().and_then(|s| lookup(&s.1, "version")) {
        meta.insert("version".into(), Value::String(v));
    }
    Ok(Measured { format: "nanoscope", channels, metadata: meta })
}

/// Sensofar PLU: date, comment, calibration (grid and µm per pixel), measurement settings, then
/// float32 layers of heights in µm; 1000001 marks undefined points.
pub fn plu(bytes: &[u8]) -> Result<Measured> {
    let mut b = Bytes::new(bytes);
    let date = b.text(128)?;
    b.skip(4)?;
    let comment = b.text(256)?;
    b.skip(4 * 3 + 4)?;
    let (mx, my) = (b.f32()?, b.f32()?);
    b.skip(4 * 4)?;
    b.skip(4 * 5)?; // type, algorithm, method, objective, area type
    b.skip(40)?; // scan settings (either variant is 40 bytes)
    b.skip(1)?;
    let layers = b.take(1)?[0] as usize;
    b.skip(6 + 4)?;
    let (dx, dy) = (positive(mx, "µm per pixel in x")? * 1e-6, positive(my, "µm per pixel in y")? * 1e-6);
    let mut channels = Vec::new();
    for i in 0..layers.max(1) {
        let (ny, nx) = (b.u32()? as usize, b.u32()? as usize);
        let (nx, ny) = dims(nx, ny)?;
        let raw = b.take(nx * ny * 4)?;
        let h: Vec<f64> = raw
            .chunks_exact(4)
            .map(|c| {
                let v = f32::from_le_bytes([c[0], c[1], c[2], c[3]]);
                if v == 1_000_001.0 || !v.is_finite() { f64::NAN } else { v as f64 * 1e-6 }
            })
            .collect();
        b.skip(8)?;
        channels.push(Channel { name: format!("layer{i}"), heights: grid(h, ny, nx)?, dx, dy, unit: "m".into() });
    }
    let mut meta = Map::new();
    meta.insert("date".into(), Value::String(date));
    meta.insert("comment".into(), Value::String(comment));
    Ok(Measured { format: "plu", channels, metadata: meta })
}

fn be_u16(b: &[u8], at: usize) -> Result<u16> {
    b.get(at..at + 2).map(|s| u16::from_be_bytes([s[0], s[1]])).ok_or_else(|| Error::input("truncated MetroPro header"))
}
fn be_u32(b: &[u8], at: usize) -> Result<u32> {
    b.get(at..at + 4).map(|s| u32::from_be_bytes([s[0], s[1], s[2], s[3]])).ok_or_else(|| Error::input("truncated MetroPro header"))
}
fn be_f32(b: &[u8], at: usize) -> Result<f64> {
    be_u32(b, at).map(|v| f32::from_bits(v) as f64)
}

/// Zygo MetroPro DAT: a big-endian header (offsets of the public format description), the
/// intensity buckets, then 32-bit phase values; heights = phase · S · O · λ / R, where S is the
/// interferometric scale factor, O the obliquity, λ the wavelength and R the phase resolution.
pub fn metropro(bytes: &[u8]) -> Result<Measured> {
    let header_size = be_u32(bytes, 6)? as usize;
    let (ac_w, ac_h, buckets) = (be_u16(bytes, 52)? as usize, be_u16(bytes, 54)? as usize, be_u16(bytes, 56)? as usize);
    let (nx, ny) = dims(be_u16(bytes, 68)? as usize, be_u16(bytes, 70)? as usize)?;
    let (scale, wavelength, obliquity) = (be_f32(bytes, 164)?, be_f32(bytes, 168)?, be_f32(bytes, 176)?);
    let lateral = positive(be_f32(bytes, 184)?, "lateral resolution")?;
    let resolution = match be_u16(bytes, 218)? {
        0 => 4096.0,
        1 => 32768.0,
        2 => 131072.0,
        r => return Err(Error::input(format!("phase resolution code {r} (0, 1 or 2 expected): corrupt file?"))),
    };
    let sign = if be_u16(bytes, 232)? != 0 { -1.0 } else { 1.0 };
    let z = sign * scale * obliquity * wavelength / resolution;
    let start = header_size + 2 * buckets * ac_h * ac_w;
    let data = bytes.get(start..start + 4 * nx * ny).ok_or_else(|| Error::input(format!("truncated: the phase data of {nx}x{ny} points does not fit the file")))?;
    let h: Vec<f64> = data
        .chunks_exact(4)
        .map(|c| {
            let v = i32::from_be_bytes([c[0], c[1], c[2], c[3]]);
            if v >= 2_147_483_640 { f64::NAN } else { v as f64 * z }
        })
        .collect();
    let mut meta = Map::new();
    meta.insert("wavelength_m".into(), Value::from(wavelength));
    Ok(Measured { format: "metropro", channels: vec![Channel { name: "Default".into(), heights: grid(h, ny, nx)?, dx: lateral, dy: lateral, unit: "m".into() }], metadata: meta })
}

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
    let count: usize = if k == "TagCount" { count.parse().map_err(|_| Error::input("unreadable AL3D TagCount"))? } else { 0 };
    for _ in 0..count.min(10_000) {
        let (k, v) = read_tag(&mut b)?;
        tags.insert(k, Value::String(v));
    }
    let get = |k: &str| -> Result<f64> {
        tags.get(k).and_then(Value::as_str).and_then(|v| v.trim().parse().ok()).ok_or_else(|| Error::input(format!("AL3D header lacks {k}")))
    };
    let (nx, ny) = dims(get("Cols")? as usize, get("Rows")? as usize)?;
    let (dx, dy) = (positive(get("PixelSizeXMeter")?, "PixelSizeXMeter")?, positive(get("PixelSizeYMeter")?, "PixelSizeYMeter")?);
    let invalid = get("InvalidPixelValue").unwrap_or(f64::NAN);
    let offset = get("DepthImageOffset")? as usize;
    let stride = (nx * 4).div_ceil(8) * 8;
    let data = bytes.get(offset..offset + stride * (ny - 1) + nx * 4).ok_or_else(|| Error::input("truncated: the depth image does not fit the file"))?;
    let mut h = Vec::with_capacity(nx * ny);
    for y in 0..ny {
        for x in 0..nx {
            let k = y * stride + 4 * x;
            let v = f32::from_le_bytes([data[k], data[k + 1], data[k + 2], data[k + 3]]) as f64;
            let bad = v.is_nan() || (invalid.is_finite() && (v - invalid).abs() < 1.5e-7 * invalid.abs());
            h.push(if bad { f64::NAN } else { v });
        }
    }
    Ok(Measured { format: "al3d", channels: vec![Channel { name: "Default".into(), heights: grid(h, ny, nx)?, dx, dy, unit: "m".into() }], metadata: tags })
}
