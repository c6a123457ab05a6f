//! Ranks as threads of one process: a [`Comm`] for the library's tests of the slab-decomposed
//! solvers, so that they compare R ranks with one process without an MPI launcher.

use super::Comm;
use std::sync::{Arc, Barrier, Mutex};

/// What the threads of one group share: a barrier and one posted buffer (with its counts) per
/// rank.
struct Shared {
    barrier: Barrier,
    posted: Mutex<Vec<(Vec<f64>, Vec<usize>)>>,
}

/// One rank of a group of threads.
pub(crate) struct Thread {
    rank: usize,
    shared: Arc<Shared>,
}

impl Thread {
    /// `ranks` members of one group, to be moved one to each thread.
    pub(crate) fn group(ranks: usize) -> Vec<Thread> {
        let shared = Arc::new(Shared {
            barrier: Barrier::new(ranks),
            posted: Mutex::new(vec![(Vec::new(), Vec::new()); ranks]),
        });
        (0..ranks).map(|rank| Thread { rank, shared: Arc::clone(&shared) }).collect()
    }

    /// Posts this rank's buffer, waits for every rank's, reads with `read` and waits until
    /// every rank has read.
    fn exchange<T>(
        &self,
        send: &[f64],
        counts: &[usize],
        read: impl FnOnce(&[(Vec<f64>, Vec<usize>)]) -> T,
    ) -> T {
        self.shared.posted.lock().expect("a rank thread panicked")[self.rank] =
            (send.to_vec(), counts.to_vec());
        self.shared.barrier.wait();
        let out = read(&self.shared.posted.lock().expect("a rank thread panicked"));
        self.shared.barrier.wait();
        out
    }
}

impl Comm for Thread {
    fn rank(&self) -> usize {
        self.rank
    }
    fn size(&self) -> usize {
        self.shared.posted.lock().expect("a rank thread panicked").len()
    }
    fn all_to_all(
        &self,
        send: &[f64],
        send_counts: &[usize],
        recv: &mut [f64],
        recv_counts: &[usize],
    ) {
        let me = self.rank;
        self.exchange(send, send_counts, |posted| {
            let mut at = 0;
            for ((buf, counts), &n) in posted.iter().zip(recv_counts) {
                let from: usize = counts[..me].iter().sum();
                assert_eq!(counts[me], n, "send and receive counts disagree");
                recv[at..at + n].copy_from_slice(&buf[from..from + n]);
                at += n;
            }
        });
    }
    fn all_gather(&self, local: &[f64]) -> Vec<f64> {
        self.exchange(local, &[], |posted| posted.iter().flat_map(|(b, _)| b.clone()).collect())
    }
    fn barrier(&self) {
        self.shared.barrier.wait();
    }
    fn abort(&self, code: i32) -> ! {
        panic!("rank {} aborted the group with code {code}", self.rank)
    }
}

/// `job(rank's comm)` on `ranks` threads, the results in rank order.
pub(crate) fn on_threads<T: Send>(ranks: usize, job: impl Fn(Arc<dyn Comm>) -> T + Sync) -> Vec<T> {
    std::thread::scope(|s| {
        let handles: Vec<_> = Thread::group(ranks)
            .into_iter()
            .map(|t| {
                let job = &job;
                s.spawn(move || job(Arc::new(t)))
            })
            .collect();
        handles.into_iter().map(|h| h.join().expect("a rank thread panicked")).collect()
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::slab::Slab;

    /// Rows fetched into another layout are the rows asked for, from whichever rank held them.
    #[test]
    fn fetch_rows_moves_rows_between_layouts() {
        let (ny, width) = (10, 3);
        let value = |y: usize, x: usize| (100 * y + x) as f64;
        let got = on_threads(3, |comm| {
            let slab = Slab::new(comm, ny, 4).unwrap();
            let mine = slab.my_rows();
            let local: Vec<f64> =
                mine.clone().flat_map(|y| (0..width).map(move |x| value(y, x))).collect();
            // Rank r wants rows r, 9, 0 and the row after its band (wrapping).
            let rows = slab.rows.clone();
            slab.fetch_rows(&rows, &local, width, |r| vec![r, 9, 0, rows[r].end % ny])
        });
        let bands = crate::slab::bands(ny, 3);
        for (r, rows) in got.iter().enumerate() {
            let want: Vec<f64> = [r, 9, 0, bands[r].end % ny]
                .iter()
                .flat_map(|&y| (0..width).map(move |x| value(y, x)))
                .collect();
            assert_eq!(rows, &want);
        }
    }

    /// Row sums over 3 ranks add the rows in the order one process adds them: on values whose
    /// sum depends on the order of the additions (1e16 in the first row swallows every 1 added
    /// after it one at a time, not the ranks' partial sums of them), the same bits as the sum in
    /// row order of all the rows, on every rank.
    #[test]
    fn sum_rows_adds_every_rank_s_rows_in_row_order() {
        let ny = 10;
        let row = |y: usize| [if y == 0 { 1e16 } else { 1.0 }, -(y as f64) * 0.1];
        let all: Vec<[f64; 2]> = (0..ny).map(row).collect();
        let mut want = [0.0; 2];
        for r in &all {
            want[0] += r[0];
            want[1] += r[1];
        }
        assert_eq!(crate::slab::sum_rows(None, &all), want);
        let got = on_threads(3, |comm| {
            let slab = Arc::new(Slab::new(comm, ny, 4).unwrap());
            let local: Vec<[f64; 2]> = slab.my_rows().map(row).collect();
            crate::slab::sum_rows(Some(&slab), &local)
        });
        for sums in got {
            assert_eq!(sums.map(f64::to_bits), want.map(f64::to_bits));
        }
        // The order matters for these values: the ranks' partial sums added up differ.
        let partials = [0..4, 4..7, 7..10].map(|r| all[r].iter().fold(0.0, |a, v| a + v[0]));
        assert_eq!(want[0], 1e16);
        assert_ne!(partials.iter().sum::<f64>(), want[0]);
    }

    /// Bands of whole block rows: 64 rows make 8 blocks of 8, which 8 ranks share and 9 do not.
    #[test]
    fn bands_of_whole_blocks_are_refused_beyond_one_block_a_rank() {
        let bands = on_threads(8, |comm| Slab::aligned(comm, 64, 64, 8).map(|s| s.my_rows()));
        let bands: Vec<_> = bands.into_iter().map(|b| b.unwrap()).collect();
        assert_eq!(bands, (0..8).map(|r| 8 * r..8 * r + 8).collect::<Vec<_>>());
        let refused =
            on_threads(9, |comm| Slab::aligned(comm, 64, 64, 8).err().map(|e| e.to_string()));
        assert!(refused
            .iter()
            .all(|e| e.as_deref().is_some_and(|e| e.contains("at most 8 ranks"))));
    }
}
