//! The per-cluster table: one [`Cluster`] a cluster, summed over its nodes row by row
//! ([`TableRows`]) or over whole fields in memory ([`cluster_table`]).

use crate::grid::Grid;
use serde::{Deserialize, Deserializer, Serialize, Serializer};
use std::collections::BTreeMap;

/// One row of the cluster table, in memory and as `cluster-stats -o` writes it: one CSV column
/// per field, in this order, named by the field (or its `rename`). A new column is a field
/// here and its value in `ClusterSums` (the running sums of [`TableRows`]). Areas and loads in
/// physical units (area = nodes·dx·dy, load = Σ p dx dy).
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct Cluster {
    /// The cluster's label in the label map (non-zero; 1..K from `hk-label`); column `cluster`.
    #[serde(rename = "cluster")]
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
    /// Mean height of the surface under the cluster: NaN without heights, written as an empty
    /// field (as is any value that is not finite), and read back from one as NaN.
    #[serde(serialize_with = "empty_unless_finite", deserialize_with = "nan_if_empty")]
    pub mean_height: f64,
}

/// A value as a CSV field: empty unless finite.
fn empty_unless_finite<S: Serializer>(v: &f64, s: S) -> Result<S::Ok, S::Error> {
    v.is_finite().then_some(*v).serialize(s)
}

/// An empty CSV field as NaN, any other as its number.
fn nan_if_empty<'de, D: Deserializer<'de>>(d: D) -> Result<f64, D::Error> {
    Ok(Option::<f64>::deserialize(d)?.unwrap_or(f64::NAN))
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
/// The fields' rows go through [`TableRows`] one by one.
pub fn cluster_table(input: &ClusterInput) -> Vec<Cluster> {
    let (nx, ny) = (input.grid.nx, input.grid.ny);
    let mut table = TableRows::new(input.grid, input.heights.is_some());
    for y in 0..ny {
        let r = y * nx..(y + 1) * nx;
        let h = input.heights.map(|h| &h[r.clone()]);
        table.push_row(&input.labels[r.clone()], &input.pressure[r], h);
    }
    table.finish()
}

/// The cluster table of fields given one row at a time (labels, pressure and heights of the
/// same row together, first row to last): each cluster's sums over its nodes in raster order,
/// the same numbers as over whole fields in memory.
///
/// Memory: the running sums of each cluster, 72 bytes, in a table of at most twice the
/// clusters plus 65536 entries (three times that for a moment while it doubles), and the
/// finished table, 72 bytes a cluster ([`Cluster`]); the labels of the first row and of the
/// row above (8 bytes per node of a row), and on a periodic grid the cosine and sine of each
/// column's angle (16 bytes per node of a row).
pub struct TableRows {
    grid: Grid,
    heights: bool,
    sums: ClusterSlots,
    /// The labels of the row above.
    up: Vec<u32>,
    /// The labels of the first row (the row below the last on a periodic grid).
    first: Vec<u32>,
    /// The next row's index.
    y: usize,
    /// (cos, sin) of each column's angle on a periodic grid.
    columns: Vec<(f64, f64)>,
}

impl TableRows {
    /// An empty table on `grid`; `heights` says whether rows come with heights (else the mean
    /// heights are NaN).
    pub fn new(grid: Grid, heights: bool) -> Self {
        let (tx, _) = angle_steps(&grid);
        let columns = if grid.periodic {
            (0..grid.nx).map(|x| ((tx * x as f64).cos(), (tx * x as f64).sin())).collect()
        } else {
            Vec::new()
        };
        TableRows {
            grid,
            heights,
            sums: ClusterSlots::default(),
            up: Vec::new(),
            first: Vec::new(),
            y: 0,
            columns,
        }
    }

    /// The next row: its labels (0 = no contact), pressures and, if the table was made with
    /// heights, heights, each `nx` long.
    pub fn push_row(&mut self, labels: &[u32], pressure: &[f64], heights: Option<&[f64]>) {
        let (nx, y, wrap) = (self.grid.nx, self.y, self.grid.periodic);
        assert!(labels.len() == nx && pressure.len() == nx && y < self.grid.ny);
        let heights = heights.filter(|_| self.heights);
        let above = y > 0;
        // The edges down from the row above: its contact nodes over no contact here.
        if above {
            for (u, l) in self.up.iter().zip(labels) {
                if *u != 0 && *l == 0 {
                    self.sums.get(*u).perimeter += 1;
                }
            }
        }
        let (_, ty) = angle_steps(&self.grid);
        let (cy, sy) = ((ty * y as f64).cos(), (ty * y as f64).sin());
        for x in 0..nx {
            let l = labels[x];
            if l == 0 {
                continue;
            }
            // Edges to no contact left, right and up (up from the first row of a periodic grid
            // is the last row: counted in `finish`); none beyond an open edge.
            let left = if x > 0 { Some(labels[x - 1]) } else { wrap.then(|| labels[nx - 1]) };
            let right = if x + 1 < nx { Some(labels[x + 1]) } else { wrap.then(|| labels[0]) };
            let up = above.then(|| self.up[x]);
            let open = [left, right, up].iter().filter(|n| **n == Some(0)).count();
            let a = self.sums.node(l);
            let p = pressure[x];
            a.load += p;
            a.pmax = a.pmax.max(p);
            if wrap {
                let (c, s) = self.columns[x];
                a.sx.0 += c;
                a.sx.1 += s;
                a.sy.0 += cy;
                a.sy.1 += sy;
            } else {
                a.sx.0 += x as f64;
                a.sy.0 += y as f64;
            }
            if let Some(h) = heights {
                a.height += h[x];
            }
            a.perimeter += open;
        }
        if y == 0 {
            self.first = labels.to_vec();
        }
        self.up.clear();
        self.up.extend_from_slice(labels);
        self.y += 1;
    }

    /// The table, ordered by label, after the last row.
    pub fn finish(mut self) -> Vec<Cluster> {
        assert_eq!(self.y, self.grid.ny, "rows missing from the cluster table");
        if self.grid.periodic {
            // The first row is below the last: the edges up from the one, down from the other.
            for (f, l) in self.first.iter().zip(&self.up) {
                if *f != 0 && *l == 0 {
                    self.sums.get(*f).perimeter += 1;
                }
                if *l != 0 && *f == 0 {
                    self.sums.get(*l).perimeter += 1;
                }
            }
        }
        let (grid, heights) = (self.grid, self.heights);
        self.sums.sorted().map(|(l, s)| s.cluster(l, &grid, heights)).collect()
    }
}

/// The sums of every cluster by label. Labels below about twice the clusters seen (hk-label's
/// 1..K all are) index a table directly; others (a map from elsewhere may use any of 4294967295
/// labels) go to a sorted map, so that memory goes by the number of clusters.
#[derive(Default)]
struct ClusterSlots {
    /// Sums by label; entry 0 is unused.
    dense: Vec<ClusterSums>,
    /// Sums of labels at and beyond `dense.len()`.
    sparse: BTreeMap<u32, ClusterSums>,
    /// Clusters with a node so far.
    clusters: usize,
}

/// Labels the direct table may reach beyond twice the clusters seen.
const DENSE_SLACK: usize = 1 << 16;

impl ClusterSlots {
    /// The sums of label `l`, one node more.
    #[inline]
    fn node(&mut self, l: u32) -> &mut ClusterSums {
        let i = l as usize;
        if i >= self.dense.len() {
            self.make_room(i);
        }
        let s = match self.dense.get_mut(i) {
            Some(s) => s,
            None => self.sparse.entry(l).or_default(),
        };
        if s.nodes == 0 {
            self.clusters += 1;
        }
        s.nodes += 1;
        s
    }

    /// The sums of label `l`.
    #[inline]
    fn get(&mut self, l: u32) -> &mut ClusterSums {
        match self.dense.get_mut(l as usize) {
            Some(s) => s,
            None => self.sparse.entry(l).or_default(),
        }
    }

    /// Grow the direct table to hold label `i` if that keeps it within twice the clusters seen
    /// (and the slack), moving the sums of the labels it now holds out of the map.
    fn make_room(&mut self, i: usize) {
        let limit = 2 * self.clusters + DENSE_SLACK;
        if i >= limit {
            return;
        }
        let len = (2 * self.dense.len()).clamp(i + 1, limit);
        self.dense.resize(len, ClusterSums::default());
        let beyond = match u32::try_from(len) {
            Ok(k) => self.sparse.split_off(&k),
            Err(_) => BTreeMap::new(),
        };
        for (k, s) in std::mem::replace(&mut self.sparse, beyond) {
            self.dense[k as usize] = s;
        }
    }

    /// The clusters' sums in label order.
    fn sorted(self) -> impl Iterator<Item = (u32, ClusterSums)> {
        let dense = self.dense.into_iter().enumerate().map(|(l, s)| (l as u32, s));
        dense.chain(self.sparse).filter(|(l, s)| *l != 0 && s.nodes > 0)
    }
}

/// The running sums of one cluster over its nodes, in raster order: 72 bytes.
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

/// The position in [0, n) nodes of the circular mean of angles with these sums of (cos, sin),
/// `step` the angle of one node.
fn circular_position(s: (f64, f64), step: f64, n: usize) -> f64 {
    let angle = s.1.atan2(s.0).rem_euclid(2.0 * std::f64::consts::PI);
    (angle / step).rem_euclid(n as f64)
}

impl ClusterSums {
    /// The table row of the cluster `label` with these sums on `grid` (`heights`: whether
    /// heights were summed).
    fn cluster(&self, label: u32, grid: &Grid, heights: bool) -> Cluster {
        let (nx, ny) = (grid.nx, grid.ny);
        let (tx, ty) = angle_steps(grid);
        let cell = grid.node_area();
        let nf = self.nodes as f64;
        let (cx, cy) = if grid.periodic {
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
            centroid_x: cx * grid.dx,
            centroid_y: cy * grid.dy,
            mean_height: if heights { self.height / nf } else { f64::NAN },
        }
    }
}
