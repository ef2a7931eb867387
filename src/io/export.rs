//! Export of LBM frame dumps for other tools: VTK ImageData (`.vti`, for
//! ParaView) with every f32 field per frame, and the liquid surface as OBJ
//! (marching cubes on the `fill` field) per frame, into numbered files
//! (`frame_0000.vti`, `surface_0000.obj`, …).
//!
//! Frames are read through the validating reader in recovery mode: a damaged
//! dump exports its intact frames and the damage is reported.

use super::dump::{DumpError, ElemType, FrameReader, Plane, SolverKind};
use crate::geometry::write_obj;
use crate::lbm::shapes::surface_of_fill;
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
    #[error("{0}: the dump has no `fill` field (a run without a free surface has no liquid surface to export)")]
    NoFill(PathBuf),
    #[error("{path}: frame {frame} does not exist (the dump has {frames} frames)")]
    NoFrame { path: PathBuf, frame: u64, frames: u64 },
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
    if spec.solver != SolverKind::Lbm {
        return Err(ExportError::NotLattice(dump.to_path_buf()));
    }
    let dims = spec.dims.map(|d| d as usize);
    std::fs::create_dir_all(out).map_err(|e| ExportError::Io {
        path: out.to_path_buf(),
        what: e.to_string(),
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
                write_vti(&reader, k, dims, &p)?;
                p
            }
            Format::Obj => {
                let fill = reader
                    .f32(k, "fill", 0)
                    .map_err(|_| ExportError::NoFill(dump.to_path_buf()))?;
                let mesh = surface_of_fill(fill, dims, 2).map_err(|e| ExportError::Io {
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
        };
        written.push(path);
    }
    Ok((written, reader.damage().map(|d| d.to_string())))
}

/// One frame as VTK XML ImageData (point data at the cell centres).
fn write_vti(reader: &FrameReader, frame: u64, [nx, ny, nz]: [usize; 3], path: &Path) -> Result<(), ExportError> {
    let mut s = String::new();
    let ext = format!("0 {} 0 {} 0 {}", nx - 1, ny - 1, nz - 1);
    let _ = writeln!(s, "<?xml version=\"1.0\"?>");
    let _ = writeln!(
        s,
        "<VTKFile type=\"ImageData\" version=\"0.1\" byte_order=\"LittleEndian\">"
    );
    let _ = writeln!(
        s,
        "  <ImageData WholeExtent=\"{ext}\" Origin=\"0.5 0.5 0.5\" Spacing=\"1 1 1\">"
    );
    let _ = writeln!(s, "    <Piece Extent=\"{ext}\">");
    let _ = writeln!(s, "      <PointData>");
    for (fi, f) in reader.spec().fields.iter().enumerate() {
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
        let n = nx * ny * nz;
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
