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
