//! Line noise: scan lines that differ from each other by more than offsets. An AFM records each
//! line with its own noise (feedback, drift, vibration), which the feedback's own filtering
//! smooths along the line but which is independent from line to line; after the offsets are
//! removed ([`crate::align`]) it is left as roughness across the lines at the pixel scale that
//! the surface does not have along them.
//!
//! The measure: along a line, the mean |Δ − median Δ| of the steps between neighbours (the
//! median removes the line's tilt); across the lines, the same of the differences between a line
//! and the line before (the median removes their offset and a tilt across the lines), each per
//! unit length of its spacing. On an isotropic surface the two agree; their ratio, across over
//! along, is the line-noise ratio.

use crate::align::{ScanAxis, MIN_LINES};
use ndarray::{Array2, ArrayView1, ArrayView2};

/// The line-noise ratio above which [`line_noise_warning`] warns: 3. The generated surfaces of
/// the figures give 0.96 – 0.99, the measured fixtures up to 2.6 (topostats.jpk, an AFM scan of
/// a flat mica substrate), di-3.di with smooth line noise (a moving average of 25 points) of 8
/// times its median step in rms added 3.7
/// (docs/measured-surfaces.md gives the values).
pub const LINE_NOISE_LIMIT: f64 = 3.0;

/// Mean |v − median(v)| over the finite values of `v`, as (sum, count).
fn deviation(v: impl Iterator<Item = f64>) -> (f64, usize) {
    let mut d: Vec<f64> = v.filter(|x| x.is_finite()).collect();
    if d.is_empty() {
        return (0.0, 0);
    }
    d.sort_unstable_by(f64::total_cmp);
    let m = d.len() / 2;
    let med = if d.len() % 2 == 1 { d[m] } else { 0.5 * (d[m - 1] + d[m]) };
    (d.iter().map(|x| (x - med).abs()).sum(), d.len())
}

fn lines(h: &Array2<f64>, axis: ScanAxis) -> ArrayView2<'_, f64> {
    match axis {
        ScanAxis::X => h.view(),
        ScanAxis::Y => h.view().reversed_axes(),
    }
}

/// The line-noise ratio of `h` (spacings `dx`, `dy`) with its scan lines along `axis` (module
/// documentation); None for fewer than [`MIN_LINES`] lines or points a line, or a map without
/// steps along its lines.
pub fn line_noise_ratio(h: &Array2<f64>, axis: ScanAxis, dx: f64, dy: f64) -> Option<f64> {
    let l = lines(h, axis);
    let (nl, n) = l.dim();
    if nl < MIN_LINES || n < MIN_LINES {
        return None;
    }
    let (d_along, d_across) = match axis {
        ScanAxis::X => (dx, dy),
        ScanAxis::Y => (dy, dx),
    };
    let steps =
        |r: ArrayView1<'_, f64>| r.windows(2).into_iter().map(|w| w[1] - w[0]).collect::<Vec<_>>();
    let add = |a: (f64, usize), b: (f64, usize)| (a.0 + b.0, a.1 + b.1);
    let along = l.rows().into_iter().map(|r| deviation(steps(r).into_iter())).fold((0.0, 0), add);
    let across = (1..nl)
        .map(|k| deviation(l.row(k).iter().zip(l.row(k - 1)).map(|(a, b)| a - b)))
        .fold((0.0, 0), add);
    if along.1 == 0 || across.1 == 0 || along.0 == 0.0 {
        return None;
    }
    Some((across.0 / across.1 as f64 / d_across) / (along.0 / along.1 as f64 / d_along))
}

/// The one-line warning (without the tool's prefix) for a map whose [`line_noise_ratio`] along
/// `axis` exceeds [`LINE_NOISE_LIMIT`], naming the ratio and the fix; None otherwise.
pub fn line_noise_warning(h: &Array2<f64>, axis: ScanAxis, dx: f64, dy: f64) -> Option<String> {
    let r = line_noise_ratio(h, axis, dx, dy)?;
    (r > LINE_NOISE_LIMIT).then(|| {
        format!(
            "line noise along {}: the pixel-scale roughness across the scan lines is {r:.1} times \
             that along them (above {LINE_NOISE_LIMIT}), beyond their offsets: the lines differ by \
             noise at scales the tip cannot resolve; import-surface --tip-radius R --reliable-only \
             filters at the reliability cutoff (or --lowpass LAMBDA below a wavelength)",
            axis.name()
        )
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A ramp (no roughness at all) has no ratio. Lines that carry a sinusoid of alternating
    /// sign, smooth along them, differ by up to twice its amplitude across: the ratio along x
    /// lies far above the limit, along y (the same map read the other way) below 1.
    #[test]
    fn ratio_of_hand_made_maps() {
        let ramp = Array2::from_shape_fn((20, 20), |(y, x)| x as f64 + 2.0 * y as f64);
        assert_eq!(line_noise_ratio(&ramp, ScanAxis::X, 1.0, 1.0), None);
        let h = Array2::from_shape_fn((20, 42), |(y, x)| {
            let sign = if y % 2 == 0 { 1.0 } else { -1.0 };
            0.1 * (x % 2) as f64 + sign * (2.0 * std::f64::consts::PI * x as f64 / 42.0).sin()
        });
        let r = line_noise_ratio(&h, ScanAxis::X, 1.0, 1.0).unwrap();
        assert!(r > 2.0 * LINE_NOISE_LIMIT, "{r}");
        assert!(line_noise_warning(&h, ScanAxis::X, 1.0, 1.0).is_some());
        assert!(line_noise_ratio(&h, ScanAxis::Y, 1.0, 1.0).unwrap() < 1.0);
        assert!(line_noise_warning(&h, ScanAxis::Y, 1.0, 1.0).is_none());
    }
}
