//! Non-pressure forces, the time step, XSPH and position integration.
//!
//! * Gravity `g` and, when `ν > 0`, the viscosity of Monaghan (1992, 2005)
//!   in the form SPlisHSPlasH calls "standard" (Müller 2003 §4.2 uses the
//!   Laplacian of its viscosity kernel instead; this form conserves linear
//!   and angular momentum with the kernel gradient we already store):
//!   `a_i = 2(d + 2) (ν/α) Σ_j V (v_ij · x_ij)/(|x_ij|² + 0.01 h²) ∇W_ij`,
//!   where `α` ([`viscosity_lattice_factor`], ≈ 0.70 for the cubic spline at
//!   h = 2d) corrects the factor 2(d + 2), exact only for the continuous
//!   kernel, to the particles' rest lattice.
//!   Walls are free-slip unless `ν_b > 0` (below).
//! * No-slip walls, when `ν_b > 0` ([`wall_friction`], taken implicitly after
//!   the kick): the same term against the static boundary samples,
//!   `a_i += 2(d + 2) (ν_b/α) Σ_b V_b (v_ib · x_ib)/(|x_ib|² + 0.01 h²) ∇W_ib`
//!   with the samples moving at the mirrored velocity `2 v_w − v_i` of Adami
//!   et al. 2012's no-slip condition, so `v_ib = 2 v_i` for walls at rest.
//!   It removes momentum along a wall and slows the flow next to it in a
//!   boundary layer (`tests/sph_wall_friction.rs`, Stokes' first problem:
//!   with `v_ib = v_i` instead, as SPlisHSPlasH's boundary viscosity, the
//!   first layer slid at 0.21 U against Stokes' 0.10 U).
//! * Time step (CFL): `dt = min(λ d / |v|_max, λ √(d / |a|_max))` with the
//!   particle spacing `d`, clamped to `[dt_min, dt_max]`; with viscosity
//!   `dt_max` is lowered to the explicit term's bound `d² α / (8 ν)`
//!   (`SphSolver::new` refuses a scene whose bound lies below `dt_min`).
//! * XSPH (Monaghan 1989), when `c > 0`: `v_i ← v_i + c Σ_j V (v_j − v_i) W_ij`.
//! * Symplectic Euler: `x ← x + dt v` after the pressure solve has corrected `v`.

use super::boundary::Boundary;
use super::kernels::Kernel;
use super::neighbours::NeighbourLists;
use super::particles::{core, Attr, Particles};
use super::shared::{for_chunks, put, Out, PerChunk};
use crate::par::Par;

/// The share `α` of `ν ∇²v` that the viscosity term gives on the particles'
/// rest lattice (spacing `d`, volume `V` each): for `v = (y²/2, 0, 0)` the
/// term's sum is `α ν` with `α = −5 V Σ_j y_ij² x_ij² g(r_ij)/(r_ij² + 0.01 h²)`,
/// `g = ∇W/r` (the odd part of `v_i − v_j` cancels on the lattice). The
/// factor 2(d + 2) makes `α = 1` for the continuous kernel; the sum over
/// the lattice falls short: `α` ≈ 0.70 for the cubic spline at h = 2d, and
/// the fluid would diffuse momentum at about `α ν` (`tests/sph_wall_friction.rs`,
/// Stokes' first problem). The solver therefore divides `ν` and `ν_b` by `α`
/// ([`super::SphSolver::viscosity_factor`]), so the fluid diffuses at the `ν`
/// the scene asks for.
pub fn viscosity_lattice_factor<K: Kernel>(k: &K, spacing: f32, volume: f32) -> f32 {
    let h = k.radius();
    let eps = (0.01 * h * h) as f64;
    let n = (h / spacing).ceil() as i32;
    let mut sum = 0.0f64;
    for i in -n..=n {
        for j in -n..=n {
            for l in -n..=n {
                let [x, y, z] = [i, j, l].map(|c| (c as f32 * spacing) as f64);
                let r2 = x * x + y * y + z * z;
                let r = r2.sqrt();
                if r == 0.0 || r >= h as f64 {
                    continue;
                }
                sum += y * y * x * x * k.grad_over_r(r as f32) as f64 / (r2 + eps);
            }
        }
    }
    (-5.0 * volume as f64 * sum) as f32
}

/// Non-pressure accelerations into `a`; returns `(max |a|², max |v|²)`.
pub fn non_pressure(
    p: &mut Particles,
    lists: &NeighbourLists,
    gravity: [f32; 3],
    viscosity: f32,
    volume: f32,
    radius: f32,
    par: &Par,
) -> (f32, f32) {
    let (c, _) = p.split_mut();
    let [x, y, z, vx, vy, vz, ax, ay, az, _rho] = c;
    let (x, y, z, vx, vy, vz) = (&*x, &*y, &*z, &*vx, &*vy, &*vz);
    let (oax, oay, oaz) = (Out::new(ax), Out::new(ay), Out::new(az));
    let mut amax = PerChunk::new(0.0f32);
    let mut vmax = PerChunk::new(0.0f32);
    let (oam, ovm) = (amax.out(), vmax.out());
    let visc = 10.0 * viscosity * volume;
    let eps = 0.01 * radius * radius;
    for_chunks(par, lists, |ci, ch| {
        // SAFETY: chunks cover disjoint particle ranges.
        let (ax, ay, az) = unsafe {
            (
                oax.range(ch.begin..ch.end),
                oay.range(ch.begin..ch.end),
                oaz.range(ch.begin..ch.end),
            )
        };
        let (mut am, mut vm) = (0.0f32, 0.0f32);
        for k in 0..ch.end - ch.begin {
            let i = ch.begin + k;
            let (mut a0, mut a1, mut a2) = (gravity[0], gravity[1], gravity[2]);
            if viscosity > 0.0 {
                let (mut s0, mut s1, mut s2) = (0.0f32, 0.0f32, 0.0f32);
                for q in ch.fluid(k) {
                    let j = ch.idx[q] as usize;
                    let (dx, dy, dz) = (x[i] - x[j], y[i] - y[j], z[i] - z[j]);
                    let vij = (vx[i] - vx[j]) * dx + (vy[i] - vy[j]) * dy + (vz[i] - vz[j]) * dz;
                    let f = vij / (dx * dx + dy * dy + dz * dz + eps);
                    s0 += f * ch.gx[q];
                    s1 += f * ch.gy[q];
                    s2 += f * ch.gz[q];
                }
                a0 += visc * s0;
                a1 += visc * s1;
                a2 += visc * s2;
            }
            ax[k] = a0;
            ay[k] = a1;
            az[k] = a2;
            am = am.max(a0 * a0 + a1 * a1 + a2 * a2);
            vm = vm.max(vx[i] * vx[i] + vy[i] * vy[i] + vz[i] * vz[i]);
        }
        put(&oam, ci, am);
        put(&ovm, ci, vm);
    });
    let nc = lists.chunks().len();
    let a2 = amax.values(nc).iter().copied().fold(0.0, f32::max);
    let v2 = vmax.values(nc).iter().copied().fold(0.0, f32::max);
    (a2, v2)
}

/// No-slip walls: the wall viscosity term (module docs) with kinematic
/// viscosity `nu_b`, each sample weighted by its share
/// ([`Boundary::set_friction`]), applied to the velocities after the kick.
/// The term is linear in the particle's own velocity, `a_i = −K_i v_i` with
/// `K_i = −2(d + 2) · 2 ν_b Σ_b s_b V_b g(r_ib) x_ib x_ibᵀ/(r_ib² + 0.01 h²)`
/// (symmetric, positive semi-definite: `g = ∇W/r ≤ 0`), so it is taken
/// implicitly, `v_i ← (I + dt K_i)⁻¹ v_i`: a wall slows a particle's motion
/// along it towards rest and never reverses it, whatever `ν_b dt/d²` (taken
/// explicitly, `ν_b` = 0.01 m²/s at d = 5 mm reversed the first layer's flow,
/// and 1 m²/s threw particles out of the domain within 101 steps).
pub fn wall_friction<K: Kernel>(
    p: &mut Particles,
    lists: &NeighbourLists,
    walls: &Boundary,
    k: &K,
    nu_b: f32,
    dt: f32,
    par: &Par,
) {
    let (c, _) = p.split_mut();
    let [x, y, z, vx, vy, vz, ..] = c;
    let (x, y, z) = (&*x, &*y, &*z);
    let (ovx, ovy, ovz) = (Out::new(vx), Out::new(vy), Out::new(vz));
    let [bx, by, bz] = walls.positions();
    let bv = walls.volumes();
    let share = walls.friction();
    let h = k.radius();
    let eps = 0.01 * h * h;
    // dt · 2(d + 2) ν_b, times 2 for v_ib = 2 v_i (mirrored wall velocity)
    let c = dt * 20.0 * nu_b;
    for_chunks(par, lists, |_, ch| {
        // SAFETY: chunks cover disjoint particle ranges.
        let (vx, vy, vz) = unsafe {
            (
                ovx.range(ch.begin..ch.end),
                ovy.range(ch.begin..ch.end),
                ovz.range(ch.begin..ch.end),
            )
        };
        for kk in 0..ch.end - ch.begin {
            let walls = ch.boundary(kk);
            if walls.is_empty() {
                continue;
            }
            let i = ch.begin + kk;
            // dt K, upper triangle: xx, xy, xz, yy, yz, zz
            let mut m = [0.0f32; 6];
            for q in walls {
                let b = ch.bidx[q] as usize;
                let (dx, dy, dz) = (x[i] - bx[b], y[i] - by[b], z[i] - bz[b]);
                let r2 = dx * dx + dy * dy + dz * dz;
                let mut w = -c * bv[b] * k.grad_over_r(r2.sqrt()) / (r2 + eps);
                if let Some(share) = share {
                    w *= share[b];
                }
                m[0] += w * dx * dx;
                m[1] += w * dx * dy;
                m[2] += w * dx * dz;
                m[3] += w * dy * dy;
                m[4] += w * dy * dz;
                m[5] += w * dz * dz;
            }
            let v = [vx[kk], vy[kk], vz[kk]];
            let out = solve_spd([1.0 + m[0], m[1], m[2], 1.0 + m[3], m[4], 1.0 + m[5]], v);
            (vx[kk], vy[kk], vz[kk]) = (out[0], out[1], out[2]);
        }
    });
}

/// `A⁻¹ b` for the symmetric 3 × 3 matrix `A` (upper triangle xx, xy, xz,
/// yy, yz, zz) of the form `I + K`, `K` positive semi-definite (so `det A ≥ 1`),
/// by the adjugate.
#[inline(always)]
fn solve_spd(a: [f32; 6], b: [f32; 3]) -> [f32; 3] {
    let [xx, xy, xz, yy, yz, zz] = a;
    let c = [
        yy * zz - yz * yz,
        xz * yz - xy * zz,
        xy * yz - xz * yy,
        xx * zz - xz * xz,
        xy * xz - xx * yz,
        xx * yy - xy * xy,
    ];
    let det = xx * c[0] + xy * c[1] + xz * c[2];
    [
        (c[0] * b[0] + c[1] * b[1] + c[2] * b[2]) / det,
        (c[1] * b[0] + c[3] * b[1] + c[4] * b[2]) / det,
        (c[2] * b[0] + c[4] * b[1] + c[5] * b[2]) / det,
    ]
}

/// CFL time step from the largest speed and acceleration, clamped.
pub fn cfl_dt(cfl: f32, spacing: f32, v2max: f32, a2max: f32, dt_min: f32, dt_max: f32) -> f32 {
    let mut dt = dt_max;
    let v = v2max.sqrt();
    if v > 0.0 {
        dt = dt.min(cfl * spacing / v);
    }
    let a = a2max.sqrt();
    if a > 0.0 {
        dt = dt.min(cfl * (spacing / a).sqrt());
    }
    dt.max(dt_min)
}

/// `v ← v + dt a`.
pub fn kick(p: &mut Particles, dt: f32, par: &Par) {
    let (c, _) = p.split_mut();
    let [_, _, _, vx, vy, vz, ax, ay, az, _] = c;
    let chunk = 8192;
    for (v, a) in [(vx, &*ax), (vy, &*ay), (vz, &*az)] {
        let ov = Out::new(v);
        let n = a.len();
        par.for_each(n.div_ceil(chunk), |c| {
            let r = c * chunk..((c + 1) * chunk).min(n);
            // SAFETY: disjoint ranges per work item.
            let v = unsafe { ov.range(r.clone()) };
            for (v, a) in v.iter_mut().zip(&a[r]) {
                *v += dt * a;
            }
        });
    }
}

/// `x ← x + dt v`.
pub fn drift(p: &mut Particles, dt: f32, par: &Par) {
    let (c, _) = p.split_mut();
    let [x, y, z, vx, vy, vz, ..] = c;
    let chunk = 8192;
    for (x, v) in [(x, &*vx), (y, &*vy), (z, &*vz)] {
        let ox = Out::new(x);
        let n = v.len();
        par.for_each(n.div_ceil(chunk), |c| {
            let r = c * chunk..((c + 1) * chunk).min(n);
            // SAFETY: disjoint ranges per work item.
            let x = unsafe { ox.range(r.clone()) };
            for (x, v) in x.iter_mut().zip(&v[r]) {
                *x += dt * v;
            }
        });
    }
}

/// XSPH velocity smoothing with strength `c` (needs the `Xsph*` attributes).
pub fn xsph<K: Kernel>(p: &mut Particles, lists: &NeighbourLists, k: &K, c: f32, volume: f32, par: &Par) {
    {
        let (core, extra) = p.split_mut();
        let [x, y, z, vx, vy, vz, ..] = core;
        let (x, y, z, vx, vy, vz) = (&*x, &*y, &*z, &*vx, &*vy, &*vz);
        let mut extra = extra;
        let [ox, oy, oz] = [Attr::XsphX, Attr::XsphY, Attr::XsphZ]
            .map(|a| Out::new(extra[a as usize].take().expect("XSPH attributes allocated")));
        for_chunks(par, lists, |_, ch| {
            // SAFETY: chunks cover disjoint particle ranges.
            let (dx, dy, dz) = unsafe {
                (
                    ox.range(ch.begin..ch.end),
                    oy.range(ch.begin..ch.end),
                    oz.range(ch.begin..ch.end),
                )
            };
            for kk in 0..ch.end - ch.begin {
                let i = ch.begin + kk;
                let (mut s0, mut s1, mut s2) = (0.0f32, 0.0f32, 0.0f32);
                for q in ch.fluid(kk) {
                    let j = ch.idx[q] as usize;
                    let (ex, ey, ez) = (x[i] - x[j], y[i] - y[j], z[i] - z[j]);
                    let w = k.w((ex * ex + ey * ey + ez * ez).sqrt());
                    s0 += w * (vx[j] - vx[i]);
                    s1 += w * (vy[j] - vy[i]);
                    s2 += w * (vz[j] - vz[i]);
                }
                dx[kk] = c * volume * s0;
                dy[kk] = c * volume * s1;
                dz[kk] = c * volume * s2;
            }
        });
    }
    let (core, extra) = p.split_mut();
    for (v, d) in [
        (core::VX, Attr::XsphX),
        (core::VY, Attr::XsphY),
        (core::VZ, Attr::XsphZ),
    ] {
        let d = extra[d as usize].as_deref().expect("XSPH attributes allocated");
        for (v, d) in core[v].iter_mut().zip(d) {
            *v += d;
        }
    }
}
