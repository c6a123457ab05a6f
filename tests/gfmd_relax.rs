//! gfmd-relax from the outside: refusals, load sweeps, runs that end early.

use std::path::PathBuf;

mod common;
use common::{assert_refused, run, surface, tool};

fn tmp(name: &str) -> PathBuf {
    common::temp_folder("gfmd-relax", name)
}

/// Loads that are not positive, a sidecar that disagrees with the array and a file that is not
/// a .npy are refused (exit 2).
#[test]
fn gfmd_relax_refuses_bad_input() {
    let d = tmp("relax");
    let s = d.join("s.npy");
    surface(&s, "64", "16");
    for p in ["0", "-1", "nan"] {
        let o = run(tool("gfmd-relax").arg(&s).args(["--pressure", p, "-o"]).arg(d.join("r")));
        assert_refused(&o, 2);
    }
    // A sidecar that disagrees with the array.
    std::fs::write(
        d.join("s.json"),
        r#"{"dx":1,"dy":1,"unit":"a","periodic":true,"nx":32,"ny":64}"#,
    )
    .unwrap();
    let o = run(tool("gfmd-relax").arg(&s).args(["--pressure", "0.002", "-o"]).arg(d.join("r2")));
    assert_refused(&o, 2);
    // Not a .npy at all.
    std::fs::write(d.join("junk.npy"), b"not an array").unwrap();
    let o = run(tool("gfmd-relax")
        .arg(d.join("junk.npy"))
        .args(["--pressure", "0.002", "-o"])
        .arg(d.join("r3")));
    assert_refused(&o, 2);
}

/// A run not converged within --max-iter exits 1 and writes nothing that looks like a result.
#[test]
fn gfmd_relax_unconverged_run_writes_nothing() {
    let d = tmp("relax-short");
    let s = d.join("s.npy");
    surface(&s, "64", "16");
    let r = d.join("short");
    let o = run(tool("gfmd-relax")
        .arg(&s)
        .args(["--pressure", "0.002", "--max-iter", "3", "-q", "-o"])
        .arg(&r));
    assert_eq!(o.status.code(), Some(1));
    assert!(String::from_utf8_lossy(&o.stderr).contains("residual"));
    assert!(!r.join("pressure.npy").exists() && !r.join("summary.csv").exists());
}

/// `--pressure P1,P2,…` solves each load in one process into RUN/p<P>/, the same files and the
/// same solution as separate runs; a bad load in the list is refused before anything is written.
#[test]
fn gfmd_relax_load_sweep_writes_one_folder_per_load() {
    let d = tmp("sweep");
    let s = d.join("s.npy");
    surface(&s, "64", "8");
    let sweep = d.join("sweep");
    let o =
        run(tool("gfmd-relax").arg(&s).args(["--pressure", "0.001,0.003", "-q", "-o"]).arg(&sweep));
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    for load in ["0.001", "0.003"] {
        let single = d.join(format!("single{load}"));
        let o = run(tool("gfmd-relax").arg(&s).args(["--pressure", load, "-q", "-o"]).arg(&single));
        assert!(o.status.success());
        let dir = sweep.join(format!("p{load}"));
        assert!(dir.join("summary.csv").exists(), "{} has no summary", dir.display());
        // The second load starts from the first (no multi-resolution start on 64²), so the
        // sweep reaches the same solution by another path: the same contact nodes, the same
        // pressure to well within the tolerance.
        let (a, b) = (
            gfmd::field::read_field(&dir.join("pressure.npy")).unwrap(),
            gfmd::field::read_field(&single.join("pressure.npy")).unwrap(),
        );
        let p_mean: f64 = load.parse().unwrap();
        assert!(
            a.data.iter().zip(b.data.iter()).all(|(x, y)| (*x > 0.0) == (*y > 0.0)),
            "{load}: contact sets differ"
        );
        let worst =
            a.data.iter().zip(b.data.iter()).map(|(x, y)| (x - y).abs()).fold(0.0, f64::max);
        assert!(worst < 1e-6 * p_mean, "{load}: pressures differ by {worst:e}");
    }
    let bad = d.join("bad");
    assert_refused(
        &run(tool("gfmd-relax").arg(&s).args(["--pressure", "0.001,-2", "-q", "-o"]).arg(&bad)),
        2,
    );
    assert!(!bad.exists(), "a refused sweep created its folder");
}

/// Runs that cannot succeed are refused up front (exit 2, nothing written): a tolerance below
/// what float64 reaches or not below 1, an approach at or past full contact, a load far past it.
#[test]
fn gfmd_relax_refuses_impossible_runs() {
    let d = tmp("impossible");
    let s = d.join("s.npy");
    surface(&s, "64", "8");
    let cases: &[&[&str]] = &[
        &["--pressure", "0.002", "--tol", "1e-16"],
        &["--pressure", "0.002", "--tol", "inf"],
        &["--pressure", "0.002", "--tol", "1"],
        &["--approach", "100"],
        &["--pressure", "1e10"],
        &["--pressure", "0.002", "--modulus", "1e-300"],
    ];
    for args in cases {
        let r = d.join("r");
        let o = run(tool("gfmd-relax").arg(&s).args(*args).arg("-q").arg("-o").arg(&r));
        assert_refused(&o, 2);
        assert!(!r.join("pressure.npy").exists(), "{args:?} wrote a result");
    }
}

/// A tolerance at the round-off floor ends as stagnated (exit 1, nothing written) in a
/// few hundred iterations, not at --max-iter.
#[test]
fn stagnation_ends_a_run_early() {
    let d = tmp("stagnation");
    let s = d.join("s.npy");
    surface(&s, "128", "16");
    for solver in ["bccg", "cg"] {
        let r = d.join(solver);
        let o = run(tool("gfmd-relax")
            .arg(&s)
            .args(["--pressure", "0.004", "--tol", "1e-15", "--solver", solver, "-q", "-o"])
            .arg(&r));
        let err = String::from_utf8_lossy(&o.stderr);
        match o.status.code() {
            Some(0) => assert!(r.join("pressure.npy").exists()),
            Some(1) => {
                assert!(
                    err.contains("stagnated") && !r.join("pressure.npy").exists(),
                    "{solver}: {err}"
                );
                let its: usize = err
                    .split(" after ")
                    .nth(1)
                    .and_then(|t| t.split(' ').next())
                    .and_then(|t| t.parse().ok())
                    .unwrap();
                assert!(its < 5000, "{solver}: {its} iterations before stopping");
            }
            other => panic!("{solver}: {other:?} {err}"),
        }
    }
}
