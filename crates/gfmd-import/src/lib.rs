#![warn(missing_docs)]
// `!(x > 0.0)` is how this crate refuses NaN along with the values out of range.
#![allow(clippy::neg_cmp_op_on_partial_ord)]
//! Measured topographies in: instrument files → heights in metres on a regular grid.
//!
//! The format is recognised from the file's content (the extension decides only for Sensofar PLU,
//! which has no signature, between XYZ columns and a CSV matrix, and for a damaged OLE file
//! under .mnt), or named with `--format`.
//! One module per format; [`FORMATS`] lists them. Readers return every channel the file holds;
//! undefined points are NaN.
//! The layouts were read from the public specifications (ISO 25178-71 SDF, ISO 25178-72 X3P)
//! and from the documented behaviour of public readers; the code here is our own.

mod al3d;
pub mod align;
mod bcr;
mod bytes;
mod frt;
mod gwy;
mod ibw;
mod jpk;
mod limits;
pub mod line_noise;
mod metropro;
mod mi;
mod mitutoyo;
mod mnt;
mod nanoscope;
mod nc;
mod nid;
mod nms;
mod npy;
mod ole;
mod opd;
mod opdx;
mod park;
mod plu;
pub mod prepare;
mod profile;
mod sdf;
mod sur;
mod text;
mod tiff;
mod tmd;
mod wsxm;
mod x3p;
mod xyz;
mod zon;

use gfmd::error::{Error, Result};
use ndarray::Array2;
use serde_json::{Map, Value};
use std::path::Path;

/// One channel of a measured file.
#[derive(Clone, Debug)]
pub struct Channel {
    /// The channel's name as the file gives it (e.g. "Height"), or a placeholder where it has
    /// none; `import-surface --channel` selects by it.
    pub name: String,
    /// Heights, shape (ny, nx), in `unit`; NaN where undefined.
    pub heights: Array2<f64>,
    /// Pixel spacing along x, in `unit` (metres when the file says its lengths).
    pub dx: f64,
    /// Pixel spacing along y, in `unit`.
    pub dy: f64,
    /// "m" when the file says what its lengths are; otherwise "unknown" (values as stored).
    pub unit: String,
}

/// What a reader found in a measured file.
#[derive(Clone, Debug)]
pub struct Measured {
    /// Name of the format that read it (a [`Format::name`]).
    pub format: &'static str,
    /// Every channel the file holds, in file order (see [`default_channel`]).
    pub channels: Vec<Channel>,
    /// Metadata the file carries (instrument, dates, ...), as found.
    pub metadata: Map<String, Value>,
}

/// The name of a channel whose file gives it none.
pub(crate) const UNNAMED: &str = "Default";

impl Measured {
    /// What a reader of a file with one channel returns: that channel, named `name`, heights in
    /// `unit` on pixels of `spacing` (dx, dy), and the file's `metadata`.
    pub(crate) fn single(
        format: &'static str,
        name: &str,
        heights: Array2<f64>,
        spacing: (f64, f64),
        unit: &str,
        metadata: Map<String, Value>,
    ) -> Measured {
        let (dx, dy) = spacing;
        let channel = Channel { name: name.into(), heights, dx, dy, unit: unit.into() };
        Measured { format, channels: vec![channel], metadata }
    }
}

/// What a reader needs besides the bytes: a pixel size and unit for formats that carry none, a
/// number of header lines to pass over, and a format named by the user.
#[derive(Clone, Debug, Default)]
pub struct Hints {
    /// Pixel size for files that carry none (a .npy, a text matrix without one in its header),
    /// in `unit` (`--pixel-size`); such a file is refused without it. Text: overrides the header.
    pub pixel_size: Option<f64>,
    /// Length unit of such a file's values and pixel size (m, mm, µm, nm, …; `--unit`);
    /// where neither it nor the file gives one, the values stay as stored, unit "unknown".
    pub unit: Option<String>,
    /// Text files: pass over this many lines (a header that is not understood) before the data.
    pub skip_header: Option<usize>,
    /// Read as this format (a name from [`FORMATS`]) instead of recognising it.
    pub format: Option<String>,
}

/// One file format: how it is recognised and read. [`FORMATS`] is the one table that detection,
/// `import-surface --formats`, its `--help` and the error messages are made from.
pub struct Format {
    /// The name `--format` takes and the sidecar records.
    pub name: &'static str,
    /// One line on what the format is (instrument, standard), for `--formats` and `--help`.
    pub description: &'static str,
    /// Extensions (lower case, no dot) the format is usually found under; a hint only, except
    /// for formats without a signature.
    pub extensions: &'static [&'static str],
    /// Whether the content (and, for formats without a signature, the extension) is this format.
    pub detect: fn(&[u8], &str) -> bool,
    /// Read the file's bytes into its channels, heights converted to metres where it says its
    /// unit.
    pub read: fn(&[u8], &Hints) -> Result<Measured>,
}

/// Every format, in the order detection tries them: signatures first, then the extension-only
/// format, then text (XYZ columns before matrices).
pub const FORMATS: &[Format] = &[
    mitutoyo::FORMAT,
    x3p::FORMAT,
    sdf::FORMAT,
    sur::FORMAT,
    opd::FORMAT,
    nanoscope::FORMAT,
    metropro::FORMAT,
    al3d::FORMAT,
    frt::FORMAT,
    tmd::FORMAT,
    bcr::FORMAT,
    mnt::FORMAT,
    zon::FORMAT,
    gwy::FORMAT,
    ibw::FORMAT,
    nc::FORMAT,
    mi::FORMAT,
    nid::FORMAT,
    opdx::FORMAT,
    wsxm::FORMAT,
    jpk::FORMAT,
    park::FORMAT,
    npy::FORMAT,
    plu::FORMAT,
    nms::FORMAT,
    profile::FORMAT,
    xyz::FORMAT,
    text::FORMAT,
];

/// The format names, for messages.
pub fn format_names() -> String {
    FORMATS.iter().map(|f| f.name).collect::<Vec<_>>().join(", ")
}

/// One line per format: name, extensions, description (for `--help` and `--formats`).
pub fn formats_table() -> String {
    FORMATS
        .iter()
        .map(|f| {
            format!(
                "{:<10} {:<20} {}",
                f.name,
                f.extensions.iter().map(|e| format!(".{e}")).collect::<Vec<_>>().join(" "),
                f.description
            )
        })
        .collect::<Vec<_>>()
        .join("\n")
}

/// Metres per unit of a length unit as instruments spell it.
pub fn metres_per(unit: &str) -> Option<f64> {
    let u = unit.trim().trim_matches('\0').trim();
    Some(match u {
        "m" => 1.0,
        "dm" => 1e-1,
        "cm" => 1e-2,
        "mm" => 1e-3,
        "µm" | "um" | "μm" | "micron" | "microns" | "\u{e6}m" => 1e-6,
        "nm" => 1e-9,
        "Å" | "A" | "angstrom" => 1e-10,
        "pm" => 1e-12,
        _ => return None,
    })
}

/// The most bytes of one measured file that are read: 4 GiB, or half the memory available now
/// ([`gfmd::memory::available_bytes`]) or half the process's address-space limit where that
/// is less. A file beyond is refused: before reading where its size is known, else (a pipe, a
/// device, standard input) as soon as the stream passes the limit.
pub fn input_limit() -> u64 {
    let mut limit = 4.0 * (1u64 << 30) as f64;
    for cap in
        [gfmd::memory::available_bytes(), gfmd::memory::address_space_limit()].into_iter().flatten()
    {
        limit = limit.min(cap / 2.0);
    }
    limit.max(0.0) as u64
}

/// The whole of `input` (named `path` in errors), at most [`input_limit`] bytes; a stream that
/// goes on beyond is refused without reading further.
pub fn read_input(mut input: impl std::io::Read, path: &Path) -> Result<Vec<u8>> {
    let limit = input_limit();
    let beyond = || {
        Error::input_at(
            format!(
                "the input exceeds {} ({limit} bytes), the most read of one file (4 GiB, or half the \
                 memory available now or of the address-space limit)",
                gfmd::memory::human(limit as f64)
            ),
            path,
        )
    };
    let mut bytes: Vec<u8> = Vec::new();
    let mut chunk = vec![0u8; 1 << 20];
    loop {
        let n = match input.read(&mut chunk) {
            Ok(0) => return Ok(bytes),
            Ok(n) => n,
            Err(e) if e.kind() == std::io::ErrorKind::Interrupted => continue,
            Err(e) => return Err(Error::io("cannot read", path, e)),
        };
        if (bytes.len() + n) as u64 > limit {
            return Err(beyond());
        }
        if bytes.len() + n > bytes.capacity() {
            let want = (bytes.capacity() * 2).max(1 << 20).min(limit as usize) - bytes.len();
            bytes.try_reserve_exact(want.max(n)).map_err(|_| beyond())?;
        }
        bytes.extend_from_slice(&chunk[..n]);
    }
}

/// Read the measured file at `path` (format as in [`read_bytes`]), at most [`input_limit`]
/// bytes of it; errors name the file.
pub fn read(path: &Path, hints: &Hints) -> Result<Measured> {
    gfmd::output::note_input(path);
    let file = std::fs::File::open(path).map_err(|e| Error::io("cannot read", path, e))?;
    let meta = file.metadata().map_err(|e| Error::io("cannot read", path, e))?;
    let limit = input_limit();
    if meta.is_file() && meta.len() > limit {
        return Err(Error::input_at(
            format!(
                "the file has {} bytes, more than the {limit} read of one file (4 GiB, or half the \
                 memory available now or of the address-space limit)",
                meta.len()
            ),
            path,
        ));
    }
    let bytes = read_input(file, path)?;
    read_bytes(&bytes, path, hints).map_err(|e| e.at(path))
}

/// Read `bytes` as the format `hints.format` names, else as the first format of [`FORMATS`]
/// that recognises them; `path` gives the extension.
pub fn read_bytes(bytes: &[u8], path: &Path, hints: &Hints) -> Result<Measured> {
    let ext = path.extension().map(|e| e.to_string_lossy().to_lowercase()).unwrap_or_default();
    if bytes.is_empty() {
        return Err(Error::input("the file is empty"));
    }
    let format = match &hints.format {
        Some(name) => FORMATS
            .iter()
            .find(|f| f.name.eq_ignore_ascii_case(name))
            .ok_or_else(|| Error::input(format!("unknown format '{name}'; the formats are {}", format_names())))?,
        // A container that is not read is refused as what it is, before the text formats can
        // take it (a NetCDF-4 file, HDF5 under .nc, goes to the NetCDF reader, which says so).
        None => match (FORMATS.iter().find(|f| (f.detect)(bytes, &ext)), container(bytes)) {
            (Some(f), Some(_)) if f.name == "nc" => f,
            (_, Some(what)) => {
                return Err(Error::input(format!(
                    "{what}; the formats are {}",
                    format_names()
                )))
            }
            (Some(f), None) => f,
            (None, None) => return Err(Error::input(format!("unsupported format (not recognised from its content; --format NAME to say which): the formats are {}", format_names()))),
        },
    };
    let mut m = (format.read)(bytes, hints)?;
    m.format = format.name;
    Ok(m)
}

/// What the file is, where its signature marks a container (or workspace) that is not read, for
/// the error.
fn container(bytes: &[u8]) -> Option<&'static str> {
    if bytes.starts_with(b"\x89HDF\r\n\x1a\n") {
        Some("an HDF5 file (Zygo DATX, NetCDF-4, generic .h5): not read, as HDF5 needs a library this build does not have")
    } else if bytes.starts_with(b"MATLAB ") {
        Some(
            "a MATLAB workspace (.mat): not read; save the height map from MATLAB as a text matrix",
        )
    } else {
        None
    }
}

/// The channel to use when none is asked for: the first one measured in lengths (a height
/// channel; on an AFM the closed-loop height sensor comes before the piezo height), else the first.
pub fn default_channel(m: &Measured) -> usize {
    m.channels.iter().position(|c| c.unit == "m").unwrap_or(0)
}

/// A value unit as a file spells it: (metres per unit, "m") for a length; else (1, the unit),
/// "unknown" where the file gives none, as the values stay as stored.
pub(crate) fn value_unit(unit: &str) -> (f64, String) {
    match metres_per(unit) {
        Some(f) => (f, "m".to_string()),
        None if unit.is_empty() => (1.0, "unknown".to_string()),
        None => (1.0, unit.to_string()),
    }
}

/// Rows of `nx` points stored last one first, in the order of the grid (first row first),
/// each point mapped by `scale`.
pub(crate) fn rows_reversed(raw: &[f64], nx: usize, scale: impl Fn(f64) -> f64) -> Vec<f64> {
    raw.chunks_exact(nx.max(1)).rev().flatten().map(|&v| scale(v)).collect()
}

pub(crate) fn grid(values: Vec<f64>, ny: usize, nx: usize) -> Result<Array2<f64>> {
    Array2::from_shape_vec((ny, nx), values)
        .map_err(|_| Error::input(format!("the data do not fill a {ny}x{nx} grid")))
}

pub(crate) fn positive(v: f64, what: &str) -> Result<f64> {
    if v.is_finite() && v > 0.0 {
        Ok(v)
    } else {
        Err(Error::input(format!("{what} must be positive and finite, the file says {v}")))
    }
}
