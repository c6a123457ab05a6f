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

/// The plastic field marks the nodes at H (1) and no other (0), its share is plastic_fraction,
/// and the plastic displacement is the overlap −g ≥ 0 at those nodes, 0 elsewhere; in load
/// and approach control, periodic and free, by bccg and cg.
#[test]
fn hardness_writes_the_plastic_fields_and_fraction() {
    let d = tmp("fields");
    let s = surface(&d);
    let hardness = 0.004;
    for (i, args) in [
        vec!["--pressure", "0.002"],
        vec!["--pressure", "0.002", "--boundary", "free"],
        vec!["--approach", "0.3"],
        vec!["--pressure", "0.002", "--solver", "cg"],
        vec!["--approach", "0.3", "--boundary", "free", "--solver", "cg"],
    ]
    .into_iter()
    .enumerate()
    {
        let r = d.join(format!("r{i}"));
        assert_ok(&run(tool("gfmd-relax")
            .arg(&s)
            .args(&args)
            .args(["--hardness", "0.004", "-q", "--fields"])
            .arg("plastic,plastic_displacement,gap")
            .arg("-o")
            .arg(&r)));
        let (p, plastic) = (field(&r.join("pressure.npy")), field(&r.join("plastic.npy")));
        let (flat, gap) = (field(&r.join("plastic_displacement.npy")), field(&r.join("gap.npy")));
        let mut count = 0;
        for k in 0..p.len() {
            assert!(p[k] <= hardness, "{args:?}: node {k} above H");
            assert_eq!(plastic[k], if p[k] >= hardness { 1.0 } else { 0.0 }, "{args:?}");
            if plastic[k] == 1.0 {
                count += 1;
                assert_eq!(flat[k], (-gap[k]).max(0.0), "{args:?}: node {k}");
            } else {
                assert_eq!(flat[k], 0.0, "{args:?}: node {k}");
            }
        }
        assert!(count > 0, "{args:?}: no plastic node");
        let row = summary(&r);
        assert_eq!(row["hardness"], "0.004");
        let fraction: f64 = row["plastic_fraction"].parse().unwrap();
        assert_eq!(fraction, count as f64 / p.len() as f64, "{args:?}");
        assert!(row["area_fraction"].parse::<f64>().unwrap() >= fraction);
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
