//! Self-affine random surfaces by Fourier filtering (paper Eq. 2).
//!
//! White Gaussian noise is drawn in real space, transformed, multiplied by the square root of the
//! target spectrum ⟨|h̃(q)|²⟩ ∝ (q_s/q)^{2H+2} for q_l ≤ |q| ≤ q_s (zero elsewhere) and
//! transformed back. This gives complex Gaussian amplitudes with Hermitian symmetry (a real field)
//! and exactly zero power outside the band. The field is then scaled so that its spectral rms
//! gradient (the gradient of the Fourier interpolant, which is exact for a band-limited field) or
//! its rms height takes the asked value.
//!
//! Noise row y is drawn from ChaCha20 seeded with the seed, stream y: the same seed gives the
//! same surface bit for bit whatever the number of threads.

use crate::error::{Error, Result};
use crate::fft::{signed_mode, Fft2};
use ndarray::Array2;
use rand::SeedableRng;
use rand_chacha::ChaCha20Rng;
use rand_distr::{Distribution, StandardNormal};
use rayon::prelude::*;
use rustfft::num_complex::Complex64;

/// How to fix the amplitude of the surface.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Normalisation {
    /// rms of |∇h| (spectral gradient), dimensionless.
    RmsSlope(f64),
    /// rms height, in the unit of the grid spacing.
    RmsHeight(f64),
}

/// The arguments that define a generated surface (lattice units, a = 1, periodic): the same
/// spec gives the same surface bit for bit.
#[derive(Clone, Debug)]
pub struct SurfaceSpec {
    /// Columns N_x (at least 4); L_x = N_x a.
    pub nx: usize,
    /// Rows N_y (at least 4).
    pub ny: usize,
    /// Hurst (roughness) exponent H in [0, 1] of the spectrum (q_s/q)^{2H+2}.
    pub hurst: f64,
    /// Long-wavelength cut-off q_l as a mode number in units of 2π/L_x.
    pub ql: f64,
    /// Short-wavelength cut-off q_s as a mode number in units of 2π/L_x.
    pub qs: f64,
    /// The rms gradient or rms height the surface is scaled to (paper: rms slope 0.031).
    pub normalisation: Normalisation,
    /// Seed of the ChaCha20 noise (`gen-surface --seed`, default 1).
    pub seed: u64,
}

impl SurfaceSpec {
    /// Check the parameters, in the order a user would fix them.
    pub fn validate(&self) -> Result<()> {
        let n = self.nx.min(self.ny);
        if n < 4 {
            return Err(Error::input(format!(
                "grid must be at least 4x4, got {}x{}",
                self.nx, self.ny
            )));
        }
        // Noise, its spectrum and the surface: about 40 bytes per node.
        let nodes = crate::memory::nodes(self.nx, self.ny)?;
        crate::memory::require(nodes as f64 * 40.0, &format!("a {}x{} surface", self.nx, self.ny))?;
        if !(0.0..=1.0).contains(&self.hurst) {
            return Err(Error::input(format!(
                "Hurst exponent must lie in [0, 1], got {}",
                self.hurst
            )));
        }
        if !(self.ql >= 1.0) {
            return Err(Error::input(format!(
                "--ql must be at least 1 (the box's longest wavelength), got {}",
                self.ql
            )));
        }
        if !(self.qs > self.ql) {
            return Err(Error::input(format!(
                "--qs must exceed --ql, got ql = {}, qs = {}",
                self.ql, self.qs
            )));
        }
        // q in units of 2π/Lx; along y the mode number m corresponds to m·Lx/Ly.
        let q_nyquist =
            (self.nx as f64 / 2.0).min(self.ny as f64 / 2.0 * self.nx as f64 / self.ny as f64);
        if self.qs > q_nyquist {
            return Err(Error::input(format!(
                "--qs = {} exceeds the Nyquist mode N/2 = {} of this grid",
                self.qs, q_nyquist
            )));
        }
        match self.normalisation {
            Normalisation::RmsSlope(g) | Normalisation::RmsHeight(g)
                if !(g > 0.0 && g.is_finite()) =>
            {
                Err(Error::input(format!(
                    "the rms slope or height must be positive and finite, got {g}"
                )))
            }
            _ => Ok(()),
        }
    }
}

/// |q| in units of 2π/L_x of spectrum entry (y, kx) on an (ny, nx) grid.
pub fn mode_magnitude(kx: usize, y: usize, nx: usize, ny: usize) -> f64 {
    let my = signed_mode(y, ny) as f64 * nx as f64 / ny as f64;
    ((kx * kx) as f64 + my * my).sqrt()
}

/// Whether (y, kx) lies on a Nyquist line, where the spectral derivative of a real field is not
/// defined; such modes are left empty.
fn on_nyquist_line(kx: usize, y: usize, nx: usize, ny: usize) -> bool {
    (nx % 2 == 0 && kx == nx / 2) || (ny % 2 == 0 && y == ny / 2)
}

/// Real-space white noise, row y from ChaCha20 stream y.
fn white_noise(nx: usize, ny: usize, seed: u64) -> Vec<f64> {
    let mut noise = vec![0.0; nx * ny];
    noise.par_chunks_mut(nx).enumerate().for_each(|(y, row)| {
        let mut rng = ChaCha20Rng::seed_from_u64(seed);
        rng.set_stream(y as u64);
        for v in row.iter_mut() {
            *v = StandardNormal.sample(&mut rng);
        }
    });
    noise
}

/// Mean of |∇h|² over the grid from a half spectrum of h (unnormalised DFT), grid spacing
/// (dx, dy). Parseval: Σ_r |∇h|² = (1/N) Σ_q |q|²|H_q|².
pub fn spectral_mean_square_gradient(fft: &Fft2, spec: &[Complex64], dx: f64, dy: f64) -> f64 {
    let (nx, ny, nkx) = (fft.nx, fft.ny, fft.nkx);
    let (lx, ly) = (nx as f64 * dx, ny as f64 * dy);
    let sum: f64 = spec
        .par_chunks(nkx)
        .enumerate()
        .map(|(y, row)| {
            if ny % 2 == 0 && y == ny / 2 {
                return 0.0;
            }
            let qy = 2.0 * std::f64::consts::PI * signed_mode(y, ny) as f64 / ly;
            row.iter()
                .enumerate()
                .filter(|(kx, _)| !(nx % 2 == 0 && *kx == nx / 2))
                .map(|(kx, z)| {
                    let qx = 2.0 * std::f64::consts::PI * kx as f64 / lx;
                    fft.hermitian_weight(kx) * (qx * qx + qy * qy) * z.norm_sqr()
                })
                .sum::<f64>()
        })
        .sum();
    let n = (nx * ny) as f64;
    sum / (n * n)
}

/// Generate the surface, in lattice units (a = 1), shape (ny, nx).
pub fn generate(spec: &SurfaceSpec) -> Result<Array2<f64>> {
    spec.validate()?;
    let (nx, ny) = (spec.nx, spec.ny);
    let fft = Fft2::cached(ny, nx);
    let noise = white_noise(nx, ny, spec.seed);
    let mut h_q = vec![Complex64::new(0.0, 0.0); fft.spectrum_len()];
    fft.forward(&noise, &mut h_q);
    drop(noise);
    let exponent = spec.hurst + 1.0;
    let (ql, qs) = (spec.ql, spec.qs);
    h_q.par_chunks_mut(fft.nkx).enumerate().for_each(|(y, row)| {
        for (kx, z) in row.iter_mut().enumerate() {
            let q = mode_magnitude(kx, y, nx, ny);
            let inside = q >= ql && q <= qs && !on_nyquist_line(kx, y, nx, ny);
            *z *= if inside { (qs / q).powf(exponent) } else { 0.0 };
        }
    });
    let scale = match spec.normalisation {
        Normalisation::RmsSlope(g) => {
            g / spectral_mean_square_gradient(&fft, &h_q, 1.0, 1.0).sqrt()
        }
        Normalisation::RmsHeight(hr) => {
            let n = (nx * ny) as f64;
            let ms: f64 = h_q
                .chunks(fft.nkx)
                .map(|row| {
                    row.iter()
                        .enumerate()
                        .map(|(kx, z)| fft.hermitian_weight(kx) * z.norm_sqr())
                        .sum::<f64>()
                })
                .sum::<f64>()
                / (n * n);
            hr / ms.sqrt()
        }
    };
    if !scale.is_finite() {
        return Err(Error::input("the band ql..qs holds no Fourier mode on this grid; widen it"));
    }
    h_q.par_iter_mut().for_each(|z| *z *= scale);
    let mut h = vec![0.0; nx * ny];
    fft.inverse(&mut h_q, &mut h);
    Array2::from_shape_vec((ny, nx), h).map_err(|e| Error::Failed(e.to_string()))
}
