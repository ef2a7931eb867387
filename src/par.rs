//! Parallelism is passed in, never hidden: every parallel stage takes a
//! [`Par`] chosen by the caller (a run, a benchmark or a test).
//!
//! Stages of small scenes are not worth sharing: handing work to the other
//! worker wakes it (a futex wake-up, then its spinning and sleeping again)
//! and moves the lines it wrote between the cores, which cost a 96×48×48
//! free-surface scene more than the second thread saved. The `*_costed`
//! calls therefore take an estimate of their work (nanoseconds per item at
//! one thread) and run on the calling thread when the total is below the
//! pool's threshold ([`SHARE_FROM_NS`] unless set with [`Par::sharing_from`]).
//! They run the same items or chunks either way, so what a stage computes
//! does not depend on where its items ran. The plain calls (`for_each`,
//! `for_each_chunk_mut`) always share.

use std::sync::Arc;

/// Estimated work of a stage (nanoseconds at one thread) from which the
/// `*_costed` calls share it over the pool; below it they run on the calling
/// thread. Chosen from the T-junction at 48–120 cells across and the bench
/// cases (ARCHITECTURE.md, "Threads and allocation").
pub const SHARE_FROM_NS: u64 = 1_000_000;

/// How a stage may use threads.
#[derive(Clone)]
pub enum Par {
    /// Run on the calling thread.
    Seq,
    /// Run on a dedicated rayon pool with a fixed thread count; the `*_costed`
    /// calls share a stage from this many estimated nanoseconds of work.
    Rayon(Arc<rayon::ThreadPool>, u64),
}

impl std::fmt::Debug for Par {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "Par({} thread(s))", self.thread_count())
    }
}

impl Par {
    /// `threads == 1` gives [`Par::Seq`]; more builds a pool of that size.
    ///
    /// # Errors
    /// Fails when the operating system refuses to start the worker threads.
    pub fn threads(threads: usize) -> Result<Self, rayon::ThreadPoolBuildError> {
        if threads <= 1 {
            return Ok(Par::Seq);
        }
        let pool = rayon::ThreadPoolBuilder::new()
            .num_threads(threads)
            .thread_name(|i| format!("detailflow-{i}"))
            .build()?;
        Ok(Par::Rayon(Arc::new(pool), SHARE_FROM_NS))
    }

    /// The same pool sharing the `*_costed` stages from `ns` estimated
    /// nanoseconds of work (0: every stage, as the plain calls do; `u64::MAX`:
    /// none). Tests use 0 to exercise the threaded paths on small lattices.
    #[must_use]
    pub fn sharing_from(&self, ns: u64) -> Self {
        match self {
            Par::Seq => Par::Seq,
            Par::Rayon(pool, _) => Par::Rayon(pool.clone(), ns),
        }
    }

    /// Whether a stage of `work_ns` estimated nanoseconds (at one thread) is
    /// shared over the pool by the `*_costed` calls.
    pub fn worth_sharing(&self, work_ns: u64) -> bool {
        match self {
            Par::Seq => false,
            Par::Rayon(_, from) => work_ns >= *from,
        }
    }

    /// Number of threads this stage will use.
    pub fn thread_count(&self) -> usize {
        match self {
            Par::Seq => 1,
            Par::Rayon(p, _) => p.current_num_threads(),
        }
    }

    /// Run `f` with the pool entered once: parallel stages called inside it
    /// start without handing a job to the pool from outside. A loop of steps
    /// run this way allocates nothing per step (entering the pool from
    /// outside costs rayon one small queue block per ~63 entries).
    pub fn install<R: Send>(&self, f: impl FnOnce() -> R + Send) -> R {
        match self {
            Par::Seq => f(),
            Par::Rayon(pool, _) => pool.install(f),
        }
    }

    /// Run `f(0..n)`, spreading the indices over the pool.
    ///
    /// Indices are coarse work items (z-slabs, blocks of runs); rayon takes
    /// them one at a time, so uneven items still balance.
    pub fn for_each(&self, n: usize, f: impl Fn(usize) + Sync + Send) {
        match self {
            Par::Seq => (0..n).for_each(f),
            Par::Rayon(pool, _) => pool.install(|| {
                use rayon::prelude::*;
                (0..n).into_par_iter().with_max_len(1).for_each(f)
            }),
        }
    }

    /// [`Par::for_each`] for items of about `ns_per_item` nanoseconds each
    /// (at one thread): the same items, on the calling thread when their total
    /// is below the pool's threshold.
    pub fn for_each_costed(&self, n: usize, ns_per_item: u64, f: impl Fn(usize) + Sync + Send) {
        if self.worth_sharing((n as u64).saturating_mul(ns_per_item)) {
            self.for_each(n, f)
        } else {
            (0..n).for_each(f)
        }
    }

    /// [`Par::for_each_chunk_mut`] for elements of about `ns_per_item`
    /// nanoseconds each (at one thread): the same chunks, on the calling
    /// thread when their total is below the pool's threshold.
    pub fn for_each_chunk_mut_costed<T: Send>(
        &self,
        data: &mut [T],
        chunk: usize,
        ns_per_item: u64,
        f: impl Fn(usize, &mut [T]) + Sync + Send,
    ) {
        if self.worth_sharing((data.len() as u64).saturating_mul(ns_per_item)) {
            self.for_each_chunk_mut(data, chunk, f)
        } else {
            Par::Seq.for_each_chunk_mut(data, chunk, f)
        }
    }

    /// Run `f(first, items)` on consecutive chunks of `data` of `chunk` items
    /// each; `first` is the index of the chunk's first item in `data`.
    pub fn for_each_chunk_mut<T: Send>(&self, data: &mut [T], chunk: usize, f: impl Fn(usize, &mut [T]) + Sync + Send) {
        let chunk = chunk.max(1);
        if data.is_empty() {
            return; // no chunks
        }
        match self {
            Par::Seq => data.chunks_mut(chunk).enumerate().for_each(|(c, d)| f(c * chunk, d)),
            Par::Rayon(..) if data.len() <= chunk => f(0, data),
            Par::Rayon(pool, _) => pool.install(|| {
                use rayon::prelude::*;
                data.par_chunks_mut(chunk)
                    .enumerate()
                    .for_each(|(c, d)| f(c * chunk, d))
            }),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::sync::atomic::{AtomicUsize, Ordering};
    use std::sync::Mutex;

    /// Threads that ran `n` items of `ns` each, and whether every item ran once.
    fn run(par: &Par, n: usize, ns: u64) -> (usize, bool) {
        let hits: Vec<AtomicUsize> = (0..n).map(|_| AtomicUsize::new(0)).collect();
        let threads = Mutex::new(Vec::new());
        par.install(|| {
            par.for_each_costed(n, ns, |i| {
                hits[i].fetch_add(1, Ordering::Relaxed);
                std::thread::sleep(std::time::Duration::from_millis(1));
                let id = std::thread::current().id();
                let mut t = threads.lock().unwrap();
                if !t.contains(&id) {
                    t.push(id);
                }
            })
        });
        let once = hits.iter().all(|h| h.load(Ordering::Relaxed) == 1);
        let count = threads.lock().unwrap().len();
        (count, once)
    }

    #[test]
    fn costed_calls_share_from_the_threshold() {
        let par = Par::threads(2).unwrap().sharing_from(1_000);
        assert!(!par.worth_sharing(999) && par.worth_sharing(1_000));
        assert!(!Par::Seq.worth_sharing(u64::MAX));
        // 64 items of 10 ns: below the threshold, all on the calling thread
        assert_eq!(run(&par, 64, 10), (1, true));
        // 64 sleeping items of "100 ns": shared, the other worker takes some
        let (threads, once) = run(&par, 64, 100);
        assert!(once);
        assert_eq!(threads, 2, "a stage above the threshold ran on one thread");
        // no overflow for huge estimates
        assert!(run(&par, 8, u64::MAX).1);
    }

    #[test]
    fn costed_chunks_are_the_same_either_way() {
        let par = Par::threads(2).unwrap();
        for from in [0, u64::MAX] {
            let p = par.sharing_from(from);
            let mut v = vec![0usize; 1000];
            p.for_each_chunk_mut_costed(&mut v, 64, 1, |first, c| {
                for (k, x) in c.iter_mut().enumerate() {
                    *x = first * 10_000 + k; // chunk start and offset within it
                }
            });
            assert!(v.iter().enumerate().all(|(i, &x)| x == (i / 64 * 64) * 10_000 + i % 64));
        }
    }
}
