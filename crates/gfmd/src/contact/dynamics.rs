//! `gfmd` and `fire`: damped dynamics of the sheet (the paper's method) and FIRE on the same
//! equations of motion with Fourier-space masses.

use super::{area_fraction, evaluate_with, finish, max_of, Options, Problem, Solution, Solver};
use crate::elastic;
use crate::error::{Error, Result};
use rayon::prelude::*;
use std::time::Instant;

/// `gfmd` and `fire`: relaxation of the sheet's positions under the elastic force, the
/// external pressure and the hard wall.
pub(super) fn solve(problem: &Problem, opts: &Options, clock: Instant) -> Result<Solution> {
    let h = problem.heights;
    let n = h.len();
    let p_mean =
        problem.target_pressure().ok_or_else(|| Error::input("dynamics needs load control"))?;
    let grid = problem.grid;
    let e = problem.modulus;
    let scales = problem.scales(p_mean);
    let fire = opts.solver == Solver::Fire;
    let mut stiffness = elastic::stiffness(grid, e);
    let mut preconditioner = fire.then(|| elastic::mass_preconditioner(grid, e));
    // Unit masses: ω_max² = K(q_max). Mass-weighted: every elastic mode has ω = 1.
    let omega_max = if fire { 1.0 } else { (0.5 * e * grid.q_max()).sqrt() };
    let damping = 2.0 * (0.5 * e * grid.q_min()).sqrt();
    let dt_max = opts.step_factor * if fire { 1.0 } else { 1.4 } / omega_max;
    let mut dt = if fire { 0.1 * dt_max } else { dt_max };
    let (f_inc, f_dec, alpha_start, f_alpha, n_min) = (1.1, 0.5, 0.1, 0.99, 5usize);
    let mut alpha = alpha_start;
    let mut since_negative = 0usize;
    let mut dt_used: f64 = dt;

    // The sheet starts flat, touching the highest point of the surface, at rest.
    let top = max_of(h);
    let mut u = vec![top; n];
    let mut v = vec![0.0; n];
    let mut p = vec![0.0; n];
    let mut a = vec![0.0; n];
    let mut projected = if fire { vec![0.0; n] } else { Vec::new() };
    let mut green = elastic::green(grid, e);
    let mut history = Vec::new();
    let mut internal_tol = opts.tol;
    let mut best_residual = f64::INFINITY;
    let mut it = 0usize;
    let mut applications = 0usize;
    let mut failure = None;
    let (mut mark, mut mark_it) = (f64::INFINITY, 0usize);
    loop {
        // Pressure on the wall at each node: p = K u + p̄ (the negative of the net force).
        stiffness.apply(&u, &mut p);
        applications += 1;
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
        opts.record(&mut history, it, clock, residual, area, applications as f64);
        best_residual = best_residual.min(residual);
        if residual <= 0.5 * mark {
            (mark, mark_it) = (residual, it);
        }
        if residual > internal_tol && it >= mark_it + STALL_DYNAMICS {
            failure = Some(format!("stagnated: the residual has not halved in {STALL_DYNAMICS} iterations (last halved to {mark:e})"));
            break;
        }
        if !residual.is_finite() || residual > 1e6 * best_residual.max(1.0) {
            failure = Some(format!(
                "{} diverged at iteration {it} (time step {dt:.4e}); a smaller --step-factor keeps it stable",
                opts.solver.name()
            ));
            break;
        }
        if residual <= internal_tol {
            // The written field holds pressure only where the sheet touches, and exactly the
            // load; check that this cleaned field still meets the tolerance.
            let clean = clean_pressure(&p, &u, h, p_mean);
            let eval = evaluate_with(problem, &clean, &mut green);
            applications += 1;
            if let Some(last) = history.last_mut() {
                last.area_fraction = area_fraction(&clean);
            }
            if eval.residual <= opts.tol || it >= opts.max_iter || internal_tol < 1e-3 * opts.tol {
                let mut sol = finish(clean, eval.residual, it, history, opts.tol);
                sol.time_step = Some(dt_used);
                sol.operator_applications = applications as f64;
                return Ok(sol);
            }
            internal_tol *= 0.1;
        }
        if it >= opts.max_iter {
            break;
        }
        // Force per node (m = 1), projected at the wall for the mass-weighted solver so that
        // the non-local masses do not turn a wall reaction into motion elsewhere.
        if let Some(pre) = preconditioner.as_mut() {
            projected
                .par_iter_mut()
                .zip(p.par_iter().zip(u.par_iter().zip(h.par_iter())))
                .for_each(|(a, (p, (u, h)))| {
                    let f = -p;
                    *a = if *u <= *h && f < 0.0 { 0.0 } else { f };
                });
            pre.apply(&projected, &mut a);
            applications += 1;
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
            let (power, vv, aa) = v
                .par_iter()
                .zip(a.par_iter())
                .map(|(v, a)| (v * a, v * v, a * a))
                .reduce(|| (0.0, 0.0, 0.0), |x, y| (x.0 + y.0, x.1 + y.1, x.2 + y.2));
            if power > 0.0 {
                let mix = if aa > 0.0 { alpha * (vv / aa).sqrt() } else { 0.0 };
                v.par_iter_mut()
                    .zip(a.par_iter())
                    .for_each(|(v, a)| *v = (1.0 - alpha) * *v + mix * a);
                since_negative += 1;
                if since_negative > n_min {
                    dt = (dt * f_inc).min(dt_max);
                    alpha *= f_alpha;
                }
            } else {
                v.par_iter_mut().for_each(|v| *v = 0.0);
                dt *= f_dec;
                alpha = alpha_start;
                since_negative = 0;
            }
            dt_used = dt_used.max(dt);
            v.par_iter_mut().zip(a.par_iter()).for_each(|(v, a)| *v += dt * a);
        } else {
            let keep = 1.0 - damping * dt;
            v.par_iter_mut().zip(p.par_iter()).for_each(|(v, p)| *v = keep * *v - dt * p);
        }
        // Move, then the hard wall: a node that would enter the surface sits on it, at rest.
        u.par_iter_mut().zip(v.par_iter_mut().zip(h.par_iter())).for_each(|(u, (v, h))| {
            *u += dt * *v;
            if *u < *h {
                *u = *h;
                *v = 0.0;
            }
        });
        it += 1;
    }
    let clean = clean_pressure(&p, &u, h, p_mean);
    let eval = evaluate_with(problem, &clean, &mut green);
    let mut sol = finish(clean, eval.residual, it, history, opts.tol);
    sol.time_step = Some(dt_used);
    sol.operator_applications = (applications + 1) as f64;
    if failure.is_some() || !eval.residual.is_finite() {
        sol.converged = false;
        sol.failure = failure.or(Some("the residual became non-finite".into()));
    }
    Ok(sol)
}

/// Pressure where the sheet touches the wall and is pushed into it, zero elsewhere, scaled to
/// the exact load.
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
