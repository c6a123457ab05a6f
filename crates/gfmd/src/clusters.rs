//! Contact clusters: Hoshen–Kopelman labelling (4-connectivity, optional periodic wrap), the
//! per-cluster table, and the distributions of the paper's Figs. 2–7.

use crate::grid::Grid;
use rayon::prelude::*;
use std::collections::VecDeque;

/// Label the nodes whose value exceeds `threshold`. Returns labels (0 = none, 1..=K numbered in
/// raster order of each cluster's first node) and K. On a periodic grid a cluster that crosses
/// an edge is one cluster.
///
/// Hoshen–Kopelman on horizontal stripes in parallel: each stripe is scanned with its own
/// provisional labels (offset so that they never collide), the stripes are joined by unions along
/// their borders (and along the wrap-around edges), and the final numbers are assigned from the
/// union-find forest. Unions always keep the smaller label as root, and provisional labels grow
/// in raster order, so each cluster's root is its first node's label: ranking the roots gives
/// the raster-order numbering directly, and the result does not depend on the stripe count.
pub fn hoshen_kopelman(values: &[f64], grid: Grid, threshold: f64) -> (Vec<u32>, usize) {
    let (nx, ny, periodic) = (grid.nx, grid.ny, grid.periodic);
    assert_eq!(values.len(), nx * ny);
    let mut labels = vec![0u32; nx * ny];
    if nx == 0 || ny == 0 {
        return (labels, 0);
    }
    let stripes = rayon::current_num_threads().clamp(1, 64).min(ny);
    let rows_per = ny.div_ceil(stripes);
    let chunk = rows_per * nx;
    let local: Vec<Vec<u32>> = labels
        .par_chunks_mut(chunk)
        .zip(values.par_chunks(chunk))
        .map(|(lab, val)| scan_stripe(lab, val, nx, threshold))
        .collect();
    // Global label = local label + the number of labels of the stripes above.
    let mut offsets = Vec::with_capacity(local.len());
    let mut parent: Vec<u32> = vec![0];
    for p in &local {
        let offset = parent.len() as u32 - 1;
        offsets.push(offset);
        parent.extend(p.iter().skip(1).map(|q| q + offset));
    }
    let global = |i: usize, labels: &[u32]| {
        let l = labels[i];
        if l == 0 {
            0
        } else {
            l + offsets[i / chunk]
        }
    };
    let mut pairs: Vec<(u32, u32)> = Vec::new();
    for k in 1..local.len() {
        let y = k * rows_per;
        for x in 0..nx {
            pairs.push((global((y - 1) * nx + x, &labels), global(y * nx + x, &labels)));
        }
    }
    if periodic {
        if nx > 1 {
            for y in 0..ny {
                pairs.push((global(y * nx, &labels), global(y * nx + nx - 1, &labels)));
            }
        }
        if ny > 1 {
            for x in 0..nx {
                pairs.push((global(x, &labels), global((ny - 1) * nx + x, &labels)));
            }
        }
    }
    for (a, b) in pairs {
        if a != 0 && b != 0 {
            union(&mut parent, a, b);
        }
    }
    // parent[i] ≤ i, so one ascending pass leaves every entry pointing at its root; roots are
    // then ranked in label order, which is raster order of first appearance.
    let mut rank = vec![0u32; parent.len()];
    let mut count = 0u32;
    for i in 1..parent.len() {
        let p = parent[parent[i] as usize];
        parent[i] = p;
        if p as usize == i {
            count += 1;
            rank[i] = count;
        }
    }
    labels.par_chunks_mut(chunk).zip(offsets.par_iter()).for_each(|(lab, offset)| {
        for l in lab.iter_mut().filter(|l| **l != 0) {
            *l = rank[parent[(*l + offset) as usize] as usize];
        }
    });
    (labels, count as usize)
}

fn find(parent: &mut [u32], mut k: u32) -> u32 {
    while parent[k as usize] != k {
        let up = parent[parent[k as usize] as usize];
        parent[k as usize] = up; // path halving
        k = up;
    }
    k
}

/// Join two sets; the smaller root wins, so a root is always the smallest label of its set.
fn union(parent: &mut [u32], a: u32, b: u32) -> u32 {
    let (ra, rb) = (find(parent, a), find(parent, b));
    let (lo, hi) = if ra < rb { (ra, rb) } else { (rb, ra) };
    parent[hi as usize] = lo;
    lo
}

/// Scan one stripe with its own labels from 1; returns its parent array (index 0 unused).
fn scan_stripe(labels: &mut [u32], values: &[f64], nx: usize, threshold: f64) -> Vec<u32> {
    let rows = values.len() / nx;
    let mut parent: Vec<u32> = vec![0];
    // Row by row, carrying the left neighbour's label: the scan is mostly non-contact nodes,
    // so the common path is one comparison per node.
    for y in 0..rows {
        let (done, rest) = labels.split_at_mut(y * nx);
        let up_row = if y > 0 { &done[(y - 1) * nx..] } else { &[][..] };
        let row = &mut rest[..nx];
        let vals = &values[y * nx..(y + 1) * nx];
        let mut left = 0u32;
        for x in 0..nx {
            if vals[x] <= threshold {
                left = 0;
                continue;
            }
            let up = if y > 0 { up_row[x] } else { 0 };
            let l = match (left, up) {
                (0, 0) => {
                    let k = parent.len() as u32;
                    parent.push(k);
                    k
                }
                (l, 0) => l,
                (0, u) => u,
                (l, u) if l == u => l,
                (l, u) => union(&mut parent, l, u),
            };
            row[x] = l;
            left = l;
        }
    }
    parent
}

/// Reference labeller: breadth-first flood fill, numbered the same way. Slow and obvious.
pub fn flood_fill(values: &[f64], grid: Grid, threshold: f64) -> (Vec<u32>, usize) {
    let (nx, ny, periodic) = (grid.nx, grid.ny, grid.periodic);
    let mut labels = vec![0u32; nx * ny];
    let mut count = 0u32;
    let mut queue = VecDeque::new();
    for start in 0..nx * ny {
        if values[start] <= threshold || labels[start] != 0 {
            continue;
        }
        count += 1;
        labels[start] = count;
        queue.push_back(start);
        while let Some(i) = queue.pop_front() {
            let (x, y) = (i % nx, i / nx);
            let mut neighbours = Vec::with_capacity(4);
            if x > 0 {
                neighbours.push(i - 1);
            } else if periodic && nx > 1 {
                neighbours.push(i + nx - 1);
            }
            if x + 1 < nx {
                neighbours.push(i + 1);
            } else if periodic && nx > 1 {
                neighbours.push(i + 1 - nx);
            }
            if y > 0 {
                neighbours.push(i - nx);
            } else if periodic && ny > 1 {
                neighbours.push(i + (ny - 1) * nx);
            }
            if y + 1 < ny {
                neighbours.push(i + nx);
            } else if periodic && ny > 1 {
                neighbours.push(x);
            }
            for j in neighbours {
                if values[j] > threshold && labels[j] == 0 {
                    labels[j] = count;
                    queue.push_back(j);
                }
            }
        }
    }
    (labels, count as usize)
}

/// One row of the cluster table. Areas and loads in physical units (area = nodes·dx·dy,
/// load = Σ p dx dy).
#[derive(Clone, Debug, PartialEq)]
pub struct Cluster {
    /// The cluster's label in the label map (non-zero; 1..K from `hk-label`).
    pub label: u32,
    /// Number of grid nodes in the cluster.
    pub nodes: usize,
    /// A_c = nodes · dx · dy (grid unit²).
    pub area: f64,
    /// L_c = Σ p dx dy over the cluster's nodes (pressure unit × grid unit²).
    pub load: f64,
    /// Largest pressure on any node of the cluster.
    pub max_pressure: f64,
    /// Edges from a cluster node to a non-contact node (edges at an open boundary not counted).
    pub perimeter: usize,
    /// x of the centroid (grid unit, in [0, nx dx)); the circular mean on a periodic grid.
    pub centroid_x: f64,
    /// y of the centroid (grid unit, in [0, ny dy)); the circular mean on a periodic grid.
    pub centroid_y: f64,
    /// Mean height of the surface under the cluster (NaN without heights).
    pub mean_height: f64,
}

/// The fields [`cluster_table`] reads, all row-major (ny, nx) on `grid`.
pub struct ClusterInput<'a> {
    /// Cluster labels: 0 = no contact, any other value names a cluster.
    pub labels: &'a [u32],
    /// Contact pressure at every node (the relaxed field, e.g. `pressure.npy`).
    pub pressure: &'a [f64],
    /// Surface heights, for each cluster's mean height; `None` leaves `mean_height` NaN.
    pub heights: Option<&'a [f64]>,
    /// Size, spacing and periodicity (wrap-around of the perimeter and the centroids).
    pub grid: Grid,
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
                load_norm_se: crate::stats::mean_and_standard_error(&loads).1,
                clusters: g.len(),
            }
        })
        .collect()
}
