//! cluster-stats: the per-cluster table and the distributions the figures need.

use clap::Parser;
use gfmd::cluster_tables::{
    area_distribution, cluster_rows, contact_distributions, load_area_table, read_runs, totals,
    PressureBins, PressureUnit,
};
use gfmd::field::{csv_table, stage_text, Commit};
use gfmd::Error;
use gfmd_cli::File;
use std::path::{Path, PathBuf};

/// Per-cluster table (one row per cluster: cluster, nodes, area, load, max_pressure,
/// perimeter, centroid_x, centroid_y, mean_height), and on request the distributions of the
/// paper: load against area averaged over groups of clusters (Fig. 2–3), P(A_c) in logarithmic
/// bins (Figs. 4–5), P(h) of the heights of every contact node with its Gaussian fit (Fig. 6),
/// and P(p) of the contact pressures. Areas are nodes·dx·dy, loads Σ p·dx·dy.
///
/// Several runs (LABELS PRESSURE pairs, e.g. one per seed) pool their clusters and nodes into
/// each distribution; every distribution then also gives, per bin or group, the standard error
/// over the runs (`density_se`: each run's own density in the pooled bins; `load_norm_se`: the
/// scatter of the group's clusters) and `runs`.
#[derive(Parser)]
#[command(name = "cluster-stats", version)]
struct Args {
    /// Cluster labels from hk-label (.npy, uint32) and the pressure field they were made from;
    /// several LABELS PRESSURE pairs pool their runs.
    #[arg(required = true, value_name = "LABELS PRESSURE")]
    runs: Vec<PathBuf>,
    /// Surface heights, for the clusters' mean height and P(h): one per run, in order.
    #[arg(long)]
    heights: Vec<PathBuf>,
    /// Cluster table (CSV; one run only); leave out to write only the distributions asked for.
    #[arg(short, long)]
    output: Option<PathBuf>,
    /// Write load against area averaged over --group clusters sorted by area, with the paper's
    /// normalisation (A_c/A_real and L_c/L times (q_s/q_l)²).
    #[arg(long)]
    load_area: Option<PathBuf>,
    /// Clusters per group of --load-area (consecutive in area).
    #[arg(long, default_value_t = 10)]
    group: usize,
    /// q_l and q_s for the normalisation [default: from the provenance of the pressure field].
    #[arg(long)]
    ql: Option<f64>,
    /// q_s of the normalisation (with --ql), mode numbers in units of 2π/L.
    #[arg(long)]
    qs: Option<f64>,
    /// Write P(A_c) as a probability density in 1/area: logarithmic bins where they are wider
    /// than a node, one node count per bin below (edges halfway between node counts); `area` is
    /// the mean area of the bin's clusters.
    #[arg(long)]
    area_dist: Option<PathBuf>,
    /// Logarithmic bins per decade of area in --area-dist.
    #[arg(long, default_value_t = 5)]
    bins_per_decade: usize,
    /// Write P(h) of contact-node heights (needs --heights), with the Gaussian fit.
    #[arg(long)]
    height_dist: Option<PathBuf>,
    /// Write P(p) of the pressures of the contact nodes: `density` normalised over the contact
    /// nodes (integral 1), `density_nominal` over all nodes (integral A_real/A0, Persson's P(p)).
    #[arg(long)]
    pressure_dist: Option<PathBuf>,
    /// Bins of P(p) span [0, --pressure-max) (pressures beyond are left out) [default: up to the
    /// largest pressure]: fixed bins make the tables of several seeds line up.
    #[arg(long)]
    pressure_max: Option<f64>,
    /// Unit of the pressures of P(p) and of --pressure-max: `field` (the pressure field's), or
    /// `contact`, each run's mean contact pressure p_c = L/A_real, which lines up runs of
    /// different loads and resolutions (`density` is then per p_c).
    #[arg(long, value_enum, default_value_t = Unit::Field)]
    pressure_unit: Unit,
    /// Write one row of totals (one run only): nx, ny, clusters, contact_nodes, real_area,
    /// area_fraction, total_load, mean_pressure, contacts_per_area, mean_contact_area (a
    /// contact is a cluster).
    #[arg(long)]
    summary: Option<PathBuf>,
    /// Linear bins of P(h) and P(p).
    #[arg(long, default_value_t = 40)]
    bins: usize,
}

/// `--pressure-unit`.
#[derive(Clone, Copy, clap::ValueEnum)]
enum Unit {
    Field,
    Contact,
}

/// The runs as (labels, pressure) pairs, once the arguments are known to make sense together:
/// every refusal of the command line, before anything is read.
fn checked_pairs(a: &Args) -> gfmd::Result<Vec<(&Path, &Path)>> {
    if a.runs.len() % 2 != 0 {
        return Err(Error::input(format!(
            "give the runs as LABELS PRESSURE pairs: {} file(s) given, the last ({}) has no partner",
            a.runs.len(), a.runs[a.runs.len() - 1].display()
        )));
    }
    let pairs: Vec<(&Path, &Path)> =
        a.runs.chunks(2).map(|c| (c[0].as_path(), c[1].as_path())).collect();
    if !a.heights.is_empty() && a.heights.len() != pairs.len() {
        return Err(Error::input(format!(
            "give one --heights per run: {} run(s), {} --heights",
            pairs.len(),
            a.heights.len()
        )));
    }
    if pairs.len() > 1 && (a.output.is_some() || a.summary.is_some()) {
        return Err(Error::input(
            "-o and --summary are per-run tables: give one LABELS PRESSURE pair for them",
        ));
    }
    if a.height_dist.is_some() && a.heights.is_empty() {
        return Err(Error::input("--height-dist needs --heights"));
    }
    if a.group == 0 || a.bins == 0 || a.bins_per_decade == 0 {
        return Err(Error::input("--group, --bins and --bins-per-decade must be at least 1"));
    }
    // A histogram is a table to read, not a field: ten million bins is far past any use.
    if a.bins > 10_000_000 || a.bins_per_decade > 10_000_000 {
        return Err(Error::input(format!(
            "--bins and --bins-per-decade must be at most 10000000, got {} and {}",
            a.bins, a.bins_per_decade
        )));
    }
    if a.output.is_none()
        && a.load_area.is_none()
        && a.area_dist.is_none()
        && a.height_dist.is_none()
        && a.pressure_dist.is_none()
        && a.summary.is_none()
    {
        return Err(Error::input("nothing to write: give -o and/or one of --load-area, --area-dist, --height-dist, --pressure-dist, --summary"));
    }
    if let Some(m) = a.pressure_max.filter(|m| !(*m > 0.0 && m.is_finite())) {
        return Err(Error::input(format!("--pressure-max must be positive and finite, got {m}")));
    }
    let inputs: Vec<File> = a.runs.iter().chain(&a.heights).map(|p| File::Field(p)).collect();
    let tables = [
        ("-o", &a.output),
        ("--load-area", &a.load_area),
        ("--area-dist", &a.area_dist),
        ("--height-dist", &a.height_dist),
        ("--pressure-dist", &a.pressure_dist),
        ("--summary", &a.summary),
    ];
    let outputs: Vec<File> =
        tables.iter().filter_map(|(flag, p)| p.as_deref().map(|p| File::Flag(flag, p))).collect();
    gfmd_cli::check_outputs(&inputs, &outputs)?;
    Ok(pairs)
}

fn main() -> std::process::ExitCode {
    gfmd_cli::run("cluster-stats", || {
        let a = gfmd_cli::parse::<Args>();
        let pairs = checked_pairs(&a)?;
        // P(h) and P(p) sweep the fields again: only they keep them open.
        let sweeps = a.height_dist.is_some() || a.pressure_dist.is_some();
        let mut runs = read_runs(&pairs, &a.heights, a.ql.zip(a.qs), sweeps)?;
        // Every table is made (and every refusal made) before the first is written.
        let mut tables: Vec<(&Path, String)> = Vec::new();
        if let Some(path) = &a.output {
            tables.push((path, csv_table(&cluster_rows(&runs[0]))?));
        }
        if let Some(path) = &a.load_area {
            tables.push((path, csv_table(&load_area_table(&runs, a.group))?));
        }
        if let Some(path) = &a.area_dist {
            tables.push((path, csv_table(&area_distribution(&runs, a.bins_per_decade)?)?));
        }
        if sweeps {
            let unit = match a.pressure_unit {
                Unit::Field => PressureUnit::Field,
                Unit::Contact => PressureUnit::MeanContact,
            };
            let pressure = a.pressure_dist.as_ref().map(|_| PressureBins {
                bins: a.bins,
                pressure_max: a.pressure_max,
                unit,
            });
            let height_bins = a.height_dist.as_ref().map(|_| a.bins);
            let made = contact_distributions(&mut runs, height_bins, pressure)?;
            if let (Some(path), Some(rows)) = (&a.height_dist, made.heights) {
                tables.push((path, csv_table(&rows)?));
            }
            if let (Some(path), Some(rows)) = (&a.pressure_dist, made.pressures) {
                tables.push((path, csv_table(&rows)?));
            }
        }
        if let Some(path) = &a.summary {
            tables.push((path, csv_table(&[totals(&runs[0])])?));
        }
        // Written together: a table that cannot be written leaves none of the others.
        let mut commit = Commit::new();
        for (path, text) in &tables {
            stage_text(&mut commit, path, text)?;
        }
        commit.finish()
    })
}
