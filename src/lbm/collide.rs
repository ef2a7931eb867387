//! Collision kernels: BGK and TRT, optionally with Smagorinsky LES, with a
//! body force entering as a shift of the equilibrium velocity (paper eq. 8)
//! or through Guo's forcing term.
//!
//! The kernels act on one *run* of consecutive fluid cells. They take the 19
//! direction planes as 19 disjoint mutable slices of equal length and relax
//! each cell in place; which slice holds which population depends on the
//! AA-pattern parity (see [`super::stream`]):
//!
//! * even step: `f_i = f[i][k]`, and the post-collision `f*_i` goes to `f[opp(i)][k]`;
//! * odd step:  `f_i = f[opp(i)][k]`, and `f*_i` goes to `f[i][k]`.
//!
//! Populations are stored shifted by their weight, `g_i = f_i − w_i`
//! (density 1 at rest maps to zero), which keeps f32 round-off relative to the
//! deviation from rest rather than to the rest state itself.
//!
//! ## Equations
//! * Equilibrium, paper eq. (2): `f_eq_i(ρ,u) = w_i [ρ + ρ(3 c_i·u + 9/2 (c_i·u)² − 3/2 u²)]`
//!   (the incompressible form of the paper replaces the leading `ρ` factors of
//!   the velocity terms by 1; we keep the standard compressible form).
//! * BGK, paper eq. (3): `f*_i = f_i − ω (f_i − f_eq_i)`.
//! * TRT: the pair sums relax with `ω⁺ = ω`, the pair differences with
//!   `ω⁻`, chosen so that `Λ = (1/ω⁺ − ½)(1/ω⁻ − ½)` (3/16 by default puts a
//!   bounce-back wall exactly half-way between nodes).
//! * Smagorinsky LES: `τ = ½ (τ₀ + √(τ₀² + 18√2 C_s² |Π_neq| / ρ))` with the
//!   non-equilibrium momentum flux `Π_neq = Σ c c f − (ρ c_s² I + ρ u u)`.
//! * Velocity shift (paper eq. 8): the equilibrium is taken at
//!   `u' = u + F Δt / (ω⁻ ρ)`. The paper integrates the force over one time
//!   step; because the collision only relaxes a fraction `ω⁻` of the way to
//!   `f_eq(u')`, integrating over `Δt/ω⁻` makes the momentum gained per step
//!   exactly `F Δt` (Shan & Chen 1993). For `ω = 1` both are the same.
//! * Guo forcing: equilibrium at `u = (j + F/2)/ρ` plus the source
//!   `(1 − ω/2) w_i [3 (c_i − u) + 9 (c_i·u) c_i]·F`, split into its
//!   symmetric and antisymmetric parts for TRT.
//!
//! Every kernel has a SIMD body ([`collide_run_simd`], generic over a pulp
//! [`Simd`]) and a plain scalar twin ([`collide_run_scalar`]) written
//! directly from the equations above; a test holds them equal.

use super::d3q19::{pair_dot, C, OPP, PAIRS, Q, W};
use pulp::Simd;

/// Relaxation model.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Model {
    /// Single relaxation time.
    Bgk,
    /// Two relaxation times with magic parameter `lambda` (Λ).
    Trt { lambda: f32 },
}

/// How a body force enters the collision.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum ForcingScheme {
    /// Shift of the equilibrium velocity, as the paper does (eq. 8).
    VelocityShift,
    /// Guo, Zheng & Shi 2002 source term.
    Guo,
}

/// Magic TRT parameter that places bounce-back walls exactly half-way.
pub const MAGIC_LAMBDA: f32 = 3.0 / 16.0;

/// Collision operator settings (lattice units).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Collision {
    /// Relaxation time τ = 3ν + ½ (ν in lattice units).
    pub tau: f32,
    pub model: Model,
    /// Smagorinsky constant C_s when LES is on.
    pub smagorinsky: Option<f32>,
    pub forcing: ForcingScheme,
}

impl Collision {
    /// BGK with relaxation time `tau`, no LES, velocity-shift forcing.
    pub fn bgk(tau: f32) -> Self {
        Self {
            tau,
            model: Model::Bgk,
            smagorinsky: None,
            forcing: ForcingScheme::VelocityShift,
        }
    }

    /// TRT with the magic parameter Λ = 3/16.
    pub fn trt(tau: f32) -> Self {
        Self {
            model: Model::Trt { lambda: MAGIC_LAMBDA },
            ..Self::bgk(tau)
        }
    }

    /// Turn Smagorinsky LES on with constant `cs`.
    pub fn with_les(self, cs: f32) -> Self {
        Self {
            smagorinsky: Some(cs),
            ..self
        }
    }

    /// Choose the forcing scheme.
    pub fn with_forcing(self, forcing: ForcingScheme) -> Self {
        Self { forcing, ..self }
    }

    /// Kinematic viscosity in lattice units, ν = (τ − ½)/3.
    pub fn viscosity(&self) -> f32 {
        (self.tau - 0.5) / 3.0
    }

    /// The constants the kernels read.
    pub fn params(&self) -> KernelParams {
        let omega_p = 1.0 / self.tau;
        let (trt, lambda) = match self.model {
            Model::Bgk => (false, 0.0),
            Model::Trt { lambda } => (true, lambda),
        };
        let omega_m = if trt {
            trt_omega_minus(self.tau, lambda)
        } else {
            omega_p
        };
        let cs = self.smagorinsky.unwrap_or(0.0);
        KernelParams {
            omega_p,
            omega_m,
            tau0: self.tau,
            les_c: 18.0 * std::f32::consts::SQRT_2 * cs * cs,
            lambda,
            trt,
            les: self.smagorinsky.is_some(),
            guo: self.forcing == ForcingScheme::Guo,
        }
    }
}

/// ω⁻ for TRT from τ⁺ and Λ.
#[inline(always)]
pub fn trt_omega_minus(tau: f32, lambda: f32) -> f32 {
    1.0 / (0.5 + lambda / (tau - 0.5))
}

/// Constants of one kernel call, derived from [`Collision`].
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct KernelParams {
    pub omega_p: f32,
    pub omega_m: f32,
    pub tau0: f32,
    /// `18 √2 C_s²`.
    pub les_c: f32,
    pub lambda: f32,
    pub trt: bool,
    pub les: bool,
    pub guo: bool,
}

/// Body force per cell, lattice units.
#[derive(Clone, Copy, Debug)]
pub enum Force<'a> {
    None,
    /// The same force in every cell (gravity).
    Uniform([f32; 3]),
    /// One force per cell of the run (control forces), one slice per component.
    Field([&'a [f32]; 3]),
}

/// Const-generic tags for [`Force`], so a scene without a force field carries
/// no force loads or branches in its inner loop.
pub mod force_kind {
    pub const NONE: u8 = 0;
    pub const UNIFORM: u8 = 1;
    pub const FIELD: u8 = 2;
}

impl Force<'_> {
    /// The matching [`force_kind`] tag.
    pub fn kind(&self) -> u8 {
        match self {
            Force::None => force_kind::NONE,
            Force::Uniform(_) => force_kind::UNIFORM,
            Force::Field(_) => force_kind::FIELD,
        }
    }
}

/// Relax one run, dispatching to the best SIMD level of this machine.
///
/// Convenience for callers with a single run; the streaming sweep dispatches
/// once per chunk of runs and calls [`collide_run_simd`] directly.
pub fn collide_run<const ODD: bool>(f: &mut [&mut [f32]; Q], force: Force<'_>, k: &KernelParams) {
    struct Op<'a, 'b, 'c, const ODD: bool> {
        f: &'a mut [&'b mut [f32]; Q],
        force: Force<'c>,
        k: &'a KernelParams,
    }
    impl<const ODD: bool> pulp::WithSimd for Op<'_, '_, '_, ODD> {
        type Output = ();
        #[inline(always)]
        fn with_simd<S: Simd>(self, simd: S) {
            match self.force.kind() {
                force_kind::NONE => collide_run_simd::<S, ODD, { force_kind::NONE }>(simd, self.f, self.force, self.k),
                force_kind::UNIFORM => {
                    collide_run_simd::<S, ODD, { force_kind::UNIFORM }>(simd, self.f, self.force, self.k)
                }
                _ => collide_run_simd::<S, ODD, { force_kind::FIELD }>(simd, self.f, self.force, self.k),
            }
        }
    }
    pulp::Arch::new().dispatch(Op::<ODD> { f, force, k });
}

/// SIMD body: relaxes `f[*].len()` cells, full vectors and then the
/// remainder (fewer cells than lanes) with partial loads and stores.
///
/// `FORCE` must equal `force.kind()`.
#[inline(always)]
pub fn collide_run_simd<S: Simd, const ODD: bool, const FORCE: u8>(
    simd: S,
    f: &mut [&mut [f32]; Q],
    force: Force<'_>,
    k: &KernelParams,
) {
    collide_run_impl::<S, ODD, FORCE, false>(simd, f, force, k, &mut [&mut [], &mut [], &mut [], &mut []]);
}

/// [`collide_run_simd`] that also writes the moments each cell collided with:
/// `m = [ρ, u_x, u_y, u_z]`, one slice of the run's length each, with the
/// velocity `u = (j + F/2) / ρ` of [`super::LbmSolver::visit_row`] (whatever
/// the forcing scheme). The populations are relaxed exactly as without it.
#[inline(always)]
pub fn collide_run_simd_moments<S: Simd, const ODD: bool, const FORCE: u8>(
    simd: S,
    f: &mut [&mut [f32]; Q],
    force: Force<'_>,
    k: &KernelParams,
    m: &mut [&mut [f32]; 4],
) {
    collide_run_impl::<S, ODD, FORCE, true>(simd, f, force, k, m);
}

/// The moments written by [`collide_run_simd_moments`] for one vector of
/// cells: `ρ` and `(j + F/2) / ρ`.
#[inline(always)]
fn moments_of<S: Simd>(simd: S, rj: [S::f32s; 4], force: (S::f32s, S::f32s, S::f32s)) -> [S::f32s; 4] {
    let half = simd.splat_f32s(0.5);
    let [rho, jx, jy, jz] = rj;
    let u = |j, f| simd.div_f32s(simd.mul_add_f32s(half, f, j), rho);
    [rho, u(jx, force.0), u(jy, force.1), u(jz, force.2)]
}

#[inline(always)]
fn collide_run_impl<S: Simd, const ODD: bool, const FORCE: u8, const MOMENTS: bool>(
    simd: S,
    f: &mut [&mut [f32]; Q],
    force: Force<'_>,
    k: &KernelParams,
    m: &mut [&mut [f32]; 4],
) {
    debug_assert_eq!(FORCE, force.kind());
    debug_assert!(!MOMENTS || m.iter().all(|s| s.len() == f[0].len()));
    let n = f[0].len();
    debug_assert!(f.iter().all(|s| s.len() == n));
    let lanes = S::F32_LANES;
    let nb = n / lanes;

    let (fxh, fyh, fzh): (&[S::f32s], &[S::f32s], &[S::f32s]) = match force {
        Force::Field([x, y, z]) => (S::as_simd_f32s(x).0, S::as_simd_f32s(y).0, S::as_simd_f32s(z).0),
        _ => (&[], &[], &[]),
    };
    let uniform = match force {
        Force::Uniform(g) => g,
        _ => [0.0; 3],
    };

    {
        // Raw row pointers: every head holds exactly `nb` vectors, so the
        // accesses below need no per-plane bounds checks.
        let heads: [*mut S::f32s; Q] = f.each_mut().map(|s| {
            let h = S::as_mut_simd_f32s(s).0;
            debug_assert_eq!(h.len(), nb);
            h.as_mut_ptr()
        });
        let zero = simd.splat_f32s(0.0);
        let force_at = |b: usize| match FORCE {
            force_kind::UNIFORM => (
                simd.splat_f32s(uniform[0]),
                simd.splat_f32s(uniform[1]),
                simd.splat_f32s(uniform[2]),
            ),
            force_kind::FIELD => (fxh[b], fyh[b], fzh[b]),
            _ => (zero, zero, zero),
        };
        for b in 0..nb {
            // SAFETY: b < nb and each head holds nb vectors (see above); the 19
            // heads come from 19 disjoint slices.
            let v: [S::f32s; Q] = core::array::from_fn(|p| unsafe { *heads[p].add(b) });
            let fb = force_at(b);
            let (out, rj) = collide_vector::<S, ODD, FORCE>(simd, k, v, fb);
            for (p, o) in out.into_iter().enumerate() {
                // SAFETY: as for the loads.
                unsafe { *heads[p].add(b) = o };
            }
            if MOMENTS {
                for (s, v) in m.iter_mut().zip(moments_of(simd, rj, fb)) {
                    S::as_mut_simd_f32s(s).0[b] = v;
                }
            }
        }
    }

    // The remainder (< one vector) through masked loads and stores: the
    // masked-off lanes read as zeros (a cell at rest) and are never written.
    // The mask is built as a plain mask (`MemMask::new`), so pulp emits the
    // masked instructions inline (AVX-512 `vmovups` with a mask register, AVX2
    // `vmaskmovps`) instead of the indirect call per load and store that its
    // `mask_between` masks carry. Each lane computes exactly what a full
    // vector computes for it, so results do not depend on where a run ends.
    let done = nb * lanes;
    if done < n {
        let rem = (n - done) as u32;
        let mask = pulp::MemMask::new(simd.mask_between_m32s(0, rem).mask());
        // SAFETY: lanes 0..rem address `done..n` of each slice; masked-off
        // lanes are neither read nor written.
        let load = |s: &[f32]| unsafe { simd.mask_load_ptr_f32s(mask, s.as_ptr().add(done)) };
        let v: [S::f32s; Q] = core::array::from_fn(|p| load(&*f[p]));
        let zero = simd.splat_f32s(0.0);
        let force = match force {
            Force::Uniform(g) => (simd.splat_f32s(g[0]), simd.splat_f32s(g[1]), simd.splat_f32s(g[2])),
            Force::Field([x, y, z]) => (load(x), load(y), load(z)),
            Force::None => (zero, zero, zero),
        };
        let (out, rj) = collide_vector::<S, ODD, FORCE>(simd, k, v, force);
        for (p, o) in out.into_iter().enumerate() {
            // SAFETY: as for the loads.
            unsafe { simd.mask_store_ptr_f32s(mask, f[p].as_mut_ptr().add(done), o) };
        }
        if MOMENTS {
            for (s, v) in m.iter_mut().zip(moments_of(simd, rj, force)) {
                // SAFETY: each moment slice has the run's length (checked above).
                unsafe { simd.mask_store_ptr_f32s(mask, s.as_mut_ptr().add(done), v) };
            }
        }
    }
}

/// The collision of one vector of cells: `v[p]` is what slot `p` holds,
/// `force` the body force per lane; returns what each slot must hold after,
/// and the cells' `[ρ, j_x, j_y, j_z]` before the collision.
#[inline(always)]
fn collide_vector<S: Simd, const ODD: bool, const FORCE: u8>(
    simd: S,
    k: &KernelParams,
    v: [S::f32s; Q],
    force: (S::f32s, S::f32s, S::f32s),
) -> ([S::f32s; Q], [S::f32s; 4]) {
    let add = |a, b| simd.add_f32s(a, b);
    let sub = |a, b| simd.sub_f32s(a, b);
    let mul = |a, b| simd.mul_f32s(a, b);
    let fma = |a, b, c| simd.mul_add_f32s(a, b, c);
    let splat = |x: f32| simd.splat_f32s(x);
    let one = splat(1.0);
    let half = splat(0.5);
    let third = splat(1.0 / 3.0);
    let omega_p0 = splat(k.omega_p);
    let omega_m0 = splat(k.omega_m);
    let fi: [S::f32s; Q] = if ODD { core::array::from_fn(|i| v[OPP[i]]) } else { v };

    let mut s = [splat(0.0); PAIRS];
    let mut d = [splat(0.0); PAIRS];
    for p in 0..PAIRS {
        s[p] = add(fi[2 * p + 1], fi[2 * p + 2]);
        d[p] = sub(fi[2 * p + 1], fi[2 * p + 2]);
    }
    // ρ' = ρ − 1 (shifted storage)
    let rho_p = add(
        add(add(fi[0], s[0]), add(s[1], s[2])),
        add(add(add(s[3], s[4]), add(s[5], s[6])), add(s[7], s[8])),
    );
    let rho = add(one, rho_p);
    let inv_rho = simd.div_f32s(one, rho);
    let jx = add(add(d[0], d[3]), add(add(d[4], d[5]), d[6]));
    let jy = add(add(d[1], d[3]), add(sub(d[7], d[4]), d[8]));
    let jz = add(add(d[2], d[5]), sub(sub(d[7], d[6]), d[8]));
    let mut ux = mul(jx, inv_rho);
    let mut uy = mul(jy, inv_rho);
    let mut uz = mul(jz, inv_rho);

    let (fx, fy, fz) = force;
    if FORCE != force_kind::NONE && k.guo {
        let hr = mul(half, inv_rho);
        ux = fma(fx, hr, ux);
        uy = fma(fy, hr, uy);
        uz = fma(fz, hr, uz);
    }

    let (omega_p, omega_m) = if k.les {
        let rux = mul(rho, ux);
        let ruy = mul(rho, uy);
        let ruz = mul(rho, uz);
        let iso = mul(rho_p, third);
        let pxx = sub(add(add(s[0], s[3]), add(add(s[4], s[5]), s[6])), fma(rux, ux, iso));
        let pyy = sub(add(add(s[1], s[3]), add(add(s[4], s[7]), s[8])), fma(ruy, uy, iso));
        let pzz = sub(add(add(s[2], s[5]), add(add(s[6], s[7]), s[8])), fma(ruz, uz, iso));
        let pxy = sub(sub(s[3], s[4]), mul(rux, uy));
        let pxz = sub(sub(s[5], s[6]), mul(rux, uz));
        let pyz = sub(sub(s[7], s[8]), mul(ruy, uz));
        let off = fma(pxy, pxy, fma(pxz, pxz, mul(pyz, pyz)));
        let q2 = fma(pxx, pxx, fma(pyy, pyy, fma(pzz, pzz, add(off, off))));
        let q = simd.sqrt_f32s(q2);
        let tau0 = splat(k.tau0);
        let tau = mul(
            half,
            add(
                tau0,
                simd.sqrt_f32s(fma(mul(splat(k.les_c), q), inv_rho, mul(tau0, tau0))),
            ),
        );
        let op = simd.div_f32s(one, tau);
        let om = if k.trt {
            simd.div_f32s(one, add(half, simd.div_f32s(splat(k.lambda), sub(tau, half))))
        } else {
            op
        };
        (op, om)
    } else {
        (omega_p0, omega_m0)
    };

    if FORCE != force_kind::NONE && !k.guo {
        let sr = simd.div_f32s(inv_rho, omega_m);
        ux = fma(fx, sr, ux);
        uy = fma(fy, sr, uy);
        uz = fma(fz, sr, uz);
    }

    let usq = fma(ux, ux, fma(uy, uy, mul(uz, uz)));
    // base = ρ' − 3/2 ρ u²
    let base = sub(rho_p, mul(splat(1.5), mul(rho, usq)));
    let rho45 = mul(splat(4.5), rho);
    let rho3 = mul(splat(3.0), rho);
    let hp_w = mul(half, omega_p);
    let hm_w = mul(half, omega_m);

    let (gp, gm, uf) = if FORCE != force_kind::NONE && k.guo {
        let uf = fma(ux, fx, fma(uy, fy, mul(uz, fz)));
        (sub(one, hp_w), sub(one, hm_w), uf)
    } else {
        (splat(0.0), splat(0.0), splat(0.0))
    };

    // Post-collision values from pair sums s and differences d:
    // f*_i = P + M, f*_ī = P − M with
    // P = ½(1−ω⁺) s + ω⁺ w (ρ' − 3/2 ρu² + 9/2 ρ (c·u)²),  M = ½(1−ω⁻) d + 3 ω⁻ w ρ (c·u).
    let hp1 = sub(half, hp_w);
    let hm1 = sub(half, hm_w);
    let w0 = splat(W[0]);
    let ws = splat(W[1]);
    let wd = splat(W[7]);
    let opw = [mul(omega_p, ws), mul(omega_p, wd)];
    let om3r = mul(omega_m, rho3);
    let omw = [mul(om3r, ws), mul(om3r, wd)];
    let mut o0 = fma(sub(one, omega_p), fi[0], mul(mul(omega_p, w0), base));
    if FORCE != force_kind::NONE && k.guo {
        o0 = fma(gp, mul(w0, mul(splat(-3.0), uf)), o0);
    }
    let mut out = [splat(0.0); Q];
    let mut store = |i: usize, x: S::f32s| out[if ODD { i } else { OPP[i] }] = x;
    store(0, o0);
    for p in 0..PAIRS {
        let i = 2 * p + 1;
        let class = usize::from(p >= 3);
        let cu = pair_dot(p, ux, uy, uz, add, sub);
        let pe = mul(opw[class], fma(mul(rho45, cu), cu, base));
        let me = mul(omw[class], cu);
        let mut pp = fma(hp1, s[p], pe);
        let mut mm = fma(hm1, d[p], me);
        if FORCE != force_kind::NONE && k.guo {
            let w = if class == 0 { ws } else { wd };
            let cf = pair_dot(p, fx, fy, fz, add, sub);
            // S⁺ = w (9 cu cF − 3 u·F), S⁻ = 3 w cF
            let sp = mul(w, sub(mul(splat(9.0), mul(cu, cf)), mul(splat(3.0), uf)));
            pp = fma(gp, sp, pp);
            mm = fma(gm, mul(w, mul(splat(3.0), cf)), mm);
        }
        store(i, add(pp, mm));
        store(i + 1, sub(pp, mm));
    }
    (out, [rho, jx, jy, jz])
}

/// Scalar twin of [`collide_run_simd`], written directly from the equations
/// in the module docs (full 19-direction equilibrium, TRT from pair means).
pub fn collide_run_scalar<const ODD: bool>(f: &mut [&mut [f32]; Q], force: Force<'_>, k: &KernelParams) {
    let n = f[0].len();
    for cell in 0..n {
        let fi: [f32; Q] = core::array::from_fn(|i| if ODD { f[OPP[i]][cell] } else { f[i][cell] });
        let rho_p: f32 = fi.iter().sum();
        let rho = 1.0 + rho_p;
        let mut j = [0.0f32; 3];
        for i in 0..Q {
            for a in 0..3 {
                j[a] += C[i][a] as f32 * fi[i];
            }
        }
        let mut u = j.map(|x| x / rho);
        let fv = match force {
            Force::None => [0.0; 3],
            Force::Uniform(g) => g,
            Force::Field([x, y, z]) => [x[cell], y[cell], z[cell]],
        };
        let has_force = !matches!(force, Force::None);
        if has_force && k.guo {
            for a in 0..3 {
                u[a] += 0.5 * fv[a] / rho;
            }
        }
        let (omega_p, omega_m) = if k.les {
            let mut pi = [[0.0f32; 3]; 3];
            for i in 0..Q {
                for a in 0..3 {
                    for b in 0..3 {
                        pi[a][b] += (C[i][a] * C[i][b]) as f32 * fi[i];
                    }
                }
            }
            let mut q2 = 0.0;
            for a in 0..3 {
                for b in 0..3 {
                    let eq = if a == b { rho_p / 3.0 } else { 0.0 } + rho * u[a] * u[b];
                    let neq = pi[a][b] - eq;
                    q2 += neq * neq;
                }
            }
            let tau = 0.5 * (k.tau0 + (k.tau0 * k.tau0 + k.les_c * q2.sqrt() / rho).sqrt());
            let om = if k.trt {
                trt_omega_minus(tau, k.lambda)
            } else {
                1.0 / tau
            };
            (1.0 / tau, om)
        } else {
            (k.omega_p, k.omega_m)
        };
        if has_force && !k.guo {
            for a in 0..3 {
                u[a] += fv[a] / (omega_m * rho);
            }
        }
        let usq = u[0] * u[0] + u[1] * u[1] + u[2] * u[2];
        let uf = u[0] * fv[0] + u[1] * fv[1] + u[2] * fv[2];
        let cdot = |i: usize, v: [f32; 3]| C[i][0] as f32 * v[0] + C[i][1] as f32 * v[1] + C[i][2] as f32 * v[2];
        let geq: [f32; Q] = core::array::from_fn(|i| {
            let cu = cdot(i, u);
            W[i] * (rho_p + rho * (3.0 * cu + 4.5 * cu * cu - 1.5 * usq))
        });
        let src: [f32; Q] = core::array::from_fn(|i| {
            if has_force && k.guo {
                let cu = cdot(i, u);
                let cf = cdot(i, fv);
                W[i] * (3.0 * (cf - uf) + 9.0 * cu * cf)
            } else {
                0.0
            }
        });
        let out: [f32; Q] = core::array::from_fn(|i| {
            let o = OPP[i];
            let fp = 0.5 * (fi[i] + fi[o]);
            let fm = 0.5 * (fi[i] - fi[o]);
            let ep = 0.5 * (geq[i] + geq[o]);
            let em = 0.5 * (geq[i] - geq[o]);
            let sp = 0.5 * (src[i] + src[o]);
            let sm = 0.5 * (src[i] - src[o]);
            fi[i] - omega_p * (fp - ep) - omega_m * (fm - em) + (1.0 - 0.5 * omega_p) * sp + (1.0 - 0.5 * omega_m) * sm
        });
        for i in 0..Q {
            if ODD {
                f[i][cell] = out[i];
            } else {
                f[OPP[i]][cell] = out[i];
            }
        }
    }
}

#[cfg(test)]
#[path = "collide_tests.rs"]
mod tests;
