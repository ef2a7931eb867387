//! Writes the example meshes of `data/meshes/` that are made by code:
//! `cargo run --example make_meshes` (from the repository root).
//! `tests/geometry_files.rs` checks that the committed files are what this
//! writes.

use detailflow::geometry::{write_obj, write_stl, TriMesh};
use glam::Vec3;

fn main() -> anyhow::Result<()> {
    let dir = std::path::Path::new("data/meshes");
    std::fs::create_dir_all(dir)?;
    let sphere = TriMesh::icosphere(Vec3::ZERO, 1.0, 2);
    write_obj(&sphere, dir.join("icosphere2.obj"))?;
    write_stl(&sphere, dir.join("icosphere2.stl"), true)?;
    write_stl(
        &TriMesh::cuboid(Vec3::ZERO, Vec3::ONE),
        dir.join("unit_cube_ascii.stl"),
        false,
    )?;
    // a standing figure for data/scenes/stairs_figure.toml (paper Fig. 4): six disjoint boxes, m
    let parts: [([f32; 3], [f32; 3]); 6] = [
        ([0.07, 0.24, 0.10], [0.09, 0.32, 0.14]), // legs
        ([0.11, 0.24, 0.10], [0.13, 0.32, 0.14]),
        ([0.065, 0.33, 0.09], [0.135, 0.40, 0.15]),   // torso
        ([0.085, 0.41, 0.105], [0.115, 0.44, 0.135]), // head
        ([0.035, 0.33, 0.11], [0.055, 0.40, 0.13]),   // arms
        ([0.145, 0.33, 0.11], [0.165, 0.40, 0.13]),
    ];
    let mut figure = TriMesh::cuboid(Vec3::from(parts[0].0), Vec3::from(parts[0].1));
    for (lo, hi) in &parts[1..] {
        figure.append(&TriMesh::cuboid(Vec3::from(*lo), Vec3::from(*hi)));
    }
    write_obj(&figure, dir.join("figure.obj"))?;
    println!(
        "wrote icosphere2.obj, icosphere2.stl, unit_cube_ascii.stl, figure.obj to {}",
        dir.display()
    );
    Ok(())
}
