//! Bruker / Digital Instruments Nanoscope.

use super::bytes::dims;
use super::{grid, metres_per, Channel, Format, Measured};
use crate::error::{Error, Result};
use serde_json::{Map, Value};

pub(super) const FORMAT: Format = Format {
    name: "nanoscope",
    description: "Bruker / Digital Instruments Nanoscope AFM (channels: --list, --channel)",
    extensions: &["di", "spm", "000"],
    detect: |b, _| b.starts_with(b"\\*File list"),
    read: |b, _| nanoscope(b),
};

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
    let lookup = |kv: &[(String, String)], k: &str| {
        kv.iter().find(|(key, _)| key == k).map(|(_, v)| v.clone())
    };
    let length_unit = |u: &str| metres_per(&u.replace('~', "µ"));
    let mut channels = Vec::new();
    for (name, kv) in sections.iter().filter(|s| s.0 == "ciao image list") {
        let need = |k: &str| {
            lookup(kv, k).ok_or_else(|| Error::input(format!("{name} section lacks '{k}'")))
        };
        let int = |k: &str| -> Result<usize> {
            need(k)?
                .trim()
                .parse()
                .map_err(|_| Error::input(format!("'{k}' is not a whole number")))
        };
        let image = need("@2:image data")?;
        let channel = image
            .split('[')
            .nth(1)
            .and_then(|s| s.split(']').next())
            .unwrap_or("Default")
            .to_string();
        let (nx, ny) = dims(int("samps/line")?, int("number of lines")?)?;
        let size = need("scan size")?;
        let parts: Vec<&str> = size.split_whitespace().collect();
        let (sx, sy, su) = match parts.as_slice() {
            [x, y, u] => (x.parse::<f64>().ok(), y.parse::<f64>().ok(), *u),
            [x, u] => (x.parse::<f64>().ok(), x.parse::<f64>().ok(), *u),
            _ => (None, None, ""),
        };
        let fxy = length_unit(su)
            .ok_or_else(|| Error::input(format!("scan size '{size}' has no known length unit")))?;
        let (sx, sy) =
            (sx.zip(sy).ok_or_else(|| Error::input(format!("unreadable scan size '{size}'")))?)
                .clone();
        let (offset, length, el) = (int("data offset")?, int("data length")?, int("bytes/pixel")?);
        if el != 2 && el != 4 {
            return Err(Error::input(format!(
                "Nanoscope data of {el} bytes per pixel are not read"
            )));
        }
        if nx * ny * el > length || offset + nx * ny * el > bytes.len() {
            return Err(Error::input(format!("channel {channel}: {nx}x{ny} points of {el} bytes do not fit the data block or the file")));
        }
        // "V [Sens. Zsens] (0.006713867 V/LSB) 439.9 V": the hard scale is the full-range value
        // over 2^16; the bracketed name points at a scanner sensitivity "V 34.55 nm/V".
        let zscale = need("@2:z scale")?;
        let quantity =
            zscale.split('[').nth(1).and_then(|s| s.split(']').next()).map(str::to_lowercase);
        let after = zscale.rsplit(')').next().unwrap_or("").split_whitespace().collect::<Vec<_>>();
        let hard = after
            .first()
            .and_then(|v| v.parse::<f64>().ok())
            .ok_or_else(|| Error::input(format!("unreadable z scale '{zscale}'")))?
            / 65536.0;
        let (mut factor, mut unit) =
            (hard, after.get(1).map_or("V".to_string(), |s| s.to_string()));
        if let Some(q) = quantity {
            let sens = lookup(&scanner, &format!("@{q}"))
                .ok_or_else(|| Error::input(format!("no scanner sensitivity '{q}'")))?;
            let s: Vec<&str> = sens.split_whitespace().collect();
            if s.first() != Some(&"V") || s.len() < 2 {
                return Err(Error::input(format!("malformed sensitivity '{sens}'")));
            }
            factor *= s[1]
                .parse::<f64>()
                .map_err(|_| Error::input(format!("malformed sensitivity '{sens}'")))?;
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
                    i32::from_le_bytes([
                        data[4 * k],
                        data[4 * k + 1],
                        data[4 * k + 2],
                        data[4 * k + 3],
                    ]) as f64
                };
                h.push(v * z);
            }
        }
        channels.push(Channel {
            name: channel,
            heights: grid(h, ny, nx)?,
            dx: sx * fxy / nx as f64,
            dy: sy * fxy / ny as f64,
            unit,
        });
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
