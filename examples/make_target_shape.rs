//! Writes the animated target of `data/scenes/target_shape.toml` (paper
//! Fig. 6: fluid filling and following an animated shape) into
//! `data/meshes/bend/`: `cargo run --release --example make_target_shape`
//! (from the repository root).
//!
//! The shape is a closed bar of square cross-section (`W` × `W`, length `L`)
//! standing on the point `BASE`, made of rings of 8 vertices at `LEVELS + 1`
//! heights plus a centre vertex per cap: one connectivity for every frame.
//! Frame `k` is at `t = k / FPS` s; the bar stands straight until
//! `T_STILL`, then bends in the x–y plane with the bend angle
//! `θ(t) = THETA · sin(2π (t − T_STILL) / PERIOD)`: each cross-section at
//! arc length `s` is rotated by `φ = θ s / L` and sits on the circular arc
//! of radius `L / θ` (the axis keeps its length, so the volume stays within
//! a few per cent), back to straight at the last frame.

use detailflow::geometry::{write_obj, TriMesh};
use glam::Vec3;
use std::f32::consts::TAU;

const W: f32 = 0.12;
const L: f32 = 0.33;
const BASE: [f32; 3] = [0.3, 0.09, 0.15];
const LEVELS: usize = 16;
const FPS: f32 = 6.0;
const FRAMES: usize = 25;
const T_STILL: f32 = 1.5;
const PERIOD: f32 = 2.5;
const THETA: f32 = 0.5;

fn bend_angle(t: f32) -> f32 {
    if t <= T_STILL {
        0.0
    } else {
        THETA * (TAU * (t - T_STILL) / PERIOD).sin()
    }
}

/// A point at cross-section offset `(u, w)` and arc length `s` of the bar bent by `theta`.
fn place(u: f32, w: f32, s: f32, theta: f32) -> Vec3 {
    let [cx, y0, cz] = BASE;
    if theta.abs() < 1e-6 {
        return Vec3::new(cx + u, y0 + s, cz + w);
    }
    let r = L / theta;
    let phi = theta * s / L;
    Vec3::new(
        cx + r * (1.0 - phi.cos()) + u * phi.cos(),
        y0 + r * phi.sin() - u * phi.sin(),
        cz + w,
    )
}

fn bar(theta: f32) -> anyhow::Result<TriMesh> {
    let h = 0.5 * W;
    let ring = [
        (-h, -h),
        (0.0, -h),
        (h, -h),
        (h, 0.0),
        (h, h),
        (0.0, h),
        (-h, h),
        (-h, 0.0),
    ];
    let n = ring.len();
    let mut pos = Vec::new();
    for level in 0..=LEVELS {
        let s = L * level as f32 / LEVELS as f32;
        pos.extend(ring.iter().map(|&(u, w)| place(u, w, s, theta)));
    }
    let bottom = pos.len() as u32;
    pos.push(place(0.0, 0.0, 0.0, theta));
    let top = pos.len() as u32;
    pos.push(place(0.0, 0.0, L, theta));
    let v = |level: usize, a: usize| (level * n + a % n) as u32;
    let mut tris = Vec::new();
    for level in 0..LEVELS {
        for a in 0..n {
            tris.push([v(level, a), v(level + 1, a), v(level + 1, a + 1)]);
            tris.push([v(level, a), v(level + 1, a + 1), v(level, a + 1)]);
        }
    }
    for a in 0..n {
        tris.push([bottom, v(0, a), v(0, a + 1)]);
        tris.push([top, v(LEVELS, a + 1), v(LEVELS, a)]);
    }
    let mut mesh = TriMesh::new(pos.clone(), tris.clone())?;
    if mesh.signed_volume() < 0.0 {
        let flipped = tris.iter().map(|t| [t[0], t[2], t[1]]).collect();
        mesh = TriMesh::new(pos, flipped)?;
    }
    let check = mesh.check();
    anyhow::ensure!(check.is_closed(), "bar mesh is not closed: {:?}", check.first);
    Ok(mesh)
}

fn main() -> anyhow::Result<()> {
    let dir = std::path::Path::new("data/meshes/bend");
    std::fs::create_dir_all(dir)?;
    for k in 0..FRAMES {
        let t = k as f32 / FPS;
        let mesh = bar(bend_angle(t))?;
        write_obj(&mesh, dir.join(format!("bend_{k:03}.obj")))?;
        println!(
            "frame {k:3}: t = {t:.3} s, bend {:+.3} rad, volume {:.5} m³",
            bend_angle(t),
            mesh.signed_volume()
        );
    }
    println!("wrote {FRAMES} frames to {}", dir.display());
    Ok(())
}
