//! plot-figure: PNG and SVG figures from the CSV tables (and .npy fields) of gfmd-tools, with
//! the plotted data written beside them as CSV so that anyone can replot it elsewhere.
//!
//! The font is embedded (DejaVu Sans, data/), so no system font is needed.

mod args;
mod axes;
mod guides;
mod legend;
mod lines;
mod map;
mod output;
mod series;
mod text;

use args::{Args, Kind};
use gfmd::Error;
use plotters::style::FontStyle;

static FONT: &[u8] = include_bytes!("../../../data/DejaVuSans.ttf");

fn main() -> std::process::ExitCode {
    gfmd_cli::run("plot-figure", || {
        let args = gfmd_cli::parse::<Args>();
        plotters::style::register_font("sans-serif", FontStyle::Normal, FONT)
            .map_err(|_| Error::Failed("the embedded font is unreadable".into()))?;
        match &args.kind {
            Kind::Lines(a) => lines::lines(a),
            Kind::Map(a) => map::map(a),
        }
    })
}
