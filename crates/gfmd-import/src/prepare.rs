//! Preparing a measured map for contact: [`prepare`] is the one sequence import-surface and
//! the Python module's `read_surface` run (choose the channel, crop, align the scan lines,
//! fill, detrend, filter, resample), made of the steps below it (fill undefined points, remove
//! a trend, crop, resample).

use crate::align::{align_rows, fast_axis_of, line_offset_ratio, offset_warning};
use crate::align::{RowAlign, ScanAxis};
use crate::line_noise::line_noise_warning;
use crate::{default_channel, Channel, Measured};
use gfmd::contact::check_height_range;
use gfmd::error::{Error, Result};
use gfmd::field::{check_spacing, Field, Sidecar};
use gfmd::filter::{lowpass, wavelength_range, Extension};
use gfmd::stats::{reliability_cutoff, Reliability};
use ndarray::{s, Array2};
use serde_json::{json, Value};
use std::path::Path;

/// What to do to a measured file's channel, in the order [`prepare`] does it. The default
/// takes the default channel and changes nothing.
#[derive(Clone, Debug, Default)]
pub struct Options {
    /// The channel by name, else by index (`--channel`); None: [`default_channel`].
    pub channel: Option<String>,
    /// X0, Y0, WIDTH, HEIGHT in nodes (`--crop`), as given: anything but four values is
    /// refused.
    pub crop: Option<Vec<usize>>,
    /// How the scan lines are aligned (`--align-rows`); None: not at all.
    pub align: Option<RowAlign>,
    /// The fast scan axis (`--scan-axis`); None: the file's where its format says it, else x.
    pub scan_axis: Option<ScanAxis>,
    /// Fill undefined points by harmonic interpolation (`--fill`).
    pub fill: bool,
    /// The least-squares trend removed (`--detrend`); None: none.
    pub detrend: Option<Trend>,
    /// The filter applied after the detrend (`--lowpass`, `--tip-radius`, `--reliable-only`).
    pub filter: Filter,
    /// Bilinear resampling to "N" (N×N) or "NXxNY" nodes over the same extent (`--resample`),
    /// as given.
    pub resample: Option<String>,
}

/// What [`prepare`] tells its caller on the way, for it to print or raise.
#[derive(Clone, Debug, PartialEq)]
pub enum Notice {
    /// Something about the map the user should know (scan-line offsets, noise between lines).
    Warning(String),
    /// A remark that changes nothing (a tip that resolves every scale).
    Note(String),
}

/// The map as prepared, and what the preparation did.
#[derive(Clone, Debug)]
pub struct Prepared {
    /// Heights, shape (ny, nx), in `unit`; NaN where undefined and not filled.
    pub heights: Array2<f64>,
    /// Pixel spacing along x after the resampling, in `unit`.
    pub dx: f64,
    /// Pixel spacing along y, in `unit`.
    pub dy: f64,
    /// The channel's unit ("m", or "unknown" where the file gives no length unit).
    pub unit: String,
    /// Undefined points of the map as cropped, before the fill.
    pub undefined: usize,
    /// The provenance entry: format, channel, undefined and filled points, the steps taken,
    /// the scan lines' offsets and the file's metadata (the caller adds the source).
    pub record: Value,
}

/// The filter [`prepare`] applies after the detrend, from the three flags that ask for one.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Filter {
    ask: FilterAsk,
    /// The tip radius given, recorded with any filter.
    tip_radius: Option<f64>,
}

#[derive(Clone, Copy, Debug, Default, PartialEq)]
enum FilterAsk {
    #[default]
    None,
    Lowpass(f64),
    /// The tip radius, and whether the map is filtered at its cutoff.
    Tip(f64, TipUse),
}

/// What a given tip radius is used for.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum TipUse {
    Record,
    Filter,
}

impl Filter {
    /// The filter of `--lowpass LAMBDA`, `--tip-radius R` and `--reliable-only`: a low-pass
    /// at λ; or the tip's reliability cutoff recorded, and with `reliable_only` the map
    /// filtered at it. Refused: a λ or R not positive and finite, `reliable_only` without R,
    /// and λ with `reliable_only`.
    pub fn new(lowpass: Option<f64>, tip_radius: Option<f64>, reliable_only: bool) -> Result<Self> {
        if let Some(r) = tip_radius.filter(|r| !(*r > 0.0 && r.is_finite())) {
            return Err(Error::input(format!("--tip-radius must be positive and finite, got {r}")));
        }
        if let Some(l) = lowpass.filter(|l| !(*l > 0.0 && l.is_finite())) {
            return Err(Error::input(format!("--lowpass must be positive and finite, got {l}")));
        }
        let ask = match (lowpass, tip_radius, reliable_only) {
            (_, None, true) => return Err(Error::input("--reliable-only needs --tip-radius R")),
            (Some(_), Some(_), true) => {
                return Err(Error::input(
                    "--lowpass and --reliable-only both set the filter's wavelength: give one",
                ))
            }
            (Some(l), _, false) => FilterAsk::Lowpass(l),
            (None, Some(r), reliable) => {
                FilterAsk::Tip(r, if reliable { TipUse::Filter } else { TipUse::Record })
            }
            (None, None, false) => FilterAsk::None,
        };
        Ok(Filter { ask, tip_radius })
    }

    /// Whether the filter leaves the pixel scale, so that noise between the lines stays.
    fn keeps_pixel_scale(&self) -> bool {
        matches!(self.ask, FilterAsk::None | FilterAsk::Tip(_, TipUse::Record))
    }

    /// Apply the filter to the map `h` (non-periodic), returning its record for the
    /// provenance (None without a filter).
    fn apply(
        &self,
        h: &mut Array2<f64>,
        dx: f64,
        dy: f64,
        notice: &mut dyn FnMut(Notice),
    ) -> Result<Option<Value>> {
        let (ny, nx) = h.dim();
        let (wavelength, cutoff) = match self.ask {
            FilterAsk::None => return Ok(None),
            FilterAsk::Lowpass(l) => (Some(l), None),
            FilterAsk::Tip(r, using) => {
                // The map is lent to the field and taken back: no copy.
                let sidecar = Sidecar { dx, dy, periodic: false, ..Default::default() };
                let field = Field::new(std::mem::take(h), sidecar);
                let c = reliability_cutoff(&field, r);
                *h = field.data;
                match (c?, using) {
                    (Reliability::NoScale(_), TipUse::Filter) => {
                        return Err(Error::input(format!(
                            "no scale of this map is reliable for a tip of radius {r:e}: even \
                             at half the map's size it is curved more sharply than -1/(2R)"
                        )))
                    }
                    (c @ Reliability::EveryScale, TipUse::Filter) => {
                        notice(Notice::Note(format!(
                            "a tip of radius {r:e} resolves every scale of this map: nothing \
                             to filter"
                        )));
                        (None, Some(c))
                    }
                    (c @ Reliability::Cutoff(l), TipUse::Filter) => (Some(l), Some(c)),
                    (c, TipUse::Record) => (None, Some(c)),
                }
            }
        };
        if let Some(l) = wavelength {
            let (lo, hi) = wavelength_range(nx, ny, dx, dy);
            if !(l >= lo && l <= hi) {
                return Err(Error::input(format!(
                    "--lowpass {l:e} must lie between two pixels ({lo:e}) and the map's size \
                     ({hi:e})"
                )));
            }
            lowpass(h, dx, dy, Extension::Mirror, l)?;
        }
        let reliability = cutoff.map(|c| match c {
            Reliability::EveryScale => "every scale",
            Reliability::Cutoff(_) => "cutoff",
            Reliability::NoScale(_) => "no scale",
        });
        Ok(Some(json!({
            "lowpass": wavelength.map(|l| json!({
                "wavelength": l, "shape": "sharp", "extension": Extension::Mirror.name(),
            })),
            "tip_radius": self.tip_radius,
            "reliability": reliability,
            "reliability_cutoff": cutoff.and_then(Reliability::length),
        })))
    }
}

/// Prepare channel `options.channel` of `measured` (read from `source`) for contact, in this
/// order: choose the channel; refuse a pixel size or heights no field can have; crop; refuse a
/// map without one defined point; align the scan lines; fill; detrend; warn of scan-line
/// offsets (without an alignment) and of noise between the lines (where no filter removes the
/// pixel scale); filter; resample. The errors about the file carry `source`.
pub fn prepare(
    measured: Measured,
    options: &Options,
    source: &Path,
    notice: &mut dyn FnMut(Notice),
) -> Result<Prepared> {
    let index = channel_index(&measured, options.channel.as_deref()).map_err(|e| e.at(source))?;
    let Measured { format, mut channels, metadata } = measured;
    let Channel { name, mut heights, dx, dy, unit } = channels.swap_remove(index);
    check_map(&heights, dx, dy).map_err(|e| e.at(source))?;
    if let Some(c) = &options.crop {
        let &[x0, y0, w, hgt] = c.as_slice() else {
            return Err(Error::input(format!(
                "--crop wants X0,Y0,WIDTH,HEIGHT, got {} values",
                c.len()
            )));
        };
        heights = crop(&heights, x0, y0, w, hgt)?;
    }
    let h = &mut heights;
    let undefined = h.iter().filter(|v| !v.is_finite()).count();
    if undefined == h.len() {
        return Err(Error::input_at(
            format!(
                "every point of the {}x{} map is undefined: no heights to write",
                h.nrows(),
                h.ncols()
            ),
            source,
        ));
    }
    let axis = scan_axis(options.scan_axis, format, &metadata);
    let aligned = match options.align {
        Some(m) => aligned(h, axis, m)?,
        None => Value::Null,
    };
    let filled = if options.fill { fill_harmonic(h)? } else { 0 };
    if let Some(t) = options.detrend {
        detrend(h, t)?;
    }
    let ratio = line_offset_ratio(h, axis.0);
    if options.align.is_none() {
        offset_warning(h, axis.0).into_iter().for_each(|w| notice(Notice::Warning(w)));
    }
    if options.filter.keeps_pixel_scale() {
        let w = line_noise_warning(h, axis.0, dx, dy);
        w.into_iter().for_each(|w| notice(Notice::Warning(w)));
    }
    // Filtered after the warnings, which judge the lines as measured.
    let filter = options.filter.apply(h, dx, dy, notice)?;
    let (heights, dx, dy) = match &options.resample {
        Some(r) => {
            let (nx2, ny2) = resample_size(r)?;
            resample(&heights, dx, dy, nx2, ny2)?
        }
        None => (heights, dx, dy),
    };
    let mut record = json!({
        "format": format, "channel": name, "undefined_points": undefined, "filled": filled,
        "detrend": options.detrend.map(Trend::name), "align_rows": aligned,
        "scan_axis": axis.0.name(), "line_offset_ratio": ratio, "crop": options.crop,
        "resample": options.resample, "metadata": Value::Object(metadata),
    });
    if let (Some(f), Some(r)) = (filter, record.as_object_mut()) {
        r.insert("filter".into(), f);
    }
    Ok(Prepared { heights, dx, dy, unit, undefined, record })
}

/// The channel named `name` (by name, else by index), or the file's height channel.
pub fn channel_index(measured: &Measured, name: Option<&str>) -> Result<usize> {
    let Some(c) = name else { return Ok(default_channel(measured)) };
    let channels = &measured.channels;
    channels
        .iter()
        .position(|ch| ch.name == c)
        .or_else(|| c.parse::<usize>().ok().filter(|i| *i < channels.len()))
        .ok_or_else(|| {
            let names: Vec<&str> = channels.iter().map(|c| c.name.as_str()).collect();
            Error::input(format!("no channel '{c}'; the file has {}", names.join(", ")))
        })
}

/// A pixel size and heights a field can have (the heights' range over the defined points).
fn check_map(h: &Array2<f64>, dx: f64, dy: f64) -> Result<()> {
    check_spacing(&Sidecar { dx, dy, ..Default::default() })?;
    let finite = h.iter().filter(|v| v.is_finite());
    let (low, high) =
        finite.fold((f64::INFINITY, f64::NEG_INFINITY), |(l, h), &v| (l.min(v), h.max(v)));
    if low <= high {
        check_height_range(low, high)?;
    }
    Ok(())
}

/// The scan axis asked for, else the file's, else x; with where it came from.
fn scan_axis(
    asked: Option<ScanAxis>,
    format: &str,
    metadata: &serde_json::Map<String, Value>,
) -> (ScanAxis, &'static str) {
    match asked {
        Some(axis) => (axis, "flag"),
        None => match fast_axis_of(format, metadata) {
            Some(axis) => (axis, "file"),
            None => (ScanAxis::X, "default"),
        },
    }
}

/// The scan lines of `h` aligned by `method`, and the record of what was done.
fn aligned(h: &mut Array2<f64>, (axis, from): (ScanAxis, &str), method: RowAlign) -> Result<Value> {
    let ratio_before = line_offset_ratio(h, axis);
    let offsets = align_rows(h, axis, method)?;
    let rms = (offsets.iter().map(|c| c * c).sum::<f64>() / offsets.len() as f64).sqrt();
    Ok(json!({
        "method": method.describe(), "scan_axis": axis.name(), "scan_axis_from": from,
        "offset_rms": rms, "offset_ratio_before": ratio_before,
        "offset_ratio_after": line_offset_ratio(h, axis),
    }))
}

/// The node counts of a resampling, "N" (N×N) or "NXxNY".
fn resample_size(r: &str) -> Result<(usize, usize)> {
    let (nx2, ny2) = match r.split_once('x') {
        Some((x, y)) => (x.parse().ok(), y.parse().ok()),
        None => (r.parse().ok(), r.parse().ok()),
    };
    nx2.zip(ny2).ok_or_else(|| Error::input(format!("--resample wants N or NXxNY, got '{r}'")))
}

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

impl Trend {
    /// The name `--detrend` takes and the provenance records.
    pub fn name(self) -> &'static str {
        match self {
            Trend::Mean => "mean",
            Trend::Plane => "plane",
            Trend::Curvature => "curvature",
        }
    }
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
