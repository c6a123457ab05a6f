//! Contact clusters: Hoshen–Kopelman labelling (4-connectivity, optional periodic wrap), the
//! per-cluster table, and the distributions of the paper's Figs. 2–7.

use crate::grid::Grid;
use crate::{Error, Result};
use rayon::prelude::*;
use std::collections::{BTreeMap, VecDeque};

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
/// For a field read row by row (larger than memory), [`RowLabeller`] gives the same labels.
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

/// The first pass of Hoshen–Kopelman over a field fed one row at a time (a field larger than
/// memory, read from its file): provisional labels in raster order, their equivalences in a
/// union–find forest, the wrap-around joins of a periodic grid; [`RowLabeller::finish`] then
/// numbers the clusters as [`hoshen_kopelman`] does, and a second pass over the same rows
/// ([`Numbering::relabel`]) gives every node its final label.
///
/// Memory: 4 bytes per provisional label (three times that for a moment while the forest
/// doubles), and four rows of `nx` labels (16 bytes per node of a row). A provisional label is
/// made where a contact node has no contact to its left or above: one per cluster and one per
/// branch that joins a cluster further down, so at most half the nodes (a checkerboard) and
/// for a contact map a small multiple of the clusters.
pub struct RowLabeller {
    nx: usize,
    threshold: f64,
    periodic: bool,
    /// The union–find forest over provisional labels; `parent[0]` is unused (no contact).
    parent: Vec<u32>,
    /// The provisional labels of the row above, then of the current row.
    up: Vec<u32>,
    row: Vec<u32>,
    /// The provisional labels of the first row, joined to the last at the end (periodic).
    first: Vec<u32>,
    rows: usize,
}

impl RowLabeller {
    /// Label rows of `nx` nodes, a node in contact where its value exceeds `threshold`; on a
    /// `periodic` grid the first and last columns (and rows) are neighbours.
    pub fn new(nx: usize, threshold: f64, periodic: bool) -> Self {
        RowLabeller {
            nx,
            threshold,
            periodic,
            parent: vec![0],
            up: vec![0; nx],
            row: vec![0; nx],
            first: Vec::new(),
            rows: 0,
        }
    }

    /// The next row of values (`nx` of them). Refuses a field of more provisional labels than
    /// uint32 can number.
    pub fn push_row(&mut self, values: &[f64]) -> Result<()> {
        assert_eq!(values.len(), self.nx);
        std::mem::swap(&mut self.up, &mut self.row);
        let above = self.rows > 0;
        let (parent, up, row) = (&mut self.parent, &self.up, &mut self.row);
        let mut left = 0u32;
        for x in 0..self.nx {
            if values[x] <= self.threshold {
                row[x] = 0;
                left = 0;
                continue;
            }
            let u = if above { up[x] } else { 0 };
            let l = match (left, u) {
                (0, 0) => {
                    let k = u32::try_from(parent.len()).map_err(|_| too_many_labels())?;
                    parent.push(k);
                    k
                }
                (l, 0) => l,
                (0, u) => u,
                (l, u) if l == u => l,
                (l, u) => union(parent, l, u),
            };
            row[x] = l;
            left = l;
        }
        if self.periodic && self.nx > 1 && row[0] != 0 && row[self.nx - 1] != 0 {
            union(parent, row[0], row[self.nx - 1]);
        }
        if self.rows == 0 {
            self.first = row.clone();
        }
        self.rows += 1;
        Ok(())
    }

    /// After the last row: join the first and last rows of a periodic grid, and number the
    /// clusters 1..K in raster order of their first node, as [`hoshen_kopelman`] does.
    pub fn finish(mut self) -> Numbering {
        if self.periodic && self.rows > 1 {
            for x in 0..self.nx {
                let (a, b) = (self.first[x], self.row[x]);
                if a != 0 && b != 0 {
                    union(&mut self.parent, a, b);
                }
            }
        }
        // Unions keep the smaller label as root, so parent[i] ≤ i: in one ascending pass every
        // entry becomes its cluster's final number, a root the next number, any other label its
        // parent's (already final) number. A root is its cluster's smallest label, made at the
        // cluster's first node in raster order: the numbering is that of `hoshen_kopelman`.
        let mut count = 0u32;
        for i in 1..self.parent.len() {
            let p = self.parent[i];
            self.parent[i] = if p as usize == i {
                count += 1;
                count
            } else {
                self.parent[p as usize]
            };
        }
        Numbering { finals: self.parent, count: count as usize, threshold: self.threshold }
    }
}

fn too_many_labels() -> Error {
    Error::Failed("more clusters than uint32 labels can number".into())
}

/// The clusters of a [`RowLabeller`]: the final number of every provisional label.
pub struct Numbering {
    /// The final label of each provisional one (index 0: no contact).
    finals: Vec<u32>,
    count: usize,
    threshold: f64,
}

impl Numbering {
    /// Number of clusters, K.
    pub fn count(&self) -> usize {
        self.count
    }

    /// The second pass: give the same rows again, in order, to [`Relabel::row`].
    pub fn relabel(&self) -> Relabel<'_> {
        Relabel { finals: &self.finals, next: 0, threshold: self.threshold, up: Vec::new() }
    }
}

/// The second pass over the rows of a [`RowLabeller`]: each node's final label, 0 for no
/// contact. A node takes its left neighbour's label, else the one above it, else it is where the
/// first pass made its next provisional label: the same choices, so the same labels.
pub struct Relabel<'a> {
    finals: &'a [u32],
    /// The last provisional label made.
    next: u32,
    threshold: f64,
    /// The final labels of the row above (empty before the first row).
    up: Vec<u32>,
}

impl Relabel<'_> {
    /// The labels of the next row of `values` into `out` (both `nx` long).
    pub fn row(&mut self, values: &[f64], out: &mut [u32]) {
        let mut left = 0u32;
        for x in 0..values.len() {
            let l = if values[x] <= self.threshold {
                0
            } else if left != 0 {
                left
            } else {
                match self.up.get(x) {
                    Some(&u) if u != 0 => u,
                    _ => {
                        self.next += 1;
                        self.finals[self.next as usize]
                    }
                }
            };
            out[x] = l;
            left = l;
        }
        self.up.clear();
        self.up.extend_from_slice(out);
    }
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
