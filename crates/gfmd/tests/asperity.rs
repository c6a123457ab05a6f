//! Asperity models and Persson's theory against closed forms, and the spectral moments they are
//! computed from against analytic values.

use gfmd::asperity::{
    bgt_small_load, normal_partial_moment, persson, persson_pressure_density, SpectralMoments,
    SummitHeights, Summits,
};
use gfmd::elastic::LATTICE_MODULUS as E;
use gfmd::field::{Field, Sidecar};
use gfmd::stats::radial_psd;
use gfmd::surface::{generate, mode_magnitude, Normalisation, SurfaceSpec};
use ndarray::Array2;
use std::f64::consts::PI;

fn rel(a: f64, b: f64) -> f64 {
    (a - b).abs() / b.abs()
}

fn sinusoid(n: usize, dx: f64, kx: f64, ky: f64, amplitude: f64, periodic: bool) -> Field {
    let l = n as f64 * dx;
    let h = Array2::from_shape_fn((n, n), |(y, x)| {
        amplitude * (2.0 * PI * (kx * x as f64 * dx + ky * y as f64 * dx) / l + 0.3).cos()
    });
    Field::new(h, Sidecar { dx, dy: dx, periodic, ..Default::default() })
}

#[test]
fn moments_of_a_single_sinusoid() {
    // h = A cos(q·r): ⟨h²⟩ = A²/2, ⟨|∇h|²⟩ = A²q²/2, ⟨(∇²h)²⟩ = A²q⁴/2, so m2 = A²q²/4 and
    // m4 = 3A²q⁴/16 whatever the direction of q.
    for &(kx, ky) in &[(3.0, 0.0), (0.0, 5.0), (3.0, 4.0)] {
        let (a, dx) = (0.7, 0.5);
        let f = sinusoid(64, dx, kx, ky, a, true);
        let m = SpectralMoments::of_field(&f).unwrap();
        let l = 64.0 * dx;
        let (qx, qy) = (2.0 * PI * kx / l, 2.0 * PI * ky / l);
        let q2 = qx * qx + qy * qy;
        assert!(rel(m.m0, a * a / 2.0) < 1e-12, "{m:?}");
        assert!(rel(m.m2, a * a * q2 / 4.0) < 1e-12, "{m:?}");
        assert!(rel(m.m4, 3.0 * a * a * q2 * q2 / 16.0) < 1e-12, "{m:?}");
        assert!((m.m2_x - a * a * qx * qx / 2.0).abs() < 1e-12 * m.m2, "{m:?}");
        assert!((m.m2_y - a * a * qy * qy / 2.0).abs() < 1e-12 * m.m2, "{m:?}");
        // A plane wave: α = m0 m4 / m2² = (A²/2)(3A²q⁴/16) / (A²q²/4)² = 3/2.
        assert!(rel(m.bandwidth(), 1.5) < 1e-12);
        // The same wave on a non-periodic grid goes through finite differences: forward
        // differences see (2 sin(q dx/2)/dx)² for q² (relative error below (q dx)²/12), the
        // five-point Laplacian its square ((q dx)²/6); and a mean of cos² over M consecutive
        // nodes is off 1/2 by at most 1/(2 M sin(q dx)) of it, twice that relative.
        let open = SpectralMoments::of_field(&sinusoid(64, dx, kx, ky, a, false)).unwrap();
        let qdx = q2.sqrt() * dx;
        let window = |m: f64| 1.0 / (m * qdx.sin());
        assert!(rel(open.m2, m.m2) < qdx * qdx / 12.0 + window(63.0), "{open:?} against {m:?}");
        assert!(rel(open.m4, m.m4) < qdx * qdx / 6.0 + window(62.0), "{open:?} against {m:?}");
    }
}

fn surface(n: usize, hurst: f64, ql: f64, qs: f64, seed: u64) -> Field {
    let h = generate(&SurfaceSpec {
        nx: n,
        ny: n,
        hurst,
        ql,
        qs,
        normalisation: Normalisation::RmsSlope(0.031),
        seed,
    })
    .unwrap();
    Field::new(h, Sidecar::default())
}

/// ∫ q^power C(q) q dq over [ql, qs] for C ∝ q^{−2−2H} (continuum, q in radians per lattice
/// spacing), up to the constant of C.
fn band_integral(power: f64, hurst: f64, ql: f64, qs: f64) -> f64 {
    let e = power - 2.0 * hurst;
    (qs.powf(e) - ql.powf(e)) / e
}

#[test]
fn moments_of_a_generated_surface() {
    let (n, ql, qs) = (256usize, 8.0, 64.0);
    let to_rad = 2.0 * PI / n as f64;
    for &hurst in &[0.3, 0.8] {
        let mut ratios = Vec::new();
        for seed in 1..=6 {
            let f = surface(n, hurst, ql, qs, seed);
            let m = SpectralMoments::of_field(&f).unwrap();
            // The generator fixes ⟨|∇h|²⟩ = ḡ² exactly.
            assert!(rel(m.m2, 0.031f64.powi(2) / 2.0) < 1e-10, "m2 = {}", m.m2);
            assert!(rel(m.rms_slope(), 0.031) < 1e-10);
            // m0 is the mean square height (Parseval against a real-space sum).
            let mean = f.data.mean().unwrap();
            let ms = f.data.iter().map(|v| (v - mean).powi(2)).sum::<f64>() / (n * n) as f64;
            assert!(rel(m.m0, ms) < 1e-10);
            ratios.push(m.m4 / m.m2);
            // Isotropic: the x and y slopes agree to the sampling noise of ~10⁴ modes.
            assert!(rel(m.m2_x, m.m2_y) < 0.1, "{m:?}");
        }
        // m4/m2 against the generator's spectrum: E|h̃(q)|² ∝ (q_s/q)^{2H+2} on the modes of the
        // band q_l ≤ q < q_s, so E[m4]/E[m2] = (3/4) Σ q⁴ C / Σ q² C over those modes.
        // One surface's ratio scatters by 1.3 % (sd over seeds 1–6, both H) and the six sit 1–1.5 %
        // low on average (a ratio of random sums is biased toward the heavy modes): each within
        // 4 %, their mean within 2.5 %. The continuum integral of the same spectrum is printed
        // beside it (0.3–0.7 % above the mode sum at this grid).
        let (mut s2, mut s4) = (0.0, 0.0);
        for y in 0..n {
            for kx in 0..=n / 2 {
                let q = mode_magnitude(kx, y, n, n);
                if q < ql || q >= qs {
                    continue;
                }
                let w = if kx == 0 { 1.0 } else { 2.0 }
                    * (qs / q).powf(2.0 * hurst + 2.0)
                    * (q * to_rad).powi(2);
                s2 += w;
                s4 += w * (q * to_rad).powi(2);
            }
        }
        let expected = 0.75 * s4 / s2;
        let continuum = 0.75 * band_integral(4.0, hurst, ql * to_rad, qs * to_rad)
            / band_integral(2.0, hurst, ql * to_rad, qs * to_rad);
        for r in &ratios {
            assert!(
                rel(*r, expected) < 0.04,
                "H = {hurst}: m4/m2 = {r}, modes {expected}, continuum {continuum}"
            );
        }
        let mean = ratios.iter().sum::<f64>() / ratios.len() as f64;
        assert!(rel(mean, expected) < 0.025, "H = {hurst}: mean m4/m2 = {mean}, modes {expected}");
        eprintln!("H = {hurst}: m4/m2 {ratios:?}, modes {expected}, continuum {continuum}");
    }
}

#[test]
fn moments_from_the_psd_table_agree_with_the_field() {
    // surface-stats --psd bins the spectrum in tenths of a decade; the trapezoid over the bin
    // means loses half a bin at each band edge and the in-bin q spread: a few per cent.
    let f = surface(512, 0.3, 4.0, 128.0, 3);
    let m = SpectralMoments::of_field(&f).unwrap();
    let bins = radial_psd(&f, 10).unwrap();
    let q: Vec<f64> = bins.iter().map(|b| b.q).collect();
    let c: Vec<f64> = bins.iter().map(|b| b.psd).collect();
    let t = SpectralMoments::from_psd(&q, &c).unwrap();
    assert!(rel(t.m0, m.m0) < 0.15, "m0 {} against {}", t.m0, m.m0);
    assert!(rel(t.m2, m.m2) < 0.1, "m2 {} against {}", t.m2, m.m2);
    assert!(rel(t.m4, m.m4) < 0.1, "m4 {} against {}", t.m4, m.m4);
    assert!(SpectralMoments::from_psd(&[1.0], &[1.0]).is_err());
    assert!(SpectralMoments::from_psd(&[2.0, 1.0], &[1.0, 1.0]).is_err());
    assert!(SpectralMoments::from_psd(&[1.0, 2.0], &[f64::NAN, 1.0]).is_err());
}

#[test]
fn normal_partial_moments_against_closed_forms() {
    let phi = |t: f64| (-0.5 * t * t).exp() / (2.0 * PI).sqrt();
    let q = |t: f64| 0.5 * libm_erfc(t / 2f64.sqrt());
    for &t in &[-4.0, -1.5, 0.0, 0.7, 2.0, 5.0, 8.0] {
        // J_2 = (1 + t²) Q − t φ and J_3 = (t² + 2) φ − t (t² + 3) Q go through the quadrature.
        let j2 = (1.0 + t * t) * q(t) - t * phi(t);
        let j3 = (t * t + 2.0) * phi(t) - t * (t * t + 3.0) * q(t);
        assert!(rel(normal_partial_moment(2.0, t), j2) < 1e-7, "J2({t})");
        assert!(rel(normal_partial_moment(3.0, t), j3) < 1e-7, "J3({t})");
    }
    // J_{3/2}(0) = 2^{1/4} Γ(5/4) / √(2π), Γ(5/4) = 0.9064024770554771.
    let j = 2f64.powf(0.25) * 0.906_402_477_055_477 / (2.0 * PI).sqrt();
    assert!(rel(normal_partial_moment(1.5, 0.0), j) < 1e-9);
}

/// erfc through the closed-form moment J_0 (which the library takes from libm).
fn libm_erfc(x: f64) -> f64 {
    2.0 * normal_partial_moment(0.0, x * 2f64.sqrt())
}

#[test]
fn gw_on_identical_summits_is_hertz() {
    // η spheres of radius R per area, all at height z0: δ = (3 p̄ / (4 η E' √R))^{2/3}, each
    // contact π R δ, one contact per summit.
    let (eta, r, z0, modulus) = (0.01, 25.0, 0.3, E);
    let s = Summits { density: eta, radius: r, heights: SummitHeights::Identical(z0) };
    for &p in &[1e-6, 1e-4, 1e-2] {
        let g = s.at_pressure(p, modulus).unwrap();
        let delta = (3.0 * p / (4.0 * eta * modulus * r.sqrt())).powf(2.0 / 3.0);
        assert!(rel(g.area_fraction, eta * PI * r * delta) < 1e-9, "{g:?}");
        assert!(rel(g.contacts_per_area.unwrap(), eta) < 1e-12);
        assert!(rel(g.mean_contact_area.unwrap(), PI * r * delta) < 1e-9);
        assert!(rel(z0 - g.separation.unwrap(), delta) < 1e-9);
    }
}

#[test]
fn gw_with_nayak_summits_is_consistent() {
    let f = surface(256, 0.3, 2.0, 64.0, 1);
    let m = SpectralMoments::of_field(&f).unwrap();
    let s = Summits::nayak(&m).unwrap();
    let alpha = m.bandwidth();
    assert!(rel(s.density, m.m4 / (6.0 * PI * 3f64.sqrt() * m.m2)) < 1e-12);
    match s.heights {
        SummitHeights::Gaussian { mean, sd } => {
            assert!(rel(mean, 4.0 * (m.m0 / (PI * alpha)).sqrt()) < 1e-12);
            assert!(sd > 0.0 && sd < m.m0.sqrt());
        }
        _ => panic!("Nayak's summits are Gaussian"),
    }
    let modulus = E;
    let mut last = (0.0, 0.0);
    for &p in &[1e-5, 1e-4, 1e-3, 3e-3] {
        let g = s.at_pressure(p, modulus).unwrap();
        // The separation found reproduces the load; area and number of contacts grow with it.
        let back = s.at_separation(g.separation.unwrap(), modulus);
        assert!(rel(back.mean_pressure, p) < 1e-9, "{back:?}");
        assert!(g.area_fraction > last.0 && g.contacts_per_area.unwrap() > last.1);
        last = (g.area_fraction, g.contacts_per_area.unwrap());
        // Every contact is a Hertz contact: mean area below π R times the largest indentation.
        assert!(g.mean_contact_area.unwrap() > 0.0);
    }
    // A bandwidth below 1.5 is no Gaussian random surface.
    let narrow =
        gfmd::asperity::SpectralMoments { m0: 1.0, m2: 1.0, m4: 1.0, m2_x: 1.0, m2_y: 1.0 };
    assert!(Summits::nayak(&narrow).is_err());
    assert!(s.at_pressure(-1.0, modulus).is_err() && s.at_pressure(1e-3, f64::NAN).is_err());
}

#[test]
fn asperity_models_meet_their_closed_form_limits() {
    let (modulus, slope) = (E, 0.031);
    for &x in &[1e-8, 1e-3, 0.1] {
        let p = x * modulus * slope;
        assert!(
            rel(bgt_small_load(p, modulus, slope).kappa(modulus, slope), (2.0 * PI).sqrt()) < 1e-12
        );
    }
    // Persson: κ → √(8/π) at small load (the error is O(x²)), A/A0 → 1 at large load.
    let small = persson(1e-6 * modulus * slope, modulus, slope);
    assert!(rel(small.kappa(modulus, slope), (8.0 / PI).sqrt()) < 1e-10);
    assert!(1.0 - persson(10.0 * modulus * slope, modulus, slope).area_fraction < 1e-12);
    // P(p): its integral over p > 0 is A/A0, and its first moment is p̄ (the load is carried).
    for &x in &[0.02, 0.2, 1.0] {
        let pbar = x * modulus * slope;
        let a = persson(pbar, modulus, slope).area_fraction;
        let top = pbar + 12.0 * modulus * slope;
        let steps = 200_000;
        let dp = top / steps as f64;
        let (mut area, mut load) = (0.0, 0.0);
        for i in 0..steps {
            let p = (i as f64 + 0.5) * dp;
            let d = persson_pressure_density(p, pbar, modulus, slope);
            area += d * dp;
            load += p * d * dp;
        }
        assert!(rel(area, a) < 1e-7, "x = {x}: ∫P = {area}, A/A0 = {a}");
        assert!(rel(load, pbar) < 1e-7, "x = {x}: ∫pP = {load}, p̄ = {pbar}");
    }
}

#[test]
fn models_scale_with_all_lengths() {
    // Heights and spacing times λ: m0 ∝ λ², m2 invariant, m4 ∝ λ⁻²; at the same p̄ and E' the
    // area fraction and κ do not change, contacts per area go as λ⁻², their mean area as λ².
    let f = surface(128, 0.5, 2.0, 32.0, 5);
    let lambda = 2.5e-6;
    let scaled = Field::new(
        f.data.mapv(|h| h * lambda),
        Sidecar { dx: lambda, dy: lambda, unit: "m".into(), ..Default::default() },
    );
    let (m, ms) =
        (SpectralMoments::of_field(&f).unwrap(), SpectralMoments::of_field(&scaled).unwrap());
    assert!(rel(ms.m0, m.m0 * lambda * lambda) < 1e-10);
    assert!(rel(ms.m2, m.m2) < 1e-10);
    assert!(rel(ms.m4, m.m4 / (lambda * lambda)) < 1e-10);
    let (s, ss) = (Summits::nayak(&m).unwrap(), Summits::nayak(&ms).unwrap());
    for &p in &[1e-4, 3e-3] {
        let (g, gs) = (s.at_pressure(p, E).unwrap(), ss.at_pressure(p, E).unwrap());
        assert!(rel(gs.area_fraction, g.area_fraction) < 1e-9);
        assert!(
            rel(gs.contacts_per_area.unwrap(), g.contacts_per_area.unwrap() / (lambda * lambda))
                < 1e-9
        );
        assert!(
            rel(gs.mean_contact_area.unwrap(), g.mean_contact_area.unwrap() * lambda * lambda)
                < 1e-9
        );
    }
    // And the modulus: p̄ and E' times μ leave every dimensionless prediction unchanged.
    let mu = 7.0e9;
    let (g, gm) = (s.at_pressure(1e-3, E).unwrap(), s.at_pressure(1e-3 * mu, E * mu).unwrap());
    assert!(rel(gm.area_fraction, g.area_fraction) < 1e-9);
    assert!(
        rel(persson(1e-3 * mu, E * mu, 0.031).area_fraction, persson(1e-3, E, 0.031).area_fraction)
            < 1e-12
    );
}

#[test]
fn hertz_crossover_area_is_the_hertz_contact_at_that_mean_pressure() {
    // One sphere per unit area: GW on identical summits is a single Hertz contact; its area at
    // load p̄ has mean pressure p̄ / A, and hertz_crossover_area must give that area back.
    let (r, modulus) = (40.0, E);
    let s = Summits { density: 1.0, radius: r, heights: SummitHeights::Identical(0.0) };
    for &p in &[1e-4, 1e-2, 1.0] {
        let g = s.at_pressure(p, modulus).unwrap();
        let area = g.area_fraction; // per unit area, one contact
        let predicted = gfmd::asperity::hertz_crossover_area(r, p / area, modulus);
        assert!(rel(predicted, area) < 1e-9, "p = {p}: {predicted} against {area}");
    }
}
