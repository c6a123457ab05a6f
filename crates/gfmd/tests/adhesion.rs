//! Adhesion at the interface: the limit W → 0 (the hard wall), the law at every node checked
//! from the pressure alone, the solver's gradient against finite differences, a paraboloid's
//! pull-off against DMT and JKR, the hysteresis of a loading–unloading path, the same bits
//! on every thread count, and the line search's cost in applications.

use gfmd::contact::{
    energy_and_gradient, evaluate, solve, Adhesion, AdhesionLaw, Control, Interface, Options,
    Problem, Solution,
};
use gfmd::elastic::{Grid, Solid};
use std::f64::consts::PI;

/// A paraboloid of radius R, its apex at the centre of an n × n periodic cell of unit spacing.
fn paraboloid(n: usize, radius: f64) -> Vec<f64> {
    let c = (n / 2) as f64;
    (0..n * n)
        .map(|i| {
            let (x, y) = ((i % n) as f64 - c, (i / n) as f64 - c);
            -(x * x + y * y) / (2.0 * radius)
        })
        .collect()
}

fn problem(h: &[f64], d: f64, interface: Interface) -> Problem<'_> {
    let n = (h.len() as f64).sqrt() as usize;
    Problem {
        heights: h,
        grid: Grid::lattice(n, n),
        solid: Solid::half_space(1.0),
        control: Control::Approach(d),
        interface,
    }
}

fn adhesive(law: AdhesionLaw, work: f64, range: f64) -> Interface {
    Interface::Adhesive(Adhesion { law, work, range })
}

/// Solve each approach of `path` from the solution of the one before; the forces (Σ p over
/// the nodes, the net load in the unit E' · length²).
fn forces_along(h: &[f64], interface: Interface, path: &[f64], tol: f64) -> Vec<f64> {
    let mut start: Option<Vec<f64>> = None;
    path.iter()
        .map(|&d| {
            let opts = Options { tol, start: start.as_deref(), ..Default::default() };
            let sol = solve(&problem(h, d, interface), &opts).unwrap();
            assert!(sol.converged, "d = {d}: {:?} at {:e}", sol.failure, sol.residual);
            let force = sol.mean_pressure * h.len() as f64;
            start = Some(sol.pressure);
            force
        })
        .collect()
}

/// From d0 to d1 in steps of `step` (d1 included).
fn steps(d0: f64, d1: f64, step: f64) -> Vec<f64> {
    let k = ((d1 - d0) / step).abs().round() as usize;
    (0..=k).map(|i| d0 + (d1 - d0) * i as f64 / k as f64).collect()
}

/// As W → 0 the adhesive solution is the hard wall's: the same contact nodes and the same
/// load, to the tolerance (W = 1e-12 moves the load by about W/ρ · A0 / (p̄ A0) = 1e-9).
#[test]
fn vanishing_work_is_the_hard_wall() {
    let h = paraboloid(64, 50.0);
    let tol = 1e-10;
    let opts = Options { tol, ..Default::default() };
    let wall = solve(&problem(&h, 0.5, Interface::HardWall), &opts).unwrap();
    let weak = adhesive(AdhesionLaw::Exponential, 1e-12, 1.0);
    let glued = solve(&problem(&h, 0.5, weak), &opts).unwrap();
    assert!(wall.converged && glued.converged);
    assert!(wall.contact_nodes > 50, "{}", wall.contact_nodes);
    assert_eq!(glued.contact_nodes, wall.contact_nodes);
    let rel = (glued.mean_pressure / wall.mean_pressure - 1.0).abs();
    assert!(rel < 1e-7, "loads {} and {}: {rel:e}", glued.mean_pressure, wall.mean_pressure);
    let peak = wall.pressure.iter().cloned().fold(0.0, f64::max);
    let worst =
        glued.pressure.iter().zip(&wall.pressure).map(|(a, b)| (a - b).abs()).fold(0.0, f64::max);
    assert!(worst < 1e-7 * peak, "largest difference {worst:e} of {peak:e}");
}

/// The law at every node, from the pressure alone (u = G * p and c = max(h) − d give the
/// gap): no penetration beyond tol·ℓ; on the repulsive contact g = 0 to tol·ℓ and p ≥ t(0)
/// to tol·P; elsewhere p = t(g) to tol·P (P the residual's pressure scale, ≥ W/ρ).
fn check_law(problem: &Problem, sol: &Solution, tol: f64) -> [usize; 3] {
    let law = problem.interface.adhesion().unwrap();
    let eval = evaluate(problem, &sol.pressure);
    let gap = sol.gap.as_ref().unwrap();
    let mean = sol.pressure.iter().sum::<f64>() / sol.pressure.len() as f64;
    let s = problem.scales(mean);
    let (p_tol, l_tol) = (2.0 * tol * s.pressure, 2.0 * tol * s.length);
    let mut counts = [0; 3];
    for (i, (&p, &g)) in sol.pressure.iter().zip(&eval.gap).enumerate() {
        assert!(g >= -l_tol, "node {i} penetrates: g = {g:e}");
        if gap[i] == 0.0 {
            counts[0] += 1;
            assert!(g.abs() <= l_tol, "contact node {i} off the wall: g = {g:e}");
            assert!(p - law.traction(0.0) >= -p_tol, "contact node {i} pulls: p = {p:e}");
        } else if law.law == AdhesionLaw::Dugdale && (g - law.range).abs() <= l_tol {
            counts[2] += 1;
        } else {
            counts[1 + usize::from(!law.is_attractive(g))] += 1;
            let t = law.traction(g.max(0.0));
            assert!((p - t).abs() <= p_tol, "node {i} at g = {g:e}: p = {p:e}, t(g) = {t:e}");
        }
    }
    counts
}

/// Both laws at an approach with repulsive contact, an attractive zone and free nodes.
#[test]
fn every_node_meets_the_adhesive_law() {
    let h = paraboloid(64, 50.0);
    let tol = 1e-8;
    for interface in
        [adhesive(AdhesionLaw::Exponential, 0.02, 0.5), adhesive(AdhesionLaw::Dugdale, 0.02, 0.5)]
    {
        let pr = problem(&h, 0.3, interface);
        let sol = solve(&pr, &Options { tol, ..Default::default() }).unwrap();
        assert!(sol.converged, "{:?}", sol.failure);
        let [contact, attractive, rest] = check_law(&pr, &sol, tol);
        assert_eq!(contact, sol.contact_nodes);
        assert!(contact > 20 && attractive > 20 && rest > 100, "{contact} {attractive} {rest}");
    }
}

/// The gradient the solver descends is the energy's: central differences of Π at a few nodes
/// of a 16 × 16 cell, both laws, at relative 1e-6 (the differences' error is ε²Π''' and
/// round-off Π·1e-16/ε at ε = 1e-5).
#[test]
fn the_gradient_is_the_energys() {
    let n = 16;
    let h: Vec<f64> = (0..n * n).map(|i| ((i * 7 % 13) as f64 * 0.37).sin()).collect();
    let gap: Vec<f64> =
        (0..n * n).map(|i| 0.05 + ((i * 5 % 11) as f64 * 0.91).cos().abs() * 0.8).collect();
    for law in [AdhesionLaw::Exponential, AdhesionLaw::Dugdale] {
        let pr = problem(&h, 0.1, adhesive(law, 0.3, 0.6));
        let (_, grad) = energy_and_gradient(&pr, &gap);
        let eps = 1e-5;
        for i in [0, 17, 100, 201, 255] {
            if (gap[i] - 0.6).abs() < 2.0 * eps {
                continue;
            }
            let at = |delta: f64| {
                let mut g = gap.clone();
                g[i] += delta;
                energy_and_gradient(&pr, &g).0
            };
            let fd = (at(eps) - at(-eps)) / (2.0 * eps);
            assert!(
                (fd - grad[i]).abs() <= 1e-6 * grad[i].abs().max(1e-3),
                "{law:?} node {i}: {fd} vs {}",
                grad[i]
            );
        }
    }
}

/// DMT: at a small Tabor parameter μ = (R W²/(E'² ρ³))^(1/3) (E' = E/(1 − ν²), the modulus
/// the half-space's G(q) = 2/(E'|q|) uses, which is E* for a rigid sphere) the pull-off force,
/// the most negative force of an unloading path, is 2πWR. Here μ = 0.11 (R = 100, W = 0.01,
/// ρ = 2): the Derjaguin sum over the nodes of a paraboloid whose attractive zone is 14 nodes
/// across is within 1 % of the integral, and the elastic correction at this μ is a few per
/// cent (Maugis' curve), so the bound is 5 %. Measured: 6.146 against 6.283 (−2.2 %) with
/// unloading steps of 0.05.
#[test]
fn pull_off_at_a_small_tabor_parameter_is_dmt() {
    let (radius, work, range) = (100.0, 0.01, 2.0);
    let h = paraboloid(128, radius);
    let mut path = steps(-4.0, 0.5, 1.5);
    path.extend(steps(0.5, -1.5, 0.05));
    let forces = forces_along(&h, adhesive(AdhesionLaw::Exponential, work, range), &path, 1e-8);
    let pull_off = -forces.iter().cloned().fold(f64::INFINITY, f64::min);
    let dmt = 2.0 * PI * work * radius;
    eprintln!("DMT pull-off {pull_off} against {dmt}");
    assert!((pull_off / dmt - 1.0).abs() < 0.05, "pull-off {pull_off} against 2πWR = {dmt}");
}

/// JKR: at a large Tabor parameter the pull-off of the unloading path is 1.5πWR, and loading
/// and unloading over the same approaches differ (jump-in on loading, the neck held on
/// unloading). Here μ = 2.5 (R = 100, W = 0.05, ρ = 0.25), where the Maugis–Dugdale pull-off is
/// still a few per cent above JKR's, and the contact at pull-off is about 11 nodes in radius,
/// so that its edge moving by one node changes the force by a few per cent (the force along the
/// path is jagged at that level): the bound is 10 %. Measured: 24.60 against 23.56 (+4.4 %)
/// with unloading steps of 0.05.
#[test]
fn pull_off_at_a_large_tabor_parameter_is_jkr_with_hysteresis() {
    let (radius, work, range) = (100.0, 0.05, 0.25);
    let h = paraboloid(128, radius);
    let interface = adhesive(AdhesionLaw::Exponential, work, range);
    let down = steps(-1.0, 0.6, 0.2);
    let up = steps(0.6, -1.0, 0.1);
    let mut path = down.clone();
    path.extend(up.iter().skip(1));
    let forces = forces_along(&h, interface, &path, 1e-8);
    let pull_off = -forces.iter().cloned().fold(f64::INFINITY, f64::min);
    let jkr = 1.5 * PI * work * radius;
    eprintln!("JKR pull-off {pull_off} against {jkr}");
    assert!((pull_off / jkr - 1.0).abs() < 0.1, "pull-off {pull_off} against 1.5πWR = {jkr}");
    // The same approach on the two branches: at d = −0.8 loading has not jumped in yet, while
    // unloading still holds a neck (measured along steps of 0.05: −0.65 and −19.7).
    let at = |d: f64, from: usize| {
        let i = (from..path.len()).find(|i| (path[*i] - d).abs() < 1e-9).unwrap();
        forces[i]
    };
    let (loading, unloading) = (at(-0.8, 0), at(-0.8, down.len()));
    eprintln!("d = -0.8: loading {loading}, unloading {unloading}");
    assert!(unloading < loading - 0.3 * jkr, "d = -0.8: loading {loading}, unloading {unloading}");
}

/// Without adhesion a path has no hysteresis: loading and unloading give the same forces.
#[test]
fn without_work_the_path_is_reversible() {
    let h = paraboloid(64, 50.0);
    let path = [0.2, 0.6, 1.0, 0.6, 0.2];
    let f = forces_along(&h, adhesive(AdhesionLaw::Exponential, 0.0, 0.5), &path, 1e-10);
    for (a, b) in [(0, 4), (1, 3)] {
        assert!((f[a] / f[b] - 1.0).abs() < 1e-8, "{} and {}", f[a], f[b]);
    }
}

/// A solve gives the same bits on every thread count: its sums are made in a fixed order.
#[test]
fn the_solve_is_the_same_on_every_thread_count() {
    let h = paraboloid(64, 40.0);
    let interface = adhesive(AdhesionLaw::Exponential, 0.02, 0.5);
    let solve_on = |threads: usize| {
        let pool = rayon::ThreadPoolBuilder::new().num_threads(threads).build().unwrap();
        pool.install(|| {
            let sol = solve(&problem(&h, 0.5, interface), &Options::default()).unwrap();
            assert!(sol.converged, "{threads} threads: {:?}", sol.failure);
            sol.pressure.iter().map(|p| p.to_bits()).collect::<Vec<_>>()
        })
    };
    let one = solve_on(1);
    assert!(one == solve_on(2) && one == solve_on(3), "the pressure depends on the thread count");
}

/// The line search's cost: on the random surface of bench/adhesion_peer.py at 256² (H = 0.8,
/// q_s = 16, rms slope 0.1, E' = 8/3, exp law W = 0.05, ρ = 1) the contact settles after a few
/// iterations, and from then on each full step leaves every gap non-negative, so an iteration
/// costs G once and K once however many backtracks it takes (measured: 44 applications in 21
/// iterations, the first being the start's; with K applied at every trial the same solve takes
/// 52, 2.4 an iteration).
#[test]
fn an_iteration_on_a_settled_contact_costs_two_applications() {
    use gfmd::surface::{generate, Normalisation, SurfaceSpec};
    let n = 256;
    let spec = SurfaceSpec {
        nx: n,
        ny: n,
        hurst: 0.8,
        ql: 1.0,
        qs: 16.0,
        normalisation: Normalisation::RmsSlope(0.1),
        seed: 1,
    };
    let h = generate(&spec).unwrap().into_raw_vec_and_offset().0;
    let mut p = problem(&h, 0.0703, adhesive(AdhesionLaw::Exponential, 0.05, 1.0));
    p.solid = Solid::half_space(8.0 / 3.0);
    let sol = solve(&p, &Options { tol: 1e-8, ..Default::default() }).unwrap();
    assert!(sol.converged, "{:?} at {:e}", sol.failure, sol.residual);
    let per_iteration = (sol.operator_applications - 1.0) / sol.iterations as f64;
    assert!(per_iteration < 2.25, "{per_iteration} applications an iteration");
}

/// Solve each load of `loads` from the solution of the one before (its pressure and
/// approach), as gfmd-relax --pressure P1,P2,… --adhesion does.
fn loads_along(h: &[f64], interface: Interface, loads: &[f64], tol: f64) -> Vec<Solution> {
    let n = (h.len() as f64).sqrt() as usize;
    let mut out: Vec<Solution> = Vec::new();
    for &p in loads {
        let last = out.last();
        let opts = Options {
            tol,
            start: last.map(|s| s.pressure.as_slice()),
            start_approach: last.and_then(|s| s.approach),
            ..Default::default()
        };
        let pr = Problem {
            heights: h,
            grid: Grid::lattice(n, n),
            solid: Solid::half_space(1.0),
            control: Control::Pressure(p),
            interface,
        };
        let sol = solve(&pr, &opts).unwrap();
        assert!(sol.converged, "p = {p}: {:?} at {:e}", sol.failure, sol.residual);
        out.push(sol);
    }
    out
}

/// The largest |a − b| over the nodes.
fn largest_difference(a: &[f64], b: &[f64]) -> f64 {
    a.iter().zip(b).map(|(a, b)| (a - b).abs()).fold(0.0, f64::max)
}

/// Under a load the solution is the approach-controlled one at the approach it finds: a
/// loading then unloading path of loads (a compression, then a tension on the neck) against
/// the path of the approaches found, both at tol 1e-9. The load is met to the tolerance on the
/// residual's pressure scale (W/ρ = 0.04 here), and the two pressures agree to 1e-7 W/ρ
/// (measured: 4.4e-10 and 3.3e-10 W/ρ); the residual recomputed from the pressure alone is
/// within 2 tol.
#[test]
fn a_load_is_the_approach_solution_at_the_approach_it_finds() {
    let h = paraboloid(64, 50.0);
    let interface = adhesive(AdhesionLaw::Exponential, 0.02, 0.5);
    let (tol, peak) = (1e-9, 0.02 / 0.5);
    let loads = [2e-3, -5e-4];
    let under_load = loads_along(&h, interface, &loads, tol);
    let mut start: Option<Vec<f64>> = None;
    for (sol, p) in under_load.iter().zip(loads) {
        let d = sol.approach.unwrap();
        assert!((sol.mean_pressure - p).abs() <= tol * peak, "{} for {p}", sol.mean_pressure);
        // The residual recomputed from the pressure alone, the load term on the same scale (2 tol:
        // the gap from u = G * p, not the solver's own, as check_law allows).
        let loaded = Problem { control: Control::Pressure(p), ..problem(&h, 0.0, interface) };
        let recomputed = evaluate(&loaded, &sol.pressure).residual;
        assert!(recomputed <= 2.0 * tol, "load {p}: residual from the pressure {recomputed:e}");
        let opts = Options { tol, start: start.as_deref(), ..Default::default() };
        let at = solve(&problem(&h, d, interface), &opts).unwrap();
        assert!(at.converged, "d = {d}: {:?}", at.failure);
        let worst = largest_difference(&sol.pressure, &at.pressure);
        eprintln!("load {p}: approach {d}, pressures within {worst:e}");
        assert!(worst <= 1e-7 * peak, "load {p}, approach {d}: pressures {worst:e} apart");
        assert_eq!(sol.contact_nodes, at.contact_nodes);
        start = Some(at.pressure);
    }
    assert!(under_load[1].contact_nodes > 0, "the tension is held by a neck");
}

/// A path of loads on a sphere retraces the force–approach points of a path of approaches on
/// its stable branch (where the force falls as the sheet is pulled out): the loads of an
/// unloading path of approaches give back its approaches to 1e-7: the load's slack, tol W/ρ,
/// over the slope dp̄/dδ ≈ 4e-3 is 1e-8 (measured: within 2e-10).
#[test]
fn a_path_of_loads_retraces_the_stable_branch_of_a_path_of_approaches() {
    let h = paraboloid(64, 50.0);
    let interface = adhesive(AdhesionLaw::Exponential, 0.02, 0.5);
    let tol = 1e-9;
    let approaches = [0.8, 0.4, 0.15];
    let forces = forces_along(&h, interface, &approaches, tol);
    assert!(forces.windows(2).all(|w| w[1] < w[0]), "not one stable branch: {forces:?}");
    let loads: Vec<f64> = forces.iter().map(|f| f / h.len() as f64).collect();
    let under_load = loads_along(&h, interface, &loads, tol);
    for ((sol, d), p) in under_load.iter().zip(approaches).zip(&loads) {
        let found = sol.approach.unwrap();
        eprintln!("load {p}: approach {found} against {d}");
        assert!((found - d).abs() <= 1e-7, "load {p}: approach {found} against {d}");
    }
    assert!(loads[2] < 0.0, "the path reaches tension: {loads:?}");
}

/// Without work of adhesion a load is the hard wall's: the same contact and pressure as the
/// default solver's hard wall at the same load, to the tolerance (tol 1e-9: pressures within
/// 1e-8 of the largest; measured 1.3e-9).
#[test]
fn without_work_a_load_is_the_hard_walls() {
    let h = paraboloid(64, 50.0);
    let tol = 1e-9;
    let p = 2e-3;
    let glued = &loads_along(&h, adhesive(AdhesionLaw::Dugdale, 0.0, 0.5), &[p], tol)[0];
    let pr = Problem { control: Control::Pressure(p), ..problem(&h, 0.0, Interface::HardWall) };
    let wall = solve(&pr, &Options { tol, ..Default::default() }).unwrap();
    assert!(wall.converged);
    assert!((glued.mean_pressure / p - 1.0).abs() <= tol, "load {}", glued.mean_pressure);
    assert_eq!(glued.contact_nodes, wall.contact_nodes);
    let peak = wall.pressure.iter().cloned().fold(0.0, f64::max);
    let worst = largest_difference(&glued.pressure, &wall.pressure);
    eprintln!("W = 0 under a load: pressures within {worst:e} of {peak:e}");
    assert!(worst <= 1e-8 * peak, "pressures {worst:e} apart, the largest {peak:e}");
}

/// A tension beyond the pull-off of the branch has no stable state: the solve ends not
/// converged, and says so.
#[test]
fn a_tension_beyond_pull_off_is_not_held() {
    let h = paraboloid(64, 50.0);
    let interface = adhesive(AdhesionLaw::Exponential, 0.02, 0.5);
    let held = &loads_along(&h, interface, &[1e-3], 1e-8)[0];
    // The JKR pull-off, 1.5πWR, per node of the cell is 1.15e-3; DMT's 2πWR 1.53e-3.
    let pr = Problem { control: Control::Pressure(-5e-3), ..problem(&h, 0.0, interface) };
    let opts = Options {
        start: Some(&held.pressure),
        start_approach: held.approach,
        ..Default::default()
    };
    let sol = solve(&pr, &opts).unwrap();
    assert!(!sol.converged);
    assert!(
        sol.failure.as_deref().unwrap_or("").contains("beyond the pull-off"),
        "{:?}",
        sol.failure
    );
}
