//! import-surface: a measured topography file → heights in metres as .npy with a sidecar.

use clap::{Parser, ValueEnum};
use gfmd::contact::check_height_range;
use gfmd::field::{check_spacing, check_writable, write_field, Field, Sidecar};
use gfmd::filter::{lowpass, wavelength_range, Extension};
use gfmd::stats::{reliability_cutoff, Reliability};
use gfmd::Error;
use gfmd_cli::File;
use gfmd_import::align::{align_rows, fast_axis_of, line_offset_ratio, offset_warning};
use gfmd_import::align::{RowAlign, ScanAxis};
use gfmd_import::line_noise::line_noise_warning;
use gfmd_import::prepare::{crop, detrend, fill_harmonic, resample, Trend};
use gfmd_import::{default_channel, formats_table, read, read_bytes, read_input, Hints};
use gfmd_import::{Channel, Measured};
use ndarray::Array2;
use serde_json::{json, Value};
use std::path::{Path, PathBuf};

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

/// The filter the flags ask for, checked before anything is read.
enum FilterAsk {
    None,
    Lowpass(f64),
    /// The tip radius, and whether the map is filtered at its cutoff.
    Tip(f64, TipUse),
}

/// What a given tip radius is used for.
#[derive(Clone, Copy, PartialEq, Eq)]
enum TipUse {
    Record,
    Filter,
}

impl FilterAsk {
    fn of(a: &Args) -> gfmd::Result<FilterAsk> {
        if let Some(r) = a.tip_radius.filter(|r| !(*r > 0.0 && r.is_finite())) {
            return Err(Error::input(format!("--tip-radius must be positive and finite, got {r}")));
        }
        if let Some(l) = a.lowpass.filter(|l| !(*l > 0.0 && l.is_finite())) {
            return Err(Error::input(format!("--lowpass must be positive and finite, got {l}")));
        }
        match (a.lowpass, a.tip_radius, a.reliable_only) {
            (_, None, true) => Err(Error::input("--reliable-only needs --tip-radius R")),
            (Some(_), Some(_), true) => Err(Error::input(
                "--lowpass and --reliable-only both set the filter's wavelength: give one",
            )),
            (Some(l), _, false) => Ok(FilterAsk::Lowpass(l)),
            (None, Some(r), reliable) => {
                Ok(FilterAsk::Tip(r, if reliable { TipUse::Filter } else { TipUse::Record }))
            }
            (None, None, false) => Ok(FilterAsk::None),
        }
    }
}

/// Apply the filter asked for to the prepared map `h` (non-periodic), returning its record for
/// the provenance (None without a filter flag).
fn apply_filter(
    ask: &FilterAsk,
    h: &mut ndarray::Array2<f64>,
    dx: f64,
    dy: f64,
    tip_radius: Option<f64>,
) -> gfmd::Result<Option<Value>> {
    let (ny, nx) = h.dim();
    let (wavelength, cutoff) = match *ask {
        FilterAsk::None => return Ok(None),
        FilterAsk::Lowpass(l) => (Some(l), None),
        FilterAsk::Tip(r, using) => {
            let field =
                Field::new(h.clone(), Sidecar { dx, dy, periodic: false, ..Default::default() });
            let c = reliability_cutoff(&field, r)?;
            match (c, using) {
                (Reliability::NoScale(_), TipUse::Filter) => {
                    return Err(Error::input(format!(
                        "no scale of this map is reliable for a tip of radius {r:e}: even at \
                         half the map's size it is curved more sharply than -1/(2R)"
                    )))
                }
                (Reliability::EveryScale, TipUse::Filter) => {
                    eprintln!("import-surface: note: a tip of radius {r:e} resolves every scale of this map: nothing to filter");
                    (None, Some(c))
                }
                (Reliability::Cutoff(l), TipUse::Filter) => (Some(l), Some(c)),
                (_, TipUse::Record) => (None, Some(c)),
            }
        }
    };
    if let Some(l) = wavelength {
        let (lo, hi) = wavelength_range(nx, ny, dx, dy);
        if !(l >= lo && l <= hi) {
            return Err(Error::input(format!(
                "--lowpass {l:e} must lie between two pixels ({lo:e}) and the map's size ({hi:e})"
            )));
        }
        lowpass(h, dx, dy, Extension::Mirror, l)?;
    }
    let reliability = cutoff.map(|c| match c {
        Reliability::EveryScale => "every scale",
        Reliability::Cutoff(_) => "cutoff",
        Reliability::NoScale(_) => "no scale",
    });
    Ok(Some(json!({
        "lowpass": wavelength.map(|l| json!({
            "wavelength": l, "shape": "sharp", "extension": Extension::Mirror.name(),
        })),
        "tip_radius": tip_radius,
        "reliability": reliability,
        "reliability_cutoff": cutoff.and_then(Reliability::length),
    })))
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
    if a.align_degree.is_some() && !matches!(a.align_rows, Some(AlignArg::Poly)) {
        return Err(Error::input("--align-degree has no effect without --align-rows poly"));
    }
    let filter_ask = FilterAsk::of(&a)?;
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
    let ch = &measured.channels[channel_index(&a, &measured, &input)?];
    // The file's pixel size (after the unit's conversion to metres) and its heights must be
    // ones a field can have: refused here, before any preparation, naming the file.
    check_spacing(&Sidecar { dx: ch.dx, dy: ch.dy, ..Default::default() })
        .map_err(|e| e.at(&input))?;
    let finite = ch.heights.iter().filter(|v| v.is_finite());
    let (low, high) =
        finite.fold((f64::INFINITY, f64::NEG_INFINITY), |(l, h), &v| (l.min(v), h.max(v)));
    if low <= high {
        check_height_range(low, high).map_err(|e| e.at(&input))?;
    }
    let map = prepare(&a, &measured, ch, &input, &filter_ask)?;
    if map.undefined > 0 && !a.fill {
        eprintln!(
            "import-surface: warning: {} undefined points kept as NaN (--fill to interpolate them)",
            map.undefined
        );
    }
    if ch.unit != "m" {
        eprintln!("import-surface: warning: the file gives no length unit; values are as stored (--unit to say)");
    }
    let mut meta = Sidecar {
        dx: map.dx,
        dy: map.dy,
        unit: ch.unit.clone(),
        periodic: false,
        ..Default::default()
    };
    meta.record("import-surface", provenance(&a, &measured, ch, &input, &map));
    write_field(&output, &Field::new(map.heights, meta))
}

/// The import's record in the sidecar: the source, what was done to it, and the command.
fn provenance(a: &Args, measured: &Measured, ch: &Channel, input: &Path, map: &Prepared) -> Value {
    let mut record = json!({
        "source": input.display().to_string(), "format": measured.format, "channel": ch.name,
        "undefined_points": map.undefined, "filled": map.filled,
        "detrend": a.detrend.map(|t| match t { TrendArg::Mean => "mean", TrendArg::Plane => "plane", TrendArg::Curvature => "curvature" }),
        "align_rows": map.aligned, "scan_axis": map.axis.name(), "line_offset_ratio": map.ratio,
        "crop": a.crop, "resample": a.resample, "metadata": Value::Object(measured.metadata.clone()),
        "command": gfmd_cli::command_line(),
    });
    if let (Some(f), Some(record)) = (&map.filter, record.as_object_mut()) {
        record.insert("filter".into(), f.clone());
    }
    record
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

/// The channel --channel names (by name or number), or the file's height channel.
fn channel_index(a: &Args, measured: &Measured, input: &Path) -> gfmd::Result<usize> {
    let Some(c) = &a.channel else { return Ok(default_channel(measured)) };
    measured
        .channels
        .iter()
        .position(|ch| &ch.name == c)
        .or_else(|| c.parse::<usize>().ok().filter(|i| *i < measured.channels.len()))
        .ok_or_else(|| {
            let names: Vec<&str> = measured.channels.iter().map(|c| c.name.as_str()).collect();
            Error::input_at(format!("no channel '{c}'; the file has {}", names.join(", ")), input)
        })
}

/// The scan axis (--scan-axis, the file's, or x), and the scan lines aligned as
/// --align-rows says, with what was done for the provenance.
fn align(
    a: &Args,
    measured: &Measured,
    h: &mut Array2<f64>,
) -> gfmd::Result<(ScanAxis, Option<RowAlign>, Value)> {
    let (axis, axis_from) = match a.scan_axis {
        Some(AxisArg::X) => (ScanAxis::X, "flag"),
        Some(AxisArg::Y) => (ScanAxis::Y, "flag"),
        None => match fast_axis_of(measured.format, &measured.metadata) {
            Some(axis) => (axis, "file"),
            None => (ScanAxis::X, "default"),
        },
    };
    let method = a.align_rows.map(|m| match m {
        AlignArg::Median => RowAlign::Median,
        AlignArg::Mean => RowAlign::Mean,
        AlignArg::Poly => RowAlign::Poly(a.align_degree.unwrap_or(1)),
    });
    let aligned = match method {
        Some(m) => {
            let ratio_before = line_offset_ratio(h, axis);
            let offsets = align_rows(h, axis, m)?;
            let rms = (offsets.iter().map(|c| c * c).sum::<f64>() / offsets.len() as f64).sqrt();
            json!({
                "method": m.describe(), "scan_axis": axis.name(), "scan_axis_from": axis_from,
                "offset_rms": rms, "offset_ratio_before": ratio_before,
                "offset_ratio_after": line_offset_ratio(h, axis),
            })
        }
        None => Value::Null,
    };
    Ok((axis, method, aligned))
}

/// The map as prepared for writing, and what the preparation did, for the provenance.
struct Prepared {
    heights: Array2<f64>,
    dx: f64,
    dy: f64,
    /// Undefined points of the map as cropped, before --fill.
    undefined: usize,
    filled: usize,
    aligned: Value,
    axis: ScanAxis,
    /// Scan-line offsets left in the prepared map, before resampling (which blurs the lines).
    ratio: Option<f64>,
    /// The filter's record (None without a filter flag).
    filter: Option<Value>,
}

/// Crop, align the scan lines, fill, detrend, filter and resample the channel, as the flags
/// say. A map (as cropped) without one defined point is refused.
fn prepare(
    a: &Args,
    measured: &Measured,
    ch: &Channel,
    input: &Path,
    filter_ask: &FilterAsk,
) -> gfmd::Result<Prepared> {
    let (mut h, mut dx, mut dy) = (ch.heights.clone(), ch.dx, ch.dy);
    if let Some(c) = &a.crop {
        if c.len() != 4 {
            return Err(Error::input(format!(
                "--crop wants X0,Y0,WIDTH,HEIGHT, got {} values",
                c.len()
            )));
        }
        h = crop(&h, c[0], c[1], c[2], c[3])?;
    }
    let undefined = h.iter().filter(|v| !v.is_finite()).count();
    if undefined == h.len() {
        return Err(Error::input_at(
            format!(
                "every point of the {}x{} map is undefined: no heights to write",
                h.nrows(),
                h.ncols()
            ),
            input,
        ));
    }
    let (axis, method, aligned) = align(a, measured, &mut h)?;
    let filled = if a.fill { fill_harmonic(&mut h)? } else { 0 };
    if let Some(t) = a.detrend {
        let trend = match t {
            TrendArg::Mean => Trend::Mean,
            TrendArg::Plane => Trend::Plane,
            TrendArg::Curvature => Trend::Curvature,
        };
        detrend(&mut h, trend)?;
    }
    let ratio = line_offset_ratio(&h, axis);
    if method.is_none() {
        if let Some(w) = offset_warning(&h, axis) {
            eprintln!("import-surface: warning: {w}");
        }
    }
    // Noise between the lines matters where no filter removes the pixel scale.
    if matches!(filter_ask, FilterAsk::None | FilterAsk::Tip(_, TipUse::Record)) {
        if let Some(w) = line_noise_warning(&h, axis, dx, dy) {
            eprintln!("import-surface: warning: {w}");
        }
    }
    // Filtered after the warnings, which judge the lines as measured.
    let filter = apply_filter(filter_ask, &mut h, dx, dy, a.tip_radius)?;
    if let Some(r) = &a.resample {
        let (nx2, ny2) = match r.split_once('x') {
            Some((x, y)) => (x.parse().ok(), y.parse().ok()),
            None => (r.parse().ok(), r.parse().ok()),
        };
        let (nx2, ny2) = nx2
            .zip(ny2)
            .ok_or_else(|| Error::input(format!("--resample wants N or NXxNY, got '{r}'")))?;
        (h, dx, dy) = resample(&h, dx, dy, nx2, ny2)?;
    }
    Ok(Prepared { heights: h, dx, dy, undefined, filled, aligned, axis, ratio, filter })
}
