//! [`Comm`] over MPI (rsmpi): the world communicator of an `mpirun` or `srun` job.

use super::Comm;
use crate::error::{Error, Result};
use mpi::datatype::{Partition, PartitionMut};
use mpi::traits::*;
use mpi::Count;

/// The world of an MPI job. MPI is initialised without thread support: every collective call
/// is made from the main thread, outside the rayon tasks of the transforms.
pub struct MpiWorld {
    world: mpi::topology::SimpleCommunicator,
    /// Finalises MPI when dropped; kept for the life of the process.
    _universe: mpi::environment::Universe,
}

// SAFETY: the communicator is used only from the thread that initialised MPI (see above);
// rayon tasks hold references to the slab but make no MPI call.
unsafe impl Send for MpiWorld {}
unsafe impl Sync for MpiWorld {}

impl MpiWorld {
    /// Initialise MPI (once per process).
    pub fn init() -> Result<MpiWorld> {
        let universe = mpi::initialize()
            .ok_or_else(|| Error::Failed("MPI is already initialised in this process".into()))?;
        Ok(MpiWorld { world: universe.world(), _universe: universe })
    }
}

fn counts(values: &[usize]) -> (Vec<Count>, Vec<Count>) {
    let c: Vec<Count> = values
        .iter()
        .map(|&v| Count::try_from(v).expect("Slab::new keeps every exchange within a C int"))
        .collect();
    let mut d = Vec::with_capacity(c.len());
    let mut at: Count = 0;
    for v in &c {
        d.push(at);
        at = at.checked_add(*v).expect("Slab::new keeps every exchange within a C int");
    }
    (c, d)
}

impl Comm for MpiWorld {
    fn rank(&self) -> usize {
        self.world.rank() as usize
    }
    fn size(&self) -> usize {
        self.world.size() as usize
    }
    fn all_to_all(
        &self,
        send: &[f64],
        send_counts: &[usize],
        recv: &mut [f64],
        recv_counts: &[usize],
    ) {
        let (sc, sd) = counts(send_counts);
        let (rc, rd) = counts(recv_counts);
        let s = Partition::new(send, sc, sd);
        let mut r = PartitionMut::new(recv, rc, rd);
        self.world.all_to_all_varcount_into(&s, &mut r);
    }
    fn all_gather(&self, local: &[f64]) -> Vec<f64> {
        let mut all = vec![0.0; local.len() * self.size()];
        self.world.all_gather_into(local, &mut all[..]);
        all
    }
    fn barrier(&self) {
        self.world.barrier();
    }
    fn abort(&self, code: i32) -> ! {
        self.world.abort(code)
    }
}
