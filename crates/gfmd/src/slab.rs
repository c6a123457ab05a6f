//! One field over several processes: each rank holds a contiguous band of rows (a slab).
//!
//! A [`Slab`] says which rows and which spectrum columns every rank holds and carries the
//! collective operations the slab-decomposed solve needs from a message-passing library
//! ([`Comm`]): the all-to-all that turns row bands into column bands of the half spectrum and
//! back, and all-reductions. Sums are gathered from every rank and added in rank order, so that
//! every rank holds the same number, whatever the library's own reduction order. Without the
//! `mpi` feature nothing here talks to another process; [`Slab::single`] is the one-rank case
//! that the tests of the bookkeeping use.

use crate::error::{Error, Result};
use crate::fft::COLUMN_BLOCK;
use std::ops::Range;
use std::sync::Arc;

/// The collective operations of a group of ranks.
pub trait Comm: Send + Sync {
    /// This process's rank, 0 … size − 1.
    fn rank(&self) -> usize;
    /// Number of ranks.
    fn size(&self) -> usize;
    /// Every rank sends `send[Σ send_counts[..d] ..][..send_counts[d]]` to rank d and receives
    /// from rank s into `recv` at the same kind of offsets, `recv_counts[s]` values.
    fn all_to_all(
        &self,
        send: &[f64],
        send_counts: &[usize],
        recv: &mut [f64],
        recv_counts: &[usize],
    );
    /// The `local` values of every rank (the same length on all), in rank order.
    fn all_gather(&self, local: &[f64]) -> Vec<f64>;
    /// Waits until every rank has reached it.
    fn barrier(&self);
    /// Ends every rank of the job with `code` (a rank that fails must not leave the others
    /// waiting in a collective operation).
    fn abort(&self, code: i32) -> !;
}

/// A group of one: every collective operation is the identity.
struct Alone;

impl Comm for Alone {
    fn rank(&self) -> usize {
        0
    }
    fn size(&self) -> usize {
        1
    }
    fn all_to_all(&self, send: &[f64], _: &[usize], recv: &mut [f64], _: &[usize]) {
        recv.copy_from_slice(send);
    }
    fn all_gather(&self, local: &[f64]) -> Vec<f64> {
        local.to_vec()
    }
    fn barrier(&self) {}
    fn abort(&self, code: i32) -> ! {
        std::process::exit(code)
    }
}

/// Which rows of the field and which columns of its half spectrum each rank holds.
pub struct Slab {
    comm: Arc<dyn Comm>,
    /// Global field rows of every rank, in rank order; together 0..ny.
    pub rows: Vec<Range<usize>>,
    /// Global half-spectrum columns (kx = 0 … nx/2) of every rank; together 0..nx/2+1, in
    /// whole blocks of [`COLUMN_BLOCK`] as one process transforms them (so that the sums over
    /// blocks are the same), none on the ranks beyond the last block.
    pub columns: Vec<Range<usize>>,
    /// Field shape (rows, columns), the whole grid.
    pub ny: usize,
    /// Columns of the field.
    pub nx: usize,
}

/// `n` items in `parts` contiguous bands as even as integers allow (the first n mod parts get
/// one more).
pub fn bands(n: usize, parts: usize) -> Vec<Range<usize>> {
    let (base, extra) = (n / parts, n % parts);
    let mut start = 0;
    (0..parts)
        .map(|r| {
            let len = base + usize::from(r < extra);
            let band = start..start + len;
            start += len;
            band
        })
        .collect()
}

impl Slab {
    /// The bands of a (ny, nx) field over the ranks of `comm`. A grid with fewer rows than ranks
    /// is refused: a rank without rows has nothing to solve.
    pub fn new(comm: Arc<dyn Comm>, ny: usize, nx: usize) -> Result<Slab> {
        Slab::aligned(comm, ny, nx, 1)
    }

    /// `new` with every band a whole number of `align` rows (`align` divides `ny`), as bccg's
    /// two-level correction needs for its blocks of rows. Refused where there are fewer
    /// `align`-row stretches than ranks.
    pub fn aligned(comm: Arc<dyn Comm>, ny: usize, nx: usize, align: usize) -> Result<Slab> {
        let size = comm.size();
        let nkx = nx / 2 + 1;
        assert!(align > 0 && ny % align == 0, "bands of {align} rows must tile {ny} rows");
        if ny < size {
            return Err(Error::input(format!(
                "{ny} rows cannot be shared by {size} ranks: every rank needs at least one; run on at most {ny} ranks"
            )));
        }
        if ny / align < size {
            return Err(Error::input(format!(
                "{ny} rows in bands of {align} (the blocks of bccg's two-level correction) cannot be shared by {size} ranks; \
                 run on at most {} ranks, or with --solver cg",
                ny / align
            )));
        }
        let rows = bands(ny / align, size)
            .into_iter()
            .map(|b| b.start * align..b.end * align)
            .collect::<Vec<_>>();
        let columns = bands(nkx.div_ceil(COLUMN_BLOCK), size)
            .into_iter()
            .map(|b| (b.start * COLUMN_BLOCK).min(nkx)..(b.end * COLUMN_BLOCK).min(nkx))
            .collect::<Vec<_>>();
        // The exchange counts values (re and im) in C ints: a rank's whole band must fit one.
        if rows[0].len() * nkx * 2 > i32::MAX as usize
            || columns[0].len() * ny * 2 > i32::MAX as usize
        {
            return Err(Error::input(format!(
                "a band of {} rows of a {ny}×{nx} grid is more than one exchange of MPI can carry (2^31 values); run on more ranks",
                rows[0].len()
            )));
        }
        Ok(Slab { rows, columns, ny, nx, comm })
    }

    /// A (ny, nx) field over the same ranks (a coarser grid of the same solve), in bands of
    /// `align` rows.
    pub fn coarse(&self, ny: usize, nx: usize, align: usize) -> Result<Slab> {
        Slab::aligned(Arc::clone(&self.comm), ny, nx, align)
    }

    /// The whole field in one process.
    pub fn single(ny: usize, nx: usize) -> Slab {
        let (rows, columns) =
            (std::iter::once(0..ny).collect(), std::iter::once(0..nx / 2 + 1).collect());
        Slab { rows, columns, ny, nx, comm: Arc::new(Alone) }
    }

    /// This process's rank.
    pub fn rank(&self) -> usize {
        self.comm.rank()
    }

    /// Number of ranks.
    pub fn size(&self) -> usize {
        self.comm.size()
    }

    /// The rows this rank holds.
    pub fn my_rows(&self) -> Range<usize> {
        self.rows[self.rank()].clone()
    }

    /// The spectrum columns this rank transforms.
    pub fn my_columns(&self) -> Range<usize> {
        self.columns[self.rank()].clone()
    }

    /// The collective operations.
    pub fn comm(&self) -> &dyn Comm {
        self.comm.as_ref()
    }

    /// Σ over ranks of each of `local`, added in rank order (the same on every rank).
    pub fn sum<const K: usize>(&self, local: [f64; K]) -> [f64; K] {
        self.fold(local, |a, b| a + b)
    }

    /// The largest over ranks of each of `local`.
    pub fn max<const K: usize>(&self, local: [f64; K]) -> [f64; K] {
        self.fold(local, f64::max)
    }

    /// Every rank's per-row values (`local`: one entry per row of this rank), in row order on
    /// every rank, so that a sum over rows adds in the order one process adds it.
    pub fn gather_rows<const K: usize>(&self, local: &[[f64; K]]) -> Vec<[f64; K]> {
        let counts: Vec<usize> = self.rows.iter().map(|r| r.len()).collect();
        self.gather_parts(local, &counts)
    }

    /// The sums over every row of the field of the per-row values `local` (one entry per row
    /// of this rank), added in row order: the same numbers, to the last bit, on every rank and
    /// as one process adds its rows ([`sum_rows`]).
    pub fn sum_rows<const K: usize>(&self, local: &[[f64; K]]) -> [f64; K] {
        add_in_order(&self.gather_rows(local))
    }

    /// Every rank's per-block values of the column pass (one per [`COLUMN_BLOCK`] of its
    /// columns), in block order.
    pub fn gather_column_blocks(&self, local: &[f64]) -> Vec<f64> {
        let counts: Vec<usize> =
            self.columns.iter().map(|c| c.len().div_ceil(COLUMN_BLOCK)).collect();
        let parts: Vec<[f64; 1]> = local.iter().map(|v| [*v]).collect();
        self.gather_parts(&parts, &counts).into_iter().map(|[v]| v).collect()
    }

    /// `counts[r]` parts of K values from each rank r, gathered in rank order (padded to the
    /// longest so that one gather of equal lengths carries them).
    fn gather_parts<const K: usize>(&self, local: &[[f64; K]], counts: &[usize]) -> Vec<[f64; K]> {
        assert_eq!(local.len(), counts[self.rank()]);
        if self.size() == 1 {
            return local.to_vec();
        }
        let longest = counts.iter().copied().max().unwrap_or(0);
        let mut mine = vec![0.0; longest * K];
        for (slot, part) in mine.chunks_exact_mut(K).zip(local) {
            slot.copy_from_slice(part);
        }
        let all = self.comm.all_gather(&mine);
        let mut out = Vec::with_capacity(counts.iter().sum());
        for (rank, &n) in all.chunks_exact(longest * K.max(1)).zip(counts) {
            for part in rank.chunks_exact(K).take(n) {
                out.push(part.try_into().unwrap_or([0.0; K]));
            }
        }
        out
    }

    /// Rows of a field whose rows rank r holds in `held[r]` (this rank's are `local`, `width`
    /// values a row), fetched into another layout: rank r gets the global rows `wanted(r)`,
    /// in that order (repeats allowed), one all-to-all. Every rank must call it with the same
    /// `held` and `wanted`.
    pub fn fetch_rows(
        &self,
        held: &[Range<usize>],
        local: &[f64],
        width: usize,
        wanted: impl Fn(usize) -> Vec<usize>,
    ) -> Vec<f64> {
        let (me, size) = (self.rank(), self.size());
        let mine = held[me].clone();
        assert_eq!(local.len(), mine.len() * width);
        let owner = |y: usize| held.iter().position(|r| r.contains(&y));
        let mut send = Vec::new();
        let mut send_counts = vec![0; size];
        for (d, count) in send_counts.iter_mut().enumerate() {
            for y in wanted(d).into_iter().filter(|y| mine.contains(y)) {
                send.extend_from_slice(&local[(y - mine.start) * width..][..width]);
                *count += width;
            }
        }
        let want = wanted(me);
        let mut recv_counts = vec![0; size];
        for &y in &want {
            let r = owner(y).expect("every wanted row is held by a rank");
            recv_counts[r] += width;
        }
        let mut recv = vec![0.0; recv_counts.iter().sum()];
        if size == 1 {
            recv.copy_from_slice(&send);
        } else {
            self.comm.all_to_all(&send, &send_counts, &mut recv, &recv_counts);
        }
        // From each rank the rows came in the order `want` lists them.
        let mut next: Vec<usize> = recv_counts
            .iter()
            .scan(0, |at, c| {
                let start = *at;
                *at += c;
                Some(start)
            })
            .collect();
        let mut out = Vec::with_capacity(want.len() * width);
        for &y in &want {
            let r = owner(y).expect("every wanted row is held by a rank");
            out.extend_from_slice(&recv[next[r]..][..width]);
            next[r] += width;
        }
        out
    }

    /// Every rank's `local` values (`counts[r]` from rank r), in rank order on every rank.
    pub fn gather_values(&self, local: &[f64], counts: &[usize]) -> Vec<f64> {
        let parts: Vec<[f64; 1]> = local.iter().map(|v| [*v]).collect();
        self.gather_parts(&parts, counts).into_iter().map(|[v]| v).collect()
    }

    fn fold<const K: usize>(&self, local: [f64; K], op: impl Fn(f64, f64) -> f64) -> [f64; K] {
        if self.size() == 1 {
            return local;
        }
        let all = self.comm.all_gather(&local);
        let mut out = [0.0; K];
        for (k, o) in out.iter_mut().enumerate() {
            *o = all.iter().skip(k).step_by(K).copied().reduce(&op).unwrap_or(local[k]);
        }
        out
    }

    /// `outcome` on every rank if all succeeded; otherwise this rank's own error, or `other`
    /// where it succeeded and another rank did not, each with the largest exit code of the
    /// ranks' errors, so that every rank of the job exits with one code. Every rank must call it.
    pub fn agree<T>(&self, outcome: Result<T>, other: &str) -> Result<T> {
        let own = outcome.as_ref().err().map_or(0, Error::exit_code);
        let code = self.max([f64::from(own)])[0] as i32;
        let with_code = |what: String| match code {
            1 => Error::Failed(what),
            _ => Error::input(what),
        };
        match outcome {
            Ok(_) if code > 0 => Err(with_code(other.into())),
            Err(e) if e.exit_code() != code => Err(with_code(e.to_string())),
            o => o,
        }
    }

    /// Whether any rank says yes.
    pub fn any(&self, local: bool) -> bool {
        self.max([f64::from(u8::from(local))])[0] > 0.0
    }
}

pub mod files;
#[cfg(feature = "mpi")]
pub mod mpi;
#[cfg(test)]
pub(crate) mod threads;

/// The per-row values `rows` (one entry per row this process holds, in row order) summed over
/// every row of the field in row order: on a slab (as the solvers hold it) over every rank's
/// rows ([`Slab::sum_rows`]), else over `rows` alone. Sums over rows go through here so that one process and any number
/// of ranks add the same numbers in the same order.
pub fn sum_rows<const K: usize>(slab: Option<&Arc<Slab>>, rows: &[[f64; K]]) -> [f64; K] {
    match slab {
        Some(s) => s.sum_rows(rows),
        None => add_in_order(rows),
    }
}

/// Σ of each of the K columns of `rows`, added from the first row to the last.
fn add_in_order<const K: usize>(rows: &[[f64; K]]) -> [f64; K] {
    rows.iter().fold([0.0; K], |mut total, row| {
        for (t, v) in total.iter_mut().zip(row) {
            *t += v;
        }
        total
    })
}
