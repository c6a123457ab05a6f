//! Text matrices: one row of heights per line (row = y), with or without a header.
//!
//! A header is every line before the first line of numbers. Two styles are read, and a line in
//! either may carry several pairs (`h=650 w=650`):
//! - Gwyddion's export: `# Channel: …`, `# Width: 12.34 µm`, `# Height: 5.6 µm`, `# Value units: m`,
//!   in English or German (`# Kanal:`, `# Breite:`, `# Höhe:`, `# Einheiten:` or `# Wert-Einheiten:`); the sizes
//!   and the data may have decimal commas where Gwyddion runs in a language that writes them,
//!   which it then separates by tabs (so a comma in a number of such a file is a decimal comma);
//! - `key=value` lines, as Lyncée Tec Koala writes them: `h=650 w=650` (rows, columns),
//!   `pixel size=3.69862e-007 m`, `data unit=rad`, `height conversion factor (-> m)=6.30079e-008`
//!   (stored value × factor = height in the unit in brackets).
//!
//! Keys are matched without regard to case, and a leading `#`, `%` or `;` is dropped. A header
//! line that is not understood is an error that names the line: such a header can be passed over
//! with `--skip-header N`, and the grid then described with `--pixel-size` and `--unit`.

use super::{grid, metres_per, positive, Format, Hints, Measured, UNNAMED};
use gfmd::error::{Error, Result};
use serde_json::{Map, Value};

pub(super) const FORMAT: Format = Format {
    name: "text",
    description: "text matrix, a row of heights per line (spaces, tabs, commas or semicolons), with a Gwyddion \
                  `# Key: value` or a `key=value` header (Koala), or bare (give --pixel-size and --unit)",
    extensions: &["txt", "asc", "csv", "dat"],
    detect: |b, _| std::str::from_utf8(b).is_ok(),
    read,
};

/// A value token: a number, or one of the markers instruments write for undefined points.
pub(super) fn number(token: &str) -> Result<f64> {
    let t = token.trim();
    if ["nan", "na", "-", "bad", "inf", "infinite"].iter().any(|m| t.eq_ignore_ascii_case(m)) {
        return Ok(f64::NAN);
    }
    t.parse::<f64>().map_err(|_| Error::input(format!("'{t}' is not a number")))
}

/// Whether a line is whitespace-separated numbers that each hold one comma between digits
/// ("1,5 2,5"): decimal commas, not a comma-separated row.
fn decimal_commas(line: &str) -> bool {
    let tokens: Vec<&str> = line.split_whitespace().collect();
    let one_decimal_comma = |t: &str| {
        let t = t.trim_start_matches(['-', '+']);
        t.split_once(',').is_some_and(|(a, b)| {
            !a.is_empty()
                && !b.is_empty()
                && a.bytes().all(|c| c.is_ascii_digit())
                && b.bytes().all(|c| c.is_ascii_digit() || b"eE+-".contains(&c))
                && !b.contains(',')
        })
    };
    tokens.len() >= 2 && tokens.iter().all(|t| one_decimal_comma(t))
}

/// Whether a line is Gwyddion's tab-separated numbers with decimal commas: every field a number
/// once its one comma (if any) is a point, and at least one with a comma.
fn gwyddion_commas(line: &str) -> bool {
    let fields: Vec<&str> = line.split('\t').map(str::trim).collect();
    let number_with =
        |t: &str| t.matches(',').count() <= 1 && number(&t.replacen(',', ".", 1)).is_ok();
    fields.len() >= 2
        && fields.iter().any(|t| t.contains(','))
        && fields.iter().all(|t| number_with(t))
}

pub(super) fn split(line: &str) -> impl Iterator<Item = &str> {
    line.split(|c: char| c == ',' || c == ';' || c.is_whitespace()).filter(|t| !t.is_empty())
}

/// A line of numbers, or None if any token is not one.
pub(super) fn numbers(line: &str) -> Option<Vec<f64>> {
    let v: Vec<f64> = split(line).map(number).collect::<Result<_>>().ok()?;
    (!v.is_empty()).then_some(v)
}

/// The keys a header may use, by what they say.
#[derive(Clone, Copy, PartialEq, Debug)]
enum Key {
    Columns,
    Rows,
    Width,
    Height,
    PixelSize,
    PixelSizeY,
    LateralUnit,
    ValueUnit,
    /// `height conversion factor (-> UNIT)`: stored value × factor = height in UNIT.
    HeightFactor,
    ZScale,
    Channel,
    /// Descriptive only (kept in the metadata).
    Note,
}

const KEYS: &[(&str, Key)] = &[
    ("w", Key::Columns),
    ("nx", Key::Columns),
    ("x-pixels", Key::Columns),
    ("columns", Key::Columns),
    ("h", Key::Rows),
    ("ny", Key::Rows),
    ("y-pixels", Key::Rows),
    ("rows", Key::Rows),
    ("lines", Key::Rows),
    ("width", Key::Width),
    ("x-length", Key::Width),
    ("height", Key::Height),
    ("y-length", Key::Height),
    ("pixel size", Key::PixelSize),
    ("pixel spacing", Key::PixelSize),
    ("dx", Key::PixelSize),
    ("dy", Key::PixelSizeY),
    ("x-unit", Key::LateralUnit),
    ("xy-unit", Key::LateralUnit),
    ("lateral unit", Key::LateralUnit),
    ("unit x", Key::LateralUnit),
    ("z-unit", Key::ValueUnit),
    ("value units", Key::ValueUnit),
    ("value unit", Key::ValueUnit),
    ("data unit", Key::ValueUnit),
    ("unit data", Key::ValueUnit),
    ("z-scale", Key::ZScale),
    ("channel", Key::Channel),
    // Gwyddion's export writes its keys in the language it runs in; these are German.
    ("kanal", Key::Channel),
    ("breite", Key::Width),
    ("höhe", Key::Height),
    ("einheiten", Key::ValueUnit),
    ("wert-einheiten", Key::ValueUnit),
    ("channel name", Key::Channel),
    ("title", Key::Note),
    ("comment", Key::Note),
    ("date", Key::Note),
    ("time", Key::Note),
    ("instrument", Key::Note),
    ("operator", Key::Note),
    ("sample", Key::Note),
    ("description", Key::Note),
];

fn key_of(key: &str) -> Option<Key> {
    let k = key.split_whitespace().collect::<Vec<_>>().join(" ").to_lowercase();
    if k.starts_with("height conversion factor") {
        return Some(Key::HeightFactor);
    }
    KEYS.iter().find(|(name, _)| *name == k).map(|(_, key)| *key)
}

/// `key=value key=value` or `key: value`: the pairs of one header line. Where a line has several
/// `=`, the text between two of them is the previous value and, after its last space, the next key.
fn pairs(line: &str) -> Option<Vec<(String, String)>> {
    let sep = if line.contains('=') { '=' } else { ':' };
    let parts: Vec<&str> = line.split(sep).collect();
    if parts.len() < 2 {
        return None;
    }
    if sep == ':' {
        let (k, v) = line.split_once(':')?;
        return Some(vec![(k.trim().to_string(), v.trim().to_string())]);
    }
    let mut out = Vec::new();
    let mut key = parts[0].trim().to_string();
    for (i, part) in parts[1..].iter().enumerate() {
        let last = i == parts.len() - 2;
        let (value, next) =
            if last { (part.trim(), "") } else { part.trim().rsplit_once(char::is_whitespace)? };
        out.push((key, value.trim().to_string()));
        key = next.trim().to_string();
    }
    Some(out)
}

/// `value` with the decimal comma of its leading number ("5,000 µm") made a point; a value
/// whose number has a point, or more than one comma, is left as it is.
fn decimal_point(value: &str) -> String {
    let first = value.split_whitespace().next().unwrap_or("");
    if first.matches(',').count() == 1 && !first.contains('.') {
        value.replacen(',', ".", 1)
    } else {
        value.to_string()
    }
}

/// A number with an optional unit after it: `3.69862e-007 m`, `12.34 µm`.
fn quantity(value: &str) -> Result<(f64, Option<String>)> {
    let mut parts = value.split_whitespace();
    let v = number(parts.next().unwrap_or(""))?;
    Ok((v, parts.next().map(str::to_string)))
}

fn length_factor(unit: &str, what: &str) -> Result<f64> {
    metres_per(unit).ok_or_else(|| Error::input(format!("unknown length unit '{unit}' for {what}")))
}

#[derive(Default)]
struct Header {
    columns: Option<usize>,
    rows: Option<usize>,
    width: Option<(f64, Option<String>)>,
    height: Option<(f64, Option<String>)>,
    pixel: Option<(f64, Option<String>)>,
    pixel_y: Option<(f64, Option<String>)>,
    lateral_unit: Option<String>,
    value_unit: Option<String>,
    /// Factor and the unit it converts to.
    height_factor: Option<(f64, String)>,
    z_scale: Option<f64>,
    channel: Option<String>,
    /// Whether the header is Gwyddion's (`#` lines): its values are in metres unless it says.
    gwyddion: bool,
    metadata: Map<String, Value>,
}

impl Header {
    fn take(&mut self, number_of_line: usize, line: &str) -> Result<()> {
        let stripped = line.trim_start_matches(['#', '%', ';']).trim();
        if stripped.is_empty() {
            return Ok(());
        }
        self.gwyddion |= line.starts_with('#');
        let not_understood = |why: &str| {
            Error::input(format!(
                "line {number_of_line}: header line '{line}' {why}; known keys: {}, height conversion factor (-> UNIT). \
                 Pass over a header with --skip-header N and give --pixel-size and --unit",
                KEYS.iter().map(|(k, _)| *k).collect::<Vec<_>>().join(", ")
            ))
        };
        let pairs =
            pairs(stripped).ok_or_else(|| not_understood("is not `key=value` or `key: value`"))?;
        for (key, value) in pairs {
            // Gwyddion writes the sizes with the decimal separator of its language.
            let size = if line.starts_with('#') { decimal_point(&value) } else { value.clone() };
            let which = key_of(&key)
                .ok_or_else(|| not_understood(&format!("has the unknown key '{key}'")))?;
            let bad = |e: Error| Error::input(format!("line {number_of_line}: {key}: {e}"));
            let count = |v: &str| {
                v.trim()
                    .parse::<usize>()
                    .map_err(|_| bad(Error::input(format!("'{v}' is not a whole number"))))
            };
            match which {
                Key::Columns => self.columns = Some(count(&value)?),
                Key::Rows => self.rows = Some(count(&value)?),
                Key::Width => self.width = Some(quantity(&size).map_err(bad)?),
                Key::Height => self.height = Some(quantity(&size).map_err(bad)?),
                Key::PixelSize => self.pixel = Some(quantity(&size).map_err(bad)?),
                Key::PixelSizeY => self.pixel_y = Some(quantity(&size).map_err(bad)?),
                Key::LateralUnit => self.lateral_unit = Some(value.clone()),
                Key::ValueUnit => self.value_unit = Some(value.clone()),
                Key::HeightFactor => {
                    let unit = key
                        .split_once("->")
                        .map(|(_, u)| u.trim_end_matches(')').trim().to_string())
                        .unwrap_or_else(|| "m".into());
                    self.height_factor = Some((number(&value).map_err(bad)?, unit));
                }
                Key::ZScale => self.z_scale = Some(number(&value).map_err(bad)?),
                Key::Channel => self.channel = Some(value.clone()),
                Key::Note => {}
            }
            self.metadata.insert(key, Value::String(value));
        }
        Ok(())
    }

    /// Metres per lateral length as given (its own unit, else the header's lateral unit, else
    /// --unit, else the value unit if it is a length).
    fn lateral(&self, q: &(f64, Option<String>), hints: &Hints, what: &str) -> Result<f64> {
        let unit =
            q.1.clone()
                .or_else(|| self.lateral_unit.clone())
                .or_else(|| hints.unit.clone())
                .or_else(|| self.value_unit.clone());
        let f = match unit {
            Some(u) => length_factor(&u, what)?,
            None if self.gwyddion => 1.0,
            None => {
                return Err(Error::input(format!(
                    "the header gives {what} without a unit: give --unit"
                )))
            }
        };
        Ok(positive(q.0, what)? * f)
    }

    /// The pixel size along x and y: --pixel-size (in --unit), else the header's pixel size,
    /// else its width and height over the grid.
    fn pixel_size(&self, hints: &Hints, nx: usize, ny: usize) -> Result<(f64, f64)> {
        if let Some(d) = hints.pixel_size {
            let f = hints
                .unit
                .as_deref()
                .map(|u| length_factor(u, "--unit"))
                .transpose()?
                .unwrap_or(1.0);
            let d = positive(d, "--pixel-size")? * f;
            Ok((d, d))
        } else if let Some(p) = &self.pixel {
            let dx = self.lateral(p, hints, "the pixel size")?;
            let dy = self.pixel_y.as_ref().map(|q| self.lateral(q, hints, "the y pixel size"));
            Ok((dx, dy.transpose()?.unwrap_or(dx)))
        } else if let (Some(w), Some(h)) = (&self.width, &self.height) {
            Ok((
                self.lateral(w, hints, "Width")? / nx as f64,
                self.lateral(h, hints, "Height")? / ny as f64,
            ))
        } else {
            Err(Error::input(
                "the file carries no pixel size (no header with one): give --pixel-size and --unit",
            ))
        }
    }

    /// Metres per stored value, or None when the values are in no known length unit.
    fn height_scale(&self, hints: &Hints) -> Result<Option<f64>> {
        if let Some((f, unit)) = &self.height_factor {
            return Ok(Some(f * length_factor(unit, "the height conversion factor")?));
        }
        let z = self.z_scale.unwrap_or(1.0);
        match (&self.value_unit, &hints.unit) {
            (_, Some(u)) => Ok(Some(z * length_factor(u, "--unit")?)),
            (Some(u), None) => match metres_per(u) {
                Some(f) => Ok(Some(z * f)),
                None => Err(Error::input(format!(
                    "the values are in '{u}', not a length, and the header has no height conversion factor: give --unit if they are lengths"
                ))),
            },
            (None, None) if self.gwyddion => Ok(Some(z)),
            (None, None) => Ok(None),
        }
    }
}

/// The rows of numbers, kept as one vector (row after row) with their width: a row of one
/// short number costs no vector of its own.
struct Rows {
    values: Vec<f64>,
    nx: usize,
    ny: usize,
}

/// How the data's numbers are written: decimal points, with commas as separators where they
/// appear, or decimal commas (Gwyddion's export in a locale that writes them, such as German,
/// with "Use dot as decimal separator" off), the numbers then separated by whitespace only.
#[derive(Clone, Copy, PartialEq)]
enum Decimal {
    Point,
    Comma,
}

impl Rows {
    /// Append one line of numbers; a line of another width than the first is refused.
    fn push(&mut self, line: &str, decimal: Decimal, number_of_line: usize) -> Result<()> {
        let before = self.values.len();
        let at = |e: Error| Error::input(format!("line {number_of_line}: {e}"));
        match decimal {
            Decimal::Point => {
                for t in split(line) {
                    self.values.push(number(t).map_err(at)?);
                }
            }
            Decimal::Comma => {
                for t in line.split_whitespace() {
                    self.values.push(number(&t.replacen(',', ".", 1)).map_err(at)?);
                }
            }
        }
        let n = self.values.len() - before;
        if self.ny == 0 {
            self.nx = n;
        } else if n != self.nx {
            return Err(Error::input(format!(
                "matrix rows differ in length: row {} has {n} values, the first {}",
                self.ny + 1,
                self.nx
            )));
        }
        self.ny += 1;
        Ok(())
    }
}

/// The header and the rows of numbers of a text matrix.
fn parse(s: &str, hints: &Hints) -> Result<(Header, Rows)> {
    let mut header = Header::default();
    let mut rows = Rows { values: Vec::new(), nx: 0, ny: 0 };
    let mut decimal = Decimal::Point;
    for (i, line) in s.lines().enumerate().skip(hints.skip_header.unwrap_or(0)) {
        let line = line.trim();
        if line.is_empty() {
            continue;
        }
        if header.gwyddion && decimal == Decimal::Point && gwyddion_commas(line) {
            decimal = Decimal::Comma;
        } else if decimal == Decimal::Point && decimal_commas(line) {
            return Err(Error::input(format!(
                "line {}: '{line}' looks like numbers with decimal commas, which would be read as separators: write decimal points (e.g. tr , .)",
                i + 1
            )));
        }
        if rows.ny == 0 && decimal == Decimal::Point && numbers(line).is_none() {
            if hints.skip_header.is_some() {
                return Err(Error::input(format!(
                    "line {}: '{line}' is not a row of numbers (after --skip-header)",
                    i + 1
                )));
            }
            header.take(i + 1, line)?;
            continue;
        }
        rows.push(line, decimal, i + 1)?;
    }
    if rows.ny == 0 {
        return Err(Error::input("the file holds no rows of numbers"));
    }
    for (what, want, got) in [("columns", header.columns, rows.nx), ("rows", header.rows, rows.ny)]
    {
        if want.is_some_and(|w| w != got) {
            return Err(Error::input(format!(
                "the header promises {} {what}, the data have {got}",
                want.unwrap_or(0)
            )));
        }
    }
    Ok((header, rows))
}

fn read(bytes: &[u8], hints: &Hints) -> Result<Measured> {
    let s = std::str::from_utf8(bytes)
        .map_err(|_| Error::input("not text (bytes that are not UTF-8)"))?;
    let (header, mut rows) = parse(s, hints)?;
    let (nx, ny) = (rows.nx, rows.ny);
    let z = header.height_scale(hints)?;
    let (dx, dy) = header.pixel_size(hints, nx, ny)?;
    let (scale, unit) = match z {
        Some(f) => (f, "m"),
        None => (1.0, "unknown"),
    };
    rows.values.iter_mut().for_each(|v| *v *= scale);
    let heights = grid(rows.values, ny, nx)?;
    let name = header.channel.as_deref().unwrap_or(UNNAMED);
    Ok(Measured::single("text", name, heights, (dx, dy), unit, header.metadata))
}
