//! import-surface: a measured topography file → heights in metres as .npy with a sidecar.

use clap::{Parser, ValueEnum};
use gfmd::field::{check_writable, write_field, Field, Sidecar};
use gfmd::import::prepare::{crop, detrend, fill_harmonic, resample, Trend};
use gfmd::import::{default_channel, read, Hints};
use gfmd::Error;
use serde_json::{json, Value};
use std::path::PathBuf;

#[derive(Clone, Copy, ValueEnum)]
enum TrendArg {
    Mean,
    Plane,
    Curvature,
}

/// Read a measured surface (format from the content; the extension is only a hint) and write
/// its heights in metres as float64 .npy, shape (ny, nx), with a sidecar: dx, dy in metres,
/// unit, periodic: false, the source file, channel and the metadata the file carries.
///
/// Formats: X3P (ISO 25178-72), SDF (ISO 25178-71, ASCII and binary), Digital Surf SUR,
/// text matrix with a Gwyddion header, XYZ text on a regular grid, CSV/whitespace matrix and
/// .npy (these two need --pixel-size). Undefined points stay NaN unless --fill; gfmd-relax refuses
/// a map with NaN and says how many and where.
///
/// Order of the preparation steps: crop, fill, detrend, resample.
#[derive(Parser)]
#[command(version, about, long_about)]
struct Args {
    /// Measured file.
    input: PathBuf,
    /// Output .npy (a sidecar .json is written beside it).
    #[arg(short, long, required_unless_present = "list")]
    output: Option<PathBuf>,
    /// List the channels and exit.
    #[arg(long)]
    list: bool,
    /// Channel by name or index [default: the first height channel, i.e. in length units].
    #[arg(long)]
    channel: Option<String>,
    /// Pixel size for formats that carry none (matrix, .npy), in --unit.
    #[arg(long)]
    pixel_size: Option<f64>,
    /// Length unit of such a file's values and pixel size (m, mm, µm, nm, ...).
    #[arg(long)]
    unit: Option<String>,
    /// Fill undefined points by harmonic interpolation.
    #[arg(long)]
    fill: bool,
    /// Remove a least-squares trend.
    #[arg(long, value_enum)]
    detrend: Option<TrendArg>,
    /// Crop: X0,Y0,WIDTH,HEIGHT in nodes.
    #[arg(long, value_delimiter = ',', num_args = 4)]
    crop: Option<Vec<usize>>,
    /// Resample bilinearly to N (N×N) or NXxNY nodes spanning the same extent.
    #[arg(long)]
    resample: Option<String>,
}

fn main() -> std::process::ExitCode {
    gfmd_cli::run("import-surface", run)
}

fn run() -> gfmd::Result<()> {
    let a = Args::parse();
    let hints = Hints { pixel_size: a.pixel_size, unit: a.unit.clone() };
    let measured = read(&a.input, &hints)?;
    if a.list {
        println!("channel,name,nx,ny,dx,dy,unit");
        for (i, c) in measured.channels.iter().enumerate() {
            println!("{i},{},{},{},{:e},{:e},{}", c.name, c.heights.ncols(), c.heights.nrows(), c.dx, c.dy, c.unit);
        }
        return Ok(());
    }
    let output = a.output.clone().ok_or_else(|| Error::input("give -o OUTPUT.npy"))?;
    check_writable(&output)?;
    let index = match &a.channel {
        Some(c) => measured
            .channels
            .iter()
            .position(|ch| &ch.name == c)
            .or_else(|| c.parse::<usize>().ok().filter(|i| *i < measured.channels.len()))
            .ok_or_else(|| {
                let names: Vec<&str> = measured.channels.iter().map(|c| c.name.as_str()).collect();
                Error::input_at(format!("no channel '{c}'; the file has {}", names.join(", ")), &a.input)
            })?,
        None => default_channel(&measured),
    };
    let ch = &measured.channels[index];
    let (mut h, mut dx, mut dy) = (ch.heights.clone(), ch.dx, ch.dy);
    if let Some(c) = &a.crop {
        h = crop(&h, c[0], c[1], c[2], c[3])?;
    }
    let undefined = h.iter().filter(|v| !v.is_finite()).count();
    let filled = if a.fill { fill_harmonic(&mut h)? } else { 0 };
    if let Some(t) = a.detrend {
        detrend(&mut h, match t {
            TrendArg::Mean => Trend::Mean,
            TrendArg::Plane => Trend::Plane,
            TrendArg::Curvature => Trend::Curvature,
        })?;
    }
    if let Some(r) = &a.resample {
        let (nx2, ny2) = match r.split_once('x') {
            Some((x, y)) => (x.parse().ok(), y.parse().ok()),
            None => (r.parse().ok(), r.parse().ok()),
        };
        let (nx2, ny2) = nx2.zip(ny2).ok_or_else(|| Error::input(format!("--resample wants N or NXxNY, got '{r}'")))?;
        (h, dx, dy) = resample(&h, dx, dy, nx2, ny2)?;
    }
    if undefined > 0 && !a.fill {
        eprintln!("import-surface: warning: {undefined} undefined points kept as NaN (--fill to interpolate them)");
    }
    if ch.unit != "m" {
        eprintln!("import-surface: warning: the file gives no length unit; values are as stored (--unit to say)");
    }
    let mut meta = Sidecar { dx, dy, unit: ch.unit.clone(), periodic: false, ..Default::default() };
    meta.record(
        "import-surface",
        json!({
            "source": a.input.display().to_string(), "format": measured.format, "channel": ch.name,
            "undefined_points": undefined, "filled": filled,
            "detrend": a.detrend.map(|t| match t { TrendArg::Mean => "mean", TrendArg::Plane => "plane", TrendArg::Curvature => "curvature" }),
            "crop": a.crop, "resample": a.resample, "metadata": Value::Object(measured.metadata.clone()),
            "command": gfmd_cli::command_line(),
        }),
    );
    write_field(&output, &Field::new(h, meta))
}
