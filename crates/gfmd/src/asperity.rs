//! Asperity models and Persson's theory: what the simulation is compared with.
//!
//! Everything is computed from three spectral moments of the surface, in the sense of Nayak
//! (1971): the direction-averaged profile moments
//!
//!   m0 = ⟨h²⟩,   m2 = ⟨(∂h/∂s)²⟩,   m4 = ⟨(∂²h/∂s²)²⟩,
//!
//! where s is a straight line on the surface and ⟨·⟩ also averages over its direction. For an
//! isotropic surface these are Nayak's moments; for an anisotropic one they are the averages of
//! its directional profile moments over all directions. Since a Fourier mode contributes
//! (q·e)^k |h̃|² to a profile along e, and the direction average of cos²θ is 1/2 and of cos⁴θ
//! is 3/8: m2 = ⟨|∇h|²⟩/2 and m4 = (3/8)⟨(∇²h)²⟩ for any surface. The rms slope ḡ = √(2 m2)
//! is the one `gen-surface --rms-slope` sets.
//!
//! The models (E' is the contact modulus E/(1−ν²), p̄ the mean pressure):
//! - Greenwood & Williamson (Proc. R. Soc. A 295, 300, 1966): identical spherical summits of
//!   radius R, density η, heights z with density φ(z), none interacting; a summit whose height
//!   exceeds the separation d of the rigid flat is a Hertz contact of indentation δ = z − d,
//!   area π R δ and load (4/3) E' √R δ^{3/2}. The summit statistics are Nayak's random-process
//!   ones (Phil. Trans. R. Soc. A 269, 1971) as McCool gives them for the GW model (Wear 107, 37,
//!   1986): η = m4 / (6π√3 m2), R = (3/8) √(π/m4), and a Gaussian φ with mean 4 √(m0/(π α))
//!   and variance (1 − 0.8968/α) m0, where α = m0 m4 / m2² is the bandwidth.
//! - Bush, Gibson & Thomas (Wear 35, 87, 1975), small-load limit: A/A0 = κ p̄ / (E' ḡ), κ = √(2π).
//! - Persson (J. Chem. Phys. 115, 3840, 2001) at full magnification: A/A0 = erf(√2 p̄/(E' ḡ)),
//!   so κ → √(8/π) at small load, and the pressure distribution P(p) = [exp(−(p−p̄)²/4V) −
//!   exp(−(p+p̄)²/4V)] / (2√(πV)) with V = E'² ḡ² / 8, whose integral over p > 0 is A/A0.

use crate::error::{Error, Result};
use crate::fft::{signed_mode, Fft2};
use crate::field::Field;
use rayon::prelude::*;
use std::f64::consts::PI;

/// Direction-averaged profile moments of a surface (see the module notes), in the field's unit.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SpectralMoments {
    /// m0 = ⟨h²⟩ about the mean height: the squared rms height (unit²).
    pub m0: f64,
    /// m2 = ⟨(∂h/∂s)²⟩ = ⟨|∇h|²⟩/2, dimensionless; the rms slope ḡ is √(2 m2).
    pub m2: f64,
    /// m4 = ⟨(∂²h/∂s²)²⟩ = (3/8)⟨(∇²h)²⟩ (1/unit²): sets the summit density and radius.
    pub m4: f64,
    /// ⟨(∂h/∂x)²⟩ and ⟨(∂h/∂y)²⟩: their ratio says how anisotropic the surface is.
    pub m2_x: f64,
    /// ⟨(∂h/∂y)²⟩, the y counterpart of `m2_x`; m2 = (m2_x + m2_y)/2.
    pub m2_y: f64,
}

impl SpectralMoments {
    /// Moments of a height field. Periodic fields: from the Fourier spectrum, exact for a
    /// band-limited surface (the Nyquist lines, where a derivative of a real field is undefined,
    /// are left out of m2 and m4; the generator's band never reaches them). Non-periodic (measured)
    /// fields: from finite differences over the interior, forward differences for the gradient
    /// and the five-point Laplacian for m4, so that the edges do not count as steps.
    pub fn of_field(field: &Field) -> Result<SpectralMoments> {
        let (ny, nx) = field.data.dim();
        if nx < 3 || ny < 3 {
            return Err(Error::input(format!(
                "moments need a grid of at least 3x3, got {nx}x{ny}"
            )));
        }
        if field.data.iter().any(|v| !v.is_finite()) {
            return Err(Error::input(
                "the field has undefined or non-finite heights (fill them first)",
            ));
        }
        let moments = if field.meta.periodic {
            spectral_moments(field)
        } else {
            finite_difference_moments(field)
        };
        moments.check()
    }

    /// Moments from a radially averaged PSD table: C(q) at increasing |q| (radians per unit
    /// length), normalised as `surface-stats --psd` writes it, ⟨h²⟩ = (1/2π) ∫ C(q) q dq. The
    /// integrals are trapezoids over the listed points, so they cover only [q_first, q_last].
    pub fn from_psd(q: &[f64], psd: &[f64]) -> Result<SpectralMoments> {
        if q.len() != psd.len() || q.len() < 2 {
            return Err(Error::input("a PSD table needs at least two rows of q and psd"));
        }
        if q.iter().chain(psd).any(|v| !v.is_finite() || *v < 0.0)
            || q.windows(2).any(|w| w[1] <= w[0])
        {
            return Err(Error::input(
                "a PSD table needs finite, non-negative psd at strictly increasing q > 0",
            ));
        }
        let integral = |power: i32| {
            q.windows(2)
                .zip(psd.windows(2))
                .map(|(qw, cw)| {
                    0.5 * (qw[1] - qw[0]) * (cw[0] * qw[0].powi(power) + cw[1] * qw[1].powi(power))
                })
                .sum::<f64>()
                / (2.0 * PI)
        };
        let gradient = integral(3);
        SpectralMoments {
            m0: integral(1),
            m2: gradient / 2.0,
            m4: 3.0 / 8.0 * integral(5),
            m2_x: gradient / 2.0,
            m2_y: gradient / 2.0,
        }
        .check()
    }

    fn check(self) -> Result<SpectralMoments> {
        if !(self.m0 > 0.0
            && self.m2 > 0.0
            && self.m4 > 0.0
            && [self.m0, self.m2, self.m4].iter().all(|v| v.is_finite()))
        {
            return Err(Error::input(format!(
                "the surface's moments are m0 = {:e}, m2 = {:e}, m4 = {:e}: a rough surface needs all three positive and finite",
                self.m0, self.m2, self.m4
            )));
        }
        Ok(self)
    }

    /// rms of |∇h|.
    pub fn rms_slope(&self) -> f64 {
        (2.0 * self.m2).sqrt()
    }

    /// Nayak's bandwidth parameter α = m0 m4 / m2² (1.5 for a single isotropic wavelength band
    /// of zero width, large for broad-band surfaces).
    pub fn bandwidth(&self) -> f64 {
        self.m0 * self.m4 / (self.m2 * self.m2)
    }
}

/// Sums over the Fourier modes of a periodic field: Σ|a|², Σ qx²|a|², Σ qy²|a|², Σ |q|⁴|a|², with
/// a_q the amplitudes of h = Σ a_q e^{iq·r} (the q = 0 mode left out).
fn spectral_moments(field: &Field) -> SpectralMoments {
    let (ny, nx) = field.data.dim();
    let fft = Fft2::cached(ny, nx);
    // The heights as they are where the field is row-major (a copy is 8 B a node of fresh memory).
    let heights = match field.data.as_slice() {
        Some(h) => std::borrow::Cow::Borrowed(h),
        None => std::borrow::Cow::Owned(field.data.iter().copied().collect()),
    };
    let mut spec = vec![Default::default(); fft.spectrum_len()];
    fft.forward(&heights, &mut spec);
    let (lx, ly) = (nx as f64 * field.meta.dx, ny as f64 * field.meta.dy);
    let n2 = ((nx * ny) as f64).powi(2);
    let (mut s0, mut sx, mut sy, mut s4) = (0.0, 0.0, 0.0, 0.0);
    for (y, row) in spec.chunks(fft.nkx).enumerate() {
        let qy = 2.0 * PI * signed_mode(y, ny) as f64 / ly;
        for (kx, z) in row.iter().enumerate() {
            if kx == 0 && y == 0 {
                continue;
            }
            let power = fft.hermitian_weight(kx) * z.norm_sqr() / n2;
            s0 += power;
            if (nx % 2 == 0 && kx == nx / 2) || (ny % 2 == 0 && y == ny / 2) {
                continue;
            }
            let qx = 2.0 * PI * kx as f64 / lx;
            let q2 = qx * qx + qy * qy;
            sx += qx * qx * power;
            sy += qy * qy * power;
            s4 += q2 * q2 * power;
        }
    }
    SpectralMoments { m0: s0, m2: (sx + sy) / 2.0, m4: 3.0 / 8.0 * s4, m2_x: sx, m2_y: sy }
}

/// The spectral rms gradient ḡ = √(2 m2) of a periodic field shared by the ranks of `slab`
/// (`rows`: this rank's rows; `dx`, `dy` the spacing), as [`SpectralMoments::of_field`] takes it
/// in one process (Nyquist row and column left out), added in another order: the same to
/// round-off.
pub fn rms_slope_on_slab(
    rows: &[f64],
    dx: f64,
    dy: f64,
    slab: &std::sync::Arc<crate::slab::Slab>,
) -> f64 {
    let (ny, nx) = (slab.ny, slab.nx);
    let (lx, ly) = (nx as f64 * dx, ny as f64 * dy);
    // The kernel q² with the transform's 1/(nx ny) folded in: the energy Σ K |h̃|² / (nx ny) is
    // then (nx ny) times Σ q² |h̃|² / (nx ny)², which is 2 m2.
    let mut slope = crate::fft::Convolver::on_slab(std::sync::Arc::clone(slab), |kx, ky| {
        let nyquist = (nx % 2 == 0 && kx == nx / 2) || (ny % 2 == 0 && ky == (ny / 2) as i64);
        if nyquist {
            return 0.0;
        }
        let (qx, qy) = (2.0 * PI * kx as f64 / lx, 2.0 * PI * ky as f64 / ly);
        qx * qx + qy * qy
    });
    slope
        .forward_rows_with(rows.par_chunks(nx), |_, row: &[f64], input| input.copy_from_slice(row));
    (slope.forward_columns_energy() / (nx * ny) as f64).sqrt()
}

fn finite_difference_moments(field: &Field) -> SpectralMoments {
    let h = &field.data;
    let (ny, nx) = h.dim();
    let (dx, dy) = (field.meta.dx, field.meta.dy);
    let mean = h.iter().sum::<f64>() / h.len() as f64;
    let m0 = h.iter().map(|v| (v - mean).powi(2)).sum::<f64>() / h.len() as f64;
    let (mut sx, mut sy) = (0.0, 0.0);
    for y in 0..ny - 1 {
        for x in 0..nx - 1 {
            sx += ((h[[y, x + 1]] - h[[y, x]]) / dx).powi(2);
            sy += ((h[[y + 1, x]] - h[[y, x]]) / dy).powi(2);
        }
    }
    let edges = ((nx - 1) * (ny - 1)) as f64;
    let mut s4 = 0.0;
    for y in 1..ny - 1 {
        for x in 1..nx - 1 {
            let lap = (h[[y, x + 1]] - 2.0 * h[[y, x]] + h[[y, x - 1]]) / (dx * dx)
                + (h[[y + 1, x]] - 2.0 * h[[y, x]] + h[[y - 1, x]]) / (dy * dy);
            s4 += lap * lap;
        }
    }
    let interior = ((nx - 2) * (ny - 2)) as f64;
    let (sx, sy) = (sx / edges, sy / edges);
    SpectralMoments { m0, m2: (sx + sy) / 2.0, m4: 3.0 / 8.0 * s4 / interior, m2_x: sx, m2_y: sy }
}

/// How the summit heights of a GW model are distributed.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum SummitHeights {
    /// A Gaussian φ(z) (Nayak's summits: mean 4 √(m0/(π α)), variance (1 − 0.8968/α) m0).
    Gaussian {
        /// Mean summit height above the mean plane of the surface (field unit).
        mean: f64,
        /// Standard deviation of the summit heights (field unit), positive.
        sd: f64,
    },
    /// Every summit at the same height (a regular array of spheres: GW is then exactly Hertz).
    Identical(f64),
}

/// The summits of a Greenwood–Williamson model.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Summits {
    /// Summits per unit area.
    pub density: f64,
    /// Radius of curvature R of every summit (field unit); Nayak's R = (3/8) √(π/m4).
    pub radius: f64,
    /// The distribution φ(z) of the summit heights about the surface's mean plane.
    pub heights: SummitHeights,
}

/// What an asperity model predicts at one load (per unit nominal area).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Prediction {
    /// Mean pressure p̄, load over nominal area (in the unit of the modulus E' given).
    pub mean_pressure: f64,
    /// A_real/A0, the real contact area over the nominal one, in [0, 1].
    pub area_fraction: f64,
    /// Number of contacts per unit nominal area, where the model resolves contacts (GW only).
    pub contacts_per_area: Option<f64>,
    /// Mean area of one contact (field unit²): A_real over the number of contacts; GW only,
    /// `None` without contacts.
    pub mean_contact_area: Option<f64>,
    /// GW: separation of the flat from the mean plane of the heights.
    pub separation: Option<f64>,
}

impl Prediction {
    /// κ = (A/A0) E' ḡ / p̄ (paper Eq. 3).
    pub fn kappa(&self, modulus: f64, rms_slope: f64) -> f64 {
        self.area_fraction * modulus * rms_slope / self.mean_pressure
    }
}

/// The standard normal density.
fn normal_density(t: f64) -> f64 {
    (-0.5 * t * t).exp() / (2.0 * PI).sqrt()
}

/// J_k(t) = ∫_t^∞ (x − t)^k φ(x) dx for the standard normal density φ, by Simpson's rule after
/// the substitution x = t + w², which removes the root singularity of half-integer k.
pub fn normal_partial_moment(k: f64, t: f64) -> f64 {
    let tail = 0.5 * libm::erfc(t / 2f64.sqrt());
    if k == 0.0 {
        return tail;
    }
    if k == 1.0 {
        return normal_density(t) - t * tail;
    }
    // φ(t + w²) = φ(t) e^{−t w² − w⁴/2}: beyond t w² + w⁴/2 = 40 the integrand is below e^{−40}
    // of its scale, whatever the sign of t.
    let w_max = ((t * t + 80.0).sqrt() - t).sqrt();
    let f = |w: f64| 2.0 * w.powf(2.0 * k + 1.0) * normal_density(t + w * w);
    let steps = 4000;
    let step = w_max / steps as f64;
    let mut sum = f(0.0) + f(w_max);
    for i in 1..steps {
        sum += if i % 2 == 1 { 4.0 } else { 2.0 } * f(i as f64 * step);
    }
    sum * step / 3.0
}

impl Summits {
    /// Nayak's random-process summits of a surface with these moments (McCool 1986).
    pub fn nayak(m: &SpectralMoments) -> Result<Summits> {
        let alpha = m.bandwidth();
        // The variance (1 − 0.8968/α) m0 must be positive; α = 1.5 is its smallest value for an
        // isotropic Gaussian surface, and the expansion is meant for α well above that.
        if !(alpha > 1.5 - 1e-9) {
            return Err(Error::input(format!("bandwidth α = m0 m4 / m2² = {alpha:.4} is below 1.5: not a Gaussian random surface")));
        }
        Ok(Summits {
            density: m.m4 / (6.0 * PI * 3f64.sqrt() * m.m2),
            radius: 0.375 * (PI / m.m4).sqrt(),
            heights: SummitHeights::Gaussian {
                mean: 4.0 * (m.m0 / (PI * alpha)).sqrt(),
                sd: ((1.0 - 0.8968 / alpha) * m.m0).sqrt(),
            },
        })
    }

    /// ∫_{z > d} (z − d)^k φ(z) dz.
    fn height_integral(&self, k: f64, d: f64) -> f64 {
        match self.heights {
            SummitHeights::Identical(z) => {
                if z > d {
                    (z - d).powf(k)
                } else {
                    0.0
                }
            }
            SummitHeights::Gaussian { mean, sd } => {
                sd.powf(k) * normal_partial_moment(k, (d - mean) / sd)
            }
        }
    }

    /// The GW contact with the flat at separation d from the mean plane.
    pub fn at_separation(&self, d: f64, modulus: f64) -> Prediction {
        let (eta, r) = (self.density, self.radius);
        let contacts = eta * self.height_integral(0.0, d);
        let area = eta * PI * r * self.height_integral(1.0, d);
        let pressure = eta * 4.0 / 3.0 * modulus * r.sqrt() * self.height_integral(1.5, d);
        Prediction {
            mean_pressure: pressure,
            area_fraction: area,
            contacts_per_area: Some(contacts),
            mean_contact_area: (contacts > 0.0).then(|| area / contacts),
            separation: Some(d),
        }
    }

    /// The GW contact carrying mean pressure p̄: the separation by bisection (the load falls
    /// monotonically as the flat rises).
    pub fn at_pressure(&self, pressure: f64, modulus: f64) -> Result<Prediction> {
        if !(pressure > 0.0 && pressure.is_finite() && modulus > 0.0 && modulus.is_finite()) {
            return Err(Error::input(format!("GW needs a positive finite pressure and modulus, got p = {pressure}, E' = {modulus}")));
        }
        let (top, scale) = match self.heights {
            SummitHeights::Identical(z) => (z, self.radius.max(1e-300)),
            SummitHeights::Gaussian { mean, sd } => (mean + 40.0 * sd, sd),
        };
        let load = |d: f64| self.at_separation(d, modulus).mean_pressure;
        let (mut lo, hi) = (top - scale, top);
        let mut widen = 0;
        while load(lo) < pressure {
            lo = top - (top - lo) * 2.0;
            widen += 1;
            if widen > 200 {
                return Err(Error::input(format!(
                    "GW cannot carry p = {pressure:e}: no separation found"
                )));
            }
        }
        let (mut lo, mut hi) = (lo, hi);
        for _ in 0..200 {
            let mid = 0.5 * (lo + hi);
            if load(mid) > pressure {
                lo = mid;
            } else {
                hi = mid;
            }
            if hi - lo <= 1e-15 * (hi.abs() + lo.abs()).max(scale * 1e-300) {
                break;
            }
        }
        let mut at = self.at_separation(0.5 * (lo + hi), modulus);
        // Report the asked load: the bisection's own differs from it by the last bit.
        at.mean_pressure = pressure;
        Ok(at)
    }
}

/// The area of a Hertz contact of a sphere of radius R whose mean pressure is p_c: the load
/// (4/3) E' a³/R over π a² gives p_c = 4 E' a / (3π R), so a = 3π R p_c / (4 E') and
/// A = π a². With R Nayak's mean summit radius and p_c the mean contact pressure p̄/(A/A0) it is
/// the size at which an asperity of the surface, pressed as hard as the contact is on average,
/// is a Hertz contact: a prediction of the crossover A* of the paper's Eq. 4. With A/A0 =
/// κ p̄/(E'ḡ) it is π (3π R ḡ / (4κ))², independent of the load.
pub fn hertz_crossover_area(summit_radius: f64, contact_pressure: f64, modulus: f64) -> f64 {
    let a = 3.0 * PI * summit_radius * contact_pressure / (4.0 * modulus);
    PI * a * a
}

/// Bush–Gibson–Thomas in the small-load limit: A/A0 = √(2π) p̄/(E' ḡ).
pub fn bgt_small_load(pressure: f64, modulus: f64, rms_slope: f64) -> Prediction {
    Prediction {
        mean_pressure: pressure,
        area_fraction: (2.0 * PI).sqrt() * pressure / (modulus * rms_slope),
        contacts_per_area: None,
        mean_contact_area: None,
        separation: None,
    }
}

/// Persson's A/A0 = erf(√2 p̄ / (E' ḡ)) at full magnification.
pub fn persson(pressure: f64, modulus: f64, rms_slope: f64) -> Prediction {
    Prediction {
        mean_pressure: pressure,
        area_fraction: libm::erf(2f64.sqrt() * pressure / (modulus * rms_slope)),
        contacts_per_area: None,
        mean_contact_area: None,
        separation: None,
    }
}

/// Persson's pressure distribution P(p) at full magnification for mean pressure p̄ (density per
/// unit pressure over the nominal area: its integral over p > 0 is A/A0).
pub fn persson_pressure_density(p: f64, pressure: f64, modulus: f64, rms_slope: f64) -> f64 {
    if p < 0.0 {
        return 0.0;
    }
    let v = (modulus * rms_slope).powi(2) / 8.0;
    ((-(p - pressure).powi(2) / (4.0 * v)).exp() - (-(p + pressure).powi(2) / (4.0 * v)).exp())
        / (2.0 * (PI * v).sqrt())
}

/// The models of `asperity-model`, named as `--models` takes them.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Model {
    /// Greenwood–Williamson with Nayak's summits ([`Summits::nayak`]).
    Gw,
    /// Bush–Gibson–Thomas at small load ([`bgt_small_load`]).
    Bgt,
    /// Persson at full magnification ([`persson`]).
    Persson,
}

impl Model {
    /// Every model, in the order of the table's rows at one load.
    pub const ALL: [Model; 3] = [Model::Gw, Model::Bgt, Model::Persson];
    /// The name in `--models` and the `model` column: `gw`, `bgt`, `persson`.
    pub fn name(self) -> &'static str {
        match self {
            Model::Gw => "gw",
            Model::Bgt => "bgt",
            Model::Persson => "persson",
        }
    }
}

/// One row of `asperity-model`: one model at one load (fields the model does not have are
/// empty).
#[derive(Clone, Debug, Default, PartialEq, serde::Serialize)]
pub struct ModelRow {
    /// [`Model::name`].
    pub model: &'static str,
    /// p̄.
    pub mean_pressure: f64,
    /// A/A0.
    pub area_fraction: f64,
    /// κ = (A/A0) E'ḡ/p̄.
    pub kappa: f64,
    /// p̄/(E'ḡ).
    pub reduced_pressure: f64,
    /// Contacts per area (gw).
    pub contacts_per_area: Option<f64>,
    /// Mean contact area (gw).
    pub mean_contact_area: Option<f64>,
    /// The flat's separation from the mean plane (gw).
    pub separation: Option<f64>,
    /// Summits per area (gw).
    pub summit_density: Option<f64>,
    /// Summit radius (gw).
    pub summit_radius: Option<f64>,
    /// Mean summit height (gw).
    pub summit_height_mean: Option<f64>,
    /// Standard deviation of the summit heights (gw).
    pub summit_height_sd: Option<f64>,
    /// Bandwidth α (gw).
    pub alpha: Option<f64>,
    /// [`hertz_crossover_area`] of Nayak's radius at the model's mean contact pressure.
    pub hertz_crossover_area: Option<f64>,
    /// m0.
    pub m0: f64,
    /// m2.
    pub m2: f64,
    /// m4.
    pub m4: f64,
    /// ḡ = √(2 m2).
    pub rms_slope: f64,
    /// E'.
    pub modulus: f64,
}

/// The rows of `asperity-model`: each of `models` at each load, load by load in
/// [`Model::ALL`]'s order. Without summit statistics (a bandwidth they do not hold for) there
/// are no gw rows, and the second value says why.
pub fn model_rows(
    m: &SpectralMoments,
    pressures: &[f64],
    modulus: f64,
    models: &[Model],
) -> Result<(Vec<ModelRow>, Option<Error>)> {
    let g = m.rms_slope();
    let summits = models.contains(&Model::Gw).then(|| Summits::nayak(m));
    // Nayak's mean summit radius, for the Hertz crossover area of every model's row.
    let nayak_radius = Summits::nayak(m).ok().map(|s| s.radius);
    let mut rows = Vec::new();
    for &p in pressures {
        let mut push = |model: Model, pred: Prediction, summits: Option<&Summits>| {
            let (mean, sd) = match summits.map(|s| s.heights) {
                Some(SummitHeights::Gaussian { mean, sd }) => (Some(mean), Some(sd)),
                _ => (None, None),
            };
            rows.push(ModelRow {
                model: model.name(),
                mean_pressure: p,
                area_fraction: pred.area_fraction,
                kappa: pred.kappa(modulus, g),
                reduced_pressure: p / (modulus * g),
                contacts_per_area: pred.contacts_per_area,
                mean_contact_area: pred.mean_contact_area,
                separation: pred.separation,
                summit_density: summits.map(|s| s.density),
                summit_radius: summits.map(|s| s.radius),
                summit_height_mean: mean,
                summit_height_sd: sd,
                alpha: summits.map(|_| m.bandwidth()),
                hertz_crossover_area: nayak_radius
                    .map(|r| hertz_crossover_area(r, p / pred.area_fraction, modulus)),
                m0: m.m0,
                m2: m.m2,
                m4: m.m4,
                rms_slope: g,
                modulus,
            });
        };
        if let Some(Ok(s)) = &summits {
            push(Model::Gw, s.at_pressure(p, modulus)?, Some(s));
        }
        if models.contains(&Model::Bgt) {
            push(Model::Bgt, bgt_small_load(p, modulus, g), None);
        }
        if models.contains(&Model::Persson) {
            push(Model::Persson, persson(p, modulus, g), None);
        }
    }
    Ok((rows, summits.and_then(|s| s.err())))
}
