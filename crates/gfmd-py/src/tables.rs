//! Clusters and the models beside them: `label` (hk-label), `clusters` (cluster-stats -o),
//! `hertz_fraction` (hertz-fraction) and `asperity_model` (asperity-model).

use crate::arrays::{column_dict, field_2d, labels_2d};
use crate::surfaces::{choice, field_of};
use crate::{guarded, to_py};
use gfmd::asperity::{model_rows, Model, SpectralMoments};
use gfmd::cluster_tables::{check_load_range, cluster_table, ClusterInput};
use gfmd::clusters::hoshen_kopelman;
use gfmd::field::FiniteCheck;
use gfmd::grid::Grid;
use gfmd::hertz::{is_cluster, real_area, table_rows, too_few_message, TableOptions};
use numpy::{IntoPyArray, PyArray2};
use pyo3::exceptions::{PyTypeError, PyUserWarning, PyValueError};
use pyo3::prelude::*;
use pyo3::types::{PyDict, PyMapping};
use std::path::Path;

/// Refuse a field with NaN or infinite values as the tools do, WHERE being the argument.
fn require_finite(values: &[f64], nx: usize, name: &str) -> PyResult<()> {
    let mut check = FiniteCheck::default();
    for (y, row) in values.chunks(nx.max(1)).enumerate() {
        check.row(y, row);
    }
    check.result(Path::new(name)).map_err(to_py)
}

/// Label the contact clusters by Hoshen–Kopelman, as hk-label does: nodes whose value exceeds
/// threshold (a pressure field), or the True nodes of a boolean mask, joined to their four
/// nearest neighbours; on a periodic field a cluster that crosses an edge is one cluster.
///
/// Args:
///     contact: pressure field float64 (ny, nx), finite, or a bool mask.
///     periodic: join clusters across the edges (hk-label without --open).
///     threshold: a node is in contact where its value exceeds this (pressure unit).
///
/// Returns:
///     numpy.ndarray, uint32 (ny, nx): 0 = no contact, 1 … K numbered in raster order of each
///     cluster's first node (K = labels.max()); hk-label's labels, bit for bit.
///
/// Raises:
///     TypeError: not a 2-D real or bool array.
///     ValueError: NaN or infinite values, a threshold that is not finite.
#[pyfunction]
#[pyo3(signature = (contact, periodic=true, *, threshold=0.0))]
pub(crate) fn label(
    py: Python<'_>,
    contact: &Bound<'_, PyAny>,
    periodic: bool,
    threshold: f64,
) -> PyResult<Py<PyArray2<u32>>> {
    guarded(|| {
        if !threshold.is_finite() {
            return Err(PyValueError::new_err("--threshold must be finite"));
        }
        let arr = py.import("numpy")?.call_method1("asarray", (contact,))?;
        let is_bool = arr.getattr("dtype")?.getattr("kind")?.extract::<String>()? == "b";
        let arr = if is_bool { arr.call_method1("astype", ("float64",))? } else { arr };
        let values = field_2d(py, &arr, "contact")?;
        let (ny, nx) = values.dim();
        let values = values.as_slice().expect("a standard-layout field");
        require_finite(values, nx, "contact")?;
        let threshold = if is_bool { 0.5 } else { threshold };
        let grid = Grid::lattice(nx, ny).with_periodic(periodic);
        let labels = py.detach(|| guarded(|| Ok(hoshen_kopelman(values, grid, threshold).0)))?;
        let labels = ndarray::Array2::from_shape_vec((ny, nx), labels).expect("the grid's size");
        Ok(labels.into_pyarray(py).unbind())
    })
}

/// The per-cluster table of cluster-stats -o, as a dict of numpy columns named as in its CSV:
/// cluster (label), nodes, area (nodes·dx·dy), load (Σ p·dx·dy), max_pressure, perimeter
/// (edges to non-contact nodes), centroid_x, centroid_y (circular means on a periodic grid),
/// mean_height (NaN without heights). One entry per cluster, in label order; the values are
/// cluster-stats', exactly.
///
/// Args:
///     labels: uint32 (ny, nx) from label() or hk-label.
///     pressure: the pressure field the labels were made from, float64 (ny, nx).
///     heights: the surface, for each cluster's mean height.
///     periodic: whether the labels wrap around (perimeters and centroids across the edges).
///     dx, dy: node spacing (dy defaults to dx).
///
/// Raises:
///     TypeError: an argument not a 2-D array of its kind, or shapes that differ.
///     ValueError: NaN or infinite pressures, or pressures whose loads leave the range of a
///         double.
#[pyfunction]
#[pyo3(signature = (labels, pressure, heights=None, *, periodic=true, dx=1.0, dy=None))]
pub(crate) fn clusters(
    py: Python<'_>,
    labels: &Bound<'_, PyAny>,
    pressure: &Bound<'_, PyAny>,
    heights: Option<&Bound<'_, PyAny>>,
    periodic: bool,
    dx: f64,
    dy: Option<f64>,
) -> PyResult<Py<PyDict>> {
    guarded(|| {
        let labels = labels_2d(py, labels, "labels")?;
        let pressure = field_of(field_2d(py, pressure, "pressure")?, dx, dy, "a", periodic)?;
        let heights = heights.map(|h| field_2d(py, h, "heights")).transpose()?;
        let shape = labels.dim();
        for (name, s) in [
            ("pressure", Some(pressure.data.dim())),
            ("heights", heights.as_ref().map(|h| h.dim())),
        ] {
            if let Some(s) = s.filter(|s| *s != shape) {
                return Err(PyTypeError::new_err(format!(
                    "labels are {shape:?} but {name} is {s:?} (rows, columns)"
                )));
            }
        }
        let p = pressure.data.as_slice().expect("a standard-layout field");
        require_finite(p, shape.1, "pressure")?;
        let p_max = p.iter().fold(0.0f64, |m, v| m.max(v.abs()));
        check_load_range(p_max, pressure.grid().node_area(), p.len())
            .map_err(|e| to_py(e.at(Path::new("pressure"))))?;
        let input = ClusterInput {
            labels: labels.as_slice().expect("a standard-layout field"),
            pressure: p,
            heights: heights.as_ref().map(|h| h.as_slice().expect("a standard-layout field")),
            grid: pressure.grid(),
        };
        let table = py.detach(|| guarded(|| Ok(cluster_table(&input))))?;
        column_dict(py, &table)
    })
}

/// The areas and loads of `table`: a mapping with "area" and "load" (clusters()'s dict), or
/// an array of areas with `load` beside it.
fn areas_and_loads(
    py: Python<'_>,
    table: &Bound<'_, PyAny>,
    load: Option<&Bound<'_, PyAny>>,
) -> PyResult<(Vec<f64>, Vec<f64>)> {
    let column = |obj: &Bound<'_, PyAny>, name: &str| -> PyResult<Vec<f64>> {
        let arr = py.import("numpy")?.call_method1("asarray", (obj, "float64"))?;
        if arr.getattr("ndim")?.extract::<usize>()? != 1 {
            return Err(PyTypeError::new_err(format!("{name} must be a 1-D array")));
        }
        arr.call_method0("tolist")?.extract()
    };
    let (a, l) = match (table.cast::<PyMapping>(), load) {
        (Ok(m), None) => {
            (column(&m.get_item("area")?, "area")?, column(&m.get_item("load")?, "load")?)
        }
        (Err(_), Some(l)) => (column(table, "area")?, column(l, "load")?),
        _ => {
            return Err(PyTypeError::new_err(
                "give the clusters' dict (with area and load), or the areas and load=",
            ))
        }
    };
    if a.len() != l.len() {
        return Err(PyTypeError::new_err(format!("{} areas but {} loads", a.len(), l.len())));
    }
    if let Some(i) = (0..a.len()).find(|i| !is_cluster(a[*i], l[*i])) {
        return Err(PyValueError::new_err(format!(
            "row {}: a cluster needs a positive finite area and a non-negative finite load, got area {}, load {}",
            i + 2, a[i], l[i]
        )));
    }
    Ok((a, l))
}

/// The Hertzian and linear branches of L_c(A_c) and the Hertzian share of the real contact
/// area (the paper's Eqs. 3–5), by four estimators, as hertz-fraction writes them: a dict of
/// numpy columns named as in its CSV (estimator, a_star, a_star_ci_low, a_star_ci_high,
/// a_star_over_lambda_s2, hertz_fraction, ci_low, ci_high, c, resolved, alpha, beta, a_split,
/// n_small, n_large, small_exponent, large_exponent, a_real, rms_log_error), one entry per
/// estimator (cluster, binned, split, and eq4 with roughness_ratio); an empty field is NaN.
///
/// Args:
///     clusters: the dict clusters() returns (its area and load columns), or the areas.
///     load: the clusters' loads, when clusters is the areas.
///     a_real: real contact area (default: the clusters' total area).
///     roughness_ratio: q_s/q_l, for c of Eq. 4 and the eq4 estimator (its entry only with it).
///     eq4_c: c of the eq4 estimator's threshold A_c* = c A_real (q_l/q_s)² (default 2, the
///         paper's "c ≈ 2"); needs roughness_ratio.
///     lambda_s: λ_s = L/q_s in the table's length unit, for A*/λ_s².
///     min_clusters: fewest clusters on each side of the split.
///     bootstrap: resamples of the 95 % intervals (0: none; at most 10000).
///     seed: seed of the bootstrap.
///     allow_too_few: with too few clusters to fit, warn and return empty columns.
///
/// Raises:
///     ValueError: too few clusters to fit (unless allow_too_few), an option out of range, a
///         cluster without positive area or with a negative load.
///     TypeError: columns that are not 1-D or differ in length.
#[pyfunction]
#[pyo3(signature = (clusters, load=None, *, a_real=None, roughness_ratio=None, eq4_c=None, lambda_s=None, min_clusters=5, bootstrap=200, seed=1, allow_too_few=false))]
#[allow(clippy::too_many_arguments)]
pub(crate) fn hertz_fraction(
    py: Python<'_>,
    clusters: &Bound<'_, PyAny>,
    load: Option<&Bound<'_, PyAny>>,
    a_real: Option<f64>,
    roughness_ratio: Option<f64>,
    eq4_c: Option<f64>,
    lambda_s: Option<f64>,
    min_clusters: usize,
    bootstrap: usize,
    seed: u64,
    allow_too_few: bool,
) -> PyResult<Py<PyDict>> {
    guarded(|| {
        let options =
            TableOptions { roughness_ratio, lambda_s, min_clusters, bootstrap, seed, eq4_c };
        options.validate().map_err(to_py)?;
        let (areas, loads) = areas_and_loads(py, clusters, load)?;
        let a_real = real_area(&areas, a_real).map_err(to_py)?;
        let rows = py.detach(|| guarded(|| Ok(table_rows(&areas, &loads, a_real, &options))))?;
        if rows.is_empty() {
            let why = too_few_message(&areas, &loads, min_clusters);
            if !allow_too_few {
                return Err(PyValueError::new_err(why));
            }
            let text = std::ffi::CString::new(why)?;
            PyErr::warn(py, &py.get_type::<PyUserWarning>(), &text, 1)?;
        }
        column_dict(py, &rows)
    })
}

/// Greenwood–Williamson, Bush–Gibson–Thomas and Persson predictions of the real contact area
/// from the surface's spectral moments, as asperity-model writes them: a dict of numpy columns
/// named as in its CSV (model, mean_pressure, area_fraction, kappa, reduced_pressure,
/// contacts_per_area, mean_contact_area, separation, summit_density, summit_radius,
/// summit_height_mean, summit_height_sd, alpha, hertz_crossover_area, m0, m2, m4, rms_slope,
/// modulus), one entry per model and load; a field a model does not have is NaN.
///
/// Units are the surface's: pressures and E' in the modulus' unit, lengths in the heights'
/// unit, areas in its square; A/A0, κ and α dimensionless.
///
/// Args:
///     heights: the surface, float64 (ny, nx), finite, at least 3×3.
///     pressure: a mean pressure p̄ > 0, or a sequence of them.
///     modulus: contact modulus E' = E/(1 − ν²); default 8/3, lattice units.
///     models: which of "gw", "bgt", "persson".
///     dx, dy: node spacing (dy defaults to dx).
///     periodic: moments from the Fourier spectrum (True) or finite differences (False).
///
/// Warns:
///     UserWarning: no gw rows, where the bandwidth is one Nayak's summit statistics do not
///     hold for.
///
/// Raises:
///     ValueError: a pressure or modulus that is not positive and finite, an unknown model,
///         NaN heights.
#[pyfunction]
#[pyo3(
    text_signature = "(heights, pressure, modulus=2.6666666666666665, *, models=('gw', 'bgt', 'persson'), dx=1.0, dy=None, periodic=True)"
)]
#[pyo3(signature = (heights, pressure, modulus=gfmd::elastic::LATTICE_MODULUS, *, models=vec!["gw".to_string(), "bgt".to_string(), "persson".to_string()], dx=1.0, dy=None, periodic=true))]
#[allow(clippy::too_many_arguments)]
pub(crate) fn asperity_model(
    py: Python<'_>,
    heights: &Bound<'_, PyAny>,
    pressure: &Bound<'_, PyAny>,
    modulus: f64,
    models: Vec<String>,
    dx: f64,
    dy: Option<f64>,
    periodic: bool,
) -> PyResult<Py<PyDict>> {
    guarded(|| {
        let pressures: Vec<f64> = match pressure.extract::<f64>() {
            Ok(p) => vec![p],
            Err(_) => pressure.extract()?,
        };
        if !(modulus > 0.0 && modulus.is_finite()) {
            return Err(PyValueError::new_err(format!(
                "--modulus must be positive and finite, got {modulus}"
            )));
        }
        if let Some(p) = pressures.iter().find(|p| !(**p > 0.0 && p.is_finite())) {
            return Err(PyValueError::new_err(format!(
                "--pressure values must be positive and finite, got {p}"
            )));
        }
        let names = Model::ALL.map(|m| (m.name(), m));
        let models: Vec<Model> =
            models.iter().map(|m| choice("model", m, &names)).collect::<PyResult<_>>()?;
        let field = field_of(field_2d(py, heights, "heights")?, dx, dy, "a", periodic)?;
        require_finite(
            field.data.as_slice().expect("a standard-layout field"),
            field.nx(),
            "heights",
        )?;
        let (rows, no_gw) = py.detach(|| {
            guarded(|| {
                let m = SpectralMoments::of_field(&field).map_err(to_py)?;
                model_rows(&m, &pressures, modulus, &models).map_err(to_py)
            })
        })?;
        if let Some(e) = no_gw {
            let text = std::ffi::CString::new(format!("no gw rows: {e}"))?;
            PyErr::warn(py, &py.get_type::<PyUserWarning>(), &text, 1)?;
        }
        column_dict(py, &rows)
    })
}
