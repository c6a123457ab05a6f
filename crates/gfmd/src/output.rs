//! Writing outputs so that no half-written file is ever left behind.
//!
//! Every file is written to a temporary in its destination's folder and renamed onto its name
//! only when complete; the files of one result (a field and its sidecar, a run's folder) are
//! staged together and renamed together once all of them are written ([`Commit`]). Temporaries
//! are registered while they exist, so that a tool interrupted by a signal can remove them
//! ([`remove_temporaries`]). Destinations that are not regular files are respected: a symlink
//! is resolved and its target replaced (the link stays), a FIFO or a device is written through
//! (it cannot be renamed over), a directory is refused.

use crate::error::{Error, Result};
use std::fs::{File, OpenOptions};
use std::io::{BufWriter, Write};
use std::path::{Path, PathBuf};
use std::sync::Mutex;

/// The files this process has read, and the sidecars of its `.npy` inputs (whether or not they
/// exist), so that no output is written over one of them.
static INPUTS: Mutex<Vec<PathBuf>> = Mutex::new(Vec::new());

/// What a path names, for comparing an output with the inputs: the canonical path of a file
/// that exists, else its folder's canonical path and its name.
fn identity(path: &Path) -> Option<PathBuf> {
    if let Ok(p) = std::fs::canonicalize(path) {
        return Some(p);
    }
    let name = path.file_name()?;
    let parent = match path.parent() {
        Some(p) if !p.as_os_str().is_empty() => p,
        _ => Path::new("."),
    };
    std::fs::canonicalize(parent).ok().map(|p| p.join(name))
}

/// Record that `path` is an input of this run (readers call this; the field readers also for
/// the sidecar they look for).
pub fn note_input(path: &Path) {
    if let Some(p) = identity(path) {
        INPUTS.lock().unwrap_or_else(|e| e.into_inner()).push(p);
    }
}

fn refuse_input(dest: &Path, shown: &Path) -> Result<()> {
    let Some(id) = identity(dest) else { return Ok(()) };
    if INPUTS.lock().unwrap_or_else(|e| e.into_inner()).contains(&id) {
        return Err(Error::input_at(
            "the output is one of this run's inputs or an input's sidecar: refusing to write over it",
            shown,
        ));
    }
    Ok(())
}

/// Temporaries that exist right now, for removal on a signal.
static TEMPORARIES: Mutex<Vec<PathBuf>> = Mutex::new(Vec::new());

fn registry() -> std::sync::MutexGuard<'static, Vec<PathBuf>> {
    TEMPORARIES.lock().unwrap_or_else(|poisoned| poisoned.into_inner())
}

/// Folders a run has made for its outputs and not yet kept, for removal on a signal.
static FOLDERS: Mutex<Vec<PathBuf>> = Mutex::new(Vec::new());

/// Record that this run made the folder `dir` for its outputs: an interrupt removes it again
/// (if empty) until [`keep_folders`] says the run's outputs are in place.
pub fn note_folder(dir: &Path) {
    FOLDERS.lock().unwrap_or_else(|e| e.into_inner()).push(dir.to_path_buf());
}

/// The run's outputs are in place: its folders stay.
pub fn keep_folders() {
    FOLDERS.lock().unwrap_or_else(|e| e.into_inner()).clear();
}

/// Remove every temporary this process has not yet renamed into place, and the empty folders
/// it made for outputs not yet in place (the last made first). For signal handlers; it keeps
/// the registry locked, so no new temporary can be created afterwards.
pub fn remove_temporaries() {
    let mut temps = registry();
    for t in temps.drain(..) {
        let _ = std::fs::remove_file(t);
    }
    let folders = FOLDERS.lock().unwrap_or_else(|e| e.into_inner());
    for d in folders.iter().rev() {
        let _ = std::fs::remove_dir(d);
    }
    std::mem::forget(folders);
    // The guard is leaked on purpose: the process is about to exit, and a writer thread must not
    // create a temporary after the clean-up.
    std::mem::forget(temps);
}

fn unregister(tmp: &Path) {
    registry().retain(|t| t != tmp);
}

pub(crate) fn is_stdio(path: &Path) -> bool {
    path.as_os_str() == "-"
}

/// Where a write to `path` lands.
enum Destination {
    /// A regular file (or none yet): temporary, then rename onto this path.
    Replace(PathBuf),
    /// A FIFO, a device, a socket: written through.
    Through,
}

/// Symlinks followed before an output is refused as a loop (the kernel's own limit).
const MAX_LINKS: usize = 40;

fn destination(path: &Path) -> Result<Destination> {
    destination_within(path, path, MAX_LINKS)
}

fn destination_within(path: &Path, shown: &Path, links: usize) -> Result<Destination> {
    let meta = match std::fs::symlink_metadata(path) {
        Ok(m) => m,
        Err(_) => return Ok(Destination::Replace(path.to_path_buf())),
    };
    if meta.file_type().is_symlink() {
        // Replace the link's target, not the link: resolve it (a dangling link names the file
        // to create, relative to the link's folder).
        let target = match std::fs::canonicalize(path) {
            Ok(t) => t,
            Err(_) => {
                let link = std::fs::read_link(path)
                    .map_err(|e| Error::io("cannot read symlink", path, e))?;
                path.parent().unwrap_or(Path::new(".")).join(link)
            }
        };
        if links == 0 {
            return Err(Error::input_at(
                format!("the output is a symlink loop (or a chain of more than {MAX_LINKS} links)"),
                shown,
            ));
        }
        return destination_within(&target, shown, links - 1);
    }
    if meta.is_dir() {
        return Err(Error::input_at("the output is a directory", path));
    }
    if meta.is_file() {
        Ok(Destination::Replace(path.to_path_buf()))
    } else {
        Ok(Destination::Through)
    }
}

fn is_input_stream(path: &Path) -> bool {
    std::fs::canonicalize(path)
        .is_ok_and(|c| INPUTS.lock().unwrap_or_else(|e| e.into_inner()).contains(&c))
}

/// The name of the temporary that the process `id` writes `dest` to before moving it into
/// place: beside `dest`, hidden, ending in `dest`'s extension (plot backends pick their format
/// from it). The ranks of an MPI job write into rank 0's.
pub fn temporary_name(dest: &Path, id: u32) -> PathBuf {
    let name = dest.file_name().map(|n| n.to_string_lossy().into_owned()).unwrap_or_default();
    let mut tmp = dest.with_file_name(format!(".{name}.tmp{id}")).into_os_string();
    if let Some(ext) = dest.extension() {
        tmp.push(".");
        tmp.push(ext);
    }
    PathBuf::from(tmp)
}

/// A temporary ([`temporary_name`]) for `dest`, created and registered under the registry's
/// lock so that a signal handler either sees it or runs before it exists.
pub fn create_temporary(dest: &Path) -> Result<(PathBuf, File)> {
    let tmp = temporary_name(dest, std::process::id());
    let mut temps = registry();
    let file = File::create(&tmp).map_err(|e| Error::io("cannot create output", dest, e))?;
    temps.push(tmp.clone());
    Ok((tmp, file))
}

/// Files staged to be moved into place together. What goes to standard output, a FIFO or a
/// device cannot be renamed: it is kept in memory and written first by [`Commit::finish`], so
/// that a device that refuses it (a full disk, `/dev/full`) leaves no file of the result in place.
#[derive(Default)]
pub struct Commit {
    staged: Vec<(PathBuf, PathBuf)>,
    /// Outputs written straight through at `finish`: standard output (no file), or a FIFO or
    /// device held open from `stage` on, so that it is opened once (a FIFO opened twice gives
    /// its reader an end of file between the two, and the second open then waits forever).
    through: Vec<(PathBuf, Option<File>, Vec<u8>)>,
}

impl Commit {
    /// Nothing staged yet; files are added with `stage` and moved into place by `finish`.
    pub fn new() -> Self {
        Commit::default()
    }

    /// Write one file of the result (to its temporary; `-` goes straight to standard output,
    /// a FIFO or device straight through).
    pub fn stage(
        &mut self,
        path: &Path,
        fill: impl FnOnce(&mut dyn Write) -> Result<()>,
    ) -> Result<()> {
        if is_stdio(path) {
            let mut bytes = Vec::new();
            fill(&mut bytes)?;
            self.through.push((path.to_path_buf(), None, bytes));
            return Ok(());
        }
        let dest = match destination(path)? {
            Destination::Through if is_input_stream(path) => {
                return Err(Error::input_at(
                    "the output is one of this run's inputs: refusing to write over it",
                    path,
                ))
            }
            Destination::Through => {
                // Opened now, so that a device that cannot be opened is found before the work.
                let file = OpenOptions::new()
                    .write(true)
                    .open(path)
                    .map_err(|e| Error::io("cannot open output", path, e))?;
                let mut bytes = Vec::new();
                fill(&mut bytes)?;
                self.through.push((path.to_path_buf(), Some(file), bytes));
                return Ok(());
            }
            Destination::Replace(dest) => dest,
        };
        refuse_input(&dest, path)?;
        let (tmp, file) = create_temporary(&dest)?;
        // Staged before it is filled, so that a failure below removes it (Drop).
        self.staged.push((tmp, dest));
        let mut w = BufWriter::new(file);
        fill(&mut w)?;
        let file =
            w.into_inner().map_err(|e| Error::io("cannot write output", path, e.into_error()))?;
        file.sync_all().ok();
        Ok(())
    }

    /// A file that another writer (a plot backend) fills by path: returns the temporary's path to
    /// hand it. Destinations that are not regular files are refused here.
    pub fn stage_path(&mut self, path: &Path) -> Result<PathBuf> {
        match destination(path)? {
            Destination::Through => Err(Error::input_at(
                "this output must be a regular file (it is written by name)",
                path,
            )),
            Destination::Replace(dest) => {
                refuse_input(&dest, path)?;
                let (tmp, _file) = create_temporary(&dest)?;
                self.staged.push((tmp.clone(), dest));
                Ok(tmp)
            }
        }
    }

    /// Move every staged file into place. The registry stays locked meanwhile, so an interrupt
    /// waits for the renames to end: a result is in place whole or not at all.
    pub fn finish(mut self) -> Result<()> {
        for (path, file, bytes) in std::mem::take(&mut self.through) {
            write_through(&path, file, &bytes)?;
        }
        let staged = std::mem::take(&mut self.staged);
        let mut temps = registry();
        let mut result = Ok(());
        for (tmp, dest) in &staged {
            if result.is_ok() {
                if let Err(e) = std::fs::rename(tmp, dest) {
                    result = Err(Error::io("cannot move output into place", dest, e));
                }
            }
            if result.is_err() {
                let _ = std::fs::remove_file(tmp);
            }
            temps.retain(|t| t != tmp);
        }
        result
    }
}

/// Write `bytes` to standard output (no file) or to the FIFO or device `file` opened at `path`.
fn write_through(path: &Path, file: Option<File>, bytes: &[u8]) -> Result<()> {
    let Some(mut file) = file else {
        let mut out = std::io::stdout().lock();
        return out
            .write_all(bytes)
            .and_then(|()| out.flush())
            .map_err(|e| Error::Failed(format!("cannot write to standard output: {e}")));
    };
    file.write_all(bytes)
        .and_then(|()| file.flush())
        .map_err(|e| Error::io("cannot write output", path, e))
}

impl Drop for Commit {
    /// Not finished (an error, a panic): nothing staged reaches its name.
    fn drop(&mut self) {
        for (tmp, _) in self.staged.drain(..) {
            let _ = std::fs::remove_file(&tmp);
            unregister(&tmp);
        }
    }
}

/// Write one file atomically.
pub fn atomic_write(path: &Path, fill: impl FnOnce(&mut dyn Write) -> Result<()>) -> Result<()> {
    let mut commit = Commit::new();
    commit.stage(path, fill)?;
    commit.finish()
}

/// Check before a long computation that `path` can be written, so that the work is not lost
/// at the end. Leaves nothing behind: the probe file is removed at once.
pub fn check_writable(path: &Path) -> Result<()> {
    if is_stdio(path) {
        return Ok(());
    }
    match destination(path)? {
        Destination::Through => Ok(()),
        Destination::Replace(dest) => {
            refuse_input(&dest, path)?;
            let (tmp, _file) = create_temporary(&dest).map_err(|e| match e {
                Error::Io { source, .. } => Error::io("cannot write output", path, source),
                other => other,
            })?;
            let _ = std::fs::remove_file(&tmp);
            unregister(&tmp);
            Ok(())
        }
    }
}
