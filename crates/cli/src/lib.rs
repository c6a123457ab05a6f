//! What every gfmd-tools binary shares: error reporting with the documented exit codes, and a
//! few argument helpers. The physics lives in the `gfmd` crate.

use std::ffi::OsStr;
use std::path::{Component, Path, PathBuf};
use std::process::ExitCode;

/// Run a tool's body; print `TOOL: error: WHAT (WHERE)` on failure and map the error to the exit
/// code of docs/conventions.md, "Exit codes" (2 bad input, 1 failed run).
///
/// A closed standard output (`tool | head`) ends the tool quietly, as in coreutils: SIGPIPE gets
/// its default action back (Rust ignores it, and a print would then panic). An interrupt
/// removes the temporaries of unfinished outputs.
pub fn run(tool: &str, body: impl FnOnce() -> gfmd::Result<()>) -> ExitCode {
    #[cfg(unix)]
    // SAFETY: called first thing in main, before any thread exists; SIG_DFL is a valid action.
    unsafe {
        libc::signal(libc::SIGPIPE, libc::SIG_DFL);
    }
    // SIGINT, SIGTERM, SIGHUP: remove the temporaries of outputs not yet in place, then exit
    // 130 as a shell does for an interrupted command. Outputs already renamed stay complete.
    let name = tool.to_string();
    let _ = ctrlc::set_handler(move || {
        gfmd::output::remove_temporaries();
        eprintln!("{name}: interrupted: no output left half-written");
        std::process::exit(130);
    });
    match body() {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("{tool}: error: {}", printable(&e.to_string()));
            ExitCode::from(e.exit_code() as u8)
        }
    }
}

/// `text` with its control characters escaped (`\u{1b}`, `\n`, ...): a message that quotes
/// what a file holds stays one line and sends the terminal no control sequence.
pub fn printable(text: &str) -> String {
    text.chars()
        .map(|c| if c.is_control() { c.escape_default().to_string() } else { c.to_string() })
        .collect()
}

/// The command line as one string, for provenance records; an argument that is not UTF-8 (a
/// file name in Latin-1) is written lossily.
pub fn command_line() -> String {
    std::env::args_os().map(|a| a.to_string_lossy().into_owned()).collect::<Vec<_>>().join(" ")
}

/// Which `=` of a `KEY=PATH` argument ends the key.
#[derive(Clone, Copy)]
pub enum KeyEnd {
    /// The first: the key has no `=`, the path may (`0.002=runs/a=b/summary.csv`).
    First,
    /// The last: the key may have `=` (a legend label `H=0.3=table.csv`), the path has none.
    Last,
}

/// A `KEY=PATH` argument split at its `=` (`None` without one). The path is taken as the OS
/// gave it, so a file name that is not UTF-8 still names its file; the key is text, lossily.
pub fn key_and_path(spec: &OsStr, end: KeyEnd) -> Option<(String, PathBuf)> {
    use std::os::unix::ffi::OsStrExt;
    let bytes = spec.as_bytes();
    let at = match end {
        KeyEnd::First => bytes.iter().position(|&b| b == b'='),
        KeyEnd::Last => bytes.iter().rposition(|&b| b == b'='),
    }?;
    let key = String::from_utf8_lossy(&bytes[..at]).into_owned();
    Some((key, PathBuf::from(OsStr::from_bytes(&bytes[at + 1..]))))
}

/// A file a tool reads or writes, for [`check_outputs`].
#[derive(Clone, Copy)]
pub enum File<'a> {
    /// A `.npy` field: the file and its sidecar `NAME.json` (whether or not that exists).
    Field(&'a Path),
    /// Any other file: a table, a figure.
    Plain(&'a Path),
    /// A file named by an option (`--history`, `--summary`), which messages name with it.
    Flag(&'a str, &'a Path),
}

/// Refuse, before anything is computed or written, a run whose outputs would land on each
/// other or on an input: two outputs that are one file, an output that is another output's
/// sidecar (`-o a.json` for a field, whose sidecar is `a.json` itself), or an output that is an
/// input or an input's sidecar. Paths are compared as the files they name (symlinks and `..`
/// resolved, folders that do not exist yet as written); standard output (`-`) and outputs that
/// are devices or FIFOs (`/dev/null` twice) are not compared.
pub fn check_outputs(inputs: &[File], outputs: &[File]) -> gfmd::Result<()> {
    let mut seen: Vec<(PathBuf, String)> = Vec::new();
    for (role, files) in [(Role::Input, inputs), (Role::Output, outputs)] {
        for file in files {
            for (path, what) in files_of(file, role) {
                if matches!(role, Role::Output) && !regular_or_absent(&path) {
                    continue;
                }
                let Some(id) = identity(&path) else { continue };
                if let (Role::Output, Some((_, other))) = (role, seen.iter().find(|s| s.0 == id)) {
                    return Err(gfmd::Error::input(format!(
                        "{what} is also {other}: refusing to write one over the other"
                    )));
                }
                seen.push((id, what));
            }
        }
    }
    Ok(())
}

/// What a file is to the run, for the messages of [`check_outputs`].
#[derive(Clone, Copy)]
enum Role {
    Input,
    Output,
}

/// The files `file` stands for (a field and its sidecar), each with how a message names it.
fn files_of(file: &File, role: Role) -> Vec<(PathBuf, String)> {
    let role = match role {
        Role::Input => "input",
        Role::Output => "output",
    };
    match *file {
        // A field on standard input or output has no sidecar.
        File::Field(p) | File::Plain(p) | File::Flag(_, p) if p.as_os_str() == "-" => Vec::new(),
        File::Field(p) => vec![
            (p.to_path_buf(), format!("the {role} {}", p.display())),
            (gfmd::field::sidecar_path(p), format!("the sidecar of the {role} {}", p.display())),
        ],
        File::Plain(p) => vec![(p.to_path_buf(), format!("the {role} {}", p.display()))],
        File::Flag(flag, p) => {
            vec![(p.to_path_buf(), format!("the {role} of {flag} {}", p.display()))]
        }
    }
}

/// Whether `path` is a regular file (through symlinks) or nothing yet: the outputs that are
/// replaced, as opposed to devices and FIFOs, which are written through.
fn regular_or_absent(path: &Path) -> bool {
    std::fs::metadata(path).map_or(true, |m| m.is_file())
}

/// The file `path` names: its longest existing ancestor resolved (symlinks followed), the rest
/// of the path appended as written (`.` dropped, `..` going up).
fn identity(path: &Path) -> Option<PathBuf> {
    let abs = if path.is_absolute() {
        path.to_path_buf()
    } else {
        std::env::current_dir().ok()?.join(path)
    };
    let parts: Vec<Component> = abs.components().collect();
    for k in (1..=parts.len()).rev() {
        let Ok(mut id) = std::fs::canonicalize(parts[..k].iter().collect::<PathBuf>()) else {
            continue;
        };
        for c in &parts[k..] {
            match c {
                Component::ParentDir => {
                    id.pop();
                }
                Component::Normal(n) => id.push(n),
                _ => {}
            }
        }
        return Some(id);
    }
    None
}

/// Refuse an input given twice (the same file under two names, or the same name twice), which
/// an ensemble would count as two seeds: `what` names the inputs in the message ("table").
pub fn refuse_repeated_inputs<'a>(
    what: &str,
    paths: impl IntoIterator<Item = &'a Path>,
) -> gfmd::Result<()> {
    let mut seen: Vec<(PathBuf, &Path)> = Vec::new();
    for p in paths {
        if p.as_os_str() == "-" {
            continue;
        }
        let Some(id) = identity(p) else { continue };
        if let Some((_, first)) = seen.iter().find(|(s, _)| *s == id) {
            return Err(gfmd::Error::input(format!(
                "the {what} {} is given twice (also as {}): each counts once",
                p.display(),
                first.display()
            )));
        }
        seen.push((id, p));
    }
    Ok(())
}

/// Parse the command line. Usage errors are printed as `TOOL: error: …` with the usage and exit
/// 2; `--help` and `--version` print to standard output and exit 0 (1 where standard output
/// cannot be written). Negative numbers are taken
/// as values in every form `f64` parses (`--pressure -0.002`, `--threshold -.5`, `--tol -inf`
/// reach the tool, which says why it refuses them), so clap's hint to write `-- -0.002`, which
/// these tools do not accept, never appears.
pub fn parse<T: clap::Parser>() -> T {
    parse_with::<T>(|c| c)
}

/// [`parse`], with the command changed first (e.g. a help text made at run time).
pub fn parse_with<T: clap::Parser>(edit: impl FnOnce(clap::Command) -> clap::Command) -> T {
    fn negatives(cmd: clap::Command) -> clap::Command {
        cmd.mut_args(
            |a| if a.get_action().takes_values() { a.allow_negative_numbers(true) } else { a },
        )
        .mut_subcommands(negatives)
    }
    let cmd = negatives(edit(T::command()));
    if let Some(dir) = std::env::var_os("GFMD_MAN_DIR") {
        write_man_pages(cmd, std::path::Path::new(&dir));
    }
    let name = cmd.get_name().to_string();
    let mut built = cmd.clone();
    built.build();
    let argv = values_attached(&built, std::env::args_os().collect());
    let parsed = cmd.try_get_matches_from(argv).and_then(|m| T::from_arg_matches(&m));
    match parsed {
        Ok(args) => args,
        Err(e) => {
            use clap::error::ErrorKind;
            if matches!(e.kind(), ErrorKind::DisplayHelp | ErrorKind::DisplayVersion) {
                // Help that cannot be written (a full disk, a closed descriptor) is a failed run.
                use std::io::Write;
                if let Err(err) = e.print().and_then(|()| std::io::stdout().flush()) {
                    eprintln!("{name}: error: cannot write to standard output: {err}");
                    std::process::exit(1);
                }
                std::process::exit(0);
            }
            let text = e.render().to_string();
            if e.kind() == ErrorKind::DisplayHelpOnMissingArgumentOrSubcommand {
                eprint!("{text}");
                std::process::exit(2);
            }
            let mut out = String::new();
            for line in text.lines().filter(|l| !l.contains("use '-- ")) {
                if !(line.trim().is_empty() && out.ends_with("\n\n")) {
                    out.push_str(line);
                    out.push('\n');
                }
            }
            eprintln!("{name}: {}", out.trim_end());
            std::process::exit(2);
        }
    }
}

/// Whether a word after a flag that takes a value is a negative number (or a list of numbers,
/// `-0.002,0.004`) in any form `f64` parses: `-1e-3`, `-.5`, `-inf`, `-nan`.
fn negative_number(word: &str) -> bool {
    word.starts_with('-') && word.split(',').all(|v| v.trim().parse::<f64>().is_ok())
}

/// The command line with every negative number that follows a flag taking a value attached to
/// it (`--threshold -.5` becomes `--threshold=-.5`), so that clap takes it as the value rather
/// than as a flag; everything else, `--` and what follows it included, is left as it is.
fn values_attached(cmd: &clap::Command, argv: Vec<std::ffi::OsString>) -> Vec<std::ffi::OsString> {
    let takes_value = |cmd: &clap::Command, word: &str| {
        cmd.get_arguments().any(|a| {
            let named = match word.strip_prefix("--") {
                Some(long) => {
                    a.get_long() == Some(long)
                        || a.get_all_aliases().is_some_and(|v| v.contains(&long))
                }
                None => {
                    let mut c = word.chars().skip(1);
                    match (c.next(), c.next()) {
                        (Some(short), None) => {
                            a.get_short() == Some(short)
                                || a.get_all_short_aliases().is_some_and(|v| v.contains(&short))
                        }
                        _ => false,
                    }
                }
            };
            named && a.get_action().takes_values()
        })
    };
    let mut out: Vec<std::ffi::OsString> = Vec::with_capacity(argv.len());
    let mut current = cmd;
    let mut flag: Option<String> = None;
    let mut rest = false;
    for (i, word) in argv.into_iter().enumerate() {
        let text = word.to_str().map(str::to_string);
        if i == 0 || rest {
            out.push(word);
            continue;
        }
        if let Some(f) = flag.take() {
            // The word after a flag that takes a value is that value.
            match text {
                Some(v) if negative_number(&v) => {
                    out.pop();
                    out.push(format!("{f}={v}").into());
                }
                _ => out.push(word),
            }
            continue;
        }
        match text.as_deref() {
            Some("--") => rest = true,
            Some(w) if w.starts_with('-') && !w.contains('=') && takes_value(current, w) => {
                flag = Some(w.to_string())
            }
            Some(w) if !w.starts_with('-') => {
                if let Some(sub) = current.find_subcommand(w) {
                    current = sub;
                }
            }
            _ => {}
        }
        out.push(word);
    }
    out
}

/// `make man` runs each tool with `GFMD_MAN_DIR=DIR`: the tool writes `DIR/TOOL.1` (and
/// `DIR/TOOL-SUBCOMMAND.1` for each subcommand) from the same definition `--help` prints, and
/// exits 0 without running.
fn write_man_pages(cmd: clap::Command, dir: &std::path::Path) -> ! {
    let name = cmd.get_name().to_string();
    match clap_mangen::generate_to(cmd, dir) {
        Ok(()) => std::process::exit(0),
        Err(e) => {
            eprintln!("{name}: error: cannot write the man pages ({}: {e})", dir.display());
            std::process::exit(1)
        }
    }
}

/// Write to standard output; a failure (a full disk, a closed descriptor) is a failed run,
/// exit 1, in every tool. (A closed pipe ends the tool earlier, through SIGPIPE.)
pub fn print_bytes(bytes: &[u8]) -> gfmd::Result<()> {
    use std::io::Write;
    let mut out = std::io::stdout().lock();
    out.write_all(bytes)
        .and_then(|_| out.flush())
        .map_err(|e| gfmd::Error::Failed(format!("cannot write to standard output: {e}")))
}

/// `println!` that reports a failed write as an error of the tool instead of panicking.
#[macro_export]
macro_rules! outln {
    ($($arg:tt)*) => {
        $crate::print_bytes(format!("{}\n", format_args!($($arg)*)).as_bytes())?
    };
}

/// The ranks of this job when it was started by an MPI launcher (`mpirun -np R`, `srun`) with
/// more than one rank and the tool was built with `--features mpi` (`make mpi`); `None`
/// otherwise, and the tool runs in this one process. The launcher is recognised by the
/// variables it sets, so a plain start never initialises MPI.
pub fn ranks() -> gfmd::Result<Option<std::sync::Arc<dyn gfmd::slab::Comm>>> {
    let launched =
        ["OMPI_COMM_WORLD_SIZE", "PMI_SIZE", "PMIX_SIZE", "SLURM_NTASKS"].iter().any(|v| {
            std::env::var(v).ok().and_then(|n| n.parse::<usize>().ok()).is_some_and(|n| n > 1)
        });
    if !launched {
        return Ok(None);
    }
    ranks_of_launcher()
}

#[cfg(feature = "mpi")]
fn ranks_of_launcher() -> gfmd::Result<Option<std::sync::Arc<dyn gfmd::slab::Comm>>> {
    use gfmd::slab::Comm;
    let world = gfmd::slab::mpi::MpiWorld::init()?;
    // One rank: the world is dropped (MPI finalised) and the tool runs as in one process.
    Ok((world.size() > 1).then(|| std::sync::Arc::new(world) as std::sync::Arc<dyn Comm>))
}

#[cfg(not(feature = "mpi"))]
fn ranks_of_launcher() -> gfmd::Result<Option<std::sync::Arc<dyn gfmd::slab::Comm>>> {
    Err(gfmd::Error::input(
        "started by an MPI launcher with several ranks, but this build has no MPI: build it with `make mpi` \
         and run the binaries it names, or run one process",
    ))
}

/// On the ranks of an MPI job: an error of any rank is printed with its rank, the rank removes
/// the temporaries and the empty folders it made, and the job ends on every rank with the
/// tool's exit code (no rank is left waiting for it). The steps all ranks take together agree
/// on that code first (`Slab::agree`), so every rank ends with the same one.
pub fn on_ranks(
    tool: &str,
    comm: &dyn gfmd::slab::Comm,
    body: impl FnOnce() -> gfmd::Result<()>,
) -> gfmd::Result<()> {
    if let Err(e) = body() {
        eprintln!("{tool}: error (rank {} of {}): {e}", comm.rank(), comm.size());
        gfmd::output::remove_temporaries();
        comm.abort(e.exit_code());
    }
    Ok(())
}
