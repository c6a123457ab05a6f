//! gen-surface from the outside: refusals, reproducible bytes.

use std::path::PathBuf;

mod common;
use common::{assert_refused, run, tool};

fn tmp(name: &str) -> PathBuf {
    common::temp_folder("gen-surface", name)
}

#[test]
fn gen_surface_refuses_impossible_parameters() {
    let d = tmp("gen");
    let out = d.join("s.npy");
    let cases: &[&[&str]] = &[
        &["--n", "64", "--hurst", "0.5", "--qs", "40", "--rms-slope", "0.03"],
        &["--n", "64", "--hurst", "0.5", "--ql", "8", "--qs", "8", "--rms-slope", "0.03"],
        &["--n", "64", "--hurst", "0.5", "--ql", "0.5", "--qs", "8", "--rms-slope", "0.03"],
        &["--n", "64", "--hurst", "1.5", "--qs", "8", "--rms-slope", "0.03"],
        &["--n", "64", "--hurst", "0.5", "--qs", "8", "--rms-slope", "0"],
        &["--n", "3", "--hurst", "0.5", "--qs", "1.5", "--rms-slope", "0.03"],
    ];
    for args in cases {
        let o = run(tool("gen-surface").args(*args).arg("-o").arg(&out));
        assert_refused(&o, 2);
        assert!(!out.exists(), "{args:?} left an output");
    }
    let o = run(tool("gen-surface").args([
        "--n",
        "16",
        "--hurst",
        "0.5",
        "--qs",
        "4",
        "--rms-slope",
        "0.03",
        "-o",
        "/nonexistent/dir/s.npy",
    ]));
    assert_refused(&o, 2);
}

#[test]
fn same_seed_same_bytes_on_any_thread_count() {
    let d = tmp("seed");
    let mk = |name: &str, threads: &str| {
        let o = run(tool("gen-surface")
            .env("RAYON_NUM_THREADS", threads)
            .args([
                "--n",
                "64",
                "--hurst",
                "0.3",
                "--qs",
                "16",
                "--rms-slope",
                "0.031",
                "--seed",
                "5",
                "-o",
            ])
            .arg(d.join(name)));
        assert!(o.status.success());
        std::fs::read(d.join(name)).unwrap()
    };
    assert_eq!(mk("a.npy", "1"), mk("b.npy", "2"));
}
