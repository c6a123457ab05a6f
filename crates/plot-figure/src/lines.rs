//! The `lines` figure: series of points and curves in panels side by side, and the plotted
//! data beside them.

use crate::args::Lines;
use crate::axes::{log_ticks, range, tick};
use crate::guides::{guides, Guide};
use crate::legend::{draw_legend, Entry, Glyph, Stroke};
use crate::output::{check_prefix, csv_fail, fail, with_ext};
use crate::series::{ok, read_series, Drawn, Point, Series};
use crate::text::{draw_label, Align, Direction};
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
    guides: &[Guide],
    k: usize,
) -> Result<(), String>
where
    DB::ErrorType: 'static,
{
    let ((x0, x1), (y0, y1)) = panel_ranges(a, series, k)?;
    let mut builder = ChartBuilder::on(root);
    // The axes' names are drawn by Panel::axis_names, beyond the tick labels.
    builder.margin(16).x_label_area_size(58).y_label_area_size(90);
    let y_label = a.y_label.get(k).cloned().unwrap_or_else(|| a.y[k].clone());
    let panel = Panel { a, series, guides, k, x: (x0, x1), y: (y0, y1), y_label, root };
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
struct Panel<'a, DB: DrawingBackend> {
    a: &'a Lines,
    series: &'a [Series],
    guides: &'a [Guide],
    /// Which panel: the column a.y[k].
    k: usize,
    x: (f64, f64),
    y: (f64, f64),
    y_label: String,
    /// The panel's whole area, axes' names included.
    root: &'a DrawingArea<DB, Shift>,
}

/// A panel's chart on linear or logarithmic axes.
type Chart<'c, DB, X, Y> = ChartContext<'c, DB, Cartesian2d<X, Y>>;

/// What a panel's points showed that the legend explains: error bars, single-seed points.
#[derive(Default)]
struct Shown {
    bars: bool,
    single: bool,
}

impl<DB: DrawingBackend> Panel<'_, DB>
where
    DB::ErrorType: 'static,
{
    /// The mesh, every series, the guides, the legend and the axes' names, in that order.
    fn draw<'c, X, Y>(&self, chart: &mut Chart<'c, DB, X, Y>) -> Result<(), String>
    where
        DB: 'c,
        X: Ranged<ValueType = f64> + ValueFormatter<f64>,
        Y: Ranged<ValueType = f64> + ValueFormatter<f64>,
    {
        let a = self.a;
        chart
            .configure_mesh()
            .x_label_formatter(&|v| tick(*v, a.log_x))
            .y_label_formatter(&|v| tick(*v, a.log_y))
            .label_style(("sans-serif", 15))
            .draw()
            .map_err(|e| e.to_string())?;
        let mut entries = Vec::new();
        let mut shown = Shown::default();
        for (n, s) in self.series.iter().enumerate() {
            let color = Palette99::pick(n).to_rgba();
            let pts: Vec<(f64, f64)> = s.xy(self.k, a.log_y).collect();
            if pts.is_empty() {
                continue;
            }
            if s.drawn == Drawn::Reference {
                draw_reference(chart, &pts)?;
                entries.push(Entry { glyph: Glyph::Reference, label: s.label.clone() });
                continue;
            }
            if s.drawn == Drawn::Curve {
                chart
                    .draw_series(LineSeries::new(pts, color.stroke_width(2)))
                    .map_err(|e| e.to_string())?;
                entries.push(Entry {
                    glyph: Glyph::Line(color, 2, Stroke::Solid),
                    label: s.label.clone(),
                });
                continue;
            }
            let this = self.draw_points(chart, s, color)?;
            shown.bars |= this.bars;
            shown.single |= this.single;
            entries.push(Entry { glyph: Glyph::Marker(color), label: s.label.clone() });
        }
        entries.extend(self.draw_guides(chart)?);
        if shown.bars {
            entries.push(Entry { glyph: Glyph::ErrorBar, label: a.err_label.clone() });
        }
        if shown.single {
            entries.push(Entry { glyph: Glyph::Hollow, label: "1 seed (no error bar)".into() });
        }
        draw_legend(&chart.plotting_area().strip_coord_spec(), &entries, a.legend)?;
        self.axis_names(chart)
    }

    /// The names of the x axis (below its tick labels) and the y axis (left of its tick
    /// labels, reading upwards), bars over their letters.
    fn axis_names<'c, X, Y>(&self, chart: &Chart<'c, DB, X, Y>) -> Result<(), String>
    where
        DB: 'c,
        X: Ranged<ValueType = f64> + ValueFormatter<f64>,
        Y: Ranged<ValueType = f64> + ValueFormatter<f64>,
    {
        let (xr, yr) = chart.plotting_area().get_pixel_range();
        let base = self.root.get_base_pixel();
        let (xm, ym) = ((xr.start + xr.end) / 2 - base.0, (yr.start + yr.end) / 2 - base.1);
        let below = (xm, yr.end - base.1 + 28);
        draw_label(self.root, &self.a.x_label, 18.0, below, Align::Centre, Direction::Across)?;
        let left = (xr.start - base.0 - 86, ym);
        draw_label(self.root, &self.y_label, 18.0, left, Align::Centre, Direction::Up)
    }

    /// A series of points: its error bars, the markers (hollow where a point is a mean over
    /// one seed), the joining line, the fit.
    fn draw_points<'c, X, Y>(
        &self,
        chart: &mut Chart<'c, DB, X, Y>,
        s: &Series,
        color: RGBAColor,
    ) -> Result<Shown, String>
    where
        DB: 'c,
        X: Ranged<ValueType = f64> + ValueFormatter<f64>,
        Y: Ranged<ValueType = f64> + ValueFormatter<f64>,
    {
        let (a, k, (y0, y1)) = (self.a, self.k, self.y);
        let drawn: Vec<_> = s.points.iter().filter(|p| ok(p.y[k], a.log_y)).collect();
        // Error bars: a vertical line from y − e to y + e (clipped to positive values on
        // a log axis).
        let with_bar: Vec<_> =
            drawn.iter().filter(|p| p.err[k].is_finite() && p.err[k] > 0.0).collect();
        let bars = with_bar.iter().map(|p| {
            let lo =
                if a.log_y && p.y[k] - p.err[k] <= 1e-3 * p.y[k] { y0 } else { p.y[k] - p.err[k] };
            PathElement::new(
                vec![(p.x, lo.max(y0)), (p.x, (p.y[k] + p.err[k]).min(y1))],
                color.stroke_width(2),
            )
        });
        chart.draw_series(bars).map_err(|e| e.to_string())?;
        let (single, many): (Vec<&Point>, Vec<&Point>) =
            drawn.iter().partition(|p| p.single_seed(k));
        chart
            .draw_series(many.iter().map(|p| Circle::new((p.x, p.y[k]), 4, color.filled())))
            .map_err(|e| e.to_string())?;
        chart
            .draw_series(single.iter().map(|p| {
                // A hollow square: a mean over one seed.
                EmptyElement::at((p.x, p.y[k]))
                    + Rectangle::new([(-5, -5), (5, 5)], WHITE.filled())
                    + Rectangle::new([(-5, -5), (5, 5)], color.stroke_width(2))
            }))
            .map_err(|e| e.to_string())?;
        if a.join {
            chart
                .draw_series(LineSeries::new(
                    drawn.iter().map(|p| (p.x, p.y[k])),
                    color.stroke_width(1),
                ))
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
        Ok(Shown { bars: !with_bar.is_empty(), single: !single.is_empty() })
    }

    /// The guides y ∝ x^S, each through its anchor over its part of the x axis, and their
    /// legend entries.
    fn draw_guides<'c, X, Y>(&self, chart: &mut Chart<'c, DB, X, Y>) -> Result<Vec<Entry>, String>
    where
        DB: 'c,
        X: Ranged<ValueType = f64> + ValueFormatter<f64>,
        Y: Ranged<ValueType = f64> + ValueFormatter<f64>,
    {
        let (y0, y1) = self.y;
        let mut entries = Vec::new();
        for (n, g) in self.guides.iter().enumerate() {
            let ((xa, ya), (s0, s1)) = g.placement(self.a, self.series, self.k, self.x, self.y);
            let f = |x: f64| ya * (x / xa).powf(g.exponent);
            let pts: Vec<(f64, f64)> = (0..=50)
                .map(|i| {
                    let t = i as f64 / 50.0;
                    if self.a.log_x {
                        s0 * (s1 / s0).powf(t)
                    } else {
                        s0 + t * (s1 - s0)
                    }
                })
                .map(|x| (x, f(x)))
                .filter(|p| p.1 >= y0 && p.1 <= y1)
                .collect();
            let color = if n % 2 == 0 { BLACK.to_rgba() } else { RGBColor(90, 90, 90).to_rgba() };
            let style = color.stroke_width(2);
            match g.stroke {
                Stroke::Solid => chart.draw_series(LineSeries::new(pts, style)).map(|_| ()),
                Stroke::Dashed => {
                    chart.draw_series(DashedLineSeries::new(pts, 8, 5, style)).map(|_| ())
                }
            }
            .map_err(|e| e.to_string())?;
            entries.push(Entry { glyph: Glyph::Line(color, 2, g.stroke), label: g.label.clone() });
        }
        Ok(entries)
    }
}

/// Quoted values: black open circles with a cross, distinct from every coloured series.
fn draw_reference<'c, DB, X, Y>(
    chart: &mut Chart<'c, DB, X, Y>,
    pts: &[(f64, f64)],
) -> Result<(), String>
where
    DB: DrawingBackend + 'c,
    DB::ErrorType: 'static,
    X: Ranged<ValueType = f64> + ValueFormatter<f64>,
    Y: Ranged<ValueType = f64> + ValueFormatter<f64>,
{
    chart
        .draw_series(pts.iter().map(|p| {
            EmptyElement::at(*p)
                + Circle::new((0, 0), 8, BLACK.stroke_width(2))
                + Cross::new((0, 0), 5, BLACK.stroke_width(2))
        }))
        .map_err(|e| e.to_string())?;
    Ok(())
}

/// All panels side by side, under the title.
fn draw_panels<DB: DrawingBackend>(
    root: DrawingArea<DB, Shift>,
    a: &Lines,
    series: &[Series],
    guides: &[Guide],
) -> Result<(), String>
where
    DB::ErrorType: 'static,
{
    root.fill(&WHITE).map_err(|e| e.to_string())?;
    let panels = if a.title.is_empty() {
        root.clone()
    } else {
        let (top, rest) = root.split_vertically(TITLE_HEIGHT);
        let middle = top.dim_in_pixel().0 as i32 / 2;
        draw_label(&top, &a.title, 24.0, (middle, 10), Align::Centre, Direction::Across)?;
        rest
    };
    for (k, area) in panels.split_evenly((1, a.y.len())).iter().enumerate() {
        draw_lines(area, a, series, guides, k)?;
    }
    root.present().map_err(|e| e.to_string())
}

/// The height of the title's strip above the panels, in pixels.
const TITLE_HEIGHT: u32 = 40;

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
    let guides = guides(a)?;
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
    let size = (900 * a.y.len() as u32, 650 + if a.title.is_empty() { 0 } else { TITLE_HEIGHT });
    let tmp = commit.stage_path(&png)?;
    draw_panels(BitMapBackend::new(&tmp, size).into_drawing_area(), a, &series, &guides)
        .map_err(|e| fail(&png, e))?;
    let tmp = commit.stage_path(&svg)?;
    draw_panels(SVGBackend::new(&tmp, size).into_drawing_area(), a, &series, &guides)
        .map_err(|e| fail(&svg, e))?;
    commit.stage(&data, |w| {
        w.write_all(csv.as_bytes()).map_err(|e| Error::io("cannot write", &data, e))
    })?;
    commit.finish()
}

/// The plotted data, one row per point: series, kind (points, curve or reference), x, each
/// panel's y (and its error where --err gives one, and its own number of seeds where the input
/// gives `Y_seeds`), the fit, and the number of seeds where the input says it.
fn plotted_data(a: &Lines, series: &[Series]) -> gfmd::Result<String> {
    // Columns in a fixed order (the map would sort them): y's, then errors, then the fit.
    let mut w = csv::Writer::from_writer(Vec::new());
    let mut header = vec!["series".to_string(), "kind".into(), a.x.clone()];
    // Per-quantity seed counts (`Y_seeds`) where an input gives them.
    let panel_seeds: Vec<bool> = (0..a.y.len())
        .map(|k| series.iter().any(|s| s.points.iter().any(|p| p.panel_seeds[k].is_finite())))
        .collect();
    for (k, y) in a.y.iter().enumerate() {
        header.push(y.clone());
        if a.errors.iter().any(|e| e.split_once('=').map(|p| p.0) == Some(y)) {
            header.push(format!("{y}_err"));
        }
        if panel_seeds[k] {
            header.push(format!("{y}_seeds"));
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
                if panel_seeds[k] {
                    let n = p.panel_seeds[k];
                    row.push(if n.is_finite() { format!("{n}") } else { String::new() });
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
