//! Cluster labelling against a brute-force flood fill; table invariants; the Hertz split.

use gfmd::clusters::{cluster_table, flood_fill, hoshen_kopelman, ClusterInput};
use gfmd::grid::Grid;
use gfmd::hertz::hertz_split;
use gfmd::stats::{log_histogram, whole_node_log_histogram};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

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
fn hertz_estimators_and_their_intervals() {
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
    for e in Estimator::ALL {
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
