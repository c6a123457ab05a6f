//! One error type for the whole library. Every variant names what is wrong and, where there is
//! one, the file it concerns, so that a binary can print `TOOL: error: WHAT (WHERE)` unchanged.

use std::path::{Path, PathBuf};

/// Everything that can go wrong in the library; [`Error::exit_code`] maps it to the exit code.
#[derive(Debug, thiserror::Error)]
pub enum Error {
    /// The input (a file, a parameter) is not acceptable: exit code 2.
    #[error("{what}{}", where_suffix(.path))]
    Input {
        /// What is wrong, as a sentence fragment for `TOOL: error: WHAT`.
        what: String,
        /// The file it concerns, printed as ` (WHERE)`; `None` for a parameter.
        path: Option<PathBuf>,
    },
    /// Reading or writing a file failed at the operating-system level: exit code 2.
    #[error("{what}: {source}{}", where_suffix(.path))]
    Io {
        /// What was being done (e.g. "cannot create"), followed by the system's message.
        what: String,
        /// The file the operation was on.
        path: Option<PathBuf>,
        /// The operating system's error.
        #[source]
        source: std::io::Error,
    },
    /// A computation ran but did not reach what was asked (e.g. tolerance): exit code 1.
    #[error("{0}")]
    Failed(String),
}

fn where_suffix(path: &Option<PathBuf>) -> String {
    match path {
        Some(p) => format!(" ({})", p.display()),
        None => String::new(),
    }
}

impl Error {
    /// Bad input with no file to name (a parameter, a value inside a field).
    pub fn input(what: impl Into<String>) -> Self {
        Error::Input { what: what.into(), path: None }
    }
    /// Bad input in the file at `path`.
    pub fn input_at(what: impl Into<String>, path: &Path) -> Self {
        Error::Input { what: what.into(), path: Some(path.to_path_buf()) }
    }
    /// A failed system call on `path`; `what` says what was being done.
    pub fn io(what: impl Into<String>, path: &Path, source: std::io::Error) -> Self {
        Error::Io { what: what.into(), path: Some(path.to_path_buf()), source }
    }
    /// Attach a path to an error that has none yet.
    pub fn at(self, path: &Path) -> Self {
        match self {
            Error::Input { what, path: None } => {
                Error::Input { what, path: Some(path.to_path_buf()) }
            }
            Error::Io { what, path: None, source } => {
                Error::Io { what, path: Some(path.to_path_buf()), source }
            }
            other => other,
        }
    }
    /// The process exit code this error maps to (docs/conventions.md, "Exit codes": 2 bad
    /// input, 1 failed run).
    pub fn exit_code(&self) -> i32 {
        match self {
            Error::Failed(_) => 1,
            _ => 2,
        }
    }
}

/// `std::result::Result` with the library's [`Error`].
pub type Result<T> = std::result::Result<T, Error>;
