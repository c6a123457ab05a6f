//! plot-figure: PNG and SVG figures from the CSV tables (and .npy fields) of gfmd-tools, with
//! the plotted data written beside them as CSV so that anyone can replot it elsewhere.
//!
//! The font is embedded (DejaVu Sans, data/), so no system font is needed.

use clap::{Parser, Subcommand};
use gfmd::field::{read_field, read_labels, Commit};
use gfmd::Error;
use plotters::coord::Shift;
use plotters::prelude::*;
use std::path::{Path, PathBuf};

static FONT: &[u8] = include_bytes!("../../../data/DejaVuSans.ttf");

#[derive(Parser)]
#[command(
    name = "plot-figure",
    version,
    about = "Figures from gfmd-tools tables: PREFIX.png, PREFIX.svg and PREFIX.csv"
)]
struct Args {
    #[command(subcommand)]
    kind: Kind,
}

#[derive(Subcommand)]
enum Kind {
    /// Series of (x, y) points from CSV files, optionally on log axes with reference slopes.
    Lines(Lines),
    /// A height map with the contact clusters marked (paper Fig. 1).
    Map(Map),
}

#[derive(clap::Args)]
struct Lines {
    /// A series of points: LABEL=FILE.csv (repeat for several; FILE '-' is standard input).
    #[arg(long = "input")]
    inputs: Vec<String>,
    /// A series drawn as a line without markers (a model, a theory): LABEL=FILE.csv.
    #[arg(long = "curve")]
    curves: Vec<String>,
    /// Column for x.
    #[arg(long)]
    x: String,
    /// Column for y; repeat for panels side by side, one per column, sharing x.
    #[arg(long, required = true)]
    y: Vec<String>,
    /// Error bars: Y=COLUMN draws y ± COLUMN in the panel of Y (rows without it have none).
    #[arg(long = "err")]
    errors: Vec<String>,
    /// Column drawn as a line beside the points of the first panel (a fit).
    #[arg(long)]
    fit: Option<String>,
    /// Logarithmic x axis (rows with x ≤ 0 are left out).
    #[arg(long)]
    log_x: bool,
    /// Logarithmic y axes (values ≤ 0 are left out).
    #[arg(long)]
    log_y: bool,
    /// Join the points of a series.
    #[arg(long)]
    join: bool,
    /// Corner of the legend, out of the data's way.
    #[arg(long, value_enum, default_value_t = Corner::UpperLeft)]
    legend: Corner,
    /// Split each input into one series per value of this column (labelled LABEL COLUMN=VALUE);
    /// inputs without the column stay one series.
    #[arg(long)]
    group: Vec<String>,
    /// Keep only rows where COLUMN=VALUE (repeat to require several).
    #[arg(long = "where")]
    filters: Vec<String>,
    /// Reference power laws y ∝ x^S through the middle of the data (repeat).
    #[arg(long = "slope", allow_hyphen_values = true)]
    slopes: Vec<f64>,
    /// Title above the first panel.
    #[arg(long, default_value = "")]
    title: String,
    /// Label of the x axis.
    #[arg(long, default_value = "x")]
    x_label: String,
    /// Label of each panel's y axis, in the order of --y.
    #[arg(long)]
    y_label: Vec<String>,
    /// Output prefix: writes PREFIX.png, PREFIX.svg, PREFIX.csv.
    #[arg(short, long)]
    output: PathBuf,
    /// Write the plotted data here instead of PREFIX.csv.
    #[arg(long)]
    data: Option<PathBuf>,
}

#[derive(clap::Args)]
struct Map {
    /// Surface heights (.npy).
    #[arg(long)]
    heights: PathBuf,
    /// Cluster labels (.npy, uint32) of the same shape.
    #[arg(long)]
    labels: PathBuf,
    /// Title above the map.
    #[arg(long, default_value = "")]
    title: String,
    /// Largest side of the drawn map, in pixels (the field is subsampled to fit).
    #[arg(long, default_value_t = 512)]
    pixels: usize,
    /// Output prefix: writes PREFIX.png, PREFIX.svg, PREFIX.csv (x, y, height, contact per drawn cell).
    #[arg(short, long)]
    output: PathBuf,
}

fn fail(path: &Path, e: impl std::fmt::Display) -> Error {
    Error::Failed(format!("cannot draw {}: {e}", path.display()))
}

fn with_ext(prefix: &Path, ext: &str) -> PathBuf {
    let mut s = prefix.as_os_str().to_owned();
    s.push(format!(".{ext}"));
    PathBuf::from(s)
}

struct Point {
    x: f64,
    /// One value per panel (NaN where the row has none) and its error bar (NaN: none).
    y: Vec<f64>,
    err: Vec<f64>,
    fit: f64,
    /// How many seeds the point is a mean over (the input's `seeds` or `runs`; NaN: not said).
    seeds: f64,
}

struct Series {
    label: String,
    curve: bool,
    points: Vec<Point>,
}

impl Series {
    /// The (x, y) of panel k that can be drawn on these axes.
    fn xy(&self, k: usize, log_y: bool) -> impl Iterator<Item = (f64, f64)> + '_ {
        self.points.iter().filter(move |p| ok(p.y[k], log_y)).map(move |p| (p.x, p.y[k]))
    }
}

fn ok(v: f64, log: bool) -> bool {
    v.is_finite() && (!log || v > 0.0)
}

fn read_series(a: &Lines, spec: &str, curve: bool) -> gfmd::Result<Vec<Series>> {
    let (label, file) = spec.rsplit_once('=').ok_or_else(|| {
        Error::input(format!("--input and --curve want LABEL=FILE, got '{spec}'"))
    })?;
    let path = Path::new(file);
    gfmd::output::note_input(path);
    // '-' reads the table from standard input (one series can come from a pipe).
    let source: Box<dyn std::io::Read> = if file == "-" {
        Box::new(std::io::stdin())
    } else {
        Box::new(std::fs::File::open(path).map_err(|e| Error::io("cannot read CSV", path, e))?)
    };
    let mut rdr = csv::Reader::from_reader(source);
    let headers = rdr.headers().map_err(|e| Error::input_at(e.to_string(), path))?.clone();
    let find = |name: &str| headers.iter().position(|h| h == name);
    let col =
        |name: &str| find(name).ok_or_else(|| Error::input_at(format!("no column '{name}'"), path));
    let ix = col(&a.x)?;
    let iy = a.y.iter().map(|y| col(y)).collect::<gfmd::Result<Vec<_>>>()?;
    let mut ierr = vec![None; a.y.len()];
    for e in &a.errors {
        let (y, c) = e
            .split_once('=')
            .ok_or_else(|| Error::input(format!("--err wants Y=COLUMN, got '{e}'")))?;
        let k = a.y.iter().position(|v| v == y).ok_or_else(|| {
            Error::input(format!("--err {e}: '{y}' is not one of the --y columns"))
        })?;
        ierr[k] = find(c);
    }
    let ifit = if curve { None } else { a.fit.as_deref().map(col).transpose()? };
    let iseeds = find("seeds").or_else(|| find("runs"));
    let igroup: Vec<(String, usize)> =
        a.group.iter().filter_map(|g| find(g).map(|i| (g.clone(), i))).collect();
    let filters = a
        .filters
        .iter()
        .map(|f| {
            let (c, v) = f
                .split_once('=')
                .ok_or_else(|| Error::input(format!("--where wants COLUMN=VALUE, got '{f}'")))?;
            Ok((col(c)?, v.to_string()))
        })
        .collect::<gfmd::Result<Vec<_>>>()?;
    let mut out: Vec<Series> = Vec::new();
    for rec in rdr.records() {
        let rec = rec.map_err(|e| Error::input_at(e.to_string(), path))?;
        if filters.iter().any(|(c, v)| rec.get(*c) != Some(v.as_str())) {
            continue;
        }
        let mut name = label.to_string();
        for (g, i) in &igroup {
            name = format!("{name} {g}={}", rec.get(*i).unwrap_or(""));
        }
        let name = name.trim().to_string();
        let k = match out.iter().position(|s| s.label == name) {
            Some(k) => k,
            None => {
                out.push(Series { label: name, curve, points: Vec::new() });
                out.len() - 1
            }
        };
        let get = |i: Option<usize>| {
            i.and_then(|i| rec.get(i))
                .and_then(|v| v.trim().parse::<f64>().ok())
                .unwrap_or(f64::NAN)
        };
        let x = get(Some(ix));
        if ok(x, a.log_x) {
            out[k].points.push(Point {
                x,
                y: iy.iter().map(|i| get(Some(*i))).collect(),
                err: ierr.iter().map(|i| get(*i)).collect(),
                fit: get(ifit),
                seeds: get(iseeds),
            });
        }
    }
    Ok(out)
}

fn range(values: impl Iterator<Item = f64>, log: bool) -> (f64, f64) {
    let (mut lo, mut hi) = (f64::INFINITY, f64::NEG_INFINITY);
    for v in values {
        lo = lo.min(v);
        hi = hi.max(v);
    }
    if !lo.is_finite() {
        return (1.0, 10.0);
    }
    if log {
        (lo / 1.5, hi * 1.5)
    } else {
        let pad = ((hi - lo) * 0.05).max(1e-12 * hi.abs().max(1.0));
        (lo - pad, hi + pad)
    }
}

#[derive(Clone, Copy, clap::ValueEnum)]
enum Corner {
    UpperLeft,
    UpperRight,
    LowerLeft,
    LowerRight,
}

/// Tick labels: plain numbers (0.002, 20, 500) from 10⁻³ to 10⁵, powers of ten beyond.
fn tick(v: f64, log: bool) -> String {
    if v == 0.0 {
        return "0".into();
    }
    let decade = v.abs().log10().floor();
    let mantissa = v.abs() / 10f64.powf(decade);
    let (mantissa, decade) =
        if mantissa >= 9.999_999 { (1.0, decade + 1.0) } else { (mantissa, decade) };
    if (-3.0..5.0).contains(&decade) {
        // Enough decimals for the first significant digits, none trailing.
        let decimals =
            if log { (-decade).max(0.0) as usize } else { (2.0 - decade).max(0.0) as usize };
        let s = format!("{v:.decimals$}");
        if s.contains('.') {
            s.trim_end_matches('0').trim_end_matches('.').to_string()
        } else {
            s
        }
    } else if log {
        let sign = if v < 0.0 { "-" } else { "" };
        format!("{sign}{mantissa:.0}e{decade:.0}")
    } else {
        format!("{v:.1e}")
    }
}

/// The labelled and the light ticks of a log axis over [lo, hi]: 1, 2 and 5 of each decade over
/// up to four decades (1 of each beyond, so that labels do not run into each other), every
/// digit where fewer than three of those fall inside, so that both ends of a short range are
/// labelled; the light ones at every digit.
fn log_ticks(lo: f64, hi: f64) -> (Vec<f64>, Vec<f64>) {
    let (d0, d1) = (lo.log10().floor() as i32, hi.log10().ceil() as i32);
    let at = |mantissas: &[f64]| -> Vec<f64> {
        (d0..=d1)
            .flat_map(|d| mantissas.iter().map(move |m| m * 10f64.powi(d)))
            .filter(|v| *v >= lo * (1.0 - 1e-9) && *v <= hi * (1.0 + 1e-9))
            .collect()
    };
    let digits: Vec<f64> = (1..10).map(f64::from).collect();
    let mut bold = at(if d1 - d0 > 4 { &[1.0] } else { &[1.0, 2.0, 5.0] });
    if bold.len() < 3 {
        bold = at(&digits);
    }
    (bold, at(&digits))
}

/// Lowest and highest value panel k draws: points, their error bars, fits.
fn panel_values(series: &[Series], k: usize, log: bool) -> Vec<f64> {
    let mut v = Vec::new();
    for s in series {
        for p in &s.points {
            if !ok(p.y[k], log) {
                continue;
            }
            v.push(p.y[k]);
            if p.err[k].is_finite() {
                // On a log axis an error bar reaching down to (nearly) zero runs off the bottom
                // instead of stretching the axis over decades.
                let lo = p.y[k] - p.err[k];
                v.push(p.y[k] + p.err[k]);
                if !log || lo > 1e-3 * p.y[k] {
                    v.push(lo);
                }
            }
            if k == 0 && ok(p.fit, log) {
                v.push(p.fit);
            }
        }
    }
    v
}

fn draw_lines<DB: DrawingBackend>(
    root: &DrawingArea<DB, Shift>,
    a: &Lines,
    series: &[Series],
    k: usize,
) -> Result<(), String>
where
    DB::ErrorType: 'static,
{
    let (x0, x1) = range(series.iter().flat_map(|s| s.xy(k, a.log_y).map(|p| p.0)), a.log_x);
    let (y0, y1) = range(panel_values(series, k, a.log_y).into_iter(), a.log_y);
    let mut builder = ChartBuilder::on(root);
    let caption = if k == 0 { a.title.as_str() } else { "" };
    builder
        .caption(caption, ("sans-serif", 24))
        .margin(16)
        .x_label_area_size(48)
        .y_label_area_size(80);
    let y_label = a.y_label.get(k).cloned().unwrap_or_else(|| a.y[k].clone());
    macro_rules! body {
        ($chart:expr) => {{
            let mut chart = $chart;
            chart
                .configure_mesh()
                .x_desc(&a.x_label)
                .y_desc(&y_label)
                .x_label_formatter(&|v| tick(*v, a.log_x))
                .y_label_formatter(&|v| tick(*v, a.log_y))
                .label_style(("sans-serif", 15))
                .axis_desc_style(("sans-serif", 18))
                .draw()
                .map_err(|e| e.to_string())?;
            for (n, s) in series.iter().enumerate() {
                let color = Palette99::pick(n).to_rgba();
                let pts: Vec<(f64, f64)> = s.xy(k, a.log_y).collect();
                if pts.is_empty() {
                    continue;
                }
                if s.curve {
                    chart
                        .draw_series(LineSeries::new(pts, color.stroke_width(2)))
                        .map_err(|e| e.to_string())?
                        .label(&s.label)
                        .legend(move |(x, y)| {
                            PathElement::new(vec![(x, y), (x + 20, y)], color.stroke_width(2))
                        });
                    continue;
                }
                // Error bars: a vertical line from y − e to y + e (clipped to positive values on
                // a log axis).
                let bars = s
                    .points
                    .iter()
                    .filter(|p| ok(p.y[k], a.log_y) && p.err[k].is_finite() && p.err[k] > 0.0)
                    .map(|p| {
                        let lo = if a.log_y && p.y[k] - p.err[k] <= 1e-3 * p.y[k] {
                            y0
                        } else {
                            p.y[k] - p.err[k]
                        };
                        PathElement::new(
                            vec![(p.x, lo.max(y0)), (p.x, (p.y[k] + p.err[k]).min(y1))],
                            color.stroke_width(2),
                        )
                    });
                chart.draw_series(bars).map_err(|e| e.to_string())?;
                chart
                    .draw_series(pts.iter().map(|p| Circle::new(*p, 4, color.filled())))
                    .map_err(|e| e.to_string())?
                    .label(&s.label)
                    .legend(move |(x, y)| Circle::new((x + 10, y), 4, color.filled()));
                if a.join {
                    chart
                        .draw_series(LineSeries::new(pts.iter().copied(), color.stroke_width(1)))
                        .map_err(|e| e.to_string())?;
                }
                let fit: Vec<(f64, f64)> = s
                    .points
                    .iter()
                    .filter(|p| k == 0 && ok(p.fit, a.log_y))
                    .map(|p| (p.x, p.fit))
                    .collect();
                if !fit.is_empty() {
                    chart
                        .draw_series(LineSeries::new(fit, BLACK.stroke_width(2)))
                        .map_err(|e| e.to_string())?;
                }
            }
            // Reference power laws through the geometric middle of the data.
            let (xm, ym) = ((x0 * x1).sqrt(), (y0 * y1).sqrt());
            for (n, slope) in a.slopes.iter().enumerate() {
                let f = |x: f64| ym * (x / xm).powf(*slope);
                let pts: Vec<(f64, f64)> = (0..=50)
                    .map(|i| x0 * (x1 / x0).powf(i as f64 / 50.0))
                    .map(|x| (x, f(x)))
                    .filter(|p| p.1 >= y0 && p.1 <= y1)
                    .collect();
                let style = if n % 2 == 0 {
                    BLACK.stroke_width(2)
                } else {
                    RGBColor(90, 90, 90).stroke_width(2)
                };
                chart
                    .draw_series(DashedLineSeries::new(pts, 8, 5, style))
                    .map_err(|e| e.to_string())?
                    .label(format!("∝ x^{slope}"))
                    .legend(move |(x, y)| PathElement::new(vec![(x, y), (x + 20, y)], style));
            }
            chart
                .configure_series_labels()
                .background_style(WHITE.mix(0.85))
                .border_style(BLACK)
                .label_font(("sans-serif", 15))
                .position(match a.legend {
                    Corner::UpperLeft => SeriesLabelPosition::UpperLeft,
                    Corner::UpperRight => SeriesLabelPosition::UpperRight,
                    Corner::LowerLeft => SeriesLabelPosition::LowerLeft,
                    Corner::LowerRight => SeriesLabelPosition::LowerRight,
                })
                .draw()
                .map_err(|e| e.to_string())?;
        }};
    }
    let ((xb, xl), (yb, yl)) = (log_ticks(x0, x1), log_ticks(y0, y1));
    let log_x = || (x0..x1).log_scale().with_key_points(xb.clone()).with_light_points(xl.clone());
    let log_y = || (y0..y1).log_scale().with_key_points(yb.clone()).with_light_points(yl.clone());
    match (a.log_x, a.log_y) {
        (true, true) => {
            body!(builder.build_cartesian_2d(log_x(), log_y()).map_err(|e| e.to_string())?)
        }
        (true, false) => {
            body!(builder.build_cartesian_2d(log_x(), y0..y1).map_err(|e| e.to_string())?)
        }
        (false, true) => {
            body!(builder.build_cartesian_2d(x0..x1, log_y()).map_err(|e| e.to_string())?)
        }
        (false, false) => {
            body!(builder.build_cartesian_2d(x0..x1, y0..y1).map_err(|e| e.to_string())?)
        }
    }
    Ok(())
}

/// All panels, side by side.
fn draw_panels<DB: DrawingBackend>(
    root: DrawingArea<DB, Shift>,
    a: &Lines,
    series: &[Series],
) -> Result<(), String>
where
    DB::ErrorType: 'static,
{
    root.fill(&WHITE).map_err(|e| e.to_string())?;
    for (k, area) in root.split_evenly((1, a.y.len())).iter().enumerate() {
        draw_lines(area, a, series, k)?;
    }
    root.present().map_err(|e| e.to_string())
}

/// The plotted data, one row per point: series, kind (points or curve), x, each panel's y (and
/// its error where --err gives one), the fit, and the number of seeds where the input says it.
fn lines(a: &Lines) -> gfmd::Result<()> {
    if a.inputs.is_empty() && a.curves.is_empty() {
        return Err(Error::input("give at least one --input or --curve"));
    }
    if let Some(s) = a.slopes.iter().find(|s| !s.is_finite()) {
        return Err(Error::input(format!("--slope must be a finite exponent, got {s}")));
    }
    let mut series = Vec::new();
    for spec in &a.inputs {
        series.extend(read_series(a, spec, false)?);
    }
    for spec in &a.curves {
        for mut s in read_series(a, spec, true)? {
            // A curve is a function of x: drawn in x order whatever the table's row order.
            s.points.sort_by(|p, q| p.x.total_cmp(&q.x));
            series.push(s);
        }
    }
    if (0..a.y.len()).all(|k| series.iter().all(|s| s.xy(k, a.log_y).next().is_none())) {
        return Err(Error::input(format!(
            "nothing to plot: no row has a drawable {} and {}",
            a.x,
            a.y.join(" or ")
        )));
    }
    // Columns in a fixed order (the map would sort them): y's, then errors, then the fit.
    let mut w = csv::Writer::from_writer(Vec::new());
    let mut header = vec!["series".to_string(), "kind".into(), a.x.clone()];
    for y in &a.y {
        header.push(y.clone());
        if a.errors.iter().any(|e| e.split_once('=').map(|p| p.0) == Some(y)) {
            header.push(format!("{y}_err"));
        }
    }
    if let Some(f) = &a.fit {
        header.push(f.clone());
    }
    // An ensemble's points say how many seeds each is over.
    let with_seeds = series.iter().any(|s| s.points.iter().any(|p| p.seeds.is_finite()));
    if with_seeds {
        header.push("seeds".into());
    }
    w.write_record(&header).map_err(csv_fail)?;
    let cell = |v: f64| if v.is_finite() { format!("{v:e}") } else { String::new() };
    for s in &series {
        for p in &s.points {
            let mut row = vec![
                s.label.clone(),
                if s.curve { "curve" } else { "points" }.to_string(),
                cell(p.x),
            ];
            for (k, y) in a.y.iter().enumerate() {
                row.push(cell(p.y[k]));
                if a.errors.iter().any(|e| e.split_once('=').map(|p| p.0) == Some(y)) {
                    row.push(cell(p.err[k]));
                }
            }
            if a.fit.is_some() {
                row.push(cell(p.fit));
            }
            if with_seeds {
                row.push(if p.seeds.is_finite() { format!("{}", p.seeds) } else { String::new() });
            }
            w.write_record(&row).map_err(csv_fail)?;
        }
    }
    let csv = String::from_utf8(w.into_inner().map_err(|e| Error::Failed(e.to_string()))?)
        .map_err(|e| Error::Failed(e.to_string()))?;
    // The three files are drawn to temporaries and moved into place together.
    let mut commit = Commit::new();
    let size = (900 * a.y.len() as u32, 650);
    let png = with_ext(&a.output, "png");
    let tmp = commit.stage_path(&png)?;
    draw_panels(BitMapBackend::new(&tmp, size).into_drawing_area(), a, &series)
        .map_err(|e| fail(&png, e))?;
    let svg = with_ext(&a.output, "svg");
    let tmp = commit.stage_path(&svg)?;
    draw_panels(SVGBackend::new(&tmp, size).into_drawing_area(), a, &series)
        .map_err(|e| fail(&svg, e))?;
    let data = a.data.clone().unwrap_or_else(|| with_ext(&a.output, "csv"));
    commit.stage(&data, |w| {
        w.write_all(csv.as_bytes()).map_err(|e| Error::io("cannot write", &data, e))
    })?;
    commit.finish()
}

fn draw_map<DB: DrawingBackend>(
    root: DrawingArea<DB, Shift>,
    title: &str,
    cells: &[(usize, usize, f64, bool)],
    step: usize,
    side: (usize, usize),
    hr: (f64, f64),
) -> Result<(), String>
where
    DB::ErrorType: 'static,
{
    root.fill(&WHITE).map_err(|e| e.to_string())?;
    let mut chart = ChartBuilder::on(&root)
        .caption(title, ("sans-serif", 22))
        .margin(12)
        .x_label_area_size(36)
        .y_label_area_size(48)
        .build_cartesian_2d(0..side.0, 0..side.1)
        .map_err(|e| e.to_string())?;
    chart
        .configure_mesh()
        .disable_mesh()
        .label_style(("sans-serif", 14))
        .x_desc("x (nodes)")
        .y_desc("y (nodes)")
        .draw()
        .map_err(|e| e.to_string())?;
    chart
        .draw_series(cells.iter().map(|&(x, y, h, contact)| {
            let t = ((h - hr.0) / (hr.1 - hr.0)).clamp(0.0, 1.0);
            let color = if contact {
                RGBColor(255, 220, 40)
            } else {
                let v = (30.0 + 170.0 * t) as u8;
                RGBColor(v / 3, v / 2, v)
            };
            Rectangle::new(
                [(x, y), ((x + step).min(side.0), (y + step).min(side.1))],
                color.filled(),
            )
        }))
        .map_err(|e| e.to_string())?;
    root.present().map_err(|e| e.to_string())
}

fn map(a: &Map) -> gfmd::Result<()> {
    if !(16..=8192).contains(&a.pixels) {
        return Err(Error::input(format!("--pixels must lie in 16 ..= 8192, got {}", a.pixels)));
    }
    let h = read_field(&a.heights)?;
    let (labels, _) = read_labels(&a.labels)?;
    if labels.dim() != h.data.dim() {
        return Err(Error::input(format!(
            "heights are {:?} but labels are {:?}",
            h.data.dim(),
            labels.dim()
        )));
    }
    let (ny, nx) = h.data.dim();
    let cells_for = |pixels: usize| {
        let step = nx.max(ny).div_ceil(pixels.max(1)).max(1);
        let mut cells = Vec::new();
        for y in (0..ny).step_by(step) {
            for x in (0..nx).step_by(step) {
                // A coarse cell is in contact if any of its nodes is.
                let contact = (y..(y + step).min(ny))
                    .any(|yy| (x..(x + step).min(nx)).any(|xx| labels[[yy, xx]] != 0));
                cells.push((x, y, h.data[[y, x]], contact));
            }
        }
        (cells, step)
    };
    let hr = (
        h.data.iter().copied().fold(f64::INFINITY, f64::min),
        h.data.iter().copied().fold(f64::NEG_INFINITY, f64::max),
    );
    if !(hr.0.is_finite() && hr.1.is_finite()) {
        return Err(Error::input_at(
            "the heights have undefined or infinite values (fill them first)",
            &a.heights,
        ));
    }
    let (cells, step) = cells_for(a.pixels);
    let mut commit = Commit::new();
    let png = with_ext(&a.output, "png");
    let tmp = commit.stage_path(&png)?;
    draw_map(
        BitMapBackend::new(&tmp, (760, 760)).into_drawing_area(),
        &a.title,
        &cells,
        step,
        (nx, ny),
        hr,
    )
    .map_err(|e| fail(&png, e))?;
    // The SVG holds one rectangle per cell: a coarser map keeps it small.
    let (svg_cells, svg_step) = cells_for(a.pixels.min(128));
    let svg = with_ext(&a.output, "svg");
    let tmp = commit.stage_path(&svg)?;
    draw_map(
        SVGBackend::new(&tmp, (760, 760)).into_drawing_area(),
        &a.title,
        &svg_cells,
        svg_step,
        (nx, ny),
        hr,
    )
    .map_err(|e| fail(&svg, e))?;
    let mut w = csv::Writer::from_writer(Vec::new());
    w.write_record(["x", "y", "height", "contact"]).map_err(csv_fail)?;
    for (x, y, hv, c) in &cells {
        w.write_record([x.to_string(), y.to_string(), format!("{hv:e}"), (*c as u8).to_string()])
            .map_err(csv_fail)?;
    }
    let csv = w.into_inner().map_err(|e| Error::Failed(e.to_string()))?;
    let data = with_ext(&a.output, "csv");
    commit.stage(&data, |w| w.write_all(&csv).map_err(|e| Error::io("cannot write", &data, e)))?;
    commit.finish()
}

fn csv_fail(e: csv::Error) -> Error {
    Error::Failed(format!("cannot write the plotted data: {e}"))
}

fn main() -> std::process::ExitCode {
    gfmd_cli::run("plot-figure", || {
        let args = gfmd_cli::parse::<Args>();
        plotters::style::register_font("sans-serif", FontStyle::Normal, FONT)
            .map_err(|_| Error::Failed("the embedded font is unreadable".into()))?;
        match &args.kind {
            Kind::Lines(a) => lines(a),
            Kind::Map(a) => map(a),
        }
    })
}
