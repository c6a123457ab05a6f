//! Text formats: ASCII SDF, matrices with a Gwyddion header, bare matrices (CSV or
//! whitespace), XYZ columns on a regular grid.

use super::{grid, metres_per, positive, Channel, Hints, Measured, SUPPORTED};
use crate::error::{Error, Result};
use serde_json::{Map, Value};

fn number(token: &str) -> Result<f64> {
    let t = token.trim();
    if t.eq_ignore_ascii_case("nan") || t == "-" || t.eq_ignore_ascii_case("na") {
        return Ok(f64::NAN);
    }
    t.parse::<f64>().map_err(|_| Error::input(format!("'{t}' is not a number")))
}

fn split(line: &str) -> impl Iterator<Item = &str> {
    line.split(|c: char| c == ',' || c == ';' || c.is_whitespace()).filter(|t| !t.is_empty())
}

/// ISO 25178-71 ASCII: `aISO-1.0`, `Key = value` lines up to `*`, NumPoints·NumProfiles values
/// up to the next `*`, then optional trailer.
pub fn sdf_ascii(bytes: &[u8]) -> Result<Measured> {
    let s = std::str::from_utf8(bytes).map_err(|_| Error::input("ASCII SDF with non-text bytes"))?;
    let mut sections = s.splitn(3, '*');
    let header = sections.next().unwrap_or("");
    let data = sections.next().ok_or_else(|| Error::input("SDF header has no closing '*'"))?;
    let mut meta = Map::new();
    for line in header.lines().skip(1) {
        if let Some((k, v)) = line.split_once('=') {
            meta.insert(k.trim().to_string(), Value::String(v.trim().to_string()));
        }
    }
    let key = |k: &str| -> Result<f64> {
        meta.get(k).and_then(Value::as_str).and_then(|v| v.parse::<f64>().ok()).ok_or_else(|| Error::input(format!("SDF header lacks {k}")))
    };
    let (nx, ny) = (key("NumPoints")? as usize, key("NumProfiles")? as usize);
    let (sx, sy, sz) = (positive(key("Xscale")?, "Xscale")?, positive(key("Yscale")?, "Yscale")?, key("Zscale")?);
    let values: Vec<f64> = split(data).map(number).collect::<Result<_>>()?;
    if values.len() != nx * ny {
        return Err(Error::input(format!("SDF header promises {nx}x{ny} = {} values, the data section holds {}", nx * ny, values.len())));
    }
    let heights = grid(values.into_iter().map(|v| v * sz).collect(), ny, nx)?;
    Ok(Measured { format: "sdf", channels: vec![Channel { name: "Default".into(), heights, dx: sx, dy: sy, unit: "m".into() }], metadata: meta })
}

/// Everything else that is text.
pub fn text(s: &str, ext: &str, hints: &Hints) -> Result<Measured> {
    let lines: Vec<&str> = s.lines().map(str::trim).filter(|l| !l.is_empty()).collect();
    if lines.is_empty() {
        return Err(Error::input("the file holds no data"));
    }
    if lines[0].starts_with('#') {
        return gwyddion(&lines);
    }
    let rows: Vec<Vec<f64>> = lines.iter().map(|l| split(l).map(number).collect::<Result<Vec<_>>>()).collect::<Result<_>>().map_err(|e| {
        Error::input(format!("{e}: not a text format this tool reads; supported: {SUPPORTED}"))
    })?;
    if ext != "csv" && rows.len() >= 4 && rows.iter().all(|r| r.len() == 3) {
        return xyz(&rows, hints);
    }
    matrix(rows, hints)
}

fn length(value: &str) -> Result<f64> {
    let mut parts = value.split_whitespace();
    let v = number(parts.next().unwrap_or(""))?;
    let unit = parts.next().unwrap_or("m");
    let f = metres_per(unit).ok_or_else(|| Error::input(format!("unknown length unit '{unit}'")))?;
    Ok(v * f)
}

/// Gwyddion's text export: `# Channel:`, `# Width:`, `# Height:`, `# Value units:` lines, then
/// one matrix row per line (row = y).
fn gwyddion(lines: &[&str]) -> Result<Measured> {
    let mut meta = Map::new();
    let mut body = Vec::new();
    for l in lines {
        if let Some(h) = l.strip_prefix('#') {
            if let Some((k, v)) = h.split_once(':') {
                meta.insert(k.trim().to_string(), Value::String(v.trim().to_string()));
            }
        } else {
            body.push(*l);
        }
    }
    let get = |k: &str| meta.get(k).and_then(Value::as_str).map(str::to_string);
    let rows: Vec<Vec<f64>> = body.iter().map(|l| split(l).map(number).collect::<Result<Vec<_>>>()).collect::<Result<_>>()?;
    let (ny, nx) = (rows.len(), rows.first().map_or(0, Vec::len));
    if nx == 0 || rows.iter().any(|r| r.len() != nx) {
        return Err(Error::input("matrix rows differ in length"));
    }
    let width = length(&get("Width").ok_or_else(|| Error::input("Gwyddion header lacks Width"))?)?;
    let height = length(&get("Height").ok_or_else(|| Error::input("Gwyddion header lacks Height"))?)?;
    let zunit = get("Value units").unwrap_or_else(|| "m".into());
    let zf = metres_per(&zunit).ok_or_else(|| Error::input(format!("unknown value unit '{zunit}'")))?;
    let heights = grid(rows.into_iter().flatten().map(|v| v * zf).collect(), ny, nx)?;
    let name = get("Channel").unwrap_or_else(|| "Default".into());
    Ok(Measured {
        format: "gwyddion-text",
        channels: vec![Channel { name, heights, dx: positive(width, "Width")? / nx as f64, dy: positive(height, "Height")? / ny as f64, unit: "m".into() }],
        metadata: meta,
    })
}

fn unit_of(hints: &Hints) -> Result<(f64, String)> {
    match &hints.unit {
        Some(u) => Ok((metres_per(u).ok_or_else(|| Error::input(format!("unknown unit '{u}'")))?, "m".into())),
        None => Ok((1.0, "unknown".into())),
    }
}

/// x, y, z columns on a regular grid, in any order of the points.
fn xyz(rows: &[Vec<f64>], hints: &Hints) -> Result<Measured> {
    let axis = |i: usize| {
        let mut v: Vec<f64> = rows.iter().map(|r| r[i]).collect();
        v.sort_by(f64::total_cmp);
        v.dedup();
        v
    };
    let (xs, ys) = (axis(0), axis(1));
    let (nx, ny) = (xs.len(), ys.len());
    if nx * ny != rows.len() || nx < 2 || ny < 2 {
        return Err(Error::input(format!("{} XYZ points do not form a regular {nx}x{ny} grid", rows.len())));
    }
    let step = |v: &[f64]| {
        let d = (v[v.len() - 1] - v[0]) / (v.len() - 1) as f64;
        let regular = v.windows(2).all(|w| ((w[1] - w[0]) / d - 1.0).abs() < 1e-6);
        if regular {
            Ok(d)
        } else {
            Err(Error::input("XYZ points are not evenly spaced"))
        }
    };
    let (dx, dy) = (step(&xs)?, step(&ys)?);
    let mut values = vec![f64::NAN; nx * ny];
    let index = |v: f64, axis: &[f64], d: f64| ((v - axis[0]) / d).round() as usize;
    for r in rows {
        values[index(r[1], &ys, dy) * nx + index(r[0], &xs, dx)] = r[2];
    }
    let (f, unit) = unit_of(hints)?;
    let heights = grid(values.into_iter().map(|v| v * f).collect(), ny, nx)?;
    Ok(Measured { format: "xyz", channels: vec![Channel { name: "default".into(), heights, dx: dx * f, dy: dy * f, unit }], metadata: Map::new() })
}

/// A bare matrix: needs --pixel-size.
fn matrix(rows: Vec<Vec<f64>>, hints: &Hints) -> Result<Measured> {
    let (ny, nx) = (rows.len(), rows.first().map_or(0, Vec::len));
    if nx == 0 || rows.iter().any(|r| r.len() != nx) {
        return Err(Error::input("matrix rows differ in length"));
    }
    let d = hints.pixel_size.ok_or_else(|| Error::input("a bare matrix carries no pixel size: give --pixel-size (and --unit)"))?;
    let (f, unit) = unit_of(hints)?;
    let d = positive(d, "--pixel-size")? * f;
    let heights = grid(rows.into_iter().flatten().map(|v| v * f).collect(), ny, nx)?;
    Ok(Measured { format: "matrix", channels: vec![Channel { name: "Default".into(), heights, dx: d, dy: d, unit }], metadata: Map::new() })
}
