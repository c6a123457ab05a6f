//! Analytic references of adhesive contact, for the validation of the adhesive solver.
//!
//! **A sphere** (a paraboloid h = r²/(2R)) on an elastic half-space of effective modulus
//! E' = E/(1 − ν²), the `--modulus` of the tools (the E* of Johnson's *Contact Mechanics* for a
//! rigid indenter): Hertz, JKR, DMT and the Maugis–Dugdale cohesive zone (D. Maugis,
//! J. Colloid Interface Sci. 150, 243 (1992)). Each is written in Maugis' reduced units, with
//! K = 4E'/3:
//!
//! - contact radius A = a / (πWR²/K)^{1/3},
//! - force P̄ = F / (πWR) (negative in tension),
//! - approach Δ = δ / (π²W²R/K²)^{1/3} (δ: how far the far field has moved towards the sphere
//!   from first touch; Hertz's δ = a²/R),
//!
//! so that a curve is a function of A alone (and of λ for Maugis–Dugdale); [`Sphere`] converts
//! to and from the units of a problem. In these units Hertz is P̄ = A³, Δ = A²; JKR is
//! P̄ = A³ − (6A³)^{1/2}, Δ = A² − (2/3)(6A)^{1/2} (pull-off −3/2 under load control); DMT is
//! P̄ = A³ − 2, Δ = A² (pull-off −2).
//!
//! Maugis–Dugdale: a constant traction σ0 acts where the gap is below h0, so W = σ0 h0, out to
//! the radius c = m a. The parameter is λ = 2σ0 (R/(πWK²))^{1/3}, and for a given A the ratio
//! m ≥ 1 is the root of
//!
//!   (λA²/2)[√(m²−1) + (m²−2) s] + (4λ²A/3)[√(m²−1) s − m + 1] = 1,  s = arcsec m,
//!
//! after which P̄ = A³ − λA²[√(m²−1) + m² s] and Δ = A² − (4/3)λA√(m²−1). The left side grows
//! monotonically with m from 0 at m = 1, so the root is unique; it is found by bisection on
//! θ = arcsec m ∈ (0, π/2), where √(m²−1) = tan θ.
//!
//! **A wavy surface** h = Δ(1 − cos(2πx/λ)) (a one-dimensional sinusoid of amplitude Δ and
//! wavelength λ, constant along y) in contact over strips of half-width a, JKR-like (adhesion
//! only inside the contact; K. L. Johnson, "The adhesion of two elastic bodies with slightly
//! wavy surfaces", Int. J. Solids Struct. 32, 423 (1995)): the mean
//! pressure is Westergaard's p* sin²ψ, p* = πE'Δ/λ (the pressure of full contact), less the
//! periodic flat-punch pressure whose stress-intensity factor K_I satisfies Griffith's
//! K_I²/(2E') = W at the edges:
//!
//!   p̄ = p* sin²ψ − (2E'W tanψ / λ)^{1/2},  ψ = πa/λ.
//!
//! In Johnson's parameter α = (2Wλ/(π²E'Δ²))^{1/2} this is p̄/p* = sin²ψ − α (tan ψ)^{1/2}; at
//! W = 0 it is Westergaard's solution, and for a ≪ λ the JKR line contact of a cylinder of
//! radius λ²/(4π²Δ).

use crate::{Error, Result};
use std::f64::consts::{FRAC_PI_2, PI};

/// A point of a sphere's force–approach curve, in Maugis' reduced units (module docs).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SpherePoint {
    /// Contact radius A = a / (πWR²/K)^{1/3}.
    pub radius: f64,
    /// Force P̄ = F / (πWR), negative in tension.
    pub force: f64,
    /// Approach Δ = δ / (π²W²R/K²)^{1/3}.
    pub approach: f64,
    /// Ratio m = c/a of the Maugis–Dugdale zone's outer radius to the contact radius (1 for
    /// Hertz and JKR, where the attraction acts inside the contact only; infinite for DMT).
    pub zone_ratio: f64,
}

/// The models of a sphere's adhesive contact.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum SphereModel {
    /// No adhesion.
    Hertz,
    /// Johnson, Kendall & Roberts (1971): adhesion inside the contact only.
    Jkr,
    /// Derjaguin, Muller & Toporov (1975): Hertz's shape, a constant pull of 2πWR.
    Dmt,
    /// Maugis (1992) with the parameter λ (> 0).
    MaugisDugdale(f64),
}

impl SphereModel {
    /// The point of the curve at reduced contact radius `radius` (> 0).
    pub fn at(self, radius: f64) -> Result<SpherePoint> {
        if !(radius > 0.0) || !radius.is_finite() {
            return Err(Error::input(format!(
                "the reduced contact radius must be positive and finite, got {radius}"
            )));
        }
        let a = radius;
        Ok(match self {
            SphereModel::Hertz => {
                SpherePoint { radius: a, force: a.powi(3), approach: a * a, zone_ratio: 1.0 }
            }
            SphereModel::Jkr => SpherePoint {
                radius: a,
                force: a.powi(3) - (6.0 * a.powi(3)).sqrt(),
                approach: a * a - 2.0 / 3.0 * (6.0 * a).sqrt(),
                zone_ratio: 1.0,
            },
            SphereModel::Dmt => SpherePoint {
                radius: a,
                force: a.powi(3) - 2.0,
                approach: a * a,
                zone_ratio: f64::INFINITY,
            },
            SphereModel::MaugisDugdale(lambda) => maugis_dugdale(lambda, a)?,
        })
    }

    /// The force of pull-off under load control: the least force on the curve (and where it
    /// is reached).
    pub fn pull_off(self) -> Result<SpherePoint> {
        match self {
            SphereModel::Hertz => {
                Ok(SpherePoint { radius: 0.0, force: 0.0, approach: 0.0, zone_ratio: 1.0 })
            }
            SphereModel::Dmt => {
                Ok(SpherePoint { radius: 0.0, force: -2.0, approach: 0.0, zone_ratio: 1.0 })
            }
            SphereModel::Jkr => self.at(1.5_f64.cbrt()),
            SphereModel::MaugisDugdale(lambda) => maugis_dugdale_pull_off(lambda),
        }
    }
}

/// The Maugis–Dugdale point at reduced contact radius `a` and parameter `lambda`.
fn maugis_dugdale(lambda: f64, a: f64) -> Result<SpherePoint> {
    if !(lambda > 0.0) || !lambda.is_finite() {
        return Err(Error::input(format!(
            "the Maugis parameter λ must be positive and finite, got {lambda}"
        )));
    }
    let theta = zone_angle(lambda, a);
    let (t, m) = (theta.tan(), 1.0 / theta.cos());
    Ok(SpherePoint {
        radius: a,
        force: a.powi(3) - lambda * a * a * (t + m * m * theta),
        approach: a * a - 4.0 / 3.0 * lambda * a * t,
        zone_ratio: m,
    })
}

/// The left side of Maugis' equation for m less one, as a function of θ = arcsec m.
fn zone_equation(lambda: f64, a: f64, theta: f64) -> f64 {
    let (t, m) = (theta.tan(), 1.0 / theta.cos());
    0.5 * lambda * a * a * (t + (m * m - 2.0) * theta)
        + 4.0 / 3.0 * lambda * lambda * a * (t * theta - m + 1.0)
        - 1.0
}

/// θ = arcsec m solving Maugis' equation, by bisection to the last bit: the equation is −1 at
/// θ = 0 and grows without bound towards π/2.
fn zone_angle(lambda: f64, a: f64) -> f64 {
    let (mut lo, mut hi) = (0.0, FRAC_PI_2);
    for _ in 0..200 {
        let mid = 0.5 * (lo + hi);
        if mid <= lo || mid >= hi {
            break;
        }
        if zone_equation(lambda, a, mid) < 0.0 {
            lo = mid;
        } else {
            hi = mid;
        }
    }
    0.5 * (lo + hi)
}

/// The Maugis–Dugdale force as the contact radius goes to zero: with C = mA the reduced zone
/// radius, (πλ/4)C² + (4λ²/3)(π/2 − 1)C = 1 and P̄ → −πλC²/2 (−2, DMT, as λ → 0).
pub fn maugis_dugdale_zero_radius_force(lambda: f64) -> f64 {
    let (qa, qb) = (PI * lambda / 4.0, 4.0 * lambda * lambda / 3.0 * (FRAC_PI_2 - 1.0));
    let c = 2.0 / (qb + (qb * qb + 4.0 * qa).sqrt());
    -PI * lambda * c * c / 2.0
}

/// The least Maugis–Dugdale force: a logarithmic scan of A over 10⁻⁴ … 10, then a golden
/// section around the least point; where the least is at the smallest A, the force is the
/// limit at A → 0 (radius 0).
fn maugis_dugdale_pull_off(lambda: f64) -> Result<SpherePoint> {
    let model = SphereModel::MaugisDugdale(lambda);
    let force = |a: f64| model.at(a).map(|p| p.force);
    let grid: Vec<f64> = (0..=250).map(|i| 10f64.powf(-4.0 + 5.0 * i as f64 / 250.0)).collect();
    let forces = grid.iter().map(|&a| force(a)).collect::<Result<Vec<f64>>>()?;
    let k = (0..forces.len()).min_by(|&i, &j| forces[i].total_cmp(&forces[j])).unwrap_or(0);
    let zero = maugis_dugdale_zero_radius_force(lambda);
    if k == 0 && zero <= forces[0] {
        return Ok(SpherePoint {
            radius: 0.0,
            force: zero,
            approach: 0.0,
            zone_ratio: f64::INFINITY,
        });
    }
    let (lo, hi) = (grid[k.saturating_sub(1)], grid[(k + 1).min(grid.len() - 1)]);
    let a = golden_minimum(|a| force(a).unwrap_or(f64::INFINITY), lo, hi);
    model.at(a)
}

/// The minimum of a unimodal function on [lo, hi] by golden-section search, to a relative
/// width of 1e-12.
pub fn golden_minimum(f: impl Fn(f64) -> f64, lo: f64, hi: f64) -> f64 {
    let g = (5f64.sqrt() - 1.0) / 2.0;
    let (mut a, mut b) = (lo, hi);
    let (mut c, mut d) = (b - g * (b - a), a + g * (b - a));
    let (mut fc, mut fd) = (f(c), f(d));
    while (b - a) > 1e-12 * b.abs().max(1e-300) {
        if fc < fd {
            b = d;
            d = c;
            fd = fc;
            c = b - g * (b - a);
            fc = f(c);
        } else {
            a = c;
            c = d;
            fc = fd;
            d = a + g * (b - a);
            fd = f(d);
        }
    }
    0.5 * (a + b)
}

/// A sphere's problem in its own units: radius R, effective modulus E', work of adhesion W.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Sphere {
    /// Radius R of the paraboloid h = r²/(2R).
    pub radius: f64,
    /// Effective modulus E' = E/(1 − ν²) (`--modulus`).
    pub modulus: f64,
    /// Work of adhesion W (energy per area).
    pub work: f64,
}

impl Sphere {
    /// Maugis' K = 4E'/3.
    fn k(&self) -> f64 {
        4.0 * self.modulus / 3.0
    }

    /// The unit of force πWR.
    pub fn force_unit(&self) -> f64 {
        PI * self.work * self.radius
    }

    /// The unit of contact radius (πWR²/K)^{1/3}.
    pub fn radius_unit(&self) -> f64 {
        (PI * self.work * self.radius * self.radius / self.k()).cbrt()
    }

    /// The unit of approach (π²W²R/K²)^{1/3}.
    pub fn approach_unit(&self) -> f64 {
        (PI * PI * self.work * self.work * self.radius / (self.k() * self.k())).cbrt()
    }

    /// Maugis' λ = 2σ0 (R/(πWK²))^{1/3} of the Dugdale law with traction σ0 = W/ρ for gaps
    /// below the range ρ (`--adhesion dugdale --range ρ`).
    pub fn dugdale_lambda(&self, range: f64) -> f64 {
        2.0 * self.work / range * (self.radius / (PI * self.work * self.k() * self.k())).cbrt()
    }

    /// The range ρ of the Dugdale law that gives Maugis' parameter `lambda`.
    pub fn dugdale_range(&self, lambda: f64) -> f64 {
        self.dugdale_lambda(1.0) / lambda
    }
}

/// A wavy surface h = Δ(1 − cos(2πx/λ)) against a flat elastic half-space (module docs).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Wavy {
    /// Wavelength λ.
    pub wavelength: f64,
    /// Amplitude Δ (half the peak-to-valley height).
    pub amplitude: f64,
    /// Effective modulus E'.
    pub modulus: f64,
    /// Work of adhesion W.
    pub work: f64,
}

impl Wavy {
    /// The mean pressure of full contact without adhesion, p* = πE'Δ/λ.
    pub fn full_contact_pressure(&self) -> f64 {
        PI * self.modulus * self.amplitude / self.wavelength
    }

    /// Johnson's adhesion parameter α = (2Wλ/(π²E'Δ²))^{1/2}, so that p̄/p* = sin²ψ − α (tan ψ)^{1/2}.
    pub fn alpha(&self) -> f64 {
        (2.0 * self.work * self.wavelength / (PI * PI * self.modulus * self.amplitude.powi(2)))
            .sqrt()
    }

    /// The mean pressure (negative in tension) at contact half-width `a`, 0 < a < λ/2.
    pub fn mean_pressure(&self, half_width: f64) -> f64 {
        let psi = PI * half_width / self.wavelength;
        self.full_contact_pressure() * psi.sin().powi(2)
            - (2.0 * self.modulus * self.work * psi.tan() / self.wavelength).sqrt()
    }

    /// The pull-off pressure under load control, the least mean pressure of the partial-contact
    /// branch, and the half-width where it is reached; `None` where that branch has no minimum
    /// (α above about 0.57: the surfaces jump into full contact and stay there). Towards full
    /// contact (a → λ/2) the pressure falls without bound, so the minimum is the first local one.
    pub fn pull_off(&self) -> Option<(f64, f64)> {
        let f = |psi: f64| psi.sin().powi(2) - self.alpha() * psi.tan().sqrt();
        let grid: Vec<f64> = (1..2000).map(|i| FRAC_PI_2 * i as f64 / 2000.0).collect();
        let k = (1..grid.len() - 1).find(|&k| f(grid[k]) <= f(grid[k + 1]))?;
        let psi = golden_minimum(f, grid[k - 1], grid[k + 1]);
        Some((self.full_contact_pressure() * f(psi), psi * self.wavelength / PI))
    }
}

/// The heights of a paraboloid apex up, h = −r²/(2R), on an nx × ny lattice of spacing 1 with
/// its apex (h = 0, the highest point) on the node (nx/2, ny/2): the rigid sphere of the
/// references above as the tools read a surface (the sheet approaches from above).
pub fn paraboloid(nx: usize, ny: usize, radius: f64) -> Result<ndarray::Array2<f64>> {
    if nx < 2 || ny < 2 || !(radius > 0.0) || !radius.is_finite() {
        return Err(Error::input(format!(
            "a paraboloid needs a grid of at least 2 × 2 and a positive finite radius, got \
             {nx} × {ny} and {radius}"
        )));
    }
    let (cx, cy) = ((nx / 2) as f64, (ny / 2) as f64);
    Ok(ndarray::Array2::from_shape_fn((ny, nx), |(y, x)| {
        let (dx, dy) = (x as f64 - cx, y as f64 - cy);
        -(dx * dx + dy * dy) / (2.0 * radius)
    }))
}

/// One row of a sphere's theory curve as `gfmd-study adhesion-theory` writes it (reduced units).
#[derive(Clone, Debug, Default, serde::Serialize)]
pub struct CurveRow {
    /// Reduced contact radius A.
    pub contact_radius: f64,
    /// Reduced force P̄ = F/(πWR).
    pub force: f64,
    /// Reduced approach Δ.
    pub approach: f64,
    /// Ratio m = c/a of the cohesive zone (Maugis–Dugdale; 1 for Hertz and JKR; empty for
    /// DMT, where the attraction reaches everywhere).
    pub zone_ratio: Option<f64>,
    /// `stable` where the approach grows with the contact radius (the branch an
    /// approach-controlled path follows), else `unstable`.
    pub branch: &'static str,
}

/// Which part of a curve to keep.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Branch {
    /// The points stable under approach control (dΔ/dA > 0).
    Stable,
    /// Every point.
    All,
}

/// A sphere's curve at `points` contact radii A = A_max (i/points)², i = 1 … points (denser
/// where JKR's √A terms change fastest).
pub fn sphere_curve(
    model: SphereModel,
    radius_max: f64,
    points: usize,
    branch: Branch,
) -> Result<Vec<CurveRow>> {
    if !(radius_max > 0.0) || !radius_max.is_finite() || points < 2 {
        return Err(Error::input(format!(
            "a curve needs a positive finite largest radius and at least 2 points, got \
             {radius_max} and {points}"
        )));
    }
    let at = |i: usize| model.at(radius_max * (i as f64 / points as f64).powi(2));
    let mut rows = Vec::with_capacity(points);
    for i in 1..=points {
        let p = at(i)?;
        // The branch from the slope of Δ(A), by a one-sided difference at the last point.
        let (q0, q1) = if i < points { (p, at(i + 1)?) } else { (at(i - 1)?, p) };
        let stable = q1.approach > q0.approach;
        if branch == Branch::Stable && !stable {
            continue;
        }
        rows.push(CurveRow {
            contact_radius: p.radius,
            force: p.force,
            approach: p.approach,
            zone_ratio: p.zone_ratio.is_finite().then_some(p.zone_ratio),
            branch: if stable { "stable" } else { "unstable" },
        });
    }
    Ok(rows)
}

/// One row of Maugis–Dugdale pull-off against λ (`gfmd-study adhesion-theory --pull-off`).
#[derive(Clone, Debug, Default, serde::Serialize)]
pub struct PullOffRow {
    /// Maugis' parameter λ.
    pub lambda: f64,
    /// Reduced pull-off force P̄ under load control.
    pub force: f64,
    /// Reduced contact radius there (0 where pull-off is at vanishing contact).
    pub contact_radius: f64,
    /// Reduced approach there.
    pub approach: f64,
}

/// The Maugis–Dugdale pull-off at each λ.
pub fn pull_off_table(lambdas: &[f64]) -> Result<Vec<PullOffRow>> {
    lambdas
        .iter()
        .map(|&lambda| {
            let p = SphereModel::MaugisDugdale(lambda).pull_off()?;
            Ok(PullOffRow {
                lambda,
                force: p.force,
                contact_radius: p.radius,
                approach: p.approach,
            })
        })
        .collect()
}

/// −Z(1/2) of the square lattice, 4|ζ(1/2)| β(1/2) (ζ Riemann's, β Dirichlet's): in a square
/// periodic cell of side L with zero-mean displacement, the displacement under a point force F
/// is the isolated half-space's F/(πE'r) less 3.9002649 F/(πE'L) near the force.
pub const SQUARE_LATTICE_ZETA: f64 = 3.900_264_920_001_956;

/// How much less a periodic array of spheres (one per square cell of side `cell`) approaches
/// than an isolated sphere at the same force: δ_isolated = δ_periodic + 3.9002649 F/(πE'L),
/// to leading order in a/L (the images' displacement at the contact, measured: Hertz at
/// a/L = 0.085 to 0.06 %, at a/L = 0.19 to 0.7 %, against 14 % and 30 % uncorrected).
pub fn periodic_approach_shift(force: f64, modulus: f64, cell: f64) -> f64 {
    SQUARE_LATTICE_ZETA * force / (PI * modulus * cell)
}

/// One step of an approach path of a sphere in reduced units (`gfmd-study adhesion-reduce`).
#[derive(Clone, Debug, Default, serde::Serialize)]
pub struct ReducedStep {
    /// The step's number in the path.
    pub step: usize,
    /// Reduced approach Δ = δ/(π²W²R/K²)^{1/3} of the isolated sphere: the periodic cell's
    /// approach plus [`periodic_approach_shift`].
    pub approach: f64,
    /// Reduced force P̄ = p̄L²/(πWR).
    pub force: f64,
    /// `loading` where the approach grew from the step before (and at the first step),
    /// `unloading` where it fell, `hold` where it stayed.
    pub branch: &'static str,
}

/// A path's (approach, mean pressure) steps, solved in a square periodic cell of side `cell`,
/// in the reduced units of the isolated sphere.
pub fn reduce_path(sphere: &Sphere, cell: f64, steps: &[(f64, f64)]) -> Vec<ReducedStep> {
    let mut out = Vec::with_capacity(steps.len());
    for (i, &(approach, mean_pressure)) in steps.iter().enumerate() {
        let branch = match i.checked_sub(1).map(|j| approach.total_cmp(&steps[j].0)) {
            None | Some(std::cmp::Ordering::Greater) => "loading",
            Some(std::cmp::Ordering::Less) => "unloading",
            Some(std::cmp::Ordering::Equal) => "hold",
        };
        let force = mean_pressure * cell * cell;
        let isolated = approach + periodic_approach_shift(force, sphere.modulus, cell);
        out.push(ReducedStep {
            step: i,
            approach: isolated / sphere.approach_unit(),
            force: force / sphere.force_unit(),
            branch,
        });
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    fn rel(a: f64, b: f64) -> f64 {
        (a - b).abs() / b.abs()
    }

    #[test]
    fn jkr_pull_off_is_three_halves_where_the_slope_vanishes() {
        let p = SphereModel::Jkr.pull_off().unwrap();
        assert!(rel(p.force, -1.5) < 1e-14, "{p:?}");
        // dP̄/dA = 0 at pull-off under load control, by central differences; the curvature
        // there is positive (a minimum).
        let f = |a: f64| SphereModel::Jkr.at(a).unwrap().force;
        let (a, h) = (p.radius, 1e-5);
        assert!(((f(a + h) - f(a - h)) / (2.0 * h)).abs() < 1e-9);
        assert!(f(a + h) + f(a - h) - 2.0 * f(a) > 0.0);
        // The golden section finds the same minimum from the curve alone.
        let found = golden_minimum(f, 0.1, 5.0);
        assert!(rel(found, a) < 1e-6, "{found} against {a}");
        assert_eq!(SphereModel::Dmt.pull_off().unwrap().force, -2.0);
    }

    #[test]
    fn maugis_dugdale_pull_off_tends_to_jkr_at_large_lambda() {
        // λ → ∞: JKR's −1.5 (measured: −1.5000164 at λ = 100, −1.5016 at λ = 10).
        let jkr = SphereModel::MaugisDugdale(100.0).pull_off().unwrap().force;
        assert!(rel(jkr, -1.5) < 1e-4, "λ = 100: {jkr}");
        let jkr = SphereModel::MaugisDugdale(1e4).pull_off().unwrap().force;
        assert!(rel(jkr, -1.5) < 1e-6, "λ = 1e4: {jkr}");
    }

    #[test]
    fn maugis_dugdale_pull_off_tends_to_dmt_at_small_lambda() {
        // λ → 0: DMT's −2 (measured: −1.99829 at λ = 0.01; the correction is of order λ).
        let dmt = SphereModel::MaugisDugdale(0.01).pull_off().unwrap().force;
        assert!(rel(dmt, -2.0) < 2e-3, "λ = 0.01: {dmt}");
        let dmt = SphereModel::MaugisDugdale(1e-4).pull_off().unwrap().force;
        assert!(rel(dmt, -2.0) < 2e-5, "λ = 1e-4: {dmt}");
    }

    #[test]
    fn maugis_dugdale_pull_off_at_unit_lambda_is_the_reference_value() {
        // λ = 1: −1.600735, the least of Adhesion 0.93's ReferenceSolutions.MaugisDugdale._load
        // (an independent implementation: brentq on m) over 20000 radii in 0.01 … 2; the
        // Carpick–Ogletree–Salmeron-type fit −7/4 + (1/4)(4.04λ^{1/4} − 1)/(4.04λ^{1/4} + 1)
        // quoted for Maugis' curve gives −1.599 there.
        let one = SphereModel::MaugisDugdale(1.0).pull_off().unwrap().force;
        assert!((one + 1.600735).abs() < 2e-6, "λ = 1: {one}");
    }

    #[test]
    fn maugis_dugdale_pull_off_falls_monotonically_from_dmt_to_jkr() {
        let lambdas = [0.01, 0.1, 0.3, 0.5, 1.0, 2.0, 3.0, 10.0, 100.0];
        let f: Vec<f64> = lambdas
            .iter()
            .map(|&l| SphereModel::MaugisDugdale(l).pull_off().unwrap().force)
            .collect();
        assert!(f.windows(2).all(|w| w[1] > w[0]), "{f:?}");
    }

    #[test]
    fn maugis_dugdale_curve_tends_to_jkr_at_large_lambda() {
        // At λ = 1000 every point within 0.015 (force) and 0.01 (approach) of JKR.
        for a in [0.3, 0.7, 1.0, 1.5, 2.5] {
            let (md, jkr) = (
                SphereModel::MaugisDugdale(1000.0).at(a).unwrap(),
                SphereModel::Jkr.at(a).unwrap(),
            );
            assert!((md.force - jkr.force).abs() < 0.015, "A = {a}: {md:?} {jkr:?}");
            assert!((md.approach - jkr.approach).abs() < 0.01, "A = {a}: {md:?} {jkr:?}");
        }
    }

    #[test]
    fn maugis_dugdale_curve_tends_to_dmt_at_small_lambda() {
        // At λ = 1e-6 every point within 0.005 of DMT (the approach converges as λ^{1/2}).
        for a in [0.3, 0.7, 1.0, 1.5, 2.5] {
            let (md, dmt) =
                (SphereModel::MaugisDugdale(1e-6).at(a).unwrap(), SphereModel::Dmt.at(a).unwrap());
            assert!((md.force - dmt.force).abs() < 0.005, "A = {a}: {md:?} {dmt:?}");
            assert!((md.approach - dmt.approach).abs() < 0.005, "A = {a}: {md:?} {dmt:?}");
        }
    }

    #[test]
    fn maugis_dugdale_zone_solves_its_equation() {
        for (lambda, a) in [(0.1, 0.5), (1.0, 1.0), (3.0, 0.2), (10.0, 2.0)] {
            let p = SphereModel::MaugisDugdale(lambda).at(a).unwrap();
            let theta = (1.0 / p.zone_ratio).acos();
            assert!(zone_equation(lambda, a, theta).abs() < 1e-10, "λ = {lambda}, A = {a}");
            assert!(p.zone_ratio > 1.0);
        }
    }

    #[test]
    fn maugis_dugdale_at_vanishing_work_is_hertz() {
        // A sphere of R = 100, E' = 8/3 with a Dugdale range ρ = 1 and W → 0: the dimensional
        // force and approach at a = 5 tend to Hertz's 4E'a³/(3R) and a²/R.
        let (r, e, a) = (100.0, 8.0 / 3.0, 5.0);
        for w in [1e-6, 1e-9] {
            let s = Sphere { radius: r, modulus: e, work: w };
            let lambda = s.dugdale_lambda(1.0);
            let p = SphereModel::MaugisDugdale(lambda).at(a / s.radius_unit()).unwrap();
            let (force, approach) = (p.force * s.force_unit(), p.approach * s.approach_unit());
            let (fh, dh) = (4.0 * e * a.powi(3) / (3.0 * r), a * a / r);
            // The adhesive pull is ~ σ0 πc², c² = 2Rρ + a²: of order W; relative 1e-3 at 1e-6.
            let tol = w * 1e3;
            assert!(rel(force, fh) < tol, "W = {w}: {force} against {fh}");
            assert!(rel(approach, dh) < tol, "W = {w}: {approach} against {dh}");
        }
    }

    #[test]
    fn maugis_dugdale_zero_radius_limit_matches_the_curve() {
        for lambda in [0.05, 0.3, 0.8] {
            let small = SphereModel::MaugisDugdale(lambda).at(1e-7).unwrap().force;
            let limit = maugis_dugdale_zero_radius_force(lambda);
            assert!(rel(small, limit) < 1e-5, "λ = {lambda}: {small} against {limit}");
        }
    }

    #[test]
    fn sphere_units_round_trip() {
        let s = Sphere { radius: 50.0, modulus: 2.0, work: 0.01 };
        assert!(rel(s.dugdale_lambda(s.dugdale_range(0.7)), 0.7) < 1e-14);
        // λ = σ0 (9R/(2πWE'²))^{1/3}, the same parameter written with E'.
        let direct = s.work / 0.3 * (9.0 * s.radius / (2.0 * PI * s.work * 4.0)).cbrt();
        assert!(rel(s.dugdale_lambda(0.3), direct) < 1e-14);
    }

    #[test]
    fn wavy_surface_without_work_is_westergaard() {
        let w = Wavy { wavelength: 64.0, amplitude: 0.5, modulus: 8.0 / 3.0, work: 0.0 };
        let p_star = PI * 8.0 / 3.0 * 0.5 / 64.0;
        for a in [1.0, 8.0, 16.0, 30.0] {
            let expect = p_star * (PI * a / 64.0).sin().powi(2);
            assert!(rel(w.mean_pressure(a), expect) < 1e-14, "a = {a}");
        }
        assert_eq!(w.alpha(), 0.0);
    }

    #[test]
    fn wavy_surface_in_small_contacts_is_the_jkr_cylinder() {
        // For a ≪ λ the sinusoid is a cylinder of radius R = λ²/(4π²Δ), whose JKR line load
        // per length is πE'a²/(4R) − (2πE'Wa)^{1/2}; per period it is p̄λ.
        let w = Wavy { wavelength: 1000.0, amplitude: 2.0, modulus: 8.0 / 3.0, work: 0.05 };
        let r = w.wavelength.powi(2) / (4.0 * PI * PI * w.amplitude);
        for a in [0.5, 2.0, 5.0] {
            let cylinder =
                PI * w.modulus * a * a / (4.0 * r) - (2.0 * PI * w.modulus * w.work * a).sqrt();
            let wavy = w.mean_pressure(a) * w.wavelength;
            // Relative corrections of order (πa/λ)²: below 1e-4 here.
            assert!(rel(wavy, cylinder) < 1e-4, "a = {a}: {wavy} against {cylinder}");
        }
    }

    /// A wavy surface whose Johnson parameter α is below 1/2: it has a pull-off.
    const WAVY: Wavy = Wavy { wavelength: 64.0, amplitude: 1.0, modulus: 8.0 / 3.0, work: 0.02 };

    #[test]
    fn wavy_pull_off_is_a_minimum_of_the_mean_pressure() {
        let w = WAVY;
        assert!(w.alpha() < 0.5);
        let (p, a) = w.pull_off().unwrap();
        assert!(p < 0.0);
        let h = 1e-4;
        assert!(w.mean_pressure(a - h) > p && w.mean_pressure(a + h) > p);
    }

    #[test]
    fn wavy_pull_off_vanishes_with_alpha_large() {
        let sticky = Wavy { work: 1.0, ..WAVY };
        assert!(sticky.alpha() > 0.6 && sticky.pull_off().is_none());
    }
}

#[cfg(test)]
mod table_tests {
    use super::*;

    #[test]
    fn jkr_stable_branch_starts_at_the_least_approach() {
        // JKR's Δ(A) has its minimum at A = 6^{-1/3}: the stable branch starts there.
        let rows = sphere_curve(SphereModel::Jkr, 3.0, 400, Branch::Stable).unwrap();
        let first = rows[0].contact_radius;
        assert!((first - 6f64.powf(-1.0 / 3.0)).abs() < 0.02, "{first}");
        assert!(rows.windows(2).all(|w| w[1].approach > w[0].approach));
        let all = sphere_curve(SphereModel::Jkr, 3.0, 400, Branch::All).unwrap();
        assert_eq!(all.len(), 400);
        assert!(all.iter().any(|r| r.branch == "unstable"));
    }

    #[test]
    fn square_lattice_zeta_is_four_zeta_beta() {
        // ζ(1/2) = −1.4603545088095868, β(1/2) = 0.6676914571896092 (Dirichlet's beta).
        let z = 4.0 * 1.460_354_508_809_586_8 * 0.667_691_457_189_609_2;
        assert!((z - SQUARE_LATTICE_ZETA).abs() < 1e-13);
    }

    #[test]
    fn reduced_path_is_in_units_of_pi_w_r() {
        let s = Sphere { radius: 100.0, modulus: 8.0 / 3.0, work: 0.01 };
        let steps = [(0.0, 0.0), (1.0, -PI * 1e-4), (1.0, 0.0), (0.5, 0.0)];
        let r = reduce_path(&s, 100.0, &steps);
        assert!((r[1].force + 1.0).abs() < 1e-14);
        // The cell's tensile force −π lets the isolated sphere approach 3.90026/(100 E') less.
        let shifted = (1.0 - SQUARE_LATTICE_ZETA / (100.0 * s.modulus)) / s.approach_unit();
        assert!((r[1].approach - shifted).abs() < 1e-14);
        assert!((r[2].approach - 1.0 / s.approach_unit()).abs() < 1e-14);
        let branches: Vec<&str> = r.iter().map(|x| x.branch).collect();
        assert_eq!(branches, ["loading", "loading", "hold", "unloading"]);
    }
}
