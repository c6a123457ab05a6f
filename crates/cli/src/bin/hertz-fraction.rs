//! hertz-fraction: the Hertzian and linear regimes of L_c(A_c), their crossover and the share
//! of the real contact area in Hertzian clusters (paper Eqs. 3–5, Fig. 7).

use clap::Parser;
use gfmd::field::{csv_table, write_text};
use gfmd::hertz::{is_cluster, real_area, table_rows, too_few_message, TableOptions};
use gfmd::Error;
use std::path::PathBuf;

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
        let options = TableOptions {
            roughness_ratio: a.roughness_ratio,
            lambda_s: a.lambda_s,
            min_clusters: a.min_clusters,
            bootstrap: a.bootstrap,
            seed: a.seed,
        };
        options.validate()?;
        let output: Vec<_> = a.output.iter().map(|p| gfmd_cli::File::Plain(p)).collect();
        gfmd_cli::check_outputs(&[gfmd_cli::File::Plain(&a.clusters)], &output)?;
        let (areas, loads) = read_table(&a.clusters)?;
        let a_real = real_area(&areas, a.a_real).map_err(|e| e.at(&a.clusters))?;
        let rows = table_rows(&areas, &loads, a_real, &options);
        if rows.is_empty() {
            let why = too_few_message(&areas, &loads, a.min_clusters);
            if !a.allow_too_few {
                return Err(Error::input_at(why, &a.clusters));
            }
            eprintln!(
                "hertz-fraction: warning: {why} ({}); the header only is written",
                a.clusters.display()
            );
        }
        // No fit: the header alone, so that the columns are still named.
        let text = csv_table(&rows)?;
        match &a.output {
            Some(p) if p.as_os_str() != "-" => write_text(p, &text),
            _ => gfmd_cli::print_bytes(text.as_bytes()),
        }
    })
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
        if !is_cluster(area, load) {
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
