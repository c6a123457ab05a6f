//! The command line: the two kinds of figure and their options.

use crate::legend::Stroke;
use clap::{Parser, Subcommand};
use std::path::PathBuf;

#[derive(Parser)]
#[command(
    name = "plot-figure",
    version,
    about = "Figures from gfmd-tools tables: PREFIX.png, PREFIX.svg and PREFIX.csv"
)]
pub struct Args {
    #[command(subcommand)]
    pub kind: Kind,
}

#[derive(Subcommand)]
pub enum Kind {
    /// Series of (x, y) points from CSV files, optionally on log axes with reference slopes.
    Lines(Box<Lines>),
    /// A height map with the contact clusters marked (paper Fig. 1).
    Map(Map),
}

#[derive(clap::Args)]
pub struct Lines {
    /// A series of points: LABEL=FILE.csv (repeat for several; FILE '-' is standard input).
    #[arg(long = "input")]
    pub inputs: Vec<std::ffi::OsString>,
    /// A series drawn as a line without markers (a model, a theory): LABEL=FILE.csv.
    #[arg(long = "curve")]
    pub curves: Vec<std::ffi::OsString>,
    /// Values quoted from a source (a paper's text), drawn as black open circles with a cross,
    /// never joined and without error bars: LABEL=FILE.csv.
    #[arg(long = "reference")]
    pub references: Vec<std::ffi::OsString>,
    /// Column for x.
    #[arg(long)]
    pub x: String,
    /// Column for y; repeat for panels side by side, one per column, sharing x.
    #[arg(long, required = true)]
    pub y: Vec<String>,
    /// Error bars: Y=COLUMN draws y ± COLUMN in the panel of Y (rows without it have none).
    #[arg(long = "err")]
    pub errors: Vec<String>,
    /// Column drawn as a line beside the points of the first panel (a fit).
    #[arg(long)]
    pub fit: Option<String>,
    /// Logarithmic x axis (rows with x ≤ 0 are left out).
    #[arg(long)]
    pub log_x: bool,
    /// Logarithmic y axes (values ≤ 0 are left out).
    #[arg(long)]
    pub log_y: bool,
    /// Join the points of a series.
    #[arg(long)]
    pub join: bool,
    /// Corner of the legend, out of the data's way.
    #[arg(long, value_enum, default_value_t = Corner::UpperLeft)]
    pub legend: Corner,
    /// Split each input into one series per value of this column (labelled LABEL COLUMN=VALUE);
    /// inputs without the column stay one series.
    #[arg(long)]
    pub group: Vec<String>,
    /// Name of each --group column in the series' labels, in their order (labelled
    /// LABEL NAME = VALUE; default: the column's own name, as COLUMN=VALUE).
    #[arg(long)]
    pub group_label: Vec<String>,
    /// Keep only rows where COLUMN=VALUE (repeat to require several).
    #[arg(long = "where")]
    pub filters: Vec<String>,
    /// Error bars' meaning, shown in the legend beside a bar (e.g. "± 1 s.e. over 8 seeds").
    #[arg(long, default_value = "± 1 standard error")]
    pub err_label: String,
    /// Reference power laws y ∝ x^S (repeat): S@low passes through the points of smallest x,
    /// S@high through those of largest x (each drawn over that side), S or S@mid through the
    /// middle of the axes (drawn across).
    #[arg(long = "slope", allow_hyphen_values = true)]
    pub slopes: Vec<String>,
    /// Legend text of each --slope, in their order (default "∝ x^S").
    #[arg(long)]
    pub slope_label: Vec<String>,
    /// Line of each --slope, in their order (default: dashed).
    #[arg(long, value_enum)]
    pub slope_style: Vec<Stroke>,
    /// Title above the first panel.
    #[arg(long, default_value = "")]
    pub title: String,
    /// Label of the x axis.
    #[arg(long, default_value = "x")]
    pub x_label: String,
    /// Label of each panel's y axis, in the order of --y.
    #[arg(long)]
    pub y_label: Vec<String>,
    /// Output prefix: writes PREFIX.png, PREFIX.svg, PREFIX.csv.
    #[arg(short, long)]
    pub output: PathBuf,
    /// Write the plotted data here instead of PREFIX.csv.
    #[arg(long)]
    pub data: Option<PathBuf>,
}

#[derive(clap::Args)]
pub struct Map {
    /// Surface heights (.npy).
    #[arg(long)]
    pub heights: PathBuf,
    /// Cluster labels (.npy, uint32) of the same shape.
    #[arg(long)]
    pub labels: PathBuf,
    /// Title above the map.
    #[arg(long, default_value = "")]
    pub title: String,
    /// Largest side of the drawn map, in pixels (the field is subsampled to fit).
    #[arg(long, default_value_t = 512)]
    pub pixels: usize,
    /// Output prefix: writes PREFIX.png, PREFIX.svg, PREFIX.csv (x, y, height, contact per drawn cell).
    #[arg(short, long)]
    pub output: PathBuf,
}

#[derive(Clone, Copy, clap::ValueEnum)]
pub enum Corner {
    UpperLeft,
    UpperRight,
    LowerLeft,
    LowerRight,
}
