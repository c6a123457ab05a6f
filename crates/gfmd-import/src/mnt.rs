//! Digital Surf MountainsMap documents (.mnt).

use super::bytes::{dims, Bytes, Number};
use super::ole::{Ole, SIGNATURE};
use super::{grid, metres_per, positive, Channel, Format, Measured, UNNAMED};
use gfmd::error::{Error, Result};
use serde_json::{Map, Value};

pub(super) const FORMAT: Format = Format {
    name: "mnt",
    description: "Digital Surf MountainsMap document (the measured surfaces it holds)",
    extensions: &["mnt"],
    // An OLE file with a ScopedContents stream; under .mnt any OLE file (so that a damaged one
    // gets the reader's error).
    detect: |b, ext| {
        b.starts_with(SIGNATURE)
            && (ext == "mnt" || Ole::open(b).is_ok_and(|o| o.stream("ScopedContents").is_some()))
    },
    read: |b, _| mnt(b),
};

/// Class numbers of the document's objects.
const SURFACE: u32 = 9012;
const SURFACE_DATA: u32 = 9062;
const MASK: u32 = 9056;
const MASK_ARRAY: u32 = 9048;
const HEIGHTS: u32 = 9049;
/// Mask value of a measured point (22 marks a point not measured).
const MEASURED: u8 = 9;

/// The entries of a tag-length-value list: a 16-bit tag, a 64-bit size, the data; where
/// `prefixed`, each entry comes after a further 64-bit size. A list ends where an entry would
/// not fit.
fn entries(data: &[u8], prefixed: bool) -> Vec<(u16, &[u8])> {
    let mut out = Vec::new();
    let mut pos = 0usize;
    loop {
        if prefixed {
            pos += 8;
        }
        let mut head = Bytes::new(data).at(pos);
        let (Ok(tag), Ok(size)) = (head.u16(), head.u64()) else { break };
        pos += 10;
        let Some(body) = usize::try_from(size)
            .ok()
            .and_then(|n| pos.checked_add(n))
            .and_then(|end| data.get(pos..end))
        else {
            break;
        };
        pos += body.len();
        out.push((tag, body));
    }
    out
}

/// The first entry tagged `tag` of a list.
fn child(data: &[u8], tag: u16) -> Option<&[u8]> {
    entries(data, false).into_iter().find(|(t, _)| *t == tag).map(|(_, d)| d)
}

/// Follow a path of tags.
fn path<'a>(data: &'a [u8], tags: &[u16]) -> Option<&'a [u8]> {
    tags.iter().try_fold(data, |d, &t| child(d, t))
}

/// The one number of `kind` that an entry's data `d` hold, if they hold exactly one.
fn number_of(d: Option<&[u8]>, kind: Number) -> Option<f64> {
    d.filter(|d| d.len() == kind.size()).and_then(|d| Bytes::new(d).number(kind).ok())
}

fn u32_of(d: Option<&[u8]>) -> Option<u32> {
    number_of(d, Number::U32).map(|v| v as u32)
}

fn i32_of(d: Option<&[u8]>) -> Option<i32> {
    number_of(d, Number::I32).map(|v| v as i32)
}

fn f64_of(d: Option<&[u8]>) -> Option<f64> {
    number_of(d, Number::F64)
}

/// Text: a marker byte 0x04, then UTF-16 LE characters.
fn text_of(d: Option<&[u8]>) -> Option<String> {
    let d = d?;
    if d.first() != Some(&4) || (d.len() - 1) % 2 != 0 {
        return None;
    }
    let mut b = Bytes::new(&d[1..]);
    let units = (0..(d.len() - 1) / 2).map_while(|_| b.u16().ok());
    let s: String = char::decode_utf16(units).collect::<std::result::Result<_, _>>().ok()?;
    Some(s.trim_end_matches('\0').to_string())
}

/// An object's class number and body.
fn object(d: &[u8]) -> (Option<u32>, Option<&[u8]>) {
    (u32_of(path(d, &[1, 1])), child(d, 2))
}

/// An axis scale: step, its unit, the display unit and the origin (in the display unit).
struct Scale {
    step: f64,
    unit: String,
    display: Option<String>,
    origin: f64,
}

fn scale(d: Option<&[u8]>, what: &str) -> Result<Scale> {
    let incomplete =
        || Error::input(format!("MNT {what} axis without its step or unit: corrupt file"));
    let d = d.ok_or_else(incomplete)?;
    let step = f64_of(child(d, 1)).ok_or_else(incomplete)?;
    let unit = text_of(child(d, 2)).filter(|u| !u.is_empty()).ok_or_else(incomplete)?;
    Ok(Scale {
        step,
        unit,
        display: text_of(child(d, 3)).filter(|u| !u.is_empty()),
        origin: f64_of(child(d, 5)).unwrap_or(0.0),
    })
}

fn metres(unit: &str, what: &str) -> Result<f64> {
    metres_per(unit)
        .ok_or_else(|| Error::input(format!("MNT {what} unit '{unit}' is not a length")))
}

/// An array of `count` elements kept in zlib blocks: its size in bytes (u64), then blocks of an
/// element offset (u64), an element count (u32), a compressed size (u32) and the zlib stream.
/// Returns the bytes and the element size.
fn block_array(data: &[u8], count: usize) -> Result<(Vec<u8>, usize)> {
    let total = Bytes::new(data).u64().map_err(|_| Error::input("truncated MNT data array"))?;
    // Deflate expands at most about 1032 times: an array larger than that is not in the file.
    if count == 0
        || total % count as u64 != 0
        || total > (count as u64).saturating_mul(4)
        || total > (data.len() as u64).saturating_mul(1032)
    {
        return Err(Error::input(format!(
            "MNT data array of {total} bytes for {count} elements in {} stored bytes: corrupt file",
            data.len()
        )));
    }
    let total = total as usize;
    let element = total / count;
    super::limits::require(total as f64 + count as f64 * 8.0, "an MNT data array")?;
    let mut out = vec![0u8; total];
    let (mut pos, mut filled) = (8usize, 0usize);
    while pos < data.len() {
        let mut head = Bytes::new(
            data.get(pos..pos + 16)
                .ok_or_else(|| Error::input("truncated block header in an MNT data array"))?,
        );
        let (offset, n, packed) = (head.u64()?, head.u32()? as usize, head.u32()? as usize);
        pos += 16;
        let stream = data
            .get(pos..pos.saturating_add(packed))
            .ok_or_else(|| Error::input("truncated: an MNT zlib block runs beyond its array"))?;
        pos += packed;
        let start = usize::try_from(offset).ok().and_then(|o| o.checked_mul(element));
        let len = n.checked_mul(element);
        let target = match (start, len) {
            (Some(s), Some(l)) => s.checked_add(l).and_then(|e| out.get_mut(s..e)),
            _ => None,
        }
        .ok_or_else(|| Error::input("an MNT data block lies outside its array: corrupt file"))?;
        let mut z = flate2::Decompress::new(true);
        let status = z
            .decompress(stream, target, flate2::FlushDecompress::Finish)
            .map_err(|e| Error::input(format!("MNT zlib block: {e}")))?;
        if status != flate2::Status::StreamEnd || z.total_out() as usize != target.len() {
            return Err(Error::input(format!(
                "an MNT zlib block gives {} bytes, its header says {}: corrupt file",
                z.total_out(),
                target.len()
            )));
        }
        filled += target.len();
    }
    if filled != total {
        return Err(Error::input(format!(
            "the MNT data array holds {filled} bytes, its header says {total}: corrupt file"
        )));
    }
    Ok((out, element))
}

/// The count and data of an array object of class `class`.
fn array_of(d: Option<&[u8]>, class: u32) -> Option<(u32, &[u8])> {
    let d = d?;
    if object(d).0 != Some(class) {
        return None;
    }
    let inner = child(d, 2)?;
    Some((u32_of(child(inner, 1))?, child(inner, 2)?))
}

/// The parts of a measured surface: its title, its measurement's geometry entry, the x, y and
/// height axes, and the heights' count and stored array.
struct Parts<'a> {
    title: Option<String>,
    geometry: &'a [u8],
    axes: [&'a [u8]; 3],
    count: u32,
    raw: &'a [u8],
}

impl<'a> Parts<'a> {
    /// The parts of a class-9012 object's `body`, or None where it holds no height map.
    fn find(body: &'a [u8]) -> Option<Parts<'a>> {
        let title = text_of(path(body, &[0xffff, 4]));
        let measurement = child(body, 1)?;
        let (class, Some(data)) = object(measurement) else { return None };
        if class != Some(SURFACE_DATA) {
            return None;
        }
        let m = child(data, 0xffff)?;
        let g = child(m, 0xffff).unwrap_or(&[]);
        let (xa, ya, za) = (path(g, &[1, 0xffff])?, path(g, &[2, 0xffff])?, child(m, 2)?);
        let (count, raw) = array_of(child(m, 1), HEIGHTS)?;
        Some(Parts { title, geometry: g, axes: [xa, ya, za], count, raw })
    }
}

/// One measured surface (a class-9012 object), or None where it holds no height map.
fn surface(body: &[u8], meta: &mut Map<String, Value>) -> Result<Option<Channel>> {
    let Some(Parts { title, geometry: g, axes: [xa, ya, za], count, raw }) = Parts::find(body)
    else {
        return Ok(None);
    };
    let (xs, ys, zs) = (
        scale(child(xa, 0xffff), "x")?,
        scale(child(ya, 0xffff), "y")?,
        scale(child(za, 0xffff), "z")?,
    );
    let shown = zs.display.clone().unwrap_or_else(|| zs.unit.clone());
    let Some(fshown) = metres_per(&shown) else {
        // Not heights (an intensity, say).
        return Ok(None);
    };
    let (nx, ny) = (
        u32_of(child(xa, 1)).ok_or_else(|| Error::input("MNT x axis without its grid size"))?,
        u32_of(child(ya, 1)).ok_or_else(|| Error::input("MNT y axis without its grid size"))?,
    );
    let (nx, ny) = dims(nx, ny)?;
    if count as usize != nx * ny {
        return Err(Error::input(format!(
            "the MNT surface has {count} heights for a {nx}x{ny} grid: corrupt file"
        )));
    }
    let dx = positive(xs.step * metres(&xs.unit, "x")?, "MNT x step")?;
    let dy = positive(ys.step * metres(&ys.unit, "y")?, "MNT y step")?;
    let z_step = zs.step * metres(&zs.unit, "z")?;
    let z_origin = zs.origin * fshown;
    let mut h: Vec<f64> =
        counts(raw, count as usize)?.into_iter().map(|v| v * z_step + z_origin).collect();
    if let Some(mask) = child(g, 3) {
        apply_mask(mask, nx, ny, &mut h)?;
    }
    let name = text_of(path(g, &[0xffff, 0xffff, 1])).filter(|n| !n.is_empty());
    let name = name.or(title.clone()).unwrap_or_else(|| UNNAMED.into());
    let mut entry = Map::new();
    if let Some(t) = title {
        entry.insert("title".into(), Value::String(t));
    }
    entry.insert("axes".into(), Value::Object(axes_metadata([&xs, &ys, &zs], za)));
    meta.insert(format!("surface {name}"), Value::Object(entry));
    Ok(Some(Channel { name, heights: grid(h, ny, nx)?, dx, dy, unit: "m".into() }))
}

/// The `count` height counts of a stored array, int16 or int32.
fn counts(raw: &[u8], count: usize) -> Result<Vec<f64>> {
    let (bytes, element) = block_array(raw, count)?;
    let kind = match element {
        2 => Number::I16,
        4 => Number::I32,
        e => {
            return Err(Error::input(format!(
                "MNT heights of {e} bytes are not read (2 and 4 are)"
            )))
        }
    };
    Bytes::new(&bytes).numbers(count, kind)
}

/// Undefine the heights that a mask object (class 9056, with a border of one point) does not
/// mark measured; another class of object is no mask and changes nothing.
fn apply_mask(mask: &[u8], nx: usize, ny: usize, h: &mut [f64]) -> Result<()> {
    if object(mask).0 != Some(MASK) {
        return Ok(());
    }
    let inner = child(mask, 2).unwrap_or(&[]);
    let (w, hh) = (u32_of(child(inner, 1)), u32_of(child(inner, 2)));
    let array = array_of(child(inner, 5), MASK_ARRAY);
    let fits = (w, hh) == (Some(nx as u32), Some(ny as u32));
    let Some((mcount, mraw)) = array.filter(|(c, _)| fits && *c as usize == (nx + 2) * (ny + 2))
    else {
        return Err(Error::input("the MNT mask does not match its surface: corrupt file"));
    };
    let (mbytes, _) = block_array(mraw, mcount as usize)?;
    if mbytes.len() != (nx + 2) * (ny + 2) {
        return Err(Error::input("the MNT mask does not match its surface: corrupt file"));
    }
    for y in 0..ny {
        for x in 0..nx {
            if mbytes[(y + 1) * (nx + 2) + x + 1] != MEASURED {
                h[y * nx + x] = f64::NAN;
            }
        }
    }
    Ok(())
}

/// The x, y and z scales as the metadata records them, with the height axis `za`'s range of
/// counts.
fn axes_metadata(scales: [&Scale; 3], za: &[u8]) -> Map<String, Value> {
    let mut axes = Map::new();
    for (k, s) in ["x", "y", "z"].into_iter().zip(scales) {
        let mut a = Map::new();
        a.insert("step".into(), Value::from(s.step));
        a.insert("unit".into(), Value::String(s.unit.clone()));
        if let Some(d) = &s.display {
            a.insert("display_unit".into(), Value::String(d.clone()));
        }
        a.insert("origin".into(), Value::from(s.origin));
        axes.insert(k.into(), Value::Object(a));
    }
    for (k, t) in [("min_count", 1), ("max_count", 2)] {
        if let (Some(v), Some(Value::Object(z))) = (i32_of(child(za, t)), axes.get_mut("z")) {
            z.insert(k.into(), Value::from(v));
        }
    }
    axes
}

/// A MountainsMap document, as SurfaceTopography's reader describes it: an OLE file whose
/// ScopedContents stream (after a 64-bit size) is a tree of tag-length-value entries. The
/// document's objects are listed under main (1) → contents (0x02bd) → document (2) → objects (1);
/// each measured surface (class 9012) holds a measurement (class 9062) with x and y axes (step,
/// unit, grid size), a height axis (step per count, unit, origin in the display unit), the
/// counts (class 9049, int32 or int16 in zlib blocks, x fastest) and an optional mask with a
/// one-point border (9: measured). Height = count · step + origin. Derived layers are not stored
/// (MountainsMap recomputes them) and are not read.
pub fn mnt(bytes: &[u8]) -> Result<Measured> {
    let ole = Ole::open(bytes)?;
    let contents = ole.stream("ScopedContents").ok_or_else(|| {
        Error::input("an OLE file without a ScopedContents stream: not a MountainsMap document")
    })??;
    let doc =
        contents.get(8..).ok_or_else(|| Error::input("the MNT ScopedContents stream is empty"))?;
    let main = child(doc, 1).ok_or_else(|| Error::input("MNT document without its main entry"))?;
    let mut meta = Map::new();
    if let Some(v) = child(main, 0xc8) {
        let parts: Option<Vec<u32>> = (1..=4).map(|t| u32_of(child(v, t))).collect();
        if let Some(p) = parts {
            meta.insert(
                "software_version".into(),
                Value::String(format!("{}.{}.{}.{}", p[0], p[1], p[2], p[3])),
            );
        }
    }
    if let Some(s) = text_of(child(main, 0xcb)) {
        meta.insert("software_serial_number".into(), Value::String(s));
    }
    let objects = path(main, &[0x2bd, 2, 1]).unwrap_or(&[]);
    let mut channels = Vec::new();
    for (tag, o) in entries(objects, true) {
        if tag != 1 {
            continue;
        }
        if let (Some(SURFACE), Some(body)) = object(o) {
            if let Some(c) = surface(body, &mut meta)? {
                channels.push(c);
            }
        }
    }
    if channels.is_empty() {
        return Err(Error::input(
            "the MountainsMap document holds no measured height map (only derived layers or \
             studies, which MountainsMap recomputes); export the surface from MountainsMap as \
             .sur or .x3p",
        ));
    }
    Ok(Measured { format: "mnt", channels, metadata: meta })
}
