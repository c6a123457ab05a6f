//! Bruker / Digital Instruments Nanoscope.

use super::bytes::{dims, Bytes, Number};
use super::{grid, metres_per, rows_reversed, Channel, Format, Measured};
use gfmd::error::{Error, Result};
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
    let sections = sections(bytes);
    if sections.first().map(|s| s.0.as_str()) != Some("file list") {
        return Err(Error::input("Nanoscope header must start with the 'File list' section"));
    }
    let mut scanner: Vec<(String, String)> = Vec::new();
    for (name, kv) in &sections {
        if name == "scanner list" || name == "ciao scan list" {
            scanner.extend(kv.iter().cloned());
        }
    }
    let mut channels = Vec::new();
    for (name, kv) in sections.iter().filter(|s| s.0 == "ciao image list") {
        channels.push(Image { name, kv }.channel(bytes, &scanner)?);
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

/// A header section: its name and its `key: value` lines, names and keys in lower case.
type Section = (String, Vec<(String, String)>);

/// The sections of the text header (the first MiB at most, up to `\*File list end`).
fn sections(bytes: &[u8]) -> Vec<Section> {
    let text: String = bytes.iter().take(1 << 20).map(|&c| c as char).collect();
    let mut sections: Vec<Section> = Vec::new();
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
    sections
}

/// The value of key `k` among `kv`.
fn lookup(kv: &[(String, String)], k: &str) -> Option<String> {
    kv.iter().find(|(key, _)| key == k).map(|(_, v)| v.clone())
}

/// Metres per `u`, a length unit as Nanoscope spells it (`~m` for µm).
fn length_unit(u: &str) -> Option<f64> {
    metres_per(&u.replace('~', "µ"))
}

/// One `\*Ciao image list` section: a channel.
struct Image<'a> {
    name: &'a str,
    kv: &'a [(String, String)],
}

impl Image<'_> {
    /// The value of a key the section must have.
    fn need(&self, k: &str) -> Result<String> {
        let name = self.name;
        lookup(self.kv, k).ok_or_else(|| Error::input(format!("{name} section lacks '{k}'")))
    }

    /// The whole number under a key the section must have.
    fn int(&self, k: &str) -> Result<usize> {
        self.need(k)?
            .trim()
            .parse()
            .map_err(|_| Error::input(format!("'{k}' is not a whole number")))
    }

    /// The channel this section describes, its data read from `bytes`.
    fn channel(&self, bytes: &[u8], scanner: &[(String, String)]) -> Result<Channel> {
        let image = self.need("@2:image data")?;
        let channel = image
            .split('[')
            .nth(1)
            .and_then(|s| s.split(']').next())
            .unwrap_or("Default")
            .to_string();
        let (nx, ny) = dims(self.int("samps/line")?, self.int("number of lines")?)?;
        let (sx, sy, fxy) = self.scan_size()?;
        let (offset, length, el) =
            (self.int("data offset")?, self.int("data length")?, self.int("bytes/pixel")?);
        if el != 2 && el != 4 {
            return Err(Error::input(format!(
                "Nanoscope data of {el} bytes per pixel are not read"
            )));
        }
        if nx * ny * el > length || offset + nx * ny * el > bytes.len() {
            return Err(Error::input(format!("channel {channel}: {nx}x{ny} points of {el} bytes do not fit the data block or the file")));
        }
        let (z, unit) = self.z_scale(el, scanner)?;
        let data = &bytes[offset..offset + nx * ny * el];
        Ok(Channel {
            name: channel,
            heights: grid(heights(data, nx, el, z)?, ny, nx)?,
            dx: sx * fxy / nx as f64,
            dy: sy * fxy / ny as f64,
            unit,
        })
    }

    /// The scan size: (x, y) in its unit, and metres per that unit.
    fn scan_size(&self) -> Result<(f64, f64, f64)> {
        let size = self.need("scan size")?;
        let parts: Vec<&str> = size.split_whitespace().collect();
        let (sx, sy, su) = match parts.as_slice() {
            [x, y, u] => (x.parse::<f64>().ok(), y.parse::<f64>().ok(), *u),
            [x, u] => (x.parse::<f64>().ok(), x.parse::<f64>().ok(), *u),
            _ => (None, None, ""),
        };
        let fxy = length_unit(su)
            .ok_or_else(|| Error::input(format!("scan size '{size}' has no known length unit")))?;
        let (sx, sy) =
            sx.zip(sy).ok_or_else(|| Error::input(format!("unreadable scan size '{size}'")))?;
        Ok((sx, sy, fxy))
    }

    /// Height per count of `el`-byte data, and its unit ("m" when the scale is a length).
    fn z_scale(&self, el: usize, scanner: &[(String, String)]) -> Result<(f64, String)> {
        // "V [Sens. Zsens] (0.006713867 V/LSB) 439.9 V": the hard scale is the full-range value
        // over 2^16; the bracketed name points at a scanner sensitivity "V 34.55 nm/V".
        let zscale = self.need("@2:z scale")?;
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
            let sens = lookup(scanner, &format!("@{q}"))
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
        Ok(match length_unit(&unit) {
            Some(m) => (factor * m, "m".to_string()),
            None => (factor, unit),
        })
    }
}

/// The rows of `nx` counts of `el` bytes (2 or 4, little-endian, signed) in `data`, times `z`,
/// top row first (rows are stored last line first).
fn heights(data: &[u8], nx: usize, el: usize, z: f64) -> Result<Vec<f64>> {
    let kind = if el == 2 { Number::I16 } else { Number::I32 };
    let raw = Bytes::new(data).numbers(data.len() / el, kind)?;
    Ok(rows_reversed(&raw, nx, |v| v * z))
}
