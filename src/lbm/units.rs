//! Physical ↔ lattice units, and the parameter checks that refuse unstable or
//! inaccurate set-ups before a single step runs.
//!
//! With cell size `Δx` and time step `Δt`:
//! * lattice speed `u_L = u Δt / Δx` — accurate and stable well below the
//!   lattice speed of sound (1/√3 ≈ 0.577); we aim at 0.1 and refuse above 0.2;
//! * lattice viscosity `ν_L = ν Δt / Δx²`, relaxation time `τ = 3 ν_L + ½`;
//!   τ within 1e-3 of ½ is refused unless LES is on;
//! * lattice gravity `g_L = g Δt² / Δx`, a force per cell; refused above 1e-3.
//!
//! When the time step is left open it is chosen as the largest one that keeps
//! the expected maximum speed at the target lattice speed and gravity under
//! half its limit.

use thiserror::Error;

/// A set-up in physical units (SI).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct PhysicalParams {
    /// Domain length along x in m.
    pub domain_length: f64,
    /// Cells along x.
    pub resolution: usize,
    /// Kinematic viscosity in m²/s (water: 1e-6).
    pub viscosity: f64,
    /// Gravity in m/s².
    pub gravity: [f64; 3],
    /// Largest speed expected in the flow, in m/s.
    pub max_speed: f64,
    /// Time step in s; `None` chooses one (see the module docs).
    pub dt: Option<f64>,
    /// Smagorinsky LES on (allows τ close to ½).
    pub les: bool,
}

/// Thresholds of the checks.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Limits {
    /// Largest accepted lattice speed.
    pub max_lattice_speed: f64,
    /// Lattice speed aimed at when the time step is chosen automatically.
    pub target_lattice_speed: f64,
    /// Smallest accepted τ − ½ without LES.
    pub min_tau_margin: f64,
    /// Largest accepted τ: above it the lattice is too coarse in time for
    /// the viscosity (BGK's errors grow with τ − ½; bounce-back walls slip).
    pub max_tau: f64,
    /// Largest accepted body force per cell (lattice units).
    pub max_force: f64,
}

impl Default for Limits {
    fn default() -> Self {
        Self {
            max_lattice_speed: 0.2,
            target_lattice_speed: 0.1,
            min_tau_margin: 1e-3,
            max_tau: 5.0,
            max_force: 1e-3,
        }
    }
}

/// The conversion factors and lattice parameters of a set-up.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct LatticeUnits {
    /// Cell size in m.
    pub dx: f64,
    /// Time step in s.
    pub dt: f64,
    /// Relaxation time.
    pub tau: f64,
    /// Viscosity in lattice units.
    pub viscosity: f64,
    /// Gravity per cell in lattice units.
    pub gravity: [f64; 3],
    /// Expected maximum speed in lattice units.
    pub max_speed: f64,
}

/// A parameter set that would run unstable or inaccurate.
#[derive(Debug, Error, PartialEq)]
pub enum UnitsError {
    #[error("`{name}` must be a positive finite number, got {value}")]
    NotPositive { name: &'static str, value: f64 },
    #[error(
        "lattice speed {lattice:.3} (max_speed {max_speed} m/s with dt {dt:.3e} s and dx {dx:.3e} m) exceeds the \
         stable limit {limit}: set `dt` to at most {dt_ok:.3e} s, or leave it unset to have it chosen"
    )]
    TooFast {
        lattice: f64,
        max_speed: f64,
        dt: f64,
        dx: f64,
        limit: f64,
        dt_ok: f64,
    },
    #[error(
        "relaxation time tau = {tau:.6} is within {margin} of 0.5 (viscosity {viscosity:.3e} m^2/s is too low for \
         dx {dx:.3e} m and dt {dt:.3e} s): turn LES on (`les = true`){alt}, or use at least {resolution_ok} cells \
         along x with `dt` left unset",
        alt = dt_ok.map(|d| format!(", or use `dt` of at least {d:.3e} s")).unwrap_or_default()
    )]
    TauTooSmall {
        tau: f64,
        margin: f64,
        viscosity: f64,
        dx: f64,
        dt: f64,
        dt_ok: Option<f64>,
        resolution_ok: usize,
    },
    #[error(
        "relaxation time tau = {tau:.3} exceeds {limit} (viscosity {viscosity:.3e} m^2/s is too high for dx {dx:.3e} m \
         and dt {dt:.3e} s; the lattice's viscous and wall errors grow with tau): set `dt` to at most {dt_ok:.3e} s \
         (tau = 1), or check `viscosity` (m^2/s)"
    )]
    TauTooLarge {
        tau: f64,
        limit: f64,
        viscosity: f64,
        dx: f64,
        dt: f64,
        dt_ok: f64,
    },
    #[error(
        "gravity of {force:.3e} per cell in lattice units exceeds the limit {limit:.1e}: set `dt` to at most {dt_ok:.3e} s"
    )]
    ForceTooLarge { force: f64, limit: f64, dt_ok: f64 },
    #[error(
        "the time step {dt:.3e} s ({cause}) leaves the relaxation time tau − 0.5 = {margin:.1e}, which single \
         precision cannot hold (tau rounds to 0.5): {advice}"
    )]
    StepTooSmall {
        dt: f64,
        margin: f64,
        cause: &'static str,
        advice: &'static str,
    },
}

fn positive(name: &'static str, value: f64) -> Result<f64, UnitsError> {
    if value.is_finite() && value > 0.0 {
        Ok(value)
    } else {
        Err(UnitsError::NotPositive { name, value })
    }
}

/// The time step chosen when none is given: the target lattice speed, and
/// gravity at half its limit.
fn auto_dt(dx: f64, umax: f64, g: f64, limits: &Limits) -> f64 {
    (limits.target_lattice_speed * dx / umax).min((0.5 * limits.max_force * dx / g.max(1e-300)).sqrt())
}

impl LatticeUnits {
    /// Convert and check a physical set-up.
    ///
    /// # Errors
    /// A [`UnitsError`] naming the parameter to change and a value that works.
    pub fn from_physical(p: &PhysicalParams, limits: &Limits) -> Result<Self, UnitsError> {
        let length = positive("domain_length", p.domain_length)?;
        if p.resolution == 0 {
            return Err(UnitsError::NotPositive {
                name: "resolution",
                value: 0.0,
            });
        }
        let nu = positive("viscosity", p.viscosity)?;
        let umax = positive("max_speed", p.max_speed)?;
        let g = (p.gravity[0].powi(2) + p.gravity[1].powi(2) + p.gravity[2].powi(2)).sqrt();
        if !g.is_finite() {
            return Err(UnitsError::NotPositive {
                name: "gravity",
                value: g,
            });
        }
        let dx = length / p.resolution as f64;
        let dt_speed = limits.max_lattice_speed * dx / umax;
        let dt_force = if g > 0.0 {
            (limits.max_force * dx / g).sqrt()
        } else {
            f64::INFINITY
        };
        let dt = match p.dt {
            Some(dt) => positive("dt", dt)?,
            None => auto_dt(dx, umax, g, limits),
        };
        let lattice_speed = umax * dt / dx;
        if lattice_speed > limits.max_lattice_speed {
            return Err(UnitsError::TooFast {
                lattice: lattice_speed,
                max_speed: umax,
                dt,
                dx,
                limit: limits.max_lattice_speed,
                dt_ok: dt_speed,
            });
        }
        let force = g * dt * dt / dx;
        if force > limits.max_force {
            return Err(UnitsError::ForceTooLarge {
                force,
                limit: limits.max_force,
                dt_ok: dt_force,
            });
        }
        let nu_l = nu * dt / (dx * dx);
        let tau = 3.0 * nu_l + 0.5;
        if !p.les && tau - 0.5 < limits.min_tau_margin {
            // τ − ½ = 3 ν dt / dx². A larger dt helps if the speed and force
            // limits allow it; a finer lattice always does, because the chosen
            // dt shrinks more slowly than dx² (dt ∝ dx or ∝ √dx).
            let dt_ok = limits.min_tau_margin * dx * dx / (3.0 * nu);
            let dt_ok = (dt_ok <= dt_speed.min(dt_force)).then_some(dt_ok);
            let passes = |r: usize| {
                let dx = length / r as f64;
                3.0 * nu * auto_dt(dx, umax, g, limits) / (dx * dx) >= limits.min_tau_margin
            };
            let mut hi = p.resolution.max(1) * 2;
            while !passes(hi) && hi < (1 << 40) {
                hi *= 2;
            }
            let mut lo = hi / 2;
            while hi - lo > 1 {
                let mid = lo + (hi - lo) / 2;
                if passes(mid) {
                    hi = mid;
                } else {
                    lo = mid;
                }
            }
            return Err(UnitsError::TauTooSmall {
                tau,
                margin: limits.min_tau_margin,
                viscosity: nu,
                dx,
                dt,
                dt_ok,
                resolution_ok: hi,
            });
        }
        if tau > limits.max_tau {
            return Err(UnitsError::TauTooLarge {
                tau,
                limit: limits.max_tau,
                viscosity: nu,
                dx,
                dt,
                dt_ok: 0.5 * dx * dx / (3.0 * nu),
            });
        }
        // With LES the margin check above is off; the f32 collision still needs τ > ½.
        if tau as f32 <= 0.5 {
            let (cause, advice) = match p.dt {
                Some(_) => ("`dt` as given", "raise `dt` or leave it unset"),
                // `auto_dt`'s two terms: the gravity's is the smaller one
                None if dt < limits.target_lattice_speed * dx / umax => (
                    "chosen for the gravity",
                    "check `gravity` (its size in m/s² sets the step when none is given)",
                ),
                None => ("chosen for `max_speed`", "check `max_speed` (m/s)"),
            };
            return Err(UnitsError::StepTooSmall {
                dt,
                margin: 3.0 * nu_l,
                cause,
                advice,
            });
        }
        let s = dt * dt / dx;
        Ok(Self {
            dx,
            dt,
            tau,
            viscosity: nu_l,
            gravity: p.gravity.map(|x| x * s),
            max_speed: lattice_speed,
        })
    }

    /// m/s → lattice units.
    pub fn speed_to_lattice(&self, v: f64) -> f64 {
        v * self.dt / self.dx
    }

    /// lattice units → m/s.
    pub fn speed_to_physical(&self, v: f64) -> f64 {
        v * self.dx / self.dt
    }

    /// Seconds → steps (rounded to the nearest step).
    pub fn steps_for(&self, seconds: f64) -> u64 {
        (seconds / self.dt).round().max(0.0) as u64
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn water_box() -> PhysicalParams {
        PhysicalParams {
            domain_length: 1.0,
            resolution: 100,
            viscosity: 1e-3,
            gravity: [0.0, -9.81, 0.0],
            max_speed: 2.0,
            dt: None,
            les: false,
        }
    }

    #[test]
    fn chosen_time_step_meets_every_limit() {
        let u = LatticeUnits::from_physical(&water_box(), &Limits::default()).unwrap();
        assert!(u.max_speed <= 0.1 + 1e-12);
        assert!(u.gravity[1].abs() <= 0.5e-3 + 1e-12);
        assert!(u.tau > 0.501);
        assert!((u.speed_to_physical(u.speed_to_lattice(1.5)) - 1.5).abs() < 1e-12);
    }

    /// With LES the τ margin is not checked, but a step whose τ rounds to ½
    /// in f32 is refused, naming what set it.
    #[test]
    fn a_step_too_small_for_single_precision_names_its_cause() {
        let lim = Limits::default();
        let mut p = water_box();
        p.les = true;
        p.gravity = [0.0, -1e39, 0.0];
        let e = LatticeUnits::from_physical(&p, &lim).unwrap_err();
        assert!(
            matches!(e, UnitsError::StepTooSmall { cause, .. } if cause.contains("gravity")),
            "{e}"
        );
        p.gravity = [0.0, -9.81, 0.0];
        p.dt = Some(1e-30);
        let e = LatticeUnits::from_physical(&p, &lim).unwrap_err();
        assert!(
            matches!(e, UnitsError::StepTooSmall { cause, .. } if cause.contains("`dt`")),
            "{e}"
        );
        // a usable step passes
        p.dt = None;
        assert!(LatticeUnits::from_physical(&p, &lim).is_ok());
    }

    #[test]
    fn refusals_name_a_value_that_works() {
        let lim = Limits::default();
        // too fast: the suggested dt must pass
        let mut p = water_box();
        p.dt = Some(2e-2);
        let Err(UnitsError::TooFast { dt_ok, .. }) = LatticeUnits::from_physical(&p, &lim) else {
            panic!()
        };
        p.dt = Some(dt_ok * 0.99);
        let r = LatticeUnits::from_physical(&p, &lim);
        assert!(!matches!(r, Err(UnitsError::TooFast { .. })), "{r:?}");

        // water at 1e-6 m²/s on 100 cells: τ too close to ½
        let mut p = water_box();
        p.viscosity = 1e-6;
        let err = LatticeUnits::from_physical(&p, &lim).unwrap_err();
        let UnitsError::TauTooSmall { resolution_ok, .. } = err else {
            panic!("{err:?}")
        };
        assert!(err.to_string().contains("les = true"));
        p.resolution = resolution_ok;
        assert!(
            LatticeUnits::from_physical(&p, &lim).is_ok(),
            "suggested resolution {resolution_ok} must pass"
        );
        p.resolution = 100;
        p.les = true;
        assert!(LatticeUnits::from_physical(&p, &lim).is_ok());

        // strong gravity with a fixed dt
        let mut p = water_box();
        p.gravity = [0.0, -1000.0, 0.0];
        p.dt = Some(1e-3);
        let Err(UnitsError::ForceTooLarge { dt_ok, .. }) = LatticeUnits::from_physical(&p, &lim) else {
            panic!()
        };
        p.dt = Some(dt_ok * 0.99);
        assert!(!matches!(
            LatticeUnits::from_physical(&p, &lim),
            Err(UnitsError::ForceTooLarge { .. })
        ));

        // far too viscous for the step: τ = 7500 as for `viscosity = 1e3` in a scene
        let mut p = water_box();
        p.viscosity = 1e3;
        let err = LatticeUnits::from_physical(&p, &lim).unwrap_err();
        let UnitsError::TauTooLarge { tau, dt_ok, .. } = err else {
            panic!("{err:?}")
        };
        assert!(tau > 1e3 && err.to_string().contains("`dt` to at most"), "{err}");
        p.dt = Some(dt_ok);
        let u = LatticeUnits::from_physical(&p, &lim).unwrap();
        assert!((u.tau - 1.0).abs() < 1e-9, "the suggested dt gives tau = 1: {}", u.tau);
        // just within the limit passes
        let mut p = water_box();
        (p.gravity, p.max_speed) = ([0.0; 3], 1e-3);
        p.dt = Some(4.4 * 1e-4 / (3.0 * 1e-3));
        let u = LatticeUnits::from_physical(&p, &lim).unwrap();
        assert!((u.tau - 4.9).abs() < 1e-9, "{}", u.tau);

        let mut p = water_box();
        p.viscosity = f64::NAN;
        assert!(matches!(
            LatticeUnits::from_physical(&p, &lim),
            Err(UnitsError::NotPositive { name: "viscosity", .. })
        ));
    }
}
