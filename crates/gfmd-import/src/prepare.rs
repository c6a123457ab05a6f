//! Preparing a measured map for contact: fill undefined points, remove a trend, crop, resample.

use gfmd::error::{Error, Result};
use ndarray::{s, Array2};

/// Fill NaN points with the harmonic interpolant of their defined neighbours (the solution of
/// Laplace's equation with the defined points as boundary values), by over-relaxed
/// Gauss–Seidel sweeps over the undefined points only. Returns the number filled.
pub fn fill_harmonic(h: &mut Array2<f64>) -> Result<usize> {
    let (ny, nx) = h.dim();
    let holes: Vec<(usize, usize)> =
        h.indexed_iter().filter(|(_, v)| !v.is_finite()).map(|(i, _)| i).collect();
    if holes.is_empty() {
        return Ok(0);
    }
    if holes.len() == nx * ny {
        return Err(Error::input("every point is undefined: nothing to fill from"));
    }
    let defined: Vec<f64> = h.iter().copied().filter(|v| v.is_finite()).collect();
    let mean = defined.iter().sum::<f64>() / defined.len() as f64;
    let scale = defined.iter().map(|v| (v - mean).abs()).fold(0.0, f64::max).max(f64::MIN_POSITIVE);
    for &(y, x) in &holes {
        h[[y, x]] = mean;
    }
    let omega = 1.8;
    for _ in 0..100_000 {
        let mut change = 0.0f64;
        for &(y, x) in &holes {
            let mut sum = 0.0;
            let mut k = 0;
            if x > 0 {
                sum += h[[y, x - 1]];
                k += 1;
            }
            if x + 1 < nx {
                sum += h[[y, x + 1]];
                k += 1;
            }
            if y > 0 {
                sum += h[[y - 1, x]];
                k += 1;
            }
            if y + 1 < ny {
                sum += h[[y + 1, x]];
                k += 1;
            }
            if k == 0 {
                continue;
            }
            let target = sum / k as f64;
            let delta = omega * (target - h[[y, x]]);
            h[[y, x]] += delta;
            change = change.max(delta.abs());
        }
        if change <= 1e-13 * scale {
            return Ok(holes.len());
        }
    }
    Err(Error::Failed("harmonic fill did not converge".into()))
}

/// The least-squares surface [`detrend`] subtracts from a measured map.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Trend {
    /// The mean height only.
    Mean,
    /// A tilted plane a + b x + c y (the sample's tilt).
    Plane,
    /// A quadric in x and y (tilt and a bow or curvature of the sample).
    Curvature,
}

/// Subtract the least-squares mean, plane or quadric over the defined points.
pub fn detrend(h: &mut Array2<f64>, trend: Trend) -> Result<()> {
    let (ny, nx) = h.dim();
    // Coordinates on [-1, 1] keep the normal equations well conditioned.
    let cx = |x: usize| if nx > 1 { 2.0 * x as f64 / (nx - 1) as f64 - 1.0 } else { 0.0 };
    let cy = |y: usize| if ny > 1 { 2.0 * y as f64 / (ny - 1) as f64 - 1.0 } else { 0.0 };
    let basis = |x: f64, y: f64| -> Vec<f64> {
        match trend {
            Trend::Mean => vec![1.0],
            Trend::Plane => vec![1.0, x, y],
            Trend::Curvature => vec![1.0, x, y, x * x, x * y, y * y],
        }
    };
    let m = basis(0.0, 0.0).len();
    let mut a = vec![vec![0.0; m + 1]; m];
    for ((y, x), v) in h.indexed_iter() {
        if !v.is_finite() {
            continue;
        }
        let b = basis(cx(x), cy(y));
        for i in 0..m {
            for j in 0..m {
                a[i][j] += b[i] * b[j];
            }
            a[i][m] += b[i] * v;
        }
    }
    let coef = solve_dense(a)
        .ok_or_else(|| Error::input(format!("too few defined points to fit a {trend:?} trend")))?;
    for ((y, x), v) in h.indexed_iter_mut() {
        let b = basis(cx(x), cy(y));
        *v -= b.iter().zip(&coef).map(|(p, c)| p * c).sum::<f64>();
    }
    Ok(())
}

/// Gaussian elimination with partial pivoting on an augmented matrix.
pub(crate) fn solve_dense(mut a: Vec<Vec<f64>>) -> Option<Vec<f64>> {
    let m = a.len();
    for col in 0..m {
        let piv = (col..m).max_by(|&i, &j| a[i][col].abs().total_cmp(&a[j][col].abs()))?;
        if a[piv][col].abs() < 1e-12 {
            return None;
        }
        a.swap(col, piv);
        let pivot = a[col].clone();
        for (row, r) in a.iter_mut().enumerate() {
            if row != col {
                let f = r[col] / pivot[col];
                for (x, p) in r[col..=m].iter_mut().zip(&pivot[col..=m]) {
                    *x -= f * p;
                }
            }
        }
    }
    Some((0..m).map(|i| a[i][m] / a[i][i]).collect())
}

/// Crop to columns x0..x0+w and rows y0..y0+h.
pub fn crop(h: &Array2<f64>, x0: usize, y0: usize, w: usize, hgt: usize) -> Result<Array2<f64>> {
    let (ny, nx) = h.dim();
    let fits =
        |start: usize, len: usize, n: usize| start.checked_add(len).is_some_and(|end| end <= n);
    if w == 0 || hgt == 0 || !fits(x0, w, nx) || !fits(y0, hgt, ny) {
        return Err(Error::input(format!(
            "crop {x0},{y0},{w},{hgt} does not fit in the {nx}x{ny} map"
        )));
    }
    Ok(h.slice(s![y0..y0 + hgt, x0..x0 + w]).to_owned())
}

/// Bilinear resampling onto nx × ny nodes spanning the same extent (first to last node).
/// Returns the new map and its spacings.
pub fn resample(
    h: &Array2<f64>,
    dx: f64,
    dy: f64,
    nx2: usize,
    ny2: usize,
) -> Result<(Array2<f64>, f64, f64)> {
    let (ny, nx) = h.dim();
    if nx2 < 2 || ny2 < 2 || nx < 2 || ny < 2 {
        return Err(Error::input("resampling needs at least 2x2 nodes before and after"));
    }
    // The resampled field, and what the tools after it will hold of it (a field, its spectrum).
    let nodes = gfmd::memory::nodes(nx2, ny2)?;
    gfmd::memory::require_available(nodes as f64 * 24.0, &format!("--resample {nx2}x{ny2}"))?;
    let (sx, sy) = ((nx - 1) as f64 / (nx2 - 1) as f64, (ny - 1) as f64 / (ny2 - 1) as f64);
    let out = Array2::from_shape_fn((ny2, nx2), |(j, i)| {
        let (x, y) = (i as f64 * sx, j as f64 * sy);
        let (x0, y0) = ((x.floor() as usize).min(nx - 2), (y.floor() as usize).min(ny - 2));
        let (fx, fy) = (x - x0 as f64, y - y0 as f64);
        let v = |yy: usize, xx: usize| h[[yy, xx]];
        (1.0 - fy) * ((1.0 - fx) * v(y0, x0) + fx * v(y0, x0 + 1))
            + fy * ((1.0 - fx) * v(y0 + 1, x0) + fx * v(y0 + 1, x0 + 1))
    });
    Ok((out, dx * sx, dy * sy))
}
