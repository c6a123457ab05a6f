//! Surfaces: `surface` (gen-surface), `read_surface` (import-surface) and `stats`
//! (surface-stats).

use crate::arrays::{field_2d, json_to_py, row_dict};
use crate::{guarded, to_py};
use gfmd::field::{check_spacing, Field, Sidecar};
use gfmd::stats::{radial_psd, SurfaceStats};
use gfmd::surface::{generate, Normalisation, SurfaceSpec};
use gfmd::Error;
use gfmd_import::align::{align_rows, fast_axis_of, line_offset_ratio, offset_warning};
use gfmd_import::align::{RowAlign, ScanAxis};
use gfmd_import::prepare::{crop, detrend, fill_harmonic, resample, Trend};
use gfmd_import::{default_channel, Hints, Measured};
use ndarray::Array2;
use numpy::{IntoPyArray, PyArray2};
use pyo3::exceptions::{PyOSError, PyTypeError, PyUserWarning, PyValueError};
use pyo3::prelude::*;
use pyo3::types::PyDict;
use serde_json::{json, Value};
use std::path::PathBuf;

/// A self-affine random surface by Fourier filtering (the paper's Eq. 2), as gen-surface
/// makes it: the same arguments give the same float64 array, bit for bit.
///
/// Lattice units (a = 1), periodic. Power spectrum ∝ (qs/q)^(2H+2) for ql ≤ |q| < qs, zero
/// elsewhere; wavenumbers are mode numbers in units of 2π/L (L = nx·a). Scaled so that its rms
/// gradient (the spectral one) is exactly rms_slope, or its rms height rms_height (lattice
/// units). Each mode's amplitude comes from the seed and the mode alone: a seed is one surface
/// at every resolution.
///
/// Args:
///     n: grid size N (square N×N); nx and ny give a rectangle instead.
///     hurst: Hurst exponent H in [0, 1].
///     qs: short-wavelength cut-off q_s, mode number (≤ N/2).
///     rms_slope: rms gradient ḡ (dimensionless; the paper's 0.031).
///     seed: random seed (the same surface on any number of threads).
///     ql: long-wavelength cut-off q_l, mode number (≥ 1).
///     nx, ny: columns (x) and rows (y).
///     rms_height: rms height instead of rms_slope, in lattice units.
///
/// Returns:
///     numpy.ndarray, float64, shape (ny, nx), C order; row = y. Heights in lattice units.
///
/// Raises:
///     ValueError: a value gen-surface refuses (its message).
#[pyfunction]
#[pyo3(signature = (n=None, hurst=None, qs=None, rms_slope=None, seed=1, ql=1.0, *, nx=None, ny=None, rms_height=None))]
#[allow(clippy::too_many_arguments)]
pub(crate) fn surface(
    py: Python<'_>,
    n: Option<usize>,
    hurst: Option<f64>,
    qs: Option<f64>,
    rms_slope: Option<f64>,
    seed: u64,
    ql: f64,
    nx: Option<usize>,
    ny: Option<usize>,
    rms_height: Option<f64>,
) -> PyResult<Py<PyArray2<f64>>> {
    guarded(|| {
        let missing = |what: &str| PyTypeError::new_err(format!("surface() needs {what}"));
        let (nx, ny) = match (nx.or(n), ny.or(n)) {
            (Some(x), Some(y)) => (x, y),
            _ => return Err(missing("n (or nx and ny)")),
        };
        let normalisation = match (rms_slope, rms_height) {
            (Some(_), Some(_)) => {
                return Err(PyValueError::new_err("give rms_slope or rms_height, not both"))
            }
            (Some(g), None) => Normalisation::RmsSlope(g),
            (None, Some(h)) => Normalisation::RmsHeight(h),
            (None, None) => return Err(missing("rms_slope or rms_height")),
        };
        let spec = SurfaceSpec {
            nx,
            ny,
            hurst: hurst.ok_or_else(|| missing("hurst"))?,
            ql,
            qs: qs.ok_or_else(|| missing("qs"))?,
            normalisation,
            seed,
        };
        spec.validate().map_err(to_py)?;
        let heights = py.detach(|| guarded(|| generate(&spec).map_err(to_py)))?;
        Ok(heights.into_pyarray(py).unbind())
    })
}

/// How import-surface prepares a measured map, in its order: crop, align rows, fill, detrend,
/// resample.
struct Preparation {
    crop: Option<Vec<usize>>,
    align: Option<RowAlign>,
    axis: Option<ScanAxis>,
    fill: bool,
    detrend: Option<(Trend, String)>,
    resample: Option<String>,
}

impl Preparation {
    /// Apply the steps to channel `index` of `measured`; warnings are import-surface's. Returns
    /// the heights, dx, dy and the provenance entry.
    fn apply(
        &self,
        measured: &Measured,
        index: usize,
        warn: &mut dyn FnMut(String),
    ) -> gfmd::Result<(Array2<f64>, f64, f64, Value)> {
        let ch = &measured.channels[index];
        check_spacing(&Sidecar { dx: ch.dx, dy: ch.dy, ..Default::default() })?;
        let (mut h, mut dx, mut dy) = (ch.heights.clone(), ch.dx, ch.dy);
        if let Some(c) = &self.crop {
            if c.len() != 4 {
                return Err(Error::input(format!(
                    "--crop wants X0,Y0,WIDTH,HEIGHT, got {} values",
                    c.len()
                )));
            }
            h = crop(&h, c[0], c[1], c[2], c[3])?;
        }
        let (axis, axis_from) = match self.axis {
            Some(axis) => (axis, "flag"),
            None => match fast_axis_of(measured.format, &measured.metadata) {
                Some(axis) => (axis, "file"),
                None => (ScanAxis::X, "default"),
            },
        };
        let undefined = h.iter().filter(|v| !v.is_finite()).count();
        let aligned = match self.align {
            Some(m) => {
                let ratio_before = line_offset_ratio(&h, axis);
                let offsets = align_rows(&mut h, axis, m)?;
                let rms =
                    (offsets.iter().map(|c| c * c).sum::<f64>() / offsets.len() as f64).sqrt();
                json!({
                    "method": m.describe(), "scan_axis": axis.name(), "scan_axis_from": axis_from,
                    "offset_rms": rms, "offset_ratio_before": ratio_before,
                    "offset_ratio_after": line_offset_ratio(&h, axis),
                })
            }
            None => Value::Null,
        };
        let filled = if self.fill { fill_harmonic(&mut h)? } else { 0 };
        if let Some((t, _)) = self.detrend {
            detrend(&mut h, t)?;
        }
        let ratio = line_offset_ratio(&h, axis);
        if self.align.is_none() {
            if let Some(w) = offset_warning(&h, axis) {
                warn(w);
            }
        }
        if let Some(r) = &self.resample {
            let (nx2, ny2) = match r.split_once('x') {
                Some((x, y)) => (x.parse().ok(), y.parse().ok()),
                None => (r.parse().ok(), r.parse().ok()),
            };
            let (nx2, ny2) = nx2
                .zip(ny2)
                .ok_or_else(|| Error::input(format!("--resample wants N or NXxNY, got '{r}'")))?;
            (h, dx, dy) = resample(&h, dx, dy, nx2, ny2)?;
        }
        if undefined > 0 && !self.fill {
            warn(format!(
                "{undefined} undefined points kept as NaN (fill=True to interpolate them)"
            ));
        }
        if ch.unit != "m" {
            warn("the file gives no length unit; values are as stored (unit= to say)".into());
        }
        let entry = json!({
            "format": measured.format, "channel": ch.name, "undefined_points": undefined,
            "filled": filled, "detrend": self.detrend.as_ref().map(|d| d.1.clone()),
            "align_rows": aligned, "scan_axis": axis.name(), "line_offset_ratio": ratio,
            "crop": self.crop, "resample": self.resample,
            "metadata": Value::Object(measured.metadata.clone()),
        });
        Ok((h, dx, dy, entry))
    }
}

/// The channel import-surface --channel picks: by name, else by index; the default channel
/// without one.
fn channel_index(measured: &Measured, channel: Option<&str>) -> gfmd::Result<usize> {
    let Some(c) = channel else { return Ok(default_channel(measured)) };
    measured
        .channels
        .iter()
        .position(|ch| ch.name == c)
        .or_else(|| c.parse::<usize>().ok().filter(|i| *i < measured.channels.len()))
        .ok_or_else(|| {
            let names: Vec<&str> = measured.channels.iter().map(|c| c.name.as_str()).collect();
            Error::input(format!("no channel '{c}'; the file has {}", names.join(", ")))
        })
}

/// A name from `names` (the tool's value names), or a ValueError listing them.
pub(crate) fn choice<T: Copy>(what: &str, given: &str, names: &[(&str, T)]) -> PyResult<T> {
    names.iter().find(|(n, _)| *n == given).map(|(_, v)| *v).ok_or_else(|| {
        let known: Vec<&str> = names.iter().map(|(n, _)| *n).collect();
        PyValueError::new_err(format!("unknown {what} '{given}' (known: {})", known.join(", ")))
    })
}

/// The preparation the keyword arguments ask for, or the ValueError of an unknown name.
fn preparation(
    align_rows: Option<&str>,
    align_degree: usize,
    scan_axis: Option<&str>,
    (fill, trend): (bool, Option<&str>),
    crop: Option<Vec<usize>>,
    resample: Option<String>,
) -> PyResult<Preparation> {
    let methods = [
        ("median", RowAlign::Median),
        ("mean", RowAlign::Mean),
        ("poly", RowAlign::Poly(align_degree)),
    ];
    let trends = [("mean", Trend::Mean), ("plane", Trend::Plane), ("curvature", Trend::Curvature)];
    Ok(Preparation {
        crop,
        align: align_rows.map(|m| choice("align_rows method", m, &methods)).transpose()?,
        axis: scan_axis
            .map(|a| choice("scan_axis", a, &[("x", ScanAxis::X), ("y", ScanAxis::Y)]))
            .transpose()?,
        fill,
        detrend: trend
            .map(|t| PyResult::Ok((choice("detrend", t, &trends)?, t.to_string())))
            .transpose()?,
        resample,
    })
}

/// Read a measured topography (X3P, SDF, SUR, MountainsMap, OPD, OPDx, Nanoscope, Igor IBW,
/// MI, NID, Park TIFF, JPK, WSxM, Keyence ZON, Gwyddion GWY, FRT, TMD, BCR, NMS, PLU, MetroPro,
/// AL3D, NetCDF, text, XYZ, npy; the format from the content, or format=) and prepare it as
/// import-surface does, in its order: crop, align_rows, fill, detrend, resample. The heights
/// are import-surface's, bit for bit.
///
/// Args:
///     path: the measured file (str or os.PathLike).
///     channel: channel by name or index (default: the first height channel).
///     align_rows: remove scan-line offsets: "median", "mean" or "poly" (degree align_degree).
///     fill: fill undefined points by harmonic interpolation (else they stay NaN).
///     detrend: remove a least-squares "mean", "plane" or "curvature".
///     format: read as this format instead of recognising it.
///     pixel_size: pixel size of formats that carry none (matrix, .npy), in unit.
///     unit: length unit of such a file's values and pixel size ("m", "mm", "µm", "nm", …).
///     skip_header: text files: lines to pass over before the data.
///     align_degree: degree of align_rows="poly" (0 … 5).
///     scan_axis: fast scan axis, "x" or "y" (default: the file's, else x).
///     crop: (x0, y0, width, height) in nodes.
///     resample: "N" or "NXxNY": bilinear resampling to that many nodes over the same extent.
///
/// Returns:
///     (heights, meta): heights float64 (ny, nx) in metres (in the file's values where it
///     gives no unit, unit "unknown"); meta a dict with dx, dy (metres), unit, periodic
///     (False: a measured patch has open edges; relax it with boundary="free"), source,
///     provenance.
///
/// Warns:
///     UserWarning: import-surface's warnings (scan-line offsets, undefined points kept, no
///     length unit).
///
/// Raises:
///     OSError: a file that does not exist, cannot be read, or is not a topography the
///     readers know (FileNotFoundError for a missing one).
///     ValueError: an option refused (an unknown channel, a crop outside the map, …).
#[pyfunction]
#[pyo3(signature = (path, channel=None, align_rows=None, fill=false, detrend=None, *, format=None, pixel_size=None, unit=None, skip_header=None, align_degree=1, scan_axis=None, crop=None, resample=None))]
#[allow(clippy::too_many_arguments)]
pub(crate) fn read_surface(
    py: Python<'_>,
    path: PathBuf,
    channel: Option<String>,
    align_rows: Option<String>,
    fill: bool,
    detrend: Option<String>,
    format: Option<String>,
    pixel_size: Option<f64>,
    unit: Option<String>,
    skip_header: Option<usize>,
    align_degree: usize,
    scan_axis: Option<String>,
    crop: Option<Vec<usize>>,
    resample: Option<String>,
) -> PyResult<(Py<PyArray2<f64>>, Py<PyDict>)> {
    guarded(|| {
        let prep = preparation(
            align_rows.as_deref(),
            align_degree,
            scan_axis.as_deref(),
            (fill, detrend.as_deref()),
            crop,
            resample,
        )?;
        let hints = Hints { pixel_size, unit, skip_header, format };
        // A file that cannot be read as a topography is the file's fault: OSError.
        let measured = py.detach(|| gfmd_import::read(&path, &hints)).map_err(|e| match e {
            Error::Input { .. } => PyOSError::new_err(e.to_string()),
            e => to_py(e),
        })?;
        let index = channel_index(&measured, channel.as_deref()).map_err(|e| to_py(e.at(&path)))?;
        let mut warnings = Vec::new();
        let (h, dx, dy, mut entry) = py
            .detach(|| prep.apply(&measured, index, &mut |w| warnings.push(w)))
            .map_err(|e| to_py(e.at(&path)))?;
        for w in warnings {
            PyErr::warn(py, &py.get_type::<PyUserWarning>(), &std::ffi::CString::new(w)?, 1)?;
        }
        entry["source"] = json!(path.display().to_string());
        let meta = PyDict::new(py);
        meta.set_item("dx", dx)?;
        meta.set_item("dy", dy)?;
        meta.set_item("unit", measured.channels[index].unit.clone())?;
        meta.set_item("periodic", false)?;
        meta.set_item("source", path.display().to_string())?;
        meta.set_item("provenance", json_to_py(py, &json!({ "gfmd.read_surface": entry }))?)?;
        Ok((h.into_pyarray(py).unbind(), meta.unbind()))
    })
}

/// Statistics of a height field, as surface-stats prints them: a dict of its CSV columns, in
/// its order (nx, ny, dx, dy, unit, periodic, rms_height, mean_height, rms_slope,
/// rms_slope_spectral, rms_slope_fd, skewness, excess_kurtosis, undefined_points, hurst,
/// hurst_fit_q_min, hurst_fit_q_max); a field that cannot be computed is None.
///
/// rms_slope is the spectral gradient on a periodic field and forward differences over the
/// (nx−1)(ny−1) interior nodes on an open one. hurst comes from the log-log slope −2(H+1) of
/// the radially averaged PSD over the populated band (None, with a warning, when it gives H
/// outside [0, 1]); its q range is in radians per unit length.
///
/// Args:
///     heights: float64 (ny, nx), in unit (NaN points are counted as undefined).
///     dx, dy: node spacing along x and y, in unit (dy defaults to dx).
///     unit: length unit of heights and spacing ("a": lattice units; "m" for metres).
///     periodic: whether the field wraps around (False for a measured patch).
///     bins_per_decade: logarithmic PSD bins per decade of q (1 … 1000).
///     band: (ql, qs), the mode numbers that generated the surface: the Hurst fit is confined
///         to them, as surface-stats confines it for a gen-surface file (whose sidecar says).
///
/// Raises:
///     TypeError: heights not a 2-D real array.
///     ValueError: a spacing or bin count surface-stats refuses.
#[pyfunction]
#[pyo3(signature = (heights, *, dx=1.0, dy=None, unit="a", periodic=true, bins_per_decade=10, band=None))]
#[allow(clippy::too_many_arguments)]
pub(crate) fn stats(
    py: Python<'_>,
    heights: &Bound<'_, PyAny>,
    dx: f64,
    dy: Option<f64>,
    unit: &str,
    periodic: bool,
    bins_per_decade: usize,
    band: Option<(f64, f64)>,
) -> PyResult<Py<PyDict>> {
    guarded(|| {
        if !(1..=1000).contains(&bins_per_decade) {
            return Err(PyValueError::new_err(format!(
                "--bins-per-decade must lie in 1 ..= 1000, got {bins_per_decade}"
            )));
        }
        let mut field = field_of(field_2d(py, heights, "heights")?, dx, dy, unit, periodic)?;
        if let Some((ql, qs)) = band {
            field.meta.record("band", json!({ "ql": ql, "qs": qs }));
        }
        let s = py.detach(|| {
            guarded(|| {
                let psd = radial_psd(&field, bins_per_decade);
                Ok(SurfaceStats::compute(&field, psd.as_deref()))
            })
        })?;
        // Scan-line offsets along either axis, the larger one named (surface-stats' warning).
        let offsets = [ScanAxis::X, ScanAxis::Y]
            .into_iter()
            .filter_map(|axis| Some((line_offset_ratio(&field.data, axis)?, axis)))
            .max_by(|a, b| a.0.total_cmp(&b.0))
            .and_then(|(_, axis)| offset_warning(&field.data, axis));
        for w in offsets.iter().chain(&s.hurst_warning) {
            PyErr::warn(
                py,
                &py.get_type::<PyUserWarning>(),
                &std::ffi::CString::new(w.as_str())?,
                1,
            )?;
        }
        row_dict(py, &s.row())
    })
}

/// A field with the spacing, unit and periodicity given, refused where a sidecar would be.
pub(crate) fn field_of(
    data: Array2<f64>,
    dx: f64,
    dy: Option<f64>,
    unit: &str,
    periodic: bool,
) -> PyResult<Field> {
    let meta = Sidecar {
        dx,
        dy: dy.unwrap_or(dx),
        unit: unit.to_string(),
        periodic,
        ..Default::default()
    };
    check_spacing(&meta).map_err(to_py)?;
    Ok(Field::new(data, meta))
}
