//! Self-affine random surfaces by Fourier filtering (paper Eq. 2).
//!
//! The surface is a Fourier series h(r) = Σ_q c_q e^{iq·r} over the modes of the band
//! q_l ≤ |q| < q_s (mode numbers in units of 2π/L_x), with c_q = z_q (q_s/|q|)^{H+1}: the
//! spectrum ⟨|c_q|²⟩ ∝ (q_s/q)^{2H+2}, exactly zero outside the band. Every complex Gaussian
//! amplitude z_q is drawn from the seed and the mode's own wavevector alone, one draw per mode
//! of the half plane (m_x > 0, or m_x = 0 and m_y > 0), its partner −q the complex conjugate
//! (a real field). The series does not depend on the grid it is sampled on:
//!
//! - the same arguments on N_x × N_y and on kN_x × kN_y give one surface, sampled at two
//!   resolutions: at the shared nodes the heights agree to rounding, in units of L (in lattice
//!   units the finer grid's heights are k times larger, its box being k times longer);
//! - any band of rows is made without the rest of the grid ([`generate_rows`]);
//! - the result is the same bytes on any number of threads.
//!
//! The band is half open so that its modes all lie strictly inside the Nyquist limit of every
//! grid that holds it (q_s ≤ N_x/2): a mode on a Nyquist line would be a cosine on one grid and
//! a full complex mode on a finer one. The series is then scaled so that its rms gradient (of the
//! series itself, exact for a band-limited field) or its rms height takes the asked value.
//!
//! The draw of mode (m_x, m_y): ChaCha20 seeded with the seed, stream m_x, at word position
//! 4·zigzag(m_y) (zigzag: 0, −1, 1, −2, … → 0, 1, 2, 3, …); its two 64-bit words u, v give
//! z = √(−ln u) e^{2πiv} (Box–Muller, E|z|² = 1).

use crate::error::{Error, Result};
use crate::fft::{signed_mode, Fft2};
use ndarray::Array2;
use rand::RngCore;
use rand::SeedableRng;
use rand_chacha::ChaCha20Rng;
use rayon::prelude::*;
use realfft::RealFftPlanner;
use rustfft::num_complex::Complex64;
use rustfft::FftPlanner;
use std::ops::Range;

/// How to fix the amplitude of the surface.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Normalisation {
    /// rms of |∇h| (spectral gradient), dimensionless.
    RmsSlope(f64),
    /// rms height, in the unit of the grid spacing (the same arguments on a k times finer grid
    /// then give the same surface scaled by 1/k in units of L).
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
        crate::memory::nodes(self.nx, self.ny)?;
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
    let qy = mode_qy(signed_mode(y, ny), nx, ny);
    ((kx * kx) as f64 + qy * qy).sqrt()
}

/// q_y = m_y·N_x/N_y in units of 2π/L_x, rounded once, so that a mode has the same q on every
/// grid of the box's shape.
fn mode_qy(my: i64, nx: usize, ny: usize) -> f64 {
    (my * nx as i64) as f64 / ny as f64
}

/// Mean of |∇h|² over the grid from a half spectrum of h (unnormalised DFT), grid spacing
/// (dx, dy). Parseval: Σ_r |∇h|² = (1/N) Σ_q |q|²|H_q|².
pub fn spectral_mean_square_gradient(fft: &Fft2, spec: &[Complex64], dx: f64, dy: f64) -> f64 {
    let (nx, ny, nkx) = (fft.nx, fft.ny, fft.nkx);
    let (lx, ly) = (nx as f64 * dx, ny as f64 * dy);
    let rows: Vec<f64> = spec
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
        .collect();
    let n = (nx * ny) as f64;
    rows.iter().sum::<f64>() / (n * n)
}

/// Position of the signed mode number m in the order 0, −1, 1, −2, 2, … of the draws.
fn zigzag(m: i64) -> u64 {
    if m >= 0 {
        2 * m as u64
    } else {
        (-2 * m - 1) as u64
    }
}

/// A standard complex Gaussian (E|z|² = 1) from two uniform 64-bit words (Box–Muller).
fn complex_gaussian(u: u64, v: u64) -> Complex64 {
    let unit = 1.0 / (1u64 << 53) as f64;
    // u in (0, 1], so that its logarithm is finite.
    let u = ((u >> 11) as f64 + 1.0) * unit;
    let phase = 2.0 * std::f64::consts::PI * (v >> 11) as f64 * unit;
    Complex64::from_polar((-u.ln()).sqrt(), phase)
}

/// The band's modes of one column m_x ≥ 0 of the half plane: (m_y, c_q) before normalisation.
/// On an N_x × N_y grid q = (m_x, m_y·N_x/N_y) in units of 2π/L_x. Column 0 holds only
/// m_y > 0; its m_y < 0 are the conjugates.
struct BandColumn {
    modes: Vec<(i64, Complex64)>,
}

impl BandColumn {
    fn draw(spec: &SurfaceSpec, mx: usize, (nx, ny): (usize, usize)) -> BandColumn {
        let mut rng = ChaCha20Rng::seed_from_u64(spec.seed);
        rng.set_stream(mx as u64);
        let mut modes = Vec::new();
        let qx2 = (mx * mx) as f64;
        // The draws of m_y = 0, −1, 1, −2, … follow one another in the stream, so reading them
        // in that order needs no seeking; |m_y| grows along it, so the band ends the loop.
        for z in 0u64.. {
            let my = if z % 2 == 0 { (z / 2) as i64 } else { -(z.div_ceil(2) as i64) };
            debug_assert_eq!(zigzag(my), z);
            let (u, v) = (rng.next_u64(), rng.next_u64());
            // The Nyquist row |m_y| = N_y/2 never enters.
            let qy = mode_qy(my, nx, ny);
            if qy.abs() >= spec.qs || 2 * my.unsigned_abs() as usize >= ny {
                break;
            }
            let q = (qx2 + qy * qy).sqrt();
            let representative = mx > 0 || my > 0;
            if representative && q >= spec.ql && q < spec.qs {
                let filter = (spec.qs / q).powf(spec.hurst + 1.0);
                modes.push((my, complex_gaussian(u, v) * filter));
            }
        }
        BandColumn { modes }
    }

    /// Σ |c|² and Σ |q|²|c|² over the column's modes and their conjugates.
    fn power(&self, mx: usize, (nx, ny): (usize, usize)) -> (f64, f64) {
        self.modes.iter().fold((0.0, 0.0), |(h2, g2), &(my, c)| {
            let qy = mode_qy(my, nx, ny);
            let q2 = (mx * mx) as f64 + qy * qy;
            (h2 + 2.0 * c.norm_sqr(), g2 + 2.0 * q2 * c.norm_sqr())
        })
    }

    /// The column's inverse transform over y, Σ_{m_y} c e^{2πi m_y y/N_y}, at the rows asked.
    fn rows(
        &self,
        mx: usize,
        ny: usize,
        rows: &Range<usize>,
        fft: &dyn rustfft::Fft<f64>,
    ) -> Vec<Complex64> {
        let mut column = vec![Complex64::new(0.0, 0.0); ny];
        let slot = |my: i64| my.rem_euclid(ny as i64) as usize;
        for &(my, c) in &self.modes {
            column[slot(my)] = c;
            if mx == 0 {
                column[slot(-my)] = c.conj();
            }
        }
        fft.process(&mut column);
        column[rows.clone()].to_vec()
    }
}

/// Generate the surface, in lattice units (a = 1), shape (ny, nx).
pub fn generate(spec: &SurfaceSpec) -> Result<Array2<f64>> {
    generate_rows(spec, 0..spec.ny)
}

/// Rows `rows` of the surface [`generate`] makes, shape (rows.len(), nx), the same bytes as
/// those rows of the whole surface; only the rows asked are held.
pub fn generate_rows(spec: &SurfaceSpec, rows: Range<usize>) -> Result<Array2<f64>> {
    spec.validate()?;
    let (nx, ny) = (spec.nx, spec.ny);
    if rows.start >= rows.end || rows.end > ny {
        return Err(Error::input(format!(
            "rows {}..{} are not a band of the {ny} rows",
            rows.start, rows.end
        )));
    }
    // The rows and their transforms (at most 24 bytes a node), and the band's columns whole.
    crate::memory::require(
        (rows.len() * nx) as f64 * 24.0 + spec.qs.ceil() * ny as f64 * 32.0,
        &if rows.len() == ny {
            format!("a {nx}x{ny} surface")
        } else {
            format!("rows {}..{} of a {nx}x{ny} surface", rows.start, rows.end)
        },
    )?;
    let shape = (nx, ny);
    // Columns m_x < q_s hold the band; q_s ≤ N_x/2 keeps them below the Nyquist column.
    let columns = (0..nx.div_ceil(2)).take_while(|&mx| (mx as f64) < spec.qs).count();
    let band: Vec<BandColumn> =
        (0..columns).into_par_iter().map(|mx| BandColumn::draw(spec, mx, shape)).collect();
    // Summed column by column in order, whatever the threads and the grid.
    let (h2, g2) = band
        .iter()
        .enumerate()
        .map(|(mx, col)| col.power(mx, shape))
        .fold((0.0, 0.0), |(a, b), (h, g)| (a + h, b + g));
    // Heights in lattice units are N_x times those in units of L_x; the gradient is the same in
    // both.
    let two_pi = 2.0 * std::f64::consts::PI;
    let scale = match spec.normalisation {
        Normalisation::RmsSlope(g) => nx as f64 * g / (two_pi * g2.sqrt()),
        Normalisation::RmsHeight(hr) => hr / h2.sqrt(),
    };
    if !(scale.is_finite() && h2 > 0.0) {
        return Err(Error::input("the band ql..qs holds no Fourier mode on this grid; widen it"));
    }
    let column_fft = FftPlanner::<f64>::new().plan_fft_inverse(ny);
    let slab_columns: Vec<Vec<Complex64>> = band
        .par_iter()
        .enumerate()
        .map(|(mx, col)| col.rows(mx, ny, &rows, column_fft.as_ref()))
        .collect();
    drop(band);
    let c2r = RealFftPlanner::<f64>::new().plan_fft_inverse(nx);
    let mut h = Array2::<f64>::zeros((rows.len(), nx));
    let out = h.as_slice_mut().ok_or_else(|| Error::Failed("surface not contiguous".into()))?;
    out.par_chunks_mut(nx).enumerate().for_each_init(
        || (c2r.make_input_vec(), c2r.make_scratch_vec()),
        |(spectrum, scratch), (i, row)| {
            spectrum.fill(Complex64::new(0.0, 0.0));
            for (mx, col) in slab_columns.iter().enumerate() {
                spectrum[mx] = col[i];
            }
            // Column 0 is real by its conjugate pairs; what is left is round-off.
            spectrum[0].im = 0.0;
            // Lengths are right by construction, so realfft cannot fail here.
            let _ = c2r.process_with_scratch(spectrum, row, scratch);
            row.iter_mut().for_each(|v| *v *= scale);
        },
    );
    Ok(h)
}
