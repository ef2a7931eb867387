//! [`FrameReader`]: maps a dump, validates it, and hands out zero-copy views.
//!
//! Opening checks, in order: the magic (a foreign file), the version (a newer
//! format, unless the header checksums as a version this build reads: then a
//! damaged version field), the header length, header checksum and field table; then every
//! frame in file order: magic, index, field count, flags, length, that the
//! length agrees with the frame's count table and the field table, that it lies
//! inside the file, and its checksum. Nothing is handed out before that.
//! The scan stops at the first zero magic (space the writer had reserved, or a
//! frame it never finished) or at the end of the file.
//!
//! [`FrameReader::open`] refuses a damaged file; [`FrameReader::recover`] keeps
//! the frames before the damage and reports it through [`FrameReader::damage`].

use super::checksum::Xxh64;
use super::error::{DumpError, Intact};
use super::format::{
    self, count_table_len, DumpSpec, ElemType, FieldCount, FieldDesc, FieldSpec, FileHeader, FrameHeader, SolverKind,
    FIELD_DESC_LEN, FILE_HEADER_LEN, FILE_MAGIC, FLAG_CHECKPOINT, FRAME_HEADER_LEN, FRAME_MAGIC, MAX_FIELDS,
    OLDEST_VERSION, VERSION,
};
use memmap2::Mmap;
use std::fs::File;
use std::io::Read;
use std::path::{Path, PathBuf};

/// Map `file` read-only.
///
/// # Safety
/// While the map lives the file must not be truncated (an access past the new end raises
/// SIGBUS) and the bytes the reader hands out must not change. The format guarantees the
/// second for every frame the reader validated: a writer only ever appends past the last
/// finished frame. Truncating or editing a dump while a reader has it open breaks the contract.
unsafe fn map_ro(file: &File) -> std::io::Result<Mmap> {
    Mmap::map(file)
}

/// One validated frame's place and metadata.
#[derive(Clone, Debug, PartialEq)]
pub struct FrameEntry {
    pub index: u64,
    pub time: f64,
    pub step: u64,
    pub flags: u32,
    /// Byte offset of the frame header.
    pub offset: u64,
    /// Header + payload bytes.
    pub len: u64,
    /// Elements per component of each field in this frame.
    pub counts: Vec<u64>,
}

impl FrameEntry {
    /// Whether the writer flagged this frame as a checkpoint.
    pub fn is_checkpoint(&self) -> bool {
        self.flags & FLAG_CHECKPOINT != 0
    }
}

/// One plane of a field, borrowed from the map.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Plane<'a> {
    F32(&'a [f32]),
    U8(&'a [u8]),
    U32(&'a [u32]),
}

impl Plane<'_> {
    pub fn len(&self) -> usize {
        match self {
            Plane::F32(s) => s.len(),
            Plane::U8(s) => s.len(),
            Plane::U32(s) => s.len(),
        }
    }
    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }
    /// Element `i` as f64 (every element type converts exactly).
    pub fn get_f64(&self, i: usize) -> f64 {
        match self {
            Plane::F32(s) => s[i] as f64,
            Plane::U8(s) => s[i] as f64,
            Plane::U32(s) => s[i] as f64,
        }
    }
}

/// A validated, memory-mapped dump.
pub struct FrameReader {
    path: PathBuf,
    map: Mmap,
    header: FileHeader,
    spec: DumpSpec,
    frames: Vec<FrameEntry>,
    damage: Option<DumpError>,
}

impl FrameReader {
    /// Open and validate the whole dump; any damaged frame is an error.
    ///
    /// # Errors
    /// [`DumpError`] naming the file, and for damage the frame and the intact prefix.
    pub fn open(path: impl AsRef<Path>) -> Result<Self, DumpError> {
        let mut r = Self::recover(path)?;
        match r.damage.take() {
            Some(e) => Err(e),
            None => Ok(r),
        }
    }

    /// Open the intact prefix of a possibly damaged dump. A bad file header is still an error
    /// (nothing can be trusted); damage after it is kept in [`damage`](Self::damage).
    pub fn recover(path: impl AsRef<Path>) -> Result<Self, DumpError> {
        let path = path.as_ref().to_path_buf();
        if path.is_dir() {
            let hint = match path.join("run.dfd").is_file() {
                true => format!("; the run's dump is {}", path.join("run.dfd").display()),
                false => String::new(),
            };
            return Err(DumpError::BadHeader {
                path,
                reason: format!("this is a directory, not a frame dump{hint}"),
            });
        }
        let mut file = File::open(&path).map_err(|e| DumpError::io(&path, "open the dump", e))?;
        let len = file
            .metadata()
            .map_err(|e| DumpError::io(&path, "read the dump's size", e))?
            .len();
        if len < FILE_HEADER_LEN as u64 {
            let mut head = Vec::new();
            file.read_to_end(&mut head)
                .map_err(|e| DumpError::io(&path, "read the dump", e))?;
            check_magic(&path, &head)?;
            return Err(DumpError::BadHeader {
                path,
                reason: format!("the file is {len} bytes, shorter than the {FILE_HEADER_LEN}-byte header"),
            });
        }
        // SAFETY: see `map_ro`; the dump is not modified behind a reader by contract.
        let map = unsafe { map_ro(&file) }.map_err(|e| DumpError::io(&path, "map the dump", e))?;
        let (header, spec) = read_header(&path, &map)?;
        let mut r = Self {
            path,
            map,
            header,
            spec,
            frames: Vec::new(),
            damage: None,
        };
        r.scan();
        Ok(r)
    }

    fn scan(&mut self) {
        let mut off = self.header.header_len as u64;
        loop {
            match self.frame_at(off) {
                Ok(Some(e)) => {
                    off += e.len;
                    self.frames.push(e);
                }
                Ok(None) => break,
                Err(e) => {
                    self.damage = Some(e);
                    return;
                }
            }
        }
        let found = self.frames.len() as u64;
        if self.header.frames_hint > found {
            self.damage = Some(DumpError::MissingFrames {
                path: self.path.clone(),
                hint: self.header.frames_hint,
                found,
            });
        }
    }

    /// Validate the frame at `off`; `Ok(None)` at the end of the frames.
    fn frame_at(&self, off: u64) -> Result<Option<FrameEntry>, DumpError> {
        let len = self.map.len() as u64;
        let i = self.frames.len() as u64;
        let intact = Intact(i);
        if off >= len {
            return Ok(None);
        }
        let corrupt = |reason: String| DumpError::Corrupt {
            path: self.path.clone(),
            frame: i,
            offset: off,
            reason,
            intact,
        };
        let truncated = |frame_end: u64| DumpError::Truncated {
            path: self.path.clone(),
            frame: i,
            file_len: len,
            frame_end,
            intact,
        };
        let rest = &self.map[off as usize..];
        if rest.len() < FRAME_HEADER_LEN {
            return if rest.iter().all(|&b| b == 0) {
                Ok(None)
            } else {
                Err(truncated(off + FRAME_HEADER_LEN as u64))
            };
        }
        let h: FrameHeader = bytemuck::pod_read_unaligned(&rest[..FRAME_HEADER_LEN]);
        if h.magic == [0; 8] {
            return Ok(None);
        }
        if h.magic != FRAME_MAGIC {
            return Err(corrupt(format!("bad frame magic {:02x?}", h.magic)));
        }
        if h.index != i {
            return Err(corrupt(format!("header says frame {}", h.index)));
        }
        if !h.time.is_finite() {
            return Err(corrupt(format!("frame time {} s is not a finite number", h.time)));
        }
        let n = self.spec.fields.len();
        if h.field_count as usize != n {
            return Err(corrupt(format!("{} fields where the dump has {n}", h.field_count)));
        }
        if h.flags & !FLAG_CHECKPOINT != 0 {
            return Err(corrupt(format!("unknown flags {:#x}", h.flags)));
        }
        if h.payload_len % format::ALIGN as u64 != 0 || h.payload_len < count_table_len(n) {
            return Err(corrupt(format!("payload length {} is not valid", h.payload_len)));
        }
        let end = (off + FRAME_HEADER_LEN as u64)
            .checked_add(h.payload_len)
            .ok_or_else(|| corrupt(format!("payload length {} overflows", h.payload_len)))?;
        if end > len {
            return Err(truncated(end));
        }
        let payload = &rest[FRAME_HEADER_LEN..(end - off) as usize];
        let counts: Vec<u64> = (0..n)
            .map(|k| u64::from_le_bytes(payload[8 * k..8 * k + 8].try_into().expect("8 bytes")))
            .collect();
        for (f, &c) in self.spec.fields.iter().zip(&counts) {
            if let FieldCount::Fixed(fc) = f.count {
                if c != fc {
                    return Err(corrupt(format!(
                        "field `{}` has {c} elements, the table says {fc}",
                        f.name
                    )));
                }
            }
        }
        match format::payload_len(&self.spec.fields, &counts) {
            Some(p) if p == h.payload_len => {}
            _ => {
                return Err(corrupt(format!(
                    "payload length {} does not match the frame's element counts",
                    h.payload_len
                )))
            }
        }
        let mut zeroed = h;
        zeroed.checksum = 0;
        let mut hash = Xxh64::new();
        hash.update(bytemuck::bytes_of(&zeroed));
        hash.update(payload);
        let sum = hash.finish();
        if sum != h.checksum {
            return Err(corrupt(format!(
                "checksum mismatch (stored {:016x}, computed {sum:016x})",
                h.checksum
            )));
        }
        Ok(Some(FrameEntry {
            index: i,
            time: h.time,
            step: h.step,
            flags: h.flags,
            offset: off,
            len: end - off,
            counts,
        }))
    }

    /// The file.
    pub fn path(&self) -> &Path {
        &self.path
    }

    /// The layout recorded in the header.
    pub fn spec(&self) -> &DumpSpec {
        &self.spec
    }

    /// The raw file header (for `frames_hint` and the format version).
    pub fn header(&self) -> &FileHeader {
        &self.header
    }

    /// Every validated frame.
    pub fn frames(&self) -> &[FrameEntry] {
        &self.frames
    }

    /// Damage found after the intact frames (only in [`recover`](Self::recover) mode).
    pub fn damage(&self) -> Option<&DumpError> {
        self.damage.as_ref()
    }

    /// Index of the field called `name`.
    pub fn field_index(&self, name: &str) -> Result<usize, DumpError> {
        self.spec
            .fields
            .iter()
            .position(|f| f.name == name)
            .ok_or_else(|| DumpError::NoSuchField {
                path: self.path.clone(),
                field: name.to_string(),
                available: self
                    .spec
                    .fields
                    .iter()
                    .map(|f| f.name.as_str())
                    .collect::<Vec<_>>()
                    .join(", "),
            })
    }

    /// Frame `index`'s entry.
    pub fn frame(&self, index: u64) -> Result<&FrameEntry, DumpError> {
        self.frames
            .get(usize::try_from(index).unwrap_or(usize::MAX))
            .ok_or(DumpError::NoSuchFrame {
                path: self.path.clone(),
                frame: index,
                count: self.frames.len() as u64,
            })
    }

    /// Component `component` of field `field` in frame `frame`, zero-copy.
    pub fn plane(&self, frame: u64, field: usize, component: usize) -> Result<Plane<'_>, DumpError> {
        let e = self.frame(frame)?;
        let spec = self.spec.fields.get(field).ok_or_else(|| DumpError::NoSuchField {
            path: self.path.clone(),
            field: format!("#{field}"),
            available: format!("{} fields", self.spec.fields.len()),
        })?;
        if component >= spec.components as usize {
            return Err(DumpError::FieldMismatch {
                field: spec.name.clone(),
                reason: format!("component {component} asked, the field has {}", spec.components),
            });
        }
        // Offsets follow from validated counts, so they lie inside the frame.
        let (rel, raw) = format::plane_offset(&self.spec.fields, &e.counts, field, component).expect("validated");
        let start = (e.offset + FRAME_HEADER_LEN as u64 + rel) as usize;
        let bytes = &self.map[start..start + raw as usize];
        let misaligned = |_| DumpError::Corrupt {
            path: self.path.clone(),
            frame,
            offset: start as u64,
            reason: format!("field `{}` is not aligned for {}", spec.name, spec.elem.name()),
            intact: Intact(frame),
        };
        Ok(match spec.elem {
            ElemType::F32 => Plane::F32(bytemuck::try_cast_slice(bytes).map_err(misaligned)?),
            ElemType::U8 => Plane::U8(bytes),
            ElemType::U32 => Plane::U32(bytemuck::try_cast_slice(bytes).map_err(misaligned)?),
        })
    }

    /// Component `component` of the f32 field `name` in frame `frame`.
    pub fn f32(&self, frame: u64, name: &str, component: usize) -> Result<&[f32], DumpError> {
        let k = self.field_index(name)?;
        match self.plane(frame, k, component)? {
            Plane::F32(s) => Ok(s),
            _ => Err(DumpError::FieldMismatch {
                field: name.to_string(),
                reason: format!("holds {}, not f32", self.spec.fields[k].elem.name()),
            }),
        }
    }
}

fn check_magic(path: &Path, bytes: &[u8]) -> Result<(), DumpError> {
    if bytes.len() < 8 || bytes[..8] != FILE_MAGIC {
        return Err(DumpError::Foreign {
            path: path.to_path_buf(),
            found: bytes[..bytes.len().min(8)].to_vec(),
        });
    }
    Ok(())
}

/// The supported version whose header checksum the header of `map` (at least
/// [`FILE_HEADER_LEN`] bytes) matches once its version field is set to it, if any.
fn damaged_version(map: &[u8]) -> Option<u32> {
    let mut h: FileHeader = bytemuck::pod_read_unaligned(&map[..FILE_HEADER_LEN]);
    let n = h.field_count as usize;
    let end = FILE_HEADER_LEN + FIELD_DESC_LEN * n;
    if n == 0 || n > MAX_FIELDS || map.len() < end {
        return None;
    }
    let table: Vec<FieldDesc> = map[FILE_HEADER_LEN..end]
        .chunks_exact(FIELD_DESC_LEN)
        .map(bytemuck::pod_read_unaligned)
        .collect();
    (OLDEST_VERSION..=VERSION).find(|&v| {
        h.version = v;
        format::header_checksum(&h, &table) == h.header_checksum
    })
}

fn read_header(path: &Path, map: &[u8]) -> Result<(FileHeader, DumpSpec), DumpError> {
    check_magic(path, map)?;
    let bad = |reason: String| DumpError::BadHeader {
        path: path.to_path_buf(),
        reason,
    };
    // The version sits at bytes 8..12 in every version, so it is read before anything else.
    let version = u32::from_le_bytes(map[8..12].try_into().expect("4 bytes"));
    if version > VERSION {
        // A header of a version this build knows, with its version field damaged, still checksums
        // as that version: say so rather than ask for a newer build.
        if let Some(v) = damaged_version(map) {
            return Err(bad(format!(
                "the version field reads {version}, but the header's checksum matches format version {v}: \
                 the header is damaged"
            )));
        }
        return Err(DumpError::UnsupportedVersion {
            path: path.to_path_buf(),
            found: version,
            supported: VERSION,
        });
    }
    if version < OLDEST_VERSION {
        return Err(bad(format!("format version {version} does not exist")));
    }
    let h: FileHeader = bytemuck::pod_read_unaligned(&map[..FILE_HEADER_LEN]);
    let n = h.field_count as usize;
    if n == 0 || n > MAX_FIELDS {
        return Err(bad(format!("{n} fields (1 to {MAX_FIELDS} are valid)")));
    }
    let header_len = FILE_HEADER_LEN + FIELD_DESC_LEN * n;
    if h.header_len as usize != header_len {
        return Err(bad(format!(
            "header length {} does not match {n} fields ({header_len})",
            h.header_len
        )));
    }
    if map.len() < header_len {
        return Err(bad(format!(
            "the field table is cut short ({} of {header_len} bytes)",
            map.len()
        )));
    }
    let table: Vec<FieldDesc> = map[FILE_HEADER_LEN..header_len]
        .chunks_exact(FIELD_DESC_LEN)
        .map(bytemuck::pod_read_unaligned)
        .collect();
    let sum = format::header_checksum(&h, &table);
    if sum != h.header_checksum {
        return Err(bad(format!(
            "header checksum mismatch (stored {:016x}, computed {sum:016x})",
            h.header_checksum
        )));
    }
    let solver = SolverKind::from_code(h.solver).ok_or_else(|| bad(format!("unknown solver code {}", h.solver)))?;
    let fields = table
        .iter()
        .enumerate()
        .map(|(k, d)| FieldSpec::from_desc(d).map_err(|r| bad(format!("field {k}: {r}"))))
        .collect::<Result<Vec<_>, _>>()?;
    // version 1 has no window: its fields cover the whole lattice
    let (origin, lattice) = match (version, solver) {
        (1, _) | (_, SolverKind::Sph) => ([0; 3], if solver == SolverKind::Lbm { h.dims } else { [0; 3] }),
        _ => (h.origin, h.lattice),
    };
    let spec = DumpSpec {
        scene_hash: h.scene_hash,
        solver,
        dims: h.dims,
        origin,
        lattice,
        particles: h.particles,
        fields,
    };
    spec.check().map_err(bad)?;
    Ok((h, spec))
}
