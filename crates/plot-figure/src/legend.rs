//! The legend of a panel: one entry per named series, guide, single-seed marker and error bar,
//! each drawn as it is drawn on the panel, in a box in one corner of the plotting area.

use crate::args::Corner;
use crate::text::{draw_label, label_width, Align, Direction};
use plotters::coord::Shift;
use plotters::prelude::*;

/// A line drawn solid or dashed (a guide, a curve).
#[derive(Clone, Copy, PartialEq, Eq, Debug, clap::ValueEnum)]
pub enum Stroke {
    Solid,
    Dashed,
}

/// The sample an entry shows beside its text.
pub enum Glyph {
    /// A series of points: its filled marker.
    Marker(RGBAColor),
    /// A value quoted from a source: the black open circle with a cross.
    Reference,
    /// A point that is a mean over one seed: the hollow square.
    Hollow,
    /// A curve or a guide, with its colour, width and stroke.
    Line(RGBAColor, u32, Stroke),
    /// The error bars of the panel.
    ErrorBar,
}

/// One line of the legend.
pub struct Entry {
    pub glyph: Glyph,
    pub label: String,
}

/// The font size of the legend's text and the height of one entry, in pixels.
const SIZE: f64 = 15.0;
const ROW: i32 = 20;
/// The width of the sample, and the gap between it and the text.
const SAMPLE: i32 = 24;

/// Draws the sample of one entry centred vertically on `y`, from `x`.
fn draw_glyph<DB: DrawingBackend>(
    area: &DrawingArea<DB, Shift>,
    glyph: &Glyph,
    (x, y): (i32, i32),
) -> Result<(), String>
where
    DB::ErrorType: 'static,
{
    let e = |e: DrawingAreaErrorKind<DB::ErrorType>| e.to_string();
    let mid = (x + SAMPLE / 2, y);
    match glyph {
        Glyph::Marker(c) => area.draw(&Circle::new(mid, 4, c.filled())).map_err(e),
        Glyph::Reference => {
            area.draw(&Circle::new(mid, 8, BLACK.stroke_width(2))).map_err(e)?;
            area.draw(&Cross::new(mid, 5, BLACK.stroke_width(2))).map_err(e)
        }
        Glyph::Hollow => {
            let square = [(mid.0 - 5, y - 5), (mid.0 + 5, y + 5)];
            area.draw(&Rectangle::new(square, BLACK.stroke_width(2))).map_err(e)
        }
        Glyph::Line(c, w, Stroke::Solid) => area
            .draw(&PathElement::new(vec![(x, y), (x + SAMPLE, y)], c.stroke_width(*w)))
            .map_err(e),
        Glyph::Line(c, w, Stroke::Dashed) => {
            // The dash pattern of the panel's guides: 8 drawn, 5 left out.
            for (a, b) in [(0, 8), (13, 21)] {
                area.draw(&PathElement::new(vec![(x + a, y), (x + b, y)], c.stroke_width(*w)))
                    .map_err(e)?;
            }
            Ok(())
        }
        Glyph::ErrorBar => {
            let style = BLACK.stroke_width(2);
            area.draw(&PathElement::new(vec![(mid.0, y - 7), (mid.0, y + 7)], style)).map_err(e)?;
            area.draw(&Circle::new(mid, 4, BLACK.filled())).map_err(e)
        }
    }
}

/// Draws the entries (those with a label) in a box at `corner` of the plotting area `area`.
pub fn draw_legend<DB: DrawingBackend>(
    area: &DrawingArea<DB, Shift>,
    entries: &[Entry],
    corner: Corner,
) -> Result<(), String>
where
    DB::ErrorType: 'static,
{
    let entries: Vec<&Entry> = entries.iter().filter(|e| !e.label.trim().is_empty()).collect();
    if entries.is_empty() {
        return Ok(());
    }
    let text = entries.iter().map(|e| label_width(&e.label, SIZE)).max().unwrap_or(0);
    let (w, h) = (SAMPLE + 18 + text + 8, ROW * entries.len() as i32 + 8);
    let (aw, ah) = area.dim_in_pixel();
    let (aw, ah, margin) = (aw as i32, ah as i32, 8);
    let x = match corner {
        Corner::UpperLeft | Corner::LowerLeft => margin,
        Corner::UpperRight | Corner::LowerRight => aw - margin - w,
    };
    let y = match corner {
        Corner::UpperLeft | Corner::UpperRight => margin,
        Corner::LowerLeft | Corner::LowerRight => ah - margin - h,
    };
    let e = |e: DrawingAreaErrorKind<DB::ErrorType>| e.to_string();
    area.draw(&Rectangle::new([(x, y), (x + w, y + h)], WHITE.mix(0.85).filled())).map_err(e)?;
    area.draw(&Rectangle::new([(x, y), (x + w, y + h)], BLACK.stroke_width(1))).map_err(e)?;
    for (i, entry) in entries.iter().enumerate() {
        let row = y + 4 + ROW * i as i32;
        draw_glyph(area, &entry.glyph, (x + 6, row + ROW / 2))?;
        let at = (x + 6 + SAMPLE + 8, row + 2);
        draw_label(area, &entry.label, SIZE, at, Align::Start, Direction::Across)?;
    }
    Ok(())
}
