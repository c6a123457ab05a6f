//! Scan-line alignment and the detection of scan-line offsets (gfmd_import::align).

use gfmd_import::align::{
    align_rows, line_offset_ratio, offset_warning, RowAlign, ScanAxis, OFFSET_RATIO_LIMIT,
};
use ndarray::Array2;
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use std::f64::consts::PI;

const N: usize = 128;

/// A rough surface whose line-to-line differences have median zero along x: odd harmonics
/// sin(m θ + φ_m(y)) of x only, so that the differences between two rows change sign under
/// θ → θ + π (half a row further) and their distribution over a row is symmetric about 0.
/// The phases change from row to row, so the surface is two-dimensional, not a ridge pattern.
fn median_aligned() -> Array2<f64> {
    let mut rng = ChaCha8Rng::seed_from_u64(7);
    let modes: Vec<(f64, f64, f64, f64)> = (0..12)
        .map(|j| {
            let m = (2 * j + 1) as f64;
            (m, m.powf(-1.3), rng.random_range(0.0..2.0 * PI), rng.random_range(-0.3..0.3))
        })
        .collect();
    Array2::from_shape_fn((N, N), |(y, x)| {
        let theta = 2.0 * PI * x as f64 / N as f64;
        modes.iter().map(|(m, a, p, k)| a * (m * theta + p + k * y as f64).sin()).sum()
    })
}

/// A generic random rough surface (no symmetry): white noise smoothed along both axes.
fn rough(seed: u64) -> Array2<f64> {
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let noise = Array2::from_shape_fn((N, N), |_| rng.random_range(-1.0..1.0));
    Array2::from_shape_fn((N, N), |(y, x)| {
        let mut s = 0.0;
        for dy in 0..4 {
            for dx in 0..4 {
                s += noise[[(y + dy) % N, (x + dx) % N]];
            }
        }
        s / 4.0
    })
}

/// Offsets per row, as a drifting feedback adds them: a random walk plus independent jumps,
/// large against the surface's own steps.
fn offsets(seed: u64) -> Vec<f64> {
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let mut walk = 0.0;
    (0..N)
        .map(|_| {
            walk += rng.random_range(-0.5..0.5);
            walk + rng.random_range(-3.0..3.0)
        })
        .collect()
}

fn with_offsets(s: &Array2<f64>, o: &[f64], axis: ScanAxis) -> Array2<f64> {
    Array2::from_shape_fn(s.dim(), |(y, x)| {
        s[[y, x]]
            + match axis {
                ScanAxis::X => o[y],
                ScanAxis::Y => o[x],
            }
    })
}

fn max_diff(a: &Array2<f64>, b: &Array2<f64>) -> f64 {
    a.iter().zip(b).map(|(p, q)| (p - q).abs()).fold(0.0, f64::max)
}

fn mean(a: &Array2<f64>) -> f64 {
    a.iter().sum::<f64>() / a.len() as f64
}

#[test]
fn the_test_surface_is_aligned_by_every_method() {
    let s = median_aligned();
    for k in 1..N {
        let mut d: Vec<f64> = (0..N).map(|i| s[[k, i]] - s[[k - 1, i]]).collect();
        d.sort_by(f64::total_cmp);
        assert!((0.5 * (d[N / 2 - 1] + d[N / 2])).abs() < 1e-14, "row {k}");
        // The rows differ: not a surface of x alone.
        assert!(d[N - 1] > 0.05, "row {k} repeats the one before");
    }
}

#[test]
fn median_alignment_restores_a_surface_with_row_offsets_to_1e12() {
    let s = median_aligned();
    for axis in [ScanAxis::X, ScanAxis::Y] {
        let s = if axis == ScanAxis::X { s.clone() } else { s.t().to_owned() };
        let o = offsets(3);
        let mut h = with_offsets(&s, &o, axis);
        let before = max_diff(&h, &s);
        assert!(before > 1.0);
        let subtracted = align_rows(&mut h, axis, RowAlign::Median).unwrap();
        // Mean-preserving: what remains of the offsets is their mean.
        let o_mean = o.iter().sum::<f64>() / N as f64;
        let restored = s.mapv(|v| v + o_mean);
        assert!(max_diff(&h, &restored) < 1e-12, "{axis:?}: {:e}", max_diff(&h, &restored));
        for (k, c) in subtracted.iter().enumerate() {
            assert!((c - (o[k] - o_mean)).abs() < 1e-12, "{axis:?}: line {k}");
        }
    }
}

#[test]
fn a_surface_without_offsets_is_unchanged_to_rounding() {
    let s = median_aligned();
    for method in [RowAlign::Median, RowAlign::Mean] {
        let mut h = s.clone();
        align_rows(&mut h, ScanAxis::X, method).unwrap();
        assert!(max_diff(&h, &s) < 1e-12, "{method:?}: {:e}", max_diff(&h, &s));
    }
}

#[test]
fn on_any_surface_alignment_removes_exactly_the_offsets() {
    // The surface's own row-to-row medians are removed too, whether offsets were added or not:
    // aligning s + offsets gives what aligning s gives, up to a constant.
    for seed in 1..4 {
        let s = rough(seed);
        let o = offsets(10 + seed);
        for axis in [ScanAxis::X, ScanAxis::Y] {
            for method in [RowAlign::Median, RowAlign::Mean, RowAlign::Poly(0)] {
                let (mut a, mut b) = (s.clone(), with_offsets(&s, &o, axis));
                align_rows(&mut a, axis, method).unwrap();
                align_rows(&mut b, axis, method).unwrap();
                let shift = mean(&b) - mean(&a);
                let d = max_diff(&b.mapv(|v| v - shift), &a);
                assert!(d < 1e-12, "seed {seed} {axis:?} {method:?}: {d:e}");
            }
        }
    }
}

#[test]
fn polynomial_alignment_removes_only_per_line_tilts() {
    let s = rough(5);
    let mut rng = ChaCha8Rng::seed_from_u64(9);
    let tilts: Vec<(f64, f64)> =
        (0..N).map(|_| (rng.random_range(-3.0..3.0), rng.random_range(-0.05..0.05))).collect();
    let tilted =
        Array2::from_shape_fn((N, N), |(y, x)| s[[y, x]] + tilts[y].0 + tilts[y].1 * x as f64);
    let (mut a, mut b) = (s.clone(), tilted.clone());
    align_rows(&mut a, ScanAxis::X, RowAlign::Poly(1)).unwrap();
    align_rows(&mut b, ScanAxis::X, RowAlign::Poly(1)).unwrap();
    assert!((mean(&b) - mean(&tilted)).abs() < 1e-12);
    let shift = mean(&b) - mean(&a);
    assert!(max_diff(&b.mapv(|v| v - shift), &a) < 1e-12);
    // Median alignment cannot remove the tilts; the degree is checked.
    assert!(align_rows(&mut b, ScanAxis::X, RowAlign::Poly(6)).is_err());
}

#[test]
fn undefined_points_are_left_out_of_alignment() {
    let s = median_aligned();
    let o = offsets(4);
    // Scattered points undefined: they stay so, and the offsets still go.
    let mut scattered = with_offsets(&s, &o, ScanAxis::X);
    for k in 0..200 {
        scattered[[(k * 37) % N, (k * 53) % N]] = f64::NAN;
    }
    let nan_before: Vec<bool> = scattered.iter().map(|v| v.is_nan()).collect();
    align_rows(&mut scattered, ScanAxis::X, RowAlign::Median).unwrap();
    let nan_after: Vec<bool> = scattered.iter().map(|v| v.is_nan()).collect();
    assert_eq!(nan_before, nan_after);
    assert!(line_offset_ratio(&scattered, ScanAxis::X).unwrap() < 1.0);
    // Nothing defined at all: nothing to do, no panic.
    let mut empty = Array2::from_elem((4, 4), f64::NAN);
    assert!(align_rows(&mut empty, ScanAxis::Y, RowAlign::Median).is_ok());
    assert!(line_offset_ratio(&empty, ScanAxis::X).is_none());
}

/// The spread (max − min) of `h − s` over the points where `h` is defined.
fn spread_of_difference(h: &Array2<f64>, s: &Array2<f64>) -> f64 {
    let d: Vec<f64> = h.iter().zip(s).filter(|(a, _)| a.is_finite()).map(|(a, b)| a - b).collect();
    d.iter().fold(f64::NEG_INFINITY, |a, &b| a.max(b))
        - d.iter().fold(f64::INFINITY, |a, &b| a.min(b))
}

#[test]
fn undefined_lines_between_offset_blocks_are_bridged() {
    // The surface's differences between any two rows have median zero (odd harmonics of x), so
    // comparing a line with the last defined one restores the whole map up to one constant.
    let s = median_aligned();
    let o = offsets(4);
    for undefined in [&[40][..], &[40, 41, 42], &[0, 1, 90]] {
        for method in [RowAlign::Median, RowAlign::Mean] {
            let mut h = with_offsets(&s, &o, ScanAxis::X);
            for &y in undefined {
                h.row_mut(y).fill(f64::NAN);
            }
            let removed = align_rows(&mut h, ScanAxis::X, method).unwrap();
            let spread = spread_of_difference(&h, &s);
            assert!(spread < 1e-12, "{undefined:?} {method:?}: {spread:e}");
            // What is reported removed is what was: the offset, less the mean over the defined
            // lines, on every defined line; nothing on an undefined one.
            let defined: Vec<usize> = (0..N).filter(|y| !undefined.contains(y)).collect();
            let o_mean = defined.iter().map(|&y| o[y]).sum::<f64>() / defined.len() as f64;
            for y in 0..N {
                let want = if undefined.contains(&y) { 0.0 } else { o[y] - o_mean };
                assert!((removed[y] - want).abs() < 1e-12, "{undefined:?} {method:?} line {y}");
            }
        }
    }
}

#[test]
fn a_polynomial_with_a_coefficient_for_every_point_of_a_line_is_refused() {
    let mut rng = ChaCha8Rng::seed_from_u64(11);
    for points in 1..=8 {
        for degree in 0..=5 {
            let original = Array2::from_shape_fn((6, points), |_| rng.random_range(-1.0..1.0));
            let mut h = original.clone();
            let result = align_rows(&mut h, ScanAxis::X, RowAlign::Poly(degree));
            if degree + 1 >= points {
                let e = result.expect_err(&format!("degree {degree}, {points} points")).to_string();
                assert!(e.contains("constant"), "{e}");
                assert_eq!(h, original, "a refused alignment changes nothing");
            } else {
                result.unwrap();
                // Something of each line is left beyond its fit.
                for line in h.rows() {
                    let spread = line.iter().fold(f64::NEG_INFINITY, |a, &b| a.max(b))
                        - line.iter().fold(f64::INFINITY, |a, &b| a.min(b));
                    assert!(spread > 1e-6, "degree {degree}, {points} points: {spread:e}");
                }
            }
        }
    }
}

#[test]
fn lines_of_one_point_are_refused_by_every_method() {
    let column = Array2::from_shape_fn((N, 1), |(y, _)| (y as f64).sin());
    for method in [RowAlign::Median, RowAlign::Mean, RowAlign::Poly(0)] {
        let mut h = column.clone();
        let e = align_rows(&mut h, ScanAxis::X, method).unwrap_err().to_string();
        assert!(e.contains("one point"), "{method:?}: {e}");
        assert_eq!(h, column);
        // The same map scanned along y has one line of N points: median and mean leave it be.
        let mut h = column.clone();
        if method != RowAlign::Poly(0) {
            align_rows(&mut h, ScanAxis::Y, method).unwrap();
            assert_eq!(h, column, "{method:?}");
        }
        let mut row = column.t().to_owned();
        assert!(align_rows(&mut row, ScanAxis::Y, method).is_err(), "{method:?}");
    }
}

#[test]
fn the_warning_fires_only_on_row_offsets() {
    let s = median_aligned();
    let h = with_offsets(&s, &offsets(3), ScanAxis::X);
    let r = line_offset_ratio(&h, ScanAxis::X).unwrap();
    assert!(r > 4.0 * OFFSET_RATIO_LIMIT, "{r}");
    let w = offset_warning(&h, ScanAxis::X).expect("a warning");
    assert!(w.contains(&format!("{r:.1} times")) && w.contains("--align-rows median"), "{w}");
    // Offsets along the rows are not offsets between columns.
    assert!(offset_warning(&h, ScanAxis::Y).is_none());
    let hy = with_offsets(&s.t().to_owned(), &offsets(3), ScanAxis::Y);
    assert!(offset_warning(&hy, ScanAxis::Y).unwrap().contains("--scan-axis y"));
    for clean in [s.clone(), rough(1), rough(2)] {
        for axis in [ScanAxis::X, ScanAxis::Y] {
            let r = line_offset_ratio(&clean, axis).unwrap();
            assert!(r < 3.0, "{axis:?}: {r}");
            assert!(offset_warning(&clean, axis).is_none());
        }
    }
    // A tilt across the lines is a trend, not offsets.
    let tilted = Array2::from_shape_fn((N, N), |(y, x)| s[[y, x]] + 0.5 * y as f64);
    assert!(offset_warning(&tilted, ScanAxis::X).is_none());
    // After alignment the offsets are gone.
    let mut aligned = h.clone();
    align_rows(&mut aligned, ScanAxis::X, RowAlign::Median).unwrap();
    assert!(line_offset_ratio(&aligned, ScanAxis::X).unwrap() < 1e-9);
    // Too small a map to judge.
    assert!(line_offset_ratio(&Array2::zeros((8, 100)), ScanAxis::X).is_none());
}

/// Flat lines offset from each other (a quantised AFM map of a flat substrate): the ratio is
/// infinite, and the warning says so in words rather than as "inf times".
#[test]
fn flat_offset_lines_are_warned_of_in_words() {
    let offset = offsets(3);
    let h = Array2::from_shape_fn((N, N), |(y, _)| offset[y]);
    assert_eq!(line_offset_ratio(&h, ScanAxis::X), Some(f64::INFINITY));
    let w = offset_warning(&h, ScanAxis::X).expect("a warning");
    assert!(!w.contains("inf") && w.contains("median step within a line is"), "{w}");
}
