//! The tables of `cluster-stats`: one run's clusters, or several runs (LABELS PRESSURE pairs,
//! e.g. one per seed) pooled, as the per-cluster table, load against area (paper Figs. 2–3),
//! P(A_c) (Figs. 4–5), P(h) of the contact nodes' heights with its Gaussian fit (Fig. 6), P(p)
//! of the contact pressures, and one row of totals. Each table is a list of rows that
//! [`csv_table`](crate::field::csv_table) writes, one column per field in the order given.
//! The per-cluster table's row, [`Cluster`], is the one type of that table in memory and on
//! file.

mod per_cluster;

use crate::field::{find_band, open_field_rows, open_label_rows, FieldRows, FiniteCheck};
use crate::rows::Rows;
use crate::stats::{
    density_spread, density_standard_errors, mean_and_standard_error, whole_node_log_histogram,
    Bin, LinearCounts, RunDensity,
};
use crate::{Error, Result};
pub use per_cluster::{cluster_table, Cluster, ClusterInput, TableRows};
use std::path::Path;

/// What one run contributes: its clusters, and what the distributions need of its contact
/// nodes. The fields are read row by row ([`Rows`]): what is held is the cluster table and a
/// few rows, never a whole field (unless an input had to be read whole: standard input, or a
/// dtype other than the tools' little-endian float64 and uint32). P(h) and P(p) sweep the
/// fields again ([`contact_distributions`]) instead of holding the contact nodes' values.
pub struct ClusterRun {
    /// The run's cluster table ([`cluster_table`]), ordered by label.
    pub clusters: Vec<Cluster>,
    /// (q_s/q_l)² of the normalisation, if the band is known.
    pub ratio2: Option<f64>,
    /// Nodes in contact (label ≠ 0).
    pub contact_nodes: usize,
    /// All nodes of the grid, contact or not.
    pub nodes: usize,
    /// Nodes along x.
    pub nx: usize,
    /// Nodes along y.
    pub ny: usize,
    /// dx · dy of the pressure field's grid.
    pub node_area: f64,
    /// The contact nodes' pressures and heights, in summary.
    contact: ContactRange,
    /// The fields, kept open for the sweeps of [`contact_distributions`].
    sources: Option<RunSources>,
}

/// What the distributions need of one run's contact nodes before they sweep them again.
#[derive(Clone, Debug)]
struct ContactRange {
    /// The largest pressure (-∞ without contact).
    p_max: f64,
    /// The largest pressure magnitude (0 without contact).
    p_abs_max: f64,
    /// Heights of contact nodes, all of them and the finite ones (0 without heights).
    heights: usize,
    finite_heights: usize,
    /// The smallest and largest height (as `f64::min` and `f64::max` fold them from ±∞).
    h_lo: f64,
    h_hi: f64,
    /// The largest finite height magnitude.
    h_abs_max: f64,
}

impl Default for ContactRange {
    fn default() -> Self {
        ContactRange {
            p_max: f64::NEG_INFINITY,
            p_abs_max: 0.0,
            heights: 0,
            finite_heights: 0,
            h_lo: f64::INFINITY,
            h_hi: f64::NEG_INFINITY,
            h_abs_max: 0.0,
        }
    }
}

/// A run's fields, open for another sweep.
struct RunSources {
    labels: Rows<u32>,
    pressure: Rows<f64>,
    heights: Option<Rows<f64>>,
}

/// The refusal `e`, unless the pressure field at `path` has undefined values: that refusal
/// comes first (as when the field was read and checked whole before anything else).
fn after_undefined(pressure: &mut Rows<f64>, path: &Path, e: Error) -> Error {
    let mut check = FiniteCheck::default();
    let scan = (|| -> Result<()> {
        pressure.rewind()?;
        for y in 0..pressure.ny() {
            check.row(y, pressure.next_row()?);
        }
        Ok(())
    })();
    match scan.and_then(|()| check.result(path)) {
        Err(undefined) => undefined,
        Ok(()) => e,
    }
}

impl ClusterRun {
    /// Read one run: the labels (from `hk-label`), the pressure field they were made from and,
    /// if given, the surface heights, all of the same shape, in one sweep over their rows.
    /// `band` is (q_l, q_s) of the normalisation; `None` takes it from the pressure field's
    /// provenance (and leaves the normalisation unknown where that does not say). Refuses a
    /// band without 0 < q_l < q_s. `keep` keeps the fields open for [`contact_distributions`].
    pub fn read(
        labels_path: &Path,
        pressure_path: &Path,
        heights_path: Option<&Path>,
        band: Option<(f64, f64)>,
        keep: bool,
    ) -> Result<Self> {
        let mut run = OpenRun::open(labels_path, pressure_path, heights_path, band)?;
        let (nx, ny, grid) = (run.pressure.nx(), run.pressure.ny(), run.grid);
        let mut table = TableRows::new(grid, run.heights.is_some());
        let mut finite = FiniteCheck::default();
        let mut contact = ContactRange::default();
        let (mut contact_nodes, mut p_max) = (0usize, 0.0f64);
        for y in 0..ny {
            let l = run.labels.next_row()?;
            let p = run.pressure.next_row()?;
            let h = match &mut run.heights {
                Some(h) => Some(h.next_row()?),
                None => None,
            };
            finite.row(y, p);
            p_max = p.iter().fold(p_max, |m, v| m.max(v.abs()));
            table.push_row(l, p, h);
            contact_nodes += contact.add_row(l, p, h);
        }
        finite.result(pressure_path)?;
        check_load_range(p_max, grid.node_area(), grid.len()).map_err(|e| e.at(pressure_path))?;
        let OpenRun { labels, pressure, heights, band, .. } = run;
        Ok(ClusterRun {
            clusters: table.finish(),
            ratio2: band.map(|(l, s)| (s / l).powi(2)),
            contact_nodes,
            nodes: nx * ny,
            nx,
            ny,
            node_area: grid.node_area(),
            contact,
            sources: keep.then_some(RunSources { labels, pressure, heights }),
        })
    }
}

/// One run's fields open at their first row, checked to agree, with the grid and band they
/// give.
struct OpenRun {
    labels: Rows<u32>,
    pressure: Rows<f64>,
    heights: Option<Rows<f64>>,
    grid: crate::grid::Grid,
    band: Option<(f64, f64)>,
}

impl OpenRun {
    /// Open the fields of [`ClusterRun::read`]; refuses labels or heights of another shape than
    /// the pressure, and a band without 0 < q_l < q_s (after undefined pressures, if any).
    fn open(
        labels_path: &Path,
        pressure_path: &Path,
        heights_path: Option<&Path>,
        band: Option<(f64, f64)>,
    ) -> Result<Self> {
        let (labels, lmeta) = open_label_rows(labels_path)?;
        let FieldRows { rows: mut pressure, meta: pmeta } = open_field_rows(pressure_path)?;
        let (nx, ny) = (pressure.nx(), pressure.ny());
        if (labels.ny(), labels.nx()) != (ny, nx) {
            let e = Error::input(format!(
                "labels {} are {:?} but pressure {} is {:?} (rows, columns)",
                labels_path.display(),
                (labels.ny(), labels.nx()),
                pressure_path.display(),
                (ny, nx)
            ));
            return Err(after_undefined(&mut pressure, pressure_path, e));
        }
        let heights = match heights_path.map(|p| open_heights(p, (ny, nx))).transpose() {
            Ok(h) => h,
            Err(e) => return Err(after_undefined(&mut pressure, pressure_path, e)),
        };
        // The labels say whether clusters wrap around (hk-label --open), the pressure the spacing.
        let grid = crate::grid::Grid::of(&pmeta, nx, ny).with_periodic(lmeta.periodic);
        let band = band.or_else(|| find_band(&pmeta));
        if let Some((l, s)) = band.filter(|(l, s)| !(*l > 0.0 && s > l && s.is_finite())) {
            let e =
                Error::input(format!("the band must have 0 < q_l < q_s, got q_l = {l}, q_s = {s}"));
            return Err(after_undefined(&mut pressure, pressure_path, e));
        }
        Ok(OpenRun { labels, pressure, heights, grid, band })
    }
}

impl ContactRange {
    /// Take in the contact nodes (label ≠ 0) of one row of labels, pressures and heights (if
    /// any); returns how many there are.
    fn add_row(&mut self, l: &[u32], p: &[f64], h: Option<&[f64]>) -> usize {
        let mut nodes = 0;
        for x in (0..l.len()).filter(|x| l[*x] != 0) {
            nodes += 1;
            self.p_max = self.p_max.max(p[x]);
            self.p_abs_max = self.p_abs_max.max(p[x].abs());
            if let Some(h) = h {
                let v = h[x];
                self.heights += 1;
                self.h_lo = self.h_lo.min(v);
                self.h_hi = self.h_hi.max(v);
                if v.is_finite() {
                    self.finite_heights += 1;
                    self.h_abs_max = self.h_abs_max.max(v.abs());
                }
            }
        }
        nodes
    }
}

/// Refuse pressures whose loads would leave the range of a double: loads are Σ p·dx·dy, and
/// with every one of `nodes` nodes at the largest pressure magnitude `p_max` they must stay
/// below 1e300, with room for the sums and moments of the tables.
pub fn check_load_range(p_max: f64, node_area: f64, nodes: usize) -> Result<()> {
    let bound = p_max * node_area * nodes as f64;
    if !(bound < 1e300) {
        return Err(Error::input(format!(
            "pressures up to {p_max:e} on nodes of {node_area:e} (dx·dy) make loads beyond the \
             range of a double (p·dx·dy·nodes must stay below 1e300): give the pressure or the \
             pixel size in a larger unit"
        )));
    }
    Ok(())
}

/// The heights at `path` to be read row by row, refused unless of the pressure field's
/// `shape` (rows, columns).
fn open_heights(path: &Path, shape: (usize, usize)) -> Result<Rows<f64>> {
    let h = open_field_rows(path)?.rows;
    if (h.ny(), h.nx()) != shape {
        return Err(Error::input_at(
            format!("heights are {:?}, pressure is {:?}", (h.ny(), h.nx()), shape),
            path,
        ));
    }
    Ok(h)
}

/// Read the runs of (labels, pressure) `pairs` in order, with `heights[k]` for run k where
/// given (see [`ClusterRun::read`], `keep` the fields open for [`contact_distributions`]); the
/// first refusal stops.
pub fn read_runs(
    pairs: &[(&Path, &Path)],
    heights: &[impl AsRef<Path>],
    band: Option<(f64, f64)>,
    keep: bool,
) -> Result<Vec<ClusterRun>> {
    pairs
        .iter()
        .enumerate()
        .map(|(k, (l, p))| ClusterRun::read(l, p, heights.get(k).map(AsRef::as_ref), band, keep))
        .collect()
}

/// The mean over the runs of one number per run.
fn mean_over_runs(runs: &[ClusterRun], f: impl Fn(&ClusterRun) -> f64) -> f64 {
    runs.iter().map(f).sum::<f64>() / runs.len() as f64
}

/// The per-cluster table of one run, one row per cluster in label order (a copy of
/// [`ClusterRun::clusters`], the rows `cluster-stats -o` writes).
pub fn cluster_rows(run: &ClusterRun) -> Vec<Cluster> {
    run.clusters.clone()
}

/// One group of the load–area plot: means over `clusters` clusters consecutive in area.
#[derive(Clone, Debug, PartialEq)]
pub struct LoadAreaGroup {
    /// Mean A_c of the group's clusters (grid unit²).
    pub area: f64,
    /// Mean L_c of the group's clusters (pressure unit × grid unit²).
    pub load: f64,
    /// Mean of (A_c/A_real)(q_s/q_l)², each cluster normalised by its own run (the sort key).
    pub area_norm: f64,
    /// Mean of (L_c/L)(q_s/q_l)², each cluster normalised by its own run's total load L.
    pub load_norm: f64,
    /// Standard error of the group's mean normalised load (the scatter of its clusters);
    /// `None` for a group of one.
    pub load_norm_se: Option<f64>,
    /// Number of clusters averaged (`group`, fewer in the last group).
    pub clusters: usize,
}

/// Load against area (paper Fig. 2) over one run or several pooled (an ensemble of seeds):
/// every cluster in the paper's normalisation by its own run (A_c/A_real and L_c/L, times
/// `ratio2` = (q_s/q_l)² of that run), all sorted by normalised area and averaged over
/// consecutive groups of `group`.
pub fn load_area_groups(runs: &[(&[Cluster], f64)], group: usize) -> Vec<LoadAreaGroup> {
    let mut points: Vec<[f64; 4]> = Vec::new();
    for (clusters, ratio2) in runs {
        let a_real: f64 = clusters.iter().map(|c| c.area).sum();
        let total: f64 = clusters.iter().map(|c| c.load).sum();
        points.extend(
            clusters
                .iter()
                .map(|c| [c.area / a_real * ratio2, c.load / total * ratio2, c.area, c.load]),
        );
    }
    points.sort_by(|a, b| a[0].total_cmp(&b[0]).then(a[1].total_cmp(&b[1])));
    points
        .chunks(group.max(1))
        .map(|g| {
            let mean = |k: usize| g.iter().map(|p| p[k]).sum::<f64>() / g.len() as f64;
            let loads: Vec<f64> = g.iter().map(|p| p[1]).collect();
            LoadAreaGroup {
                area: mean(2),
                load: mean(3),
                area_norm: mean(0),
                load_norm: mean(1),
                load_norm_se: mean_and_standard_error(&loads).1,
                clusters: g.len(),
            }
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

/// The unit of the pressures of P(p) ([`PressureBins`]).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum PressureUnit {
    /// The unit of the pressure field.
    Field,
    /// Each run's mean contact pressure p_c = L / A_real (the mean over its contact nodes), so
    /// that runs of different loads and resolutions line up; the densities are then per p_c.
    MeanContact,
}

/// P(p) as [`contact_distributions`] makes it: `bins` linear bins over [0, `pressure_max`)
/// (pressures beyond left out), or up to the largest pressure when `pressure_max` is `None`,
/// pressures and `pressure_max` in `unit`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct PressureBins {
    /// Linear bins.
    pub bins: usize,
    /// The upper end of the bins, in `unit`; `None` for the largest pressure.
    pub pressure_max: Option<f64>,
    /// The unit of the pressures.
    pub unit: PressureUnit,
}

/// What [`contact_distributions`] makes, each table only if asked for.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct ContactTables {
    /// P(h).
    pub heights: Option<Vec<HeightBin>>,
    /// P(p).
    pub pressures: Option<Vec<PressureBin>>,
}

/// The distributions of the pooled contact nodes, each made only if asked for:
///
/// - P(h) of the contact-node heights in `height_bins` linear bins over their range, with the
///   maximum-likelihood Gaussian of the pooled sample beside each bin and each bin's spread over
///   the runs; empty when no run has a contact node with a height.
/// - P(p) of the contact pressures ([`PressureBins`]); empty when no pressure is kept or the
///   bins have no width.
///
/// The runs must have been read with `keep` ([`read_runs`]). Their fields are swept once or
/// twice more, run after run, whatever is asked (the Gaussian's mean, then the spread about it;
/// each run's mean contact pressure, then the counts in its unit), so that every sum is taken
/// over the pooled sample in the order it would have in memory: the same numbers as from the
/// values held.
pub fn contact_distributions(
    runs: &mut [ClusterRun],
    height_bins: Option<usize>,
    pressure: Option<PressureBins>,
) -> Result<ContactTables> {
    let mut h = height_bins.map(|bins| HeightSweep::new(runs, bins));
    let mut p = pressure.map(|bins| PressureSweep::new(runs, bins));
    let first_h = h.as_ref().is_some_and(|h| h.total > 0);
    let first_p = p.as_ref().is_some_and(|p| p.bins.unit == PressureUnit::MeanContact);
    if first_h || first_p {
        sweep(runs, first_p, first_h, |k, pv, hv| {
            if let Some(h) = h.as_mut().filter(|_| first_h) {
                h.first(k, hv);
            }
            if let Some(p) = p.as_mut().filter(|_| first_p) {
                p.first(k, pv);
            }
        })?;
    }
    if let Some(p) = &mut p {
        p.bin();
    }
    let second_h = h.as_ref().is_some_and(|h| h.finite > 0);
    let second_p = p.as_ref().is_some_and(|p| p.hist.is_some());
    if second_h || second_p {
        let mean = h.as_ref().map_or(f64::NAN, |h| h.sum / h.finite as f64);
        sweep(runs, second_p, second_h, |k, pv, hv| {
            if let Some(h) = h.as_mut().filter(|_| second_h) {
                h.second(hv, mean);
            }
            if let Some(p) = p.as_mut().filter(|_| second_p) {
                p.second(k, pv);
            }
        })?;
    }
    Ok(ContactTables { heights: h.map(|h| h.table()), pressures: p.map(|p| p.table(runs)) })
}

/// Call `f(run, pressure, height)` at every contact node of every run, in run order and raster
/// order, reading the pressures and heights only where asked (NaN where not read).
fn sweep(
    runs: &mut [ClusterRun],
    pressure: bool,
    heights: bool,
    mut f: impl FnMut(usize, f64, f64),
) -> Result<()> {
    for (k, run) in runs.iter_mut().enumerate() {
        let RunSources { labels, pressure: p_rows, heights: h_rows } =
            run.sources.as_mut().ok_or_else(|| {
                Error::Failed("the runs were read without keeping their fields".into())
            })?;
        let mut h_rows = h_rows.as_mut().filter(|_| heights);
        if !pressure && h_rows.is_none() {
            continue;
        }
        labels.rewind()?;
        if pressure {
            p_rows.rewind()?;
        }
        if let Some(h) = &mut h_rows {
            h.rewind()?;
        }
        for _ in 0..labels.ny() {
            let l = labels.next_row()?;
            let p = if pressure { Some(p_rows.next_row()?) } else { None };
            let h = match &mut h_rows {
                Some(h) => Some(h.next_row()?),
                None => None,
            };
            for x in (0..l.len()).filter(|x| l[*x] != 0) {
                f(k, p.map_or(f64::NAN, |p| p[x]), h.map_or(f64::NAN, |h| h[x]));
            }
        }
    }
    Ok(())
}

/// P(h) over the sweeps: the pooled sample as [`crate::stats::gaussian_fit`] takes it (in
/// units of its largest finite magnitude: the mean of the first sweep, the spread about it of
/// the second) and as [`crate::stats::linear_histogram`] and
/// [`crate::stats::density_standard_errors`] count it (in the first).
struct HeightSweep {
    /// Contact heights, all and the finite ones.
    total: usize,
    finite: usize,
    scale: f64,
    hist: LinearCounts,
    edges: Vec<Bin>,
    per_run: Vec<RunDensity>,
    /// Σ h/scale, then Σ (h/scale − mean)², over the finite heights.
    sum: f64,
    m2: f64,
}

impl HeightSweep {
    fn new(runs: &[ClusterRun], bins: usize) -> Self {
        let lo = runs.iter().fold(f64::INFINITY, |m, r| m.min(r.contact.h_lo));
        let hi = runs.iter().fold(f64::NEG_INFINITY, |m, r| m.max(r.contact.h_hi));
        let scale = runs.iter().fold(0.0f64, |m, r| m.max(r.contact.h_abs_max));
        let hist = LinearCounts::new(bins, lo, hi);
        let edges = hist.bins();
        HeightSweep {
            total: runs.iter().map(|r| r.contact.heights).sum(),
            finite: runs.iter().map(|r| r.contact.finite_heights).sum(),
            scale: if scale > 0.0 { scale } else { 1.0 },
            per_run: runs.iter().map(|_| RunDensity::new(&edges)).collect(),
            hist,
            edges,
            sum: 0.0,
            m2: 0.0,
        }
    }

    fn first(&mut self, run: usize, h: f64) {
        let v = h / self.scale;
        if v.is_finite() {
            self.sum += v;
        }
        self.hist.add(h);
        self.per_run[run].add(h, &self.edges);
    }

    fn second(&mut self, h: f64, mean: f64) {
        let v = h / self.scale;
        if v.is_finite() {
            let d = v - mean;
            self.m2 += d * d;
        }
    }

    fn table(self) -> Vec<HeightBin> {
        if self.total == 0 {
            return Vec::new();
        }
        let n = self.finite as f64;
        let (mean, sd) = (self.sum / n * self.scale, (self.m2 / n).sqrt() * self.scale);
        let densities: Vec<Vec<f64>> =
            self.per_run.iter().map(|d| d.densities(&self.edges)).collect();
        let spread = density_spread(self.edges.len(), &densities);
        let runs = self.per_run.len();
        self.hist
            .bins()
            .iter()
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
                    runs,
                    gauss_density,
                    gauss_mean: mean,
                    gauss_sd: sd,
                }
            })
            .collect()
    }
}

/// How one run's pressures enter P(p).
#[derive(Clone, Copy, Debug)]
enum Scale {
    /// As they are (the field's unit).
    Same,
    /// Divided by the run's mean contact pressure.
    Divide(f64),
    /// Left out (no contact, or no load on it: nothing to scale by).
    Skip,
}

/// P(p) over the sweeps: in the contact unit, each run's mean contact pressure from the first
/// sweep (in units of its largest magnitude); the counts in the second.
struct PressureSweep {
    bins: PressureBins,
    /// Each run's contact nodes, largest pressure and largest magnitude.
    contact: Vec<(usize, f64, f64)>,
    /// Σ p/max|p| of each run (contact unit).
    sums: Vec<f64>,
    scales: Vec<Scale>,
    /// The upper end of the bins, and the values there are in all.
    top: f64,
    pooled: usize,
    /// The counts, once the bins are known and have a width.
    hist: Option<LinearCounts>,
    edges: Vec<Bin>,
    per_run: Vec<RunDensity>,
    kept: usize,
}

impl PressureSweep {
    fn new(runs: &[ClusterRun], bins: PressureBins) -> Self {
        let contact: Vec<(usize, f64, f64)> =
            runs.iter().map(|r| (r.contact_nodes, r.contact.p_max, r.contact.p_abs_max)).collect();
        PressureSweep {
            bins,
            sums: vec![0.0; contact.len()],
            scales: vec![Scale::Same; contact.len()],
            contact,
            top: 0.0,
            pooled: 0,
            hist: None,
            edges: Vec::new(),
            per_run: Vec::new(),
            kept: 0,
        }
    }

    fn first(&mut self, run: usize, p: f64) {
        self.sums[run] += p / self.contact[run].2;
    }

    /// The unit of each run, the extent of the bins and the bins themselves.
    fn bin(&mut self) {
        if self.bins.unit == PressureUnit::MeanContact {
            for (k, &(n, _, abs_max)) in self.contact.iter().enumerate() {
                let mean = self.sums[k] / n as f64 * abs_max;
                self.scales[k] =
                    if mean > 0.0 && mean.is_finite() { Scale::Divide(mean) } else { Scale::Skip };
            }
        }
        // The largest value in the unit: division by a positive mean keeps the order, so the
        // largest quotient is the quotient of the largest pressure.
        let mut largest = 0.0f64;
        for (&(n, max, _), scale) in self.contact.iter().zip(&self.scales) {
            let max = match scale {
                Scale::Same => max,
                Scale::Divide(mean) => max / mean,
                Scale::Skip => continue,
            };
            self.pooled += n;
            largest = largest.max(max);
        }
        self.top = self.bins.pressure_max.unwrap_or(largest);
        if self.top / self.bins.bins as f64 > 0.0 {
            let hist = LinearCounts::new(self.bins.bins, 0.0, self.top);
            self.edges = hist.bins();
            self.per_run = self.contact.iter().map(|_| RunDensity::new(&self.edges)).collect();
            self.hist = Some(hist);
        }
    }

    fn second(&mut self, run: usize, p: f64) {
        let v = match self.scales[run] {
            Scale::Same => p,
            Scale::Divide(mean) => p / mean,
            Scale::Skip => return,
        };
        if self.bins.pressure_max.is_none() || v < self.top {
            if let Some(h) = &mut self.hist {
                h.add(v);
                self.per_run[run].add(v, &self.edges);
                self.kept += 1;
            }
        }
    }

    fn table(self, runs: &[ClusterRun]) -> Vec<PressureBin> {
        let Some(hist) = self.hist.filter(|_| self.kept > 0) else { return Vec::new() };
        let width = self.top / self.bins.bins as f64;
        let all_nodes: usize = runs.iter().map(|r| r.nodes).sum();
        let densities: Vec<Vec<f64>> =
            self.per_run.iter().map(|d| d.densities(&self.edges)).collect();
        let spread = density_spread(self.edges.len(), &densities);
        hist.bins()
            .iter()
            .zip(spread)
            .map(|(b, se)| PressureBin {
                p_lo: b.lo,
                p_hi: b.hi,
                p: 0.5 * (b.lo + b.hi),
                count: b.count,
                density: b.count as f64 / (self.pooled as f64 * width),
                density_nominal: b.count as f64 / (all_nodes as f64 * width),
                density_se: se,
                runs: runs.len(),
            })
            .collect()
    }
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
        contact_nodes: r.contact_nodes,
        real_area: a_real,
        area_fraction: a_real / nominal,
        total_load,
        mean_pressure: total_load / nominal,
        contacts_per_area: clusters as f64 / nominal,
        mean_contact_area: (clusters > 0).then(|| a_real / clusters as f64),
    }
}
