//! Text exports that hold one stylus profile (a line scan), recognised so that they are refused
//! with what they are instead of being read as a matrix: the HFM profile export (`X;Y;valid`
//! columns) and the Bruker Dektak CSV export (`Scan Parameters` … `Scan Data`).

use super::{Format, Measured};
use gfmd::error::{Error, Result};

pub(super) const FORMAT: Format = Format {
    name: "profile",
    description: "line-scan text exports (HFM X;Y;valid, Dektak CSV): refused, not 2-D maps",
    extensions: &["hfm", "csv"],
    detect: |b, _| kind(b).is_some(),
    read: |b, _| refuse(b),
};

/// Which profile export the text is, from its first line.
fn kind(b: &[u8]) -> Option<&'static str> {
    let first = b.split(|c| *c == b'\n').next()?;
    let first = String::from_utf8_lossy(first);
    match first.trim() {
        "X;Y;valid" => Some("an HFM profile export (X;Y;valid columns)"),
        "Scan Parameters" if contains_line(b, "Scan Data") => Some("a Bruker Dektak CSV export"),
        _ => None,
    }
}

fn contains_line(b: &[u8], line: &str) -> bool {
    b.split(|c| *c == b'\n').any(|l| String::from_utf8_lossy(l).trim() == line)
}

fn refuse(b: &[u8]) -> Result<Measured> {
    let what = kind(b).ok_or_else(|| Error::input("not a known line-scan text export"))?;
    // The points: lines after the header that start with a number.
    let points = b
        .split(|c| *c == b'\n')
        .filter(|l| {
            let l = String::from_utf8_lossy(l);
            let field = l.split([';', ',']).next().unwrap_or("").trim().to_string();
            !field.is_empty() && field.parse::<f64>().is_ok()
        })
        .count();
    Err(Error::input(format!(
        "this is {what}: it holds a line scan of {points} points (a stylus profile), not a 2-D \
         map; gfmd needs an areal topography"
    )))
}
