//! What the tests that run the tools share: the built binaries, a fresh temporary folder per
//! test, and running a command.

#![allow(dead_code)] // each test file uses its own part of this

use std::path::{Path, PathBuf};
use std::process::{Command, Output};

/// The built tool `name` (the binaries sit beside gfmd-relax).
pub fn tool(name: &str) -> Command {
    let dir = Path::new(env!("CARGO_BIN_EXE_gfmd-relax")).parent().unwrap();
    Command::new(dir.join(name))
}

/// An empty folder for one test: `gfmd-SUITE-PID-NAME` under the system's temporary folder.
pub fn temp_folder(suite: &str, name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("gfmd-{suite}-{}-{name}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).unwrap();
    d
}

/// Run a command to its end.
pub fn run(cmd: &mut Command) -> Output {
    cmd.output().expect("tool runs")
}

/// A command's standard error as text.
pub fn stderr(out: &Output) -> String {
    String::from_utf8_lossy(&out.stderr).into_owned()
}

/// A version-1 .npy file with this header dict (padded as numpy pads it) and these data bytes;
/// the dict is written as given, so a test can make it lie.
pub fn npy_with_header(dict: &str, data: &[u8]) -> Vec<u8> {
    let mut h = dict.to_string();
    while (10 + h.len() + 1) % 64 != 0 {
        h.push(' ');
    }
    h.push('\n');
    let mut b = b"\x93NUMPY\x01\x00".to_vec();
    b.extend((h.len() as u16).to_le_bytes());
    b.extend(h.as_bytes());
    b.extend(data);
    b
}

/// A version-1 .npy: `descr` ('<f8', '<u4', …), the shape as written in the header ("(2, 2)"; it
/// need not match the data, for hostile files), and the raw data bytes.
pub fn npy(descr: &str, shape: &str, data: &[u8]) -> Vec<u8> {
    npy_with_header(
        &format!("{{'descr': '{descr}', 'fortran_order': False, 'shape': {shape}, }}"),
        data,
    )
}

/// The little-endian bytes of float64 values, as a `<f8` .npy holds them.
pub fn f64_bytes(values: &[f64]) -> Vec<u8> {
    values.iter().flat_map(|v| v.to_le_bytes()).collect()
}

/// A refusal: exit `code`, a message with `error:`, no panic.
pub fn assert_refused(out: &Output, code: i32) {
    let err = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(code), "{err}");
    assert!(err.contains("error:"), "{err}");
    assert!(!err.contains("panicked"), "{err}");
}

/// A generated surface (H = 0.3, rms slope 0.031) of `n` nodes a side and q_s `qs` at `path`.
pub fn surface(path: &Path, n: &str, qs: &str) {
    let o = run(tool("gen-surface")
        .args(["--n", n, "--hurst", "0.3", "--qs", qs, "--rms-slope", "0.031", "-o"])
        .arg(path));
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
}

/// The rows of a CSV table, each by column name.
pub fn csv_rows(path: &Path) -> Vec<std::collections::HashMap<String, String>> {
    let mut rdr = csv::Reader::from_path(path).unwrap();
    let headers = rdr.headers().unwrap().clone();
    rdr.records()
        .map(|r| {
            headers
                .iter()
                .zip(r.unwrap().iter())
                .map(|(h, v)| (h.to_string(), v.to_string()))
                .collect()
        })
        .collect()
}

/// The number in column `col` of a row of [`csv_rows`].
pub fn num(row: &std::collections::HashMap<String, String>, col: &str) -> f64 {
    row[col].parse().unwrap_or_else(|_| panic!("{col} = '{}'", row[col]))
}

/// Every tool of the workspace.
pub const TOOLS: [&str; 13] = [
    "gen-surface",
    "surface-stats",
    "gfmd-relax",
    "hk-label",
    "cluster-stats",
    "hertz-fraction",
    "import-surface",
    "gfmd-study",
    "gfmd-bench",
    "asperity-model",
    "ensemble-mean",
    "convergence-table",
    "plot-figure",
];

/// A float64 .npy of shape (ny, nx).
pub fn npy_f64(values: &[f64], ny: usize, nx: usize) -> Vec<u8> {
    npy("<f8", &format!("({ny}, {nx})"), &f64_bytes(values))
}
