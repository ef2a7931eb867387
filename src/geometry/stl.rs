//! STL: reading (ASCII and binary, told apart by content) and writing of a
//! [`TriMesh`].
//!
//! STL stores every triangle with its own three corners. The reader merges
//! corners with bitwise-equal coordinates into one vertex (exact; nothing
//! within a tolerance, `-0.0` equals `0.0`), which restores the shared
//! vertices closedness needs. The stored facet normals are ignored: the
//! orientation is the corner order (counter-clockwise seen from outside).
//!
//! **Which kind**: a file is ASCII when it starts with `solid` and its first
//! kilobyte is text (no control bytes but white space; UTF-8 names are fine)
//! containing `facet` or `endsolid` (some binary exporters
//! also start their header with `solid`); otherwise it is binary: an 80-byte
//! header, a little-endian `u32` triangle count `n`, then `n` records of 50
//! bytes (normal, three corners, 2 attribute bytes); the file must be
//! exactly `84 + 50·n` bytes long.

use super::error::MeshError;
use super::mesh::TriMesh;
use glam::Vec3;
use std::collections::HashMap;
use std::io::Write;
use std::path::Path;

/// Reads an STL file, ASCII or binary.
///
/// # Errors
/// [`MeshError`] naming the file and the line (ASCII) or byte offset
/// (binary) of the first problem.
pub fn read_stl(path: impl AsRef<Path>) -> Result<TriMesh, MeshError> {
    let file = path.as_ref().display().to_string();
    let bytes = std::fs::read(path.as_ref()).map_err(|e| MeshError::io(&file, e))?;
    parse_stl(&bytes, &file)
}

/// True when `bytes` are read as ASCII STL (see the module docs).
pub fn is_ascii_stl(bytes: &[u8]) -> bool {
    let head = &bytes[..bytes.len().min(1024)];
    let start = head.iter().position(|b| !b.is_ascii_whitespace()).unwrap_or(head.len());
    let text = &head[start..];
    text.len() >= 5
        && text[..5].eq_ignore_ascii_case(b"solid")
        && text
            .iter()
            .all(|&b| b >= 0x20 || b == b'\t' || b == b'\n' || b == b'\r' || b == 0x0c)
        && (contains(text, b"facet") || contains(text, b"endsolid"))
}

fn contains(hay: &[u8], needle: &[u8]) -> bool {
    hay.windows(needle.len()).any(|w| w.eq_ignore_ascii_case(needle))
}

/// Parses STL bytes, ASCII or binary; `file` is the name used in messages.
///
/// # Errors
/// As [`read_stl`].
pub fn parse_stl(bytes: &[u8], file: &str) -> Result<TriMesh, MeshError> {
    let corners = if is_ascii_stl(bytes) {
        parse_ascii(bytes, file)?
    } else {
        parse_binary(bytes, file)?
    };
    if corners.is_empty() {
        return Err(MeshError::Empty {
            file: file.to_owned(),
            hint: "the STL file declares no facets",
        });
    }
    Ok(weld_corners(&corners))
}

/// One vertex per distinct corner position, triangles in file order.
fn weld_corners(corners: &[[Vec3; 3]]) -> TriMesh {
    let mut index: HashMap<[u32; 3], u32> = HashMap::with_capacity(corners.len());
    let mut positions = Vec::new();
    let triangles = corners
        .iter()
        .map(|tri| {
            tri.map(|p| {
                let key = (p + Vec3::ZERO).to_array().map(f32::to_bits);
                *index.entry(key).or_insert_with(|| {
                    positions.push(p + Vec3::ZERO);
                    (positions.len() - 1) as u32
                })
            })
        })
        .collect();
    TriMesh::new(positions, triangles).expect("welded indices are in range")
}

fn parse_binary(bytes: &[u8], file: &str) -> Result<Vec<[Vec3; 3]>, MeshError> {
    let err = |offset: usize, what: String| MeshError::Binary {
        file: file.to_owned(),
        offset: offset as u64,
        what,
    };
    if bytes.len() < 84 {
        return Err(err(
            bytes.len(),
            format!(
                "file ends after {} bytes: too short for a binary STL (84-byte header and count) and not ASCII STL \
                 (which starts with `solid` and has `facet` lines)",
                bytes.len()
            ),
        ));
    }
    let n = u32::from_le_bytes([bytes[80], bytes[81], bytes[82], bytes[83]]) as u64;
    let expected = 84 + 50 * n;
    if (bytes.len() as u64) < expected {
        let complete = (bytes.len() as u64 - 84) / 50;
        return Err(err(
            84 + 50 * complete as usize,
            format!(
                "binary STL truncated: the header declares {n} triangles ({expected} bytes) but the file has {} \
                 bytes, ending inside triangle {complete}; re-export the file",
                bytes.len()
            ),
        ));
    }
    if (bytes.len() as u64) > expected {
        return Err(err(
            expected as usize,
            format!(
                "binary STL has {} bytes after the {n} triangles its header declares; the count or the file is \
                 wrong (an ASCII STL must start with `solid` and contain `facet` lines)",
                bytes.len() as u64 - expected
            ),
        ));
    }
    let mut out = Vec::with_capacity(n as usize);
    for k in 0..n as usize {
        let rec = 84 + 50 * k;
        let mut tri = [Vec3::ZERO; 3];
        for (v, corner) in tri.iter_mut().enumerate() {
            let at = rec + 12 + 12 * v;
            let f = |o: usize| f32::from_le_bytes([bytes[o], bytes[o + 1], bytes[o + 2], bytes[o + 3]]);
            *corner = Vec3::new(f(at), f(at + 4), f(at + 8));
            if !corner.is_finite() {
                return Err(err(
                    at,
                    format!("corner {v} of triangle {k} has a non-finite coordinate (NaN or infinity)"),
                ));
            }
        }
        out.push(tri);
    }
    Ok(out)
}

fn parse_ascii(bytes: &[u8], file: &str) -> Result<Vec<[Vec3; 3]>, MeshError> {
    let syntax = |line: usize, what: String| MeshError::Syntax {
        file: file.to_owned(),
        line,
        what,
    };
    // Tokens with their line; the rest of a `solid`/`endsolid` line is a name.
    let mut tokens: Vec<(usize, &str)> = Vec::new();
    let mut last_line = 1;
    for (n, raw) in bytes.split(|&b| b == b'\n').enumerate() {
        let text = std::str::from_utf8(raw).map_err(|_| syntax(n + 1, "line is not UTF-8 text".into()))?;
        let mut it = text.split_ascii_whitespace();
        if let Some(first) = it.next() {
            last_line = n + 1;
            tokens.push((n + 1, first));
            if !first.eq_ignore_ascii_case("solid") && !first.eq_ignore_ascii_case("endsolid") {
                tokens.extend(it.map(|t| (n + 1, t)));
            }
        }
    }
    let mut cur = Cursor {
        tokens: &tokens,
        pos: 0,
        last_line,
        file,
    };
    let expect = |got: (usize, &str), want: &str| -> Result<(), MeshError> {
        if got.1.eq_ignore_ascii_case(want) {
            Ok(())
        } else {
            let t: String = got.1.chars().take(20).collect();
            Err(syntax(got.0, format!("expected `{want}`, found `{t}`")))
        }
    };
    let number = |got: (usize, &str)| -> Result<f32, MeshError> {
        let v: f32 = got
            .1
            .parse()
            .map_err(|_| syntax(got.0, format!("`{}` is not a number", got.1)))?;
        if v.is_finite() {
            Ok(v)
        } else {
            Err(syntax(
                got.0,
                format!("coordinate `{}` is not a finite number (or overflows f32)", got.1),
            ))
        }
    };
    let mut out = Vec::new();
    let mut corners: Vec<Vec3> = Vec::new();
    expect(cur.next("solid")?, "solid")?;
    loop {
        if cur.done() {
            return Err(syntax(last_line, "file ends inside a solid; add `endsolid`".into()));
        }
        let t = cur.next("facet")?;
        if t.1.eq_ignore_ascii_case("endsolid") {
            if cur.done() {
                return Ok(out);
            }
            expect(cur.next("solid")?, "solid")?;
            continue;
        }
        expect(t, "facet")?;
        expect(cur.next("normal")?, "normal")?;
        for _ in 0..3 {
            number(cur.next("a normal component")?)?;
        }
        expect(cur.next("outer")?, "outer")?;
        expect(cur.next("loop")?, "loop")?;
        corners.clear();
        let mut line = t.0;
        loop {
            let t = cur.next("vertex")?;
            if t.1.eq_ignore_ascii_case("endloop") {
                break;
            }
            expect(t, "vertex")?;
            line = t.0;
            let mut xyz = [0.0f32; 3];
            for (k, c) in xyz.iter_mut().enumerate() {
                let got = cur.next(["x", "y", "z"][k])?;
                // a short vertex line runs into the next keyword: say so at the vertex
                if got.0 != line && got.1.parse::<f32>().is_err() {
                    return Err(syntax(
                        line,
                        format!("`vertex` has {k} coordinate(s); a vertex needs three (x y z)"),
                    ));
                }
                *c = number(got)?;
            }
            corners.push(Vec3::from_array(xyz));
        }
        if corners.len() < 3 {
            return Err(syntax(
                line,
                format!("a facet needs at least 3 vertices, found {}", corners.len()),
            ));
        }
        out.extend((1..corners.len() - 1).map(|k| [corners[0], corners[k], corners[k + 1]]));
        expect(cur.next("endfacet")?, "endfacet")?;
    }
}

/// Tokens of an ASCII STL with the line each stands on.
struct Cursor<'a, 'b> {
    tokens: &'b [(usize, &'a str)],
    pos: usize,
    last_line: usize,
    file: &'b str,
}

impl<'a> Cursor<'a, '_> {
    fn done(&self) -> bool {
        self.pos >= self.tokens.len()
    }

    fn next(&mut self, want: &str) -> Result<(usize, &'a str), MeshError> {
        match self.tokens.get(self.pos) {
            Some(&t) => {
                self.pos += 1;
                Ok(t)
            }
            None => Err(MeshError::Syntax {
                file: self.file.to_owned(),
                line: self.last_line,
                what: format!("file ends where `{want}` was expected; the file is truncated"),
            }),
        }
    }
}

/// Writes `mesh` as binary STL (facet normals from the corner order).
///
/// # Errors
/// What the writer reports.
pub fn write_stl_binary_to(mesh: &TriMesh, mut out: impl Write) -> std::io::Result<()> {
    let mut header = [0u8; 80];
    let tag = b"detailflow binary STL";
    header[..tag.len()].copy_from_slice(tag);
    out.write_all(&header)?;
    out.write_all(&(mesh.triangles().len() as u32).to_le_bytes())?;
    for t in 0..mesh.triangles().len() {
        let mut rec = Vec::with_capacity(50);
        for p in std::iter::once(mesh.face_normal(t)).chain(mesh.corners(t)) {
            for c in p.to_array() {
                rec.extend_from_slice(&c.to_le_bytes());
            }
        }
        rec.extend_from_slice(&[0, 0]);
        out.write_all(&rec)?;
    }
    Ok(())
}

/// Writes `mesh` as ASCII STL.
///
/// # Errors
/// What the writer reports.
pub fn write_stl_ascii_to(mesh: &TriMesh, mut out: impl Write) -> std::io::Result<()> {
    writeln!(out, "solid detailflow")?;
    for t in 0..mesh.triangles().len() {
        let n = mesh.face_normal(t);
        writeln!(out, "  facet normal {} {} {}\n    outer loop", n.x, n.y, n.z)?;
        for p in mesh.corners(t) {
            writeln!(out, "      vertex {} {} {}", p.x, p.y, p.z)?;
        }
        writeln!(out, "    endloop\n  endfacet")?;
    }
    writeln!(out, "endsolid detailflow")
}

/// Writes `mesh` to an STL file, binary or ASCII.
///
/// # Errors
/// [`MeshError::Io`] naming the file.
pub fn write_stl(mesh: &TriMesh, path: impl AsRef<Path>, binary: bool) -> Result<(), MeshError> {
    let file = path.as_ref().display().to_string();
    let f = std::fs::File::create(path.as_ref()).map_err(|e| MeshError::io(&file, e))?;
    let mut w = std::io::BufWriter::new(f);
    let r = if binary {
        write_stl_binary_to(mesh, &mut w)
    } else {
        write_stl_ascii_to(mesh, &mut w)
    };
    r.and_then(|_| w.flush()).map_err(|e| MeshError::io(&file, e))
}
