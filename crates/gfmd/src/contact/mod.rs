//! Frictionless contact of an elastic half-space with a rigid rough surface (a hard wall,
//! perfectly plastic asperities of a given hardness, or the hard wall with an adhesive
//! traction: [`Interface`]), solved four ways that all stop on the same residual; adhesion, a
//! nonconvex problem, by `bccg`'s projected L-BFGS on the gap (`contact/adhesion.rs`), under a
//! load by a root-find on the approach around it (`contact/adhesive_load.rs`).
//!
//! Conventions: the rigid surface has heights h(r); the elastic sheet sits at z(r) = u(r) + c,
//! where u = G * p is the displacement caused by the contact pressure p (zero-mean on a
//! periodic grid) and c is the rigid position of the sheet. The gap is g = z − h. A solution has
//! g ≥ 0, p ≥ 0 and p g = 0 everywhere, and either a mean pressure p̄ (load control) or a mean
//! sheet position c = max(h) − d for an approach d (displacement control).
//!
//! **Residual** (the one stopping rule of every solver, see [`natural_residual`]): with the
//! pressure scale P (the target mean pressure) and the length scale ℓ (rms height of the
//! surface), r = max over nodes of |min(p/P, g/ℓ)|, and in load control also |mean(p)/p̄ − 1|.
//! It is zero exactly at a solution, and it measures penetration (g < 0), tensile pressure
//! (p < 0) and violated complementarity (p > 0 and g > 0) alike. With a hardness H the node
//! term is |mid((p − H)/P, g/ℓ, p/P)| ([`Interface::node_residual`]), and the rigid position
//! removes the penetration of the nodes below H. With adhesion P is at least W/ρ (a load may
//! be zero or tensile) and the load term is |mean(p) − p̄|/P. For a pressure field alone
//! (what `gfmd-relax` writes), g is computed from u = G * p with the rigid position c that
//! just removes all penetration, so the reported residual can be recomputed from the output by
//! anyone ([`evaluate`]).
//!
//! Solvers: `bccg` (the default), a bound-constrained conjugate gradient on the pressure
//! preconditioned by the elastic stiffness; `cg`, the constrained conjugate gradient of
//! Polonsky & Keer (Wear 231, 206, 1999); `fire`, FIRE (Bitzek et al., PRL 97, 170201, 2006)
//! on the sheet's equations of motion with Fourier-space masses that give every elastic mode
//! the same frequency; `gfmd`, the damped dynamics of the paper (unit masses, time step from
//! the stiffest mode, damping critical for the softest one). `bccg` and `cg` also solve
//! displacement control and free boundaries; `fire` and `gfmd` take load control on periodic
//! grids.

mod adhesion;
mod adhesive_load;
mod bccg;
mod dynamics;
mod interface;
mod polonsky_keer;
mod two_level;

pub use adhesion::energy_and_gradient;
pub use interface::{Adhesion, AdhesionLaw, Interface, EXP_ATTRACTIVE_SHARE};

use crate::elastic;
use crate::error::{Error, Result};
use crate::fft::Convolver;
pub use crate::grid::Grid;
use crate::slab::Slab;
use rayon::prelude::*;
use std::sync::Arc;
use std::time::Instant;

/// Which algorithm solves the contact problem (`gfmd-relax --solver`).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Solver {
    /// The paper's damped dynamics of the sheet: unit masses, time step from the stiffest
    /// mode, damping critical for the softest one. Load control, periodic grids.
    Gfmd,
    /// FIRE (Bitzek et al. 2006) on the same equations of motion, Fourier-space masses. Load
    /// control, periodic grids.
    Fire,
    /// The constrained conjugate gradient of Polonsky & Keer (1999).
    Cg,
    /// Bound-constrained conjugate gradient on the pressure, preconditioned by the stiffness
    /// E'|q|/2 on the free set (two-level on fragmented contact); the default.
    Bccg,
}

impl Solver {
    /// The name `--solver` takes and `summary.csv` records: `gfmd`, `fire`, `cg`, `bccg`.
    pub fn name(self) -> &'static str {
        match self {
            Solver::Gfmd => "gfmd",
            Solver::Fire => "fire",
            Solver::Cg => "cg",
            Solver::Bccg => "bccg",
        }
    }
    /// Every solver, in the order the studies run them.
    pub const ALL: [Solver; 4] = [Solver::Gfmd, Solver::Fire, Solver::Cg, Solver::Bccg];
}

/// What is held fixed: the load (mean pressure) or the sheet's position (approach).
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Control {
    /// Mean pressure p̄ (load per area).
    Pressure(f64),
    /// Approach d: the sheet's rigid position is max(h) − d.
    Approach(f64),
}

impl Control {
    /// The name of step `step` of a path of these controls in messages: `step K (approach d)`
    /// or `step K (load p)`.
    pub fn step_name(self, step: usize) -> String {
        match self {
            Control::Approach(d) => format!("step {step} (approach {d})"),
            Control::Pressure(p) => format!("step {step} (load {p})"),
        }
    }
}

/// One contact problem. Heights are row-major (ny, nx).
#[derive(Clone, Copy, Debug)]
pub struct Problem<'a> {
    /// Heights h of the rigid surface, one per node, in the grid's length unit; finite.
    pub heights: &'a [f64],
    /// Size, spacing and boundary: periodic, or free (zero padding to 2N, Hockney).
    pub grid: Grid,
    /// The elastic solid: effective modulus E' = E/(1 − ν²) and kernel.
    pub solid: elastic::Solid,
    /// Load control (mean pressure p̄) or displacement control (approach d).
    pub control: Control,
    /// The law at the interface: the hard wall, or plastic hardness (solved by `bccg` and `cg`).
    pub interface: Interface,
}

/// How to solve: the solver, when to stop, and what to report on the way.
pub struct Options<'a> {
    /// The algorithm; default [`Solver::Bccg`].
    pub solver: Solver,
    /// Stop when the residual (module docs) is at most this; default 1e-8, accepted in
    /// [`MIN_TOL`, 1).
    pub tol: f64,
    /// Iterations after which a solve that has not reached `tol` stops, not converged; default
    /// ([`Options::default`]) 100 000. gfmd-relax's `--max-iter` and the Python module's
    /// `relax(max_iter=…)` set it themselves, to 200 000 unless given.
    pub max_iter: usize,
    /// Multiplies the default time step of `gfmd` (1.4/ω_max) or the maximum step of `fire`
    /// (1/ω in mass-weighted units). 1 is the default; ≥ 2/1.4 makes `gfmd` unstable.
    pub step_factor: f64,
    /// Called after every iteration with (iteration, residual).
    pub progress: Option<&'a (dyn Fn(usize, f64) + Sync)>,
    /// A pressure to start from where the solver has no better start (bccg, where its
    /// multi-resolution start does not apply; the others ignore it), e.g. the solution at a
    /// neighbouring load; rescaled to the target load.
    pub start: Option<&'a [f64]>,
    /// With adhesion under a load: the approach of `start` (the [`Solution::approach`] of the
    /// step before), where the search for the load's approach begins; without it the search
    /// begins at approach 0 (the sheet on the highest summit). Ignored otherwise.
    pub start_approach: Option<f64>,
    /// The ranks the field is shared by, if more than this process (`--features mpi`): the
    /// heights are this rank's rows, and so is the solution's pressure. Solved by `bccg` or
    /// `cg` on a periodic grid, in bands of [`band_rows`].
    pub slab: Option<&'a Arc<Slab>>,
}

impl Default for Options<'_> {
    fn default() -> Self {
        Options {
            solver: Solver::Bccg,
            tol: 1e-8,
            max_iter: 100_000,
            step_factor: 1.0,
            progress: None,
            start: None,
            start_approach: None,
            slab: None,
        }
    }
}

/// One row of `history.csv`.
#[derive(Clone, Copy, Debug, Default, PartialEq, serde::Serialize)]
pub struct HistoryRow {
    /// Iteration number, from 0 (the start).
    pub iteration: usize,
    /// Wall-clock seconds since the solve started.
    pub seconds: f64,
    /// The solver's residual at this iteration, in the form of the stopping rule.
    pub residual: f64,
    /// Fraction of the nodes in contact, A_real/A0, at this iteration.
    pub area_fraction: f64,
    /// Green's function applications (forward + inverse transform pairs, fine-grid equivalents)
    /// the solve has made so far, a cascade start's before the first row not counted: with
    /// `seconds`, what each iteration costs against the transforms it makes.
    pub applications: f64,
}

/// The result of a solve, converged or not (`converged` says which).
#[derive(Clone, Debug)]
pub struct Solution {
    /// Contact pressure p ≥ 0 at every node, row-major (ny, nx), in the unit of E'.
    pub pressure: Vec<f64>,
    /// p̄, the mean of `pressure` over all nodes (the load per nominal area).
    pub mean_pressure: f64,
    /// Nodes with p > 0; with adhesion, the nodes on the wall (g = 0, the repulsive contact).
    pub contact_nodes: usize,
    /// A_real/A0 = `contact_nodes` over the number of nodes.
    pub area_fraction: f64,
    /// With adhesion, the nodes of the attractive zone ([`Adhesion::is_attractive`]); else 0.
    pub attractive_nodes: usize,
    /// With adhesion, the gap the solver ends on, exactly 0 on the repulsive contact; else None.
    pub gap: Option<Vec<f64>>,
    /// The approach of the solution: the one given in displacement control, with adhesion under
    /// a load the one found; None under a load without adhesion.
    pub approach: Option<f64>,
    /// Iterations the solver made (with adhesion under a load, every solve of the search).
    pub iterations: usize,
    /// [`evaluate`] of `pressure`.
    pub residual: f64,
    /// Whether `residual` ≤ the tolerance and the solver did not stop early (`failure`).
    pub converged: bool,
    /// Wall-clock seconds of the whole solve.
    pub seconds: f64,
    /// One row per logged iteration (`history.csv`).
    pub history: Vec<HistoryRow>,
    /// Time step of the dynamics solvers (the largest one reached, for `fire`).
    pub time_step: Option<f64>,
    /// Why the solver stopped early, if it did (divergence, stagnation).
    pub failure: Option<String>,
    /// How many times the elastic operator (one forward and one inverse FFT) was applied; a
    /// forward transform whose inverse was not needed counts a half.
    pub operator_applications: f64,
    /// bccg's multi-resolution start: the applications made on coarser grids, each counted as
    /// the fraction of one on this grid that it costs (a quarter per halving).
    pub cascade_applications: f64,
    /// How many displacement updates added point responses instead (cg: a few nodes whose
    /// pressure jumped off the step), each a streaming pass per node.
    pub point_updates: usize,
    /// On the ranks of an MPI job: the seconds this rank spent in the all-to-alls of the
    /// transforms (packing included); `None` in one process.
    pub exchange_seconds: Option<f64>,
}

impl Options<'_> {
    /// Log one iteration: a history row and the progress callback.
    pub(crate) fn record(
        &self,
        history: &mut Vec<HistoryRow>,
        iteration: usize,
        clock: Instant,
        residual: f64,
        area_fraction: f64,
        applications: f64,
    ) {
        history.push(HistoryRow {
            iteration,
            seconds: clock.elapsed().as_secs_f64(),
            residual,
            area_fraction,
            applications,
        });
        if let Some(cb) = self.progress {
            cb(iteration, residual);
        }
    }
}

/// Pressure and length scales of the residual.
#[derive(Clone, Copy, Debug)]
pub struct Scales {
    /// P: the target mean pressure p̄ (or, in displacement control, the field's own mean).
    pub pressure: f64,
    /// ℓ: the rms height of the surface (a flat one borrows p̄ L / E').
    pub length: f64,
}

/// Σ values, added in chunks of fixed length and the chunks in order, so that the sum (and
/// every number reported from it) is the same on any number of threads; rayon's `sum` splits
/// where the threads steal, which moved the last digits of summary.csv between runs.
pub(crate) fn ordered_sum(values: &[f64]) -> f64 {
    ordered_sum_of(values, |v| v)
}

/// Σ f(v) over values, added as `ordered_sum` adds.
pub(crate) fn ordered_sum_of(values: &[f64], f: impl Fn(f64) -> f64 + Sync) -> f64 {
    let chunks: Vec<f64> =
        values.par_chunks(4096).map(|c| c.iter().map(|v| f(*v)).sum::<f64>()).collect();
    chunks.iter().sum()
}

/// Σ of each row of a field `nx` columns wide.
pub(crate) fn row_sums(values: &[f64], nx: usize) -> Vec<[f64; 1]> {
    values.par_chunks(nx).map(|r| [r.iter().sum::<f64>()]).collect()
}

/// The rms of a field `nx` columns wide about its mean, summed by rows in row order (on a
/// slab, over every rank's rows), so that one process and the ranks get the same number.
pub(crate) fn rms_by_rows(values: &[f64], nx: usize, slab: Option<&Arc<Slab>>) -> f64 {
    let total = |rows: Vec<[f64; 1]>| crate::slab::sum_rows(slab, &rows)[0];
    let n = slab.map_or(values.len(), |s| s.ny * s.nx) as f64;
    let mean = total(row_sums(values, nx)) / n;
    let deviations: Vec<[f64; 1]> = values
        .par_chunks(nx)
        .map(|r| [r.iter().map(|v| (v - mean) * (v - mean)).sum::<f64>()])
        .collect();
    (total(deviations) / n).sqrt()
}

/// The largest of `local` over the ranks of `slab` (`local` itself in one process).
pub(crate) fn all_max(slab: Option<&Arc<Slab>>, local: f64) -> f64 {
    slab.map_or(local, |s| s.max([local])[0])
}

/// The residual's scales without a load: the rms height of the whole surface (on a slab, of
/// every rank's rows) and the pressure scale that goes with it.
pub(crate) fn base_scales(problem: &Problem, slab: Option<&Arc<Slab>>) -> Scales {
    problem.scales_with_rms(0.0, rms_by_rows(problem.heights, problem.grid.nx, slab))
}

pub(crate) fn max_of(values: &[f64]) -> f64 {
    values.par_iter().cloned().reduce(|| f64::NEG_INFINITY, f64::max)
}

impl Problem<'_> {
    /// Refuse a problem no solver can take: heights that do not match the grid or are not
    /// finite, a grid too large for memory, a solid [`elastic::Solid::check`] refuses (a
    /// modulus that is not positive and finite, a kernel this grid cannot take), a load that is
    /// not positive and finite, a load beyond [`MAX_DIMENSIONLESS_LOAD`], a periodic approach
    /// at or past full contact.
    pub fn validate(&self) -> Result<()> {
        if self.heights.len() != self.grid.len() || self.grid.is_empty() {
            return Err(Error::input("heights do not match the grid"));
        }
        // bccg peaks at 55.7 bytes per node at 4096² (periodic; its coarse grids, the point
        // responses and the surface the tool read included); the margin is kept for cg and the
        // other solvers, and a free boundary transforms a grid four times larger.
        let per_node =
            if !self.grid.periodic { 400.0 } else { periodic_bytes_per_node(self.solid) };
        crate::memory::require(
            self.grid.len() as f64 * per_node,
            &format!("relaxing a {}x{} grid", self.grid.nx, self.grid.ny),
        )?;
        // The scans of every node run in parallel; the first bad node is looked for only then.
        if self.heights.par_iter().any(|v| !v.is_finite()) {
            let i = self.heights.iter().position(|v| !v.is_finite()).unwrap_or_default();
            let count = self.heights.iter().filter(|v| !v.is_finite()).count();
            return Err(Error::input(format!(
                "{count} undefined (NaN or infinite) heights, the first at row {}, column {}; fill them first",
                i / self.grid.nx,
                i % self.grid.nx
            )));
        }
        let (low, high) = self
            .heights
            .par_chunks(4096)
            .map(|c| {
                c.iter()
                    .fold((f64::INFINITY, f64::NEG_INFINITY), |(l, h), v| (l.min(*v), h.max(*v)))
            })
            .reduce(|| (f64::INFINITY, f64::NEG_INFINITY), |(l, h), (a, b)| (l.min(a), h.max(b)));
        check_height_range(low, high)?;
        let (Control::Pressure(p) | Control::Approach(p)) = self.control;
        if p.abs() > MAX_HEIGHT {
            return Err(Error::input(format!(
                "a load of {p:e} is outside the supported range (at most {MAX_HEIGHT:e}): rescale the problem"
            )));
        }
        self.solid.check(self.grid)?;
        check_interface(self)?;
        match self.control {
            // With adhesion a load may be zero or tensile.
            Control::Pressure(p) if self.interface.adhesion().is_some() && !p.is_finite() => {
                Err(Error::input(format!("the mean pressure must be finite, got {p}")))
            }
            Control::Pressure(p) if self.interface.adhesion().is_none() && !(p > 0.0 && p.is_finite()) => {
                Err(Error::input(format!("the mean pressure must be positive and finite, got {p}")))
            }
            // An adhesive sheet above the highest summit still feels the attraction.
            Control::Approach(d) if self.interface.adhesion().is_none() && (!d.is_finite() || d < 0.0) => {
                Err(Error::input(format!("the approach must be non-negative and finite, got {d}")))
            }
            Control::Approach(d) if !d.is_finite() => {
                Err(Error::input(format!("the approach must be finite, got {d}")))
            }
            Control::Pressure(p) if self.dimensionless_load(p) > MAX_DIMENSIONLESS_LOAD => Err(Error::input(format!(
                "the load p̄/(E' ḡ) = {:e} (ḡ the rms slope) is beyond {MAX_DIMENSIONLESS_LOAD:e}, far past full contact \
                 (which is reached near 1), where the solution is round-off: give a smaller --pressure or a larger --modulus",
                self.dimensionless_load(p)
            ))),
            // With a hardness the plastic nodes overlap the surface, so the mean gap may be
            // negative: any approach has a solution (at most every node at H). Negative
            // approaches are values only with adhesion.
            Control::Approach(d)
                if self.grid.periodic
                    && !matches!(self.interface, Interface::Plastic { .. })
                    && (d > 0.0 || self.interface.adhesion().is_some())
                    && d >= self.full_contact_approach() =>
            {
                Err(Error::input(format!(
                    "the approach {d} is at or beyond full contact (max(h) − mean(h) = {:e}): on a periodic grid the mean \
                     gap would be negative; give a smaller --approach, or --pressure",
                    self.full_contact_approach()
                )))
            }
            _ => Ok(()),
        }
    }

    /// Scales of the residual: the target mean pressure (or, in displacement control, the
    /// given one) and the rms height; a flat surface borrows the length p̄ L / E'.
    pub fn scales(&self, mean_pressure: f64) -> Scales {
        self.scales_with_rms(mean_pressure, rms_by_rows(self.heights, self.grid.nx, None))
    }

    /// `scales` with the rms height given (on a slab, that of every rank's rows).
    pub(crate) fn scales_with_rms(&self, mean_pressure: f64, h_rms: f64) -> Scales {
        let l =
            ((self.grid.nx as f64 * self.grid.dx) * (self.grid.ny as f64 * self.grid.dy)).sqrt();
        let pressure = match self.control {
            Control::Pressure(p) => p,
            Control::Approach(_) => mean_pressure,
        };
        let length = if h_rms > 0.0 {
            h_rms
        } else if pressure > 0.0 {
            pressure * l / self.solid.modulus
        } else {
            self.grid.dx
        };
        let pressure = if pressure > 0.0 { pressure } else { self.solid.modulus * length / l };
        // With adhesion the net pressure may be zero or tensile: the scale is at least the
        // largest attractive traction W/ρ.
        let pressure = match self.interface {
            Interface::Adhesive(a) => pressure.max(a.work / a.range),
            _ => pressure,
        };
        Scales { pressure, length }
    }

    /// p̄/(E' ḡ), with ḡ the rms slope by forward differences (0 for a flat surface).
    pub fn dimensionless_load(&self, p: f64) -> f64 {
        let (nx, ny, h) = (self.grid.nx, self.grid.ny, self.heights);
        let (dx, dy) = (self.grid.dx, self.grid.dy);
        let square = |v: f64, right: f64, below: f64| {
            let (gx, gy) = ((right - v) / dx, (below - v) / dy);
            gx * gx + gy * gy
        };
        // Row by row, the wrapped neighbours taken once per row rather than by an integer
        // remainder per node: the same terms in the same order.
        let sum: f64 = (0..ny)
            .into_par_iter()
            .map(|y| {
                let row = &h[y * nx..(y + 1) * nx];
                let below = &h[((y + 1) % ny) * nx..][..nx];
                let (Some(&first), Some(&last), Some(&under)) =
                    (row.first(), row.last(), below.last())
                else {
                    return 0.0;
                };
                let inner = row.windows(2).zip(below).map(|(w, b)| square(w[0], w[1], *b));
                inner.chain(std::iter::once(square(last, first, under))).sum::<f64>()
            })
            .collect::<Vec<_>>()
            .iter()
            .sum();
        let slope = (sum / h.len() as f64).sqrt();
        if slope > 0.0 {
            p / (self.solid.modulus * slope)
        } else {
            0.0
        }
    }

    /// The approach at which a periodic sheet, whose displacement has zero mean, reaches the
    /// mean height: max(h) − mean(h).
    pub fn full_contact_approach(&self) -> f64 {
        max_of(self.heights) - ordered_sum(self.heights) / self.heights.len() as f64
    }

    /// The target mean pressure in load control.
    pub(crate) fn target_pressure(&self) -> Option<f64> {
        match self.control {
            Control::Pressure(p) => Some(p),
            Control::Approach(_) => None,
        }
    }
}

/// The largest residual of a node ([`Interface::node_residual`]) over all nodes: on the hard
/// wall max |min(p/P, g/ℓ)|.
pub fn natural_residual(p: &[f64], g: &[f64], s: Scales, interface: Interface) -> f64 {
    let (inv_p, inv_l) = (1.0 / s.pressure, 1.0 / s.length);
    p.par_iter()
        .zip(g.par_iter())
        .map(|(p, g)| interface.node_residual(*p, *g, inv_p, inv_l))
        .reduce(|| 0.0, f64::max)
}

/// The load term of the residual in load control at the mean pressure `mean`: |p̄/P − 1|, and
/// with adhesion (where P may be zero or tensile) |p̄ − P| on the residual's pressure scale
/// `scale`, the term the adhesive search under a load stops on.
fn load_error(mean: f64, target: Option<f64>, interface: Interface, scale: f64) -> f64 {
    match (target, interface) {
        (Some(t), Interface::Adhesive(_)) => (mean - t).abs() / scale,
        (Some(t), _) => (mean / t - 1.0).abs(),
        (None, _) => 0.0,
    }
}

/// The elastic state of a pressure field: displacement u = G * p, rigid position c, gap.
pub struct Evaluation {
    /// The residual of the module docs: max |min(p/P, g/ℓ)|, and the load error in load control.
    pub residual: f64,
    /// Sheet position z = u + c.
    pub sheet: Vec<f64>,
    /// Gap g = z − h at every node (negative where the sheet penetrates the surface).
    pub gap: Vec<f64>,
    /// c: in load control the position that just removes all penetration, max(h − u); in
    /// displacement control max(h) − d.
    pub rigid_position: f64,
}

/// Residual of a pressure field, and the sheet and gap it implies (see the module docs).
pub fn evaluate(problem: &Problem, pressure: &[f64]) -> Evaluation {
    let mut green = elastic::green(problem.grid, problem.solid);
    evaluate_with(problem, pressure, &mut green)
}

pub(crate) fn evaluate_with(
    problem: &Problem,
    pressure: &[f64],
    green: &mut Convolver,
) -> Evaluation {
    let h = problem.heights;
    let mut sheet = vec![0.0; h.len()];
    green.apply(pressure, &mut sheet);
    let c = rigid_position(problem, pressure, &sheet, None);
    sheet.par_iter_mut().for_each(|z| *z += c);
    let gap: Vec<f64> = sheet.par_iter().zip(h.par_iter()).map(|(z, h)| z - h).collect();
    let mean_p = ordered_sum(pressure) / pressure.len() as f64;
    let s = problem.scales(mean_p);
    let residual = natural_residual(pressure, &gap, s, problem.interface).max(load_error(
        mean_p,
        problem.target_pressure(),
        problem.interface,
        s.pressure,
    ));
    Evaluation { residual, sheet, gap, rigid_position: c }
}

/// The sheet position z = u + c and the gap z − h of a pressure field shared by the ranks of
/// `slab` (this rank's rows of each), the same numbers as [`evaluate`]'s in one process.
pub fn sheet_on_slab(
    problem: &Problem,
    pressure: &[f64],
    slab: &Arc<Slab>,
) -> (Vec<f64>, Vec<f64>) {
    let h = problem.heights;
    let mut green = elastic::green_on_slab(problem.grid, problem.solid, Arc::clone(slab));
    let mut sheet = vec![0.0; h.len()];
    green.apply(pressure, &mut sheet);
    let c = rigid_position(problem, pressure, &sheet, Some(slab));
    sheet.par_iter_mut().for_each(|z| *z += c);
    let gap = sheet.par_iter().zip(h.par_iter()).map(|(z, h)| z - h).collect();
    (sheet, gap)
}

/// In load control the position that just removes all penetration of the nodes that are not
/// plastic, max(h − u) over them (with every node plastic, min(h − u): no node lifts off); in
/// displacement control max(h) − d. On a slab, over every rank's rows.
fn rigid_position(problem: &Problem, p: &[f64], u: &[f64], slab: Option<&Arc<Slab>>) -> f64 {
    let (h, interface) = (problem.heights, problem.interface);
    let local = match problem.control {
        Control::Pressure(_) => {
            let over = |plastic: bool, pick: fn(f64, f64) -> f64, none: f64| {
                h.par_iter()
                    .zip(u.par_iter().zip(p.par_iter()))
                    .filter(|(_, (_, p))| interface.is_plastic(**p) == plastic)
                    .map(|(h, (u, _))| h - u)
                    .reduce(|| none, pick)
            };
            [over(false, f64::max, f64::NEG_INFINITY), -over(true, f64::min, f64::INFINITY)]
        }
        Control::Approach(d) => [max_of(h) - d, f64::NEG_INFINITY],
    };
    let [below, lowest_plastic] = slab.map_or(local, |s| s.max(local));
    if below > f64::NEG_INFINITY {
        below
    } else {
        -lowest_plastic
    }
}

/// The interface's parameters: a hardness positive and finite, and in load control at least
/// the mean pressure (p̄ = H is the full-plastic limit, every node at H).
fn check_interface(problem: &Problem) -> Result<()> {
    if let Interface::Adhesive(a) = problem.interface {
        return check_adhesion(problem, a);
    }
    let Interface::Plastic { hardness } = problem.interface else { return Ok(()) };
    if !(hardness > 0.0 && hardness.is_finite() && hardness <= MAX_HEIGHT) {
        return Err(Error::input(format!(
            "the hardness must be positive and finite (at most {MAX_HEIGHT:e}), got {hardness}"
        )));
    }
    match problem.control {
        Control::Pressure(p) if p > hardness => Err(Error::input(format!(
            "the hardness {hardness} is below the mean pressure {p}: no node carries more than the hardness, \
             so the mean pressure is at most the hardness (equal: every node plastic)"
        ))),
        _ => Ok(()),
    }
}

/// An adhesive law's parameters (W ≥ 0 and ρ > 0, finite) and what its solver takes: a
/// periodic grid and the memory of its L-BFGS pairs.
fn check_adhesion(problem: &Problem, a: Adhesion) -> Result<()> {
    if !(a.work >= 0.0 && a.work.is_finite() && a.work <= MAX_HEIGHT) {
        return Err(Error::input(format!(
            "the work of adhesion must be non-negative and finite (at most {MAX_HEIGHT:e}), got {}",
            a.work
        )));
    }
    if !(a.range > 0.0 && a.range.is_finite() && a.range <= MAX_HEIGHT) {
        return Err(Error::input(format!(
            "the range of adhesion must be positive and finite (at most {MAX_HEIGHT:e}), got {}",
            a.range
        )));
    }
    if !problem.grid.periodic {
        return Err(Error::input(
            "adhesion is solved on periodic grids: give --boundary periodic (the stiffness of a free boundary is not diagonal in Fourier space)",
        ));
    }
    let pairs = 2.0 * adhesion::MEMORY as f64;
    crate::memory::require(
        problem.grid.len() as f64 * 8.0 * (12.0 + pairs),
        &format!("an adhesive solve of a {}x{} grid", problem.grid.nx, problem.grid.ny),
    )
}

/// Rounds of [`fit_under_cap`] before it gives up on an exact load (each a pass over p).
const FIT_ROUNDS: usize = 16;

/// p brought to the load `total` (Σ p) without a node above `cap`: nodes above it are set to
/// it, the nodes below are scaled to carry the rest, and those the scale lifts above the cap
/// are held there, round after round until none is; where the nodes at the cap alone carry
/// more than the load, every node is scaled down. A multiplicative rescale of every node, the
/// hard wall's load correction, would take the nodes at the cap above it. Returns the load the
/// nodes with pressure cannot carry (0 where the load is met), for [`spread_at_cap`]. On a
/// slab, p is this rank's rows and every sum is over every rank's rows, in row order.
pub(crate) fn fit_under_cap(
    p: &mut [f64],
    cap: f64,
    total: f64,
    nx: usize,
    slab: Option<&Arc<Slab>>,
) -> f64 {
    for _ in 0..FIT_ROUNDS {
        let rows: Vec<[f64; 2]> = p
            .par_chunks_mut(nx)
            .map(|row| {
                row.iter_mut().fold([0.0, 0.0], |[below, at], v| {
                    // Within round-off of the cap is at the cap (else p̄ = H leaves a node a
                    // few ulps below it).
                    if *v >= cap * (1.0 - 4.0 * f64::EPSILON) {
                        *v = cap;
                        [below, at + 1.0]
                    } else {
                        [below + *v, at]
                    }
                })
            })
            .collect();
        let [below, at] = crate::slab::sum_rows(slab, &rows);
        let rest = total - cap * at;
        if !(rest > 0.0) {
            let s = total / (below + cap * at);
            if s.is_finite() && s > 0.0 {
                p.par_iter_mut().for_each(|v| *v *= s);
            }
            return 0.0;
        }
        let s = rest / below;
        if s == 1.0 {
            return 0.0;
        }
        if !(s.is_finite() && s > 0.0) {
            return rest - below;
        }
        let lifted: usize = p
            .par_iter_mut()
            .filter(|v| **v < cap)
            .map(|v| {
                *v *= s;
                if *v >= cap * (1.0 - 4.0 * f64::EPSILON) {
                    *v = cap;
                }
                usize::from(*v >= cap)
            })
            .sum();
        if slab.map_or(lifted, |s| s.sum([lifted as f64])[0] as usize) == 0 {
            return 0.0;
        }
    }
    p.par_iter_mut().for_each(|v| *v = v.min(cap));
    let [carried] = crate::slab::sum_rows(slab, &row_sums(p, nx));
    (total - carried).max(0.0)
}

/// The load `missing` placed on the nodes without pressure with the smallest gap `gap(i)`, the
/// cap each (the last the rest): where the nodes in contact are all at the cap, the load goes
/// to the next highest summits, as plastic flow spreads to them (a bearing-area step). Without
/// it the load can only be regained as fast as the iteration lets nodes enter one by one. On
/// a slab, p is this rank's rows, its first node `first_node` of the whole grid, and the nodes
/// are chosen over every rank's (ties of the gap go to the first node in row order, as in one
/// process).
pub(crate) fn spread_at_cap(
    p: &mut [f64],
    gap: impl Fn(usize) -> f64 + Sync,
    cap: f64,
    missing: f64,
    (slab, first_node): (Option<&Arc<Slab>>, usize),
) {
    if !(missing > 0.0 && cap.is_finite()) {
        return;
    }
    let mut free: Vec<(f64, usize)> = p
        .par_iter()
        .enumerate()
        .filter(|(_, p)| **p <= 0.0)
        .map(|(i, _)| (gap(i), first_node + i))
        .collect();
    let all_free = slab.map_or(free.len(), |s| s.sum([free.len() as f64])[0] as usize);
    let k = ((missing / cap).ceil() as usize).min(all_free);
    if k == 0 {
        return;
    }
    let by_gap = |a: &(f64, usize), b: &(f64, usize)| a.0.total_cmp(&b.0).then(a.1.cmp(&b.1));
    let mut chosen = smallest(free.as_mut_slice(), k, by_gap).to_vec();
    if let Some(s) = slab {
        // Every rank's k smallest hold the k smallest of the whole grid.
        let mine: Vec<f64> = chosen.iter().flat_map(|&(g, i)| [g, i as f64]).collect();
        let counts: Vec<usize> =
            s.comm().all_gather(&[mine.len() as f64]).iter().map(|c| *c as usize).collect();
        let mut all: Vec<(f64, usize)> = s
            .gather_values(&mine, &counts)
            .chunks_exact(2)
            .map(|pair| (pair[0], pair[1] as usize))
            .collect();
        chosen = smallest(all.as_mut_slice(), k, by_gap).to_vec();
    }
    for (j, &(_, i)) in chosen.iter().enumerate() {
        if let Some(v) = i.checked_sub(first_node).and_then(|i| p.get_mut(i)) {
            *v = if j + 1 < k { cap } else { (missing - cap * (k - 1) as f64).min(cap) };
        }
    }
}

/// The (at most) k smallest of `items` by `order`, sorted.
fn smallest<T>(
    items: &mut [T],
    k: usize,
    order: impl Fn(&T, &T) -> std::cmp::Ordering + Copy,
) -> &mut [T] {
    let k = k.min(items.len());
    if k == 0 {
        return &mut items[..0];
    }
    if k < items.len() {
        items.select_nth_unstable_by(k - 1, order);
    }
    let chosen = &mut items[..k];
    chosen.sort_unstable_by(order);
    chosen
}

/// The plastic nodes of a pressure field (at the hardness); none on the hard wall.
pub fn plastic_nodes(interface: Interface, pressure: &[f64]) -> usize {
    pressure.par_iter().filter(|p| interface.is_plastic(**p)).count()
}

/// The plastic nodes over all nodes, summary.csv's `plastic_fraction`; None on the hard wall.
pub fn plastic_fraction(interface: Interface, pressure: &[f64]) -> Option<f64> {
    let share = |n: usize| n as f64 / pressure.len().max(1) as f64;
    interface.hardness().map(|_| share(plastic_nodes(interface, pressure)))
}

/// The rows each band of a slab-decomposed solve by `solver` must be a whole number of (see
/// [`Slab::aligned`]): bccg's two-level correction takes blocks of 8 rows.
pub fn band_rows(solver: Solver, grid: Grid) -> usize {
    match solver {
        Solver::Bccg => bccg::band_rows(grid),
        _ => 1,
    }
}

/// The checks of [`Problem::validate`] for a field shared by the ranks of `slab` (the
/// heights are this rank's rows), and the limits of the slab-decomposed solve: `bccg` or
/// `cg`, periodic, in bands of [`band_rows`]. Every rank reaches the same verdict.
fn validate_on_slab(problem: &Problem, opts: &Options, slab: &Slab) -> Result<()> {
    let (grid, h) = (problem.grid, problem.heights);
    if !matches!(opts.solver, Solver::Bccg | Solver::Cg) || !grid.periodic {
        return Err(Error::input(format!(
            "a solve shared by {} ranks is periodic and solved by --solver bccg or cg; run --solver {} or a free boundary in one process",
            slab.size(),
            opts.solver.name()
        )));
    }
    if slab.ny != grid.ny || slab.nx != grid.nx || h.len() != slab.my_rows().len() * grid.nx {
        return Err(Error::input("heights do not match this rank's rows of the grid"));
    }
    let align = band_rows(opts.solver, grid);
    if slab.rows.iter().any(|r| r.start % align != 0) {
        return Err(Error::input(format!(
            "the ranks' bands of rows are not whole blocks of {align} rows, which --solver {} needs on this grid",
            opts.solver.name()
        )));
    }
    let per_node = periodic_bytes_per_node(problem.solid);
    let local = crate::memory::require(
        h.len() as f64 * per_node,
        &format!("relaxing {} rows of a {}x{} grid", slab.my_rows().len(), grid.nx, grid.ny),
    );
    if slab.any(local.is_err()) {
        return local.and(Err(Error::input("another rank has too little memory for its rows")));
    }
    let bad = h.iter().filter(|v| !v.is_finite()).count() as f64;
    let [bad] = slab.sum([bad]);
    if bad > 0.0 {
        return Err(Error::input(format!(
            "{bad} undefined (NaN or infinite) heights; fill them first"
        )));
    }
    let (low, high) =
        h.iter().fold((f64::INFINITY, f64::NEG_INFINITY), |(l, h), v| (l.min(*v), h.max(*v)));
    let [high, neg_low] = slab.max([high, -low]);
    check_height_range(-neg_low, high)?;
    problem.solid.check(grid)?;
    if let Interface::Adhesive(_) = problem.interface {
        return Err(Error::input(format!(
            "a solve shared by {} ranks has a hard wall or a hardness: solve an adhesive interface in one process",
            slab.size()
        )));
    }
    check_interface(problem)?;
    let [sum] = slab.sum([ordered_sum(h)]);
    match problem.control {
        Control::Pressure(p) if !(p > 0.0 && p.is_finite() && p <= MAX_HEIGHT) => Err(Error::input(
            format!("the mean pressure must be positive and finite (at most {MAX_HEIGHT:e}), got {p}"),
        )),
        Control::Approach(d) if !d.is_finite() || !(0.0..=MAX_HEIGHT).contains(&d) => Err(Error::input(
            format!("the approach must be non-negative and finite (at most {MAX_HEIGHT:e}), got {d}"),
        )),
        Control::Approach(d)
            if problem.interface == Interface::HardWall && d > 0.0 && d >= high - sum / grid.len() as f64 =>
        {
            Err(Error::input(format!(
            "the approach {d} is at or beyond full contact (max(h) − mean(h) = {:e}): on a periodic grid the mean \
             gap would be negative; give a smaller --approach, or --pressure",
            high - sum / grid.len() as f64
        )))
        }
        _ => Ok(()),
    }
}

/// Heights from `low` to `high` that the solvers can square and sum (see [`MAX_HEIGHT`],
/// [`MIN_HEIGHT_SPAN`]).
pub fn check_height_range(low: f64, high: f64) -> Result<()> {
    let peak = low.abs().max(high.abs());
    if peak > MAX_HEIGHT || (high > low && high - low < MIN_HEIGHT_SPAN) {
        return Err(Error::input(format!(
            "heights from {low:e} to {high:e} are outside the supported range (|h| ≤ {MAX_HEIGHT:e}, max(h) − min(h) ≥ {MIN_HEIGHT_SPAN:e}): rescale the surface, and its load with it \
             (the solution is scale-free)"
        )));
    }
    Ok(())
}

/// The memory a periodic solve needs a node: 90 B for the half-space (bccg peaks at 55.7 B
/// at 4096², the margin kept for the other solvers); the other kernels add bccg's own
/// stiffness convolver (12 B) and the lattice its table (2 B).
fn periodic_bytes_per_node(solid: elastic::Solid) -> f64 {
    match solid.kernel {
        elastic::Kernel::Continuum => 90.0,
        _ => 104.0,
    }
}

/// The largest |height| and load a solve accepts: the solvers square heights and pressures and
/// sum them over the grid, which stays finite below 1e100 at any grid the machine can hold.
pub const MAX_HEIGHT: f64 = 1e100;

/// The smallest height range (max − min) of a surface that is not flat a solve accepts: below
/// it the squares the solvers sum underflow.
pub const MIN_HEIGHT_SPAN: f64 = 1e-100;

/// The largest p̄/(E' ḡ) a solve accepts: full contact comes near 1, and at 1e10 the residual's
/// round-off floor is 1e-4 (measured, 128²).
pub const MAX_DIMENSIONLESS_LOAD: f64 = 1e6;

/// The smallest tolerance a solve accepts.
pub const MIN_TOL: f64 = 1e-15;

/// Whether `opts.start` would be used by this solve: bccg, where its multi-resolution start
/// does not apply. A load sweep keeps the last solution only then.
pub fn uses_given_start(problem: &Problem, opts: &Options) -> bool {
    if problem.interface.adhesion().is_some() {
        // A path of approaches or loads follows its branch from the step before.
        return opts.solver == Solver::Bccg;
    }
    opts.solver == Solver::Bccg && !bccg::coarse_start_applies(problem, opts)
}

/// The checks of the problem that [`solve`] makes first: [`Problem::validate`], or on the ranks
/// of `opts.slab` the same checks over every rank's rows and the limits of a slab-decomposed
/// solve (bccg or cg, periodic, bands of [`band_rows`]). On a slab every rank must call it.
pub fn validate(problem: &Problem, opts: &Options) -> Result<()> {
    match opts.slab {
        Some(slab) => validate_on_slab(problem, opts, slab),
        None => problem.validate(),
    }
}

/// Solve the contact problem with `opts.solver`. Bad input (see [`Problem::validate`], a
/// tolerance outside [`MIN_TOL`, 1), a problem the solver does not serve, see [`serves`]) is an
/// error; a run that stops short of the tolerance is a [`Solution`] with `converged` false.
pub fn solve(problem: &Problem, opts: &Options) -> Result<Solution> {
    validate(problem, opts)?;
    // Below about 1e-15 the residual is round-off (it is relative to p̄ and the rms height);
    // at 1 and above every field would pass.
    if !(opts.tol >= MIN_TOL && opts.tol < 1.0) {
        return Err(Error::input(format!(
            "the tolerance must be at least {MIN_TOL:e} (about what float64 reaches on this residual) and below 1, got {}",
            opts.tol
        )));
    }
    if !(opts.step_factor > 0.0 && opts.step_factor.is_finite()) {
        return Err(Error::input("the step factor must be positive"));
    }
    serves(problem, opts)?;
    let clock = Instant::now();
    let mut sol = match opts.solver {
        Solver::Cg => polonsky_keer::solve(problem, opts, clock)?,
        Solver::Bccg if problem.interface.adhesion().is_some() => match problem.control {
            Control::Approach(_) => adhesion::solve(problem, opts, clock)?,
            Control::Pressure(_) => adhesive_load::solve(problem, opts, clock)?,
        },
        Solver::Bccg => bccg::solve(problem, opts, clock)?,
        Solver::Gfmd | Solver::Fire => dynamics::solve(problem, opts, clock)?,
    };
    if let Control::Approach(d) = problem.control {
        sol.approach = Some(d);
    }
    sol.seconds = clock.elapsed().as_secs_f64();
    Ok(sol)
}

/// Whether `opts.solver` serves the problem: a plastic interface is solved by `bccg` and
/// `cg`, an adhesive one by `bccg` (its projected L-BFGS, see [`Adhesion`]); `gfmd` and `fire`
/// take load control on a periodic grid; `bccg` and `cg` take both controls and boundaries.
/// [`solve`] checks it, and a tool can before its first solve.
pub fn serves(problem: &Problem, opts: &Options) -> Result<()> {
    if problem.interface.adhesion().is_some() && opts.solver != Solver::Bccg {
        return Err(Error::input(format!(
            "an adhesive interface (--adhesion) is solved by --solver bccg (its projected L-BFGS on the gap), not {}",
            opts.solver.name()
        )));
    }
    if problem.interface != Interface::HardWall && !matches!(opts.solver, Solver::Bccg | Solver::Cg)
    {
        return Err(Error::input(format!(
            "a {} interface (--hardness) is solved by --solver bccg or cg, not {}",
            problem.interface.name(),
            opts.solver.name()
        )));
    }
    if matches!(opts.solver, Solver::Gfmd | Solver::Fire) {
        if !problem.grid.periodic {
            return Err(Error::input(format!(
                "--boundary free is solved by --solver bccg or cg (the {} solver works on periodic grids only)",
                opts.solver.name()
            )));
        }
        if matches!(problem.control, Control::Approach(_)) {
            return Err(Error::input(format!(
                "--approach (displacement control) is solved by --solver bccg or cg, not {}",
                opts.solver.name()
            )));
        }
    }
    Ok(())
}

/// The solution of a pressure field `nx` columns wide: its load is summed by rows, in row
/// order, as [`Solution::over_ranks`] sums it over the ranks of a slab.
pub(crate) fn finish(
    pressure: Vec<f64>,
    nx: usize,
    residual: f64,
    iterations: usize,
    history: Vec<HistoryRow>,
    tol: f64,
) -> Solution {
    let n = pressure.len();
    let contact_nodes = pressure.par_iter().filter(|p| **p > 0.0).count();
    let mean_pressure = row_sums(&pressure, nx).iter().fold(0.0, |a, [r]| a + r) / n as f64;
    Solution {
        pressure,
        mean_pressure,
        contact_nodes,
        area_fraction: contact_nodes as f64 / n as f64,
        attractive_nodes: 0,
        gap: None,
        approach: None,
        iterations,
        residual,
        converged: residual <= tol,
        seconds: 0.0,
        history,
        time_step: None,
        failure: None,
        operator_applications: 0.0,
        cascade_applications: 0.0,
        point_updates: 0,
        exchange_seconds: None,
    }
}

impl Solution {
    /// After `finish` counted this rank's rows of a slab-decomposed solve: the whole field's
    /// contact and load, and the time `green` spent exchanging.
    pub(crate) fn over_ranks(&mut self, slab: &Slab, green: &Convolver) {
        let nodes = (slab.ny * slab.nx) as f64;
        let local = self.pressure.iter().filter(|p| **p > 0.0).count() as f64;
        let [contact] = slab.sum([local]);
        let [load] = slab.sum_rows(&row_sums(&self.pressure, slab.nx));
        self.contact_nodes = contact as usize;
        self.mean_pressure = load / nodes;
        self.area_fraction = contact / nodes;
        self.exchange_seconds = Some(green.exchange_seconds());
    }

    /// A run that ended on a non-finite residual is not converged; one stopped as stagnated is
    /// not converged unless its residual is at or below the tolerance.
    pub(crate) fn fail_on(&mut self, stalled: Option<String>) {
        if !self.residual.is_finite() {
            self.failure = Some("the residual became non-finite".into());
            self.converged = false;
        } else if stalled.is_some() && !self.converged {
            self.failure = stalled;
            self.converged = false;
        }
    }
}

pub(crate) fn area_fraction(p: &[f64]) -> f64 {
    p.par_iter().filter(|p| **p > 0.0).count() as f64 / p.len() as f64
}
