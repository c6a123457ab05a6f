//! ISO 25178-72 X3P: a zip of main.xml (axes, matrix size) and a binary point matrix.

use super::bytes::{dims, values, Bytes};
use super::{grid, positive, Format, Measured, UNNAMED};
use gfmd::error::{Error, Result};
use serde_json::{Map, Value};
use std::collections::HashMap;
use std::io::Read;

pub(super) const FORMAT: Format = Format {
    name: "x3p",
    description: "ISO 25178-72 XML 3D surface profile (zip of main.xml and a point matrix)",
    extensions: &["x3p"],
    detect: |b, _| b.starts_with(b"PK\x03\x04"),
    read: |b, _| x3p(b),
};

/// Bytes of main.xml read at most (a real one is a few kB).
const MAX_XML: u64 = 16 << 20;

/// The zip archive of an X3P file.
type Zip<'a> = zip::ZipArchive<std::io::Cursor<&'a [u8]>>;

/// ISO 25178-72 X3P: main.xml describes axes and matrix size, the points are in a binary entry.
pub fn x3p(bytes: &[u8]) -> Result<Measured> {
    let mut zip = zip::ZipArchive::new(std::io::Cursor::new(bytes))
        .map_err(|e| Error::input(format!("not a readable zip (X3P) archive: {e}")))?;
    let fields = xml_fields(&main_xml(&mut zip)?)?;
    let get = |k: &str| fields.get(k).map(String::as_str);
    let num = |k: &str| -> Result<f64> {
        get(k)
            .and_then(|v| v.trim().parse().ok())
            .ok_or_else(|| Error::input(format!("main.xml lacks {k}")))
    };
    if get("Record1/FeatureType") != Some("SUR") {
        return Err(Error::input(format!(
            "X3P feature type {:?}: only areal surfaces (SUR) are read",
            get("Record1/FeatureType")
        )));
    }
    let (nx, ny) = dims(
        num("Record3/MatrixDimension/SizeX")? as i64,
        num("Record3/MatrixDimension/SizeY")? as i64,
    )?;
    let dx = positive(num("Record1/Axes/CX/Increment")?, "CX increment")?;
    let dy = positive(num("Record1/Axes/CY/Increment")?, "CY increment")?;
    let kind = get("Record1/Axes/CZ/DataType").and_then(|s| s.trim().chars().next()).unwrap_or('D');
    let z_scale = num("Record1/Axes/CZ/Increment").unwrap_or(1.0);
    let z_offset = num("Record1/Axes/CZ/Offset").unwrap_or(0.0);
    let link = get("Record3/DataLink/PointDataLink").ok_or_else(|| {
        Error::input("X3P main.xml has no PointDataLink (inline data lists are not read)")
    })?;
    let size = match kind {
        'I' => 2u64,
        'L' | 'F' => 4,
        'D' => 8,
        _ => return Err(Error::input(format!("unsupported data type '{kind}'"))),
    };
    let raw = point_data(&mut zip, link.trim(), (nx, ny), size)?;
    let v = values(&mut Bytes::new(&raw), nx * ny, kind, None)?;
    let heights = grid(v.into_iter().map(|v| v * z_scale + z_offset).collect(), ny, nx)?;
    let mut meta = Map::new();
    for key in [
        "Record2/Date",
        "Record2/Instrument/Manufacturer",
        "Record2/Instrument/Model",
        "Record2/Instrument/Version",
        "Record2/Comment",
    ] {
        if let Some(v) = get(key) {
            meta.insert(
                key.rsplit('/').next().unwrap_or(key).to_string(),
                Value::String(v.to_string()),
            );
        }
    }
    Ok(Measured::single("x3p", UNNAMED, heights, (dx, dy), "m", meta))
}

/// The text of main.xml, at most [`MAX_XML`] bytes of it.
fn main_xml(zip: &mut Zip) -> Result<String> {
    let entry = zip.by_name("main.xml").map_err(|_| {
        Error::input(
            "a zip archive without main.xml, so not X3P: archives of other files (NumPy .npz, \
             Sensofar PLUX, Olympus POIR, SIOS NMM, Mahr QEP, contact.engineering containers, …) \
             are not read; unpack it and import the measurement inside",
        )
    })?;
    if entry.size() > MAX_XML {
        return Err(Error::input(format!(
            "X3P main.xml declares {} bytes, more than the {MAX_XML} bytes read of it",
            entry.size()
        )));
    }
    let mut xml = String::new();
    entry
        .take(MAX_XML + 1)
        .read_to_string(&mut xml)
        .map_err(|e| Error::input(format!("cannot read main.xml: {e}")))?;
    if xml.len() as u64 > MAX_XML {
        return Err(Error::input(format!(
            "X3P main.xml inflates beyond the {MAX_XML} bytes read of it"
        )));
    }
    Ok(xml)
}

/// The bytes of the point data `link` for an nx × ny grid of `size`-byte points. What the grid
/// needs, and no byte more, is inflated: a data entry may declare, or inflate to, far more than
/// its compressed size.
fn point_data(zip: &mut Zip, link: &str, (nx, ny): (usize, usize), size: u64) -> Result<Vec<u8>> {
    let need = (nx as u64) * (ny as u64) * size;
    super::limits::require(need as f64 + (nx * ny) as f64 * 8.0, &format!("a {nx}x{ny} X3P map"))?;
    let entry = zip
        .by_name(link)
        .map_err(|_| Error::input(format!("X3P archive lacks the point data {link}")))?;
    if entry.size() > need {
        return Err(Error::input(format!(
            "X3P point data {link} declares {} bytes; the {nx}x{ny} grid of main.xml needs {need}",
            entry.size()
        )));
    }
    let mut raw = Vec::new();
    entry
        .take(need + 1)
        .read_to_end(&mut raw)
        .map_err(|e| Error::input(format!("cannot read {link}: {e}")))?;
    if raw.len() as u64 > need {
        return Err(Error::input(format!(
            "X3P point data {link} inflates beyond the {need} bytes the {nx}x{ny} grid of main.xml needs"
        )));
    }
    Ok(raw)
}

/// Element paths below the root (namespace prefixes dropped) → their text.
fn xml_fields(xml: &str) -> Result<HashMap<String, String>> {
    use quick_xml::events::Event;
    let mut reader = quick_xml::Reader::from_str(xml);
    let mut path: Vec<String> = Vec::new();
    let mut out = HashMap::new();
    loop {
        match reader.read_event() {
            Ok(Event::Start(e)) => {
                let name = String::from_utf8_lossy(e.local_name().as_ref()).to_string();
                path.push(name);
            }
            Ok(Event::End(_)) => {
                path.pop();
            }
            Ok(Event::Text(t)) => {
                let text = t.unescape().map(|s| s.to_string()).unwrap_or_default();
                if !text.trim().is_empty() && path.len() > 1 {
                    out.insert(path[1..].join("/"), text.trim().to_string());
                }
            }
            Ok(Event::Eof) => break,
            Err(e) => return Err(Error::input(format!("main.xml is not well-formed XML: {e}"))),
            _ => {}
        }
    }
    Ok(out)
}
