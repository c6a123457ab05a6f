//! Contact clusters: Hoshen–Kopelman labelling (4-connectivity, optional periodic wrap) of a
//! field in memory ([`hoshen_kopelman`]) or fed one row at a time ([`RowLabeller`]), and the
//! flood fill it is checked against ([`flood_fill`]). The tables of the labelled clusters are
//! in [`crate::cluster_tables`].

use crate::grid::Grid;
use crate::{Error, Result};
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
