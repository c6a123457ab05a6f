//! The `lines` figure: series of points and curves in panels side by side, and the plotted
//! data beside them.

use crate::args::{Corner, Lines};
use crate::axes::{log_ticks, range, tick};
use crate::output::{check_prefix, csv_fail, fail, with_ext};
use crate::series::{ok, read_series, Drawn, Series};
use gfmd::field::Commit;
use gfmd::Error;
use gfmd_cli::{key_and_path, File, KeyEnd};
use plotters::coord::ranged1d::{Ranged, ValueFormatter};
use plotters::coord::Shift;
use plotters::prelude::*;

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

/// The lowest and highest value an axis shows.
type Span = (f64, f64);

fn too_wide(column: &str) -> String {
    format!("cannot draw an axis over column '{column}': the range of its values is not finite")
}

/// The x and y ranges of panel k, or which of its axes cannot be drawn.
fn panel_ranges(a: &Lines, series: &[Series], k: usize) -> Result<(Span, Span), String> {
    let x = range(series.iter().flat_map(|s| s.xy(k, a.log_y).map(|p| p.0)), a.log_x)
        .ok_or_else(|| too_wide(&a.x))?;
    let y = range(panel_values(series, k, a.log_y).into_iter(), a.log_y)
        .ok_or_else(|| too_wide(&a.y[k]))?;
    Ok((x, y))
}

/// Panel k of the figure, on its own axes.
fn draw_lines<DB: DrawingBackend>(
    root: &DrawingArea<DB, Shift>,
    a: &Lines,
    series: &[Series],
    k: usize,
) -> Result<(), String>
where
    DB::ErrorType: 'static,
{
    let ((x0, x1), (y0, y1)) = panel_ranges(a, series, k)?;
    let mut builder = ChartBuilder::on(root);
    let caption = if k == 0 { a.title.as_str() } else { "" };
    builder
        .caption(caption, ("sans-serif", 24))
        .margin(16)
        .x_label_area_size(48)
        .y_label_area_size(80);
    let y_label = a.y_label.get(k).cloned().unwrap_or_else(|| a.y[k].clone());
    let panel = Panel { a, series, k, x: (x0, x1), y: (y0, y1), y_label };
    let ((xb, xl), (yb, yl)) = (log_ticks(x0, x1), log_ticks(y0, y1));
    let log_x = || (x0..x1).log_scale().with_key_points(xb.clone()).with_light_points(xl.clone());
    let log_y = || (y0..y1).log_scale().with_key_points(yb.clone()).with_light_points(yl.clone());
    match (a.log_x, a.log_y) {
        (true, true) => panel
            .draw(&mut builder.build_cartesian_2d(log_x(), log_y()).map_err(|e| e.to_string())?),
        (true, false) => {
            panel.draw(&mut builder.build_cartesian_2d(log_x(), y0..y1).map_err(|e| e.to_string())?)
        }
        (false, true) => {
            panel.draw(&mut builder.build_cartesian_2d(x0..x1, log_y()).map_err(|e| e.to_string())?)
        }
        (false, false) => {
            panel.draw(&mut builder.build_cartesian_2d(x0..x1, y0..y1).map_err(|e| e.to_string())?)
        }
    }
}

/// What one panel draws and the ranges of its axes, whichever kind of axes they are.
struct Panel<'a> {
    a: &'a Lines,
    series: &'a [Series],
    /// Which panel: the column a.y[k].
    k: usize,
    x: (f64, f64),
    y: (f64, f64),
    y_label: String,
}

/// A panel's chart on linear or logarithmic axes.
type Chart<'c, DB, X, Y> = ChartContext<'c, DB, Cartesian2d<X, Y>>;

impl Panel<'_> {
    /// The mesh, every series, the reference slopes and the legend, in that order.
    fn draw<'c, DB, X, Y>(&self, chart: &mut Chart<'c, DB, X, Y>) -> Result<(), String>
    where
        DB: DrawingBackend + 'c,
        DB::ErrorType: 'static,
        X: Ranged<ValueType = f64> + ValueFormatter<f64>,
        Y: Ranged<ValueType = f64> + ValueFormatter<f64>,
    {
        let a = self.a;
        chart
            .configure_mesh()
            .x_desc(&a.x_label)
            .y_desc(&self.y_label)
            .x_label_formatter(&|v| tick(*v, a.log_x))
            .y_label_formatter(&|v| tick(*v, a.log_y))
            .label_style(("sans-serif", 15))
            .axis_desc_style(("sans-serif", 18))
            .draw()
            .map_err(|e| e.to_string())?;
        for (n, s) in self.series.iter().enumerate() {
            let color = Palette99::pick(n).to_rgba();
            let pts: Vec<(f64, f64)> = s.xy(self.k, a.log_y).collect();
            if pts.is_empty() {
                continue;
            }
            if s.drawn == Drawn::Reference {
                draw_reference(chart, s, &pts)?;
                continue;
            }
            if s.drawn == Drawn::Curve {
                chart
                    .draw_series(LineSeries::new(pts, color.stroke_width(2)))
                    .map_err(|e| e.to_string())?
                    .label(&s.label)
                    .legend(move |(x, y)| {
                        PathElement::new(vec![(x, y), (x + 20, y)], color.stroke_width(2))
                    });
                continue;
            }
            self.draw_points(chart, s, &pts, color)?;
        }
        self.draw_slopes(chart)?;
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
            .map_err(|e| e.to_string())
    }

    /// A series of points: its error bars, the markers, the joining line, the fit.
    fn draw_points<'c, DB, X, Y>(
        &self,
        chart: &mut Chart<'c, DB, X, Y>,
        s: &Series,
        pts: &[(f64, f64)],
        color: RGBAColor,
    ) -> Result<(), String>
    where
        DB: DrawingBackend + 'c,
        DB::ErrorType: 'static,
        X: Ranged<ValueType = f64> + ValueFormatter<f64>,
        Y: Ranged<ValueType = f64> + ValueFormatter<f64>,
    {
        let (a, k, (y0, y1)) = (self.a, self.k, self.y);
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
        Ok(())
    }

    /// Reference power laws through the geometric middle of the data.
    fn draw_slopes<'c, DB, X, Y>(&self, chart: &mut Chart<'c, DB, X, Y>) -> Result<(), String>
    where
        DB: DrawingBackend + 'c,
        DB::ErrorType: 'static,
        X: Ranged<ValueType = f64> + ValueFormatter<f64>,
        Y: Ranged<ValueType = f64> + ValueFormatter<f64>,
    {
        let ((x0, x1), (y0, y1)) = (self.x, self.y);
        let (xm, ym) = ((x0 * x1).sqrt(), (y0 * y1).sqrt());
        for (n, slope) in self.a.slopes.iter().enumerate() {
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
        Ok(())
    }
}

/// Quoted values: black open circles with a cross, distinct from every coloured series.
fn draw_reference<'c, DB, X, Y>(
    chart: &mut Chart<'c, DB, X, Y>,
    s: &Series,
    pts: &[(f64, f64)],
) -> Result<(), String>
where
    DB: DrawingBackend + 'c,
    DB::ErrorType: 'static,
    X: Ranged<ValueType = f64> + ValueFormatter<f64>,
    Y: Ranged<ValueType = f64> + ValueFormatter<f64>,
{
    // The same marker in the legend, in the backend's pixel coordinates.
    let marker = |c: (i32, i32)| {
        EmptyElement::at(c)
            + Circle::new((0, 0), 8, BLACK.stroke_width(2))
            + Cross::new((0, 0), 5, BLACK.stroke_width(2))
    };
    chart
        .draw_series(pts.iter().map(|p| {
            EmptyElement::at(*p)
                + Circle::new((0, 0), 8, BLACK.stroke_width(2))
                + Cross::new((0, 0), 5, BLACK.stroke_width(2))
        }))
        .map_err(|e| e.to_string())?
        .label(&s.label)
        .legend(move |(x, y)| marker((x + 10, y)));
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

/// The `lines` figure: PREFIX.png, PREFIX.svg and the plotted data (PREFIX.csv or --data),
/// moved into place together.
pub fn lines(a: &Lines) -> gfmd::Result<()> {
    check_prefix(&a.output)?;
    let (png, svg) = (with_ext(&a.output, "png"), with_ext(&a.output, "svg"));
    let data = a.data.clone().unwrap_or_else(|| with_ext(&a.output, "csv"));
    let tables: Vec<_> = a
        .inputs
        .iter()
        .chain(&a.curves)
        .chain(&a.references)
        .filter_map(|s| key_and_path(s, KeyEnd::Last))
        .collect();
    let tables: Vec<File> = tables.iter().map(|(_, p)| File::Plain(p)).collect();
    let outputs = [File::Plain(&png), File::Plain(&svg), File::Flag("--data", &data)];
    gfmd_cli::check_outputs(&tables, &outputs)?;
    if a.inputs.is_empty() && a.curves.is_empty() && a.references.is_empty() {
        return Err(Error::input("give at least one --input, --curve or --reference"));
    }
    if let Some(s) = a.slopes.iter().find(|s| !s.is_finite()) {
        return Err(Error::input(format!("--slope must be a finite exponent, got {s}")));
    }
    let mut series = Vec::new();
    for spec in &a.inputs {
        series.extend(read_series(a, spec, Drawn::Points)?);
    }
    for spec in &a.references {
        series.extend(read_series(a, spec, Drawn::Reference)?);
    }
    for spec in &a.curves {
        for mut s in read_series(a, spec, Drawn::Curve)? {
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
    // Axes over values near ±1.8e308 have no finite width: refused before anything is drawn.
    for k in 0..a.y.len() {
        panel_ranges(a, &series, k).map_err(Error::input)?;
    }
    let csv = plotted_data(a, &series)?;
    // The three files are drawn to temporaries and moved into place together.
    let mut commit = Commit::new();
    let size = (900 * a.y.len() as u32, 650);
    let tmp = commit.stage_path(&png)?;
    draw_panels(BitMapBackend::new(&tmp, size).into_drawing_area(), a, &series)
        .map_err(|e| fail(&png, e))?;
    let tmp = commit.stage_path(&svg)?;
    draw_panels(SVGBackend::new(&tmp, size).into_drawing_area(), a, &series)
        .map_err(|e| fail(&svg, e))?;
    commit.stage(&data, |w| {
        w.write_all(csv.as_bytes()).map_err(|e| Error::io("cannot write", &data, e))
    })?;
    commit.finish()
}

/// The plotted data, one row per point: series, kind (points, curve or reference), x, each panel's y (and
/// its error where --err gives one), the fit, and the number of seeds where the input says it.
fn plotted_data(a: &Lines, series: &[Series]) -> gfmd::Result<String> {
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
    for s in series {
        for p in &s.points {
            let mut row = vec![s.label.clone(), s.drawn.name().to_string(), cell(p.x)];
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
    String::from_utf8(w.into_inner().map_err(|e| Error::Failed(e.to_string()))?)
        .map_err(|e| Error::Failed(e.to_string()))
}
