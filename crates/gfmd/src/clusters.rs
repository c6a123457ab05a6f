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
    pub label: u32,
    pub nodes: usize,
    pub area: f64,
    pub load: f64,
    pub max_pressure: f64,
    /// Edges from a cluster node to a non-contact node (edges at an open boundary not counted).
    pub perimeter: usize,
    pub centroid_x: f64,
    pub centroid_y: f64,
    /// Mean height of the surface under the cluster (NaN without heights).
    pub mean_height: f64,
}

pub struct ClusterInput<'a> {
    pub labels: &'a [u32],
    pub pressure: &'a [f64],
    pub heights: Option<&'a [f64]>,
    pub grid: Grid,
}

/// Per-cluster table, ordered by label. The centroid on a periodic grid is the circular mean
/// along each axis, so a cluster that crosses an edge is placed where it is, not in the middle.
pub fn cluster_table(input: &ClusterInput) -> Vec<Cluster> {
    let (nx, ny) = (input.grid.nx, input.grid.ny);
    let k = input.labels.iter().copied().max().unwrap_or(0) as usize;
    // Labels of hk-label run 1..K with K at most the number of nodes; a map from elsewhere may
    // use any labels (one of 4294967295): then they are ranked, so memory goes by their count.
    let ranked: Option<Vec<u32>> = (k > input.labels.len()).then(|| {
        let mut u: Vec<u32> = input.labels.iter().copied().filter(|l| *l != 0).collect();
        u.sort_unstable();
        u.dedup();
        u
    });
    let slot = |l: u32| -> usize {
        match &ranked {
            Some(u) => u.binary_search(&l).map_or(0, |r| r + 1),
            None => l as usize,
        }
    };
    let k = ranked.as_ref().map_or(k, |u| u.len());
    #[derive(Clone, Default)]
    struct Acc {
        nodes: usize,
        load: f64,
        pmax: f64,
        perimeter: usize,
        sx: (f64, f64),
        sy: (f64, f64),
        height: f64,
    }
    let mut acc = vec![Acc::default(); k + 1];
    let (tx, ty) = (2.0 * std::f64::consts::PI / nx as f64, 2.0 * std::f64::consts::PI / ny as f64);
    for y in 0..ny {
        for x in 0..nx {
            let i = y * nx + x;
            if input.labels[i] == 0 {
                continue;
            }
            let a = &mut acc[slot(input.labels[i])];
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
            let mut edge = |j: Option<usize>| {
                if let Some(j) = j {
                    if input.labels[j] == 0 {
                        a.perimeter += 1;
                    }
                }
            };
            let wrap = input.grid.periodic;
            edge(if x > 0 {
                Some(i - 1)
            } else if wrap {
                Some(i + nx - 1)
            } else {
                None
            });
            edge(if x + 1 < nx {
                Some(i + 1)
            } else if wrap {
                Some(i + 1 - nx)
            } else {
                None
            });
            edge(if y > 0 {
                Some(i - nx)
            } else if wrap {
                Some(i + (ny - 1) * nx)
            } else {
                None
            });
            edge(if y + 1 < ny {
                Some(i + nx)
            } else if wrap {
                Some(x)
            } else {
                None
            });
        }
    }
    let cell = input.grid.node_area();
    let circular = |s: (f64, f64), step: f64, n: usize| {
        let angle = s.1.atan2(s.0).rem_euclid(2.0 * std::f64::consts::PI);
        (angle / step).rem_euclid(n as f64)
    };
    acc.iter()
        .enumerate()
        .skip(1)
        .filter(|(_, a)| a.nodes > 0)
        .map(|(l, a)| {
            let nf = a.nodes as f64;
            let (cx, cy) = if input.grid.periodic {
                (circular(a.sx, tx, nx), circular(a.sy, ty, ny))
            } else {
                (a.sx.0 / nf, a.sy.0 / nf)
            };
            Cluster {
                label: ranked.as_ref().map_or(l as u32, |u| u[l - 1]),
                nodes: a.nodes,
                area: nf * cell,
                load: a.load * cell,
                max_pressure: a.pmax,
                perimeter: a.perimeter,
                centroid_x: cx * input.grid.dx,
                centroid_y: cy * input.grid.dy,
                mean_height: if input.heights.is_some() { a.height / nf } else { f64::NAN },
            }
        })
        .collect()
}

/// One group of the load–area plot: means over `clusters` clusters consecutive in area.
#[derive(Clone, Debug, PartialEq)]
pub struct LoadAreaGroup {
    pub area: f64,
    pub load: f64,
    /// A_c/A_real and L_c/L times (q_s/q_l)², each cluster normalised by its own run.
    pub area_norm: f64,
    pub load_norm: f64,
    /// Standard error of the group's mean normalised load (the scatter of its clusters).
    pub load_norm_se: Option<f64>,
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
