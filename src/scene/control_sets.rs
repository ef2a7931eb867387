//! `[[control.set]]` entries into [`ControlSet`]s, shared by LBM and SPH
//! scenes. A scene file states everything in metres and seconds; the solver
//! works in its own units, given here as [`SetUnits`]: `len` metres and `time`
//! seconds per solver unit (LBM: `dx`, `dt`; SPH: 1, 1). Then positions are
//! `p / len`, velocities `v / len` per second of track time, `w_a time² / len`,
//! `w_v time`, windows and fades `t / time`, and `scale` (track seconds per
//! solver time unit) `time × scale`.
//!
//! A `mesh` set samples the first mesh's interior at `spacing`; with a
//! `sequence` the samples follow the animated meshes through mean value
//! coordinates ([`MeshTarget::keys`]), frame `k` at track time
//! `(k − first) / fps` s.

use super::file::{Control, PathSource, SceneError, SetEntry};
use super::read::{set_label, set_line};
use crate::control::functions::{path_keys, MovingSphere, RotatingColumn, VortexRing};
use crate::control::mesh_target::{frame_paths, read_mesh_sequence, MeshTarget};
use crate::control::recorded::{read_recording, Selection};
use crate::control::{ControlMode, ControlSet, Keys, Motion, SetParams, Timing};
use crate::geometry::TriMesh;
use crate::par::Par;
use std::path::{Path, PathBuf};
use toml::Spanned;

/// The solver's units, in metres and seconds.
pub(crate) struct SetUnits {
    /// Metres per solver length unit.
    pub len: f64,
    /// Seconds per solver time unit.
    pub time: f64,
    /// Sample spacing of sphere and mesh sets that leave it open, m (other
    /// sets measure their mean spacing).
    pub default_spacing: f64,
}

/// Where a scene's messages point and its relative files are found.
pub(crate) struct SceneRef<'a> {
    pub path: &'a Path,
    pub line: &'a dyn Fn(usize) -> usize,
    /// The scene text, for the line of a set's entry.
    pub text: &'a str,
}

impl SceneRef<'_> {
    fn relative(&self, p: &str) -> PathBuf {
        let p = Path::new(p);
        if p.is_absolute() {
            p.to_path_buf()
        } else {
            self.path.parent().unwrap_or(Path::new(".")).join(p)
        }
    }
}

fn scaled(mesh: TriMesh, by: f32) -> Result<TriMesh, String> {
    let (mut pos, tris) = mesh.into_parts();
    for p in &mut pos {
        *p /= by;
    }
    TriMesh::new(pos, tris).map_err(|e| e.to_string())
}

/// Every `[[control.set]]` of `c` ([`build_set`]) and the control mode it names.
pub(crate) fn build_sets(
    c: &Control,
    u: &SetUnits,
    at: &SceneRef<'_>,
    par: &Par,
) -> Result<(Vec<ControlSet>, ControlMode), SceneError> {
    let sets = c
        .set
        .iter()
        .enumerate()
        .map(|(i, e)| build_set(e, i, u, at, par))
        .collect::<Result<Vec<_>, _>>()?;
    let mode = match c.mode.get_ref().as_str() {
        "off" => ControlMode::Off,
        "direct" => ControlMode::Direct,
        _ => ControlMode::DetailPreserving,
    };
    Ok((sets, mode))
}

/// Most points a `grid` control set may hold.
pub const MAX_GRID_POINTS: usize = 1 << 24;

/// One control set of a scene file, entry `i` (0-based) of its `[[control.set]]`.
pub(crate) fn build_set(
    e: &SetEntry,
    i: usize,
    u: &SetUnits,
    at: &SceneRef<'_>,
    par: &Par,
) -> Result<ControlSet, SceneError> {
    let (len, time) = (u.len, u.time);
    let cells = |p: [f64; 3]| p.map(|c| (c / len) as f32);
    let bad = |what: String| SceneError::Build {
        file: at.path.display().to_string(),
        what: format!("{}: {what}", set_label(&e.name, i, at.text)),
    };
    let vel = e.velocity.map(|c| (c / len) as f32);
    let spacing_m = e.spacing.as_ref().map_or(u.default_spacing, |s| *s.get_ref());
    let spacing = (spacing_m / len) as f32;
    // a shape sampled coarser than itself holds at most one particle (checked here in metres;
    // the functions check it again in solver units)
    let fits = |size_m: f64, what: &str| {
        if spacing_m > size_m {
            let given = if e.spacing.is_some() { "" } else { " (the default)" };
            return Err(bad(format!(
                "`spacing` = {spacing_m} m{given} is larger than the {what} ({size_m} m), so the set would hold at \
                 most one particle: give a `spacing` below {size_m} m, a few samples across"
            )));
        }
        Ok(())
    };
    let motion = if let Some(pts) = &e.points {
        let p: Vec<[f32; 3]> = pts.iter().map(|&p| cells(p)).collect();
        let n = p.len();
        Motion::Keys(
            Keys::fixed(&p)
                .and_then(|k| k.with_velocities(vec![vec![vel; n]]))
                .map_err(|err| bad(err.to_string()))?,
        )
    } else if let Some(g) = &e.grid {
        let c = g.count.get_ref().map(|k| k as usize);
        if c[0] * c[1] * c[2] > MAX_GRID_POINTS {
            return Err(bad(format!(
                "`grid.count` {:?} gives {} control particles; a grid holds at most {MAX_GRID_POINTS} \
                 (the paper's largest set has 69k): use fewer points per axis",
                c,
                c[0] * c[1] * c[2]
            )));
        }
        let mut p = Vec::with_capacity(c[0] * c[1] * c[2]);
        let coord = |a: usize, i: usize| {
            if c[a] == 1 {
                0.5 * (g.min[a] + g.max[a])
            } else {
                g.min[a] + (g.max[a] - g.min[a]) * i as f64 / (c[a] - 1) as f64
            }
        };
        for k in 0..c[2] {
            for j in 0..c[1] {
                for i in 0..c[0] {
                    p.push(cells([coord(0, i), coord(1, j), coord(2, k)]));
                }
            }
        }
        let n = p.len();
        Motion::Keys(
            Keys::fixed(&p)
                .and_then(|k| k.with_velocities(vec![vec![vel; n]]))
                .map_err(|err| bad(err.to_string()))?,
        )
    } else if let Some(sp) = &e.sphere {
        fits(2.0 * *sp.radius.get_ref(), "sphere's diameter")?;
        let s = MovingSphere::new(cells(sp.centre), (*sp.radius.get_ref() / len) as f32, vel, spacing)
            .map_err(|err| bad(err.to_string()))?;
        Motion::Function(Box::new(s))
    } else if let Some(m) = &e.mesh {
        let line = (at.line)(m.span().start);
        let path = at.relative(m.get_ref());
        let mesh = crate::geometry::read_mesh(&path).map_err(|err| bad(format!("mesh (line {line}): {err}")))?;
        let mesh = scaled(mesh, len as f32).map_err(bad)?;
        let target = MeshTarget::new(&mesh, spacing, 1.0, par).map_err(|err| bad(err.to_string()))?;
        match &e.sequence {
            None => {
                let samples: Vec<[f32; 3]> = target.samples().iter().map(|p| p.to_array()).collect();
                Motion::Keys(Keys::fixed(&samples).map_err(|err| bad(err.to_string()))?)
            }
            Some(q) => {
                let line = (at.line)(q.span().start);
                let q = q.get_ref();
                let pattern = at.relative(&q.pattern).display().to_string();
                let paths = frame_paths(&pattern, q.frames[0]..=q.frames[1])
                    .map_err(|err| bad(format!("sequence (line {line}): {err}")))?;
                let meshes = read_mesh_sequence(&paths)
                    .map_err(|err| bad(format!("sequence (line {line}): {err}")))?
                    .into_iter()
                    .map(|m| scaled(m, len as f32))
                    .collect::<Result<Vec<_>, _>>()
                    .map_err(bad)?;
                let times: Vec<f64> = (0..meshes.len()).map(|k| k as f64 / q.fps).collect();
                Motion::Keys(
                    target
                        .keys(&meshes, &times)
                        .map_err(|err| bad(format!("sequence (line {line}): {err}")))?,
                )
            }
        }
    } else if let Some(c) = &e.rotating_column {
        fits(2.0 * c.radius, "column's diameter")?;
        let l = len as f32;
        let col = RotatingColumn::new(
            [c.axis[0] as f32 / l, c.axis[1] as f32 / l],
            c.y[0] as f32 / l,
            c.y[1] as f32 / l,
            c.radius as f32 / l,
            c.omega as f32,
            spacing,
        )
        .map_err(|err| bad(err.to_string()))?;
        Motion::Function(Box::new(col))
    } else if let Some(r) = &e.vortex_ring {
        fits(2.0 * r.core, "ring's core diameter")?;
        let l = len as f32;
        let ring = VortexRing::new(
            cells(r.centre),
            r.axis.map(|c| c as f32),
            r.ring as f32 / l,
            r.core as f32 / l,
            r.swirl as f32 / l,
            r.travel as f32 / l,
            spacing,
        )
        .map_err(|err| bad(err.to_string()))?;
        Motion::Function(Box::new(ring))
    } else {
        let r = e.recording.as_ref().expect("checked: exactly one source");
        let path = at.relative(&r.file);
        if !(r.scale > 0.0 && r.scale.is_finite()) {
            return Err(bad(format!(
                "`recording.scale` = {} must be a positive length: metres per unit of the recorded positions \
                 (that run's cell size for tracers)",
                r.scale
            )));
        }
        let every = *r.every.get_ref() as usize;
        let rec = read_recording(&path, &r.field, &Selection::Every(every)).map_err(|err| {
            let hint = if path.exists() {
                ""
            } else {
                " (run the scene that records it first, with `tracers` in its [output], or fix `recording.file`, \
                 which is relative to this scene file)"
            };
            bad(format!("{err}{hint}"))
        })?;
        let rec = rec.scaled((r.scale / len) as f32, r.offset.map(|o| (o / len) as f32));
        Motion::Keys(rec.into_keys().map_err(|err| bad(err.to_string()))?)
    };
    let motion = match &e.path {
        None => motion,
        Some(p) => {
            let line = (at.line)(p.span().start);
            Motion::Keys(
                along_path(&motion, p.get_ref(), len).map_err(|err| bad(format!("path (line {line}): {err}")))?,
            )
        }
    };
    let steps = |s: f64| s / time;
    let params = SetParams {
        radius: e.radius.as_ref().map(|r| (*r.get_ref() / len) as f32),
        spacing: e.spacing.as_ref().map(|s| (*s.get_ref() / len) as f32),
        w_a: (e.w_a * time * time / len) as f32,
        w_v: (*e.w_v.get_ref() * time) as f32,
        timing: Timing {
            start: steps(*e.start.get_ref()),
            end: e.end.as_ref().map_or(f64::INFINITY, |t| steps(*t.get_ref())),
            // a path's key times count from the set's `start`, unless an offset is given
            offset: e.offset.or(e.path.as_ref().map(|_| 0.0)),
            scale: time * *e.scale.get_ref(),
            reverse: e.reverse,
            fade_in: steps(*e.fade_in.get_ref()),
            fade_out: steps(*e.fade_out.get_ref()),
        },
    };
    ControlSet::new(&e.name, motion, params).map_err(|err| SceneError::Build {
        file: at.path.display().to_string(),
        what: err.to_string(),
    })
}

/// The cloud a still source puts at track time 0, moved rigidly along `path`
/// (offsets in metres, `len` metres per solver unit; [`path_keys`]).
fn along_path(motion: &Motion, path: &PathSource, len: f64) -> Result<Keys, String> {
    let cloud: Vec<[f32; 3]> = match motion {
        Motion::Keys(k) => {
            let [x, y, z] = k.first();
            (0..x.len()).map(|i| [x[i], y[i], z[i]]).collect()
        }
        Motion::Function(f) => {
            let n = f.len();
            let (mut p, mut v) = (
                [vec![0.0; n], vec![0.0; n], vec![0.0; n]],
                [vec![0.0; n], vec![0.0; n], vec![0.0; n]],
            );
            {
                let [a, b, c] = &mut p;
                let [d, e, g] = &mut v;
                f.eval(0.0, [a, b, c], [d, e, g]);
            }
            (0..n).map(|i| [p[0][i], p[1][i], p[2][i]]).collect()
        }
    };
    let offsets: Vec<[f32; 3]> = path.offsets.iter().map(|o| o.map(|c| (c / len) as f32)).collect();
    if let Some(k) = offsets.iter().position(|o| o.iter().any(|c| !c.is_finite())) {
        return Err(format!("offset {k} {:?} is not finite", path.offsets[k]));
    }
    path_keys(&cloud, &path.times, &offsets).map_err(|e| e.to_string())
}

/// Makes a range error from (span, key, value, accepted range).
pub(crate) type RangeErrorFn<'a> = dyn Fn(std::ops::Range<usize>, &str, String, &str) -> SceneError + 'a;

/// Checks of a `[control]` table shared by LBM and SPH scenes.
/// A set's `start`, `end`, `fade_in` and `fade_out`, checked in the seconds the scene gives them
/// (the control layer checks them again in solver units, for callers of the library).
// `!(x >= 0.0)` also refuses NaN on purpose
#[allow(clippy::neg_cmp_op_on_partial_ord)]
fn check_timing(s: &SetEntry, range_error: &RangeErrorFn<'_>) -> Result<(), SceneError> {
    let key = |k: &str| format!("control.set `{}` {k}", s.name);
    let start = *s.start.get_ref();
    if !start.is_finite() {
        return Err(range_error(
            s.start.span(),
            &key("start"),
            start.to_string(),
            "must be a finite time in s",
        ));
    }
    if let Some(end) = &s.end {
        let e = *end.get_ref();
        if !(e > start) {
            return Err(range_error(
                end.span(),
                &key("end"),
                e.to_string(),
                &format!("must be a time after `start` = {start} s (leave `end` out for no end)"),
            ));
        }
    }
    for (k, f) in [("fade_in", &s.fade_in), ("fade_out", &s.fade_out)] {
        let v = *f.get_ref();
        if !(v >= 0.0 && v.is_finite()) {
            return Err(range_error(
                f.span(),
                &key(k),
                v.to_string(),
                "must be ≥ 0 and finite (s)",
            ));
        }
    }
    let (fade_in, fade_out) = (*s.fade_in.get_ref(), *s.fade_out.get_ref());
    if let Some(end) = s.end.as_ref().filter(|e| e.get_ref().is_finite()) {
        let window = *end.get_ref() - start;
        if fade_in + fade_out > window {
            let f = if fade_out > 0.0 { &s.fade_out } else { &s.fade_in };
            return Err(range_error(
                f.span(),
                &key("fade_in + fade_out"),
                (fade_in + fade_out).to_string(),
                &format!(
                    "exceeds the set's window `end` − `start` = {window} s: shorten the fades or widen the window"
                ),
            ));
        }
    }
    Ok(())
}

pub(crate) fn check_control(
    c: &Control,
    range_error: &RangeErrorFn<'_>,
    path: &Path,
    text: &str,
) -> Result<(), SceneError> {
    let pos = |s: &Spanned<f64>, key: &str| -> Result<(), SceneError> {
        let v = *s.get_ref();
        if v > 0.0 && v.is_finite() {
            Ok(())
        } else {
            Err(range_error(
                s.span(),
                key,
                v.to_string(),
                "must be a positive finite number",
            ))
        }
    };
    let build = |what: String| SceneError::Build {
        file: path.display().to_string(),
        what,
    };
    let mode = c.mode.get_ref();
    if !["off", "direct", "detail_preserving"].contains(&mode.as_str()) {
        return Err(range_error(
            c.mode.span(),
            "control.mode",
            format!("{mode:?}"),
            "accepted \"off\", \"direct\", \"detail_preserving\"",
        ));
    }
    if let Some(i) = &c.interval {
        let iv = *i.get_ref();
        if !(1..=1_000_000).contains(&iv) {
            return Err(range_error(
                i.span(),
                "control.interval",
                iv.to_string(),
                "accepted range 1 ..= 1000000 steps",
            ));
        }
    }
    if let Some(n) = &c.node_spacing {
        let v = *n.get_ref();
        if !(0..=2).contains(&v) {
            return Err(range_error(
                n.span(),
                "control.node_spacing",
                v.to_string(),
                "accepted 0 (chosen from the radii), 1 (every cell) or 2",
            ));
        }
    }
    for (k, s) in c.set.iter().enumerate() {
        if let Some(first) = c.set[..k].iter().position(|t| t.name == s.name) {
            let at = |j: usize| set_line(j, text).map_or(String::new(), |l| format!(" (line {l})"));
            return Err(build(format!(
                "[[control.set]] `{}` is the name of sets {}{} and {}{}: give each set its own name (the run's \
                 messages and cautions name sets by it)",
                s.name,
                first + 1,
                at(first),
                k + 1,
                at(k)
            )));
        }
        let label = set_label(&s.name, k, text);
        let n = usize::from(s.points.is_some())
            + usize::from(s.grid.is_some())
            + usize::from(s.sphere.is_some())
            + usize::from(s.mesh.is_some())
            + usize::from(s.recording.is_some())
            + usize::from(s.rotating_column.is_some())
            + usize::from(s.vortex_ring.is_some());
        if n != 1 {
            return Err(build(format!(
                "{}: give exactly one source of `points`, `grid`, `sphere`, `mesh`, `recording`, \
                 `rotating_column`, `vortex_ring` (got {n})",
                label
            )));
        }
        let moving =
            s.recording.is_some() || s.sequence.is_some() || s.rotating_column.is_some() || s.vortex_ring.is_some();
        if s.path.is_some() && moving {
            return Err(build(format!(
                "{}: `path` moves a still cloud (`points`, `grid`, `sphere` or a `mesh` without \
                 `sequence`); this source moves by itself: remove `path`",
                label
            )));
        }
        if s.velocity != [0.0; 3] && (s.path.is_some() || moving || s.mesh.is_some()) {
            return Err(build(format!(
                "{}: `velocity` applies to still `points`, `grid` and `sphere` sets; {}",
                label,
                if s.path.is_some() {
                    "along a `path` the velocities come from the motion: remove `velocity`"
                } else {
                    "this source gives its own velocities: remove `velocity`"
                }
            )));
        }
        if s.points.as_ref().is_some_and(Vec::is_empty) {
            return Err(build(format!(
                "{}: `points = []` holds no control particle; give at least one point or \
                 remove the set",
                label
            )));
        }
        if let Some(q) = &s.sequence {
            let q = q.get_ref();
            if s.mesh.is_none() {
                return Err(build(format!(
                    "{}: `sequence` animates a `mesh` set; give `mesh` (its first frame) too",
                    label
                )));
            }
            if q.frames[1] < q.frames[0] || !(q.fps > 0.0 && q.fps.is_finite()) {
                return Err(build(format!(
                    "{}: sequence frames {:?} must be [first, last] with first ≤ last and fps = {} positive",
                    label, q.frames, q.fps
                )));
            }
        }
        if let Some(g) = &s.grid {
            let c = g.count.get_ref();
            if c.iter().any(|&k| !(1..=1000).contains(&k)) {
                return Err(range_error(
                    g.count.span(),
                    "grid.count",
                    format!("{c:?}"),
                    "each count in 1 ..= 1000",
                ));
            }
        }
        if let Some(sp) = &s.spacing {
            pos(sp, &format!("control.set `{}` spacing", s.name))?;
        }
        if let Some(r) = &s.radius {
            pos(r, &format!("control.set `{}` radius", s.name))?;
        }
        pos(&s.scale, &format!("control.set `{}` scale", s.name))?;
        let wv = *s.w_v.get_ref();
        if !(wv >= 0.0 && wv.is_finite()) {
            return Err(range_error(
                s.w_v.span(),
                "w_v",
                wv.to_string(),
                "must be ≥ 0 and finite (1/s)",
            ));
        }
        check_timing(s, range_error)?;
        if let Some(r) = &s.recording {
            let e = *r.every.get_ref();
            if e < 1 {
                return Err(range_error(
                    r.every.span(),
                    "recording.every",
                    e.to_string(),
                    "must be ≥ 1",
                ));
            }
        }
    }
    Ok(())
}
