//! The cluster table and the distributions of P(h) and P(p) as they were computed before the
//! streaming sweeps, over whole fields and whole samples in memory, kept verbatim (but for the
//! inputs) as the reference that the streaming code must match byte for byte.

#![allow(dead_code, clippy::neg_cmp_op_on_partial_ord)] // verbatim, as it was

use gfmd::cluster_tables::{Cluster, ClusterInput, HeightBin, PressureBin, PressureUnit};
use gfmd::grid::Grid;
use gfmd::stats::{density_standard_errors, gaussian_fit, linear_histogram};

/// What the distributions took of one run: its contact nodes' values, in raster order.
pub struct ClusterRun {
    /// The pressure of every contact node.
    pub contact_pressures: Vec<f64>,
    /// The height of every contact node (empty without heights).
    pub contact_heights: Vec<f64>,
    /// All nodes of the grid.
    pub nodes: usize,
}

/// Per-cluster table, ordered by label. The centroid on a periodic grid is the circular mean
/// along each axis, so a cluster that crosses an edge is placed where it is, not in the middle.
pub fn cluster_table(input: &ClusterInput) -> Vec<Cluster> {
    let slots = LabelSlots::new(input.labels);
    cluster_sums(input, &slots)
        .iter()
        .enumerate()
        .skip(1)
        .filter(|(_, s)| s.nodes > 0)
        .map(|(l, s)| s.cluster(slots.label(l), input))
        .collect()
}

/// Where each label's sums go. Labels of hk-label run 1..K with K at most the number of nodes
/// and are their own slots; a map from elsewhere may use any labels (one of 4294967295): then
/// they are ranked, so memory goes by their count.
struct LabelSlots {
    /// The distinct non-zero labels in ascending order, when they are ranked.
    ranked: Option<Vec<u32>>,
    /// The largest slot (slot 0 collects nothing).
    count: usize,
}

impl LabelSlots {
    fn new(labels: &[u32]) -> Self {
        let k = labels.iter().copied().max().unwrap_or(0) as usize;
        let ranked: Option<Vec<u32>> = (k > labels.len()).then(|| {
            let mut u: Vec<u32> = labels.iter().copied().filter(|l| *l != 0).collect();
            u.sort_unstable();
            u.dedup();
            u
        });
        let count = ranked.as_ref().map_or(k, |u| u.len());
        LabelSlots { ranked, count }
    }

    /// The slot of label `l`.
    fn slot(&self, l: u32) -> usize {
        match &self.ranked {
            Some(u) => u.binary_search(&l).map_or(0, |r| r + 1),
            None => l as usize,
        }
    }

    /// The label whose sums are in `slot` (≥ 1).
    fn label(&self, slot: usize) -> u32 {
        self.ranked.as_ref().map_or(slot as u32, |u| u[slot - 1])
    }
}

/// The running sums of one cluster over its nodes, in raster order.
#[derive(Clone, Default)]
struct ClusterSums {
    nodes: usize,
    /// Σ p (times dx dy only at the end).
    load: f64,
    pmax: f64,
    perimeter: usize,
    /// Σ (cos, sin) of the node's angle along x on a periodic grid, else (Σ x, 0).
    sx: (f64, f64),
    /// The same along y.
    sy: (f64, f64),
    /// Σ h.
    height: f64,
}

/// The angle of one node step along x and along y on a periodic grid: 2π/nx, 2π/ny.
fn angle_steps(grid: &Grid) -> (f64, f64) {
    (2.0 * std::f64::consts::PI / grid.nx as f64, 2.0 * std::f64::consts::PI / grid.ny as f64)
}

/// The sums of every cluster, indexed by slot, over all nodes in raster order.
fn cluster_sums(input: &ClusterInput, slots: &LabelSlots) -> Vec<ClusterSums> {
    let (nx, ny) = (input.grid.nx, input.grid.ny);
    let mut acc = vec![ClusterSums::default(); slots.count + 1];
    let (tx, ty) = angle_steps(&input.grid);
    for y in 0..ny {
        for x in 0..nx {
            let i = y * nx + x;
            if input.labels[i] == 0 {
                continue;
            }
            let a = &mut acc[slots.slot(input.labels[i])];
            a.nodes += 1;
            let p = input.pressure[i];
            a.load += p;
            a.pmax = a.pmax.max(p);
            if input.grid.periodic {
                a.sx.0 += (tx * x as f64).cos();
                a.sx.1 += (tx * x as f64).sin();
                a.sy.0 += (ty * y as f64).cos();
                a.sy.1 += (ty * y as f64).sin();
            } else {
                a.sx.0 += x as f64;
                a.sy.0 += y as f64;
            }
            if let Some(h) = input.heights {
                a.height += h[i];
            }
            a.perimeter += open_edges(input, x, y);
        }
    }
    acc
}

/// Edges from node (x, y) to a non-contact node: its four neighbours, wrapping around on a
/// periodic grid, none beyond an open edge.
fn open_edges(input: &ClusterInput, x: usize, y: usize) -> usize {
    let (nx, ny) = (input.grid.nx, input.grid.ny);
    let i = y * nx + x;
    let wrap = input.grid.periodic;
    let neighbours = [
        if x > 0 {
            Some(i - 1)
        } else if wrap {
            Some(i + nx - 1)
        } else {
            None
        },
        if x + 1 < nx {
            Some(i + 1)
        } else if wrap {
            Some(i + 1 - nx)
        } else {
            None
        },
        if y > 0 {
            Some(i - nx)
        } else if wrap {
            Some(i + (ny - 1) * nx)
        } else {
            None
        },
        if y + 1 < ny {
            Some(i + nx)
        } else if wrap {
            Some(x)
        } else {
            None
        },
    ];
    neighbours.iter().flatten().filter(|j| input.labels[**j] == 0).count()
}

/// The position in [0, n) nodes of the circular mean of angles with these sums of (cos, sin),
/// `step` the angle of one node.
fn circular_position(s: (f64, f64), step: f64, n: usize) -> f64 {
    let angle = s.1.atan2(s.0).rem_euclid(2.0 * std::f64::consts::PI);
    (angle / step).rem_euclid(n as f64)
}

impl ClusterSums {
    /// The table row of the cluster `label` with these sums.
    fn cluster(&self, label: u32, input: &ClusterInput) -> Cluster {
        let (nx, ny) = (input.grid.nx, input.grid.ny);
        let (tx, ty) = angle_steps(&input.grid);
        let cell = input.grid.node_area();
        let nf = self.nodes as f64;
        let (cx, cy) = if input.grid.periodic {
            (circular_position(self.sx, tx, nx), circular_position(self.sy, ty, ny))
        } else {
            (self.sx.0 / nf, self.sy.0 / nf)
        };
        Cluster {
            label,
            nodes: self.nodes,
            area: nf * cell,
            load: self.load * cell,
            max_pressure: self.pmax,
            perimeter: self.perimeter,
            centroid_x: cx * input.grid.dx,
            centroid_y: cy * input.grid.dy,
            mean_height: if input.heights.is_some() { self.height / nf } else { f64::NAN },
        }
    }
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
