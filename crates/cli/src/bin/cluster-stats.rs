//! cluster-stats: the per-cluster table and the distributions the figures need.

use clap::Parser;
use gfmd::clusters::{cluster_table, gaussian_fit, linear_histogram, load_area_groups, log_histogram, ClusterInput};
use gfmd::field::{find_band, read_field, read_labels, write_text};
use gfmd::Error;
use std::fmt::Write;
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
    #[arg(long, default_value_t = 10)]
    group: usize,
    /// q_l and q_s for the normalisation [default: from the provenance of the pressure field].
    #[arg(long)]
    ql: Option<f64>,
    #[arg(long)]
    qs: Option<f64>,
    /// Write P(A_c), logarithmic bins, as a probability density in 1/area.
    #[arg(long)]
    area_dist: Option<PathBuf>,
    #[arg(long, default_value_t = 5)]
    bins_per_decade: usize,
    /// Write P(h) of contact-node heights (needs --heights), with the Gaussian fit.
    #[arg(long)]
    height_dist: Option<PathBuf>,
    /// Write P(p) of the pressures of the contact nodes.
    #[arg(long)]
    pressure_dist: Option<PathBuf>,
    /// Linear bins of P(h) and P(p).
    #[arg(long, default_value_t = 40)]
    bins: usize,
}

fn main() -> std::process::ExitCode {
    gfmd_cli::run("cluster-stats", || {
        let a = Args::parse();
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
        let (nx, ny) = (pressure.nx(), pressure.ny());
        let lab = labels.as_slice().unwrap_or(&[]);
        let p = pressure.data.as_slice().unwrap_or(&[]);
        let hs = heights.as_ref().and_then(|h| h.data.as_slice());
        let input = ClusterInput {
            labels: lab, pressure: p, heights: hs, nx, ny, dx: pressure.meta.dx, dy: pressure.meta.dy,
            periodic: lmeta.periodic,
        };
        if a.output.is_none() && a.load_area.is_none() && a.area_dist.is_none() && a.height_dist.is_none() && a.pressure_dist.is_none() {
            return Err(Error::input("nothing to write: give -o and/or one of --load-area, --area-dist, --height-dist, --pressure-dist"));
        }
        let clusters = cluster_table(&input);
        let mut text = String::from("cluster,nodes,area,load,max_pressure,perimeter,centroid_x,centroid_y,mean_height\n");
        for c in &clusters {
            let _ = writeln!(
                text, "{},{},{:e},{:e},{:e},{},{:.4},{:.4},{:e}",
                c.label, c.nodes, c.area, c.load, c.max_pressure, c.perimeter, c.centroid_x, c.centroid_y, c.mean_height
            );
        }
        if let Some(out) = &a.output {
            write_text(out, &text)?;
        }

        let a_real: f64 = clusters.iter().map(|c| c.area).sum();
        let total_load: f64 = clusters.iter().map(|c| c.load).sum();
        if let Some(path) = &a.load_area {
            let band = match (a.ql, a.qs) {
                (Some(l), Some(s)) => Some((l, s)),
                _ => find_band(&pressure.meta),
            };
            let ratio2 = band.map_or(f64::NAN, |(l, s)| (s / l).powi(2));
            let mut t = String::from("area,load,clusters,area_norm,load_norm,a_real,total_load,roughness_ratio\n");
            for (ar, ld, k) in load_area_groups(&clusters, a.group) {
                let _ = writeln!(
                    t, "{:e},{:e},{},{:e},{:e},{:e},{:e},{}",
                    ar, ld, k, ar / a_real * ratio2, ld / total_load * ratio2, a_real, total_load, ratio2.sqrt()
                );
            }
            write_text(path, &t)?;
        }
        if let Some(path) = &a.area_dist {
            let areas: Vec<f64> = clusters.iter().map(|c| c.area).collect();
            let mut t = String::from("area_lo,area_hi,area,count,density\n");
            for b in log_histogram(&areas, a.bins_per_decade) {
                let _ = writeln!(t, "{:e},{:e},{:e},{},{:e}", b.lo, b.hi, (b.lo * b.hi).sqrt(), b.count, b.density);
            }
            write_text(path, &t)?;
        }
        let contact: Vec<usize> = (0..lab.len()).filter(|i| lab[*i] != 0).collect();
        if let (Some(path), Some(h)) = (&a.height_dist, hs) {
            let values: Vec<f64> = contact.iter().map(|i| h[*i]).collect();
            write_text(path, &distribution(&values, a.bins, "h", true))?;
        }
        if let Some(path) = &a.pressure_dist {
            let values: Vec<f64> = contact.iter().map(|i| p[*i]).collect();
            write_text(path, &distribution(&values, a.bins, "p", false))?;
        }
        Ok(())
    })
}

/// Histogram as CSV; with `gauss`, the maximum-likelihood Gaussian beside each bin.
fn distribution(values: &[f64], bins: usize, name: &str, gauss: bool) -> String {
    let lo = values.iter().copied().fold(f64::INFINITY, f64::min);
    let hi = values.iter().copied().fold(f64::NEG_INFINITY, f64::max);
    let (lo, hi) = if gauss || !lo.is_finite() { (lo, hi) } else { (0.0, hi) };
    let (mean, sd) = gaussian_fit(values);
    let mut t = if gauss {
        format!("{name}_lo,{name}_hi,{name},count,density,gauss_density,gauss_mean,gauss_sd\n")
    } else {
        format!("{name}_lo,{name}_hi,{name},count,density\n")
    };
    if values.is_empty() {
        return t;
    }
    for b in linear_histogram(values, bins, lo, hi) {
        let c = 0.5 * (b.lo + b.hi);
        if gauss {
            let g = (-(c - mean).powi(2) / (2.0 * sd * sd)).exp() / (sd * (2.0 * std::f64::consts::PI).sqrt());
            let _ = writeln!(t, "{:e},{:e},{:e},{},{:e},{:e},{:e},{:e}", b.lo, b.hi, c, b.count, b.density, g, mean, sd);
        } else {
            let _ = writeln!(t, "{:e},{:e},{:e},{},{:e}", b.lo, b.hi, c, b.count, b.density);
        }
    }
    t
}
