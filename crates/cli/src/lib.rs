//! What every gfmd-tools binary shares: error reporting with the documented exit codes, and a
//! few argument helpers. The physics lives in the `gfmd` crate.

use std::process::ExitCode;

/// Run a tool's body; print `TOOL: error: WHAT (WHERE)` on failure and map the error to the exit
/// code of DESIGN.md (2 bad input, 1 failed run).
///
/// A closed standard output (`tool | head`) ends the tool quietly, as in coreutils: SIGPIPE gets
/// its default action back (Rust ignores it, and a print would then panic).
pub fn run(tool: &str, body: impl FnOnce() -> gfmd::Result<()>) -> ExitCode {
    #[cfg(unix)]
    // SAFETY: called first thing in main, before any thread exists; SIG_DFL is a valid action.
    unsafe {
        libc::signal(libc::SIGPIPE, libc::SIG_DFL);
    }
    match body() {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("{tool}: error: {e}");
            ExitCode::from(e.exit_code() as u8)
        }
    }
}

/// The command line as one string, for provenance records.
pub fn command_line() -> String {
    std::env::args().collect::<Vec<_>>().join(" ")
}
