//! The Hertzian and linear regimes of L_c(A_c), their crossover A* and the Hertzian share of the
//! real contact area (paper Eqs. 3–5, Fig. 7), by three estimators with bootstrap intervals.
//!
//! The estimate depends on how A* is read off the data, so all three are offered side by side:
//! - `cluster`: one point per cluster, the two laws L = α A^{3/2} and L = β A fitted in log
//!   space on either side of the best split, A* = (β/α)² where they meet; share below A*.
//! - `binned`: the same fit on one point per logarithmic area bin (mean log A, mean log L), what
//!   reading the paper's log–log plot amounts to: the many small clusters no longer outvote the
//!   few large ones.
//! - `split`: the share below the fitted split itself (the area that separates the two ranges of
//!   the cluster fit) instead of below the laws' intersection.

use crate::stats::linear_fit;
use rand::{Rng, SeedableRng};

/// The two scaling regimes of L_c(A_c) and where they cross.
#[derive(Clone, Debug, PartialEq)]
pub struct HertzSplit {
    /// L = α A^{3/2} on the small clusters.
    pub alpha: f64,
    /// L = β A on the large clusters.
    pub beta: f64,
    /// Where the two laws meet: A* = (β/α)².
    pub a_star: f64,
    /// The area that separates the two fitted ranges (chosen to minimise the squared log error).
    pub a_split: f64,
    /// Clusters below the split (A_c < `a_split`), where the 3/2 law is fitted.
    pub n_small: usize,
    /// Clusters at or above the split (positive finite area and load only).
    pub n_large: usize,
    /// Free exponent of L_c ∝ A_c^x on the clusters below the split (3/2 for Hertz; NaN with
    /// fewer than two clusters there).
    pub small_exponent: f64,
    /// Free exponent of L_c ∝ A_c^x on the clusters above the split (1 for the linear law;
    /// NaN with fewer than two clusters there).
    pub large_exponent: f64,
    /// The real contact area A_real the share is taken of, as given (or rescaled by a bootstrap).
    pub a_real: f64,
    /// Σ_{A_c < A*} A_c / A_real.
    pub hertz_fraction: f64,
    /// Root mean squared log-residual of the two-law model.
    pub rms_log_error: f64,
}

/// How A* and the share are read off the clusters.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Estimator {
    /// The two laws fitted on one point per cluster; A* = (β/α)².
    Cluster,
    /// The two laws fitted on one point per logarithmic area bin ([`BINS_PER_DECADE`]).
    Binned,
    /// A* is the split of the cluster fit itself, not the laws' intersection.
    Split,
}

impl Estimator {
    /// Every estimator, in the order `hertz-fraction` writes its rows.
    pub const ALL: [Estimator; 3] = [Estimator::Cluster, Estimator::Binned, Estimator::Split];
    /// The name in the `estimator` column of `hertz-fraction` (`cluster`, `binned`, `split`).
    pub fn name(self) -> &'static str {
        match self {
            Estimator::Cluster => "cluster",
            Estimator::Binned => "binned",
            Estimator::Split => "split",
        }
    }
}

/// Logarithmic area bins of the `binned` estimator, per decade.
pub const BINS_PER_DECADE: f64 = 5.0;

struct TwoLaws {
    ln_alpha: f64,
    ln_beta: f64,
    /// Index of the first point of the large side.
    k: usize,
    sse: f64,
}

/// The best split of points (ln A, ln L), sorted by ln A, into a 3/2 law below and a linear
/// law above, each side keeping at least `m` points.
fn fit_two_laws(pts: &[(f64, f64)], m: usize) -> Option<TwoLaws> {
    let n = pts.len();
    if n < 2 * m {
        return None;
    }
    // Prefix sums of r3 = y − 1.5 x and r1 = y − x and their squares.
    let mut s3 = vec![(0.0, 0.0); n + 1];
    let mut s1 = vec![(0.0, 0.0); n + 1];
    for (i, (x, y)) in pts.iter().enumerate() {
        let (r3, r1) = (y - 1.5 * x, y - x);
        s3[i + 1] = (s3[i].0 + r3, s3[i].1 + r3 * r3);
        s1[i + 1] = (s1[i].0 + r1, s1[i].1 + r1 * r1);
    }
    let sse = |s: &[(f64, f64)], a: usize, b: usize| {
        let k = (b - a) as f64;
        let (sum, sq) = (s[b].0 - s[a].0, s[b].1 - s[a].1);
        sq - sum * sum / k
    };
    let mut best: Option<(f64, usize)> = None;
    for k in m..=n - m {
        // Only split between distinct areas.
        if pts[k - 1].0 == pts[k].0 {
            continue;
        }
        let e = sse(&s3, 0, k) + sse(&s1, k, n);
        if best.is_none_or(|(b, _)| e < b) {
            best = Some((e, k));
        }
    }
    let (sse, k) = best?;
    Some(TwoLaws {
        ln_alpha: (s3[k].0 - s3[0].0) / k as f64,
        ln_beta: (s1[n].0 - s1[k].0) / (n - k) as f64,
        k,
        sse,
    })
}

fn free_exponent(range: &[(f64, f64)]) -> f64 {
    let x: Vec<f64> = range.iter().map(|p| p.0).collect();
    let y: Vec<f64> = range.iter().map(|p| p.1).collect();
    linear_fit(&x, &y).0
}

/// Clusters with positive finite area and load as (ln A, ln L), sorted by area.
fn log_points(areas: &[f64], loads: &[f64]) -> Vec<(f64, f64)> {
    let mut pts: Vec<(f64, f64)> = areas
        .iter()
        .zip(loads)
        .filter(|(a, l)| **a > 0.0 && **l > 0.0 && a.is_finite() && l.is_finite())
        .map(|(a, l)| (a.ln(), l.ln()))
        .collect();
    pts.sort_by(|a, b| a.0.total_cmp(&b.0));
    pts
}

/// One point per logarithmic area bin: the means of ln A and ln L of its clusters.
fn binned_points(pts: &[(f64, f64)]) -> Vec<(f64, f64)> {
    let width = std::f64::consts::LN_10 / BINS_PER_DECADE;
    let mut out: Vec<(f64, f64, f64)> = Vec::new();
    let mut current: Option<i64> = None;
    for &(x, y) in pts {
        let b = (x / width).floor() as i64;
        if current != Some(b) {
            out.push((0.0, 0.0, 0.0));
            current = Some(b);
        }
        let last = out.last_mut().expect("pushed above");
        *last = (last.0 + x, last.1 + y, last.2 + 1.0);
    }
    out.into_iter().map(|(x, y, n)| (x / n, y / n)).collect()
}

/// Fit the small-cluster law L = α A^{3/2} and the large-cluster law L = β A, by `estimator`.
/// `min_per_side`: the fewest clusters (cluster, split) or bins (binned, at least 2) on each side.
pub fn hertz_split_by(
    areas: &[f64],
    loads: &[f64],
    a_real: f64,
    min_per_side: usize,
    estimator: Estimator,
) -> Option<HertzSplit> {
    let pts = log_points(areas, loads);
    let m = min_per_side.max(2);
    let (fit, fitted_points) = match estimator {
        Estimator::Binned => {
            let bins = binned_points(&pts);
            (fit_two_laws(&bins, 2)?, bins)
        }
        _ => (fit_two_laws(&pts, m)?, pts.clone()),
    };
    let (alpha, beta) = (fit.ln_alpha.exp(), fit.ln_beta.exp());
    let k = fit.k;
    let a_split = (0.5 * (fitted_points[k - 1].0 + fitted_points[k].0)).exp();
    let a_star = match estimator {
        Estimator::Split => a_split,
        _ => (beta / alpha).powi(2),
    };
    // Both sides in clusters, whichever points were fitted.
    let n_small = pts.iter().filter(|p| p.0.exp() < a_split).count();
    let (small, large) = pts.split_at(n_small);
    // (+ 0.0: an empty float sum is −0.0.)
    let hertz_area: f64 = areas.iter().filter(|a| **a < a_star).sum::<f64>() + 0.0;
    Some(HertzSplit {
        alpha,
        beta,
        a_star,
        a_split,
        n_small,
        n_large: large.len(),
        small_exponent: if small.len() >= 2 { free_exponent(small) } else { f64::NAN },
        large_exponent: if large.len() >= 2 { free_exponent(large) } else { f64::NAN },
        a_real,
        hertz_fraction: hertz_area / a_real,
        rms_log_error: (fit.sse / fitted_points.len() as f64).sqrt(),
    })
}

/// The per-cluster fit (estimator `cluster`).
pub fn hertz_split(
    areas: &[f64],
    loads: &[f64],
    a_real: f64,
    min_per_side: usize,
) -> Option<HertzSplit> {
    hertz_split_by(areas, loads, a_real, min_per_side, Estimator::Cluster)
}

/// Whether a fit resolves the Hertzian branch: the clusters below A* span at least a decade of
/// area and their free exponent lies within 1.5 ± 0.15.
pub fn resolved(fit: &HertzSplit, areas: &[f64], loads: &[f64]) -> bool {
    let pts: Vec<(f64, f64)> =
        log_points(areas, loads).into_iter().filter(|p| p.0.exp() < fit.a_star).collect();
    if pts.len() < 2 {
        return false;
    }
    let span = (pts[pts.len() - 1].0 - pts[0].0).exp();
    span >= 10.0 && (free_exponent(&pts) - 1.5).abs() <= 0.15
}

/// 95 % bootstrap intervals (percentiles 2.5 and 97.5) of A* and of the Hertzian share over
/// `resamples` resamplings of the clusters with replacement (A_real scaled with the resampled
/// clusters' area), seeded: the same seed gives the same interval. None when fewer than 20
/// resamples could be fitted.
pub fn bootstrap_interval(
    areas: &[f64],
    loads: &[f64],
    a_real: f64,
    min_per_side: usize,
    estimator: Estimator,
    resamples: usize,
    seed: u64,
) -> Option<((f64, f64), (f64, f64))> {
    let n = areas.len();
    if n == 0 || resamples == 0 {
        return None;
    }
    let total: f64 = areas.iter().sum();
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(seed);
    let (mut stars, mut shares) = (Vec::new(), Vec::new());
    let (mut ra, mut rl) = (vec![0.0; n], vec![0.0; n]);
    for _ in 0..resamples {
        for i in 0..n {
            let j = rng.random_range(0..n);
            ra[i] = areas[j];
            rl[i] = loads[j];
        }
        let scale = ra.iter().sum::<f64>() / total;
        if let Some(f) = hertz_split_by(&ra, &rl, a_real * scale, min_per_side, estimator) {
            stars.push(f.a_star);
            shares.push(f.hertz_fraction);
        }
    }
    if stars.len() < 20 {
        return None;
    }
    let percentiles = |v: &mut Vec<f64>| {
        v.sort_by(f64::total_cmp);
        let at = |q: f64| v[((q * (v.len() - 1) as f64).round() as usize).min(v.len() - 1)];
        (at(0.025), at(0.975))
    };
    Some((percentiles(&mut stars), percentiles(&mut shares)))
}
