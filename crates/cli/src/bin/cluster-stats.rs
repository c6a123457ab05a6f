//! cluster-stats: the per-cluster table and the distributions the figures need.

use clap::Parser;
use gfmd::clusters::{cluster_table, load_area_groups, ClusterInput};
use gfmd::stats::{gaussian_fit, linear_histogram, whole_node_log_histogram};
use gfmd::field::{csv_table, find_band, read_field, read_labels, write_text};
use gfmd::Error;
use std::path::PathBuf;

/// Per-cluster table (one row per cluster: cluster, nodes, area, load, max_pressure,
/// perimeter, centroid_x, centroid_y, mean_height), and on request the distributions of the
/// paper: load against area averaged over groups of clusters (Fig. 2–3), P(A_c) in logarithmic
/// bins (Figs. 4–5), P(h) of the heights of every contact node with its Gaussian fit (Fig. 6),
/// and P(p) of the contact pressures. Areas are nodes·dx·dy, loads Σ p·dx·dy.
#[derive(Parser)]
#[command(name = "cluster-stats", version, about, long_about)]
struct Args {
    /// Cluster labels from hk-label (.npy, uint32).
    labels: PathBuf,
    /// The pressure field the labels were made from.
    pressure: PathBuf,
    /// Surface heights, for the clusters' mean height and P(h).
    #[arg(long)]
    heights: Option<PathBuf>,
    /// Cluster table (CSV); leave out to write only the distributions asked for.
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
    /// Write one row of totals: nx, ny, clusters, contact_nodes, real_area, area_fraction,
    /// total_load, mean_pressure, contacts_per_area, mean_contact_area (a contact is a cluster).
    #[arg(long)]
    summary: Option<PathBuf>,
    /// Linear bins of P(h) and P(p).
    #[arg(long, default_value_t = 40)]
    bins: usize,
}

fn main() -> std::process::ExitCode {
    gfmd_cli::run("cluster-stats", || {
        let a = gfmd_cli::parse::<Args>();
        let (labels, lmeta) = read_labels(&a.labels)?;
        let pressure = read_field(&a.pressure)?;
        pressure.require_finite(&a.pressure)?;
        if labels.dim() != pressure.data.dim() {
            return Err(Error::input(format!(
                "labels {} are {:?} but pressure {} is {:?} (rows, columns)",
                a.labels.display(), labels.dim(), a.pressure.display(), pressure.data.dim()
            )));
        }
        let heights = match &a.heights {
            Some(p) => {
                let h = read_field(p)?;
                if h.data.dim() != pressure.data.dim() {
                    return Err(Error::input_at(format!("heights are {:?}, pressure is {:?}", h.data.dim(), pressure.data.dim()), p));
                }
                Some(h)
            }
            None => None,
        };
        if a.height_dist.is_some() && heights.is_none() {
            return Err(Error::input("--height-dist needs --heights"));
        }
        if a.group == 0 || a.bins == 0 || a.bins_per_decade == 0 {
            return Err(Error::input("--group, --bins and --bins-per-decade must be at least 1"));
        }
        // A histogram is a table to read, not a field: ten million bins is far past any use.
        if a.bins > 10_000_000 || a.bins_per_decade > 10_000_000 {
            return Err(Error::input(format!("--bins and --bins-per-decade must be at most 10000000, got {} and {}", a.bins, a.bins_per_decade)));
        }
        let (nx, ny) = (pressure.nx(), pressure.ny());
        let lab = labels.as_slice().unwrap_or(&[]);
        let p = pressure.data.as_slice().unwrap_or(&[]);
        let hs = heights.as_ref().and_then(|h| h.data.as_slice());
        let input = ClusterInput {
            labels: lab, pressure: p, heights: hs, nx, ny, dx: pressure.meta.dx, dy: pressure.meta.dy,
            periodic: lmeta.periodic,
        };
        if a.output.is_none() && a.load_area.is_none() && a.area_dist.is_none() && a.height_dist.is_none() && a.pressure_dist.is_none() && a.summary.is_none() {
            return Err(Error::input("nothing to write: give -o and/or one of --load-area, --area-dist, --height-dist, --pressure-dist, --summary"));
        }
        if let Some(m) = a.pressure_max.filter(|m| !(*m > 0.0 && m.is_finite())) {
            return Err(Error::input(format!("--pressure-max must be positive and finite, got {m}")));
        }
        let clusters = cluster_table(&input);
        if let Some(out) = &a.output {
            let rows: Vec<ClusterRow> = clusters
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

        let a_real: f64 = clusters.iter().map(|c| c.area).sum();
        let total_load: f64 = clusters.iter().map(|c| c.load).sum();
        if let Some(path) = &a.load_area {
            let band = match (a.ql, a.qs) {
                (Some(l), Some(s)) => Some((l, s)),
                _ => find_band(&pressure.meta),
            };
            if let Some((l, s)) = band.filter(|(l, s)| !(*l > 0.0 && s > l && s.is_finite())) {
                return Err(Error::input(format!("the band must have 0 < q_l < q_s, got q_l = {l}, q_s = {s}")));
            }
            let ratio2 = band.map(|(l, s)| (s / l).powi(2));
            let rows: Vec<LoadAreaRow> = load_area_groups(&clusters, a.group)
                .into_iter()
                .map(|(ar, ld, k)| LoadAreaRow {
                    area: ar,
                    load: ld,
                    clusters: k,
                    area_norm: ratio2.map(|r| ar / a_real * r),
                    load_norm: ratio2.map(|r| ld / total_load * r),
                    a_real,
                    total_load,
                    roughness_ratio: ratio2.map(f64::sqrt),
                })
                .collect();
            write_text(path, &csv_table(&rows)?)?;
        }
        if let Some(path) = &a.area_dist {
            let areas: Vec<f64> = clusters.iter().map(|c| c.area).collect();
            let node_area = pressure.meta.dx * pressure.meta.dy;
            let rows: Vec<AreaBin> = whole_node_log_histogram(&areas, a.bins_per_decade, node_area)
                .iter()
                .map(|(b, mean)| AreaBin { area_lo: b.lo, area_hi: b.hi, area: *mean, count: b.count, density: b.density })
                .collect();
            write_text(path, &csv_table(&rows)?)?;
        }
        let contact: Vec<usize> = (0..lab.len()).filter(|i| lab[*i] != 0).collect();
        if let (Some(path), Some(h)) = (&a.height_dist, hs) {
            let values: Vec<f64> = contact.iter().map(|i| h[*i]).collect();
            write_text(path, &csv_table(&height_distribution(&values, a.bins))?)?;
        }
        if let Some(path) = &a.pressure_dist {
            let values: Vec<f64> = contact.iter().map(|i| p[*i]).collect();
            let top = a.pressure_max.unwrap_or_else(|| values.iter().copied().fold(0.0, f64::max));
            let kept: Vec<f64> = values.iter().copied().filter(|v| a.pressure_max.is_none() || *v < top).collect();
            let width = top / a.bins as f64;
            let rows: Vec<PressureBin> = if kept.is_empty() || !(width > 0.0) {
                Vec::new()
            } else {
                linear_histogram(&kept, a.bins, 0.0, top)
                    .iter()
                    .map(|b| PressureBin {
                        p_lo: b.lo,
                        p_hi: b.hi,
                        p: 0.5 * (b.lo + b.hi),
                        count: b.count,
                        density: b.count as f64 / (values.len() as f64 * width),
                        density_nominal: b.count as f64 / (lab.len() as f64 * width),
                    })
                    .collect()
            };
            write_text(path, &csv_table(&rows)?)?;
        }
        if let Some(path) = &a.summary {
            let nominal = (nx * ny) as f64 * pressure.meta.dx * pressure.meta.dy;
            let count = clusters.len();
            let row = Totals {
                nx,
                ny,
                clusters: count,
                contact_nodes: contact.len(),
                real_area: a_real,
                area_fraction: a_real / nominal,
                total_load,
                mean_pressure: total_load / nominal,
                contacts_per_area: count as f64 / nominal,
                mean_contact_area: (count > 0).then(|| a_real / count as f64),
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
}

#[derive(serde::Serialize)]
struct AreaBin {
    area_lo: f64,
    area_hi: f64,
    area: f64,
    count: usize,
    density: f64,
}

#[derive(serde::Serialize)]
struct HeightBin {
    h_lo: f64,
    h_hi: f64,
    h: f64,
    count: usize,
    density: f64,
    gauss_density: f64,
    gauss_mean: f64,
    gauss_sd: f64,
}

/// P(h) over the heights' range with the maximum-likelihood Gaussian beside each bin.
fn height_distribution(values: &[f64], bins: usize) -> Vec<HeightBin> {
    if values.is_empty() {
        return Vec::new();
    }
    let lo = values.iter().copied().fold(f64::INFINITY, f64::min);
    let hi = values.iter().copied().fold(f64::NEG_INFINITY, f64::max);
    let (mean, sd) = gaussian_fit(values);
    linear_histogram(values, bins, lo, hi)
        .iter()
        .map(|b| {
            let h = 0.5 * (b.lo + b.hi);
            let gauss_density = (-(h - mean).powi(2) / (2.0 * sd * sd)).exp() / (sd * (2.0 * std::f64::consts::PI).sqrt());
            HeightBin { h_lo: b.lo, h_hi: b.hi, h, count: b.count, density: b.density, gauss_density, gauss_mean: mean, gauss_sd: sd }
        })
        .collect()
}
