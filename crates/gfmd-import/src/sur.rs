//! Digital Surf / MountainsMap SUR.

use super::bytes::{dims, values, Bytes};
use super::{grid, metres_per, positive, Format, Measured, UNNAMED};
use gfmd::error::{Error, Result};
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
    let head = Header::read(&mut b)?;
    let kind = match head.item_bits {
        16 => 'I',
        32 => 'L',
        other => {
            return Err(Error::input(format!(
                "SUR points of {other} bits are not read (16 and 32 are)"
            )))
        }
    };
    let (nx, ny) = (head.nx, head.ny);
    let raw = values(&mut b, nx * ny, kind, None)?;
    let unit =
        |u: &str| metres_per(u).ok_or_else(|| Error::input(format!("unknown SUR unit '{u}'")));
    let (fx, fy, fz) = (unit(&head.ux)?, unit(&head.uy)?, unit(&head.uz)?);
    let heights = head.heights(raw, fz)?;
    let (dx, dy) = (head.dx, head.dy);
    let meta = head.metadata(fx, fy, fz);
    Ok(Measured::single("sur", UNNAMED, heights, (dx * fx, dy * fy), "m", meta))
}

/// What the reader takes from the header, the comment zone and past the private zone; lengths
/// in the units `ux`, `uy`, `uz` name.
struct Header {
    objects: u16,
    object_name: String,
    instrument: String,
    special_points: u16,
    item_bits: u16,
    z_min: i32,
    nx: usize,
    ny: usize,
    dx: f64,
    dy: f64,
    z_spacing: f64,
    ux: String,
    uy: String,
    uz: String,
    z_ratio: f64,
    inversion: u16,
    /// Date of the acquisition: seconds, minutes, hours, day, month, year (the seventh field is
    /// not used).
    date: Vec<u16>,
    x_offset: f64,
    y_offset: f64,
    z_offset: f64,
    comment: String,
}

impl Header {
    /// The header, comment and private zones, leaving `b` at the points.
    fn read(b: &mut Bytes) -> Result<Header> {
        b.skip(12 + 2)?;
        let objects = b.u16()?;
        b.skip(2 + 2)?;
        let object_name = latin1(b, 30)?;
        let instrument = latin1(b, 30)?;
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
        let (ux, uy, uz) = (latin1(b, 16)?, latin1(b, 16)?, latin1(b, 16)?);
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
        let comment = latin1(b, comment_size)?;
        b.skip(private_size)?;
        Ok(Header {
            objects,
            object_name,
            instrument,
            special_points,
            item_bits,
            z_min,
            nx,
            ny,
            dx,
            dy,
            z_spacing,
            ux,
            uy,
            uz,
            z_ratio,
            inversion,
            date,
            x_offset,
            y_offset,
            z_offset,
            comment,
        })
    }

    /// The points as heights in metres (`fz` metres per z unit), NaN where undefined, inverted
    /// and mirrored as the flag says.
    fn heights(&self, raw: Vec<f64>, fz: f64) -> Result<ndarray::Array2<f64>> {
        let (z_spacing, z_ratio, z_min, z_offset) =
            (self.z_spacing, self.z_ratio, self.z_min, self.z_offset);
        let inversion = self.inversion;
        // A ratio of 0 (some writers leave it so) means none.
        let z_scale =
            if z_ratio.is_finite() && z_ratio != 0.0 { z_spacing / z_ratio } else { z_spacing };
        let sign = if (1..=3).contains(&inversion) { -1.0 } else { 1.0 };
        let undefined = (self.special_points == 1).then_some(z_min as f64 - 2.0);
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
            self.ny,
            self.nx,
        )?;
        match inversion {
            2 => heights.invert_axis(ndarray::Axis(1)),
            3 => heights.invert_axis(ndarray::Axis(0)),
            _ => {}
        }
        Ok(heights.as_standard_layout().to_owned())
    }

    /// The metadata kept: names, comment, scan origin in metres, inversion flag and date.
    fn metadata(self, fx: f64, fy: f64, fz: f64) -> Map<String, Value> {
        let date = self.date;
        let mut meta = Map::new();
        meta.insert("objects".into(), Value::from(self.objects));
        meta.insert("object_name".into(), Value::String(self.object_name));
        meta.insert("instrument".into(), Value::String(self.instrument));
        meta.insert("comment".into(), Value::String(self.comment));
        meta.insert("x_offset_m".into(), Value::from(self.x_offset * fx));
        meta.insert("y_offset_m".into(), Value::from(self.y_offset * fy));
        meta.insert("z_offset_m".into(), Value::from(self.z_offset * fz));
        meta.insert("inversion".into(), Value::from(self.inversion));
        meta.insert(
            "acquired".into(),
            Value::String(format!(
                "{:04}-{:02}-{:02}T{:02}:{:02}:{:02}",
                date[5], date[4], date[3], date[2], date[1], date[0]
            )),
        );
        meta
    }
}
