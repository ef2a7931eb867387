//! Parallelism is passed in, never hidden: every parallel stage takes a
//! [`Par`] chosen by the caller (a run, a benchmark or a test).

use std::sync::Arc;

/// How a stage may use threads.
#[derive(Clone)]
pub enum Par {
    /// Run on the calling thread.
    Seq,
    /// Run on a dedicated rayon pool with a fixed thread count.
    Rayon(Arc<rayon::ThreadPool>),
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
        Ok(Par::Rayon(Arc::new(pool)))
    }

    /// Number of threads this stage will use.
    pub fn thread_count(&self) -> usize {
        match self {
            Par::Seq => 1,
            Par::Rayon(p) => p.current_num_threads(),
        }
    }

    /// Run `f` with the pool entered once: parallel stages called inside it
    /// start without handing a job to the pool from outside. A loop of steps
    /// run this way allocates nothing per step (entering the pool from
    /// outside costs rayon one small queue block per ~63 entries).
    pub fn install<R: Send>(&self, f: impl FnOnce() -> R + Send) -> R {
        match self {
            Par::Seq => f(),
            Par::Rayon(pool) => pool.install(f),
        }
    }

    /// Run `f(0..n)`, spreading the indices over the pool.
    ///
    /// Indices are coarse work items (z-slabs, blocks of runs); rayon takes
    /// them one at a time, so uneven items still balance.
    pub fn for_each(&self, n: usize, f: impl Fn(usize) + Sync + Send) {
        match self {
            Par::Seq => (0..n).for_each(f),
            Par::Rayon(pool) => pool.install(|| {
                use rayon::prelude::*;
                (0..n).into_par_iter().with_max_len(1).for_each(f)
            }),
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
            Par::Rayon(_) if data.len() <= chunk => f(0, data),
            Par::Rayon(pool) => pool.install(|| {
                use rayon::prelude::*;
                data.par_chunks_mut(chunk)
                    .enumerate()
                    .for_each(|(c, d)| f(c * chunk, d))
            }),
        }
    }
}
