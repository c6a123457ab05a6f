//! The `map` figure: a height map with the contact clusters marked (paper Fig. 1).

use crate::args::Map;
use crate::output::{csv_fail, fail, with_ext};
use gfmd::field::{read_field, read_labels, Commit};
use gfmd::Error;
use plotters::coord::Shift;
use plotters::prelude::*;

/// The map on one backend: each cell a rectangle of `step` nodes, yellow in contact, else blue
/// shaded by height over `hr`.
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

/// The `map` figure: PREFIX.png, PREFIX.svg (coarser) and PREFIX.csv, moved into place
/// together.
pub fn map(a: &Map) -> gfmd::Result<()> {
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
