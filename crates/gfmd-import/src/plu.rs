//! Sensofar PLU.

use super::bytes::{dims, Bytes, Number};
use super::{grid, positive, Channel, Format, Measured};
use gfmd::error::Result;
use serde_json::{Map, Value};

pub(super) const FORMAT: Format = Format {
    name: "plu",
    description: "Sensofar PLU (no signature: recognised by its extension only)",
    extensions: &["plu", "apx"],
    detect: |_, ext| ext == "plu" || ext == "apx",
    read: |b, _| plu(b),
};

/// Sensofar PLU: date, comment, calibration (grid and µm per pixel), measurement settings, then
/// float32 layers of heights in µm; 1000001 marks undefined points.
pub fn plu(bytes: &[u8]) -> Result<Measured> {
    let mut b = Bytes::new(bytes);
    let date = b.text(128)?;
    b.skip(4)?;
    let comment = b.text(256)?;
    b.skip(4 * 3 + 4)?;
    let (mx, my) = (b.f32()?, b.f32()?);
    b.skip(4 * 4)?;
    b.skip(4 * 5)?; // type, algorithm, method, objective, area type
    b.skip(40)?; // scan settings (either variant is 40 bytes)
    b.skip(1)?;
    let layers = b.take(1)?[0] as usize;
    b.skip(6 + 4)?;
    let (dx, dy) =
        (positive(mx, "µm per pixel in x")? * 1e-6, positive(my, "µm per pixel in y")? * 1e-6);
    let mut channels = Vec::new();
    for i in 0..layers.max(1) {
        let (ny, nx) = (b.u32()? as usize, b.u32()? as usize);
        let (nx, ny) = dims(nx, ny)?;
        let raw = b.numbers(nx * ny, Number::F32)?;
        let h: Vec<f64> = raw
            .into_iter()
            .map(|v| if v == 1_000_001.0 || !v.is_finite() { f64::NAN } else { v * 1e-6 })
            .collect();
        b.skip(8)?;
        channels.push(Channel {
            name: format!("layer{i}"),
            heights: grid(h, ny, nx)?,
            dx,
            dy,
            unit: "m".into(),
        });
    }
    let mut meta = Map::new();
    meta.insert("date".into(), Value::String(date));
    meta.insert("comment".into(), Value::String(comment));
    Ok(Measured { format: "plu", channels, metadata: meta })
}
