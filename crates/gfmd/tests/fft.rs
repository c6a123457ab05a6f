//! The 2D real FFT against a naive DFT, on even, odd and prime sizes.

use gfmd::fft::{Convolver, Fft2};
use rustfft::num_complex::Complex64;
use std::f64::consts::PI;

fn field(ny: usize, nx: usize) -> Vec<f64> {
    // Deterministic, irregular values (no symmetry a wrong transform could hide behind).
    (0..ny * nx)
        .map(|i| ((i as f64 * 0.7543).sin() * 3.1 + (i as f64 * 0.0131).cos()).powi(3))
        .collect()
}

fn naive_dft(f: &[f64], ny: usize, nx: usize, kx: usize, ky: usize) -> Complex64 {
    let mut s = Complex64::new(0.0, 0.0);
    for y in 0..ny {
        for x in 0..nx {
            let phase = -2.0 * PI * ((kx * x) as f64 / nx as f64 + (ky * y) as f64 / ny as f64);
            s += f[y * nx + x] * Complex64::from_polar(1.0, phase);
        }
    }
    s
}

#[test]
fn forward_matches_naive_dft_on_any_size() {
    for &(ny, nx) in &[(8, 8), (6, 10), (9, 15), (7, 13), (17, 4), (1, 5), (5, 1), (32, 31)] {
        let f = field(ny, nx);
        let fft = Fft2::cached(ny, nx);
        let mut spec = vec![Complex64::new(0.0, 0.0); fft.spectrum_len()];
        fft.forward(&f, &mut spec);
        let scale: f64 = f.iter().map(|v| v.abs()).sum();
        for ky in 0..ny {
            for kx in 0..fft.nkx {
                let want = naive_dft(&f, ny, nx, kx, ky);
                let got = spec[ky * fft.nkx + kx];
                // Round-off of an O(N log N) transform: a few ulps of the L1 norm.
                assert!(
                    (got - want).norm() <= 1e-13 * scale,
                    "{ny}x{nx} mode ({ky},{kx}): {got} vs {want}"
                );
            }
        }
    }
}

#[test]
fn inverse_undoes_forward() {
    for &(ny, nx) in &[(8, 8), (9, 15), (7, 13), (64, 48), (33, 64)] {
        let f = field(ny, nx);
        let fft = Fft2::cached(ny, nx);
        let mut spec = vec![Complex64::new(0.0, 0.0); fft.spectrum_len()];
        fft.forward(&f, &mut spec);
        let mut back = vec![0.0; ny * nx];
        fft.inverse(&mut spec, &mut back);
        let err = f.iter().zip(&back).map(|(a, b)| (a - b).abs()).fold(0.0, f64::max);
        assert!(err < 1e-12, "{ny}x{nx}: {err}");
    }
}

/// The fused convolution against a naive circular convolution with the kernel's real-space form.
#[test]
fn periodic_convolution_matches_naive_circular_convolution() {
    let (ny, nx) = (12, 10);
    let f = field(ny, nx);
    // Kernel in Fourier space: an even function of the mode numbers.
    let kernel = |kx: usize, ky: i64| 1.0 / (1.0 + (kx * kx) as f64 + (ky * ky) as f64);
    let mut conv = Convolver::new(ny, nx, ny, nx, kernel);
    let mut out = vec![0.0; ny * nx];
    conv.apply(&f, &mut out);
    // Real-space kernel by a naive inverse DFT of the full spectrum.
    let mut g = vec![0.0; ny * nx];
    for y in 0..ny {
        for x in 0..nx {
            let mut s = 0.0;
            for ky in 0..ny {
                for kx in 0..nx {
                    let kxs = if kx <= nx / 2 { kx } else { nx - kx };
                    let kys = gfmd::fft::signed_mode(ky, ny);
                    let phase =
                        2.0 * PI * ((kx * x) as f64 / nx as f64 + (ky * y) as f64 / ny as f64);
                    s += kernel(kxs, kys) * phase.cos();
                }
            }
            g[y * nx + x] = s / (nx * ny) as f64;
        }
    }
    for y in 0..ny {
        for x in 0..nx {
            let mut s = 0.0;
            for yy in 0..ny {
                for xx in 0..nx {
                    s += g[((y + ny - yy) % ny) * nx + (x + nx - xx) % nx] * f[yy * nx + xx];
                }
            }
            assert!((s - out[y * nx + x]).abs() < 1e-12, "({y},{x}): {s} vs {}", out[y * nx + x]);
        }
    }
}

/// Zero-padded (Hockney) convolution equals the naive linear convolution on the field.
#[test]
fn padded_convolution_is_linear_convolution() {
    let (ny, nx) = (5, 7);
    let f = field(ny, nx);
    let (my, mx) = (2 * ny, 2 * nx);
    // Real-space kernel g(dx, dy) = 1/(1 + dx² + 2 dy²), even under wrap on the padded grid.
    let g = |dx: i64, dy: i64| 1.0 / (1.0 + (dx * dx) as f64 + 2.0 * (dy * dy) as f64);
    let mut gr = vec![0.0; my * mx];
    for y in 0..my {
        for x in 0..mx {
            gr[y * mx + x] = g(gfmd::fft::signed_mode(x, mx), gfmd::fft::signed_mode(y, my));
        }
    }
    let fft = Fft2::cached(my, mx);
    let mut gs = vec![Complex64::new(0.0, 0.0); fft.spectrum_len()];
    fft.forward(&gr, &mut gs);
    let nkx = fft.nkx;
    let mut conv = Convolver::new(ny, nx, my, mx, |kx, ky| {
        gs[(ky.rem_euclid(my as i64) as usize) * nkx + kx].re
    });
    let mut out = vec![0.0; ny * nx];
    conv.apply(&f, &mut out);
    for y in 0..ny {
        for x in 0..nx {
            let mut s = 0.0;
            for yy in 0..ny {
                for xx in 0..nx {
                    s += g(x as i64 - xx as i64, y as i64 - yy as i64) * f[yy * nx + xx];
                }
            }
            assert!((s - out[y * nx + x]).abs() < 1e-11, "({y},{x}): {s} vs {}", out[y * nx + x]);
        }
    }
}

/// The three row-wise thirds of an application give what `apply` gives, and the column pass's
/// Σ f·(K*f), taken from the spectrum, is the sum over the grid (periodic and zero-padded).
#[test]
fn split_application_matches_the_direct_sums() {
    for &(ny, nx, my, mx) in &[(8, 8, 8, 8), (9, 15, 9, 15), (6, 10, 12, 20), (7, 13, 14, 26)] {
        let f = field(ny, nx);
        let kernel = |kx: usize, ky: i64| 1.0 / (1.0 + (kx * kx) as f64 + 0.5 * (ky * ky) as f64);
        let mut conv = Convolver::new(ny, nx, my, mx, kernel);
        let mut direct = vec![0.0; ny * nx];
        conv.apply(&f, &mut direct);
        let mut aux = vec![0.0; ny * nx];
        let rows = conv.forward_rows(&mut aux, |y, aux_row, input| {
            input.copy_from_slice(&f[y * nx..(y + 1) * nx]);
            aux_row.fill(y as f64);
            y
        });
        assert_eq!(rows, (0..ny).collect::<Vec<_>>(), "rows come back in order");
        assert!(
            aux.iter().enumerate().all(|(i, v)| *v == (i / nx) as f64),
            "aux rows were handed over"
        );
        let energy = conv.convolve_columns();
        let (mut a, mut b) = (vec![0.0; ny * nx], vec![0.0; ny * nx]);
        conv.inverse_rows(&mut a, &mut b, |_, a_row, b_row, result| {
            a_row.copy_from_slice(result);
            b_row.fill(1.0);
        });
        let scale: f64 = direct.iter().map(|v| v.abs()).sum();
        for (x, y) in a.iter().zip(&direct) {
            assert!((x - y).abs() <= 1e-14 * scale, "{ny}x{nx} on {my}x{mx}: {x} vs {y}");
        }
        let sum: f64 = f.iter().zip(&direct).map(|(f, u)| f * u).sum();
        assert!(
            (energy - sum).abs() <= 1e-12 * sum.abs(),
            "{ny}x{nx} on {my}x{mx}: energy {energy} vs {sum}"
        );
        // The column pass in two halves: the energy first, the kernel and inverse after.
        conv.forward_rows(&mut aux, |y, _, input| input.copy_from_slice(&f[y * nx..(y + 1) * nx]));
        let early = conv.forward_columns_energy();
        assert!(
            (early - sum).abs() <= 1e-12 * sum.abs(),
            "{ny}x{nx} on {my}x{mx}: energy {early} vs {sum}"
        );
        conv.finish_columns();
        conv.inverse_rows(&mut a, &mut b, |_, a_row, _, result| a_row.copy_from_slice(result));
        for (x, y) in a.iter().zip(&direct) {
            assert!(
                (x - y).abs() <= 1e-14 * scale,
                "split columns, {ny}x{nx} on {my}x{mx}: {x} vs {y}"
            );
        }
    }
}

/// The stiffness applied through the Green's function's convolver (its kernel reweighed by
/// (E'²/4)(q_x² + q_y²)) against the stiffness convolver of its own, on odd and even,
/// non-square grids of unequal spacings; and the energy the pass returns against Σ f·(K*f).
#[test]
fn the_stiffness_through_the_green_function_is_the_stiffness() {
    use gfmd::elastic::{green, stiffness, stiffness_over_green, Grid, Solid};
    for &(ny, nx) in &[(12, 20), (9, 15), (16, 7)] {
        let g = Grid { nx, ny, dx: 0.7, dy: 1.3, periodic: true };
        let f = field(ny, nx);
        let mut expected = vec![0.0; ny * nx];
        let expected_energy = stiffness(g, Solid::half_space(2.5)).apply_energy(&f, &mut expected);
        let mut through = green(g, Solid::half_space(2.5));
        through.forward_rows(&mut vec![0.0; ny * nx], |y, _, input| {
            input.copy_from_slice(&f[y * nx..][..nx])
        });
        let energy = through
            .convolve_columns_reweighed(&stiffness_over_green(g, Solid::half_space(2.5)).unwrap());
        let mut got = vec![0.0; ny * nx];
        through.inverse_into(&mut got);
        let scale = expected.iter().map(|v| v.abs()).fold(0.0, f64::max);
        assert!(scale > 1.0, "a test that cannot fail: the stiffness of this field is {scale}");
        for i in 0..ny * nx {
            assert!(
                (got[i] - expected[i]).abs() < 1e-12 * scale,
                "{ny}×{nx}, node {i}: {} vs {}",
                got[i],
                expected[i]
            );
        }
        assert!(
            (energy - expected_energy).abs() < 1e-12 * expected_energy.abs(),
            "{energy} vs {expected_energy}"
        );
    }
}
