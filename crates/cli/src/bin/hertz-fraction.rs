//! hertz-fraction: the Hertzian and linear regimes of L_c(A_c), their crossover and the share
//! of the real contact area in Hertzian clusters (paper Eqs. 3–5, Fig. 7).

use clap::Parser;
use gfmd::field::{csv_table, find_band, read_sidecar, write_text};
use gfmd::hertz::{is_cluster, real_area, table_rows, too_few_message, TableOptions};
use gfmd::Error;
use std::path::{Path, PathBuf};

/// Fit L_c = α A_c^{3/2} on the small clusters and L_c = β A_c on the large ones, and report
/// the crossover A_c* and the Hertzian share Σ_{A_c < A_c*} A_c / A_real by four estimators,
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
///   eq4: no fit; A_c* is the threshold of the paper's Eq. 4 as the paper writes it,
///   "A_c*/A_real (q_s/q_l)² ∼ c" "with c being a constant such that c ≈ 2", i.e.
///   A_c* = c A_real (q_l/q_s)² with c = 2 (--eq4-c); the two laws are fitted on either side
///   of it. Written when q_s/q_l is known: --roughness-ratio, or --band-of a field whose
///   sidecar records the band (q_l, q_s) of its surface.
///
/// Each with a 95 % bootstrap interval (ci_low, ci_high for the share; a_star_ci_low,
/// a_star_ci_high; resampling clusters, --bootstrap times, seeded by --seed), c =
/// (A_c*/A_real)(q_s/q_l)² (paper Eq. 4) with q_s/q_l, A_c*/λ_s² with --lambda-s, and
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
    /// Roughness ratio q_s/q_l, for c of Eq. 4 and the eq4 estimator.
    #[arg(long)]
    roughness_ratio: Option<f64>,
    /// q_s/q_l from the band (q_l, q_s) in this field's sidecar: the surface gen-surface wrote,
    /// or a field made from it (the run's pressure.npy, labels.npy). With --roughness-ratio as
    /// well, the two must agree.
    #[arg(long, value_name = "FIELD.npy")]
    band_of: Option<PathBuf>,
    /// c of the eq4 estimator's threshold A_c* = c A_real (q_l/q_s)² (paper Eq. 4: "c ≈ 2");
    /// positive; needs q_s/q_l [default: 2].
    #[arg(long, value_name = "C")]
    eq4_c: Option<f64>,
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
            roughness_ratio: roughness_ratio(a.roughness_ratio, a.band_of.as_deref())?,
            lambda_s: a.lambda_s,
            min_clusters: a.min_clusters,
            bootstrap: a.bootstrap,
            seed: a.seed,
            eq4_c: a.eq4_c,
        };
        options.validate()?;
        let output: Vec<_> = a.output.iter().map(|p| gfmd_cli::File::Plain(p)).collect();
        let mut inputs = vec![gfmd_cli::File::Plain(&a.clusters)];
        inputs.extend(a.band_of.as_deref().map(gfmd_cli::File::Field));
        gfmd_cli::check_outputs(&inputs, &output)?;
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

/// q_s/q_l as given, or from the band a field's sidecar records; both must agree.
fn roughness_ratio(given: Option<f64>, band_of: Option<&Path>) -> gfmd::Result<Option<f64>> {
    let Some(field) = band_of else { return Ok(given) };
    let side = gfmd::field::sidecar_path(field);
    if !side.exists() {
        return Err(Error::input_at(
            format!("no sidecar {} to read the band from: give --roughness-ratio", side.display()),
            field,
        ));
    }
    let (ql, qs) = find_band(&read_sidecar(field)?)
        .filter(|(ql, qs)| *ql > 0.0 && ql.is_finite() && qs.is_finite())
        .ok_or_else(|| {
            Error::input_at("its sidecar records no band (q_l, q_s): give --roughness-ratio", field)
        })?;
    let recorded = qs / ql;
    match given {
        Some(r) if (r - recorded).abs() > 1e-9 * recorded.abs() => Err(Error::input_at(
            format!("its band gives q_s/q_l = {recorded}, but --roughness-ratio is {r}"),
            field,
        )),
        _ => Ok(Some(recorded)),
    }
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
