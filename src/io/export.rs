//! Export of frame dumps for other tools, into numbered files per frame:
//!
//! * LBM: VTK ImageData (`frame_0000.vti`, for ParaView) with every f32
//!   field, the liquid surface as OBJ (`surface_0000.obj`, marching cubes on
//!   `fill`), tracers as PLY point clouds (`tracers_0000.ply`);
//! * SPH: particles as PLY point clouds (`particles_0000.ply`: position,
//!   velocity, density; Blender, Houdini, MeshLab) or VTK UnstructuredGrid
//!   (`particles_0000.vtu`, ParaView).
//!
//! Frames are read through the validating reader in recovery mode: a damaged
//! dump exports its intact frames and the damage is reported.

use super::dump::{DumpError, ElemType, FrameReader, Plane, SolverKind};
use crate::geometry::write_obj;
use crate::lbm::shapes::surface_of_fill_at;
use std::fmt::Write as _;
use std::path::{Path, PathBuf};
use thiserror::Error;

/// What to write.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Format {
    /// VTK XML ImageData, ASCII.
    Vti,
    /// Liquid surface mesh.
    Obj,
    /// Point cloud, binary little-endian PLY: SPH particles or LBM tracers.
    Ply,
    /// VTK XML UnstructuredGrid of SPH particles, ASCII.
    Vtu,
}

/// An export that cannot be done.
#[derive(Debug, Error)]
pub enum ExportError {
    #[error(transparent)]
    Dump(#[from] DumpError),
    #[error("{path}: {what}")]
    Io { path: PathBuf, what: String },
    #[error("{0}: not an LBM dump; VTI and OBJ export need a lattice")]
    NotLattice(PathBuf),
    #[error("{0}: not an SPH dump; VTU export needs particles (PLY exports LBM tracers)")]
    NotParticles(PathBuf),
    #[error("{path}: the dump has no `{field}` field to export as points")]
    NoPoints { path: PathBuf, field: &'static str },
    #[error("{0}: the dump has no `fill` field (a run without a free surface has no liquid surface to export)")]
    NoFill(PathBuf),
    #[error("{path}: frame {frame} does not exist (the dump has {frames} frames)")]
    NoFrame { path: PathBuf, frame: u64, frames: u64 },
    #[error("{path}: frame {frame}: {reason}")]
    Counts { path: PathBuf, frame: u64, reason: String },
}

/// Export `frames` (all when `None`) of the dump at `dump` into `out`.
/// Returns the files written and the damage found, if any (as text).
///
/// # Errors
/// [`ExportError`] for an unreadable dump, a missing frame or field, or a
/// file that cannot be written.
pub fn export(
    dump: &Path,
    out: &Path,
    format: Format,
    frames: Option<&[u64]>,
) -> Result<(Vec<PathBuf>, Option<String>), ExportError> {
    let reader = FrameReader::recover(dump)?;
    let spec = reader.spec();
    let lattice = spec.solver == SolverKind::Lbm;
    match format {
        Format::Vti | Format::Obj if !lattice => return Err(ExportError::NotLattice(dump.to_path_buf())),
        Format::Vtu if lattice => return Err(ExportError::NotParticles(dump.to_path_buf())),
        _ => {}
    }
    let dims = spec.dims.map(|d| d as usize);
    std::fs::create_dir_all(out).map_err(|e| ExportError::Io {
        path: out.to_path_buf(),
        what: format!("cannot create the output folder: {e}"),
    })?;
    let available = reader.frames().len() as u64;
    let list: Vec<u64> = match frames {
        Some(f) => f.to_vec(),
        None => (0..available).collect(),
    };
    let mut written = Vec::new();
    for &k in &list {
        if k >= available {
            return Err(ExportError::NoFrame {
                path: dump.to_path_buf(),
                frame: k,
                frames: available,
            });
        }
        let path = match format {
            Format::Vti => {
                let p = out.join(format!("frame_{k:04}.vti"));
                write_vti(&reader, k, dims, spec.origin, &p)?;
                p
            }
            Format::Obj => {
                let fill = reader
                    .f32(k, "fill", 0)
                    .map_err(|_| ExportError::NoFill(dump.to_path_buf()))?;
                let cells = dims.iter().try_fold(1usize, |p, &d| p.checked_mul(d));
                if Some(fill.len()) != cells || cells == Some(0) {
                    return Err(ExportError::Counts {
                        path: dump.to_path_buf(),
                        frame: k,
                        reason: format!(
                            "`fill` has {} values, not one per cell of the {}×{}×{} field window",
                            fill.len(),
                            dims[0],
                            dims[1],
                            dims[2]
                        ),
                    });
                }
                let mesh = surface_of_fill_at(fill, dims, spec.origin, 2).map_err(|e| ExportError::Io {
                    path: dump.to_path_buf(),
                    what: e.to_string(),
                })?;
                let p = out.join(format!("surface_{k:04}.obj"));
                write_obj(&mesh, &p).map_err(|e| ExportError::Io {
                    path: p.clone(),
                    what: e.to_string(),
                })?;
                p
            }
            Format::Ply | Format::Vtu => {
                let (field, stem) = if lattice {
                    ("tracers", "tracers")
                } else {
                    ("positions", "particles")
                };
                let pos: Vec<&[f32]> = (0..3)
                    .map(|c| reader.f32(k, field, c))
                    .collect::<Result<_, _>>()
                    .map_err(|_| ExportError::NoPoints {
                        path: dump.to_path_buf(),
                        field,
                    })?;
                let vel: Option<Vec<&[f32]>> = (0..3).map(|c| reader.f32(k, "velocities", c).ok()).collect();
                let rho = reader.f32(k, "densities", 0).ok();
                // one entry per point in every field written
                let n = pos[0].len();
                let lens = pos.iter().map(|p| (field, p.len())).chain(
                    vel.iter()
                        .flatten()
                        .map(|v| ("velocities", v.len()))
                        .chain(rho.map(|r| ("densities", r.len()))),
                );
                for (name, len) in lens {
                    if len != n {
                        return Err(ExportError::Counts {
                            path: dump.to_path_buf(),
                            frame: k,
                            reason: format!("`{name}` has {len} entries, `{field}` {n}; one per point"),
                        });
                    }
                }
                let ext = if format == Format::Ply { "ply" } else { "vtu" };
                let p = out.join(format!("{stem}_{k:04}.{ext}"));
                let bytes = if format == Format::Ply {
                    points_ply(&pos, vel.as_deref(), rho)
                } else {
                    points_vtu(&pos, vel.as_deref(), rho).into_bytes()
                };
                std::fs::write(&p, bytes).map_err(|e| ExportError::Io {
                    path: p.clone(),
                    what: e.to_string(),
                })?;
                p
            }
        };
        written.push(path);
    }
    Ok((written, reader.damage().map(|d| d.to_string())))
}

/// One frame as VTK XML ImageData (point data at the cell centres).
fn write_vti(
    reader: &FrameReader,
    frame: u64,
    [nx, ny, nz]: [usize; 3],
    [ox, oy, oz]: [u32; 3],
    path: &Path,
) -> Result<(), ExportError> {
    let mut s = String::new();
    // the field window's first cell centre, in lattice cell units
    let origin = format!("{} {} {}", ox as f64 + 0.5, oy as f64 + 0.5, oz as f64 + 0.5);
    let ext = format!("0 {} 0 {} 0 {}", nx - 1, ny - 1, nz - 1);
    let _ = writeln!(s, "<?xml version=\"1.0\"?>");
    let _ = writeln!(
        s,
        "<VTKFile type=\"ImageData\" version=\"0.1\" byte_order=\"LittleEndian\">"
    );
    let _ = writeln!(
        s,
        "  <ImageData WholeExtent=\"{ext}\" Origin=\"{origin}\" Spacing=\"1 1 1\">"
    );
    let _ = writeln!(s, "    <Piece Extent=\"{ext}\">");
    let _ = writeln!(s, "      <PointData>");
    let n = nx * ny * nz;
    let counts = &reader.frame(frame)?.counts;
    for (fi, f) in reader.spec().fields.iter().enumerate() {
        // lattice fields only: tracers and checkpoint state have other counts
        if counts[fi] as usize != n {
            continue;
        }
        let comps = f.components as usize;
        let vtk_type = match f.elem {
            ElemType::F32 => "Float32",
            ElemType::U8 => "UInt8",
            ElemType::U32 => "UInt32",
        };
        let _ = writeln!(
            s,
            "        <DataArray type=\"{vtk_type}\" Name=\"{}\" NumberOfComponents=\"{comps}\" format=\"ascii\">",
            f.name
        );
        let planes: Vec<Plane<'_>> = (0..comps)
            .map(|c| reader.plane(frame, fi, c))
            .collect::<Result<_, _>>()?;
        for k in 0..n {
            for p in &planes {
                let _ = match p {
                    Plane::F32(v) => write!(s, "{} ", v[k]),
                    Plane::U8(v) => write!(s, "{} ", v[k]),
                    Plane::U32(v) => write!(s, "{} ", v[k]),
                };
            }
            if k % 16 == 15 || k + 1 == n {
                s.push('\n');
            }
        }
        let _ = writeln!(s, "        </DataArray>");
    }
    let _ = writeln!(s, "      </PointData>");
    let _ = writeln!(s, "    </Piece>");
    let _ = writeln!(s, "  </ImageData>");
    let _ = writeln!(s, "</VTKFile>");
    std::fs::write(path, s).map_err(|e| ExportError::Io {
        path: path.to_path_buf(),
        what: e.to_string(),
    })
}

/// Points with optional velocity and density as binary little-endian PLY.
fn points_ply(pos: &[&[f32]], vel: Option<&[&[f32]]>, rho: Option<&[f32]>) -> Vec<u8> {
    let n = pos[0].len();
    let mut head = format!("ply\nformat binary_little_endian 1.0\nelement vertex {n}\n");
    for c in ["x", "y", "z"] {
        head.push_str(&format!("property float {c}\n"));
    }
    if vel.is_some() {
        for c in ["vx", "vy", "vz"] {
            head.push_str(&format!("property float {c}\n"));
        }
    }
    if rho.is_some() {
        head.push_str("property float density\n");
    }
    head.push_str("end_header\n");
    let per = 3 + if vel.is_some() { 3 } else { 0 } + usize::from(rho.is_some());
    let mut out = Vec::with_capacity(head.len() + 4 * per * n);
    out.extend_from_slice(head.as_bytes());
    for i in 0..n {
        for c in pos {
            out.extend_from_slice(&c[i].to_le_bytes());
        }
        if let Some(v) = vel {
            for c in v {
                out.extend_from_slice(&c[i].to_le_bytes());
            }
        }
        if let Some(r) = rho {
            out.extend_from_slice(&r[i].to_le_bytes());
        }
    }
    out
}

/// Points as a VTK XML UnstructuredGrid of vertex cells, ASCII.
fn points_vtu(pos: &[&[f32]], vel: Option<&[&[f32]]>, rho: Option<&[f32]>) -> String {
    let n = pos[0].len();
    let mut s = String::new();
    let _ = writeln!(s, "<?xml version=\"1.0\"?>");
    let _ = writeln!(
        s,
        "<VTKFile type=\"UnstructuredGrid\" version=\"0.1\" byte_order=\"LittleEndian\">"
    );
    let _ = writeln!(
        s,
        "  <UnstructuredGrid>\n    <Piece NumberOfPoints=\"{n}\" NumberOfCells=\"{n}\">"
    );
    let _ = writeln!(
        s,
        "      <Points>\n        <DataArray type=\"Float32\" NumberOfComponents=\"3\" format=\"ascii\">"
    );
    for i in 0..n {
        let _ = writeln!(s, "{} {} {}", pos[0][i], pos[1][i], pos[2][i]);
    }
    let _ = writeln!(s, "        </DataArray>\n      </Points>");
    let _ = writeln!(
        s,
        "      <Cells>\n        <DataArray type=\"Int32\" Name=\"connectivity\" format=\"ascii\">"
    );
    for i in 0..n {
        let _ = writeln!(s, "{i}");
    }
    let _ = writeln!(
        s,
        "        </DataArray>\n        <DataArray type=\"Int32\" Name=\"offsets\" format=\"ascii\">"
    );
    for i in 0..n {
        let _ = writeln!(s, "{}", i + 1);
    }
    let _ = writeln!(
        s,
        "        </DataArray>\n        <DataArray type=\"UInt8\" Name=\"types\" format=\"ascii\">"
    );
    for _ in 0..n {
        let _ = writeln!(s, "1");
    }
    let _ = writeln!(s, "        </DataArray>\n      </Cells>\n      <PointData>");
    if let Some(v) = vel {
        let _ = writeln!(
            s,
            "        <DataArray type=\"Float32\" Name=\"velocity\" NumberOfComponents=\"3\" format=\"ascii\">"
        );
        for i in 0..n {
            let _ = writeln!(s, "{} {} {}", v[0][i], v[1][i], v[2][i]);
        }
        let _ = writeln!(s, "        </DataArray>");
    }
    if let Some(r) = rho {
        let _ = writeln!(
            s,
            "        <DataArray type=\"Float32\" Name=\"density\" format=\"ascii\">"
        );
        for x in r {
            let _ = writeln!(s, "{x}");
        }
        let _ = writeln!(s, "        </DataArray>");
    }
    let _ = writeln!(s, "      </PointData>\n    </Piece>\n  </UnstructuredGrid>\n</VTKFile>");
    s
}
