//! Control particles (paper §3): sets of particles that pull fluid into a
//! target (attraction, eq. 6) and steer its velocity (eq. 7), applied to the
//! coarse, low-pass filtered flow only so small-scale detail survives (§3.3,
//! eq. 9), on both solvers.
//!
//! | file | role | paper |
//! |---|---|---|
//! | `kernel.rs` | [`ControlKernel`]: the normalised spline of eq. 5 | eq. 5 |
//! | `set.rs` | [`ControlSet`]: SoA particles, radius, strengths, `V_c`; [`Motion`] | §3.2 |
//! | `track.rs` | [`Keys`] (keyframes, hold, velocities from motion), [`Timing`] (window, offset, scale, reversal, fades) | §3.1, §4 |
//! | `functions.rs` | built-in functions of time: moving sphere, rotating column, vortex ring, keyframed path | §3.1 (a) |
//! | `forces.rs` | eqs. 6–9 on one element: bounded velocity blend, normalised attraction; [`ControlMode`] | eqs. 6–9 |
//! | `raster.rs` | block-row kernels of the lattice raster (vector body + scalar twin) | §4 |
//! | `lbm.rs` | [`LbmControl`]: bin to blocks with early reject, sample, gather α_i/ṽ_i, scatter forces | eqs. 4, 8; §4 |
//! | `bins.rs` | fluid particles binned into padded rows for the SPH passes; SIMD gather and scatter over row runs | §4 |
//! | `sph.rs` | [`SphControl`]: bin, gather α_i/ṽ_i, scatter element sums, combine; pairwise reference; with `interval > 1` the change over the interval at once | eqs. 4, 9; §4 |
//! | `mvc.rs` | [`mvc::MeanValueCoords`]: mean value coordinates of points against a closed mesh (Ju, Schaefer, Warren 2005) | §3.1 (b) |
//! | `mesh_target.rs` | [`mesh_target::MeshTarget`]: regular interior samples of a closed mesh moved with an animated mesh through MVC; mesh sequences | §3.1 (b) |
//! | `recorded.rs` | [`recorded::read_recording`]: SPH particle subsets (by id) or LBM tracers read back from a frame dump | §3.1 (c) |
//! | `config.rs` | [`ControlConfig`] (mode, interval, gravity fade, caps), [`ControlStats`] | §4 |
//!
//! Positions, times and strengths are in the fluid solver's units (LBM:
//! cells and steps; SPH: metres and seconds); see [`set`] for what `w_a` and
//! `w_v` measure.

pub mod bins;
pub mod config;
pub mod error;
pub mod forces;
pub mod functions;
pub mod kernel;
pub mod lbm;
pub mod mesh_target;
pub mod mvc;
pub mod raster;
pub mod recorded;
pub mod set;
pub mod spacing;
pub mod sph;
pub mod track;

pub use config::{ControlConfig, ControlStats};
pub use error::ControlError;
pub use forces::ControlMode;
pub use kernel::ControlKernel;
pub use lbm::{HeldState, LbmControl};
pub use set::{ControlFunction, ControlSet, Motion, SetParams, Survey};
pub use sph::{SphControl, SphControlSnapshot, SphMethod};
pub use track::{Keys, Timing};
