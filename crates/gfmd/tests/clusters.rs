//! Cluster labelling against a brute-force flood fill; the streaming labeller, tables and
//! distributions against the in-memory ones (byte for byte); table invariants; the Hertz split.

mod reference;

use gfmd::cluster_tables::{
    cluster_rows, cluster_table, contact_distributions, read_runs, Cluster, ClusterInput,
    PressureBins, PressureUnit,
};
use gfmd::clusters::{flood_fill, hoshen_kopelman, RowLabeller};
use gfmd::field::{csv_table, open_label_rows, write_field, write_label_rows, Field, Sidecar};
use gfmd::grid::Grid;
use gfmd::hertz::hertz_split;
use gfmd::stats::{log_histogram, whole_node_log_histogram};
use ndarray::Array2;
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use std::path::{Path, PathBuf};

fn random_map(nx: usize, ny: usize, density: f64, seed: u64) -> Vec<f64> {
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    (0..nx * ny)
        .map(|_| if rng.random::<f64>() < density { rng.random::<f64>() + 1e-3 } else { 0.0 })
        .collect()
}

fn check(values: &[f64], nx: usize, ny: usize, periodic: bool) {
    let (hk, k1) = hoshen_kopelman(values, Grid::lattice(nx, ny).with_periodic(periodic), 0.0);
    let (ff, k2) = flood_fill(values, Grid::lattice(nx, ny).with_periodic(periodic), 0.0);
    assert_eq!(k1, k2, "{nx}x{ny} periodic={periodic}");
    // Both number clusters by their first node in raster order, so the maps are identical.
    assert_eq!(hk, ff, "{nx}x{ny} periodic={periodic}");
}

#[test]
fn labeller_matches_flood_fill_on_random_maps() {
    let shapes = [(1, 1), (1, 17), (17, 1), (2, 2), (7, 5), (32, 32), (31, 64), (64, 3)];
    let mut seed = 0;
    for &(nx, ny) in &shapes {
        // Densities around the site-percolation threshold (0.593) give the longest clusters.
        for &density in &[0.0, 0.05, 0.3, 0.55, 0.6, 0.65, 0.9, 1.0] {
            for periodic in [false, true] {
                seed += 1;
                check(&random_map(nx, ny, density, seed), nx, ny, periodic);
            }
        }
    }
}

#[test]
fn clusters_wrap_around_one_or_both_edges() {
    let (nx, ny) = (6, 5);
    let mut v = vec![0.0; nx * ny];
    // A cluster across the left/right edge of row 2, another across top/bottom of column 3,
    // and one on all four corners.
    for &i in
        &[2 * nx, 2 * nx + nx - 1, 3, (ny - 1) * nx + 3, 0, nx - 1, (ny - 1) * nx, ny * nx - 1]
    {
        v[i] = 1.0;
    }
    let (_, open) = hoshen_kopelman(&v, Grid::lattice(nx, ny).with_periodic(false), 0.0);
    let (_, wrapped) = hoshen_kopelman(&v, Grid::lattice(nx, ny), 0.0);
    assert_eq!(open, 8);
    assert_eq!(wrapped, 3);
    check(&v, nx, ny, true);
    // A full map is one cluster, an empty one none; single nodes are clusters of one.
    assert_eq!(hoshen_kopelman(&[1.0; 12], Grid::lattice(4, 3), 0.0).1, 1);
    assert_eq!(hoshen_kopelman(&[0.0; 12], Grid::lattice(4, 3), 0.0).1, 0);
    let checker: Vec<f64> = (0..16).map(|i| ((i % 4 + i / 4) % 2) as f64).collect();
    assert_eq!(hoshen_kopelman(&checker, Grid::lattice(4, 4), 0.0).1, 8);
}

#[test]
fn threshold_selects_nodes_strictly_above() {
    let v = [0.0, 0.5, 1.0, 0.5, 0.0, 2.0];
    let (l, k) = hoshen_kopelman(&v, Grid::lattice(6, 1).with_periodic(false), 0.5);
    assert_eq!(k, 2);
    assert_eq!(l, vec![0, 0, 1, 0, 0, 2]);
}

#[test]
fn table_sums_are_exact() {
    let (nx, ny) = (40, 30);
    let p = random_map(nx, ny, 0.5, 99);
    let h: Vec<f64> = (0..nx * ny).map(|i| (i as f64).sin()).collect();
    for periodic in [false, true] {
        let (labels, k) = hoshen_kopelman(&p, Grid::lattice(nx, ny).with_periodic(periodic), 0.0);
        let t = cluster_table(&ClusterInput {
            labels: &labels,
            pressure: &p,
            heights: Some(&h),
            grid: Grid { nx, ny, dx: 0.5, dy: 2.0, periodic },
        });
        assert_eq!(t.len(), k);
        let contact = p.iter().filter(|v| **v > 0.0).count();
        assert_eq!(t.iter().map(|c| c.nodes).sum::<usize>(), contact);
        // Σ area = contact nodes · dx dy, Σ load = total load (to round-off of the summation order).
        let total: f64 = p.iter().sum::<f64>() * 1.0;
        let loads: f64 = t.iter().map(|c| c.load).sum();
        assert!((loads - total).abs() < 1e-12 * total);
        assert!((t.iter().map(|c| c.area).sum::<f64>() - contact as f64).abs() < 1e-9);
    }
}

/// The per-cluster table as `cluster-stats -o` writes it: its columns, in order, and the mean
/// height of a cluster without heights written as an empty field.
#[test]
fn cluster_table_csv_has_the_documented_columns() {
    let (nx, ny) = (6, 2);
    let p = [0.0, 2.0, 2.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 0.0, 0.0, 1.0];
    let (labels, k) = hoshen_kopelman(&p, Grid::lattice(nx, ny).with_periodic(false), 0.0);
    assert_eq!(k, 2);
    let input = |heights| ClusterInput {
        labels: &labels,
        pressure: &p,
        heights,
        grid: Grid::lattice(nx, ny).with_periodic(false),
    };
    let h: Vec<f64> = (0..nx * ny).map(|i| i as f64).collect();
    let header =
        "cluster,nodes,area,load,max_pressure,perimeter,centroid_x,centroid_y,mean_height\n";
    assert_eq!(
        csv_table(&cluster_table(&input(Some(&h)))).unwrap(),
        format!("{header}1,2,2.0,4.0,2.0,4,1.5,0.0,1.5\n2,2,2.0,2.0,1.0,2,5.0,0.5,8.0\n")
    );
    assert_eq!(
        csv_table(&cluster_table(&input(None))).unwrap(),
        format!("{header}1,2,2.0,4.0,2.0,4,1.5,0.0,\n2,2,2.0,2.0,1.0,2,5.0,0.5,\n")
    );
    assert_eq!(csv_table::<Cluster>(&[]).unwrap(), header);
}

/// A cluster table read back from its CSV is the table written, an empty mean height read as
/// NaN.
#[test]
fn cluster_table_csv_reads_back_as_the_table() {
    let (nx, ny) = (40, 30);
    let p = random_map(nx, ny, 0.5, 7);
    let h: Vec<f64> = (0..nx * ny).map(|i| (i as f64 * 0.37).cos()).collect();
    let grid = Grid { nx, ny, dx: 0.5, dy: 2.0, periodic: true };
    let (labels, _) = hoshen_kopelman(&p, grid, 0.0);
    for heights in [Some(h.as_slice()), None] {
        let table = cluster_table(&ClusterInput { labels: &labels, pressure: &p, heights, grid });
        let text = csv_table(&table).unwrap();
        let back: Vec<Cluster> = csv::Reader::from_reader(text.as_bytes())
            .deserialize()
            .collect::<Result<_, _>>()
            .unwrap();
        assert_eq!(back.len(), table.len());
        for (b, t) in back.iter().zip(&table) {
            let heightless = |c: &Cluster| Cluster { mean_height: 0.0, ..c.clone() };
            assert_eq!(heightless(b), heightless(t));
            match heights {
                Some(_) => assert_eq!(b.mean_height, t.mean_height),
                None => assert!(b.mean_height.is_nan() && t.mean_height.is_nan()),
            }
        }
    }
}

#[test]
fn centroid_of_a_cluster_across_the_edge_sits_on_the_edge() {
    let (nx, ny) = (10, 4);
    let mut p = vec![0.0; nx * ny];
    p[nx + 9] = 1.0;
    p[nx] = 1.0; // row 1, columns 9 and 0: centre at x = 9.5
    let (labels, k) = hoshen_kopelman(&p, Grid::lattice(nx, ny), 0.0);
    assert_eq!(k, 1);
    let t = cluster_table(&ClusterInput {
        labels: &labels,
        pressure: &p,
        heights: None,
        grid: Grid::lattice(nx, ny),
    });
    assert!((t[0].centroid_x - 9.5).abs() < 1e-9, "{}", t[0].centroid_x);
    assert!((t[0].centroid_y - 1.0).abs() < 1e-9);
    assert_eq!(t[0].perimeter, 6);
}

#[test]
fn hertz_split_recovers_known_laws() {
    let (alpha, beta): (f64, f64) = (0.02, 0.5);
    let a_star: f64 = (beta / alpha).powi(2); // 625
    let mut rng = ChaCha8Rng::seed_from_u64(1);
    let (mut areas, mut loads) = (Vec::new(), Vec::new());
    for _ in 0..400 {
        let area = 10f64.powf(rng.random_range(0.0..5.0));
        let law = if area < a_star { alpha * area.powf(1.5) } else { beta * area };
        // 5 % multiplicative scatter.
        let noise = 1.0 + 0.05 * (rng.random::<f64>() - 0.5) * 2.0;
        areas.push(area);
        loads.push(law * noise);
    }
    let a_real: f64 = areas.iter().sum();
    let fit = hertz_split(&areas, &loads, a_real, 5).unwrap();
    assert!((fit.alpha / alpha - 1.0).abs() < 0.02, "alpha {}", fit.alpha);
    assert!((fit.beta / beta - 1.0).abs() < 0.02, "beta {}", fit.beta);
    assert!((fit.a_star / a_star - 1.0).abs() < 0.05, "a_star {}", fit.a_star);
    assert!((fit.small_exponent - 1.5).abs() < 0.02 && (fit.large_exponent - 1.0).abs() < 0.02);
    let want: f64 = areas.iter().filter(|a| **a < fit.a_star).sum::<f64>() / a_real;
    assert!((fit.hertz_fraction - want).abs() < 1e-12);
    // Too few clusters: no fit.
    assert!(hertz_split(&areas[..7], &loads[..7], a_real, 5).is_none());
}

#[test]
fn log_histogram_is_a_density() {
    let values: Vec<f64> = (1..=1000).map(|i| i as f64).collect();
    let bins = log_histogram(&values, 5);
    let integral: f64 = bins.iter().map(|b| b.density * (b.hi - b.lo)).sum();
    assert!((integral - 1.0).abs() < 1e-12);
    assert_eq!(bins.iter().map(|b| b.count).sum::<usize>(), 1000);
}

#[test]
fn whole_node_bins_hold_whole_node_counts() {
    // Areas of 1 … 3000 nodes (node area 0.25): bins are contiguous, one node count each while a
    // log bin would be narrower than a node, never narrower than a node, and a density.
    let mut rng = ChaCha8Rng::seed_from_u64(4);
    let areas: Vec<f64> =
        (0..5000).map(|_| 0.25 * (10f64.powf(rng.random_range(0.0..3.5))).round()).collect();
    let bins = whole_node_log_histogram(&areas, 5, 0.25);
    let integral: f64 = bins.iter().map(|(b, _)| b.density * (b.hi - b.lo)).sum();
    assert!((integral - 1.0).abs() < 1e-12);
    assert_eq!(bins.iter().map(|(b, _)| b.count).sum::<usize>(), areas.len());
    for w in bins.windows(2) {
        assert_eq!(w[0].0.hi, w[1].0.lo);
    }
    for (b, mean) in &bins {
        let width_nodes = (b.hi - b.lo) / 0.25;
        assert!(
            (width_nodes - width_nodes.round()).abs() < 1e-9 && width_nodes >= 1.0 - 1e-9,
            "{b:?}"
        );
        assert!(b.count == 0 || (*mean >= b.lo && *mean < b.hi));
    }
    // The first bins are single node counts: 1, 2, 3, … nodes.
    assert_eq!(((bins[0].0.hi - bins[0].0.lo) / 0.25).round(), 1.0);
    assert!(
        bins.iter().take(5).all(|(b, _)| b.count > 0),
        "no empty bins among the smallest areas"
    );
}

#[test]
fn labels_do_not_depend_on_the_number_of_stripes() {
    // The labeller splits the rows over the thread pool; every split must give the flood fill.
    for threads in [1, 3, 7, 16] {
        let pool = rayon::ThreadPoolBuilder::new().num_threads(threads).build().unwrap();
        pool.install(|| {
            for (k, &(nx, ny)) in [(40, 37), (13, 5), (64, 64), (5, 40)].iter().enumerate() {
                for &density in &[0.3, 0.6, 0.95] {
                    for periodic in [false, true] {
                        check(&random_map(nx, ny, density, 1000 + k as u64), nx, ny, periodic);
                    }
                }
            }
        });
    }
}

/// The three estimators on clusters that follow the two laws exactly up to 5 % scatter: all
/// find A*; the bootstrap interval holds the true share and is reproducible; `resolved` says
/// whether the small branch spans a decade with exponent 1.5.
#[test]
fn hertz_estimators_find_the_crossover() {
    use gfmd::hertz::{bootstrap_interval, hertz_split_by, resolved, Estimator};
    let (alpha, beta): (f64, f64) = (0.02, 0.5);
    let a_star: f64 = (beta / alpha).powi(2); // 625
    let mut rng = ChaCha8Rng::seed_from_u64(2);
    // Many small clusters, few large ones, as in a contact: log-uniform areas weighted to small.
    let (mut areas, mut loads) = (Vec::new(), Vec::new());
    for _ in 0..600 {
        let area = 10f64.powf(5.0 * rng.random::<f64>().powi(2));
        let law = if area < a_star { alpha * area.powf(1.5) } else { beta * area };
        areas.push(area);
        loads.push(law * (1.0 + 0.05 * (rng.random::<f64>() - 0.5) * 2.0));
    }
    let a_real: f64 = areas.iter().sum();
    let truth: f64 = areas.iter().filter(|a| **a < a_star).sum::<f64>() / a_real;
    for e in Estimator::FITTED {
        let fit = hertz_split_by(&areas, &loads, a_real, 5, e).unwrap();
        // The split lies between neighbouring clusters on either side of A*: within the gap
        // between two clusters near 625, a few per cent here.
        assert!((fit.a_star / a_star - 1.0).abs() < 0.1, "{}: A* = {}", e.name(), fit.a_star);
        let ((s_lo, s_hi), (f_lo, f_hi)) =
            bootstrap_interval(&areas, &loads, a_real, 5, e, 200, 9).unwrap();
        assert!(
            s_lo <= fit.a_star && fit.a_star <= s_hi,
            "{}: A* {} outside [{s_lo}, {s_hi}]",
            e.name(),
            fit.a_star
        );
        assert!(
            f_lo <= truth && truth <= f_hi,
            "{}: share {truth} outside [{f_lo}, {f_hi}]",
            e.name()
        );
        assert_eq!(
            bootstrap_interval(&areas, &loads, a_real, 5, e, 200, 9),
            bootstrap_interval(&areas, &loads, a_real, 5, e, 200, 9)
        );
        assert!(resolved(&fit, &areas, &loads), "{}", e.name());
    }
    // The split estimator reads the share below the split itself.
    let split = hertz_split_by(&areas, &loads, a_real, 5, Estimator::Split).unwrap();
    assert_eq!(split.a_star, split.a_split);
    // A small branch of less than a decade (areas 100 … 625 only) is not resolved.
    let keep: Vec<usize> = (0..areas.len()).filter(|&i| areas[i] >= 100.0).collect();
    let (a2, l2): (Vec<f64>, Vec<f64>) = keep.iter().map(|&i| (areas[i], loads[i])).unzip();
    let fit = hertz_split_by(&a2, &l2, a2.iter().sum(), 5, Estimator::Cluster).unwrap();
    assert!(!resolved(&fit, &a2, &l2), "A* {}", fit.a_star);
}

/// Label with the two streaming passes over the rows of `values`.
fn stream_labels(values: &[f64], grid: Grid, threshold: f64) -> (Vec<u32>, usize) {
    let mut labeller = RowLabeller::new(grid.nx, threshold, grid.periodic);
    for row in values.chunks(grid.nx) {
        labeller.push_row(row).unwrap();
    }
    let numbering = labeller.finish();
    let mut labels = vec![0u32; values.len()];
    let mut relabel = numbering.relabel();
    for (row, out) in values.chunks(grid.nx).zip(labels.chunks_mut(grid.nx)) {
        relabel.row(row, out);
    }
    (labels, numbering.count())
}

/// A smooth periodic field of a few waves: thresholded, clusters that cross both edges.
fn waves(nx: usize, ny: usize, seed: u64) -> Vec<f64> {
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let w: Vec<(f64, f64, f64)> = (0..4)
        .map(|_| {
            (
                rng.random_range(0..3) as f64,
                rng.random_range(0..3) as f64,
                rng.random::<f64>() * 6.3,
            )
        })
        .collect();
    let tau = 2.0 * std::f64::consts::PI;
    (0..nx * ny)
        .map(|i| {
            let (x, y) = ((i % nx) as f64 / nx as f64, (i / nx) as f64 / ny as f64);
            w.iter().map(|(a, b, ph)| (tau * (a * x + b * y) + ph).cos()).sum::<f64>()
                + 0.3 * rng.random::<f64>()
        })
        .collect()
}

/// Odd and even sizes, single rows and columns.
const SHAPES: [(usize, usize); 12] = [
    (1, 1),
    (1, 17),
    (17, 1),
    (1, 64),
    (64, 1),
    (2, 2),
    (7, 5),
    (31, 33),
    (64, 3),
    (3, 64),
    (40, 37),
    (64, 64),
];

/// Fields of every kind on one shape: none in contact, all in contact, random nodes around the
/// percolation threshold, and smooth clusters that wrap around (value, threshold).
fn fields(nx: usize, ny: usize, seed: u64) -> Vec<(Vec<f64>, f64)> {
    let mut out = vec![(vec![0.0; nx * ny], 0.0), (vec![1.0; nx * ny], 0.0)];
    for (k, density) in [0.05, 0.55, 0.6, 0.9].iter().enumerate() {
        out.push((random_map(nx, ny, *density, seed * 10 + k as u64), 0.0));
    }
    for (k, t) in [-1.0, 0.0, 1.5].iter().enumerate() {
        out.push((waves(nx, ny, seed * 10 + 5 + k as u64), *t));
    }
    out
}

#[test]
fn streaming_labels_are_the_in_memory_labels() {
    let mut wrapped = 0;
    for (s, &(nx, ny)) in SHAPES.iter().enumerate() {
        for (v, t) in fields(nx, ny, s as u64) {
            for periodic in [false, true] {
                let grid = Grid::lattice(nx, ny).with_periodic(periodic);
                let (want, k) = hoshen_kopelman(&v, grid, t);
                let (got, k2) = stream_labels(&v, grid, t);
                assert_eq!((k2, &got), (k, &want), "{nx}x{ny} periodic={periodic} t={t}");
                if periodic && k < hoshen_kopelman(&v, grid.with_periodic(false), t).1 {
                    wrapped += 1;
                }
            }
        }
    }
    assert!(wrapped > 20, "only {wrapped} fields with clusters across an edge");
}

fn folder(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("gfmd-clusters-{}-{name}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).unwrap();
    d
}

#[test]
fn labels_written_row_by_row_are_the_array_written_whole() {
    let d = folder("label-rows");
    for (nx, ny) in [(1, 1), (1, 1000), (1000, 1), (7, 5), (3, 123_457), (100_001, 2)] {
        let labels: Vec<u32> =
            (0..nx * ny).map(|i| (i as u32).wrapping_mul(2_654_435_761)).collect();
        let path = d.join("l.npy");
        let mut rows = labels.chunks(nx);
        write_label_rows(&path, &Sidecar::default(), (ny, nx), |out| {
            out.copy_from_slice(rows.next().unwrap());
            Ok(())
        })
        .unwrap();
        let mut whole = Vec::new();
        ndarray_npy::WriteNpyExt::write_npy(
            &Array2::from_shape_vec((ny, nx), labels).unwrap(),
            &mut whole,
        )
        .unwrap();
        assert!(std::fs::read(&path).unwrap() == whole, "{ny}x{nx}");
    }
}

/// One run written as files: pressure and heights (float64, with the sidecar's spacing and
/// boundary) and its labels (hk-label's); and the same run in memory for the references.
struct RunFiles {
    labels: PathBuf,
    pressure: PathBuf,
    heights: PathBuf,
    reference: reference::ClusterRun,
    table: Vec<Cluster>,
}

fn run_files(d: &Path, name: &str, p: &[f64], h: &[f64], grid: Grid) -> RunFiles {
    let (nx, ny) = (grid.nx, grid.ny);
    let meta = Sidecar { dx: grid.dx, dy: grid.dy, periodic: grid.periodic, ..Sidecar::default() };
    let field =
        |v: &[f64]| Field::new(Array2::from_shape_vec((ny, nx), v.to_vec()).unwrap(), meta.clone());
    let (pressure, heights, labels) = (
        d.join(format!("{name}-p.npy")),
        d.join(format!("{name}-h.npy")),
        d.join(format!("{name}-l.npy")),
    );
    write_field(&pressure, &field(p)).unwrap();
    write_field(&heights, &field(h)).unwrap();
    let (lab, _) = hoshen_kopelman(p, grid, 0.0);
    let mut rows = lab.chunks(nx);
    write_label_rows(&labels, &meta, (ny, nx), |out| {
        out.copy_from_slice(rows.next().unwrap());
        Ok(())
    })
    .unwrap();
    let contact: Vec<usize> = (0..nx * ny).filter(|i| lab[*i] != 0).collect();
    let reference = reference::ClusterRun {
        contact_pressures: contact.iter().map(|i| p[*i]).collect(),
        contact_heights: contact.iter().map(|i| h[*i]).collect(),
        nodes: nx * ny,
    };
    let table = reference::cluster_table(&ClusterInput {
        labels: &lab,
        pressure: p,
        heights: Some(h),
        grid,
    });
    RunFiles { labels, pressure, heights, reference, table }
}

/// Every request of P(p): both units, with and without an upper end.
fn pressure_requests(bins: usize) -> Vec<PressureBins> {
    let mut out = Vec::new();
    for unit in [PressureUnit::Field, PressureUnit::MeanContact] {
        for pressure_max in [None, Some(0.7), Some(1.5)] {
            out.push(PressureBins { bins, pressure_max, unit });
        }
    }
    out
}

/// The streamed tables of `runs` (pooled) against the references in memory, CSV byte for byte.
fn check_streamed(runs: &[RunFiles], what: &str) {
    let pairs: Vec<(&Path, &Path)> =
        runs.iter().map(|r| (r.labels.as_path(), r.pressure.as_path())).collect();
    let heights: Vec<&Path> = runs.iter().map(|r| r.heights.as_path()).collect();
    let mut streamed = read_runs(&pairs, &heights, None, true).unwrap();
    for (s, r) in streamed.iter().zip(runs) {
        assert!(open_label_rows(&r.labels).unwrap().0.is_streamed());
        assert_eq!(
            csv_table(&cluster_rows(s)).unwrap(),
            csv_table(&r.table).unwrap(),
            "{what}: cluster table"
        );
        assert_eq!(s.contact_nodes, r.reference.contact_pressures.len());
    }
    let refs: Vec<reference::ClusterRun> = runs
        .iter()
        .map(|r| reference::ClusterRun {
            contact_pressures: r.reference.contact_pressures.clone(),
            contact_heights: r.reference.contact_heights.clone(),
            nodes: r.reference.nodes,
        })
        .collect();
    for request in pressure_requests(7) {
        let made = contact_distributions(&mut streamed, Some(9), Some(request)).unwrap();
        let (h, p) = (made.heights, made.pressures);
        let want_p = reference::pressure_distribution(&refs, 7, request.pressure_max, request.unit);
        assert_eq!(
            csv_table(&p.unwrap()).unwrap(),
            csv_table(&want_p).unwrap(),
            "{what}: P(p) {request:?}"
        );
        let want_h = reference::height_distribution(&refs, 9);
        assert_eq!(csv_table(&h.unwrap()).unwrap(), csv_table(&want_h).unwrap(), "{what}: P(h)");
        // Each alone too (the sweeps differ).
        let p = contact_distributions(&mut streamed, None, Some(request)).unwrap().pressures;
        assert_eq!(
            csv_table(&p.unwrap()).unwrap(),
            csv_table(&want_p).unwrap(),
            "{what}: P(p) alone"
        );
    }
    let h = contact_distributions(&mut streamed, Some(9), None).unwrap().heights;
    let want_h = reference::height_distribution(&refs, 9);
    assert_eq!(csv_table(&h.unwrap()).unwrap(), csv_table(&want_h).unwrap(), "{what}: P(h) alone");
}

#[test]
fn streamed_tables_are_the_in_memory_tables() {
    let d = folder("streamed-tables");
    let mut pooled = Vec::new();
    for (s, &(nx, ny)) in SHAPES.iter().enumerate() {
        for (k, (v, t)) in fields(nx, ny, 100 + s as u64).into_iter().enumerate() {
            // Pressures above the threshold, heights with an undefined value now and then.
            let p: Vec<f64> = v.iter().map(|v| if *v > t { v - t + 0.01 } else { 0.0 }).collect();
            let mut rng = ChaCha8Rng::seed_from_u64((s * 100 + k) as u64);
            let mut h: Vec<f64> = (0..nx * ny).map(|_| rng.random::<f64>() - 0.5).collect();
            if k % 3 == 0 {
                h[nx * ny / 2] = f64::NAN;
            }
            for periodic in [false, true] {
                let grid = Grid { nx, ny, dx: 0.5, dy: 2.0, periodic };
                let name = format!("{s}-{k}-{periodic}");
                let run = run_files(&d, &name, &p, &h, grid);
                check_streamed(std::slice::from_ref(&run), &format!("{nx}x{ny} {name}"));
                if (s + k) % 5 == 0 {
                    pooled.push(run);
                }
            }
        }
    }
    assert!(pooled.len() > 4);
    check_streamed(&pooled, "pooled runs");
}

#[test]
fn tables_of_labels_from_elsewhere() {
    // Labels that are not hk-label's 1..K: larger than the nodes (the old code ranked them),
    // sparse, in any order, one label on nodes far apart; and labels that go to the sorted map
    // first and move into the direct table once enough clusters are seen.
    let (nx, ny) = (40, 31);
    let p = random_map(nx, ny, 0.3, 5);
    let h: Vec<f64> = (0..nx * ny).map(|i| (i as f64).cos()).collect();
    let (hk, _) = hoshen_kopelman(&p, Grid::lattice(nx, ny), 0.0);
    let remaps: Vec<Box<dyn Fn(u32, usize) -> u32>> = vec![
        Box::new(|l, _| l),
        Box::new(|l, _| if l == 0 { 0 } else { 4_000_000_000 - l * 1000 }),
        Box::new(|l, _| if l == 0 { 0 } else { (l * 7919) % 97 + 1 }),
        Box::new(|l, i| {
            if l == 0 {
                0
            } else if i % 2 == 0 {
                66_000 + l % 200
            } else {
                l
            }
        }),
        Box::new(|l, i| match (l, i) {
            (0, _) => 0,
            (_, i) if i < 40 => 66_000,
            (_, i) if i < 900 => 1 + (i as u32 % 300),
            (_, i) if i < 1000 => 65_800,
            (_, i) if i < 1100 => 66_100,
            _ => 66_000,
        }),
    ];
    for (k, remap) in remaps.iter().enumerate() {
        let labels: Vec<u32> = hk.iter().enumerate().map(|(i, l)| remap(*l, i)).collect();
        for periodic in [false, true] {
            let grid = Grid { nx, ny, dx: 1.5, dy: 0.25, periodic };
            let input = ClusterInput { labels: &labels, pressure: &p, heights: Some(&h), grid };
            assert_eq!(
                csv_table(&cluster_table(&input)).unwrap(),
                csv_table(&reference::cluster_table(&input)).unwrap(),
                "remap {k} periodic={periodic}"
            );
        }
    }
}
