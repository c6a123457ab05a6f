//! Statistics of a height field h(x, y): rms height ℓ, rms gradient ḡ (spectral and by finite
//! differences), the radially averaged power spectrum C(q) and the Hurst exponent H fitted to
//! it, gathered in what `surface-stats` reports.

use super::sample::{moments, weighted_linear_fit, Moments};
use crate::fft::{signed_mode, Fft2};
use crate::field::Field;
use crate::grid::Grid;
use crate::surface::spectral_mean_square_gradient;
use rayon::prelude::*;
use rustfft::num_complex::Complex64;
use std::f64::consts::PI;

/// rms gradient ḡ = √⟨|∇h|²⟩ from forward differences, in height unit per length unit of the
/// grid spacing: with wrap-around on a periodic grid (averaged over all nx·ny nodes), else
/// over the nodes that have a right and an upper neighbour. NaN if a value used is undefined.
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
    /// Number of Fourier modes averaged, each of the half spectrum counted with its Hermitian
    /// weight (twice where its conjugate is not stored).
    pub modes: usize,
    /// Mean of ln|q| over the bin's modes (q in radians per unit length): with `mean_ln_psd`,
    /// the point the Hurst fit uses, since the log of an exponentially distributed mode power
    /// has a q-independent bias.
    pub mean_ln_q: f64,
    /// Mean of ln C(q) over the bin's modes (C in length⁴).
    pub mean_ln_psd: f64,
}

/// Radially averaged PSD C(q) in `bins_per_decade` logarithmic bins from q = 2π/max(Lx, Ly)
/// (the mean removed, q = 0 left out), over the modes that carry
/// power (a band-limited surface has exactly empty modes, which are left out). A non-periodic
/// field is multiplied by a Hann window first (power-preserving), so that its edges do not leak.
/// None if the field has undefined points.
pub fn radial_psd(field: &Field, bins_per_decade: usize) -> Option<Vec<PsdBin>> {
    let (nx, ny) = (field.nx(), field.ny());
    let h = field.data.as_slice()?;
    if h.iter().any(|v| !v.is_finite()) || nx < 2 || ny < 2 {
        return None;
    }
    // Transformed in units of the largest |h|, so that heights near the largest double neither
    // overflow the sum nor the transform; the log-PSD is then finite whatever the heights,
    // while the PSD itself (∝ h²) may not be.
    let top = h.iter().fold(0.0f64, |m, v| m.max(v.abs()));
    let unit = if top > 0.0 { top } else { 1.0 };
    let mean = h.iter().map(|v| v / unit).sum::<f64>() / h.len() as f64;
    let mut work: Vec<f64> = h.iter().map(|v| v / unit - mean).collect();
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
    let ln_unit2 = 2.0 * unit.ln();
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
            b.4 += w as f64 * ((p * norm).ln() + ln_unit2);
        }
    }
    Some(
        acc.into_iter()
            .filter(|b| b.2 > 0)
            .map(|(qs, ps, n, lq, lp)| {
                let nf = n as f64;
                PsdBin {
                    q: qs / nf,
                    psd: ps / nf * unit * unit,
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

/// Hurst exponent H from the log-log slope −2(H+1) of the radially averaged PSD C(q), fitted
/// over all the given bins, each weighted by its number of modes (the inverse variance of its
/// mean log-power, since each mode's log-power scatters by π/√6 whatever q). Returns
/// (H, q_min, q_max of the fit, in the bins' q unit) or None with fewer than three bins.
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

/// Everything `surface-stats` reports. Lengths are in the field's `unit`; slopes are
/// dimensionless where heights and spacings share it.
#[derive(Clone, Debug)]
pub struct SurfaceStats {
    /// Grid columns (points along x).
    pub nx: usize,
    /// Grid rows (points along y).
    pub ny: usize,
    /// Spacing of the columns, in `unit`.
    pub dx: f64,
    /// Spacing of the rows, in `unit`.
    pub dy: f64,
    /// Length unit of heights and spacings, as the field's sidecar gives it ("m", "unknown", …).
    pub unit: String,
    /// Whether the field is periodic (wraps around at its edges).
    pub periodic: bool,
    /// Moments of the defined heights: `rms` is the rms height ℓ, in `unit`.
    pub moments: Moments,
    /// The headline rms gradient ḡ: spectral on a periodic field, open finite differences
    /// otherwise.
    pub rms_slope: f64,
    /// ḡ from the spectrum, √(Σ_q |q|² |h_q|² / N²) (Nayak's m2 = ḡ²/2); NaN if any height is
    /// undefined.
    pub rms_slope_spectral: f64,
    /// ḡ from forward differences ([`rms_slope_fd`]); NaN if a height it uses is undefined.
    pub rms_slope_fd: f64,
    /// Hurst exponent H from the PSD's log-log slope −2(H+1) ([`hurst_from_psd`]); None when the
    /// fit is not meaningful (too few bins, or a value outside [0, 1]: see `hurst_warning`).
    pub hurst: Option<f64>,
    /// Smallest bin q of the Hurst fit, in radians per `unit`; None without a fit.
    pub fit_q_min: Option<f64>,
    /// Largest bin q of the Hurst fit, in radians per `unit`; None without a fit.
    pub fit_q_max: Option<f64>,
    /// Why `hurst` was left empty although a fit was made (an H outside [0, 1]), for standard
    /// error; None otherwise.
    pub hurst_warning: Option<String>,
}

/// One `surface-stats` row (contract columns first): [`SurfaceStats`] flattened, with the
/// non-finite slopes empty.
#[derive(Default, serde::Serialize)]
pub struct SurfaceStatsRow<'a> {
    /// Grid columns ([`SurfaceStats::nx`]).
    pub nx: usize,
    /// Grid rows ([`SurfaceStats::ny`]).
    pub ny: usize,
    /// Column spacing, in `unit`.
    pub dx: f64,
    /// Row spacing, in `unit`.
    pub dy: f64,
    /// Length unit of heights and spacings.
    pub unit: &'a str,
    /// Whether the field is periodic.
    pub periodic: bool,
    /// rms height ℓ about the mean, in `unit` ([`Moments::rms`]); empty where not finite
    /// (every point undefined).
    pub rms_height: Option<f64>,
    /// Mean height, in `unit`; empty where not finite.
    pub mean_height: Option<f64>,
    /// rms gradient ḡ ([`SurfaceStats::rms_slope`]); empty where not finite.
    pub rms_slope: Option<f64>,
    /// Spectral ḡ; empty where not finite (undefined heights).
    pub rms_slope_spectral: Option<f64>,
    /// Finite-difference ḡ; empty where not finite.
    pub rms_slope_fd: Option<f64>,
    /// Skewness of the heights (dimensionless); empty where not finite.
    pub skewness: Option<f64>,
    /// Excess kurtosis of the heights (0 for a Gaussian); empty where not finite.
    pub excess_kurtosis: Option<f64>,
    /// Number of undefined (non-finite) heights.
    pub undefined_points: usize,
    /// Hurst exponent H; empty when the fit is not meaningful.
    pub hurst: Option<f64>,
    /// Smallest q of the Hurst fit, in radians per `unit`.
    pub hurst_fit_q_min: Option<f64>,
    /// Largest q of the Hurst fit, in radians per `unit`.
    pub hurst_fit_q_max: Option<f64>,
}

impl SurfaceStats {
    /// The statistics of `field`, with the Hurst exponent fitted to `psd` (its
    /// [`radial_psd`]; None leaves H and its band empty). The fit is confined to the band
    /// q_l..q_s that generated the field when its provenance records one.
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

    /// The `surface-stats` CSV row of these statistics.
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
            rms_height: finite(m.rms),
            mean_height: finite(m.mean),
            rms_slope: finite(self.rms_slope),
            rms_slope_spectral: finite(self.rms_slope_spectral),
            rms_slope_fd: finite(self.rms_slope_fd),
            skewness: finite(m.skewness),
            excess_kurtosis: finite(m.excess_kurtosis),
            undefined_points: m.undefined,
            hurst: self.hurst,
            hurst_fit_q_min: self.fit_q_min,
            hurst_fit_q_max: self.fit_q_max,
        }
    }
}
