//! Fields on disk: `.npy` arrays (float64 heights and pressures, uint32 labels) with an optional
//! JSON sidecar `NAME.json` beside `NAME.npy` that carries the grid spacing, unit, periodicity and
//! provenance. Every write goes to a temporary file in the target folder and is renamed into
//! place, so an interrupted or failed tool never leaves a half-written output behind.

use crate::error::{Error, Result};
use crate::output::is_stdio;
pub use crate::output::{atomic_write, check_writable, Commit};
use crate::rows::{RowValue, Rows};
use ndarray::Array2;
use ndarray_npy::WriteNpyExt;
use serde::{Deserialize, Serialize};
use serde_json::{Map, Value};
use std::fs::File;
use std::io::{BufReader, Read, Seek, SeekFrom, Write};
use std::path::{Path, PathBuf};

/// Metadata that travels with a field. Unknown keys are kept and passed on.
#[derive(Serialize, Deserialize, Clone, Debug, PartialEq)]
pub struct Sidecar {
    /// Node spacing along x, in `unit`; default 1 (lattice units, a = 1).
    #[serde(default = "one")]
    pub dx: f64,
    /// Node spacing along y, in `unit`; default 1.
    #[serde(default = "one")]
    pub dy: f64,
    /// Unit of dx, dy and of the heights: "a" (lattice units) or a length unit such as "m".
    #[serde(default = "lattice_unit")]
    pub unit: String,
    /// Whether the field wraps around (a generated surface); false for a measured patch with
    /// open edges, solved with a free boundary. Default true.
    #[serde(default = "yes")]
    pub periodic: bool,
    /// Grid size as written; checked against the array on reading.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub nx: Option<usize>,
    /// Number of rows as written; checked against the array on reading, like `nx`.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub ny: Option<usize>,
    /// One entry per tool that produced or transformed the field, keyed by tool name.
    #[serde(default, skip_serializing_if = "Map::is_empty")]
    pub provenance: Map<String, Value>,
    /// Every other key of the sidecar, kept as read and written back unchanged.
    #[serde(flatten)]
    pub extra: Map<String, Value>,
}

fn one() -> f64 {
    1.0
}
fn yes() -> bool {
    true
}
fn lattice_unit() -> String {
    "a".to_string()
}

impl Default for Sidecar {
    fn default() -> Self {
        Sidecar {
            dx: 1.0,
            dy: 1.0,
            unit: lattice_unit(),
            periodic: true,
            nx: None,
            ny: None,
            provenance: Map::new(),
            extra: Map::new(),
        }
    }
}

impl Sidecar {
    /// The sidecar of an nx × ny field in lattice units: a = 1, periodic, no provenance.
    pub fn lattice(nx: usize, ny: usize) -> Self {
        Sidecar { nx: Some(nx), ny: Some(ny), ..Default::default() }
    }
    /// Record what `tool` did, keeping what earlier tools recorded.
    pub fn record(&mut self, tool: &str, what: Value) {
        self.provenance.insert(tool.to_string(), what);
    }
}

/// A 2D float64 field, shape (ny, nx), row = y, with its metadata.
#[derive(Clone, Debug)]
pub struct Field {
    /// The values (heights, pressures…), shape (ny, nx), row = y.
    pub data: Array2<f64>,
    /// The sidecar: spacing, unit, periodicity, provenance.
    pub meta: Sidecar,
}

impl Field {
    /// A field of these values; the sidecar's `nx`, `ny` are set from the array's shape.
    pub fn new(data: Array2<f64>, mut meta: Sidecar) -> Self {
        meta.ny = Some(data.nrows());
        meta.nx = Some(data.ncols());
        Field { data, meta }
    }
    /// Number of columns (nodes along x).
    pub fn nx(&self) -> usize {
        self.data.ncols()
    }
    /// The grid of the field: its shape, the sidecar's spacing and periodicity.
    pub fn grid(&self) -> crate::grid::Grid {
        crate::grid::Grid::of(&self.meta, self.nx(), self.ny())
    }
    /// Number of rows (nodes along y).
    pub fn ny(&self) -> usize {
        self.data.nrows()
    }
    /// Refuse a field with NaN or infinite values, saying how many and where the first is.
    pub fn require_finite(&self, path: &Path) -> Result<()> {
        let mut check = FiniteCheck::default();
        for (y, row) in self.data.rows().into_iter().enumerate() {
            match row.as_slice() {
                Some(values) => check.row(y, values),
                None => check.row(y, &row.to_vec()),
            }
        }
        check.result(path)
    }
}

/// The undefined (NaN or infinite) values of a field, counted row by row: the refusal of
/// [`Field::require_finite`] for a field that is read one row at a time.
#[derive(Clone, Debug, Default)]
pub struct FiniteCheck {
    count: usize,
    /// (row, column, value) of the first.
    first: Option<(usize, usize, f64)>,
}

impl FiniteCheck {
    /// Count the undefined values of row `y`.
    pub fn row(&mut self, y: usize, values: &[f64]) {
        if values.iter().fold(true, |ok, v| ok & v.is_finite()) {
            return;
        }
        for (x, v) in values.iter().enumerate().filter(|(_, v)| !v.is_finite()) {
            self.count += 1;
            self.first.get_or_insert((y, x, *v));
        }
    }

    /// Whether an undefined value has been counted.
    pub fn found(&self) -> bool {
        self.first.is_some()
    }

    /// The refusal of the field at `path` if it has undefined values: how many, and where the
    /// first is.
    pub fn result(&self, path: &Path) -> Result<()> {
        match self.first {
            None => Ok(()),
            Some((y, x, v)) => Err(Error::input_at(
                format!(
                    "{} undefined (NaN or infinite) values, the first {v} at row {y}, column {x}; \
                     fill them first (import-surface --fill)",
                    self.count
                ),
                path,
            )),
        }
    }
}

/// `surf.npy` → `surf.json`.
pub fn sidecar_path(npy: &Path) -> PathBuf {
    npy.with_extension("json")
}

/// Read the sidecar next to `npy`, or the defaults (lattice units, periodic) when there is none.
pub fn read_sidecar(npy: &Path) -> Result<Sidecar> {
    if is_stdio(npy) {
        return Ok(Sidecar::default());
    }
    let side = sidecar_path(npy);
    if !side.exists() {
        return Ok(Sidecar::default());
    }
    let text =
        std::fs::read_to_string(&side).map_err(|e| Error::io("cannot read sidecar", &side, e))?;
    let meta: Sidecar = serde_json::from_str(&text)
        .map_err(|e| Error::input_at(format!("sidecar is not valid JSON metadata: {e}"), &side))?;
    check_spacing(&meta).map_err(|e| e.at(&side))?;
    Ok(meta)
}

/// The node spacings a field may have: squares and inverse squares of dx and dy (in spectra,
/// slopes, areas) stay finite and normal within this range.
pub const SPACING_RANGE: (f64, f64) = (1e-100, 1e100);

/// Refuse a sidecar whose dx or dy is not within [`SPACING_RANGE`].
pub fn check_spacing(meta: &Sidecar) -> Result<()> {
    let (low, high) = SPACING_RANGE;
    let ok = |d: f64| (low..=high).contains(&d);
    if ok(meta.dx) && ok(meta.dy) {
        return Ok(());
    }
    Err(Error::input(format!(
        "pixel size must lie in {low:e} ..= {high:e} (in its unit), got dx = {:e}, dy = {:e}",
        meta.dx, meta.dy
    )))
}

pub(crate) fn check_shape(meta: &Sidecar, ny: usize, nx: usize, npy: &Path) -> Result<()> {
    if meta.nx.is_some_and(|n| n != nx) || meta.ny.is_some_and(|n| n != ny) {
        return Err(Error::input_at(
            format!(
                "array is {ny}x{nx} (rows x columns) but its sidecar {} says {}x{}",
                sidecar_path(npy).display(),
                meta.ny.map_or("?".into(), |v| v.to_string()),
                meta.nx.map_or("?".into(), |v| v.to_string())
            ),
            npy,
        ));
    }
    if nx == 0 || ny == 0 {
        return Err(Error::input_at("array is empty", npy));
    }
    Ok(())
}

/// Open an input: the reader and, for a regular file, its size (against which the `.npy`
/// header's declared size is checked before anything is allocated). Standard input, named pipes
/// and process substitutions are read once, as the data arrive.
fn open_input(path: &Path) -> Result<(Box<dyn Read>, Option<u64>)> {
    if is_stdio(path) {
        return Ok((Box::new(BufReader::new(std::io::stdin())), None));
    }
    let (file, total) = open_file(path)?;
    Ok((Box::new(BufReader::new(file)), total))
}

/// Open a named input (not standard input), noting it and its sidecar as inputs: the file and,
/// for a regular file, its size.
fn open_file(path: &Path) -> Result<(File, Option<u64>)> {
    let file = File::open(path).map_err(|e| Error::io("cannot open", path, e))?;
    crate::output::note_input(path);
    crate::output::note_input(&sidecar_path(path));
    let meta = file.metadata().map_err(|e| Error::io("cannot read", path, e))?;
    if meta.is_dir() {
        return Err(Error::input_at("the input is a directory", path));
    }
    let total = meta.is_file().then_some(meta.len());
    Ok((file, total))
}

/// The rows of the array at `path`: streamed from a regular file that holds little-endian
/// values of type T in C order ([`Rows`]), else read whole by `whole` (the reader of
/// [`crate::npy`] for T) from the same open file. Refuses what `whole` refuses, with the same
/// words.
fn open_rows<T: RowValue>(
    path: &Path,
    whole: impl FnOnce(Box<dyn Read>, Option<u64>) -> Result<Array2<T>>,
) -> Result<Rows<T>> {
    let (reader, total): (Box<dyn Read>, Option<u64>) = if is_stdio(path) {
        (Box::new(BufReader::new(std::io::stdin())), None)
    } else {
        match open_file(path)? {
            (file, Some(total)) => {
                let mut r = BufReader::new(file);
                let header =
                    crate::npy::read_header(&mut r, Some(total)).map_err(|e| e.at(path))?;
                let mut file = r.into_inner();
                if Rows::<T>::streams(&header) {
                    return Rows::streamed(file, &header, path);
                }
                file.seek(SeekFrom::Start(0)).map_err(|e| Error::io("cannot read", path, e))?;
                (Box::new(BufReader::new(file)), Some(total))
            }
            (file, None) => (Box::new(BufReader::new(file)), None),
        }
    };
    let a = whole(reader, total).map_err(|e| e.at(path))?;
    Ok(Rows::in_memory(a, path))
}

/// A float64 field to be read row by row ([`open_field_rows`]), with its sidecar.
pub struct FieldRows {
    /// The values, row by row.
    pub rows: Rows<f64>,
    /// The sidecar, its `nx` and `ny` set from the array's shape.
    pub meta: Sidecar,
}

impl FieldRows {
    /// The grid of the field: its shape, the sidecar's spacing and periodicity.
    pub fn grid(&self) -> crate::grid::Grid {
        crate::grid::Grid::of(&self.meta, self.rows.nx(), self.rows.ny())
    }
}

/// Open a float64 field to be read row by row: streamed from a regular file of little-endian
/// float64 in C order (what the tools write), else read whole as [`read_field`] reads it. The
/// same refusals as [`read_field`], in the same order; the values themselves (are they finite?)
/// are for the reader of the rows to check ([`FiniteCheck`]).
pub fn open_field_rows(path: &Path) -> Result<FieldRows> {
    let rows = open_rows(path, crate::npy::read_f64)?;
    let mut meta = read_sidecar(path)?;
    check_shape(&meta, rows.ny(), rows.nx(), path)?;
    meta.ny = Some(rows.ny());
    meta.nx = Some(rows.nx());
    Ok(FieldRows { rows, meta })
}

/// Open a cluster label map to be read row by row: streamed from a regular file of
/// little-endian uint32 in C order (what `hk-label` writes), else read whole as [`read_labels`]
/// reads it, with the same refusals.
pub fn open_label_rows(path: &Path) -> Result<(Rows<u32>, Sidecar)> {
    let rows = open_rows(path, crate::npy::read_u32)?;
    let meta = read_sidecar(path)?;
    check_shape(&meta, rows.ny(), rows.nx(), path)?;
    Ok((rows, meta))
}

/// Read a 2D array as float64. float32 and integer arrays are converted when that is lossless.
pub fn read_array_f64(path: &Path) -> Result<Array2<f64>> {
    let (r, total) = open_input(path)?;
    crate::npy::read_f64(r, total).map_err(|e| e.at(path))
}

/// Read a float64 field and its sidecar, checking that the two agree.
pub fn read_field(path: &Path) -> Result<Field> {
    let data = read_array_f64(path)?;
    let meta = read_sidecar(path)?;
    check_shape(&meta, data.nrows(), data.ncols(), path)?;
    Ok(Field::new(standard_layout(data), meta))
}

/// The array in row-major order, copied only when the file stored it otherwise (Fortran order):
/// a copy of a 4096² field is 134 MB of fresh memory.
fn standard_layout<T: Clone>(a: Array2<T>) -> Array2<T> {
    if a.is_standard_layout() {
        a
    } else {
        a.as_standard_layout().into_owned()
    }
}

/// Read a cluster label map: uint32 (other unsigned or signed integer types are converted when
/// every value fits; a float array is refused).
pub fn read_labels(path: &Path) -> Result<(Array2<u32>, Sidecar)> {
    let (r, total) = open_input(path)?;
    let labels = crate::npy::read_u32(r, total).map_err(|e| e.at(path))?;
    let meta = read_sidecar(path)?;
    check_shape(&meta, labels.nrows(), labels.ncols(), path)?;
    Ok((standard_layout(labels), meta))
}

/// Stage an array and its sidecar in `commit` (on standard output, the array alone).
fn stage_with_sidecar(
    commit: &mut Commit,
    path: &Path,
    meta: &Sidecar,
    write_npy: impl FnOnce(&mut dyn Write) -> Result<()>,
) -> Result<()> {
    check_spacing(meta).map_err(|e| e.at(path))?;
    commit.stage(path, write_npy)?;
    if is_stdio(path) {
        return Ok(());
    }
    stage_sidecar(commit, path, meta)
}

/// Stage the sidecar of the field at `path` alone (its `.npy` is written another way).
pub(crate) fn stage_sidecar(commit: &mut Commit, path: &Path, meta: &Sidecar) -> Result<()> {
    check_spacing(meta).map_err(|e| e.at(path))?;
    let side = sidecar_path(path);
    let json = serde_json::to_string_pretty(meta)
        .map_err(|e| Error::Failed(format!("cannot encode sidecar: {e}")))?;
    commit.stage(&side, |w| {
        w.write_all(json.as_bytes()).map_err(|e| Error::io("cannot write", &side, e))
    })
}

/// Stage a float64 field and its sidecar in `commit`.
pub fn stage_field(commit: &mut Commit, path: &Path, field: &Field) -> Result<()> {
    let mut meta = field.meta.clone();
    meta.ny = Some(field.ny());
    meta.nx = Some(field.nx());
    stage_with_sidecar(commit, path, &meta, |w| {
        field.data.write_npy(w).map_err(|e| npy_write_error(e, path))
    })
}

/// Write a float64 field and its sidecar, both or neither.
pub fn write_field(path: &Path, field: &Field) -> Result<()> {
    let mut commit = Commit::new();
    stage_field(&mut commit, path, field)?;
    commit.finish()
}

/// Write a uint32 label map of `ny` rows of `nx` labels and its sidecar, both or neither: the
/// rows are filled in order by `fill_row` and written one by one (the bytes of one whole array
/// written at once), so that only one row is held, except on standard output, a FIFO or a
/// device ([`Commit`] holds what it cannot rename into place).
pub fn write_label_rows(
    path: &Path,
    meta: &Sidecar,
    (ny, nx): (usize, usize),
    mut fill_row: impl FnMut(&mut [u32]) -> Result<()>,
) -> Result<()> {
    let mut meta = meta.clone();
    meta.ny = Some(ny);
    meta.nx = Some(nx);
    let mut commit = Commit::new();
    stage_with_sidecar(&mut commit, path, &meta, |w| {
        let fail = |e| Error::io("cannot write", path, e);
        crate::npy::write_header(w, "<u4", &[ny, nx]).map_err(fail)?;
        let mut row = vec![0u32; nx];
        let mut bytes = vec![0u8; 4 * nx];
        for _ in 0..ny {
            fill_row(&mut row)?;
            for (b, l) in bytes.chunks_exact_mut(4).zip(&row) {
                b.copy_from_slice(&l.to_le_bytes());
            }
            w.write_all(&bytes).map_err(fail)?;
        }
        Ok(())
    })?;
    commit.finish()
}

/// A table as CSV text, through `csv::Writer`: the header from the row type's field names (one
/// definition for both), `None` fields left empty, text quoted where it has to be. A table
/// without rows is its header alone (taken from a default row, which is not written).
pub fn csv_table<T: serde::Serialize + Default>(rows: &[T]) -> Result<String> {
    let fail = |e: csv::Error| Error::Failed(format!("cannot write a CSV row: {e}"));
    let mut w = csv::Writer::from_writer(Vec::new());
    if rows.is_empty() {
        w.serialize(T::default()).map_err(fail)?;
    }
    for r in rows {
        w.serialize(r).map_err(fail)?;
    }
    let bytes =
        w.into_inner().map_err(|e| Error::Failed(format!("cannot write a CSV table: {e}")))?;
    let mut text = String::from_utf8(bytes)
        .map_err(|e| Error::Failed(format!("CSV table is not UTF-8: {e}")))?;
    if rows.is_empty() {
        // The header's names are field names, without line breaks: it ends at the first one.
        let end = text.find('\n').map_or(text.len(), |i| i + 1);
        text.truncate(end);
    }
    Ok(text)
}

fn npy_write_error(e: ndarray_npy::WriteNpyError, path: &Path) -> Error {
    match e {
        ndarray_npy::WriteNpyError::Io(e) => Error::io("cannot write", path, e),
        other => Error::Failed(format!("cannot write {}: {other}", path.display())),
    }
}

/// Stage text in `commit`, to be moved into place with the rest of the result.
pub fn stage_text(commit: &mut Commit, path: &Path, text: &str) -> Result<()> {
    commit.stage(path, |w| {
        w.write_all(text.as_bytes()).map_err(|e| Error::io("cannot write", path, e))
    })
}

/// Write text atomically.
pub fn write_text(path: &Path, text: &str) -> Result<()> {
    atomic_write(path, |w| {
        w.write_all(text.as_bytes()).map_err(|e| Error::io("cannot write", path, e))
    })
}

/// The band (q_l, q_s) that generated a field, found anywhere in its provenance (gen-surface
/// records it; tools downstream nest the surface's provenance in theirs).
pub fn find_band(meta: &Sidecar) -> Option<(f64, f64)> {
    fn search(v: &Value) -> Option<(f64, f64)> {
        let obj = v.as_object()?;
        if let (Some(ql), Some(qs)) =
            (obj.get("ql").and_then(Value::as_f64), obj.get("qs").and_then(Value::as_f64))
        {
            return Some((ql, qs));
        }
        obj.values().find_map(search)
    }
    meta.provenance.values().find_map(search)
}
