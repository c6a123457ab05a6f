//! The scanning-probe reliability cutoff: the length below which a measured map shows the shape
//! of the probe's tip rather than the surface.
//!
//! A rigid spherical tip of radius R follows the surface only where the surface is less sharply
//! curved than the tip: at a peak whose curvature h'' lies below −1/R the tip touches the flanks
//! first and the map records the tip's own cap. The curvature of a rough surface depends on the
//! scale it is measured at, so the criterion picks a scale. The scale-dependent second derivative
//! along x at stencil length λ is the central difference over a stencil of total length λ,
//!
//!   h''(x; λ) = [h(x + λ/2) − 2 h(x) + h(x − λ/2)] / (λ/2)²,
//!
//! with heights between nodes by linear interpolation. The cutoff λ_c is the λ at which the
//! smallest h''(x; λ) over the map equals −f/R, f = [`SAFETY_FACTOR`]: below λ_c the map's peaks
//! are as sharp as, or sharper than, a tip of radius R can report them. This is the definition of
//! Sanner et al., Appl. Surf. Sci. Adv. 7, 100190 (2022), as SurfaceTopography's
//! `scanning_probe_reliability_cutoff` evaluates it: the root is looked for between twice the
//! pixel size and half the map's size (the means of the x and y values); on a non-periodic map
//! the nodes whose stencil would leave the map are left out (⌈λ/(2 dx)⌉ columns at either edge,
//! and ⌈λ/(2 dy)⌉ rows, as SurfaceTopography trims them), on a periodic map it wraps around.
//!
//! The plain Nyquist limit, two pixels, says which wavelengths the grid can hold. The cutoff says
//! which of them the instrument measured: it depends on the tip radius and on the surface's own
//! curvature, and on a rough AFM scan it lies far above the Nyquist limit.

use crate::error::{Error, Result};
use crate::field::Field;
use rayon::prelude::*;

/// The factor f of the criterion min h''(λ) = −f/R: SurfaceTopography's default, which its
/// documentation gives as estimated by Sanner et al. from simulated scans.
pub const SAFETY_FACTOR: f64 = 0.5;

/// What a tip of a given radius leaves reliable on a map.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Reliability {
    /// Even at the smallest scale judged (twice the pixel size) the map is less curved than
    /// −f/R: the tip resolves every scale of the grid.
    EveryScale,
    /// Scales below this length (in the map's unit) are the tip's shape, above it the surface's.
    Cutoff(f64),
    /// Even at half the map's size the curvature is below −f/R: no scale is reliable. The value
    /// is the map's size (the mean of its x and y sizes), as SurfaceTopography reports it.
    NoScale(f64),
}

impl Reliability {
    /// The cutoff length, the map's size where no scale is reliable, None where every scale is.
    pub fn length(self) -> Option<f64> {
        match self {
            Reliability::EveryScale => None,
            Reliability::Cutoff(l) | Reliability::NoScale(l) => Some(l),
        }
    }
}

/// The smallest scale-dependent second derivative along x, h''(x; λ) at stencil length
/// `distance` (module documentation), over the nodes of `field` whose stencil lies in the map;
/// None where no node's does, or no value is defined.
pub fn min_curvature_x(field: &Field, distance: f64) -> Option<f64> {
    let (nx, ny) = (field.nx(), field.ny());
    let (dx, dy) = (field.meta.dx, field.meta.dy);
    let h = field.data.as_slice()?;
    let (sx, sy) = (distance / (2.0 * dx), distance / (2.0 * dy));
    let (cols, rows) = if field.meta.periodic {
        (0..nx, 0..ny)
    } else {
        let (tx, ty) = (sx.ceil() as usize, sy.ceil() as usize);
        if 2 * tx >= nx || 2 * ty >= ny {
            return None;
        }
        (tx..nx - tx, ty..ny - ty)
    };
    let step2 = (sx * dx) * (sx * dx);
    rows.into_par_iter()
        .filter_map(|y| {
            let row = &h[y * nx..(y + 1) * nx];
            // Linear interpolation at fractional index t, wrapping around (only a periodic
            // map's stencil reaches past the edges: the others are trimmed above).
            let at = |t: f64| {
                let j = t.floor();
                let f = t - j;
                let j = j.rem_euclid(nx as f64) as usize;
                (1.0 - f) * row[j] + f * row[(j + 1) % nx]
            };
            cols.clone()
                .map(|i| {
                    let t = i as f64;
                    (at(t + sx) - 2.0 * row[i] + at(t - sx)) / step2
                })
                .filter(|v| v.is_finite())
                .reduce(f64::min)
        })
        .reduce_with(f64::min)
}

/// The reliability cutoff of `field` for a tip of radius `tip_radius` (in the field's length
/// unit): the stencil length λ at which [`min_curvature_x`] equals −[`SAFETY_FACTOR`]/R, found
/// by Brent's method between twice the pixel size and half the map's size (means of x and y).
pub fn reliability_cutoff(field: &Field, tip_radius: f64) -> Result<Reliability> {
    if !(tip_radius > 0.0 && tip_radius.is_finite()) {
        return Err(Error::input(format!(
            "the tip radius must be positive and finite, got {tip_radius}"
        )));
    }
    let (nx, ny) = (field.nx() as f64, field.ny() as f64);
    let lower = 0.5 * (field.meta.dx + field.meta.dy);
    let upper = 0.5 * (nx * field.meta.dx + ny * field.meta.dy);
    let (a, b) = (2.0 * lower, 0.5 * upper);
    if !(a < b) {
        return Err(Error::input(format!(
            "a {nx}x{ny} map is too small for a reliability cutoff (it needs twice the pixel \
             size below half the map's size)"
        )));
    }
    let target = SAFETY_FACTOR / tip_radius;
    // Positive where the map is less curved than the criterion allows (reliable); a scale
    // without a judged node counts as flat, as in SurfaceTopography.
    let objective = |l: f64| target + min_curvature_x(field, l).unwrap_or(0.0);
    let (fa, fb) = (objective(a), objective(b));
    if fa > 0.0 {
        return Ok(Reliability::EveryScale);
    }
    if fb < 0.0 {
        return Ok(Reliability::NoScale(upper));
    }
    Ok(Reliability::Cutoff(brent_root(objective, (a, fa), (b, fb), 1e-10 * b)))
}

/// A root of `f` between `lo` and `hi` (given with their values, of opposite signs or zero), to
/// `tol` in x, by Brent's method: inverse quadratic interpolation or a secant step where it
/// stays inside the bracket and shrinks it fast enough, bisection otherwise.
fn brent_root(f: impl Fn(f64) -> f64, lo: (f64, f64), hi: (f64, f64), tol: f64) -> f64 {
    let ((mut a, mut fa), (mut b, mut fb)) = (lo, hi);
    if fa == 0.0 {
        return a;
    }
    let (mut c, mut fc) = (a, fa);
    let (mut d, mut e) = (b - a, b - a);
    for _ in 0..200 {
        if fb.signum() == fc.signum() && fb != 0.0 {
            (c, fc) = (a, fa);
            (d, e) = (b - a, b - a);
        }
        if fc.abs() < fb.abs() {
            (a, fa, b, fb, c, fc) = (b, fb, c, fc, b, fb);
        }
        let tol1 = 2.0 * f64::EPSILON * b.abs() + 0.5 * tol;
        let m = 0.5 * (c - b);
        if m.abs() <= tol1 || fb == 0.0 {
            return b;
        }
        if e.abs() >= tol1 && fa.abs() > fb.abs() {
            let s = fb / fa;
            let (mut p, mut q) = if a == c {
                (2.0 * m * s, 1.0 - s)
            } else {
                let (qa, r) = (fa / fc, fb / fc);
                (
                    s * (2.0 * m * qa * (qa - r) - (b - a) * (r - 1.0)),
                    (qa - 1.0) * (r - 1.0) * (s - 1.0),
                )
            };
            if p > 0.0 {
                q = -q;
            }
            p = p.abs();
            if 2.0 * p < (3.0 * m * q - (tol1 * q).abs()).min((e * q).abs()) {
                (e, d) = (d, p / q);
            } else {
                (d, e) = (m, m);
            }
        } else {
            (d, e) = (m, m);
        }
        (a, fa) = (b, fb);
        b += if d.abs() > tol1 { d } else { tol1.copysign(m) };
        fb = f(b);
    }
    b
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::field::Sidecar;
    use ndarray::Array2;

    fn field(h: Array2<f64>, d: f64, periodic: bool) -> Field {
        Field::new(h, Sidecar { dx: d, dy: d, periodic, unit: "m".into(), ..Default::default() })
    }

    #[test]
    fn brent_finds_the_root_of_a_cubic_to_its_tolerance() {
        let f = |x: f64| (x - 1.3) * (x * x + 1.0);
        let r = brent_root(f, (0.0, f(0.0)), (4.0, f(4.0)), 1e-12);
        assert!((r - 1.3).abs() < 1e-11, "{r}");
    }

    /// A sinusoid h = A cos(2πx/w) has h''(x; λ) = −A (2/λ)² · 2(1 − cos(πλ/w)) at its crests,
    /// exactly on the nodes; with λ a multiple of 2 dx no interpolation enters.
    #[test]
    fn min_curvature_of_a_sinusoid_is_the_stencil_formula() {
        let (n, d, a, w) = (64, 0.5, 0.3, 16.0);
        let h = Array2::from_shape_fn((32, n), |(_, i)| {
            a * (2.0 * std::f64::consts::PI * i as f64 * d / w).cos()
        });
        for periodic in [true, false] {
            let f = field(h.clone(), d, periodic);
            for l in [1.0f64, 2.0, 3.0, 5.0] {
                let want =
                    -a * (2.0 / l).powi(2) * 2.0 * (1.0 - (std::f64::consts::PI * l / w).cos());
                let got = min_curvature_x(&f, l).unwrap();
                assert!((got - want).abs() < 1e-12 * want.abs(), "λ = {l}: {got} vs {want}");
            }
        }
    }

    /// On the sinusoid the criterion has a closed form: 8A(1 − cos(πλ/w))/λ² = f/R.
    #[test]
    fn cutoff_of_a_sinusoid_solves_the_criterion() {
        let (n, d, a, w) = (256, 1.0, 2.0, 64.0);
        let h = Array2::from_shape_fn((32, n), |(_, i)| {
            a * (2.0 * std::f64::consts::PI * i as f64 * d / w).cos()
        });
        let f = field(h, d, true);
        // The crest is curved by −A(2π/w)² ≈ −0.0193: a tip of R = 40 (criterion −0.0125) does not
        // follow it at small λ, one of R = 10 (−0.05) does at every scale.
        let r = 40.0;
        let Reliability::Cutoff(l) = reliability_cutoff(&f, r).unwrap() else { panic!() };
        let lhs = 8.0 * a * (1.0 - (std::f64::consts::PI * l / w).cos()) / (l * l);
        // Between nodes the interpolation enters: at the crest it is the chord of the cosine,
        // below the curve by at most A(π d/w)²/2 = 2.4e-3 A of the height.
        assert!((lhs - SAFETY_FACTOR / r).abs() < 0.01 * SAFETY_FACTOR / r, "{l}: {lhs}");
        assert_eq!(reliability_cutoff(&f, 10.0).unwrap(), Reliability::EveryScale);
        // A dome h = −x²/2 has h'' = −1 at every scale: below −f/R for R = 1 everywhere.
        let dome = Array2::from_shape_fn((n, n), |(_, i)| -0.5 * (i as f64 - 128.0).powi(2));
        let got = reliability_cutoff(&field(dome, d, false), 1.0).unwrap();
        assert_eq!(got, Reliability::NoScale(n as f64));
    }

    #[test]
    fn radii_that_are_not_positive_finite_numbers_are_refused() {
        let f = field(Array2::zeros((32, 32)), 1.0, false);
        for r in [0.0, -1.0, f64::NAN, f64::INFINITY] {
            assert!(reliability_cutoff(&f, r).is_err());
        }
    }

    #[test]
    fn maps_too_small_to_judge_are_refused() {
        assert!(reliability_cutoff(&field(Array2::zeros((3, 3)), 1.0, false), 1.0).is_err());
    }
}
