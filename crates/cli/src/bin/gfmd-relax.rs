//! gfmd-relax: press an elastic half-space onto a rigid rough surface and relax it.

use clap::{Parser, ValueEnum};
use gfmd::contact::{
    evaluate, plastic_fraction, plastic_nodes, sheet_on_slab, solve, Control, Interface, Options,
    Problem, Solution, Solver,
};
use gfmd::elastic::{Kernel, Solid};
use gfmd::field::{
    check_writable, csv_table, read_field, stage_field, write_text, Commit, Field, Sidecar,
};
use gfmd::slab::files::{field_shape, read_rows, stage_rows};
use gfmd::slab::{Comm, Slab};
use gfmd::Error;
use indicatif::{ProgressBar, ProgressStyle};
use ndarray::Array2;
use serde_json::json;
use std::path::{Path, PathBuf};
use std::sync::Arc;

#[derive(Clone, Copy, ValueEnum)]
enum SolverArg {
    Gfmd,
    Fire,
    Cg,
    Bccg,
}

#[derive(Clone, Copy, ValueEnum, PartialEq)]
enum BoundaryArg {
    Periodic,
    Free,
}

/// Relax an elastic sheet (half-space, p(q) = |q| E'/2 u(q), or --kernel lattice, or a
/// --thickness layer) against a rigid surface with a hard wall (or, with --hardness, perfectly
/// plastic asperities; with --adhesion, the hard wall and an attractive traction), at a given
/// mean pressure or approach.
///
/// Writes RUN/pressure.npy (contact pressure, float64, zero off contact, exactly the mean
/// pressure asked) and RUN/summary.csv (n, nx, ny, mean_pressure, area_fraction, contact_nodes,
/// iterations, residual, tol, seconds, solver, ..., rms_slope ḡ, reduced_pressure p̄/(E'ḡ),
/// kappa, hardness, plastic_fraction, adhesion, work, range, attractive_fraction). Units: those of the surface (lattice units a = 1 by default, where E' = 8/3 from
/// λ = μ = 1; for a surface in metres give --modulus and --pressure in Pa).
///
/// Residual (the same for every solver): r = max over nodes of |min(p/p̄, g/h_rms)|, with the
/// gap g from u = G*p and the rigid position that removes all penetration, or |mean p/p̄ − 1|
/// where that is larger (load control). With --hardness H the node term is the median of
/// (p − H)/p̄, g/h_rms and p/p̄, and the rigid position removes the penetration of the nodes
/// below H. With --adhesion the node term is |min((p − t(g))/P, g/h_rms)|, t(g) ≤ 0 the
/// law's traction and P at least W/ρ, the load term under --pressure p̄ is |mean p − p̄|/P
/// (pressure.npy is not rescaled to the load), and pressure.npy is the net traction (negative
/// where attractive).
/// A run that does not reach --tol exits 1 and writes no result.
///
/// Built with `make mpi` and started by `mpirun -np R` or `srun`, the ranks share one periodic
/// cg solve of one load, each reading, solving and writing its band of rows (bands that do not
/// divide the rows are fine; fewer rows than ranks is refused); the pressure and --fields are
/// the one-process ones, byte for byte.
#[derive(Parser)]
#[command(name = "gfmd-relax", version)]
struct Args {
    /// Surface heights (.npy with optional sidecar).
    surface: PathBuf,
    /// Mean pressure p̄ (load control). A comma-separated list solves each load in this run
    /// and writes RUN/p<P>/ per load (P as written), the same files in each. With --adhesion
    /// p̄ may be zero or negative (tension), and the list is a path as --approach's is (values
    /// may repeat, RUN/step<K>/, RUN/path.csv with the approach each load is found at): each
    /// load is found by a root-find on the approach from the step before, on the branch it
    /// follows, where that branch is stable under a load (force rising with the approach); a
    /// tension beyond the branch's pull-off has no stable state and fails the run (exit 1).
    #[arg(
        long,
        required_unless_present = "approach",
        conflicts_with = "approach",
        value_delimiter = ','
    )]
    pressure: Vec<String>,
    /// Approach d (displacement control; bccg and cg): the sheet's rigid position is max(h) − d.
    /// A comma-separated list is a path: each step starts from the solution of the one before
    /// (so loading and unloading follow their own branches), values may repeat, and each step
    /// writes RUN/step<K>/ (K = 000, 001, … in the order given) and a row of RUN/path.csv
    /// (step, approach, mean_pressure, repulsive_fraction, attractive_fraction, iterations,
    /// residual), also written for a single adhesive approach or load. A step that fails
    /// (exit 1) is named by its number and value, and nothing of the run is written. With
    /// --adhesion d may be negative (the sheet above the highest summit).
    #[arg(long, value_delimiter = ',')]
    approach: Vec<String>,
    /// Output folder (created if missing).
    #[arg(short, long)]
    output: PathBuf,
    /// bccg: bound-constrained conjugate gradient preconditioned by the stiffness on the free
    /// set; cg: Polonsky–Keer conjugate gradient; fire: mass-weighted FIRE; gfmd: the paper's
    /// damped dynamics [default: bccg]. On the ranks of an MPI job: bccg or cg.
    #[arg(long, value_enum)]
    solver: Option<SolverArg>,
    /// Residual to reach, in [1e-15, 1).
    #[arg(long, default_value = "1e-8")]
    tol: f64,
    /// Iterations after which a run that has not reached --tol fails (exit 1, nothing written).
    #[arg(long, default_value_t = 200_000)]
    max_iter: usize,
    /// Effective modulus E' = E/(1−ν²) [default: 8/3, lattice units].
    #[arg(long)]
    modulus: Option<f64>,
    /// The solid under the surface: continuum, the half-space G(q) = 2/(E'|q|); lattice, the
    /// semi-infinite simple-cubic lattice of the paper's sheet (nearest- and next-nearest-
    /// neighbour springs, ν = 1/4), one atom on each node, scaled to E' (periodic grids of
    /// square pixels) [default: continuum].
    #[arg(long, value_name = "continuum|lattice")]
    kernel: Option<String>,
    /// Instead of the half-space, a continuum layer this thick (the surface's length unit)
    /// bonded to a rigid base, its top frictionless (periodic grids).
    #[arg(long)]
    thickness: Option<f64>,
    /// Poisson's ratio ν of the --thickness layer, in (-1, 0.5] [default: 0.25, the lattice's].
    #[arg(long)]
    poisson: Option<f64>,
    /// Boundary [default: the sidecar's `periodic`, else periodic]. free: zero padding to 2N.
    #[arg(long, value_enum)]
    boundary: Option<BoundaryArg>,
    /// One CSV row per iteration: iteration, seconds, residual, area_fraction, applications (Green's
    /// function applications so far, fine-grid equivalents), mean_pressure (the load the row's
    /// solve is at; empty under --approach). With several loads, every load's rows, in order.
    #[arg(long)]
    history: Option<PathBuf>,
    /// Penetration hardness H, in the unit of the pressure (--solver bccg or cg, also on MPI
    /// ranks): perfectly plastic nodes, 0 ≤ p ≤ H, where a node at H may overlap the rigid
    /// surface (so an --approach past the hard wall's full contact is accepted). At least the
    /// mean pressure (--pressure H makes every node plastic).
    #[arg(long)]
    hardness: Option<f64>,
    /// An adhesive traction beside the hard wall (bccg, periodic grids, --approach or
    /// --pressure): exp, the energy per area −W exp(−g/ρ); dugdale, the Maugis–Dugdale traction
    /// −W/ρ for gaps below ρ. Needs --work and --range.
    #[arg(long, value_name = "exp|dugdale")]
    adhesion: Option<String>,
    /// Work of adhesion W ≥ 0 of --adhesion, energy per area (pressure × length).
    #[arg(long)]
    work: Option<f64>,
    /// Range ρ > 0 of --adhesion, in the length unit of the surface.
    #[arg(long)]
    range: Option<f64>,
    /// Extra fields to write, comma separated: displacement (sheet position), gap, plastic (1 at
    /// the nodes at the hardness, else 0), plastic_displacement (how far the rigid surface is
    /// flattened there: the overlap of the sheet and the surface, ≥ 0), repulsive (the
    /// repulsive pressure, zero off the repulsive contact: what hk-label and cluster-stats take
    /// with --adhesion), attractive (1 in the attractive zone of --adhesion, else 0).
    #[arg(long, value_delimiter = ',')]
    fields: Vec<String>,
    /// Scale of the time step of gfmd and fire (stability studies).
    #[arg(long, default_value_t = 1.0)]
    step_factor: f64,
    /// No progress display.
    #[arg(long, short)]
    quiet: bool,
}

fn main() -> std::process::ExitCode {
    gfmd_cli::run("gfmd-relax", run)
}

fn run() -> gfmd::Result<()> {
    let a = gfmd_cli::parse::<Args>();
    for f in &a.fields {
        if !FIELDS.contains(&f.as_str()) {
            return Err(Error::input(format!(
                "unknown field '{f}' in --fields (known: {})",
                FIELDS.join(", ")
            )));
        }
    }
    let interface = interface_of(&a)?;
    if let Some(comm) = gfmd_cli::ranks()? {
        return gfmd_cli::on_ranks("gfmd-relax", comm.as_ref(), || {
            relax_on_ranks(&a, comm.clone(), interface)
        });
    }
    let surf = read_field(&a.surface)?;
    surf.require_finite(&a.surface)?;
    let loads = loads_of(&a)?;
    let runs = runs_of(&a, &loads, &approaches_of(&a)?)?;
    let solver = solver_of(a.solver.unwrap_or(SolverArg::Bccg));
    // The surface's own periodicity unless --boundary says otherwise.
    let grid = surf.grid().with_periodic(match a.boundary {
        Some(BoundaryArg::Free) => false,
        Some(BoundaryArg::Periodic) => true,
        None => surf.meta.periodic,
    });
    if !grid.periodic && (grid.nx < 2 || grid.ny < 2) {
        return Err(Error::input_at(
            format!("a free boundary needs at least 2x2 nodes to pad, got {}x{}", grid.ny, grid.nx),
            &a.surface,
        ));
    }
    let heights =
        surf.data.as_slice().ok_or_else(|| Error::Failed("heights not contiguous".into()))?;
    let solid = solid_of(&a, grid)?;
    // Every load is checked before the first is solved.
    for (control, _) in &runs {
        let problem = Problem { heights, grid, solid, control: *control, interface };
        let opts = Options { solver, tol: a.tol, ..Default::default() };
        gfmd::contact::validate(&problem, &opts)
            .and_then(|()| gfmd::contact::serves(&problem, &opts))
            .map_err(|e| e.at(&a.surface))?;
    }
    // ḡ for κ = (A/A0) E' ḡ / p̄ in the summary (none for a flat surface).
    let rms_slope = gfmd::asperity::SpectralMoments::of_field(&surf).ok().map(|m| m.rms_slope());
    // Each load of a list starts from the one before where that pays (see Options::start); the
    // last solution is kept only then (at 4096² it is 134 MB beside the solve).
    let mut folders = prepare_folders(&a, &runs)?;
    // Every load's files are staged here and moved into place together after the last solve.
    let mut commit = Commit::new();
    let mut previous: Option<(Vec<f64>, Option<f64>)> = None;
    let mut history = Vec::new();
    let mut path = Vec::new();
    let steps = writes_path(&a);
    for (step, (control, dir)) in runs.into_iter().enumerate() {
        let problem = Problem { heights, grid, solid, control, interface };
        // (The same for every load of the list: it depends on the surface, grid and tolerance.)
        let keep = gfmd::contact::uses_given_start(
            &problem,
            &Options { solver, tol: a.tol, ..Default::default() },
        );
        let solution = relax_one(
            &a,
            &surf,
            &problem,
            (solver, rms_slope),
            &dir,
            (previous.as_ref().map(|(p, d)| (p.as_slice(), *d)), None),
            (&mut commit, &mut history),
        )
        .map_err(|e| if steps { at_step(e, step, control) } else { e })?;
        path.push(PathRow::of(step, control, &solution));
        previous = keep.then_some((solution.pressure, solution.approach));
    }
    stage_path(&a, &path, &mut commit)?;
    commit.finish()?;
    folders.keep();
    Ok(())
}

/// A solve's start: the pressure of the step before and, where known, its approach.
type Start<'a> = (&'a [f64], Option<f64>);

/// A failed step of a path, named by its number and its approach or load.
fn at_step(e: Error, step: usize, control: Control) -> Error {
    match e {
        Error::Failed(why) => Error::Failed(format!("{}: {why}", control.step_name(step))),
        other => other,
    }
}

/// The fields --fields can name.
const FIELDS: [&str; 6] =
    ["displacement", "gap", "plastic", "plastic_displacement", "repulsive", "attractive"];

/// The interface of --hardness or --adhesion (with --work and --range), else the hard wall.
fn interface_of(a: &Args) -> gfmd::Result<Interface> {
    Interface::from_options(a.hardness, a.adhesion.as_deref(), a.work, a.range)
}

/// Stage RUN/path.csv, where the run writes it ([`writes_path`]), with the others.
fn stage_path(a: &Args, path: &[PathRow], commit: &mut Commit) -> gfmd::Result<()> {
    if !writes_path(a) {
        return Ok(());
    }
    let table = csv_table(path)?;
    let file = a.output.join("path.csv");
    commit.stage(&file, |w| {
        w.write_all(table.as_bytes()).map_err(|e| Error::io("cannot write", &file, e))
    })
}

/// Whether the run writes RUN/path.csv: a list of approaches, or an adhesive run (approaches
/// or loads).
fn writes_path(a: &Args) -> bool {
    a.approach.len() > 1 || a.adhesion.is_some()
}

/// The solid of --modulus, --kernel, --thickness and --poisson (the lattice's spacing is the
/// grid's); `Problem::validate` refuses a solid the grid cannot take.
fn solid_of(a: &Args, grid: gfmd::grid::Grid) -> gfmd::Result<Solid> {
    let modulus = a.modulus.unwrap_or(gfmd::elastic::LATTICE_MODULUS);
    Solid::from_options(modulus, a.kernel.as_deref(), a.thickness, a.poisson, grid.dx)
}

fn solver_of(s: SolverArg) -> Solver {
    match s {
        SolverArg::Gfmd => Solver::Gfmd,
        SolverArg::Fire => Solver::Fire,
        SolverArg::Cg => Solver::Cg,
        SolverArg::Bccg => Solver::Bccg,
    }
}

/// The loads of --pressure, each with its text as given (the folder name of a list); a load
/// given twice (in any spelling) is refused, as its folder would be written twice, except in
/// an adhesive path, whose folders are numbered.
fn loads_of(a: &Args) -> gfmd::Result<Vec<(String, f64)>> {
    let loads = a
        .pressure
        .iter()
        .map(|t| {
            t.trim()
                .parse::<f64>()
                .map(|p| (t.trim().to_string(), p))
                .map_err(|_| Error::input(format!("--pressure: '{t}' is not a number")))
        })
        .collect::<gfmd::Result<Vec<_>>>()?;
    if a.adhesion.is_some() {
        return Ok(loads);
    }
    for (i, (t, p)) in loads.iter().enumerate() {
        if let Some((first, _)) = loads[..i].iter().find(|(_, q)| q == p) {
            return Err(Error::input(format!(
                "--pressure gives the load {first} twice (also as {t}): each load once"
            )));
        }
    }
    Ok(loads)
}

/// The approaches of --approach, in order (a path: values may repeat).
fn approaches_of(a: &Args) -> gfmd::Result<Vec<f64>> {
    a.approach
        .iter()
        .map(|t| {
            t.trim()
                .parse::<f64>()
                .map_err(|_| Error::input(format!("--approach: '{t}' is not a number")))
        })
        .collect()
}

/// The folder of step `i` of a path of `steps`: step000, step001, … (wide enough to sort).
fn step_folder(i: usize, steps: usize) -> String {
    let width = (steps.saturating_sub(1).to_string().len()).max(3);
    format!("step{i:0width$}")
}

/// Each solve of the run and its folder.
fn runs_of(
    a: &Args,
    loads: &[(String, f64)],
    approaches: &[f64],
) -> gfmd::Result<Vec<(Control, PathBuf)>> {
    Ok(match (loads.len(), approaches) {
        (0, [d]) => vec![(Control::Approach(*d), a.output.clone())],
        (0, []) => return Err(Error::input("give --pressure or --approach")),
        (0, _) => approaches
            .iter()
            .enumerate()
            .map(|(i, d)| (Control::Approach(*d), a.output.join(step_folder(i, approaches.len()))))
            .collect(),
        (1, _) => vec![(Control::Pressure(loads[0].1), a.output.clone())],
        // With adhesion a list of loads is a path.
        (k, _) if a.adhesion.is_some() => loads
            .iter()
            .enumerate()
            .map(|(i, (_, p))| (Control::Pressure(*p), a.output.join(step_folder(i, k))))
            .collect(),
        _ => loads
            .iter()
            .map(|(t, p)| (Control::Pressure(*p), a.output.join(format!("p{t}"))))
            .collect(),
    })
}

/// On the ranks of an MPI job: the periodic solves of the run by bccg or cg, each rank
/// reading, solving and writing its band of rows; rank 0 writes the sidecars, the summaries and
/// the history.
fn relax_on_ranks(a: &Args, comm: Arc<dyn Comm>, interface: Interface) -> gfmd::Result<()> {
    let loads = loads_of(a)?;
    let refuse = |what: &str| Err(Error::input(format!("on the ranks of an MPI job {what}")));
    if interface.adhesion().is_some() {
        return refuse("the interface is a hard wall: solve --adhesion in one process");
    }
    if a.approach.len() > 1 {
        return refuse("one approach is solved: solve a path of approaches in one process");
    }
    if matches!(a.boundary, Some(BoundaryArg::Free)) {
        return refuse("the grid is periodic: a free boundary is solved in one process");
    }
    let solver = solver_of(a.solver.unwrap_or(SolverArg::Bccg));
    if !matches!(solver, Solver::Bccg | Solver::Cg) {
        return refuse(&format!(
            "the solver is bccg or cg: run --solver {} in one process",
            solver.name()
        ));
    }
    let (ny, nx) = field_shape(&a.surface)?;
    let shape = gfmd::grid::Grid::lattice(nx, ny);
    let slab = Arc::new(Slab::aligned(comm, ny, nx, gfmd::contact::band_rows(solver, shape))?);
    let (rows, meta) = read_rows(&a.surface, &slab)?;
    if !meta.periodic && a.boundary.is_none() {
        return refuse("the grid is periodic: the surface's sidecar says periodic: false; give --boundary periodic, or solve it in one process");
    }
    let grid = gfmd::grid::Grid { nx, ny, dx: meta.dx, dy: meta.dy, periodic: true };
    let heights = rows.as_slice().ok_or_else(|| Error::Failed("heights not contiguous".into()))?;
    let solid = solid_of(a, grid)?;
    let runs = runs_of(a, &loads, &approaches_of(a)?)?;
    // Every load is checked before the first is solved.
    let opts = Options { solver, tol: a.tol, slab: Some(&slab), ..Default::default() };
    for (control, _) in &runs {
        let problem = Problem { heights, grid, solid, control: *control, interface };
        gfmd::contact::validate(&problem, &opts).map_err(|e| e.at(&a.surface))?;
    }
    let folders = slab.agree(
        if slab.rank() == 0 { prepare_folders(a, &runs).map(Some) } else { Ok(None) },
        "rank 0 could not make the output folder",
    )?;
    let surf = Field { data: rows.clone(), meta };
    let mut commit = Commit::new();
    let mut history = Vec::new();
    let rms_slope = gfmd::asperity::rms_slope_on_slab(heights, grid.dx, grid.dy, &slab);
    // Each load of a list starts afresh: bccg's multi-resolution start, or uniform pressure.
    for (control, dir) in &runs {
        let problem = Problem { heights, grid, solid, control: *control, interface };
        relax_one(
            a,
            &surf,
            &problem,
            (solver, Some(rms_slope).filter(|g| *g > 0.0)),
            dir,
            (None, Some(&slab)),
            (&mut commit, &mut history),
        )?;
    }
    slab.comm().barrier();
    if let Some(mut folders) = folders {
        commit.finish()?;
        folders.keep();
    }
    Ok(())
}

/// The folders of a run, made before the first solve; those this run made are removed again
/// (when empty) unless it succeeds, so that a refused or failed run leaves no empty `RUN/`.
struct Folders {
    made: Vec<PathBuf>,
    keep: bool,
}

impl Folders {
    /// The run's files are in place: its folders stay, on a signal too.
    fn keep(&mut self) {
        self.keep = true;
        gfmd::output::keep_folders();
    }
}

impl Drop for Folders {
    fn drop(&mut self) {
        if !self.keep {
            for d in self.made.iter().rev() {
                let _ = std::fs::remove_dir(d);
            }
        }
    }
}

/// Make every load's folder and check every file of the run, before the first solve: a folder
/// or file in the way, a name too long, a folder not writable is found now.
fn prepare_folders(a: &Args, runs: &[(Control, PathBuf)]) -> gfmd::Result<Folders> {
    check_run_outputs(a, runs)?;
    let mut folders = Folders { made: Vec::new(), keep: false };
    for (_, dir) in runs {
        let mut missing = Vec::new();
        let mut p = dir.as_path();
        while !p.as_os_str().is_empty() && std::fs::symlink_metadata(p).is_err() {
            missing.push(p.to_path_buf());
            p = p.parent().unwrap_or(Path::new(""));
        }
        // Registered too, so that an interrupt (which skips this run's destructors) removes them.
        missing.iter().rev().for_each(|d| gfmd::output::note_folder(d));
        folders.made.extend(missing.into_iter().rev());
        std::fs::create_dir_all(dir)
            .map_err(|e| Error::io("cannot create output folder", dir, e))?;
        for name in ["pressure.npy", "pressure.json", "summary.csv"] {
            check_writable(&dir.join(name))?;
        }
        for f in &a.fields {
            check_writable(&dir.join(format!("{f}.npy")))?;
        }
    }
    if let Some(h) = &a.history {
        check_writable(h)?;
    }
    if writes_path(a) {
        check_writable(&a.output.join("path.csv"))?;
    }
    Ok(folders)
}

/// Refuse, before any folder is made, outputs of the run that land on each other or on the
/// surface: a --history that is one of the run's files, a folder's file that is the surface.
fn check_run_outputs(a: &Args, runs: &[(Control, PathBuf)]) -> gfmd::Result<()> {
    let mut fields: Vec<PathBuf> = Vec::new();
    let mut tables: Vec<PathBuf> = Vec::new();
    if writes_path(a) {
        tables.push(a.output.join("path.csv"));
    }
    for (_, dir) in runs {
        fields.push(dir.join("pressure.npy"));
        fields.extend(a.fields.iter().map(|f| dir.join(format!("{f}.npy"))));
        tables.push(dir.join("summary.csv"));
    }
    let outputs: Vec<gfmd_cli::File> = fields
        .iter()
        .map(|p| gfmd_cli::File::Field(p))
        .chain(tables.iter().map(|p| gfmd_cli::File::Plain(p)))
        .chain(a.history.iter().map(|h| gfmd_cli::File::Flag("--history", h)))
        .collect();
    gfmd_cli::check_outputs(&[gfmd_cli::File::Field(&a.surface)], &outputs)
}

/// Solve one problem and stage its folder's files in `commit`; `(solver, rms_slope)` are the
/// solver and the surface's ḡ, `(start, slab)` the pressure to start from (with the approach
/// it is at, where known) and the ranks that share the field.
fn relax_one(
    a: &Args,
    surf: &Field,
    problem: &Problem,
    (solver, rms_slope): (Solver, Option<f64>),
    output: &Path,
    (start, slab): (Option<Start>, Option<&Arc<Slab>>),
    (commit, history): (&mut Commit, &mut Vec<LoadHistoryRow>),
) -> gfmd::Result<Solution> {
    // On the ranks of an MPI job rank 0 reports and writes what is not the ranks' rows.
    let lead = slab.is_none_or(|s| s.rank() == 0);
    let sol = solve_with_progress(a, problem, solver, (start, slab), lead)?;
    if let Some(path) = &a.history {
        extend_history(history, problem.control, &sol);
        if lead {
            write_text(path, &csv_table(history)?)?;
        }
    }
    if !sol.converged {
        let why = sol.failure.clone().unwrap_or_else(|| {
            format!("did not reach --tol {:e} within --max-iter {}", a.tol, a.max_iter)
        });
        return Err(Error::Failed(format!(
            "{why}: residual {:e} after {} iterations ({:.2} s); no result written",
            sol.residual, sol.iterations, sol.seconds
        )));
    }
    let out =
        Staged { a, problem, output, slab, meta: result_meta(a, surf, problem, solver, &sol) };
    out.fields(commit, &sol)?;
    let summary = csv_table(&[summary_of(a, problem, (solver, rms_slope), &sol, slab)])?;
    out.pressure(commit, &sol.pressure)?;
    let summary_path = output.join("summary.csv");
    if lead {
        commit.stage(&summary_path, |w| {
            w.write_all(summary.as_bytes()).map_err(|e| Error::io("cannot write", &summary_path, e))
        })?;
    }
    if !a.quiet && lead {
        eprintln!(
            "gfmd-relax: {} converged in {} iterations, {:.3} s: residual {:.2e}, area fraction {:.5}",
            solver.name(), sol.iterations, sol.seconds, sol.residual, sol.area_fraction
        );
    }
    Ok(sol)
}

/// The solve, with a spinner on a terminal (rank 0 of an MPI job only).
fn solve_with_progress(
    a: &Args,
    problem: &Problem,
    solver: Solver,
    (start, slab): (Option<Start>, Option<&Arc<Slab>>),
    lead: bool,
) -> gfmd::Result<Solution> {
    let bar = if a.quiet || !lead { ProgressBar::hidden() } else { ProgressBar::new_spinner() };
    bar.set_style(
        ProgressStyle::with_template("{spinner} {elapsed} {msg}")
            .unwrap_or_else(|_| ProgressStyle::default_spinner()),
    );
    let progress = |it: usize, r: f64| {
        if it % 10 == 0 {
            bar.set_message(format!("iteration {it}, residual {r:.3e}"));
            bar.tick();
        }
    };
    let opts = Options {
        solver,
        tol: a.tol,
        max_iter: a.max_iter,
        step_factor: a.step_factor,
        progress: Some(&progress),
        start: start.map(|(p, _)| p),
        start_approach: start.and_then(|(_, d)| d),
        slab,
    };
    let sol = solve(problem, &opts)?;
    bar.finish_and_clear();
    Ok(sol)
}

/// Every load's rows so far: a load that fails leaves those of the loads before it too.
fn extend_history(history: &mut Vec<LoadHistoryRow>, control: Control, sol: &Solution) {
    let load = match control {
        Control::Pressure(p) => Some(p),
        Control::Approach(_) => None,
    };
    history.extend(sol.history.iter().map(|r| LoadHistoryRow {
        iteration: r.iteration,
        seconds: r.seconds,
        residual: r.residual,
        area_fraction: r.area_fraction,
        applications: r.applications,
        mean_pressure: load,
    }));
}

/// The sidecar of the run's fields: the surface's, with the surface and this solve recorded.
fn result_meta(
    a: &Args,
    surf: &Field,
    problem: &Problem,
    solver: Solver,
    sol: &Solution,
) -> Sidecar {
    let mut meta = surf.meta.clone();
    let surface_provenance = std::mem::take(&mut meta.provenance);
    meta.provenance.insert(
        "surface".into(),
        json!({ "file": a.surface.display().to_string(), "provenance": surface_provenance }),
    );
    let control_json = match problem.control {
        Control::Pressure(p) => json!({ "pressure": p }),
        Control::Approach(d) => json!({ "approach": d }),
    };
    let mut record = json!({
            "solver": solver.name(), "tol": a.tol, "modulus": problem.solid.modulus, "kernel": kernel_json(problem.solid.kernel), "control": control_json,
            "interface": problem.interface.name(), "hardness": problem.interface.hardness(),
            "boundary": boundary_name(problem.grid), "residual": sol.residual, "iterations": sol.iterations,
            "quantity": "contact pressure", "version": env!("CARGO_PKG_VERSION"), "command": gfmd_cli::command_line(),
    });
    if let (Some(law), Some(fields)) = (problem.interface.adhesion(), record.as_object_mut()) {
        fields.insert(
            "adhesion".into(),
            json!({ "law": law.law.name(), "work": law.work, "range": law.range }),
        );
        fields.insert("quantity".into(), json!("net traction (negative where attractive)"));
    }
    meta.record("gfmd-relax", record);
    meta
}

/// Where and how one solve's fields are staged: in one process whole, on the ranks of an MPI
/// job each rank's rows.
struct Staged<'a> {
    a: &'a Args,
    problem: &'a Problem<'a>,
    output: &'a Path,
    slab: Option<&'a Arc<Slab>>,
    meta: Sidecar,
}

impl Staged<'_> {
    fn stage(&self, commit: &mut Commit, name: &str, values: Vec<f64>) -> gfmd::Result<()> {
        let path = self.output.join(format!("{name}.npy"));
        match self.slab {
            Some(s) => stage_rows(s, commit, &path, &values, &self.meta),
            None => {
                let grid = self.problem.grid;
                let data = Array2::from_shape_vec((grid.ny, grid.nx), values)
                    .map_err(|e| Error::Failed(e.to_string()))?;
                stage_field(commit, &path, &Field::new(data, self.meta.clone()))
            }
        }
    }

    fn pressure(&self, commit: &mut Commit, pressure: &[f64]) -> gfmd::Result<()> {
        self.stage(commit, "pressure", pressure.to_vec())
    }

    /// The fields of --fields, from the sheet and the gap the pressure implies (with adhesion,
    /// the solver's own gap, exactly zero on the repulsive contact).
    fn fields(&self, commit: &mut Commit, sol: &Solution) -> gfmd::Result<()> {
        if self.a.fields.is_empty() {
            return Ok(());
        }
        let (problem, pressure) = (self.problem, &sol.pressure);
        let (sheet, gap) = match (self.slab, &sol.gap) {
            (Some(s), _) => sheet_on_slab(problem, pressure, s),
            // The sheet z = g + h.
            (None, Some(gap)) => {
                (gap.iter().zip(problem.heights).map(|(g, h)| g + h).collect(), gap.clone())
            }
            (None, None) => {
                let eval = evaluate(problem, pressure);
                (eval.sheet, eval.gap)
            }
        };
        let interface = problem.interface;
        let plastic = pressure.iter().map(|p| f64::from(u8::from(interface.is_plastic(*p))));
        let flattened =
            pressure.iter().zip(&gap).map(|(p, g)| interface.plastic_displacement(*p, *g));
        let (plastic, flattened): (Vec<f64>, Vec<f64>) = (plastic.collect(), flattened.collect());
        let repulsive =
            pressure.iter().zip(&gap).map(|(p, g)| interface.repulsive_pressure(*p, *g)).collect();
        let attractive = gap
            .iter()
            .map(|g| f64::from(u8::from(interface.adhesion().is_some_and(|a| a.is_attractive(*g)))))
            .collect();
        for (name, values) in [
            ("displacement", sheet),
            ("gap", gap),
            ("plastic", plastic),
            ("plastic_displacement", flattened),
            ("repulsive", repulsive),
            ("attractive", attractive),
        ] {
            if self.a.fields.iter().any(|f| f == name) {
                self.stage(commit, name, values)?;
            }
        }
        Ok(())
    }
}

/// The row of RUN/summary.csv.
fn summary_of(
    a: &Args,
    problem: &Problem,
    (solver, rms_slope): (Solver, Option<f64>),
    sol: &Solution,
    slab: Option<&Arc<Slab>>,
) -> Summary {
    let (grid, solid) = (problem.grid, problem.solid);
    let modulus = solid.modulus;
    let approach = sol.approach;
    let reduced_pressure = rms_slope.map(|g| sol.mean_pressure / (modulus * g));
    // On ranks the pressure is this rank's rows: the plastic nodes are counted over every rank.
    let plastic_fraction = match slab {
        Some(s) => problem.interface.hardness().map(|_| {
            let [plastic] = s.sum([plastic_nodes(problem.interface, &sol.pressure) as f64]);
            plastic / grid.len() as f64
        }),
        None => plastic_fraction(problem.interface, &sol.pressure),
    };
    Summary {
        n: grid.nx,
        nx: grid.nx,
        ny: grid.ny,
        mean_pressure: sol.mean_pressure,
        area_fraction: sol.area_fraction,
        contact_nodes: sol.contact_nodes,
        iterations: sol.iterations,
        residual: sol.residual,
        tol: a.tol,
        seconds: sol.seconds,
        solver: solver.name(),
        modulus,
        boundary: boundary_name(grid),
        kernel: solid.kernel.name(),
        thickness: solid.kernel.thickness(),
        approach,
        time_step: sol.time_step,
        operator_applications: sol.operator_applications,
        point_updates: sol.point_updates,
        coarse_applications: sol.cascade_applications,
        rms_slope,
        reduced_pressure,
        kappa: reduced_pressure.filter(|x| *x > 0.0).map(|x| sol.area_fraction / x),
        ranks: slab.map(|s| s.size()),
        exchange_seconds: sol.exchange_seconds,
        hardness: problem.interface.hardness(),
        plastic_fraction,
        adhesion: problem.interface.adhesion().map(|l| l.law.name()),
        work: problem.interface.adhesion().map(|l| l.work),
        range: problem.interface.adhesion().map(|l| l.range),
        attractive_fraction: problem
            .interface
            .adhesion()
            .map(|_| sol.attractive_nodes as f64 / grid.len() as f64),
    }
}

/// One row of RUN/path.csv: a step of a path of approaches or (with adhesion) loads.
#[derive(Default, serde::Serialize)]
struct PathRow {
    /// The step's index, from 0, as in its folder's name.
    step: usize,
    /// The approach given, or under a load the one found.
    approach: f64,
    /// The net force per nominal area (negative in tension).
    mean_pressure: f64,
    /// Nodes on the wall (the repulsive contact) over all nodes.
    repulsive_fraction: f64,
    /// Nodes of the attractive zone over all nodes (0 without adhesion).
    attractive_fraction: f64,
    iterations: usize,
    residual: f64,
}

impl PathRow {
    fn of(step: usize, control: Control, sol: &Solution) -> PathRow {
        let (Control::Approach(given) | Control::Pressure(given)) = control;
        let n = sol.pressure.len().max(1) as f64;
        PathRow {
            step,
            approach: sol.approach.unwrap_or(given),
            mean_pressure: sol.mean_pressure,
            repulsive_fraction: sol.area_fraction,
            attractive_fraction: sol.attractive_nodes as f64 / n,
            iterations: sol.iterations,
            residual: sol.residual,
        }
    }
}

/// One row of --history: the solver's row and the load of the solve it belongs to.
#[derive(Default, serde::Serialize)]
struct LoadHistoryRow {
    iteration: usize,
    seconds: f64,
    residual: f64,
    area_fraction: f64,
    applications: f64,
    /// The load (--pressure) of the row's solve; empty under --approach.
    mean_pressure: Option<f64>,
}

/// RUN/summary.csv (contract: n, mean_pressure, area_fraction, iterations, residual, seconds,
/// solver); `approach` is empty in load control without adhesion (with it, the approach
/// found), `time_step` for the solvers that have none.
#[derive(Default, serde::Serialize)]
struct Summary {
    n: usize,
    nx: usize,
    ny: usize,
    mean_pressure: f64,
    area_fraction: f64,
    contact_nodes: usize,
    iterations: usize,
    residual: f64,
    tol: f64,
    seconds: f64,
    solver: &'static str,
    modulus: f64,
    boundary: &'static str,
    /// continuum, lattice or layer (--kernel, --thickness).
    kernel: &'static str,
    /// The layer's thickness (empty for the half-space and the lattice).
    thickness: Option<f64>,
    approach: Option<f64>,
    time_step: Option<f64>,
    operator_applications: f64,
    point_updates: usize,
    coarse_applications: f64,
    /// ḡ: spectral rms gradient of a periodic surface, forward differences of a free one.
    rms_slope: Option<f64>,
    /// p̄ / (E' ḡ), and κ = (A/A0) / that (paper Eq. 3).
    reduced_pressure: Option<f64>,
    kappa: Option<f64>,
    /// The ranks of an MPI job that shared the solve (empty in one process).
    ranks: Option<usize>,
    /// Seconds rank 0 spent in the all-to-alls of the transforms (empty in one process).
    exchange_seconds: Option<f64>,
    /// --hardness H (empty for the hard wall).
    hardness: Option<f64>,
    /// Nodes at the hardness over all nodes (empty for the hard wall).
    plastic_fraction: Option<f64>,
    /// --adhesion: exp or dugdale (empty without adhesion), its W and ρ.
    adhesion: Option<&'static str>,
    work: Option<f64>,
    range: Option<f64>,
    /// Nodes of the attractive zone over all nodes (empty without adhesion).
    attractive_fraction: Option<f64>,
}

/// The kernel as the sidecar records it: its name and parameters.
fn kernel_json(kernel: Kernel) -> serde_json::Value {
    match kernel {
        Kernel::Continuum => json!({ "name": "continuum" }),
        Kernel::Lattice { spacing } => json!({ "name": "lattice", "spacing": spacing }),
        Kernel::Layer { thickness, poisson } => {
            json!({ "name": "layer", "thickness": thickness, "poisson": poisson })
        }
    }
}

fn boundary_name(grid: gfmd::grid::Grid) -> &'static str {
    if grid.periodic {
        "periodic"
    } else {
        "free"
    }
}
