//! An isotropic elastic layer of thickness T bonded to a rigid base (u = 0 at depth T), its
//! top frictionless (no shear traction) and loaded by a normal pressure.
//!
//! A mode e^{i q·r} of the load is a plane-strain problem in the plane of q and the normal.
//! The Papkovich–Neuber (or Love) solution of the Navier equations has the displacements
//! (A + B z) e^{qz} and (C + D z) e^{−qz}; the four conditions (zero shear and the pressure on
//! top, no displacement at the base) fix A … D, and the normal displacement of the top is
//! ũ = p̃ / K with, κ = 3 − 4ν and s = qT,
//!
//! K(q) = (E'q/2) · R(s),  R(s) = (κ cosh 2s + 2s² + c) / (κ sinh 2s − 2s),  c = 5 − 12ν + 8ν²,
//!
//! so that R → 1 as qT → ∞ (the half-space) and K → E'(1 − ν)²/((1 − 2ν) T) =
//! E(1 − ν)/((1 + ν)(1 − 2ν) T) as qT → 0: the oedometric (confined) modulus over the
//! thickness. The tests check R against a numerical integration of the Navier equations
//! across the layer and both limits.

/// R(qT) = K(q) / (E'q/2) of a layer of Poisson's ratio ν in (−1, 1/2].
pub fn stiffness_ratio(s: f64, poisson: f64) -> f64 {
    let kappa = 3.0 - 4.0 * poisson;
    let c = 5.0 - 12.0 * poisson + 8.0 * poisson * poisson;
    let x = 2.0 * s;
    if x < 1.0 {
        // κ sinh x − x = (κ − 1) x + κ (sinh x − x), the last by its series: no cancellation
        // when κ is near 1 (ν near 1/2).
        let mut term = x * x * x / 6.0;
        let mut sinh_minus_x = 0.0f64;
        let mut k = 3.0;
        while term.abs() > 1e-18 * sinh_minus_x.abs().max(f64::MIN_POSITIVE) {
            sinh_minus_x += term;
            term *= x * x / ((k + 1.0) * (k + 2.0));
            k += 2.0;
        }
        let den = (kappa - 1.0) * x + kappa * sinh_minus_x;
        (kappa * x.cosh() + 2.0 * s * s + c) / den
    } else {
        // Both sides times 2e^{−x}: finite for any thickness. Where e^{−x} underflows to zero
        // (x beyond about 745) R is 1 to the last bit, and the s² and x it would multiply may
        // overflow (s beyond 1e154 makes inf · 0).
        let (e1, e2) = ((-x).exp(), (-2.0 * x).exp());
        if e1 == 0.0 {
            return 1.0;
        }
        let num = kappa * (1.0 + e2) + 2.0 * (2.0 * s * s + c) * e1;
        let den = kappa * (1.0 - e2) - 2.0 * x * e1;
        num / den
    }
}

/// The stiffness of the layer in the limit qT → 0 over E'/T: (1 − ν)²/(1 − 2ν).
pub fn thin_limit(poisson: f64) -> f64 {
    (1.0 - poisson).powi(2) / (1.0 - 2.0 * poisson)
}
