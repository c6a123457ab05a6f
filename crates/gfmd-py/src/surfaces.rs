//! Surfaces: `surface` (gen-surface), `read_surface` (import-surface) and `stats`
//! (surface-stats).

use crate::arrays::{field_2d, json_to_py, row_dict};
use crate::{guarded, to_py};
use gfmd::field::{check_spacing, Field, Sidecar};
use gfmd::stats::{radial_psd, SurfaceStats};
use gfmd::surface::{generate, Normalisation, SurfaceSpec};
use gfmd::Error;
use gfmd_import::align::{line_offset_ratio, offset_warning};
use gfmd_import::align::{RowAlign, ScanAxis};
use gfmd_import::prepare::{prepare, Filter, Notice, Options, Trend};
use gfmd_import::Hints;
use ndarray::Array2;
use numpy::{IntoPyArray, PyArray2};
use pyo3::exceptions::{PyOSError, PyTypeError, PyUserWarning, PyValueError};
use pyo3::prelude::*;
use pyo3::types::PyDict;
use serde_json::json;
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

/// A name from `names` (the tool's value names), or a ValueError listing them.
pub(crate) fn choice<T: Copy>(what: &str, given: &str, names: &[(&str, T)]) -> PyResult<T> {
    names.iter().find(|(n, _)| *n == given).map(|(_, v)| *v).ok_or_else(|| {
        let known: Vec<&str> = names.iter().map(|(n, _)| *n).collect();
        PyValueError::new_err(format!("unknown {what} '{given}' (known: {})", known.join(", ")))
    })
}

/// The preparation the keyword arguments ask for, or the ValueError of an unknown name.
fn options(
    channel: Option<String>,
    (align_rows, align_degree, scan_axis): (Option<&str>, usize, Option<&str>),
    (fill, trend): (bool, Option<&str>),
    filter: (Option<f64>, Option<f64>, bool),
    (crop, resample): (Option<Vec<usize>>, Option<String>),
) -> PyResult<Options> {
    let methods = [
        ("median", RowAlign::Median),
        ("mean", RowAlign::Mean),
        ("poly", RowAlign::Poly(align_degree)),
    ];
    let trends = [("mean", Trend::Mean), ("plane", Trend::Plane), ("curvature", Trend::Curvature)];
    Ok(Options {
        channel,
        crop,
        align: align_rows.map(|m| choice("align_rows method", m, &methods)).transpose()?,
        scan_axis: scan_axis
            .map(|a| choice("scan_axis", a, &[("x", ScanAxis::X), ("y", ScanAxis::Y)]))
            .transpose()?,
        fill,
        detrend: trend.map(|t| choice("detrend", t, &trends)).transpose()?,
        filter: Filter::new(filter.0, filter.1, filter.2).map_err(to_py)?,
        resample,
    })
}

/// Read a measured topography (X3P, SDF, SUR, MountainsMap, OPD, OPDx, Nanoscope, Igor IBW,
/// MI, NID, Park TIFF, JPK, WSxM, Keyence ZON, Gwyddion GWY, FRT, TMD, BCR, NMS, PLU, MetroPro,
/// AL3D, NetCDF, text, XYZ, npy; the format from the content, or format=) and prepare it as
/// import-surface does, by the same code, in its order: crop, align_rows, fill, detrend,
/// lowpass (or the tip's cutoff), resample. The heights are import-surface's, bit for bit.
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
///     lowpass: remove the wavelengths below this λ (the map's length unit, metres where the
///         file gives its unit; from two pixels to the map's size): a sharp cut, the map
///         mirrored about its edges, after the detrend.
///     tip_radius: the scanning probe's tip radius R, in the map's length unit: the
///         provenance records the scanning-probe reliability cutoff (surface-stats --tip-radius
///         computes the same).
///     reliable_only: filter at the cutoff of tip_radius (not with lowpass).
///
/// Returns:
///     (heights, meta): heights float64 (ny, nx) in metres (in the file's values where it
///     gives no unit, unit "unknown"); meta a dict with dx, dy (metres), unit, periodic
///     (False: a measured patch has open edges; relax it with boundary="free"), source,
///     provenance.
///
/// Warns:
///     UserWarning: import-surface's warnings (scan-line offsets, noise between the scan
///     lines, undefined points kept, no length unit).
///
/// Raises:
///     OSError: a file that does not exist, cannot be read, or is not a topography the
///     readers know (FileNotFoundError for a missing one).
///     ValueError: an option refused (an unknown channel, a crop outside the map, …).
#[pyfunction]
#[pyo3(signature = (path, channel=None, align_rows=None, fill=false, detrend=None, *, format=None, pixel_size=None, unit=None, skip_header=None, align_degree=1, scan_axis=None, crop=None, resample=None, lowpass=None, tip_radius=None, reliable_only=false))]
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
    lowpass: Option<f64>,
    tip_radius: Option<f64>,
    reliable_only: bool,
) -> PyResult<(Py<PyArray2<f64>>, Py<PyDict>)> {
    guarded(|| {
        let options = options(
            channel,
            (align_rows.as_deref(), align_degree, scan_axis.as_deref()),
            (fill, detrend.as_deref()),
            (lowpass, tip_radius, reliable_only),
            (crop, resample),
        )?;
        let hints = Hints { pixel_size, unit, skip_header, format };
        // A file that cannot be read as a topography is the file's fault: OSError.
        let measured = py.detach(|| gfmd_import::read(&path, &hints)).map_err(|e| match e {
            Error::Input { .. } => PyOSError::new_err(e.to_string()),
            e => to_py(e),
        })?;
        let mut notices = Vec::new();
        let map = py
            .detach(|| prepare(measured, &options, &path, &mut |n| notices.push(n)))
            .map_err(|e| to_py(e.at(&path)))?;
        let mut warnings: Vec<String> = notices
            .into_iter()
            .filter_map(|n| match n {
                Notice::Warning(w) => Some(w),
                // A remark that changes nothing is import-surface's standard error only.
                Notice::Note(_) => None,
            })
            .collect();
        if map.undefined > 0 && !fill {
            warnings.push(format!(
                "{} undefined points kept as NaN (fill=True to interpolate them)",
                map.undefined
            ));
        }
        if map.unit != "m" {
            warnings
                .push("the file gives no length unit; values are as stored (unit= to say)".into());
        }
        for w in warnings {
            PyErr::warn(py, &py.get_type::<PyUserWarning>(), &std::ffi::CString::new(w)?, 1)?;
        }
        let mut entry = map.record;
        entry["source"] = json!(path.display().to_string());
        let meta = PyDict::new(py);
        meta.set_item("dx", map.dx)?;
        meta.set_item("dy", map.dy)?;
        meta.set_item("unit", map.unit)?;
        meta.set_item("periodic", false)?;
        meta.set_item("source", path.display().to_string())?;
        meta.set_item("provenance", json_to_py(py, &json!({ "gfmd.read_surface": entry }))?)?;
        Ok((map.heights.into_pyarray(py).unbind(), meta.unbind()))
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
