//! The tables of `cluster-stats`: one run's clusters, or several runs (LABELS PRESSURE pairs,
//! e.g. one per seed) pooled, as the per-cluster table, load against area (paper Figs. 2–3),
//! P(A_c) (Figs. 4–5), P(h) of the contact nodes' heights with its Gaussian fit (Fig. 6), P(p)
//! of the contact pressures, and one row of totals. Each table is a list of rows that
//! [`csv_table`](crate::field::csv_table) writes, one column per field in the order given.

use crate::clusters::{cluster_table, load_area_groups, Cluster, ClusterInput};
use crate::field::{find_band, read_field, read_labels, Field};
use crate::stats::{
    density_standard_errors, gaussian_fit, linear_histogram, whole_node_log_histogram, Bin,
};
use crate::{Error, Result};
use std::path::Path;

/// What one run contributes: its clusters, and the heights and pressures of its contact nodes.
pub struct ClusterRun {
    /// The run's cluster table ([`cluster_table`]), ordered by label.
    pub clusters: Vec<Cluster>,
    /// (q_s/q_l)² of the normalisation, if the band is known.
    pub ratio2: Option<f64>,
    /// The pressure of every contact node (label ≠ 0), in raster order.
    pub contact_pressures: Vec<f64>,
    /// The height of every contact node, in raster order (empty without heights).
    pub contact_heights: Vec<f64>,
    /// All nodes of the grid, contact or not.
    pub nodes: usize,
    /// Nodes along x.
    pub nx: usize,
    /// Nodes along y.
    pub ny: usize,
    /// dx · dy of the pressure field's grid.
    pub node_area: f64,
}

impl ClusterRun {
    /// Read one run: the labels (from `hk-label`), the pressure field they were made from and,
    /// if given, the surface heights, all of the same shape. `band` is (q_l, q_s) of the
    /// normalisation; `None` takes it from the pressure field's provenance (and leaves the
    /// normalisation unknown where that does not say). Refuses a band without 0 < q_l < q_s.
    pub fn read(
        labels_path: &Path,
        pressure_path: &Path,
        heights_path: Option<&Path>,
        band: Option<(f64, f64)>,
    ) -> Result<Self> {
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
        let heights = heights_path.map(|p| read_heights(p, &pressure)).transpose()?;
        let (nx, ny) = (pressure.nx(), pressure.ny());
        let lab = labels.as_slice().unwrap_or(&[]);
        let p = pressure.data.as_slice().unwrap_or(&[]);
        let hs = heights.as_ref().and_then(|h| h.data.as_slice());
        // The labels say whether clusters wrap around (hk-label --open), the pressure the spacing.
        let grid = pressure.grid().with_periodic(lmeta.periodic);
        let input = ClusterInput { labels: lab, pressure: p, heights: hs, grid };
        let band = band.or_else(|| find_band(&pressure.meta));
        if let Some((l, s)) = band.filter(|(l, s)| !(*l > 0.0 && s > l && s.is_finite())) {
            return Err(Error::input(format!(
                "the band must have 0 < q_l < q_s, got q_l = {l}, q_s = {s}"
            )));
        }
        // Loads are Σ p·dx·dy: with every node at the largest pressure they must stay finite,
        // with room for the sums and moments of the tables.
        let p_max = p.iter().fold(0.0f64, |m, v| m.max(v.abs()));
        let bound = p_max * grid.node_area() * lab.len() as f64;
        if !(bound < 1e300) {
            return Err(Error::input_at(
                format!(
                    "pressures up to {p_max:e} on nodes of {:e} (dx·dy) make loads beyond the \
                     range of a double (p·dx·dy·nodes must stay below 1e300): give the pressure \
                     or the pixel size in a larger unit",
                    grid.node_area()
                ),
                pressure_path,
            ));
        }
        let contact: Vec<usize> = (0..lab.len()).filter(|i| lab[*i] != 0).collect();
        Ok(ClusterRun {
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
}

/// The heights at `path`, refused unless of the pressure field's shape.
fn read_heights(path: &Path, pressure: &Field) -> Result<Field> {
    let h = read_field(path)?;
    if h.data.dim() != pressure.data.dim() {
        return Err(Error::input_at(
            format!("heights are {:?}, pressure is {:?}", h.data.dim(), pressure.data.dim()),
            path,
        ));
    }
    Ok(h)
}

/// Read the runs of (labels, pressure) `pairs` in order, with `heights[k]` for run k where
/// given (see [`ClusterRun::read`]); the first refusal stops.
pub fn read_runs(
    pairs: &[(&Path, &Path)],
    heights: &[impl AsRef<Path>],
    band: Option<(f64, f64)>,
) -> Result<Vec<ClusterRun>> {
    pairs
        .iter()
        .enumerate()
        .map(|(k, (l, p))| ClusterRun::read(l, p, heights.get(k).map(AsRef::as_ref), band))
        .collect()
}

/// The mean over the runs of one number per run.
fn mean_over_runs(runs: &[ClusterRun], f: impl Fn(&ClusterRun) -> f64) -> f64 {
    runs.iter().map(f).sum::<f64>() / runs.len() as f64
}

/// One row of the per-cluster table ([`Cluster`] as written).
#[derive(Clone, Debug, Default, PartialEq, serde::Serialize)]
pub struct ClusterRow {
    /// The cluster's label.
    pub cluster: u32,
    /// Grid nodes in the cluster.
    pub nodes: usize,
    /// A_c = nodes · dx · dy.
    pub area: f64,
    /// L_c = Σ p dx dy.
    pub load: f64,
    /// Largest pressure on the cluster.
    pub max_pressure: f64,
    /// Edges to non-contact nodes.
    pub perimeter: usize,
    /// x of the centroid.
    pub centroid_x: f64,
    /// y of the centroid.
    pub centroid_y: f64,
    /// Mean height under the cluster; empty without heights.
    pub mean_height: Option<f64>,
}

/// The per-cluster table of one run, one row per cluster in label order.
pub fn cluster_rows(run: &ClusterRun) -> Vec<ClusterRow> {
    run.clusters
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
        .collect()
}

/// One group of the load–area table; the normalised columns are empty when the band is
/// unknown.
#[derive(Clone, Debug, Default, PartialEq, serde::Serialize)]
pub struct LoadAreaRow {
    /// Mean A_c of the group's clusters.
    pub area: f64,
    /// Mean L_c of the group's clusters.
    pub load: f64,
    /// Clusters in the group.
    pub clusters: usize,
    /// Mean of (A_c/A_real)(q_s/q_l)²; empty unless every run's band is known.
    pub area_norm: Option<f64>,
    /// Mean of (L_c/L)(q_s/q_l)²; empty unless every run's band is known.
    pub load_norm: Option<f64>,
    /// A_real = Σ A_c, the mean over the runs.
    pub a_real: f64,
    /// L = Σ L_c, the mean over the runs.
    pub total_load: f64,
    /// q_s/q_l, when all runs have the same (known) band; else empty.
    pub roughness_ratio: Option<f64>,
    /// Standard error of the group's mean `load_norm` (empty for a group of one).
    pub load_norm_se: Option<f64>,
    /// Runs pooled.
    pub runs: usize,
}

/// Load against area over the pooled runs, averaged over `group` clusters consecutive in
/// normalised area ([`load_area_groups`]; a run of unknown band counts with ratio 1).
pub fn load_area_table(runs: &[ClusterRun], group: usize) -> Vec<LoadAreaRow> {
    let known = runs.iter().all(|r| r.ratio2.is_some());
    let ratios: Vec<(&[Cluster], f64)> =
        runs.iter().map(|r| (r.clusters.as_slice(), r.ratio2.unwrap_or(1.0))).collect();
    let same_ratio = runs.windows(2).all(|w| w[0].ratio2 == w[1].ratio2);
    let a_real = mean_over_runs(runs, |r| r.clusters.iter().map(|c| c.area).sum());
    let total_load = mean_over_runs(runs, |r| r.clusters.iter().map(|c| c.load).sum());
    load_area_groups(&ratios, group)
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
            runs: runs.len(),
        })
        .collect()
}

/// One bin of P(A_c).
#[derive(Clone, Debug, Default, PartialEq, serde::Serialize)]
pub struct AreaBin {
    /// Lower edge of the bin (area).
    pub area_lo: f64,
    /// Upper edge of the bin (area).
    pub area_hi: f64,
    /// Mean area of the bin's clusters.
    pub area: f64,
    /// Clusters in the bin, all runs pooled.
    pub count: usize,
    /// Probability density in 1/area.
    pub density: f64,
    /// Standard error of `density` over the runs (empty for one run).
    pub density_se: Option<f64>,
    /// Runs pooled.
    pub runs: usize,
}

/// P(A_c) of the pooled runs' clusters, each area a whole number of nodes, in the bins of
/// [`whole_node_log_histogram`]. Refuses runs of different dx·dy.
pub fn area_distribution(runs: &[ClusterRun], bins_per_decade: usize) -> Result<Vec<AreaBin>> {
    let node_area = runs[0].node_area;
    if runs.iter().any(|r| r.node_area != node_area) {
        return Err(Error::input(
            "--area-dist pools whole nodes: the runs must have the same dx·dy",
        ));
    }
    let per_run: Vec<Vec<f64>> = runs
        .iter()
        .map(|r| r.clusters.iter().map(|c| (c.area / node_area).round() * node_area).collect())
        .collect();
    let pooled: Vec<f64> = per_run.concat();
    let hist = whole_node_log_histogram(&pooled, bins_per_decade, node_area);
    let bins: Vec<Bin> = hist.iter().map(|(b, _)| *b).collect();
    let spread = density_standard_errors(&bins, &per_run);
    Ok(hist
        .iter()
        .zip(spread)
        .map(|((b, mean), se)| AreaBin {
            area_lo: b.lo,
            area_hi: b.hi,
            area: *mean,
            count: b.count,
            density: b.density,
            density_se: se,
            runs: runs.len(),
        })
        .collect())
}

/// One bin of P(h), with the Gaussian fit beside it.
#[derive(Clone, Debug, Default, PartialEq, serde::Serialize)]
pub struct HeightBin {
    /// Lower edge of the bin.
    pub h_lo: f64,
    /// Upper edge of the bin.
    pub h_hi: f64,
    /// Middle of the bin.
    pub h: f64,
    /// Contact nodes in the bin, all runs pooled.
    pub count: usize,
    /// Probability density (integral 1).
    pub density: f64,
    /// Standard error of `density` over the runs (empty for one run).
    pub density_se: Option<f64>,
    /// Runs pooled.
    pub runs: usize,
    /// The fitted Gaussian's density at `h` (empty when the heights have no spread: one node,
    /// or all at one height).
    pub gauss_density: Option<f64>,
    /// Mean of the fitted Gaussian.
    pub gauss_mean: f64,
    /// Standard deviation of the fitted Gaussian.
    pub gauss_sd: f64,
}

/// P(h) of the pooled contact-node heights in `bins` linear bins over their range, with the
/// maximum-likelihood Gaussian of the pooled sample beside each bin and each bin's spread over
/// the runs. Empty when no run has a contact node with a height.
pub fn height_distribution(runs: &[ClusterRun], bins: usize) -> Vec<HeightBin> {
    let per_run: Vec<&[f64]> = runs.iter().map(|r| r.contact_heights.as_slice()).collect();
    let values: Vec<f64> = per_run.concat();
    if values.is_empty() {
        return Vec::new();
    }
    let lo = values.iter().copied().fold(f64::INFINITY, f64::min);
    let hi = values.iter().copied().fold(f64::NEG_INFINITY, f64::max);
    let (mean, sd) = gaussian_fit(&values);
    let hist = linear_histogram(&values, bins, lo, hi);
    let spread = density_standard_errors(&hist, &per_run);
    hist.iter()
        .zip(spread)
        .map(|(b, density_se)| {
            let h = 0.5 * (b.lo + b.hi);
            let gauss_density = Some(
                (-(h - mean).powi(2) / (2.0 * sd * sd)).exp()
                    / (sd * (2.0 * std::f64::consts::PI).sqrt()),
            )
            .filter(|d| d.is_finite());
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

/// One bin of P(p).
#[derive(Clone, Debug, Default, PartialEq, serde::Serialize)]
pub struct PressureBin {
    /// Lower edge of the bin.
    pub p_lo: f64,
    /// Upper edge of the bin.
    pub p_hi: f64,
    /// Middle of the bin.
    pub p: f64,
    /// Contact nodes in the bin, all runs pooled.
    pub count: usize,
    /// Density over the contact nodes (integral 1 when none is beyond the bins).
    pub density: f64,
    /// Density over all nodes (integral A_real/A0, Persson's P(p)).
    pub density_nominal: f64,
    /// Standard error of `density` over the runs (empty for one run).
    pub density_se: Option<f64>,
    /// Runs pooled.
    pub runs: usize,
}

/// The unit of the pressures in [`pressure_distribution`].
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum PressureUnit {
    /// The unit of the pressure field.
    Field,
    /// Each run's mean contact pressure p_c = L / A_real (the mean over its contact nodes), so
    /// that runs of different loads and resolutions line up; the densities are then per p_c.
    MeanContact,
}

/// P(p) of the pooled contact pressures in `bins` linear bins over [0, `pressure_max`)
/// (pressures beyond left out), or up to the largest pressure when `pressure_max` is `None`,
/// pressures and `pressure_max` in `unit`. Empty when no pressure is kept or the bins have no
/// width.
pub fn pressure_distribution(
    runs: &[ClusterRun],
    bins: usize,
    pressure_max: Option<f64>,
    unit: PressureUnit,
) -> Vec<PressureBin> {
    let in_unit = |r: &ClusterRun| -> Vec<f64> {
        let p = &r.contact_pressures;
        match unit {
            PressureUnit::Field => p.clone(),
            PressureUnit::MeanContact => {
                // Summed in units of the largest pressure, which cannot overflow.
                let top = p.iter().fold(0.0f64, |m, v| m.max(v.abs()));
                let mean = p.iter().map(|v| v / top).sum::<f64>() / p.len() as f64 * top;
                if mean > 0.0 && mean.is_finite() {
                    p.iter().map(|v| v / mean).collect()
                } else {
                    // No contact, or contact nodes without load: nothing to scale by.
                    Vec::new()
                }
            }
        }
    };
    let per_run: Vec<Vec<f64>> = runs.iter().map(in_unit).collect();
    let pooled: Vec<f64> = per_run.concat();
    let top = pressure_max.unwrap_or_else(|| pooled.iter().copied().fold(0.0, f64::max));
    let inside = |v: &f64| pressure_max.is_none() || *v < top;
    let kept: Vec<f64> = pooled.iter().copied().filter(inside).collect();
    let kept_per_run: Vec<Vec<f64>> =
        per_run.iter().map(|v| v.iter().copied().filter(inside).collect()).collect();
    let width = top / bins as f64;
    let all_nodes: usize = runs.iter().map(|r| r.nodes).sum();
    if kept.is_empty() || !(width > 0.0) {
        return Vec::new();
    }
    let hist = linear_histogram(&kept, bins, 0.0, top);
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
            runs: runs.len(),
        })
        .collect()
}

/// One run's totals (a contact is a cluster).
#[derive(Clone, Debug, Default, PartialEq, serde::Serialize)]
pub struct Totals {
    /// Nodes along x.
    pub nx: usize,
    /// Nodes along y.
    pub ny: usize,
    /// Clusters.
    pub clusters: usize,
    /// Nodes in contact.
    pub contact_nodes: usize,
    /// A_real = Σ A_c.
    pub real_area: f64,
    /// A_real / A0.
    pub area_fraction: f64,
    /// L = Σ L_c.
    pub total_load: f64,
    /// L / A0.
    pub mean_pressure: f64,
    /// Clusters per nominal area A0.
    pub contacts_per_area: f64,
    /// A_real per cluster; empty without clusters.
    pub mean_contact_area: Option<f64>,
}

/// The totals of one run, over its nominal area A0 = nodes · dx · dy.
pub fn totals(r: &ClusterRun) -> Totals {
    let nominal = r.nodes as f64 * r.node_area;
    let a_real: f64 = r.clusters.iter().map(|c| c.area).sum();
    let total_load: f64 = r.clusters.iter().map(|c| c.load).sum();
    let clusters = r.clusters.len();
    Totals {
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
    }
}
