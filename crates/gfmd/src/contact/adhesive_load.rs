//! Adhesive contact under a load: the approach δ whose adhesive solution (displacement control,
//! `contact/adhesion.rs`) carries the mean pressure P, found by a root-find on the force
//! F(δ) = p̄(δ) along the branch the start lies on.
//!
//! Each solve of the root-find starts from the solutions of neighbouring approaches (the one
//! before, or the bracket's ends interpolated), so the search follows one branch, as a path of
//! approaches does. Under a load a state is stable where dF/dδ > 0, so the search walks the
//! approach from the start toward the load with secant steps that must move the force toward
//! it, until the load is bracketed, then closes the bracket by the Illinois variant of regula
//! falsi. Pulling out (a tension beyond the start's force), a step whose force does not fall
//! has passed the branch's fold, the pull-off: the step is halved from the last state, and once
//! the fold is located to within √tol ρ with the load still beyond it, there is no stable
//! state and the solve fails. Pressing in past a fold (a force that falls as the sheet
//! is pressed on), located the same way, the walk goes on from the state beyond it to the next
//! branch that holds the load, as the sheet under a dead load jumps in.

use super::{adhesion, Control, HistoryRow, Options, Problem, Solution};
use crate::error::Result;
use rayon::prelude::*;
use std::time::Instant;

/// Solves of one load before the search gives up.
const SOLVES: usize = 80;

/// The first trial step of the approach, in ranges ρ of the law.
const FIRST_STEP: f64 = 0.5;

/// How much farther than the secant's prediction a walking step goes, so that the load is
/// bracketed rather than approached from one side.
const OVERSHOOT: f64 = 1.25;

/// The most a walking step grows over the one before.
const GROWTH: f64 = 4.0;

/// One solved approach: δ, the force F(δ) (the mean pressure) and its solution (boxed: the
/// search moves points around).
struct Point {
    approach: f64,
    force: f64,
    solution: Box<Solution>,
}

/// How a search ends: at the load, or short of it with the reason.
enum End {
    Held(Point),
    Lost(Point, String),
}

/// Where the walk from the start ends: at the load, with the load bracketed by two states of
/// the branch (the lower force first), or short of it.
enum Walk {
    Ended(End),
    Bracket(Point, Point),
}

/// The state of one load's search.
struct Search<'a> {
    problem: &'a Problem<'a>,
    opts: &'a Options<'a>,
    clock: Instant,
    /// P, the mean pressure asked for.
    target: f64,
    /// The residual's pressure scale at P (at least W/ρ): |F − P| ≤ tol times it is the load.
    scale: f64,
    /// The range ρ of the law, the unit of the walk's first step.
    range: f64,
    /// max(h) − mean(h): on a periodic grid every approach is below it.
    full_contact: f64,
    solves: usize,
    iterations: usize,
    applications: f64,
    history: Vec<HistoryRow>,
}

/// Solve an adhesive problem under a load (the caller has validated it: periodic, bccg).
pub(crate) fn solve(problem: &Problem, opts: &Options, clock: Instant) -> Result<Solution> {
    let mut search = Search::new(problem, opts, clock);
    let start = opts.start_approach.filter(|d| d.is_finite()).unwrap_or(0.0);
    let start = search.limited(search.full_contact - FIRST_STEP * search.range, start);
    let first = search.at(start, opts.start)?;
    let end = match search.walk(first)? {
        Walk::Ended(end) => end,
        Walk::Bracket(low, high) => search.close(low, high)?,
    };
    Ok(search.finish(end))
}

impl<'a> Search<'a> {
    fn new(problem: &'a Problem<'a>, opts: &'a Options<'a>, clock: Instant) -> Self {
        let law = problem.interface.adhesion().expect("an adhesive interface");
        let target = problem.target_pressure().expect("load control");
        Search {
            problem,
            opts,
            clock,
            target,
            scale: problem.scales(target).pressure,
            range: law.range,
            full_contact: problem.full_contact_approach(),
            solves: 0,
            iterations: 0,
            applications: 0.0,
            history: Vec::new(),
        }
    }

    /// The adhesive solution at approach `d`, started from the pressure `from`.
    fn at(&mut self, d: f64, from: Option<&[f64]>) -> Result<Point> {
        let problem = Problem { control: Control::Approach(d), ..*self.problem };
        let opts = Options { start: from, start_approach: None, ..*self.opts };
        let solution = adhesion::solve(&problem, &opts, self.clock)?;
        self.solves += 1;
        // The rows count on from the solves before, as the solution's totals do.
        let (done, applied) = (self.iterations, self.applications);
        self.history.extend(solution.history.iter().map(|r| HistoryRow {
            iteration: r.iteration + done,
            applications: r.applications + applied,
            ..*r
        }));
        self.iterations += solution.iterations;
        self.applications += solution.operator_applications;
        Ok(Point { approach: d, force: solution.mean_pressure, solution: Box::new(solution) })
    }

    /// `d`, or where it is at or past full contact (no periodic solution), halfway from `from`
    /// to full contact.
    fn limited(&self, from: f64, d: f64) -> f64 {
        if d < self.full_contact {
            d
        } else {
            from + 0.5 * (self.full_contact - from)
        }
    }

    /// Whether a point carries the load, to the tolerance on the residual's pressure scale.
    fn holds(&self, p: &Point) -> bool {
        (p.force - self.target).abs() <= self.opts.tol * self.scale
    }

    /// A point that ends the search (as `Err`): one that carries the load, one whose solve did
    /// not converge, or the last the budget of solves allows; else the point itself.
    fn verdict(&self, p: Point) -> std::result::Result<Point, End> {
        if !p.solution.converged {
            let why = p.solution.failure.clone().unwrap_or_else(|| {
                format!(
                    "did not reach --tol {:e} within --max-iter {}",
                    self.opts.tol, self.opts.max_iter
                )
            });
            let why = format!("the solve at approach {} {why}", p.approach);
            return Err(End::Lost(p, why));
        }
        if self.holds(&p) {
            return Err(End::Held(p));
        }
        if self.solves >= SOLVES {
            let why = format!(
                "the load {} was not reached in {SOLVES} solves (the last at approach {}, mean pressure {:e})",
                self.target, p.approach, p.force
            );
            return Err(End::Lost(p, why));
        }
        Ok(p)
    }

    /// Walk the approach from `a` toward the load: secant steps while the force moves toward
    /// it, halved where pulling out passes the fold, until the load is held or bracketed.
    fn walk(&mut self, a: Point) -> Result<Walk> {
        let mut a = match self.verdict(a) {
            Ok(a) => a,
            Err(end) => return Ok(Walk::Ended(end)),
        };
        let toward = if self.target > a.force { 1.0 } else { -1.0 };
        let mut step = toward * FIRST_STEP * self.range;
        // How far ahead of `a` the fold lies at most, once a step has passed it.
        let mut fold = f64::INFINITY;
        // The resolution of the fold: a load within F''·tol ρ²/2 of the least force is taken
        // for one beyond it.
        let finest = self.opts.tol.sqrt() * self.range;
        loop {
            let d = self.limited(a.approach, a.approach + step);
            let b = self.at(d, Some(&a.solution.pressure))?;
            let b = match self.verdict(b) {
                Ok(b) => b,
                Err(end) => return Ok(Walk::Ended(end)),
            };
            if (b.force - self.target) * toward > 0.0 {
                return Ok(if toward > 0.0 { Walk::Bracket(a, b) } else { Walk::Bracket(b, a) });
            }
            if (b.force - a.force) * toward > 0.0 {
                let slope = (b.force - a.force) / (b.approach - a.approach);
                let ahead = OVERSHOOT * ((self.target - b.force) / slope).abs();
                fold -= (b.approach - a.approach).abs();
                step = toward * ahead.min(GROWTH * step.abs()).min(0.5 * fold);
                a = b;
            } else {
                // The force moved away from the load: the step passed a fold of this branch,
                // located by halving the step from `a` before the branch is given up.
                fold = fold.min(step.abs());
                if fold > finest {
                    step *= 0.5;
                } else if toward < 0.0 {
                    // Pulling out: the fold is the pull-off, and the load is beyond it.
                    let why = self.beyond_pull_off(&a);
                    return Ok(Walk::Ended(End::Lost(a, why)));
                } else {
                    // Pressing in: past the fold the sheet jumps in at this load; the walk goes
                    // on from the state beyond it.
                    (a, fold, step) = (b, f64::INFINITY, toward * FIRST_STEP * self.range);
                }
            }
        }
    }

    /// The message of a load beyond the pull-off: the most tensile load the branch was seen to
    /// hold, at the last state before its fold.
    fn beyond_pull_off(&self, a: &Point) -> String {
        format!(
            "the load {} is beyond the pull-off: the branch followed holds no more tension than \
             mean pressure {:e} (at approach {}), and past it there is no stable state under a load",
            self.target, a.force, a.approach
        )
    }

    /// Close the bracket `low` (force below the load) – `high` (above) by the Illinois variant
    /// of regula falsi, each solve started from the ends' pressures interpolated to its
    /// approach.
    fn close(&mut self, mut low: Point, mut high: Point) -> Result<End> {
        let mut weights = [1.0, 1.0];
        let mut last_kept = None;
        loop {
            let fl = weights[0] * (low.force - self.target);
            let fh = weights[1] * (high.force - self.target);
            let d = low.approach - fl * (high.approach - low.approach) / (fh - fl);
            let from = between(&low, &high, d);
            let c = self.at(d, Some(&from))?;
            let c = match self.verdict(c) {
                Ok(c) => c,
                Err(end) => return Ok(end),
            };
            // Illinois: an end kept twice in a row has its force halved in the next chord.
            let replaced = usize::from(c.force > self.target);
            let kept = 1 - replaced;
            weights[replaced] = 1.0;
            if last_kept == Some(kept) {
                weights[kept] *= 0.5;
            }
            last_kept = Some(kept);
            if replaced == 0 {
                low = c;
            } else {
                high = c;
            }
        }
    }

    /// The solution of the search's last point: its residual the larger of the solve's and
    /// the load error |F − P| on the residual's pressure scale, its counts those of every solve.
    fn finish(self, end: End) -> Solution {
        let (point, failure) = match end {
            End::Held(p) => (p, None),
            End::Lost(p, why) => (p, Some(why)),
        };
        let mut sol = *point.solution;
        let load_error = (sol.mean_pressure - self.target).abs() / self.scale;
        sol.residual = sol.residual.max(load_error);
        sol.converged = failure.is_none() && sol.residual <= self.opts.tol;
        sol.failure = failure.or(sol.failure);
        sol.iterations = self.iterations;
        sol.operator_applications = self.applications;
        sol.history = self.history;
        sol.approach = Some(point.approach);
        sol
    }
}

/// The pressure at approach `d` interpolated linearly between the solutions of `a` and `b`: a
/// start that follows the branch between them, where the end's own pressure would leave the
/// whole change of the approach to the first iterations.
fn between(a: &Point, b: &Point, d: f64) -> Vec<f64> {
    let w = (d - a.approach) / (b.approach - a.approach);
    let (pa, pb) = (&a.solution.pressure, &b.solution.pressure);
    pa.par_iter().zip(pb.par_iter()).map(|(x, y)| x + w * (y - x)).collect()
}
