//! gfmd-bench: timings against named floors, for `make bench`.
//!
//! Floors: the time of one application of the Green's function (one real 2D FFT forward and
//! one inverse with the kernel product fused), measured on the same grid in the same process.
//! A cg iteration needs one of them, or two where the gap is recomputed; the ratios printed
//! say how close to the applications it made, and to a single one, an iteration keeps.

use clap::Parser;
use gfmd::contact::{
    solve, Adhesion, AdhesionLaw, Control, Interface, Options, Problem, Solver, MIN_TOL,
};
use gfmd::elastic::{self, Grid, Kernel, Solid};
use gfmd::surface::{generate, Normalisation, SurfaceSpec};
use std::time::Instant;

/// Timings of the contact solvers and the labeller on this machine, each against the floor of
/// the FFTs it needs: one Green's function application (forward and inverse real 2D FFT),
/// timed just before each solve.
#[derive(Parser)]
#[command(name = "gfmd-bench", version)]
struct Args {
    /// Grid size N of the solver benchmark (N² nodes).
    #[arg(long, default_value_t = 1024)]
    n: usize,
    /// Repetitions of each timing; the best is reported.
    #[arg(long, default_value_t = 3)]
    repeat: usize,
    /// Also time the gfmd and fire solvers (slow).
    #[arg(long)]
    all_solvers: bool,
    /// Instead of the solvers: the time to write a fresh block of this many MiB for the first
    /// time (the pages mapped on first touch) against writing it again, `repeat` rounds, each
    /// block new. The solvers' first passes over their work vectors pay the first.
    #[arg(long, value_name = "MIB")]
    fresh_memory: Option<usize>,
    /// Instead of the solvers: the parts of one application on an N² grid, each against the
    /// whole (row transforms forward and inverse, the column pass with the kernel, and that
    /// pass split in two as bccg does where it needs tᵀGt before it knows whether it wants G·t).
    #[arg(long, value_name = "N")]
    parts: Option<usize>,
    /// Grid size of the labelling benchmark (0 to skip).
    #[arg(long, default_value_t = 4096)]
    label_n: usize,
    /// Label this relaxed pressure field instead of a generated bearing-area map.
    #[arg(long)]
    label_map: Option<std::path::PathBuf>,
    /// The scaling table instead: bccg and cg on 256² … TABLE_MAX² (q_s = N/64) at p̄ = 0.002
    /// and 0.006 (about 5 % and 15 % contact), tol 1e-8.
    #[arg(long)]
    table: bool,
    /// Largest grid of --table (256², 512², … up to this).
    #[arg(long, default_value_t = 2048)]
    table_max: usize,
    /// The scaling table for bccg alone (cg's rows take most of its time).
    #[arg(long)]
    table_bccg_only: bool,
    /// Instead of the solvers: bccg on the N² benchmark surface at p̄ = 0.002 with the hard
    /// wall and with the hardness H = p̄/S for each share S of this list (e.g. 0.5,0.9,0.99),
    /// in alternation, `repeat` rounds: the fastest of each, its iterations and applications,
    /// and the ratio to the hard wall (`gfmd-bench --n 2048 --plastic 0.5,0.9,0.99`).
    #[arg(long, value_delimiter = ',', value_name = "SHARES")]
    plastic: Vec<f64>,
    /// Instead of the solvers: the adhesive approach solve of bench/adhesion_peer.py (its N²
    /// surface: H = 0.8, q_s = N/16, rms slope 0.1, seed 1; E' = 8/3; the exponential law with
    /// W = 0.05, ρ = 1; at --adhesion-approach) at each tolerance of this list, `repeat` rounds:
    /// the fastest solve of each, its iterations and applications
    /// (`gfmd-bench --n 1024 --adhesion 1e-4,1e-6,1e-8`).
    #[arg(long, value_delimiter = ',', value_name = "TOLS")]
    adhesion: Vec<f64>,
    /// The approach of --adhesion, in lattice units (0: the highest summit just touches).
    #[arg(long, default_value_t = 0.0, allow_negative_numbers = true)]
    adhesion_approach: f64,
    /// Instead of the solvers: the cost of each kernel (continuum, lattice, a layer of
    /// thickness N/8) as bccg's seconds per application on an N² grid (the benchmark surface,
    /// p̄ = 0.002; the lattice's table built before), and the lattice table's build on a
    /// --kernels-build² grid against a continuum solve there.
    #[arg(long, value_name = "N")]
    kernels: Option<usize>,
    /// The grid of --kernels' table build and the solve it is set against.
    #[arg(long, default_value_t = 4096)]
    kernels_build: usize,
}

/// The continuum half-space of the lattice units, E' = 8/3.
fn half_space() -> Solid {
    Solid::half_space(elastic::LATTICE_MODULUS)
}

/// bccg on the benchmark surface at N², p̄ = 0.002, with this solid: the fastest of `repeat`
/// solves.
fn timed_solve(
    n: usize,
    solid: Solid,
    repeat: usize,
) -> gfmd::Result<(gfmd::contact::Solution, f64)> {
    let h = generate(&benchmark_surface(n, 1))?;
    let heights = h.as_slice().unwrap_or(&[]);
    let (grid, control) = (Grid::lattice(n, n), Control::Pressure(0.002));
    let problem = Problem { heights, grid, solid, control, interface: Interface::HardWall };
    let mut best: Option<(gfmd::contact::Solution, f64)> = None;
    for _ in 0..repeat.max(1) {
        let t0 = Instant::now();
        let sol = solve(&problem, &Options { tol: 1e-8, ..Default::default() })?;
        let secs = t0.elapsed().as_secs_f64();
        if best.as_ref().is_none_or(|(_, b)| secs < *b) {
            best = Some((sol, secs));
        }
    }
    best.ok_or_else(|| gfmd::Error::Failed("no solve was timed".into()))
}

/// `--kernels N`: every kernel's seconds per application at N², and the lattice table's build
/// at `build_n`² against a continuum solve there.
fn kernel_costs(n: usize, build_n: usize, repeat: usize) -> gfmd::Result<()> {
    gfmd_cli::outln!("kernel,n,iterations,applications,seconds,ms_per_application");
    let kernels = [
        Kernel::Continuum,
        Kernel::Lattice { spacing: 1.0 },
        Kernel::Layer { thickness: n as f64 / 8.0, poisson: 0.25 },
    ];
    for kernel in kernels {
        if let Kernel::Lattice { .. } = kernel {
            elastic::lattice::table(n, n, 1.0, 1.0);
        }
        let solid = Solid { modulus: elastic::LATTICE_MODULUS, kernel };
        let (sol, secs) = timed_solve(n, solid, repeat)?;
        let applications = sol.operator_applications + sol.cascade_applications;
        gfmd_cli::outln!(
            "{},{n},{},{applications:.1},{secs:.3},{:.3}",
            kernel.name(),
            sol.iterations,
            secs / applications * 1e3
        );
    }
    let t0 = Instant::now();
    let table = elastic::lattice::Table::build(build_n, build_n, 1.0, 1.0);
    let build = t0.elapsed().as_secs_f64();
    drop(table);
    let (_, solve_secs) = timed_solve(build_n, half_space(), 1)?;
    gfmd_cli::outln!(
        "lattice_table_build n={build_n}: {build:.3} s, continuum bccg solve: {solve_secs:.3} s, build over solve: {:.3}",
        build / solve_secs
    );
    Ok(())
}

/// The benchmark surfaces: H = 0.3, q_l = 1, q_s = N/64 (at least 4), rms slope 0.031.
fn benchmark_surface(n: usize, seed: u64) -> SurfaceSpec {
    SurfaceSpec {
        nx: n,
        ny: n,
        hurst: 0.3,
        ql: 1.0,
        qs: (n as f64 / 64.0).max(4.0),
        normalisation: Normalisation::RmsSlope(0.031),
        seed,
    }
}

/// Time one Green's function application on an n² periodic grid (best of `repeat` means of 5).
fn application_seconds(n: usize, repeat: usize) -> f64 {
    let grid = Grid::lattice(n, n);
    let mut green = elastic::green(grid, half_space());
    let input: Vec<f64> = (0..n * n).map(|i| (i as f64 * 0.37).sin()).collect();
    let mut out = vec![0.0; n * n];
    green.apply(&input, &mut out);
    (0..repeat.max(1))
        .map(|_| mean_seconds(5, &mut || green.apply(&input, &mut out)))
        .fold(f64::INFINITY, f64::min)
}

/// Operator applications (each a forward and an inverse FFT; cg's point-response updates, a
/// streaming pass per jumping node, listed apart), iterations and seconds of `solvers` against
/// the grid, and the time of a solve over the time of the applications it made (coarse grids
/// included at their cost). bccg is solved `repeat` times (cg once: 7 minutes at 4096²), each
/// time beside a fresh timing of one application; the fastest solve and the median ratio are
/// printed, since this machine's speed drifts between rounds.
fn scaling_table(max: usize, repeat: usize, solvers: &[Solver]) -> gfmd::Result<()> {
    gfmd_cli::outln!("n,mean_pressure,area_fraction,solver,iterations,applications,coarse_applications,point_updates,seconds,ms_per_iteration,solve_over_its_ffts,iterations_over_their_ffts,from_third_over_its_ffts");
    let mut n = 256;
    while n <= max {
        let spec = benchmark_surface(n, 1);
        let h = generate(&spec)?;
        let heights = h.as_slice().unwrap_or(&[]);
        let grid = Grid::lattice(n, n);
        for load in [0.002, 0.006] {
            let problem = Problem {
                heights,
                grid,
                solid: half_space(),
                control: Control::Pressure(load),
                interface: Interface::HardWall,
            };
            for &solver in solvers {
                let rounds = if solver == Solver::Bccg { repeat } else { 1 };
                let (mut best, mut ratios, mut last) = (f64::INFINITY, vec![], None);
                let (mut loop_ratios, mut steady_ratios) = (vec![], vec![]);
                for _ in 0..rounds {
                    let t_app = application_seconds(n, 1);
                    let t0 = Instant::now();
                    let sol =
                        solve(&problem, &Options { solver, tol: 1e-8, ..Default::default() })?;
                    let secs = t0.elapsed().as_secs_f64();
                    ratios.push(
                        secs / ((sol.operator_applications + sol.cascade_applications) * t_app),
                    );
                    loop_ratios.push(iterations_over_their_ffts(&sol.history, 0, t_app));
                    steady_ratios.push(iterations_over_their_ffts(&sol.history, 2, t_app));
                    best = best.min(secs);
                    last = Some(sol);
                }
                let Some(sol) = last else { continue };
                let its = sol.iterations.max(1) as f64;
                gfmd_cli::outln!(
                    "{n},{load},{:.4},{},{},{},{:.1},{},{best:.3},{:.2},{:.2},{:.2},{:.2}",
                    sol.area_fraction,
                    solver.name(),
                    sol.iterations,
                    sol.operator_applications,
                    sol.cascade_applications,
                    sol.point_updates,
                    best / its * 1e3,
                    median(&mut ratios),
                    median(&mut loop_ratios),
                    median(&mut steady_ratios)
                );
            }
        }
        n *= 2;
    }
    Ok(())
}

/// The iterations' own time over the applications they made, each `t_app`, from the history
/// (`seconds` and the running `applications`), from row `from` to the last: from the first row
/// it leaves out the set-up (kernels, the cascade start, the first transform); from the third,
/// also the first writes of the work vectors, which on this machine cost 1.5–50 µs a 4 KiB page
/// (`gfmd-bench --fresh-memory`).
fn iterations_over_their_ffts(
    history: &[gfmd::contact::HistoryRow],
    from: usize,
    t_app: f64,
) -> f64 {
    match (history.get(from), history.last()) {
        (Some(a), Some(b)) if b.applications > a.applications => {
            (b.seconds - a.seconds) / ((b.applications - a.applications) * t_app)
        }
        _ => f64::NAN,
    }
}

/// One round of `--fresh-memory`.
#[derive(Default, serde::Serialize)]
struct FreshMemoryRound {
    round: usize,
    mib: usize,
    first_write_s: f64,
    second_write_s: f64,
    first_us_per_page: f64,
    second_us_per_page: f64,
}

/// First writes of fresh memory against second ones, per 4 KiB page, on one thread.
fn fresh_memory(mib: usize, repeat: usize) -> gfmd::Result<()> {
    let Some(bytes) = mib.checked_mul(1 << 20).filter(|_| mib > 0) else {
        return Err(gfmd::Error::input(
            "--fresh-memory needs at least 1 MiB, and a size that can be addressed",
        ));
    };
    gfmd::memory::require(bytes as f64, &format!("--fresh-memory {mib}"))?;
    let pages = (bytes / 4096) as f64;
    let mut rounds = Vec::with_capacity(repeat);
    for round in 1..=repeat {
        // calloc's pages are mapped on the first write, not here.
        let mut block = vec![0u8; bytes];
        let t0 = Instant::now();
        block.fill(1);
        let first = t0.elapsed().as_secs_f64();
        std::hint::black_box(&mut block);
        let t0 = Instant::now();
        block.fill(2);
        let second = t0.elapsed().as_secs_f64();
        std::hint::black_box(&block);
        rounds.push(FreshMemoryRound {
            round,
            mib,
            first_write_s: first,
            second_write_s: second,
            first_us_per_page: first / pages * 1e6,
            second_us_per_page: second / pages * 1e6,
        });
    }
    gfmd_cli::print_bytes(gfmd::field::csv_table(&rounds)?.as_bytes())?;
    Ok(())
}

/// One round of `--parts`: milliseconds of each part of an application.
#[derive(Default, serde::Serialize)]
struct ApplicationParts {
    round: usize,
    n: usize,
    application_ms: f64,
    forward_rows_ms: f64,
    columns_ms: f64,
    columns_split_ms: f64,
    inverse_rows_ms: f64,
    split_over_columns: f64,
}

/// The parts of one Green's function application, each the mean of 10, `repeat` rounds.
fn application_parts(n: usize, repeat: usize) -> gfmd::Result<()> {
    if n < 8 {
        return Err(gfmd::Error::input("--parts needs a grid of at least 8"));
    }
    let nodes = gfmd::memory::nodes(n, n)?;
    gfmd::memory::require(nodes as f64 * 56.0, &format!("--parts {n}"))?;
    let mut green = elastic::green(Grid::lattice(n, n), half_space());
    let input: Vec<f64> = (0..nodes).map(|i| (i as f64 * 0.37).sin()).collect();
    let (mut out, mut aux) = (vec![0.0; nodes], vec![0.0; nodes]);
    green.apply(&input, &mut out);
    let ms = |f: &mut dyn FnMut()| mean_seconds(10, f) * 1e3;
    let mut rounds = Vec::with_capacity(repeat);
    for round in 1..=repeat {
        let application_ms = ms(&mut || green.apply(&input, &mut out));
        let forward_rows_ms = ms(&mut || {
            green.forward_rows(&mut aux, |y, _, row| row.copy_from_slice(&input[y * n..][..n]));
        });
        let columns_ms = ms(&mut || {
            green.convolve_columns();
        });
        let columns_split_ms = ms(&mut || {
            green.forward_columns_energy();
            green.finish_columns();
        });
        let inverse_rows_ms = ms(&mut || green.inverse_into(&mut out));
        let split_over_columns = columns_split_ms / columns_ms;
        rounds.push(ApplicationParts {
            round,
            n,
            application_ms,
            forward_rows_ms,
            columns_ms,
            columns_split_ms,
            inverse_rows_ms,
            split_over_columns,
        });
    }
    gfmd_cli::print_bytes(gfmd::field::csv_table(&rounds)?.as_bytes())?;
    Ok(())
}

/// The mean time of `reps` calls of `f`, in seconds.
/// bccg with hardness against the hard wall at the same load (see `Args::plastic`): one row
/// per interface, the fastest of `repeat` rounds, the interfaces alternated within a round so
/// that a drift of the machine's speed touches them alike.
fn plastic_against_wall(n: usize, repeat: usize, shares: &[f64]) -> gfmd::Result<()> {
    let h = generate(&benchmark_surface(n, 1))?;
    let heights = h.as_slice().unwrap_or(&[]);
    let pm = 0.002;
    let mut interfaces = vec![Interface::HardWall];
    for &share in shares {
        if !(share > 0.0 && share <= 1.0) {
            return Err(gfmd::Error::input(format!(
                "--plastic: shares are in (0, 1], got {share}"
            )));
        }
        interfaces.push(Interface::Plastic { hardness: pm / share });
    }
    let mut best = vec![(f64::INFINITY, None); interfaces.len()];
    for _ in 0..repeat {
        for (k, &interface) in interfaces.iter().enumerate() {
            let problem = Problem {
                heights,
                grid: Grid::lattice(n, n),
                solid: half_space(),
                control: Control::Pressure(pm),
                interface,
            };
            let sol = solve(&problem, &Options { tol: 1e-8, ..Default::default() })?;
            if !sol.converged {
                return Err(gfmd::Error::Failed(format!("{interface:?} did not converge")));
            }
            if sol.seconds < best[k].0 {
                best[k] = (sol.seconds, Some(sol));
            }
        }
    }
    gfmd_cli::outln!("n,mean_pressure,hardness,plastic_fraction,area_fraction,iterations,applications,coarse_applications,seconds,over_hard_wall");
    let wall = best[0].0;
    for (interface, (seconds, sol)) in interfaces.iter().zip(&best) {
        let Some(sol) = sol else { continue };
        let plastic = gfmd::contact::plastic_nodes(*interface, &sol.pressure) as f64;
        gfmd_cli::outln!(
            "{n},{pm},{},{},{},{},{},{},{seconds:.4},{:.3}",
            interface.hardness().map_or(String::new(), |h| h.to_string()),
            interface.hardness().map_or(String::new(), |_| (plastic / (n * n) as f64).to_string()),
            sol.area_fraction,
            sol.iterations,
            sol.operator_applications,
            sol.cascade_applications,
            seconds / wall
        );
    }
    Ok(())
}

/// The adhesive solves of `Args::adhesion`: one row per tolerance, the fastest of `repeat`
/// rounds, the tolerances alternated within a round.
fn adhesive_solves(n: usize, approach: f64, repeat: usize, tols: &[f64]) -> gfmd::Result<()> {
    if let Some(t) = tols.iter().find(|t| !(**t >= MIN_TOL && **t < 1.0)) {
        return Err(gfmd::Error::input(format!(
            "--adhesion: tolerances are in [{MIN_TOL:e}, 1), got {t}"
        )));
    }
    if !approach.is_finite() {
        return Err(gfmd::Error::input("--adhesion-approach must be finite"));
    }
    let spec = SurfaceSpec {
        nx: n,
        ny: n,
        hurst: 0.8,
        ql: 1.0,
        qs: (n / 16) as f64,
        normalisation: Normalisation::RmsSlope(0.1),
        seed: 1,
    };
    let h = generate(&spec)?;
    let heights = h.as_slice().unwrap_or(&[]);
    let law = Adhesion { law: AdhesionLaw::Exponential, work: 0.05, range: 1.0 };
    let problem = Problem {
        heights,
        grid: Grid::lattice(n, n),
        solid: half_space(),
        control: Control::Approach(approach),
        interface: Interface::Adhesive(law),
    };
    let mut best = vec![(f64::INFINITY, None); tols.len()];
    for _ in 0..repeat {
        for (k, &tol) in tols.iter().enumerate() {
            let sol = solve(&problem, &Options { tol, ..Default::default() })?;
            if !sol.converged {
                return Err(gfmd::Error::Failed(format!("--adhesion: tol {tol} did not converge")));
            }
            if sol.seconds < best[k].0 {
                best[k] = (sol.seconds, Some(sol));
            }
        }
    }
    gfmd_cli::outln!("n,approach,tol,mean_pressure,repulsive_fraction,iterations,applications,residual,seconds,ms_per_application");
    for (tol, (seconds, sol)) in tols.iter().zip(&best) {
        let Some(sol) = sol else { continue };
        gfmd_cli::outln!(
            "{n},{approach},{tol},{},{},{},{},{:.3e},{seconds:.4},{:.3}",
            sol.mean_pressure,
            sol.area_fraction,
            sol.iterations,
            sol.operator_applications,
            sol.residual,
            seconds / sol.operator_applications * 1e3
        );
    }
    Ok(())
}

fn mean_seconds(reps: usize, f: &mut dyn FnMut()) -> f64 {
    let t0 = Instant::now();
    for _ in 0..reps {
        f();
    }
    t0.elapsed().as_secs_f64() / reps as f64
}

fn median(v: &mut [f64]) -> f64 {
    v.sort_by(f64::total_cmp);
    v[v.len() / 2]
}

fn best_of<T>(repeat: usize, mut f: impl FnMut() -> T) -> (f64, T) {
    let t0 = Instant::now();
    let mut out = f();
    let mut best = t0.elapsed().as_secs_f64();
    for _ in 1..repeat {
        let t0 = Instant::now();
        out = f();
        best = best.min(t0.elapsed().as_secs_f64());
    }
    (best, out)
}

fn main() -> std::process::ExitCode {
    gfmd_cli::run("gfmd-bench", || {
        let a = gfmd_cli::parse::<Args>();
        if a.repeat == 0 || a.n < 8 {
            return Err(gfmd::Error::input("--repeat must be at least 1 and --n at least 8"));
        }
        if let Some(mib) = a.fresh_memory {
            return fresh_memory(mib, a.repeat);
        }
        if let Some(n) = a.parts {
            return application_parts(n, a.repeat);
        }
        if !a.adhesion.is_empty() {
            bench_grid(a.n, 200.0, "--n")?;
            return adhesive_solves(a.n, a.adhesion_approach, a.repeat, &a.adhesion);
        }
        if !a.plastic.is_empty() {
            bench_grid(a.n, 200.0, "--n")?;
            return plastic_against_wall(a.n, a.repeat, &a.plastic);
        }
        // Every grid made from the arguments is checked against the machine's memory first: the
        // solve's 90 B a node (see gfmd-relax), the surface, the transform's input and output
        // and its Green's function; labelling a surface, its copy and the labels.
        if a.table {
            bench_grid(a.table_max, 200.0, "--table-max")?;
        } else {
            bench_grid(a.n, 200.0, "--n")?;
            bench_grid(a.label_n, 40.0, "--label-n")?;
        }
        if let Some(n) = a.kernels {
            bench_grid(a.kernels_build, 200.0, "--kernels-build")?;
            return kernel_costs(n, a.kernels_build, a.repeat);
        }
        if a.table {
            let solvers: Vec<Solver> =
                if a.table_bccg_only { vec![Solver::Bccg] } else { vec![Solver::Bccg, Solver::Cg] };
            return scaling_table(a.table_max, a.repeat, &solvers);
        }
        solver_rows(&a)?;
        if let Some(path) = &a.label_map {
            let f = gfmd::field::read_field(path)?;
            let p = f.data.as_slice().unwrap_or(&[]);
            let what = format!("relaxed pressure {}", path.display());
            time_labellers(p, f.nx(), f.ny(), 0.0, a.repeat, &what)?;
        } else if a.label_n > 0 {
            label_bench(a.label_n, a.repeat)?;
        }
        Ok(())
    })
}

/// One Green's function application on the --n grid, timed, and a row per solver on the
/// benchmark problem with its time per iteration over that floor.
fn solver_rows(a: &Args) -> gfmd::Result<()> {
    let n = a.n;
    let grid = Grid::lattice(n, n);
    let e = half_space();
    gfmd_cli::outln!("threads: {}", rayon::current_num_threads());
    // Floor: one Green's function application.
    let mut green = elastic::green(grid, e);
    let input: Vec<f64> = (0..n * n).map(|i| (i as f64 * 0.37).sin()).collect();
    let mut out = vec![0.0; n * n];
    green.apply(&input, &mut out);
    let mut time_application = || mean_seconds(10, &mut || green.apply(&input, &mut out));
    let t_conv = (0..a.repeat).map(|_| time_application()).fold(f64::INFINITY, f64::min);
    gfmd_cli::outln!(
        "green_apply n={n}: {:.3} ms (one r2c+c2c forward and c2c+c2r inverse)",
        t_conv * 1e3
    );
    // The benchmark problem: H = 0.3, ql = 1, qs = N/64 (at least 4), rms slope 0.031,
    // p̄ = 0.002.
    let spec = benchmark_surface(n, 1);
    let h = generate(&spec)?;
    let heights = h.as_slice().unwrap_or(&[]);
    let control = Control::Pressure(0.002);
    let problem = Problem { heights, grid, solid: e, control, interface: Interface::HardWall };
    let solvers: Vec<Solver> =
        if a.all_solvers { Solver::ALL.to_vec() } else { vec![Solver::Bccg, Solver::Cg] };
    // The floor of an iteration: the applications it made (bccg's on the coarser grids
    // too, since their time is in the solve's), each timed just before the solve (so a
    // change in the machine's load between rounds does not bias the ratio); the median
    // ratio over the rounds is printed, with the fastest solve.
    gfmd_cli::outln!("solver,n,iterations,operator_applications,point_updates,seconds,residual,area_fraction,ms_per_iteration,iteration_over_its_ffts,iteration_over_one_application");
    for solver in solvers {
        let opts = Options { solver, tol: 1e-8, ..Default::default() };
        let rounds = if matches!(solver, Solver::Cg | Solver::Bccg) { a.repeat } else { 1 };
        let (mut best, mut ratios, mut ratios_one, mut last) =
            (f64::INFINITY, vec![], vec![], None);
        for _ in 0..rounds {
            let t_app = time_application();
            let t0 = Instant::now();
            let sol = solve(&problem, &opts)?;
            let secs = t0.elapsed().as_secs_f64();
            let per_it = secs / sol.iterations.max(1) as f64;
            let applications = sol.operator_applications + sol.cascade_applications;
            ratios.push(per_it / (applications / sol.iterations.max(1) as f64 * t_app));
            ratios_one.push(per_it / t_app);
            best = best.min(secs);
            last = Some(sol);
        }
        let Some(sol) = last else { continue };
        let per_it = best / sol.iterations.max(1) as f64;
        gfmd_cli::outln!(
            "{},{n},{},{},{},{:.3},{:.2e},{:.5},{:.3},{:.2},{:.2}",
            solver.name(),
            sol.iterations,
            sol.operator_applications,
            sol.point_updates,
            best,
            sol.residual,
            sol.area_fraction,
            per_it * 1e3,
            median(&mut ratios),
            median(&mut ratios_one)
        );
    }
    Ok(())
}

/// Refuse a benchmark grid of n² nodes at `per_node` bytes a node that the machine cannot hold.
fn bench_grid(n: usize, per_node: f64, flag: &str) -> gfmd::Result<()> {
    let nodes = gfmd::memory::nodes(n, n)?;
    gfmd::memory::require(nodes as f64 * per_node, &format!("{flag} {n} (a {n}x{n} grid)"))
}

/// Hoshen–Kopelman against the flood fill on a contact-like map: the nodes of a self-affine
/// surface (H = 0.3, q_s = N/64) above the height that leaves 10 % of them, a bearing-area
/// map with the cluster shapes of a contact at that area fraction.
fn label_bench(n: usize, repeat: usize) -> gfmd::Result<()> {
    let spec = benchmark_surface(n, 2);
    let h = generate(&spec)?.into_raw_vec_and_offset().0;
    let mut sorted = h.clone();
    sorted.sort_by(f64::total_cmp);
    let level = sorted[(0.9 * sorted.len() as f64) as usize];
    time_labellers(&h, n, n, level, repeat, "bearing-area map at 10 % coverage")?;
    Ok(())
}

fn time_labellers(
    values: &[f64],
    nx: usize,
    ny: usize,
    threshold: f64,
    repeat: usize,
    what: &str,
) -> gfmd::Result<()> {
    let (t_hk, (_, k)) = best_of(repeat, || {
        gfmd::clusters::hoshen_kopelman(values, Grid::lattice(nx, ny), threshold)
    });
    let (t_ff, (_, k2)) =
        best_of(1, || gfmd::clusters::flood_fill(values, Grid::lattice(nx, ny), threshold));
    let nodes = (nx * ny) as f64;
    gfmd_cli::outln!(
        "labelling {nx}x{ny} {what} ({k} clusters; flood fill {k2}): hoshen_kopelman {:.1} Mnodes/s, flood_fill {:.1} Mnodes/s",
        nodes / t_hk / 1e6,
        nodes / t_ff / 1e6
    );
    Ok(())
}
