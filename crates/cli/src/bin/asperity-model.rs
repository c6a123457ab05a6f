//! asperity-model: Greenwood–Williamson, Bush–Gibson–Thomas and Persson predictions for a surface.

use clap::Parser;
use gfmd::asperity::{model_rows, persson_pressure_density, Model, ModelRow, SpectralMoments};
use gfmd::field::{check_writable, csv_table, read_field, stage_text, Commit};
use gfmd::Error;
use gfmd_cli::File;
use std::path::{Path, PathBuf};

/// Asperity-model and Persson predictions of the real contact area for a rough surface, one CSV
/// row per model and load, in the surface's units (lattice units a = 1 and E' = 8/3 for a
/// generated surface; metres and pascals for a measured one with --modulus in Pa).
///
/// Input: a height field (.npy with optional sidecar) or a PSD table (.csv with columns q, psd as
/// `surface-stats --psd` writes it: q in radians per unit length, ⟨h²⟩ = (1/2π)∫C(q) q dq).
///
/// Spectral moments (Nayak 1971, direction-averaged profile moments, so that an anisotropic
/// surface is treated as the average of its profiles over all directions): m0 = ⟨h²⟩,
/// m2 = ⟨|∇h|²⟩/2, m4 = (3/8)⟨(∇²h)²⟩; rms slope ḡ = √(2 m2), bandwidth α = m0 m4/m2².
/// Periodic fields: from the Fourier spectrum; non-periodic: finite differences.
///
/// Models (E' = E/(1−ν²), p̄ = mean pressure, κ = (A/A0) E'ḡ/p̄):
///
///   gw: Greenwood & Williamson (Proc. R. Soc. A 295, 300, 1966) with Nayak's summit statistics
///   as McCool gives them (Wear 107, 37, 1986): summit density η = m4/(6π√3 m2), radius
///   R = (3/8)√(π/m4), Gaussian summit heights of mean 4√(m0/(πα)) and variance
///   (1 − 0.8968/α) m0; each summit above the flat is a Hertz contact (area πRδ, load
///   (4/3)E'√R δ^{3/2}); the flat's separation is solved for p̄.
///
///   bgt: Bush, Gibson & Thomas (Wear 35, 87, 1975), small-load limit A/A0 = √(2π) p̄/(E'ḡ).
///
///   persson: Persson (J. Chem. Phys. 115, 3840, 2001), full magnification:
///   A/A0 = erf(√2 p̄/(E'ḡ)) (κ → √(8/π) at small load); --pressure-dist writes its
///   P(p) = [e^{−(p−p̄)²/4V} − e^{−(p+p̄)²/4V}]/(2√(πV)), V = E'²ḡ²/8.
///
/// Columns: model, mean_pressure, area_fraction, kappa, reduced_pressure (p̄/(E'ḡ)),
/// contacts_per_area and mean_contact_area (gw), separation (gw: flat above the mean plane),
/// summit_density, summit_radius, summit_height_mean, summit_height_sd, alpha,
/// hertz_crossover_area (the area of a Hertz contact of Nayak's mean summit radius R whose mean
/// pressure is the model's mean contact pressure p_c = p̄/(A/A0): π (3π R p_c / (4E'))², a
/// prediction of the paper's A*), m0, m2, m4, rms_slope, modulus. Fields a model does not have are empty. Units: pressures and E' in the
/// modulus' unit; lengths (summit radius, heights, separation) in the field's unit L, areas in
/// L², densities per area in 1/L²; m0 in L², m2 dimensionless, m4 in 1/L²; A/A0, κ and α
/// dimensionless.
#[derive(Parser)]
#[command(name = "asperity-model", version)]
struct Args {
    /// Surface (.npy) or PSD table (.csv); '-' reads a .npy from standard input.
    input: PathBuf,
    /// Mean pressures p̄, comma separated.
    #[arg(long, required = true, value_delimiter = ',', allow_hyphen_values = true)]
    pressure: Vec<f64>,
    /// Contact modulus E' = E/(1−ν²) [default: 8/3, lattice units].
    #[arg(long)]
    modulus: Option<f64>,
    /// Output CSV ('-' for standard output).
    #[arg(short, long, default_value = "-")]
    output: PathBuf,
    /// Also write Persson's P(p) for every load: mean_pressure, p, density_nominal (per unit pressure,
    /// over the nominal area), at the centres of --bins bins over [0, --pressure-max), the bins of
    /// `cluster-stats --pressure-dist` with the same flags.
    #[arg(long)]
    pressure_dist: Option<PathBuf>,
    /// Bins of --pressure-dist.
    #[arg(long, default_value_t = 50)]
    bins: usize,
    /// Top of the --pressure-dist bins [default: p̄ + 12 E'ḡ/√8 = p̄ + 12√V for each load, beyond which P(p)
    /// is below e⁻³⁶ of its peak].
    #[arg(long)]
    pressure_max: Option<f64>,
    /// Models to compute, comma separated.
    #[arg(long, value_delimiter = ',', default_value = "gw,bgt,persson")]
    models: Vec<ModelArg>,
}

#[derive(Clone, Copy, PartialEq, clap::ValueEnum)]
enum ModelArg {
    Gw,
    Bgt,
    Persson,
}

#[derive(Default, serde::Serialize)]
struct DensityRow {
    mean_pressure: f64,
    p: f64,
    density_nominal: f64,
}

fn moments(input: &Path) -> gfmd::Result<SpectralMoments> {
    if input.extension().is_some_and(|e| e.eq_ignore_ascii_case("csv")) {
        gfmd::output::note_input(input);
        let mut rdr = csv::Reader::from_path(input)
            .map_err(|e| Error::input_at(format!("cannot read the PSD table: {e}"), input))?;
        let headers = rdr.headers().map_err(|e| Error::input_at(e.to_string(), input))?.clone();
        let col = |name: &str| {
            headers.iter().position(|h| h == name).ok_or_else(|| {
                Error::input_at(format!("a PSD table needs a column '{name}'"), input)
            })
        };
        let (iq, ic) = (col("q")?, col("psd")?);
        let (mut q, mut c) = (Vec::new(), Vec::new());
        for (i, rec) in rdr.records().enumerate() {
            let rec = rec.map_err(|e| Error::input_at(e.to_string(), input))?;
            let num = |k: usize, what: &str| {
                rec.get(k).and_then(|v| v.trim().parse::<f64>().ok()).ok_or_else(|| {
                    Error::input_at(format!("row {}: {what} is not a number", i + 2), input)
                })
            };
            q.push(num(iq, "q")?);
            c.push(num(ic, "psd")?);
        }
        SpectralMoments::from_psd(&q, &c).map_err(|e| e.at(input))
    } else {
        let field = read_field(input)?;
        field.require_finite(input)?;
        SpectralMoments::of_field(&field).map_err(|e| e.at(input))
    }
}

fn main() -> std::process::ExitCode {
    gfmd_cli::run("asperity-model", || {
        let a = gfmd_cli::parse::<Args>();
        let modulus = checked_modulus(&a)?;
        // After the input is read, so that its sidecar is known.
        let m = moments(&a.input)?;
        check_writable(&a.output)?;
        if let Some(path) = &a.pressure_dist {
            check_writable(path)?;
        }
        let rows = models_at_loads(&a, &m, modulus)?;
        // The tables are written together, or neither.
        let mut commit = Commit::new();
        if let Some(path) = &a.pressure_dist {
            let dist = persson_densities(&a, modulus, m.rms_slope());
            stage_text(&mut commit, path, &csv_table(&dist)?)?;
        }
        stage_text(&mut commit, &a.output, &csv_table(&rows)?)?;
        commit.finish()
    })
}

/// Every refusal of the command line, before the input is read; the modulus E'.
fn checked_modulus(a: &Args) -> gfmd::Result<f64> {
    let modulus = a.modulus.unwrap_or(gfmd::elastic::LATTICE_MODULUS);
    if !(modulus > 0.0 && modulus.is_finite()) {
        return Err(Error::input(format!("--modulus must be positive and finite, got {modulus}")));
    }
    if let Some(p) = a.pressure.iter().find(|p| !(**p > 0.0 && p.is_finite())) {
        return Err(Error::input(format!(
            "--pressure values must be positive and finite, got {p}"
        )));
    }
    if let Some(v) = a.pressure_max.filter(|v| !(*v > 0.0 && v.is_finite())) {
        return Err(Error::input(format!("--pressure-max must be positive and finite, got {v}")));
    }
    if !(1..=10_000_000).contains(&a.bins) {
        return Err(Error::input(format!("--bins must lie in 1 ..= 10000000, got {}", a.bins)));
    }
    let dist = a.pressure_dist.iter().map(|p| File::Flag("--pressure-dist", p));
    let outputs: Vec<File> = std::iter::once(File::Flag("-o", &a.output)).chain(dist).collect();
    let input = match a.input.extension().is_some_and(|e| e.eq_ignore_ascii_case("csv")) {
        true => File::Plain(&a.input),
        false => File::Field(&a.input),
    };
    gfmd_cli::check_outputs(&[input], &outputs)?;
    Ok(modulus)
}

/// One row per load and model asked for (gfmd::asperity::model_rows); GW needs a bandwidth the
/// random-process summit statistics hold for: without one the other two models are still written.
fn models_at_loads(a: &Args, m: &SpectralMoments, modulus: f64) -> gfmd::Result<Vec<ModelRow>> {
    let models: Vec<Model> = a
        .models
        .iter()
        .map(|m| match m {
            ModelArg::Gw => Model::Gw,
            ModelArg::Bgt => Model::Bgt,
            ModelArg::Persson => Model::Persson,
        })
        .collect();
    let (rows, no_gw) = model_rows(m, &a.pressure, modulus, &models)?;
    if let Some(e) = no_gw {
        eprintln!("asperity-model: warning: no gw rows: {e}");
    }
    Ok(rows)
}

/// Persson's P(p) at every load, at the centres of the --bins bins.
fn persson_densities(a: &Args, modulus: f64, g: f64) -> Vec<DensityRow> {
    let mut dist = Vec::new();
    for &p in &a.pressure {
        let top = a.pressure_max.unwrap_or(p + 12.0 * modulus * g / 8f64.sqrt());
        let width = top / a.bins as f64;
        for k in 0..a.bins {
            let centre = (k as f64 + 0.5) * width;
            dist.push(DensityRow {
                mean_pressure: p,
                p: centre,
                density_nominal: persson_pressure_density(centre, p, modulus, g),
            });
        }
    }
    dist
}
