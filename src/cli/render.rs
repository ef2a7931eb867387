//! `detailflow render --view surface|particles`: the shaded views (the slice
//! view stays in `main.rs`, unchanged).

use anyhow::{bail, Result};
use detailflow::io::camera::Projection;
use detailflow::io::shaded::{render_view, view_sheet, View, ViewKind};
use std::path::PathBuf;

/// Camera options of the command line.
pub struct Camera {
    pub azimuth: f32,
    pub elevation: f32,
    pub width: Option<usize>,
    pub height: Option<usize>,
    pub fov: Option<f32>,
    pub radius: Option<f32>,
}

pub fn render_shaded(
    dump: PathBuf,
    out: PathBuf,
    view: &str,
    camera: &Camera,
    frame: Option<u64>,
    sheet: bool,
    columns: usize,
) -> Result<()> {
    let kind = match view {
        "surface" => ViewKind::Surface,
        "particles" => ViewKind::Particles,
        other => bail!("unknown view `{other}`: use `slice` (a field's slice), `surface` or `particles`"),
    };
    let (w, h) = if sheet { (320, 240) } else { (640, 480) };
    let v = View {
        azimuth: camera.azimuth,
        elevation: camera.elevation,
        width: camera.width.unwrap_or(w),
        height: camera.height.unwrap_or(h),
        projection: camera
            .fov
            .map_or(Projection::Orthographic, |fov| Projection::Perspective { fov }),
        radius: camera.radius,
        ..View::new(kind)
    };
    let frames = frame.map(|f| vec![f]);
    let done = if sheet {
        view_sheet(&dump, &out, &v, frames.as_deref(), columns)
    } else {
        render_view(&dump, &out, &v, frames.as_deref())
    }
    .map_err(anyhow::Error::msg)?;
    match done.files.as_slice() {
        [one] if sheet => println!("wrote {}", one.display()),
        files => println!("wrote {} image(s) to {}", files.len(), out.display()),
    }
    if let Some(d) = done.damage {
        bail!("{d}");
    }
    Ok(())
}
