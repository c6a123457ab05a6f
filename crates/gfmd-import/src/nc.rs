//! NetCDF classic (CDF-1, CDF-2 and CDF-5), as SurfaceTopography writes topographies.

use super::bytes::{dims, Bytes, Number, Order};
use super::limits;
use super::{grid, metres_per, positive, Format, Hints, Measured, UNNAMED};
use gfmd::error::{Error, Result};
use serde_json::{Map, Value};

pub(super) const FORMAT: Format = Format {
    name: "nc",
    description: "NetCDF classic (CDF-1, -2, -5) with a 2-D variable `heights`",
    extensions: &["nc"],
    detect: |b, ext| {
        (b.len() > 3 && b.starts_with(b"CDF") && matches!(b[3], 1 | 2 | 5))
            || (b.starts_with(HDF5) && matches!(ext, "nc" | "nc4" | "cdf" | "netcdf"))
    },
    read: nc,
};

/// The signature of HDF5, the container of NetCDF-4.
const HDF5: &[u8] = b"\x89HDF\r\n\x1a\n";

/// An attribute's values: text (NC_CHAR) or numbers.
#[derive(Clone, Debug)]
enum Attr {
    Text(String),
    Numbers(Vec<f64>),
    /// More than [`MAX_ATTR_NUMBERS`] numbers: only their count is kept.
    Many(usize),
}

/// Numbers of one attribute kept at most: an attribute of bytes costs 8 times its size as
/// float64s, so a long one is recorded by its count.
const MAX_ATTR_NUMBERS: usize = 4096;

impl Attr {
    fn text(&self) -> Option<&str> {
        match self {
            Attr::Text(s) => Some(s),
            Attr::Numbers(_) | Attr::Many(_) => None,
        }
    }
    fn number(&self) -> Option<f64> {
        match self {
            Attr::Numbers(v) if v.len() == 1 => Some(v[0]),
            Attr::Text(s) => s.trim().parse().ok(),
            Attr::Numbers(_) | Attr::Many(_) => None,
        }
    }
    fn json(&self) -> Value {
        match self {
            Attr::Text(s) => Value::String(s.clone()),
            Attr::Numbers(v) if v.len() == 1 => Value::from(v[0]),
            Attr::Numbers(v) => Value::from(v.clone()),
            Attr::Many(n) => Value::String(format!("{n} numbers (not kept)")),
        }
    }
}

/// One variable of the header.
struct Var {
    name: String,
    dims: Vec<usize>,
    attrs: Vec<(String, Attr)>,
    kind: Option<Number>,
    vsize: u64,
    begin: u64,
}

impl Var {
    fn attr(&self, names: &[&str]) -> Option<&Attr> {
        names.iter().find_map(|n| self.attrs.iter().find(|(k, _)| k == n).map(|(_, a)| a))
    }
}

/// The header of a classic file, read in order from offset 4.
struct Header {
    /// Where the header ends: every variable's data lie at or after it.
    end: usize,
    numrecs: u64,
    dims: Vec<(String, u64)>,
    attrs: Vec<(String, Attr)>,
    vars: Vec<Var>,
}

/// The header's layout: CDF-5 widens counts and lengths to 64 bits, CDF-2 and CDF-5 widen
/// data offsets.
#[derive(Clone, Copy, PartialEq)]
enum Layout {
    /// CDF-1: 32-bit counts and offsets.
    Classic,
    /// CDF-2: 32-bit counts, 64-bit offsets.
    Offset64,
    /// CDF-5: 64-bit counts and offsets.
    Data64,
}

/// The header read in order through the file's bytes, in its layout.
struct HeaderReader<'a> {
    b: Bytes<'a>,
    layout: Layout,
}

impl HeaderReader<'_> {
    /// A count or a length as stored: 64 bits in CDF-5, else 32.
    fn stored_count(&mut self) -> Result<i64> {
        match self.layout {
            Layout::Data64 => self.b.i64(),
            Layout::Classic | Layout::Offset64 => Ok(self.b.i32()? as i64),
        }
    }
    /// A data offset: 32 bits in CDF-1, else 64.
    fn offset(&mut self) -> Result<i64> {
        match self.layout {
            Layout::Classic => Ok(self.b.i32()? as i64),
            Layout::Offset64 | Layout::Data64 => self.b.i64(),
        }
    }
    /// A count or a length (NON_NEG).
    fn non_neg(&mut self) -> Result<u64> {
        let v = self.stored_count()?;
        u64::try_from(v).map_err(|_| Error::input(format!("NetCDF header: negative count {v}")))
    }
    /// A count that is bounded by the bytes left (each item takes at least `least` bytes).
    fn count(&mut self, least: usize) -> Result<usize> {
        let n = self.non_neg()?;
        let (pos, size) = (self.b.pos, self.b.size());
        let left = (size - pos.min(size)) / least.max(1);
        usize::try_from(n).ok().filter(|n| *n <= left).ok_or_else(|| {
            Error::input(format!(
                "NetCDF header: {n} items at offset {pos} cannot fit the file's {size} bytes"
            ))
        })
    }
    /// `n` bytes, then the padding to a multiple of 4.
    fn padded(&mut self, n: usize) -> Result<&[u8]> {
        let s = self.b.take(n)?;
        // The padding may run past the end of the file: the next read reports it.
        self.b.pos += n.div_ceil(4) * 4 - n;
        Ok(s)
    }
    fn name(&mut self) -> Result<String> {
        let n = self.count(1)?;
        Ok(String::from_utf8_lossy(self.padded(n)?).into_owned())
    }
    /// A list's tag and element count; ABSENT (zero tag, zero count) is an empty list.
    fn list(&mut self, tag: i32, what: &str) -> Result<usize> {
        let t = self.b.i32()?;
        let n = self.count(4)?;
        if t == 0 && n == 0 {
            return Ok(0);
        }
        if t != tag {
            return Err(Error::input(format!(
                "NetCDF header: expected the {what} list (tag {tag}), found tag {t}"
            )));
        }
        Ok(n)
    }
    fn attrs(&mut self) -> Result<Vec<(String, Attr)>> {
        let n = self.list(12, "attribute")?;
        let mut out = Vec::new();
        for _ in 0..n {
            let name = self.name()?;
            let t = self.b.i32()?;
            let count = self.count(1)?;
            let value = if t == 2 {
                let text: String = self.padded(count)?.iter().map(|&c| c as char).collect();
                Attr::Text(text.trim_end_matches('\0').to_string())
            } else {
                let kind = nc_type(t)?;
                let bytes = count
                    .checked_mul(kind.size())
                    .ok_or_else(|| Error::input("NetCDF attribute size overflows"))?;
                let mut values = self.b.at(self.b.pos);
                self.padded(bytes)?;
                if count > MAX_ATTR_NUMBERS {
                    Attr::Many(count)
                } else {
                    Attr::Numbers(values.numbers(count, kind)?)
                }
            };
            out.push((name, value));
        }
        Ok(out)
    }
    fn header(&mut self) -> Result<Header> {
        let numrecs = self.stored_count()?;
        // STREAMING (all bits set) leaves the number of records unknown.
        let numrecs = u64::try_from(numrecs).map_err(|_| {
            Error::input("NetCDF file written as a stream (numrecs unknown): not read")
        })?;
        let n = self.list(10, "dimension")?;
        let mut dims = Vec::new();
        for _ in 0..n {
            let name = self.name()?;
            dims.push((name, self.non_neg()?));
        }
        let attrs = self.attrs()?;
        let n = self.list(11, "variable")?;
        let mut vars = Vec::new();
        for _ in 0..n {
            let name = self.name()?;
            let rank = self.count(4)?;
            let mut ids = Vec::new();
            for _ in 0..rank {
                let id = self.non_neg()?;
                ids.push(usize::try_from(id).ok().filter(|i| *i < dims.len()).ok_or_else(
                    || Error::input(format!("NetCDF variable {name}: no dimension {id}")),
                )?);
            }
            let attrs = self.attrs()?;
            let t = self.b.i32()?;
            let kind = if t == 2 { None } else { Some(nc_type(t)?) };
            let vsize = self.non_neg()?;
            let begin = self.offset()?;
            let begin = u64::try_from(begin)
                .map_err(|_| Error::input(format!("NetCDF variable {name}: negative offset")))?;
            vars.push(Var { name, dims: ids, attrs, kind, vsize, begin });
        }
        Ok(Header { end: self.b.pos, numrecs, dims, attrs, vars })
    }
}

/// The number type of an nc_type code (NC_CHAR excepted).
fn nc_type(t: i32) -> Result<Number> {
    Ok(match t {
        1 => Number::I8,
        3 => Number::I16,
        4 => Number::I32,
        5 => Number::F32,
        6 => Number::F64,
        7 => Number::U8,
        8 => Number::U16,
        9 => Number::U32,
        10 => Number::I64,
        11 => Number::U64,
        t => return Err(Error::input(format!("NetCDF type {t} is not known"))),
    })
}

impl Header {
    fn var(&self, name: &str) -> Option<&Var> {
        self.vars.iter().find(|v| v.name == name)
    }
    fn is_record(&self, v: &Var) -> bool {
        v.dims.first().is_some_and(|&d| self.dims[d].1 == 0)
    }
    /// The lengths of a variable's dimensions, the record dimension as the number of records.
    fn shape(&self, v: &Var) -> Vec<u64> {
        v.dims
            .iter()
            .map(|&d| if self.dims[d].1 == 0 { self.numrecs } else { self.dims[d].1 })
            .collect()
    }
    /// Every value of `v` (shape `shape`, C order), as f64, read from `bytes`.
    fn values(&self, e: &Bytes, v: &Var, shape: &[usize]) -> Result<Vec<f64>> {
        let kind = v.kind.ok_or_else(|| {
            Error::input(format!("NetCDF variable {} holds text, not numbers", v.name))
        })?;
        let count = shape.iter().try_fold(1usize, |a, &n| a.checked_mul(n));
        let count = count.ok_or_else(|| Error::input("NetCDF variable size overflows"))?;
        let begin =
            usize::try_from(v.begin).map_err(|_| Error::input("NetCDF offset beyond the file"))?;
        if begin < self.end {
            return Err(Error::input(format!(
                "NetCDF variable {}: its data offset {begin} lies in the header, which ends at \
                 {}: corrupt file",
                v.name, self.end
            )));
        }
        if !self.is_record(v) {
            return e.at(begin).numbers(count, kind);
        }
        // Record variables: one slab per record, the records of all record variables interleaved.
        let slab = shape[1..].iter().product::<usize>();
        let records: Vec<&Var> = self.vars.iter().filter(|w| self.is_record(w)).collect();
        let recsize = if records.len() == 1 {
            (slab * kind.size()) as u64
        } else {
            records.iter().map(|w| w.vsize).sum()
        };
        let recsize =
            usize::try_from(recsize).map_err(|_| Error::input("NetCDF record size overflows"))?;
        if recsize < slab * kind.size() {
            return Err(Error::input(format!(
                "NetCDF records of {recsize} bytes cannot hold {}'s {slab} values",
                v.name
            )));
        }
        // The last record's end bounds every read: check it before allocating.
        let last = (shape[0].max(1) - 1)
            .checked_mul(recsize)
            .and_then(|o| o.checked_add(begin))
            .ok_or_else(|| Error::input("NetCDF record offsets overflow"))?;
        e.at(last).take(slab * kind.size())?;
        let mut out = Vec::with_capacity(count);
        for r in 0..shape[0] {
            out.extend(e.at(begin + r * recsize).numbers(slab, kind)?);
        }
        Ok(out)
    }
}

/// NetCDF classic, as its public format specification describes it: "CDF" and a version byte,
/// the number of records, the dimensions, the global attributes and the variables (name,
/// dimensions, attributes, type, size, offset), all big-endian; the data at each variable's
/// offset, C order. As SurfaceTopography writes a topography: the variable `heights` (dimensions
/// x, y), the variables `x` and `y` whose attribute `length` is the physical size and `unit`
/// its unit, `heights:unit`, an optional `mask` variable (non-zero: undefined) and a global
/// attribute `json` of metadata. `_FillValue` / `missing_value` mark undefined points and
/// `scale_factor` / `add_offset` apply.
pub fn nc(bytes: &[u8], hints: &Hints) -> Result<Measured> {
    if bytes.starts_with(HDF5) {
        return Err(Error::input(
            "is a NetCDF-4 file, which is HDF5-based: not read; convert it to the classic format \
             with `nccopy -k classic IN.nc OUT.nc` (netCDF's command-line tools) and read that",
        ));
    }
    if !(bytes.len() > 3 && bytes.starts_with(b"CDF")) {
        return Err(Error::input("not a NetCDF classic file: no 'CDF' signature"));
    }
    let version = bytes[3];
    if !matches!(version, 1 | 2 | 5) {
        return Err(Error::input(format!(
            "NetCDF classic version {version} is not known (1, 2 and 5 are)"
        )));
    }
    let layout = match version {
        1 => Layout::Classic,
        2 => Layout::Offset64,
        _ => Layout::Data64,
    };
    let e = Bytes::with_order(bytes, Order::Big);
    let head = HeaderReader { b: e.at(4), layout }.header()?;
    if head.dims.iter().any(|(n, _)| n == "n") && head.dims.iter().all(|(n, _)| n != "y") {
        return Err(Error::input("holds a non-uniform line scan (dimension n), not a 2-D map"));
    }
    let names = || head.vars.iter().map(|v| v.name.as_str()).collect::<Vec<_>>().join(", ");
    let h = head.var("heights").ok_or_else(|| {
        Error::input(format!(
            "NetCDF file without a variable 'heights' (its variables: {}); the reader takes \
             the topography from 'heights'",
            names()
        ))
    })?;
    let (d0, d1) = map_dims(&head.shape(h))?;
    // Dimensions named (y, x): the first index is y; else, as SurfaceTopography writes them,
    // the first index is x.
    let dim_name = |k: usize| head.dims[h.dims[k]].0.as_str();
    let y_first = dim_name(0) == "y" && dim_name(1) == "x";
    let (nx, ny) = if y_first { (d1, d0) } else { (d0, d1) };
    let s = scales(&head, h, (nx, ny), hints)?;
    let heights = heights(&head, &e, h, (d0, d1), y_first, &s)?;
    let meta = metadata(&head, version, &s);
    let heights = grid(heights, ny, nx)?;
    Ok(Measured::single("nc", UNNAMED, heights, (s.dx, s.dy), &s.unit, meta))
}

/// The grid of a 2-D `heights`; a line scan or more dimensions are refused.
fn map_dims(shape: &[u64]) -> Result<(usize, usize)> {
    match shape {
        [a, b] => dims(*a, *b),
        [n] => Err(Error::input(format!(
            "holds a line scan of {n} points ('heights' has one dimension), not a 2-D map"
        ))),
        s => Err(Error::input(format!(
            "'heights' has {} dimensions {s:?}, not the two of a map",
            s.len()
        ))),
    }
}

/// The pixel size and height factor to metres (where every unit is a length), and the units as
/// the file gives them.
struct Scales {
    dx: f64,
    dy: f64,
    /// Factor from stored (scaled, offset) heights to `unit`.
    fz: f64,
    unit: String,
    x_unit: Option<String>,
    y_unit: Option<String>,
    z_unit: Option<String>,
}

fn scales(head: &Header, h: &Var, (nx, ny): (usize, usize), hints: &Hints) -> Result<Scales> {
    let unit_of = |v: Option<&Var>| {
        v.and_then(|v| v.attr(&["unit", "units", "length_unit"]))
            .and_then(Attr::text)
            .map(|s| s.trim().to_string())
            .filter(|s| !s.is_empty())
    };
    let (xv, yv) = (head.var("x"), head.var("y"));
    let x_unit = unit_of(xv).or_else(|| hints.unit.clone());
    let y_unit = unit_of(yv).or_else(|| x_unit.clone());
    // Heights without a unit of their own are in the lateral one (as SurfaceTopography reads).
    let z_unit = unit_of(Some(h)).or_else(|| x_unit.clone());
    let length = |v: Option<&Var>, n: usize, axis: &str| -> Result<f64> {
        match v.and_then(|v| v.attr(&["length"])).and_then(Attr::number) {
            Some(l) => Ok(positive(l, &format!("{axis}:length"))? / n as f64),
            None => hints.pixel_size.map(|p| positive(p, "--pixel-size")).unwrap_or_else(|| {
                Err(Error::input(format!(
                    "NetCDF file without the physical size ({axis}:length); give --pixel-size \
                     (and --unit)"
                )))
            }),
        }
    };
    let (dx, dy) = (length(xv, nx, "x")?, length(yv, ny, "y")?);
    let f = |u: &Option<String>| u.as_deref().and_then(metres_per);
    let (dx, dy, fz, unit) = match (f(&x_unit), f(&y_unit), f(&z_unit)) {
        (Some(fx), Some(fy), Some(fz)) => (dx * fx, dy * fy, fz, "m".to_string()),
        _ => (dx, dy, 1.0, z_unit.clone().unwrap_or_else(|| "unknown".into())),
    };
    Ok(Scales { dx, dy, fz, unit, x_unit, y_unit, z_unit })
}

/// The heights in rows of x, undefined where `mask` is non-zero or a value is the fill value
/// (or not finite), `scale_factor` and `add_offset` applied.
fn heights(
    head: &Header,
    e: &Bytes,
    h: &Var,
    (d0, d1): (usize, usize),
    y_first: bool,
    s: &Scales,
) -> Result<Vec<f64>> {
    let mask = head.var("mask");
    if mask.is_some_and(|m| head.shape(m) != head.shape(h)) {
        return Err(Error::input("NetCDF 'mask' does not have the shape of 'heights'"));
    }
    let copies = if mask.is_some() { 3 } else { 2 };
    limits::require(limits::grid_bytes(d0, d1, 8 * copies), &format!("a {d0}x{d1} NetCDF map"))?;
    let values = head.values(e, h, &[d0, d1])?;
    let mask = mask.map(|m| head.values(e, m, &[d0, d1])).transpose()?;
    let fill = h.attr(&["_FillValue", "missing_value"]).and_then(Attr::number);
    let scale = h.attr(&["scale_factor"]).and_then(Attr::number).unwrap_or(1.0);
    let offset = h.attr(&["add_offset"]).and_then(Attr::number).unwrap_or(0.0);
    let (nx, ny) = if y_first { (d1, d0) } else { (d0, d1) };
    let mut out = Vec::with_capacity(nx * ny);
    for y in 0..ny {
        for x in 0..nx {
            let k = if y_first { y * nx + x } else { x * ny + y };
            let v = values[k];
            let masked = mask.as_ref().is_some_and(|m| m[k] != 0.0);
            out.push(if masked || Some(v) == fill {
                f64::NAN
            } else {
                (v * scale + offset) * s.fz
            });
        }
    }
    Ok(out)
}

/// The global attributes (those of the `json` attribute merged in), periodicity and units.
fn metadata(head: &Header, version: u8, s: &Scales) -> Map<String, Value> {
    let mut meta = Map::new();
    meta.insert("netcdf_version".into(), Value::from(version));
    for (k, a) in &head.attrs {
        if k == "json" {
            if let Some(Value::Object(m)) = a.text().and_then(|t| serde_json::from_str(t).ok()) {
                meta.extend(m);
                continue;
            }
        }
        meta.insert(k.clone(), a.json());
    }
    if let Some(p) = head.var("x").and_then(|v| v.attr(&["periodic"])).and_then(Attr::number) {
        meta.insert("periodic".into(), Value::Bool(p != 0.0));
    }
    for (k, u) in [("x_unit", &s.x_unit), ("y_unit", &s.y_unit), ("height_unit", &s.z_unit)] {
        if let Some(u) = u {
            meta.insert(k.into(), Value::String(u.clone()));
        }
    }
    meta
}
