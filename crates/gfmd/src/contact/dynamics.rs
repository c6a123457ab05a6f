//! `gfmd` and `fire`: damped dynamics of the sheet (the paper's method) and FIRE on the same
//! equations of motion with Fourier-space masses.

use super::{
    area_fraction, evaluate_with, finish, max_of, Options, Problem, Scales, Solution, Solver,
};
use crate::elastic;
use crate::error::{Error, Result};
use crate::fft::Convolver;
use rayon::prelude::*;
use std::time::Instant;

/// FIRE's parameters (Bitzek et al., PRL 97, 170201, 2006): the time step grows by `F_INC`
/// after `N_MIN` steps downhill and shrinks by `F_DEC` on a step uphill; the velocity mixing
/// starts at `ALPHA_START` and decays by `F_ALPHA`.
const F_INC: f64 = 1.1;
const F_DEC: f64 = 0.5;
const ALPHA_START: f64 = 0.1;
const F_ALPHA: f64 = 0.99;
const N_MIN: usize = 5;

/// `gfmd` and `fire`: relaxation of the sheet's positions under the elastic force, the
/// external pressure and the hard wall.
pub(super) fn solve(problem: &Problem, opts: &Options, clock: Instant) -> Result<Solution> {
    let mut sheet = Dynamics::new(problem, opts)?;
    let failure = loop {
        let (residual, area) = sheet.wall_pressure();
        let applications = sheet.applications as f64;
        opts.record(&mut sheet.history, sheet.it, clock, residual, area, applications);
        if let Some(failure) = sheet.trouble(residual) {
            break Some(failure);
        }
        if residual <= sheet.internal_tol {
            if let Some(sol) = sheet.confirm() {
                return Ok(sol);
            }
        }
        if sheet.it >= opts.max_iter {
            break None;
        }
        sheet.accelerate();
        sheet.advance();
    };
    Ok(sheet.stop(failure))
}

/// The equations of motion the sheet follows.
enum Motion {
    /// `gfmd`: unit masses, damped at the rate that critically damps the longest wavelength.
    Damped {
        /// The damping rate 2ω(q_min), in inverse time units.
        damping: f64,
    },
    /// `fire`: mass-weighted (every elastic mode has ω = 1), with FIRE's velocity mixing and
    /// adaptive time step.
    Fire(Fire),
}

/// The state of FIRE beside the sheet's.
struct Fire {
    /// The Fourier-space masses' inverse, applied to the force.
    preconditioner: Convolver,
    /// The force projected at the wall, before the masses act on it.
    projected: Vec<f64>,
    /// The velocity mixing.
    alpha: f64,
    /// Steps since the power last turned negative.
    since_negative: usize,
    /// The largest time step.
    dt_max: f64,
}

/// The sheet's positions and velocities and what the iteration keeps about them.
struct Dynamics<'a> {
    problem: &'a Problem<'a>,
    h: &'a [f64],
    n: usize,
    p_mean: f64,
    scales: Scales,
    solver: Solver,
    tol: f64,
    max_iter: usize,
    stiffness: Convolver,
    green: Convolver,
    motion: Motion,
    /// The time step, and the largest taken so far.
    dt: f64,
    dt_used: f64,
    /// Positions, velocities, pressure on the wall and acceleration, at each node.
    u: Vec<f64>,
    v: Vec<f64>,
    p: Vec<f64>,
    a: Vec<f64>,
    history: Vec<super::HistoryRow>,
    /// The tolerance the raw iterate is run to before the cleaned pressure is checked against
    /// the real one; tightened tenfold each time that check fails.
    internal_tol: f64,
    best_residual: f64,
    it: usize,
    applications: usize,
    /// The residual when it last halved, and the iteration it did.
    mark: f64,
    mark_it: usize,
}

impl<'a> Dynamics<'a> {
    /// The sheet flat, touching the highest point of the surface, at rest; the time step of
    /// the chosen dynamics.
    fn new(problem: &'a Problem<'a>, opts: &Options) -> Result<Self> {
        let h = problem.heights;
        let n = h.len();
        let p_mean =
            problem.target_pressure().ok_or_else(|| Error::input("dynamics needs load control"))?;
        let grid = problem.grid;
        let solid = problem.solid;
        let scales = problem.scales(p_mean);
        let fire = opts.solver == Solver::Fire;
        let stiffness = elastic::stiffness(grid, solid);
        let preconditioner = fire.then(|| elastic::mass_preconditioner(grid, solid));
        // Unit masses: ω_max² = K of the stiffest mode. Mass-weighted: every elastic mode has
        // ω = 1. The damping is critical for the softest mode.
        let (k_min, k_max) = elastic::stiffness_range(grid, solid);
        let omega_max = if fire { 1.0 } else { k_max.sqrt() };
        let dt_max = opts.step_factor * if fire { 1.0 } else { 1.4 } / omega_max;
        let dt = if fire { 0.1 * dt_max } else { dt_max };
        let damping = critical_damping(solid.kernel, k_min, dt);
        let dt_used: f64 = dt;

        // The sheet starts flat, touching the highest point of the surface, at rest.
        let top = max_of(h);
        let u = vec![top; n];
        let v = vec![0.0; n];
        let p = vec![0.0; n];
        let a = vec![0.0; n];
        let motion = match preconditioner {
            Some(preconditioner) => Motion::Fire(Fire {
                preconditioner,
                projected: vec![0.0; n],
                alpha: ALPHA_START,
                since_negative: 0,
                dt_max,
            }),
            None => Motion::Damped { damping },
        };
        let green = elastic::green(grid, solid);
        Ok(Dynamics {
            problem,
            h,
            n,
            p_mean,
            scales,
            solver: opts.solver,
            tol: opts.tol,
            max_iter: opts.max_iter,
            stiffness,
            green,
            motion,
            dt,
            dt_used,
            u,
            v,
            p,
            a,
            history: Vec::new(),
            internal_tol: opts.tol,
            best_residual: f64::INFINITY,
            it: 0,
            applications: 0,
            mark: f64::INFINITY,
            mark_it: 0,
        })
    }

    /// Pressure on the wall at each node: p = K u + p̄ (the negative of the net force). Returns
    /// the residual of the raw iterate and the fraction of nodes that touch and push.
    fn wall_pressure(&mut self) -> (f64, f64) {
        let (h, n, p_mean, scales) = (self.h, self.n, self.p_mean, self.scales);
        let (u, p) = (&self.u, &mut self.p);
        self.stiffness.apply(u, p);
        self.applications += 1;
        p.par_iter_mut().for_each(|p| *p += p_mean);
        let (residual, touching) = p
            .par_iter()
            .zip(u.par_iter().zip(h.par_iter()))
            .map(|(p, (u, h))| {
                (
                    (p / scales.pressure).min((u - h) / scales.length).abs(),
                    (*u <= *h && *p > 0.0) as usize,
                )
            })
            .reduce(|| (0.0, 0), |a, b| (a.0.max(b.0), a.1 + b.1));
        let area = touching as f64 / n as f64;
        (residual, area)
    }

    /// Why the iteration stops at this residual, if it must: stagnation or divergence.
    fn trouble(&mut self, residual: f64) -> Option<String> {
        let (it, dt) = (self.it, self.dt);
        self.best_residual = self.best_residual.min(residual);
        if residual <= 0.5 * self.mark {
            (self.mark, self.mark_it) = (residual, it);
        }
        if residual > self.internal_tol && it >= self.mark_it + STALL_DYNAMICS {
            let mark = self.mark;
            return Some(format!("stagnated: the residual has not halved in {STALL_DYNAMICS} iterations (last halved to {mark:e})"));
        }
        if !residual.is_finite() || residual > 1e6 * self.best_residual.max(1.0) {
            return Some(format!(
                "{} diverged at iteration {it} (time step {dt:.4e}); a smaller --step-factor keeps it stable",
                self.solver.name()
            ));
        }
        None
    }

    /// The raw iterate has met the internal tolerance: the solution if its cleaned pressure
    /// meets the tolerance (or nothing more is to be had), else the internal tolerance
    /// tightened tenfold and None.
    fn confirm(&mut self) -> Option<Solution> {
        // The written field holds pressure only where the sheet touches, and exactly the
        // load; check that this cleaned field still meets the tolerance.
        let clean = clean_pressure(&self.p, &self.u, self.h, self.p_mean);
        let eval = evaluate_with(self.problem, &clean, &mut self.green);
        self.applications += 1;
        if let Some(last) = self.history.last_mut() {
            last.area_fraction = area_fraction(&clean);
        }
        if eval.residual <= self.tol
            || self.it >= self.max_iter
            || self.internal_tol < 1e-3 * self.tol
        {
            return Some(self.solution(clean, eval.residual, self.applications));
        }
        self.internal_tol *= 0.1;
        None
    }

    /// The velocity update of the chosen dynamics.
    fn accelerate(&mut self) {
        let dt = self.dt;
        match &mut self.motion {
            Motion::Damped { damping } => {
                let keep = 1.0 - *damping * dt;
                self.v
                    .par_iter_mut()
                    .zip(self.p.par_iter())
                    .for_each(|(v, p)| *v = keep * *v - dt * p);
            }
            Motion::Fire(fire) => {
                fire.acceleration(&self.p, &self.u, self.h, &mut self.a);
                self.applications += 1;
                self.dt = fire.mix(&mut self.v, &self.a, dt);
                self.dt_used = self.dt_used.max(self.dt);
                let dt = self.dt;
                self.v.par_iter_mut().zip(self.a.par_iter()).for_each(|(v, a)| *v += dt * a);
            }
        }
    }

    /// Move, then the hard wall: a node that would enter the surface sits on it, at rest.
    fn advance(&mut self) {
        let dt = self.dt;
        self.u.par_iter_mut().zip(self.v.par_iter_mut().zip(self.h.par_iter())).for_each(
            |(u, (v, h))| {
                *u += dt * *v;
                if *u < *h {
                    *u = *h;
                    *v = 0.0;
                }
            },
        );
        self.it += 1;
    }

    /// The solution at the last iterate, failed with `failure` (or if its residual is not
    /// finite), unless its cleaned pressure meets the tolerance: a solve whose residual is at or
    /// below `tol` is converged, whatever the test that stopped it said of the raw iterate.
    fn stop(mut self, failure: Option<String>) -> Solution {
        let clean = clean_pressure(&self.p, &self.u, self.h, self.p_mean);
        let eval = evaluate_with(self.problem, &clean, &mut self.green);
        let mut sol = self.solution(clean, eval.residual, self.applications + 1);
        if (failure.is_some() && !sol.converged) || !eval.residual.is_finite() {
            sol.converged = false;
            sol.failure = failure.or(Some("the residual became non-finite".into()));
        }
        sol
    }

    /// The solution with pressure `clean`, its residual and the applications it cost.
    fn solution(&mut self, clean: Vec<f64>, residual: f64, applications: usize) -> Solution {
        let history = std::mem::take(&mut self.history);
        let mut sol = finish(clean, self.problem.grid.nx, residual, self.it, history, self.tol);
        sol.time_step = Some(self.dt_used);
        sol.operator_applications = applications as f64;
        sol
    }
}

impl Fire {
    /// Force per node (m = 1), projected at the wall for the mass-weighted solver so that the
    /// non-local masses do not turn a wall reaction into motion elsewhere; then the masses.
    fn acceleration(&mut self, p: &[f64], u: &[f64], h: &[f64], a: &mut [f64]) {
        self.projected
            .par_iter_mut()
            .zip(p.par_iter().zip(u.par_iter().zip(h.par_iter())))
            .for_each(|(a, (p, (u, h)))| {
                let f = -p;
                *a = if *u <= *h && f < 0.0 { 0.0 } else { f };
            });
        self.preconditioner.apply(&self.projected, a);
        // A node pressed into the wall by its own force stays on it: the non-local masses
        // must not lift it off because its neighbours move. With this projection a fixed
        // point has zero projected force (the true solution), since M is positive definite.
        a.par_iter_mut().zip(p.par_iter().zip(u.par_iter().zip(h.par_iter()))).for_each(
            |(a, (p, (u, h)))| {
                if *u <= *h && *p > 0.0 && *a > 0.0 {
                    *a = 0.0;
                }
            },
        );
    }

    /// FIRE's velocity mixing and time-step control: downhill, the velocity turned towards
    /// the force and, after `N_MIN` such steps, a longer step; uphill, the sheet stopped and
    /// a shorter step. Returns the new time step.
    fn mix(&mut self, v: &mut [f64], a: &[f64], mut dt: f64) -> f64 {
        let alpha = self.alpha;
        // Added in fixed chunks in order (as `ordered_sum` adds), so that the step does not
        // depend on how the thread pool splits the grid.
        let chunks: Vec<(f64, f64, f64)> = v
            .par_chunks(4096)
            .zip(a.par_chunks(4096))
            .map(|(v, a)| {
                v.iter()
                    .zip(a)
                    .fold((0.0, 0.0, 0.0), |s, (v, a)| (s.0 + v * a, s.1 + v * v, s.2 + a * a))
            })
            .collect();
        let (power, vv, aa) =
            chunks.iter().fold((0.0, 0.0, 0.0), |x, y| (x.0 + y.0, x.1 + y.1, x.2 + y.2));
        if power > 0.0 {
            let mix = if aa > 0.0 { alpha * (vv / aa).sqrt() } else { 0.0 };
            v.par_iter_mut().zip(a.par_iter()).for_each(|(v, a)| *v = (1.0 - alpha) * *v + mix * a);
            self.since_negative += 1;
            if self.since_negative > N_MIN {
                dt = (dt * F_INC).min(self.dt_max);
                self.alpha *= F_ALPHA;
            }
        } else {
            v.par_iter_mut().for_each(|v| *v = 0.0);
            dt *= F_DEC;
            self.alpha = ALPHA_START;
            self.since_negative = 0;
        }
        dt
    }
}

/// Pressure where the sheet touches the wall and is pushed into it, zero elsewhere, scaled to
/// the exact load.
/// 2√K_min, critical for the softest mode; for the lattice and the layer at most 1/dt, so that
/// the explicit update v ← (1 − γ dt) v − dt p keeps a non-negative factor: past it the
/// stiffest modes grow at dt = 1.4/ω_max (an eigenvalue below −1 once γ dt > 1.02). The
/// lattice's stiffest mode is softer than the half-space's, so its time step is longer, and a
/// thin layer's softest mode is stiff (K → E_oed/T): both reached γ dt > 1 (measured: 1.2 on
/// 16², lattice; 1.04 on a T = 4 layer at 64², which stalled without the bound). The
/// half-space's γ dt = 2.8 √(q_min/q_max) is below 1 on every grid from 16² on, and it keeps
/// its damping as it is.
fn critical_damping(kernel: elastic::Kernel, k_min: f64, dt: f64) -> f64 {
    let critical = 2.0 * k_min.sqrt();
    match kernel {
        elastic::Kernel::Continuum => critical,
        _ => critical.min(1.0 / dt),
    }
}

fn clean_pressure(p: &[f64], u: &[f64], h: &[f64], p_mean: f64) -> Vec<f64> {
    let mut out: Vec<f64> = p
        .par_iter()
        .zip(u.par_iter().zip(h.par_iter()))
        .map(|(p, (u, h))| if u <= h { p.max(0.0) } else { 0.0 })
        .collect();
    let total = super::ordered_sum(&out);
    let n = out.len() as f64;
    if total > 0.0 {
        let s = p_mean * n / total;
        out.par_iter_mut().for_each(|p| *p *= s);
    }
    out
}

/// Iterations without the residual halving after which gfmd and fire stop as stagnated (damped
/// dynamics halves it every hundred or so: 2053 iterations to 1e-8 at 1024²).
const STALL_DYNAMICS: usize = 20_000;
