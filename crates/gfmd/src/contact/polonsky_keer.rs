//! `cg`: the constrained conjugate gradient of Polonsky & Keer (Wear 231, 206, 1999), with the
//! streaming work fused into the transforms' row passes.

use super::{
    all_max, finish, fit_under_cap, max_of, spread_at_cap, Control, Interface, Options, Problem,
    Scales, Solution,
};
use crate::elastic::{self, PointResponse};
use crate::error::Result;
use crate::fft::Convolver;
use crate::slab::Slab;
use rayon::prelude::*;
use std::sync::Arc;
use std::time::Instant;

/// Polonsky–Keer constrained conjugate gradient on the pressure.
///
/// The state is the pressure p, the gap u − h and the conjugate direction t. Each iteration
/// applies G once, to the new direction, with the streaming work fused into the transform's
/// row passes: the new direction is made as the forward row transforms read it (pass B) and
/// the step is taken as the inverse row transforms produce G·t (pass E), so G·t is never
/// stored. In load control the direction has zero sum on the contact set, so that a step
/// keeps the load and its length needs only tᵀGt, which the column pass takes from the
/// spectrum. The gap follows the step linearly; a few nodes whose pressure jumped off it
/// (clipped to zero, or given pressure for penetrating) add their point responses; only when
/// many did, and before accepting convergence, is it recomputed from p.
pub(super) fn solve(problem: &Problem, opts: &Options, clock: Instant) -> Result<Solution> {
    let mut cg = PolonskyKeer::new(problem, opts.slab);
    let mut history = Vec::new();
    let (mut residual, mut iterations);
    let mut it = 0;
    // Stagnation: the best residual has not halved in STALL_CG iterations.
    let (mut mark, mut mark_it, mut stalled) = (f64::INFINITY, 0usize, None);
    loop {
        let dir = cg.direction();
        residual = dir.residual;
        iterations = it;
        opts.record(
            &mut history,
            it,
            clock,
            residual,
            (dir.contact + dir.plastic) / cg.nodes(),
            cg.applications as f64,
        );
        if !residual.is_finite() {
            break;
        }
        if residual <= 0.5 * mark {
            (mark, mark_it) = (residual, it);
        }
        if residual > opts.tol && it >= mark_it + STALL_CG {
            stalled = Some(format!("stagnated: the residual has not halved in {STALL_CG} iterations (last halved to {mark:e})"));
            break;
        }
        if residual <= opts.tol || it >= opts.max_iter {
            if cg.gap_state == Gap::Exact {
                break;
            }
            // Confirm on a gap recomputed from the pressure itself.
            cg.recompute_before_next(dir.load);
            history.pop();
            continue;
        }
        cg.step(&dir);
        it += 1;
    }
    let mut sol = finish(
        std::mem::take(&mut cg.p),
        cg.problem.grid.nx,
        residual,
        iterations,
        history,
        opts.tol,
    );
    if let Some(slab) = cg.slab {
        sol.over_ranks(slab, &cg.green);
    }
    sol.operator_applications = cg.applications as f64;
    sol.point_updates = cg.point_updates;
    sol.fail_on(stalled);
    Ok(sol)
}

/// How the gap stands against the pressure.
#[derive(Clone, Copy, PartialEq, Eq)]
enum Gap {
    /// To be recomputed from p before it is used.
    Stale,
    /// G·p − h as recomputed, not stepped since.
    Exact,
    /// Followed the steps linearly (and point responses) since it was recomputed.
    Stepped,
}

/// The iterate of the conjugate gradient and what its next iteration needs.
struct PolonskyKeer<'a> {
    problem: &'a Problem<'a>,
    /// The ranks the field is shared by (each holds a band of rows of p, the gap and t), if
    /// more than this process: every sum over the nodes is then added over the ranks.
    slab: Option<&'a Arc<Slab>>,
    green: Convolver,
    /// The self-compliance costs an operator application: computed when first needed.
    compliance: Option<f64>,
    point_response: Option<PointResponse>,
    target: Option<f64>,
    fixed_position: Option<f64>,
    /// The interface's largest pressure (infinite on the hard wall). Nodes at it are plastic:
    /// their pressure is fixed, and they stay out of the conjugate-gradient subspace as the
    /// nodes without pressure do.
    cap: f64,
    p: Vec<f64>,
    gap: Vec<f64>,
    t: Vec<f64>,
    gap_state: Gap,
    /// The contact-set sums of the current iterate, if the last pass took them.
    sums: Option<ContactSums>,
    /// Σg² of the last direction when the next may be conjugate to it (None: restart).
    conjugate_to: Option<f64>,
    /// The rigid position the sums were taken about.
    shift_ref: f64,
    /// Σp as it stands, so that a recomputation starts from the target load.
    total: f64,
    applications: usize,
    point_updates: usize,
}

/// What an iteration's pass B found: the residual, the step's inputs and the iterate's load.
struct Iterate {
    residual: f64,
    /// Nodes between the bounds (the subspace of the step), and nodes at the cap.
    contact: f64,
    plastic: f64,
    load: f64,
    g_norm: f64,
    sum_gt: f64,
    shift: f64,
}

impl<'a> PolonskyKeer<'a> {
    /// Start from uniform pressure (load control) or from the pressure that would cancel each
    /// node's penetration by itself (displacement control).
    fn new(problem: &'a Problem<'a>, slab: Option<&'a Arc<Slab>>) -> Self {
        let h = problem.heights;
        let n = h.len();
        let target = problem.target_pressure();
        let fixed_position = match problem.control {
            Control::Approach(d) => Some(all_max(slab, max_of(h)) - d),
            Control::Pressure(_) => None,
        };
        let green = match slab {
            Some(s) => elastic::green_on_slab(problem.grid, problem.solid, Arc::clone(s)),
            None => elastic::green(problem.grid, problem.solid),
        };
        let mut cg = PolonskyKeer {
            problem,
            slab,
            green,
            compliance: None,
            point_response: None,
            target,
            fixed_position,
            cap: problem.interface.cap(),
            p: Vec::new(),
            gap: vec![0.0; n],
            t: crate::memory::written_zeros(n),
            gap_state: Gap::Stale,
            sums: None,
            conjugate_to: None,
            shift_ref: fixed_position.unwrap_or(0.0),
            total: target.map_or(0.0, |pm| pm * problem.grid.len() as f64),
            applications: 0,
            point_updates: 0,
        };
        cg.p = match (target, fixed_position) {
            (Some(pm), _) => vec![pm; n],
            (None, Some(c)) => {
                let (k, cap) = (1.0 / cg.self_compliance(), cg.cap);
                h.par_iter().map(|h| ((h - c).max(0.0) * k).min(cap)).collect()
            }
            _ => unreachable!("a problem is in load or displacement control"),
        };
        cg
    }

    /// Nodes of the whole grid (on a slab, of every rank).
    fn nodes(&self) -> f64 {
        self.problem.grid.len() as f64
    }

    /// The contact-set sums of the rows, added in row order: on a slab, every rank's rows, so
    /// that the sums are those of one process to the last bit.
    fn in_row_order(&self, rows: impl Iterator<Item = ContactSums>) -> ContactSums {
        let Some(slab) = self.slab else {
            return rows.fold(ContactSums::EMPTY, |a, b| a.merge(&b));
        };
        let local: Vec<[f64; 7]> = rows
            .map(|r| [r.sum_p, r.count, r.sum_d, r.sum_d2, r.sum_t, r.max_pen, r.plastic])
            .collect();
        slab.gather_rows(&local).iter().fold(ContactSums::EMPTY, |a, r| {
            a.merge(&ContactSums {
                sum_p: r[0],
                count: r[1],
                sum_d: r[2],
                sum_d2: r[3],
                sum_t: r[4],
                max_pen: r[5],
                plastic: r[6],
            })
        })
    }

    fn self_compliance(&mut self) -> f64 {
        let (grid, solid) = (self.problem.grid, self.problem.solid);
        *self.compliance.get_or_insert_with(|| elastic::self_compliance(grid, solid))
    }

    /// The gap is recomputed before the next iteration, from the pressure rescaled to the
    /// target load (`load` is Σp now); the conjugacy restarts.
    fn recompute_before_next(&mut self, load: f64) {
        self.gap_state = Gap::Stale;
        self.conjugate_to = None;
        self.total = load;
    }

    /// The pressure brought to the target load under the cap ([`fit_under_cap`]), the load the
    /// nodes in contact cannot carry spread to the nodes without pressure nearest the sheet
    /// ([`spread_at_cap`]; the conjugacy restarts where it placed some). The gap is stale.
    fn fit_under_cap(&mut self, pm: f64) {
        let (nx, cap, slab, total) = (self.problem.grid.nx, self.cap, self.slab, pm * self.nodes());
        let short = fit_under_cap(&mut self.p, cap, total, nx, slab);
        if short > 0.0 {
            let (gap, shift) = (&self.gap, self.shift_ref);
            let first_node = slab.map_or(0, |s| s.my_rows().start * nx);
            spread_at_cap(&mut self.p, |i| gap[i] + shift, cap, short, (slab, first_node));
            self.conjugate_to = None;
        }
    }

    /// The gap made afresh from p, brought to the target load first (under the cap where there
    /// is one), with the sums that start the iteration.
    fn recompute_gap(&mut self) {
        let nf = self.nodes();
        let load_scale = match self.target {
            Some(pm) if self.cap.is_finite() => {
                self.fit_under_cap(pm);
                1.0
            }
            Some(pm) if self.total > 0.0 && (pm * nf / self.total).is_finite() => {
                pm * nf / self.total
            }
            _ => 1.0,
        };
        let rows = recompute_gap(
            &mut self.green,
            &mut self.p,
            &mut self.gap,
            self.problem.heights,
            &self.t,
            (self.shift_ref, self.cap),
            load_scale,
        );
        self.sums = Some(self.in_row_order(rows.into_iter()));
        self.applications += 1;
        self.gap_state = Gap::Exact;
    }

    /// Pass B: the residual of the iterate and the new direction t, made as G's forward rows
    /// read it (recomputing the gap first where it is stale).
    fn direction(&mut self) -> Iterate {
        let nf = self.nodes();
        let nx = self.problem.grid.nx;
        if self.gap_state == Gap::Stale {
            self.recompute_gap();
        }
        // Pass A (only after the gap changed other than by a plain step).
        let a = match self.sums.take() {
            Some(a) => a,
            None => self.in_row_order(
                contact_sums(&self.p, &self.gap, &self.t, nx, (self.shift_ref, self.cap))
                    .into_iter(),
            ),
        };
        let c = self.fixed_position.unwrap_or(a.max_pen);
        let mean_p = a.sum_p / nf;
        let base = super::base_scales(self.problem, self.slab);
        let s = Scales {
            pressure: self.target.unwrap_or(if mean_p > 0.0 { mean_p } else { base.pressure }),
            length: base.length,
        };
        // Gap measured from the mean gap of the contact set (load control: the rigid position
        // is whatever makes that mean zero) or from the fixed position.
        let shift = match self.fixed_position {
            Some(c) => c,
            None if a.count > 0.0 => self.shift_ref - a.sum_d / a.count,
            // Every node in contact at the cap: the position that removes the penetration of
            // the others.
            None if a.plastic > 0.0 && a.max_pen.is_finite() => a.max_pen,
            None if a.plastic > 0.0 => self.shift_ref,
            None => 0.0,
        };
        let ds = shift - self.shift_ref;
        let g_norm = a.sum_d2 + 2.0 * ds * a.sum_d + a.count * ds * ds;
        self.shift_ref = shift;
        let beta = self.conjugate_to.map_or(0.0, |old| g_norm / old);
        // The gap has zero sum on the contact set; the old direction, cut to the new set, may not.
        let load_control = self.fixed_position.is_none();
        let mean_old = if load_control && a.count > 0.0 { beta * a.sum_t / a.count } else { 0.0 };
        let dir = Direction {
            shift,
            beta,
            mean_old,
            c,
            load_control,
            interface: self.problem.interface,
            inv_p: 1.0 / s.pressure,
            inv_l: 1.0 / s.length,
        };
        let (p, gap) = (&self.p, &self.gap);
        let rows = self.green.forward_rows(&mut self.t, |y, t_row, input| {
            dir.row(&p[y * nx..][..nx], &gap[y * nx..][..nx], t_row, input)
        });
        let mut res_nodes = rows.iter().map(|r| r.0).fold(0.0, f64::max);
        let sum_gt: f64 = match self.slab {
            Some(slab) => {
                [res_nodes] = slab.max([res_nodes]);
                let local: Vec<[f64; 1]> = rows.iter().map(|r| [r.1]).collect();
                slab.gather_rows(&local).iter().map(|r| r[0]).sum()
            }
            None => rows.iter().map(|r| r.1).sum(),
        };
        let mut residual = res_nodes.max(self.target.map_or(0.0, |t| (mean_p / t - 1.0).abs()));
        if !(a.sum_p.is_finite() && g_norm.is_finite()) {
            residual = f64::NAN;
        }
        Iterate {
            residual,
            contact: a.count,
            plastic: a.plastic,
            load: a.sum_p,
            g_norm,
            sum_gt,
            shift,
        }
    }

    /// The rest of the iteration after pass B: tᵀGt, then pass E (the step, as G's inverse rows
    /// give G·t), and the gap brought up to date the cheapest way the step allows.
    fn step(&mut self, it: &Iterate) {
        let nf = self.nodes();
        let nx = self.problem.grid.nx;
        let h = self.problem.heights;
        let t_g_t = self.green.convolve_columns();
        self.applications += 1;
        let tau =
            if t_g_t > 0.0 && (it.sum_gt / t_g_t).is_finite() { it.sum_gt / t_g_t } else { 0.0 };
        // The step keeps the load; the rescale removes the load error that jumps left.
        // A load error below 1e-14 (the round-off of a few hundred steps) is left alone, so
        // that a plain step needs no heights.
        let mut scale = match self.target {
            Some(pm)
                if it.load > 0.0
                    && (pm * nf / it.load).is_finite()
                    && (pm * nf / it.load - 1.0).abs() > 1e-14 =>
            {
                pm * nf / it.load
            }
            _ => 1.0,
        };
        // Scaled, the nodes at the cap would leave it: their load error is fitted under the
        // cap after the step instead (see `fit_under_cap`).
        let mut refit = it.plastic > 0.0 && scale != 1.0;
        if it.plastic > 0.0 {
            scale = 1.0;
        }
        // Nodes that penetrate without pressure get pressure directly (a step of the
        // self-compliance where the conjugate step is not defined yet).
        let tau_overlap = if tau > 0.0 { tau } else { 1.0 / self.self_compliance() };
        let step = Step { tau, tau_overlap, scale, shift: it.shift, cap: self.cap };
        let t = &self.t;
        let rows =
            self.green.inverse_rows(&mut self.p, &mut self.gap, |y, p_row, gap_row, r_row| {
                step.row(y * nx, p_row, gap_row, &t[y * nx..][..nx], r_row, &h[y * nx..][..nx])
            });
        let mut jumps = rows.iter().fold(Jumps::default(), |a, b| a.merge(&b.0));
        let next = self.in_row_order(rows.iter().map(|r| r.1));
        if let Some(slab) = self.slab {
            jumps = jumps.over_ranks(slab, slab.my_rows().start * nx);
        }
        self.conjugate_to = (jumps.overlaps == 0).then_some(it.g_norm);
        self.total = next.sum_p;
        // With nodes at the cap, a jump's load is not the rescale's to fix either.
        refit |= jumps.count > 0 && (it.plastic > 0.0 || next.plastic > 0.0);
        if let (Some(pm), false) = (self.target, next.sum_p > 0.0) {
            self.p.par_iter_mut().for_each(|p| *p = pm);
            self.gap_state = Gap::Stale;
        } else if refit && self.target.is_some() {
            self.gap_state = Gap::Stale;
        } else if tau > 0.0 && jumps.count == 0 {
            self.gap_state = Gap::Stepped;
            self.sums = Some(next);
        } else if tau > 0.0 && jumps.count <= Jumps::MAX {
            let (grid, solid) = (self.problem.grid, self.problem.solid);
            // Made with G's own convolver (its spectrum is free after the step): no second
            // whole-grid transform beside the solve, on one process or on a rank.
            let green = &mut self.green;
            let response = self
                .point_response
                .get_or_insert_with(|| PointResponse::from_green(green, grid, solid));
            let first_row = self.slab.map_or(0, |s| s.my_rows().start);
            response.add_to_rows(&mut self.gap, first_row, &jumps.points[..jumps.count]);
            self.point_updates += 1;
            self.gap_state = Gap::Stepped;
        } else {
            self.gap_state = Gap::Stale;
        }
    }
}

/// Iterations without the residual halving after which cg stops as stagnated (its longest
/// measured run, 2087 iterations at 4096², halves it every 77 on average).
const STALL_CG: usize = 2000;

/// p ← s p, gap ← G·p − h, and pass A on it as the rows appear (one sum per row).
#[allow(clippy::too_many_arguments)]
fn recompute_gap(
    green: &mut Convolver,
    p: &mut [f64],
    gap: &mut [f64],
    h: &[f64],
    t: &[f64],
    (shift_ref, cap): (f64, f64),
    s: f64,
) -> Vec<ContactSums> {
    let nx = green.nx;
    green.forward_rows(p, |_, p_row, input| {
        for (p, x) in p_row.iter_mut().zip(input.iter_mut()) {
            *p *= s;
            *x = *p;
        }
    });
    green.convolve_columns();
    let rows = green.inverse_rows(p, gap, |y, p_row, gap_row, u_row| {
        let (h, t) = (&h[y * nx..][..nx], &t[y * nx..][..nx]);
        for (g, (u, h)) in gap_row.iter_mut().zip(u_row.iter().zip(h)) {
            *g = u - h;
        }
        ContactLanes::of(p_row, gap_row, t, (shift_ref, cap))
    });
    rows
}

// The passes of the conjugate gradient run over rows in parallel (inside the transform, or on
// their own). Within a row they go in groups of LANES nodes with LANES independent partial
// sums, so that the sums vectorise instead of waiting on each other's add latency, and a group
// with no node in contact does only what such nodes need (most of them, at the areas of the
// study). Row results are added in row order, so the solve does not depend on the thread count.

const LANES: usize = 8;

/// Calls `body(i, i − k)` for i in k..end (at most LANES of them); a full group has a constant
/// trip count, so the compiler can pack it.
#[inline(always)]
fn in_group(k: usize, end: usize, mut body: impl FnMut(usize, usize)) {
    if end - k == LANES {
        for l in 0..LANES {
            body(k + l, l);
        }
    } else {
        for i in k..end {
            body(i, i - k);
        }
    }
}

/// No node of the group carries pressure.
#[inline(always)]
fn off_contact(p: &[f64]) -> bool {
    p.iter().all(|p| *p <= 0.0)
}

#[inline(always)]
fn larger(a: f64, b: f64) -> f64 {
    if a > b {
        a
    } else {
        b
    }
}

/// Sums over the contact set (0 < p < cap) that start an iteration: load (of every node),
/// size, the gap taken about a rigid position close to the coming one, d = u − h + shift_ref
/// (so that Σd² keeps its digits when the mean is removed from it), and the last direction t;
/// the largest penetration max(h − u) over the nodes below the cap; the nodes at the cap.
#[derive(Clone, Copy)]
struct ContactSums {
    sum_p: f64,
    count: f64,
    sum_d: f64,
    sum_d2: f64,
    sum_t: f64,
    max_pen: f64,
    plastic: f64,
}

impl ContactSums {
    const EMPTY: ContactSums = ContactSums {
        sum_p: 0.0,
        count: 0.0,
        sum_d: 0.0,
        sum_d2: 0.0,
        sum_t: 0.0,
        max_pen: f64::NEG_INFINITY,
        plastic: 0.0,
    };
    fn merge(self, b: &ContactSums) -> ContactSums {
        ContactSums {
            sum_p: self.sum_p + b.sum_p,
            count: self.count + b.count,
            sum_d: self.sum_d + b.sum_d,
            sum_d2: self.sum_d2 + b.sum_d2,
            sum_t: self.sum_t + b.sum_t,
            max_pen: self.max_pen.max(b.max_pen),
            plastic: self.plastic + b.plastic,
        }
    }
}

/// ContactSums in LANES partial sums.
struct ContactLanes([[f64; LANES]; 7]);

impl ContactLanes {
    fn new() -> Self {
        let mut s = [[0.0; LANES]; 7];
        s[5] = [f64::NEG_INFINITY; LANES];
        ContactLanes(s)
    }
    /// A node with pressure `p`, gap u − h and direction `t`, with the sums' rigid position and
    /// the cap.
    #[inline(always)]
    fn add(&mut self, l: usize, p: f64, gap: f64, t: f64, (shift_ref, cap): (f64, f64)) {
        let s = &mut self.0;
        let below_cap = p < cap;
        let contact = p > 0.0 && below_cap;
        let d = if contact { gap + shift_ref } else { 0.0 };
        s[0][l] += p;
        s[1][l] += if contact { 1.0 } else { 0.0 };
        s[2][l] += d;
        s[3][l] += d * d;
        s[4][l] += if contact { t } else { 0.0 };
        if below_cap {
            s[5][l] = larger(-gap, s[5][l]);
        } else {
            s[6][l] += 1.0;
        }
    }
    /// The sums of a stretch of nodes.
    fn of(p: &[f64], gap: &[f64], t: &[f64], at: (f64, f64)) -> ContactSums {
        let mut acc = ContactLanes::new();
        for k in (0..p.len()).step_by(LANES) {
            let end = (k + LANES).min(p.len());
            if off_contact(&p[k..end]) {
                in_group(k, end, |i, l| acc.add_off_contact(l, gap[i]));
            } else {
                in_group(k, end, |i, l| acc.add(l, p[i], gap[i], t[i], at));
            }
        }
        acc.total()
    }
    /// A node without pressure: only its penetration counts.
    #[inline(always)]
    fn add_off_contact(&mut self, l: usize, gap: f64) {
        self.0[5][l] = larger(-gap, self.0[5][l]);
    }
    fn total(&self) -> ContactSums {
        let s = &self.0;
        ContactSums {
            sum_p: s[0].iter().sum(),
            count: s[1].iter().sum(),
            sum_d: s[2].iter().sum(),
            sum_d2: s[3].iter().sum(),
            sum_t: s[4].iter().sum(),
            max_pen: s[5].iter().copied().fold(f64::NEG_INFINITY, f64::max),
            plastic: s[6].iter().sum(),
        }
    }
}

/// Pass A on its own (after point responses changed the gap), one sum per row as the fused
/// passes take them.
fn contact_sums(p: &[f64], gap: &[f64], t: &[f64], nx: usize, at: (f64, f64)) -> Vec<ContactSums> {
    p.par_chunks(nx)
        .zip(gap.par_chunks(nx).zip(t.par_chunks(nx)))
        .map(|(p, (gap, t))| ContactLanes::of(p, gap, t, at))
        .collect()
}

/// Pass B: with g = gap + shift, t ← g + βt − mean_old on the contact set (0 < p < cap), 0
/// off it.
#[derive(Clone, Copy)]
struct Direction {
    shift: f64,
    beta: f64,
    /// β times the mean of the old direction over the contact set, taken off the new one.
    mean_old: f64,
    /// Rigid position of the residual (penetration-free in load control).
    c: f64,
    load_control: bool,
    interface: Interface,
    inv_p: f64,
    inv_l: f64,
}

impl Direction {
    /// One row: writes t and the transform's input; returns the row's part of the node
    /// residual, max |min(p/P, (gap + c)/ℓ)| (the interface's node residual), and of Σ g t over
    /// the contact set.
    fn row(&self, p: &[f64], gap: &[f64], t: &mut [f64], input: &mut [f64]) -> (f64, f64) {
        let mut res = [0.0; LANES];
        let mut gt = [0.0; LANES];
        for k in (0..t.len()).step_by(LANES) {
            let end = (k + LANES).min(t.len());
            if off_contact(&p[k..end]) {
                // Off the contact set the direction is zero (written only where it was not)
                // and the residual is the penetration, none in load control (gap + c ≥ 0 by
                // the choice of c), where the gap is then not even read.
                if t[k..end].iter().any(|t| *t != 0.0) {
                    t[k..end].fill(0.0);
                }
                input[k..end].fill(0.0);
                if !self.load_control {
                    for g in &gap[k..end] {
                        res[0] = larger(-(g + self.c) * self.inv_l, res[0]);
                    }
                }
                continue;
            }
            let cap = self.interface.cap();
            in_group(k, end, |i, l| {
                let g = gap[i] + self.shift;
                let free = p[i] > 0.0 && p[i] < cap;
                let next = if free { g + self.beta * t[i] - self.mean_old } else { 0.0 };
                t[i] = next;
                input[i] = next;
                gt[l] += g * next;
                let m = self.interface.node_residual(p[i], gap[i] + self.c, self.inv_p, self.inv_l);
                res[l] = larger(m, res[l]);
            });
        }
        (res.iter().copied().fold(0.0, f64::max), gt.iter().sum())
    }
}

/// Pass E: p ← s(p − τt) clipped to [0, cap], u ← s(u − τ G·t), penetrating nodes without
/// pressure given some, nodes at the cap that lift off given less (s is 1 where nodes are at
/// the cap).
#[derive(Clone, Copy)]
struct Step {
    tau: f64,
    tau_overlap: f64,
    scale: f64,
    /// The rigid position just used, about which the next sums are taken.
    shift: f64,
    cap: f64,
}

impl Step {
    /// One row (its first node is `start`) with r = G·t; returns the jumps off the linear
    /// step and the row's part of the sums that start the next iteration.
    fn row(
        &self,
        start: usize,
        p: &mut [f64],
        gap: &mut [f64],
        t: &[f64],
        r: &[f64],
        h: &[f64],
    ) -> (Jumps, ContactSums) {
        // Without a rescale the heights are not needed.
        if self.scale == 1.0 {
            self.row_with::<false>(start, p, gap, t, r, h)
        } else {
            self.row_with::<true>(start, p, gap, t, r, h)
        }
    }

    /// The gap scales with u = gap + h: s(gap + h) − h, and after the step s(gap + h − τr) − h.
    /// Penetration is judged on the rescaled iterate, not on one whose load is off.
    #[inline(always)]
    fn rescaled<const RESCALE: bool>(&self, gap: f64, h: &[f64], i: usize) -> f64 {
        if RESCALE {
            self.scale * (gap + h[i]) - h[i]
        } else {
            gap
        }
    }

    #[inline(always)]
    fn stepped<const RESCALE: bool>(&self, gap: f64, r: f64, h: &[f64], i: usize) -> f64 {
        if RESCALE {
            self.scale * (gap + h[i] - self.tau * r) - h[i]
        } else {
            gap - self.tau * r
        }
    }

    fn row_with<const RESCALE: bool>(
        &self,
        start: usize,
        p: &mut [f64],
        gap: &mut [f64],
        t: &[f64],
        r: &[f64],
        h: &[f64],
    ) -> (Jumps, ContactSums) {
        let Step { tau, scale, shift, cap, .. } = *self;
        let at = (shift, cap);
        let mut jumps = Jumps::default();
        let mut acc = ContactLanes::new();
        for k in (0..p.len()).step_by(LANES) {
            let end = (k + LANES).min(p.len());
            // Groups off the contact set keep p = 0 unless they penetrate, and need no t. A
            // group is checked for jumps first, so that the update of most is branch-free.
            if off_contact(&p[k..end]) {
                if (k..end).all(|i| self.rescaled::<RESCALE>(gap[i], h, i) + shift >= 0.0) {
                    in_group(k, end, |i, l| {
                        gap[i] = self.stepped::<RESCALE>(gap[i], r[i], h, i);
                        acc.add_off_contact(l, gap[i]);
                    });
                    continue;
                }
            } else if (k..end).all(|i| {
                if p[i] >= cap {
                    self.rescaled::<RESCALE>(gap[i], h, i) + shift <= 0.0
                } else if p[i] > 0.0 {
                    let next = scale * (p[i] - tau * t[i]);
                    next >= 0.0 && next <= cap
                } else {
                    self.rescaled::<RESCALE>(gap[i], h, i) + shift >= 0.0
                }
            }) {
                in_group(k, end, |i, l| {
                    if p[i] < cap {
                        p[i] = if p[i] > 0.0 { scale * (p[i] - tau * t[i]) } else { 0.0 };
                    }
                    gap[i] = self.stepped::<RESCALE>(gap[i], r[i], h, i);
                    acc.add(l, p[i], gap[i], t[i], at);
                });
                continue;
            }
            for i in k..end {
                let g = self.rescaled::<RESCALE>(gap[i], h, i) + shift;
                if p[i] >= cap {
                    self.lift_off(start + i, &mut p[i], g, &mut jumps);
                } else {
                    self.clip(start + i, &mut p[i], t[i], g, &mut jumps);
                }
                gap[i] = self.stepped::<RESCALE>(gap[i], r[i], h, i);
                acc.add(i - k, p[i], gap[i], t[i], at);
            }
        }
        (jumps, acc.total())
    }

    /// A node below the cap that jumps off the linear step (node number `j`, gap g by the
    /// step's rigid position): clipped to [0, cap], or given pressure where it is without and
    /// penetrates.
    #[inline(always)]
    fn clip(&self, j: usize, p: &mut f64, t: f64, g: f64, jumps: &mut Jumps) {
        if *p > 0.0 {
            let next = self.scale * (*p - self.tau * t);
            if next < 0.0 {
                jumps.push(j, -next);
            } else if next > self.cap {
                jumps.push(j, self.cap - next);
            }
            *p = next.max(0.0).min(self.cap);
        }
        if *p == 0.0 && g < 0.0 {
            *p = (-self.tau_overlap * g).min(self.cap);
            jumps.push(j, *p);
            jumps.overlaps += 1;
        }
    }

    /// A node at the cap whose gap opens (g > 0) lets go of pressure, as a node without
    /// pressure that penetrates takes some; it then belongs to the contact set, and the
    /// conjugacy restarts.
    #[inline(always)]
    fn lift_off(&self, j: usize, p: &mut f64, g: f64, jumps: &mut Jumps) {
        if g > 0.0 {
            let next = (*p - self.tau_overlap * g).max(0.0);
            jumps.push(j, next - *p);
            *p = next;
            jumps.overlaps += 1;
        }
    }
}

/// Nodes whose pressure jumped off the linear step in pass E, kept while there are few enough
/// that point responses (a streaming pass each, on one table) are cheaper than a transform.
#[derive(Clone, Copy, Default)]
struct Jumps {
    count: usize,
    overlaps: usize,
    points: [(usize, f64); Jumps::MAX],
}

impl Jumps {
    const MAX: usize = 16;
    fn push(&mut self, j: usize, delta: f64) {
        if self.count < Self::MAX {
            self.points[self.count] = (j, delta);
        }
        self.count += 1;
    }
    /// Every rank's jumps, in rank order (which is row order, as `merge` takes them in one
    /// process), with the nodes numbered on the whole grid (`first_node` is this rank's first).
    fn over_ranks(&self, slab: &Slab, first_node: usize) -> Jumps {
        let mut mine = vec![0.0; 2 + 2 * Self::MAX];
        mine[0] = self.count as f64;
        mine[1] = self.overlaps as f64;
        for (k, &(j, d)) in self.points[..self.count.min(Self::MAX)].iter().enumerate() {
            mine[2 + 2 * k] = (first_node + j) as f64;
            mine[3 + 2 * k] = d;
        }
        let mut all = Jumps::default();
        for part in slab.comm().all_gather(&mine).chunks_exact(mine.len()) {
            let mut rank =
                Jumps { count: part[0] as usize, overlaps: part[1] as usize, ..Jumps::default() };
            for k in 0..rank.count.min(Self::MAX) {
                rank.points[k] = (part[2 + 2 * k] as usize, part[3 + 2 * k]);
            }
            all = all.merge(&rank);
        }
        all
    }

    fn merge(mut self, other: &Jumps) -> Jumps {
        for &(j, d) in &other.points[..other.count.min(Self::MAX)] {
            self.push(j, d);
        }
        // Beyond MAX only the count matters.
        self.count += other.count - other.count.min(Self::MAX);
        self.overlaps += other.overlaps;
        self
    }
}
