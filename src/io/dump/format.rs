//! The on-disk layout of a frame dump (`.dfd`), version 2 (version 1 is still read).
//!
//! ```text
//! offset 0        FileHeader (128 B)
//! offset 128      FieldDesc × field_count (64 B each)
//! header_len      frame 0: FrameHeader (64 B) | payload (payload_len B)
//!                 frame 1: ...                       every block starts 64-byte aligned
//! payload         count table: u64 × field_count, zero-padded to 64 B
//!                 then per field, per component: one plane of `count` elements, zero-padded to 64 B
//! ```
//! All integers and floats are little-endian. The file-header checksum is XXH64 over the header
//! (with `frames_hint` and `header_checksum` read as zero) followed by the field table; the frame
//! checksum is XXH64 over the frame header (with `checksum` read as zero) followed by the payload.
//! `ARCHITECTURE.md` ("Frame dumps") is the full specification.

use bytemuck::{Pod, Zeroable};

#[cfg(target_endian = "big")]
compile_error!("frame dumps are stored little-endian through Pod casts; big-endian targets are not supported");

/// First 8 bytes of every dump.
pub const FILE_MAGIC: [u8; 8] = *b"DFLWDUMP";
/// First 8 bytes of every finished frame block.
pub const FRAME_MAGIC: [u8; 8] = *b"DFLWFRAM";
/// The format version this build writes.
pub const VERSION: u32 = 2;
/// The oldest version this build reads: version 1 has no field window (its
/// `origin` and `lattice` words are zero, read as "the whole lattice").
pub const OLDEST_VERSION: u32 = 1;
/// Alignment of frame blocks, payload sections and planes.
pub const ALIGN: usize = 64;
/// Longest field name in bytes (UTF-8, stored NUL-padded in 32 bytes).
pub const MAX_NAME: usize = 31;
/// Most fields a dump can carry.
pub const MAX_FIELDS: usize = 64;
/// Frame flag: this frame is a checkpoint (flushed to disk before the next frame starts).
pub const FLAG_CHECKPOINT: u32 = 1;
/// Size of [`FileHeader`].
pub const FILE_HEADER_LEN: usize = 128;
/// Size of [`FieldDesc`].
pub const FIELD_DESC_LEN: usize = 64;
/// Size of [`FrameHeader`].
pub const FRAME_HEADER_LEN: usize = 64;
/// Byte offset of `frames_hint` inside [`FileHeader`] (the one field rewritten after creation).
pub const FRAMES_HINT_OFFSET: usize = 56;

/// The file header at offset 0.
#[derive(Clone, Copy, Debug, PartialEq, Pod, Zeroable)]
#[repr(C)]
pub struct FileHeader {
    pub magic: [u8; 8],
    pub version: u32,
    /// Bytes of header + field table = offset of frame 0 (a multiple of 64).
    pub header_len: u32,
    /// Caller-supplied hash of the scene that produced the run.
    pub scene_hash: u64,
    /// [`SolverKind`] code: 1 = LBM, 2 = SPH.
    pub solver: u32,
    pub field_count: u32,
    /// Cells `[nx, ny, nz]` of the lattice fields' grid (LBM): the field window; zero for SPH.
    pub dims: [u32; 3],
    pub reserved0: u32,
    /// Particle count at creation (SPH); zero for LBM.
    pub particles: u64,
    /// Frames written so far: a hint rewritten after each frame, never trusted to locate data.
    pub frames_hint: u64,
    /// XXH64 of this header (hint and checksum as zero) and the field table.
    pub header_checksum: u64,
    /// Version 2: the window's first cell in the interior lattice (LBM); zero in version 1.
    pub origin: [u32; 3],
    /// Version 2: the whole interior lattice `[nx, ny, nz]` (LBM); zero in version 1.
    pub lattice: [u32; 3],
    pub reserved: [u64; 4],
}

/// One entry of the field table.
#[derive(Clone, Copy, Debug, PartialEq, Pod, Zeroable)]
#[repr(C)]
pub struct FieldDesc {
    /// UTF-8 name, NUL-padded; at most 31 bytes so at least one NUL follows.
    pub name: [u8; 32],
    /// [`ElemType`] code: 1 = f32, 2 = u8, 3 = u32.
    pub elem: u8,
    /// 1 (scalar) or 3 (vector, stored as three planes).
    pub components: u8,
    /// 0: every frame has `count` elements; 1: the count is given per frame.
    pub per_frame: u8,
    pub reserved0: [u8; 5],
    /// Elements per component in every frame (fixed fields); zero for per-frame fields.
    pub count: u64,
    pub reserved: [u8; 16],
}

/// The header of one frame block.
#[derive(Clone, Copy, Debug, PartialEq, Pod, Zeroable)]
#[repr(C)]
pub struct FrameHeader {
    pub magic: [u8; 8],
    /// 0, 1, 2, ... in file order.
    pub index: u64,
    /// Simulated time in s.
    pub time: f64,
    /// Solver step of this frame.
    pub step: u64,
    /// Bytes of payload after this header (a multiple of 64).
    pub payload_len: u64,
    /// [`FLAG_CHECKPOINT`]; other bits are zero in version 1.
    pub flags: u32,
    /// Copy of the file's field count (a cross-check).
    pub field_count: u32,
    /// XXH64 of this header (checksum as zero) and the payload.
    pub checksum: u64,
    pub reserved: [u8; 8],
}

const _: () = assert!(core::mem::size_of::<FileHeader>() == FILE_HEADER_LEN);
const _: () = assert!(core::mem::size_of::<FieldDesc>() == FIELD_DESC_LEN);
const _: () = assert!(core::mem::size_of::<FrameHeader>() == FRAME_HEADER_LEN);
const _: () = assert!(core::mem::offset_of!(FileHeader, frames_hint) == FRAMES_HINT_OFFSET);

/// Which solver wrote the dump.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum SolverKind {
    Lbm,
    Sph,
}

impl SolverKind {
    pub fn code(self) -> u32 {
        match self {
            SolverKind::Lbm => 1,
            SolverKind::Sph => 2,
        }
    }
    pub fn from_code(c: u32) -> Option<Self> {
        match c {
            1 => Some(SolverKind::Lbm),
            2 => Some(SolverKind::Sph),
            _ => None,
        }
    }
    pub fn name(self) -> &'static str {
        match self {
            SolverKind::Lbm => "lbm",
            SolverKind::Sph => "sph",
        }
    }
}

/// Element type of a field.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum ElemType {
    F32,
    U8,
    U32,
}

impl ElemType {
    pub fn code(self) -> u8 {
        match self {
            ElemType::F32 => 1,
            ElemType::U8 => 2,
            ElemType::U32 => 3,
        }
    }
    pub fn from_code(c: u8) -> Option<Self> {
        match c {
            1 => Some(ElemType::F32),
            2 => Some(ElemType::U8),
            3 => Some(ElemType::U32),
            _ => None,
        }
    }
    /// Bytes per element.
    pub fn size(self) -> usize {
        match self {
            ElemType::F32 | ElemType::U32 => 4,
            ElemType::U8 => 1,
        }
    }
    pub fn name(self) -> &'static str {
        match self {
            ElemType::F32 => "f32",
            ElemType::U8 => "u8",
            ElemType::U32 => "u32",
        }
    }
}

/// How many elements a field has per frame.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum FieldCount {
    /// The same count in every frame (lattice cells).
    Fixed(u64),
    /// A count stored with each frame (SPH particles that appear or leave).
    PerFrame,
}

/// One field of a dump, as the writer's caller declares it.
#[derive(Clone, Debug, PartialEq)]
pub struct FieldSpec {
    pub name: String,
    pub elem: ElemType,
    /// 1 or 3.
    pub components: u8,
    pub count: FieldCount,
}

impl FieldSpec {
    /// A field with `count` elements per component in every frame.
    pub fn fixed(name: &str, elem: ElemType, components: u8, count: u64) -> Self {
        Self {
            name: name.to_string(),
            elem,
            components,
            count: FieldCount::Fixed(count),
        }
    }

    /// A field whose element count is given with each frame.
    pub fn per_frame(name: &str, elem: ElemType, components: u8) -> Self {
        Self {
            name: name.to_string(),
            elem,
            components,
            count: FieldCount::PerFrame,
        }
    }

    /// Check the field against the format's limits; `Err` says what is wrong.
    pub fn check(&self) -> Result<(), String> {
        let n = self.name.len();
        if n == 0 || n > MAX_NAME {
            return Err(format!("field name `{}` must be 1 to {MAX_NAME} bytes long", self.name));
        }
        if self.name.bytes().any(|b| b == 0) {
            return Err(format!("field name `{}` contains a NUL byte", self.name.escape_debug()));
        }
        if self.components != 1 && self.components != 3 {
            return Err(format!(
                "field `{}` has {} components: use 1 (scalar) or 3 (vector)",
                self.name, self.components
            ));
        }
        Ok(())
    }

    pub(crate) fn to_desc(&self) -> FieldDesc {
        let mut d = FieldDesc::zeroed();
        d.name[..self.name.len()].copy_from_slice(self.name.as_bytes());
        d.elem = self.elem.code();
        d.components = self.components;
        match self.count {
            FieldCount::Fixed(c) => d.count = c,
            FieldCount::PerFrame => d.per_frame = 1,
        }
        d
    }

    /// Read a table entry back; `Err` names what is invalid.
    pub fn from_desc(d: &FieldDesc) -> Result<Self, String> {
        let end = d.name.iter().position(|&b| b == 0).unwrap_or(d.name.len());
        let name = std::str::from_utf8(&d.name[..end])
            .map_err(|_| "field name is not UTF-8".to_string())?
            .to_string();
        if d.name[end..].iter().any(|&b| b != 0) {
            return Err(format!("field name `{name}` is not NUL-padded"));
        }
        let elem = ElemType::from_code(d.elem)
            .ok_or_else(|| format!("field `{name}` has unknown element type code {}", d.elem))?;
        let count = match (d.per_frame, d.count) {
            (0, c) => FieldCount::Fixed(c),
            (1, 0) => FieldCount::PerFrame,
            (1, c) => return Err(format!("per-frame field `{name}` declares a fixed count {c}")),
            (p, _) => return Err(format!("field `{name}` has unknown count kind {p}")),
        };
        let spec = Self {
            name,
            elem,
            components: d.components,
            count,
        };
        spec.check()?;
        Ok(spec)
    }
}

/// What a dump holds, fixed when it is created.
#[derive(Clone, Debug, PartialEq)]
pub struct DumpSpec {
    /// Caller-supplied hash of the scene (lets tools refuse to compare unrelated runs).
    pub scene_hash: u64,
    pub solver: SolverKind,
    /// Cells of the lattice fields' grid, the field window (LBM); `[0; 3]` for SPH.
    pub dims: [u32; 3],
    /// First cell of the window in the interior lattice (LBM): field element `x + nx (y + ny z)`
    /// is interior cell `origin + (x, y, z)`. The window leaves out the slabs of the lattice
    /// that are solid for the whole run; `[0; 3]` when it is the whole lattice.
    pub origin: [u32; 3],
    /// The whole interior lattice (LBM); equal to `dims` when the window is the whole lattice.
    pub lattice: [u32; 3],
    /// Particle count at creation (SPH); 0 for LBM.
    pub particles: u64,
    pub fields: Vec<FieldSpec>,
}

impl DumpSpec {
    /// An LBM dump over an `nx × ny × nz` interior; add fields with [`with`](Self::with).
    pub fn lbm(scene_hash: u64, dims: [u32; 3]) -> Self {
        Self {
            scene_hash,
            solver: SolverKind::Lbm,
            dims,
            origin: [0; 3],
            lattice: dims,
            particles: 0,
            fields: Vec::new(),
        }
    }

    /// An SPH dump starting with `particles` particles.
    pub fn sph(scene_hash: u64, particles: u64) -> Self {
        Self {
            scene_hash,
            solver: SolverKind::Sph,
            dims: [0; 3],
            origin: [0; 3],
            lattice: [0; 3],
            particles,
            fields: Vec::new(),
        }
    }

    /// Add a field (builder style).
    pub fn with(mut self, field: FieldSpec) -> Self {
        self.fields.push(field);
        self
    }

    /// The standard LBM fields over the interior: `density` (f32), `velocity` (3 × f32), `flags` (u8).
    pub fn lbm_standard(scene_hash: u64, dims: [u32; 3]) -> Self {
        let cells = dims.iter().map(|&d| d as u64).product();
        Self::lbm(scene_hash, dims)
            .with(FieldSpec::fixed("density", ElemType::F32, 1, cells))
            .with(FieldSpec::fixed("velocity", ElemType::F32, 3, cells))
            .with(FieldSpec::fixed("flags", ElemType::U8, 1, cells))
    }

    /// The fields cover only the window `origin .. origin + dims` of a `lattice`-sized
    /// interior (see [`DumpSpec::origin`]).
    pub fn with_window(mut self, origin: [u32; 3], lattice: [u32; 3]) -> Self {
        self.origin = origin;
        self.lattice = lattice;
        self
    }

    /// True when the lattice fields cover less than the whole interior.
    pub fn is_windowed(&self) -> bool {
        self.dims != self.lattice
    }

    /// Check every field and the table as a whole.
    pub fn check(&self) -> Result<(), String> {
        if self.solver == SolverKind::Lbm && self.dims.contains(&0) {
            return Err(format!(
                "the field window {:?} has an empty axis: an LBM dump covers at least one cell per axis",
                self.dims
            ));
        }
        if self.solver == SolverKind::Lbm
            && (0..3).any(|a| self.origin[a] as u64 + self.dims[a] as u64 > self.lattice[a] as u64)
        {
            return Err(format!(
                "the field window {:?} + {:?} does not fit the lattice {:?}",
                self.origin, self.dims, self.lattice
            ));
        }
        if self.fields.is_empty() {
            return Err("a dump needs at least one field".into());
        }
        if self.fields.len() > MAX_FIELDS {
            return Err(format!(
                "{} fields: at most {MAX_FIELDS} are allowed",
                self.fields.len()
            ));
        }
        for (i, f) in self.fields.iter().enumerate() {
            f.check()?;
            if self.fields[..i].iter().any(|g| g.name == f.name) {
                return Err(format!("field name `{}` is used twice", f.name));
            }
        }
        Ok(())
    }

    /// Offset of frame 0 (header + field table, a multiple of 64).
    pub fn header_len(&self) -> usize {
        FILE_HEADER_LEN + FIELD_DESC_LEN * self.fields.len()
    }
}

/// Round up to the format's alignment; `None` on overflow.
pub const fn align_up(n: u64) -> Option<u64> {
    n.checked_next_multiple_of(ALIGN as u64)
}

/// Bytes of a payload's count table.
pub fn count_table_len(fields: usize) -> u64 {
    (8 * fields.min(MAX_FIELDS) as u64).next_multiple_of(ALIGN as u64)
}

/// Byte length of one plane of `count` elements (unpadded, padded); `None` on overflow.
pub fn plane_len(elem: ElemType, count: u64) -> Option<(u64, u64)> {
    let raw = count.checked_mul(elem.size() as u64)?;
    Some((raw, align_up(raw)?))
}

/// Payload length of a frame whose fields have `counts` elements per component, or `None` on overflow.
pub fn payload_len(fields: &[FieldSpec], counts: &[u64]) -> Option<u64> {
    let mut len = count_table_len(fields.len());
    for (f, &c) in fields.iter().zip(counts) {
        let (_, padded) = plane_len(f.elem, c)?;
        len = len.checked_add(padded.checked_mul(f.components as u64)?)?;
    }
    Some(len)
}

/// Byte offset, from the start of the payload, of component `component` of field `field`, and the
/// plane's unpadded length; `None` on overflow. `counts` are the frame's elements per component.
pub fn plane_offset(fields: &[FieldSpec], counts: &[u64], field: usize, component: usize) -> Option<(u64, u64)> {
    let mut pos = count_table_len(fields.len());
    for (f, &c) in fields.iter().zip(counts).take(field) {
        pos = pos.checked_add(plane_len(f.elem, c)?.1.checked_mul(f.components as u64)?)?;
    }
    let (raw, padded) = plane_len(fields.get(field)?.elem, *counts.get(field)?)?;
    Some((pos.checked_add(padded.checked_mul(component as u64)?)?, raw))
}

/// Header checksum over the header (hint and checksum zeroed) and the field table.
pub fn header_checksum(header: &FileHeader, table: &[FieldDesc]) -> u64 {
    let mut h = *header;
    h.frames_hint = 0;
    h.header_checksum = 0;
    let mut x = super::checksum::Xxh64::new();
    x.update(bytemuck::bytes_of(&h));
    x.update(bytemuck::cast_slice(table));
    x.finish()
}
