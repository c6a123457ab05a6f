//! The contact solvers against analytic solutions, invariants and each other.

use gfmd::contact::{evaluate, solve, Control, Interface, Options, Problem, Solution, Solver};
use gfmd::elastic::{
    block_compliance, block_green, green, self_compliance, Grid, PointResponse, Solid,
};
use gfmd::surface::{generate, Normalisation, SurfaceSpec};
use std::f64::consts::PI;

const E: f64 = gfmd::elastic::LATTICE_MODULUS;

fn grid(nx: usize, ny: usize) -> Grid {
    Grid::lattice(nx, ny)
}

fn run(
    heights: &[f64],
    g: Grid,
    modulus: f64,
    control: Control,
    solver: Solver,
    tol: f64,
) -> Solution {
    let problem = Problem {
        heights,
        grid: g,
        solid: Solid::half_space(modulus),
        control,
        interface: Interface::HardWall,
    };
    let sol = solve(&problem, &Options { solver, tol, ..Default::default() }).unwrap();
    assert!(sol.converged, "{} did not converge: {:e}", solver.name(), sol.residual);
    sol
}

/// A paraboloid of radius R with its apex at (cx, cy), between grid nodes.
fn paraboloid(n: usize, radius: f64, cx: f64, cy: f64) -> Vec<f64> {
    let mut h = vec![0.0; n * n];
    for y in 0..n {
        for x in 0..n {
            let (dx, dy) = (x as f64 - cx, y as f64 - cy);
            h[y * n + x] = -(dx * dx + dy * dy) / (2.0 * radius);
        }
    }
    h
}

/// Relative errors of the contact area and of the peak pressure against Hertz, for a contact
/// radius of `a` nodes in a box of 12.8 contact radii.
fn hertz_errors(a: f64, solver: Solver) -> (f64, f64) {
    let n = (12.8 * a).round() as usize;
    let radius = 10.0 * a;
    // Hertz: a³ = 3 F R / (4 E'), p0 = 3 F / (2 π a²).
    let force = 4.0 * E * a.powi(3) / (3.0 * radius);
    let p0 = 3.0 * force / (2.0 * PI * a * a);
    let h = paraboloid(n, radius, n as f64 / 2.0 + 0.37, n as f64 / 2.0 - 0.29);
    let sol = run(&h, grid(n, n), E, Control::Pressure(force / (n * n) as f64), solver, 1e-10);
    let area = sol.contact_nodes as f64;
    let peak = sol.pressure.iter().cloned().fold(0.0, f64::max);
    ((area / (PI * a * a) - 1.0).abs(), (peak / p0 - 1.0).abs())
}

#[test]
fn hertz_contact_converges_with_resolution() {
    for solver in [Solver::Cg, Solver::Bccg] {
        let (area16, peak16) = hertz_errors(16.0, solver);
        let (area32, peak32) = hertz_errors(32.0, solver);
        let (area8, peak8) = hertz_errors(8.0, solver);
        let name = solver.name();
        assert!(
            area16 < 0.02 && peak16 < 0.01,
            "{name}, 16 nodes per radius: area {area16}, peak {peak16}"
        );
        assert!(
            area32 < 0.02 && peak32 < 0.01,
            "{name}, 32 nodes per radius: area {area32}, peak {peak32}"
        );
        // The error shrinks as resolution grows.
        assert!(
            area32 < area8 && peak32 < peak8,
            "{name}, 8: {area8} {peak8}; 32: {area32} {peak32}"
        );
    }
}

#[test]
fn sinusoid_in_full_contact_has_the_analytic_pressure() {
    // h = h0 cos(2π x/λ): full contact beyond p* = π E' h0 / λ, then p = p̄ + p* cos(2π x/λ).
    let (nx, ny) = (64, 8);
    let (h0, lambda) = (0.1, 32.0);
    let h: Vec<f64> =
        (0..nx * ny).map(|i| h0 * (2.0 * PI * (i % nx) as f64 / lambda).cos()).collect();
    let p_star = PI * E * h0 / lambda;
    for solver in Solver::ALL {
        let sol = run(&h, grid(nx, ny), E, Control::Pressure(2.0 * p_star), solver, 1e-11);
        assert_eq!(sol.contact_nodes, nx * ny);
        for (i, p) in sol.pressure.iter().enumerate() {
            let want = 2.0 * p_star + p_star * (2.0 * PI * (i % nx) as f64 / lambda).cos();
            assert!((p - want).abs() < 1e-8 * p_star, "{}: node {i}: {p} vs {want}", solver.name());
        }
    }
}

fn rough(n: usize, seed: u64) -> Vec<f64> {
    let spec = SurfaceSpec {
        nx: n,
        ny: n,
        hurst: 0.5,
        ql: 1.0,
        qs: 16.0,
        normalisation: Normalisation::RmsSlope(0.031),
        seed,
    };
    generate(&spec).unwrap().into_raw_vec_and_offset().0
}

#[test]
fn force_balance_is_exact_for_every_solver() {
    let n = 64;
    let h = rough(n, 3);
    for solver in Solver::ALL {
        let sol = run(&h, grid(n, n), E, Control::Pressure(0.003), solver, 1e-8);
        let total: f64 = sol.pressure.iter().sum();
        assert!(
            (total / (0.003 * (n * n) as f64) - 1.0).abs() < 1e-12,
            "{}: {total}",
            solver.name()
        );
        assert!(sol.pressure.iter().all(|p| *p >= 0.0));
    }
}

#[test]
fn three_solvers_agree_on_a_self_affine_surface() {
    let n = 128;
    let h = rough(n, 5);
    let tol = 1e-10;
    let sols: Vec<Solution> = Solver::ALL
        .iter()
        .map(|s| run(&h, grid(n, n), E, Control::Pressure(0.002), *s, tol))
        .collect();
    let reference = &sols[2].pressure;
    let norm: f64 = reference.iter().map(|p| p * p).sum::<f64>().sqrt();
    for sol in &sols {
        let diff: f64 =
            sol.pressure.iter().zip(reference).map(|(a, b)| (a - b) * (a - b)).sum::<f64>().sqrt();
        // Two solutions within residual 1e-10 each: pressure differences of the same order,
        // amplified by the conditioning of the contact edge (measured: ~1e-9).
        assert!(diff / norm < 1e-7, "L2 difference {}", diff / norm);
        assert_eq!(sol.contact_nodes, sols[2].contact_nodes);
    }
}

#[test]
fn invariant_under_scaling() {
    let n = 64;
    let h = rough(n, 9);
    for solver in [Solver::Cg, Solver::Bccg] {
        let base = run(&h, grid(n, n), E, Control::Pressure(0.002), solver, 1e-10);
        // E' and p̄ scaled together by 1e6: the same field, scaled.
        let stiff = run(&h, grid(n, n), E * 1e6, Control::Pressure(0.002 * 1e6), solver, 1e-10);
        // All lengths (heights and spacing) scaled by 1e-3: the same pressure.
        let hs: Vec<f64> = h.iter().map(|v| v * 1e-3).collect();
        let small = run(
            &hs,
            Grid { nx: n, ny: n, dx: 1e-3, dy: 1e-3, periodic: true },
            E,
            Control::Pressure(0.002),
            solver,
            1e-10,
        );
        assert_eq!(stiff.contact_nodes, base.contact_nodes);
        assert_eq!(small.contact_nodes, base.contact_nodes);
        for i in 0..n * n {
            assert!(
                (stiff.pressure[i] / 1e6 - base.pressure[i]).abs() < 1e-8 * 0.002,
                "{}",
                solver.name()
            );
            assert!(
                (small.pressure[i] - base.pressure[i]).abs() < 1e-8 * 0.002,
                "{}",
                solver.name()
            );
        }
    }
}

#[test]
fn reported_residual_is_recomputable_from_the_pressure() {
    let n = 64;
    let h = rough(n, 2);
    for solver in Solver::ALL {
        let sol = run(&h, grid(n, n), E, Control::Pressure(0.002), solver, 1e-9);
        let problem = Problem {
            heights: &h,
            grid: grid(n, n),
            solid: Solid::half_space(E),
            control: Control::Pressure(0.002),
            interface: Interface::HardWall,
        };
        let eval = evaluate(&problem, &sol.pressure);
        assert!(
            (eval.residual - sol.residual).abs() <= 1e-12 + 1e-6 * sol.residual,
            "{}",
            solver.name()
        );
        assert!(eval.gap.iter().all(|g| *g >= -1e-15));
    }
}

#[test]
fn displacement_control_matches_load_control() {
    let n = 64;
    let h = rough(n, 4);
    let load = run(&h, grid(n, n), E, Control::Pressure(0.002), Solver::Cg, 1e-11);
    let problem = Problem {
        heights: &h,
        grid: grid(n, n),
        solid: Solid::half_space(E),
        control: Control::Pressure(0.002),
        interface: Interface::HardWall,
    };
    let eval = evaluate(&problem, &load.pressure);
    let top = h.iter().cloned().fold(f64::NEG_INFINITY, f64::max);
    let approach = top - eval.rigid_position;
    for solver in [Solver::Cg, Solver::Bccg] {
        let disp = run(&h, grid(n, n), E, Control::Approach(approach), solver, 1e-11);
        assert!(
            (disp.mean_pressure / 0.002 - 1.0).abs() < 1e-6,
            "{}: mean pressure {}",
            solver.name(),
            disp.mean_pressure
        );
        assert_eq!(disp.contact_nodes, load.contact_nodes, "{}", solver.name());
    }
}

#[test]
fn free_boundary_hertz() {
    // A paraboloid in the middle of an open (non-periodic) 96² patch, contact radius 12.
    let n = 96;
    let a: f64 = 12.0;
    let radius = 120.0;
    let force = 4.0 * E * a.powi(3) / (3.0 * radius);
    let p0 = 3.0 * force / (2.0 * PI * a * a);
    let h = paraboloid(n, radius, 48.3, 47.6);
    let problem = Problem {
        heights: &h,
        grid: grid(n, n).with_periodic(false),
        solid: Solid::half_space(E),
        control: Control::Pressure(force / (n * n) as f64),
        interface: Interface::HardWall,
    };
    for solver in [Solver::Cg, Solver::Bccg] {
        let sol = solve(&problem, &Options { solver, tol: 1e-10, ..Default::default() }).unwrap();
        assert!(sol.converged, "{}", solver.name());
        let area = sol.contact_nodes as f64 / (PI * a * a);
        let peak = sol.pressure.iter().cloned().fold(0.0, f64::max) / p0;
        // No periodic images: Hertz up to discretisation (12 nodes per radius).
        assert!(
            (area - 1.0).abs() < 0.03 && (peak - 1.0).abs() < 0.015,
            "{}: area {area}, peak {peak}",
            solver.name()
        );
    }
}

#[test]
fn bad_input_is_refused() {
    let mut h = rough(32, 1);
    fn ok(h: &[f64], c: Control) -> Problem<'_> {
        Problem {
            heights: h,
            grid: grid(32, 32),
            solid: Solid::half_space(E),
            control: c,
            interface: Interface::HardWall,
        }
    }
    assert!(solve(&ok(&h, Control::Pressure(-1.0)), &Options::default()).is_err());
    assert!(solve(&ok(&h, Control::Pressure(0.0)), &Options::default()).is_err());
    h[5] = f64::NAN;
    assert!(solve(&ok(&h, Control::Pressure(0.01)), &Options::default()).is_err());
}

/// The real-space response to pressure on a few nodes, which cg adds instead of a transform
/// when few nodes jump, is G applied to those nodes' pressure (periodic and free, nodes near
/// the edges so that wrap-around and mirroring are exercised, a non-square grid).
#[test]
fn point_responses_are_the_green_function_applied_to_point_loads() {
    let points = [(0usize, 1.5), (23, -0.5), (16 * 24 + 3, 2.0), (9 * 24 + 11, 0.25)];
    for periodic in [true, false] {
        let g = Grid { nx: 24, ny: 17, dx: 0.7, dy: 1.3, periodic };
        let mut load = vec![0.0; g.len()];
        for &(j, d) in &points {
            load[j] += d;
        }
        let mut expected = vec![0.0; g.len()];
        green(g, Solid::half_space(2.0)).apply(&load, &mut expected);
        let mut u: Vec<f64> = (0..g.len()).map(|i| (i as f64).sin()).collect();
        let start = u.clone();
        PointResponse::new(g, Solid::half_space(2.0)).add(&mut u, &points);
        let scale = expected.iter().map(|v| v.abs()).fold(0.0, f64::max);
        for i in 0..g.len() {
            let got = u[i] - start[i];
            assert!(
                (got - expected[i]).abs() < 1e-12 * scale,
                "periodic {periodic}, node {i}: {got} vs {}",
                expected[i]
            );
        }
    }
}

/// The block compliances behind bccg's coarse correction against the Green's function applied
/// to loaded blocks: a block's own compliance (b = 1: the self-compliance), and the mean
/// compliance between any two blocks that `block_green` convolves (periodic, a non-square grid
/// of unequal spacings, blocks that wrap around).
#[test]
fn block_compliances_are_the_green_function_summed_over_blocks() {
    let b = 4;
    for periodic in [true, false] {
        let g = Grid { nx: 32, ny: 24, dx: 0.7, dy: 1.3, periodic };
        let block_at = |by: usize, bx: usize| {
            let mut load = vec![0.0; g.len()];
            for y in by * b..(by + 1) * b {
                for x in bx * b..(bx + 1) * b {
                    load[y * g.nx + x] = 1.0;
                }
            }
            load
        };
        let mut u = vec![0.0; g.len()];
        green(g, Solid::half_space(2.0)).apply(&block_at(2, 3), &mut u);
        let own: f64 = block_at(2, 3).iter().zip(&u).map(|(l, u)| l * u).sum();
        let got = block_compliance(g, Solid::half_space(2.0), b);
        assert!((got / own - 1.0).abs() < 1e-12, "periodic {periodic}: {got} vs {own}");
        let single = block_compliance(g, Solid::half_space(2.0), 1);
        assert!(
            (single / self_compliance(g, Solid::half_space(2.0)) - 1.0).abs() < 1e-12,
            "periodic {periodic}: {single}"
        );
    }
    let g = Grid { nx: 32, ny: 24, dx: 0.7, dy: 1.3, periodic: true };
    let (cx, cy) = (g.nx / b, g.ny / b);
    let mut coarse = block_green(g, Solid::half_space(2.0), b);
    let (jy, jx) = (5usize, 7usize);
    let mut impulse = vec![0.0; cx * cy];
    impulse[jy * cx + jx] = 1.0;
    let mut mean = vec![0.0; cx * cy];
    coarse.apply(&impulse, &mut mean);
    let mut load = vec![0.0; g.len()];
    for y in jy * b..(jy + 1) * b {
        for x in jx * b..(jx + 1) * b {
            load[y * g.nx + x] = 1.0;
        }
    }
    let mut u = vec![0.0; g.len()];
    green(g, Solid::half_space(2.0)).apply(&load, &mut u);
    let scale = mean.iter().map(|v| v.abs()).fold(0.0, f64::max);
    for iy in 0..cy {
        for ix in 0..cx {
            let sum: f64 = (iy * b..(iy + 1) * b)
                .flat_map(|y| (ix * b..(ix + 1) * b).map(move |x| (y, x)))
                .map(|(y, x)| u[y * g.nx + x])
                .sum();
            let expected = sum / (b * b * b * b) as f64;
            assert!(
                (mean[iy * cx + ix] - expected).abs() < 1e-12 * scale,
                "block ({iy}, {ix}): {} vs {expected}",
                mean[iy * cx + ix]
            );
        }
    }
}

/// Every solver adds its sums in a fixed order: the same pressure, bit for bit, on 1 and 2
/// threads; and so are the numbers reported from it (the mean pressure, the residual recomputed
/// from the pressure), on a grid large enough (512²) that the threads split the sums
/// differently.
#[test]
fn solvers_do_not_depend_on_the_thread_count() {
    for (n, solvers) in [(128, Solver::ALL.to_vec()), (512, vec![Solver::Bccg, Solver::Fire])] {
        let g = grid(n, n);
        let h = rough(n, 3);
        for solver in solvers {
            let problem = Problem {
                heights: &h,
                grid: g,
                solid: Solid::half_space(2.0),
                control: Control::Pressure(0.01),
                interface: Interface::HardWall,
            };
            let solve_on = |threads: usize| {
                let pool = rayon::ThreadPoolBuilder::new().num_threads(threads).build().unwrap();
                pool.install(|| {
                    let sol = run(&h, g, 2.0, Control::Pressure(0.01), solver, 1e-9);
                    let recomputed = evaluate(&problem, &sol.pressure).residual;
                    (sol, recomputed)
                })
            };
            let ((one, r1), (two, r2)) = (solve_on(1), solve_on(2));
            assert_eq!(one.iterations, two.iterations, "{}", solver.name());
            assert!(
                one.pressure == two.pressure,
                "{}: pressures differ between 1 and 2 threads",
                solver.name()
            );
            assert_eq!(
                one.mean_pressure.to_bits(),
                two.mean_pressure.to_bits(),
                "{}: mean pressure",
                solver.name()
            );
            assert_eq!(
                r1.to_bits(),
                r2.to_bits(),
                "{}: recomputed residual {r1:e} vs {r2:e}",
                solver.name()
            );
        }
    }
}

/// bccg's work hardly grows with the grid: on self-affine surfaces with q_a/q_s = 64 at about
/// 15 % contact it needs far fewer operator applications than cg, and no more than 1.6 times as
/// many at 256² as at 64² (measured: see the README's solver table).
#[test]
fn bccg_work_grows_slowly_with_the_grid() {
    let apps = |n: usize, solver: Solver| {
        let spec = SurfaceSpec {
            nx: n,
            ny: n,
            hurst: 0.3,
            ql: 1.0,
            qs: (n / 64).max(2) as f64,
            normalisation: Normalisation::RmsSlope(0.031),
            seed: 1,
        };
        let h = generate(&spec).unwrap().into_raw_vec_and_offset().0;
        let sol = run(&h, grid(n, n), E, Control::Pressure(0.006), solver, 1e-8);
        sol.operator_applications + sol.cascade_applications + sol.point_updates as f64
    };
    let (small, large) = (apps(64, Solver::Bccg), apps(256, Solver::Bccg));
    let cg = apps(256, Solver::Cg);
    assert!(large < cg, "bccg {large} applications, cg {cg}");
    assert!(large < 1.6 * small, "bccg: {small} applications at 64², {large} at 256²");
}

/// On surfaces rough down to two nodes (q_s = N/2, 7 % contact in islands of one or two nodes)
/// the coarse correction keeps bccg's work from growing with the grid as it does with the
/// stiffness alone (from 64² to 512² its applications grow by less than 1.85×), and the
/// solution is cg's.
#[test]
fn bccg_on_islands_of_single_nodes_grows_slowly() {
    let surface = |n: usize| {
        let spec = SurfaceSpec {
            nx: n,
            ny: n,
            hurst: 0.3,
            ql: 1.0,
            qs: (n / 2) as f64,
            normalisation: Normalisation::RmsSlope(0.031),
            seed: 1,
        };
        generate(&spec).unwrap().into_raw_vec_and_offset().0
    };
    let apps = |n: usize| {
        let sol = run(&surface(n), grid(n, n), E, Control::Pressure(0.002), Solver::Bccg, 1e-8);
        sol.operator_applications + sol.cascade_applications + sol.point_updates as f64
    };
    let (small, large) = (apps(64), apps(512));
    assert!(large < 1.85 * small, "{small} applications at 64², {large} at 512²");
    let h = surface(256);
    let (b, c) = (
        run(&h, grid(256, 256), E, Control::Pressure(0.002), Solver::Bccg, 1e-10),
        run(&h, grid(256, 256), E, Control::Pressure(0.002), Solver::Cg, 1e-10),
    );
    assert_eq!(b.contact_nodes, c.contact_nodes);
    let norm: f64 = c.pressure.iter().map(|p| p * p).sum::<f64>().sqrt();
    let diff: f64 =
        b.pressure.iter().zip(&c.pressure).map(|(a, b)| (a - b) * (a - b)).sum::<f64>().sqrt();
    assert!(diff / norm < 1e-7, "L2 difference {}", diff / norm);
}

/// The running count of applications in the history: it never falls, it rises every
/// iteration, and for bccg its last row is the solve's total (the coarse correction's
/// included: q_s = N/2 makes islands, where the correction is used), so that the history
/// gives each iteration's cost; cg's last row is within its total (a final recomputation may
/// follow).
#[test]
fn history_counts_the_applications_each_iteration_makes() {
    let n = 256;
    let spec = SurfaceSpec {
        nx: n,
        ny: n,
        hurst: 0.3,
        ql: 1.0,
        qs: (n / 2) as f64,
        normalisation: Normalisation::RmsSlope(0.031),
        seed: 1,
    };
    let h = generate(&spec).unwrap().into_raw_vec_and_offset().0;
    for solver in [Solver::Bccg, Solver::Cg] {
        let sol = run(&h, grid(n, n), E, Control::Pressure(0.002), solver, 1e-8);
        let apps: Vec<f64> = sol.history.iter().map(|r| r.applications).collect();
        assert!(apps.len() > 5 && apps[0] >= 1.0, "{solver:?}: {apps:?}");
        assert!(apps.windows(2).all(|w| w[1] > w[0]), "{solver:?}: {apps:?}");
        let last = apps[apps.len() - 1];
        match solver {
            Solver::Bccg => {
                // Fine-grid steps come in halves; the coarse grid's in 1/64.
                assert!(
                    apps.windows(2).any(|w| ((w[1] - w[0]) * 2.0).fract() != 0.0),
                    "the coarse correction was not used: {apps:?}"
                );
                assert_eq!(last, sol.operator_applications);
            }
            _ => assert!(
                last <= sol.operator_applications && last >= sol.operator_applications - 2.0,
                "{last} of {}",
                sol.operator_applications
            ),
        }
    }
}

/// A given start is taken where bccg has no coarse start (an odd grid): its own solution
/// converges at once; where the coarse start applies (256²) the given start is left alone.
#[test]
fn bccg_starts_from_a_given_pressure_only_without_a_coarse_start() {
    for (n, used) in [(63usize, true), (256, false)] {
        let spec = SurfaceSpec {
            nx: n,
            ny: n,
            hurst: 0.3,
            ql: 1.0,
            qs: 4.0,
            normalisation: Normalisation::RmsSlope(0.031),
            seed: 2,
        };
        let h = generate(&spec).unwrap().into_raw_vec_and_offset().0;
        let problem = Problem {
            heights: &h,
            grid: grid(n, n),
            solid: Solid::half_space(E),
            control: Control::Pressure(0.004),
            interface: Interface::HardWall,
        };
        let cold = solve(&problem, &Options { tol: 1e-9, ..Default::default() }).unwrap();
        // The solution at another load: rescaled to this one, it is a start close to the answer.
        let shifted: Vec<f64> = cold.pressure.iter().map(|p| 3.0 * p).collect();
        let warm =
            solve(&problem, &Options { tol: 1e-9, start: Some(&shifted), ..Default::default() })
                .unwrap();
        assert!(cold.converged && warm.converged);
        if used {
            assert!(
                warm.iterations <= 1,
                "{n}²: {} iterations from the solution itself",
                warm.iterations
            );
        } else {
            assert_eq!(warm.iterations, cold.iterations, "{n}²: the coarse start should win");
        }
        let worst = cold
            .pressure
            .iter()
            .zip(&warm.pressure)
            .map(|(a, b)| (a - b).abs())
            .fold(0.0, f64::max);
        assert!(worst < 1e-6 * 0.004, "{n}²: pressures differ by {worst:e}");
    }
}

/// A problem whose round-off floor is above the tolerance (a load 1e5 times past the onset of
/// full contact, tol 1e-15) ends quickly: converged, or stopped as stagnated, never run to
/// max_iter.
#[test]
fn bccg_stops_on_stagnation() {
    let n = 64;
    let h = rough(n, 6);
    let problem = Problem {
        heights: &h,
        grid: grid(n, n),
        solid: Solid::half_space(E),
        control: Control::Pressure(1e5 * E * 0.031),
        interface: Interface::HardWall,
    };
    let sol = solve(
        &problem,
        &Options { solver: Solver::Bccg, tol: 1e-15, max_iter: 100_000, ..Default::default() },
    )
    .unwrap();
    assert!(sol.iterations < 1000, "{} iterations", sol.iterations);
    assert!(
        sol.converged || sol.failure.as_deref().is_some_and(|f| f.contains("stagnated")),
        "{:?} {:e}",
        sol.failure,
        sol.residual
    );
}

/// p̄/(E' ḡ) by the definition, node by node with the wrapped neighbours' indices (the sum in
/// row order, each row from x = 0): what `Problem::dimensionless_load` computes.
fn dimensionless_load_by_definition(h: &[f64], g: Grid, modulus: f64, p: f64) -> f64 {
    let (nx, ny) = (g.nx, g.ny);
    let mut rows = Vec::new();
    for y in 0..ny {
        let mut row = 0.0;
        for x in 0..nx {
            let v = h[y * nx + x];
            let gx = (h[y * nx + (x + 1) % nx] - v) / g.dx;
            let gy = (h[((y + 1) % ny) * nx + x] - v) / g.dy;
            row += gx * gx + gy * gy;
        }
        rows.push(row);
    }
    let slope = (rows.iter().sum::<f64>() / h.len() as f64).sqrt();
    if slope > 0.0 {
        p / (modulus * slope)
    } else {
        0.0
    }
}

/// The dimensionless load the checks refuse beyond MAX_DIMENSIONLESS_LOAD is the definition's,
/// bit for bit, on grids of one row, one column, one node, no column and a rectangle with
/// dx ≠ dy.
#[test]
fn dimensionless_load_is_the_definition_bit_for_bit() {
    for (nx, ny) in [(13, 7), (1, 9), (9, 1), (1, 1), (64, 32), (0, 3)] {
        let h: Vec<f64> = (0..nx * ny).map(|i| ((i * 7919) % 113) as f64 * 0.37 - 11.0).collect();
        let g = Grid { dx: 0.7, dy: 1.3, ..Grid::lattice(nx, ny) };
        let problem = Problem {
            heights: &h,
            grid: g,
            solid: Solid::half_space(E),
            control: Control::Pressure(0.01),
            interface: Interface::HardWall,
        };
        let got = problem.dimensionless_load(0.01);
        let want = dimensionless_load_by_definition(&h, g, E, 0.01);
        assert_eq!(got.to_bits(), want.to_bits(), "{nx}x{ny}: {got:e} against {want:e}");
    }
}
