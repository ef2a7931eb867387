//! Wavefront OBJ: reading (`v` and `f` lines) and writing of a [`TriMesh`].
//!
//! Reading keeps positions (`v x y z`, extra numbers such as `w` or vertex
//! colours ignored) and faces (`f a b c ...`, each reference `i`, `i/t`,
//! `i//n` or `i/t/n`, only `i` used; negative indices count back from the
//! last vertex defined). Polygons are fan-triangulated from their first
//! vertex, which is right for convex polygons. Texture coordinates, normals,
//! groups, objects, smoothing groups, materials, lines, points and comments
//! are ignored; free-form geometry and unknown statements are refused, so
//! nothing is dropped silently. A line ending in `\` continues on the next;
//! a UTF-8 byte-order mark at the start is skipped.
//! The reader returns the mesh as written; it does not check closedness.

use super::error::MeshError;
use super::mesh::TriMesh;
use glam::Vec3;
use std::io::Write;
use std::path::Path;

/// Statements read and ignored.
const IGNORED: &[&str] = &[
    "vt",
    "vn",
    "vp",
    "g",
    "o",
    "s",
    "usemtl",
    "mtllib",
    "l",
    "p",
    "usemap",
    "maplib",
    "lod",
    "bevel",
    "c_interp",
    "d_interp",
    "shadow_obj",
    "trace_obj",
];

/// Free-form statements, refused.
const FREE_FORM: &[&str] = &[
    "cstype", "deg", "bmat", "step", "curv", "curv2", "surf", "parm", "trim", "hole", "scrv", "sp", "end", "con",
];

/// Reads an OBJ file.
///
/// # Errors
/// [`MeshError`] naming the file and line of the first problem.
pub fn read_obj(path: impl AsRef<Path>) -> Result<TriMesh, MeshError> {
    let file = path.as_ref().display().to_string();
    let bytes = std::fs::read(path.as_ref()).map_err(|e| MeshError::io(&file, e))?;
    parse_obj(&bytes, &file)
}

/// Parses OBJ text; `file` is the name used in error messages.
///
/// # Errors
/// [`MeshError`] naming `file` and the line of the first problem.
pub fn parse_obj(bytes: &[u8], file: &str) -> Result<TriMesh, MeshError> {
    let syntax = |line: usize, what: String| MeshError::Syntax {
        file: file.to_owned(),
        line,
        what,
    };
    let mut positions: Vec<Vec3> = Vec::new();
    let mut triangles: Vec<[u32; 3]> = Vec::new();
    let mut face: Vec<u32> = Vec::new();
    let mut joined = String::new();
    let mut start_line = 0;
    let bytes = bytes.strip_prefix(b"\xEF\xBB\xBF").unwrap_or(bytes); // UTF-8 byte-order mark
    for (n, raw) in bytes.split(|&b| b == b'\n').enumerate() {
        let raw = raw.strip_suffix(b"\r").unwrap_or(raw);
        let text = std::str::from_utf8(raw).map_err(|_| {
            syntax(
                n + 1,
                "line is not UTF-8 text; an OBJ file is text (is this a binary file?)".into(),
            )
        })?;
        if joined.is_empty() {
            start_line = n + 1;
        }
        if let Some(head) = text.strip_suffix('\\') {
            joined.push_str(head);
            joined.push(' ');
            continue;
        }
        joined.push_str(text);
        let line = start_line;
        let stmt = joined.split('#').next().unwrap_or("");
        let mut tokens = stmt.split_ascii_whitespace();
        match tokens.next() {
            None => {}
            Some("v") => {
                let mut xyz = [0f32; 3];
                for (k, c) in xyz.iter_mut().enumerate() {
                    let t = tokens.next().ok_or_else(|| {
                        syntax(
                            line,
                            format!("expected 3 coordinates after `v`, found {k}; write `v x y z`"),
                        )
                    })?;
                    *c = t
                        .parse::<f32>()
                        .map_err(|_| syntax(line, format!("`{t}` is not a number")))?;
                    if !c.is_finite() {
                        return Err(syntax(
                            line,
                            format!("coordinate `{t}` is not a finite number (or overflows f32)"),
                        ));
                    }
                }
                if positions.len() >= u32::MAX as usize {
                    return Err(syntax(line, "more than 4294967295 vertices".into()));
                }
                positions.push(Vec3::from_array(xyz));
            }
            Some("f") => {
                face.clear();
                for t in tokens {
                    let head = t.split('/').next().unwrap_or("");
                    let count = positions.len();
                    let index: i64 = head.parse().map_err(|_| {
                        let digits = head.strip_prefix('-').unwrap_or(head);
                        let what = if !digits.is_empty() && digits.bytes().all(|b| b.is_ascii_digit()) {
                            // an integer past i64: out of range, not malformed
                            format!("face refers to vertex {head} but only {count} vertices are defined; fix the index")
                        } else {
                            format!("`{t}` is not a vertex reference; write `i`, `i/t`, `i//n` or `i/t/n`")
                        };
                        syntax(line, what)
                    })?;
                    let resolved = match index {
                        0 => {
                            return Err(syntax(
                                line,
                                "vertex index 0 is not valid: OBJ indices start at 1 (or count back from -1)".into(),
                            ))
                        }
                        i if i > 0 && (i as u64) <= count as u64 => i - 1,
                        i if i < 0 && i.unsigned_abs() <= count as u64 => count as i64 + i,
                        _ => {
                            return Err(MeshError::IndexOutOfRange {
                                file: file.to_owned(),
                                line,
                                index,
                                count,
                            })
                        }
                    };
                    face.push(resolved as u32);
                }
                if face.len() < 3 {
                    return Err(syntax(
                        line,
                        format!("a face needs at least 3 vertices, found {}", face.len()),
                    ));
                }
                triangles.extend((1..face.len() - 1).map(|k| [face[0], face[k], face[k + 1]]));
            }
            Some(k) if IGNORED.contains(&k) => {}
            Some(k) if FREE_FORM.contains(&k) => {
                return Err(syntax(
                    line,
                    format!("free-form geometry (`{k}`) is not supported; export as polygons"),
                ))
            }
            Some(k) => {
                let k: String = k.chars().take(20).collect();
                return Err(syntax(
                    line,
                    format!("unknown statement `{k}`; OBJ lines start with v, f, vt, vn, g, o, s, usemtl, l or #"),
                ));
            }
        }
        joined.clear();
    }
    if triangles.is_empty() {
        return Err(MeshError::Empty {
            file: file.to_owned(),
            hint: "an OBJ mesh needs `v` lines and `f` lines",
        });
    }
    Ok(TriMesh::new(positions, triangles).expect("face indices were checked while reading"))
}

/// Writes `mesh` as OBJ text (`v` lines with round-trip exact numbers, then
/// 1-based `f` lines).
///
/// # Errors
/// What the writer reports.
pub fn write_obj_to(mesh: &TriMesh, mut out: impl Write) -> std::io::Result<()> {
    writeln!(
        out,
        "# detailflow TriMesh: {} vertices, {} triangles",
        mesh.positions().len(),
        mesh.triangles().len()
    )?;
    for p in mesh.positions() {
        writeln!(out, "v {} {} {}", p.x, p.y, p.z)?;
    }
    for t in mesh.triangles() {
        writeln!(out, "f {} {} {}", t[0] + 1, t[1] + 1, t[2] + 1)?;
    }
    Ok(())
}

/// Writes `mesh` to an OBJ file.
///
/// # Errors
/// [`MeshError::Io`] naming the file.
pub fn write_obj(mesh: &TriMesh, path: impl AsRef<Path>) -> Result<(), MeshError> {
    let file = path.as_ref().display().to_string();
    let f = std::fs::File::create(path.as_ref()).map_err(|e| MeshError::io(&file, e))?;
    let mut w = std::io::BufWriter::new(f);
    write_obj_to(mesh, &mut w)
        .and_then(|_| w.flush())
        .map_err(|e| MeshError::io(&file, e))
}
