//! gfmd-study: error against run time, and the stability table (`make error-vs-time`,
//! `make stability`); the analytic curves of adhesive contact and a sphere's path in their
//! units (`make adhesion`).

use clap::ValueEnum;
use clap::{Parser, Subcommand};
use gfmd::adhesion_theory::{
    paraboloid, pull_off_table, reduce_path, sphere_curve, Branch, Sphere, SphereModel,
};
use gfmd::contact::Solver;
use gfmd::elastic::Kernel;
use gfmd::field::{csv_table, write_field, write_text, Field, Sidecar};
use gfmd::study::{discretisation, solver_convergence, stability, ErrorRow};
use std::path::PathBuf;

#[derive(Parser)]
#[command(
    name = "gfmd-study",
    version,
    about = "Solver studies: error against run time, stability on stiff and extreme cases; \
             the analytic references of adhesive contact"
)]
struct Args {
    /// The solid of every solve: continuum, the half-space; lattice, the semi-infinite
    /// simple-cubic lattice of the paper's sheet (lattice units) [default: continuum].
    #[arg(long, global = true, value_name = "continuum|lattice")]
    kernel: Option<String>,
    #[command(subcommand)]
    study: Study,
}

#[derive(Subcommand)]
enum Study {
    /// Every solver to tolerances 1e-2 … 1e-10 on two grids against a cg reference at 1e-13,
    /// and one surface on grids coarsened by 1, 2, 4, 8, 16 against the finest. CSV columns:
    /// kind, solver, n, qa_over_qs, tol, iterations, seconds, residual, area_error,
    /// pressure_error (convergence: relative L2 of p; discretisation: L1 distance of P(p/p̄)).
    ErrorVsTime {
        /// The two grids of the convergence study.
        #[arg(long, num_args = 1.., default_values_t = [256, 1024])]
        n: Vec<usize>,
        /// Finest grid of the discretisation study (q_s = 16).
        #[arg(long, default_value_t = 1024)]
        finest: usize,
        /// The CSV table to write.
        #[arg(short, long)]
        output: PathBuf,
    },
    /// Every stability case with every solver on grids of about N²; the table is printed and
    /// written. Exit 1 if any case fails its check.
    Stability {
        /// Grid size of the cases (the awkward grids are made from it: N², (N−1)², N×N/4, …).
        #[arg(long, default_value_t = 128)]
        n: usize,
        /// The CSV table to write.
        #[arg(short, long)]
        output: PathBuf,
    },
    /// A paraboloid apex up, h = −r²/(2R), apex (h = 0) on node (N/2, N/2), lattice units,
    /// periodic: the sphere of `make adhesion` as a surface for gfmd-relax.
    Paraboloid {
        /// Grid size N (N × N nodes).
        #[arg(long)]
        n: usize,
        /// Radius R.
        #[arg(long)]
        radius: f64,
        /// The surface to write (.npy with its sidecar).
        #[arg(short, long)]
        output: PathBuf,
    },
    /// A sphere's force–approach curve by a theory, in Maugis' reduced units (K = 4E'/3):
    /// contact radius A = a/(πWR²/K)^{1/3}, force P̄ = F/(πWR), approach
    /// Δ = δ/(π²W²R/K²)^{1/3}. CSV columns: contact_radius, force, approach, zone_ratio (c/a),
    /// branch (stable where Δ grows with A, the branch an approach-controlled path follows).
    AdhesionTheory {
        /// The theory.
        #[arg(long, value_enum)]
        model: ModelArg,
        /// Maugis' parameter λ = 2σ0 (R/(πWK²))^{1/3} (maugis-dugdale only).
        #[arg(long)]
        lambda: Option<f64>,
        /// Largest reduced contact radius A of the curve.
        #[arg(long, default_value_t = 2.0)]
        radius_max: f64,
        /// Points of the curve (A = A_max (i/points)², i = 1 … points).
        #[arg(long, default_value_t = 400)]
        points: usize,
        /// stable: only the points an approach-controlled path can follow; all: every point.
        #[arg(long, value_enum, default_value_t = BranchArg::Stable)]
        branch: BranchArg,
        /// The CSV table to write.
        #[arg(short, long)]
        output: PathBuf,
    },
    /// The Maugis–Dugdale pull-off force under load control against λ, in units of πWR
    /// (JKR: −1.5, DMT: −2). CSV columns: lambda, force, contact_radius, approach (reduced).
    AdhesionPullOff {
        /// The parameters λ, comma separated.
        #[arg(long, value_delimiter = ',', required = true)]
        lambda: Vec<f64>,
        /// The CSV table to write.
        #[arg(short, long)]
        output: PathBuf,
    },
    /// A sphere's approach path (gfmd-relax's path.csv, solved on a square periodic cell) in
    /// Maugis' reduced units of the isolated sphere: CSV columns step, approach (Δ of the
    /// isolated sphere: the cell's approach plus 3.9002649 F/(πE'L), the periodic images'
    /// displacement), force (P̄ = mean_pressure × L² / (πWR)), branch (loading, unloading, hold:
    /// the sign of the step's change in approach).
    AdhesionReduce {
        /// The path table (columns approach and mean_pressure at least).
        path: PathBuf,
        /// Radius R of the sphere h = r²/(2R).
        #[arg(long)]
        radius: f64,
        /// Work of adhesion W.
        #[arg(long)]
        work: f64,
        /// Effective modulus E' [default: 8/3, lattice units].
        #[arg(long, default_value_t = gfmd::elastic::LATTICE_MODULUS)]
        modulus: f64,
        /// Side L of the square periodic cell (N on a lattice of a = 1).
        #[arg(long)]
        cell: f64,
        /// The CSV table to write.
        #[arg(short, long)]
        output: PathBuf,
    },
}

#[derive(Clone, Copy, ValueEnum)]
enum ModelArg {
    Hertz,
    Jkr,
    Dmt,
    MaugisDugdale,
}

#[derive(Clone, Copy, ValueEnum)]
enum BranchArg {
    Stable,
    All,
}

fn main() -> std::process::ExitCode {
    gfmd_cli::run("gfmd-study", || {
        let args = gfmd_cli::parse::<Args>();
        let kernel = match args.kernel.as_deref() {
            Some("lattice") => Kernel::Lattice { spacing: 1.0 },
            Some("continuum") | None => Kernel::Continuum,
            Some(other) => {
                return Err(gfmd::Error::input(format!(
                    "--kernel: unknown kernel '{other}' (known: continuum, lattice)"
                )))
            }
        };
        study(args.study, kernel)
    })
}

fn study(study: Study, kernel: Kernel) -> gfmd::Result<()> {
    match study {
        Study::AdhesionTheory { model, lambda, radius_max, points, branch, output } => {
            let model = match (model, lambda) {
                (ModelArg::MaugisDugdale, Some(l)) => SphereModel::MaugisDugdale(l),
                (ModelArg::MaugisDugdale, None) => {
                    return Err(gfmd::Error::input("--model maugis-dugdale needs --lambda"))
                }
                (_, Some(_)) => {
                    return Err(gfmd::Error::input("--lambda applies to maugis-dugdale only"))
                }
                (ModelArg::Hertz, None) => SphereModel::Hertz,
                (ModelArg::Jkr, None) => SphereModel::Jkr,
                (ModelArg::Dmt, None) => SphereModel::Dmt,
            };
            let branch = match branch {
                BranchArg::Stable => Branch::Stable,
                BranchArg::All => Branch::All,
            };
            write_text(&output, &csv_table(&sphere_curve(model, radius_max, points, branch)?)?)
        }
        Study::Paraboloid { n, radius, output } => {
            let mut meta = Sidecar::lattice(n, n);
            meta.record(
                "gfmd-study",
                serde_json::json!({ "paraboloid": { "n": n, "radius": radius } }),
            );
            write_field(&output, &Field::new(paraboloid(n, n, radius)?, meta))
        }
        Study::AdhesionPullOff { lambda, output } => {
            write_text(&output, &csv_table(&pull_off_table(&lambda)?)?)
        }
        Study::AdhesionReduce { path, radius, work, modulus, cell, output } => {
            for (name, v) in
                [("--radius", radius), ("--work", work), ("--modulus", modulus), ("--cell", cell)]
            {
                if v.is_nan() || v <= 0.0 || v.is_infinite() {
                    return Err(gfmd::Error::input(format!(
                        "{name} must be positive and finite, got {v}"
                    )));
                }
            }
            let sphere = Sphere { radius, modulus, work };
            let steps = read_path(&path)?;
            write_text(&output, &csv_table(&reduce_path(&sphere, cell, &steps))?)
        }
        Study::ErrorVsTime { n, finest, output } => {
            let tolerances = [1e-2, 1e-4, 1e-6, 1e-8, 1e-10];
            let mut rows: Vec<ErrorRow> = Vec::new();
            for &size in &n {
                rows.extend(solver_convergence(size, &tolerances, &Solver::ALL, kernel)?);
            }
            let ks: Vec<usize> =
                [1, 2, 4, 8, 16].into_iter().filter(|k| finest / k >= 32).collect();
            rows.extend(discretisation(finest, 16.0, &ks, 1e-8, kernel)?);
            write_text(&output, &csv_table(&rows)?)
        }
        Study::Stability { n, output } => {
            if n < 16 {
                return Err(gfmd::Error::input("--n must be at least 16"));
            }
            let rows = stability(n, &Solver::ALL, kernel)?;
            let text = csv_table(&rows)?;
            gfmd_cli::print_bytes(text.as_bytes())?;
            write_text(&output, &text)?;
            let failed = rows.iter().filter(|r| !r.passed).count();
            if failed > 0 {
                return Err(gfmd::Error::Failed(format!(
                    "{failed} of {} stability cases failed",
                    rows.len()
                )));
            }
            Ok(())
        }
    }
}

/// The (approach, mean_pressure) of each row of a path table.
fn read_path(path: &std::path::Path) -> gfmd::Result<Vec<(f64, f64)>> {
    let bad = |what: String| gfmd::Error::input_at(what, path);
    let file = std::fs::File::open(path).map_err(|e| gfmd::Error::io("cannot read", path, e))?;
    let mut rdr = csv::Reader::from_reader(file);
    let headers = rdr.headers().map_err(|e| bad(e.to_string()))?.clone();
    let col = |name: &str| {
        headers.iter().position(|h| h == name).ok_or_else(|| bad(format!("no column '{name}'")))
    };
    let (ia, ip) = (col("approach")?, col("mean_pressure")?);
    let mut steps = Vec::new();
    for (i, rec) in rdr.records().enumerate() {
        let rec = rec.map_err(|e| bad(e.to_string()))?;
        let num = |k: usize| {
            rec.get(k)
                .and_then(|v| v.trim().parse::<f64>().ok())
                .filter(|v| v.is_finite())
                .ok_or_else(|| {
                    bad(format!("row {}: not a finite number in '{}'", i + 2, &headers[k]))
                })
        };
        steps.push((num(ia)?, num(ip)?));
    }
    if steps.is_empty() {
        return Err(bad("the path table has no rows".into()));
    }
    Ok(steps)
}
