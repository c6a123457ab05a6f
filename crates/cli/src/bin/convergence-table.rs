//! convergence-table: one surface at several resolutions, tabulated against q_a/q_s.

use clap::Parser;
use gfmd::field::{stage_text, Commit};
use gfmd::refinement::{refinement_tables, RunDir, SmallP};
use gfmd::Error;
use gfmd_cli::{key_and_path, File, KeyEnd};
use std::ffi::{OsStr, OsString};
use std::path::PathBuf;

/// Convergence under refinement: reads runs of one surface per seed solved at several
/// resolutions q_a/q_s (given as RATIO:SEED=RUN, RUN a folder with summary.csv, totals.csv,
/// hertz.csv and pressure-dist-pc.csv, the last from `cluster-stats --pressure-dist
/// --pressure-unit contact` with the same bins for every run) and writes, per run (--per-seed)
/// and as mean, standard error and 95 % interval over the seeds per q_a/q_s (-o): A/A0, κ,
/// contacts per area, the Hertzian share of each estimator, P(p) in its first bin, the share of
/// the real area below --below p_c, P(0) and the slope of a straight line fitted to P(p) below
/// --fit-to p_c, and the L1 distance ∫|P − P_coarser| dp to the next coarser resolution of the
/// same seed. --pressure-dist writes the mean P(p) per q_a/q_s; --settled, per quantity, the
/// q_a/q_s from which every refinement changes the mean by less than the half-width of its 95 %
/// interval at the finer resolution.
#[derive(Parser)]
#[command(name = "convergence-table", version)]
struct Args {
    /// Runs as RATIO:SEED=RUN (RATIO = q_a/q_s).
    #[arg(required = true)]
    runs: Vec<OsString>,
    /// Share of the real area below this pressure, in units of the mean contact pressure p_c.
    #[arg(long, default_value_t = 0.1)]
    below: f64,
    /// P(p) = P(0) + s·p is fitted to the bins below this pressure (units of p_c).
    #[arg(long, default_value_t = 0.2)]
    fit_to: f64,
    /// Mean and interval over the seeds per q_a/q_s (CSV).
    #[arg(short, long)]
    output: PathBuf,
    /// One row per run (CSV).
    #[arg(long)]
    per_seed: Option<PathBuf>,
    /// Mean P(p) per q_a/q_s (CSV).
    #[arg(long)]
    pressure_dist: Option<PathBuf>,
    /// Where each quantity stops changing (CSV).
    #[arg(long)]
    settled: Option<PathBuf>,
}

fn run_dir(arg: &OsStr) -> gfmd::Result<RunDir> {
    let bad =
        || Error::input(format!("give runs as RATIO:SEED=RUN, got {:?}", arg.to_string_lossy()));
    let (key, dir) = key_and_path(arg, KeyEnd::First).ok_or_else(bad)?;
    let (ratio, seed) = key.split_once(':').ok_or_else(bad)?;
    let ratio: f64 = ratio.parse().map_err(|_| bad())?;
    if !(ratio > 0.0 && ratio.is_finite()) || seed.is_empty() || dir.as_os_str().is_empty() {
        return Err(bad());
    }
    Ok(RunDir { ratio, seed: seed.to_string(), dir })
}

fn main() -> std::process::ExitCode {
    gfmd_cli::run("convergence-table", || {
        let a = gfmd_cli::parse::<Args>();
        let runs: Vec<RunDir> = a.runs.iter().map(|r| run_dir(r)).collect::<gfmd::Result<_>>()?;
        // One run folder under two seeds or resolutions would count as two runs.
        gfmd_cli::refuse_repeated_inputs("run folder", runs.iter().map(|r| r.dir.as_path()))?;
        let optional = [
            ("--per-seed", &a.per_seed),
            ("--pressure-dist", &a.pressure_dist),
            ("--settled", &a.settled),
        ];
        let outputs: Vec<File> = std::iter::once(File::Flag("-o", &a.output))
            .chain(optional.iter().filter_map(|(f, p)| p.as_deref().map(|p| File::Flag(f, p))))
            .collect();
        gfmd_cli::check_outputs(&[], &outputs)?;
        for (name, v) in [("--below", a.below), ("--fit-to", a.fit_to)] {
            if !(v > 0.0 && v.is_finite()) {
                return Err(Error::input(format!("{name} must be positive and finite, got {v}")));
            }
        }
        let tables = refinement_tables(&runs, SmallP { below: a.below, fit_to: a.fit_to })?;
        let mut commit = Commit::new();
        stage_text(&mut commit, &a.output, &tables.ensemble)?;
        let optional = [
            (&a.per_seed, &tables.per_seed),
            (&a.pressure_dist, &tables.pressure_dist),
            (&a.settled, &tables.settled),
        ];
        for (path, text) in optional {
            if let Some(p) = path {
                stage_text(&mut commit, p, text)?;
            }
        }
        commit.finish()
    })
}
