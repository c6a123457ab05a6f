//! hertz-fraction: the Hertzian and linear regimes of L_c(A_c), their crossover and the share
//! of the real contact area in Hertzian clusters (paper Eqs. 3–5, Fig. 7).

use clap::Parser;
use gfmd::field::{csv_table, write_text};
use gfmd::hertz::{bootstrap_interval, hertz_split_by, resolved, Estimator, HertzSplit};
use gfmd::Error;
use std::path::PathBuf;

/// The largest --bootstrap: its run time grows with resamples × clusters (see --help).
const MAX_BOOTSTRAP: usize = 10_000;

/// Fit L_c = α A_c^{3/2} on the small clusters and L_c = β A_c on the large ones, and report
/// the crossover A_c* and the Hertzian share Σ_{A_c < A_c*} A_c / A_real by three estimators,
/// one CSV row each (column `estimator`):
///
///   cluster: one point per cluster; the clusters sorted by area are split where the total
///   squared error of log L_c under the two laws is least (each side keeping at least
///   --min-clusters); A_c* = (β/α)², where the laws meet.
///
///   binned: the same on one point per logarithmic area bin (5 per decade: the means of log A_c
///   and log L_c), what reading the paper's log–log plot amounts to.
///
///   split: the share below the fitted split of the cluster fit instead of below A_c*.
///
/// Each with a 95 % bootstrap interval (ci_low, ci_high for the share; a_star_ci_low,
/// a_star_ci_high; resampling clusters, --bootstrap times, seeded by --seed), c =
/// (A_c*/A_real)(q_s/q_l)² (paper Eq. 4) with --roughness-ratio, A_c*/λ_s² with --lambda-s, and
/// `resolved`: true when the clusters below A_c* span a decade of area and their free exponent
/// lies within 1.5 ± 0.15. Free exponents fitted on the two ranges are reported too.
#[derive(Parser)]
#[command(name = "hertz-fraction", version)]
struct Args {
    /// Cluster table with columns area and load (cluster-stats output); '-' reads stdin. A
    /// table of its header alone holds no cluster.
    clusters: PathBuf,
    /// Output CSV ('-' or absent: standard output).
    #[arg(short, long)]
    output: Option<PathBuf>,
    /// Real contact area [default: Σ area of the table].
    #[arg(long)]
    a_real: Option<f64>,
    /// Roughness ratio q_s/q_l, for c of Eq. 4.
    #[arg(long)]
    roughness_ratio: Option<f64>,
    /// Shortest wavelength λ_s = L/q_s of the surface, in the table's length unit, for A*/λ_s².
    #[arg(long)]
    lambda_s: Option<f64>,
    /// Fewest clusters on each side of the split (cluster and split estimators).
    #[arg(long, default_value_t = 5)]
    min_clusters: usize,
    /// Bootstrap resamples for the intervals (0: no intervals; at most 10000). Each resample
    /// refits the table: on 20 000 clusters about 4 ms a resample on 2 cores, so 10000 take
    /// about 45 s.
    #[arg(long, default_value_t = 200)]
    bootstrap: usize,
    /// Seed of the bootstrap.
    #[arg(long, default_value_t = 1)]
    seed: u64,
    /// With too few clusters to fit, warn and write the header only (exit 0) instead of failing:
    /// for an ensemble, where a seed without a fit is left out of the mean.
    #[arg(long)]
    allow_too_few: bool,
}

fn main() -> std::process::ExitCode {
    gfmd_cli::run("hertz-fraction", || {
        let a = gfmd_cli::parse::<Args>();
        check_args(&a)?;
        let (areas, loads) = read_table(&a.clusters)?;
        let a_real = real_area(&a, &areas)?;
        let mut rows = Vec::new();
        for estimator in Estimator::ALL {
            let Some(fit) = hertz_split_by(&areas, &loads, a_real, a.min_clusters, estimator)
            else {
                if estimator == Estimator::Cluster {
                    too_few(&a, &areas, &loads)?;
                    break;
                }
                continue;
            };
            rows.push(row_of(&a, estimator, &fit, (&areas, &loads), a_real));
        }
        // No fit: the header alone, so that the columns are still named.
        let text = csv_table(&rows)?;
        match &a.output {
            Some(p) if p.as_os_str() != "-" => write_text(p, &text),
            _ => gfmd_cli::print_bytes(text.as_bytes()),
        }
    })
}

/// Every refusal of the command line, before the table is read.
fn check_args(a: &Args) -> gfmd::Result<()> {
    let output: Vec<_> = a.output.iter().map(|p| gfmd_cli::File::Plain(p)).collect();
    gfmd_cli::check_outputs(&[gfmd_cli::File::Plain(&a.clusters)], &output)?;
    if let Some(r) = a.roughness_ratio {
        if !(r.is_finite() && r >= 1.0) {
            return Err(Error::input(format!(
                "--roughness-ratio is q_s/q_l and must be finite and at least 1, got {r}"
            )));
        }
    }
    if let Some(l) = a.lambda_s.filter(|l| !(*l > 0.0 && l.is_finite())) {
        return Err(Error::input(format!("--lambda-s must be positive and finite, got {l}")));
    }
    if a.bootstrap > MAX_BOOTSTRAP {
        return Err(Error::input(format!(
            "--bootstrap must be at most {MAX_BOOTSTRAP}, got {}",
            a.bootstrap
        )));
    }
    Ok(())
}

/// A_real: --a-real, or the clusters' total area; it holds every cluster (and may hold more,
/// e.g. clusters left out of the table).
fn real_area(a: &Args, areas: &[f64]) -> gfmd::Result<f64> {
    let table_area: f64 = areas.iter().sum();
    let a_real = a.a_real.unwrap_or(table_area);
    // A table of no clusters (its header alone) has no area: it is too few to fit, later.
    let no_clusters = areas.is_empty() && a.a_real.is_none();
    if !(no_clusters || a_real > 0.0 && a_real.is_finite()) {
        return Err(Error::input_at(
            "the real contact area must be positive and finite",
            &a.clusters,
        ));
    }
    if a_real < table_area * (1.0 - 1e-12) {
        return Err(Error::input(format!(
            "--a-real {a_real} is smaller than the clusters' total area {table_area}"
        )));
    }
    Ok(a_real)
}

/// Too few clusters for the cluster estimator: refused, or with --allow-too-few a warning (and
/// the header alone is written).
fn too_few(a: &Args, areas: &[f64], loads: &[f64]) -> gfmd::Result<()> {
    let why = format!(
        "{} clusters with positive area and load: too few to fit two regimes (need {} or more)",
        areas.iter().zip(loads).filter(|(x, y)| **x > 0.0 && **y > 0.0).count(),
        2 * a.min_clusters.max(2)
    );
    if !a.allow_too_few {
        return Err(Error::input_at(why, &a.clusters));
    }
    eprintln!(
        "hertz-fraction: warning: {why} ({}); the header only is written",
        a.clusters.display()
    );
    Ok(())
}

/// The row of one estimator's fit, with its bootstrap intervals.
fn row_of(
    a: &Args,
    estimator: Estimator,
    fit: &HertzSplit,
    (areas, loads): (&[f64], &[f64]),
    a_real: f64,
) -> Row {
    let ci =
        bootstrap_interval(areas, loads, a_real, a.min_clusters, estimator, a.bootstrap, a.seed);
    let finite = |v: f64| v.is_finite().then_some(v);
    Row {
        estimator: estimator.name(),
        a_star: fit.a_star,
        a_star_ci_low: ci.map(|c| c.0 .0),
        a_star_ci_high: ci.map(|c| c.0 .1),
        a_star_over_lambda_s2: a.lambda_s.map(|l| fit.a_star / (l * l)),
        hertz_fraction: fit.hertz_fraction,
        ci_low: ci.map(|c| c.1 .0),
        ci_high: ci.map(|c| c.1 .1),
        c: a.roughness_ratio.map(|r| fit.a_star / a_real * r * r),
        resolved: resolved(fit, areas, loads),
        alpha: fit.alpha,
        beta: fit.beta,
        a_split: fit.a_split,
        n_small: fit.n_small,
        n_large: fit.n_large,
        small_exponent: finite(fit.small_exponent),
        large_exponent: finite(fit.large_exponent),
        a_real,
        rms_log_error: fit.rms_log_error,
    }
}

/// One row of the output per estimator (fields that do not apply are empty).
#[derive(serde::Serialize, Default)]
struct Row {
    estimator: &'static str,
    a_star: f64,
    a_star_ci_low: Option<f64>,
    a_star_ci_high: Option<f64>,
    a_star_over_lambda_s2: Option<f64>,
    hertz_fraction: f64,
    ci_low: Option<f64>,
    ci_high: Option<f64>,
    c: Option<f64>,
    resolved: bool,
    alpha: f64,
    beta: f64,
    a_split: f64,
    n_small: usize,
    n_large: usize,
    small_exponent: Option<f64>,
    large_exponent: Option<f64>,
    a_real: f64,
    rms_log_error: f64,
}

fn read_table(path: &PathBuf) -> gfmd::Result<(Vec<f64>, Vec<f64>)> {
    let reader: Box<dyn std::io::Read> = if path.as_os_str() == "-" {
        Box::new(std::io::stdin())
    } else {
        gfmd::output::note_input(path);
        Box::new(std::fs::File::open(path).map_err(|e| Error::io("cannot open", path, e))?)
    };
    let mut rdr = csv::Reader::from_reader(reader);
    let headers =
        rdr.headers().map_err(|e| Error::input_at(format!("not a CSV table: {e}"), path))?.clone();
    let col = |name: &str| {
        headers
            .iter()
            .position(|h| h.trim() == name)
            .ok_or_else(|| Error::input_at(format!("no '{name}' column"), path))
    };
    let (ia, il) = (col("area")?, col("load")?);
    let (mut areas, mut loads) = (Vec::new(), Vec::new());
    for (line, rec) in rdr.records().enumerate() {
        let rec = rec.map_err(|e| Error::input_at(format!("row {}: {e}", line + 2), path))?;
        let num = |i: usize| {
            rec.get(i).and_then(|s| s.trim().parse::<f64>().ok()).ok_or_else(|| {
                Error::input_at(
                    format!("row {}: '{}' is not a number", line + 2, rec.get(i).unwrap_or("")),
                    path,
                )
            })
        };
        let (area, load) = (num(ia)?, num(il)?);
        // A cluster has a positive area and a non-negative load; anything else would be dropped
        // from the fit but kept in A_real.
        if !(area > 0.0 && area.is_finite() && load >= 0.0 && load.is_finite()) {
            return Err(Error::input_at(
                format!("row {}: a cluster needs a positive finite area and a non-negative finite load, got area {area}, load {load}", line + 2),
                path,
            ));
        }
        areas.push(area);
        loads.push(load);
    }
    Ok((areas, loads))
}
