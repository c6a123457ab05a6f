//! surface-stats: rms height, rms slopes, moments, PSD and Hurst exponent of a height field.

use clap::Parser;
use gfmd::field::{csv_table, read_field, write_text};
use gfmd::stats::{radial_psd, reliability_cutoff, Reliability, SurfaceStats};
use gfmd_import::align::{line_offset_ratio, offset_warning, ScanAxis};
use gfmd_import::line_noise::{line_noise_ratio, line_noise_warning};
use std::path::PathBuf;

/// Statistics of a height field (generated or imported), as CSV on standard output.
///
/// Columns: nx, ny, dx, dy, unit, periodic, rms_height, mean_height, rms_slope (spectral on a
/// periodic field, forward differences over the (nx−1)(ny−1) interior nodes on a non-periodic
/// one), rms_slope_spectral, rms_slope_fd, skewness, excess_kurtosis, undefined_points, hurst
/// (from the log-log slope −2(H+1) of the radially averaged PSD over the populated band, or over
/// q_l..q_s when the provenance says which band generated the surface; empty, with a warning,
/// when the slope gives H outside [0, 1]) and the q range of that fit (radians per unit length).
/// Lengths are in the field's unit; fields that cannot be computed are empty. A warning names
/// scan-line offsets (rows or columns offset from each other by more than 5 times the median
/// step within a line, at the 95th percentile) and the import-surface flag that removes them,
/// and another names line noise (the pixel-scale roughness across the lines more than 3 times
/// that along them, beyond their offsets) and the filter that removes it.
///
/// With --tip-radius R two more columns: tip_radius and reliability_cutoff, the scanning-probe
/// reliability cutoff (Sanner et al., Appl. Surf. Sci. Adv. 7, 100190 (2022), as
/// SurfaceTopography computes it): the stencil length λ at which the smallest scale-dependent
/// curvature along x, [h(x+λ/2) − 2h(x) + h(x−λ/2)]/(λ/2)², equals −1/(2R). Below it the map
/// shows the tip's shape. Empty where the tip resolves every scale; the map's size, with a
/// warning, where it resolves none.
#[derive(Parser)]
#[command(name = "surface-stats", version)]
struct Args {
    /// Height field (.npy, with optional sidecar); '-' reads standard input.
    input: PathBuf,
    /// Also write the radially averaged PSD as CSV (q, q_mode, psd, modes).
    #[arg(long)]
    psd: Option<PathBuf>,
    /// Logarithmic PSD bins per decade of q.
    #[arg(long, default_value_t = 10)]
    bins_per_decade: usize,
    /// Tip radius of the scanning probe that measured the map, in the field's length unit:
    /// adds the columns tip_radius and reliability_cutoff.
    #[arg(long, value_name = "R")]
    tip_radius: Option<f64>,
    /// Omit the header row.
    #[arg(long)]
    no_header: bool,
}

/// One row of the --psd table: |q|, |q| in mode numbers 2π/L_x, the radially averaged PSD, and
/// how many modes the bin averages.
#[derive(Default, serde::Serialize)]
struct PsdRow {
    q: f64,
    q_mode: f64,
    psd: f64,
    modes: usize,
}

/// A one-row CSV table (header and row) with more columns appended.
fn append_columns(table: &str, names: &[&str], values: &[String]) -> String {
    let mut lines = table.lines();
    let (head, row) = (lines.next().unwrap_or(""), lines.next().unwrap_or(""));
    format!("{head},{}\n{row},{}\n", names.join(","), values.join(","))
}

fn main() -> std::process::ExitCode {
    gfmd_cli::run("surface-stats", || {
        let a = gfmd_cli::parse::<Args>();
        check_args(&a)?;
        let field = read_field(&a.input)?;
        let cutoff = a
            .tip_radius
            .map(|r| reliability_cutoff(&field, r).map_err(|e| e.at(&a.input)))
            .transpose()?;
        let psd = radial_psd(&field, a.bins_per_decade);
        let stats = SurfaceStats::compute(&field, psd.as_deref());
        if let Some(path) = &a.psd {
            write_psd(path, &a.input, &field, psd.as_deref())?;
        }
        warn_of_scan_lines(&field);
        if let Some(w) = &stats.hurst_warning {
            eprintln!("surface-stats: warning: {w}");
        }
        if let (Some(Reliability::NoScale(size)), Some(r)) = (cutoff, a.tip_radius) {
            eprintln!(
                "surface-stats: warning: no scale of this map is reliable for a tip of radius {r}: \
                 even at half its size ({}) it is curved more sharply than −1/(2R)",
                size / 2.0
            );
        }
        let mut table = csv_table(&[stats.row()])?;
        if let Some(r) = a.tip_radius {
            let length = cutoff.and_then(Reliability::length);
            table = append_columns(
                &table,
                &["tip_radius", "reliability_cutoff"],
                &[format!("{r:e}"), length.map_or(String::new(), |l| format!("{l:e}"))],
            );
        }
        let text = if a.no_header {
            table.split_once('\n').map_or("", |(_, rest)| rest)
        } else {
            table.as_str()
        };
        gfmd_cli::print_bytes(text.as_bytes())
    })
}

/// Every refusal of the command line, before the input is read.
fn check_args(a: &Args) -> gfmd::Result<()> {
    let psd: Vec<_> = a.psd.iter().map(|p| gfmd_cli::File::Plain(p)).collect();
    gfmd_cli::check_outputs(&[gfmd_cli::File::Field(&a.input)], &psd)?;
    if !(1..=1000).contains(&a.bins_per_decade) {
        return Err(gfmd::Error::input(format!(
            "--bins-per-decade must lie in 1 ..= 1000, got {}",
            a.bins_per_decade
        )));
    }
    if let Some(r) = a.tip_radius.filter(|r| !(*r > 0.0 && r.is_finite())) {
        return Err(gfmd::Error::input(format!(
            "--tip-radius must be positive and finite, got {r}"
        )));
    }
    Ok(())
}

/// `--psd PATH`: the radial PSD's bins as a table; refused for a field with undefined points
/// and for heights whose PSD leaves the range of a double.
fn write_psd(
    path: &std::path::Path,
    input: &std::path::Path,
    field: &gfmd::field::Field,
    psd: Option<&[gfmd::stats::PsdBin]>,
) -> gfmd::Result<()> {
    let bins = psd.ok_or_else(|| {
        gfmd::Error::input_at(
            "the PSD needs a field without undefined points (fill them first)",
            input,
        )
    })?;
    if let Some(b) = bins.iter().find(|b| !(b.psd.is_finite() && b.q.is_finite())) {
        return Err(gfmd::Error::input_at(
            format!(
                "the PSD (∝ h²) of these heights is {} at q = {}, beyond the range of a \
                 double: scale the heights down (e.g. import-surface --unit) to write it",
                b.psd, b.q
            ),
            input,
        ));
    }
    let lx = field.nx() as f64 * field.meta.dx;
    let rows: Vec<PsdRow> = bins
        .iter()
        .map(|b| PsdRow {
            q: b.q,
            q_mode: b.q * lx / (2.0 * std::f64::consts::PI),
            psd: b.psd,
            modes: b.modes,
        })
        .collect();
    write_text(path, &csv_table(&rows)?)
}

/// The warnings on scan-line offsets and on line noise, each along the axis where it is larger.
fn warn_of_scan_lines(field: &gfmd::field::Field) {
    let offsets = [ScanAxis::X, ScanAxis::Y]
        .into_iter()
        .filter_map(|axis| Some((line_offset_ratio(&field.data, axis)?, axis)))
        .max_by(|a, b| a.0.total_cmp(&b.0))
        .and_then(|(_, axis)| offset_warning(&field.data, axis));
    let (dx, dy) = (field.meta.dx, field.meta.dy);
    let noise = [ScanAxis::X, ScanAxis::Y]
        .into_iter()
        .filter_map(|axis| Some((line_noise_ratio(&field.data, axis, dx, dy)?, axis)))
        .max_by(|a, b| a.0.total_cmp(&b.0))
        .and_then(|(_, axis)| line_noise_warning(&field.data, axis, dx, dy));
    for w in offsets.into_iter().chain(noise) {
        eprintln!("surface-stats: warning: {w}");
    }
}
