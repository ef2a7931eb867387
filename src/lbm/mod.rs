//! Single-phase D3Q19 lattice-Boltzmann solver (paper §2, eqs. 2–3).
//!
//! | file | role |
//! |---|---|
//! | [`d3q19`] | velocity set, weights, direction numbering |
//! | [`lattice`] | SoA storage: 19 aligned planes + flag plane, padded index order |
//! | [`collide`] | BGK / TRT (+ Smagorinsky LES) kernels, velocity-shift (eq. 8) and Guo forcing; SIMD + scalar twin |
//! | [`stream`] | in-place AA-pattern stream–collide sweep over fluid runs, threaded |
//! | [`boundary`] | bounce-back, moving walls, periodic ghosts, inlet/outlet as passes |
//! | [`fields`] | the bulk field export of frames on the caller's threads |
//! | [`free_surface`] | free-surface passes: mass exchange, reconstruction, conversions, fix-up, excess mass |
//! | [`tracers`] | massless particles advected with the interpolated lattice velocity |
//! | [`units`] | physical ↔ lattice units and the stability checks |
//! | [`shapes`] | shapes and meshes as cell masks; the liquid surface by marching cubes |
//! | [`checkpoint`] | the solver state between steps: save ([`LbmSolver::state`]) and restore exactly |
//! | [`solver`] | [`LbmSolver`]: owns the above, `step` and its stages |
//! | `observe` | reading the state between steps: moments, fields, mass, fastest speed, stability scan |

pub mod boundary;
pub mod checkpoint;
pub mod collide;
pub mod d3q19;
pub mod fields;
pub mod free_surface;
pub mod lattice;
mod observe;
pub mod rows;
pub mod shapes;
pub mod solver;
pub mod stream;
mod survey;
pub mod tracers;
pub mod units;

pub use boundary::Face;
pub use checkpoint::{RestoreError, SolverState, SurfaceCounters};
pub use collide::{Collision, ForcingScheme, Model};
pub use fields::CellBox;
pub use free_surface::{FreeSurfaceConfig, Phase};
pub use lattice::Dims;
pub use rows::SweptMoments;
pub use solver::{LbmConfig, LbmError, LbmSolver, Moments};
pub use tracers::Tracers;
pub use units::{LatticeUnits, Limits, PhysicalParams, UnitsError};
