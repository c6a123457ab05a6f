//! cluster-stats: the per-cluster table and the distributions the figures need.

use clap::Parser;
use gfmd::clusters::{cluster_table, load_area_groups, Cluster, ClusterInput};
use gfmd::field::{csv_table, find_band, read_field, read_labels, write_text};
use gfmd::stats::{
    density_standard_errors, gaussian_fit, linear_histogram, whole_node_log_histogram, Bin,
};
use gfmd::Error;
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
#[command(name = "cluster-stats", version, about, long_about)]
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
    /// Write one row of totals (one run only): nx, ny, clusters, contact_nodes, real_area,
    /// area_fraction, total_load, mean_pressure, contacts_per_area, mean_contact_area (a
    /// contact is a cluster).
    #[arg(long)]
    summary: Option<PathBuf>,
    /// Linear bins of P(h) and P(p).
    #[arg(long, default_value_t = 40)]
    bins: usize,
}

/// What one run contributes: its clusters, and the heights and pressures of its contact nodes.
struct Run {
    clusters: Vec<Cluster>,
    /// (q_s/q_l)² of the normalisation, if the band is known.
    ratio2: Option<f64>,
    contact_pressures: Vec<f64>,
    contact_heights: Vec<f64>,
    nodes: usize,
    nx: usize,
    ny: usize,
    node_area: f64,
}

fn read_run(
    a: &Args,
    labels_path: &Path,
    pressure_path: &Path,
    heights_path: Option<&PathBuf>,
) -> gfmd::Result<Run> {
    let (labels, lmeta) = read_labels(labels_path)?;
    let pressure = read_field(pressure_path)?;
    pressure.require_finite(pressure_path)?;
    if labels.dim() != pressure.data.dim() {
        return Err(Error::input(format!(
            "labels {} are {:?} but pressure {} is {:?} (rows, columns)",
            labels_path.display(),
            labels.dim(),
            pressure_path.display(),
            pressure.data.dim()
        )));
    }
    let heights = match heights_path {
        Some(p) => {
            let h = read_field(p)?;
            if h.data.dim() != pressure.data.dim() {
                return Err(Error::input_at(
                    format!(
                        "heights are {:?}, pressure is {:?}",
                        h.data.dim(),
                        pressure.data.dim()
                    ),
                    p,
                ));
            }
            Some(h)
        }
        None => None,
    };
    let (nx, ny) = (pressure.nx(), pressure.ny());
    let lab = labels.as_slice().unwrap_or(&[]);
    let p = pressure.data.as_slice().unwrap_or(&[]);
    let hs = heights.as_ref().and_then(|h| h.data.as_slice());
    // The labels say whether clusters wrap around (hk-label --open), the pressure the spacing.
    let grid = pressure.grid().with_periodic(lmeta.periodic);
    let input = ClusterInput { labels: lab, pressure: p, heights: hs, grid };
    let band = match (a.ql, a.qs) {
        (Some(l), Some(s)) => Some((l, s)),
        _ => find_band(&pressure.meta),
    };
    if let Some((l, s)) = band.filter(|(l, s)| !(*l > 0.0 && s > l && s.is_finite())) {
        return Err(Error::input(format!(
            "the band must have 0 < q_l < q_s, got q_l = {l}, q_s = {s}"
        )));
    }
    let contact: Vec<usize> = (0..lab.len()).filter(|i| lab[*i] != 0).collect();
    Ok(Run {
        clusters: cluster_table(&input),
        ratio2: band.map(|(l, s)| (s / l).powi(2)),
        contact_pressures: contact.iter().map(|i| p[*i]).collect(),
        contact_heights: hs.map_or_else(Vec::new, |h| contact.iter().map(|i| h[*i]).collect()),
        nodes: lab.len(),
        nx,
        ny,
        node_area: grid.node_area(),
    })
}

fn main() -> std::process::ExitCode {
    gfmd_cli::run("cluster-stats", || {
        let a = gfmd_cli::parse::<Args>();
        if a.runs.len() % 2 != 0 {
            return Err(Error::input(format!(
                "give the runs as LABELS PRESSURE pairs: {} file(s) given, the last ({}) has no partner",
                a.runs.len(), a.runs[a.runs.len() - 1].display()
            )));
        }
        let pairs: Vec<(&PathBuf, &PathBuf)> = a.runs.chunks(2).map(|c| (&c[0], &c[1])).collect();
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
            return Err(Error::input(format!(
                "--pressure-max must be positive and finite, got {m}"
            )));
        }
        let runs = pairs
            .iter()
            .enumerate()
            .map(|(k, (l, p))| read_run(&a, l, p, a.heights.get(k)))
            .collect::<gfmd::Result<Vec<Run>>>()?;
        let count = runs.len();
        if let Some(out) = &a.output {
            let rows: Vec<ClusterRow> = runs[0]
                .clusters
                .iter()
                .map(|c| ClusterRow {
                    cluster: c.label,
                    nodes: c.nodes,
                    area: c.area,
                    load: c.load,
                    max_pressure: c.max_pressure,
                    perimeter: c.perimeter,
                    centroid_x: c.centroid_x,
                    centroid_y: c.centroid_y,
                    mean_height: c.mean_height.is_finite().then_some(c.mean_height),
                })
                .collect();
            write_text(out, &csv_table(&rows)?)?;
        }
        let mean_over_runs =
            |f: &dyn Fn(&Run) -> f64| runs.iter().map(f).sum::<f64>() / count as f64;
        if let Some(path) = &a.load_area {
            let known = runs.iter().all(|r| r.ratio2.is_some());
            let ratios: Vec<(&[Cluster], f64)> =
                runs.iter().map(|r| (r.clusters.as_slice(), r.ratio2.unwrap_or(1.0))).collect();
            let same_ratio = runs.windows(2).all(|w| w[0].ratio2 == w[1].ratio2);
            let a_real = mean_over_runs(&|r| r.clusters.iter().map(|c| c.area).sum());
            let total_load = mean_over_runs(&|r| r.clusters.iter().map(|c| c.load).sum());
            let rows: Vec<LoadAreaRow> = load_area_groups(&ratios, a.group)
                .into_iter()
                .map(|g| LoadAreaRow {
                    area: g.area,
                    load: g.load,
                    clusters: g.clusters,
                    area_norm: known.then_some(g.area_norm),
                    load_norm: known.then_some(g.load_norm),
                    load_norm_se: if known { g.load_norm_se } else { None },
                    a_real,
                    total_load,
                    roughness_ratio: if same_ratio { runs[0].ratio2.map(f64::sqrt) } else { None },
                    runs: count,
                })
                .collect();
            write_text(path, &csv_table(&rows)?)?;
        }
        if let Some(path) = &a.area_dist {
            let node_area = runs[0].node_area;
            if runs.iter().any(|r| r.node_area != node_area) {
                return Err(Error::input(
                    "--area-dist pools whole nodes: the runs must have the same dx·dy",
                ));
            }
            let per_run: Vec<Vec<f64>> = runs
                .iter()
                .map(|r| {
                    r.clusters.iter().map(|c| (c.area / node_area).round() * node_area).collect()
                })
                .collect();
            let pooled: Vec<f64> = per_run.concat();
            let hist = whole_node_log_histogram(&pooled, a.bins_per_decade, node_area);
            let bins: Vec<Bin> = hist.iter().map(|(b, _)| *b).collect();
            let spread = density_standard_errors(&bins, &per_run);
            let rows: Vec<AreaBin> = hist
                .iter()
                .zip(spread)
                .map(|((b, mean), se)| AreaBin {
                    area_lo: b.lo,
                    area_hi: b.hi,
                    area: *mean,
                    count: b.count,
                    density: b.density,
                    density_se: se,
                    runs: count,
                })
                .collect();
            write_text(path, &csv_table(&rows)?)?;
        }
        if let Some(path) = &a.height_dist {
            let per_run: Vec<&[f64]> = runs.iter().map(|r| r.contact_heights.as_slice()).collect();
            write_text(path, &csv_table(&height_distribution(&per_run, a.bins))?)?;
        }
        if let Some(path) = &a.pressure_dist {
            let per_run: Vec<&[f64]> =
                runs.iter().map(|r| r.contact_pressures.as_slice()).collect();
            let pooled: Vec<f64> = per_run.concat();
            let top = a.pressure_max.unwrap_or_else(|| pooled.iter().copied().fold(0.0, f64::max));
            let inside = |v: &f64| a.pressure_max.is_none() || *v < top;
            let kept: Vec<f64> = pooled.iter().copied().filter(inside).collect();
            let kept_per_run: Vec<Vec<f64>> =
                per_run.iter().map(|v| v.iter().copied().filter(inside).collect()).collect();
            let width = top / a.bins as f64;
            let all_nodes: usize = runs.iter().map(|r| r.nodes).sum();
            let rows: Vec<PressureBin> = if kept.is_empty() || !(width > 0.0) {
                Vec::new()
            } else {
                let hist = linear_histogram(&kept, a.bins, 0.0, top);
                let spread = density_standard_errors(&hist, &kept_per_run);
                hist.iter()
                    .zip(spread)
                    .map(|(b, se)| PressureBin {
                        p_lo: b.lo,
                        p_hi: b.hi,
                        p: 0.5 * (b.lo + b.hi),
                        count: b.count,
                        density: b.count as f64 / (pooled.len() as f64 * width),
                        density_nominal: b.count as f64 / (all_nodes as f64 * width),
                        density_se: se,
                        runs: count,
                    })
                    .collect()
            };
            write_text(path, &csv_table(&rows)?)?;
        }
        if let Some(path) = &a.summary {
            let r = &runs[0];
            let nominal = r.nodes as f64 * r.node_area;
            let a_real: f64 = r.clusters.iter().map(|c| c.area).sum();
            let total_load: f64 = r.clusters.iter().map(|c| c.load).sum();
            let clusters = r.clusters.len();
            let row = Totals {
                nx: r.nx,
                ny: r.ny,
                clusters,
                contact_nodes: r.contact_pressures.len(),
                real_area: a_real,
                area_fraction: a_real / nominal,
                total_load,
                mean_pressure: total_load / nominal,
                contacts_per_area: clusters as f64 / nominal,
                mean_contact_area: (clusters > 0).then(|| a_real / clusters as f64),
            };
            write_text(path, &csv_table(&[row])?)?;
        }
        Ok(())
    })
}

#[derive(serde::Serialize)]
struct PressureBin {
    p_lo: f64,
    p_hi: f64,
    p: f64,
    count: usize,
    density: f64,
    density_nominal: f64,
    /// Standard error of `density` over the runs (empty for one run).
    density_se: Option<f64>,
    runs: usize,
}

/// The --summary row.
#[derive(serde::Serialize)]
struct Totals {
    nx: usize,
    ny: usize,
    clusters: usize,
    contact_nodes: usize,
    real_area: f64,
    area_fraction: f64,
    total_load: f64,
    mean_pressure: f64,
    contacts_per_area: f64,
    mean_contact_area: Option<f64>,
}

#[derive(serde::Serialize)]
struct ClusterRow {
    cluster: u32,
    nodes: usize,
    area: f64,
    load: f64,
    max_pressure: f64,
    perimeter: usize,
    centroid_x: f64,
    centroid_y: f64,
    /// Empty without --heights.
    mean_height: Option<f64>,
}

/// One group of --load-area; the normalised columns are empty when the band is unknown.
#[derive(serde::Serialize)]
struct LoadAreaRow {
    area: f64,
    load: f64,
    clusters: usize,
    area_norm: Option<f64>,
    load_norm: Option<f64>,
    a_real: f64,
    total_load: f64,
    roughness_ratio: Option<f64>,
    /// Standard error of the group's mean `load_norm` (empty for a group of one).
    load_norm_se: Option<f64>,
    runs: usize,
}

#[derive(serde::Serialize)]
struct AreaBin {
    area_lo: f64,
    area_hi: f64,
    area: f64,
    count: usize,
    density: f64,
    density_se: Option<f64>,
    runs: usize,
}

#[derive(serde::Serialize)]
struct HeightBin {
    h_lo: f64,
    h_hi: f64,
    h: f64,
    count: usize,
    density: f64,
    density_se: Option<f64>,
    runs: usize,
    gauss_density: f64,
    gauss_mean: f64,
    gauss_sd: f64,
}

/// P(h) of the pooled heights over their range, with the maximum-likelihood Gaussian of the
/// pooled sample beside each bin and each bin's spread over the runs.
fn height_distribution(per_run: &[&[f64]], bins: usize) -> Vec<HeightBin> {
    let values: Vec<f64> = per_run.concat();
    if values.is_empty() {
        return Vec::new();
    }
    let lo = values.iter().copied().fold(f64::INFINITY, f64::min);
    let hi = values.iter().copied().fold(f64::NEG_INFINITY, f64::max);
    let (mean, sd) = gaussian_fit(&values);
    let hist = linear_histogram(&values, bins, lo, hi);
    let spread = density_standard_errors(&hist, per_run);
    hist.iter()
        .zip(spread)
        .map(|(b, density_se)| {
            let h = 0.5 * (b.lo + b.hi);
            let gauss_density = (-(h - mean).powi(2) / (2.0 * sd * sd)).exp()
                / (sd * (2.0 * std::f64::consts::PI).sqrt());
            HeightBin {
                h_lo: b.lo,
                h_hi: b.hi,
                h,
                count: b.count,
                density: b.density,
                density_se,
                runs: per_run.len(),
                gauss_density,
                gauss_mean: mean,
                gauss_sd: sd,
            }
        })
        .collect()
}
