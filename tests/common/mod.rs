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
