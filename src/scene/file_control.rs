//! The `[control]` table of scene files and its `[[control.set]]` entries,
//! shared by lattice and SPH scenes (read by [`super::file`] and
//! [`super::sph_file`], built by `super::control_sets`): the sources of
//! control particles (paper §3.1: points, grid, sphere, mesh with an animated
//! sequence, a recording, built-in functions of time, a keyframed path) and
//! each set's strengths and timing. Units are metres and seconds; the schema's
//! example is in [`super::file`].

use serde::Deserialize;
use toml::Spanned;

#[derive(Clone, Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SphereSource {
    #[serde(deserialize_with = "super::exact::xyz")]
    pub centre: [f64; 3],
    pub radius: Spanned<f64>,
}

/// A regular lattice of `count` points spanning `min ..= max` (m).
#[derive(Clone, Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct GridSource {
    #[serde(deserialize_with = "super::exact::xyz")]
    pub min: [f64; 3],
    #[serde(deserialize_with = "super::exact::xyz")]
    pub max: [f64; 3],
    #[serde(deserialize_with = "super::exact::spanned_count")]
    pub count: Spanned<[i64; 3]>,
}

#[derive(Clone, Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RecordingSource {
    /// A frame dump of an earlier run (relative to the scene file).
    pub file: String,
    /// `tracers` (LBM, cell units of that run) or `positions` (SPH, metres).
    #[serde(default = "tracers")]
    pub field: String,
    /// Keep every k-th particle.
    #[serde(default = "one")]
    pub every: Spanned<i64>,
    /// Metres per unit of the recorded positions (that run's cell size for tracers).
    #[serde(default = "unit")]
    pub scale: f64,
    /// Added after scaling, metres.
    #[serde(default, deserialize_with = "super::exact::xyz")]
    pub offset: [f64; 3],
}

fn tracers() -> String {
    "tracers".into()
}
fn one() -> Spanned<i64> {
    Spanned::new(0..0, 1)
}
fn unit() -> f64 {
    1.0
}

#[derive(Clone, Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SetEntry {
    pub name: String,
    #[serde(default, deserialize_with = "super::exact::opt_points")]
    pub points: Option<Vec<[f64; 3]>>,
    pub grid: Option<GridSource>,
    pub sphere: Option<SphereSource>,
    pub mesh: Option<Spanned<String>>,
    /// Animated meshes for a `mesh` set (same connectivity as `mesh`).
    pub sequence: Option<Spanned<MeshSequence>>,
    pub recording: Option<RecordingSource>,
    /// Built-in function of time: a column spinning about its vertical axis.
    pub rotating_column: Option<RotatingColumnSource>,
    /// Built-in function of time: a travelling vortex ring.
    pub vortex_ring: Option<VortexRingSource>,
    /// Keyframes moving the set's cloud (`points`, `grid`, `sphere` or a
    /// still `mesh`) rigidly along a path.
    pub path: Option<Spanned<PathSource>>,
    #[serde(default, deserialize_with = "super::exact::xyz")]
    pub velocity: [f64; 3],
    pub spacing: Option<Spanned<f64>>,
    pub radius: Option<Spanned<f64>>,
    #[serde(default)]
    pub w_a: f64,
    #[serde(default = "zero_spanned")]
    pub w_v: Spanned<f64>,
    #[serde(default = "zero_spanned")]
    pub start: Spanned<f64>,
    pub end: Option<Spanned<f64>>,
    pub offset: Option<f64>,
    #[serde(default = "unit_spanned")]
    pub scale: Spanned<f64>,
    #[serde(default)]
    pub reverse: bool,
    #[serde(default = "zero_spanned")]
    pub fade_in: Spanned<f64>,
    #[serde(default = "zero_spanned")]
    pub fade_out: Spanned<f64>,
}

/// A vertical column of control particles spinning about its axis (paper
/// §3.1 (a)): axis through `(axis[0], ·, axis[1])` m, from height `y[0]` to
/// `y[1]` m, `radius` m, `omega` rad/s (positive turns x towards z: clockwise
/// seen from above, a rotation by −ω about +y).
#[derive(Clone, Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RotatingColumnSource {
    #[serde(deserialize_with = "super::exact::pair")]
    pub axis: [f64; 2],
    #[serde(deserialize_with = "super::exact::pair")]
    pub y: [f64; 2],
    pub radius: f64,
    pub omega: f64,
}

/// A vortex ring of control particles (paper §3.1 (a)): a torus around
/// `centre` (m) and `axis`, ring radius `ring`, core radius `core` (m),
/// swirling at `swirl` m/s at the core's edge and travelling along the axis
/// at `travel` m/s.
#[derive(Clone, Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct VortexRingSource {
    #[serde(deserialize_with = "super::exact::xyz")]
    pub centre: [f64; 3],
    #[serde(deserialize_with = "super::exact::xyz")]
    pub axis: [f64; 3],
    pub ring: f64,
    pub core: f64,
    #[serde(default)]
    pub swirl: f64,
    #[serde(default)]
    pub travel: f64,
}

/// A keyframed path (paper §3.1 (a)): at track time `times[k]` s the set's
/// cloud stands translated by `offsets[k]` m from where its source puts it,
/// linear in between and held outside; velocities come from the motion.
/// Track time counts from the set's `start` (its `offset` defaults to 0 for
/// a path, not to the first key), times its `scale`.
#[derive(Clone, Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct PathSource {
    pub times: Vec<f64>,
    #[serde(deserialize_with = "super::exact::points")]
    pub offsets: Vec<[f64; 3]>,
}

/// The frames of an animated target mesh: `pattern` with one frame-number
/// placeholder (`{}`, `{:03}`, `%03d`, `###`; relative to the scene file),
/// frames `first ..= last`, frame `k` at track time `(k − first) / fps` s.
#[derive(Clone, Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct MeshSequence {
    pub pattern: String,
    pub frames: [u32; 2],
    pub fps: f64,
}

fn zero_spanned() -> Spanned<f64> {
    Spanned::new(0..0, 0.0)
}

fn unit_spanned() -> Spanned<f64> {
    Spanned::new(0..0, 1.0)
}

#[derive(Clone, Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Control {
    /// `off`, `direct` or `detail_preserving` (the default).
    #[serde(default = "detail")]
    pub mode: Spanned<String>,
    /// Steps between force updates (default 32 on the lattice, 1 for SPH).
    pub interval: Option<Spanned<i64>>,
    #[serde(default)]
    pub fade_gravity: bool,
    /// Lattice raster: cells between kernel nodes (0 chosen from the radii, 1, 2).
    pub node_spacing: Option<Spanned<i64>>,
    #[serde(default)]
    pub set: Vec<SetEntry>,
}

fn detail() -> Spanned<String> {
    Spanned::new(0..0, "detail_preserving".into())
}

impl Control {
    /// The update interval in steps, `default` when the scene leaves it open.
    pub fn interval_or(&self, default: u64) -> u64 {
        self.interval.as_ref().map_or(default, |i| *i.get_ref() as u64)
    }
}
