//! Gwyddion native files (.gwy): a serialised `GwyContainer` whose `/N/data` entries are the
//! channels.
//!
//! The file is "GWYP" and one object. An object is its type name (NUL-terminated), the size of
//! its components in bytes (u32) and the components; a component is its name, a type letter and
//! the value: b and c one byte, i int32, q int64, d double, s a NUL-terminated string, o an
//! object, and the upper-case letters arrays of those (a u32 count, then the items), all
//! little-endian. A `GwyDataField` holds `xres`, `yres`, `xreal`, `yreal` (the physical size),
//! the units `si_unit_xy` and `si_unit_z` (`GwySIUnit` objects; the values are in the units'
//! SI base, which is how Gwyddion reads them whatever prefix the unit string has) and `data`,
//! rows top first. A `/N/mask` data field marks the points of channel N above 0.5.

use super::bytes::dims;
use super::{grid, metres_per, positive, Channel, Format, Measured};
use gfmd::error::{Error, Result};
use serde_json::{Map, Value};

pub(super) const FORMAT: Format = Format {
    name: "gwy",
    description: "Gwyddion native file (channels: `--list`, `--channel`)",
    extensions: &["gwy"],
    detect: |b, _| b.starts_with(b"GWYP") || b.starts_with(b"GWYO"),
    read: |b, _| gwy(b),
};

/// How deep objects may nest (a data field inside a container inside the file is 2 deep; a
/// damaged size must not recurse without end).
const MAX_DEPTH: usize = 32;

/// A component's value; arrays other than doubles are passed over.
enum Item<'a> {
    Int(i64),
    Double(f64),
    Text(String),
    Object(Object<'a>),
    /// Little-endian doubles, 8 bytes each.
    Doubles(&'a [u8]),
    Other,
}

/// An object: its type name and its components in file order.
struct Object<'a> {
    kind: String,
    items: Vec<(String, Item<'a>)>,
}

impl<'a> Object<'a> {
    fn get(&self, name: &str) -> Option<&Item<'a>> {
        self.items.iter().find(|(n, _)| n == name).map(|(_, v)| v)
    }
    fn int(&self, name: &str) -> Option<i64> {
        match self.get(name)? {
            Item::Int(v) => Some(*v),
            _ => None,
        }
    }
    fn double(&self, name: &str) -> Option<f64> {
        match self.get(name)? {
            Item::Double(v) => Some(*v),
            _ => None,
        }
    }
    fn text(&self, name: &str) -> Option<&str> {
        match self.get(name)? {
            Item::Text(v) => Some(v),
            _ => None,
        }
    }
    fn object(&self, name: &str) -> Option<&Object<'a>> {
        match self.get(name)? {
            Item::Object(v) => Some(v),
            _ => None,
        }
    }
    /// The unit string of a `GwySIUnit` component ("" where it has none).
    fn unit(&self, name: &str) -> String {
        self.object(name).and_then(|u| u.text("unitstr")).unwrap_or("").trim().to_string()
    }
}

/// A reader over the serialised bytes that reports truncation instead of panicking.
struct Cursor<'a> {
    data: &'a [u8],
    pos: usize,
}

impl<'a> Cursor<'a> {
    fn take(&mut self, n: usize) -> Result<&'a [u8]> {
        let end = self.pos.checked_add(n).filter(|e| *e <= self.data.len()).ok_or_else(|| {
            Error::input(format!(
                "truncated GWY data: {n} bytes wanted at offset {} of {}",
                self.pos,
                self.data.len()
            ))
        })?;
        let s = &self.data[self.pos..end];
        self.pos = end;
        Ok(s)
    }
    fn u32(&mut self) -> Result<u32> {
        let b = self.take(4)?;
        Ok(u32::from_le_bytes([b[0], b[1], b[2], b[3]]))
    }
    fn string(&mut self) -> Result<String> {
        let rest = &self.data[self.pos..];
        let end = rest
            .iter()
            .position(|&c| c == 0)
            .ok_or_else(|| Error::input("truncated GWY data: a string without its end"))?;
        let s = String::from_utf8_lossy(&rest[..end]).into_owned();
        self.pos += end + 1;
        Ok(s)
    }
    /// `count` items of `size` bytes, as one slice.
    fn array(&mut self, size: usize) -> Result<&'a [u8]> {
        let count = self.u32()? as usize;
        self.take(count.checked_mul(size).ok_or_else(|| Error::input("GWY array overflows"))?)
    }

    fn object(&mut self, depth: usize) -> Result<Object<'a>> {
        if depth > MAX_DEPTH {
            return Err(Error::input("GWY objects nest deeper than 32: corrupt file"));
        }
        let kind = self.string()?;
        let size = self.u32()? as usize;
        let body = self.take(size)?;
        let mut inner = Cursor { data: body, pos: 0 };
        let mut items = Vec::new();
        while inner.pos < body.len() {
            let name = inner.string()?;
            let item = inner.item(depth)?;
            items.push((name, item));
        }
        Ok(Object { kind, items })
    }

    fn item(&mut self, depth: usize) -> Result<Item<'a>> {
        let kind = self.take(1)?[0];
        Ok(match kind {
            b'b' | b'c' => Item::Int(i64::from(self.take(1)?[0])),
            b'i' => {
                let b = self.take(4)?;
                Item::Int(i64::from(i32::from_le_bytes([b[0], b[1], b[2], b[3]])))
            }
            b'q' => Item::Int(i64::from_le_bytes(self.take(8)?.try_into().unwrap_or_default())),
            b'd' => Item::Double(f64::from_le_bytes(self.take(8)?.try_into().unwrap_or_default())),
            b's' => Item::Text(self.string()?),
            b'o' => Item::Object(self.object(depth + 1)?),
            b'B' | b'C' => self.array(1).map(|_| Item::Other)?,
            b'I' => self.array(4).map(|_| Item::Other)?,
            b'Q' => self.array(8).map(|_| Item::Other)?,
            b'D' => Item::Doubles(self.array(8)?),
            b'S' => {
                for _ in 0..self.u32()? {
                    self.string()?;
                }
                Item::Other
            }
            b'O' => {
                for _ in 0..self.u32()? {
                    self.object(depth + 1)?;
                }
                Item::Other
            }
            other => {
                return Err(Error::input(format!(
                    "GWY component of unknown type '{}' at offset {}: corrupt file",
                    other.escape_ascii(),
                    self.pos - 1
                )))
            }
        })
    }
}

/// Every `/N/data` channel in the order of N, undefined where `/N/mask` marks it, with the
/// channel's metadata (`/N/meta`) and titles in the sidecar's metadata.
pub fn gwy(bytes: &[u8]) -> Result<Measured> {
    if bytes.starts_with(b"GWYO") {
        return Err(Error::input(
            "a Gwyddion 1 file (GWYO): not read; open it in Gwyddion 2 and save it again",
        ));
    }
    let mut c = Cursor { data: bytes, pos: 4 };
    let top = c.object(0)?;
    if top.kind != "GwyContainer" {
        return Err(Error::input(format!("a GWY file of a {}, not a GwyContainer", top.kind)));
    }
    let mut ids: Vec<u64> = top
        .items
        .iter()
        .filter_map(|(name, item)| match item {
            Item::Object(o) if o.kind == "GwyDataField" => channel_id(name, "data"),
            _ => None,
        })
        .collect();
    ids.sort_unstable();
    let mut channels = Vec::new();
    let mut meta = Map::new();
    for id in ids {
        let field =
            top.object(&format!("/{id}/data")).ok_or_else(|| Error::input("GWY channel list"))?;
        let name = top.text(&format!("/{id}/data/title")).map(str::to_string);
        let name = name.unwrap_or_else(|| format!("Channel {id}"));
        let mut channel = data_field(field, &name)?;
        if let Some(mask) = top.object(&format!("/{id}/mask")) {
            let mask = data_field(mask, "mask")?;
            if mask.heights.dim() != channel.heights.dim() {
                return Err(Error::input(format!(
                    "the mask of GWY channel '{name}' is {:?}, the channel {:?}: corrupt file",
                    mask.heights.dim(),
                    channel.heights.dim()
                )));
            }
            channel.heights.zip_mut_with(&mask.heights, |h, &m| {
                if m > 0.5 {
                    *h = f64::NAN
                }
            });
        }
        if let Some(m) = top.object(&format!("/{id}/meta")) {
            for (key, item) in &m.items {
                if let Item::Text(v) = item {
                    meta.insert(format!("{name}: {key}"), Value::String(v.clone()));
                }
            }
        }
        channels.push(channel);
    }
    if channels.is_empty() {
        return Err(Error::input("the GWY file holds no image channel (/N/data)"));
    }
    Ok(Measured { format: "gwy", channels, metadata: meta })
}

/// N of a container key "/N/`what`".
fn channel_id(key: &str, what: &str) -> Option<u64> {
    let rest = key.strip_prefix('/')?.strip_suffix(what)?.strip_suffix('/')?;
    rest.parse().ok()
}

/// A `GwyDataField` as a channel: lengths in metres where its lateral unit is a length, heights
/// in metres where its value unit is one too, else as stored.
fn data_field(field: &Object, name: &str) -> Result<Channel> {
    let need = |k: &str| {
        field.int(k).ok_or_else(|| Error::input(format!("GWY channel '{name}' lacks its {k}")))
    };
    let (nx, ny) = dims(need("xres")?, need("yres")?)?;
    let real = |k: &str| {
        let v = field.double(k);
        v.ok_or_else(|| Error::input(format!("GWY channel '{name}' lacks its {k}")))
    };
    let (xreal, yreal) = (real("xreal")?, real("yreal")?);
    let data = match field.get("data") {
        Some(Item::Doubles(d)) => *d,
        _ => return Err(Error::input(format!("GWY channel '{name}' lacks its data"))),
    };
    if data.len() != nx * ny * 8 {
        return Err(Error::input(format!(
            "GWY channel '{name}' holds {} values for its {nx}x{ny} grid: corrupt file",
            data.len() / 8
        )));
    }
    let values = data
        .chunks_exact(8)
        .map(|b| f64::from_le_bytes(b.try_into().unwrap_or_default()))
        .collect();
    let (xy, z) = (field.unit("si_unit_xy"), field.unit("si_unit_z"));
    let lateral = metres_per(&xy).is_some();
    let unit = match (lateral, metres_per(&z).is_some()) {
        (true, true) => "m".to_string(),
        (_, false) if !z.is_empty() => z,
        _ => "unknown".to_string(),
    };
    Ok(Channel {
        name: name.to_string(),
        heights: grid(values, ny, nx)?,
        dx: positive(xreal, "GWY xreal")? / nx as f64,
        dy: positive(yreal, "GWY yreal")? / ny as f64,
        unit,
    })
}
