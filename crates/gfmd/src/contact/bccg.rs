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
//!   projection, the iteration goes to a wrong fixed point;
//! - β by Polak–Ribière, clipped at zero; direction t = z + β χ_F t_old, mean-free on F, reset to
//!   z where it is not a descent direction;
//! - step τ = ⟨g, t⟩_F / tᵀGt; p ← max(0, p − τ t); the displacement follows the step linearly
//!   when nothing was clipped and is recomputed from p otherwise;
//! - in load control p and u are rescaled to the target load.
//!
//! Two operator applications an iteration (K·g and G·t), a third when nodes were clipped. Sums go
//! in row order, so the result does not depend on the thread count.

use super::{finish, HistoryRow, Options, Problem, Scales, Solution};
use crate::elastic;
use crate::error::Result;
use rayon::prelude::*;
use std::time::Instant;

/// Per-row partial results of a pass, added in row order.
fn rows<const K: usize>(parts: Vec<[f64; K]>) -> [f64; K] {
    parts.iter().fold([0.0; K], |mut a, b| {
        for (x, y) in a.iter_mut().zip(b) {
            *x += y;
        }
        a
    })
}

/// Grids at least this large (and even) in load control start from the solution on the grid
/// coarsened by two, solved to `CASCADE_TOL` and interpolated bilinearly: a multi-resolution
/// start after Bemporad & Paggi (Int. J. Solids Struct. 2015). Recursively, down to this size.
const CASCADE_MIN: usize = 128;
const CASCADE_TOL: f64 = 1e-4;

/// The start from the coarser grid, and its cost in applications on this grid (an application
/// on a grid coarsened by two costs a quarter of one here).
fn coarse_start(problem: &Problem, opts: &Options) -> Result<Option<(Vec<f64>, f64)>> {
    let g = problem.grid;
    let Some(pm) = problem.target_pressure() else { return Ok(None) };
    if g.nx % 2 != 0 || g.ny % 2 != 0 || g.nx.min(g.ny) < CASCADE_MIN || opts.tol >= CASCADE_TOL {
        return Ok(None);
    }
    let (cx, cy) = (g.nx / 2, g.ny / 2);
    let h = problem.heights;
    let coarse_h: Vec<f64> = (0..cy).flat_map(|y| (0..cx).map(move |x| h[2 * y * g.nx + 2 * x])).collect();
    let coarse = Problem { heights: &coarse_h, grid: elastic::Grid { nx: cx, ny: cy, dx: 2.0 * g.dx, dy: 2.0 * g.dy }, ..*problem };
    let sol = solve(&coarse, &Options { tol: CASCADE_TOL, progress: None, ..*opts }, Instant::now())?;
    if !sol.converged {
        return Ok(None);
    }
    let cost = (sol.operator_applications as f64 + sol.cascade_applications) / 4.0;
    let pc = &sol.pressure;
    let periodic = problem.boundary == crate::elastic::Boundary::Periodic;
    // Coarse node (I, J) sits on fine node (2I, 2J); fine nodes between take the mean of their
    // coarse neighbours (wrapping on a periodic grid, the edge value on a free one).
    let at = |y: usize, x: usize| {
        let wrap = |i: usize, n: usize| if i < n { i } else if periodic { 0 } else { n - 1 };
        pc[wrap(y, cy) * cx + wrap(x, cx)]
    };
    let mut p = vec![0.0; g.len()];
    p.par_chunks_mut(g.nx).enumerate().for_each(|(y, row)| {
        let (y0, fy) = (y / 2, (y % 2) as f64 * 0.5);
        for (x, v) in row.iter_mut().enumerate() {
            let (x0, fx) = (x / 2, (x % 2) as f64 * 0.5);
            *v = (1.0 - fy) * ((1.0 - fx) * at(y0, x0) + fx * at(y0, x0 + 1)) + fy * ((1.0 - fx) * at(y0 + 1, x0) + fx * at(y0 + 1, x0 + 1));
        }
    });
    let total: f64 = p.iter().sum();
    if !(total > 0.0) {
        return Ok(None);
    }
    let scale = pm * g.len() as f64 / total;
    p.par_iter_mut().for_each(|v| *v *= scale);
    Ok(Some((p, cost)))
}

pub(super) fn solve(problem: &Problem, opts: &Options, clock: Instant) -> Result<Solution> {
    let h = problem.heights;
    let (n, nx) = (h.len(), problem.grid.nx);
    let nf = n as f64;
    let mut green = elastic::green(problem.grid, problem.modulus, problem.boundary);
    let mut stiffness = elastic::stiffness(problem.grid, problem.modulus);
    let target = problem.target_pressure();
    let fixed_position = problem.fixed_position();
    let length = problem.scales(0.0).length;
    let mut applications = 0;

    // Start from uniform pressure (load control) or from the pressure that would cancel each
    // node's penetration by itself (displacement control).
    let start = coarse_start(problem, opts)?;
    let cascade_applications = start.as_ref().map_or(0.0, |s| s.1);
    let mut p: Vec<f64> = match (start, target, fixed_position) {
        (Some((p, _)), _, _) => p,
        (None, Some(pm), _) => vec![pm; n],
        (None, None, Some(c)) => {
            let k = 1.0 / elastic::self_compliance(problem.grid, problem.modulus, problem.boundary);
            h.par_iter().map(|h| (h - c).max(0.0) * k).collect()
        }
        _ => unreachable!("a problem is in load or displacement control"),
    };
    let mut u = vec![0.0; n];
    green.apply(&p, &mut u);
    applications += 1;
    let (mut z, mut z_old, mut t, mut work) = (vec![0.0; n], vec![0.0; n], vec![0.0; n], vec![0.0; n]);
    // The free set: nodes with pressure, and nodes without pressure that penetrate.
    let mut free = vec![false; n];
    let mut u_exact = true;
    let mut gz_old = 0.0;
    let mut have_old = false;
    // The rigid position that defines the free set: the last iteration's.
    let mut c = fixed_position.unwrap_or_else(|| h.par_iter().zip(&u).map(|(h, u)| h - u).reduce(|| f64::NEG_INFINITY, f64::max));
    let mut history = Vec::new();
    let mut it = 0;
    let (mut residual, mut iterations);
    loop {
        // Pass A: the free set (by the last rigid position), the mean gap on it, the load, and
        // the position that removes all penetration (for the residual).
        let a = p
            .par_chunks(nx)
            .zip(u.par_chunks(nx).zip(h.par_chunks(nx).zip(free.par_chunks_mut(nx))))
            .map(|(p, (u, (h, f)))| {
                let mut s = RowSums::default();
                for i in 0..p.len() {
                    let hu = h[i] - u[i];
                    f[i] = p[i] > 0.0 || c - hu < 0.0;
                    if f[i] {
                        s.count += 1.0;
                        s.sum_hu += hu;
                    }
                    s.max_hu = s.max_hu.max(hu);
                    s.sum_p += p[i];
                    s.contact += (p[i] > 0.0) as u8 as f64;
                }
                s
            })
            .collect::<Vec<_>>()
            .into_iter()
            .fold(RowSums::default(), RowSums::merge);
        c = match fixed_position {
            Some(c) => c,
            None if a.count > 0.0 => a.sum_hu / a.count,
            None => a.max_hu,
        };
        let mean_p = a.sum_p / nf;
        let s = Scales { pressure: target.unwrap_or(if mean_p > 0.0 { mean_p } else { problem.scales(0.0).pressure }), length };
        // Pass B: the residual (gap from the position that removes all penetration, or the
        // fixed one) and the gap on the free set, the input of the preconditioner.
        let c_res = fixed_position.unwrap_or(a.max_hu);
        let node_residual = work
            .par_chunks_mut(nx)
            .zip(p.par_chunks(nx).zip(u.par_chunks(nx).zip(h.par_chunks(nx).zip(free.par_chunks(nx)))))
            .map(|(g, (p, (u, (h, f))))| {
                let mut r: f64 = 0.0;
                for i in 0..p.len() {
                    r = r.max((p[i] / s.pressure).min((u[i] + c_res - h[i]) / s.length).abs());
                    g[i] = if f[i] { u[i] + c - h[i] } else { 0.0 };
                }
                r
            })
            .collect::<Vec<_>>()
            .into_iter()
            .fold(0.0, f64::max);
        residual = node_residual.max(target.map_or(0.0, |t| (mean_p / t - 1.0).abs()));
        if !(a.sum_p.is_finite() && residual.is_finite()) {
            residual = f64::NAN;
        }
        iterations = it;
        history.push(HistoryRow { iteration: it, seconds: clock.elapsed().as_secs_f64(), residual, area_fraction: a.contact / nf });
        if let Some(cb) = opts.progress {
            cb(it, residual);
        }
        if !residual.is_finite() {
            break;
        }
        if residual <= opts.tol || it >= opts.max_iter {
            if u_exact {
                break;
            }
            // Confirm on a displacement recomputed from the pressure itself.
            green.apply(&p, &mut u);
            applications += 1;
            u_exact = true;
            have_old = false;
            history.pop();
            continue;
        }
        stiffness.apply(&work, &mut z);
        applications += 1;
        // Pass D: over F, Σ z and Σ t_old; g·z and g·z_old (g is zero off F).
        let d = rows::<4>(
            z.par_chunks(nx)
                .zip(work.par_chunks(nx).zip(z_old.par_chunks(nx).zip(t.par_chunks(nx).zip(free.par_chunks(nx)))))
                .map(|(z, (g, (zo, (t, f))))| {
                    let mut s = [0.0; 4];
                    for i in 0..z.len() {
                        if f[i] {
                            s[0] += z[i];
                            s[1] += t[i];
                        }
                        s[2] += g[i] * z[i];
                        s[3] += g[i] * zo[i];
                    }
                    s
                })
                .collect(),
        );
        let count = a.count;
        let load_control = fixed_position.is_none();
        let (mz, mt) = if load_control && count > 0.0 { (d[0] / count, d[1] / count) } else { (0.0, 0.0) };
        // Σ_F g = 0 in load control, so the means drop out of the products with g.
        let gz = d[2];
        let beta = if have_old && gz_old > 0.0 { ((gz - d[3]) / gz_old).max(0.0) } else { 0.0 };
        // Pass E: z ← χ_F (z − mean), t ← z + β χ_F (t − mean); ⟨g, t⟩.
        let gt: f64 = z
            .par_chunks_mut(nx)
            .zip(t.par_chunks_mut(nx).zip(free.par_chunks(nx).zip(work.par_chunks(nx))))
            .map(|(z, (t, (f, g)))| {
                let mut s = 0.0;
                for i in 0..z.len() {
                    if f[i] {
                        z[i] -= mz;
                        t[i] = z[i] + beta * (t[i] - mt);
                    } else {
                        z[i] = 0.0;
                        t[i] = 0.0;
                    }
                    s += g[i] * t[i];
                }
                s
            })
            .collect::<Vec<_>>()
            .iter()
            .sum();
        let gt = if gt > 0.0 {
            gt
        } else {
            // Not a descent direction: restart from the preconditioned gradient.
            t.par_iter_mut().zip(z.par_iter()).for_each(|(t, z)| *t = *z);
            gz
        };
        std::mem::swap(&mut z, &mut z_old);
        gz_old = gz;
        have_old = true;
        // G·t and tᵀGt.
        let tgt = green.apply_energy(&t, &mut work);
        applications += 1;
        let tau = if tgt > 0.0 && (gt / tgt).is_finite() { gt / tgt } else { 0.0 };
        // Pass H: p ← max(0, p − τ t), u ← u − τ G·t; the load after the step.
        let step = rows::<2>(
            p.par_chunks_mut(nx)
                .zip(u.par_chunks_mut(nx).zip(t.par_chunks(nx).zip(work.par_chunks(nx))))
                .map(|(p, (u, (t, r)))| {
                    let mut s = [0.0; 2];
                    for i in 0..p.len() {
                        let next = p[i] - tau * t[i];
                        if next < 0.0 {
                            s[1] += 1.0;
                            p[i] = 0.0;
                        } else {
                            p[i] = next;
                        }
                        u[i] -= tau * r[i];
                        s[0] += p[i];
                    }
                    s
                })
                .collect(),
        );
        let (total, clipped) = (step[0], step[1]);
        let scale = match target {
            Some(pm) if total > 0.0 && (pm * nf / total).is_finite() => pm * nf / total,
            Some(pm) => {
                // Every node lost its pressure: start again from uniform pressure.
                p.par_iter_mut().for_each(|p| *p = pm);
                1.0
            }
            None => 1.0,
        };
        if clipped > 0.0 || total <= 0.0 {
            if scale != 1.0 {
                p.par_iter_mut().for_each(|p| *p *= scale);
            }
            green.apply(&p, &mut u);
            applications += 1;
            u_exact = true;
        } else {
            if scale != 1.0 {
                p.par_iter_mut().zip(u.par_iter_mut()).for_each(|(p, u)| {
                    *p *= scale;
                    *u *= scale;
                });
            }
            u_exact = false;
        }
        it += 1;
    }
    let mut sol = finish(p, residual, iterations, history, opts.tol);
    sol.operator_applications = applications;
    sol.cascade_applications = cascade_applications;
    if !residual.is_finite() {
        sol.failure = Some("the residual became non-finite".into());
        sol.converged = false;
    }
    Ok(sol)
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
    fn merge(a: RowSums, b: RowSums) -> RowSums {
        RowSums { count: a.count + b.count, contact: a.contact + b.contact, sum_hu: a.sum_hu + b.sum_hu, sum_p: a.sum_p + b.sum_p, max_hu: a.max_hu.max(b.max_hu) }
    }
}
