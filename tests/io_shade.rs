//! Shaded previews (`render --view surface|particles`): a sphere of liquid
//! has the silhouette of a sphere (pixel coverage within 3 % of πr²), its lit
//! side is brighter than its far side, output is deterministic; known
//! particles cover the pixels of their discs and nothing between them; a
//! truncated, foreign or unsuitable dump is refused with its reason.

use detailflow::geometry::Aabb;
use detailflow::io::camera::{Camera, Projection};
use detailflow::io::dump::{DumpSpec, ElemType, FieldData, FieldSpec, FrameWriter};
use detailflow::io::shaded::{draw_frame, render_view, View, ViewKind};
use glam::Vec3;
use std::path::{Path, PathBuf};
use std::process::Command;

fn temp(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("detailflow-shade-{}", std::process::id()));
    std::fs::create_dir_all(&d).unwrap();
    d.join(name)
}

const N: usize = 32;
const R: f32 = 10.0;

/// An LBM dump of `frames` frames: a liquid sphere of radius R (cells) at the
/// lattice centre, as a smooth fill fraction (½ at distance R), plus tracers
/// at four known points.
fn sphere_dump(path: &Path, frames: u64) {
    let cells = N * N * N;
    let spec = DumpSpec::lbm_standard(7, [N as u32; 3])
        .with(FieldSpec::fixed("fill", ElemType::F32, 1, cells as u64))
        .with(FieldSpec::fixed("tracers", ElemType::F32, 3, 4));
    let c = N as f32 / 2.0;
    let fill: Vec<f32> = (0..cells)
        .map(|i| {
            let p = Vec3::new((i % N) as f32, ((i / N) % N) as f32, (i / (N * N)) as f32) + 0.5;
            (R - p.distance(Vec3::splat(c)) + 0.5).clamp(0.0, 1.0)
        })
        .collect();
    let rho = vec![1.0f32; cells];
    let zero = vec![0.0f32; cells];
    let flags = vec![0u8; cells];
    let tx = [8.0f32, 24.0, 8.0, 24.0];
    let ty = [8.0f32, 8.0, 24.0, 24.0];
    let tz = [16.0f32; 4];
    let mut w = FrameWriter::create(path, spec).unwrap();
    for k in 0..frames {
        w.append(
            k as f64,
            k,
            &[
                FieldData::F32(&rho),
                FieldData::F32x3([&zero, &zero, &zero]),
                FieldData::U8(&flags),
                FieldData::F32(&fill),
                FieldData::F32x3([&tx, &ty, &tz]),
            ],
        )
        .unwrap();
    }
    w.finish().unwrap();
}

/// The orthographic camera the view uses for the N³ lattice box.
fn lattice_camera(view: &View) -> Camera {
    Camera::fit(
        Aabb::new(Vec3::ZERO, Vec3::splat(N as f32)),
        view.azimuth,
        view.elevation,
        view.width,
        view.height,
        Projection::Orthographic,
    )
    .unwrap()
}

fn luminance(rgb: &[u8]) -> f64 {
    0.2126 * rgb[0] as f64 + 0.7152 * rgb[1] as f64 + 0.0722 * rgb[2] as f64
}

#[test]
fn a_liquid_sphere_has_a_round_silhouette_lit_from_one_side() {
    let dump = temp("sphere.dfd");
    sphere_dump(&dump, 2);
    let view = View::new(ViewKind::Surface);
    let canvas = draw_frame(&dump, &view, 1).unwrap();
    let s = lattice_camera(&view).pixels_per_unit(0.0);
    let expected = std::f32::consts::PI * (R * s) * (R * s);
    let covered = canvas.covered() as f32;
    eprintln!("sphere: {covered} px covered, πr² = {expected:.0} px");
    assert!(
        (covered / expected - 1.0).abs() < 0.03,
        "coverage {covered} px, πr² = {expected:.0} px ({:.2} %)",
        100.0 * (covered / expected - 1.0)
    );
    // the silhouette is centred: the centre pixel is covered, the corners are not
    let (w, h) = (canvas.width, canvas.height);
    assert!(canvas.depth[w / 2 + w * (h / 2)].is_finite());
    assert!(!canvas.depth[0].is_finite() && !canvas.depth[w * h - 1].is_finite());
    // light from the upper left: that quadrant is brighter than the lower right
    let (mut lit, mut nl, mut far, mut nf) = (0.0, 0, 0.0, 0);
    for y in 0..h {
        for x in 0..w {
            let p = x + w * y;
            if !canvas.depth[p].is_finite() {
                continue;
            }
            let l = luminance(&canvas.rgb[3 * p..3 * p + 3]);
            if x < w / 2 && y < h / 2 {
                lit += l;
                nl += 1;
            } else if x >= w / 2 && y >= h / 2 {
                far += l;
                nf += 1;
            }
        }
    }
    let (lit, far) = (lit / nl as f64, far / nf as f64);
    eprintln!("sphere: mean luminance {lit:.1} (upper left) vs {far:.1} (lower right)");
    assert!(lit > 1.5 * far, "lit side {lit:.1} vs far side {far:.1}");
    // deterministic, in memory and on disk
    assert_eq!(canvas, draw_frame(&dump, &view, 1).unwrap());
    let a = render_view(&dump, &temp("a"), &view, None).unwrap();
    let b = render_view(&dump, &temp("b"), &view, None).unwrap();
    assert_eq!(a.files.len(), 2);
    assert!(a.damage.is_none());
    for (x, y) in a.files.iter().zip(&b.files) {
        assert_eq!(std::fs::read(x).unwrap(), std::fs::read(y).unwrap());
    }
    assert!(a.files[0].ends_with("surface_0000.png"));
}

#[test]
fn known_particles_cover_their_discs_and_nothing_between() {
    // four tracers in the z = 16 plane, seen from the front
    let dump = temp("tracers.dfd");
    sphere_dump(&dump, 1);
    let view = View {
        azimuth: 0.0,
        elevation: 0.0,
        radius: Some(2.0),
        ..View::new(ViewKind::Particles)
    };
    let canvas = draw_frame(&dump, &view, 0).unwrap();
    let cam = lattice_camera(&view);
    let s = cam.pixels_per_unit(0.0);
    let disc = std::f32::consts::PI * (2.0 * s) * (2.0 * s);
    let covered = canvas.covered() as f32;
    eprintln!("particles: {covered} px covered, 4 discs = {:.0} px", 4.0 * disc);
    assert!(
        (covered / (4.0 * disc) - 1.0).abs() < 0.03,
        "coverage {covered} px, 4 discs of {disc:.0} px"
    );
    let w = canvas.width;
    for (x, y) in [(8.0, 8.0), (24.0, 8.0), (8.0, 24.0), (24.0, 24.0)] {
        let p = cam.project(Vec3::new(x, y, 16.0)).unwrap();
        assert!(canvas.depth[p.x as usize + w * p.y as usize].is_finite(), "({x}, {y})");
    }
    let mid = cam.project(Vec3::new(16.0, 16.0, 16.0)).unwrap();
    assert!(!canvas.depth[mid.x as usize + w * mid.y as usize].is_finite());
}

#[test]
fn sph_particles_render_and_a_sheet_tiles_the_frames() {
    let dump = temp("sph.dfd");
    let spec = DumpSpec::sph(3, 27)
        .with(FieldSpec::per_frame("positions", ElemType::F32, 3))
        .with(FieldSpec::per_frame("velocities", ElemType::F32, 3))
        .with(FieldSpec::per_frame("densities", ElemType::F32, 1));
    let mut w = FrameWriter::create(&dump, spec).unwrap();
    for k in 0..3 {
        let (mut x, mut y, mut z) = (Vec::new(), Vec::new(), Vec::new());
        for i in 0..27 {
            x.push(0.1 * (i % 3) as f32 + 0.05 * k as f32);
            y.push(0.1 * ((i / 3) % 3) as f32);
            z.push(0.1 * (i / 9) as f32);
        }
        let v = vec![0.0f32; 27];
        let rho = vec![1000.0f32; 27];
        w.append(
            k as f64,
            k,
            &[
                FieldData::F32x3([&x, &y, &z]),
                FieldData::F32x3([&v, &v, &v]),
                FieldData::F32(&rho),
            ],
        )
        .unwrap();
    }
    w.finish().unwrap();
    let view = View {
        width: 80,
        height: 60,
        ..View::new(ViewKind::Particles)
    };
    let c = draw_frame(&dump, &view, 0).unwrap();
    assert!(c.covered() > 0);
    let sheet = detailflow::io::shaded::view_sheet(&dump, &temp("sheet"), &view, None, 2).unwrap();
    let bytes = std::fs::read(&sheet.files[0]).unwrap();
    let wh = (
        u32::from_be_bytes(bytes[16..20].try_into().unwrap()),
        u32::from_be_bytes(bytes[20..24].try_into().unwrap()),
    );
    assert_eq!(wh, (2 * 80 + 2, 2 * 60 + 2), "2 × 2 tiles, 2 px apart");
    // an SPH dump has no surface
    let e = draw_frame(&dump, &View::new(ViewKind::Surface), 0).unwrap_err();
    assert!(e.contains("not an LBM dump"), "{e}");
}

#[test]
fn bad_dumps_are_refused_with_the_reason() {
    // truncated in its last frame: the intact frames render, the damage names them
    let dump = temp("cut.dfd");
    sphere_dump(&dump, 3);
    let len = std::fs::metadata(&dump).unwrap().len();
    let f = std::fs::OpenOptions::new().write(true).open(&dump).unwrap();
    f.set_len(len - 1000).unwrap();
    drop(f);
    let out = temp("cut");
    let r = render_view(&dump, &out, &View::new(ViewKind::Surface), None).unwrap();
    assert_eq!(r.files.len(), 2);
    let d = r.damage.expect("damage reported");
    assert!(d.contains("frames 0–1 are intact"), "{d}");
    let e = draw_frame(&dump, &View::new(ViewKind::Surface), 2).unwrap_err();
    assert!(
        e.contains("frame 2 does not exist") && e.contains("frames 0–1 are intact"),
        "{e}"
    );
    // the command says so and fails
    let o = Command::new(env!("CARGO_BIN_EXE_detailflow"))
        .args([
            "render",
            dump.to_str().unwrap(),
            "--out",
            out.to_str().unwrap(),
            "--view",
            "surface",
        ])
        .output()
        .unwrap();
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(!o.status.success() && err.contains("frames 0–1 are intact"), "{err}");
    // so does the slice view, one image per intact frame, and its contact sheet of them
    for sheet in [false, true] {
        let slices = temp(if sheet { "cut-sheet" } else { "cut-slices" });
        let mut args = vec!["render", dump.to_str().unwrap(), "--out", slices.to_str().unwrap()];
        args.extend(["--field", "fill"]);
        if sheet {
            args.push("--sheet");
        }
        let o = Command::new(env!("CARGO_BIN_EXE_detailflow"))
            .args(&args)
            .output()
            .unwrap();
        let err = String::from_utf8_lossy(&o.stderr);
        assert!(!o.status.success() && err.contains("frames 0–1 are intact"), "{err}");
        let images = std::fs::read_dir(&slices).unwrap().count();
        assert_eq!(images, if sheet { 1 } else { 2 }, "the intact frames' images are kept");
    }
    // a foreign file
    let foreign = temp("foreign.dfd");
    std::fs::write(&foreign, vec![7u8; 4096]).unwrap();
    let e = draw_frame(&foreign, &View::new(ViewKind::Surface), 0).unwrap_err();
    assert!(e.contains("not a detailflow frame dump"), "{e}");
    // a lattice without a free surface, a lattice without tracers, an unknown view
    let plain = temp("plain.dfd");
    let mut w = FrameWriter::create(&plain, DumpSpec::lbm_standard(1, [4, 4, 4])).unwrap();
    let (a, b) = (vec![1.0f32; 64], vec![0u8; 64]);
    w.append(
        0.0,
        0,
        &[FieldData::F32(&a), FieldData::F32x3([&a, &a, &a]), FieldData::U8(&b)],
    )
    .unwrap();
    w.finish().unwrap();
    let e = draw_frame(&plain, &View::new(ViewKind::Surface), 0).unwrap_err();
    assert!(e.contains("no `fill` field"), "{e}");
    let e = draw_frame(&plain, &View::new(ViewKind::Particles), 0).unwrap_err();
    assert!(e.contains("no `tracers` field"), "{e}");
    let o = Command::new(env!("CARGO_BIN_EXE_detailflow"))
        .args([
            "render",
            plain.to_str().unwrap(),
            "--out",
            out.to_str().unwrap(),
            "--view",
            "nope",
        ])
        .output()
        .unwrap();
    assert!(String::from_utf8_lossy(&o.stderr).contains("unknown view `nope`"));
    // a camera that cannot be
    let view = View {
        elevation: 120.0,
        ..View::new(ViewKind::Surface)
    };
    assert!(draw_frame(&dump, &view, 0).unwrap_err().contains("--elevation"));
}
