//! The units check's refusals ([`UnitsError`]) for a scene file: each names the scene key that
//! causes it at its line (`fluid.dt`, `fluid.viscosity`, `fluid.max_speed`, `fluid.gravity`,
//! `domain.size`, `domain.resolution`) and says what to change in the file's own keys.

use super::file::{Scene, SceneError};
use crate::lbm::UnitsError;

impl Scene {
    /// `e` as a range error at the line of the scene key behind it.
    pub(crate) fn units_error(&self, e: UnitsError) -> SceneError {
        let f = &self.file.fluid;
        let d = &self.file.domain;
        let line = |s: std::ops::Range<usize>| self.line(s.start);
        // where `fluid.dt` is, or where to add it
        let dt_at = match &f.dt {
            Some(dt) => format!("`fluid.dt` (line {})", line(dt.span())),
            None => "`fluid.dt` (add it under [fluid])".to_string(),
        };
        let res_line = line(d.resolution.span());
        let at = |span: std::ops::Range<usize>, key: &str, value: String, what: String| {
            self.range_error(span, key, value, &what)
        };
        match e {
            UnitsError::NotPositive { name, value } => {
                let (span, key) = match name {
                    "domain_length" => (d.size.span(), "domain.size"),
                    "resolution" => (d.resolution.span(), "domain.resolution"),
                    "viscosity" => (f.viscosity.span(), "fluid.viscosity"),
                    "max_speed" => (f.max_speed.span(), "fluid.max_speed"),
                    "gravity" => (f.gravity.span(), "fluid.gravity"),
                    _ => (f.dt.as_ref().map_or(0..0, |d| d.span()), "fluid.dt"),
                };
                at(span, key, value.to_string(), "must be a positive finite number".into())
            }
            UnitsError::TooFast {
                lattice,
                max_speed,
                dx,
                limit,
                dt_ok,
                dt,
            } => {
                let what = format!(
                    "lattice speed {lattice:.3} (`fluid.max_speed` = {max_speed} m/s, line {}, with dx {dx:.3e} m) \
                     exceeds the stable limit {limit}: set `fluid.dt` to at most {dt_ok:.3e} s, or remove it to \
                     have it chosen",
                    line(f.max_speed.span())
                );
                match &f.dt {
                    Some(s) => at(s.span(), "fluid.dt", format!("{dt:e}"), what),
                    None => at(f.max_speed.span(), "fluid.max_speed", max_speed.to_string(), what),
                }
            }
            UnitsError::ForceTooLarge { force, limit, dt_ok } => {
                let what = format!(
                    "`fluid.gravity` (line {}) gives {force:.3e} per cell in lattice units, above the limit \
                     {limit:.1e}: set {dt_at} to at most {dt_ok:.3e} s",
                    line(f.gravity.span())
                );
                match &f.dt {
                    Some(s) => at(s.span(), "fluid.dt", format!("{:e}", s.get_ref()), what),
                    None => at(
                        f.gravity.span(),
                        "fluid.gravity",
                        format!("{:?}", f.gravity.get_ref()),
                        what,
                    ),
                }
            }
            UnitsError::TauTooSmall {
                tau,
                margin,
                viscosity,
                dx,
                dt,
                dt_ok,
                resolution_ok,
            } => at(
                f.viscosity.span(),
                "fluid.viscosity",
                format!("{viscosity:e}"),
                format!(
                    "relaxation time tau = {tau:.6} is within {margin} of 0.5 (the viscosity is too low for dx \
                     {dx:.3e} m and dt {dt:.3e} s): set `fluid.les = true`{}, or raise `domain.resolution` (line \
                     {res_line}) to at least {resolution_ok}{}",
                    dt_ok
                        .map(|d| format!(", or set {dt_at} to at least {d:.3e} s"))
                        .unwrap_or_default(),
                    if f.dt.is_some() { " with `fluid.dt` removed" } else { "" }
                ),
            ),
            UnitsError::TauTooLarge {
                tau,
                limit,
                viscosity,
                dx,
                dt,
                dt_ok,
            } => at(
                f.viscosity.span(),
                "fluid.viscosity",
                format!("{viscosity:e}"),
                format!(
                    "relaxation time tau = {tau:.3} exceeds {limit} (the viscosity is too high for dx {dx:.3e} m and \
                     dt {dt:.3e} s; the lattice's viscous and wall errors grow with tau): set {dt_at} to at most \
                     {dt_ok:.3e} s (tau = 1), or check `fluid.viscosity` (m^2/s)"
                ),
            ),
            UnitsError::StepTooSmall { dt, margin, cause, .. } => {
                let visc_line = line(f.viscosity.span());
                let what = |advice: &str| {
                    format!(
                        "the time step {dt:.3e} s ({cause}) leaves the relaxation time tau − 0.5 = {margin:.1e}, \
                         which single precision cannot hold (tau rounds to 0.5): {advice}; tau − 0.5 is \
                         3 ν dt / dx², so a `fluid.viscosity` (line {visc_line}) far below water's 1e-6 m²/s is \
                         the other cause"
                    )
                };
                match &f.dt {
                    Some(s) => at(
                        s.span(),
                        "fluid.dt",
                        format!("{dt:e}"),
                        what("raise `fluid.dt` or remove it to have it chosen"),
                    ),
                    None if cause.contains("gravity") => at(
                        f.gravity.span(),
                        "fluid.gravity",
                        format!("{:?}", f.gravity.get_ref()),
                        what("check `fluid.gravity` (its size in m/s² sets the step when `fluid.dt` is not given)"),
                    ),
                    None => at(
                        f.max_speed.span(),
                        "fluid.max_speed",
                        f.max_speed.get_ref().to_string(),
                        what("check `fluid.max_speed` (m/s)"),
                    ),
                }
            }
        }
    }
}
