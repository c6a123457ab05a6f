//! Keyence ZON, the measurement file of the VR-series 3D macroscopes.
//!
//! An 8-byte header ("KPK0" or "KPK1", then the size of a BMP thumbnail as u32), the thumbnail,
//! and a zip archive whose members, named by UUIDs, are XML descriptions and binary layers; in a
//! KPK1 file every member is a zstd frame. A layer is a 16-byte header (points per row, rows,
//! bytes per point, bytes per row: u32 little-endian) and its rows, the top row first: int32
//! height counts (4 bytes a point), a byte of flags per point (1) or an RGB colour image (3).
//! A Keyence ZAG file, which holds several ZON measurements, has the same header; it is refused.

use super::bytes::{dims, Bytes, Number};
use super::limits;
use super::{grid, positive, Channel, Format, Measured};
use gfmd::error::{Error, Result};
use serde_json::{Map, Value};
use std::io::{Cursor, Read};

pub(super) const FORMAT: Format = Format {
    name: "zon",
    description: "Keyence ZON, VR series (height and colour channels: `--list`, `--channel`)",
    extensions: &["zon"],
    detect: |b, _| b.starts_with(b"KPK0") || b.starts_with(b"KPK1"),
    read: |b, _| zon(b),
};

/// The members that hold the height layer and its flags carry these names in every ZON file;
/// where one is missing, the first layer of 4 (or 1) bytes a point takes its place.
const HEIGHT_MEMBER: &str = "4cdb0c75-5706-48cc-a9a1-adf395d609ae";
const FLAGS_MEMBER: &str = "9e7ca6dd-0e6a-4d7b-8986-f0a7b773c916";

/// Flag bits of a point without a height: 1, out of the measuring range; 2, left out of the
/// measurement. The higher bits (0x40, 0x80) mark points that keep a plausible height.
const OUT_OF_RANGE: u8 = 0x01;
const NOT_MEASURED: u8 = 0x02;

/// Bytes of one XML member read at most (the largest in a real file is 20 kB).
const MAX_XML: u64 = 1 << 20;

/// Bytes of all XML members kept at most (a real file has about 100 kB of them): a file of many
/// small members that each inflate to [`MAX_XML`] must not keep them all.
const MAX_XML_TOTAL: usize = 16 << 20;

/// How far past the thumbnail the archive may start (8 bytes in the files seen).
const MAX_GAP: usize = 1024;

/// The XML descriptions whose values go to the metadata (the others hold display settings,
/// palettes and device dumps).
const DESCRIBED: &[&str] = &[
    "Calibration",
    "DeviceIndivisuals",
    "ScanInformations",
    "ScanConditions",
    "UserCalibrationConditions",
    "Version",
    "DisplayUnit",
];

/// One binary layer: its grid, bytes per point and the points, rows without their padding.
struct Layer {
    nx: usize,
    ny: usize,
    size: usize,
    points: Vec<u8>,
}

/// What the archive holds, member by member.
#[derive(Default)]
struct Contents {
    layers: Vec<(String, Layer)>,
    xml: Vec<(String, String)>,
    /// Members that are themselves KPK files: the measurements of a ZAG container.
    measurements: usize,
}

/// The height layer in metres (undefined where its flags say so) and the colour image, with the
/// calibration, instrument and scan descriptions as metadata.
pub fn zon(bytes: &[u8]) -> Result<Measured> {
    let start = archive_start(bytes)?;
    let mut zip = zip::ZipArchive::new(Cursor::new(&bytes[start..])).map_err(|e| {
        Error::input(format!("the zip archive of the ZON file is damaged or truncated: {e}"))
    })?;
    let mut contents = contents(&mut zip, bytes.len())?;
    // Each layer leaves the list as it is converted, so that its bytes go as soon as it is.
    let mut pick = |name: &str, size: usize| {
        let layers = &mut contents.layers;
        let by_name = layers.iter().position(|(n, l)| n == name && l.size == size);
        by_name
            .or_else(|| layers.iter().position(|(_, l)| l.size == size))
            .map(|i| layers.remove(i).1)
    };
    let flags = pick(FLAGS_MEMBER, 1);
    let Some(counts) = pick(HEIGHT_MEMBER, 4) else {
        return Err(Error::input(if contents.measurements > 0 {
            format!(
                "a Keyence ZAG container (a thumbnail and a zip of {} ZON measurements): not \
                 read; export the measurement as a ZON file from the Keyence software",
                contents.measurements
            )
        } else {
            "a Keyence file (KPK header) without a height layer: not read".to_string()
        }));
    };
    let values = describe(&contents.xml);
    let pixel = calibration(&values, "XYCalibration/MeterPerPixel", "pixel size")?;
    let step = calibration(&values, "ZCalibration/MeterPerUnit", "height step")?;
    let (nx, ny) = (counts.nx, counts.ny);
    let mut heights = Bytes::new(&counts.points).numbers(nx * ny, Number::I32)?;
    heights.iter_mut().for_each(|h| *h *= step);
    drop(counts);
    let mut meta = values;
    if let Some(flags) = flags {
        if (flags.nx, flags.ny) != (nx, ny) {
            return Err(Error::input(format!(
                "the ZON flags layer is {}x{}, its height layer {nx}x{ny}: corrupt file",
                flags.nx, flags.ny
            )));
        }
        let (mut out_of_range, mut not_measured, mut flagged) = (0usize, 0usize, 0usize);
        for (h, &f) in heights.iter_mut().zip(&flags.points) {
            if f & OUT_OF_RANGE != 0 {
                out_of_range += 1;
            } else if f & NOT_MEASURED != 0 {
                not_measured += 1;
            } else {
                flagged += usize::from(f != 0);
                continue;
            }
            *h = f64::NAN;
        }
        meta.insert("points_out_of_range".into(), Value::from(out_of_range));
        meta.insert("points_not_measured".into(), Value::from(not_measured));
        meta.insert("points_flagged_with_height".into(), Value::from(flagged));
    }
    let mut channels = vec![Channel {
        name: "Height".into(),
        heights: grid(heights, ny, nx)?,
        dx: pixel,
        dy: pixel,
        unit: "m".into(),
    }];
    channels.extend(colour_channels(&contents.layers, pixel)?);
    Ok(Measured { format: "zon", channels, metadata: meta })
}

/// A calibration value of the `Calibration` description, in metres.
fn calibration(values: &Map<String, Value>, key: &str, what: &str) -> Result<f64> {
    let key = format!("Calibration/{key}");
    let v = values.get(&key).and_then(|v| v.as_str()).and_then(|v| v.trim().parse().ok());
    let v = v.ok_or_else(|| Error::input(format!("the ZON file lacks its {what} ({key})")))?;
    positive(v, &format!("the ZON {what}"))
}

/// Where the zip archive starts: after the header and the thumbnail whose size it gives, at the
/// first local-file signature within [`MAX_GAP`] bytes.
fn archive_start(bytes: &[u8]) -> Result<usize> {
    let size = Bytes::new(bytes)
        .at(4)
        .u32()
        .map_err(|_| Error::input("truncated: the Keyence header has fewer than 8 bytes"))?
        as usize;
    let from = 8usize.saturating_add(size);
    let window = bytes.get(from..).map(|rest| &rest[..rest.len().min(MAX_GAP + 4)]);
    window
        .and_then(|w| w.windows(4).position(|s| s == b"PK\x03\x04"))
        .map(|at| from + at)
        .ok_or_else(|| {
            Error::input(format!(
                "no zip archive after the {size}-byte thumbnail of the Keyence header: truncated \
                 or not a ZON file"
            ))
        })
}

/// Every member of the archive: XML text, layers, and how many are KPK files themselves.
fn contents(zip: &mut zip::ZipArchive<Cursor<&[u8]>>, input: usize) -> Result<Contents> {
    let mut out = Contents::default();
    let (mut held, mut xml_bytes) = (0.0, 0usize);
    for i in 0..zip.len() {
        let entry = zip.by_index(i).map_err(|e| Error::input(format!("ZON archive: {e}")))?;
        let name = entry.name().to_string();
        let fail = |e: std::io::Error| Error::input(format!("ZON member {name}: {e}"));
        let mut content = unwrap_zstd(entry, input)
            .map_err(|e| Error::input(format!("ZON member {name}: {e}")))?;
        let mut head = Vec::with_capacity(16);
        (&mut content).take(16).read_to_end(&mut head).map_err(fail)?;
        let text = head.strip_prefix(b"\xef\xbb\xbf".as_slice()).unwrap_or(&head);
        if text.first() == Some(&b'<') {
            let mut xml = head.clone();
            content.take(MAX_XML).read_to_end(&mut xml).map_err(fail)?;
            xml_bytes += xml.len();
            if xml_bytes > MAX_XML_TOTAL {
                return Err(Error::input(format!(
                    "the ZON file's XML descriptions inflate beyond {MAX_XML_TOTAL} bytes: corrupt file"
                )));
            }
            out.xml.push((name, String::from_utf8_lossy(&xml).into_owned()));
        } else if head.starts_with(b"KPK") {
            out.measurements += 1;
        } else if let Some((nx, ny, size, stride)) = layer_header(&head)? {
            let need = stride.checked_mul(ny).ok_or_else(|| Error::input("ZON layer overflows"))?;
            // What the layers declared so far will take, raw and as float64 channels, is
            // checked before this one is inflated: a frame of a few bytes may declare gigabytes.
            held += need as f64 + limits::grid_bytes(nx, ny, 8 * [0, 0, 0, 3, 1][size]);
            limits::require(held, &format!("the ZON layers up to {name} ({nx}x{ny})"))?;
            // Only what arrives is stored (a header's claim reserves nothing), and no byte
            // beyond what the layer's grid needs.
            let what = format!("ZON layer {name} ({nx}x{ny}, {size} bytes a point)");
            let raw = limits::read_at_most(content, need as u64, &what)?;
            if raw.len() < need {
                return Err(Error::input(format!(
                    "truncated: ZON layer {name} ({nx}x{ny}, {size} bytes a point) has {} of its \
                     {need} bytes",
                    raw.len()
                )));
            }
            let row = nx * size;
            let points = if stride == row {
                raw
            } else {
                raw.chunks_exact(stride).flat_map(|r| &r[..row]).copied().collect()
            };
            // A file may keep the same colour image twice: it is kept once.
            let twice =
                size == 3 && out.layers.iter().any(|(_, l)| l.size == 3 && l.points == points);
            if !twice {
                out.layers.push((name, Layer { nx, ny, size, points }));
            }
        }
    }
    Ok(out)
}

/// A layer's grid, bytes per point and bytes per row, where `head` is a layer's header; None
/// where the member is something else, an error where a layer's header contradicts itself.
fn layer_header(head: &[u8]) -> Result<Option<(usize, usize, usize, usize)>> {
    let mut b = Bytes::new(head);
    let (Ok(nx), Ok(ny), Ok(size), Ok(stride)) = (b.u32(), b.u32(), b.u32(), b.u32()) else {
        return Ok(None);
    };
    let (size, stride) = (size as usize, stride as usize);
    if ![1, 3, 4].contains(&size) {
        return Ok(None);
    }
    let (nx, ny) = dims(nx, ny)?;
    if stride < nx * size || stride % if size == 4 { 4 } else { 1 } != 0 {
        return Err(Error::input(format!(
            "ZON layer of {nx} points a row of {size} bytes with {stride} bytes a row: corrupt file"
        )));
    }
    Ok(Some((nx, ny, size, stride)))
}

/// A member's content, through a zstd decoder where it is a zstd frame.
fn unwrap_zstd<'a>(mut entry: impl Read + 'a, input: usize) -> Result<Box<dyn Read + 'a>> {
    let mut head = Vec::with_capacity(18);
    (&mut entry).take(18).read_to_end(&mut head).map_err(|e| Error::input(e.to_string()))?;
    let Some(window) = zstd_window(&head) else {
        return Ok(Box::new(Cursor::new(head).chain(entry)));
    };
    // The decoder reserves the window a frame asks for before it decodes a byte. A window
    // beyond 8 MiB (what RFC 8878 asks every decoder to support) and 4 times the whole file
    // holds no layer of it: refused before anything is reserved.
    let most = (8u64 << 20).max(4 * input as u64);
    if window > most {
        return Err(Error::input(format!(
            "a zstd frame asks for a {window}-byte window, more than the {most} taken: corrupt file"
        )));
    }
    let decoder = ruzstd::decoding::StreamingDecoder::new(Cursor::new(head).chain(entry))
        .map_err(|e| Error::input(format!("not a readable zstd frame: {e}")))?;
    Ok(Box::new(decoder))
}

/// The window size a zstd frame header asks for (RFC 8878, section 3.1.1.1), None where `head`
/// does not start a zstd frame.
fn zstd_window(head: &[u8]) -> Option<u64> {
    let rest = head.strip_prefix(b"\x28\xb5\x2f\xfd".as_slice())?;
    let descriptor = *rest.first()?;
    let single_segment = descriptor & 0x20 != 0;
    if !single_segment {
        let w = *rest.get(1)?;
        let base = 1u64 << (10 + (w >> 3));
        return Some(base + base / 8 * u64::from(w & 7));
    }
    // A single-segment frame's window is its content size, after the dictionary id.
    let dict = [0, 1, 2, 4][usize::from(descriptor & 3)];
    let field = [1, 2, 4, 8][usize::from(descriptor >> 6)];
    let mut b = Bytes::new(rest).at(1 + dict);
    let size = match field {
        1 => u64::from(b.take(1).ok()?[0]),
        2 => u64::from(b.u16().ok()?) + 256,
        4 => u64::from(b.u32().ok()?),
        _ => b.u64().ok()?,
    };
    Some(size)
}

/// The colour images as channels, one a colour, 0–255 as stored.
fn colour_channels(layers: &[(String, Layer)], pixel: f64) -> Result<Vec<Channel>> {
    let mut out = Vec::new();
    for (k, (_, image)) in layers.iter().filter(|(_, l)| l.size == 3).enumerate() {
        for (c, colour) in ["Red", "Green", "Blue"].into_iter().enumerate() {
            let v = image.points.iter().skip(c).step_by(3).map(|&p| f64::from(p)).collect();
            out.push(Channel {
                name: if k == 0 { colour.to_string() } else { format!("{colour} {}", k + 1) },
                heights: grid(v, image.ny, image.nx)?,
                dx: pixel,
                dy: pixel,
                unit: "counts".into(),
            });
        }
    }
    Ok(out)
}

/// The values of the described XML members, keyed by element path from the root
/// ("Calibration/XYCalibration/MeterPerPixel"); a member that is not well-formed is passed over.
fn describe(xml: &[(String, String)]) -> Map<String, Value> {
    use quick_xml::events::Event;
    let mut out = Map::new();
    for (_, text) in xml {
        let mut reader = quick_xml::Reader::from_str(text.trim_start_matches('\u{feff}'));
        let mut path: Vec<String> = Vec::new();
        let mut found = Map::new();
        loop {
            match reader.read_event() {
                Ok(Event::Start(e)) => {
                    let name = String::from_utf8_lossy(e.local_name().as_ref()).into_owned();
                    if path.is_empty() && !DESCRIBED.contains(&name.as_str()) {
                        break;
                    }
                    path.push(name);
                }
                Ok(Event::End(_)) => {
                    path.pop();
                }
                Ok(Event::Text(t)) => {
                    let value = t.unescape().map(|s| s.trim().to_string()).unwrap_or_default();
                    if !value.is_empty() && path.len() > 1 {
                        found.insert(path.join("/"), Value::String(value));
                    }
                }
                Ok(Event::Eof) => {
                    out.append(&mut found);
                    break;
                }
                Err(_) => break,
                _ => {}
            }
        }
    }
    out
}
