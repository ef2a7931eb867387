//! Smoothed particle hydrodynamics (paper §2, eq. 1; the framework of Müller
//! et al. 2003) with cell-linked-list neighbour search, Akinci boundaries and
//! three pressure solvers behind one trait.
//!
//! | file | role | equations |
//! |---|---|---|
//! | `particles.rs` | [`Particles`]: SoA planes; optional attributes only when used | — |
//! | `grid.rs` | [`Grid`]: counting-sorted cell lists along a bricked Morton curve; radius queries | — |
//! | `neighbours.rs` | [`NeighbourLists`]: per-chunk flat lists, reused; per-pair gradients | — |
//! | `cell_cache.rs` | the 27 cells' candidates of a query cell in one buffer, tested whole | — |
//! | `kernels.rs` | poly6, spiky, viscosity (Müller 2003 eqs. 20–22), cubic spline, Wendland C2 | `∫W = 1` |
//! | `density.rs` | density summation with boundary volumes; AVX-512 rows + scalar twins | eq. 1, Akinci 2012 eq. 6 |
//! | `forces.rs` | gravity, viscosity, CFL step, XSPH, integration | Monaghan 2005; CFL |
//! | `solvers/` | [`PressureSolver`]: Müller EOS, WCSPH Tait, DFSPH | Müller eq. 12; B&T 2007 eq. 6; B&K 2015 |
//! | `boundary.rs` | [`Boundary`]: Akinci 2012 particles, volumes ψ/ρ0; tank walls; points + normals | Akinci eq. 4 |
//! | `boundary_mesh.rs` | [`Boundary::add_mesh`]: walls on closed meshes (obstacle or container); [`mesh_lattice`]: fluid in a mesh | Akinci 2012 §3 |
//! | `surface_tension.rs` | optional surface tension: cohesion kernel, normals, curvature, `K_ij` | Akinci 2013 eqs. 1–6 |
//! | `solver.rs` | [`SphSolver`]: the step as timed stages; CFL; stability guard | — |
//! | `wall_pairs.rs` | [`WallPairs`]: fluid–wall pairs both ways, for wall samples with a pressure of their own | Band et al. 2018 |
//! | `front.rs` | [`surge_front`]: a spreading liquid's front by column fill, as the lattice dam break measures it | — |
//!
//! Units are SI. Storage is `f32`; particle loops run over the chunks of the
//! neighbour lists on the caller's [`Par`](crate::par::Par).
//!
//! ```
//! use detailflow::par::Par;
//! use detailflow::sph::{box_lattice, Boundary, CubicSpline, Dfsph, SphConfig, SphSolver};
//!
//! // A small block of water resting in a closed tank.
//! let d = 0.05;
//! let par = Par::threads(1).unwrap();
//! let mut walls = Boundary::new();
//! walls.add_tank([0.0; 3], [0.4, 0.4, 0.4], d, 2, false);
//! let cfg = SphConfig::water(d, ([-0.2; 3], [0.6; 3]));
//! let mut sph = SphSolver::<CubicSpline, _>::new(cfg, Dfsph::default(), walls, &par).unwrap();
//! sph.add_fluid(&box_lattice([0.0; 3], [0.4, 0.2, 0.4], d), |_| [0.0; 3]).unwrap();
//! for _ in 0..5 {
//!     sph.step(&par).unwrap();
//! }
//! assert_eq!(sph.particles().len(), 8 * 4 * 8);
//! ```

mod boundary;
mod boundary_mesh;
mod cell_cache;
mod density;
mod forces;
mod front;
mod grid;
pub mod kernels;
mod neighbours;
mod particles;
mod shared;
mod snapshot;
mod solver;
pub mod solvers;
mod surface_tension;
mod wall_pairs;

pub use boundary::{box_lattice, Boundary};
pub use boundary_mesh::{mesh_lattice, MeshSampleError, MeshWall};
pub use density::{compression, densities, BoundaryView};
pub use forces::{cfl_dt, viscosity_lattice_factor};
pub use front::surge_front;
pub use grid::{Grid, OutsideGrid};
pub use kernels::{CubicSpline, Kernel, MullerKernels, Poly6, Spiky, ViscosityKernel, WendlandC2};
pub use neighbours::{select_scalar, select_simd, select_v4, Candidates, Chunk, NeighbourLists, MAX_CHUNKS};
pub use particles::{core, Attr, Particles};
pub use snapshot::SphSnapshot;
pub use solver::{OnViolation, SphConfig, SphError, SphSolver, StepReport, MIN_VISCOSITY_FACTOR};
pub use solvers::{Dfsph, DfsphConfig, Muller, PressureSolver, SolveStats, StateEquation, Tait};
pub use surface_tension::Cohesion;
pub use wall_pairs::WallPairs;
