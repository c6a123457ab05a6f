//! Generated surfaces: spectrum, normalisation, Gaussianity, band limits, determinism.

use gfmd::fft::Fft2;
use gfmd::field::{Field, Sidecar};
use gfmd::stats::{hurst_from_psd, moments, radial_psd};
use gfmd::surface::{
    generate, generate_rows, mode_magnitude, spectral_mean_square_gradient, Normalisation,
    SurfaceSpec,
};
use rand::SeedableRng;
use rustfft::num_complex::Complex64;

fn spec(n: usize, hurst: f64, ql: f64, qs: f64, seed: u64) -> SurfaceSpec {
    SurfaceSpec { nx: n, ny: n, hurst, ql, qs, normalisation: Normalisation::RmsSlope(0.031), seed }
}

fn spectrum(h: &ndarray::Array2<f64>) -> (std::sync::Arc<Fft2>, Vec<Complex64>) {
    let fft = Fft2::cached(h.nrows(), h.ncols());
    let mut s = vec![Complex64::new(0.0, 0.0); fft.spectrum_len()];
    fft.forward(h.as_slice().unwrap(), &mut s);
    (fft, s)
}

#[test]
fn psd_slope_recovers_hurst_exponent() {
    for &hurst in &[0.3, 0.8] {
        for seed in 1..=3 {
            let h = generate(&spec(512, hurst, 2.0, 128.0, seed)).unwrap();
            let f = Field::new(h, Sidecar::default());
            let bins = radial_psd(&f, 10).unwrap();
            let (fitted, _, _) = hurst_from_psd(&bins).unwrap();
            let slope_error = 2.0 * (fitted - hurst);
            // The PSD slope −2(H+1) is recovered within ±0.1.
            assert!(slope_error.abs() < 0.1, "H = {hurst}, seed {seed}: fitted {fitted}");
        }
    }
}

#[test]
fn generated_spectrum_is_the_one_asked_for() {
    for &(n, ql, qs) in &[(128usize, 1.0, 16.0), (96, 3.0, 40.0), (64, 1.0, 32.0)] {
        let h = generate(&spec(n, 0.5, ql, qs, 7)).unwrap();
        let (fft, s) = spectrum(&h);
        let g = spectral_mean_square_gradient(&fft, &s, 1.0, 1.0).sqrt();
        assert!((g / 0.031 - 1.0).abs() < 1e-10, "rms slope {g}");
        let max_power = s.iter().map(|z| z.norm_sqr()).fold(0.0, f64::max);
        for (y, row) in s.chunks(fft.nkx).enumerate() {
            for (kx, z) in row.iter().enumerate() {
                let q = mode_magnitude(kx, y, n, n);
                if q < ql || q >= qs {
                    // Round-off of the transforms only.
                    assert!(z.norm_sqr() < 1e-26 * max_power, "power at q = {q}");
                }
            }
        }
        assert!(moments(h.iter()).mean.abs() < 1e-15);
    }
}

#[test]
fn rms_height_normalisation() {
    let mut sp = spec(64, 0.7, 1.0, 20.0, 2);
    sp.normalisation = Normalisation::RmsHeight(2.5);
    let h = generate(&sp).unwrap();
    let m = moments(h.iter());
    assert!((m.rms / 2.5 - 1.0).abs() < 1e-12);
}

#[test]
fn heights_are_gaussian() {
    // Skewness and excess kurtosis of a Gaussian field with M effectively independent modes
    // scatter with standard errors of about sqrt(6/M) and sqrt(24/M); the band 1..64 holds about
    // π·64²/2 ≈ 6400 independent complex modes. Allow four standard errors.
    let h = generate(&spec(256, 0.8, 8.0, 64.0, 11)).unwrap();
    let m = moments(h.iter());
    let modes = std::f64::consts::PI * (64.0f64.powi(2) - 8.0f64.powi(2)) / 2.0;
    assert!(m.skewness.abs() < 4.0 * (6.0 / modes).sqrt(), "skewness {}", m.skewness);
    assert!(
        m.excess_kurtosis.abs() < 4.0 * (24.0 / modes).sqrt(),
        "kurtosis {}",
        m.excess_kurtosis
    );
}

#[test]
fn deterministic_across_thread_counts() {
    let sp = spec(128, 0.3, 1.0, 32.0, 42);
    let one = rayon::ThreadPoolBuilder::new()
        .num_threads(1)
        .build()
        .unwrap()
        .install(|| generate(&sp).unwrap());
    let three = rayon::ThreadPoolBuilder::new()
        .num_threads(3)
        .build()
        .unwrap()
        .install(|| generate(&sp).unwrap());
    assert!(one.iter().zip(three.iter()).all(|(a, b)| a.to_bits() == b.to_bits()));
    let other = generate(&spec(128, 0.3, 1.0, 32.0, 43)).unwrap();
    assert!(one.iter().zip(other.iter()).any(|(a, b)| a != b));
}

#[test]
fn rectangular_grids() {
    let mut sp = spec(0, 0.5, 1.0, 16.0, 5);
    sp.nx = 128;
    sp.ny = 64;
    let h = generate(&sp).unwrap();
    assert_eq!(h.dim(), (64, 128));
    let (fft, s) = spectrum(&h);
    let g = spectral_mean_square_gradient(&fft, &s, 1.0, 1.0).sqrt();
    assert!((g / 0.031 - 1.0).abs() < 1e-10);
}

#[test]
fn impossible_parameters_are_refused() {
    let bad = [
        spec(64, 0.5, 1.0, 33.0, 1), // qs > N/2
        spec(64, 0.5, 8.0, 8.0, 1),  // ql >= qs
        spec(64, 0.5, 0.5, 8.0, 1),  // ql < 1
        spec(64, 1.2, 1.0, 8.0, 1),  // H > 1
        spec(64, -0.1, 1.0, 8.0, 1), // H < 0
        spec(3, 0.5, 1.0, 1.5, 1),   // N < 4
    ];
    for b in &bad {
        assert!(generate(b).is_err(), "{b:?}");
    }
    let mut zero = spec(64, 0.5, 1.0, 8.0, 1);
    zero.normalisation = Normalisation::RmsSlope(0.0);
    assert!(generate(&zero).is_err());
}

/// The Hurst fit of `surface-stats` does not take in a noise floor: confined to the generating
/// band when the provenance gives it, refused (None, with a warning) when the slope says H
/// outside [0, 1]; and heights near f64::MAX do not overflow the moments.
#[test]
fn statistics_of_hostile_surfaces_stay_right() {
    use gfmd::stats::SurfaceStats;
    let h = generate(&spec(256, 0.3, 1.0, 32.0, 4)).unwrap();
    let mut with_band = Sidecar::default();
    with_band.record("gen-surface", serde_json::json!({ "ql": 1.0, "qs": 32.0 }));
    let stats = |h: &ndarray::Array2<f64>, meta: &Sidecar| {
        let f = Field::new(h.clone(), meta.clone());
        let bins = radial_psd(&f, 10).unwrap();
        SurfaceStats::compute(&f, Some(&bins))
    };
    // A float32 copy: rounding noise fills the empty modes beyond q_s.
    let f32_copy = h.mapv(|v| v as f32 as f64);
    let banded = stats(&f32_copy, &with_band);
    assert!((banded.hurst.unwrap() - 0.3).abs() < 0.05, "{:?}", banded.hurst);
    // White noise at 1e-9 of the rms, no provenance: the fit over every populated bin gives an
    // H far outside [0, 1] (4–5 measured), which is refused with a warning.
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(3);
    let rms = (h.iter().map(|v| v * v).sum::<f64>() / h.len() as f64).sqrt();
    let noisy = h.mapv(|v| {
        v + 1e-9
            * rms
            * rand_distr::Distribution::<f64>::sample(&rand_distr::StandardNormal, &mut rng)
    });
    let unbanded = stats(&noisy, &Sidecar::default());
    assert!(unbanded.hurst.is_none() && unbanded.hurst_warning.is_some(), "{:?}", unbanded.hurst);
    assert!((stats(&noisy, &with_band).hurst.unwrap() - 0.3).abs() < 0.05);
    // Heights of 1e300: rms height and slopes finite, in proportion.
    let big = stats(&h.mapv(|v| v * 1e300), &with_band);
    let small = stats(&h, &with_band);
    assert!((big.moments.rms / 1e300 / small.moments.rms - 1.0).abs() < 1e-12);
    assert!((big.rms_slope / 1e300 / small.rms_slope - 1.0).abs() < 1e-12);
}

fn on_threads<T: Send>(threads: usize, f: impl FnOnce() -> T + Send) -> T {
    rayon::ThreadPoolBuilder::new().num_threads(threads).build().unwrap().install(f)
}

/// The same arguments on N_x × N_y and on kN_x × kN_y are one surface: at the shared nodes the
/// finer grid's heights are k times the coarser one's (lattice units; the same in units of L)
/// to rounding, on square and non-square boxes, at q_a/q_s = 2 (q_s on the coarsest grid's
/// Nyquist limit) and beyond, and the same bytes on one and two threads.
#[test]
fn one_surface_at_every_resolution() {
    // Square, wide, tall, odd (q_s at its Nyquist limit 7.5), and 64×98 at q_a/q_s = 2, whose
    // aspect 64/98 rounded first would let the Nyquist row m_y = ±49 into the band.
    let boxes = [
        (128usize, 128usize, 1.0, 32.0),
        (64, 32, 1.0, 32.0),
        (32, 64, 1.0, 16.0),
        (96, 48, 2.0, 20.5),
        (15, 15, 1.0, 7.5),
        (64, 98, 1.0, 32.0),
    ];
    for &(nx, ny, ql, qs) in &boxes {
        let at = |k: usize, threads: usize| {
            let mut sp = spec(0, 0.3, ql, qs, 9);
            (sp.nx, sp.ny) = (k * nx, k * ny);
            on_threads(threads, || generate(&sp).unwrap())
        };
        let coarse = at(1, 1);
        let rms = moments(coarse.iter()).rms;
        for k in [2usize, 4] {
            let fine = at(k, 2);
            assert_eq!(fine.dim(), (k * ny, k * nx));
            let worst = coarse
                .indexed_iter()
                .map(|((i, j), &h)| (fine[[k * i, k * j]] / k as f64 - h).abs())
                .fold(0.0, f64::max);
            assert!(fine.iter().all(|h| h.is_finite()) && rms > 0.0);
            assert!(
                worst < 1e-12 * rms,
                "{nx}x{ny} and k = {k}: worst difference {worst:e}, rms {rms:e}"
            );
            let one = at(k, 1);
            assert!(fine.iter().zip(one.iter()).all(|(a, b)| a.to_bits() == b.to_bits()));
        }
    }
}

/// With --rms-height the finer grid's surface is the same shape, scaled to the asked rms in
/// its own lattice units: one ratio between the two at every shared node.
#[test]
fn rms_height_surfaces_are_one_shape_at_every_resolution() {
    let at = |n: usize| {
        let mut sp = spec(n, 0.8, 1.0, 16.0, 4);
        sp.normalisation = Normalisation::RmsHeight(1.5);
        generate(&sp).unwrap()
    };
    let (coarse, fine) = (at(64), at(128));
    let ratio = fine[[0, 0]] / coarse[[0, 0]];
    for ((i, j), &h) in coarse.indexed_iter() {
        assert!((fine[[2 * i, 2 * j]] - ratio * h).abs() < 1e-12 * 1.5, "({i}, {j})");
    }
    assert!((moments(fine.iter()).rms / 1.5 - 1.0).abs() < 1e-12);
}

/// A band of rows made alone is the same bytes as those rows of the whole surface.
#[test]
fn a_band_of_rows_is_made_alone() {
    let mut sp = spec(0, 0.8, 1.0, 24.0, 3);
    (sp.nx, sp.ny) = (96, 80);
    let whole = generate(&sp).unwrap();
    for rows in [0..1, 7..30, 79..80, 0..80] {
        let band = generate_rows(&sp, rows.clone()).unwrap();
        let expected = whole.slice(ndarray::s![rows.clone(), ..]);
        assert_eq!(band.dim(), expected.dim());
        assert!(
            band.iter().zip(expected.iter()).all(|(a, b)| a.to_bits() == b.to_bits()),
            "{rows:?}"
        );
    }
    assert!(generate_rows(&sp, 5..5).is_err());
    assert!(generate_rows(&sp, 70..81).is_err());
}

/// Two seeds are independent draws: the fields of seeds 1 and 2 do not correlate beyond the
/// scatter of the band's independent modes.
#[test]
fn seeds_are_independent() {
    let a = generate(&spec(256, 0.3, 1.0, 64.0, 1)).unwrap();
    let b = generate(&spec(256, 0.3, 1.0, 64.0, 2)).unwrap();
    let dot: f64 = a.iter().zip(b.iter()).map(|(x, y)| x * y).sum();
    let corr =
        dot / (a.iter().map(|x| x * x).sum::<f64>() * b.iter().map(|x| x * x).sum::<f64>()).sqrt();
    // H = 0.3 puts most of the power in the few longest modes, so two independent surfaces
    // correlate by chance: over the seed pairs (1, 2) … (20, 21) of this grid the correlation
    // has a standard deviation of 0.15 and reaches 0.31; 0.5 is 3.3 standard deviations.
    assert!(corr.abs() < 0.5, "correlation {corr}");
}
