//! import-surface: a measured topography file → heights in metres as .npy with a sidecar.

use clap::{Parser, ValueEnum};
use gfmd::field::{check_writable, write_field, Field, Sidecar};
use gfmd::Error;
use gfmd_cli::File;
use gfmd_import::align::{RowAlign, ScanAxis};
use gfmd_import::prepare::{prepare, Filter, Notice, Options, Trend};
use gfmd_import::{formats_table, read, read_bytes, read_input, Hints, Measured};
use serde_json::json;
use std::path::PathBuf;

#[derive(Clone, Copy, ValueEnum)]
enum TrendArg {
    Mean,
    Plane,
    Curvature,
}

#[derive(Clone, Copy, PartialEq, Eq, ValueEnum)]
enum AlignArg {
    Median,
    Mean,
    Poly,
}

#[derive(Clone, Copy, ValueEnum)]
enum AxisArg {
    X,
    Y,
}

/// Read a measured surface (format from the content, or --format) and write its heights in
/// metres as float64 .npy, shape (ny, nx), with a sidecar: dx, dy in metres, unit, periodic:
/// false, the source file, format, channel and the metadata the file carries.
///
/// Undefined points stay NaN unless --fill; gfmd-relax refuses a map with NaN and says how many
/// and where. Order of the preparation steps: crop, align rows, fill, detrend, resample. Without
/// --align-rows, a map whose scan lines are offset from each other (the 95th percentile of the
/// line-to-line median steps above 5 times the median step within a line) gets a warning that
/// names the ratio and the flag; without a filter, a map whose pixel-scale roughness across the
/// scan lines exceeds 3 times that along them (noise between the lines, beyond their offsets)
/// gets a warning that names the filter. The formats are listed below and by --formats.
///
/// --lowpass LAMBDA removes every wavelength below λ (in the map's length unit, metres where the
/// file gives its unit) after the detrend: a sharp cut in Fourier space, the map mirrored about
/// its edges (a cosine transform), so that the band above λ is kept unchanged. --tip-radius R
/// records the scanning-probe reliability cutoff of the prepared map (surface-stats
/// --tip-radius computes the same); with --reliable-only the map is filtered at it. The sidecar
/// records the filter, λ and R. Without these flags the output is what it is without them.
#[derive(Parser)]
#[command(name = "import-surface", version)]
struct Args {
    /// Measured file (- for standard input).
    #[arg(required_unless_present = "formats")]
    input: Option<PathBuf>,
    /// Output .npy (a sidecar .json is written beside it).
    #[arg(short, long, required_unless_present_any = ["list", "formats"])]
    output: Option<PathBuf>,
    /// List the channels (and the format) and exit.
    #[arg(long)]
    list: bool,
    /// List the formats and exit.
    #[arg(long)]
    formats: bool,
    /// Read as this format instead of recognising it (names: --formats).
    #[arg(long)]
    format: Option<String>,
    /// Text files: pass over this many lines before the data (a header that is not understood;
    /// then give --pixel-size and --unit).
    #[arg(long, value_name = "N")]
    skip_header: Option<usize>,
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
    /// Remove scan-line offsets: median (shift each line by the median of its differences to
    /// the line before, accumulated; Gwyddion's median alignment), mean (the same with the
    /// mean), poly (each line's least-squares polynomial of --align-degree). The map's mean is
    /// kept.
    #[arg(long, value_enum, value_name = "METHOD")]
    align_rows: Option<AlignArg>,
    /// Degree of the polynomial --align-rows poly removes from each line (0 ..= 5, less than
    /// the points per line minus one) [default: 1]; refused without --align-rows poly.
    #[arg(long, value_name = "N")]
    align_degree: Option<usize>,
    /// The fast scan axis, along which a scan line runs (x: the rows) [default: the file's, where
    /// its format says it (Nanoscope: x); else x].
    #[arg(long, value_enum)]
    scan_axis: Option<AxisArg>,
    /// Crop: X0,Y0,WIDTH,HEIGHT in nodes (or the four separated by spaces).
    #[arg(long, value_delimiter = ',', num_args = 1..=4)]
    crop: Option<Vec<usize>>,
    /// Resample bilinearly to N (N×N) or NXxNY nodes spanning the same extent.
    #[arg(long)]
    resample: Option<String>,
    /// Remove the wavelengths below LAMBDA (map's length unit; from two pixels to the map's
    /// size): a sharp low-pass filter, after the detrend.
    #[arg(long, value_name = "LAMBDA")]
    lowpass: Option<f64>,
    /// Tip radius of the scanning probe, in the map's length unit: the sidecar records the
    /// reliability cutoff (see surface-stats --tip-radius).
    #[arg(long, value_name = "R")]
    tip_radius: Option<f64>,
    /// Filter at the reliability cutoff of --tip-radius: remove the scales the tip cannot
    /// resolve.
    #[arg(long)]
    reliable_only: bool,
}

fn main() -> std::process::ExitCode {
    gfmd_cli::run("import-surface", run)
}

fn run() -> gfmd::Result<()> {
    let help = format!("Formats (name, usual extensions, what):\n{}", formats_table());
    let a = gfmd_cli::parse_with::<Args>(|c| c.after_long_help(help));
    if a.formats {
        gfmd_cli::outln!("{}", formats_table());
        return Ok(());
    }
    let input = a.input.clone().ok_or_else(|| Error::input("give the measured FILE"))?;
    if let Some(output) = &a.output {
        let read = match input.extension().is_some_and(|e| e.eq_ignore_ascii_case("npy")) {
            true => File::Field(&input),
            false => File::Plain(&input),
        };
        gfmd_cli::check_outputs(&[read], &[File::Field(output)])?;
    }
    let options = options(&a)?;
    let hints = Hints {
        pixel_size: a.pixel_size,
        unit: a.unit.clone(),
        skip_header: a.skip_header,
        format: a.format.clone(),
    };
    let measured = if input.as_os_str() == "-" {
        let bytes = read_input(std::io::stdin().lock(), &input)?;
        read_bytes(&bytes, &input, &hints).map_err(|e| e.at(&input))?
    } else {
        read(&input, &hints)?
    };
    if a.list {
        return list_channels(&measured);
    }
    let output = a.output.clone().ok_or_else(|| Error::input("give -o OUTPUT.npy"))?;
    check_writable(&output)?;
    let map = prepare(measured, &options, &input, &mut |n| match n {
        Notice::Warning(w) => eprintln!("import-surface: warning: {w}"),
        Notice::Note(w) => eprintln!("import-surface: note: {w}"),
    })?;
    if map.undefined > 0 && !a.fill {
        eprintln!(
            "import-surface: warning: {} undefined points kept as NaN (--fill to interpolate them)",
            map.undefined
        );
    }
    if map.unit != "m" {
        eprintln!("import-surface: warning: the file gives no length unit; values are as stored (--unit to say)");
    }
    let mut meta =
        Sidecar { dx: map.dx, dy: map.dy, unit: map.unit, periodic: false, ..Default::default() };
    let mut record = map.record;
    if let Some(r) = record.as_object_mut() {
        r.insert("source".into(), json!(input.display().to_string()));
        r.insert("command".into(), json!(gfmd_cli::command_line()));
    }
    meta.record("import-surface", record);
    write_field(&output, &Field::new(map.heights, meta))
}

/// The preparation the flags ask for, checked before anything is read.
fn options(a: &Args) -> gfmd::Result<Options> {
    if a.align_degree.is_some() && !matches!(a.align_rows, Some(AlignArg::Poly)) {
        return Err(Error::input("--align-degree has no effect without --align-rows poly"));
    }
    Ok(Options {
        channel: a.channel.clone(),
        crop: a.crop.clone(),
        align: a.align_rows.map(|m| match m {
            AlignArg::Median => RowAlign::Median,
            AlignArg::Mean => RowAlign::Mean,
            AlignArg::Poly => RowAlign::Poly(a.align_degree.unwrap_or(1)),
        }),
        scan_axis: a.scan_axis.map(|x| match x {
            AxisArg::X => ScanAxis::X,
            AxisArg::Y => ScanAxis::Y,
        }),
        fill: a.fill,
        detrend: a.detrend.map(|t| match t {
            TrendArg::Mean => Trend::Mean,
            TrendArg::Plane => Trend::Plane,
            TrendArg::Curvature => Trend::Curvature,
        }),
        filter: Filter::new(a.lowpass, a.tip_radius, a.reliable_only)?,
        resample: a.resample.clone(),
    })
}

/// `--list`: one line per channel of the file.
fn list_channels(measured: &Measured) -> gfmd::Result<()> {
    gfmd_cli::outln!("channel,name,nx,ny,dx,dy,unit,format");
    for (i, c) in measured.channels.iter().enumerate() {
        gfmd_cli::outln!(
            "{i},{},{},{},{:e},{:e},{},{}",
            c.name,
            c.heights.ncols(),
            c.heights.nrows(),
            c.dx,
            c.dy,
            c.unit,
            measured.format
        );
    }
    Ok(())
}
