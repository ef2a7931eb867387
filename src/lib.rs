//! # detailflow
//!
//! Detail-preserving fluid control (Thürey, Keiser, Pauly, Rüde 2006) on a
//! data-oriented, SIMD and multithreaded engine.
//!
//! The crate is organised by subsystem:
//!
//! * [`lbm`] — free-surface-ready D3Q19 lattice-Boltzmann solver (paper §2);
//! * [`io`] — memory-mapped frame dumps ([`io::dump`]: writer, validating
//!   zero-copy reader, the `inspect` tool) and the JSON writer;
//! * [`geometry`] — triangle meshes (OBJ/STL/PLY), inside tests,
//!   voxelisation, sampling and iso-surfaces for scenes and exports;
//! * [`sph`] — SPH solver: cell-linked lists, kernels, WCSPH / DFSPH, Akinci boundaries;
//! * [`metrics`] — stage timers and error norms;
//! * [`bench`] — the machine-readable benchmark behind `detailflow bench`;
//! * [`report`] — `detailflow report accuracy`: every validation error next to its wall time and memory;
//! * [`par`] — the caller-chosen parallelism every parallel stage takes;
//! * [`mem`] — 64-byte aligned structure-of-arrays storage.
//!
//! The control layer (paper §3) and scene files have their own modules as
//! they land; see `ARCHITECTURE.md`.
//!
//! ```
//! use detailflow::lbm::{LbmConfig, LbmSolver};
//! use detailflow::par::Par;
//!
//! // A periodic 16³ box at rest stays at rest.
//! let mut solver = LbmSolver::new(LbmConfig::periodic([16, 16, 16], 0.8)).unwrap();
//! let par = Par::threads(1).unwrap();
//! for _ in 0..10 {
//!     solver.step(&par);
//! }
//! assert!(solver.max_speed() < 1e-6);
//! ```

pub mod bench;
pub mod control;
pub mod geometry;
pub mod io;
pub mod lbm;
pub mod mem;
pub mod metrics;
pub mod par;
pub mod report;
pub mod scene;
pub mod sph;
#[cfg(test)]
mod test_rng;
pub mod world;
