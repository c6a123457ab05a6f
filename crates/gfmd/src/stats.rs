//! Statistics of a height field: moments, rms slopes, power spectrum and Hurst exponent.

use crate::fft::{signed_mode, Fft2};
use crate::field::Field;
use crate::grid::Grid;
use crate::surface::spectral_mean_square_gradient;
use rayon::prelude::*;
use rustfft::num_complex::Complex64;
use std::f64::consts::PI;

/// Mean, standard deviation, skewness and excess kurtosis of the finite values.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Moments {
    pub count: usize,
    pub undefined: usize,
    pub mean: f64,
    pub rms: f64,
    pub skewness: f64,
    pub excess_kurtosis: f64,
}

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

/// rms gradient from forward differences: with wrap-around on a periodic grid, else over the
/// nodes that have a right and an upper neighbour.
pub fn rms_slope_fd(h: &[f64], grid: Grid) -> f64 {
    let Grid { nx, ny, dx, dy, periodic } = grid;
    if !periodic {
        return rms_slope_fd_open(h, nx, ny, dx, dy);
    }
    let sum: f64 = (0..ny)
        .into_par_iter()
        .map(|y| {
            let row = &h[y * nx..(y + 1) * nx];
            let next = &h[((y + 1) % ny) * nx..((y + 1) % ny + 1) * nx];
            (0..nx)
                .map(|x| {
                    let gx = (row[(x + 1) % nx] - row[x]) / dx;
                    let gy = (next[x] - row[x]) / dy;
                    gx * gx + gy * gy
                })
                .sum::<f64>()
        })
        .sum();
    (sum / (nx * ny) as f64).sqrt()
}

/// rms gradient of a non-periodic map: forward differences in x and y at every node that has a
/// right and an upper neighbour, i.e. averaged over (nx−1)(ny−1) nodes. NaN if any value used
/// is undefined. This is the convention of the reference reader for the measured fixtures.
fn rms_slope_fd_open(h: &[f64], nx: usize, ny: usize, dx: f64, dy: f64) -> f64 {
    if nx < 2 || ny < 2 {
        return f64::NAN;
    }
    let sum: f64 = (0..ny - 1)
        .into_par_iter()
        .map(|y| {
            let (row, next) = (&h[y * nx..(y + 1) * nx], &h[(y + 1) * nx..(y + 2) * nx]);
            (0..nx - 1)
                .map(|x| {
                    let gx = (row[x + 1] - row[x]) / dx;
                    let gy = (next[x] - row[x]) / dy;
                    gx * gx + gy * gy
                })
                .sum::<f64>()
        })
        .sum();
    (sum / ((nx - 1) * (ny - 1)) as f64).sqrt()
}

/// One log-spaced bin of the radially averaged power spectrum.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct PsdBin {
    /// Mean |q| of the modes in the bin, in radians per unit length.
    pub q: f64,
    /// Mean of C(q) = dx dy / (nx ny) · |DFT h|², in length⁴.
    pub psd: f64,
    pub modes: usize,
    /// Means of ln|q| and ln C over the bin's modes: the points the Hurst fit uses, since the
    /// log of an exponentially distributed mode power has a q-independent bias.
    pub mean_ln_q: f64,
    pub mean_ln_psd: f64,
}

/// Radially averaged PSD in `bins_per_decade` logarithmic bins, over the modes that carry
/// power (a band-limited surface has exactly empty modes, which are left out). A non-periodic
/// field is multiplied by a Hann window first (power-preserving), so that its edges do not leak.
/// None if the field has undefined points.
pub fn radial_psd(field: &Field, bins_per_decade: usize) -> Option<Vec<PsdBin>> {
    let (nx, ny) = (field.nx(), field.ny());
    let h = field.data.as_slice()?;
    if h.iter().any(|v| !v.is_finite()) || nx < 2 || ny < 2 {
        return None;
    }
    let mean = h.iter().sum::<f64>() / h.len() as f64;
    let mut work: Vec<f64> = h.iter().map(|v| v - mean).collect();
    if !field.meta.periodic {
        let wx: Vec<f64> = (0..nx).map(|i| hann(i, nx)).collect();
        let wy: Vec<f64> = (0..ny).map(|i| hann(i, ny)).collect();
        let norm = (wx.iter().map(|w| w * w).sum::<f64>() / nx as f64
            * wy.iter().map(|w| w * w).sum::<f64>()
            / ny as f64)
            .sqrt();
        for (y, row) in work.chunks_mut(nx).enumerate() {
            for (x, v) in row.iter_mut().enumerate() {
                *v *= wx[x] * wy[y] / norm;
            }
        }
    }
    let fft = Fft2::cached(ny, nx);
    let mut spec = vec![Complex64::new(0.0, 0.0); fft.spectrum_len()];
    fft.forward(&work, &mut spec);
    let (dx, dy) = (field.meta.dx, field.meta.dy);
    let (lx, ly) = (nx as f64 * dx, ny as f64 * dy);
    let norm = dx * dy / (nx * ny) as f64;
    let power_max = spec.iter().map(|z| z.norm_sqr()).fold(0.0, f64::max);
    if power_max == 0.0 {
        return Some(Vec::new());
    }
    let q_min = 2.0 * PI / lx.max(ly);
    let bin_of = |q: f64| ((q / q_min).log10() * bins_per_decade as f64).floor().max(0.0) as usize;
    let q_max = PI * (1.0 / (dx * dx) + 1.0 / (dy * dy)).sqrt();
    let nbins = bin_of(q_max) + 1;
    let mut acc = vec![(0.0f64, 0.0f64, 0usize, 0.0f64, 0.0f64); nbins];
    for (y, row) in spec.chunks(fft.nkx).enumerate() {
        let qy = 2.0 * PI * signed_mode(y, ny) as f64 / ly;
        for (kx, z) in row.iter().enumerate() {
            let p = z.norm_sqr();
            if (kx == 0 && y == 0) || p <= power_max * 1e-24 {
                continue;
            }
            let qx = 2.0 * PI * kx as f64 / lx;
            let q = (qx * qx + qy * qy).sqrt();
            let w = fft.hermitian_weight(kx) as usize;
            let b = &mut acc[bin_of(q).min(nbins - 1)];
            b.0 += w as f64 * q;
            b.1 += w as f64 * p * norm;
            b.2 += w;
            b.3 += w as f64 * q.ln();
            b.4 += w as f64 * (p * norm).ln();
        }
    }
    Some(
        acc.into_iter()
            .filter(|b| b.2 > 0)
            .map(|(qs, ps, n, lq, lp)| {
                let nf = n as f64;
                PsdBin {
                    q: qs / nf,
                    psd: ps / nf,
                    modes: n,
                    mean_ln_q: lq / nf,
                    mean_ln_psd: lp / nf,
                }
            })
            .collect(),
    )
}

fn hann(i: usize, n: usize) -> f64 {
    0.5 - 0.5 * (2.0 * PI * (i as f64 + 0.5) / n as f64).cos()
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

/// Hurst exponent from the log-log slope −2(H+1) of the radially averaged PSD, fitted over all
/// populated bins, each weighted by its number of modes (the inverse variance of its mean
/// log-power, since each mode's log-power scatters by π/√6 whatever q). Returns (H, q_min, q_max of the fit) or None with fewer than three bins.
pub fn hurst_from_psd(bins: &[PsdBin]) -> Option<(f64, f64, f64)> {
    if bins.len() < 3 {
        return None;
    }
    let x: Vec<f64> = bins.iter().map(|b| b.mean_ln_q).collect();
    let y: Vec<f64> = bins.iter().map(|b| b.mean_ln_psd).collect();
    let w: Vec<f64> = bins.iter().map(|b| b.modes as f64).collect();
    let (slope, _) = weighted_linear_fit(&x, &y, &w);
    Some((-slope / 2.0 - 1.0, bins[0].q, bins[bins.len() - 1].q))
}

/// Everything `surface-stats` reports.
#[derive(Clone, Debug)]
pub struct SurfaceStats {
    pub nx: usize,
    pub ny: usize,
    pub dx: f64,
    pub dy: f64,
    pub unit: String,
    pub periodic: bool,
    pub moments: Moments,
    /// The headline slope: spectral on a periodic field, open finite differences otherwise.
    pub rms_slope: f64,
    pub rms_slope_spectral: f64,
    pub rms_slope_fd: f64,
    /// None when the fit is not meaningful (too few bins, or a value outside [0, 1]: see
    /// `hurst_warning`).
    pub hurst: Option<f64>,
    pub fit_q_min: Option<f64>,
    pub fit_q_max: Option<f64>,
    pub hurst_warning: Option<String>,
}

/// One `surface-stats` row (contract columns first).
#[derive(serde::Serialize)]
pub struct SurfaceStatsRow<'a> {
    pub nx: usize,
    pub ny: usize,
    pub dx: f64,
    pub dy: f64,
    pub unit: &'a str,
    pub periodic: bool,
    pub rms_height: f64,
    pub mean_height: f64,
    pub rms_slope: Option<f64>,
    pub rms_slope_spectral: Option<f64>,
    pub rms_slope_fd: Option<f64>,
    pub skewness: f64,
    pub excess_kurtosis: f64,
    pub undefined_points: usize,
    pub hurst: Option<f64>,
    pub hurst_fit_q_min: Option<f64>,
    pub hurst_fit_q_max: Option<f64>,
}

impl SurfaceStats {
    pub fn compute(field: &Field, psd: Option<&[PsdBin]>) -> SurfaceStats {
        let (nx, ny) = (field.nx(), field.ny());
        let (dx, dy) = (field.meta.dx, field.meta.dy);
        let m = moments(field.data.iter());
        // Slopes in units of the largest height, so that squares of heights near f64::MAX do not
        // overflow.
        let scale = field.data.iter().filter(|v| v.is_finite()).fold(0.0f64, |a, v| a.max(v.abs()));
        let scale = if scale > 0.0 { scale } else { 1.0 };
        let scaled: Vec<f64> = field.data.iter().map(|v| v / scale).collect();
        let h = scaled.as_slice();
        let defined = m.undefined == 0;
        let spectral = if defined {
            let fft = Fft2::cached(ny, nx);
            let mut spec = vec![Complex64::new(0.0, 0.0); fft.spectrum_len()];
            fft.forward(h, &mut spec);
            spectral_mean_square_gradient(&fft, &spec, dx, dy).sqrt() * scale
        } else {
            f64::NAN
        };
        let fd = scale * rms_slope_fd(h, field.grid());
        // The fit is confined to the band that generated the surface when its provenance says
        // so: beyond q_s a generated surface holds only rounding noise (a float32 copy, added
        // noise), whose flat spectrum would drag the slope.
        let band = crate::field::find_band(&field.meta).map(|(ql, qs)| {
            let unit = 2.0 * std::f64::consts::PI / (nx as f64 * dx);
            (ql * unit * (1.0 - 1e-9), qs * unit * (1.0 + 1e-9))
        });
        let in_band: Option<Vec<PsdBin>> = psd.map(|bins| {
            bins.iter()
                .filter(|b| band.is_none_or(|(lo, hi)| b.q >= lo && b.q <= hi))
                .cloned()
                .collect()
        });
        let fit = in_band.as_deref().and_then(hurst_from_psd);
        let (mut hurst, mut hurst_warning) = (fit.map(|f| f.0), None);
        if let Some(h) = hurst.filter(|h| !(-0.05..=1.05).contains(h)) {
            hurst_warning = Some(format!(
                "the PSD's log-log slope gives H = {h:.2}, outside [0, 1]: the fitted band likely holds a noise floor or a cut-off; hurst left empty"
            ));
            hurst = None;
        }
        SurfaceStats {
            nx,
            ny,
            dx,
            dy,
            unit: field.meta.unit.clone(),
            periodic: field.meta.periodic,
            moments: m,
            rms_slope: if field.meta.periodic { spectral } else { fd },
            rms_slope_spectral: spectral,
            rms_slope_fd: fd,
            hurst,
            fit_q_min: fit.map(|f| f.1),
            fit_q_max: fit.map(|f| f.2),
            hurst_warning,
        }
    }

    pub fn row(&self) -> SurfaceStatsRow<'_> {
        let m = &self.moments;
        let finite = |v: f64| v.is_finite().then_some(v);
        SurfaceStatsRow {
            nx: self.nx,
            ny: self.ny,
            dx: self.dx,
            dy: self.dy,
            unit: &self.unit,
            periodic: self.periodic,
            rms_height: m.rms,
            mean_height: m.mean,
            rms_slope: finite(self.rms_slope),
            rms_slope_spectral: finite(self.rms_slope_spectral),
            rms_slope_fd: finite(self.rms_slope_fd),
            skewness: m.skewness,
            excess_kurtosis: m.excess_kurtosis,
            undefined_points: m.undefined,
            hurst: self.hurst,
            hurst_fit_q_min: self.fit_q_min,
            hurst_fit_q_max: self.fit_q_max,
        }
    }
}

/// A histogram bin: [lo, hi), count and density (count / (total · width)).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Bin {
    pub lo: f64,
    pub hi: f64,
    pub count: usize,
    pub density: f64,
}

/// Logarithmic histogram of positive values, normalised as a probability density.
pub fn log_histogram(values: &[f64], bins_per_decade: usize) -> Vec<Bin> {
    let pos: Vec<f64> = values.iter().copied().filter(|v| *v > 0.0 && v.is_finite()).collect();
    if pos.is_empty() {
        return Vec::new();
    }
    let min = pos.iter().copied().fold(f64::INFINITY, f64::min);
    let max = pos.iter().copied().fold(0.0, f64::max);
    let step = 1.0 / bins_per_decade.max(1) as f64;
    // Bin edges at min·10^(k·step); the tiny margin keeps the minimum inside bin 0.
    let lo0 = min * (1.0 - 1e-12);
    let nb = (((max / lo0).log10() / step).floor() as usize) + 1;
    let mut counts = vec![0usize; nb];
    for v in &pos {
        let b = (((v / lo0).log10() / step).floor() as usize).min(nb - 1);
        counts[b] += 1;
    }
    let total = pos.len() as f64;
    counts
        .iter()
        .enumerate()
        .map(|(b, &c)| {
            let lo = lo0 * 10f64.powf(b as f64 * step);
            let hi = lo0 * 10f64.powf((b + 1) as f64 * step);
            Bin { lo, hi, count: c, density: c as f64 / (total * (hi - lo)) }
        })
        .collect()
}

/// Linear histogram with `bins` bins over [lo, hi], normalised as a probability density.
pub fn linear_histogram(values: &[f64], bins: usize, lo: f64, hi: f64) -> Vec<Bin> {
    let bins = bins.max(1);
    let width = if hi > lo { (hi - lo) / bins as f64 } else { 1.0 };
    let mut counts = vec![0usize; bins];
    let mut total = 0usize;
    for v in values.iter().filter(|v| v.is_finite()) {
        let b = ((v - lo) / width).floor();
        if b >= 0.0 {
            counts[(b as usize).min(bins - 1)] += 1;
            total += 1;
        }
    }
    counts
        .iter()
        .enumerate()
        .map(|(b, &c)| Bin {
            lo: lo + b as f64 * width,
            hi: lo + (b + 1) as f64 * width,
            count: c,
            density: if total > 0 { c as f64 / (total as f64 * width) } else { 0.0 },
        })
        .collect()
}

/// The standard error over runs of each bin's density: every run's sample is put in the same
/// bins (contiguous, as a histogram of the pooled sample gives them) and its own density taken
/// (count / (its values in range · width)); the spread of those densities over the runs, √n
/// in the denominator. None with fewer than two runs.
pub fn density_standard_errors<R: AsRef<[f64]>>(bins: &[Bin], runs: &[R]) -> Vec<Option<f64>> {
    let (Some(first), Some(last)) = (bins.first(), bins.last()) else { return Vec::new() };
    let per_run: Vec<Vec<f64>> = runs
        .iter()
        .map(|values| {
            let mut counts = vec![0usize; bins.len()];
            let mut total = 0usize;
            for v in values
                .as_ref()
                .iter()
                .copied()
                .filter(|v| v.is_finite() && *v >= first.lo && *v <= last.hi)
            {
                let k = bins.partition_point(|b| b.lo <= v).saturating_sub(1);
                counts[k] += 1;
                total += 1;
            }
            counts
                .iter()
                .zip(bins)
                .map(
                    |(&c, b)| {
                        if total > 0 {
                            c as f64 / (total as f64 * (b.hi - b.lo))
                        } else {
                            0.0
                        }
                    },
                )
                .collect()
        })
        .collect();
    (0..bins.len())
        .map(|k| {
            let densities: Vec<f64> = per_run.iter().map(|d| d[k]).collect();
            if densities.len() < 2 {
                None
            } else {
                mean_and_standard_error(&densities).1
            }
        })
        .collect()
}

/// Gaussian fitted to a sample by maximum likelihood: (mean, standard deviation).
pub fn gaussian_fit(values: &[f64]) -> (f64, f64) {
    let m = moments(values.iter());
    (m.mean, m.rms)
}

/// Logarithmic histogram of cluster areas in whole nodes: bins of `bins_per_decade` per decade
/// where that is wider than a node, one node count per bin below (areas are whole numbers of
/// nodes of area `node_area`, so narrower log bins would alternate between holding a count and
/// holding none). Edges lie halfway between node counts, from half a node on (the same for
/// every table); `density` is count / (total · width),
/// and each bin's `mean` is the mean area of its clusters (the geometric centre when empty).
pub fn whole_node_log_histogram(
    areas: &[f64],
    bins_per_decade: usize,
    node_area: f64,
) -> Vec<(Bin, f64)> {
    let nodes: Vec<f64> = areas
        .iter()
        .filter(|a| **a > 0.0 && a.is_finite())
        .map(|a| (a / node_area).round().max(1.0))
        .collect();
    if nodes.is_empty() || !(node_area > 0.0) {
        return Vec::new();
    }
    let max = nodes.iter().fold(0.0f64, |hi, v| hi.max(*v));
    let ratio = 10f64.powf(1.0 / bins_per_decade.max(1) as f64);
    // The edges start at half a node whatever the data, so that the tables of several seeds
    // share their bins (bins below the smallest cluster are empty).
    let mut edges = vec![0.5];
    while *edges.last().expect("one edge") < max + 0.5 {
        let last = *edges.last().expect("one edge");
        // The next log edge, moved to the half-integer below it, but at least one node on.
        let next = ((last * ratio).floor() + 0.5).max(last + 1.0);
        edges.push(next);
    }
    let mut counts = vec![(0usize, 0.0f64); edges.len() - 1];
    for v in &nodes {
        let k = (edges.partition_point(|e| e <= v) - 1).min(counts.len() - 1);
        counts[k].0 += 1;
        counts[k].1 += v;
    }
    let total = nodes.len() as f64;
    counts
        .iter()
        .zip(edges.windows(2))
        .map(|(&(c, sum), e)| {
            let (lo, hi) = (e[0] * node_area, e[1] * node_area);
            let mean = if c > 0 { sum / c as f64 * node_area } else { (lo * hi).sqrt() };
            (Bin { lo, hi, count: c, density: c as f64 / (total * (hi - lo)) }, mean)
        })
        .collect()
}
