//! Intervals over seeds and the spread of pooled histograms, against known quantiles,
//! a Monte Carlo coverage count and hand-worked cases.

use gfmd::cluster_tables::{load_area_groups, Cluster};
use gfmd::stats::{density_standard_errors, linear_histogram, mean_interval_95, student_t_975};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

#[test]
fn student_t_quantiles() {
    // Reference quantiles t(0.975, ν) to 4 decimals (any statistics table; scipy.stats.t.ppf).
    for (dof, t) in [
        (1, 12.7062),
        (2, 4.3027),
        (9, 2.2622),
        (30, 2.0423),
        (31, 2.0395),
        (40, 2.0211),
        (60, 2.0003),
        (120, 1.9799),
        (1000, 1.9623),
    ] {
        let got = student_t_975(dof).unwrap();
        assert!((got - t).abs() < 6e-4, "t(0.975, {dof}) = {got}, expected {t}");
    }
    assert!(student_t_975(0).is_none());
    assert!(mean_interval_95(&[1.0]).is_none());
}

/// The interval of four normal values holds the true mean 95 % of the time: 4000 draws, so the
/// observed coverage has a standard deviation of 0.34 %; the bound is 3 of them.
#[test]
fn intervals_over_four_seeds_cover_the_mean() {
    let mut rng = ChaCha8Rng::seed_from_u64(7);
    let mut normal = || {
        let (u, v): (f64, f64) = (rng.random(), rng.random());
        (-2.0 * (1.0 - u).ln()).sqrt() * (2.0 * std::f64::consts::PI * v).cos()
    };
    let trials = 4000;
    let covered = (0..trials)
        .filter(|_| {
            let sample: Vec<f64> = (0..4).map(|_| 3.0 + 0.5 * normal()).collect();
            let (lo, hi) = mean_interval_95(&sample).unwrap();
            lo <= 3.0 && 3.0 <= hi
        })
        .count();
    let coverage = covered as f64 / trials as f64;
    assert!((coverage - 0.95).abs() < 0.0103, "coverage {coverage}");
}

#[test]
fn density_spread_over_runs() {
    // Two bins of width 1; run A has both values in the first, run B its one value in the
    // second: densities (1, 0) and (0, 1), so each bin's standard error is (1/√2)/√2 = 1/2.
    let runs = vec![vec![0.5, 0.5], vec![1.5]];
    let bins = linear_histogram(&runs.concat(), 2, 0.0, 2.0);
    let se = density_standard_errors(&bins, &runs);
    assert_eq!(se.len(), 2);
    for s in &se {
        assert!((s.unwrap() - 0.5).abs() < 1e-12);
    }
    // The top edge belongs to the last bin, as in the histogram.
    let runs = vec![vec![2.0], vec![2.0]];
    let se = density_standard_errors(&bins, &runs);
    assert_eq!(se, vec![Some(0.0), Some(0.0)]);
    // Identical runs have no spread; a single run has none to give.
    let runs = vec![vec![0.2, 1.7, 1.2], vec![0.2, 1.7, 1.2]];
    assert!(density_standard_errors(&bins, &runs).iter().all(|s| *s == Some(0.0)));
    assert!(density_standard_errors(&bins, &runs[..1]).iter().all(|s| s.is_none()));
}

fn cluster(area: f64, load: f64) -> Cluster {
    Cluster {
        label: 1,
        nodes: area as usize,
        area,
        load,
        max_pressure: load,
        perimeter: 4,
        centroid_x: 0.0,
        centroid_y: 0.0,
        mean_height: f64::NAN,
    }
}

/// Pooling normalises each run by its own A_real and L: a run whose areas and loads are all
/// twice another's gives the same normalised points, so the pooled groups (of the two copies)
/// equal the single run's and their normalised loads have no scatter.
#[test]
fn pooled_load_area_normalises_each_run() {
    let one: Vec<Cluster> = (1..=6).map(|k| cluster(k as f64, (k as f64).powf(1.5))).collect();
    let two: Vec<Cluster> = one.iter().map(|c| cluster(2.0 * c.area, 2.0 * c.load)).collect();
    let ratio2 = 16.0;
    let single = load_area_groups(&[(&one, ratio2)], 1);
    let pooled = load_area_groups(&[(&one, ratio2), (&two, ratio2)], 2);
    assert_eq!(single.len(), 6);
    assert_eq!(pooled.len(), 6);
    let (a_real, total) = (21.0, one.iter().map(|c| c.load).sum::<f64>());
    for (k, (s, p)) in single.iter().zip(&pooled).enumerate() {
        assert!((s.area_norm - (k + 1) as f64 / a_real * ratio2).abs() < 1e-12);
        assert!((s.load_norm - ((k + 1) as f64).powf(1.5) / total * ratio2).abs() < 1e-12);
        assert!(
            (p.area_norm - s.area_norm).abs() < 1e-12 && (p.load_norm - s.load_norm).abs() < 1e-12
        );
        assert!(p.load_norm_se.unwrap() < 1e-12 && p.clusters == 2);
        // The raw columns are the mean of the two copies.
        assert!((p.area - 1.5 * s.area).abs() < 1e-12);
    }
}
