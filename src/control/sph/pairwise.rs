//! [`SphMethod::Pairwise`](super::SphMethod::Pairwise): the reference the
//! binned path is tested against — per control particle through the SPH
//! grid, per fluid particle through a cell grid over the control particles.

use super::{take_gathered, Finish, SphControl};
use crate::control::bins::volume_ratio;
use crate::control::forces::Sums;
use crate::par::Par;
use crate::sph::{core, Grid, Kernel, PressureSolver, SphSolver};
use std::time::Instant;

impl SphControl {
    /// [`SphMethod::Pairwise`]; returns the high-pass energy and the controlled count.
    pub(super) fn update_pairwise<K: Kernel, P: PressureSolver>(
        &mut self,
        sph: &mut SphSolver<K, P>,
        par: &Par,
        fin: Finish,
        clock: Instant,
    ) -> (f64, usize) {
        let volume = sph.volume();
        let spacing = sph.config().spacing;
        if self.grids.len() != self.sets.len() {
            let (lo, hi) = sph.config().domain;
            self.grids = self
                .sets
                .iter()
                .map(|s| {
                    let h = s.kernel().radius();
                    Grid::new(lo.map(|c| c - h), hi.map(|c| c + h), h)
                })
                .collect();
        }
        let (mut covered, mut coverage) = (0usize, 0.0f64);
        // 2: gather through the SPH grid.
        for (s, set) in self.sets.iter_mut().enumerate() {
            if !self.active[s] {
                continue;
            }
            let k = *set.kernel();
            let p = sph.particles();
            let [px, py, pz] = p.positions();
            let (vx, vy, vz) = (p.plane(core::VX), p.plane(core::VY), p.plane(core::VZ));
            let (rho, rho0) = (p.plane(core::RHO), sph.config().rest_density);
            let grid = sph.grid();
            self.gathered.clear();
            self.gathered.resize(set.len(), [0.0; 4]);
            let (cx, cy, cz) = (&set.x, &set.y, &set.z);
            par.for_each_chunk_mut(&mut self.gathered, 256, |first, out| {
                for (j, o) in out.iter_mut().enumerate() {
                    let i = first + j;
                    let c = [cx[i], cy[i], cz[i]];
                    let mut acc = [0.0f32; 4];
                    grid.for_each_within(c, k.radius() + spacing, |e, _| {
                        let e = e as usize;
                        let d2 = (px[e] - c[0]).powi(2) + (py[e] - c[1]).powi(2) + (pz[e] - c[2]).powi(2);
                        // eq. 4's V_e = m/ρ_e
                        let w = volume * volume_ratio(rho[e], rho0) * k.w(d2);
                        if w > 0.0 {
                            acc[0] += w;
                            acc[1] += w * vx[e];
                            acc[2] += w * vy[e];
                            acc[3] += w * vz[e];
                        }
                    });
                    *o = acc;
                }
            });
            let (c, v) = take_gathered(set, &self.gathered);
            covered += c;
            coverage += v;
            // Control grid for the scatter: the particles that can reach the domain.
            let ins = &mut self.inside[s];
            ins.clear();
            for a in 0..3 {
                self.scratch[a].clear();
            }
            let (glo, ghi) = (self.grids[s].origin(), self.grids[s].hi());
            for i in 0..set.len() {
                let c = [set.x[i], set.y[i], set.z[i]];
                if (0..3).all(|a| c[a] >= glo[a] && c[a] < ghi[a]) {
                    ins.push(i as u32);
                    for a in 0..3 {
                        self.scratch[a].push(c[a]);
                    }
                }
            }
            let pos = [&self.scratch[0][..], &self.scratch[1][..], &self.scratch[2][..]];
            // Every position was checked against the box above.
            let _ = self.grids[s].build(pos, par);
        }
        self.record_coverage(covered, coverage);
        let gathered = clock.elapsed().as_secs_f64();
        // 3: scatter per fluid particle.
        let n = sph.particles().len();
        self.dv.clear();
        self.dv.resize(n, [0.0, 0.0, 0.0, -1.0]);
        {
            let p = sph.particles();
            let [px, py, pz] = p.positions();
            let (vx, vy, vz) = (p.plane(core::VX), p.plane(core::VY), p.plane(core::VZ));
            let mut dv = std::mem::take(&mut self.dv);
            let this = &*self;
            par.for_each_chunk_mut(&mut dv, 512, |first, out| {
                for (j, o) in out.iter_mut().enumerate() {
                    let e = first + j;
                    let x = [px[e], py[e], pz[e]];
                    let v_e = [vx[e], vy[e], vz[e]];
                    let r = fin.element(&this.forces, &this.active, v_e, |s| {
                        let set = &this.sets[s];
                        let k = *set.kernel();
                        let ins = &this.inside[s];
                        let mut sums = Sums::default();
                        if ins.is_empty() {
                            return sums;
                        }
                        this.grids[s].for_each_within(x, k.radius(), |q, d2| {
                            let i = ins[q as usize] as usize;
                            let w = set.volume() * set.influence[i] * k.w(d2);
                            sums.chi += w;
                            let r = [set.x[i] - x[0], set.y[i] - x[1], set.z[i] - x[2]];
                            let inv = if d2 > 0.0 { set.alpha[i] / d2.sqrt() } else { 0.0 };
                            for (a, (v, t)) in [(set.vx[i], set.tx[i]), (set.vy[i], set.ty[i]), (set.vz[i], set.tz[i])]
                                .into_iter()
                                .enumerate()
                            {
                                sums.v[a] += w * v;
                                sums.t[a] += w * t;
                                sums.a[a] += w * inv * r[a];
                            }
                        });
                        sums
                    });
                    if let Some((d, hp)) = r {
                        *o = [d[0], d[1], d[2], 0.5 * volume * hp];
                    }
                }
            });
            self.dv = dv;
        }
        let scattered = clock.elapsed().as_secs_f64();
        let p = sph.particles_mut();
        let mut energy = 0.0f64;
        let mut controlled = 0usize;
        for (a, plane) in [core::VX, core::VY, core::VZ].into_iter().enumerate() {
            let v = p.plane_mut(plane);
            for (v, d) in v.iter_mut().zip(&self.dv) {
                *v += d[a];
            }
        }
        for d in &self.dv {
            if d[3] >= 0.0 {
                energy += d[3] as f64;
                controlled += 1;
            }
        }
        let applied = clock.elapsed().as_secs_f64();
        let ps = &mut self.stats.phase_seconds;
        ps[1] += gathered;
        ps[2] += scattered - gathered;
        ps[3] += applied - scattered;
        (energy, controlled)
    }
}
