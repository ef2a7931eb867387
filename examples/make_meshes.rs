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
    println!(
        "wrote icosphere2.obj, icosphere2.stl, unit_cube_ascii.stl to {}",
        dir.display()
    );
    Ok(())
}
