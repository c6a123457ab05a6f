//! What both figures share in writing their files: the names beside the prefix and the errors.

use gfmd::Error;
use std::path::{Path, PathBuf};

/// A figure that could not be drawn to `path`.
pub fn fail(path: &Path, e: impl std::fmt::Display) -> Error {
    Error::Failed(format!("cannot draw {}: {e}", path.display()))
}

/// PREFIX.EXT, the prefix kept whole (a dot in it is not an extension).
pub fn with_ext(prefix: &Path, ext: &str) -> PathBuf {
    let mut s = prefix.as_os_str().to_owned();
    s.push(format!(".{ext}"));
    PathBuf::from(s)
}

/// Refuse a prefix that names a directory or a device (`-o /dev/full`, `-o figures/`): the
/// figure's files are PREFIX.png, PREFIX.svg and PREFIX.csv beside it, never in or on it.
pub fn check_prefix(prefix: &Path) -> gfmd::Result<()> {
    match std::fs::metadata(prefix) {
        Ok(m) if m.is_dir() => Err(Error::input_at(
            "the output prefix is a directory: give -o DIR/NAME for DIR/NAME.png, .svg and .csv",
            prefix,
        )),
        Ok(m) if !m.is_file() => Err(Error::input_at(
            "the output prefix is a device, FIFO or socket: the figure is PREFIX.png, .svg and .csv",
            prefix,
        )),
        _ => Ok(()),
    }
}

/// The plotted data that could not be put into CSV.
pub fn csv_fail(e: csv::Error) -> Error {
    Error::Failed(format!("cannot write the plotted data: {e}"))
}
