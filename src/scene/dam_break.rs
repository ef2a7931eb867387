//! Built-in dam break: a water column of width a and height 2a released in a
//! closed tank (Martin & Moyce 1952), on the free-surface LBM.

use crate::lbm::{
    Collision, Face, FreeSurfaceConfig, LatticeUnits, LbmConfig, LbmSolver, Limits, Phase, PhysicalParams,
};

/// Martin & Moyce 1952 (Fig. 3, n² = 2), as `a_inch,T,Z` rows; see `data/README.md`.
const MARTIN_MOYCE: &str = include_str!("../../data/martin_moyce_1952.csv");

/// The dam-break set-up in physical units.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct DamBreak {
    /// Cells across the column width a.
    pub resolution: usize,
    /// Column width a in m (2.25 in, Martin & Moyce's larger column).
    pub width: f64,
    /// Tank length and height in units of a.
    pub tank: [f64; 2],
    /// Tank depth (z) in cells; 1 gives a periodic 2D slab.
    pub depth: usize,
    /// Kinematic viscosity in m²/s (water).
    pub viscosity: f64,
    pub gravity: f64,
    /// Simulated time in s.
    pub duration: f64,
}

impl Default for DamBreak {
    fn default() -> Self {
        let width = 2.25 * 0.0254;
        Self {
            resolution: 24,
            width,
            tank: [4.0, 2.5],
            depth: 24,
            viscosity: 1e-6,
            gravity: 9.81,
            // T = t √(2g/a) = 3
            duration: 3.0 / (2.0 * 9.81 / width).sqrt(),
        }
    }
}

impl DamBreak {
    /// Cells of the tank.
    pub fn size(&self) -> [usize; 3] {
        let n = |f: f64| (f * self.resolution as f64).round() as usize;
        [n(self.tank[0]), n(self.tank[1]), self.depth]
    }

    /// Lattice units (LES on: water at this scale is far too thin for a bare collision).
    ///
    /// # Errors
    /// A units error when the set-up would be unstable or inaccurate.
    pub fn units(&self) -> Result<LatticeUnits, crate::lbm::UnitsError> {
        let p = PhysicalParams {
            domain_length: self.tank[0] * self.width,
            resolution: self.size()[0],
            viscosity: self.viscosity,
            gravity: [0.0, -self.gravity, 0.0],
            // the surge front of a column of height 2a moves at about √(2g·2a)
            max_speed: (4.0 * self.gravity * self.width).sqrt(),
            dt: None,
            les: true,
        };
        LatticeUnits::from_physical(&p, &Limits::default())
    }

    /// A solver holding the column at rest.
    ///
    /// # Errors
    /// A units or configuration error, as text.
    pub fn solver(&self) -> Result<LbmSolver, String> {
        let u = self.units().map_err(|e| e.to_string())?;
        let size = self.size();
        let z = if self.depth == 1 {
            [Face::Periodic; 2]
        } else {
            [Face::Wall; 2]
        };
        let cfg = LbmConfig {
            size,
            faces: [[Face::Wall; 2], [Face::Wall; 2], z],
            collision: Collision::bgk(u.tau as f32).with_les(0.1),
            body_force: u.gravity.map(|g| g as f32),
            force_field: false,
        };
        let mut s = LbmSolver::new(cfg).map_err(|e| e.to_string())?;
        let a = self.resolution;
        s.enable_free_surface(FreeSurfaceConfig::default(), |x, y, _| {
            if x < a && y < 2 * a {
                Phase::Liquid
            } else {
                Phase::Gas
            }
        });
        Ok(s)
    }

    /// Steps for `duration`.
    ///
    /// # Errors
    /// As [`DamBreak::units`].
    pub fn steps(&self) -> Result<u64, crate::lbm::UnitsError> {
        Ok(self.units()?.steps_for(self.duration))
    }

    /// Surge front Z = x/a: where the liquid column thickness (in cells, at
    /// mid-depth), linear between column centres, falls to half a cell
    /// ([`crate::metrics::column_front`]).
    pub fn front(&self, s: &LbmSolver) -> f64 {
        let [nx, ny, nz] = s.dims().size();
        let z = nz / 2;
        let thick = |x: usize| (0..ny).map(|y| s.fill(x, y, z)).sum::<f32>() as f64;
        crate::metrics::column_front(nx, 0.0, 1.0, 0.5, thick) / self.resolution as f64
    }

    /// Dimensionless time T = t √(2g/a).
    pub fn dimensionless_time(&self, seconds: f64) -> f64 {
        seconds * (2.0 * self.gravity / self.width).sqrt()
    }
}

/// Martin & Moyce's tabulated (T, Z) points for the column of `a_inch` (1.125 or 2.25), in order of T; empty for
/// another size.
pub fn martin_moyce_points(a_inch: f64) -> Vec<(f64, f64)> {
    MARTIN_MOYCE
        .lines()
        .filter(|l| !l.starts_with('#') && !l.starts_with("a_inch"))
        .filter_map(|l| {
            let f: Vec<f64> = l.split(',').filter_map(|v| v.trim().parse().ok()).collect();
            (f.len() == 3 && (f[0] - a_inch).abs() < 1e-9).then(|| (f[1], f[2]))
        })
        .collect()
}

/// Martin & Moyce's front position Z at dimensionless time `t` for the column
/// of `a_inch` (1.125 or 2.25), linearly interpolated; `None` outside the data.
pub fn martin_moyce(a_inch: f64, t: f64) -> Option<f64> {
    let pts = martin_moyce_points(a_inch);
    pts.windows(2).find(|w| (w[0].0..=w[1].0).contains(&t)).map(|w| {
        let s = (t - w[0].0) / (w[1].0 - w[0].0);
        w[0].1 + s * (w[1].1 - w[0].1)
    })
}

#[cfg(test)]
mod tests {
    #[test]
    fn martin_moyce_table_is_read_and_interpolated() {
        assert_eq!(super::martin_moyce(2.25, 0.832), Some(1.217));
        let mid = super::martin_moyce(2.25, 0.5 * (1.997 + 2.547)).unwrap();
        assert!((mid - 0.5 * (2.292 + 2.995)).abs() < 1e-12);
        assert_eq!(super::martin_moyce(2.25, 0.1), None);
    }
}
