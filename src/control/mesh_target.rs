//! Control particles from an animated target shape (paper §3.1): "we first
//! regularly sample the initial control shape mesh. The control particles are
//! then displaced for each mesh of the animation sequence using mean value
//! coordinates \[JSW05\]."
//!
//! * [`MeshTarget::new`] samples the interior of the first (closed) mesh on a
//!   cubic lattice of `spacing` ([`sample_interior`]) and computes the samples'
//!   mean value coordinates against it ([`MeanValueCoords`], JSW05 eq. 2–7);
//! * [`MeshTarget::positions_on`] moves the samples with any later mesh of the
//!   same connectivity (same vertex count and triangle list): with all weights
//!   kept, affine motions of the mesh move the samples exactly (JSW05 linear
//!   precision), and smooth deformations move them smoothly;
//! * [`read_mesh_sequence`] reads the frames (OBJ/STL/PLY) and refuses a
//!   sequence whose connectivity changes, naming the file and what differs;
//!   [`frame_paths`] expands a pattern such as `horse_{:04}.obj` or
//!   `horse_####.obj` over a frame range.

use super::mvc::{MeanValueCoords, MvcError};
use super::track::Keys;
use crate::geometry::{read_mesh, sample_interior, ClosedMesh, MeshDefect, MeshError, SampleError, Shape, TriMesh};
use crate::par::Par;
use glam::Vec3;
use std::ops::RangeInclusive;
use std::path::PathBuf;
use std::sync::Arc;
use thiserror::Error;

/// How a mesh's connectivity differs from the first mesh's.
#[derive(Clone, Debug, Error, PartialEq)]
pub enum ConnectivityDiff {
    /// Another number of vertices.
    #[error("{got} vertices where the first mesh has {expected}")]
    VertexCount { expected: usize, got: usize },
    /// Another number of triangles.
    #[error("{got} triangles where the first mesh has {expected}")]
    TriangleCount { expected: usize, got: usize },
    /// The first triangle (0-based) whose vertex numbers differ.
    #[error("triangle {triangle} has vertices {got:?} where the first mesh has {expected:?}")]
    Triangle {
        triangle: usize,
        expected: [u32; 3],
        got: [u32; 3],
    },
}

/// Why a mesh target cannot be built, moved or read.
#[derive(Debug, Error)]
pub enum MeshTargetError {
    /// The first mesh is not a closed solid, so it has no interior to sample.
    #[error("the target's first mesh is not a closed solid: {0}")]
    NotClosed(MeshDefect),
    /// The interior could not be sampled (bad spacing, too many samples).
    #[error("sampling the target's first mesh: {0}")]
    Sample(SampleError),
    /// No lattice point lies inside the mesh.
    #[error("no sample at spacing {spacing} lies inside the target mesh; use a finer spacing")]
    NoSamples { spacing: f32 },
    /// Computing or applying the mean value coordinates failed.
    #[error(transparent)]
    Mvc(#[from] MvcError),
    /// [`MeshTarget::positions_on`] got a mesh of another connectivity.
    #[error("the mesh does not have the target's connectivity: {0}")]
    Connectivity(ConnectivityDiff),
    /// A mesh file could not be read.
    #[error(transparent)]
    Read(#[from] MeshError),
    /// A mesh of a sequence has another connectivity than the first.
    #[error(
        "{file}: {diff} ({first}); every mesh of a sequence must have the first one's vertex count and triangle \
         list"
    )]
    Sequence {
        file: String,
        first: String,
        diff: ConnectivityDiff,
    },
    /// Key times that do not fit the meshes.
    #[error("target keys: {0}")]
    Keys(String),
    /// [`read_mesh_sequence`] got no file.
    #[error("the mesh sequence is empty; give at least one file")]
    EmptySequence,
    /// A frame pattern [`frame_paths`] cannot expand.
    #[error("frame pattern {pattern:?}: {what}")]
    Pattern { pattern: String, what: String },
    /// A frame's file does not exist.
    #[error("frame {frame} of pattern {pattern:?}: {file} does not exist")]
    MissingFrame { frame: u32, file: String, pattern: String },
}

/// Control particles sampled in the first mesh of a sequence, with their
/// mean value coordinates to follow the later meshes.
#[derive(Clone, Debug)]
pub struct MeshTarget {
    spacing: f32,
    samples: Vec<Vec3>,
    triangles: Vec<[u32; 3]>,
    mvc: MeanValueCoords,
}

impl MeshTarget {
    /// Samples the interior of `first` (closed) at `spacing` and computes the
    /// samples' mean value coordinates, keeping the fraction `keep ∈ (0, 1]`
    /// of each sample's weights (see [`MeanValueCoords::new`]; `keep < 1`
    /// breaks exact affine reproduction).
    ///
    /// # Errors
    /// [`MeshTargetError::NotClosed`], [`MeshTargetError::Sample`],
    /// [`MeshTargetError::NoSamples`], or [`MeshTargetError::Mvc`] from
    /// [`MeanValueCoords::new`].
    pub fn new(first: &TriMesh, spacing: f32, keep: f32, par: &Par) -> Result<Self, MeshTargetError> {
        let closed = ClosedMesh::new(first.clone()).map_err(MeshTargetError::NotClosed)?;
        let shape = Shape::Mesh(Arc::new(closed));
        let samples = sample_interior(&shape, spacing, par).map_err(MeshTargetError::Sample)?;
        if samples.is_empty() {
            return Err(MeshTargetError::NoSamples { spacing });
        }
        let mvc = MeanValueCoords::new(first, &samples, keep, par)?;
        Ok(Self {
            spacing,
            samples,
            triangles: first.triangles().to_vec(),
            mvc,
        })
    }

    /// Keyframes of the samples following an animated mesh: key `k` holds
    /// the samples moved onto `meshes[k]` (same connectivity as the first
    /// mesh) at `times[k]` (increasing).
    ///
    /// # Errors
    /// [`MeshTargetError`] from [`positions_on`](Self::positions_on), or
    /// [`MeshTargetError::Keys`] for times that do not fit.
    pub fn keys(&self, meshes: &[TriMesh], times: &[f64]) -> Result<Keys, MeshTargetError> {
        if meshes.len() != times.len() {
            return Err(MeshTargetError::Keys(format!(
                "{} meshes but {} key times",
                meshes.len(),
                times.len()
            )));
        }
        let frames = meshes
            .iter()
            .map(|m| self.positions_on(m))
            .collect::<Result<Vec<_>, _>>()?;
        Keys::new(times.to_vec(), frames).map_err(|e| MeshTargetError::Keys(e.to_string()))
    }

    /// Sample spacing (the paper's average sample distance).
    pub fn spacing(&self) -> f32 {
        self.spacing
    }

    /// Rest positions of the samples, in the first mesh.
    pub fn samples(&self) -> &[Vec3] {
        &self.samples
    }

    /// Number of samples.
    pub fn len(&self) -> usize {
        self.samples.len()
    }

    /// True when there is no sample (never for a built target).
    pub fn is_empty(&self) -> bool {
        self.samples.is_empty()
    }

    /// The samples' mean value coordinates against the first mesh.
    pub fn mvc(&self) -> &MeanValueCoords {
        &self.mvc
    }

    /// The samples moved with `mesh`, which must have the first mesh's
    /// vertex count and triangle list.
    ///
    /// # Errors
    /// [`MeshTargetError::Connectivity`] naming the difference (the first
    /// differing triangle), or [`MeshTargetError::Mvc`] for a non-finite vertex.
    pub fn positions_on(&self, mesh: &TriMesh) -> Result<Vec<[f32; 3]>, MeshTargetError> {
        if let Some(diff) = connectivity_diff(self.mvc.vertex_count(), &self.triangles, mesh) {
            return Err(MeshTargetError::Connectivity(diff));
        }
        let mut out = vec![[0.0; 3]; self.samples.len()];
        self.mvc.apply(mesh.positions(), &mut out)?;
        Ok(out)
    }
}

/// How `mesh` differs from a connectivity of `vertex_count` vertices and
/// `triangles`; `None` when it does not.
fn connectivity_diff(vertex_count: usize, triangles: &[[u32; 3]], mesh: &TriMesh) -> Option<ConnectivityDiff> {
    if mesh.positions().len() != vertex_count {
        return Some(ConnectivityDiff::VertexCount {
            expected: vertex_count,
            got: mesh.positions().len(),
        });
    }
    if mesh.triangles().len() != triangles.len() {
        return Some(ConnectivityDiff::TriangleCount {
            expected: triangles.len(),
            got: mesh.triangles().len(),
        });
    }
    let (triangle, (&expected, &got)) = triangles
        .iter()
        .zip(mesh.triangles())
        .enumerate()
        .find(|(_, (a, b))| a != b)?;
    Some(ConnectivityDiff::Triangle {
        triangle,
        expected,
        got,
    })
}

/// Reads the meshes of an animation (format by extension, see
/// [`read_mesh`]) and checks that all have the first one's connectivity.
///
/// # Errors
/// [`MeshTargetError::EmptySequence`], the reader's error
/// ([`MeshTargetError::Read`], naming the file), or
/// [`MeshTargetError::Sequence`] naming the file and what differs.
pub fn read_mesh_sequence(paths: &[PathBuf]) -> Result<Vec<TriMesh>, MeshTargetError> {
    let first_path = paths.first().ok_or(MeshTargetError::EmptySequence)?;
    let mut meshes = Vec::with_capacity(paths.len());
    for path in paths {
        let mesh = read_mesh(path)?;
        if let Some(first) = meshes.first() {
            let first: &TriMesh = first;
            if let Some(diff) = connectivity_diff(first.positions().len(), first.triangles(), &mesh) {
                return Err(MeshTargetError::Sequence {
                    file: path.display().to_string(),
                    first: first_path.display().to_string(),
                    diff,
                });
            }
        }
        meshes.push(mesh);
    }
    Ok(meshes)
}

/// The files of frames `frames` of `pattern`, which holds one frame-number
/// placeholder: `{}` (no padding), `{:0N}` or `%0Nd` (zero-padded to `N`
/// digits), `%d`, or a run of `N` `#` (zero-padded to `N` digits). Numbers
/// wider than the padding are written in full.
///
/// # Errors
/// [`MeshTargetError::Pattern`] for a pattern without exactly one placeholder
/// or an empty range, [`MeshTargetError::MissingFrame`] naming the first
/// file that does not exist.
pub fn frame_paths(pattern: &str, frames: RangeInclusive<u32>) -> Result<Vec<PathBuf>, MeshTargetError> {
    let bad = |what: &str| MeshTargetError::Pattern {
        pattern: pattern.to_owned(),
        what: what.to_owned(),
    };
    if frames.is_empty() {
        return Err(bad(&format!(
            "the frame range {}..={} is empty",
            frames.start(),
            frames.end()
        )));
    }
    let (prefix, width, suffix) = parse_pattern(pattern).map_err(|what| bad(&what))?;
    let mut out = Vec::with_capacity(frames.clone().count());
    for frame in frames {
        let path = PathBuf::from(format!("{prefix}{frame:0width$}{suffix}"));
        if !path.is_file() {
            return Err(MeshTargetError::MissingFrame {
                frame,
                file: path.display().to_string(),
                pattern: pattern.to_owned(),
            });
        }
        out.push(path);
    }
    Ok(out)
}

/// Splits a frame pattern into prefix, zero-padding width and suffix.
fn parse_pattern(pattern: &str) -> Result<(&str, usize, &str), String> {
    let mut found: Option<(usize, usize, usize)> = None; // (start, end, width)
    let bytes = pattern.as_bytes();
    let mut i = 0;
    while i < bytes.len() {
        let rest = &pattern[i..];
        let hit = if rest.starts_with("{}") {
            Some((2, 0))
        } else if let Some(body) = rest.strip_prefix("{:0") {
            let digits = body.bytes().take_while(u8::is_ascii_digit).count();
            if digits == 0 || !body[digits..].starts_with('}') {
                return Err(format!("placeholder at byte {i} must be {{}} or {{:0N}} with N digits"));
            }
            Some((3 + digits + 1, parse_width(&body[..digits])?))
        } else if rest.starts_with("%d") {
            Some((2, 0))
        } else if let Some(body) = rest.strip_prefix("%0") {
            let digits = body.bytes().take_while(u8::is_ascii_digit).count();
            if digits == 0 || !body[digits..].starts_with('d') {
                return Err(format!("placeholder at byte {i} must be %d or %0Nd with N digits"));
            }
            Some((2 + digits + 1, parse_width(&body[..digits])?))
        } else if rest.starts_with('#') {
            let n = rest.bytes().take_while(|&b| b == b'#').count();
            Some((n, n))
        } else if rest.starts_with('{') {
            return Err(format!("placeholder at byte {i} must be {{}} or {{:0N}}"));
        } else {
            None
        };
        match hit {
            Some((len, width)) => {
                if found.is_some() {
                    return Err("more than one frame-number placeholder; use exactly one".to_owned());
                }
                found = Some((i, i + len, width));
                i += len;
            }
            None => i += rest.chars().next().map_or(1, char::len_utf8),
        }
    }
    let (start, end, width) =
        found.ok_or_else(|| "no frame-number placeholder ({}, {:04}, %04d or ####)".to_owned())?;
    Ok((&pattern[..start], width, &pattern[end..]))
}

fn parse_width(digits: &str) -> Result<usize, String> {
    match digits.parse::<usize>() {
        Ok(w) if w <= 32 => Ok(w),
        _ => Err(format!("padding width {digits} is larger than 32")),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn patterns_split_into_prefix_width_suffix() {
        assert_eq!(parse_pattern("horse_{:04}.obj"), Ok(("horse_", 4, ".obj")));
        assert_eq!(parse_pattern("horse_####.obj"), Ok(("horse_", 4, ".obj")));
        assert_eq!(parse_pattern("a/{}.stl"), Ok(("a/", 0, ".stl")));
        assert_eq!(parse_pattern("f%03d.obj"), Ok(("f", 3, ".obj")));
        assert_eq!(parse_pattern("f%d.obj"), Ok(("f", 0, ".obj")));
        assert_eq!(parse_pattern("dé_#.obj"), Ok(("dé_", 1, ".obj")));
        assert!(parse_pattern("horse.obj").is_err());
        assert!(parse_pattern("{}_{}.obj").is_err());
        assert!(parse_pattern("{:4}.obj").is_err());
        assert!(parse_pattern("%0xd.obj").is_err());
    }
}
