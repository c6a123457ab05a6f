//! gen-surface: a self-affine random surface by Fourier filtering (paper Eq. 2).

use clap::Parser;
use gfmd::field::{check_writable, write_field, Field, Sidecar};
use gfmd::output::Commit;
use gfmd::slab::files::stage_rows;
use gfmd::slab::{Comm, Slab};
use gfmd::surface::{generate, generate_rows, Normalisation, SurfaceSpec};
use serde_json::json;
use std::path::{Path, PathBuf};
use std::sync::Arc;

/// Self-affine random surface by Fourier filtering, in lattice units (a = 1), periodic.
///
/// Power spectrum ⟨|h(q)|²⟩ ∝ (qs/q)^(2H+2) for ql ≤ |q| < qs, zero elsewhere, with Gaussian
/// random amplitudes; wavenumbers are mode numbers in units of 2π/L (L = nx·a). Each mode's
/// amplitude is drawn from the seed and the mode alone, so the same arguments on a grid k times
/// finer give the same surface at k times the resolution: at the shared nodes its heights are k
/// times larger in lattice units (the same in units of L). The result is scaled so that its rms
/// gradient is exactly --rms-slope, where the gradient is the spectral one (the exact derivative
/// of the band-limited Fourier series; `surface-stats` also prints the forward-difference
/// value). Writes OUT.npy (float64, shape (ny, nx)) and OUT.json with every parameter.
///
/// Built with `make mpi` and started by `mpirun -np R` or `srun`, each rank makes and writes its
/// band of rows alone; the file is the one-process file, byte for byte.
#[derive(Parser)]
#[command(name = "gen-surface", version)]
struct Args {
    /// Grid size N (square N×N); see --nx/--ny for rectangles.
    #[arg(long, required_unless_present_all = ["nx", "ny"])]
    n: Option<usize>,
    /// Columns (x); overrides --n.
    #[arg(long)]
    nx: Option<usize>,
    /// Rows (y); overrides --n.
    #[arg(long)]
    ny: Option<usize>,
    /// Hurst (roughness) exponent H in [0, 1].
    #[arg(long)]
    hurst: f64,
    /// Long-wavelength cut-off q_l, mode number (≥ 1).
    #[arg(long, default_value_t = 1.0)]
    ql: f64,
    /// Short-wavelength cut-off q_s, mode number (≤ N/2).
    #[arg(long)]
    qs: f64,
    /// rms gradient of the surface (paper: 0.031).
    #[arg(long, required_unless_present = "rms_height", conflicts_with = "rms_height")]
    rms_slope: Option<f64>,
    /// rms height instead of rms slope, in lattice units (on a k times finer grid the same
    /// surface, scaled by 1/k in units of L).
    #[arg(long)]
    rms_height: Option<f64>,
    /// Random seed; the same seed gives the same surface on any number of threads and, sampled
    /// at its resolution, on any grid that holds the band.
    #[arg(long, default_value_t = 1)]
    seed: u64,
    /// Output .npy file ('-' for standard output, without sidecar).
    #[arg(short, long)]
    output: PathBuf,
}

fn main() -> std::process::ExitCode {
    gfmd_cli::run("gen-surface", || {
        let a = gfmd_cli::parse::<Args>();
        gfmd_cli::check_outputs(&[], &[gfmd_cli::File::Field(&a.output)])?;
        let nx = a.nx.or(a.n).unwrap_or(0);
        let ny = a.ny.or(a.n).unwrap_or(0);
        let normalisation = match (a.rms_slope, a.rms_height) {
            (Some(g), _) => Normalisation::RmsSlope(g),
            (None, Some(h)) => Normalisation::RmsHeight(h),
            (None, None) => return Err(gfmd::Error::input("give --rms-slope or --rms-height")),
        };
        let spec =
            SurfaceSpec { nx, ny, hurst: a.hurst, ql: a.ql, qs: a.qs, normalisation, seed: a.seed };
        let mut meta = Sidecar::lattice(nx, ny);
        meta.record(
            "gen-surface",
            json!({
                "nx": nx, "ny": ny, "hurst": a.hurst, "ql": a.ql, "qs": a.qs,
                "rms_slope": a.rms_slope, "rms_height": a.rms_height, "seed": a.seed,
                "gradient": "spectral", "version": env!("CARGO_PKG_VERSION"),
                "command": gfmd_cli::command_line(),
            }),
        );
        match gfmd_cli::ranks()? {
            Some(comm) => gfmd_cli::on_ranks("gen-surface", comm.as_ref(), || {
                generate_on_ranks(&spec, comm.clone(), &a.output, &meta)
            }),
            None => {
                spec.validate()?;
                check_writable(&a.output)?;
                write_field(&a.output, &Field::new(generate(&spec)?, meta))
            }
        }
    })
}

/// Under MPI: each rank makes its band of rows alone (the per-mode draws need no other) and
/// writes it into the one output file.
fn generate_on_ranks(
    spec: &SurfaceSpec,
    comm: Arc<dyn Comm>,
    output: &Path,
    meta: &Sidecar,
) -> gfmd::Result<()> {
    let slab = Slab::new(comm, spec.ny, spec.nx)?;
    if output == Path::new("-") {
        return Err(gfmd::Error::input("under MPI the surface is written to a file, not to '-'"));
    }
    check_writable(output)?;
    let rows = generate_rows(spec, slab.my_rows())?;
    let rows = rows.as_slice().ok_or_else(|| gfmd::Error::Failed("rows not contiguous".into()))?;
    let mut commit = Commit::new();
    stage_rows(&slab, &mut commit, output, rows, meta)?;
    slab.comm().barrier();
    if slab.rank() == 0 {
        commit.finish()?;
    }
    Ok(())
}
