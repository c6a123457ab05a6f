//! What every gfmd-tools binary shares: error reporting with the documented exit codes, and a
//! few argument helpers. The physics lives in the `gfmd` crate.

use std::process::ExitCode;

/// Run a tool's body; print `TOOL: error: WHAT (WHERE)` on failure and map the error to the exit
/// code of DESIGN.md (2 bad input, 1 failed run).
pub fn run(tool: &str, body: impl FnOnce() -> gfmd::Result<()>) -> ExitCode {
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
