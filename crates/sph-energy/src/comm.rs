//! The transport of a domain decomposition: what the ranks say to each other, as bytes, in
//! collective calls that every rank makes in the same order. [`Solo`] is one process alone,
//! [`Threads`] ranks as threads of one process (the decomposition tested without an MPI
//! library), and `Mpi` (the `mpi` cargo feature) the ranks of an MPI job over the system's
//! Open MPI or MPICH.

use std::sync::{Arc, Barrier, Mutex};
use std::time::Instant;

/// Collective calls over the ranks; every rank calls the same ones in the same order.
pub trait Comm {
    /// This process's rank, 0 … size − 1.
    fn rank(&self) -> usize;
    /// The number of ranks.
    fn size(&self) -> usize;
    /// `send[q]` to rank q (one entry per rank, its own included); what each rank sent this one,
    /// in rank order.
    fn all_to_all(&self, send: Vec<Vec<u8>>) -> Vec<Vec<u8>>;
    /// Every rank's `mine`, in rank order.
    fn all_gather(&self, mine: Vec<u8>) -> Vec<Vec<u8>>;
    /// Rank 0's bytes (`Some` there, `None` elsewhere) on every rank.
    fn broadcast(&self, root: Option<Vec<u8>>) -> Vec<u8>;
}

/// One process alone.
#[derive(Debug, Default, Clone, Copy)]
pub struct Solo;

impl Comm for Solo {
    fn rank(&self) -> usize {
        0
    }
    fn size(&self) -> usize {
        1
    }
    fn all_to_all(&self, send: Vec<Vec<u8>>) -> Vec<Vec<u8>> {
        send
    }
    fn all_gather(&self, mine: Vec<u8>) -> Vec<Vec<u8>> {
        vec![mine]
    }
    fn broadcast(&self, root: Option<Vec<u8>>) -> Vec<u8> {
        root.expect("rank 0 broadcasts")
    }
}

/// The mailboxes of a set of thread ranks: `slots[from][to]` and a barrier.
struct Board {
    slots: Mutex<Vec<Vec<Option<Vec<u8>>>>>,
    barrier: Barrier,
}

/// A rank of ranks that are threads of this process (see [`Threads::ranks`]).
#[derive(Clone)]
pub struct Threads {
    rank: usize,
    size: usize,
    board: Arc<Board>,
}

impl Threads {
    /// `n` ranks sharing one board, to be moved each onto its own thread.
    pub fn ranks(n: usize) -> Vec<Threads> {
        assert!(n > 0, "at least one rank");
        let board = Arc::new(Board {
            slots: Mutex::new(vec![vec![None; n]; n]),
            barrier: Barrier::new(n),
        });
        (0..n)
            .map(|rank| Threads {
                rank,
                size: n,
                board: board.clone(),
            })
            .collect()
    }
}

impl Comm for Threads {
    fn rank(&self) -> usize {
        self.rank
    }
    fn size(&self) -> usize {
        self.size
    }
    fn all_to_all(&self, send: Vec<Vec<u8>>) -> Vec<Vec<u8>> {
        assert_eq!(send.len(), self.size, "one message per rank");
        {
            let mut s = self.board.slots.lock().expect("the board");
            for (to, m) in send.into_iter().enumerate() {
                s[self.rank][to] = Some(m);
            }
        }
        self.board.barrier.wait();
        let got = {
            let mut s = self.board.slots.lock().expect("the board");
            (0..self.size)
                .map(|from| s[from][self.rank].take().expect("every rank sent"))
                .collect()
        };
        // nobody writes the next round before every rank has read this one
        self.board.barrier.wait();
        got
    }
    fn all_gather(&self, mine: Vec<u8>) -> Vec<Vec<u8>> {
        self.all_to_all(vec![mine; self.size])
    }
    fn broadcast(&self, root: Option<Vec<u8>>) -> Vec<u8> {
        let mine = if self.rank == 0 {
            root.expect("rank 0 broadcasts")
        } else {
            Vec::new()
        };
        let send = (0..self.size)
            .map(|_| {
                if self.rank == 0 {
                    mine.clone()
                } else {
                    Vec::new()
                }
            })
            .collect();
        self.all_to_all(send).swap_remove(0)
    }
}

/// The seconds spent in collective calls through it (the decomposition's communication time).
pub struct Timed<'a> {
    pub comm: &'a dyn Comm,
    pub seconds: f64,
}

impl Timed<'_> {
    fn time<T>(&mut self, f: impl FnOnce(&dyn Comm) -> T) -> T {
        let t = Instant::now();
        let r = f(self.comm);
        self.seconds += t.elapsed().as_secs_f64();
        r
    }
    pub fn all_to_all(&mut self, send: Vec<Vec<u8>>) -> Vec<Vec<u8>> {
        self.time(|c| c.all_to_all(send))
    }
    pub fn all_gather(&mut self, mine: Vec<u8>) -> Vec<Vec<u8>> {
        self.time(|c| c.all_gather(mine))
    }
    pub fn broadcast(&mut self, root: Option<Vec<u8>>) -> Vec<u8> {
        self.time(|c| c.broadcast(root))
    }
}

/// f64 values as little-endian bytes (appended to `out`).
pub fn put_f64s(out: &mut Vec<u8>, xs: impl IntoIterator<Item = f64>) {
    for x in xs {
        out.extend_from_slice(&x.to_le_bytes());
    }
}

/// Reads little-endian words off a byte message in order.
pub struct Reader<'a> {
    bytes: &'a [u8],
}

impl<'a> Reader<'a> {
    pub fn new(bytes: &'a [u8]) -> Self {
        Self { bytes }
    }
    pub fn is_empty(&self) -> bool {
        self.bytes.is_empty()
    }
    fn word(&mut self) -> [u8; 8] {
        let (w, rest) = self.bytes.split_at(8);
        self.bytes = rest;
        w.try_into().expect("8 bytes")
    }
    pub fn f64(&mut self) -> f64 {
        f64::from_le_bytes(self.word())
    }
    pub fn u64(&mut self) -> u64 {
        u64::from_le_bytes(self.word())
    }
}

#[cfg(feature = "mpi")]
pub use self::mpi_comm::Mpi;

#[cfg(feature = "mpi")]
mod mpi_comm {
    use super::Comm;
    use mpi::datatype::{Partition, PartitionMut};
    use mpi::topology::SimpleCommunicator;
    use mpi::traits::*;

    /// The ranks of an MPI job (`MPI_COMM_WORLD`).
    pub struct Mpi {
        world: SimpleCommunicator,
    }

    impl Mpi {
        /// The world of an initialised MPI universe.
        pub fn new(universe: &mpi::environment::Universe) -> Self {
            Self {
                world: universe.world(),
            }
        }
    }

    /// A buffer of `n` bytes whose address is never 1 (an empty Vec's dangling address, which
    /// Open MPI reads as MPI_IN_PLACE).
    fn buffer(n: usize) -> Vec<u8> {
        let mut b = Vec::with_capacity(n.max(1));
        b.resize(n, 0);
        b
    }

    /// `m` in a buffer of its own (see [`buffer`]).
    fn held(m: Vec<u8>) -> Vec<u8> {
        if m.capacity() == 0 { buffer(0) } else { m }
    }

    fn displacements(counts: &[i32]) -> Vec<i32> {
        counts
            .iter()
            .scan(0, |at, &c| {
                let d = *at;
                *at += c;
                Some(d)
            })
            .collect()
    }

    impl Comm for Mpi {
        fn rank(&self) -> usize {
            self.world.rank() as usize
        }
        fn size(&self) -> usize {
            self.world.size() as usize
        }
        fn all_to_all(&self, send: Vec<Vec<u8>>) -> Vec<Vec<u8>> {
            let counts: Vec<i32> = send.iter().map(|m| m.len() as i32).collect();
            let mut rcounts = vec![0i32; self.size()];
            self.world.all_to_all_into(&counts[..], &mut rcounts[..]);
            let flat = held(send.concat());
            let (sd, rd) = (displacements(&counts), displacements(&rcounts));
            let mut buf = buffer(rcounts.iter().map(|&c| c as usize).sum());
            {
                let s = Partition::new(&flat[..], &counts[..], &sd[..]);
                let mut r = PartitionMut::new(&mut buf[..], &rcounts[..], &rd[..]);
                self.world.all_to_all_varcount_into(&s, &mut r);
            }
            rd.iter()
                .zip(&rcounts)
                .map(|(&d, &c)| buf[d as usize..(d + c) as usize].to_vec())
                .collect()
        }
        fn all_gather(&self, mine: Vec<u8>) -> Vec<Vec<u8>> {
            let mine = held(mine);
            let n = mine.len() as i32;
            let mut counts = vec![0i32; self.size()];
            self.world.all_gather_into(&n, &mut counts[..]);
            let d = displacements(&counts);
            let mut buf = buffer(counts.iter().map(|&c| c as usize).sum());
            {
                let mut r = PartitionMut::new(&mut buf[..], &counts[..], &d[..]);
                self.world.all_gather_varcount_into(&mine[..], &mut r);
            }
            d.iter()
                .zip(&counts)
                .map(|(&d, &c)| buf[d as usize..(d + c) as usize].to_vec())
                .collect()
        }
        fn broadcast(&self, root: Option<Vec<u8>>) -> Vec<u8> {
            let r = self.world.process_at_rank(0);
            let mut n = root.as_ref().map_or(0u64, |b| b.len() as u64);
            r.broadcast_into(&mut n);
            let mut buf = held(root.unwrap_or_else(|| buffer(n as usize)));
            r.broadcast_into(&mut buf[..]);
            buf
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn thread_ranks_exchange_in_rank_order() {
        let ranks = Threads::ranks(3);
        let got: Vec<_> = std::thread::scope(|s| {
            let hs: Vec<_> = ranks
                .into_iter()
                .map(|c| {
                    s.spawn(move || {
                        let r = c.rank() as u8;
                        let a2a = c.all_to_all((0..3).map(|q| vec![r, q as u8]).collect());
                        let g = c.all_gather(vec![r; r as usize + 1]);
                        let b = c.broadcast((r == 0).then(|| vec![42, 7]));
                        (a2a, g, b)
                    })
                })
                .collect();
            hs.into_iter().map(|h| h.join().unwrap()).collect()
        });
        for (me, (a2a, g, b)) in got.into_iter().enumerate() {
            let want: Vec<Vec<u8>> = (0..3).map(|from| vec![from as u8, me as u8]).collect();
            assert_eq!(a2a, want);
            assert_eq!(g, vec![vec![0], vec![1, 1], vec![2, 2, 2]]);
            assert_eq!(b, vec![42, 7]);
        }
    }
}
