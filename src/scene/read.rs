//! Reading scene files, shared by both solvers' schemas ([`super::file`],
//! [`super::sph_file`]): the text, the TOML parse against a schema, line
//! numbers and range errors, paths relative to the scene file, and shapes
//! (boxes, spheres, closed meshes).

use super::file::{SceneError, ShapeEntry};
use std::path::{Path, PathBuf};

/// Line (1-based) of a byte offset into scene text.
pub(crate) fn line_of(text: &str, offset: usize) -> usize {
    1 + text[..offset.min(text.len())].matches('\n').count()
}

/// A range error at `span` of the scene file `path` with text `text`.
pub(crate) fn range_error_at(
    path: &Path,
    text: &str,
    span: std::ops::Range<usize>,
    key: &str,
    value: impl std::fmt::Display,
    what: &str,
) -> SceneError {
    SceneError::Range {
        file: path.display().to_string(),
        line: line_of(text, span.start),
        key: key.to_string(),
        value: value.to_string(),
        what: what.to_string(),
    }
}

/// A file named in the scene file `path`: next to it, or absolute as given.
pub(crate) fn relative_to(path: &Path, p: &str) -> PathBuf {
    let p = Path::new(p);
    if p.is_absolute() {
        p.to_path_buf()
    } else {
        path.parent().unwrap_or(Path::new(".")).join(p)
    }
}

/// The shape of entry `i` of `[[table]]` in the scene file `path` (text
/// `text`), in metres divided by `unit` (1 for metres, the cell size for
/// cell units). A box must have min below max on every axis; a mesh must
/// be closed.
// `!(max > min)` also refuses NaN on purpose
#[allow(clippy::neg_cmp_op_on_partial_ord)]
pub(crate) fn read_shape(
    e: &ShapeEntry,
    table: &str,
    i: usize,
    unit: f64,
    path: &Path,
    text: &str,
) -> Result<crate::geometry::Shape, SceneError> {
    use crate::geometry::{read_closed_mesh, Aabb, ClosedMesh, Shape, TriMesh};
    let build = |what: String| SceneError::Build {
        file: path.display().to_string(),
        what,
    };
    let v = |p: [f64; 3]| glam::Vec3::new((p[0] / unit) as f32, (p[1] / unit) as f32, (p[2] / unit) as f32);
    if let Some(spanned) = &e.cuboid {
        let b = spanned.get_ref();
        if (0..3).any(|a| !(b.max[a] > b.min[a])) {
            return Err(build(format!(
                "[[{table}]] entry {} (line {}): box min {:?} must lie below max {:?} on every axis",
                i + 1,
                line_of(text, spanned.span().start),
                b.min,
                b.max
            )));
        }
        return Ok(Shape::Box(Aabb::new(v(b.min), v(b.max))));
    }
    if let Some(s) = &e.sphere {
        let s = s.get_ref();
        return Ok(Shape::Sphere {
            centre: v(s.centre),
            radius: (*s.radius.get_ref() / unit) as f32,
        });
    }
    let m = e.mesh.as_ref().expect("checked: exactly one shape");
    let closed = read_closed_mesh(relative_to(path, m.get_ref())).map_err(|err| {
        build(format!(
            "[[{table}]] entry {} (line {}): {err}",
            i + 1,
            line_of(text, m.span().start)
        ))
    })?;
    if unit == 1.0 {
        return Ok(Shape::Mesh(std::sync::Arc::new(closed)));
    }
    let (mut pos, tris) = closed.mesh().clone().into_parts();
    for p in &mut pos {
        *p /= unit as f32;
    }
    let mesh = TriMesh::new(pos, tris).map_err(|e| build(e.to_string()))?;
    let closed = ClosedMesh::new(mesh).map_err(|e| build(e.to_string()))?;
    Ok(Shape::Mesh(std::sync::Arc::new(closed)))
}

/// `[[table]] entry N (line L)` for messages about entry `i` (0-based) of a shape table in scene
/// text `text`: the line of its shape key, or for an entry without one the line of the entry
/// itself (its `[[table]]` header; found in a second, span-keeping parse of the text).
pub(crate) fn entry_label(e: &ShapeEntry, table: &str, i: usize, text: &str) -> String {
    let at = (e.cuboid.as_ref().map(|s| s.span().start))
        .or(e.sphere.as_ref().map(|s| s.span().start))
        .or(e.mesh.as_ref().map(|s| s.span().start))
        .or_else(|| entry_start(text, &[table], i));
    match at {
        Some(at) => format!("[[{table}]] entry {} (line {})", i + 1, line_of(text, at)),
        None => format!("[[{table}]] entry {}", i + 1),
    }
}

/// Byte offset of entry `i` of the array of tables at the dotted key `table` (e.g. `["control",
/// "set"]`) in scene text `text` (its `[[…]]` header, or its `{ … }` in an inline array).
fn entry_start(text: &str, table: &[&str], i: usize) -> Option<usize> {
    use toml::de::{DeTable, DeValue};
    let doc = DeTable::parse(text).ok()?;
    let (last, outer) = table.split_last()?;
    let mut t = doc.get_ref();
    for k in outer {
        match t.get(*k)?.get_ref() {
            DeValue::Table(inner) => t = inner,
            _ => return None,
        }
    }
    match t.get(*last)?.get_ref() {
        DeValue::Array(a) => a.get(i).map(|v| v.span().start),
        _ => None,
    }
}

/// Line of entry `i` (0-based) of `[[control.set]]` in scene text `text`: its header's, or its
/// `{ … }`'s in an inline array.
pub(crate) fn set_line(i: usize, text: &str) -> Option<usize> {
    entry_start(text, &["control", "set"], i).map(|at| line_of(text, at))
}

/// `[[control.set]] `name` (line L)` for messages about entry `i` (0-based) of `[[control.set]]`
/// in scene text `text` ([`set_line`]).
pub(crate) fn set_label(name: &str, i: usize, text: &str) -> String {
    match set_line(i, text) {
        Some(l) => format!("[[control.set]] `{name}` (line {l})"),
        None => format!("[[control.set]] `{name}`"),
    }
}

/// The gravity check both solvers' scenes share: each component of `fluid.gravity` finite and
/// within ±1000 m/s², else a range error at its line in the scene file `path` (text `text`).
pub(crate) fn gravity_error(path: &Path, text: &str, g: &toml::Spanned<[f64; 3]>) -> Option<SceneError> {
    let v = g.get_ref();
    v.iter().any(|c| !(c.is_finite() && c.abs() <= 1e3)).then(|| {
        range_error_at(
            path,
            text,
            g.span(),
            "fluid.gravity",
            format!("{v:?}"),
            "every component must be finite and within ±1000 m/s² (Earth's: [0.0, -9.81, 0.0])",
        )
    })
}

/// The `[output]` checks both solvers' scenes share: `fps` finite and ≥ 0, where 0 means what
/// `run --fps 0` means (no frame dump: the run writes its summary only), so that a
/// `checkpoint` (checkpoints are frames of the dump) or `tracers` (written with the frames) asks
/// for what a dump-less run cannot give; `checkpoint` a positive time.
pub(crate) fn check_output(path: &Path, text: &str, o: &super::file::Output) -> Result<(), SceneError> {
    let at = |s: std::ops::Range<usize>, key: &str, value: String, what: &str| {
        range_error_at(path, text, s, key, value, what)
    };
    let fps = *o.fps.get_ref();
    if !(fps >= 0.0 && fps.is_finite()) {
        return Err(at(
            o.fps.span(),
            "output.fps",
            fps.to_string(),
            "must be 0 (no frame dump) or a positive finite number of frames per simulated second",
        ));
    }
    if let Some(c) = &o.checkpoint {
        let v = *c.get_ref();
        if !(v > 0.0 && v.is_finite()) {
            return Err(at(
                c.span(),
                "output.checkpoint",
                v.to_string(),
                "must be a positive finite number (s)",
            ));
        }
    }
    if fps == 0.0 {
        let none = format!(
            "`output.fps = 0` (line {}) writes no frame dump",
            line_of(text, o.fps.span().start)
        );
        if let Some(c) = &o.checkpoint {
            return Err(at(
                c.span(),
                "output.checkpoint",
                c.get_ref().to_string(),
                &format!("checkpoints are frames of the dump, and {none}: remove it or give `output.fps` above 0"),
            ));
        }
        if let Some(t) = &o.tracers {
            return Err(at(
                t.span(),
                "output.tracers",
                t.get_ref().to_string(),
                &format!("tracers are written with the frames, and {none}: remove it or give `output.fps` above 0"),
            ));
        }
    }
    Ok(())
}

/// The text of a scene file, or [`SceneError::Read`] naming it.
pub fn read_text(path: &Path) -> Result<String, SceneError> {
    std::fs::read_to_string(path).map_err(|reason| SceneError::Read {
        file: path.display().to_string(),
        reason,
    })
}

/// Scene text read against the schema `T`: unknown keys and wrong types are
/// [`SceneError::Parse`] with toml's line, column and snippet.
pub(crate) fn parse_toml<T: serde::de::DeserializeOwned>(text: &str, path: &Path) -> Result<T, SceneError> {
    toml::from_str(text).map_err(|e| SceneError::Parse {
        file: path.display().to_string(),
        message: e.to_string().trim_end().to_string(),
    })
}
