//! The solid's kernel from the outside: --kernel, --thickness and --poisson of gfmd-relax and
//! --kernel of gfmd-study; bad input refused in one line, exit 2, nothing written.

use std::path::{Path, PathBuf};
use std::process::Output;

mod common;
use common::{run, stderr, tool};

fn tmp(name: &str) -> PathBuf {
    common::temp_folder("kernel", name)
}

fn surface(path: &Path) {
    let o = run(tool("gen-surface")
        .args(["--n", "32", "--hurst", "0.3", "--qs", "8", "--rms-slope", "0.031", "-o"])
        .arg(path));
    assert!(o.status.success(), "{}", stderr(&o));
}

/// Exit 2, one line on stderr that names the tool and says error, no panic.
fn assert_refused_in_one_line(out: &Output, what: &str) {
    let err = stderr(out);
    assert_eq!(out.status.code(), Some(2), "{what}: {err}");
    assert!(!err.contains("panicked"), "{what}: {err}");
    let lines: Vec<&str> = err.lines().filter(|l| !l.trim().is_empty()).collect();
    assert!(lines.len() == 1 && lines[0].contains("error:"), "{what}: not one error line: {err}");
}

/// A refusal is exit 2, one line, and no output folder.
#[test]
fn gfmd_relax_refuses_kernels_it_cannot_take() {
    let d = tmp("refused");
    let s = d.join("s.npy");
    surface(&s);
    let cases: &[&[&str]] = &[
        &["--kernel", "lattic"],
        &["--kernel", "layer"],
        &["--kernel", ""],
        &["--thickness", "0"],
        &["--thickness", "-3"],
        &["--thickness", "nan"],
        &["--thickness", "inf"],
        &["--thickness", "1e-300"],
        &["--thickness", "1e101"],
        &["--thickness", "1e308", "--poisson", "0.5"],
        &["--thickness", "4", "--poisson", "0.6"],
        &["--thickness", "4", "--poisson", "-1"],
        &["--poisson", "0.3"],
        &["--kernel", "lattice", "--thickness", "4"],
        &["--kernel", "lattice", "--boundary", "free"],
        &["--thickness", "4", "--boundary", "free"],
    ];
    for args in cases {
        let r = d.join("r");
        let o = run(tool("gfmd-relax")
            .arg(&s)
            .args(["--pressure", "0.002"])
            .args(*args)
            .arg("-q")
            .arg("-o")
            .arg(&r));
        assert_refused_in_one_line(&o, &format!("{args:?}"));
        assert!(!r.exists(), "{args:?} left {}", r.display());
    }
}

/// A lattice puts an atom on each node: a surface whose pixels are not square is refused.
#[test]
fn gfmd_relax_refuses_the_lattice_on_pixels_that_are_not_square() {
    let d = tmp("pixels");
    let s = d.join("s.npy");
    surface(&s);
    let sidecar = d.join("s.json");
    let text = std::fs::read_to_string(&sidecar).unwrap();
    let mut meta: serde_json::Value = serde_json::from_str(&text).unwrap();
    meta["dy"] = serde_json::json!(2.0);
    std::fs::write(&sidecar, meta.to_string()).unwrap();
    let r = d.join("r");
    let o = run(tool("gfmd-relax")
        .arg(&s)
        .args(["--pressure", "0.002", "--kernel", "lattice", "-q", "-o"])
        .arg(&r));
    assert_refused_in_one_line(&o, "dy = 2 dx");
    assert!(stderr(&o).contains("square"), "{}", stderr(&o));
    assert!(!r.exists());
}

fn summary(dir: &Path) -> std::collections::HashMap<String, String> {
    let mut rdr = csv::Reader::from_path(dir.join("summary.csv")).unwrap();
    let headers = rdr.headers().unwrap().clone();
    let row = rdr.records().next().unwrap().unwrap();
    headers.iter().zip(row.iter()).map(|(h, v)| (h.to_string(), v.to_string())).collect()
}

/// The solids the kernel tests relax on: the name summary.csv gives each, its flags.
const SOLIDS: [(&str, &[&str]); 4] = [
    ("continuum", &[]),
    ("continuum", &["--kernel", "continuum"]),
    ("lattice", &["--kernel", "lattice"]),
    ("layer", &["--thickness", "2", "--poisson", "0.3"]),
];

/// The summary row of one relaxation at p̄ = 0.004 for each of SOLIDS, in their order.
fn relax_every_solid(name: &str) -> Vec<std::collections::HashMap<String, String>> {
    let d = tmp(name);
    let s = d.join("s.npy");
    surface(&s);
    let mut rows = Vec::new();
    for (i, (_, args)) in SOLIDS.iter().enumerate() {
        let r = d.join(format!("r-{i}"));
        let o = run(tool("gfmd-relax")
            .arg(&s)
            .args(["--pressure", "0.004"])
            .args(*args)
            .arg("-q")
            .arg("-o")
            .arg(&r));
        assert!(o.status.success(), "{args:?}: {}", stderr(&o));
        rows.push(summary(&r));
    }
    rows
}

/// summary.csv names each run's kernel, and the layer's thickness (empty for the others).
#[test]
fn gfmd_relax_records_the_kernel_in_the_summary() {
    for ((name, args), row) in SOLIDS.iter().zip(relax_every_solid("kinds")) {
        assert_eq!(row["kernel"], *name, "{args:?}");
        let expected_thickness = if *name == "layer" { "2.0" } else { "" };
        assert_eq!(row["thickness"], expected_thickness, "{args:?}");
    }
}

/// The stiffer layer and the softer lattice move the contact area the way their kernels say
/// (a thin layer is stiffer than the half-space at every q, the lattice softer at the zone
/// boundary); `--kernel continuum` is the default to the bit.
#[test]
fn each_kernel_moves_the_area_the_way_its_stiffness_says() {
    let area: Vec<f64> = relax_every_solid("areas")
        .iter()
        .map(|row| row["area_fraction"].parse().unwrap())
        .collect();
    assert_eq!(area[0], area[1], "--kernel continuum is the default");
    assert!(area[2] > area[0], "lattice {} vs continuum {}", area[2], area[0]);
    assert!(area[3] < area[0], "layer {} vs continuum {}", area[3], area[0]);
}

#[test]
fn gfmd_study_refuses_an_unknown_kernel() {
    let d = tmp("study");
    let o = run(tool("gfmd-study")
        .args(["--kernel", "springs", "stability", "--n", "16", "-o"])
        .arg(d.join("t.csv")));
    assert_refused_in_one_line(&o, "--kernel springs");
    assert!(!d.join("t.csv").exists());
}
