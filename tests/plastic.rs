//! gfmd-relax --hardness: the plastic fields and summary columns it writes, and the hardnesses
//! it refuses (exit 2, one line, nothing written).

use std::path::{Path, PathBuf};
use std::process::Output;

mod common;
use common::{run, stderr, tool};

fn tmp(name: &str) -> PathBuf {
    common::temp_folder("plastic", name)
}

fn assert_ok(out: &Output) {
    assert!(out.status.success(), "{}", stderr(out));
}

fn surface(d: &Path) -> PathBuf {
    let s = d.join("s.npy");
    assert_ok(&run(tool("gen-surface")
        .args(["--n", "64", "--hurst", "0.8", "--qs", "8", "--rms-slope", "0.031", "-o"])
        .arg(&s)));
    s
}

/// The summary's header and row, by column name.
fn summary(run_dir: &Path) -> std::collections::HashMap<String, String> {
    let text = std::fs::read_to_string(run_dir.join("summary.csv")).unwrap();
    let mut lines = text.lines();
    let header = lines.next().unwrap().split(',').map(String::from);
    header.zip(lines.next().unwrap().split(',').map(String::from)).collect()
}

fn field(path: &Path) -> Vec<f64> {
    gfmd::field::read_field(path).unwrap().data.into_iter().collect()
}

/// The routes the plastic tests relax by: load and approach control, periodic and free, by
/// bccg and cg.
const ROUTES: [&[&str]; 5] = [
    &["--pressure", "0.002"],
    &["--pressure", "0.002", "--boundary", "free"],
    &["--approach", "0.3"],
    &["--pressure", "0.002", "--solver", "cg"],
    &["--approach", "0.3", "--boundary", "free", "--solver", "cg"],
];

/// One relaxation at H = 0.004: its pressure, plastic, plastic displacement and gap fields,
/// and its summary row.
struct Plastic {
    pressure: Vec<f64>,
    plastic: Vec<f64>,
    flat: Vec<f64>,
    gap: Vec<f64>,
    summary: std::collections::HashMap<String, String>,
}

/// A relaxation at H = 0.004 by each of ROUTES, in their order.
fn relax_every_route(name: &str) -> Vec<Plastic> {
    let d = tmp(name);
    let s = surface(&d);
    let mut runs = Vec::new();
    for (i, args) in ROUTES.iter().enumerate() {
        let r = d.join(format!("r{i}"));
        assert_ok(&run(tool("gfmd-relax")
            .arg(&s)
            .args(*args)
            .args(["--hardness", "0.004", "-q", "--fields"])
            .arg("plastic,plastic_displacement,gap")
            .arg("-o")
            .arg(&r)));
        runs.push(Plastic {
            pressure: field(&r.join("pressure.npy")),
            plastic: field(&r.join("plastic.npy")),
            flat: field(&r.join("plastic_displacement.npy")),
            gap: field(&r.join("gap.npy")),
            summary: summary(&r),
        });
    }
    runs
}

/// No node's pressure exceeds H, and the plastic field marks the nodes at H (1) and no other
/// (0); some node is plastic on every route.
#[test]
fn the_plastic_field_marks_the_nodes_at_the_hardness() {
    let hardness = 0.004;
    for (args, r) in ROUTES.iter().zip(relax_every_route("fields")) {
        for (k, (&p, &plastic)) in r.pressure.iter().zip(&r.plastic).enumerate() {
            assert!(p <= hardness, "{args:?}: node {k} above H");
            assert_eq!(plastic, if p >= hardness { 1.0 } else { 0.0 }, "{args:?}: node {k}");
        }
        assert!(r.plastic.contains(&1.0), "{args:?}: no plastic node");
    }
}

/// The plastic displacement is the overlap −g ≥ 0 at the plastic nodes, 0 elsewhere.
#[test]
fn the_plastic_displacement_is_the_overlap_at_plastic_nodes() {
    for (args, r) in ROUTES.iter().zip(relax_every_route("displacement")) {
        for k in 0..r.plastic.len() {
            let want = if r.plastic[k] == 1.0 { (-r.gap[k]).max(0.0) } else { 0.0 };
            assert_eq!(r.flat[k], want, "{args:?}: node {k}");
        }
    }
}

/// The summary gives the hardness and, as plastic_fraction, the share of plastic nodes, which
/// the contact area includes.
#[test]
fn the_summary_gives_the_share_of_plastic_nodes() {
    for (args, r) in ROUTES.iter().zip(relax_every_route("fraction")) {
        let row = &r.summary;
        assert_eq!(row["hardness"], "0.004", "{args:?}");
        let count = r.plastic.iter().filter(|&&v| v == 1.0).count();
        let fraction: f64 = row["plastic_fraction"].parse().unwrap();
        assert_eq!(fraction, count as f64 / r.plastic.len() as f64, "{args:?}");
        assert!(row["area_fraction"].parse::<f64>().unwrap() >= fraction, "{args:?}");
    }
}

/// Without --hardness the two columns are there and empty.
#[test]
fn the_hard_wall_leaves_the_plastic_columns_empty() {
    let d = tmp("wall");
    let s = surface(&d);
    let r = d.join("r");
    assert_ok(&run(tool("gfmd-relax").arg(&s).args(["--pressure", "0.002", "-q", "-o"]).arg(&r)));
    let row = summary(&r);
    assert_eq!(row["hardness"], "");
    assert_eq!(row["plastic_fraction"], "");
}

/// H ≤ 0, H not finite, H below the mean pressure and a solver other than bccg or cg: exit 2
/// with one line, and no output folder; p̄ = H (every node plastic) is solved.
#[test]
fn bad_hardness_is_refused_in_one_line() {
    let d = tmp("bad");
    let s = surface(&d);
    let r = d.join("r");
    let cases: [&[&str]; 8] = [
        &["--pressure", "0.002", "--hardness", "0"],
        &["--pressure", "0.002", "--hardness", "-1"],
        &["--pressure", "0.002", "--hardness", "nan"],
        &["--pressure", "0.002", "--hardness", "inf"],
        &["--pressure", "0.002", "--hardness", "0.0019"],
        &["--pressure", "0.001,0.003", "--hardness", "0.0025"],
        &["--pressure", "0.002", "--hardness", "0.01", "--solver", "fire"],
        &["--pressure", "0.002", "--hardness", "0.01", "--solver", "gfmd"],
    ];
    for args in cases {
        let o = run(tool("gfmd-relax").arg(&s).args(args).arg("-o").arg(&r));
        let err = stderr(&o);
        assert_eq!(o.status.code(), Some(2), "{args:?}: {err}");
        assert!(err.starts_with("gfmd-relax: error: "), "{args:?}: {err}");
        assert_eq!(err.trim_end().lines().count(), 1, "{args:?}: {err}");
        assert!(err.contains("hardness"), "{args:?}: {err}");
        assert!(!r.exists(), "{args:?}: {} was written", r.display());
    }
    let o = run(tool("gfmd-relax")
        .arg(&s)
        .args(["--pressure", "0.002", "--hardness", "0.002", "-q", "-o"])
        .arg(&r));
    assert_ok(&o);
    assert_eq!(summary(&r)["plastic_fraction"], "1.0");
}
