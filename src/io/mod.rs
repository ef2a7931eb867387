//! Input and output: frame dumps ([`dump`]), the frames of an LBM run
//! ([`frames`]) and their checkpoints ([`checkpoint`]), exports for ParaView and mesh tools
//! ([`export`]), PNG previews ([`render`]; shaded views in [`shaded`], drawn by [`shade`]
//! through a [`camera`]) and the small JSON writer behind
//! the machine-readable outputs (`bench --json`, `summary.json`, `inspect --json`).
//! Mesh input and exporters land here with their issues.

pub mod camera;
pub mod checkpoint;
pub mod compare;
pub mod dump;
pub mod export;
pub mod frames;
pub mod json;
pub mod png;
pub mod render;
pub mod shade;
pub mod shaded;
pub mod sph_checkpoint;
pub mod sph_frames;
