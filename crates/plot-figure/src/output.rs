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

/// The plotted data that could not be put into CSV.
pub fn csv_fail(e: csv::Error) -> Error {
    Error::Failed(format!("cannot write the plotted data: {e}"))
}
