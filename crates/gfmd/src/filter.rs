//! A low-pass filter of a height field in Fourier space: every wavelength below λ removed, every
//! one above it kept unchanged.
//!
//! The filter is sharp (a circular top-hat in q: a mode is kept when |q| ≤ 2π/λ, else set to
//! zero). A sharp filter passes the band it keeps exactly, so the statistics of the scales above
//! λ (rms slope, curvature, the contact they carry) are those of the measurement, and λ is the
//! one length that says what was removed; this is the filter contact.engineering applies at a
//! reliability cutoff. Its price is ringing (Gibbs oscillations) at wavelengths near λ around
//! features sharper than λ, i.e. in the band the filter declares unreliable anyway. A smooth
//! filter (Gaussian, Butterworth) would instead damp part of the kept band and leave part of
//! the removed one.
//!
//! A periodic field is transformed as it is (its Fourier modes are 2π(k/L_x, m/L_y)). A
//! non-periodic one is extended by its mirror images about each edge before the transform: the
//! even extension is continuous, so its periodic repetition has no jumps at the edges, which a
//! sharp filter would turn into ringing across the whole map. The transform of the even
//! extension is the type-II discrete cosine transform, whose modes cos(π k (i + ½) / n) have
//! the wavelengths 2L/k; it is computed from one real FFT of the map's own size per line
//! (Makhoul's reordering), so the filter costs one forward and one inverse transform of the map
//! either way, with no padding.

use crate::error::{Error, Result};
use crate::fft::{signed_mode, Fft2};
use ndarray::Array2;
use rayon::prelude::*;
use realfft::{ComplexToReal, RealFftPlanner, RealToComplex};
use rustfft::num_complex::Complex64;
use std::f64::consts::PI;
use std::sync::Arc;

/// How the field is continued beyond its edges for the transform.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Extension {
    /// The field repeats itself (a generated surface).
    Periodic,
    /// The field is mirrored about each edge (a measured map): the cosine transform.
    Mirror,
}

impl Extension {
    /// The extension of a field that is periodic or not.
    pub fn of(periodic: bool) -> Extension {
        if periodic {
            Extension::Periodic
        } else {
            Extension::Mirror
        }
    }

    /// "periodic" or "mirror", as a sidecar records it.
    pub fn name(self) -> &'static str {
        match self {
            Extension::Periodic => "periodic",
            Extension::Mirror => "mirror",
        }
    }
}

/// The wavelengths a low-pass filter accepts on an nx × ny map of spacings dx, dy: from two
/// pixels of the finer axis (the shortest wavelength the grid holds) to the map's larger size.
pub fn wavelength_range(nx: usize, ny: usize, dx: f64, dy: f64) -> (f64, f64) {
    (2.0 * dx.min(dy), (nx as f64 * dx).max(ny as f64 * dy))
}

/// Remove every wavelength below `wavelength` from `h` (spacings `dx`, `dy`), keeping every
/// longer one unchanged: a sharp circular cut at |q| = 2π/λ (module documentation). Refuses a
/// λ outside [`wavelength_range`] and a map with undefined points.
pub fn lowpass(
    h: &mut Array2<f64>,
    dx: f64,
    dy: f64,
    extension: Extension,
    wavelength: f64,
) -> Result<()> {
    let (ny, nx) = h.dim();
    let (lo, hi) = wavelength_range(nx, ny, dx, dy);
    if !(wavelength >= lo && wavelength <= hi) {
        return Err(Error::input(format!(
            "the low-pass wavelength must lie between two pixels ({lo:e}) and the map's size \
             ({hi:e}), got {wavelength:e}"
        )));
    }
    if nx < 2 || ny < 2 {
        return Err(Error::input(format!("a {nx}x{ny} map is too small to filter")));
    }
    if let Some(n) = Some(h.iter().filter(|v| !v.is_finite()).count()).filter(|n| *n > 0) {
        return Err(Error::input(format!(
            "the low-pass filter needs a map without undefined points ({n} here): fill them first"
        )));
    }
    crate::memory::require_available(
        crate::memory::nodes(nx, ny)? as f64 * 40.0,
        &format!("a low-pass filter of a {nx}x{ny} map"),
    )?;
    // A mode of wavenumbers (u, v) in cycles per length is kept when u² + v² ≤ 1/λ².
    let keep = |u: f64, v: f64| u * u + v * v <= 1.0 / (wavelength * wavelength);
    let (lx, ly) = (nx as f64 * dx, ny as f64 * dy);
    match extension {
        Extension::Periodic => {
            let fft = Fft2::cached(ny, nx);
            let mut spec = vec![Complex64::new(0.0, 0.0); fft.spectrum_len()];
            let data =
                h.as_slice_mut().ok_or_else(|| Error::Failed("map not contiguous".into()))?;
            fft.forward(data, &mut spec);
            for (y, row) in spec.chunks_mut(fft.nkx).enumerate() {
                let v = signed_mode(y, ny) as f64 / ly;
                for (kx, z) in row.iter_mut().enumerate() {
                    if !keep(kx as f64 / lx, v) {
                        *z = Complex64::new(0.0, 0.0);
                    }
                }
            }
            fft.inverse(&mut spec, data);
        }
        Extension::Mirror => {
            // The cosine mode k of a line of length L has the wavelength 2L/k.
            let (rows, cols) = (Dct::new(nx), Dct::new(ny));
            rows.forward_lines(h);
            let mut t = h.t().as_standard_layout().into_owned();
            cols.forward_lines(&mut t);
            for ((kx, ky), z) in t.indexed_iter_mut() {
                if !keep(kx as f64 / (2.0 * lx), ky as f64 / (2.0 * ly)) {
                    *z = 0.0;
                }
            }
            cols.inverse_lines(&mut t);
            h.assign(&t.t());
            rows.inverse_lines(h);
        }
    }
    Ok(())
}

/// The type-II discrete cosine transform of lines of length n, X_k = Σ_i x_i cos(πk(2i+1)/2n),
/// and its inverse, each from one real FFT of length n (Makhoul, IEEE Trans. ASSP 28, 27
/// (1980)): the even samples in order, then the odd ones reversed, transformed, and turned by
/// e^{−iπk/2n}.
struct Dct {
    n: usize,
    r2c: Arc<dyn RealToComplex<f64>>,
    c2r: Arc<dyn ComplexToReal<f64>>,
    /// e^{−iπk/2n} for k = 0 ..= n/2.
    turn: Vec<Complex64>,
}

impl Dct {
    fn new(n: usize) -> Dct {
        let mut planner = RealFftPlanner::<f64>::new();
        let turn = (0..=n / 2).map(|k| Complex64::from_polar(1.0, -PI * k as f64 / (2 * n) as f64));
        Dct {
            n,
            r2c: planner.plan_fft_forward(n),
            c2r: planner.plan_fft_inverse(n),
            turn: turn.collect(),
        }
    }

    /// Every row of `a` (of length n) replaced by its cosine transform.
    fn forward_lines(&self, a: &mut Array2<f64>) {
        let n = self.n;
        let buffers = || (vec![0.0; n], self.r2c.make_output_vec(), self.r2c.make_scratch_vec());
        a.as_slice_mut().expect("standard layout").par_chunks_mut(n).for_each_init(
            buffers,
            |(v, spec, scratch), line| {
                for i in 0..n {
                    v[if i % 2 == 0 { i / 2 } else { n - 1 - i / 2 }] = line[i];
                }
                self.r2c.process_with_scratch(v, spec, scratch).expect("lengths match the plan");
                for (k, x) in line.iter_mut().enumerate() {
                    *x = if k <= n / 2 {
                        (self.turn[k] * spec[k]).re
                    } else {
                        // V_k = conj(V_{n−k}) for a real line, and e^{−iπk/2n} = −i e^{iπ(n−k)/2n}.
                        (Complex64::new(0.0, -1.0) * (self.turn[n - k] * spec[n - k]).conj()).re
                    };
                }
            },
        );
    }

    /// Every row of `a` (cosine coefficients) replaced by the line they transform from:
    /// V_k = e^{iπk/2n} (X_k − i X_{n−k}) (X_n = 0), inverted by one real FFT and unshuffled.
    fn inverse_lines(&self, a: &mut Array2<f64>) {
        let n = self.n;
        let buffers = || (self.c2r.make_input_vec(), vec![0.0; n], self.c2r.make_scratch_vec());
        a.as_slice_mut().expect("standard layout").par_chunks_mut(n).for_each_init(
            buffers,
            |(spec, v, scratch), line| {
                for (k, z) in spec.iter_mut().enumerate() {
                    let back = if k == 0 { 0.0 } else { line[n - k] };
                    *z = self.turn[k].conj() * Complex64::new(line[k], -back);
                }
                // The zero and (even n) Nyquist terms are real: V_{n/2} = √2 X_{n/2}.
                spec[0].im = 0.0;
                if n % 2 == 0 {
                    spec[n / 2].im = 0.0;
                }
                self.c2r.process_with_scratch(spec, v, scratch).expect("lengths match the plan");
                let scale = 1.0 / n as f64;
                for i in 0..n {
                    line[i] = scale * v[if i % 2 == 0 { i / 2 } else { n - 1 - i / 2 }];
                }
            },
        );
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A sum of modes of wavelengths 3.2 to 64 nodes (x and y, oblique ones among them),
    /// filtered at λ = 10: what is left is the sum of the modes longer than 10, to round-off.
    /// Periodic: Fourier modes cos(2π(k x/L_x + m y/L_y) + φ); mirror: the cosine modes
    /// cos(πk(x+½)/n_x) cos(πm(y+½)/n_y), exact modes of the even extension.
    #[test]
    fn the_transfer_function_is_a_sharp_step_at_the_wavelength() {
        let (nx, ny, d, lambda) = (64usize, 48usize, 0.5, 5.0);
        let (lx, ly) = (nx as f64 * d, ny as f64 * d);
        // (k, m, amplitude): wavelengths 1/√((k/L_x)² + (m/L_y)²) of the periodic modes, 2× that
        // of the cosine modes.
        let modes = [
            (1, 0, 1.0),
            (0, 2, 0.7),
            (3, 1, 0.5),
            (5, 5, 0.3),
            (9, 0, 0.2),
            (0, 11, 0.25),
            (14, 9, 0.1),
            (20, 3, 0.4),
        ];
        for ext in [Extension::Periodic, Extension::Mirror] {
            let wave = |k: usize, m: usize, x: usize, y: usize| match ext {
                Extension::Periodic => {
                    (2.0 * PI * (k as f64 * x as f64 / nx as f64 + m as f64 * y as f64 / ny as f64)
                        + 0.3)
                        .cos()
                }
                Extension::Mirror => {
                    (PI * k as f64 * (x as f64 + 0.5) / nx as f64).cos()
                        * (PI * m as f64 * (y as f64 + 0.5) / ny as f64).cos()
                }
            };
            let length = |k: usize, m: usize| {
                let f = if ext == Extension::Periodic { 1.0 } else { 0.5 };
                1.0 / (f * ((k as f64 / lx).powi(2) + (m as f64 / ly).powi(2)).sqrt())
            };
            let sum = |long_only: bool| {
                Array2::from_shape_fn((ny, nx), |(y, x)| {
                    modes
                        .iter()
                        .filter(|(k, m, _)| !long_only || length(*k, *m) > lambda)
                        .map(|(k, m, a)| a * wave(*k, *m, x, y))
                        .sum::<f64>()
                })
            };
            let kept = modes.iter().filter(|(k, m, _)| length(*k, *m) > lambda).count();
            assert!(kept > 1 && kept < modes.len() - 1, "{ext:?}: {kept} modes kept");
            assert!(modes.iter().all(|(k, m, _)| (length(*k, *m) / lambda - 1.0).abs() > 0.05));
            let mut h = sum(false);
            lowpass(&mut h, d, d, ext, lambda).unwrap();
            let want = sum(true);
            let err = h.iter().zip(&want).map(|(a, b)| (a - b).abs()).fold(0.0, f64::max);
            assert!(err < 1e-13, "{ext:?}: {err}");
        }
    }

    /// Wavelengths below two pixels (1 here), beyond the map's size (32), NaN or negative are
    /// refused; two pixels is taken.
    #[test]
    fn wavelengths_out_of_range_are_refused() {
        let mut h = Array2::zeros((16, 32));
        for l in [0.9, 33.0, f64::NAN, -1.0] {
            assert!(lowpass(&mut h, 0.5, 1.0, Extension::Mirror, l).is_err(), "{l}");
        }
        lowpass(&mut h, 0.5, 1.0, Extension::Mirror, 1.0).unwrap();
    }

    #[test]
    fn maps_with_undefined_points_are_refused() {
        let mut h = Array2::zeros((16, 32));
        h[[3, 3]] = f64::NAN;
        assert!(lowpass(&mut h, 0.5, 1.0, Extension::Mirror, 4.0).is_err());
    }

    /// Three lines of `n` values, none of them special.
    fn dct_lines(n: usize) -> Array2<f64> {
        Array2::from_shape_fn((3, n), |(r, i)| ((r * 31 + i * 17) % 11) as f64 - 4.5)
    }

    /// The cosine transform against its definition, for odd and even lengths.
    #[test]
    fn dct_is_its_definition() {
        for n in [2usize, 3, 7, 8, 12] {
            let x = dct_lines(n);
            let mut a = x.clone();
            let dct = Dct::new(n);
            dct.forward_lines(&mut a);
            for r in 0..3 {
                for k in 0..n {
                    let want: f64 = (0..n)
                        .map(|i| {
                            x[[r, i]] * (PI * k as f64 * (2 * i + 1) as f64 / (2 * n) as f64).cos()
                        })
                        .sum();
                    assert!((a[[r, k]] - want).abs() < 1e-12 * n as f64 * 10.0, "n {n} k {k}");
                }
            }
        }
    }

    /// The inverse transform gives the lines back, to round-off.
    #[test]
    fn dct_inverts() {
        for n in [2usize, 3, 7, 8, 12] {
            let x = dct_lines(n);
            let mut a = x.clone();
            let dct = Dct::new(n);
            dct.forward_lines(&mut a);
            dct.inverse_lines(&mut a);
            assert!(a.iter().zip(&x).all(|(p, q)| (p - q).abs() < 1e-13 * 10.0), "n {n}");
        }
    }
}
