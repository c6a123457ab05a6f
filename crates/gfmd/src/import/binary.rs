//! Binary formats: X3P (zip of main.xml and a point matrix), binary SDF, Digital Surf SUR, .npy.

use super::{grid, metres_per, positive, Channel, Hints, Measured};
use crate::error::{Error, Result};
use serde_json::{Map, Value};
use std::collections::HashMap;
use std::io::Read;

/// Little-endian reader over a byte slice that reports truncation instead of panicking.
pub(crate) struct Bytes<'a> {
    data: &'a [u8],
    pub(crate) pos: usize,
}

impl<'a> Bytes<'a> {
    pub(crate) fn new(data: &'a [u8]) -> Self {
        Bytes { data, pos: 0 }
    }
    pub(crate) fn take(&mut self, n: usize) -> Result<&'a [u8]> {
        let end = self.pos.checked_add(n).filter(|e| *e <= self.data.len()).ok_or_else(|| {
            Error::input(format!("truncated: needs {n} bytes at offset {}, the file has {}", self.pos, self.data.len()))
        })?;
        let s = &self.data[self.pos..end];
        self.pos = end;
        Ok(s)
    }
    pub(crate) fn skip(&mut self, n: usize) -> Result<()> {
        self.take(n).map(|_| ())
    }
    pub(crate) fn u16(&mut self) -> Result<u16> {
        Ok(u16::from_le_bytes(self.take(2)?.try_into().unwrap_or_default()))
    }
    pub(crate) fn i32(&mut self) -> Result<i32> {
        Ok(i32::from_le_bytes(self.take(4)?.try_into().unwrap_or_default()))
    }
    pub(crate) fn u32(&mut self) -> Result<u32> {
        Ok(u32::from_le_bytes(self.take(4)?.try_into().unwrap_or_default()))
    }
    pub(crate) fn f32(&mut self) -> Result<f64> {
        Ok(f32::from_le_bytes(self.take(4)?.try_into().unwrap_or_default()) as f64)
    }
    pub(crate) fn f64(&mut self) -> Result<f64> {
        Ok(f64::from_le_bytes(self.take(8)?.try_into().unwrap_or_default()))
    }
    pub(crate) fn text(&mut self, n: usize) -> Result<String> {
        Ok(String::from_utf8_lossy(self.take(n)?).trim_matches(|c: char| c == '\0' || c.is_whitespace()).to_string())
    }
}

/// `count` values of a stored type, little-endian, with the type's "undefined" marker → NaN.
fn values(b: &mut Bytes, count: usize, kind: char, invalid_int: Option<i64>) -> Result<Vec<f64>> {
    let size = match kind {
        'I' => 2,
        'L' | 'F' => 4,
        'D' => 8,
        _ => return Err(Error::input(format!("unsupported data type '{kind}'"))),
    };
    let raw = b.take(count.checked_mul(size).ok_or_else(|| Error::input("grid size overflows"))?)?;
    Ok(raw
        .chunks_exact(size)
        .map(|c| {
            let (v, int) = match kind {
                'I' => {
                    let v = i16::from_le_bytes([c[0], c[1]]) as i64;
                    (v as f64, Some(v))
                }
                'L' => {
                    let v = i32::from_le_bytes([c[0], c[1], c[2], c[3]]) as i64;
                    (v as f64, Some(v))
                }
                'F' => (f32::from_le_bytes([c[0], c[1], c[2], c[3]]) as f64, None),
                _ => (f64::from_le_bytes(c.try_into().unwrap_or_default()), None),
            };
            if int.is_some() && int == invalid_int {
                f64::NAN
            } else {
                v
            }
        })
        .collect())
}

fn dims(nx: i64, ny: i64) -> Result<(usize, usize)> {
    if nx <= 0 || ny <= 0 || nx > 1 << 20 || ny > 1 << 20 {
        return Err(Error::input(format!("implausible grid size {nx}x{ny}")));
    }
    Ok((nx as usize, ny as usize))
}

/// ISO 25178-72 X3P: main.xml describes axes and matrix size, the points are in a binary entry.
pub fn x3p(bytes: &[u8]) -> Result<Measured> {
    let mut zip = zip::ZipArchive::new(std::io::Cursor::new(bytes)).map_err(|e| Error::input(format!("not a readable zip (X3P) archive: {e}")))?;
    let mut xml = String::new();
    zip.by_name("main.xml")
        .map_err(|_| Error::input("X3P archive has no main.xml"))?
        .read_to_string(&mut xml)
        .map_err(|e| Error::input(format!("cannot read main.xml: {e}")))?;
    let fields = xml_fields(&xml)?;
    let get = |k: &str| fields.get(k).map(String::as_str);
    let num = |k: &str| -> Result<f64> { get(k).and_then(|v| v.trim().parse().ok()).ok_or_else(|| Error::input(format!("main.xml lacks {k}"))) };
    if get("Record1/FeatureType") != Some("SUR") {
        return Err(Error::input(format!("X3P feature type {:?}: only areal surfaces (SUR) are read", get("Record1/FeatureType"))));
    }
    let (nx, ny) = dims(num("Record3/MatrixDimension/SizeX")? as i64, num("Record3/MatrixDimension/SizeY")? as i64)?;
    let dx = positive(num("Record1/Axes/CX/Increment")?, "CX increment")?;
    let dy = positive(num("Record1/Axes/CY/Increment")?, "CY increment")?;
    let kind = get("Record1/Axes/CZ/DataType").and_then(|s| s.trim().chars().next()).unwrap_or('D');
    let z_scale = num("Record1/Axes/CZ/Increment").unwrap_or(1.0);
    let z_offset = num("Record1/Axes/CZ/Offset").unwrap_or(0.0);
    let link = get("Record3/DataLink/PointDataLink").ok_or_else(|| Error::input("X3P main.xml has no PointDataLink (inline data lists are not read)"))?;
    let mut raw = Vec::new();
    zip.by_name(link.trim())
        .map_err(|_| Error::input(format!("X3P archive lacks the point data {link}")))?
        .read_to_end(&mut raw)
        .map_err(|e| Error::input(format!("cannot read {link}: {e}")))?;
    let mut b = Bytes::new(&raw);
    let v = values(&mut b, nx * ny, kind, None)?;
    let heights = grid(v.into_iter().map(|v| v * z_scale + z_offset).collect(), ny, nx)?;
    let mut meta = Map::new();
    for key in ["Record2/Date", "Record2/Instrument/Manufacturer", "Record2/Instrument/Model", "Record2/Instrument/Version", "Record2/Comment"] {
        if let Some(v) = get(key) {
            meta.insert(key.rsplit('/').next().unwrap_or(key).to_string(), Value::String(v.to_string()));
        }
    }
    Ok(Measured { format: "x3p", channels: vec![Channel { name: "Default".into(), heights, dx, dy, unit: "m".into() }], metadata: meta })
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

/// ISO 25178-71 binary SDF: an 81-byte header, then the points (profiles of NumPoints).
pub fn sdf_binary(bytes: &[u8]) -> Result<Measured> {
    let mut b = Bytes::new(bytes);
    b.skip(8)?;
    let manufacturer = b.text(10)?;
    let created = b.text(12)?;
    b.skip(12)?;
    let (nx, ny) = dims(b.u16()? as i64, b.u16()? as i64)?;
    let (sx, sy, sz) = (positive(b.f64()?, "Xscale")?, positive(b.f64()?, "Yscale")?, b.f64()?);
    b.skip(8 + 1)?;
    let (kind, invalid) = match b.take(1)?[0] {
        5 => ('I', Some(i16::MIN as i64)),
        6 => ('L', Some(i32::MIN as i64)),
        7 => ('D', None),
        t => return Err(Error::input(format!("unsupported SDF DataType {t} (5, 6 and 7 are read)"))),
    };
    b.skip(1)?;
    let v = values(&mut b, nx * ny, kind, invalid)?;
    let heights = grid(v.into_iter().map(|v| v * sz).collect(), ny, nx)?;
    let mut meta = Map::new();
    meta.insert("ManufacID".into(), Value::String(manufacturer));
    meta.insert("CreateDate".into(), Value::String(created));
    Ok(Measured { format: "sdf", channels: vec![Channel { name: "Default".into(), heights, dx: sx, dy: sy, unit: "m".into() }], metadata: meta })
}

/// Digital Surf SUR: a 512-byte header, comment and private zones, then 16- or 32-bit integer
/// points (x fastest); points below the header's z minimum are undefined.
pub fn sur(bytes: &[u8]) -> Result<Measured> {
    let mut b = Bytes::new(bytes);
    b.skip(12 + 2)?;
    let objects = b.u16()?;
    b.skip(2 + 2)?;
    let object_name = b.text(30)?;
    let instrument = b.text(30)?;
    b.skip(2 * 5 + 4 + 4)?;
    let item_bits = b.u16()?;
    let (z_min, _z_max) = (b.i32()?, b.i32()?);
    let (nx, ny) = dims(b.i32()? as i64, b.i32()? as i64)?;
    let points = b.u32()? as usize;
    if points != nx * ny {
        return Err(Error::input(format!("header says {points} points but {nx}x{ny} = {}", nx * ny)));
    }
    let (dx, dy) = (positive(b.f32()?, "x spacing")?, positive(b.f32()?, "y spacing")?);
    let z_scale = b.f32()?;
    b.skip(16 * 3)?;
    let (ux, uy, uz) = (b.text(16)?, b.text(16)?, b.text(16)?);
    b.skip(16 * 3 + 4 * 3 + 2 * 3 + 4 * 3)?;
    let date: Vec<u16> = (0..7).map(|_| b.u16()).collect::<Result<_>>()?;
    b.skip(4 + 4 + 4 + 2)?;
    let (comment_size, private_size) = (b.u16()? as usize, b.u16()? as usize);
    b.skip(128)?;
    b.skip(4 + 4)?;
    let z_offset = b.f32()?;
    b.skip(34)?;
    let comment = b.text(comment_size)?;
    b.skip(private_size)?;
    let kind = match item_bits {
        16 => 'I',
        32 => 'L',
        other => return Err(Error::input(format!("SUR points of {other} bits are not read (16 and 32 are)"))),
    };
    let raw = values(&mut b, nx * ny, kind, None)?;
    let unit = |u: &str| metres_per(u).ok_or_else(|| Error::input(format!("unknown SUR unit '{u}'")));
    let (fx, fy, fz) = (unit(&ux)?, unit(&uy)?, unit(&uz)?);
    let heights = grid(
        raw.into_iter().map(|v| if v < z_min as f64 { f64::NAN } else { (v * z_scale + z_offset) * fz }).collect(),
        ny,
        nx,
    )?;
    let mut meta = Map::new();
    meta.insert("objects".into(), Value::from(objects));
    meta.insert("object_name".into(), Value::String(object_name));
    meta.insert("instrument".into(), Value::String(instrument));
    meta.insert("comment".into(), Value::String(comment));
    meta.insert(
        "acquired".into(),
        Value::String(format!("{:04}-{:02}-{:02}T{:02}:{:02}:{:02}", date[5], date[4], date[3], date[2], date[1], date[0])),
    );
    Ok(Measured { format: "sur", channels: vec![Channel { name: "Default".into(), heights, dx: dx * fx, dy: dy * fy, unit: "m".into() }], metadata: meta })
}

/// A .npy array of heights; the pixel size comes from --pixel-size.
pub fn npy(bytes: &[u8], hints: &Hints) -> Result<Measured> {
    use ndarray::Array2;
    use ndarray_npy::ReadNpyExt;
    let read = |b: &[u8]| -> Option<Array2<f64>> {
        Array2::<f64>::read_npy(std::io::Cursor::new(b))
            .ok()
            .or_else(|| Array2::<f32>::read_npy(std::io::Cursor::new(b)).ok().map(|a| a.mapv(f64::from)))
    };
    let a = read(bytes).ok_or_else(|| Error::input("not a 2D float64 or float32 .npy array"))?;
    let d = hints.pixel_size.ok_or_else(|| Error::input("a .npy carries no pixel size: give --pixel-size (and --unit)"))?;
    let (f, unit) = match &hints.unit {
        Some(u) => (metres_per(u).ok_or_else(|| Error::input(format!("unknown unit '{u}'")))?, "m".to_string()),
        None => (1.0, "unknown".to_string()),
    };
    let d = positive(d, "--pixel-size")? * f;
    let heights = a.as_standard_layout().mapv(|v| v * f);
    Ok(Measured { format: "npy", channels: vec![Channel { name: "Default".into(), heights, dx: d, dy: d, unit }], metadata: Map::new() })
}
