//! Adhesive contact: the hard wall with an attractive traction t(g) at positive gaps
//! ([`Adhesion`]), solved in displacement control on a periodic grid by a projected,
//! preconditioned L-BFGS on the gap.
//!
//! The unknown is the gap g ≥ 0 at every node; the approach fixes the rigid position c, so the
//! mean gap is m = c − mean(h) (the displacement u = g + h − c has zero mean). The energy per
//! node sum is Π(g) = ½ Σ u·Ku + Σ φ(g), with K the stiffness (E'|q|/2 for the half-space)
//! and φ the law's energy per area; its gradient is F = p_el − t(g), p_el = K u. The feasible
//! set {g ≥ 0, mean g = m} is convex and its Euclidean projection is max(y + τ, 0) with the
//! one shift τ that restores the mean, so a projected search path stays feasible. At a
//! stationary point the pressure p = p_el + p̄ (p̄ the mean pressure, the multiplier of the
//! mean constraint) equals t(g) where g > 0 and is at least t(0) where g = 0.
//!
//! Each iteration takes the gradient reduced to the free nodes (g > 0, or g = 0 pulled open),
//! turns it into a direction by the L-BFGS two-loop recursion whose initial inverse Hessian is
//! the Green's function G = K⁻¹ (the stiffness preconditioner bccg also uses), and backtracks
//! along the projected path until the energy falls by the Armijo fraction. Pairs with
//! s·y ≤ 0, where the attraction makes the energy concave along the step, are not kept.

use super::interface::Adhesion;
use super::{finish, ordered_sum, ordered_sum_of, HistoryRow, Options, Problem, Solution};
use crate::elastic;
use crate::error::Result;
use crate::fft::Convolver;
use rayon::prelude::*;
use std::collections::VecDeque;
use std::time::Instant;

/// The (s, y) pairs the L-BFGS memory keeps.
pub(crate) const MEMORY: usize = 6;

/// The share of the predicted decrease a step must realise (Armijo).
const ARMIJO: f64 = 1e-4;

/// Halvings of the step before a search gives up.
const BACKTRACKS: usize = 50;

/// The relative round-off of an energy change summed over the nodes: 64 ε covers the
/// transforms' error in K u (about log₂ N ε) with a margin.
const ROUNDOFF: f64 = 64.0 * f64::EPSILON;

/// Newton steps of the projection's shift before it takes the last one (each a pass over g).
const SHIFT_ROUNDS: usize = 64;

/// One L-BFGS pair: the step s, the change of the gradient y, and 1/(s·y).
struct Pair {
    s: Vec<f64>,
    y: Vec<f64>,
    inv_sy: f64,
}

/// The state of the solve.
struct Relaxation<'a> {
    problem: &'a Problem<'a>,
    opts: &'a Options<'a>,
    law: Adhesion,
    /// The mean gap m that the approach fixes.
    mean_gap: f64,
    /// The rigid position c = max(h) − d.
    rigid: f64,
    /// The rms height, for the residual's scales (computed once, not every iteration).
    h_rms: f64,
    stiffness: Convolver,
    green: Convolver,
    gap: Vec<f64>,
    /// p_el = K u, zero mean.
    elastic: Vec<f64>,
    /// F = p_el − t(g), the energy's gradient.
    force: Vec<f64>,
    /// F − mean over the free nodes, zero on the nodes held at the wall.
    reduced: Vec<f64>,
    /// p̄ = −mean of F over the free nodes.
    mean_pressure: f64,
    pairs: VecDeque<Pair>,
    applications: f64,
    history: Vec<HistoryRow>,
    clock: Instant,
}

/// Solve an adhesive problem (the caller has validated it: periodic, displacement control).
pub(crate) fn solve(problem: &Problem, opts: &Options, clock: Instant) -> Result<Solution> {
    let mut state = Relaxation::new(problem, opts, clock);
    let (residual, iterations, stalled) = state.iterate();
    Ok(state.finish(residual, iterations, stalled))
}

impl<'a> Relaxation<'a> {
    fn new(problem: &'a Problem<'a>, opts: &'a Options<'a>, clock: Instant) -> Self {
        let (grid, solid, h) = (problem.grid, problem.solid, problem.heights);
        let law = problem.interface.adhesion().expect("an adhesive interface");
        let d = match problem.control {
            super::Control::Approach(d) => d,
            super::Control::Pressure(_) => unreachable!("adhesion is solved in approach control"),
        };
        let rigid = super::max_of(h) - d;
        let mean_gap = rigid - ordered_sum(h) / h.len() as f64;
        let n = h.len();
        let mut state = Relaxation {
            problem,
            opts,
            law,
            mean_gap,
            rigid,
            h_rms: super::rms_by_rows(h, grid.nx, None),
            stiffness: elastic::stiffness(grid, solid),
            green: elastic::green(grid, solid),
            gap: vec![0.0; n],
            elastic: vec![0.0; n],
            force: vec![0.0; n],
            reduced: vec![0.0; n],
            mean_pressure: 0.0,
            pairs: VecDeque::new(),
            applications: 0.0,
            history: Vec::new(),
            clock,
        };
        state.start();
        state
    }

    /// The first gap: that of the given start pressure (the previous step of a path) at this
    /// approach, or of the flat sheet, projected onto the feasible set.
    fn start(&mut self) {
        let h = self.problem.heights;
        let mut g = vec![0.0; h.len()];
        let given =
            self.opts.start.filter(|p| p.len() == h.len() && p.iter().all(|v| v.is_finite()));
        if let Some(p) = given {
            self.green.apply(p, &mut g);
            self.applications += 1.0;
        }
        let c = self.rigid;
        g.par_iter_mut().zip(h.par_iter()).for_each(|(g, h)| *g += c - h);
        self.project(&mut g);
        self.elastic = self.elastic_pressure(&g);
        self.gap = g;
        self.reduce();
    }

    /// The projection onto {g ≥ 0, mean g = m} of a field whose mean is m (a step of zero
    /// mean): g ← max(g + τ, 0), τ ≤ 0 found by Newton's method on the convex, increasing
    /// mean(max(g + τ, 0)), which from τ = 0 steps down monotonically.
    fn project(&self, g: &mut [f64]) {
        let n = g.len() as f64;
        let target = self.mean_gap;
        let mut tau = 0.0;
        for _ in 0..SHIFT_ROUNDS {
            let parts: Vec<[f64; 2]> = g
                .par_chunks(4096)
                .map(|c| {
                    c.iter().fold([0.0, 0.0], |[s, k], v| {
                        let x = v + tau;
                        if x > 0.0 {
                            [s + x, k + 1.0]
                        } else {
                            [s, k]
                        }
                    })
                })
                .collect();
            let [sum, count] = parts.iter().fold([0.0, 0.0], |a, p| [a[0] + p[0], a[1] + p[1]]);
            let excess = sum / n - target;
            // Clipping only raises the mean, so the shift only lowers it: an excess at or below
            // zero is the round-off of the mean, not a reason to lift the nodes on the wall.
            if !(excess > 0.0) {
                break;
            }
            let next = tau - excess * n / count.max(1.0);
            if next == tau || !next.is_finite() {
                break;
            }
            tau = next;
        }
        g.par_iter_mut().for_each(|v| *v = (*v + tau).max(0.0));
    }

    /// p_el = K(g + h) (K removes the constant c).
    fn elastic_pressure(&mut self, g: &[f64]) -> Vec<f64> {
        let x: Vec<f64> =
            g.par_iter().zip(self.problem.heights.par_iter()).map(|(g, h)| g + h).collect();
        let mut p = vec![0.0; g.len()];
        self.stiffness.apply(&x, &mut p);
        self.applications += 1.0;
        p
    }

    /// The gradient F = p_el − t(g), the mean pressure p̄ = −μ and the gradient reduced to the
    /// free nodes, F − μ there: the nodes with g > 0, and those on the wall that F − μ < 0
    /// pulls open. μ is the root of ψ(μ) = Σ_{g>0} (F − μ) + Σ_{g=0} min(F − μ, 0), which is
    /// concave and decreasing, so Newton's method from the mean over g > 0 (where ψ ≤ 0)
    /// steps down to it monotonically.
    fn reduce(&mut self) {
        let law = self.law;
        self.force = self
            .elastic
            .par_iter()
            .zip(self.gap.par_iter())
            .map(|(p, g)| p - law.traction(*g))
            .collect();
        let (force, gap) = (&self.force, &self.gap);
        // [ψ(μ), the free nodes at μ]
        let psi = |mu: f64| -> [f64; 2] {
            let parts: Vec<[f64; 2]> = force
                .par_chunks(4096)
                .zip(gap.par_chunks(4096))
                .map(|(f, g)| {
                    f.iter().zip(g).fold([0.0, 0.0], |[s, k], (f, g)| {
                        if *g > 0.0 || *f < mu {
                            [s + (f - mu), k + 1.0]
                        } else {
                            [s, k]
                        }
                    })
                })
                .collect();
            parts.iter().fold([0.0, 0.0], |a, p| [a[0] + p[0], a[1] + p[1]])
        };
        let open: Vec<f64> =
            force.iter().zip(gap).filter(|(_, g)| **g > 0.0).map(|(f, _)| *f).collect();
        let mut mu = ordered_sum(&open) / open.len().max(1) as f64;
        for _ in 0..SHIFT_ROUNDS {
            let [value, free] = psi(mu);
            if !(value < 0.0) || free == 0.0 {
                break;
            }
            let next = mu + value / free;
            if next == mu || !next.is_finite() {
                break;
            }
            mu = next;
        }
        self.mean_pressure = -mu;
        self.reduced = force
            .par_iter()
            .zip(gap.par_iter())
            .map(|(f, g)| if *g > 0.0 || *f < mu { f - mu } else { 0.0 })
            .collect();
    }

    /// The KKT residual of the current state: the node term of [`super::Interface::node_residual`]
    /// on p = p_el + p̄ and g, at the problem's scales.
    fn residual(&self) -> f64 {
        let p = self.pressure();
        let s = self.problem.scales_with_rms(ordered_sum(&p) / p.len() as f64, self.h_rms);
        super::natural_residual(&p, &self.gap, s, self.problem.interface)
    }

    /// The pressure p = p_el + p̄ at every node (attractive where negative).
    fn pressure(&self) -> Vec<f64> {
        let mean = self.mean_pressure;
        self.elastic.par_iter().map(|p| p + mean).collect()
    }

    /// Iterate to the tolerance; returns the residual, the iterations and why it stopped early.
    fn iterate(&mut self) -> (f64, usize, Option<String>) {
        let mut residual = self.residual();
        self.log(0, residual);
        let mut it = 0;
        while residual > self.opts.tol && it < self.opts.max_iter {
            it += 1;
            let d = self.direction();
            if !self.search(&d) {
                if self.pairs.is_empty() {
                    return (
                        residual,
                        it,
                        Some("the line search stalled (no descent left at round-off)".into()),
                    );
                }
                // A memory built across changes of the contact can point uphill: start afresh.
                self.pairs.clear();
            }
            residual = self.residual();
            self.log(it, residual);
        }
        (residual, it, None)
    }

    fn log(&mut self, it: usize, residual: f64) {
        let fraction = self.repulsive_nodes() as f64 / self.gap.len() as f64;
        self.opts.record(&mut self.history, it, self.clock, residual, fraction, self.applications);
    }

    /// The L-BFGS direction −H r on the free nodes, zero mean there; the preconditioned
    /// gradient −G r instead where the memory's direction is not downhill.
    fn direction(&mut self) -> Vec<f64> {
        let mut q = self.reduced.clone();
        let mut alphas = Vec::with_capacity(self.pairs.len());
        for pair in self.pairs.iter().rev() {
            let a = pair.inv_sy * dot(&pair.s, &q);
            axpy(-a, &pair.y, &mut q);
            alphas.push(a);
        }
        let mut z = vec![0.0; q.len()];
        self.green.apply(&q, &mut z);
        self.applications += 1.0;
        for (pair, a) in self.pairs.iter().zip(alphas.iter().rev()) {
            let b = pair.inv_sy * dot(&pair.y, &z);
            axpy(a - b, &pair.s, &mut z);
        }
        let d = self.on_free(&z);
        if dot(&d, &self.reduced) < 0.0 || self.pairs.is_empty() {
            return d;
        }
        self.pairs.clear();
        self.direction()
    }

    /// −z on the free nodes (where the reduced gradient is not held at zero) less its mean there.
    fn on_free(&self, z: &[f64]) -> Vec<f64> {
        let free = |i: usize| self.gap[i] > 0.0 || self.reduced[i] != 0.0;
        let n = (0..z.len()).into_par_iter().filter(|i| free(*i)).count().max(1) as f64;
        // Summed in a fixed order (rayon's sum splits by the work stealing), so a solve gives
        // the same bits on every run and thread count.
        let on: Vec<f64> =
            (0..z.len()).into_par_iter().map(|i| if free(i) { z[i] } else { 0.0 }).collect();
        let mean = ordered_sum(&on) / n;
        (0..z.len()).into_par_iter().map(|i| if free(i) { mean - z[i] } else { 0.0 }).collect()
    }

    /// The line search: along the straight path where the full step leaves every node off the
    /// wall or on it (g + d ≥ 0), else along the projected path.
    fn search(&mut self, d: &[f64]) -> bool {
        let straight = self.gap.par_iter().zip(d.par_iter()).all(|(g, d)| g + d >= 0.0);
        if straight {
            self.search_straight(d)
        } else {
            self.search_projected(d)
        }
    }

    /// Backtrack along g + α d, α ≤ 1, from α = 1 until the energy falls by the Armijo share
    /// of α F·d. The path is feasible (g + α d ≥ 0 between g and g + d, and d has zero mean),
    /// so K u is linear in α: one application of K to d serves every trial. Each backtrack
    /// goes to the minimiser of the quadratic through the slope and the last change, kept
    /// within [α/10, α/2]. False where no trial of the allowed ones passes.
    fn search_straight(&mut self, d: &[f64]) -> bool {
        let mut kd = vec![0.0; d.len()];
        self.stiffness.apply(d, &mut kd);
        self.applications += 1.0;
        let slope = dot(&self.force, d) + self.mean_pressure * ordered_sum(d);
        if !(slope < 0.0) {
            return false;
        }
        let mut alpha = 1.0;
        for _ in 0..BACKTRACKS {
            let s: Vec<f64> = d.par_iter().map(|d| alpha * d).collect();
            let elastic: Vec<f64> =
                self.elastic.par_iter().zip(kd.par_iter()).map(|(p, k)| p + alpha * k).collect();
            let (change, roundoff) = self.energy_change(&s, &elastic);
            if change <= ARMIJO * alpha * slope + roundoff {
                let trial =
                    self.gap.par_iter().zip(s.par_iter()).map(|(g, s)| (g + s).max(0.0)).collect();
                self.accept(trial, s, elastic);
                return true;
            }
            // change = α slope + c α² on the quadratic; a failed Armijo test makes c > 0.
            let curvature = (change - alpha * slope) / (alpha * alpha);
            let minimiser = -slope / (2.0 * curvature);
            alpha = if minimiser.is_finite() {
                minimiser.clamp(0.1 * alpha, 0.5 * alpha)
            } else {
                0.5 * alpha
            };
        }
        false
    }

    /// Backtrack along the projected path g(α) = P(g + α d) from α = 1 until the energy falls
    /// by the Armijo share of F·(g(α) − g); keep the step and its pair. False where no step
    /// of the allowed halvings does.
    fn search_projected(&mut self, d: &[f64]) -> bool {
        let mut alpha = 1.0;
        for _ in 0..BACKTRACKS {
            let mut trial: Vec<f64> =
                self.gap.par_iter().zip(d.par_iter()).map(|(g, d)| g + alpha * d).collect();
            self.project(&mut trial);
            let s: Vec<f64> =
                trial.par_iter().zip(self.gap.par_iter()).map(|(a, b)| a - b).collect();
            // F + p̄ rather than F: the mean pressure times the round-off of Σ s (zero in exact
            // arithmetic) outweighs F·s near convergence.
            let slope = dot(&self.force, &s) + self.mean_pressure * ordered_sum(&s);
            // A long step the projection bends uphill is shortened (a short one is downhill:
            // the nodes it clips are those the direction would move into the wall).
            if slope < 0.0 {
                let elastic = self.elastic_pressure(&trial);
                let (change, roundoff) = self.energy_change(&s, &elastic);
                if change <= ARMIJO * slope + roundoff {
                    self.accept(trial, s, elastic);
                    return true;
                }
            }
            alpha *= 0.5;
        }
        false
    }

    /// Π(trial) − Π(g), summed as node terms of the change: ½ s·(K u' + K u) + φ(g') − φ(g),
    /// which keeps the round-off at that of the change, not of the energy, plus p̄ s (the
    /// Lagrangian's change, equal on the constraint Σ s = 0, without its round-off); and a bound of that
    /// round-off (the transforms' and the sum's), below which a change is no evidence against
    /// the step.
    fn energy_change(&self, s: &[f64], elastic: &[f64]) -> (f64, f64) {
        let (law, mean) = (self.law, self.mean_pressure);
        let terms: Vec<[f64; 2]> = (0..s.len())
            .into_par_iter()
            .map(|i| {
                let strain = 0.5 * s[i] * (elastic[i] + self.elastic[i]);
                let bond = law.energy_change(self.gap[i], s[i]);
                [strain + bond + mean * s[i], strain.abs() + bond.abs()]
            })
            .collect();
        let change = ordered_sum(&terms.iter().map(|t| t[0]).collect::<Vec<_>>());
        let size = ordered_sum(&terms.iter().map(|t| t[1]).collect::<Vec<_>>());
        (change, ROUNDOFF * size)
    }

    /// Move to the accepted step and remember its pair where the energy is convex along it.
    fn accept(&mut self, trial: Vec<f64>, s: Vec<f64>, elastic: Vec<f64>) {
        let old_force = std::mem::take(&mut self.force);
        self.gap = trial;
        self.elastic = elastic;
        self.reduce();
        let y: Vec<f64> =
            self.force.par_iter().zip(old_force.par_iter()).map(|(a, b)| a - b).collect();
        let sy = dot(&s, &y);
        if sy > 1e-12 * dot(&s, &s).sqrt() * dot(&y, &y).sqrt() && sy.is_finite() {
            if self.pairs.len() == MEMORY {
                self.pairs.pop_front();
            }
            self.pairs.push_back(Pair { s, y, inv_sy: 1.0 / sy });
        }
    }

    /// Nodes on the wall, g = 0 (exactly: the projection sets them).
    fn repulsive_nodes(&self) -> usize {
        self.gap.par_iter().filter(|g| **g == 0.0).count()
    }

    /// The solution: the pressure p = p_el + p̄ (the net traction), the repulsive contact as
    /// the contact, the attractive nodes and the gap.
    fn finish(self, residual: f64, iterations: usize, stalled: Option<String>) -> Solution {
        let (nx, tol) = (self.problem.grid.nx, self.opts.tol);
        let repulsive = self.repulsive_nodes();
        let law = self.law;
        let attractive = self.gap.par_iter().filter(|g| law.is_attractive(**g)).count();
        let pressure = self.pressure();
        let mut sol = finish(pressure, nx, residual, iterations, self.history, tol);
        sol.contact_nodes = repulsive;
        sol.area_fraction = repulsive as f64 / self.gap.len() as f64;
        sol.attractive_nodes = attractive;
        sol.operator_applications = self.applications;
        sol.gap = Some(self.gap);
        sol.fail_on(stalled);
        sol
    }
}

fn dot(a: &[f64], b: &[f64]) -> f64 {
    let terms: Vec<f64> = a.par_iter().zip(b.par_iter()).map(|(a, b)| a * b).collect();
    ordered_sum(&terms)
}

fn axpy(a: f64, x: &[f64], y: &mut [f64]) {
    y.par_iter_mut().zip(x.par_iter()).for_each(|(y, x)| *y += a * x);
}

/// The energy Π(g) = ½ Σ u·Ku + Σ φ(g) of a gap field (u = g + h − c) of an adhesive problem in
/// approach control, in the unit of the pressure times the length (summed over nodes, not per
/// area), and its gradient F = K u − t(g): what the solver descends, for a check by finite
/// differences. The gap need not satisfy the mean the approach fixes.
pub fn energy_and_gradient(problem: &Problem, gap: &[f64]) -> (f64, Vec<f64>) {
    let law = problem.interface.adhesion().expect("an adhesive interface");
    let h = problem.heights;
    let x: Vec<f64> = gap.iter().zip(h).map(|(g, h)| g + h).collect();
    let mut p = vec![0.0; x.len()];
    elastic::stiffness(problem.grid, problem.solid).apply(&x, &mut p);
    let elastic_energy = 0.5 * dot(&x, &p);
    let adhesive = ordered_sum_of(gap, |g| law.energy(g));
    let force = p.iter().zip(gap).map(|(p, g)| p - law.traction(*g)).collect();
    (elastic_energy + adhesive, force)
}
