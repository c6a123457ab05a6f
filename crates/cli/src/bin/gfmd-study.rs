//! gfmd-study: error against run time, and the stability table (`make error-vs-time`,
//! `make stability`).

use clap::{Parser, Subcommand};
use gfmd::contact::Solver;
use gfmd::elastic::Kernel;
use gfmd::field::{csv_table, write_text};
use gfmd::study::{discretisation, solver_convergence, stability, ErrorRow};
use std::path::PathBuf;

#[derive(Parser)]
#[command(
    name = "gfmd-study",
    version,
    about = "Solver studies: error against run time, stability on stiff and extreme cases"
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
