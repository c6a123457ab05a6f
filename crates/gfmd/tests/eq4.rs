//! The `eq4` estimator of the Hertzian share: the threshold of the paper's Eq. 4,
//! A_c*/A_real (q_s/q_l)² ∼ c, on cluster tables whose share is known by arithmetic.

use gfmd::hertz::{
    bootstrap_interval, eq4_threshold, hertz_split_by, table_rows, Estimator, TableOptions, EQ4_C,
};

/// Eight clusters, L = 2 A^{3/2} below A = 30 and L = 3 A from 30 on.
fn table() -> (Vec<f64>, Vec<f64>) {
    let areas = vec![1.0, 2.0, 3.0, 10.0, 20.0, 25.0, 50.0, 100.0];
    let loads =
        areas.iter().map(|a: &f64| if *a < 30.0 { 2.0 * a.powf(1.5) } else { 3.0 * a }).collect();
    (areas, loads)
}

fn eq4(c: f64, roughness_ratio: f64) -> Estimator {
    Estimator::Eq4 { c, roughness_ratio }
}

/// A_real = 400, q_s/q_l = 4, c = 2: A* = 2 · 400 / 16 = 50. Below it (strictly: the cluster of
/// 50 is not) lie 1 + 2 + 3 + 10 + 20 + 25 = 61, so the share is 61/400 = 0.1525. With c = 1,
/// A* = 25 and the share is 36/400 = 0.09. The laws fitted on either side of A* are exact here
/// only where the table's own laws hold on that side.
#[test]
fn eq4_share_is_the_area_below_the_threshold() {
    let (areas, loads) = table();
    assert_eq!(eq4_threshold(400.0, 4.0, 2.0), 50.0);
    assert_eq!(EQ4_C, 2.0);
    let fit = hertz_split_by(&areas, &loads, 400.0, 5, eq4(2.0, 4.0)).unwrap();
    assert_eq!(fit.a_star, 50.0);
    assert_eq!(fit.a_split, 50.0);
    assert!((fit.hertz_fraction - 0.1525).abs() < 1e-15, "{}", fit.hertz_fraction);
    assert_eq!((fit.n_small, fit.n_large), (6, 2));
    // Below A* every cluster is on L = 2 A^{3/2}, above it on L = 3 A.
    assert!((fit.alpha - 2.0).abs() < 1e-12, "alpha {}", fit.alpha);
    assert!((fit.beta - 3.0).abs() < 1e-12, "beta {}", fit.beta);
    assert!((fit.small_exponent - 1.5).abs() < 1e-12);
    assert!((fit.large_exponent - 1.0).abs() < 1e-12);
    assert!(fit.rms_log_error < 1e-12);

    let fit = hertz_split_by(&areas, &loads, 400.0, 5, eq4(1.0, 4.0)).unwrap();
    assert_eq!(fit.a_star, 25.0);
    assert!((fit.hertz_fraction - 0.09).abs() < 1e-15, "{}", fit.hertz_fraction);
    // The cluster of 25 (on the 3/2 law) now sits above A*: the linear law no longer fits
    // exactly there, and ln β is the mean of ln L − ln A over 25, 50 and 100.
    let ln_beta = ((2.0 * 25f64.sqrt()).ln() + 3f64.ln() + 3f64.ln()) / 3.0;
    assert!((fit.beta.ln() - ln_beta).abs() < 1e-12);
    assert!(fit.rms_log_error > 0.1);

    // A threshold below every cluster: no share, no small law, every cluster on the large side.
    let fit = hertz_split_by(&areas, &loads, 400.0, 5, eq4(2.0, 40.0)).unwrap();
    assert_eq!(fit.hertz_fraction, 0.0);
    assert!(fit.hertz_fraction.is_sign_positive());
    assert_eq!((fit.n_small, fit.n_large), (0, 8));
    assert!(fit.alpha.is_nan());
}

/// A cluster without load counts in the share (its area is contact) but not in the fits.
#[test]
fn eq4_counts_unloaded_clusters_in_the_share_only() {
    let (mut areas, mut loads) = table();
    areas.push(4.0);
    loads.push(0.0);
    let fit = hertz_split_by(&areas, &loads, 400.0, 5, eq4(2.0, 4.0)).unwrap();
    assert!((fit.hertz_fraction - 65.0 / 400.0).abs() < 1e-15);
    assert_eq!(fit.n_small, 6);
    assert!((fit.alpha - 2.0).abs() < 1e-12);
}

/// The table's rows: eq4 after the three fits when q_s/q_l is given (its c is the one set), and
/// none without it; its bootstrap interval holds the share and is seeded.
#[test]
fn eq4_row_follows_the_fitted_ones() {
    let (areas, loads) = table();
    let mut o = TableOptions {
        roughness_ratio: Some(4.0),
        lambda_s: None,
        min_clusters: 2,
        bootstrap: 200,
        seed: 3,
        eq4_c: None,
    };
    o.validate().unwrap();
    let rows = table_rows(&areas, &loads, 400.0, &o);
    let names: Vec<&str> = rows.iter().map(|r| r.estimator).collect();
    assert_eq!(names, ["cluster", "binned", "split", "eq4"]);
    let row = &rows[3];
    assert_eq!((row.a_star, row.c), (50.0, Some(2.0)));
    assert!((row.hertz_fraction - 0.1525).abs() < 1e-15);
    let (lo, hi) = (row.ci_low.unwrap(), row.ci_high.unwrap());
    assert!(lo <= row.hertz_fraction && row.hertz_fraction <= hi, "[{lo}, {hi}]");
    assert_eq!(
        bootstrap_interval(&areas, &loads, 400.0, 2, eq4(2.0, 4.0), 200, 3),
        bootstrap_interval(&areas, &loads, 400.0, 2, eq4(2.0, 4.0), 200, 3)
    );
    o.eq4_c = Some(1.0);
    let rows = table_rows(&areas, &loads, 400.0, &o);
    assert_eq!((rows[3].a_star, rows[3].c), (25.0, Some(1.0)));
    o.roughness_ratio = None;
    o.eq4_c = None;
    assert!(table_rows(&areas, &loads, 400.0, &o).iter().all(|r| r.estimator != "eq4"));
}

/// c must be positive and finite, and needs q_s/q_l.
#[test]
fn eq4_options_are_checked() {
    let o = |c: Option<f64>, r: Option<f64>| TableOptions {
        roughness_ratio: r,
        lambda_s: None,
        min_clusters: 5,
        bootstrap: 0,
        seed: 1,
        eq4_c: c,
    };
    for c in [0.0, -2.0, f64::NAN, f64::INFINITY] {
        let e = o(Some(c), Some(4.0)).validate().unwrap_err().to_string();
        assert!(e.contains("--eq4-c"), "{e}");
    }
    let e = o(Some(2.0), None).validate().unwrap_err().to_string();
    assert!(e.contains("q_s/q_l"), "{e}");
    o(Some(0.5), Some(4.0)).validate().unwrap();
}
