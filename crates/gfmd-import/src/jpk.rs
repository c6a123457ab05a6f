//! JPK Instruments image scans (.jpk): a TIFF whose private tags (32768 and up) describe the
//! scan. The first directory holds the scan's tags (program, dates, the grid, the feedback) and
//! a thumbnail; every further directory of 16- or 32-bit grey points is one channel.
//!
//! The grid's `GridULength` and `GridVLength` (tags 0x8042, 0x8043, metres) are the image's
//! physical size along x and y. A channel directory names its channel (`ChannelFancyName`
//! 0x8052, else `Channel` 0x8050; " (retrace)" appended where `ChannelRetrace` 0x8051 is set)
//! and lists `NrOfSlots` (0x8080) calibration slots, slot i its tags from 0x8090 + 0x30 i on:
//! name (+0), encoder unit (+0x12), scaling type (+0x13), multiplier (+0x14), offset (+0x15).
//! A slot's multiplier and offset take the stored points to its unit directly: the slots
//! chain raw → volts → nominal → calibrated, but each one's numbers span the whole chain (in
//! the example file 2.3e-8 V and -1.5e-15 m a count, not metres a volt). So the values are
//! point × multiplier + offset of the `DefaultSlot` (0x8081), for a height the calibrated
//! height in metres, as JPK's loader in Gwyddion (jpkscan) reads them. The first stored row is
//! the bottom of the image unless `GridReflect` (0x8045) is set.

use super::bytes::dims;
use super::limits;
use super::tiff::{is_tiff, Tiff};
use super::{grid, metres_per, positive, Channel, Format, Measured};
use gfmd::error::{Error, Result};
use serde_json::{Map, Value};

pub(super) const FORMAT: Format = Format {
    name: "jpk",
    description:
        "JPK Instruments image scan, a TIFF with JPK's tags (channels: `--list`, `--channel`)",
    extensions: &["jpk"],
    detect: |b, _| is_jpk(b),
    read: |b, _| jpk(b),
};

const FILE_FORMAT_VERSION: u16 = 0x8000;
const GRID_U_LENGTH: u16 = 0x8042;
const GRID_V_LENGTH: u16 = 0x8043;
const GRID_REFLECT: u16 = 0x8045;
const CHANNEL: u16 = 0x8050;
const CHANNEL_RETRACE: u16 = 0x8051;
const CHANNEL_FANCY_NAME: u16 = 0x8052;
const NR_OF_SLOTS: u16 = 0x8080;
const DEFAULT_SLOT: u16 = 0x8081;
const SLOT_FIRST: u16 = 0x8090;
const SLOT_STRIDE: u16 = 0x30;

/// The scan's tags of the first directory that go to the metadata, with their names.
const SCAN_TAGS: &[(u16, &str)] = &[
    (0x8000, "file_format_version"),
    (0x8001, "program_version"),
    (0x8003, "start_date"),
    (0x8004, "name"),
    (0x8005, "comment"),
    (0x8006, "end_date"),
    (0x8007, "sample"),
    (0x8008, "unique_id"),
    (0x8009, "account_name"),
    (0x8010, "cantilever_comment"),
    (0x8011, "cantilever_spring_constant"),
    (0x8014, "cantilever_radius"),
    (0x8030, "feedback_mode"),
    (0x8031, "feedback_p_gain"),
    (0x8032, "feedback_i_gain"),
    (0x8033, "feedback_setpoint"),
    (0x8040, "grid_x0_m"),
    (0x8041, "grid_y0_m"),
    (0x8042, "grid_u_length_m"),
    (0x8043, "grid_v_length_m"),
    (0x8044, "grid_theta_rad"),
    (0x8045, "grid_reflect"),
    (0x8046, "scan_width"),
    (0x8047, "scan_length"),
    (0x8049, "scan_rate_hz"),
    (0x804A, "scan_duty_cycle"),
    (0x804B, "motion"),
];

/// Whether `b` is a TIFF whose first directory has JPK's file format version and grid.
fn is_jpk(b: &[u8]) -> bool {
    is_tiff(b)
        && Tiff::parse(b).is_ok_and(|t| {
            t.entry(0, FILE_FORMAT_VERSION).is_some() && t.entry(0, GRID_U_LENGTH).is_some()
        })
}

/// One calibration slot of a channel.
struct Slot {
    name: String,
    unit: String,
    scaling: String,
    multiplier: Option<f64>,
    offset: Option<f64>,
}

fn slot(t: &Tiff, ifd: usize, i: usize) -> Option<Slot> {
    let tag = |k: u16| u16::try_from(SLOT_FIRST as usize + SLOT_STRIDE as usize * i + k as usize);
    let text = |k: u16| tag(k).ok().and_then(|g| t.ascii(ifd, g)).unwrap_or_default();
    let number = |k: u16| tag(k).ok().and_then(|g| t.float(ifd, g));
    Some(Slot {
        name: tag(0).ok().and_then(|g| t.ascii(ifd, g))?,
        unit: text(0x12),
        scaling: text(0x13),
        multiplier: number(0x14),
        offset: number(0x15),
    })
}

/// JPK image scan: every channel directory, values by its default slot (see the module's
/// description), lengths in metres.
pub fn jpk(bytes: &[u8]) -> Result<Measured> {
    let t = Tiff::parse(bytes)?;
    let length = |tag: u16, what: &str| {
        let v = t.float(0, tag).ok_or_else(|| {
            Error::input(format!("JPK scan without its grid {what} (tag {tag:#x})"))
        })?;
        positive(v, &format!("JPK grid {what}"))
    };
    let (size_x, size_y) = (length(GRID_U_LENGTH, "u length")?, length(GRID_V_LENGTH, "v length")?);
    let mut meta = Map::new();
    for &(tag, key) in SCAN_TAGS {
        let v = match t.entry(0, tag).map(|e| e.kind) {
            Some(2) => t.ascii(0, tag).map(Value::from),
            Some(11 | 12) => t.float(0, tag).map(Value::from),
            Some(_) => t.int(0, tag).map(Value::from),
            None => None,
        };
        if let Some(v) = v {
            meta.insert(key.to_string(), v);
        }
    }
    let mut channels = Vec::new();
    // Every point is at least 2 bytes of the file; more points than that means directories
    // share their data, which a corrupt file must not turn into an allocation without bound.
    let mut points = 0usize;
    for ifd in 1..t.ifds.len() {
        let Some(name) = t.ascii(ifd, CHANNEL_FANCY_NAME).or_else(|| t.ascii(ifd, CHANNEL)) else {
            continue;
        };
        let bits = t.uint(ifd, 258).unwrap_or(1);
        if bits != 16 && bits != 32 {
            continue;
        }
        let retrace = t.int(ifd, CHANNEL_RETRACE).unwrap_or(0) != 0;
        let name = if retrace { format!("{name} (retrace)") } else { name };
        let (nx, ny) = dims(t.uint(ifd, 256).unwrap_or(0), t.uint(ifd, 257).unwrap_or(0))?;
        points = points.saturating_add(nx * ny);
        if points > bytes.len() / 2 {
            return Err(Error::input(format!(
                "JPK channel '{name}': the channels' {points} points do not fit in the file's \
                 {} bytes: corrupt file",
                bytes.len()
            )));
        }
        // The channels so far and this one's points before they are scaled, as float64.
        limits::require(
            points as f64 * 8.0 + limits::grid_bytes(nx, ny, 8),
            &format!("the JPK channels up to '{name}' ({nx}x{ny})"),
        )?;
        let (scale, offset, unit, slot_name) = calibration(&t, ifd, &name)?;
        let raw = points_of(&t, ifd, nx, ny, bits as usize, &name)?;
        let reflect = t.int(ifd, GRID_REFLECT).or_else(|| t.int(0, GRID_REFLECT)).unwrap_or(0);
        let mut values = Vec::with_capacity(nx * ny);
        for r in 0..ny {
            let row = if reflect != 0 { r } else { ny - 1 - r };
            values.extend(raw[row * nx..(row + 1) * nx].iter().map(|v| v * scale + offset));
        }
        meta.insert(format!("{name}: default_slot"), slot_name.into());
        meta.insert(format!("{name}: multiplier"), scale.into());
        meta.insert(format!("{name}: offset"), offset.into());
        channels.push(Channel {
            name,
            heights: grid(values, ny, nx)?,
            dx: size_x / nx as f64,
            dy: size_y / ny as f64,
            unit,
        });
    }
    if channels.is_empty() {
        return Err(Error::input("a JPK scan without channels (no 16- or 32-bit image)"));
    }
    Ok(Measured { format: "jpk", channels, metadata: meta })
}

/// The default slot's multiplier and offset (to metres where its unit is a length), the unit
/// ("m", the slot's other unit, or "unknown" for raw counts) and the slot's name.
fn calibration(t: &Tiff, ifd: usize, name: &str) -> Result<(f64, f64, String, String)> {
    let want = t
        .ascii(ifd, DEFAULT_SLOT)
        .ok_or_else(|| Error::input(format!("JPK channel '{name}' without its default slot")))?;
    let n = t.int(ifd, NR_OF_SLOTS).unwrap_or(0).clamp(0, 64) as usize;
    let s = (0..n).filter_map(|i| slot(t, ifd, i)).find(|s| s.name == want).ok_or_else(|| {
        Error::input(format!(
            "JPK channel '{name}': its default slot '{want}' is not among its {n}"
        ))
    })?;
    let (multiplier, offset) = match s.scaling.as_str() {
        "LinearScaling" => (
            s.multiplier.ok_or_else(|| {
                Error::input(format!("JPK channel '{name}': slot '{want}' without its multiplier"))
            })?,
            s.offset.unwrap_or(0.0),
        ),
        "NullScaling" => (1.0, 0.0),
        other => {
            return Err(Error::input(format!(
                "JPK channel '{name}': slot '{want}' has scaling '{other}', only linear scaling \
                 is read"
            )))
        }
    };
    if !multiplier.is_finite() || !offset.is_finite() {
        return Err(Error::input(format!(
            "JPK channel '{name}': slot '{want}' scales by {multiplier} + {offset}: not usable"
        )));
    }
    Ok(match metres_per(&s.unit) {
        Some(m) => (multiplier * m, offset * m, "m".into(), want),
        None if s.unit.is_empty() => (multiplier, offset, "unknown".into(), want),
        None => (multiplier, offset, s.unit, want),
    })
}

/// The stored points of directory `ifd`, rows in file order, from its uncompressed strips.
fn points_of(
    t: &Tiff,
    ifd: usize,
    nx: usize,
    ny: usize,
    bits: usize,
    name: &str,
) -> Result<Vec<f64>> {
    let bad = |what: &str| Error::input(format!("JPK channel '{name}': {what}"));
    if t.uint(ifd, 259).unwrap_or(1) != 1 {
        return Err(bad("compressed points are not read"));
    }
    if t.uint(ifd, 277).unwrap_or(1) != 1 {
        return Err(bad("more than one sample per point"));
    }
    let format = t.uint(ifd, 339).unwrap_or(1);
    if !matches!((format, bits), (1 | 2, _) | (3, 32)) {
        return Err(bad(&format!("sample format {format} of {bits} bits is not read")));
    }
    let offsets = t.uints(ifd, 273).ok_or_else(|| bad("no strip offsets"))?;
    let counts = t.uints(ifd, 279);
    let rows_per_strip = (t.uint(ifd, 278).unwrap_or(ny as u64) as usize).clamp(1, ny);
    let (size, row_bytes) = (bits / 8, nx * bits / 8);
    let data = t.file();
    let mut out = Vec::with_capacity(nx * ny);
    for r in 0..ny {
        let strip = r / rows_per_strip;
        let start = *offsets.get(strip).ok_or_else(|| bad(&format!("no strip for row {r}")))?;
        let within = (r % rows_per_strip) * row_bytes;
        let end_of_strip = match counts.as_ref().and_then(|c| c.get(strip)) {
            Some(c) => start.saturating_add(*c),
            None => data.len() as u64,
        };
        let at = start.saturating_add(within as u64);
        let row = usize::try_from(at)
            .ok()
            .filter(|_| at.saturating_add(row_bytes as u64) <= end_of_strip)
            .and_then(|at| data.get(at..at.checked_add(row_bytes)?))
            .ok_or_else(|| bad(&format!("truncated: row {r} lies beyond its strip or the file")))?;
        out.extend(row.chunks_exact(size).map(|c| t.sample(c, format)));
    }
    Ok(out)
}
