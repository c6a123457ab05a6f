//! Statistics of a sample of values: moments, the mean with its standard error and Student-t
//! interval, least-squares lines and the maximum-likelihood Gaussian.

/// Mean, standard deviation, skewness and excess kurtosis of the finite values (population
/// moments: n, not n − 1, in the denominators). Of a height field, `rms` is the rms height ℓ
/// and `rms²` Nayak's m0 = ⟨h²⟩ about the mean. The default is the all-zero value of an empty
/// tally, not what [`moments`] returns for no values (NaN moments).
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Moments {
    /// Number of finite values the moments are taken over.
    pub count: usize,
    /// Number of values left out as undefined (NaN or ±∞).
    pub undefined: usize,
    /// Arithmetic mean, in the values' unit; NaN when `count` is 0.
    pub mean: f64,
    /// Root-mean-square deviation from the mean (the standard deviation with n in the
    /// denominator), in the values' unit: the rms height ℓ of a height field; NaN when `count`
    /// is 0.
    pub rms: f64,
    /// Third central moment over rms³ (dimensionless); 0 for constant values, NaN when `count`
    /// is 0.
    pub skewness: f64,
    /// Fourth central moment over rms⁴, minus 3 (0 for a Gaussian; dimensionless); 0 for
    /// constant values, NaN when `count` is 0.
    pub excess_kurtosis: f64,
}

/// The [`Moments`] of the finite values among `values` (the others are counted as
/// undefined), taken in units of the largest magnitude so that values near f64::MAX do not
/// overflow the sums.
pub fn moments<'a>(values: impl IntoIterator<Item = &'a f64> + Clone) -> Moments {
    // Sums of values near f64::MAX overflow: work in units of the largest magnitude.
    let scale =
        values.clone().into_iter().filter(|v| v.is_finite()).fold(0.0f64, |m, v| m.max(v.abs()));
    let scale = if scale > 0.0 { scale } else { 1.0 };
    let scaled: Vec<f64> = values.into_iter().map(|v| v / scale).collect();
    let mut m = moments_unscaled(&scaled);
    m.mean *= scale;
    m.rms *= scale;
    m
}

fn moments_unscaled(values: &[f64]) -> Moments {
    let (mut n, mut undefined, mut sum) = (0usize, 0usize, 0.0);
    for v in values {
        if v.is_finite() {
            n += 1;
            sum += v;
        } else {
            undefined += 1;
        }
    }
    if n == 0 {
        return Moments {
            undefined,
            mean: f64::NAN,
            rms: f64::NAN,
            skewness: f64::NAN,
            excess_kurtosis: f64::NAN,
            count: 0,
        };
    }
    let mean = sum / n as f64;
    let (mut m2, mut m3, mut m4) = (0.0, 0.0, 0.0);
    for v in values.iter().filter(|v| v.is_finite()) {
        let d = v - mean;
        let d2 = d * d;
        m2 += d2;
        m3 += d2 * d;
        m4 += d2 * d2;
    }
    let nf = n as f64;
    let (m2, m3, m4) = (m2 / nf, m3 / nf, m4 / nf);
    Moments {
        count: n,
        undefined,
        mean,
        rms: m2.sqrt(),
        skewness: if m2 > 0.0 { m3 / m2.powf(1.5) } else { 0.0 },
        excess_kurtosis: if m2 > 0.0 { m4 / (m2 * m2) - 3.0 } else { 0.0 },
    }
}

/// Mean of a sample and its standard error (sample standard deviation over √n, n − 1 in the
/// variance): (None, None) for an empty sample, no standard error for a single value.
pub fn mean_and_standard_error(values: &[f64]) -> (Option<f64>, Option<f64>) {
    let n = values.len();
    if n == 0 {
        return (None, None);
    }
    let mean = values.iter().sum::<f64>() / n as f64;
    if n == 1 {
        return (Some(mean), None);
    }
    let var = values.iter().map(|v| (v - mean).powi(2)).sum::<f64>() / (n - 1) as f64;
    (Some(mean), Some((var / n as f64).sqrt()))
}

/// The 97.5 % quantile of Student's t distribution with `dof` degrees of freedom: the factor
/// that turns a standard error of n values (dof = n − 1) into a two-sided 95 % interval.
/// Tabulated to 30 degrees of freedom (3 decimals, the standard table); beyond, the
/// Cornish–Fisher expansion in 1/dof about the normal quantile 1.959964 (error below 1e-4).
pub fn student_t_975(dof: usize) -> Option<f64> {
    const TABLE: [f64; 30] = [
        12.706, 4.303, 3.182, 2.776, 2.571, 2.447, 2.365, 2.306, 2.262, 2.228, 2.201, 2.179, 2.160,
        2.145, 2.131, 2.120, 2.110, 2.101, 2.093, 2.086, 2.080, 2.074, 2.069, 2.064, 2.060, 2.056,
        2.052, 2.048, 2.045, 2.042,
    ];
    match dof {
        0 => None,
        1..=30 => Some(TABLE[dof - 1]),
        _ => {
            let (z, v): (f64, f64) = (1.959_963_985, dof as f64);
            let g1 = (z.powi(3) + z) / 4.0;
            let g2 = (5.0 * z.powi(5) + 16.0 * z.powi(3) + 3.0 * z) / 96.0;
            let g3 = (3.0 * z.powi(7) + 19.0 * z.powi(5) + 17.0 * z.powi(3) - 15.0 * z) / 384.0;
            Some(z + g1 / v + g2 / (v * v) + g3 / (v * v * v))
        }
    }
}

/// The two-sided 95 % interval of the mean of `values` (Student t on the standard error):
/// None for fewer than two values.
pub fn mean_interval_95(values: &[f64]) -> Option<(f64, f64)> {
    let (mean, se) = mean_and_standard_error(values);
    let half = student_t_975(values.len().saturating_sub(1))? * se?;
    mean.map(|m| (m - half, m + half))
}

/// Least-squares slope and intercept of y against x.
pub fn linear_fit(x: &[f64], y: &[f64]) -> (f64, f64) {
    weighted_linear_fit(x, y, &vec![1.0; x.len()])
}

/// Weighted least-squares slope and intercept of y against x.
pub fn weighted_linear_fit(x: &[f64], y: &[f64], w: &[f64]) -> (f64, f64) {
    let sw: f64 = w.iter().sum();
    let mx = x.iter().zip(w).map(|(a, w)| a * w).sum::<f64>() / sw;
    let my = y.iter().zip(w).map(|(b, w)| b * w).sum::<f64>() / sw;
    let sxy: f64 = x.iter().zip(y).zip(w).map(|((a, b), w)| w * (a - mx) * (b - my)).sum();
    let sxx: f64 = x.iter().zip(w).map(|(a, w)| w * (a - mx) * (a - mx)).sum();
    let slope = sxy / sxx;
    (slope, my - slope * mx)
}

/// Gaussian fitted to a sample by maximum likelihood: (mean, standard deviation).
pub fn gaussian_fit(values: &[f64]) -> (f64, f64) {
    let m = moments(values.iter());
    (m.mean, m.rms)
}
