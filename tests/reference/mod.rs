//! The naive f64 reference LBM the engine is compared against (see
//! `tests/lbm_reference.rs`): textbook D3Q19, one array of populations per
//! cell, collide then pull-stream into a second array, periodic axes by
//! modulo, half-way bounce-back at walls. It shares nothing with the engine
//! but its public configuration types.
#![allow(dead_code)]

use detailflow::lbm::{Face, ForcingScheme, LbmConfig, Model};
// ---------------------------------------------------------------------------
// Deterministic pseudo-random numbers and smooth random fields
// ---------------------------------------------------------------------------

/// 64-bit linear congruential generator (Knuth's MMIX constants).
pub struct Lcg(pub u64);

impl Lcg {
    pub fn new(seed: u64) -> Self {
        let mut g = Lcg(seed ^ 0x9E37_79B9_7F4A_7C15);
        g.next_u64();
        g
    }

    pub fn next_u64(&mut self) -> u64 {
        self.0 = self
            .0
            .wrapping_mul(6364136223846793005)
            .wrapping_add(1442695040888963407);
        self.0
    }

    /// Uniform in [0, 1).
    pub fn unit(&mut self) -> f64 {
        (self.next_u64() >> 11) as f64 / (1u64 << 53) as f64
    }

    /// Uniform in [a, b).
    pub fn range(&mut self, a: f64, b: f64) -> f64 {
        a + (b - a) * self.unit()
    }

    /// Uniform integer in 0..n.
    pub fn below(&mut self, n: u64) -> u64 {
        (self.next_u64() >> 33) % n
    }
}

/// A sum of a few low Fourier modes, periodic over the box: smooth on every
/// lattice, with `|value| ≤ amp` everywhere.
pub struct SmoothField {
    /// (wave numbers, phase, amplitude)
    pub modes: Vec<([f64; 3], f64, f64)>,
}

impl SmoothField {
    pub fn new(rng: &mut Lcg, amp: f64) -> Self {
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

    pub fn at(&self, p: [usize; 3], n: [usize; 3]) -> f64 {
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
pub struct InitState {
    pub n: [usize; 3],
    pub cells: Vec<(f32, [f32; 3])>,
}

impl InitState {
    /// ρ = 1, u = 0 everywhere.
    pub fn rest(n: [usize; 3]) -> Self {
        Self {
            n,
            cells: vec![(1.0, [0.0; 3]); n[0] * n[1] * n[2]],
        }
    }

    /// Smooth random field with |ρ − 1| ≤ `rho_amp` and |u| ≤ `speed`.
    pub fn random(n: [usize; 3], seed: u64, rho_amp: f64, speed: f64) -> Self {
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

    pub fn get(&self, x: usize, y: usize, z: usize) -> (f32, [f32; 3]) {
        self.cells[x + self.n[0] * (y + self.n[1] * z)]
    }
}

// ---------------------------------------------------------------------------
// The reference
// ---------------------------------------------------------------------------

/// D3Q19 built from scratch: every c ∈ {−1, 0, 1}³ with |c|² ≤ 2, weights
/// 1/3, 1/18, 1/36 by |c|², and the opposite of each direction by search.
pub struct VelocitySet {
    pub c: Vec<[i32; 3]>,
    pub w: Vec<f64>,
    pub opp: Vec<usize>,
}

impl VelocitySet {
    pub fn d3q19() -> Self {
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

    pub fn len(&self) -> usize {
        self.c.len()
    }

    pub fn dot(&self, i: usize, v: [f64; 3]) -> f64 {
        (0..3).map(|a| self.c[i][a] as f64 * v[a]).sum()
    }

    /// f_eq_i(ρ, u) = w_i ρ (1 + 3 c·u + 4.5 (c·u)² − 1.5 u²)
    pub fn feq(&self, i: usize, rho: f64, u: [f64; 3]) -> f64 {
        let cu = self.dot(i, u);
        let usq = u[0] * u[0] + u[1] * u[1] + u[2] * u[2];
        self.w[i] * rho * (1.0 + 3.0 * cu + 4.5 * cu * cu - 1.5 * usq)
    }
}

/// What a pull `x − c_i` finds.
#[derive(Clone, Copy, Debug)]
pub enum Source {
    Fluid(usize),
    Wall,
    MovingWall([f64; 3]),
}

/// Deliberately wrong forcing variants, used only to show that the
/// comparison is sensitive to the forcing term at the tested force levels.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum ForcingFault {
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

pub struct Reference {
    pub v: VelocitySet,
    /// `Some` only in the sensitivity test.
    pub fault: Option<ForcingFault>,
    pub n: [usize; 3],
    pub faces: [[Face; 2]; 3],
    pub solid: Vec<bool>,
    /// f[cell][i], plain (unshifted) populations.
    pub f: Vec<Vec<f64>>,
    pub omega_p: f64,
    pub omega_m: f64,
    pub trt: bool,
    pub guo: bool,
    pub force: [f64; 3],
}

impl Reference {
    pub fn new(cfg: &LbmConfig, obstacle: &dyn Fn(usize, usize, usize) -> bool, init: &InitState) -> Self {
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

    pub fn index(&self, x: usize, y: usize, z: usize) -> usize {
        x + self.n[0] * (y + self.n[1] * z)
    }

    /// Classify the (possibly out-of-box) lattice point `p`: periodic axes
    /// wrap; beyond non-periodic faces lies a wall whose velocity is the sum
    /// of the velocities of the faces it lies beyond (a still wall counts as
    /// zero), which keeps the moving-wall corrections of an edge cell's links
    /// cancelling in pairs.
    pub fn source(&self, p: [i64; 3]) -> Source {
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
    pub fn collide(&self, f: &[f64]) -> Vec<f64> {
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
    pub fn step(&mut self) {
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
    pub fn moments(&self, x: usize, y: usize, z: usize) -> (f64, [f64; 3]) {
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

    pub fn is_fluid(&self, x: usize, y: usize, z: usize) -> bool {
        !self.solid[self.index(x, y, z)]
    }
}

// ---------------------------------------------------------------------------
// Running a case
// ---------------------------------------------------------------------------
