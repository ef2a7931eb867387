//! `detailflow inspect`: what a dump holds, per-field statistics, or one field
//! of one frame as JSON or CSV, so a script can check a run without reading the
//! binary format. A damaged dump is shown up to its last intact frame and the
//! damage is returned to the caller.
//!
//! JSON output (a stable interface):
//! * listing: `{"file", "version", "solver", "scene_hash" (16 hex digits), "dims" (the cells the
//!   lattice fields cover), "origin" (their first cell in the lattice), "lattice" (the whole
//!   interior; `[0, 0, 0]` for SPH), "particles",
//!   "frame_count", "fields": [{"name", "type", "components", "count" (null if per-frame),
//!   "per_frame"}], "frames": [{"index", "time", "step", "checkpoint", "bytes", "fields":
//!   [{"name", "count", "stats": [{"min", "max", "mean", "non_finite"} per component]}]}],
//!   "damage" (null or the message)}`;
//! * one field (`--frame N --field NAME`): `{"file", "frame", "time", "step", "field", "type",
//!   "components", "count", "data"}` with `data` a flat array for a scalar field and an array of
//!   `[x, y, z]` for a vector field. Non-finite values are `null`.
//!
//! CSV: the listing is one row per frame × field × component
//! (`frame,time,step,checkpoint,field,component,count,min,max,mean,non_finite`); one field is one
//! row per element (`index`, then the lattice cell `x,y,z` for a lattice field, then the
//! components).

use super::{DumpError, FieldCount, FrameReader, Plane, SolverKind};
use crate::io::json::Json;
use std::io::{BufWriter, Write};
use std::path::Path;

/// How to print.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum OutputFormat {
    /// Aligned tables for people (one field of one frame prints as CSV).
    Text,
    Json,
    Csv,
}

/// What to print.
#[derive(Clone, Debug, PartialEq)]
pub struct Query {
    /// One frame (default: all).
    pub frame: Option<u64>,
    /// One field (default: all). With `frame`, the field's values are printed.
    pub field: Option<String>,
    pub format: OutputFormat,
}

/// Statistics of one plane. `min`/`max`/`mean` cover finite values; NaN when there are none.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Stats {
    pub count: u64,
    pub min: f64,
    pub max: f64,
    pub mean: f64,
    pub non_finite: u64,
}

/// An f32 as the f64 of its shortest decimal form, so `0.1f32` prints as `0.1`.
fn short(x: f32) -> f64 {
    format!("{x}").parse().unwrap_or(x as f64)
}

/// Min, max and mean (summed in f64) of a plane.
pub fn plane_stats(p: Plane<'_>) -> Stats {
    let (mut min, mut max, mut sum, mut finite) = (f64::INFINITY, f64::NEG_INFINITY, 0.0f64, 0u64);
    let mut non_finite = 0u64;
    match p {
        Plane::F32(s) => {
            let (mut lo, mut hi) = (f32::INFINITY, f32::NEG_INFINITY);
            for &x in s {
                if x.is_finite() {
                    lo = lo.min(x);
                    hi = hi.max(x);
                    sum += x as f64;
                    finite += 1;
                } else {
                    non_finite += 1;
                }
            }
            if finite > 0 {
                (min, max) = (short(lo), short(hi));
            }
        }
        Plane::U8(s) => {
            for &x in s {
                min = min.min(x as f64);
                max = max.max(x as f64);
                sum += x as f64;
            }
            finite = s.len() as u64;
        }
        Plane::U32(s) => {
            for &x in s {
                min = min.min(x as f64);
                max = max.max(x as f64);
                sum += x as f64;
            }
            finite = s.len() as u64;
        }
    }
    if finite == 0 {
        (min, max) = (f64::NAN, f64::NAN);
    }
    Stats {
        count: p.len() as u64,
        min,
        max,
        mean: if finite > 0 { sum / finite as f64 } else { f64::NAN },
        non_finite,
    }
}

/// Print what `q` asks for about the dump at `path` to `out`. Returns the damage message when
/// the dump is damaged (everything before the damage has been printed).
///
/// # Errors
/// A dump whose header cannot be trusted, an unknown frame or field, or an output error.
pub fn inspect(path: &Path, q: &Query, out: &mut dyn Write) -> Result<Option<String>, DumpError> {
    let r = FrameReader::recover(path)?;
    let field = q.field.as_deref().map(|f| r.field_index(f)).transpose()?;
    if let Some(f) = q.frame {
        r.frame(f)?;
    }
    let mut out = BufWriter::new(out);
    match (q.frame, field) {
        (Some(frame), Some(field)) => print_field(&r, frame, field, q.format, &mut out)?,
        _ => print_listing(&r, q.frame, field, q.format, &mut out)?,
    }
    out.flush()?;
    Ok(r.damage().map(|d| d.to_string()))
}

fn selected(r: &FrameReader, frame: Option<u64>, field: Option<usize>) -> (Vec<u64>, Vec<usize>) {
    let frames = match frame {
        Some(f) => vec![f],
        None => (0..r.frames().len() as u64).collect(),
    };
    let fields = match field {
        Some(k) => vec![k],
        None => (0..r.spec().fields.len()).collect(),
    };
    (frames, fields)
}

fn print_listing(
    r: &FrameReader,
    frame: Option<u64>,
    field: Option<usize>,
    format: OutputFormat,
    out: &mut dyn Write,
) -> Result<(), DumpError> {
    let (frames, fields) = selected(r, frame, field);
    let spec = r.spec();
    match format {
        OutputFormat::Json => {
            let table: Vec<Json> = spec
                .fields
                .iter()
                .map(|f| {
                    let count = match f.count {
                        FieldCount::Fixed(c) => Json::from(c),
                        FieldCount::PerFrame => Json::Null,
                    };
                    Json::obj()
                        .with("name", f.name.as_str())
                        .with("type", f.elem.name())
                        .with("components", f.components as u32)
                        .with("count", count)
                        .with("per_frame", f.count == FieldCount::PerFrame)
                })
                .collect();
            let mut list = Vec::new();
            for &i in &frames {
                let e = r.frame(i)?;
                let mut fs = Vec::new();
                for &k in &fields {
                    let f = &spec.fields[k];
                    let mut st = Vec::new();
                    for c in 0..f.components as usize {
                        let s = plane_stats(r.plane(i, k, c)?);
                        st.push(
                            Json::obj()
                                .with("min", s.min)
                                .with("max", s.max)
                                .with("mean", s.mean)
                                .with("non_finite", s.non_finite),
                        );
                    }
                    fs.push(
                        Json::obj()
                            .with("name", f.name.as_str())
                            .with("count", e.counts[k])
                            .with("stats", Json::Arr(st)),
                    );
                }
                list.push(
                    Json::obj()
                        .with("index", e.index)
                        .with("time", e.time)
                        .with("step", e.step)
                        .with("checkpoint", e.is_checkpoint())
                        .with("bytes", e.len)
                        .with("fields", Json::Arr(fs)),
                );
            }
            let j = Json::obj()
                .with("file", r.path().display().to_string())
                .with("version", r.header().version)
                .with("solver", spec.solver.name())
                .with("scene_hash", format!("{:016x}", spec.scene_hash))
                .with("dims", spec.dims.to_vec())
                .with("origin", spec.origin.to_vec())
                .with("lattice", spec.lattice.to_vec())
                .with("particles", spec.particles)
                .with("frame_count", r.frames().len())
                .with("fields", Json::Arr(table))
                .with("frames", Json::Arr(list))
                .with("damage", r.damage().map(|d| d.to_string()));
            writeln!(out, "{j}")?;
        }
        OutputFormat::Csv => {
            writeln!(
                out,
                "frame,time,step,checkpoint,field,component,count,min,max,mean,non_finite"
            )?;
            for &i in &frames {
                let e = r.frame(i)?;
                for &k in &fields {
                    let f = &spec.fields[k];
                    for c in 0..f.components as usize {
                        let s = plane_stats(r.plane(i, k, c)?);
                        writeln!(
                            out,
                            "{},{},{},{},{},{c},{},{},{},{},{}",
                            e.index,
                            e.time,
                            e.step,
                            e.is_checkpoint(),
                            f.name,
                            s.count,
                            s.min,
                            s.max,
                            s.mean,
                            s.non_finite
                        )?;
                    }
                }
            }
        }
        OutputFormat::Text => {
            let shape = match spec.solver {
                SolverKind::Lbm if spec.is_windowed() => format!(
                    "{}×{}×{} cells (the {}×{}×{} lattice from cell {:?}; walls outside are not stored)",
                    spec.dims[0],
                    spec.dims[1],
                    spec.dims[2],
                    spec.lattice[0],
                    spec.lattice[1],
                    spec.lattice[2],
                    spec.origin
                ),
                SolverKind::Lbm => format!("{}×{}×{} cells", spec.dims[0], spec.dims[1], spec.dims[2]),
                SolverKind::Sph => format!("{} particles at start", spec.particles),
            };
            writeln!(
                out,
                "{}: frame dump v{}, {} {shape}, scene {:016x}, {} frames",
                r.path().display(),
                r.header().version,
                spec.solver.name(),
                spec.scene_hash,
                r.frames().len()
            )?;
            writeln!(out, "field                            type comp  count per frame")?;
            for f in &spec.fields {
                let count = match f.count {
                    FieldCount::Fixed(c) => c.to_string(),
                    FieldCount::PerFrame => "varies".into(),
                };
                writeln!(out, "{:<32} {:<4} {:>4}  {count}", f.name, f.elem.name(), f.components)?;
            }
            for &i in &frames {
                let e = r.frame(i)?;
                writeln!(
                    out,
                    "frame {:>5}  t = {:.6} s  step {}  {} bytes{}",
                    e.index,
                    e.time,
                    e.step,
                    e.len,
                    if e.is_checkpoint() { "  checkpoint" } else { "" }
                )?;
                for &k in &fields {
                    let f = &spec.fields[k];
                    for c in 0..f.components as usize {
                        let s = plane_stats(r.plane(i, k, c)?);
                        writeln!(
                            out,
                            "  {:<24} {c} n {:>10}  min {:>13.6e}  max {:>13.6e}  mean {:>13.6e}{}",
                            f.name,
                            s.count,
                            s.min,
                            s.max,
                            s.mean,
                            if s.non_finite > 0 {
                                format!("  non-finite {}", s.non_finite)
                            } else {
                                String::new()
                            }
                        )?;
                    }
                }
            }
            if let Some(d) = r.damage() {
                writeln!(out, "damage: {d}")?;
            }
        }
    }
    Ok(())
}

/// One value as JSON (`null` if not finite) or CSV.
fn write_value(out: &mut dyn Write, p: Plane<'_>, i: usize, json: bool) -> std::io::Result<()> {
    match p {
        Plane::F32(s) if json && !s[i].is_finite() => out.write_all(b"null"),
        Plane::F32(s) => write!(out, "{}", s[i]),
        Plane::U8(s) => write!(out, "{}", s[i]),
        Plane::U32(s) => write!(out, "{}", s[i]),
    }
}

fn print_field(
    r: &FrameReader,
    frame: u64,
    field: usize,
    format: OutputFormat,
    out: &mut dyn Write,
) -> Result<(), DumpError> {
    let spec = r.spec();
    let f = &spec.fields[field];
    let e = r.frame(frame)?;
    let planes = (0..f.components as usize)
        .map(|c| r.plane(frame, field, c))
        .collect::<Result<Vec<_>, _>>()?;
    let n = e.counts[field] as usize;
    if format == OutputFormat::Json {
        let head = Json::obj()
            .with("file", r.path().display().to_string())
            .with("frame", e.index)
            .with("time", e.time)
            .with("step", e.step)
            .with("field", f.name.as_str())
            .with("type", f.elem.name())
            .with("components", f.components as u32)
            .with("count", n);
        let head = head.to_string();
        // The metadata object, reopened to stream `data` without building millions of values.
        write!(out, "{},\"data\":[", &head[..head.len() - 1])?;
        for i in 0..n {
            if i > 0 {
                out.write_all(b",")?;
            }
            if planes.len() == 1 {
                write_value(out, planes[0], i, true)?;
            } else {
                out.write_all(b"[")?;
                for (c, p) in planes.iter().enumerate() {
                    if c > 0 {
                        out.write_all(b",")?;
                    }
                    write_value(out, *p, i, true)?;
                }
                out.write_all(b"]")?;
            }
        }
        writeln!(out, "]}}")?;
        return Ok(());
    }
    let [nx, ny, nz] = spec.dims.map(|d| d as usize);
    let lattice = spec.solver == SolverKind::Lbm && nx * ny * nz == n && n > 0;
    write!(out, "index")?;
    if lattice {
        write!(out, ",x,y,z")?;
    }
    if planes.len() == 1 {
        write!(out, ",{}", f.name)?;
    } else {
        write!(out, ",{0}.x,{0}.y,{0}.z", f.name)?;
    }
    writeln!(out)?;
    for i in 0..n {
        write!(out, "{i}")?;
        if lattice {
            let [ox, oy, oz] = spec.origin.map(|o| o as usize);
            write!(out, ",{},{},{}", ox + i % nx, oy + i / nx % ny, oz + i / (nx * ny))?;
        }
        for p in &planes {
            out.write_all(b",")?;
            write_value(out, *p, i, false)?;
        }
        writeln!(out)?;
    }
    Ok(())
}
