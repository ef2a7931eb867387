//! The benchmark behind `detailflow bench`: each case measures a kernel and,
//! in the same process and run, the machine limit it is judged against.
//!
//! Output contract (stable; see `ARCHITECTURE.md`): one JSON array of records,
//! each with `case`, `threads` and the figures that apply — for `lbm_fluid`:
//! `mlups`, `bytes_per_cell`, `bandwidth_gbs`, `roofline` (fraction of the
//! measured memory roofline), plus `cells`, `lattice_bytes`, `steps`,
//! `seconds`, `bandwidth_copy_gbs`, `bandwidth_update_gbs`, `quick`; for
//! `lbm_free_surface`: `mlups` (per liquid cell), `fluid_only_mlups` and
//! `fluid_only_ratio` (the same tank full, same run), `free_surface_share`,
//! `liquid_cells`, `interface_cells`;
//! `sph_neighbours`: `us_per_particle`; for `sph_dfsph_dam_break`:
//! `particle_steps_per_s`, `density_error` and stage shares (see [`sph`]);
//! `control_lbm`: `control_share` (fraction of step time), `control_ms_per_update`,
//! `step_ms`, `blocks_visited`, the phases `bin_ms`, `sample_ms`, `gather_ms`,
//! `scatter_ms`; `control_raster`: `ms_per_update` per
//! `control_particles` × `radius` × `early_reject` (see [`control`]).

pub mod control;
pub mod lbm;
pub mod membw;
pub mod sph;

use crate::io::json::Json;

/// Benchmark cases this build can run.
pub const CASES: [&str; 7] = [
    "lbm_fluid",
    "lbm_free_surface",
    "sph_neighbours",
    "sph_dfsph_dam_break",
    "control_lbm",
    "control_raster",
    "control_sph",
];

/// What to run.
#[derive(Clone, Debug, Default)]
pub struct Options {
    /// One case, or all when `None`.
    pub case: Option<String>,
    /// Small sizes for a fast run (not memory-bound: figures are indicative only).
    pub quick: bool,
    /// One thread count, or 1 and 2 when `None`.
    pub threads: Option<usize>,
}

/// Unknown case name.
#[derive(Debug, thiserror::Error)]
#[error("unknown benchmark case `{0}`; available: {cases}", cases = CASES.join(", "))]
pub struct UnknownCase(pub String);

/// Run the selected cases; `log` receives progress lines.
///
/// # Errors
/// An unknown case name or a failure to start threads.
pub fn run(opts: &Options, log: &mut dyn FnMut(&str)) -> anyhow::Result<Vec<Json>> {
    let cases: Vec<&str> = match &opts.case {
        Some(c) if CASES.contains(&c.as_str()) => vec![c.as_str()],
        Some(c) => return Err(UnknownCase(c.clone()).into()),
        None => CASES.to_vec(),
    };
    let threads: Vec<usize> = match opts.threads {
        Some(t) => vec![t.max(1)],
        None => vec![1, 2],
    };
    let mut out = Vec::new();
    for case in cases {
        match case {
            "lbm_fluid" => out.extend(lbm::fluid(opts.quick, &threads, log)?),
            "lbm_free_surface" => out.extend(lbm::free_surface(opts.quick, &threads, log)?),
            "sph_neighbours" => out.extend(sph::neighbours(opts.quick, &threads, log)?),
            "sph_dfsph_dam_break" => out.extend(sph::dfsph_dam_break(opts.quick, &threads, log)?),
            "control_lbm" => out.extend(control::lbm(opts.quick, &threads, log)?),
            "control_raster" => out.extend(control::raster(opts.quick, &threads, log)?),
            "control_sph" => out.extend(control::sph(opts.quick, &threads, log)?),
            _ => unreachable!("listed in CASES"),
        }
    }
    Ok(out)
}

/// Render records as a compact table.
pub fn table(records: &[Json]) -> String {
    let cols = [
        "case",
        "threads",
        "mlups",
        "bytes_per_cell",
        "bandwidth_gbs",
        "roofline",
        "cells",
        "us/particle",
        "Mpart-steps/s",
        "density_err",
    ];
    let mut s = String::new();
    s.push_str(&format!(
        "{:<22}{:>8}{:>10}{:>16}{:>15}{:>10}{:>12}{:>13}{:>15}{:>13}\n",
        cols[0], cols[1], cols[2], cols[3], cols[4], cols[5], cols[6], cols[7], cols[8], cols[9]
    ));
    for r in records {
        let num = |k: &str| r.get(k).and_then(Json::as_f64);
        let f = |k: &str, p: usize| num(k).map_or("-".to_string(), |x| format!("{x:.p$}"));
        let case = match r.get("case") {
            Some(Json::Str(c)) => c.clone(),
            _ => "?".into(),
        };
        s.push_str(&format!(
            "{:<22}{:>8}{:>10}{:>16}{:>15}{:>10}{:>12}{:>13}{:>15}{:>13}\n",
            case,
            f("threads", 0),
            f("mlups", 1),
            f("bytes_per_cell", 0),
            f("bandwidth_gbs", 2),
            num("roofline").map_or("-".into(), |x| format!("{:.1}%", 100.0 * x)),
            f("cells", 0),
            f("us_per_particle", 3),
            num("particle_steps_per_s").map_or("-".into(), |x| format!("{:.3}", x / 1e6)),
            num("density_error").map_or("-".into(), |x| format!("{:.3}%", 100.0 * x)),
        ));
    }
    s
}
