//! TrueMap TMD (TrueGage TrueMap).

use super::bytes::{dims, values, Bytes};
use super::{grid, positive, Format, Measured, UNNAMED};
use gfmd::error::{Error, Result};
use serde_json::{Map, Value};

const MAGIC: &[u8] = b"Binary TrueMap Data File v2.0";

pub(super) const FORMAT: Format = Format {
    name: "tmd",
    description: "TrueMap TMD (TrueGage TrueMap v2 binary)",
    extensions: &["tmd"],
    detect: |b, _| b.starts_with(b"Binary TrueMap Data File"),
    read: |b, _| tmd(b),
};

/// TrueMap TMD version 2: a 32-byte magic line (NUL-terminated), a NUL-terminated comment, then
/// nx, ny (u32), the lengths along x and y and the x and y offsets (f32, mm), then ny rows of nx
/// float32 heights in mm (x fastest).
pub fn tmd(bytes: &[u8]) -> Result<Measured> {
    if !bytes.starts_with(MAGIC) {
        let line: String = bytes
            .iter()
            .take(32)
            .take_while(|&&c| c != b'\r' && c != b'\n' && c != 0)
            .map(|&c| c as char)
            .collect();
        return Err(Error::input(format!(
            "'{line}': only TrueMap binary version 2.0 files are read; export the map as v2.0 \
             (or another format TrueMap writes)"
        )));
    }
    let mut b = Bytes::new(bytes);
    b.skip(32)?;
    // The comment runs to its NUL (ISO-8859-1 text).
    let rest = &bytes[32..];
    let end = rest
        .iter()
        .position(|&c| c == 0)
        .ok_or_else(|| Error::input("truncated: the TMD comment is not terminated"))?;
    let comment: String = rest[..end].iter().map(|&c| c as char).collect();
    b.skip(end + 1)?;
    let (nx, ny) = dims(b.u32()?, b.u32()?)?;
    let (lx, ly) = (positive(b.f32()?, "TMD x length")?, positive(b.f32()?, "TMD y length")?);
    let (ox, oy) = (b.f32()?, b.f32()?);
    let mm = 1e-3;
    let h = values(&mut b, nx * ny, 'F', None)?
        .into_iter()
        .map(|v| if v.is_finite() { v * mm } else { f64::NAN })
        .collect();
    let mut meta = Map::new();
    meta.insert("comment".into(), Value::String(comment.trim().to_string()));
    meta.insert("x_offset_m".into(), Value::from(ox * mm));
    meta.insert("y_offset_m".into(), Value::from(oy * mm));
    let spacing = (lx * mm / nx as f64, ly * mm / ny as f64);
    Ok(Measured::single("tmd", UNNAMED, grid(h, ny, nx)?, spacing, "m", meta))
}
