//! Plastic hardness at the interface: the contact conditions of the box 0 ≤ p ≤ H, the limits
//! H → ∞ (the hard wall) and p̄ = H (every node plastic), the bearing-area limit of a soft
//! hardness, and the multi-resolution start.

use gfmd::contact::{
    evaluate, plastic_nodes, solve, Control, Interface, Options, Problem, Solution, Solver,
};
use gfmd::elastic::{Grid, Solid, LATTICE_MODULUS as E};
use gfmd::surface::{generate, Normalisation, SurfaceSpec};

/// A self-affine surface (H = 0.8, q_s = n/8, rms slope 0.031) as in the CLI's examples.
fn surface(n: usize, seed: u64) -> Vec<f64> {
    let spec = SurfaceSpec {
        nx: n,
        ny: n,
        hurst: 0.8,
        ql: 1.0,
        qs: n as f64 / 8.0,
        normalisation: Normalisation::RmsSlope(0.031),
        seed,
    };
    generate(&spec).unwrap().into_raw_vec_and_offset().0
}

fn problem(h: &[f64], grid: Grid, control: Control, interface: Interface) -> Problem<'_> {
    Problem { heights: h, grid, solid: Solid::half_space(E), control, interface }
}

fn solved(problem: &Problem, solver: Solver, tol: f64) -> Solution {
    let sol = solve(problem, &Options { solver, tol, ..Default::default() }).unwrap();
    assert!(sol.converged, "{}: {:?} at {:e}", solver.name(), sol.failure, sol.residual);
    sol
}

fn rms(h: &[f64]) -> f64 {
    let mean = h.iter().sum::<f64>() / h.len() as f64;
    (h.iter().map(|v| (v - mean).powi(2)).sum::<f64>() / h.len() as f64).sqrt()
}

/// The law at every node, to the tolerance: with P the mean pressure and ℓ the rms height, a
/// node between the bounds (by more than tol·P) is on the wall, |g| ≤ tol·ℓ; a plastic node is
/// exactly at H and presses into the surface, g ≤ tol·ℓ; a node without pressure is not
/// inside it, g ≥ −tol·ℓ. Returns the counts of elastic, plastic and free nodes.
fn check_conditions(problem: &Problem, sol: &Solution, tol: f64) -> [usize; 3] {
    let hardness = problem.interface.cap();
    let eval = evaluate(problem, &sol.pressure);
    assert!(eval.residual <= tol, "residual {:e}", eval.residual);
    let (pm, l) = (sol.mean_pressure, rms(problem.heights));
    let slack = 1.0 + 1e-6;
    let mut counts = [0; 3];
    for (i, (&p, &g)) in sol.pressure.iter().zip(&eval.gap).enumerate() {
        assert!((0.0..=hardness).contains(&p), "node {i}: p = {p} outside [0, {hardness}]");
        if p >= hardness {
            counts[1] += 1;
            assert!(g <= tol * l * slack, "plastic node {i} lifts off: g = {g:e}");
        } else if p > 0.0 {
            counts[0] += 1;
            if p > tol * pm && hardness - p > tol * pm {
                assert!(g.abs() <= tol * l * slack, "elastic node {i} off the wall: g = {g:e}");
            }
        } else {
            counts[2] += 1;
            assert!(g >= -tol * l * slack, "free node {i} penetrates: g = {g:e}");
        }
    }
    counts
}

/// Elastic, plastic and free nodes all occur, and each meets its condition, in load and
/// approach control, on periodic and free boundaries.
#[test]
fn every_node_meets_the_plastic_law() {
    let n = 128;
    let h = surface(n, 1);
    let tol = 1e-8;
    let cases = [
        (true, Control::Pressure(0.002), 0.004, Solver::Bccg),
        (true, Control::Pressure(0.002), 0.02, Solver::Bccg),
        (false, Control::Pressure(0.002), 0.01, Solver::Bccg),
        (true, Control::Approach(0.6 * rms(&h)), 0.01, Solver::Bccg),
        (false, Control::Approach(0.6 * rms(&h)), 0.01, Solver::Bccg),
    ];
    for (periodic, control, hardness, solver) in cases {
        let grid = Grid::lattice(n, n).with_periodic(periodic);
        let pr = problem(&h, grid, control, Interface::Plastic { hardness });
        let sol = solved(&pr, solver, tol);
        let [elastic, plastic, free] = check_conditions(&pr, &sol, tol);
        let what = format!("{} periodic {periodic} {control:?} H {hardness}", solver.name());
        assert!(elastic > 0 && plastic > 0 && free > 0, "{what}: {elastic} {plastic} {free}");
        assert_eq!(plastic, plastic_nodes(pr.interface, &sol.pressure), "{what}");
        if let Control::Pressure(pm) = control {
            assert!((sol.mean_pressure / pm - 1.0).abs() <= tol, "{what}");
        }
    }
}

/// A hardness a million times the mean pressure caps no node: the pressures are the hard
/// wall's to the tolerance (the same contact nodes, pressures to 1e-7 of the largest).
#[test]
fn a_large_hardness_is_the_hard_wall() {
    let n = 128;
    let h = surface(n, 2);
    let grid = Grid::lattice(n, n);
    let (pm, tol) = (0.002, 1e-9);
    let control = Control::Pressure(pm);
    let solver = Solver::Bccg;
    let wall = solved(&problem(&h, grid, control, Interface::HardWall), solver, tol);
    let hard = Interface::Plastic { hardness: 1e6 * pm };
    let plastic = solved(&problem(&h, grid, control, hard), solver, tol);
    let peak = wall.pressure.iter().cloned().fold(0.0, f64::max);
    let worst =
        wall.pressure.iter().zip(&plastic.pressure).map(|(a, b)| (a - b).abs()).fold(0.0, f64::max);
    assert!(worst <= 1e-7 * peak, "{}: {worst:e} of {peak:e}", solver.name());
    assert_eq!(wall.contact_nodes, plastic.contact_nodes, "{}", solver.name());
    assert_eq!(plastic_nodes(hard, &plastic.pressure), 0);
}

/// p̄ = H leaves every node plastic; p̄ just below H almost every node, and p̄/H = 0.99
/// converges with 0 ≤ p ≤ H at every node.
#[test]
fn the_full_plastic_limit() {
    let n = 128;
    let h = surface(n, 3);
    let grid = Grid::lattice(n, n);
    let hardness = 0.002;
    let interface = Interface::Plastic { hardness };
    let solver = Solver::Bccg;
    let full = solved(&problem(&h, grid, Control::Pressure(hardness), interface), solver, 1e-8);
    assert_eq!(plastic_nodes(interface, &full.pressure), n * n, "{}", solver.name());
    for (share, least) in [(0.999, 0.99), (0.99, 0.95)] {
        let pr = problem(&h, grid, Control::Pressure(share * hardness), interface);
        let sol = solved(&pr, solver, 1e-8);
        let fraction = plastic_nodes(interface, &sol.pressure) as f64 / (n * n) as f64;
        assert!(fraction >= least && fraction < 1.0, "{} at {share}: {fraction}", solver.name());
        check_conditions(&pr, &sol, 1e-8);
    }
}

/// A hardness far below E' times the slope (here 1e-7 of E'ḡ) leaves the sheet nearly flat
/// (|u| ≤ H L/E' in order of magnitude, far below the heights' spacing): the plastic nodes are
/// those of the bearing area, the highest p̄/H of the nodes. Every node more than twice the
/// largest |u| above the bearing level is plastic, every node that far below it is free.
#[test]
fn a_soft_hardness_gives_the_bearing_area() {
    let n = 64;
    let h = surface(n, 4);
    let grid = Grid::lattice(n, n);
    let hardness = 1e-7 * E * 0.031;
    let pm = 0.3 * hardness;
    let pr = problem(&h, grid, Control::Pressure(pm), Interface::Plastic { hardness });
    let sol = solved(&pr, Solver::Bccg, 1e-10);
    let eval = evaluate(&pr, &sol.pressure);
    let u: Vec<f64> = eval.sheet.iter().map(|z| z - eval.rigid_position).collect();
    let umax = u.iter().map(|v| v.abs()).fold(0.0, f64::max);
    let mut sorted = h.clone();
    sorted.sort_by(|a, b| b.total_cmp(a));
    let level = sorted[(0.3 * (n * n) as f64) as usize];
    let spread = sorted[0] - sorted[n * n - 1];
    assert!(umax < 1e-3 * spread, "the sheet is not flat: {umax:e} against {spread:e}");
    for (i, (&hi, &p)) in h.iter().zip(&sol.pressure).enumerate() {
        if hi > level + 2.0 * umax {
            assert_eq!(p, hardness, "node {i} above the bearing level");
        } else if hi < level - 2.0 * umax {
            assert_eq!(p, 0.0, "node {i} below the bearing level");
        }
    }
}

/// From its multi-resolution start (256² starts from 128²), bccg reaches the solution: every
/// node meets the law at p̄/H = 0.5, 0.9 and 0.99. The problem is convex, so the conditions
/// to the tolerance are the solution to the tolerance.
#[test]
fn the_coarse_start_respects_the_cap() {
    let n = 256;
    let h = surface(n, 5);
    let grid = Grid::lattice(n, n);
    let pm = 0.002;
    for share in [0.5, 0.9, 0.99] {
        let interface = Interface::Plastic { hardness: pm / share };
        let pr = problem(&h, grid, Control::Pressure(pm), interface);
        let sol = solved(&pr, Solver::Bccg, 1e-8);
        assert!(sol.cascade_applications > 0.0, "no coarse start at {share}");
        let [elastic, plastic, free] = check_conditions(&pr, &sol, 1e-8);
        assert!(elastic > 0 && plastic > 0 && free > 0, "{share}: {elastic} {plastic} {free}");
    }
}

/// The interface refuses what it cannot be: H ≤ 0, H not finite, H below the load asked for
/// (p̄ = H is accepted: every node plastic), and gfmd and fire do not serve it.
#[test]
fn bad_hardness_is_refused() {
    let h = surface(32, 6);
    let grid = Grid::lattice(32, 32);
    let at = |hardness: f64, pm: f64, solver: Solver| {
        let pr = problem(&h, grid, Control::Pressure(pm), Interface::Plastic { hardness });
        solve(&pr, &Options { solver, ..Default::default() })
    };
    for hardness in [0.0, -1.0, f64::NAN, f64::INFINITY] {
        let e = at(hardness, 0.001, Solver::Bccg).unwrap_err().to_string();
        assert!(e.contains("hardness must be positive and finite"), "{e}");
    }
    let e = at(0.001, 0.002, Solver::Bccg).unwrap_err().to_string();
    assert!(e.contains("below the mean pressure"), "{e}");
    for solver in [Solver::Bccg, Solver::Cg] {
        assert!(at(0.002, 0.002, solver).unwrap().converged, "{}", solver.name());
    }
    for solver in [Solver::Gfmd, Solver::Fire] {
        let e = at(0.01, 0.002, solver).unwrap_err().to_string();
        assert!(e.contains("is solved by --solver bccg or cg, not"), "{e}");
    }
}

/// The largest |a − b| over the nodes.
fn largest_difference(a: &[f64], b: &[f64]) -> f64 {
    a.iter().zip(b).map(|(a, b)| (a - b).abs()).fold(0.0, f64::max)
}

/// cg and bccg solve the same plastic problem alike, at p̄/H = 0.5 and 0.99, periodic and free,
/// in load control and in approach control (at the approach the load solve reached, which
/// then gives its load back): every node meets the law in both, the plastic nodes are the
/// same, and the pressures agree to 1e-6 H (both stop on the residual 1e-9; measured: at most
/// 3.4e-7 H, in approach control, where the load is not held).
#[test]
fn cg_agrees_with_bccg_under_a_hardness() {
    let n = 128;
    let h = surface(n, 7);
    let (pm, tol) = (0.002, 1e-9);
    let top = h.iter().cloned().fold(f64::NEG_INFINITY, f64::max);
    for periodic in [true, false] {
        let grid = Grid::lattice(n, n).with_periodic(periodic);
        for share in [0.5, 0.99] {
            let interface = Interface::Plastic { hardness: pm / share };
            let load = problem(&h, grid, Control::Pressure(pm), interface);
            let reference = solved(&load, Solver::Bccg, tol);
            let approach = top - evaluate(&load, &reference.pressure).rigid_position;
            let shifted = problem(&h, grid, Control::Approach(approach), interface);
            for pr in [load, shifted] {
                let what = format!("periodic {periodic}, p̄/H {share}, {:?}", pr.control);
                let (b, c) = (solved(&pr, Solver::Bccg, tol), solved(&pr, Solver::Cg, tol));
                let [_, plastic, _] = check_conditions(&pr, &c, tol);
                check_conditions(&pr, &b, tol);
                assert!(plastic > 0, "{what}: no plastic node");
                assert_eq!(plastic, plastic_nodes(interface, &b.pressure), "{what}");
                let worst = largest_difference(&b.pressure, &c.pressure);
                assert!(worst <= 1e-6 * interface.cap(), "{what}: pressures differ by {worst:e}");
                assert!((c.mean_pressure / pm - 1.0).abs() <= 1e-6, "{what}: {}", c.mean_pressure);
            }
        }
    }
}

/// cg with a hardness a million times the mean pressure is cg on the hard wall to the
/// tolerance (the same contact nodes, pressures to 1e-7 of the largest), and p̄ = H leaves
/// every node plastic.
#[test]
fn cg_with_a_large_hardness_is_the_hard_wall() {
    let n = 128;
    let h = surface(n, 2);
    let (pm, tol) = (0.002, 1e-9);
    for periodic in [true, false] {
        let grid = Grid::lattice(n, n).with_periodic(periodic);
        let control = Control::Pressure(pm);
        let wall = solved(&problem(&h, grid, control, Interface::HardWall), Solver::Cg, tol);
        let hard = Interface::Plastic { hardness: 1e6 * pm };
        let plastic = solved(&problem(&h, grid, control, hard), Solver::Cg, tol);
        let peak = wall.pressure.iter().cloned().fold(0.0, f64::max);
        let worst = largest_difference(&wall.pressure, &plastic.pressure);
        assert!(worst <= 1e-7 * peak, "periodic {periodic}: {worst:e} of {peak:e}");
        assert_eq!(wall.contact_nodes, plastic.contact_nodes, "periodic {periodic}");
        assert_eq!(plastic_nodes(hard, &plastic.pressure), 0);
        let full = Interface::Plastic { hardness: pm };
        let all = solved(&problem(&h, grid, control, full), Solver::Cg, tol);
        assert_eq!(plastic_nodes(full, &all.pressure), n * n, "periodic {periodic}");
    }
}
