//! Igor Pro binary wave (IBW), as Asylum Research AFMs write it.

use super::bytes::dims;
use super::endian::{Endian, Number};
use super::{grid, metres_per, positive, Channel, Format, Measured};
use gfmd::error::{Error, Result};
use serde_json::{Map, Value};

pub(super) const FORMAT: Format = Format {
    name: "ibw",
    description: "Igor Pro binary wave, Asylum Research AFM (channels: --list, --channel)",
    extensions: &["ibw"],
    detect,
    read: |b, _| ibw(b),
};

/// Bytes of the version 5 binary header and wave header; the points follow.
const BIN5: usize = 64;
const WAVE5: usize = 320;

/// The byte order and version: the version (a 16-bit number at 0) is small in the writer's byte
/// order.
fn order(b: &[u8]) -> Option<(bool, i16)> {
    let le = i16::from_le_bytes([*b.first()?, *b.get(1)?]);
    let be = i16::from_be_bytes([b[0], b[1]]);
    [(false, le), (true, be)].into_iter().find(|(_, v)| matches!(v, 1 | 2 | 3 | 5 | 7))
}

/// A known version whose header checksum (the 16-bit sum of the headers) is zero, or a known
/// version under the extension .ibw.
fn detect(b: &[u8], ext: &str) -> bool {
    let Some((big, version)) = order(b) else { return false };
    let n = match version {
        1 => 8 + 110,
        2 => 16 + 110,
        3 => 20 + 110,
        _ => BIN5 + WAVE5,
    };
    let e = Endian { data: b, big };
    let sum = (0..n / 2).try_fold(0u16, |s, k| e.u16(2 * k).map(|v| s.wrapping_add(v)));
    matches!(sum, Ok(0)) || ext == "ibw"
}

/// A NUL-terminated single-byte string.
fn latin1(b: &[u8]) -> String {
    b.iter().take_while(|&&c| c != 0).map(|&c| c as char).collect::<String>().trim().to_string()
}

/// Igor binary wave, as Igor's technical note TN003 describes it: versions 1 to 3 hold 1-D waves
/// (refused: a line scan); version 5 a 64-byte binary header of section sizes, a 320-byte wave
/// header (type, dimensions, scale per dimension, units), the points (first dimension fastest),
/// then the formula, the note, extended units and dimension labels. An Asylum Research map is
/// a 3-D wave whose layers are the channels, named by the labels of the third dimension.
pub fn ibw(bytes: &[u8]) -> Result<Measured> {
    let (big, version) = order(bytes).ok_or_else(|| {
        Error::input("not an Igor binary wave: the version at offset 0 is none of 1, 2, 3, 5, 7")
    })?;
    let e = Endian { data: bytes, big };
    if version <= 3 {
        let header = [0, 8, 16, 20][version as usize];
        let npnts = e.i32(header + 42)?;
        return Err(Error::input(format!(
            "holds a version {version} Igor wave, which is one-dimensional: a line scan of \
             {npnts} points, not a 2-D map; save the map from Igor Pro 3 or later (version 5)"
        )));
    }
    let size = |at: usize, what: &str| -> Result<usize> {
        let v = e.i32(at)?;
        usize::try_from(v)
            .map_err(|_| Error::input(format!("IBW header: the {what} size is negative ({v})")))
    };
    let wfm = size(4, "wave")?;
    let formula = size(8, "formula")?;
    let note = size(12, "note")?;
    let data_eunits = size(16, "data units")?;
    let dim_eunits: Vec<usize> =
        (0..4).map(|d| size(20 + 4 * d, "dimension units")).collect::<Result<_>>()?;
    let dim_labels: Vec<usize> =
        (0..4).map(|d| size(36 + 4 * d, "dimension labels")).collect::<Result<_>>()?;

    let w = BIN5;
    let npnts = e.i32(w + 12)?;
    let kind = e.i16(w + 16)?;
    let wave_name = latin1(e.slice(w + 28, 32)?);
    let n: Vec<i32> = (0..4).map(|d| e.i32(w + 68 + 4 * d)).collect::<Result<_>>()?;
    let sfa: Vec<f64> = (0..4).map(|d| e.f64(w + 84 + 8 * d)).collect::<Result<_>>()?;
    let number = match kind {
        0 => return Err(Error::input("holds a text wave, not a map of numbers")),
        k if k & 1 == 1 => return Err(Error::input("holds a complex wave, not a map of heights")),
        2 => Number::F32,
        4 => Number::F64,
        8 => Number::I8,
        0x10 => Number::I16,
        0x20 => Number::I32,
        0x80 => Number::I64,
        0x48 => Number::U8,
        0x50 => Number::U16,
        0x60 => Number::U32,
        0xc0 => Number::U64,
        k => return Err(Error::input(format!("IBW number type {k:#x} is not known"))),
    };
    if n[0] > 0 && n[1] <= 0 {
        return Err(Error::input(format!(
            "holds a 1-D wave: a line scan of {} points, not a 2-D map",
            n[0]
        )));
    }
    if n[3] > 0 {
        return Err(Error::input(format!(
            "holds a 4-D wave ({}x{}x{}x{}), not a map or a stack of channel maps",
            n[0], n[1], n[2], n[3]
        )));
    }
    let (nx, ny) = dims(n[0], n[1])?;
    let layers = if n[2] > 0 { n[2] as usize } else { 1 };
    let count = nx
        .checked_mul(ny)
        .and_then(|p| p.checked_mul(layers))
        .ok_or_else(|| Error::input("IBW grid size overflows"))?;
    if npnts < 0 || npnts as usize != count {
        return Err(Error::input(format!(
            "IBW header: {npnts} points, but the dimensions {nx}x{ny}x{layers} make {count}"
        )));
    }
    let data_bytes = count.saturating_mul(number.size());
    if wfm.checked_sub(WAVE5) != Some(data_bytes) {
        return Err(Error::input(format!(
            "IBW header: the wave section holds {wfm} bytes, but {count} points need {} plus \
             the {WAVE5}-byte header",
            data_bytes
        )));
    }
    let data = e.numbers(BIN5 + WAVE5, count, number)?;

    // The sections after the points, in order: formula, note, extended data units, extended
    // units of each dimension, labels of each dimension.
    let mut at = BIN5 + wfm;
    let mut section = |len: usize| -> Result<&[u8]> {
        let s = e.slice(at, len)?;
        at += len;
        Ok(s)
    };
    section(formula)?;
    let note = section(note)?;
    let data_unit_ext = section(data_eunits)?;
    let dim_unit_ext: Vec<&[u8]> = dim_eunits.iter().map(|&l| section(l)).collect::<Result<_>>()?;
    let labels: Vec<&[u8]> = dim_labels.iter().map(|&l| section(l)).collect::<Result<_>>()?;

    let unit_of = |ext: &[u8], short: usize| -> Result<String> {
        Ok(if ext.is_empty() { latin1(e.slice(short, 4)?) } else { latin1(ext) })
    };
    let data_unit = unit_of(data_unit_ext, w + 148)?;
    let x_unit = unit_of(dim_unit_ext[0], w + 152)?;
    let y_unit = unit_of(dim_unit_ext[1], w + 156)?;
    let (fx, fy) = (metres_per(&x_unit), metres_per(&y_unit));
    let lateral_known = fx.is_some() && fy.is_some();
    let dx = positive(sfa[0], "the x scale (sfA[0])")? * fx.unwrap_or(1.0);
    let dy = positive(sfa[1], "the y scale (sfA[1])")? * fy.unwrap_or(1.0);

    // Labels are 32-byte NUL-terminated fields: the dimension's own, then one per layer.
    let layer_names: Vec<String> = labels[2].chunks(32).skip(1).map(latin1).take(layers).collect();
    let mut unnamed = 0;
    let mut channels = Vec::with_capacity(layers);
    let plane = nx * ny;
    for k in 0..layers {
        let name = match layer_names.get(k) {
            Some(s) if !s.is_empty() => s.clone(),
            _ if n[2] <= 0 && !wave_name.is_empty() => wave_name.clone(),
            _ => {
                unnamed += 1;
                format!("no name ({unnamed})")
            }
        };
        let (factor, unit) = channel_unit(&name, &data_unit, lateral_known);
        let layer = &data[k * plane..(k + 1) * plane];
        // Row 0 is the wave's last column: the file's y runs from the bottom of the image.
        let mut h = Vec::with_capacity(plane);
        for y in 0..ny {
            let col = &layer[(ny - 1 - y) * nx..(ny - y) * nx];
            h.extend(col.iter().map(|v| v * factor));
        }
        channels.push(Channel { name, heights: grid(h, ny, nx)?, dx, dy, unit });
    }

    let mut meta = Map::new();
    meta.insert("igor_version".into(), Value::from(version));
    meta.insert("wave_name".into(), Value::String(wave_name));
    meta.insert("data_unit".into(), Value::String(data_unit));
    meta.insert("x_unit".into(), Value::String(x_unit));
    meta.insert("y_unit".into(), Value::String(y_unit));
    let text: String = note.iter().map(|&c| c as char).collect();
    for line in text.split(['\r', '\n']).take(100_000) {
        if let Some((k, v)) = line.split_once(':') {
            let k = k.trim();
            if !k.is_empty() && !meta.contains_key(k) {
                meta.insert(k.to_string(), Value::String(v.trim().to_string()));
            }
        }
    }
    Ok(Measured { format: "ibw", channels, metadata: meta })
}

/// Factor to the channel's unit and the unit's name. Asylum Research gives the whole wave one
/// data unit (metres), though its phase, potential, current and frequency layers hold degrees,
/// volts, amperes and hertz: those are recognised by name and kept as stored.
fn channel_unit(name: &str, data_unit: &str, lateral_known: bool) -> (f64, String) {
    for (word, unit) in
        [("Phase", "deg"), ("Potential", "V"), ("Current", "A"), ("Frequency", "Hz")]
    {
        if name.contains(word) {
            return (1.0, unit.into());
        }
    }
    match metres_per(data_unit) {
        Some(f) if lateral_known => (f, "m".into()),
        _ if data_unit.is_empty() => (1.0, "unknown".into()),
        // Heights in a length unit over a lateral axis without one: keep the values as stored.
        Some(_) => (1.0, "unknown".into()),
        None => (1.0, data_unit.to_string()),
    }
}
