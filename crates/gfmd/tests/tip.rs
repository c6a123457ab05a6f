//! The scanning-probe reliability cutoff against a simulated scan: a generated surface imaged by
//! a spherical tip (the morphological dilation of the surface by the sphere).

use gfmd::field::{Field, Sidecar};
use gfmd::stats::{min_curvature_x, reliability_cutoff, Reliability};
use gfmd::surface::{generate, Normalisation, SurfaceSpec};
use ndarray::Array2;

/// What a rigid sphere of radius `r` records scanning `h` (periodic, unit spacing): at each node
/// the height of its apex when it rests on the surface, max over the surface points x' within
/// reach of h(x') − (r − √(r² − |x − x'|²)). Points farther than `reach` cannot be touched
/// first: the cap there lies deeper than the surface's peak-to-valley height.
fn scan_with_tip(h: &Array2<f64>, r: f64) -> Array2<f64> {
    let (ny, nx) = h.dim();
    let span =
        h.iter().fold(f64::MIN, |a, v| a.max(*v)) - h.iter().fold(f64::MAX, |a, v| a.min(*v));
    // Depth r − √(r² − ρ²) ≥ span from ρ² ≥ 2 r span − span².
    let reach = (2.0 * r * span - span * span).max(0.0).sqrt().min(r).ceil() as i64;
    let mut offsets = Vec::new();
    for dy in -reach..=reach {
        for dx in -reach..=reach {
            let rho2 = (dx * dx + dy * dy) as f64;
            if rho2 <= r * r {
                offsets.push((dx, dy, r - (r * r - rho2).sqrt()));
            }
        }
    }
    Array2::from_shape_fn((ny, nx), |(y, x)| {
        offsets
            .iter()
            .map(|&(dx, dy, depth)| {
                let xx = (x as i64 + dx).rem_euclid(nx as i64) as usize;
                let yy = (y as i64 + dy).rem_euclid(ny as i64) as usize;
                h[[yy, xx]] - depth
            })
            .fold(f64::MIN, f64::max)
    })
}

fn periodic(h: Array2<f64>) -> Field {
    Field::new(h, Sidecar { periodic: true, ..Default::default() })
}

/// The scale where the tip's shape takes over is λ_t, where the true surface's smallest
/// curvature reaches −1/R: below it the surface is sharper than the tip and the scan records the
/// tip's cap. The cutoff estimated on the scan (criterion −1/(2R)) lies above λ_t, since it
/// leaves a margin of a factor 2 in curvature, and at or below the true surface's own cutoff,
/// since the tip only blunts peaks, never sharpens them; the margin is where the estimate may
/// fall, so no tighter tolerance is claimed. At two pixels the scan's curvature is the tip's,
/// −1/R to within the factor (1 + s²)^{3/2} ≤ 2 that slopes s ≤ 0.8 give a sphere's flank,
/// while the surface's own is more than 4 times sharper (4.9, 9.8, 19.6 at R = 16, 32, 64).
#[test]
fn the_cutoff_of_a_tip_scan_is_where_the_tip_takes_over() {
    let spec = SurfaceSpec {
        nx: 256,
        ny: 256,
        hurst: 0.8,
        ql: 1.0,
        qs: 64.0,
        normalisation: Normalisation::RmsSlope(0.2),
        seed: 3,
    };
    let surface = periodic(generate(&spec).unwrap());
    for r in [16.0, 32.0, 64.0] {
        let scanned = periodic(scan_with_tip(&surface.data, r));
        let Reliability::Cutoff(estimate) = reliability_cutoff(&scanned, r).unwrap() else {
            panic!("R = {r}: no cutoff on the scan")
        };
        // −f/R' = −1/R for R' = R/2: the scale where the surface is as curved as the tip.
        let take_over = reliability_cutoff(&surface, r / 2.0).unwrap().length().unwrap();
        let own = reliability_cutoff(&surface, r).unwrap().length().unwrap();
        assert!(
            take_over < estimate && estimate <= own * (1.0 + 1e-9),
            "R = {r}: {take_over} {estimate} {own}"
        );
        let tip = min_curvature_x(&scanned, 2.0).unwrap() * r;
        let bare = min_curvature_x(&surface, 2.0).unwrap() * r;
        assert!(
            (-2.0..=-0.9).contains(&tip),
            "R = {r}: the scan's curvature × R at 2 pixels is {tip}"
        );
        assert!(bare < -4.0, "R = {r}: the surface's curvature × R at 2 pixels is {bare}");
        println!("R {r}: take-over {take_over:.2}, estimate {estimate:.2}, surface's own {own:.2}, curvature×R at 2 px: scan {tip:.2}, surface {bare:.2}");
    }
}
