//! `detailflow render`: PNG previews of an LBM frame dump — a slice of any
//! field through the lattice, colour-mapped between the field's minimum and
//! maximum in that slice (vector fields by magnitude), one image per frame.

use super::dump::{DumpError, FrameReader, Plane, SolverKind};
use super::png;
pub use super::shaded::Rendered;
use std::path::Path;

/// What to render.
#[derive(Clone, Debug)]
pub struct Slice {
    pub field: String,
    /// 0 (x), 1 (y) or 2 (z): the axis normal to the slice.
    pub axis: usize,
    /// Cell index along `axis` (default: the middle).
    pub index: Option<usize>,
    /// Pixels per cell.
    pub scale: usize,
}

/// Render `frames` (all when `None`) of `dump` into `out/{field}_{frame:04}.png`.
///
/// # Errors
/// A message naming the dump and what is wrong (field, axis, index, frame).
pub fn render(dump: &Path, out: &Path, slice: &Slice, frames: Option<&[u64]>) -> Result<Rendered, String> {
    let SliceOf {
        reader,
        dims,
        index,
        field,
        comps,
    } = SliceOf::open(dump, slice)?;
    std::fs::create_dir_all(out).map_err(|e| format!("{}: cannot create the output folder: {e}", out.display()))?;
    let available = reader.frames().len() as u64;
    let list: Vec<u64> = frames.map_or_else(|| (0..available).collect(), <[u64]>::to_vec);
    // the slice's two in-plane axes: image x along `a`, image y along `b` (flipped: up is +b)
    let (a, b) = plane_axes(slice.axis);
    let (w, h) = (dims[a], dims[b]);
    let scale = slice.scale.max(1);
    image_size(w, h, scale)?;
    let mut written = Vec::new();
    for &k in &list {
        if k >= available {
            return Err(format!(
                "{}: frame {k} does not exist (the dump has {available} frames)",
                dump.display()
            ));
        }
        let vals = slice_values(&reader, k, field, comps, dims, slice.axis, index)?;
        let (lo, hi) = vals
            .iter()
            .filter(|v| v.is_finite())
            .fold((f32::MAX, f32::MIN), |(l, u), &v| (l.min(v), u.max(v)));
        let span = if hi > lo { hi - lo } else { 1.0 };
        let (iw, ih) = (w * scale, h * scale);
        let mut rgb = vec![0u8; iw * ih * 3];
        for y in 0..ih {
            for x in 0..iw {
                let v = vals[x / scale + w * (h - 1 - y / scale)];
                let c = png::colour((v - lo) / span);
                rgb[3 * (x + iw * y)..3 * (x + iw * y) + 3].copy_from_slice(&c);
            }
        }
        let path = out.join(format!("{}_{k:04}.png", slice.field));
        png::write_rgb(&path, iw as u32, ih as u32, &rgb).map_err(|e| format!("{}: {e}", path.display()))?;
        written.push(path);
    }
    Ok(Rendered {
        files: written,
        damage: reader.damage().map(|d| d.to_string()),
    })
}

/// A dump opened for slices: the lattice, the slice index and the field,
/// each checked (shared by `render`, the contact sheet and `compare`).
pub struct SliceOf {
    pub reader: FrameReader,
    pub dims: [usize; 3],
    pub index: usize,
    pub field: usize,
    pub comps: usize,
}

impl SliceOf {
    /// Open `dump` (recovering its intact frames) for `slice`.
    ///
    /// # Errors
    /// A message naming the dump and what is wrong (solver, axis, index, field).
    pub fn open(dump: &Path, slice: &Slice) -> Result<Self, String> {
        let reader = FrameReader::recover(dump).map_err(|e| e.to_string())?;
        let spec = reader.spec();
        if spec.solver != SolverKind::Lbm {
            return Err(format!("{}: not an LBM dump; slices need a lattice", dump.display()));
        }
        let dims = spec.dims.map(|d| d as usize);
        if slice.axis > 2 {
            return Err(format!("--axis {} must be 0 (x), 1 (y) or 2 (z)", slice.axis));
        }
        // --index counts lattice cells; the dump stores the field window (walls left out)
        let a = slice.axis;
        let (lo, n, whole) = (spec.origin[a] as usize, dims[a], spec.lattice[a] as usize);
        let lattice_index = slice.index.unwrap_or(if (lo..lo + n).contains(&(whole / 2)) {
            whole / 2
        } else {
            lo + n / 2
        });
        if lattice_index >= whole {
            return Err(format!(
                "--index {lattice_index} is outside the lattice: axis {a} has {whole} cells"
            ));
        }
        if !(lo..lo + n).contains(&lattice_index) {
            return Err(format!(
                "--index {lattice_index}: the dump stores cells {lo} to {} along axis {a}; the others are walls \
                 for the whole run",
                lo + n - 1
            ));
        }
        let index = lattice_index - lo;
        let field = spec.fields.iter().position(|f| f.name == slice.field).ok_or_else(|| {
            let names: Vec<&str> = spec.fields.iter().map(|f| f.name.as_str()).collect();
            format!(
                "{}: no field `{}`; fields: {}",
                dump.display(),
                slice.field,
                names.join(", ")
            )
        })?;
        let comps = spec.fields[field].components as usize;
        let opened = Self {
            reader,
            dims,
            index,
            field,
            comps,
        };
        // the first frame tells whether the field is one value per cell of the window
        if !opened.reader.frames().is_empty() {
            cell_planes(&opened.reader, 0, field, comps, dims)?;
        }
        Ok(opened)
    }
}

/// The in-plane axes of a slice normal to `axis`: image x along the first,
/// image y along the second.
pub fn plane_axes(axis: usize) -> (usize, usize) {
    match axis {
        0 => (1, 2),
        1 => (0, 2),
        _ => (0, 1),
    }
}

/// Values of field `field` (`comps` components, vectors by magnitude) of
/// frame `k` on the slice `index` normal to `axis`, row by row
/// (`w × h`, see [`plane_axes`]).
///
/// # Errors
/// A reader error, as text.
pub fn slice_values(
    reader: &FrameReader,
    k: u64,
    field: usize,
    comps: usize,
    dims: [usize; 3],
    axis: usize,
    index: usize,
) -> Result<Vec<f32>, String> {
    let (a, b) = plane_axes(axis);
    let (w, h) = (dims[a], dims[b]);
    let planes = cell_planes(reader, k, field, comps, dims)?;
    let value = |p: [usize; 3]| -> f32 {
        let idx = p[0] + dims[0] * (p[1] + dims[1] * p[2]);
        let mut sq = 0.0f32;
        let mut one = 0.0f32;
        for pl in &planes {
            let v = match pl {
                Plane::F32(s) => s[idx],
                Plane::U8(s) => s[idx] as f32,
                Plane::U32(s) => s[idx] as f32,
            };
            one = v;
            sq += v * v;
        }
        if planes.len() == 1 {
            one
        } else {
            sq.sqrt()
        }
    };
    let mut vals = vec![0.0f32; w * h];
    for j in 0..h {
        for i in 0..w {
            let mut p = [0usize; 3];
            p[axis] = index;
            p[a] = i;
            p[b] = j;
            vals[i + w * j] = value(p);
        }
    }
    Ok(vals)
}

/// The `comps` planes of field `field` in frame `k`, checked to hold one value per cell of the
/// `dims` window (not e.g. tracer positions or checkpoint state).
///
/// # Errors
/// A reader error, or a message naming the field and the fields that would do.
fn cell_planes<'r>(
    reader: &'r FrameReader,
    k: u64,
    field: usize,
    comps: usize,
    dims: [usize; 3],
) -> Result<Vec<Plane<'r>>, String> {
    let planes: Vec<Plane<'_>> = (0..comps)
        .map(|c| reader.plane(k, field, c))
        .collect::<Result<_, DumpError>>()
        .map_err(|e| e.to_string())?;
    let cells = dims.iter().try_fold(1usize, |p, &d| p.checked_mul(d));
    if let Some(p) = planes.iter().find(|p| Some(p.len()) != cells) {
        let spec = &reader.spec().fields[field];
        return Err(format!(
            "{}: frame {k}: field `{}` holds {} values, not one per cell of the {}×{}×{} window; slices show \
             fields with one value per cell ({})",
            reader.path().display(),
            spec.name,
            p.len(),
            dims[0],
            dims[1],
            dims[2],
            match per_cell_fields(reader, cells) {
                f if f.is_empty() => "none here: the header's window does not match the frames".to_string(),
                f => f.join(", "),
            }
        ));
    }
    Ok(planes)
}

/// The fields of `reader` whose first frame holds `cells` values per component.
fn per_cell_fields(reader: &FrameReader, cells: Option<usize>) -> Vec<String> {
    let spec = reader.spec();
    spec.fields
        .iter()
        .enumerate()
        .filter(|(i, _)| !reader.frames().is_empty() && reader.plane(0, *i, 0).is_ok_and(|p| Some(p.len()) == cells))
        .map(|(_, f)| f.name.clone())
        .collect()
}

/// Largest image `render` writes, in pixels.
pub const MAX_PIXELS: usize = 1 << 28;

/// The size of an image of `w × h` cells at `scale` pixels per cell, or a
/// message when it would exceed [`MAX_PIXELS`].
fn image_size(w: usize, h: usize, scale: usize) -> Result<(usize, usize), String> {
    match (w.checked_mul(scale), h.checked_mul(scale)) {
        (Some(iw), Some(ih)) if iw.checked_mul(ih).is_some_and(|p| p <= MAX_PIXELS) => Ok((iw, ih)),
        _ => Err(format!(
            "--scale {scale}: a {w}×{h} slice would make an image of more than {MAX_PIXELS} pixels; lower --scale"
        )),
    }
}

/// All frames (or `frames`) of `dump` as one contact sheet,
/// `out/{field}_sheet.png`: the slice of each frame in reading order,
/// `columns` per row, on one colour scale (the range over all frames shown),
/// so a run's evolution reads at a glance.
///
/// # Errors
/// As [`render`].
pub fn contact_sheet(
    dump: &Path,
    out: &Path,
    slice: &Slice,
    frames: Option<&[u64]>,
    columns: usize,
) -> Result<Rendered, String> {
    let SliceOf {
        reader,
        dims,
        index,
        field,
        comps,
    } = SliceOf::open(dump, slice)?;
    let available = reader.frames().len() as u64;
    let list: Vec<u64> = frames.map_or_else(|| (0..available).collect(), <[u64]>::to_vec);
    if list.is_empty() {
        return Err(format!("{}: no frames to show", dump.display()));
    }
    if let Some(&k) = list.iter().find(|&&k| k >= available) {
        return Err(format!(
            "{}: frame {k} does not exist (the dump has {available} frames)",
            dump.display()
        ));
    }
    let slices = list
        .iter()
        .map(|&k| slice_values(&reader, k, field, comps, dims, slice.axis, index))
        .collect::<Result<Vec<_>, _>>()?;
    let (lo, hi) = slices
        .iter()
        .flatten()
        .filter(|v| v.is_finite())
        .fold((f32::MAX, f32::MIN), |(l, u), &v| (l.min(v), u.max(v)));
    let span = if hi > lo { hi - lo } else { 1.0 };
    let (a, b) = plane_axes(slice.axis);
    let (w, h) = (dims[a], dims[b]);
    let scale = slice.scale.max(1);
    let cols = columns.clamp(1, list.len());
    let rows = list.len().div_ceil(cols);
    let gap = 2;
    let (sw, sh) = image_size(w, h, scale)?;
    let (tw, th) = (sw + gap, sh + gap);
    let (iw, ih) = image_size(cols * tw, rows * th, 1)?;
    let (iw, ih) = (iw - gap, ih - gap);
    let mut rgb = vec![255u8; iw * ih * 3];
    for (t, vals) in slices.iter().enumerate() {
        let (x0, y0) = ((t % cols) * tw, (t / cols) * th);
        for y in 0..h * scale {
            for x in 0..w * scale {
                let v = vals[x / scale + w * (h - 1 - y / scale)];
                let c = png::colour((v - lo) / span);
                let o = 3 * (x0 + x + iw * (y0 + y));
                rgb[o..o + 3].copy_from_slice(&c);
            }
        }
    }
    std::fs::create_dir_all(out).map_err(|e| format!("{}: cannot create the output folder: {e}", out.display()))?;
    let path = out.join(format!("{}_sheet.png", slice.field));
    png::write_rgb(&path, iw as u32, ih as u32, &rgb).map_err(|e| format!("{}: {e}", path.display()))?;
    Ok(Rendered {
        files: vec![path],
        damage: reader.damage().map(|d| d.to_string()),
    })
}
