//! The Hertzian and linear regimes of L_c(A_c), their crossover A* and the Hertzian share of the
//! real contact area (paper Eqs. 3–5, Fig. 7), by four estimators with bootstrap intervals.
//!
//! The estimate depends on how A* is read off the data, so all four are offered side by side:
//! - `cluster`: one point per cluster, the two laws L = α A^{3/2} and L = β A fitted in log
//!   space on either side of the best split, A* = (β/α)² where they meet; share below A*.
//! - `binned`: the same fit on one point per logarithmic area bin (mean log A, mean log L), what
//!   reading the paper's log–log plot amounts to: the many small clusters no longer outvote the
//!   few large ones.
//! - `split`: the share below the fitted split itself (the area that separates the two ranges of
//!   the cluster fit) instead of below the laws' intersection.
//! - `eq4`: no fit; A* is the threshold of the paper's Eq. 4 as the paper writes it,
//!   "A_c*/A_real (q_s/q_l)² ∼ c, with c being a constant such that c ≈ 2", i.e.
//!   A* = c A_real (q_l/q_s)² with c = 2 unless told otherwise ([`EQ4_C`]). The two laws are
//!   then fitted on either side of that A*, for the same columns as the other estimators.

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
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Estimator {
    /// The two laws fitted on one point per cluster; A* = (β/α)².
    Cluster,
    /// The two laws fitted on one point per logarithmic area bin ([`BINS_PER_DECADE`]).
    Binned,
    /// A* is the split of the cluster fit itself, not the laws' intersection.
    Split,
    /// A* from the paper's Eq. 4, A_c*/A_real (q_s/q_l)² ∼ c: A* = c A_real (q_l/q_s)²
    /// ([`eq4_threshold`]).
    Eq4 {
        /// The constant c of Eq. 4 (the paper: "c ≈ 2"; [`EQ4_C`]).
        c: f64,
        /// The roughness ratio q_s/q_l of the surface.
        roughness_ratio: f64,
    },
}

impl Estimator {
    /// The estimators that fit A* to the clusters, in the order `hertz-fraction` writes their
    /// rows (the `eq4` row, where q_s/q_l is known, follows them).
    pub const FITTED: [Estimator; 3] = [Estimator::Cluster, Estimator::Binned, Estimator::Split];
    /// The name in the `estimator` column of `hertz-fraction` (`cluster`, `binned`, `split`,
    /// `eq4`).
    pub fn name(self) -> &'static str {
        match self {
            Estimator::Cluster => "cluster",
            Estimator::Binned => "binned",
            Estimator::Split => "split",
            Estimator::Eq4 { .. } => "eq4",
        }
    }
}

/// The paper's constant c of Eq. 4: "with c being a constant such that c ≈ 2".
pub const EQ4_C: f64 = 2.0;

/// The crossover of the paper's Eq. 4, A_c*/A_real (q_s/q_l)² ∼ c, solved for A_c*:
/// A_c* = c A_real (q_l/q_s)².
pub fn eq4_threshold(a_real: f64, roughness_ratio: f64, c: f64) -> f64 {
    c * a_real / (roughness_ratio * roughness_ratio)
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

/// The two laws on either side of a crossover `a_star` given in advance (the `eq4` estimator):
/// ln α is the mean of ln L − 3/2 ln A over the clusters below it, ln β the mean of ln L − ln A
/// over the others; a side without clusters leaves its law and exponent NaN.
fn split_at(areas: &[f64], loads: &[f64], a_real: f64, a_star: f64) -> HertzSplit {
    let pts = log_points(areas, loads);
    // log_points sorts by area: the k clusters below A* are its first k points.
    let k = areas
        .iter()
        .zip(loads)
        .filter(|(a, l)| **a > 0.0 && **l > 0.0 && a.is_finite() && l.is_finite() && **a < a_star)
        .count();
    let (small, large) = pts.split_at(k);
    let offset = |range: &[(f64, f64)], slope: f64| {
        range.iter().map(|p| p.1 - slope * p.0).sum::<f64>() / range.len() as f64
    };
    let (ln_alpha, ln_beta) = (offset(small, 1.5), offset(large, 1.0));
    let squares = |range: &[(f64, f64)], slope: f64, ln_c: f64| {
        range.iter().map(|p| (p.1 - slope * p.0 - ln_c).powi(2)).sum::<f64>()
    };
    let sse = squares(small, 1.5, ln_alpha) + squares(large, 1.0, ln_beta);
    let hertz_area: f64 = areas.iter().filter(|a| **a < a_star).sum::<f64>() + 0.0;
    HertzSplit {
        alpha: ln_alpha.exp(),
        beta: ln_beta.exp(),
        a_star,
        a_split: a_star,
        n_small: small.len(),
        n_large: large.len(),
        small_exponent: if small.len() >= 2 { free_exponent(small) } else { f64::NAN },
        large_exponent: if large.len() >= 2 { free_exponent(large) } else { f64::NAN },
        a_real,
        hertz_fraction: hertz_area / a_real,
        rms_log_error: (sse / pts.len() as f64).sqrt(),
    }
}

/// Fit the small-cluster law L = α A^{3/2} and the large-cluster law L = β A, by `estimator`.
/// `min_per_side`: the fewest clusters (cluster, split) or bins (binned, at least 2) on each side
/// of a fitted split; `eq4` fits no split and takes any table.
pub fn hertz_split_by(
    areas: &[f64],
    loads: &[f64],
    a_real: f64,
    min_per_side: usize,
    estimator: Estimator,
) -> Option<HertzSplit> {
    if let Estimator::Eq4 { c, roughness_ratio } = estimator {
        return Some(split_at(areas, loads, a_real, eq4_threshold(a_real, roughness_ratio, c)));
    }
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

/// The largest bootstrap `hertz-fraction` takes: its run time grows with resamples × clusters.
pub const MAX_BOOTSTRAP: usize = 10_000;

/// What `hertz-fraction` asks of the fits besides the clusters themselves.
#[derive(Clone, Debug, PartialEq)]
pub struct TableOptions {
    /// q_s/q_l, for c of Eq. 4 and the `eq4` estimator (at least 1; without it no `eq4` row).
    pub roughness_ratio: Option<f64>,
    /// c of the `eq4` estimator's threshold (positive; None: [`EQ4_C`]). Refused without
    /// `roughness_ratio`, which the threshold needs.
    pub eq4_c: Option<f64>,
    /// λ_s = L/q_s in the table's length unit, for A*/λ_s².
    pub lambda_s: Option<f64>,
    /// Fewest clusters on each side of the split (cluster and split estimators).
    pub min_clusters: usize,
    /// Bootstrap resamples of the intervals (0: none; at most [`MAX_BOOTSTRAP`]).
    pub bootstrap: usize,
    /// Seed of the bootstrap.
    pub seed: u64,
}

impl TableOptions {
    /// Refuse a roughness ratio below 1 or not finite, a λ_s that is not positive and finite,
    /// a c of Eq. 4 that is not positive and finite or is given without q_s/q_l, and a
    /// bootstrap beyond [`MAX_BOOTSTRAP`].
    pub fn validate(&self) -> crate::Result<()> {
        use crate::Error;
        if let Some(r) = self.roughness_ratio.filter(|r| !(r.is_finite() && *r >= 1.0)) {
            return Err(Error::input(format!(
                "--roughness-ratio is q_s/q_l and must be finite and at least 1, got {r}"
            )));
        }
        if let Some(c) = self.eq4_c.filter(|c| !(*c > 0.0 && c.is_finite())) {
            return Err(Error::input(format!(
                "--eq4-c is c of Eq. 4 and must be positive and finite, got {c}"
            )));
        }
        if self.eq4_c.is_some() && self.roughness_ratio.is_none() {
            return Err(Error::input(
                "--eq4-c: the eq4 estimator's threshold c A_real (q_l/q_s)² needs q_s/q_l: give --roughness-ratio or --band-of",
            ));
        }
        if let Some(l) = self.lambda_s.filter(|l| !(*l > 0.0 && l.is_finite())) {
            return Err(Error::input(format!("--lambda-s must be positive and finite, got {l}")));
        }
        if self.bootstrap > MAX_BOOTSTRAP {
            return Err(Error::input(format!(
                "--bootstrap must be at most {MAX_BOOTSTRAP}, got {}",
                self.bootstrap
            )));
        }
        Ok(())
    }
}

/// The real contact area of a table of clusters: `given`, or the clusters' total area. Refused
/// unless positive and finite (a table of no clusters without `given` has none, and is let
/// through to be too few to fit), and when smaller than the clusters' total area.
pub fn real_area(areas: &[f64], given: Option<f64>) -> crate::Result<f64> {
    use crate::Error;
    let table_area: f64 = areas.iter().sum();
    let a_real = given.unwrap_or(table_area);
    let no_clusters = areas.is_empty() && given.is_none();
    if !(no_clusters || a_real > 0.0 && a_real.is_finite()) {
        return Err(Error::input("the real contact area must be positive and finite"));
    }
    // A_real holds every cluster (and may hold more, e.g. clusters left out of the table).
    if a_real < table_area * (1.0 - 1e-12) {
        return Err(Error::input(format!(
            "--a-real {a_real} is smaller than the clusters' total area {table_area}"
        )));
    }
    Ok(a_real)
}

/// Whether a table row is a cluster the fits can take: a positive finite area and a
/// non-negative finite load.
pub fn is_cluster(area: f64, load: f64) -> bool {
    area > 0.0 && area.is_finite() && load >= 0.0 && load.is_finite()
}

/// Why a table is too few to fit: the clusters with positive area and load, and how many are
/// needed.
pub fn too_few_message(areas: &[f64], loads: &[f64], min_clusters: usize) -> String {
    format!(
        "{} clusters with positive area and load: too few to fit two regimes (need {} or more)",
        areas.iter().zip(loads).filter(|(x, y)| **x > 0.0 && **y > 0.0).count(),
        2 * min_clusters.max(2)
    )
}

/// One row of `hertz-fraction` per estimator (fields that do not apply are empty).
#[derive(serde::Serialize, Default, Clone, Debug, PartialEq)]
pub struct TableRow {
    /// The estimator's name ([`Estimator::name`]).
    pub estimator: &'static str,
    /// The crossover A*.
    pub a_star: f64,
    /// 95 % bootstrap interval of A*, low end.
    pub a_star_ci_low: Option<f64>,
    /// 95 % bootstrap interval of A*, high end.
    pub a_star_ci_high: Option<f64>,
    /// A*/λ_s², with [`TableOptions::lambda_s`].
    pub a_star_over_lambda_s2: Option<f64>,
    /// Σ_{A_c < A*} A_c / A_real.
    pub hertz_fraction: f64,
    /// 95 % bootstrap interval of the share, low end.
    pub ci_low: Option<f64>,
    /// 95 % bootstrap interval of the share, high end.
    pub ci_high: Option<f64>,
    /// c = (A*/A_real)(q_s/q_l)² of Eq. 4, with [`TableOptions::roughness_ratio`] (for `eq4`
    /// the c its threshold was set by).
    pub c: Option<f64>,
    /// [`resolved`].
    pub resolved: bool,
    /// α of L = α A^{3/2}; empty where no cluster lies below A* (`eq4`).
    pub alpha: Option<f64>,
    /// β of L = β A; empty where no cluster lies at or above A* (`eq4`).
    pub beta: Option<f64>,
    /// The fitted split.
    pub a_split: f64,
    /// Clusters below the split.
    pub n_small: usize,
    /// Clusters at or above the split.
    pub n_large: usize,
    /// Free exponent below the split; empty where not finite.
    pub small_exponent: Option<f64>,
    /// Free exponent above the split; empty where not finite.
    pub large_exponent: Option<f64>,
    /// The real contact area of the share.
    pub a_real: f64,
    /// Root mean squared log-residual of the two laws.
    pub rms_log_error: f64,
}

/// The rows of `hertz-fraction`, one per estimator that can fit, in [`Estimator::FITTED`]'s
/// order, then `eq4` where q_s/q_l is known; none when the cluster estimator cannot fit
/// ([`too_few_message`] says why).
pub fn table_rows(areas: &[f64], loads: &[f64], a_real: f64, o: &TableOptions) -> Vec<TableRow> {
    let mut rows = Vec::new();
    let eq4 = o
        .roughness_ratio
        .map(|roughness_ratio| Estimator::Eq4 { c: o.eq4_c.unwrap_or(EQ4_C), roughness_ratio });
    for estimator in Estimator::FITTED.into_iter().chain(eq4) {
        let Some(fit) = hertz_split_by(areas, loads, a_real, o.min_clusters, estimator) else {
            if estimator == Estimator::Cluster {
                break;
            }
            continue;
        };
        let ci = bootstrap_interval(
            areas,
            loads,
            a_real,
            o.min_clusters,
            estimator,
            o.bootstrap,
            o.seed,
        );
        let finite = |v: f64| v.is_finite().then_some(v);
        rows.push(TableRow {
            estimator: estimator.name(),
            a_star: fit.a_star,
            a_star_ci_low: ci.map(|c| c.0 .0),
            a_star_ci_high: ci.map(|c| c.0 .1),
            a_star_over_lambda_s2: o.lambda_s.map(|l| fit.a_star / (l * l)),
            hertz_fraction: fit.hertz_fraction,
            ci_low: ci.map(|c| c.1 .0),
            ci_high: ci.map(|c| c.1 .1),
            c: match estimator {
                Estimator::Eq4 { c, .. } => Some(c),
                _ => o.roughness_ratio.map(|r| fit.a_star / a_real * r * r),
            },
            resolved: resolved(&fit, areas, loads),
            alpha: finite(fit.alpha),
            beta: finite(fit.beta),
            a_split: fit.a_split,
            n_small: fit.n_small,
            n_large: fit.n_large,
            small_exponent: finite(fit.small_exponent),
            large_exponent: finite(fit.large_exponent),
            a_real,
            rms_log_error: fit.rms_log_error,
        });
    }
    rows
}
