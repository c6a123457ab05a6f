//! Studies of the solvers themselves: error against run time, and stability on stiff and
//! extreme cases. Each returns table rows; the binaries write and plot them.

use crate::contact::{solve, Control, Interface, Options, Problem, Solution, Solver};
use crate::elastic::{self, Grid, Kernel, Solid};
use crate::error::Result;
use crate::stats::linear_histogram;
use crate::surface::{generate, Normalisation, SurfaceSpec};

const E_LATTICE: f64 = elastic::LATTICE_MODULUS;

fn surface(n: usize, ny: usize, hurst: f64, qs: f64, slope: f64, seed: u64) -> Result<Vec<f64>> {
    let spec = SurfaceSpec {
        nx: n,
        ny,
        hurst,
        ql: 1.0,
        qs,
        normalisation: Normalisation::RmsSlope(slope),
        seed,
    };
    Ok(generate(&spec)?.into_raw_vec_and_offset().0)
}

fn periodic(
    heights: &[f64],
    nx: usize,
    ny: usize,
    d: f64,
    solid: Solid,
    control: Control,
) -> Problem<'_> {
    Problem {
        heights,
        grid: Grid { nx, ny, dx: d, dy: d, periodic: true },
        solid,
        control,
        interface: Interface::HardWall,
    }
}

/// One row of `figures/error-vs-time.csv` (written with [`crate::field::csv_table`]).
#[derive(Clone, Debug, Default, serde::Serialize)]
pub struct ErrorRow {
    /// "convergence" (one grid, solvers to increasing tolerance) or "discretisation".
    pub kind: &'static str,
    /// Solver name ([`Solver::name`]); the discretisation rows are all labelled "cg".
    pub solver: &'static str,
    /// Grid side N (N × N nodes).
    pub n: usize,
    /// Discretization ratio q_a/q_s = N/q_s (q_s in units of 2π/L).
    pub qa_over_qs: f64,
    /// Tolerance the solve was run to (on the residual of [`crate::contact`]).
    pub tol: f64,
    /// Iterations the solve took.
    pub iterations: usize,
    /// Wall-clock time of the solve, in seconds.
    pub seconds: f64,
    /// Residual the solve reached ([`crate::contact::evaluate`]).
    pub residual: f64,
    /// |A − A_ref| / A_ref.
    pub area_error: f64,
    /// convergence: ‖p − p_ref‖₂/‖p_ref‖₂; discretisation: ∫|P(p/p̄) − P_ref(p/p̄)| d(p/p̄).
    pub pressure_error: f64,
}

/// Every solver on one self-affine problem (H = 0.3, q_s = n/64, p̄ = 0.002), run to each of
/// `tolerances`, against a reference solved to 1e-13 by the default solver (bccg); the solid
/// is E' = 8/3 with `kernel`.
pub fn solver_convergence(
    n: usize,
    tolerances: &[f64],
    solvers: &[Solver],
    kernel: Kernel,
) -> Result<Vec<ErrorRow>> {
    let qs = (n as f64 / 64.0).max(4.0);
    let h = surface(n, n, 0.3, qs, 0.031, 1)?;
    let problem =
        periodic(&h, n, n, 1.0, Solid { modulus: E_LATTICE, kernel }, Control::Pressure(0.002));
    let reference =
        solve(&problem, &Options { tol: 1e-13, max_iter: 20_000, ..Default::default() })?;
    let norm = l2(&reference.pressure);
    let mut rows = Vec::new();
    for &solver in solvers {
        for &tol in tolerances {
            let sol = solve(&problem, &Options { solver, tol, ..Default::default() })?;
            let diff: Vec<f64> =
                sol.pressure.iter().zip(&reference.pressure).map(|(a, b)| a - b).collect();
            rows.push(ErrorRow {
                kind: "convergence",
                solver: solver.name(),
                n,
                qa_over_qs: n as f64 / qs,
                tol,
                iterations: sol.iterations,
                seconds: sol.seconds,
                residual: sol.residual,
                area_error: rel(sol.area_fraction, reference.area_fraction),
                pressure_error: l2(&diff) / norm,
            });
        }
    }
    Ok(rows)
}

/// One physical surface (band q_l = 1 … q_s in units of 2π/L) sampled on grids n_max/k for each
/// k in `coarsening` (exact for a band-limited surface while q_s < n_max/(2k)), solved by the
/// default solver (bccg) at `tol`, the solid E' = 8/3 with `kernel`; errors against the finest
/// grid.
pub fn discretisation(
    n_max: usize,
    qs: f64,
    coarsening: &[usize],
    tol: f64,
    kernel: Kernel,
) -> Result<Vec<ErrorRow>> {
    let fine = surface(n_max, n_max, 0.3, qs, 0.031, 1)?;
    let p_mean = 0.002;
    let mut solved: Vec<(usize, Solution)> = Vec::new();
    let mut ks: Vec<usize> = coarsening.to_vec();
    ks.sort_unstable();
    ks.dedup();
    for &k in &ks {
        let n = n_max / k;
        let h: Vec<f64> = (0..n * n).map(|i| fine[(i / n) * k * n_max + (i % n) * k]).collect();
        // The spacing is k: the same physical surface and modulus on a coarser grid.
        let problem = periodic(
            &h,
            n,
            n,
            k as f64,
            Solid { modulus: E_LATTICE, kernel },
            Control::Pressure(p_mean),
        );
        solved.push((k, solve(&problem, &Options { tol, ..Default::default() })?));
    }
    let reference = &solved[0].1;
    let p_max = reference.pressure.iter().cloned().fold(0.0, f64::max) / p_mean;
    let histogram = |s: &Solution| {
        let contact: Vec<f64> =
            s.pressure.iter().filter(|p| **p > 0.0).map(|p| p / p_mean).collect();
        linear_histogram(&contact, 40, 0.0, p_max)
    };
    let ref_hist = histogram(reference);
    Ok(solved
        .iter()
        .map(|(k, s)| {
            let hist = histogram(s);
            let distance: f64 = hist
                .iter()
                .zip(&ref_hist)
                .map(|(a, b)| (a.density - b.density).abs() * (a.hi - a.lo))
                .sum();
            let n = n_max / k;
            ErrorRow {
                kind: "discretisation",
                solver: Options::default().solver.name(),
                n,
                qa_over_qs: n as f64 / qs,
                tol,
                iterations: s.iterations,
                seconds: s.seconds,
                residual: s.residual,
                area_error: rel(s.area_fraction, reference.area_fraction),
                pressure_error: distance,
            }
        })
        .collect())
}

fn l2(v: &[f64]) -> f64 {
    v.iter().map(|x| x * x).sum::<f64>().sqrt()
}

fn rel(a: f64, b: f64) -> f64 {
    ((a - b) / b).abs()
}

/// One row of `figures/stability.csv` (written with [`crate::field::csv_table`]; `time_step`
/// is empty for the solvers that have none).
#[derive(Clone, Debug, Default, serde::Serialize)]
pub struct StabilityRow {
    /// What is tested, e.g. "hurst 0.05", "single spike", "grid 1023x1023".
    pub case: String,
    /// Solver name ([`Solver::name`]).
    pub solver: &'static str,
    /// Grid columns.
    pub nx: usize,
    /// Grid rows.
    pub ny: usize,
    /// Whether the solve reached its tolerance (written "yes"/"no"); false if it was refused.
    #[serde(serialize_with = "yes_no")]
    pub converged: bool,
    /// Iterations the solve took (0 if refused).
    pub iterations: usize,
    /// Residual reached ([`crate::contact::evaluate`]); NaN if the solve was refused.
    pub residual: f64,
    /// Wall-clock time of the solve, in seconds.
    pub seconds: f64,
    /// Time step of `gfmd` and `fire` ([`Solution::time_step`]); empty for `cg` and `bccg`.
    pub time_step: Option<f64>,
    /// What makes the case pass.
    pub check: String,
    /// Whether the case met `check` (written "pass"/"FAIL").
    #[serde(serialize_with = "pass_fail")]
    pub passed: bool,
    /// FNV-1a (64 bit) of the pressure field's bytes, to tell two builds' results apart
    /// without keeping the fields; empty where the solve was refused.
    pub pressure_checksum: String,
}

/// FNV-1a over the little-endian bytes of the values.
fn checksum(values: &[f64]) -> String {
    let hash = values
        .iter()
        .flat_map(|v| v.to_le_bytes())
        .fold(0xcbf2_9ce4_8422_2325u64, |h, b| (h ^ u64::from(b)).wrapping_mul(0x0100_0000_01b3));
    format!("{hash:016x}")
}

fn yes_no<S: serde::Serializer>(v: &bool, s: S) -> std::result::Result<S::Ok, S::Error> {
    s.serialize_str(if *v { "yes" } else { "no" })
}

fn pass_fail<S: serde::Serializer>(v: &bool, s: S) -> std::result::Result<S::Ok, S::Error> {
    s.serialize_str(if *v { "pass" } else { "FAIL" })
}

/// The outcome of one solve, judged.
fn judged(
    case: &str,
    solver: Solver,
    problem: &Problem,
    opts: &Options,
    check: &str,
    extra: impl Fn(&Solution) -> bool,
) -> StabilityRow {
    let g = problem.grid;
    let base = StabilityRow {
        case: case.to_string(),
        solver: solver.name(),
        nx: g.nx,
        ny: g.ny,
        converged: false,
        iterations: 0,
        residual: f64::NAN,
        seconds: 0.0,
        time_step: None,
        check: check.to_string(),
        passed: false,
        pressure_checksum: String::new(),
    };
    match solve(problem, opts) {
        Err(e) => StabilityRow { check: format!("{check}; refused: {e}"), ..base },
        Ok(s) => {
            let finite =
                s.pressure.iter().all(|p| p.is_finite() && *p >= 0.0) && s.residual.is_finite();
            let passed = finite && s.converged && extra(&s);
            StabilityRow {
                converged: s.converged,
                iterations: s.iterations,
                residual: s.residual,
                seconds: s.seconds,
                time_step: s.time_step,
                passed,
                pressure_checksum: checksum(&s.pressure),
                ..base
            }
        }
    }
}

/// The pressure above which the whole surface is in contact: with u = h everywhere the
/// pressure is K h + p̄, non-negative once p̄ ≥ −min(K h).
pub fn full_contact_pressure(h: &[f64], grid: Grid, solid: Solid) -> f64 {
    let mut k = elastic::stiffness(grid, solid);
    let mut kh = vec![0.0; h.len()];
    k.apply(h, &mut kh);
    -kh.iter().cloned().fold(f64::INFINITY, f64::min)
}

/// Every stability case with every solver on grids of about n² (n ≥ 16); the awkward grid
/// sizes are the full 1000², 1023², 1024×256 from n = 128 on; every solid has `kernel`.
pub fn stability(n: usize, solvers: &[Solver], kernel: Kernel) -> Result<Vec<StabilityRow>> {
    let qs = (n as f64 / 8.0).max(2.0);
    let mut cases = StabilityCases { n, qs, solvers, kernel, rows: Vec::new() };
    cases.roughness()?;
    cases.single_contacts()?;
    let rough = surface(n, n, 0.5, qs, 0.031, 5)?;
    cases.loads(&rough);
    cases.scalings(&rough)?;
    cases.grid_sizes()?;
    cases.limits(&rough)?;
    Ok(cases.rows)
}

/// Tolerance of the stability cases (except "tol 1e-14").
const STABILITY_TOL: f64 = 1e-8;
/// Iteration limit of the stability cases (except "tol 1e-14").
const STABILITY_MAX_ITER: usize = 200_000;
/// The load of the cases that do not choose their own.
const STABILITY_LOAD: Control = Control::Pressure(0.002);
/// The check of the cases that only need to converge.
const CONVERGED: &str = "converged, finite, p >= 0";

/// The stability cases on grids of about n², one family a method, and the rows so far (in
/// table order: case by case, each with every solver in turn).
struct StabilityCases<'a> {
    n: usize,
    /// Short-wavelength cut-off of the rough surfaces, in units of 2π/L.
    qs: f64,
    solvers: &'a [Solver],
    /// The kernel of every case's solid.
    kernel: Kernel,
    rows: Vec<StabilityRow>,
}

impl StabilityCases<'_> {
    /// The solid of modulus E' with the cases' kernel.
    fn solid(&self, modulus: f64) -> Solid {
        Solid { modulus, kernel: self.kernel }
    }

    /// The options of every case but "tol 1e-14".
    fn opts(solver: Solver) -> Options<'static> {
        Options { solver, tol: STABILITY_TOL, max_iter: STABILITY_MAX_ITER, ..Default::default() }
    }

    /// One case with every solver: a row each, judged by `check` and `extra`.
    fn each_solver(
        &mut self,
        case: &str,
        problem: &Problem,
        check: &str,
        extra: impl Fn(&Solution) -> bool,
    ) {
        for &s in self.solvers {
            self.rows.push(judged(case, s, problem, &Self::opts(s), check, &extra));
        }
    }

    /// Hurst exponents at and near the ends of [0, 1], and rms slopes far from the paper's.
    fn roughness(&mut self) -> Result<()> {
        let (n, qs) = (self.n, self.qs);
        for &hurst in &[0.0, 0.05, 0.95, 1.0] {
            let h = surface(n, n, hurst, qs, 0.031, 3)?;
            let problem = periodic(&h, n, n, 1.0, self.solid(E_LATTICE), STABILITY_LOAD);
            self.each_solver(&format!("hurst {hurst}"), &problem, CONVERGED, |_| true);
        }
        for &slope in &[1e-4, 0.5] {
            let h = surface(n, n, 0.5, qs, slope, 3)?;
            // The same area fraction needs a pressure proportional to the slope.
            let p = Control::Pressure(0.002 * slope / 0.031);
            let problem = periodic(&h, n, n, 1.0, self.solid(E_LATTICE), p);
            self.each_solver(&format!("rms slope {slope}"), &problem, CONVERGED, |_| true);
        }
        Ok(())
    }

    /// Contact sets known in advance: a flat surface (full contact), a single spike and a
    /// rough surface whose highest node is raised (one node in contact).
    fn single_contacts(&mut self) -> Result<()> {
        let (n, qs) = (self.n, self.qs);
        let flat = vec![0.0; n * n];
        self.each_solver(
            "flat surface",
            &periodic(&flat, n, n, 1.0, self.solid(E_LATTICE), STABILITY_LOAD),
            "full contact, uniform pressure",
            |sol| {
                sol.contact_nodes == n * n
                    && sol.pressure.iter().all(|p| (p / 0.002 - 1.0).abs() < 1e-12)
            },
        );
        let mut spike = vec![0.0; n * n];
        spike[(n / 2) * n + n / 3] = 1.0;
        self.each_solver(
            "single spike",
            &periodic(&spike, n, n, 1.0, self.solid(E_LATTICE), Control::Pressure(1e-6)),
            "one node carries the load",
            |sol| sol.contact_nodes == 1,
        );
        // First contact at one node: a rough surface with its highest node raised, the smallest
        // load.
        let mut single = surface(n, n, 0.5, qs, 0.031, 4)?;
        let top = single.iter().cloned().fold(f64::NEG_INFINITY, f64::max);
        single[n + 1] = top + 1.0;
        let grid = Grid::lattice(n, n);
        let p_full = full_contact_pressure(&single, grid, self.solid(E_LATTICE));
        self.each_solver(
            "first contact at one node",
            &periodic(&single, n, n, 1.0, self.solid(E_LATTICE), Control::Pressure(1e-6 * p_full)),
            "one node in contact, no NaN",
            |sol| sol.contact_nodes == 1,
        );
        Ok(())
    }

    /// Loads from 1e-6 of the full-contact pressure to full contact, on the rough surface.
    fn loads(&mut self, rough: &[f64]) {
        let n = self.n;
        let grid = Grid::lattice(n, n);
        let p_full = full_contact_pressure(rough, grid, self.solid(E_LATTICE));
        for &f in &[1e-6, 1e-3, 0.1, 0.5, 1.001] {
            let check = if f > 1.0 { "full contact: A/A0 = 1" } else { CONVERGED };
            self.each_solver(
                &format!("load {f} of full contact"),
                &periodic(rough, n, n, 1.0, self.solid(E_LATTICE), Control::Pressure(f * p_full)),
                check,
                |sol| f < 1.0 || sol.contact_nodes == n * n,
            );
        }
    }

    /// E' from 1e-6 to 1e9, and heights of magnitude 1e-12 and 1e6, with the load scaled
    /// alike: the same contact area as the rough surface at E' = 8/3 (solved to 1e-10).
    fn scalings(&mut self, rough: &[f64]) -> Result<()> {
        let n = self.n;
        let base = solve(
            &periodic(rough, n, n, 1.0, self.solid(E_LATTICE), STABILITY_LOAD),
            &Options { tol: 1e-10, ..Default::default() },
        )?;
        let same_area = |sol: &Solution| {
            (sol.area_fraction - base.area_fraction).abs() <= 1e-9 * base.area_fraction
        };
        for &e in &[1e-6, 1e9] {
            let p = Control::Pressure(0.002 * e / E_LATTICE);
            self.each_solver(
                &format!("modulus {e:e}"),
                &periodic(rough, n, n, 1.0, self.solid(e), p),
                "same area as E' = 8/3 (to 1e-9)",
                same_area,
            );
        }
        for &scale in &[1e-12 / 0.1, 1e6 / 0.1] {
            let hs: Vec<f64> = rough.iter().map(|v| v * scale).collect();
            let p = Control::Pressure(0.002 * scale);
            self.each_solver(
                &format!("heights x{scale:e}"),
                &periodic(&hs, n, n, 1.0, self.solid(E_LATTICE), p),
                "same area as unscaled (to 1e-9)",
                same_area,
            );
        }
        Ok(())
    }

    /// Awkward grid sizes: even non-power-of-two, odd, rectangular. From n = 128 on these are
    /// the full 1000², 1023² and 1024×256; below, the same shapes scaled to n.
    fn grid_sizes(&mut self) -> Result<()> {
        let n = self.n;
        let sizes = if n >= 128 {
            [(1000, 1000), (1023, 1023), (1024, 256)]
        } else {
            let even = (n * 1000 / 1024).max(8) & !1;
            [(even, even), (n - 1, n - 1), (n, n / 4)]
        };
        for &(nx, ny) in &sizes {
            let qsg = (nx.min(ny * nx / nx.max(1)) as f64 / 8.0).max(2.0).min(ny as f64 / 2.0);
            let h = surface(nx, ny, 0.5, qsg, 0.031, 6)?;
            let problem = periodic(&h, nx, ny, 1.0, self.solid(E_LATTICE), STABILITY_LOAD);
            self.each_solver(&format!("grid {nx}x{ny}"), &problem, CONVERGED, |_| true);
        }
        Ok(())
    }

    /// The limits of the solvers on the rough surface: a tolerance at the edge of double
    /// precision (reached, or a clean failure), and gfmd with twice its default time step
    /// (which diverges, and says so).
    fn limits(&mut self, rough: &[f64]) -> Result<()> {
        let n = self.n;
        for &s in self.solvers {
            let problem = periodic(rough, n, n, 1.0, self.solid(E_LATTICE), STABILITY_LOAD);
            let o = Options { solver: s, tol: 1e-14, max_iter: 20_000, ..Default::default() };
            let mut row = judged(
                "tol 1e-14",
                s,
                &problem,
                &o,
                "reached, or stopped with a finite residual",
                |_| true,
            );
            row.passed = row.passed || (!row.converged && row.residual.is_finite());
            self.rows.push(row);
        }
        // The time step of the damped dynamics: the default is stable, twice it diverges (and
        // says so).
        let problem = periodic(rough, n, n, 1.0, self.solid(E_LATTICE), STABILITY_LOAD);
        if self.solvers.contains(&Solver::Gfmd) {
            let o = Options {
                solver: Solver::Gfmd,
                tol: STABILITY_TOL,
                max_iter: STABILITY_MAX_ITER,
                step_factor: 2.0,
                ..Default::default()
            };
            let sol = solve(&problem, &o)?;
            self.rows.push(StabilityRow {
                case: "gfmd with twice the time step".into(),
                solver: "gfmd",
                nx: n,
                ny: n,
                converged: sol.converged,
                iterations: sol.iterations,
                residual: sol.residual,
                seconds: sol.seconds,
                time_step: sol.time_step,
                check: "diverges and reports it".into(),
                passed: !sol.converged
                    && sol.failure.as_deref().is_some_and(|f| f.contains("diverged")),
                pressure_checksum: checksum(&sol.pressure),
            });
        }
        Ok(())
    }
}
