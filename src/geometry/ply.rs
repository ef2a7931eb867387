//! PLY (Stanford polygon format): writing of a [`TriMesh`] or a point cloud
//! (ASCII or binary little-endian), and reading of triangle and polygon
//! meshes.
//!
//! Written files have `element vertex` with `float x, y, z` (and for point
//! clouds optionally `float nx, ny, nz`) and `element face` with
//! `list uchar int vertex_indices`, which ParaView, Blender and Houdini read.
//!
//! The reader takes `ascii`, `binary_little_endian` and `binary_big_endian`
//! files with any scalar property types; it keeps `x, y, z` of `vertex` and
//! the `vertex_indices` (or `vertex_index`) list of `face`, fan-triangulates
//! polygons, and skips every other property and element (an ASCII body has
//! one element row per line, as every writer emits). Errors name the
//! header or ASCII body line, or the byte offset in a binary body.

use super::error::MeshError;
use super::mesh::TriMesh;
use glam::Vec3;
use std::io::Write;
use std::path::Path;

/// Body encoding of a written PLY file.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum PlyFormat {
    Ascii,
    BinaryLittleEndian,
}

fn header(
    out: &mut impl Write,
    format: PlyFormat,
    vertices: usize,
    normals: bool,
    faces: Option<usize>,
) -> std::io::Result<()> {
    let f = match format {
        PlyFormat::Ascii => "ascii",
        PlyFormat::BinaryLittleEndian => "binary_little_endian",
    };
    writeln!(
        out,
        "ply\nformat {f} 1.0\ncomment detailflow\nelement vertex {vertices}"
    )?;
    writeln!(out, "property float x\nproperty float y\nproperty float z")?;
    if normals {
        writeln!(out, "property float nx\nproperty float ny\nproperty float nz")?;
    }
    if let Some(n) = faces {
        writeln!(out, "element face {n}\nproperty list uchar int vertex_indices")?;
    }
    writeln!(out, "end_header")
}

/// Writes `mesh` as PLY.
///
/// # Errors
/// What the writer reports; `InvalidInput` past 2³¹ vertices (`int` indices).
pub fn write_ply_to(mesh: &TriMesh, format: PlyFormat, mut out: impl Write) -> std::io::Result<()> {
    if mesh.positions().len() > i32::MAX as usize {
        return Err(std::io::Error::new(
            std::io::ErrorKind::InvalidInput,
            "PLY int indices: at most 2^31 vertices",
        ));
    }
    header(
        &mut out,
        format,
        mesh.positions().len(),
        false,
        Some(mesh.triangles().len()),
    )?;
    write_vertices(&mut out, format, mesh.positions(), None)?;
    for t in mesh.triangles() {
        match format {
            PlyFormat::Ascii => writeln!(out, "3 {} {} {}", t[0], t[1], t[2])?,
            PlyFormat::BinaryLittleEndian => {
                let mut rec = [3u8; 13];
                for (k, &i) in t.iter().enumerate() {
                    rec[1 + 4 * k..5 + 4 * k].copy_from_slice(&(i as i32).to_le_bytes());
                }
                out.write_all(&rec)?;
            }
        }
    }
    Ok(())
}

/// Writes points (with normals when given, same length) as a PLY point cloud.
///
/// # Errors
/// What the writer reports; `InvalidInput` when the normals' length differs.
pub fn write_ply_points_to(
    points: &[Vec3],
    normals: Option<&[Vec3]>,
    format: PlyFormat,
    mut out: impl Write,
) -> std::io::Result<()> {
    if normals.is_some_and(|n| n.len() != points.len()) {
        return Err(std::io::Error::new(
            std::io::ErrorKind::InvalidInput,
            "one normal per point",
        ));
    }
    header(&mut out, format, points.len(), normals.is_some(), None)?;
    write_vertices(&mut out, format, points, normals)
}

fn write_vertices(out: &mut impl Write, format: PlyFormat, p: &[Vec3], n: Option<&[Vec3]>) -> std::io::Result<()> {
    for (i, v) in p.iter().enumerate() {
        let vals = std::iter::once(*v).chain(n.map(|n| n[i]));
        match format {
            PlyFormat::Ascii => {
                let s: Vec<String> = vals.flat_map(|v| v.to_array()).map(|c| c.to_string()).collect();
                writeln!(out, "{}", s.join(" "))?;
            }
            PlyFormat::BinaryLittleEndian => {
                for c in vals.flat_map(|v| v.to_array()) {
                    out.write_all(&c.to_le_bytes())?;
                }
            }
        }
    }
    Ok(())
}

/// Writes `mesh` to a PLY file.
///
/// # Errors
/// [`MeshError::Io`] naming the file.
pub fn write_ply(mesh: &TriMesh, path: impl AsRef<Path>, format: PlyFormat) -> Result<(), MeshError> {
    let file = path.as_ref().display().to_string();
    let f = std::fs::File::create(path.as_ref()).map_err(|e| MeshError::io(&file, e))?;
    let mut w = std::io::BufWriter::new(f);
    write_ply_to(mesh, format, &mut w)
        .and_then(|_| w.flush())
        .map_err(|e| MeshError::io(&file, e))
}

/// Reads a PLY mesh file.
///
/// # Errors
/// [`MeshError`] naming the file and the line or byte offset of the problem.
pub fn read_ply(path: impl AsRef<Path>) -> Result<TriMesh, MeshError> {
    let file = path.as_ref().display().to_string();
    let bytes = std::fs::read(path.as_ref()).map_err(|e| MeshError::io(&file, e))?;
    parse_ply(&bytes, &file)
}

#[derive(Clone, Copy, Debug, PartialEq)]
enum Ty {
    I8,
    U8,
    I16,
    U16,
    I32,
    U32,
    F32,
    F64,
}

impl Ty {
    fn parse(s: &str) -> Option<Ty> {
        Some(match s {
            "char" | "int8" => Ty::I8,
            "uchar" | "uint8" => Ty::U8,
            "short" | "int16" => Ty::I16,
            "ushort" | "uint16" => Ty::U16,
            "int" | "int32" => Ty::I32,
            "uint" | "uint32" => Ty::U32,
            "float" | "float32" => Ty::F32,
            "double" | "float64" => Ty::F64,
            _ => return None,
        })
    }

    fn size(self) -> usize {
        match self {
            Ty::I8 | Ty::U8 => 1,
            Ty::I16 | Ty::U16 => 2,
            Ty::I32 | Ty::U32 | Ty::F32 => 4,
            Ty::F64 => 8,
        }
    }

    fn decode(self, b: &[u8], little: bool) -> f64 {
        macro_rules! num {
            ($t:ty, $n:expr) => {{
                let a: [u8; $n] = b[..$n].try_into().expect("length checked by the caller");
                (if little {
                    <$t>::from_le_bytes(a)
                } else {
                    <$t>::from_be_bytes(a)
                }) as f64
            }};
        }
        match self {
            Ty::I8 => b[0] as i8 as f64,
            Ty::U8 => b[0] as f64,
            Ty::I16 => num!(i16, 2),
            Ty::U16 => num!(u16, 2),
            Ty::I32 => num!(i32, 4),
            Ty::U32 => num!(u32, 4),
            Ty::F32 => num!(f32, 4),
            Ty::F64 => num!(f64, 8),
        }
    }
}

struct Property {
    name: String,
    /// `Some(count type)` for a list.
    list: Option<Ty>,
    ty: Ty,
}

struct Element {
    name: String,
    count: usize,
    props: Vec<Property>,
}

/// Parses PLY bytes; `file` is the name used in messages.
///
/// # Errors
/// As [`read_ply`].
pub fn parse_ply(bytes: &[u8], file: &str) -> Result<TriMesh, MeshError> {
    let syntax = |line: usize, what: String| MeshError::Syntax {
        file: file.to_owned(),
        line,
        what,
    };
    // Header.
    let mut pos = 0;
    let mut line = 0;
    let mut format = None;
    let mut elements: Vec<Element> = Vec::new();
    loop {
        line += 1;
        let end = bytes[pos..]
            .iter()
            .position(|&b| b == b'\n')
            .map(|e| pos + e)
            .ok_or_else(|| {
                syntax(
                    line,
                    "file ends inside the header; a PLY header ends with `end_header`".into(),
                )
            })?;
        let text = std::str::from_utf8(&bytes[pos..end])
            .map_err(|_| syntax(line, "header line is not UTF-8 text".into()))?
            .trim_end_matches('\r');
        pos = end + 1;
        let t: Vec<&str> = text.split_ascii_whitespace().collect();
        if line == 1 {
            if t != ["ply"] {
                return Err(syntax(1, "not a PLY file: the first line must be `ply`".into()));
            }
            continue;
        }
        match t.as_slice() {
            [] | ["comment", ..] | ["obj_info", ..] => {}
            ["format", f, "1.0"] => {
                format = Some(match *f {
                    "ascii" => None,
                    "binary_little_endian" => Some(true),
                    "binary_big_endian" => Some(false),
                    _ => {
                        return Err(syntax(
                            line,
                            format!("unknown format `{f}`; use ascii or binary_little_endian"),
                        ))
                    }
                })
            }
            ["element", name, count] => {
                let count = count
                    .parse()
                    .map_err(|_| syntax(line, format!("`{count}` is not an element count")))?;
                elements.push(Element {
                    name: name.to_string(),
                    count,
                    props: Vec::new(),
                });
            }
            ["property", rest @ ..] => {
                let el = elements
                    .last_mut()
                    .ok_or_else(|| syntax(line, "property before any element".into()))?;
                let ty = |s: &str| Ty::parse(s).ok_or_else(|| syntax(line, format!("unknown property type `{s}`")));
                let prop = match rest {
                    ["list", c, i, name] => Property {
                        name: name.to_string(),
                        list: Some(ty(c)?),
                        ty: ty(i)?,
                    },
                    [s, name] => Property {
                        name: name.to_string(),
                        list: None,
                        ty: ty(s)?,
                    },
                    _ => {
                        return Err(syntax(
                            line,
                            "write `property TYPE NAME` or `property list TYPE TYPE NAME`".into(),
                        ))
                    }
                };
                el.props.push(prop);
            }
            ["end_header"] => break,
            _ => {
                let s: String = text.chars().take(30).collect();
                return Err(syntax(line, format!("unexpected header line `{s}`")));
            }
        }
    }
    let format = format.ok_or_else(|| syntax(line, "the header has no `format` line".into()))?;
    let mut body = Body {
        bytes,
        pos,
        line,
        format,
        file,
    };
    let mut positions: Vec<Vec3> = Vec::new();
    let mut triangles: Vec<[u32; 3]> = Vec::new();
    let mut seen_vertex = false;
    let mut values: Vec<f64> = Vec::new();
    for el in &elements {
        let is_vertex = el.name == "vertex";
        let is_face = el.name == "face";
        let xyz: Vec<Option<usize>> = ["x", "y", "z"]
            .iter()
            .map(|n| el.props.iter().position(|p| p.name == *n && p.list.is_none()))
            .collect();
        let list = el
            .props
            .iter()
            .position(|p| p.list.is_some() && (p.name == "vertex_indices" || p.name == "vertex_index"));
        if is_vertex {
            if xyz.iter().any(Option::is_none) {
                return Err(syntax(line, "element vertex needs float properties x, y and z".into()));
            }
            seen_vertex = true;
            positions.reserve(el.count.min(bytes.len()));
        }
        if is_face && list.is_none() {
            return Err(syntax(line, "element face needs a list property vertex_indices".into()));
        }
        if is_face && !seen_vertex {
            return Err(syntax(line, "element face comes before element vertex".into()));
        }
        if el.props.is_empty() && body.format.is_some() {
            continue; // rows of no bytes
        }
        for row in 0..el.count {
            body.start_row()?;
            let mut face: Vec<u32> = Vec::new();
            let mut xyz_row = [0f64; 3];
            for (k, p) in el.props.iter().enumerate() {
                let n = match p.list {
                    Some(c) => {
                        let n = body.value(c)?;
                        if !(n >= 0.0 && n.fract() == 0.0) {
                            return Err(body.error(format!("list length {n} is not a count")));
                        }
                        n as usize
                    }
                    None => 1,
                };
                values.clear();
                for _ in 0..n {
                    values.push(body.value(p.ty)?);
                }
                if is_vertex && p.list.is_none() {
                    for a in 0..3 {
                        if xyz[a] == Some(k) {
                            xyz_row[a] = values[0];
                        }
                    }
                }
                if is_face && Some(k) == list {
                    for &v in &values {
                        if !(v >= 0.0 && v.fract() == 0.0 && (v as usize) < positions.len()) {
                            return Err(body.error(format!(
                                "face {row} refers to vertex {v} but only {} vertices are defined",
                                positions.len()
                            )));
                        }
                        face.push(v as u32);
                    }
                }
            }
            body.end_row()?;
            if is_vertex {
                let v = Vec3::new(xyz_row[0] as f32, xyz_row[1] as f32, xyz_row[2] as f32);
                if !v.is_finite() {
                    return Err(body.error(format!("vertex {row} has a coordinate that overflows f32")));
                }
                if positions.len() >= u32::MAX as usize {
                    return Err(body.error("more than 4294967295 vertices".into()));
                }
                positions.push(v);
            }
            if is_face {
                if face.len() < 3 {
                    return Err(body.error(format!(
                        "face {row} has {} vertices; a face needs at least 3",
                        face.len()
                    )));
                }
                triangles.extend((1..face.len() - 1).map(|k| [face[0], face[k], face[k + 1]]));
            }
        }
    }
    body.finish()?;
    if triangles.is_empty() {
        return Err(MeshError::Empty {
            file: file.to_owned(),
            hint: "a PLY mesh needs an element face",
        });
    }
    Ok(TriMesh::new(positions, triangles).expect("face indices were checked while reading"))
}

/// Cursor over the body, ASCII (by lines) or binary.
struct Body<'a> {
    bytes: &'a [u8],
    pos: usize,
    line: usize,
    /// `None`: ASCII; `Some(little_endian)`: binary.
    format: Option<bool>,
    file: &'a str,
}

impl Body<'_> {
    fn error(&self, what: String) -> MeshError {
        match self.format {
            None => MeshError::Syntax {
                file: self.file.to_owned(),
                line: self.line,
                what,
            },
            Some(_) => MeshError::Binary {
                file: self.file.to_owned(),
                offset: self.pos as u64,
                what,
            },
        }
    }

    fn start_row(&mut self) -> Result<(), MeshError> {
        if self.format.is_none() {
            // Skip blank lines; a row is one line.
            loop {
                if self.pos >= self.bytes.len() {
                    return Err(self.error("file ends before all elements the header declares".into()));
                }
                self.line += 1;
                let end = self.line_end();
                if self.bytes[self.pos..end].iter().any(|b| !b.is_ascii_whitespace()) {
                    return Ok(());
                }
                self.pos = (end + 1).min(self.bytes.len());
            }
        }
        Ok(())
    }

    /// After the last element: nothing but blank lines (ASCII) or nothing at all (binary) may
    /// follow, else the header's counts and the data disagree.
    fn finish(&mut self) -> Result<(), MeshError> {
        let rest = &self.bytes[self.pos.min(self.bytes.len())..];
        let extra = match self.format {
            None => rest.iter().any(|b| !b.is_ascii_whitespace()),
            Some(_) => !rest.is_empty(),
        };
        if extra {
            if self.format.is_none() {
                self.line += 1 + rest
                    .iter()
                    .take_while(|b| b.is_ascii_whitespace())
                    .filter(|&&b| b == b'\n')
                    .count();
            }
            return Err(self.error(format!(
                "data after the elements the header declares ({} more bytes); the element counts or the file \
                 are wrong",
                rest.len()
            )));
        }
        Ok(())
    }

    fn end_row(&mut self) -> Result<(), MeshError> {
        if self.format.is_none() {
            let end = self.line_end();
            if self.bytes[self.pos..end].iter().any(|b| !b.is_ascii_whitespace()) {
                return Err(self.error("more values on the line than the element's properties".into()));
            }
            self.pos = (end + 1).min(self.bytes.len());
        }
        Ok(())
    }

    fn line_end(&self) -> usize {
        self.bytes[self.pos..]
            .iter()
            .position(|&b| b == b'\n')
            .map_or(self.bytes.len(), |e| self.pos + e)
    }

    fn value(&mut self, ty: Ty) -> Result<f64, MeshError> {
        let v = match self.format {
            Some(little) => {
                if self.bytes.len() - self.pos < ty.size() {
                    return Err(self.error("file truncated: it ends inside the element data".into()));
                }
                let v = ty.decode(&self.bytes[self.pos..], little);
                self.pos += ty.size();
                v
            }
            None => {
                let end = self.line_end();
                let rest = &self.bytes[self.pos..end];
                let skip = rest.iter().position(|b| !b.is_ascii_whitespace()).unwrap_or(rest.len());
                let len = rest[skip..]
                    .iter()
                    .position(|b| b.is_ascii_whitespace())
                    .unwrap_or(rest.len() - skip);
                let tok = std::str::from_utf8(&rest[skip..skip + len]).unwrap_or("?");
                if tok.is_empty() {
                    return Err(self.error("fewer values on the line than the element's properties".into()));
                }
                let v: f64 = tok
                    .parse()
                    .map_err(|_| self.error(format!("`{tok}` is not a number")))?;
                self.pos += skip + len;
                v
            }
        };
        if !v.is_finite() {
            return Err(self.error("value is not a finite number".into()));
        }
        Ok(v)
    }
}
