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
