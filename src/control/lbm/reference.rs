//! The brute-force twin of the lattice raster: the control forces written
//! straight from eqs. 4–9 over every cell and every particle, which the
//! raster with its early rejects must reproduce (`tests/control_lbm.rs`).

use super::LbmControl;
use crate::control::forces::{element_change, Combined, SetForce, Sums};
use crate::lbm::LbmSolver;

impl LbmControl {
    /// The same forces by brute force over every cell and every particle
    /// (`O(cells × particles)`), written straight from eqs. 4–9: the
    /// reference the raster is tested against. Returns the force planes over
    /// the interior (x fastest) and leaves the solver untouched.
    pub fn reference_forces(&mut self, lbm: &LbmSolver) -> [Vec<f32>; 3] {
        let t = lbm.time() as f64;
        let [nx, ny, nz] = self.size;
        let n = nx * ny * nz;
        let mut u = [vec![0.0f32; n], vec![0.0f32; n], vec![0.0f32; n]];
        let mut fill = vec![0.0f32; n];
        let mut rho = vec![1.0f32; n];
        for z in 0..nz {
            for y in 0..ny {
                lbm.visit_row(0, nx, y, z, |x, _, r, v, f| {
                    let c = x + nx * (y + ny * z);
                    for a in 0..3 {
                        u[a][c] = v[a];
                    }
                    fill[c] = f;
                    if f > 0.0 {
                        rho[c] = r;
                    }
                });
            }
        }
        let centre = |c: usize| {
            [
                (c % nx) as f32 + 0.5,
                ((c / nx) % ny) as f32 + 0.5,
                (c / (nx * ny)) as f32 + 0.5,
            ]
        };
        let span = self.config.interval as f32;
        let mut comb = vec![Combined::default(); n];
        let mut chi_att = vec![0.0f32; n];
        for set in &mut self.sets {
            if !set.evaluate(t) {
                continue;
            }
            let k = *set.kernel();
            for i in 0..set.len() {
                let p = [set.x[i], set.y[i], set.z[i]];
                let (mut sw, mut su) = (0.0f64, [0.0f64; 3]);
                for c in 0..n {
                    let x = centre(c);
                    let d2 = (0..3).map(|a| (x[a] - p[a]).powi(2)).sum::<f32>();
                    let w = (k.w(d2) * fill[c]) as f64;
                    sw += w;
                    for a in 0..3 {
                        su[a] += w * u[a][c] as f64;
                    }
                }
                set.alpha[i] = 1.0 - (sw as f32).min(1.0);
                let tv = if sw > 0.0 {
                    su.map(|s| (s / sw) as f32)
                } else {
                    [set.vx[i], set.vy[i], set.vz[i]]
                };
                (set.tx[i], set.ty[i], set.tz[i]) = (tv[0], tv[1], tv[2]);
            }
            let force = SetForce {
                w_a: set.params.w_a * set.strength(),
                w_v: set.params.w_v * set.strength(),
            };
            for c in 0..n {
                let x = centre(c);
                let mut s = Sums::default();
                for i in 0..set.len() {
                    let p = [set.x[i], set.y[i], set.z[i]];
                    let r = [p[0] - x[0], p[1] - x[1], p[2] - x[2]];
                    let d2 = r[0] * r[0] + r[1] * r[1] + r[2] * r[2];
                    let w = set.volume() * set.influence[i] * k.w(d2);
                    if w == 0.0 {
                        continue;
                    }
                    s.chi += w;
                    let (v, tv) = ([set.vx[i], set.vy[i], set.vz[i]], [set.tx[i], set.ty[i], set.tz[i]]);
                    for a in 0..3 {
                        s.v[a] += w * v[a];
                        s.t[a] += w * tv[a];
                        if d2 > 0.0 {
                            s.a[a] += w * set.alpha[i] * r[a] / d2.sqrt();
                        }
                    }
                }
                if s.chi > 0.0 && fill[c] > 0.0 {
                    let v_e = [u[0][c], u[1][c], u[2][c]];
                    comb[c].add(&element_change(
                        &s,
                        v_e,
                        self.config.mode,
                        force,
                        span,
                        self.config.attraction_speed,
                    ));
                    if force.w_a > 0.0 {
                        chi_att[c] += s.chi;
                    }
                }
            }
        }
        let g = self.gravity;
        let mut out = [vec![0.0f32; n], vec![0.0f32; n], vec![0.0f32; n]];
        for c in 0..n {
            let total = comb[c].total();
            let keep = if self.config.fades_gravity() {
                1.0 - chi_att[c].min(1.0)
            } else {
                1.0
            };
            for a in 0..3 {
                out[a][c] = rho[c] * total[a] / span + g[a] * keep;
            }
        }
        out
    }
}
