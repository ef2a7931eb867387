//! Built-in T-junction (paper Fig. 5): a column of water falls down the stem
//! of a T onto the floor of its bar and splashes both ways; 216 control
//! particles (6 × 6 × 6) in the left arm steer the flow to the left.
//! Uncontrolled, the water spreads symmetrically; with direct control the
//! steered flow is smoothed (artificial viscosity); with detail-preserving
//! control it goes left and keeps its splashes (§3.3).
//!
//! The lattice is `2n × n × n` cells (`n` = `resolution`, 120 in the paper:
//! 240 × 120 × 120). The bar runs along x at the bottom (height 0.42 n, depth
//! 0.5 n in z); the stem rises from its middle (width 0.5 n); everything else
//! is solid. The column fills the stem's centre from 0.5 n to 0.96 n.

use crate::control::{ControlConfig, ControlError, ControlMode, ControlSet, Keys, LbmControl, Motion, SetParams};
use crate::lbm::{
    Collision, Face, FreeSurfaceConfig, LatticeUnits, LbmConfig, LbmSolver, Limits, Phase, PhysicalParams,
};

/// The T-junction in physical units.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct TJunction {
    /// Cells along the height (y); the lattice is 2n × n × n.
    pub resolution: usize,
    /// Height of the domain in m.
    pub height: f64,
    /// Kinematic viscosity in m²/s.
    pub viscosity: f64,
    pub gravity: f64,
    /// Control mode; `None` builds the scene without control particles
    /// (and without the force field they need).
    pub control: Option<ControlMode>,
    /// Control particles per axis (6 → 216, as in the paper).
    pub per_axis: usize,
    /// Speed the control particles ask for, towards −x, in m/s.
    pub control_speed: f64,
    /// Velocity strength w_v in 1/s.
    pub w_v: f64,
    /// Steps between control updates.
    pub interval: u64,
    /// Raster node spacing ([`ControlConfig::node_spacing`]).
    pub node_spacing: usize,
    /// Simulated time in s.
    pub duration: f64,
}

impl Default for TJunction {
    fn default() -> Self {
        Self {
            resolution: 120,
            height: 0.6,
            viscosity: 1e-6,
            gravity: 9.81,
            control: Some(ControlMode::DetailPreserving),
            per_axis: 6,
            control_speed: 1.0,
            w_v: 20.0,
            interval: 32,
            node_spacing: 0,
            duration: 1.0,
        }
    }
}

impl TJunction {
    /// Cells of the lattice.
    pub fn size(&self) -> [usize; 3] {
        let n = self.resolution;
        [2 * n, n, n]
    }

    /// Lattice units (LES on).
    ///
    /// # Errors
    /// A units error when the set-up would be unstable or inaccurate.
    pub fn units(&self) -> Result<LatticeUnits, crate::lbm::UnitsError> {
        let p = PhysicalParams {
            domain_length: 2.0 * self.height,
            resolution: self.size()[0],
            viscosity: self.viscosity,
            gravity: [0.0, -self.gravity, 0.0],
            // free fall over the stem's height
            // splash jets reach about twice the impact speed
            max_speed: 2.0 * (2.0 * self.gravity * self.height).sqrt(),
            dt: None,
            les: true,
        };
        LatticeUnits::from_physical(&p, &Limits::default())
    }

    fn open(&self, x: usize, y: usize, z: usize) -> bool {
        let n = self.resolution as f64;
        let (x, y, z) = (x as f64 + 0.5, y as f64 + 0.5, z as f64 + 0.5);
        let in_z = z >= 0.25 * n && z < 0.75 * n;
        let bar = y < 0.42 * n;
        let stem = x >= 0.75 * n && x < 1.25 * n;
        in_z && (bar || stem)
    }

    fn column(&self, x: usize, y: usize, z: usize) -> bool {
        let n = self.resolution as f64;
        let (x, y, z) = (x as f64 + 0.5, y as f64 + 0.5, z as f64 + 0.5);
        x >= 0.83 * n && x < 1.17 * n && z >= 0.33 * n && z < 0.67 * n && y >= 0.5 * n && y < 0.96 * n
    }

    /// The solver with the column at rest (and a force field when controlled).
    ///
    /// # Errors
    /// A units or configuration error, as text.
    pub fn solver(&self) -> Result<LbmSolver, String> {
        let u = self.units().map_err(|e| e.to_string())?;
        let cfg = LbmConfig {
            size: self.size(),
            faces: [[Face::Wall; 2]; 3],
            collision: Collision::bgk(u.tau as f32).with_les(0.1),
            body_force: u.gravity.map(|g| g as f32),
            force_field: self.control.is_some(),
        };
        let mut s = LbmSolver::new(cfg).map_err(|e| e.to_string())?;
        s.add_obstacle(|x, y, z| !self.open(x, y, z));
        s.enable_free_surface(FreeSurfaceConfig::default(), |x, y, z| {
            if self.column(x, y, z) {
                Phase::Liquid
            } else {
                Phase::Gas
            }
        });
        Ok(s)
    }

    /// The control particles: a regular `per_axis³` lattice over the left
    /// arm, moving nowhere and asking for `control_speed` towards −x.
    pub fn control_points(&self) -> Vec<[f32; 3]> {
        let n = self.resolution as f32;
        let k = self.per_axis.max(1);
        let span = |lo: f32, hi: f32, i: usize| {
            if k == 1 {
                0.5 * (lo + hi)
            } else {
                lo + (hi - lo) * i as f32 / (k - 1) as f32
            }
        };
        let mut pts = Vec::with_capacity(k * k * k);
        for iz in 0..k {
            for iy in 0..k {
                for ix in 0..k {
                    pts.push([
                        span(0.15 * n, 1.15 * n, ix),
                        span(0.04 * n, 0.36 * n, iy),
                        span(0.3 * n, 0.7 * n, iz),
                    ]);
                }
            }
        }
        pts
    }

    /// The control layer for `lbm`, or `None` for the uncontrolled scene.
    ///
    /// # Errors
    /// A units or control error, as text.
    pub fn control(&self, lbm: &LbmSolver) -> Result<Option<LbmControl>, String> {
        let Some(mode) = self.control else {
            return Ok(None);
        };
        let u = self.units().map_err(|e| e.to_string())?;
        let pts = self.control_points();
        let v = [(-self.control_speed * u.dt / u.dx) as f32, 0.0, 0.0];
        let keys = Keys::fixed(&pts)
            .and_then(|k| k.with_velocities(vec![vec![v; pts.len()]]))
            .map_err(|e: ControlError| e.to_string())?;
        let set = ControlSet::new(
            "left_arm",
            Motion::Keys(keys),
            SetParams {
                w_v: (self.w_v * u.dt) as f32,
                ..SetParams::default()
            },
        )
        .map_err(|e| e.to_string())?;
        let config = ControlConfig {
            mode,
            interval: self.interval,
            node_spacing: self.node_spacing,
            ..ControlConfig::lbm()
        };
        LbmControl::new(vec![set], config, lbm)
            .map(Some)
            .map_err(|e| e.to_string())
    }

    /// Steps for `duration`.
    ///
    /// # Errors
    /// As [`TJunction::units`].
    pub fn steps(&self) -> Result<u64, crate::lbm::UnitsError> {
        Ok(self.units()?.steps_for(self.duration))
    }

    /// Liquid volume (sum of fill fractions) left and right of the stem's
    /// centre plane, in cells.
    pub fn left_right(&self, s: &LbmSolver) -> (f64, f64) {
        liquid_halves(s)
    }
}

/// Liquid volume (sum of fill fractions, cells) in the lower and the upper
/// half of the lattice along x (`x < nx/2` and the rest): the T-junction's
/// left and right arms, for the built-in scene and for scene files that ask
/// for it (`[output] halves = true`).
pub fn liquid_halves(s: &LbmSolver) -> (f64, f64) {
    let [nx, ny, nz] = s.dims().size();
    let (mut l, mut r) = (0.0f64, 0.0f64);
    for z in 0..nz {
        for y in 0..ny {
            for x in 0..nx {
                let f = s.fill(x, y, z) as f64;
                if x < nx / 2 {
                    l += f;
                } else {
                    r += f;
                }
            }
        }
    }
    (l, r)
}
