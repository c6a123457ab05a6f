//! x, y, z columns of points on a regular grid, in any order of the points.

use super::text::numbers;
use super::{grid, metres_per, Format, Hints, Measured};
use gfmd::error::{Error, Result};
use serde_json::Map;

pub(super) const FORMAT: Format = Format {
    name: "xyz",
    description:
        "text x y z columns on a regular grid, points in any order (--unit for their length unit)",
    extensions: &["xyz", "txt"],
    detect: |b, ext| ext != "csv" && rows(b).is_some_and(|r| r.len() >= 4),
    read,
};

/// The rows of a text file if every non-empty line is three numbers.
fn rows(bytes: &[u8]) -> Option<Vec<[f64; 3]>> {
    let s = std::str::from_utf8(bytes).ok()?;
    s.lines()
        .map(str::trim)
        .filter(|l| !l.is_empty())
        .map(|l| numbers(l).and_then(|v| <[f64; 3]>::try_from(v).ok()))
        .collect()
}

fn read(bytes: &[u8], hints: &Hints) -> Result<Measured> {
    let rows = rows(bytes)
        .ok_or_else(|| Error::input("not XYZ text: every line must be three numbers x y z"))?;
    let axis = |i: usize| {
        let mut v: Vec<f64> = rows.iter().map(|r| r[i]).collect();
        v.sort_by(f64::total_cmp);
        v.dedup();
        v
    };
    let (xs, ys) = (axis(0), axis(1));
    let (nx, ny) = (xs.len(), ys.len());
    if nx.checked_mul(ny) != Some(rows.len()) || nx < 2 || ny < 2 {
        return Err(Error::input(format!(
            "{} XYZ points do not form a regular {nx}x{ny} grid",
            rows.len()
        )));
    }
    let step = |v: &[f64]| {
        let d = (v[v.len() - 1] - v[0]) / (v.len() - 1) as f64;
        let regular = d > 0.0 && v.windows(2).all(|w| ((w[1] - w[0]) / d - 1.0).abs() < 1e-6);
        if regular {
            Ok(d)
        } else {
            Err(Error::input("XYZ points are not evenly spaced"))
        }
    };
    let (dx, dy) = (step(&xs)?, step(&ys)?);
    let mut values = vec![f64::NAN; nx * ny];
    let index = |v: f64, axis: &[f64], d: f64| ((v - axis[0]) / d).round() as usize;
    for r in &rows {
        values[index(r[1], &ys, dy) * nx + index(r[0], &xs, dx)] = r[2];
    }
    let (f, unit) = match &hints.unit {
        Some(u) => (metres_per(u).ok_or_else(|| Error::input(format!("unknown unit '{u}'")))?, "m"),
        None => (1.0, "unknown"),
    };
    let heights = grid(values.into_iter().map(|v| v * f).collect(), ny, nx)?;
    Ok(Measured::single("xyz", "default", heights, (dx * f, dy * f), unit, Map::new()))
}
