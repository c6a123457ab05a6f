//! `relax`: gfmd-relax's solve of one surface at one or several loads, with the GIL released.

use crate::arrays::{field_2d, to_numpy};
use crate::surfaces::{choice, field_of};
use crate::{guarded, to_py, ConvergenceError, Interrupted};
use gfmd::contact::{
    evaluate, plastic_fraction, solve, uses_given_start, Control, Interface, Options, Problem,
    Solution, Solver,
};
use gfmd::elastic::Solid;
use gfmd::field::Field;
use gfmd::grid::Grid;
use numpy::{PyArray2, PyArrayMethods};
use pyo3::exceptions::{PyRuntimeError, PyTypeError, PyValueError};
use pyo3::prelude::*;
use pyo3::types::{PyDict, PyList};
use std::panic::{catch_unwind, resume_unwind, AssertUnwindSafe};
use std::sync::{Arc, Mutex, OnceLock};
use std::time::Instant;

/// A result's displacement and gap.
type Fields = (Py<PyArray2<f64>>, Py<PyArray2<f64>>);

/// The solved contact at one load: gfmd-relax's pressure.npy, and on demand its summary.csv
/// row and its --fields displacement and gap.
#[pyclass(frozen, module = "gfmd", name = "RelaxResult")]
pub(crate) struct RelaxResult {
    /// Contact pressure, float64 (ny, nx): zero off contact, its mean exactly the load asked
    /// (load control); in the modulus' unit.
    #[pyo3(get)]
    pressure: Py<PyArray2<f64>>,
    /// Iterations the solver took.
    #[pyo3(get)]
    iterations: usize,
    /// The residual reached (the same for every solver; see help(gfmd.relax)).
    #[pyo3(get)]
    residual: f64,
    /// A/A0: contact nodes over all nodes.
    #[pyo3(get)]
    area_fraction: f64,
    /// Seconds the solve took (wall clock).
    #[pyo3(get)]
    seconds: f64,
    /// Mean pressure of the solution (the load asked, or the one the approach gives).
    #[pyo3(get)]
    mean_pressure: f64,
    /// Nodes in contact (pressure > 0).
    #[pyo3(get)]
    contact_nodes: usize,
    /// The surface and settings of the call, for the summary, displacement and gap.
    setup: Arc<Setup>,
    control: Control,
    /// The solve's counts and times (its pressure is `pressure`).
    solution: Solution,
    plastic_fraction: Option<f64>,
    /// summary.csv's row, made on first use.
    summary: OnceLock<Py<PyDict>>,
    /// (displacement, gap), made on first use.
    fields: OnceLock<Fields>,
}

impl RelaxResult {
    /// The sheet position and the gap of the pressure, as gfmd-relax --fields writes them:
    /// one Green's function application, made the first time either is asked for; with
    /// adhesion the solver's own gap (exactly zero on the repulsive contact) and h + g.
    fn fields(&self, py: Python<'_>) -> PyResult<&Fields> {
        if let Some(f) = self.fields.get() {
            return Ok(f);
        }
        let shape = (self.setup.grid.ny, self.setup.grid.nx);
        if let Some(gap) = &self.solution.gap {
            let heights = self.setup.surf.data.as_slice().unwrap_or_default();
            let sheet: Vec<f64> = gap.iter().zip(heights).map(|(g, h)| g + h).collect();
            let made = (to_numpy(py, sheet, shape), to_numpy(py, gap.clone(), shape));
            return Ok(self.fields.get_or_init(|| made));
        }
        let pressure: Vec<f64> =
            self.pressure.bind(py).readonly().as_array().iter().copied().collect();
        let problem = self.setup.problem(self.control);
        let eval = py.detach(|| guarded(|| Ok(evaluate(&problem, &pressure))))?;
        let made = (to_numpy(py, eval.sheet, shape), to_numpy(py, eval.gap, shape));
        Ok(self.fields.get_or_init(|| made))
    }
}

#[pymethods]
impl RelaxResult {
    /// summary.csv's row as a dict, its columns in gfmd-relax's order (None where empty);
    /// made on first use, ḡ (for κ) once for all the loads of a call.
    #[getter]
    fn summary(&self, py: Python<'_>) -> PyResult<Py<PyDict>> {
        if let Some(s) = self.summary.get() {
            return Ok(s.clone_ref(py));
        }
        let rms_slope = py.detach(|| self.setup.rms_slope());
        let (sol, plastic) = (&self.solution, self.plastic_fraction);
        let made = self.setup.summary(py, sol, rms_slope, plastic)?;
        Ok(self.summary.get_or_init(|| made).clone_ref(py))
    }
    /// Sheet position z = u + c, float64 (ny, nx), in the heights' unit (gfmd-relax
    /// --fields displacement).
    #[getter]
    fn displacement(&self, py: Python<'_>) -> PyResult<Py<PyArray2<f64>>> {
        Ok(self.fields(py)?.0.clone_ref(py))
    }
    /// Gap g = z − h ≥ 0, float64 (ny, nx), in the heights' unit (gfmd-relax --fields gap).
    #[getter]
    fn gap(&self, py: Python<'_>) -> PyResult<Py<PyArray2<f64>>> {
        Ok(self.fields(py)?.1.clone_ref(py))
    }
    fn __repr__(&self) -> String {
        format!(
            "RelaxResult(mean_pressure={:e}, area_fraction={}, iterations={}, residual={:e}, seconds={:.3})",
            self.mean_pressure, self.area_fraction, self.iterations, self.residual, self.seconds
        )
    }
}

/// The loads of `pressure` (a number or a sequence of numbers) and whether it was a sequence.
fn loads(values: &Bound<'_, PyAny>, name: &str) -> PyResult<(Vec<f64>, bool)> {
    if let Ok(p) = values.extract::<f64>() {
        return Ok((vec![p], false));
    }
    match values.extract::<Vec<f64>>() {
        Ok(v) if v.is_empty() => Err(PyValueError::new_err(format!("{name}: an empty list"))),
        Ok(v) => Ok((v, true)),
        Err(_) => Err(PyTypeError::new_err(format!(
            "{name} must be a number or a sequence of numbers, got {}",
            values.get_type().name()?
        ))),
    }
}

/// Calls the progress callback (and checks for Ctrl-C) at most every `interval` seconds, with
/// the GIL taken for the call; an exception stops the solve and is raised in its place.
struct Progress {
    callback: Option<Py<PyAny>>,
    interval: f64,
    last: Mutex<Instant>,
    error: Mutex<Option<PyErr>>,
}

impl Progress {
    fn report(&self, iteration: usize, residual: f64) {
        let mut last = self.last.lock().unwrap_or_else(|e| e.into_inner());
        if last.elapsed().as_secs_f64() < self.interval {
            return;
        }
        let outcome = Python::attach(|py| {
            py.check_signals()?;
            match &self.callback {
                Some(cb) => cb.call1(py, (iteration, residual)).map(drop),
                None => Ok(()),
            }
        });
        *last = Instant::now();
        if let Err(e) = outcome {
            *self.error.lock().unwrap_or_else(|e| e.into_inner()) = Some(e);
            drop(last);
            // Unwinds out of the solver to `solve_released` (no panic message: not a panic hook).
            resume_unwind(Box::new(Interrupted));
        }
    }
}

/// `solve` with the GIL released; the progress callback's exception, a Ctrl-C or a panic
/// come back as the exception to raise.
fn solve_released(
    py: Python<'_>,
    problem: &Problem,
    opts: &Options,
    progress: &Progress,
) -> PyResult<Solution> {
    let outcome = py.detach(|| catch_unwind(AssertUnwindSafe(|| solve(problem, opts))));
    match outcome {
        Ok(r) => r.map_err(to_py),
        Err(payload) if payload.is::<Interrupted>() => Err(progress
            .error
            .lock()
            .unwrap_or_else(|e| e.into_inner())
            .take()
            .unwrap_or_else(|| PyRuntimeError::new_err("the solve was interrupted"))),
        Err(payload) => guarded(|| resume_unwind(payload)),
    }
}

/// Press an elastic half-space (p(q) = |q| E'/2 u(q)) onto the rigid surface `heights` with a
/// hard wall and relax it, at a mean pressure (load control) or an approach (displacement
/// control), as gfmd-relax does: the same pressure, bit for bit, and the same summary.
///
/// Units are those of the heights: lattice units (a = 1, where E' = 8/3 from λ = μ = 1) for a
/// generated surface; for heights in metres give modulus and pressure in Pa, dx in metres.
///
/// Residual (every solver stops on it): r = max over nodes of |min(p/p̄, g/h_rms)|, the gap g
/// from u = G*p and the rigid position that removes all penetration, or |mean p/p̄ − 1| where
/// that is larger (load control).
///
/// Args:
///     heights: rigid surface, float64 (ny, nx), finite (float32, integers and any memory
///         order are converted).
///     pressure: mean pressure p̄ (> 0), or a sequence of them: one solve each, each starting
///         from the one before where that pays, as gfmd-relax --pressure P1,P2,… does. With
///         adhesion any finite p̄ (zero, or negative: tension), and a sequence is a path: each
///         load is found by a root-find on the approach from the step before, on the branch
///         it follows where that is stable under a load; a tension beyond its pull-off raises
///         ConvergenceError. The summary's approach is then the approach found.
///     approach: approach d instead (bccg and cg), or a sequence of them: a path, each step
///         starting from the one before, as gfmd-relax --approach d1,d2,… does. The sheet's
///         rigid position is max(h) − d; d ≥ 0 except with adhesion.
///     solver: "bccg" (bound-constrained conjugate gradient, the default), "cg" (Polonsky &
///         Keer), "fire" (FIRE) or "gfmd" (the paper's damped dynamics); fire and gfmd take
///         load control on periodic grids.
///     tol: residual to reach, in [1e-15, 1).
///     modulus: effective modulus E' = E/(1 − ν²); default 8/3, lattice units (λ = μ = 1).
///     boundary: "periodic", or "free" (zero padding to 2N: an open patch, a measured map).
///     dx, dy: node spacing, in the heights' unit (dy defaults to dx).
///     max_iter: iterations after which a solve short of tol fails.
///     step_factor: scale of the time step of gfmd and fire.
///     progress: called as progress(iteration, residual) at most every progress_interval
///         seconds, with the GIL held; an exception it raises (and Ctrl-C) stops the solve
///         and is raised from relax.
///     progress_interval: seconds between progress calls (and checks for Ctrl-C).
///     hardness: penetration hardness H in the pressure's unit (gfmd-relax --hardness):
///         perfectly plastic nodes, 0 ≤ p ≤ H; bccg and cg, and H at least the mean pressure.
///         The summary's hardness and plastic_fraction are None without it.
///     kernel: the elastic solid (gfmd-relax --kernel): "continuum" (the half-space) or
///         "lattice" (the semi-infinite simple-cubic lattice; periodic, square pixels).
///     thickness, poisson: a continuum layer of this thickness (in the heights' unit) and
///         Poisson's ratio (default 0.25) bonded to a rigid base (gfmd-relax --thickness).
///     adhesion, work, range: an adhesive law beside the hard wall (gfmd-relax --adhesion
///         --work --range): "exp" (energy per area −W exp(−g/ρ)) or "dugdale" (traction W/ρ for
///         gaps g below ρ), W ≥ 0 an energy per area (pressure × length), ρ > 0 in the heights'
///         unit; bccg, periodic, approach or load control. The pressure is then the net traction,
///         negative where attractive, and the summary gains adhesion, work, range and
///         attractive_fraction (None without adhesion).
///
/// Returns:
///     RelaxResult (.pressure, .displacement, .gap, .iterations, .residual, .area_fraction,
///     .seconds, .mean_pressure, .contact_nodes, .summary), or a list of them, one per load,
///     when pressure or approach is a sequence.
///
/// Raises:
///     TypeError: heights not a 2-D real array; pressure not a number or a sequence.
///     ValueError: NaN or infinite heights, a load that is negative, zero or not finite (with
///         adhesion: not finite), an unknown solver or boundary, a tolerance out of range
///         (gfmd-relax's message).
///     ConvergenceError: tol not reached within max_iter, or with adhesion a load beyond the
///         pull-off (a RuntimeError); in a path the message names the step and its value.
///
/// The GIL is released while solving: other Python threads run meanwhile.
#[pyfunction]
#[pyo3(
    text_signature = "(heights, pressure=None, approach=None, solver='bccg', tol=1e-8, modulus=2.6666666666666665, boundary='periodic', *, dx=1.0, dy=None, max_iter=200000, step_factor=1.0, progress=None, progress_interval=0.1, hardness=None, kernel='continuum', thickness=None, poisson=None, adhesion=None, work=None, range=None)"
)]
#[pyo3(signature = (heights, pressure=None, approach=None, solver="bccg", tol=1e-8, modulus=gfmd::elastic::LATTICE_MODULUS, boundary="periodic", *, dx=1.0, dy=None, max_iter=200_000, step_factor=1.0, progress=None, progress_interval=0.1, hardness=None, kernel="continuum", thickness=None, poisson=None, adhesion=None, work=None, range=None))]
#[allow(clippy::too_many_arguments)]
pub(crate) fn relax(
    py: Python<'_>,
    heights: &Bound<'_, PyAny>,
    pressure: Option<&Bound<'_, PyAny>>,
    approach: Option<&Bound<'_, PyAny>>,
    solver: &str,
    tol: f64,
    modulus: f64,
    boundary: &str,
    dx: f64,
    dy: Option<f64>,
    max_iter: usize,
    step_factor: f64,
    progress: Option<Py<PyAny>>,
    progress_interval: f64,
    hardness: Option<f64>,
    kernel: &str,
    thickness: Option<f64>,
    poisson: Option<f64>,
    adhesion: Option<&str>,
    work: Option<f64>,
    range: Option<f64>,
) -> PyResult<Py<PyAny>> {
    guarded(|| {
        let solvers = Solver::ALL.map(|s| (s.name(), s));
        let solver = choice("solver", solver, &solvers)?;
        let periodic = choice("boundary", boundary, &[("periodic", true), ("free", false)])?;
        let (controls, listed) = match (pressure, approach) {
            (Some(_), Some(_)) => {
                return Err(PyValueError::new_err("give pressure or approach, not both"))
            }
            (Some(p), None) => {
                let (v, listed) = loads(p, "pressure")?;
                (v.into_iter().map(Control::Pressure).collect::<Vec<_>>(), listed)
            }
            (None, Some(d)) => {
                let (v, listed) = loads(d, "approach")?;
                (v.into_iter().map(Control::Approach).collect::<Vec<_>>(), listed)
            }
            (None, None) => return Err(PyValueError::new_err("give pressure or approach")),
        };
        let surf = field_of(field_2d(py, heights, "heights")?, dx, dy, "a", periodic)?;
        let grid = surf.grid();
        if !grid.periodic && (grid.nx < 2 || grid.ny < 2) {
            return Err(PyValueError::new_err(format!(
                "a free boundary needs at least 2x2 nodes to pad, got {}x{}",
                grid.ny, grid.nx
            )));
        }
        let progress = Progress {
            callback: progress,
            interval: progress_interval,
            last: Mutex::new(Instant::now()),
            error: Mutex::new(None),
        };
        let interface = Interface::from_options(hardness, adhesion, work, range).map_err(to_py)?;
        let solid = Solid::from_options(modulus, Some(kernel), thickness, poisson, grid.dx)
            .map_err(to_py)?;
        // The one copy of the heights is field_2d's; the solves and the results share it.
        let setup = Arc::new(Setup {
            surf,
            grid,
            solid,
            interface,
            solver,
            tol,
            max_iter,
            step_factor,
            rms_slope: OnceLock::new(),
        });
        let results = Setup::run(&setup, py, &controls, &progress)?;
        if listed {
            Ok(PyList::new(py, results)?.into_any().unbind())
        } else {
            Ok(results.into_iter().next().expect("one load").into_pyobject(py)?.into_any().unbind())
        }
    })
}

/// One call's surface and solver settings, shared by its loads and their results.
struct Setup {
    /// The heights in C order (field_2d's array).
    surf: Field,
    grid: Grid,
    solid: Solid,
    interface: Interface,
    solver: Solver,
    tol: f64,
    max_iter: usize,
    step_factor: f64,
    /// ḡ for κ in the summary (None for a flat surface), computed when a summary is first
    /// asked for: a transform of the heights that the solve does not need.
    rms_slope: OnceLock<Option<f64>>,
}

impl Setup {
    fn problem(&self, control: Control) -> Problem<'_> {
        let (solid, interface) = (self.solid, self.interface);
        // field_2d's array is in standard order; anything else fails validate's length check.
        let heights = self.surf.data.as_slice().unwrap_or_default();
        Problem { heights, grid: self.grid, solid, control, interface }
    }

    fn rms_slope(&self) -> Option<f64> {
        *self.rms_slope.get_or_init(|| {
            gfmd::asperity::SpectralMoments::of_field(&self.surf).ok().map(|m| m.rms_slope())
        })
    }

    /// Every load checked first, then solved in order, each from the one before where that
    /// pays (gfmd-relax's order, so its bits). One load is checked by its solve alone: the
    /// checks pass over every node, and a second pass would add to the call.
    fn run(
        self: &Arc<Self>,
        py: Python<'_>,
        controls: &[Control],
        progress: &Progress,
    ) -> PyResult<Vec<RelaxResult>> {
        if let [_, _, ..] = controls {
            for c in controls {
                self.problem(*c).validate().map_err(to_py)?;
            }
        }
        let report = |it: usize, r: f64| progress.report(it, r);
        // A failed step of a path (gfmd-relax's path.csv runs) is named by its number.
        let path = self.interface.adhesion().is_some()
            || matches!(controls, [Control::Approach(_), _, ..]);
        // The pressure and approach of the step before.
        let mut previous: Option<(Vec<f64>, Option<f64>)> = None;
        let mut results = Vec::new();
        for (k, &control) in controls.iter().enumerate() {
            let problem = self.problem(control);
            let opts = Options {
                solver: self.solver,
                tol: self.tol,
                max_iter: self.max_iter,
                step_factor: self.step_factor,
                progress: Some(&report),
                start: previous.as_ref().map(|(p, _)| p.as_slice()),
                start_approach: previous.as_ref().and_then(|(_, d)| *d),
                slab: None,
            };
            // Whether the next load starts from this one: asked only where there is a next
            // load, since the answer takes a pass over the heights.
            let keep = k + 1 < controls.len() && uses_given_start(&problem, &opts);
            let sol = solve_released(py, &problem, &opts, progress)?;
            if !sol.converged {
                let why = sol.failure.clone().unwrap_or_else(|| {
                    format!(
                        "did not reach --tol {:e} within --max-iter {}",
                        self.tol, self.max_iter
                    )
                });
                let step = if path { format!("{}: ", control.step_name(k)) } else { String::new() };
                return Err(ConvergenceError::new_err(format!(
                    "{step}{why}: residual {:e} after {} iterations ({:.2} s); no result written",
                    sol.residual, sol.iterations, sol.seconds
                )));
            }
            // The start of the next load only: the last load's pressure is not copied.
            previous = keep.then(|| (sol.pressure.clone(), sol.approach));
            results.push(self.result(py, sol, control));
        }
        Ok(results)
    }

    /// The result of one solve: its pressure becomes the array (no copy).
    fn result(
        self: &Arc<Self>,
        py: Python<'_>,
        mut sol: Solution,
        control: Control,
    ) -> RelaxResult {
        let grid = self.grid;
        let plastic_fraction = plastic_fraction(self.interface, &sol.pressure);
        let pressure = to_numpy(py, std::mem::take(&mut sol.pressure), (grid.ny, grid.nx));
        // The iteration history is gfmd-relax --history's, not part of the result.
        sol.history = Vec::new();
        RelaxResult {
            pressure,
            iterations: sol.iterations,
            residual: sol.residual,
            area_fraction: sol.area_fraction,
            seconds: sol.seconds,
            mean_pressure: sol.mean_pressure,
            contact_nodes: sol.contact_nodes,
            setup: Arc::clone(self),
            control,
            solution: sol,
            plastic_fraction,
            summary: OnceLock::new(),
            fields: OnceLock::new(),
        }
    }

    /// summary.csv's row of one solve, as gfmd-relax writes it, as a dict (None where empty).
    fn summary(
        &self,
        py: Python<'_>,
        sol: &Solution,
        rms_slope: Option<f64>,
        plastic_fraction: Option<f64>,
    ) -> PyResult<Py<PyDict>> {
        let summary = PyDict::new(py);
        let (grid, modulus) = (self.grid, self.solid.modulus);
        let reduced_pressure = rms_slope.map(|g| sol.mean_pressure / (modulus * g));
        let approach = sol.approach;
        let thickness = self.solid.kernel.thickness();
        let adhesive = self.interface.adhesion();
        let attractive = adhesive.map(|_| sol.attractive_nodes as f64 / grid.len() as f64);
        let row: [(&str, Py<PyAny>); 31] = [
            ("n", grid.nx.into_pyobject(py)?.into_any().unbind()),
            ("nx", grid.nx.into_pyobject(py)?.into_any().unbind()),
            ("ny", grid.ny.into_pyobject(py)?.into_any().unbind()),
            ("mean_pressure", sol.mean_pressure.into_pyobject(py)?.into_any().unbind()),
            ("area_fraction", sol.area_fraction.into_pyobject(py)?.into_any().unbind()),
            ("contact_nodes", sol.contact_nodes.into_pyobject(py)?.into_any().unbind()),
            ("iterations", sol.iterations.into_pyobject(py)?.into_any().unbind()),
            ("residual", sol.residual.into_pyobject(py)?.into_any().unbind()),
            ("tol", self.tol.into_pyobject(py)?.into_any().unbind()),
            ("seconds", sol.seconds.into_pyobject(py)?.into_any().unbind()),
            ("solver", self.solver.name().into_pyobject(py)?.into_any().unbind()),
            ("modulus", modulus.into_pyobject(py)?.into_any().unbind()),
            (
                "boundary",
                if grid.periodic { "periodic" } else { "free" }
                    .into_pyobject(py)?
                    .into_any()
                    .unbind(),
            ),
            ("kernel", self.solid.kernel.name().into_pyobject(py)?.into_any().unbind()),
            ("thickness", thickness.into_pyobject(py)?.into_any().unbind()),
            ("approach", approach.into_pyobject(py)?.into_any().unbind()),
            ("time_step", sol.time_step.into_pyobject(py)?.into_any().unbind()),
            (
                "operator_applications",
                sol.operator_applications.into_pyobject(py)?.into_any().unbind(),
            ),
            ("point_updates", sol.point_updates.into_pyobject(py)?.into_any().unbind()),
            (
                "coarse_applications",
                sol.cascade_applications.into_pyobject(py)?.into_any().unbind(),
            ),
            ("rms_slope", rms_slope.into_pyobject(py)?.into_any().unbind()),
            ("reduced_pressure", reduced_pressure.into_pyobject(py)?.into_any().unbind()),
            (
                "kappa",
                reduced_pressure
                    .filter(|x| *x > 0.0)
                    .map(|x| sol.area_fraction / x)
                    .into_pyobject(py)?
                    .into_any()
                    .unbind(),
            ),
            ("ranks", py.None()),
            ("exchange_seconds", sol.exchange_seconds.into_pyobject(py)?.into_any().unbind()),
            ("hardness", self.interface.hardness().into_pyobject(py)?.into_any().unbind()),
            ("plastic_fraction", plastic_fraction.into_pyobject(py)?.into_any().unbind()),
            ("adhesion", adhesive.map(|l| l.law.name()).into_pyobject(py)?.into_any().unbind()),
            ("work", adhesive.map(|l| l.work).into_pyobject(py)?.into_any().unbind()),
            ("range", adhesive.map(|l| l.range).into_pyobject(py)?.into_any().unbind()),
            ("attractive_fraction", attractive.into_pyobject(py)?.into_any().unbind()),
        ];
        for (k, v) in row {
            summary.set_item(k, v)?;
        }
        Ok(summary.unbind())
    }
}
