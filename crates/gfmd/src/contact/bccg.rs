//! `bccg`: a bound-constrained conjugate gradient on the pressure, preconditioned by the
//! elastic stiffness acting on the free set (after Vollebregt, J. Optim. Theory Appl. 162, 931,
//! 2014, whose BCCG keeps the bound p ≥ 0 inside the conjugate-gradient iteration).
//!
//! The pressure minimises ½ pᵀGp − pᵀ(h − c) with p ≥ 0 and, in load control, mean p = p̄ (the
//! rigid position c is its multiplier); the gradient is the gap g = G p + c − h. Each iteration:
//! - the free set F: nodes with pressure, and nodes without pressure that penetrate;
//! - in load control, c makes the mean gap on F zero;
//! - the preconditioned gradient z = χ_F · K(χ_F g), K = E'|q|/2 the inverse of the Green's
//!   function (the periodic one, also as an approximation for a free boundary), made mean-free
//!   on F in load control. Acting on F only matters: applied on the whole domain with a plain
//!   projection, the iteration goes to a wrong fixed point. Once the free set has nearly
//!   settled, the block means of z over F come from a coarse solve instead (`two_level`),
//!   which stops the iterations growing with the grid on fragmented free sets (on every
//!   block once the free set has nearly settled where it is islands of a few nodes; on the
//!   blocks whose free nodes held over the last step where it is patches);
//! - β by Polak–Ribière, clipped at zero; direction t = z + β χ_F t_old, mean-free on F, reset to
//!   z where it is not a descent direction;
//! - step τ = ⟨g, t⟩_F / tᵀGt, tᵀGt taken from the spectrum of t; p ← max(0, p − τ t). Where
//!   the last step clipped at most 8 nodes, G·t is finished in the same column pass and the
//!   displacement follows the step linearly, plus the point responses of the clipped nodes (if
//!   more than 8 were clipped after all, it is made afresh); otherwise G·t is not finished and
//!   the displacement is made from the clipped p;
//! - in load control p and u are rescaled to the target load.
//!
//! Two operator applications an iteration (K·g and G·t), two and a half where the displacement
//! is made afresh (three where G·t had been finished in vain). The streaming work is done
//! inside the transforms' row passes: the gap on F as K's forward rows read it, the sums over F
//! as its inverse rows appear, the direction as G's forward rows read it, and the step, with
//! the nodes it clips, as G·t appears or as the clipped pressure's forward rows read it. Of
//! the passes before the step, only the first reads the pressure: it leaves the free set (one
//! byte a node) to the others, which make the gap on F again from the sheet. Sums go in row
//! order, so the result does not depend on the thread count.

use super::two_level::{Blocks, Fragmentation, TwoLevel, B};
use super::{
    all_max, finish, fit_under_cap, max_of, spread_at_cap, Control, HistoryRow, Options, Problem,
    Scales, Solution,
};
use crate::elastic;
use crate::error::Result;
use crate::slab::Slab;
use rayon::prelude::*;
use std::sync::Arc;
use std::time::Instant;

/// Grids at least this large (and even) in load control start from the solution on the grid
/// coarsened by two, solved to `CASCADE_TOL` and interpolated bilinearly: a multi-resolution
/// start after Bemporad & Paggi (Int. J. Solids Struct. 2015). Recursively, down to this size.
const CASCADE_MIN: usize = 128;
const CASCADE_TOL: f64 = 1e-4;

/// Whether every other node still describes the surface: the rms slope from differences over
/// two nodes against the one over one node. For a single wave of θ radians per node the ratio
/// is cos(θ/2); measured on self-affine surfaces (H = 0.3, 2048²) it is 0.994, 0.977, 0.915 and
/// 0.756 at q_a/q_s = 16, 8, 4 and 2. The coarse start paid at 16 and above (99.5 + 16.5
/// against 148.5 applications at 15 % contact), was even at 8 and cost more below (213 against
/// 188.5 at 4, 301 against 241 at 2): the coarse grid then holds an aliased surface.
fn resolved_on_half_the_nodes(h: &[f64], g: elastic::Grid, slab: Option<&Arc<Slab>>) -> bool {
    const RATIO: f64 = 0.95;
    let nx = g.nx;
    let rows = h.len() / nx;
    // The two rows after this rank's (wrapping on a periodic grid), which the differences
    // over one and two nodes reach.
    let after: Vec<f64> = match slab {
        Some(s) => s.fetch_rows(&s.rows, h, nx, |r| {
            let end = s.rows[r].end;
            vec![end % g.ny, (end + 1) % g.ny]
        }),
        None if g.periodic => (0..2).flat_map(|k| &h[(k % g.ny) * nx..][..nx]).copied().collect(),
        None => Vec::new(),
    };
    let row = |j: usize| match j < rows {
        true => Some(&h[j * nx..][..nx]),
        false => after.get((j - rows) * nx..(j - rows + 1) * nx),
    };
    let diff = |y: usize, x: usize, k: usize| -> [f64; 2] {
        let here = h[y * nx + x];
        let right = if x + k < nx {
            Some(h[y * nx + x + k])
        } else if g.periodic {
            Some(h[y * nx + (x + k) % nx])
        } else {
            None
        };
        let up = row(y + k).map(|r| r[x]);
        let sq = |v: Option<f64>, d: f64| v.map_or(0.0, |v| ((v - here) / d).powi(2));
        [sq(right, k as f64 * g.dx), sq(up, k as f64 * g.dy)]
    };
    let per_row: Vec<[f64; 2]> = (0..rows)
        .into_par_iter()
        .map(|y| {
            (0..nx).fold([0.0; 2], |s, x| {
                let (a, b) = (diff(y, x, 1), diff(y, x, 2));
                [s[0] + a[0] + a[1], s[1] + b[0] + b[1]]
            })
        })
        .collect();
    let sums = crate::slab::sum_rows(slab, &per_row);
    // Open edges leave out a few more pairs over two nodes than over one; at the sizes where a
    // coarse start is tried (128 nodes and more) that is below 1 %.
    sums[0] > 0.0 && (sums[1] / sums[0]).sqrt() >= RATIO
}

/// Whether a solve starts from the coarser grid's solution (which it then does whatever
/// `Options::start` says): load control, an even grid of at least `CASCADE_MIN` nodes a side,
/// a tolerance below `CASCADE_TOL`, and a surface that every other node still describes.
pub(super) fn coarse_start_applies(problem: &Problem, opts: &Options) -> bool {
    let g = problem.grid;
    problem.target_pressure().is_some()
        && g.nx % 2 == 0
        && g.ny % 2 == 0
        && g.nx.min(g.ny) >= CASCADE_MIN
        && opts.tol < CASCADE_TOL
        && resolved_on_half_the_nodes(problem.heights, g, opts.slab)
}

/// Coarse grids of a slab-decomposed solve with at most this many nodes are gathered onto
/// every rank and solved there in one process (with their own coarser grids); larger ones are
/// solved on the ranks, in bands of their own. The one-process solve of a 512² level costs
/// 1.3 MB a field on every rank; the size is chosen, not tuned.
#[cfg(not(test))]
const GATHERED_NODES: usize = 512 * 512;
/// In the tests, small enough that a 512² solve has a level on the ranks.
#[cfg(test)]
const GATHERED_NODES: usize = 128 * 128;

/// Where the coarser grid of a multi-resolution start is solved.
enum CoarseLevel {
    /// In this process, on the whole coarse grid (every rank of a slab solves it alike).
    Here,
    /// On the ranks, in these bands.
    OnRanks(Arc<Slab>),
}

impl CoarseLevel {
    fn of(grid: elastic::Grid, slab: Option<&Arc<Slab>>) -> CoarseLevel {
        let Some(slab) = slab.filter(|_| grid.len() > GATHERED_NODES) else {
            return CoarseLevel::Here;
        };
        // Too few block rows for the ranks: the level is solved in one process.
        slab.coarse(grid.ny, grid.nx, band_rows(grid))
            .map_or(CoarseLevel::Here, |s| CoarseLevel::OnRanks(Arc::new(s)))
    }
}

/// The rows a band of a slab-decomposed bccg solve is made of: whole blocks of the two-level
/// correction where the grid has one.
pub(super) fn band_rows(grid: elastic::Grid) -> usize {
    if TwoLevel::applies(grid) {
        B
    } else {
        1
    }
}

/// The rows of a multi-resolution start: the fine grid's bands (on a slab, every rank's), the
/// coarse grid (every other node) and where it is solved.
struct Cascade<'a> {
    problem: &'a Problem<'a>,
    slab: Option<&'a Arc<Slab>>,
    coarse_grid: elastic::Grid,
    level: CoarseLevel,
}

impl Cascade<'_> {
    /// Fine band r's rows (the whole grid in one process).
    fn fine_rows(&self, r: usize) -> std::ops::Range<usize> {
        self.slab.map_or(0..self.problem.grid.ny, |s| s.rows[r].clone())
    }

    /// This rank's band of fine rows.
    fn mine(&self) -> std::ops::Range<usize> {
        self.fine_rows(self.slab.map_or(0, |s| s.rank()))
    }

    /// The coarse rows (every other fine row, every other column) that fine band r holds.
    fn held_of(&self, r: usize) -> std::ops::Range<usize> {
        let f = self.fine_rows(r);
        f.start.div_ceil(2)..f.end.div_ceil(2)
    }

    /// The coarse heights where the coarse level is solved: all of them, or this rank's band.
    fn coarse_heights(&self) -> Vec<f64> {
        let (g, h) = (self.problem.grid, self.problem.heights);
        let (cx, cy, mine) = (self.coarse_grid.nx, self.coarse_grid.ny, self.mine());
        let held: Vec<f64> = self
            .held_of(self.slab.map_or(0, |s| s.rank()))
            .flat_map(|y| (0..cx).map(move |x| h[(2 * y - mine.start) * g.nx + 2 * x]))
            .collect();
        let Some(s) = self.slab else { return held };
        let bands: Vec<_> = (0..s.size()).map(|r| self.held_of(r)).collect();
        s.fetch_rows(&bands, &held, cx, |r| match &self.level {
            CoarseLevel::Here => (0..cy).collect(),
            CoarseLevel::OnRanks(c) => c.rows[r].clone().collect(),
        })
    }

    /// The coarse pressure `pc` interpolated onto this rank's fine rows: coarse node (I, J)
    /// sits on fine node (2I, 2J); fine nodes between take the mean of their coarse neighbours
    /// (wrapping on a periodic grid, the edge value on a free one). Fine band [a, b) reads
    /// coarse rows a/2 … (b − 1)/2 + 1.
    fn interpolate(&self, pc: &[f64]) -> Vec<f64> {
        let g = self.problem.grid;
        let (cx, cy) = (self.coarse_grid.nx, self.coarse_grid.ny);
        let wrap = |i: usize, n: usize| match (i < n, g.periodic) {
            (true, _) => i,
            (false, true) => 0,
            (false, false) => n - 1,
        };
        let near_of = |r: usize| {
            let f = self.fine_rows(r);
            (f.start / 2..=(f.end - 1) / 2 + 1).map(|y| wrap(y, cy)).collect::<Vec<_>>()
        };
        let near: Vec<f64> = match &self.level {
            CoarseLevel::OnRanks(c) => c.fetch_rows(&c.rows, pc, cx, near_of),
            CoarseLevel::Here => near_of(self.slab.map_or(0, |s| s.rank()))
                .iter()
                .flat_map(|&y| &pc[y * cx..][..cx])
                .copied()
                .collect(),
        };
        let mine = self.mine();
        let base = mine.start / 2;
        let at = |y: usize, x: usize| near[(y - base) * cx + wrap(x, cx)];
        let mut p = vec![0.0; self.problem.heights.len()];
        p.par_chunks_mut(g.nx).enumerate().for_each(|(local_y, row)| {
            let y = mine.start + local_y;
            let (y0, fy) = (y / 2, (y % 2) as f64 * 0.5);
            for (x, v) in row.iter_mut().enumerate() {
                let (x0, fx) = (x / 2, (x % 2) as f64 * 0.5);
                *v = (1.0 - fy) * ((1.0 - fx) * at(y0, x0) + fx * at(y0, x0 + 1))
                    + fy * ((1.0 - fx) * at(y0 + 1, x0) + fx * at(y0 + 1, x0 + 1));
            }
        });
        p
    }

    /// The interpolated pressure brought to the load pm (under the interface's cap); false
    /// where it carries none.
    fn to_load(&self, p: &mut [f64], pm: f64) -> bool {
        let g = self.problem.grid;
        let [total] = crate::slab::sum_rows(self.slab, &super::row_sums(p, g.nx));
        if !(total > 0.0) {
            return false;
        }
        let scale = pm * g.len() as f64 / total;
        p.par_iter_mut().for_each(|v| *v *= scale);
        let cap = self.problem.interface.cap();
        if cap.is_finite() {
            fit_under_cap(p, cap, pm * g.len() as f64, g.nx, self.slab);
        }
        true
    }
}

/// The start from the coarser grid, and its cost in applications on this grid (an application
/// on a grid coarsened by two costs a quarter of one here). On a slab, every rank takes its
/// rows of it. The coarse problem has the fine one's interface, so its pressure, and the
/// interpolation between its nodes, stays within the cap.
fn coarse_start(problem: &Problem, opts: &Options) -> Result<Option<(Vec<f64>, f64)>> {
    let g = problem.grid;
    let Some(pm) = problem.target_pressure() else { return Ok(None) };
    if !coarse_start_applies(problem, opts) {
        return Ok(None);
    }
    let coarse_grid =
        elastic::Grid { nx: g.nx / 2, ny: g.ny / 2, dx: 2.0 * g.dx, dy: 2.0 * g.dy, ..g };
    let level = CoarseLevel::of(coarse_grid, opts.slab);
    let cascade = Cascade { problem, slab: opts.slab, coarse_grid, level };
    let coarse_h = cascade.coarse_heights();
    let coarse_slab = match &cascade.level {
        CoarseLevel::Here => None,
        CoarseLevel::OnRanks(c) => Some(c),
    };
    let coarse = Problem { heights: &coarse_h, grid: coarse_grid, ..*problem };
    let sol = solve(
        &coarse,
        &Options { tol: CASCADE_TOL, progress: None, start: None, slab: coarse_slab, ..*opts },
        Instant::now(),
    )?;
    if !sol.converged {
        return Ok(None);
    }
    let cost = (sol.operator_applications + sol.cascade_applications) / 4.0;
    let mut p = cascade.interpolate(&sol.pressure);
    Ok(cascade.to_load(&mut p, pm).then_some((p, cost)))
}

pub(super) fn solve(problem: &Problem, opts: &Options, clock: Instant) -> Result<Solution> {
    let mut bccg = Bccg::new(problem, opts, clock)?;
    let (residual, iterations) = bccg.iterate();
    Ok(bccg.finish(residual, iterations))
}

/// Whether the displacement held in `Bccg::hu` is G p of the pressure held, or was stepped
/// along with it (linearly, with point responses), and so carries the steps' round-off.
#[derive(Clone, Copy, PartialEq)]
enum Displacement {
    Exact,
    Stepped,
}

/// What the residual of an iteration decides.
enum Verdict {
    /// Take another step.
    Iterate,
    /// Make the displacement afresh from the pressure and judge again (a stall or a stop met
    /// on a stepped displacement).
    Recompute,
    /// Stop here.
    Stop,
}

/// How a step updates the displacement, chosen before the step length is known.
#[derive(Clone, Copy, PartialEq)]
enum StepRoute {
    /// G·t is finished in the column pass of tᵀGt, and the displacement follows the step
    /// linearly (plus the point responses of the few clipped nodes).
    AlongGt,
    /// The displacement is made afresh from the clipped pressure, whose forward rows take the
    /// step.
    Afresh,
}

/// What the last direction leaves to the next: its mean on F (before it was removed) and
/// ⟨g, z⟩, the Polak–Ribière denominator.
#[derive(Clone, Copy)]
struct Previous {
    mean_z: f64,
    gz: f64,
}

/// The stagnation test: the residual has not halved its best value for `STALL` iterations
/// (round-off floors of extreme problems: loads far past full contact, moduli near underflow).
struct Stall {
    best: f64,
    since: usize,
    /// A stall was met once and the displacement recomputed; a second stall without a
    /// halving between ends the run.
    rechecked: bool,
}

/// When the coarse correction is on. It takes the whole step on smooth changes, which, while
/// many nodes still enter and leave, makes the step clip more and the free set oscillate
/// (2048², q_s = N/2: stagnated at residual 4 with it on from the start). On islands it takes
/// every block once the free set has nearly settled: from `EARLY`, and if the clipping then
/// grows, from `SETTLED`. On patches it takes the blocks whose pattern held over the last step,
/// once the step clips at most `CHURNING` of F.
struct CoarseSchedule {
    /// Nodes the last step clipped, and the step before it (`usize::MAX` before any step).
    last_clipped: usize,
    prev_clipped: usize,
    /// The islands' threshold in force.
    threshold: Threshold,
    /// Whether the last iteration used the coarse correction.
    on: bool,
}

/// The share of F a step may clip on islands before the coarse correction is used.
#[derive(Clone, Copy, PartialEq)]
enum Threshold {
    Early,
    Settled,
}

/// Sums over F from K's inverse rows, from which ⟨g, t⟩ of the new direction follows for any β.
#[derive(Clone, Copy, Default)]
struct GradientSums {
    /// Σ z.
    z: f64,
    /// Σ t_old (taken only with an old direction).
    t_old: f64,
    /// g·z.
    gz: f64,
    /// g·z_old, z_old mean-free on its own set (with an old direction).
    gz_old: f64,
    /// g·t_old (with an old direction).
    gt_old: f64,
    /// Σ g.
    g: f64,
}

impl GradientSums {
    fn merge(a: GradientSums, b: GradientSums) -> GradientSums {
        GradientSums {
            z: a.z + b.z,
            t_old: a.t_old + b.t_old,
            gz: a.gz + b.gz,
            gz_old: a.gz_old + b.gz_old,
            gt_old: a.gt_old + b.gt_old,
            g: a.g + b.g,
        }
    }

    /// The rows' sums added in row order: on a slab, every rank's rows.
    fn in_row_order(rows: Vec<GradientSums>, slab: Option<&Arc<Slab>>) -> GradientSums {
        let Some(slab) = slab else {
            return rows.into_iter().fold(GradientSums::default(), GradientSums::merge);
        };
        let local: Vec<[f64; 6]> =
            rows.iter().map(|r| [r.z, r.t_old, r.gz, r.gz_old, r.gt_old, r.g]).collect();
        slab.gather_rows(&local).iter().fold(GradientSums::default(), |a, r| {
            let [z, t_old, gz, gz_old, gt_old, g] = *r;
            GradientSums::merge(a, GradientSums { z, t_old, gz, gz_old, gt_old, g })
        })
    }
}

/// The state of one bccg solve: the operators, the iterate and what the iteration carries
/// from one step to the next.
struct Bccg<'a> {
    problem: &'a Problem<'a>,
    opts: &'a Options<'a>,
    clock: Instant,
    nx: usize,
    /// The ranks the field is shared by (each holds a band of rows of every field here), if
    /// more than this process: every sum over the nodes is then taken over the ranks, in row
    /// order, so that every number is one process's to the last bit.
    slab: Option<&'a Arc<Slab>>,
    /// The first row of this rank's band (0 in one process).
    first_row: usize,
    green: crate::fft::Convolver,
    stiffness: Stiffness,
    /// The coarse half of the preconditioner, where the grid divides into its blocks.
    two_level: Option<TwoLevel>,
    target: Option<f64>,
    fixed_position: Option<f64>,
    /// The interface's largest pressure (infinite on the hard wall): the step projects onto
    /// [0, cap], and nodes at the cap that press into the surface are held there.
    cap: f64,
    /// The residual's length scale (rms height), and its pressure scale where the mean
    /// pressure is zero.
    length: f64,
    fallback_pressure: f64,
    /// Operator applications so far on this grid, and those of the coarse start.
    applications: f64,
    cascade_applications: f64,
    /// G's response to a unit pressure at one node, made the first time a step clips a few.
    point_response: Option<elastic::PointResponse>,
    point_updates: usize,
    /// The pressure.
    p: Vec<f64>,
    /// hu = h − u: the rigid surface over the displaced sheet, so that the gap is c − hu and
    /// the passes need not read h as well.
    hu: Vec<f64>,
    displacement: Displacement,
    /// The preconditioned gradient χ_F K(χ_F g) as the transform gives it (its mean on F is
    /// removed where it is used), zero off F; until K's inverse rows overwrite it, the last
    /// iteration's, a non-zero entry marking a node of that iteration's F (one vector for
    /// both: 8 B a node less to hold and to stream).
    z: Vec<f64>,
    /// The direction, zero off F and mean-free on it.
    t: Vec<f64>,
    /// The free set of the iteration, 1 for its nodes.
    free: Vec<u8>,
    previous: Option<Previous>,
    /// The rigid position that defines the free set: the last iteration's (initially the one
    /// that removes all penetration).
    c_prev: f64,
    /// The free-set sums of the current p and hu, when the last pass took them.
    sums: Option<RowSums>,
    history: Vec<HistoryRow>,
    stall: Stall,
    stalled: Option<String>,
    coarse: CoarseSchedule,
}

impl<'a> Bccg<'a> {
    /// The operators and the start: the coarser grid's solution where the multi-resolution
    /// start applies, else a given start, else uniform pressure (load control) or the pressure
    /// that would cancel each node's penetration by itself (displacement control).
    fn new(problem: &'a Problem<'a>, opts: &'a Options<'a>, clock: Instant) -> Result<Self> {
        let h = problem.heights;
        let n = h.len();
        let slab = opts.slab;
        let mut green = match slab {
            Some(s) => elastic::green_on_slab(problem.grid, problem.solid, Arc::clone(s)),
            None => elastic::green(problem.grid, problem.solid),
        };
        let stiffness = Stiffness::new(problem.grid, problem.solid, slab);
        let two_level = TwoLevel::new(problem.grid, problem.solid, slab);
        let target = problem.target_pressure();
        let fixed_position = match problem.control {
            Control::Approach(d) => Some(all_max(slab, max_of(h)) - d),
            Control::Pressure(_) => None,
        };
        // A given start (a neighbouring load's solution) is used only where the
        // multi-resolution start does not apply: at 2048² (q_a/q_s = 64 and 16, loads
        // 0.001 … 0.006 in either order) it needs 0–40 % more applications than the coarse
        // start, and on a 2001² grid, which has no coarse start, 4–9 % fewer than the uniform
        // start.
        let start = match coarse_start(problem, opts)? {
            Some(s) => Some(s),
            None if slab.is_none() => given_start(opts.start, problem, target),
            None => None,
        };
        let cascade_applications = start.as_ref().map_or(0.0, |s| s.1);
        let p: Vec<f64> = match (start, target, fixed_position) {
            (Some((p, _)), _, _) => p,
            (None, Some(pm), _) => vec![pm; n],
            (None, None, Some(c)) => {
                let k = 1.0 / elastic::self_compliance(problem.grid, problem.solid);
                let cap = problem.interface.cap();
                h.par_iter().map(|h| ((h - c).max(0.0) * k).min(cap)).collect()
            }
            _ => unreachable!("a problem is in load or displacement control"),
        };
        let mut hu = vec![0.0; n];
        over_sheet(&mut green, &p, h, &mut hu);
        let c_prev = fixed_position
            .unwrap_or_else(|| all_max(slab, max_below_cap(&p, &hu, problem.interface.cap())));
        let scales = super::base_scales(problem, slab);
        Ok(Bccg {
            problem,
            opts,
            clock,
            nx: problem.grid.nx,
            slab,
            first_row: slab.map_or(0, |s| s.my_rows().start),
            green,
            stiffness,
            two_level,
            target,
            fixed_position,
            cap: problem.interface.cap(),
            length: scales.length,
            fallback_pressure: scales.pressure,
            applications: 1.0,
            cascade_applications,
            point_response: None,
            point_updates: 0,
            p,
            hu,
            displacement: Displacement::Exact,
            z: vec![0.0; n],
            t: vec![0.0; n],
            free: vec![0u8; n],
            previous: None,
            c_prev,
            sums: None,
            history: Vec::new(),
            stall: Stall { best: f64::INFINITY, since: 0, rechecked: false },
            stalled: None,
            coarse: CoarseSchedule {
                last_clipped: usize::MAX,
                prev_clipped: usize::MAX,
                threshold: Threshold::Early,
                on: false,
            },
        })
    }

    /// Nodes of the whole grid (on a slab, of every rank).
    fn nodes(&self) -> f64 {
        self.problem.grid.len() as f64
    }

    /// Iterate until the residual decides to stop: the last residual and the iterations taken.
    fn iterate(&mut self) -> (f64, usize) {
        let mut it = 0;
        loop {
            let a = match self.sums.take() {
                Some(a) => a,
                None => RowSums::in_row_order(
                    free_set_sums(&self.p, &self.hu, self.nx, self.c_prev, self.cap),
                    self.slab,
                ),
            };
            let c = match self.fixed_position {
                Some(c) => c,
                None if a.count > 0.0 => a.sum_hu / a.count,
                None => a.max_hu,
            };
            let residual = self.free_set_and_residual(&a, c);
            let coarse_cost = self.two_level.as_ref().map_or(0.0, |c| c.cost());
            let area = a.contact / self.nodes();
            let applications = self.applications + coarse_cost;
            self.opts.record(&mut self.history, it, self.clock, residual, area, applications);
            match self.verdict(residual, it) {
                Verdict::Stop => return (residual, it),
                Verdict::Recompute => {
                    self.recompute_displacement();
                    self.history.pop();
                    continue;
                }
                Verdict::Iterate => {}
            }
            let coarse_on = self.coarse_correction(&a, c);
            let d = self.precondition(c, coarse_on);
            let (gt, previous) = self.direction(&a, &d, coarse_on);
            self.previous = Some(previous);
            self.c_prev = c;
            self.step(gt, c);
            it += 1;
        }
    }

    /// K's forward rows read χ_F g as it is made, with the free set F going to `free`, so
    /// that the passes after this one need not read p; the residual (gap from the position
    /// that removes all penetration, or the fixed one) is taken on the way. The gap on F is
    /// made again (c − hu) where it is wanted: storing it costs a write and a read of 8 B a
    /// node.
    fn free_set_and_residual(&mut self, a: &RowSums, c: f64) -> f64 {
        let nx = self.nx;
        let mean_p = a.sum_p / self.nodes();
        let pressure =
            self.target.unwrap_or(if mean_p > 0.0 { mean_p } else { self.fallback_pressure });
        let s = Scales { pressure, length: self.length };
        let c_res = self.fixed_position.unwrap_or(a.max_hu);
        let (c_prev, interface, cap) = (self.c_prev, self.problem.interface, self.cap);
        let (pr, hr) = (&self.p, &self.hu);
        let (inv_p, inv_l) = (1.0 / s.pressure, 1.0 / s.length);
        let local_residual = self
            .stiffness
            .convolver(&mut self.green)
            .forward_rows_with(self.free.par_chunks_mut(nx), |y, f_row, input| {
                let (p, hu) = (&pr[y * nx..][..nx], &hr[y * nx..][..nx]);
                // Four running maxima, so that the comparisons do not wait on each other.
                let mut r = [0.0f64; 4];
                for x in 0..nx {
                    let v = interface.node_residual(p[x], c_res - hu[x], inv_p, inv_l);
                    if v > r[x % 4] {
                        r[x % 4] = v;
                    }
                    let is_free = free_node(p[x], c_prev - hu[x], cap);
                    (f_row[x], input[x]) = (is_free as u8, if is_free { c - hu[x] } else { 0.0 });
                }
                r[0].max(r[1]).max(r[2].max(r[3]))
            })
            .into_iter()
            .fold(0.0, f64::max);
        let node_residual = all_max(self.slab, local_residual);
        let residual = node_residual.max(self.target.map_or(0.0, |t| (mean_p / t - 1.0).abs()));
        if a.sum_p.is_finite() && residual.is_finite() {
            residual
        } else {
            f64::NAN
        }
    }

    /// Whether to stop, step on, or judge again on a displacement made afresh.
    fn verdict(&mut self, residual: f64, it: usize) -> Verdict {
        if !residual.is_finite() {
            return Verdict::Stop;
        }
        let tol = self.opts.tol;
        if residual < 0.5 * self.stall.best {
            self.stall = Stall { best: residual, since: it, rechecked: false };
        }
        if residual > tol && it >= self.stall.since + STALL {
            if self.displacement == Displacement::Exact || self.stall.rechecked {
                self.stalled = Some(format!(
                    "stagnated: the residual has not halved in {STALL} iterations; this \
                     problem's round-off floor is above --tol"
                ));
                return Verdict::Stop;
            }
            (self.stall.since, self.stall.rechecked) = (it, true);
            return Verdict::Recompute;
        }
        if residual <= tol || it >= self.opts.max_iter {
            return match self.displacement {
                Displacement::Exact => Verdict::Stop,
                Displacement::Stepped => Verdict::Recompute,
            };
        }
        Verdict::Iterate
    }

    /// u = G p afresh, and a new start of the conjugate directions.
    fn recompute_displacement(&mut self) {
        over_sheet(&mut self.green, &self.p, self.problem.heights, &mut self.hu);
        self.applications += 1.0;
        (self.displacement, self.previous) = (Displacement::Exact, None);
    }

    /// Whether this iteration uses the coarse correction (see `CoarseSchedule`), with its
    /// coarse solve done if so.
    fn coarse_correction(&mut self, a: &RowSums, c: f64) -> bool {
        let schedule = &mut self.coarse;
        let clipped = schedule.last_clipped as f64;
        if schedule.on
            && schedule.last_clipped > schedule.prev_clipped
            && clipped > SETTLED * a.count
        {
            schedule.threshold = Threshold::Settled;
        }
        if clipped <= SETTLED * a.count {
            schedule.threshold = Threshold::Early;
        }
        let share = match schedule.threshold {
            Threshold::Early => EARLY,
            Threshold::Settled => SETTLED,
        };
        let settled = clipped <= share * a.count;
        let coarse_on = match self.two_level.as_mut() {
            Some(coarse) => match coarse.observe(&self.free) {
                Fragmentation::Islands => {
                    settled && coarse.gather(&self.hu, c, &self.free, Blocks::Every)
                }
                Fragmentation::Patches => {
                    clipped <= CHURNING * a.count
                        && coarse.gather(&self.hu, c, &self.free, Blocks::Held)
                }
                Fragmentation::Resolved => false,
            },
            None => false,
        };
        if coarse_on != schedule.on {
            // β from the other preconditioner would mix two metrics (kept across the switch,
            // 2048² solves at q_s = 1024 and 128 take 20 and 40 more applications).
            (self.previous, schedule.on) = (None, coarse_on);
        }
        if let (Some(coarse), true) = (self.two_level.as_mut(), coarse_on) {
            coarse.solve();
        }
        coarse_on
    }

    /// K's column pass and inverse rows give z in place of the old one, with the sums over F
    /// that the direction needs. Without an old direction (β = 0) the sums of t_old and z_old
    /// are not wanted, and not reading them matters: in the first iteration their pages are
    /// still unmapped, and a read maps the shared zero page, which the first write must then
    /// replace (a second fault and a TLB flush on every core).
    fn precondition(&mut self, c: f64, coarse_on: bool) -> GradientSums {
        let nx = self.nx;
        self.stiffness.convolve_columns(&mut self.green);
        let (tr, fr, hr) = (&self.t, &self.free, &self.hu);
        let previous = self.previous;
        let rows = self.stiffness.convolver(&mut self.green).inverse_rows_with(
            self.z.par_chunks_mut(nx),
            |y, z_row, kz| {
                let (f, t, hu) = (&fr[y * nx..][..nx], &tr[y * nx..][..nx], &hr[y * nx..][..nx]);
                let mut s = GradientSums::default();
                for x in 0..nx {
                    if f[x] != 0 {
                        let g = c - hu[x];
                        if let Some(old) = previous {
                            let zo = z_row[x];
                            s.t_old += t[x];
                            if zo != 0.0 {
                                s.gz_old += g * (zo - old.mean_z);
                            }
                            s.gt_old += g * t[x];
                        }
                        z_row[x] = kz[x];
                        s.z += kz[x];
                        s.gz += g * kz[x];
                        s.g += g;
                    } else {
                        z_row[x] = 0.0;
                    }
                }
                s
            },
        );
        let mut d = GradientSums::in_row_order(rows, self.slab);
        self.applications += 1.0;
        if let (Some(coarse), true) = (self.two_level.as_mut(), coarse_on) {
            let (sum_z, sum_gz) = coarse.shift(&self.z, &self.free);
            d.z += sum_z;
            d.gz += sum_gz;
        }
        d
    }

    /// The new direction t = (z − mz) + β (t_old − mt) on F, β by Polak–Ribière clipped at
    /// zero and reset where t would not descend; G's forward rows read it as it is made.
    /// Returns ⟨g, t⟩ and what the next direction needs of this one.
    fn direction(&mut self, a: &RowSums, d: &GradientSums, coarse_on: bool) -> (f64, Previous) {
        let nx = self.nx;
        let load_control = self.fixed_position.is_none();
        let (mz, mt) = if load_control && a.count > 0.0 {
            (d.z / a.count, d.t_old / a.count)
        } else {
            (0.0, 0.0)
        };
        let gt_of = |beta: f64| (d.gz - mz * d.g) + beta * (d.gt_old - mt * d.g);
        let mut beta = match self.previous {
            Some(old) if old.gz > 0.0 => ((d.gz - d.gz_old) / old.gz).max(0.0),
            _ => 0.0,
        };
        if !(gt_of(beta) > 0.0) {
            beta = 0.0;
        }
        let gt = gt_of(beta);
        let fr = &self.free;
        let coarse = self.two_level.as_ref().filter(|_| coarse_on);
        let first_row = self.first_row;
        self.green.forward_rows_with(
            self.t.par_chunks_mut(nx).zip(self.z.par_chunks_mut(nx)),
            |y, (t_row, z), input| {
                let f = &fr[y * nx..][..nx];
                if let Some(coarse) = coarse {
                    // The coarse correction completes z (kept for the next β).
                    let shifts = coarse.row_shifts(first_row + y);
                    for x in 0..nx {
                        if f[x] != 0 {
                            z[x] += shifts[x / B];
                        }
                    }
                }
                // With β = 0, t_old is not read (see `precondition`: its pages may be unmapped).
                for x in 0..nx {
                    t_row[x] = match (f[x] != 0, beta != 0.0) {
                        (true, true) => z[x] - mz + beta * (t_row[x] - mt),
                        (true, false) => z[x] - mz,
                        (false, _) => 0.0,
                    };
                    input[x] = t_row[x];
                }
            },
        );
        (gt, Previous { mean_z: mz, gz: d.gz })
    }

    /// tᵀGt from the spectrum of t; then the step p ← max(0, p − τt), taken by the route
    /// `StepRoute` names, each of which finds the nodes the step clips as it goes (a pass of
    /// its own costs a streaming pass over p and t). Where the last step clipped few nodes,
    /// this one likely will too: G·t is finished in the same column pass (a second pass over
    /// the spectrum costs a quarter of an application, `gfmd-bench --parts 2048`). Where the
    /// guess fails, the work done in vain is counted.
    fn step(&mut self, gt: f64, c: f64) {
        let nx = self.nx;
        let route = if self.coarse.last_clipped <= Clip::POINTS {
            StepRoute::AlongGt
        } else {
            StepRoute::Afresh
        };
        let tgt = match route {
            StepRoute::AlongGt => self.green.convolve_columns(),
            StepRoute::Afresh => self.green.forward_columns_energy(),
        };
        let tau = if tgt > 0.0 && (gt / tgt).is_finite() { gt / tgt } else { 0.0 };
        let (tr, first_row, slab, cap) = (&self.t, self.first_row, self.slab, self.cap);
        let (clip, stepped_sums) = match route {
            StepRoute::AlongGt => {
                // G·t's inverse rows take the step and hu ← hu + τ G·t, with the free-set
                // sums of the result for the next iteration.
                let rows = self.green.inverse_rows(
                    &mut self.p,
                    &mut self.hu,
                    |y, p_row, hu_row, gt_row| {
                        let t_row = &tr[y * nx..][..nx];
                        let clip = Clip::step_row(first_row + y, p_row, t_row, tau, cap);
                        let mut s = RowSums::default();
                        for x in 0..nx {
                            hu_row[x] += tau * gt_row[x];
                            s.add(p_row[x], hu_row[x], c, cap);
                        }
                        (clip, s)
                    },
                );
                let (clips, sums): (Vec<Clip>, Vec<RowSums>) = rows.into_iter().unzip();
                (Clip::in_row_order(clips, slab), Some(RowSums::in_row_order(sums, slab)))
            }
            StepRoute::Afresh => {
                let rows = self.green.forward_rows(&mut self.p, |y, p_row, input| {
                    let clip = Clip::step_row(first_row + y, p_row, &tr[y * nx..][..nx], tau, cap);
                    input.copy_from_slice(p_row);
                    clip
                });
                (Clip::in_row_order(rows, slab), None)
            }
        };
        // So far G's forward half and, along G·t, its inverse half; otherwise the forward
        // rows of the clipped pressure.
        self.applications += match route {
            StepRoute::AlongGt => 1.0,
            StepRoute::Afresh => 0.75,
        };
        self.coarse.prev_clipped = self.coarse.last_clipped;
        self.coarse.last_clipped = clip.count;
        self.after_step(&clip, route, stepped_sums, c);
    }

    /// The load rescaled after a step that clipped nodes, and the displacement brought to the
    /// stepped pressure.
    fn after_step(&mut self, clip: &Clip, route: StepRoute, stepped_sums: Option<RowSums>, c: f64) {
        let nf = self.nodes();
        // Nothing clipped leaves the load as it was (t is mean-free on F), so it is not rescaled.
        let scale = match self.target {
            Some(_) if clip.count == 0 => 1.0,
            Some(pm) if clip.total > 0.0 && (pm * nf / clip.total).is_finite() => {
                pm * nf / clip.total
            }
            Some(_) => f64::NAN,
            None => 1.0,
        };
        if scale.is_nan() {
            // Every node would lose its pressure: start again from uniform pressure.
            let pm = self.target.unwrap_or(0.0);
            self.p.par_iter_mut().for_each(|p| *p = pm);
            self.recompute_displacement();
        } else if scale != 1.0 && clip.at_cap > 0 {
            // Scaled, the nodes at the cap would leave it (above: infeasible; below: elastic
            // again though the surface pushes them up): the nodes below it take the load.
            let load = self.target.unwrap_or(0.0) * nf;
            let short = fit_under_cap(&mut self.p, self.cap, load, self.nx, self.slab);
            let (hu, first_node) = (&self.hu, self.first_row * self.nx);
            spread_at_cap(&mut self.p, |i| c - hu[i], self.cap, short, (self.slab, first_node));
            over_sheet(&mut self.green, &self.p, self.problem.heights, &mut self.hu);
            self.applications += 1.0;
            self.displacement = Displacement::Exact;
        } else if route == StepRoute::Afresh || clip.count > Clip::POINTS {
            self.displacement_afresh(route, scale, c);
        } else if clip.count == 0 {
            self.displacement = Displacement::Stepped;
            self.sums = stepped_sums;
        } else {
            self.displacement = Displacement::Stepped;
            self.give_back_clipped(clip, scale);
        }
    }

    /// Many nodes left the free set (or were expected to): G·t would not give the
    /// displacement of the clipped pressure, so it is made directly from the clipped pressure
    /// (its forward rows already transformed on the `Afresh` route), rescaled, with the sums of
    /// the next iteration as its rows appear. The transform is linear, so the load's scale is
    /// applied to its result.
    fn displacement_afresh(&mut self, route: StepRoute, scale: f64, c: f64) {
        let nx = self.nx;
        if route == StepRoute::AlongGt {
            self.green.forward_rows(&mut self.p, |_, p_row, input| input.copy_from_slice(p_row));
            self.applications += 0.25;
        }
        self.green.convolve_columns();
        let (h, self_cap) = (self.problem.heights, self.cap);
        let rows = self.green.inverse_rows(&mut self.p, &mut self.hu, |y, p_row, hu_row, u_row| {
            let mut s = RowSums::default();
            let (h, p_row, hu_row) = (&h[y * nx..][..nx], &mut p_row[..nx], &mut hu_row[..nx]);
            for x in 0..nx {
                p_row[x] *= scale;
                hu_row[x] = h[x] - scale * u_row[x];
                s.add(p_row[x], hu_row[x], c, self_cap);
            }
            s
        });
        self.applications += 0.75;
        self.sums = Some(RowSums::in_row_order(rows, self.slab));
        self.displacement = Displacement::Exact;
    }

    /// Stepped along G·t with a few nodes clipped. In load control, s = pm/Σ p rescales the
    /// step: p ← s·p and u ← s·u, so hu ← s·hu + (1 − s) h; the clipped nodes then add the
    /// point responses of the pressure they were given back (the sums are taken afresh).
    fn give_back_clipped(&mut self, clip: &Clip, scale: f64) {
        let nx = self.nx;
        let h = self.problem.heights;
        if scale != 1.0 {
            self.p
                .par_chunks_mut(nx)
                .zip(self.hu.par_chunks_mut(nx))
                .zip(h.par_chunks(nx))
                .for_each(|((p, hu), h)| {
                    for x in 0..nx {
                        p[x] *= scale;
                        hu[x] = scale * hu[x] + (1.0 - scale) * h[x];
                    }
                });
        }
        let (grid, solid) = (self.problem.grid, self.problem.solid);
        let (green, applications) = (&mut self.green, &mut self.applications);
        let response = self.point_response.get_or_insert_with(|| {
            *applications += 1.0;
            elastic::PointResponse::from_green(green, grid, solid)
        });
        // The sheet rises under the pressure given back, so hu falls.
        let given_back: Vec<(usize, f64)> =
            clip.points[..clip.count].iter().map(|&(i, d)| (i, -scale * d)).collect();
        response.add_to_rows(&mut self.hu, self.first_row, &given_back);
        self.point_updates += 1;
    }

    fn finish(self, residual: f64, iterations: usize) -> Solution {
        let mut sol = finish(self.p, self.nx, residual, iterations, self.history, self.opts.tol);
        if let Some(slab) = self.slab {
            sol.over_ranks(slab, &self.green);
        }
        sol.operator_applications = self.applications + self.two_level.map_or(0.0, |c| c.cost());
        sol.cascade_applications = self.cascade_applications;
        sol.point_updates = self.point_updates;
        sol.fail_on(self.stalled);
        sol
    }
}

/// A start the caller gave (a neighbouring load's solution), if it fits: n non-negative
/// finite values, rescaled to the target load in load control (under the interface's cap).
fn given_start(
    start: Option<&[f64]>,
    problem: &Problem,
    target: Option<f64>,
) -> Option<(Vec<f64>, f64)> {
    let n = problem.heights.len();
    let p0 = start.filter(|p0| p0.len() == n && p0.iter().all(|v| v.is_finite() && *v >= 0.0))?;
    let total: f64 = p0.iter().sum();
    let cap = problem.interface.cap();
    let mut p = match target {
        Some(pm) if total > 0.0 => p0.iter().map(|v| v * pm * n as f64 / total).collect(),
        Some(_) => return None,
        None => p0.to_vec(),
    };
    if cap.is_finite() {
        let load = target.map_or(total.min(cap * n as f64), |pm| pm * n as f64);
        fit_under_cap(&mut p, cap, load, problem.grid.nx, None);
    }
    Some((p, 0.0))
}

/// K = E'|q|/2, the preconditioner. On a periodic grid it goes through G's own transforms,
/// spectrum and kernel, as K̃ = G̃ · (E'²/4)(q_x² + q_y²): G's spectrum is free while K is
/// applied, and a second convolver would hold 12 B a node more (0.2 GB at 4096², which this
/// machine takes 1.5–50 µs a page to map afresh). A free boundary's G is zero-padded, so there K
/// keeps a periodic convolver of its own, as it does for the lattice and the layer, whose K/G
/// is not separable.
enum Stiffness {
    ThroughGreen(crate::fft::SeparableFactor),
    Own(crate::fft::Convolver),
}

impl Stiffness {
    /// Through G where K/G is separable (the half-space on a periodic grid); a convolver of its
    /// own (over the ranks of `slab`, if given) for the other kernels and free boundaries.
    fn new(grid: elastic::Grid, solid: elastic::Solid, slab: Option<&Arc<Slab>>) -> Stiffness {
        let factor = grid.periodic.then(|| elastic::stiffness_over_green(grid, solid)).flatten();
        match (factor, slab) {
            (Some(factor), _) => Stiffness::ThroughGreen(factor),
            (None, Some(s)) => {
                Stiffness::Own(elastic::stiffness_on_slab(grid, solid, Arc::clone(s)))
            }
            (None, None) => Stiffness::Own(elastic::stiffness(grid, solid)),
        }
    }

    /// The convolver whose row transforms K's rows go through.
    fn convolver<'a>(
        &'a mut self,
        green: &'a mut crate::fft::Convolver,
    ) -> &'a mut crate::fft::Convolver {
        match self {
            Stiffness::ThroughGreen(_) => green,
            Stiffness::Own(k) => k,
        }
    }

    fn convolve_columns(&mut self, green: &mut crate::fft::Convolver) {
        match self {
            Stiffness::ThroughGreen(factor) => green.convolve_columns_reweighed(factor),
            Stiffness::Own(k) => k.convolve_columns(),
        };
    }
}

/// The nodes a step p − τt would take out of [0, cap]: how many, the first `POINTS` of them with
/// the pressure clipping gives back (the projected pressure less p − τt: positive at zero,
/// negative at the cap), the load that is left, Σ of the projected pressures, and the nodes
/// left at the cap.
struct Clip {
    count: usize,
    points: [(usize, f64); Clip::POINTS],
    total: f64,
    at_cap: usize,
}

impl Clip {
    /// Up to this many clipped nodes are corrected by point responses (a streaming pass each)
    /// instead of making the displacement again (a transform pair).
    const POINTS: usize = 8;

    const EMPTY: Clip = Clip { count: 0, points: [(0, 0.0); Clip::POINTS], total: 0.0, at_cap: 0 };

    /// Row y of the step: p ← min(cap, max(0, p − τt)), and the nodes it clips.
    fn step_row(y: usize, p: &mut [f64], t: &[f64], tau: f64, cap: f64) -> Clip {
        let nx = p.len();
        let mut c = Clip::EMPTY;
        // Four partial sums, so that the additions do not wait on each other.
        let mut total = [0.0; 4];
        for x in 0..nx {
            let next = p[x] - tau * t[x];
            let projected = next.max(0.0).min(cap);
            total[x % 4] += projected;
            if next < 0.0 || next > cap {
                if c.count < Clip::POINTS {
                    c.points[c.count] = (y * nx + x, projected - next);
                }
                c.count += 1;
            }
            if projected >= cap {
                c.at_cap += 1;
            }
            p[x] = projected;
        }
        c.total = (total[0] + total[1]) + (total[2] + total[3]);
        c
    }

    /// The rows' clips, added in row order: on a slab, every rank's rows (the nodes given
    /// back are nodes of the whole grid, the first `POINTS` of them in row order).
    fn in_row_order(rows: Vec<Clip>, slab: Option<&Arc<Slab>>) -> Clip {
        let Some(slab) = slab else { return Clip::merge(rows.into_iter()) };
        let per_row: Vec<[f64; 3]> =
            rows.iter().map(|c| [c.count as f64, c.total, c.at_cap as f64]).collect();
        let mine = Clip::merge(rows.into_iter());
        // Each rank's first points, as (node, pressure given back), after how many they are.
        let mut points = vec![0.0; 1 + 2 * Clip::POINTS];
        points[0] = mine.count.min(Clip::POINTS) as f64;
        for (slot, &(i, d)) in
            points[1..].chunks_exact_mut(2).zip(&mine.points[..mine.count.min(Clip::POINTS)])
        {
            (slot[0], slot[1]) = (i as f64, d);
        }
        let mut all =
            Clip::merge(slab.comm().all_gather(&points).chunks_exact(points.len()).map(|part| {
                let mut c = Clip { count: part[0] as usize, ..Clip::EMPTY };
                for (point, pair) in
                    c.points.iter_mut().zip(part[1..].chunks_exact(2)).take(c.count)
                {
                    *point = (pair[0] as usize, pair[1]);
                }
                c
            }));
        let rows = slab.gather_rows(&per_row);
        all.count = rows.iter().map(|r| r[0] as usize).sum();
        all.total = rows.iter().fold(0.0, |a, r| a + r[1]);
        all.at_cap = rows.iter().map(|r| r[2] as usize).sum();
        all
    }

    /// The rows' clips, added in row order.
    fn merge(rows: impl Iterator<Item = Clip>) -> Clip {
        rows.fold(Clip::EMPTY, |mut a, b| {
            for &point in &b.points[..b.count.min(Clip::POINTS)] {
                if a.count < Clip::POINTS {
                    a.points[a.count] = point;
                }
                a.count += 1;
            }
            a.count += b.count - b.count.min(Clip::POINTS);
            a.total += b.total;
            a.at_cap += b.at_cap;
            a
        })
    }
}

/// On islands (`Fragmentation::Islands`) the coarse correction is used in iterations that
/// follow a step that clipped at most EARLY of the free set, and, once a step with it clipped
/// more than the one before (and more than SETTLED), at most SETTLED until a step clips that
/// little. Applications at 4096² (H = 0.3, fine + coarse start), always from 1 %, always from
/// 3 %, and this rule (– not run): q_s = 2048, 5 % contact: 152, 140, 137; q_s = 1024: 130,
/// 142, 130; its seed 2: 159, –, 144 (one level: 280, 193). Taking only the blocks whose
/// pattern held (as on patches) with this rule: 167 at q_s = 2048 (seed 2: 161), 141 at 1024
/// (seed 2: 156). The rule is tuned on these, not derived.
const EARLY: f64 = 0.03;
const SETTLED: f64 = 0.01;
/// On patches (`Fragmentation::Patches`: from 2048², blocks partly filled) it takes only the
/// blocks whose free pattern held over the last step, in iterations after a step that clipped
/// at most CHURNING of F. Applications at 4096², H = 0.3, seeds 1 and 2 (q_s = 512 and 256 at
/// 5 % contact, 256 at 15 %), with every block from the islands' rule: 127, 132; 156, 137;
/// 130, 144. With the held blocks from the start: 126, 129; 102, 111; 129, 121 (but 186 and
/// 157 at q_s = 2048 and 1024, whose early free sets are patches until they break up); from a
/// step that clipped ≤ 5 %: 134, 153; 107, 102; 127, 129; ≤ 10 % (this rule): 131, 149; 106,
/// 113; 142, 138; q_s = 128 at 15 %, seed 1: 125, 123, 123, 122. Tuned on these too.
const CHURNING: f64 = 0.10;

/// Iterations without the residual halving after which bccg stops as stagnated.
const STALL: usize = 60;

/// hu = h − G p: the rigid surface over the sheet displaced by the pressure p.
fn over_sheet(green: &mut crate::fft::Convolver, p: &[f64], h: &[f64], hu: &mut [f64]) {
    green.apply(p, hu);
    hu.par_iter_mut().zip(h).for_each(|(v, h)| *v = h - *v);
}

/// The sums that start an iteration, over the free set by the rigid position `c`, a row each.
fn free_set_sums(p: &[f64], hu: &[f64], nx: usize, c: f64, cap: f64) -> Vec<RowSums> {
    p.par_chunks(nx)
        .zip(hu.par_chunks(nx))
        .map(|(p, hu)| {
            let mut s = RowSums::default();
            for i in 0..p.len() {
                s.add(p[i], hu[i], c, cap);
            }
            s
        })
        .collect()
}

/// Whether a node with pressure p and gap g (by the rigid position of the free set) is free:
/// between the bounds, or at one of them with the gradient g pointing inside (a node without
/// pressure that penetrates, a node at the cap that lifts off).
#[inline(always)]
fn free_node(p: f64, g: f64, cap: f64) -> bool {
    if p >= cap {
        g > 0.0
    } else {
        p > 0.0 || g < 0.0
    }
}

/// The largest hu = h − u over the nodes below the cap: the rigid position that just removes
/// their penetration (−∞ where every node is at the cap).
fn max_below_cap(p: &[f64], hu: &[f64], cap: f64) -> f64 {
    p.par_iter()
        .zip(hu.par_iter())
        .filter(|(p, _)| **p < cap)
        .map(|(_, hu)| *hu)
        .reduce(|| f64::NEG_INFINITY, f64::max)
}

#[derive(Clone, Copy)]
struct RowSums {
    count: f64,
    contact: f64,
    sum_hu: f64,
    sum_p: f64,
    max_hu: f64,
}

impl Default for RowSums {
    fn default() -> Self {
        RowSums { count: 0.0, contact: 0.0, sum_hu: 0.0, sum_p: 0.0, max_hu: f64::NEG_INFINITY }
    }
}

impl RowSums {
    /// One node (hu = h − u): in the free set (by rigid position c, see `free_node`) if it
    /// has pressure below the cap, penetrates without pressure or lifts off at the cap; the
    /// largest hu over the nodes below the cap. Branches rather than arithmetic on every node:
    /// the sums skip the nodes without pressure (adding their zeros changes no sum), and the
    /// maximum is a comparison that is rarely true, so that no chain of dependent additions or
    /// maxima runs through the whole grid.
    #[inline(always)]
    fn add(&mut self, p: f64, hu: f64, c: f64, cap: f64) {
        if p > 0.0 {
            if p < cap || c - hu > 0.0 {
                self.count += 1.0;
                self.sum_hu += hu;
            }
            self.sum_p += p;
            self.contact += 1.0;
        } else if c - hu < 0.0 {
            self.count += 1.0;
            self.sum_hu += hu;
        }
        if hu > self.max_hu && p < cap {
            self.max_hu = hu;
        }
    }

    fn merge(a: RowSums, b: RowSums) -> RowSums {
        RowSums {
            count: a.count + b.count,
            contact: a.contact + b.contact,
            sum_hu: a.sum_hu + b.sum_hu,
            sum_p: a.sum_p + b.sum_p,
            max_hu: a.max_hu.max(b.max_hu),
        }
    }

    /// The rows' sums added in row order: on a slab, every rank's rows.
    fn in_row_order(rows: Vec<RowSums>, slab: Option<&Arc<Slab>>) -> RowSums {
        let Some(slab) = slab else {
            return rows.into_iter().fold(RowSums::default(), RowSums::merge);
        };
        let local: Vec<[f64; 5]> =
            rows.iter().map(|r| [r.count, r.contact, r.sum_hu, r.sum_p, r.max_hu]).collect();
        slab.gather_rows(&local).iter().fold(RowSums::default(), |a, r| {
            let [count, contact, sum_hu, sum_p, max_hu] = *r;
            RowSums::merge(a, RowSums { count, contact, sum_hu, sum_p, max_hu })
        })
    }
}

#[cfg(test)]
mod tests {
    use super::super::{band_rows, solve, Control, Interface, Options, Problem, Solution, Solver};
    use crate::elastic::{Grid, Solid, LATTICE_MODULUS};
    use crate::slab::{threads::on_threads, Slab};
    use crate::surface::{generate, Normalisation, SurfaceSpec};
    use std::sync::Arc;

    fn surface(nx: usize, ny: usize, qs: f64) -> Vec<f64> {
        let spec = SurfaceSpec {
            nx,
            ny,
            hurst: 0.3,
            ql: 1.0,
            qs,
            normalisation: Normalisation::RmsSlope(0.03),
            seed: 3,
        };
        generate(&spec).expect("a valid surface").into_raw_vec_and_offset().0
    }

    /// The solve on `ranks` ranks (threads here), its pressure gathered in row order.
    fn on_ranks(h: &[f64], grid: Grid, control: Control, tol: f64, ranks: usize) -> Solution {
        on_ranks_with(h, grid, Solid::half_space(LATTICE_MODULUS), control, tol, ranks)
    }

    /// `on_ranks` for this solid.
    fn on_ranks_with(
        h: &[f64],
        grid: Grid,
        solid: Solid,
        control: Control,
        tol: f64,
        ranks: usize,
    ) -> Solution {
        let mut parts = on_threads(ranks, |comm| {
            let align = band_rows(Solver::Bccg, grid);
            let slab = Arc::new(Slab::aligned(comm, grid.ny, grid.nx, align).unwrap());
            let rows = slab.my_rows();
            let heights = &h[rows.start * grid.nx..rows.end * grid.nx];
            let problem = Problem { heights, grid, solid, control, interface: Interface::HardWall };
            solve(&problem, &Options { tol, slab: Some(&slab), ..Options::default() }).unwrap()
        });
        let mut sol = parts.remove(0);
        for part in parts {
            sol.pressure.extend(part.pressure);
        }
        sol
    }

    /// The solve of `problem` by `solver` on `ranks` ranks (threads here), its pressure
    /// gathered in row order.
    fn on_ranks_by(problem: &Problem, solver: Solver, tol: f64, ranks: usize) -> Solution {
        let (grid, h) = (problem.grid, problem.heights);
        let mut parts = on_threads(ranks, |comm| {
            let slab =
                Arc::new(Slab::aligned(comm, grid.ny, grid.nx, band_rows(solver, grid)).unwrap());
            let rows = slab.my_rows();
            let heights = &h[rows.start * grid.nx..rows.end * grid.nx];
            let mine = Problem { heights, ..*problem };
            solve(&mine, &Options { solver, tol, slab: Some(&slab), ..Options::default() }).unwrap()
        });
        let mut sol = parts.remove(0);
        for part in parts {
            sol.pressure.extend(part.pressure);
        }
        sol
    }

    /// With a hardness, bccg and cg on 2 and 3 ranks are their one-process solves to the byte,
    /// in as many iterations: p̄/H = 0.04 (few plastic nodes), 0.5 and 0.99 in load control,
    /// approach control, and bccg's multi-resolution start (256², its 128² level gathered),
    /// where the load is fitted under the cap over the ranks and spread to the nodes nearest
    /// the sheet over every rank's rows.
    #[test]
    fn a_hardness_on_ranks_is_the_one_process_solve() {
        let pm = 0.002;
        let cases = [
            (128, 64.0, Control::Pressure(pm), 0.04, 1e-8),
            (128, 16.0, Control::Pressure(pm), 0.5, 1e-8),
            (128, 16.0, Control::Pressure(pm), 0.99, 1e-8),
            (128, 32.0, Control::Approach(0.0), 0.5, 1e-8),
            (256, 32.0, Control::Pressure(pm), 0.5, 1e-8),
        ];
        for (n, qs, control, share, tol) in cases {
            let h = surface(n, n, qs);
            let grid = Grid::lattice(n, n);
            let control = match control {
                Control::Approach(_) => {
                    let (lo, hi) =
                        h.iter().fold((f64::MAX, f64::MIN), |(l, u), v| (l.min(*v), u.max(*v)));
                    Control::Approach(0.2 * (hi - lo))
                }
                c => c,
            };
            let interface = Interface::Plastic { hardness: pm / share };
            let solid = Solid::half_space(LATTICE_MODULUS);
            let problem = Problem { heights: &h, grid, solid, control, interface };
            for solver in [Solver::Bccg, Solver::Cg] {
                let opts = Options { solver, tol, ..Options::default() };
                let one = solve(&problem, &opts).unwrap();
                let what = format!("{n}² {control:?} p̄/H {share} {}", solver.name());
                assert!(one.converged, "{what}: {:?}", one.failure);
                let plastic = super::super::plastic_nodes(interface, &one.pressure);
                assert!(plastic > 0, "{what}: no plastic node");
                for ranks in [2, 3] {
                    let many = on_ranks_by(&problem, solver, tol, ranks);
                    let what = format!("{what} on {ranks} ranks");
                    assert_eq!(many.iterations, one.iterations, "{what}");
                    assert_eq!(many.operator_applications, one.operator_applications, "{what}");
                    assert_eq!(many.residual.to_bits(), one.residual.to_bits(), "{what}");
                    let differ = many
                        .pressure
                        .iter()
                        .zip(&one.pressure)
                        .filter(|(a, b)| a.to_bits() != b.to_bits())
                        .count();
                    assert_eq!(differ, 0, "{what}: {differ} nodes differ");
                }
            }
        }
    }

    /// bccg on 2, 3 and 4 ranks is the one-process solve to the byte, in as many iterations,
    /// applications and point updates: rough and smooth surfaces (with and without the
    /// two-level correction), both controls, bands that do not divide the rows, and
    /// multi-resolution starts whose coarse level is gathered (256²) or solved on the ranks
    /// (512²).
    #[test]
    fn bccg_on_ranks_is_the_one_process_solve() {
        let cases = [
            (128, 128, 64.0, Control::Pressure(0.002), 1e-8),
            (128, 96, 8.0, Control::Approach(0.0), 1e-8),
            (80, 72, 40.0, Control::Pressure(0.01), 1e-10),
            (256, 256, 128.0, Control::Pressure(0.001), 1e-6),
            (256, 256, 32.0, Control::Pressure(0.004), 1e-6),
            (512, 512, 64.0, Control::Pressure(0.004), 1e-6),
        ];
        for (nx, ny, qs, control, tol) in cases {
            let h = surface(nx, ny, qs);
            let grid = Grid::lattice(nx, ny);
            let control = match control {
                // An approach that gives some contact: a tenth of the height range.
                Control::Approach(_) => {
                    let (lo, hi) =
                        h.iter().fold((f64::MAX, f64::MIN), |(l, u), v| (l.min(*v), u.max(*v)));
                    Control::Approach(0.1 * (hi - lo))
                }
                c => c,
            };
            let problem = Problem {
                heights: &h,
                grid,
                solid: Solid::half_space(LATTICE_MODULUS),
                control,
                interface: Interface::HardWall,
            };
            let one = solve(&problem, &Options { tol, ..Options::default() }).unwrap();
            assert!(one.converged, "{nx}x{ny}: {:?}", one.failure);
            for ranks in [2, 3, 4] {
                let many = on_ranks(&h, grid, control, tol, ranks);
                let what = format!("{nx}x{ny} on {ranks} ranks");
                assert_eq!(many.iterations, one.iterations, "{what}");
                assert_eq!(many.operator_applications, one.operator_applications, "{what}");
                assert_eq!(many.cascade_applications, one.cascade_applications, "{what}");
                assert_eq!(many.point_updates, one.point_updates, "{what}");
                assert_eq!(many.contact_nodes, one.contact_nodes, "{what}");
                assert_eq!(many.mean_pressure.to_bits(), one.mean_pressure.to_bits(), "{what}");
                assert_eq!(many.residual.to_bits(), one.residual.to_bits(), "{what}");
                let differ = many
                    .pressure
                    .iter()
                    .zip(&one.pressure)
                    .filter(|(a, b)| a.to_bits() != b.to_bits())
                    .count();
                assert_eq!(differ, 0, "{what}: {differ} nodes differ");
            }
        }
    }

    /// The lattice and layer kernels on 3 ranks are their one-process solves to the byte (their
    /// stiffness on the slab, the point responses and the two-level blocks from their tables).
    #[test]
    fn other_kernels_on_ranks_are_the_one_process_solve() {
        use crate::elastic::Kernel;
        let (nx, ny) = (128, 96);
        let h = surface(nx, ny, 32.0);
        let grid = Grid::lattice(nx, ny);
        let kernels =
            [Kernel::Lattice { spacing: 1.0 }, Kernel::Layer { thickness: 8.0, poisson: 0.3 }];
        for kernel in kernels {
            let solid = Solid { modulus: LATTICE_MODULUS, kernel };
            let control = Control::Pressure(0.004);
            let problem =
                Problem { heights: &h, grid, solid, control, interface: Interface::HardWall };
            let one = solve(&problem, &Options { tol: 1e-9, ..Options::default() }).unwrap();
            assert!(one.converged, "{kernel:?}: {:?}", one.failure);
            let many = on_ranks_with(&h, grid, solid, control, 1e-9, 3);
            assert_eq!(many.iterations, one.iterations, "{kernel:?}");
            let differ = many
                .pressure
                .iter()
                .zip(&one.pressure)
                .filter(|(a, b)| a.to_bits() != b.to_bits())
                .count();
            assert_eq!(differ, 0, "{kernel:?}: {differ} nodes differ");
        }
    }
}
