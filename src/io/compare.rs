//! `detailflow compare`: two LBM dumps of the same lattice side by side —
//! e.g. direct against detail-preserving control (paper Fig. 5) — as
//! per-frame differences of a field (RMS and maximum of `a − b` over the
//! whole lattice, and the RMS of `a` for scale) in `compare.csv`, and as PNG
//! triptychs of a slice: `a | b | |a − b|`, the first two on one colour
//! scale, the difference on its own.

use super::png;
use super::render::{plane_axes, slice_values, Slice, SliceOf};
use std::io::Write;
use std::path::{Path, PathBuf};

/// Per-frame difference of one field.
#[derive(Clone, Debug, PartialEq)]
pub struct FrameDiff {
    pub frame: u64,
    pub time_a: f64,
    pub time_b: f64,
    pub rms_diff: f64,
    pub max_diff: f64,
    pub rms_a: f64,
}

/// Compare `a` and `b` frame by frame (as many frames as both hold intact) on
/// `slice.field`; write `out/compare.csv` and `out/compare_{field}_{frame:04}.png`.
/// Returns the rows and the damage of a damaged dump (`a`'s first), if any.
///
/// # Errors
/// A message naming the dump and what differs (lattice size, missing field).
pub fn compare(a: &Path, b: &Path, out: &Path, slice: &Slice) -> Result<(Vec<FrameDiff>, Option<String>), String> {
    let (sa, sb) = (SliceOf::open(a, slice)?, SliceOf::open(b, slice)?);
    if sa.dims != sb.dims || sa.reader.spec().origin != sb.reader.spec().origin {
        return Err(format!(
            "{} has a {:?} field window at {:?} but {} has {:?} at {:?}: compare needs runs of the same lattice",
            a.display(),
            sa.dims,
            sa.reader.spec().origin,
            b.display(),
            sb.dims,
            sb.reader.spec().origin
        ));
    }
    if sa.comps != sb.comps {
        return Err(format!(
            "field `{}` has different component counts in the two dumps",
            slice.field
        ));
    }
    let (dims, index, comps) = (sa.dims, sa.index, sa.comps);
    let (ra, fa, rb, fb) = (&sa.reader, sa.field, &sb.reader, sb.field);
    std::fs::create_dir_all(out).map_err(|e| format!("{}: cannot create the output folder: {e}", out.display()))?;
    let frames = ra.frames().len().min(rb.frames().len()) as u64;
    let (pa, pb) = plane_axes(slice.axis);
    let (w, h) = (dims[pa], dims[pb]);
    let scale = slice.scale.max(1);
    let mut rows = Vec::new();
    for k in 0..frames {
        // whole-lattice differences, component by component
        let (mut s_d, mut s_a, mut m_d, mut n) = (0.0f64, 0.0f64, 0.0f64, 0usize);
        for c in 0..comps {
            let (xa, xb) = (
                ra.plane(k, fa, c).map_err(|e| e.to_string())?,
                rb.plane(k, fb, c).map_err(|e| e.to_string())?,
            );
            for i in 0..xa.len().min(xb.len()) {
                let (x, y) = (xa.get_f64(i), xb.get_f64(i));
                let d = x - y;
                s_d += d * d;
                s_a += x * x;
                m_d = m_d.max(d.abs());
                n += 1;
            }
        }
        let row = FrameDiff {
            frame: k,
            time_a: ra.frames()[k as usize].time,
            time_b: rb.frames()[k as usize].time,
            rms_diff: (s_d / n.max(1) as f64).sqrt(),
            max_diff: m_d,
            rms_a: (s_a / n.max(1) as f64).sqrt(),
        };
        // the triptych
        let sa = slice_values(ra, k, fa, comps, dims, slice.axis, index)?;
        let sb = slice_values(rb, k, fb, comps, dims, slice.axis, index)?;
        let diff: Vec<f32> = sa.iter().zip(&sb).map(|(x, y)| (x - y).abs()).collect();
        let range = |v: &[f32]| {
            let (lo, hi) = v
                .iter()
                .filter(|x| x.is_finite())
                .fold((f32::MAX, f32::MIN), |(l, u), &x| (l.min(x), u.max(x)));
            (lo, if hi > lo { hi - lo } else { 1.0 })
        };
        let (lo, span) = range(&[sa.as_slice(), sb.as_slice()].concat());
        let (dlo, dspan) = range(&diff);
        let gap = 2 * scale;
        let iw = 3 * w * scale + 2 * gap;
        let ih = h * scale;
        let mut rgb = vec![255u8; iw * ih * 3];
        for (p, (vals, lo, span)) in [(&sa, lo, span), (&sb, lo, span), (&diff, dlo, dspan)]
            .into_iter()
            .enumerate()
        {
            let x0 = p * (w * scale + gap);
            for y in 0..ih {
                for x in 0..w * scale {
                    let v = vals[x / scale + w * (h - 1 - y / scale)];
                    let c = png::colour((v - lo) / span);
                    let o = 3 * (x0 + x + iw * y);
                    rgb[o..o + 3].copy_from_slice(&c);
                }
            }
        }
        let path: PathBuf = out.join(format!("compare_{}_{k:04}.png", slice.field));
        png::write_rgb(&path, iw as u32, ih as u32, &rgb).map_err(|e| format!("{}: {e}", path.display()))?;
        rows.push(row);
    }
    let csv = out.join("compare.csv");
    let mut f = std::fs::File::create(&csv).map_err(|e| format!("{}: {e}", csv.display()))?;
    let mut text = String::from("frame,time_a,time_b,rms_diff,max_diff,rms_a\n");
    for r in &rows {
        text.push_str(&format!(
            "{},{},{},{:e},{:e},{:e}\n",
            r.frame, r.time_a, r.time_b, r.rms_diff, r.max_diff, r.rms_a
        ));
    }
    f.write_all(text.as_bytes())
        .map_err(|e| format!("{}: {e}", csv.display()))?;
    // the frames both hold intact are compared; the damage goes beside them
    let damage = [ra, rb].iter().find_map(|r| r.damage()).map(|d| d.to_string());
    Ok((rows, damage))
}
