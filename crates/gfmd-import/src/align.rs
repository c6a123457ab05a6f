//! Scan-line alignment: the height offsets a scanning instrument (an AFM above all) adds line by
//! line, how large they are against the map's own steps, and their removal.
//!
//! A scan line runs along the fast scan axis. With the fast axis x the lines are the rows of a
//! (ny, nx) map; with y they are its columns. The line before line k is line k − 1.

use gfmd::error::{Error, Result};
use ndarray::{Array2, ArrayView2, ArrayViewMut2};
use serde_json::{Map, Value};

/// The fast scan axis: the direction along which one scan line is recorded.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum ScanAxis {
    /// Lines along x: the rows of the map (the layout of Nanoscope files, and the default).
    X,
    /// Lines along y: the columns of the map.
    Y,
}

impl ScanAxis {
    /// "x" or "y", as the command line and the sidecar write it.
    pub fn name(self) -> &'static str {
        match self {
            ScanAxis::X => "x",
            ScanAxis::Y => "y",
        }
    }

    /// The scan lines of `h` as the rows of a view.
    fn lines(self, h: &Array2<f64>) -> ArrayView2<'_, f64> {
        match self {
            ScanAxis::X => h.view(),
            ScanAxis::Y => h.view().reversed_axes(),
        }
    }

    /// The scan lines of `h` as the rows of a mutable view.
    fn lines_mut(self, h: &mut Array2<f64>) -> ArrayViewMut2<'_, f64> {
        match self {
            ScanAxis::X => h.view_mut(),
            ScanAxis::Y => h.view_mut().reversed_axes(),
        }
    }
}

/// The fast scan axis a measured file states, if its format says it: a Nanoscope file stores
/// one scan line per row (`Samps/line` points, `Lines` rows), so x. Other formats do not say.
pub fn fast_axis_of(format: &str, _metadata: &Map<String, Value>) -> Option<ScanAxis> {
    match format {
        "nanoscope" => Some(ScanAxis::X),
        _ => None,
    }
}

/// How [`align_rows`] levels one scan line against the others.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum RowAlign {
    /// Each line is shifted by the median of its differences to the line before, accumulated
    /// from the first line (Gwyddion's median alignment); robust to features that cross a few
    /// lines.
    Median,
    /// As `Median` with the mean of the differences: every line gets the same mean height.
    Mean,
    /// Each line's least-squares polynomial of this degree (0 ..= 5) in its position is removed:
    /// per-line offsets, and per-line tilts or bows from degree 1 on.
    Poly(usize),
}

impl RowAlign {
    /// "median", "mean" or "poly" with its degree, as the sidecar records it.
    pub fn describe(self) -> String {
        match self {
            RowAlign::Median => "median".into(),
            RowAlign::Mean => "mean".into(),
            RowAlign::Poly(d) => format!("poly{d}"),
        }
    }
}

/// The ratio above which [`line_offset_ratio`] reports scan-line offsets: 5. The generated
/// surfaces of the figures give up to 2.9 (the smoothest, H = 0.8 at q_s = 8), the measured
/// fixtures up to 2.7, and di-3.di with 20 nm line offsets added 21
/// (docs/measured-surfaces.md gives the values).
pub const OFFSET_RATIO_LIMIT: f64 = 5.0;

/// The fewest lines, and points a line, that [`line_offset_ratio`] judges: 16.
pub const MIN_LINES: usize = 16;

/// Remove scan-line offsets (and per-line trends for [`RowAlign::Poly`]) along `axis`, keeping
/// the mean of the defined points: line k is lowered by its offset c_k less the mean offset, so
/// that a map made of a line-aligned surface plus line offsets gets that surface back plus the
/// offsets' mean. Undefined (NaN) points stay undefined and take no part. `Median` and `Mean`
/// compare each line with the last line before it that has defined points, so that undefined
/// lines are bridged; a line with no defined point in common with that line keeps its offset.
/// Returns what was subtracted from each line (for `Poly`, the mean of its fit less the map's
/// mean): zero for a line without defined points, which nothing changes.
///
/// Refuses what cannot be fitted, as it would flatten every line to a constant: lines of one
/// point, and a polynomial of as many coefficients as a line has points (degree ≥ points − 1).
pub fn align_rows(h: &mut Array2<f64>, axis: ScanAxis, method: RowAlign) -> Result<Vec<f64>> {
    fittable(h, axis, method)?;
    let mut lines = axis.lines_mut(h);
    let mut offsets = Vec::with_capacity(lines.nrows());
    let mut fits: Vec<Vec<f64>> = Vec::new();
    // The last line so far with a defined point: what the next line is compared with.
    let mut last: Option<usize> = None;
    for k in 0..lines.nrows() {
        let line: Vec<f64> = lines.row(k).to_vec();
        match method {
            RowAlign::Median | RowAlign::Mean => {
                let offset = match last {
                    Some(j) => offsets[j] + step(&line, &lines.row(j).to_vec(), method),
                    None => 0.0,
                };
                offsets.push(offset);
                if line.iter().any(|v| v.is_finite()) {
                    last = Some(k);
                }
            }
            RowAlign::Poly(degree) => {
                let fit = poly_fit(&line, degree);
                let defined: Vec<f64> =
                    fit.iter().zip(&line).filter(|(_, v)| v.is_finite()).map(|(f, _)| *f).collect();
                offsets.push(mean(&defined).unwrap_or(0.0));
                fits.push(fit);
            }
        }
    }
    // The mean offset over the defined points stays in the map, so the map's mean is kept.
    let (mut sum, mut count) = (0.0, 0usize);
    for (line, ck) in lines.rows().into_iter().zip(&offsets) {
        let k = line.iter().filter(|v| v.is_finite()).count();
        sum += ck * k as f64;
        count += k;
    }
    let keep = if count > 0 { sum / count as f64 } else { 0.0 };
    let mut removed = Vec::with_capacity(offsets.len());
    for (k, mut line) in lines.rows_mut().into_iter().enumerate() {
        if !line.iter().any(|v| v.is_finite()) {
            removed.push(0.0);
            continue;
        }
        match fits.get(k) {
            Some(fit) => line.iter_mut().zip(fit).for_each(|(v, f)| *v += keep - f),
            None => line.mapv_inplace(|v| v - (offsets[k] - keep)),
        }
        removed.push(offsets[k] - keep);
    }
    Ok(removed)
}

/// Refuse an alignment that would flatten each line to a constant: a degree outside 0 ..= 5,
/// lines of one point (any method: a line's one point is its offset), or a polynomial with as
/// many coefficients as a line has points.
fn fittable(h: &Array2<f64>, axis: ScanAxis, method: RowAlign) -> Result<()> {
    let (lines, points) = axis.lines(h).dim();
    if let RowAlign::Poly(degree) = method {
        if degree > 5 {
            return Err(Error::input(format!(
                "the polynomial degree of --align-rows poly must lie in 0 ..= 5, got {degree}"
            )));
        }
    }
    let poly = matches!(method, RowAlign::Poly(_));
    if points == 1 && (lines > 1 || poly) {
        return Err(Error::input(format!(
            "the scan lines along {} have one point each: aligning them would flatten the map \
             to a constant (--scan-axis names the fast axis)",
            axis.name()
        )));
    }
    match method {
        RowAlign::Poly(degree) if degree + 1 >= points => Err(Error::input(format!(
            "--align-rows poly of degree {degree} fits every point of a scan line along {} of \
             {points} points, which would flatten the map to a constant: the degree must be at \
             most {} for these lines",
            axis.name(),
            points.saturating_sub(2)
        ))),
        _ => Ok(()),
    }
}

/// The step from line `before` to `line`: the median (or mean) of their differences where both
/// are defined; zero where they have no defined point in common.
fn step(line: &[f64], before: &[f64], method: RowAlign) -> f64 {
    let mut d: Vec<f64> =
        line.iter().zip(before).map(|(a, b)| a - b).filter(|v| v.is_finite()).collect();
    let s = if method == RowAlign::Median { median(&mut d) } else { mean(&d) };
    s.unwrap_or(0.0)
}

/// The least-squares polynomial of `degree` through the defined points of one line, at every
/// point (positions on [-1, 1], which keeps the normal equations well conditioned); zero where
/// the defined points are too few for the fit (the line is then left as it is).
fn poly_fit(line: &[f64], degree: usize) -> Vec<f64> {
    let n = line.len();
    let t = |i: usize| if n > 1 { 2.0 * i as f64 / (n - 1) as f64 - 1.0 } else { 0.0 };
    let m = degree + 1;
    let mut a = vec![vec![0.0; m + 1]; m];
    for (i, v) in line.iter().enumerate().filter(|(_, v)| v.is_finite()) {
        let p: Vec<f64> = (0..m).map(|j| t(i).powi(j as i32)).collect();
        for r in 0..m {
            for c in 0..m {
                a[r][c] += p[r] * p[c];
            }
            a[r][m] += p[r] * v;
        }
    }
    match super::prepare::solve_dense(a) {
        Some(coef) => (0..n)
            .map(|i| coef.iter().enumerate().map(|(j, c)| c * t(i).powi(j as i32)).sum())
            .collect(),
        None => vec![0.0; n],
    }
}

/// How large the scan-line offsets along `axis` are against the map's own steps: the 95th
/// percentile of |m_k − median(m)| over the lines, where m_k is the median of line k's
/// differences to the line before, over the median |step| between neighbours within a line.
/// Subtracting median(m) leaves out a steady tilt across the lines. A line-aligned map gives
/// 0, a random surface under 3; [`OFFSET_RATIO_LIMIT`] is where offsets are reported.
/// Infinite when the lines are flat but offset; None for fewer than [`MIN_LINES`] lines or
/// points a line (too few for a percentile to mean anything), or a map without defined steps.
pub fn line_offset_ratio(h: &Array2<f64>, axis: ScanAxis) -> Option<f64> {
    let lines = axis.lines(h);
    let (nl, n) = lines.dim();
    if nl < MIN_LINES || n < MIN_LINES {
        return None;
    }
    let mut m: Vec<f64> = (1..nl)
        .filter_map(|k| {
            let mut d: Vec<f64> = lines
                .row(k)
                .iter()
                .zip(lines.row(k - 1))
                .map(|(a, b)| a - b)
                .filter(|v| v.is_finite())
                .collect();
            median(&mut d)
        })
        .collect();
    let centre = median(&mut m.clone())?;
    let mut jumps: Vec<f64> = m.iter_mut().map(|v| (*v - centre).abs()).collect();
    jumps.sort_unstable_by(f64::total_cmp);
    let p95 = jumps[((jumps.len() - 1) as f64 * 0.95).round() as usize];
    let mut steps: Vec<f64> = lines
        .rows()
        .into_iter()
        .flat_map(|l| l.windows(2).into_iter().map(|w| (w[1] - w[0]).abs()).collect::<Vec<_>>())
        .filter(|v| v.is_finite())
        .collect();
    let step = median(&mut steps)?;
    if step > 0.0 {
        Some(p95 / step)
    } else if p95 > 0.0 {
        Some(f64::INFINITY)
    } else {
        None
    }
}

/// The one-line warning (without the tool's prefix) for a map whose [`line_offset_ratio`]
/// along `axis` exceeds [`OFFSET_RATIO_LIMIT`], naming the ratio and the flag; None otherwise.
pub fn offset_warning(h: &Array2<f64>, axis: ScanAxis) -> Option<String> {
    let r = line_offset_ratio(h, axis)?;
    (r > OFFSET_RATIO_LIMIT).then(|| {
        let flag = match axis {
            ScanAxis::X => "--align-rows median".to_string(),
            ScanAxis::Y => "--align-rows median --scan-axis y".to_string(),
        };
        let size = match r.is_finite() {
            true => format!(
                "is {r:.1} times the median step within a line (above {OFFSET_RATIO_LIMIT})"
            ),
            // A flat or quantised map: most steps within a line are exactly zero.
            false => "is not zero, while the median step within a line is".to_string(),
        };
        format!(
            "scan-line offsets along {}: the 95th percentile of the line-to-line median steps \
             {size}; import-surface {flag} removes them",
            axis.name()
        )
    })
}

/// The median of finite values (the mean of the two middle ones for an even count), None for
/// none. Reorders `v`.
fn median(v: &mut [f64]) -> Option<f64> {
    if v.is_empty() {
        return None;
    }
    v.sort_unstable_by(f64::total_cmp);
    let m = v.len() / 2;
    Some(if v.len() % 2 == 1 { v[m] } else { 0.5 * (v[m - 1] + v[m]) })
}

/// The mean of finite values, None for none.
fn mean(v: &[f64]) -> Option<f64> {
    (!v.is_empty()).then(|| v.iter().sum::<f64>() / v.len() as f64)
}
