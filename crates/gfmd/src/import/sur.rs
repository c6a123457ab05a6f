//! Digital Surf / MountainsMap SUR.

use super::bytes::{dims, values, Bytes};
use super::{grid, metres_per, positive, Channel, Format, Measured};
use crate::error::{Error, Result};
use serde_json::{Map, Value};

pub(super) const FORMAT: Format = Format {
    name: "sur",
    description: "Digital Surf / MountainsMap SUR (16- or 32-bit points)",
    extensions: &["sur"],
    detect: |b, _| b.starts_with(b"DIGITAL SURF"),
    read: |b, _| sur(b),
};

/// Text of a header field: SUR files are written in a single-byte code page (old ones spell µ as
/// 0xE6, newer ones 0xB5), so each byte is one character.
fn latin1(b: &mut Bytes, n: usize) -> Result<String> {
    Ok(b.take(n)?
        .iter()
        .map(|&c| c as char)
        .collect::<String>()
        .trim_matches(|c: char| c == '\0' || c.is_whitespace())
        .to_string())
}

/// Digital Surf SUR, as the format's description gives it: a 512-byte header, comment and private
/// zones, then 16- or 32-bit integer points (x fastest). A height is
/// `((point − z_min) · z_spacing / z_unit_ratio + z_offset)` in the z step unit; with special points
/// flagged, `z_min − 2` marks an undefined point; the inversion flag negates the heights (1) and
/// mirrors them left–right (2) or upside down (3). The x and y offsets (the scan origin) do not
/// change the heights and are kept in the metadata.
pub fn sur(bytes: &[u8]) -> Result<Measured> {
    let mut b = Bytes::new(bytes);
    b.skip(12 + 2)?;
    let objects = b.u16()?;
    b.skip(2 + 2)?;
    let object_name = latin1(&mut b, 30)?;
    let instrument = latin1(&mut b, 30)?;
    b.skip(2 * 3)?;
    let special_points = b.u16()?;
    b.skip(2 + 4 + 4)?;
    let item_bits = b.u16()?;
    let (z_min, _z_max) = (b.i32()?, b.i32()?);
    let (nx, ny) = dims(b.i32()?, b.i32()?)?;
    let points = b.u32()? as usize;
    if points != nx * ny {
        return Err(Error::input(format!(
            "header says {points} points but {nx}x{ny} = {}",
            nx * ny
        )));
    }
    let (dx, dy) = (positive(b.f32()?, "x spacing")?, positive(b.f32()?, "y spacing")?);
    let z_spacing = b.f32()?;
    b.skip(16 * 3)?;
    let (ux, uy, uz) = (latin1(&mut b, 16)?, latin1(&mut b, 16)?, latin1(&mut b, 16)?);
    b.skip(16 * 3 + 4 * 2)?;
    let z_ratio = b.f32()?;
    b.skip(2)?;
    let inversion = b.u16()?;
    b.skip(2 + 4 * 3)?;
    let date: Vec<u16> = (0..7).map(|_| b.u16()).collect::<Result<_>>()?;
    b.skip(4 + 4 + 4 + 2)?;
    let (comment_size, private_size) = (b.u16()? as usize, b.u16()? as usize);
    b.skip(128)?;
    let (x_offset, y_offset, z_offset) = (b.f32()?, b.f32()?, b.f32()?);
    b.skip(34)?;
    let comment = latin1(&mut b, comment_size)?;
    b.skip(private_size)?;
    let kind = match item_bits {
        16 => 'I',
        32 => 'L',
        other => {
            return Err(Error::input(format!(
                "SUR points of {other} bits are not read (16 and 32 are)"
            )))
        }
    };
    let raw = values(&mut b, nx * ny, kind, None)?;
    let unit =
        |u: &str| metres_per(u).ok_or_else(|| Error::input(format!("unknown SUR unit '{u}'")));
    let (fx, fy, fz) = (unit(&ux)?, unit(&uy)?, unit(&uz)?);
    // A ratio of 0 (some writers leave it so) means none.
    let z_scale =
        if z_ratio.is_finite() && z_ratio != 0.0 { z_spacing / z_ratio } else { z_spacing };
    let sign = if (1..=3).contains(&inversion) { -1.0 } else { 1.0 };
    let undefined = (special_points == 1).then(|| z_min as f64 - 2.0);
    let mut heights = grid(
        raw.into_iter()
            .map(|v| {
                if Some(v) == undefined {
                    f64::NAN
                } else {
                    sign * ((v - z_min as f64) * z_scale + z_offset) * fz
                }
            })
            .collect(),
        ny,
        nx,
    )?;
    match inversion {
        2 => heights.invert_axis(ndarray::Axis(1)),
        3 => heights.invert_axis(ndarray::Axis(0)),
        _ => {}
    }
    let heights = heights.as_standard_layout().to_owned();
    let mut meta = Map::new();
    meta.insert("objects".into(), Value::from(objects));
    meta.insert("object_name".into(), Value::String(object_name));
    meta.insert("instrument".into(), Value::String(instrument));
    meta.insert("comment".into(), Value::String(comment));
    meta.insert("x_offset_m".into(), Value::from(x_offset * fx));
    meta.insert("y_offset_m".into(), Value::from(y_offset * fy));
    meta.insert("z_offset_m".into(), Value::from(z_offset * fz));
    meta.insert("inversion".into(), Value::from(inversion));
    meta.insert(
        "acquired".into(),
        Value::String(format!(
            "{:04}-{:02}-{:02}T{:02}:{:02}:{:02}",
            date[5], date[4], date[3], date[2], date[1], date[0]
        )),
    );
    Ok(Measured {
        format: "sur",
        channels: vec![Channel {
            name: "Default".into(),
            heights,
            dx: dx * fx,
            dy: dy * fy,
            unit: "m".into(),
        }],
        metadata: meta,
    })
}
