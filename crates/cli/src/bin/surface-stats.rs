//! surface-stats: rms height, rms slopes, moments, PSD and Hurst exponent of a height field.

use clap::Parser;
use gfmd::field::{csv_table, read_field, write_text};
use gfmd::stats::{radial_psd, SurfaceStats};
use gfmd_import::align::{line_offset_ratio, offset_warning, ScanAxis};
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
/// step within a line, at the 95th percentile) and the import-surface flag that removes them.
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

fn main() -> std::process::ExitCode {
    gfmd_cli::run("surface-stats", || {
        let a = gfmd_cli::parse::<Args>();
        let psd: Vec<_> = a.psd.iter().map(|p| gfmd_cli::File::Plain(p)).collect();
        gfmd_cli::check_outputs(&[gfmd_cli::File::Field(&a.input)], &psd)?;
        if !(1..=1000).contains(&a.bins_per_decade) {
            return Err(gfmd::Error::input(format!(
                "--bins-per-decade must lie in 1 ..= 1000, got {}",
                a.bins_per_decade
            )));
        }
        let field = read_field(&a.input)?;
        let psd = radial_psd(&field, a.bins_per_decade);
        let stats = SurfaceStats::compute(&field, psd.as_deref());
        if let Some(path) = &a.psd {
            let bins = psd.as_ref().ok_or_else(|| {
                gfmd::Error::input_at(
                    "the PSD needs a field without undefined points (fill them first)",
                    &a.input,
                )
            })?;
            if let Some(b) = bins.iter().find(|b| !(b.psd.is_finite() && b.q.is_finite())) {
                return Err(gfmd::Error::input_at(
                    format!(
                        "the PSD (∝ h²) of these heights is {} at q = {}, beyond the range of a \
                         double: scale the heights down (e.g. import-surface --unit) to write it",
                        b.psd, b.q
                    ),
                    &a.input,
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
            write_text(path, &csv_table(&rows)?)?;
        }
        // Scan-line offsets along either axis, the larger one named.
        let warning = [ScanAxis::X, ScanAxis::Y]
            .into_iter()
            .filter_map(|axis| Some((line_offset_ratio(&field.data, axis)?, axis)))
            .max_by(|a, b| a.0.total_cmp(&b.0))
            .and_then(|(_, axis)| offset_warning(&field.data, axis));
        if let Some(w) = warning {
            eprintln!("surface-stats: warning: {w}");
        }
        if let Some(w) = &stats.hurst_warning {
            eprintln!("surface-stats: warning: {w}");
        }
        let table = csv_table(&[stats.row()])?;
        let text = if a.no_header {
            table.split_once('\n').map_or("", |(_, rest)| rest)
        } else {
            table.as_str()
        };
        gfmd_cli::print_bytes(text.as_bytes())
    })
}
