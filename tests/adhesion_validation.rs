//! gfmd-relax against the analytic references of `gfmd::adhesion_theory`: a sphere in a
//! periodic cell (the cell's images corrected to the isolated sphere), and its adhesive
//! pull-off against Maugis–Dugdale.

mod common;
use common::{csv_rows, num, run, temp_folder, tool};
use gfmd::adhesion_theory::periodic_approach_shift;
use gfmd::elastic::LATTICE_MODULUS as E;
use std::path::Path;

/// A paraboloid of radius `radius` on an n × n periodic cell, apex on node (n/2, n/2).
fn sphere(dir: &Path, n: usize, radius: f64) -> std::path::PathBuf {
    let path = dir.join("sphere.npy");
    let o = run(tool("gfmd-study")
        .args(["paraboloid", "--n", &n.to_string(), "--radius", &radius.to_string(), "-o"])
        .arg(&path));
    assert!(o.status.success(), "{}", common::stderr(&o));
    path
}

#[test]
fn sphere_without_adhesion_is_hertz_once_the_images_are_corrected() {
    // R = 200 on 256²: at approach 2 the contact radius is about 21.6 nodes (a/L = 0.085). The
    // periodic images lower the approach by 3.90026 F/(πE'L) (14 % here); corrected, the
    // approach is Hertz's (3F/(4E'√R))^{2/3} to 0.06 % (measured), asserted to 0.3 %.
    let dir = temp_folder("adhesion-validation", "hertz");
    let (n, radius, approach) = (256, 200.0, 2.0);
    let surf = sphere(&dir, n, radius);
    let out = dir.join("run");
    let o = run(tool("gfmd-relax")
        .arg(&surf)
        .args(["--approach", &approach.to_string(), "--tol", "1e-10", "-q", "-o"])
        .arg(&out));
    assert!(o.status.success(), "{}", common::stderr(&o));
    let row = &csv_rows(&out.join("summary.csv"))[0];
    let force = num(row, "mean_pressure") * (n * n) as f64;
    let hertz = (3.0 * force / (4.0 * E * radius.sqrt())).powf(2.0 / 3.0);
    let corrected = approach + periodic_approach_shift(force, E, n as f64);
    assert!((corrected / hertz - 1.0).abs() < 3e-3, "{corrected} against Hertz {hertz}");
    assert!((approach / hertz - 1.0).abs() > 0.1, "the images matter here: {approach} {hertz}");
}

#[test]
fn sphere_pull_off_at_small_tabor_parameter_is_maugis_dugdale() {
    // R = 100, W = 0.1132 on 128²: Maugis' length (πWR²/K)^{1/3} is 10 nodes and his approach
    // unit 1. The Dugdale range ρ = 6.367 gives λ = 0.1, where Maugis–Dugdale's pull-off is
    // −1.95059 πWR at vanishing contact (attraction out to about 34 nodes). Unloading from
    // approach 0.2 to −0.8 in steps of 0.1, the least force is −1.95054 πWR (measured; −1.9557
    // with steps of 0.05 from 1 to −1, 0.26 % off): asserted to 1 %. At λ = 1
    // and 3 the same grid is 5 % and 26 % off (cohesive zones of a few nodes and less): λ = 3
    // is the refinement test below, docs/adhesion.md gives the measured gaps.
    use gfmd::adhesion_theory::{Sphere, SphereModel};
    let dir = temp_folder("adhesion-validation", "pull-off");
    let (n, radius, work, lambda) = (128, 100.0, 0.1132, 0.1);
    let sphere_units = Sphere { radius, modulus: E, work };
    let range = sphere_units.dugdale_range(lambda);
    let surf = sphere(&dir, n, radius);
    let path: Vec<String> = (0..=10).map(|i| format!("{:.1}", 0.2 - 0.1 * i as f64)).collect();
    let least = least_force_along(&dir, &surf, n * n, &path, work, range);
    let measured = least / sphere_units.force_unit();
    let theory = SphereModel::MaugisDugdale(lambda).pull_off().unwrap().force;
    assert!((measured / theory - 1.0).abs() < 0.01, "pull-off {measured} against {theory}");
}

/// The least total force along the approach path `path` of the surface `surf` (`nodes` nodes)
/// under the Dugdale law of work `work` and range `range`, solved by gfmd-relax into dir/run.
fn least_force_along(
    dir: &Path,
    surf: &Path,
    nodes: usize,
    path: &[String],
    work: f64,
    range: f64,
) -> f64 {
    let out = dir.join("run");
    let o = run(tool("gfmd-relax")
        .arg(surf)
        .arg(format!("--approach={}", path.join(",")))
        .args(["--adhesion", "dugdale", "--work", &work.to_string()])
        .args(["--range", &range.to_string(), "--tol", "1e-8", "-q", "-o"])
        .arg(&out));
    assert!(o.status.success(), "{}", common::stderr(&o));
    csv_rows(&out.join("path.csv"))
        .iter()
        .map(|r| num(r, "mean_pressure") * nodes as f64)
        .fold(f64::INFINITY, f64::min)
}

/// The least force (in πWR) along an unloading path of the sphere with the Dugdale law at
/// Maugis parameter `lambda`: the continuum problem of R = 200, W = 0.226 on a 128² cell
/// (Maugis' length 20 nodes, a/L = 0.17 at pull-off), with every length scaled by `scale`
/// (the same problem on a grid of spacing 1/scale). The path is the cell's approach from 0.1
/// down to −0.5 in Maugis' approach unit (2·scale lattice units) in steps of 0.05. Returns the
/// least force and Maugis–Dugdale's pull-off.
fn refined_sphere_pull_off(dir: &Path, lambda: f64, scale: f64) -> (f64, f64) {
    use gfmd::adhesion_theory::{Sphere, SphereModel};
    let n = (128.0 * scale) as usize;
    let units = Sphere { radius: 200.0 * scale, modulus: E, work: 0.226 * scale };
    let range = units.dugdale_range(lambda);
    let dir = dir.join(format!("scale{scale}"));
    std::fs::create_dir_all(&dir).unwrap();
    let surf = sphere(&dir, n, units.radius);
    let path: Vec<String> = (0..=12)
        .map(|i| format!("{:.6}", (0.1 - 0.05 * i as f64) * units.approach_unit()))
        .collect();
    let least = least_force_along(&dir, &surf, n * n, &path, units.work, range);
    let theory = SphereModel::MaugisDugdale(lambda).pull_off().unwrap().force;
    (least / units.force_unit(), theory)
}

#[test]
fn sphere_pull_off_at_tabor_parameter_three_converges_under_refinement() {
    // λ = 3: Maugis–Dugdale's pull-off is −1.51676 πWR with a cohesive zone c − a = 0.068a,
    // 1.5 nodes at scale 1 (a = 22 nodes). With steps of 0.05 Maugis' approach units the
    // least force is −1.8649 at scale 1 (22.9 % stronger, measured) and −1.7012 at scale 2
    // (256², zone 3 nodes: 12.2 %): the error falls by 1.88 when the spacing halves. Finer
    // steps and grids come closer (steps of 0.025: 7.5 % at 512², 4.2 % at 1024²;
    // data/adhesion/pull-off.csv, docs/adhesion.md). Asserted: both stronger than the theory,
    // the finer within 15 %, and the error falling by at least 1.5.
    let dir = temp_folder("adhesion-validation", "refine-lambda3");
    let errors: Vec<f64> = [1.0, 2.0]
        .iter()
        .map(|&scale| {
            let (measured, theory) = refined_sphere_pull_off(&dir, 3.0, scale);
            measured / theory - 1.0
        })
        .collect();
    let (coarse, fine) = (errors[0], errors[1]);
    assert!(coarse > 0.0 && fine > 0.0, "the lattice adheres more strongly: {errors:?}");
    assert!(fine < 0.15, "at scale 2 within 15 % of Maugis–Dugdale: {errors:?}");
    assert!(coarse / fine > 1.5, "the error falls as the spacing: {errors:?}");
}

#[test]
fn wavy_surface_follows_johnson() {
    // h = −Δ(1 − cos(2πx/λ)), Δ = 2, λ = 1024 nodes, constant along y (1024 × 2); Johnson's
    // α = 0.3 (W = 0.0046264), p* = πE'Δ/λ = 0.016362. The exponential law of range 0.05 (the
    // short-range limit Johnson's JKR solution is): along the path 0.2, 0.5, 1, 1.5, 1, 0.5, 0.2
    // the mean pressure at the measured contact half-width a (repulsive fraction × λ/2) is
    // Johnson's p* sin²ψ − (2E'W tan ψ/λ)^{1/2} to 0.40 % of p* (measured; at range 0.1 of the
    // Dugdale law 2.1 %). Asserted to 1 % of p*: the half-width is known to half a node
    // (0.3 % of p*), the finite range accounts for the rest.
    use gfmd::adhesion_theory::Wavy;
    let dir = temp_folder("adhesion-validation", "wavy");
    let (nx, ny, amplitude, work) = (1024, 2, 2.0, 0.004_626_377_063_010_636);
    let heights: Vec<f64> = (0..nx * ny)
        .map(|i| {
            let x = (i % nx) as f64;
            -amplitude * (1.0 - (2.0 * std::f64::consts::PI * x / nx as f64).cos())
        })
        .collect();
    let surf = dir.join("wavy.npy");
    std::fs::write(&surf, common::npy_f64(&heights, ny, nx)).unwrap();
    let out = dir.join("run");
    let o = run(tool("gfmd-relax")
        .arg(&surf)
        .args(["--approach=0.2,0.5,1,1.5,1,0.5,0.2", "--adhesion", "exp"])
        .args(["--work", &work.to_string(), "--range", "0.05", "--tol", "1e-9", "-q", "-o"])
        .arg(&out));
    assert!(o.status.success(), "{}", common::stderr(&o));
    let wavy = Wavy { wavelength: nx as f64, amplitude, modulus: E, work };
    assert!((wavy.alpha() - 0.3).abs() < 1e-12);
    let p_star = wavy.full_contact_pressure();
    let rows = csv_rows(&out.join("path.csv"));
    assert_eq!(rows.len(), 7);
    for r in &rows {
        let a = num(r, "repulsive_fraction") * nx as f64 / 2.0;
        let (p, johnson) = (num(r, "mean_pressure"), wavy.mean_pressure(a));
        assert!((p - johnson).abs() < 0.01 * p_star, "a = {a}: {p} against Johnson {johnson}");
        // And not Westergaard's: adhesion lowers the pressure by 19 % to 32 % of p* here.
        assert!(p_star * (std::f64::consts::PI * a / nx as f64).sin().powi(2) - p > 0.15 * p_star);
    }
}
