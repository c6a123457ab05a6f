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

use super::bytes::{dims, Bytes, Number};
use super::limits;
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

/// Metadata entries kept at most (real files hold a few hundred): a file of millions of tiny
/// strings must not become millions of entries.
const MAX_META: usize = 10_000;

/// A component's value, borrowed from the file. An object is kept as its type name and its
/// serialised body, read only where it is looked into; arrays other than doubles are passed
/// over.
#[derive(Clone, Copy)]
enum Item<'a> {
    Int(i64),
    Double(f64),
    /// A NUL-terminated string, without its NUL.
    Text(&'a [u8]),
    /// An object's type name and body.
    Object(&'a [u8], &'a [u8]),
    /// Little-endian doubles, 8 bytes each.
    Doubles(&'a [u8]),
    Other,
}

/// `count` items of `size` bytes each, the count a u32 before them, as one slice.
fn array<'a>(b: &mut Bytes<'a>, size: usize) -> Result<&'a [u8]> {
    let count = b.u32()? as usize;
    b.take(count.checked_mul(size).ok_or_else(|| Error::input("GWY array overflows"))?)
}

/// An object: its type name and body.
fn object<'a>(b: &mut Bytes<'a>) -> Result<(&'a [u8], &'a [u8])> {
    let kind = b.cstr()?;
    let size = b.u32()? as usize;
    Ok((kind, b.take(size)?))
}

/// A component's type letter and value.
fn item<'a>(b: &mut Bytes<'a>) -> Result<Item<'a>> {
    let kind = b.take(1)?[0];
    Ok(match kind {
        b'b' | b'c' => Item::Int(i64::from(b.take(1)?[0])),
        b'i' => Item::Int(i64::from(b.i32()?)),
        b'q' => Item::Int(b.i64()?),
        b'd' => Item::Double(b.f64()?),
        b's' => Item::Text(b.cstr()?),
        b'o' => {
            let (kind, body) = object(b)?;
            Item::Object(kind, body)
        }
        b'B' | b'C' => array(b, 1).map(|_| Item::Other)?,
        b'I' => array(b, 4).map(|_| Item::Other)?,
        b'Q' => array(b, 8).map(|_| Item::Other)?,
        b'D' => Item::Doubles(array(b, 8)?),
        b'S' => {
            for _ in 0..b.u32()? {
                b.cstr()?;
            }
            Item::Other
        }
        b'O' => {
            for _ in 0..b.u32()? {
                object(b)?;
            }
            Item::Other
        }
        other => {
            return Err(Error::input(format!(
                "GWY component of unknown type '{}' at offset {}: corrupt file",
                other.escape_ascii(),
                b.pos - 1
            )))
        }
    })
}

/// Every component of an object's body, in file order, to `each` (name, value); nothing is
/// stored here, so a body of millions of components costs no memory of its own.
fn components<'a>(
    body: &'a [u8],
    mut each: impl FnMut(&'a [u8], Item<'a>) -> Result<()>,
) -> Result<()> {
    let mut b = Bytes::new(body);
    while b.pos < body.len() {
        let name = b.cstr()?;
        let item = item(&mut b)?;
        each(name, item)?;
    }
    Ok(())
}

/// The first component named `name` of each of `names`, in that order (None where absent).
fn lookup<'a, const N: usize>(body: &'a [u8], names: [&str; N]) -> Result<[Option<Item<'a>>; N]> {
    let mut found = [None; N];
    components(body, |name, item| {
        if let Some(k) = names.iter().position(|n| n.as_bytes() == name) {
            found[k].get_or_insert(item);
        }
        Ok(())
    })?;
    Ok(found)
}

/// Text lossily, trimmed.
fn text(b: &[u8]) -> String {
    String::from_utf8_lossy(b).trim().to_string()
}

/// The parts of a channel N that the container holds: `/N/data`, `/N/data/title`, `/N/mask`
/// and `/N/meta`, each the first of its name.
#[derive(Default)]
struct Parts<'a> {
    data: Option<&'a [u8]>,
    title: Option<&'a [u8]>,
    mask: Option<&'a [u8]>,
    meta: Option<&'a [u8]>,
}

/// The container's channel parts by N, in the order of N. Only the components of those names
/// are kept (as slices of the file), and titles, masks and metadata only of the channels whose
/// data come first, so that what is kept is a small part of what the file holds; every other
/// component is passed over.
fn channel_parts(top: &[u8]) -> Result<std::collections::BTreeMap<u64, Parts<'_>>> {
    let field = |item| match item {
        Item::Object(kind, body) if kind == b"GwyDataField" => Some(body),
        _ => None,
    };
    let mut parts = std::collections::BTreeMap::<u64, Parts>::new();
    components(top, |name, item| {
        if let (Some(id), Some(body)) =
            (std::str::from_utf8(name).ok().and_then(|k| channel_id(k, "data")), field(item))
        {
            parts.entry(id).or_default().data.get_or_insert(body);
        }
        Ok(())
    })?;
    components(top, |name, item| {
        let Some(key) = std::str::from_utf8(name).ok() else { return Ok(()) };
        let id = |what| channel_id(key, what);
        let (slot, value) = match (item, field(item)) {
            (_, Some(body)) if id("mask").is_some() => {
                (id("mask").and_then(|n| parts.get_mut(&n)).map(|p| &mut p.mask), body)
            }
            (Item::Text(t), _) => {
                (id("data/title").and_then(|n| parts.get_mut(&n)).map(|p| &mut p.title), t)
            }
            (Item::Object(_, body), _) => {
                (id("meta").and_then(|n| parts.get_mut(&n)).map(|p| &mut p.meta), body)
            }
            _ => (None, &[][..]),
        };
        if let Some(slot) = slot {
            slot.get_or_insert(value);
        }
        Ok(())
    })?;
    Ok(parts)
}

/// Every `/N/data` channel in the order of N, undefined where `/N/mask` marks it, with the
/// channel's metadata (`/N/meta`) and titles in the sidecar's metadata.
pub fn gwy(bytes: &[u8]) -> Result<Measured> {
    if bytes.starts_with(b"GWYO") {
        return Err(Error::input(
            "a Gwyddion 1 file (GWYO): not read; open it in Gwyddion 2 and save it again",
        ));
    }
    let (kind, top) = object(&mut Bytes::new(bytes).at(4))?;
    if kind != b"GwyContainer" {
        return Err(Error::input(format!("a GWY file of a {}, not a GwyContainer", text(kind))));
    }
    let mut channels = Vec::new();
    let mut meta = Map::new();
    let (mut held, mut dropped) = (0.0, 0usize);
    for (id, parts) in channel_parts(top)? {
        let name = parts.title.map(text).unwrap_or_else(|| format!("Channel {id}"));
        let Some(data) = parts.data else { continue };
        let mut channel = data_field(data, &name, &mut held)?;
        if let Some(mask) = parts.mask {
            let mask = data_field(mask, "mask", &mut held)?;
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
        if let Some(m) = parts.meta {
            components(m, |key, item| {
                if let Item::Text(v) = item {
                    if meta.len() < MAX_META {
                        meta.insert(format!("{name}: {}", text(key)), Value::String(text(v)));
                    } else {
                        dropped += 1;
                    }
                }
                Ok(())
            })?;
        }
        channels.push(channel);
    }
    if channels.is_empty() {
        return Err(Error::input("the GWY file holds no image channel (/N/data)"));
    }
    if dropped > 0 {
        meta.insert("metadata_entries_not_kept".into(), Value::from(dropped));
    }
    Ok(Measured { format: "gwy", channels, metadata: meta })
}

/// N of a container key "/N/`what`".
fn channel_id(key: &str, what: &str) -> Option<u64> {
    let rest = key.strip_prefix('/')?.strip_suffix(what)?.strip_suffix('/')?;
    rest.parse().ok()
}

/// The unit string of a `GwySIUnit` object's body ("" where it has none).
fn unit(item: Option<Item>) -> Result<String> {
    let Some(Item::Object(_, body)) = item else { return Ok(String::new()) };
    Ok(match lookup(body, ["unitstr"])? {
        [Some(Item::Text(t))] => text(t),
        _ => String::new(),
    })
}

/// A `GwyDataField` as a channel: lengths in metres where its lateral unit is a length, heights
/// in metres where its value unit is one too, else as stored. `held` counts the bytes of the
/// channels made so far, checked with this one's against the memory there is.
fn data_field(body: &[u8], name: &str, held: &mut f64) -> Result<Channel> {
    let [xres, yres, xreal, yreal, xy, z, data] =
        lookup(body, ["xres", "yres", "xreal", "yreal", "si_unit_xy", "si_unit_z", "data"])?;
    let lacks = |k: &str| Error::input(format!("GWY channel '{name}' lacks its {k}"));
    let int = |v: Option<Item>, k: &str| match v {
        Some(Item::Int(v)) => Ok(v),
        _ => Err(lacks(k)),
    };
    let double = |v: Option<Item>, k: &str| match v {
        Some(Item::Double(v)) => Ok(v),
        _ => Err(lacks(k)),
    };
    let (nx, ny) = dims(int(xres, "xres")?, int(yres, "yres")?)?;
    let (xreal, yreal) = (double(xreal, "xreal")?, double(yreal, "yreal")?);
    let Some(Item::Doubles(data)) = data else { return Err(lacks("data")) };
    if data.len() != nx * ny * 8 {
        return Err(Error::input(format!(
            "GWY channel '{name}' holds {} values for its {nx}x{ny} grid: corrupt file",
            data.len() / 8
        )));
    }
    *held += limits::grid_bytes(nx, ny, 8);
    limits::require(*held, &format!("the GWY channels up to '{name}' ({nx}x{ny})"))?;
    let values = Bytes::new(data).numbers(nx * ny, Number::F64)?;
    let (xy, z) = (unit(xy)?, unit(z)?);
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
