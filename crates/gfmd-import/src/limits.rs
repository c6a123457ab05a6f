//! Bounds on what a reader allocates, shared by the readers of containers and compressed
//! members: what a declared grid needs is checked against the memory this process can still
//! have before anything is inflated or converted, and a decoder yields at most the bytes its
//! declared grid needs.

use gfmd::error::{Error, Result};
use gfmd::memory::human;
use std::io::Read;

/// Bytes of address space this process maps now (VmSize of /proc/self/status), where known.
fn mapped_bytes() -> Option<f64> {
    let text = std::fs::read_to_string("/proc/self/status").ok()?;
    let line = text.lines().find(|l| l.starts_with("VmSize:"))?;
    let kb: f64 = line.split_whitespace().nth(1)?.parse().ok()?;
    Some(kb * 1024.0)
}

/// Bytes this process can still allocate: the memory available now, and no more than the
/// address-space limit (`ulimit -v`) leaves beside what is mapped already.
pub(crate) fn room() -> Option<f64> {
    let available = gfmd::memory::available_bytes();
    let left = gfmd::memory::address_space_limit()
        .map(|limit| (limit - mapped_bytes().unwrap_or(0.0)).max(0.0));
    match (available, left) {
        (Some(a), Some(l)) => Some(a.min(l)),
        (a, l) => a.or(l),
    }
}

/// Refuse `what` where it needs more than `bytes` of memory than [`room`] gives.
pub(crate) fn require(bytes: f64, what: &str) -> Result<()> {
    match room() {
        Some(free) if bytes > free => Err(Error::input(format!(
            "{what} would need about {} of memory; this process can have {}",
            human(bytes),
            human(free)
        ))),
        _ => Ok(()),
    }
}

/// Bytes a reader keeps for an nx×ny grid at `per_point` bytes a point (the raw points it
/// inflates and the float64 heights it makes of them).
pub(crate) fn grid_bytes(nx: usize, ny: usize, per_point: usize) -> f64 {
    nx as f64 * ny as f64 * per_point as f64
}

/// At most `most` bytes from `reader` (a decoder), refused where it yields more: a compressed
/// member may inflate far beyond what its grid (or its kind) needs. The buffer grows with what arrives (a
/// claim reserves nothing) and never beyond `most` + 1 bytes.
pub(crate) fn read_at_most(reader: impl Read, most: u64, what: &str) -> Result<Vec<u8>> {
    let mut out: Vec<u8> = Vec::new();
    let mut limited = reader.take(most.saturating_add(1));
    let mut chunk = [0u8; 1 << 16];
    loop {
        let n = match limited.read(&mut chunk) {
            Ok(0) => break,
            Ok(n) => n,
            Err(e) if e.kind() == std::io::ErrorKind::Interrupted => continue,
            Err(e) => return Err(Error::input(format!("{what}: {e}"))),
        };
        if out.len() + n > out.capacity() {
            let cap = (out.capacity() * 2).max(1 << 16) as u64;
            let want = cap.min(most.saturating_add(1)) as usize - out.len();
            out.try_reserve_exact(want.max(n)).map_err(|_| {
                Error::input(format!("{what}: {} more bytes cannot be allocated", want.max(n)))
            })?;
        }
        out.extend_from_slice(&chunk[..n]);
    }
    if out.len() as u64 > most {
        return Err(Error::input(format!(
            "{what} inflates beyond the {most} bytes it may hold: corrupt file"
        )));
    }
    Ok(out)
}
