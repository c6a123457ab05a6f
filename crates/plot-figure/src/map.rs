//! The `map` figure: a height map with the contact clusters marked (paper Fig. 1), its axes in
//! the sidecar's length unit (nodes without one), a colour bar of the heights and a legend.

use crate::args::Map;
use crate::axes::{length_unit, tick};
use crate::output::{check_prefix, csv_fail, fail, with_ext};
use crate::text::{draw_label, Align, Direction};
use gfmd::field::{read_field, read_labels, Commit, Sidecar};
use gfmd::Error;
use gfmd_import::metres_per;
use plotters::coord::Shift;
use plotters::prelude::*;

/// The colour of the contact overlay.
const CONTACT: RGBColor = RGBColor(255, 220, 40);

/// The colour of a node out of contact: blue, lighter the higher, `t` the height on [0, 1].
fn shade(t: f64) -> RGBColor {
    let v = (30.0 + 170.0 * t.clamp(0.0, 1.0)) as u8;
    RGBColor(v / 3, v / 2, v)
}

/// The units a map is drawn in: node spacings and heights in the sidecar's length unit, scaled
/// to an SI prefix that gives readable ticks (µm, nm, …), or nodes and the field's own height
/// unit where the sidecar has no length unit.
struct Scale {
    /// Drawn length of one node step along x and y.
    node: (f64, f64),
    /// Name of the axes' unit ("µm", "nodes").
    axis_unit: String,
    /// Drawn height per unit of the field's heights.
    height: f64,
    /// Name of the heights' unit ("nm", "a").
    height_unit: String,
}

impl Scale {
    fn of(meta: &Sidecar, side: (usize, usize), hr: (f64, f64)) -> Scale {
        match metres_per(&meta.unit) {
            Some(m) => {
                let extent = (side.0 as f64 * meta.dx).max(side.1 as f64 * meta.dy) * m;
                let (f, axis_unit) = length_unit(extent);
                let (g, height_unit) = length_unit((hr.1 - hr.0) * m);
                Scale {
                    node: (meta.dx * m / f, meta.dy * m / f),
                    axis_unit: axis_unit.into(),
                    height: m / g,
                    height_unit: height_unit.into(),
                }
            }
            None => Scale {
                node: (1.0, 1.0),
                axis_unit: "nodes".into(),
                height: 1.0,
                height_unit: match meta.unit.as_str() {
                    "unknown" => "as stored".into(),
                    u => u.into(),
                },
            },
        }
    }
}

/// What one drawing of the map holds: cells of `step` nodes (x, y, height, in contact) over a
/// field of `side` nodes, the height range `hr` the shading spans, and the units.
struct Plot<'a> {
    title: &'a str,
    cells: &'a [(usize, usize, f64, bool)],
    step: usize,
    side: (usize, usize),
    hr: (f64, f64),
    scale: &'a Scale,
}

impl Plot<'_> {
    /// Width of the map's panel and of the colour bar's beside it, and the height, in pixels.
    const SIZE: (u32, u32, u32) = (760, 190, 760);

    /// The map, and beside it the colour bar and the legend, on one backend.
    fn draw<DB: DrawingBackend>(&self, root: DrawingArea<DB, Shift>) -> Result<(), String>
    where
        DB::ErrorType: 'static,
    {
        root.fill(&WHITE).map_err(|e| e.to_string())?;
        // draw_label bars its letters (p̄) where plotters' own captions would not.
        let middle = root.dim_in_pixel().0 as i32 / 2;
        draw_label(&root, self.title, 20.0, (middle, 10), Align::Centre, Direction::Across)?;
        let (map, side) = root.split_horizontally(Self::SIZE.0);
        self.map(&map)?;
        let (bar, legend) = side.split_vertically(Self::SIZE.2 - 150);
        self.colour_bar(&bar)?;
        self.legend(&legend)?;
        root.present().map_err(|e| e.to_string())
    }

    /// The height map with the contact overlay, axes in the drawing unit.
    fn map<DB: DrawingBackend>(&self, area: &DrawingArea<DB, Shift>) -> Result<(), String>
    where
        DB::ErrorType: 'static,
    {
        let (sx, sy) = self.scale.node;
        let extent = (self.side.0 as f64 * sx, self.side.1 as f64 * sy);
        // Room for the title, which Plot::draw puts across the whole figure.
        let title_room = if self.title.is_empty() { 0 } else { 34 };
        let mut chart = ChartBuilder::on(area)
            .margin(12)
            .margin_top(12 + title_room)
            .x_label_area_size(40)
            .y_label_area_size(56)
            .build_cartesian_2d(0.0..extent.0, 0.0..extent.1)
            .map_err(|e| e.to_string())?;
        let unit = &self.scale.axis_unit;
        chart
            .configure_mesh()
            .disable_mesh()
            .label_style(("sans-serif", 14))
            .x_label_formatter(&|v| tick(*v, false))
            .y_label_formatter(&|v| tick(*v, false))
            .x_desc(format!("x ({unit})"))
            .y_desc(format!("y ({unit})"))
            .draw()
            .map_err(|e| e.to_string())?;
        let (w, hr) = (self.hr.1 - self.hr.0, self.hr);
        chart
            .draw_series(self.cells.iter().map(|&(x, y, h, contact)| {
                let color = if contact { CONTACT } else { shade((h - hr.0) / w) };
                let (x1, y1) = ((x + self.step).min(self.side.0), (y + self.step).min(self.side.1));
                Rectangle::new(
                    [(x as f64 * sx, y as f64 * sy), (x1 as f64 * sx, y1 as f64 * sy)],
                    color.filled(),
                )
            }))
            .map_err(|e| e.to_string())?;
        Ok(())
    }

    /// The colour bar of the heights out of contact, in the heights' drawing unit.
    fn colour_bar<DB: DrawingBackend>(&self, area: &DrawingArea<DB, Shift>) -> Result<(), String>
    where
        DB::ErrorType: 'static,
    {
        let (lo, hi) = (self.hr.0 * self.scale.height, self.hr.1 * self.scale.height);
        let mut chart = ChartBuilder::on(area)
            .margin_top(46)
            .margin_bottom(52)
            .margin_left(6)
            .margin_right(24)
            .right_y_label_area_size(110)
            .build_cartesian_2d(0.0..1.0, lo..hi)
            .map_err(|e| e.to_string())?;
        chart
            .configure_mesh()
            .disable_mesh()
            .disable_x_axis()
            .label_style(("sans-serif", 14))
            .y_label_formatter(&|v| tick(*v, false))
            .y_desc(format!("height ({})", self.scale.height_unit))
            .draw()
            .map_err(|e| e.to_string())?;
        const STEPS: usize = 64;
        chart
            .draw_series((0..STEPS).map(|k| {
                let (a, b) = (k as f64 / STEPS as f64, (k + 1) as f64 / STEPS as f64);
                let at = |t: f64| lo + t * (hi - lo);
                Rectangle::new([(0.0, at(a)), (1.0, at(b))], shade((a + b) / 2.0).filled())
            }))
            .map_err(|e| e.to_string())?;
        Ok(())
    }

    /// The legend: what the yellow overlay is.
    fn legend<DB: DrawingBackend>(&self, area: &DrawingArea<DB, Shift>) -> Result<(), String>
    where
        DB::ErrorType: 'static,
    {
        let font = ("sans-serif", 14).into_font();
        area.draw(&Rectangle::new([(14, 20), (32, 38)], CONTACT.filled()))
            .map_err(|e| e.to_string())?;
        area.draw(&Rectangle::new([(14, 20), (32, 38)], BLACK.stroke_width(1)))
            .map_err(|e| e.to_string())?;
        area.draw(&Text::new("contact", (40, 22), font.clone())).map_err(|e| e.to_string())?;
        area.draw(&Text::new("(p > 0)", (40, 40), font)).map_err(|e| e.to_string())?;
        Ok(())
    }
}

/// The `map` figure: PREFIX.png, PREFIX.svg (coarser) and PREFIX.csv, moved into place
/// together.
pub fn map(a: &Map) -> gfmd::Result<()> {
    check_prefix(&a.output)?;
    use gfmd_cli::File::{Field, Plain};
    let outputs = ["png", "svg", "csv"].map(|e| with_ext(&a.output, e));
    gfmd_cli::check_outputs(
        &[Field(&a.heights), Field(&a.labels)],
        &outputs.each_ref().map(|p| Plain(p)),
    )?;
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
    if h.data.iter().any(|v| !v.is_finite()) {
        return Err(Error::input_at(
            "the heights have undefined or infinite values (fill them first)",
            &a.heights,
        ));
    }
    // A flat map is shaded as one colour over a range around its height.
    let pad = if hr.0 == 0.0 { 1.0 } else { 0.5 * hr.0.abs() };
    let hr = if hr.1 > hr.0 { hr } else { (hr.0 - pad, hr.0 + pad) };
    let scale = Scale::of(&h.meta, (nx, ny), hr);
    let drawn = (hr.0 * scale.height, hr.1 * scale.height);
    if ![hr.1 - hr.0, drawn.0, drawn.1, drawn.1 - drawn.0].iter().all(|v| v.is_finite()) {
        return Err(Error::input_at(
            "the range of the heights is not finite: the colour bar cannot be drawn",
            &a.heights,
        ));
    }
    let (cells, step) = cells_for(a.pixels);
    let size = (Plot::SIZE.0 + Plot::SIZE.1, Plot::SIZE.2);
    let plot = Plot { title: &a.title, cells: &cells, step, side: (nx, ny), hr, scale: &scale };
    let mut commit = Commit::new();
    let png = with_ext(&a.output, "png");
    let tmp = commit.stage_path(&png)?;
    plot.draw(BitMapBackend::new(&tmp, size).into_drawing_area()).map_err(|e| fail(&png, e))?;
    // The SVG holds one rectangle per cell: a coarser map keeps it small.
    let (svg_cells, svg_step) = cells_for(a.pixels.min(128));
    let svg = with_ext(&a.output, "svg");
    let tmp = commit.stage_path(&svg)?;
    Plot { cells: &svg_cells, step: svg_step, ..plot }
        .draw(SVGBackend::new(&tmp, size).into_drawing_area())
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
