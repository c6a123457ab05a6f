//! How much memory a computation will need, checked before it allocates: a size from a header
//! or an argument that the machine cannot hold is refused with the amount, instead of aborting
//! on a failed allocation.

use crate::error::{Error, Result};

/// One line of /proc/meminfo (`MemTotal`, `MemAvailable`) in bytes.
fn meminfo(key: &str) -> Option<f64> {
    let text = std::fs::read_to_string("/proc/meminfo").ok()?;
    let line = text.lines().find(|l| l.split(':').next() == Some(key))?;
    let kb: f64 = line.split_whitespace().nth(1)?.parse().ok()?;
    Some(kb * 1024.0)
}

/// Physical memory of this machine in bytes (Linux: MemTotal of /proc/meminfo).
pub fn machine_bytes() -> Option<f64> {
    meminfo("MemTotal")
}

/// Memory a computation can have now, in bytes: MemAvailable of /proc/meminfo where the kernel
/// gives it (what can be allocated without swapping), else the machine's total.
pub fn available_bytes() -> Option<f64> {
    meminfo("MemAvailable").or_else(machine_bytes)
}

/// The process's address-space limit in bytes (RLIMIT_AS, `ulimit -v`), where one is set.
pub fn address_space_limit() -> Option<f64> {
    let text = std::fs::read_to_string("/proc/self/limits").ok()?;
    let line = text.lines().find(|l| l.starts_with("Max address space"))?;
    line["Max address space".len()..].split_whitespace().next()?.parse().ok()
}

/// A byte count for messages: "1.5 GB", "820 MB".
pub fn human(bytes: f64) -> String {
    if bytes >= 1e12 {
        format!("{:.1} TB", bytes / 1e12)
    } else if bytes >= 1e9 {
        format!("{:.1} GB", bytes / 1e9)
    } else {
        format!("{:.0} MB", bytes / 1e6)
    }
}

/// Refuse `what` if it needs more than the machine's memory (bytes as f64: no overflow).
pub fn require(bytes: f64, what: &str) -> Result<()> {
    match machine_bytes() {
        Some(total) if bytes > total => Err(Error::input(format!(
            "{what} would need about {} of memory; this machine has {}",
            human(bytes),
            human(total)
        ))),
        _ => Ok(()),
    }
}

/// Refuse `what` if it needs more memory than is available now ([`available_bytes`]).
pub fn require_available(bytes: f64, what: &str) -> Result<()> {
    match available_bytes() {
        Some(free) if bytes > free => Err(Error::input(format!(
            "{what} would need about {} of memory; {} is available",
            human(bytes),
            human(free)
        ))),
        _ => Ok(()),
    }
}

/// nx·ny as a node count, refusing an overflow.
pub fn nodes(nx: usize, ny: usize) -> Result<usize> {
    nx.checked_mul(ny).ok_or_else(|| {
        Error::input(format!("a {nx}x{ny} grid has more nodes than this machine can count"))
    })
}

/// n zeros, written rather than only allocated, for a vector that is read before it is first
/// written. A zeroed allocation leaves its pages unmapped; a read maps the shared zero page,
/// and the first write must then replace it: a second fault, and a TLB flush on every core the
/// process runs on. Writing first maps each page once (in parallel, as the solvers' passes do).
pub fn written_zeros(n: usize) -> Vec<f64> {
    use rayon::prelude::*;
    let mut v = Vec::with_capacity(n);
    v.par_extend(rayon::iter::repeat_n(0.0, n));
    v
}
