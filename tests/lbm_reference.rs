//! The engine against a naive reference.
//!
//! The reference below is a textbook D3Q19 lattice-Boltzmann code in f64:
//! one array of populations per cell, collide, then pull-stream into a second
//! array with `f_new[i][x] = f_post[i][x − c_i]`, periodic axes by modulo
//! indexing, and half-way bounce-back whenever the pull source is a wall. It
//! shares nothing with the engine but its public configuration types: it
//! builds its own velocity set, weights and opposite table, knows nothing of
//! the AA pattern, the shifted storage, halos, ghosts or SIMD, and runs every
//! step the same way.
//!
//! Each case builds one scene twice (engine and reference), steps both and
//! compares ρ and u of every fluid cell after **every** step, so odd and even
//! AA parities are both checked. The engine runs in f32, the reference in
//! f64; for speeds |u| ≤ 0.1 the two agree to about 1e-6, and every case
//! asserts a maximum absolute difference below [`TOL`] = 1e-5.

// Index loops over directions and axes read like the equations they implement.
#![allow(clippy::needless_range_loop)]

use detailflow::lbm::d3q19;
use detailflow::lbm::{Collision, Face, ForcingScheme, LbmConfig, LbmSolver, Model};
use detailflow::par::Par;

/// Largest accepted |engine − reference| for ρ and every velocity component
/// (f32 engine vs f64 reference, speeds up to 0.1, up to 30 steps).
const TOL: f64 = 1e-5;

// ---------------------------------------------------------------------------
// Deterministic pseudo-random numbers and smooth random fields
// ---------------------------------------------------------------------------

/// 64-bit linear congruential generator (Knuth's MMIX constants).
struct Lcg(u64);

impl Lcg {
    fn new(seed: u64) -> Self {
        let mut g = Lcg(seed ^ 0x9E37_79B9_7F4A_7C15);
        g.next_u64();
        g
    }

    fn next_u64(&mut self) -> u64 {
        self.0 = self
            .0
            .wrapping_mul(6364136223846793005)
            .wrapping_add(1442695040888963407);
        self.0
    }

    /// Uniform in [0, 1).
    fn unit(&mut self) -> f64 {
        (self.next_u64() >> 11) as f64 / (1u64 << 53) as f64
    }

    /// Uniform in [a, b).
    fn range(&mut self, a: f64, b: f64) -> f64 {
        a + (b - a) * self.unit()
    }

    /// Uniform integer in 0..n.
    fn below(&mut self, n: u64) -> u64 {
        (self.next_u64() >> 33) % n
    }
}

/// A sum of a few low Fourier modes, periodic over the box: smooth on every
/// lattice, with `|value| ≤ amp` everywhere.
struct SmoothField {
    /// (wave numbers, phase, amplitude)
    modes: Vec<([f64; 3], f64, f64)>,
}

impl SmoothField {
    fn new(rng: &mut Lcg, amp: f64) -> Self {
        const MODES: usize = 3;
        let mut modes = Vec::new();
        let mut weights = Vec::new();
        for _ in 0..MODES {
            let k = [0, 1, 2].map(|_| rng.below(3) as f64);
            let phase = rng.range(0.0, std::f64::consts::TAU);
            let w = rng.range(0.3, 1.0);
            modes.push((k, phase, w));
            weights.push(w);
        }
        let total: f64 = weights.iter().sum();
        for m in &mut modes {
            m.2 *= amp / total;
        }
        Self { modes }
    }

    fn at(&self, p: [usize; 3], n: [usize; 3]) -> f64 {
        self.modes
            .iter()
            .map(|(k, phase, a)| {
                let arg: f64 = (0..3).map(|d| k[d] * p[d] as f64 / n[d] as f64).sum();
                a * (std::f64::consts::TAU * arg + phase).sin()
            })
            .sum()
    }
}

/// Initial macroscopic state of every cell, in f32 as the engine takes it.
struct InitState {
    n: [usize; 3],
    cells: Vec<(f32, [f32; 3])>,
}

impl InitState {
    /// ρ = 1, u = 0 everywhere.
    fn rest(n: [usize; 3]) -> Self {
        Self {
            n,
            cells: vec![(1.0, [0.0; 3]); n[0] * n[1] * n[2]],
        }
    }

    /// Smooth random field with |ρ − 1| ≤ `rho_amp` and |u| ≤ `speed`.
    fn random(n: [usize; 3], seed: u64, rho_amp: f64, speed: f64) -> Self {
        let mut rng = Lcg::new(seed);
        let rho = SmoothField::new(&mut rng, rho_amp);
        // each component bounded by speed/√3 so that |u| ≤ speed
        let comp = speed / 3f64.sqrt();
        let u = [0, 1, 2].map(|_| SmoothField::new(&mut rng, comp));
        let mut cells = Vec::with_capacity(n[0] * n[1] * n[2]);
        for z in 0..n[2] {
            for y in 0..n[1] {
                for x in 0..n[0] {
                    let p = [x, y, z];
                    cells.push((
                        (1.0 + rho.at(p, n)) as f32,
                        [u[0].at(p, n) as f32, u[1].at(p, n) as f32, u[2].at(p, n) as f32],
                    ));
                }
            }
        }
        Self { n, cells }
    }

    fn get(&self, x: usize, y: usize, z: usize) -> (f32, [f32; 3]) {
        self.cells[x + self.n[0] * (y + self.n[1] * z)]
    }
}

// ---------------------------------------------------------------------------
// The reference
// ---------------------------------------------------------------------------

/// D3Q19 built from scratch: every c ∈ {−1, 0, 1}³ with |c|² ≤ 2, weights
/// 1/3, 1/18, 1/36 by |c|², and the opposite of each direction by search.
struct VelocitySet {
    c: Vec<[i32; 3]>,
    w: Vec<f64>,
    opp: Vec<usize>,
}

impl VelocitySet {
    fn d3q19() -> Self {
        let mut c = Vec::new();
        for cz in -1..=1 {
            for cy in -1..=1 {
                for cx in -1i32..=1 {
                    if cx * cx + cy * cy + cz * cz <= 2 {
                        c.push([cx, cy, cz]);
                    }
                }
            }
        }
        assert_eq!(c.len(), 19);
        let w = c
            .iter()
            .map(|v| match v[0] * v[0] + v[1] * v[1] + v[2] * v[2] {
                0 => 1.0 / 3.0,
                1 => 1.0 / 18.0,
                _ => 1.0 / 36.0,
            })
            .collect();
        let opp = c
            .iter()
            .map(|v| c.iter().position(|u| *u == [-v[0], -v[1], -v[2]]).unwrap())
            .collect();
        Self { c, w, opp }
    }

    fn len(&self) -> usize {
        self.c.len()
    }

    fn dot(&self, i: usize, v: [f64; 3]) -> f64 {
        (0..3).map(|a| self.c[i][a] as f64 * v[a]).sum()
    }

    /// f_eq_i(ρ, u) = w_i ρ (1 + 3 c·u + 4.5 (c·u)² − 1.5 u²)
    fn feq(&self, i: usize, rho: f64, u: [f64; 3]) -> f64 {
        let cu = self.dot(i, u);
        let usq = u[0] * u[0] + u[1] * u[1] + u[2] * u[2];
        self.w[i] * rho * (1.0 + 3.0 * cu + 4.5 * cu * cu - 1.5 * usq)
    }
}

/// What a pull `x − c_i` finds.
#[derive(Clone, Copy, Debug)]
enum Source {
    Fluid(usize),
    Wall,
    MovingWall([f64; 3]),
}

/// Deliberately wrong forcing variants, used only to show that the
/// comparison is sensitive to the forcing term at the tested force levels.
#[derive(Clone, Copy, Debug, PartialEq)]
enum ForcingFault {
    /// Velocity shift F/(ω⁺ρ) instead of F/(ω⁻ρ) (differs for TRT only).
    ShiftByOmegaPlus,
    /// Velocity shift F/ρ, as if the force acted over exactly one step.
    ShiftWithoutOmega,
    /// Guo equilibrium shift without the source term.
    GuoWithoutSource,
    /// Guo source weighted by (1 − ω⁺/2) as a whole (no TRT split).
    GuoUnsplitSource,
    /// The force ignored in the collision (but still in the output velocity).
    NoForce,
}

struct Reference {
    v: VelocitySet,
    /// `Some` only in the sensitivity test.
    fault: Option<ForcingFault>,
    n: [usize; 3],
    faces: [[Face; 2]; 3],
    solid: Vec<bool>,
    /// f[cell][i], plain (unshifted) populations.
    f: Vec<Vec<f64>>,
    omega_p: f64,
    omega_m: f64,
    trt: bool,
    guo: bool,
    force: [f64; 3],
}

impl Reference {
    fn new(cfg: &LbmConfig, obstacle: &dyn Fn(usize, usize, usize) -> bool, init: &InitState) -> Self {
        let v = VelocitySet::d3q19();
        let n = cfg.size;
        for a in 0..3 {
            let p = [cfg.faces[a][0] == Face::Periodic, cfg.faces[a][1] == Face::Periodic];
            assert_eq!(p[0], p[1], "half-periodic axis {a}");
            for f in cfg.faces[a] {
                assert!(
                    matches!(f, Face::Periodic | Face::Wall | Face::MovingWall(_)),
                    "the reference models periodic, wall and moving-wall faces only"
                );
            }
        }
        assert!(cfg.collision.smagorinsky.is_none(), "the reference has no LES");
        let tau = cfg.collision.tau as f64;
        let omega_p = 1.0 / tau;
        let (trt, omega_m) = match cfg.collision.model {
            Model::Bgk => (false, omega_p),
            Model::Trt { lambda } => (true, 1.0 / (0.5 + lambda as f64 / (tau - 0.5))),
        };
        let cells = n[0] * n[1] * n[2];
        let mut solid = vec![false; cells];
        let mut f = vec![vec![0.0; v.len()]; cells];
        for z in 0..n[2] {
            for y in 0..n[1] {
                for x in 0..n[0] {
                    let k = x + n[0] * (y + n[1] * z);
                    solid[k] = obstacle(x, y, z);
                    let (rho, u) = init.get(x, y, z);
                    let u = u.map(|c| c as f64);
                    for i in 0..v.len() {
                        f[k][i] = v.feq(i, rho as f64, u);
                    }
                }
            }
        }
        Self {
            v,
            fault: None,
            n,
            faces: cfg.faces,
            solid,
            f,
            omega_p,
            omega_m,
            trt,
            guo: cfg.collision.forcing == ForcingScheme::Guo,
            force: cfg.body_force.map(|c| c as f64),
        }
    }

    fn index(&self, x: usize, y: usize, z: usize) -> usize {
        x + self.n[0] * (y + self.n[1] * z)
    }

    /// Classify the (possibly out-of-box) lattice point `p`: periodic axes
    /// wrap; beyond non-periodic faces lies a wall whose velocity is the sum
    /// of the velocities of the faces it lies beyond (a still wall counts as
    /// zero), which keeps the moving-wall corrections of an edge cell's links
    /// cancelling in pairs.
    fn source(&self, p: [i64; 3]) -> Source {
        let mut q = [0usize; 3];
        let mut beyond: Option<[f64; 3]> = None;
        for a in 0..3 {
            let n = self.n[a] as i64;
            if (0..n).contains(&p[a]) {
                q[a] = p[a] as usize;
            } else if self.faces[a][0] == Face::Periodic {
                q[a] = p[a].rem_euclid(n) as usize;
            } else {
                let u = match self.faces[a][usize::from(p[a] >= n)] {
                    Face::Wall => [0.0; 3],
                    Face::MovingWall(u) => u.map(|c| c as f64),
                    _ => unreachable!("checked in new"),
                };
                let acc = beyond.unwrap_or([0.0; 3]);
                beyond = Some([acc[0] + u[0], acc[1] + u[1], acc[2] + u[2]]);
            }
        }
        if let Some(u) = beyond {
            return if u == [0.0; 3] {
                Source::Wall
            } else {
                Source::MovingWall(u)
            };
        }
        let k = self.index(q[0], q[1], q[2]);
        if self.solid[k] {
            Source::Wall
        } else {
            Source::Fluid(k)
        }
    }

    /// Post-collision populations of one cell.
    fn collide(&self, f: &[f64]) -> Vec<f64> {
        let v = &self.v;
        let q = v.len();
        let rho: f64 = f.iter().sum();
        let mut j = [0.0; 3];
        for i in 0..q {
            for a in 0..3 {
                j[a] += v.c[i][a] as f64 * f[i];
            }
        }
        let force = if self.fault == Some(ForcingFault::NoForce) {
            [0.0; 3]
        } else {
            self.force
        };
        let shift_omega = match self.fault {
            Some(ForcingFault::ShiftByOmegaPlus) => self.omega_p,
            Some(ForcingFault::ShiftWithoutOmega) => 1.0,
            _ => self.omega_m,
        };
        let u: [f64; 3] = if self.guo {
            std::array::from_fn(|a| (j[a] + 0.5 * force[a]) / rho)
        } else {
            std::array::from_fn(|a| j[a] / rho + force[a] / (shift_omega * rho))
        };
        let feq: Vec<f64> = (0..q).map(|i| v.feq(i, rho, u)).collect();
        let src: Vec<f64> = (0..q)
            .map(|i| {
                if !self.guo || self.fault == Some(ForcingFault::GuoWithoutSource) {
                    return 0.0;
                }
                let cu = v.dot(i, u);
                (0..3)
                    .map(|a| {
                        let ca = v.c[i][a] as f64;
                        v.w[i] * (3.0 * (ca - u[a]) + 9.0 * cu * ca) * force[a]
                    })
                    .sum()
            })
            .collect();
        (0..q)
            .map(|i| {
                if self.trt {
                    let o = v.opp[i];
                    let (fp, fm) = (0.5 * (f[i] + f[o]), 0.5 * (f[i] - f[o]));
                    let (ep, em) = (0.5 * (feq[i] + feq[o]), 0.5 * (feq[i] - feq[o]));
                    let (sp, sm) = (0.5 * (src[i] + src[o]), 0.5 * (src[i] - src[o]));
                    let src_omega_m = if self.fault == Some(ForcingFault::GuoUnsplitSource) {
                        self.omega_p
                    } else {
                        self.omega_m
                    };
                    f[i] - self.omega_p * (fp - ep) - self.omega_m * (fm - em)
                        + (1.0 - 0.5 * self.omega_p) * sp
                        + (1.0 - 0.5 * src_omega_m) * sm
                } else {
                    let w = self.omega_p;
                    f[i] - w * (f[i] - feq[i]) + (1.0 - 0.5 * w) * src[i]
                }
            })
            .collect()
    }

    /// Collide every fluid cell, then pull-stream into a fresh array.
    fn step(&mut self) {
        let q = self.v.len();
        let post: Vec<Vec<f64>> = (0..self.f.len())
            .map(|k| {
                if self.solid[k] {
                    vec![0.0; q]
                } else {
                    self.collide(&self.f[k])
                }
            })
            .collect();
        let mut next = vec![vec![0.0; q]; self.f.len()];
        for z in 0..self.n[2] {
            for y in 0..self.n[1] {
                for x in 0..self.n[0] {
                    let k = self.index(x, y, z);
                    if self.solid[k] {
                        continue;
                    }
                    for i in 0..q {
                        let c = self.v.c[i];
                        let from = [x as i64 - c[0] as i64, y as i64 - c[1] as i64, z as i64 - c[2] as i64];
                        let o = self.v.opp[i];
                        next[k][i] = match self.source(from) {
                            Source::Fluid(s) => post[s][i],
                            Source::Wall => post[k][o],
                            Source::MovingWall(uw) => post[k][o] + 6.0 * self.v.w[i] * self.v.dot(i, uw),
                        };
                    }
                }
            }
        }
        self.f = next;
    }

    /// ρ = Σ f and u = (Σ c f + F/2)/ρ.
    fn moments(&self, x: usize, y: usize, z: usize) -> (f64, [f64; 3]) {
        let f = &self.f[self.index(x, y, z)];
        let rho: f64 = f.iter().sum();
        let mut j = [0.0; 3];
        for i in 0..self.v.len() {
            for a in 0..3 {
                j[a] += self.v.c[i][a] as f64 * f[i];
            }
        }
        (rho, std::array::from_fn(|a| (j[a] + 0.5 * self.force[a]) / rho))
    }

    fn is_fluid(&self, x: usize, y: usize, z: usize) -> bool {
        !self.solid[self.index(x, y, z)]
    }
}

// ---------------------------------------------------------------------------
// Running a case
// ---------------------------------------------------------------------------

fn no_obstacle(_: usize, _: usize, _: usize) -> bool {
    false
}

/// Largest |Δρ| and |Δu_a| over all fluid cells (and check the cell types agree).
fn max_difference(label: &str, s: &LbmSolver, r: &Reference) -> (f64, f64) {
    let n = r.n;
    let (mut dr, mut du) = (0.0f64, 0.0f64);
    for z in 0..n[2] {
        for y in 0..n[1] {
            for x in 0..n[0] {
                assert_eq!(
                    s.is_fluid(x, y, z),
                    r.is_fluid(x, y, z),
                    "{label}: cell type at ({x},{y},{z})"
                );
                if !r.is_fluid(x, y, z) {
                    continue;
                }
                let m = s.moments(x, y, z);
                let (rho, u) = r.moments(x, y, z);
                assert!(
                    m.rho.is_finite() && m.u.iter().all(|c| c.is_finite()),
                    "{label}: non-finite at ({x},{y},{z})"
                );
                dr = dr.max((m.rho as f64 - rho).abs());
                for a in 0..3 {
                    du = du.max((m.u[a] as f64 - u[a]).abs());
                }
            }
        }
    }
    (dr, du)
}

/// Build `cfg` in the engine and the reference, step both `steps` times and
/// compare after every step (both AA parities). Returns the largest
/// difference seen over all steps.
fn run_case(
    label: &str,
    cfg: LbmConfig,
    obstacle: &dyn Fn(usize, usize, usize) -> bool,
    init: &InitState,
    steps: u64,
    par: &Par,
) -> f64 {
    assert_eq!(init.n, cfg.size);
    let mut r = Reference::new(&cfg, obstacle, init);
    let mut s = LbmSolver::new(cfg).unwrap();
    s.add_obstacle(obstacle);
    s.initialise(|x, y, z| init.get(x, y, z));
    let mut worst = 0.0f64;
    for t in 0..=steps {
        if t > 0 {
            s.step(par);
            r.step();
        }
        assert_eq!(s.time(), t);
        let (dr, du) = max_difference(label, &s, &r);
        // tolerance: TOL = 1e-5 absolute on ρ and on each component of u
        assert!(
            dr < TOL && du < TOL,
            "{label}: step {t}: max |Δρ| = {dr:.3e}, max |Δu| = {du:.3e}, tolerance {TOL:e}"
        );
        worst = worst.max(dr).max(du);
    }
    eprintln!("{label}: max difference over {steps} steps {worst:.2e}");
    worst
}

fn models() -> [(&'static str, Collision); 3] {
    [
        ("BGK tau=0.8", Collision::bgk(0.8)),
        ("TRT tau=0.6", Collision::trt(0.6)),
        ("TRT tau=1.3", Collision::trt(1.3)),
    ]
}

// ---------------------------------------------------------------------------
// Tests
// ---------------------------------------------------------------------------

/// The reference's self-built velocity set is the one the engine numbers.
#[test]
fn engine_velocity_set_matches_reference_set() {
    let v = VelocitySet::d3q19();
    assert_eq!(d3q19::Q, v.len());
    for i in 0..d3q19::Q {
        let k =
            v.c.iter()
                .position(|c| *c == d3q19::C[i])
                .expect("engine direction in reference set");
        assert!(
            (d3q19::W[i] as f64 - v.w[k]).abs() < 1e-7,
            "weight of {:?}",
            d3q19::C[i]
        );
        assert_eq!(v.c[v.opp[k]], d3q19::C[d3q19::OPP[i]]);
    }
}

/// Fully periodic boxes, including thin and single-cell axes, random smooth
/// initial field with |u| ≤ 0.05, 14 steps (odd step 13 and even step 14 and
/// all others compared). Tolerance: max |Δρ|, |Δu| < 1e-5.
#[test]
fn periodic_box_matches_reference() {
    let par = Par::threads(1).unwrap();
    let sizes = [
        [1, 1, 1],
        [1, 5, 3],
        [7, 4, 5],
        [17, 3, 2],
        [20, 9, 6],
        [3, 1, 8],
        [2, 2, 2],
    ];
    let mut worst = 0.0f64;
    for (k, size) in sizes.into_iter().enumerate() {
        for (name, collision) in models() {
            let mut cfg = LbmConfig::periodic(size, collision.tau);
            cfg.collision = collision;
            let init = InitState::random(size, 100 + k as u64, 0.02, 0.05);
            worst = worst.max(run_case(
                &format!("periodic {size:?} {name}"),
                cfg,
                &no_obstacle,
                &init,
                14,
                &par,
            ));
        }
    }
    eprintln!("periodic: worst {worst:.2e}");
}

/// Closed box, no-slip walls on all six faces, random initial velocity
/// (|u| ≤ 0.05), 15 steps (14 and 15 both compared). Tolerance: 1e-5.
#[test]
fn closed_box_matches_reference() {
    let par = Par::threads(1).unwrap();
    let sizes = [[1, 1, 1], [1, 4, 3], [6, 5, 7], [13, 8, 5], [4, 1, 9]];
    let mut worst = 0.0f64;
    for (k, size) in sizes.into_iter().enumerate() {
        for (name, collision) in models() {
            let mut cfg = LbmConfig::periodic(size, collision.tau);
            cfg.collision = collision;
            cfg.faces = [[Face::Wall; 2]; 3];
            let init = InitState::random(size, 200 + k as u64, 0.02, 0.05);
            worst = worst.max(run_case(
                &format!("closed {size:?} {name}"),
                cfg,
                &no_obstacle,
                &init,
                15,
                &par,
            ));
        }
    }
    eprintln!("closed box: worst {worst:.2e}");
}

/// Lid-driven cavity from rest: walls everywhere but the +y face, which
/// moves; a variant with z periodic, and a lid with a z component. 30 steps.
/// Tolerance: 1e-5.
#[test]
fn lid_driven_cavity_matches_reference() {
    let par = Par::threads(1).unwrap();
    let lids = [[0.08f32, 0.0, 0.0], [0.06, 0.0, -0.05]];
    let sizes = [[10, 9, 8], [7, 6, 1], [12, 5, 3]];
    let mut worst = 0.0f64;
    for size in sizes {
        for z_periodic in [false, true] {
            for lid in lids {
                for (name, collision) in models() {
                    let mut cfg = LbmConfig::periodic(size, collision.tau);
                    cfg.collision = collision;
                    cfg.faces = [
                        [Face::Wall, Face::Wall],
                        [Face::Wall, Face::MovingWall(lid)],
                        if z_periodic {
                            [Face::Periodic, Face::Periodic]
                        } else {
                            [Face::Wall, Face::Wall]
                        },
                    ];
                    let init = InitState::rest(size);
                    let label = format!("lid {size:?} z periodic {z_periodic} lid {lid:?} {name}");
                    worst = worst.max(run_case(&label, cfg, &no_obstacle, &init, 30, &par));
                }
            }
        }
    }
    eprintln!("lid-driven: worst {worst:.2e}");
}

/// Moving walls on both x faces, with velocity components along y and z,
/// meeting still walls on y and z: an edge cell moves with the sum of its
/// faces' velocities. 20 steps. Tolerance: 1e-5.
#[test]
fn moving_walls_meeting_walls_match_reference() {
    let par = Par::threads(1).unwrap();
    let size = [6, 7, 5];
    let mut worst = 0.0f64;
    for (name, collision) in models() {
        let mut cfg = LbmConfig::periodic(size, collision.tau);
        cfg.collision = collision;
        cfg.faces = [
            [
                Face::MovingWall([0.0, 0.05, 0.03]),
                Face::MovingWall([0.0, -0.02, 0.06]),
            ],
            [Face::Wall, Face::Wall],
            [Face::Wall, Face::Wall],
        ];
        let init = InitState::random(size, 300, 0.01, 0.03);
        worst = worst.max(run_case(
            &format!("two lids {size:?} {name}"),
            cfg,
            &no_obstacle,
            &init,
            20,
            &par,
        ));
    }
    eprintln!("two lids: worst {worst:.2e}");
}

/// Obstacles of the mixed scenes: a sphere inside and a block that straddles
/// the periodic x face (so its image lies in the halo).
fn sphere_and_straddling_block(x: usize, y: usize, z: usize) -> bool {
    let r2 = (x as f64 - 8.0).powi(2) + (y as f64 - 4.5).powi(2) + (z as f64 - 3.0).powi(2);
    let block = (x == 0 || x == 15) && (2..5).contains(&y) && (1..3).contains(&z);
    r2 <= 2.6 * 2.6 || block
}

/// Obstacle straddling the periodic y and z faces of the second mixed scene.
fn corner_block(x: usize, y: usize, z: usize) -> bool {
    let near = |c: usize, n: usize| c == 0 || c == n - 1;
    (near(y, 8) && (2..5).contains(&x)) || (near(z, 6) && (y == 3 || y == 4) && x >= 3) || (x == 5 && y == 5 && z == 2)
}

/// Mixed faces, an interior obstacle and a uniform body force, for both
/// forcing schemes and both collision models. Tolerance: 1e-5.
#[test]
fn obstacle_with_body_force_matches_reference() {
    let par = Par::threads(1).unwrap();
    let forces = [[1e-4f32, 0.0, 0.0], [2e-4, -1e-4, 1.5e-4]];
    let mut worst = 0.0f64;
    for force in forces {
        for scheme in [ForcingScheme::VelocityShift, ForcingScheme::Guo] {
            for (name, collision) in models() {
                // x periodic, y walls, z periodic, sphere + block across the x face
                let size = [16, 9, 7];
                let mut cfg = LbmConfig::periodic(size, collision.tau);
                cfg.collision = collision.with_forcing(scheme);
                cfg.faces[1] = [Face::Wall, Face::Wall];
                cfg.body_force = force;
                let init = InitState::random(size, 400, 0.01, 0.04);
                let label = format!("mixed A {size:?} {name} {scheme:?} F={force:?}");
                worst = worst.max(run_case(&label, cfg, &sphere_and_straddling_block, &init, 30, &par));

                // x walls, y and z periodic, blocks across the y and z faces
                let size = [9, 8, 6];
                let mut cfg = LbmConfig::periodic(size, collision.tau);
                cfg.collision = collision.with_forcing(scheme);
                cfg.faces[0] = [Face::Wall, Face::Wall];
                cfg.body_force = force;
                let init = InitState::random(size, 401, 0.01, 0.04);
                let label = format!("mixed B {size:?} {name} {scheme:?} F={force:?}");
                worst = worst.max(run_case(&label, cfg, &corner_block, &init, 30, &par));
            }
        }
    }
    eprintln!("mixed with force: worst {worst:.2e}");
}

/// The comparison resolves the forcing term at F = 1e-4: the exact
/// reference agrees with the engine (< 1e-5), and each deliberately wrong
/// forcing variant of the reference that applies to the scene misses it by
/// more than that tolerance. (Guo and velocity shift themselves agree to
/// first order in F for a uniform force and cannot be told apart this way.)
#[test]
fn comparison_resolves_the_forcing_term() {
    use ForcingFault::*;
    let par = Par::threads(1).unwrap();
    let size = [8, 7, 5];
    for collision in [Collision::bgk(0.8), Collision::trt(0.6), Collision::trt(1.3)] {
        for scheme in [ForcingScheme::VelocityShift, ForcingScheme::Guo] {
            let trt = collision.model != Model::Bgk;
            let faults: Vec<ForcingFault> = match scheme {
                ForcingScheme::VelocityShift if trt => vec![ShiftByOmegaPlus, ShiftWithoutOmega, NoForce],
                ForcingScheme::VelocityShift => vec![ShiftWithoutOmega, NoForce],
                ForcingScheme::Guo if trt => vec![GuoWithoutSource, GuoUnsplitSource, NoForce],
                ForcingScheme::Guo => vec![GuoWithoutSource, NoForce],
            };
            let mut cfg = LbmConfig::periodic(size, collision.tau);
            cfg.collision = collision.with_forcing(scheme);
            cfg.faces[1] = [Face::Wall, Face::Wall];
            cfg.body_force = [1e-4, 0.0, -1e-4];
            let init = InitState::random(size, 500, 0.01, 0.04);
            let mut s = LbmSolver::new(cfg.clone()).unwrap();
            s.initialise(|x, y, z| init.get(x, y, z));
            let mut exact = Reference::new(&cfg, &no_obstacle, &init);
            let mut wrong: Vec<Reference> = faults
                .iter()
                .map(|&f| {
                    let mut r = Reference::new(&cfg, &no_obstacle, &init);
                    r.fault = Some(f);
                    r
                })
                .collect();
            for _ in 0..20 {
                s.step(&par);
                exact.step();
                wrong.iter_mut().for_each(Reference::step);
            }
            let label = format!("{:?} {scheme:?}", collision.model);
            let (dr, du) = max_difference(&label, &s, &exact);
            eprintln!("{label}: exact reference {:.2e}", dr.max(du));
            // tolerance: exact reference within 1e-5
            assert!(
                dr.max(du) < TOL,
                "{label}: exact reference differs by {:.3e} (tolerance {TOL:e})",
                dr.max(du)
            );
            for r in &wrong {
                let (dr, du) = max_difference(&label, &s, r);
                let fault = r.fault.unwrap();
                eprintln!("{label}: {fault:?} reference {:.2e}", dr.max(du));
                // tolerance: a wrong forcing must miss by more than 1e-5
                assert!(
                    dr.max(du) > TOL,
                    "{label}: {fault:?} only differs by {:.3e} (needs > {TOL:e})",
                    dr.max(du)
                );
            }
        }
    }
}

/// One and two threads give bitwise identical moments. The scenes have
/// more than 32 768 fluid cells and thousands of wall links, so both the
/// fluid sweep and the boundary passes are split over the threads.
#[test]
fn one_and_two_threads_agree_bitwise() {
    let size = [48, 30, 30];
    let sphere = |x: usize, y: usize, z: usize| {
        (x as f64 - 20.0).powi(2) + (y as f64 - 14.0).powi(2) + (z as f64 - 15.0).powi(2) <= 16.0
            || (x == 47 && y < 6 && z < 6)
    };
    let mut scenes = Vec::new();
    // x periodic, y walls with a lid, z periodic, obstacle, TRT + Guo force
    let mut cfg = LbmConfig::periodic(size, 0.7);
    cfg.collision = Collision::trt(0.7).with_forcing(ForcingScheme::Guo);
    cfg.faces[1] = [Face::Wall, Face::MovingWall([0.05, 0.0, 0.02])];
    cfg.body_force = [1e-4, 0.0, -5e-5];
    scenes.push(cfg);
    // closed box with a lid, BGK + velocity-shift force
    let mut cfg = LbmConfig::periodic(size, 0.6);
    cfg.faces = [
        [Face::Wall; 2],
        [Face::Wall, Face::MovingWall([0.08, 0.0, 0.0])],
        [Face::Wall; 2],
    ];
    cfg.body_force = [0.0, -1e-4, 0.0];
    scenes.push(cfg);
    // fully periodic, TRT, no force
    let mut cfg = LbmConfig::periodic(size, 0.55);
    cfg.collision = Collision::trt(0.55);
    scenes.push(cfg);

    let init = InitState::random(size, 600, 0.02, 0.05);
    let one = Par::threads(1).unwrap();
    let two = Par::threads(2).unwrap();
    for (k, cfg) in scenes.into_iter().enumerate() {
        let build = || {
            let mut s = LbmSolver::new(cfg.clone()).unwrap();
            s.add_obstacle(sphere);
            s.initialise(|x, y, z| init.get(x, y, z));
            s
        };
        let (mut a, mut b) = (build(), build());
        assert!(a.fluid_cells() > 2 * 16 * 1024, "scene {k} too small to be split");
        for t in 1..=7 {
            a.step(&one);
            b.step(&two);
            for z in 0..size[2] {
                for y in 0..size[1] {
                    for x in 0..size[0] {
                        if !a.is_fluid(x, y, z) {
                            continue;
                        }
                        let (ma, mb) = (a.moments(x, y, z), b.moments(x, y, z));
                        // tolerance: exact (bitwise) equality
                        assert!(
                            ma.rho.to_bits() == mb.rho.to_bits()
                                && (0..3).all(|c| ma.u[c].to_bits() == mb.u[c].to_bits()),
                            "scene {k} step {t} ({x},{y},{z}): 1 thread {ma:?} vs 2 threads {mb:?} (must be bitwise equal)"
                        );
                    }
                }
            }
        }
        assert_eq!(
            a.total_mass().to_bits(),
            b.total_mass().to_bits(),
            "scene {k}: total mass"
        );
    }
}
