//! Igor Pro binary wave (IBW), as Asylum Research AFMs write it.

use super::bytes::{dims, Bytes, Number, Order};
use super::limits;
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
fn order(b: &[u8]) -> Option<(Order, i16)> {
    let le = i16::from_le_bytes([*b.first()?, *b.get(1)?]);
    let be = i16::from_be_bytes([b[0], b[1]]);
    [(Order::Little, le), (Order::Big, be)]
        .into_iter()
        .find(|(_, v)| matches!(v, 1 | 2 | 3 | 5 | 7))
}

/// A known version whose header checksum (the 16-bit sum of the headers) is zero, or a known
/// version under the extension .ibw.
fn detect(b: &[u8], ext: &str) -> bool {
    let Some((order, version)) = order(b) else { return false };
    let n = match version {
        1 => 8 + 110,
        2 => 16 + 110,
        3 => 20 + 110,
        _ => BIN5 + WAVE5,
    };
    let e = Bytes::with_order(b, order);
    let sum = (0..n / 2).try_fold(0u16, |s, k| e.at(2 * k).u16().map(|v| s.wrapping_add(v)));
    matches!(sum, Ok(0)) || ext == "ibw"
}

/// A NUL-terminated single-byte string.
fn latin1(b: &[u8]) -> String {
    b.iter().take_while(|&&c| c != 0).map(|&c| c as char).collect::<String>().trim().to_string()
}

/// What the version 5 headers say: the section sizes, the wave's type, grid and scales.
struct Wave {
    /// Bytes of the wave section (its header and the points), the formula, the note, the
    /// extended data units, and per dimension the extended units and the labels.
    wfm: usize,
    formula: usize,
    note: usize,
    data_eunits: usize,
    dim_eunits: [usize; 4],
    dim_labels: [usize; 4],
    name: String,
    number: Number,
    /// Points of the four dimensions as the header gives them (0 where unused).
    n: [i32; 4],
    /// Step per point of the first two dimensions.
    sfa: [f64; 2],
    nx: usize,
    ny: usize,
    layers: usize,
}

/// The stored number type of a wave type code, refusing text and complex waves.
fn number_type(kind: i16) -> Result<Number> {
    Ok(match kind {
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
    })
}

/// The version 5 binary and wave headers, checked against each other: a 2-D map or a stack of
/// channel maps whose points fill the wave section.
fn wave(e: &Bytes) -> Result<Wave> {
    let size = |at: usize, what: &str| -> Result<usize> {
        let v = e.at(at).i32()?;
        usize::try_from(v)
            .map_err(|_| Error::input(format!("IBW header: the {what} size is negative ({v})")))
    };
    let sizes = |from: usize, what: &str| -> Result<[usize; 4]> {
        Ok([
            size(from, what)?,
            size(from + 4, what)?,
            size(from + 8, what)?,
            size(from + 12, what)?,
        ])
    };
    let w = BIN5;
    let npnts = e.at(w + 12).i32()?;
    let n = [e.at(w + 68).i32()?, e.at(w + 72).i32()?, e.at(w + 76).i32()?, e.at(w + 80).i32()?];
    let number = number_type(e.at(w + 16).i16()?)?;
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
    let wfm = size(4, "wave")?;
    let data_bytes = count.saturating_mul(number.size());
    if wfm.checked_sub(WAVE5) != Some(data_bytes) {
        return Err(Error::input(format!(
            "IBW header: the wave section holds {wfm} bytes, but {count} points need {} plus \
             the {WAVE5}-byte header",
            data_bytes
        )));
    }
    Ok(Wave {
        wfm,
        formula: size(8, "formula")?,
        note: size(12, "note")?,
        data_eunits: size(16, "data units")?,
        dim_eunits: sizes(20, "dimension units")?,
        dim_labels: sizes(36, "dimension labels")?,
        name: latin1(e.at(w + 28).take(32)?),
        number,
        n,
        sfa: [e.at(w + 84).f64()?, e.at(w + 92).f64()?],
        nx,
        ny,
        layers,
    })
}

/// The sections after the points, in order: formula, note, extended data units, extended units
/// of each dimension, labels of each dimension.
struct Sections<'a> {
    note: &'a [u8],
    data_unit_ext: &'a [u8],
    dim_unit_ext: Vec<&'a [u8]>,
    labels: Vec<&'a [u8]>,
}

fn sections<'a>(e: &Bytes<'a>, w: &Wave) -> Result<Sections<'a>> {
    let mut r = e.at(BIN5 + w.wfm);
    let mut section = |len: usize| r.take(len);
    section(w.formula)?;
    let note = section(w.note)?;
    let data_unit_ext = section(w.data_eunits)?;
    let dim_unit_ext = w.dim_eunits.iter().map(|&l| section(l)).collect::<Result<_>>()?;
    let labels = w.dim_labels.iter().map(|&l| section(l)).collect::<Result<_>>()?;
    Ok(Sections { note, data_unit_ext, dim_unit_ext, labels })
}

/// Igor binary wave, as Igor's technical note TN003 describes it: versions 1 to 3 hold 1-D waves
/// (refused: a line scan); version 5 a 64-byte binary header of section sizes, a 320-byte wave
/// header (type, dimensions, scale per dimension, units), the points (first dimension fastest),
/// then the formula, the note, extended units and dimension labels. An Asylum Research map is
/// a 3-D wave whose layers are the channels, named by the labels of the third dimension.
/// Stored ±inf, like NaN, is undefined (NaN).
pub fn ibw(bytes: &[u8]) -> Result<Measured> {
    let (order, version) = order(bytes).ok_or_else(|| {
        Error::input("not an Igor binary wave: the version at offset 0 is none of 1, 2, 3, 5, 7")
    })?;
    let e = Bytes::with_order(bytes, order);
    if version <= 3 {
        let header = [0, 8, 16, 20][version as usize];
        let npnts = e.at(header + 42).i32()?;
        return Err(Error::input(format!(
            "holds a version {version} Igor wave, which is one-dimensional: a line scan of \
             {npnts} points, not a 2-D map; save the map from Igor Pro 3 or later (version 5)"
        )));
    }
    let w = wave(&e)?;
    let s = sections(&e, &w)?;
    let unit_of = |ext: &[u8], short: usize| -> Result<String> {
        Ok(if ext.is_empty() { latin1(e.at(short).take(4)?) } else { latin1(ext) })
    };
    let data_unit = unit_of(s.data_unit_ext, BIN5 + 148)?;
    let x_unit = unit_of(s.dim_unit_ext[0], BIN5 + 152)?;
    let y_unit = unit_of(s.dim_unit_ext[1], BIN5 + 156)?;
    let (fx, fy) = (metres_per(&x_unit), metres_per(&y_unit));
    let dx = positive(w.sfa[0], "the x scale (sfA[0])")? * fx.unwrap_or(1.0);
    let dy = positive(w.sfa[1], "the y scale (sfA[1])")? * fy.unwrap_or(1.0);
    let units = Units { data: &data_unit, lateral_known: fx.is_some() && fy.is_some(), dx, dy };
    let channels = channels(&e, &w, s.labels[2], &units)?;
    let mut meta = Map::new();
    meta.insert("igor_version".into(), Value::from(version));
    meta.insert("wave_name".into(), Value::String(w.name));
    meta.insert("data_unit".into(), Value::String(data_unit));
    meta.insert("x_unit".into(), Value::String(x_unit));
    meta.insert("y_unit".into(), Value::String(y_unit));
    let text: String = s.note.iter().map(|&c| c as char).collect();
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

/// The wave's data unit, whether its lateral units are known lengths, and the pixel size.
struct Units<'a> {
    data: &'a str,
    lateral_known: bool,
    dx: f64,
    dy: f64,
}

/// One channel a layer, named by the labels of the third dimension (32-byte NUL-terminated
/// fields: the dimension's own, then one per layer), rows from the top of the image.
fn channels(e: &Bytes, w: &Wave, labels: &[u8], units: &Units) -> Result<Vec<Channel>> {
    let (nx, ny, layers) = (w.nx, w.ny, w.layers);
    // The points as float64, then each layer as a channel.
    limits::require(
        limits::grid_bytes(nx, ny * layers, 16),
        &format!("a {nx}x{ny}x{layers} IBW wave"),
    )?;
    let data = e.at(BIN5 + WAVE5).numbers(nx * ny * layers, w.number)?;
    let layer_names: Vec<String> = labels.chunks(32).skip(1).map(latin1).take(layers).collect();
    let mut unnamed = 0;
    let mut channels = Vec::with_capacity(layers);
    let plane = nx * ny;
    for k in 0..layers {
        let name = match layer_names.get(k) {
            Some(s) if !s.is_empty() => s.clone(),
            _ if w.n[2] <= 0 && !w.name.is_empty() => w.name.clone(),
            _ => {
                unnamed += 1;
                format!("no name ({unnamed})")
            }
        };
        let (factor, unit) = channel_unit(&name, units.data, units.lateral_known);
        let layer = &data[k * plane..(k + 1) * plane];
        // Row 0 is the wave's last column: the file's y runs from the bottom of the image.
        let mut h = Vec::with_capacity(plane);
        for y in 0..ny {
            let col = &layer[(ny - 1 - y) * nx..(ny - y) * nx];
            h.extend(col.iter().map(|v| if v.is_finite() { v * factor } else { f64::NAN }));
        }
        channels.push(Channel {
            name,
            heights: grid(h, ny, nx)?,
            dx: units.dx,
            dy: units.dy,
            unit,
        });
    }
    Ok(channels)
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
