//! [`FrameWriter`]: appends checksummed frames to a memory-mapped dump.
//!
//! The file grows in large chunks (`set_len`, sparse until written) and only
//! the chunk being filled is mapped, so the per-frame cost is the copy into the
//! page cache plus the checksum, computed on the same bytes while they are in
//! cache. A frame is published by writing its header last, magic last of all:
//! until then the reader sees a zero magic and stops before it.
//!
//! What survives:
//! * **a killed process** (SIGKILL, panic, abort) — every frame `append`
//!   returned for: the mapping is `MAP_SHARED`, so each store is in the page
//!   cache the moment it is made, and the kernel writes it back later. A frame
//!   cut short has no magic and is not seen.
//! * **a power loss or kernel crash** — only what reached the disk: frames up
//!   to the last [`checkpoint`](FrameWriter::append_checkpoint) or
//!   [`sync`](FrameWriter::sync) (and everything after [`finish`](FrameWriter::finish)).
//!   Pages of later frames reach the disk in no particular order; a reader finds
//!   any such frame incomplete by its checksum and keeps the frames before it.

use super::checksum::Xxh64;
use super::error::DumpError;
use super::format::{
    self, count_table_len, DumpSpec, ElemType, FieldCount, FileHeader, FrameHeader, FILE_MAGIC, FLAG_CHECKPOINT,
    FRAMES_HINT_OFFSET, FRAME_HEADER_LEN, FRAME_MAGIC, MAX_FIELDS, VERSION,
};
use super::slot::FrameSlot;
use bytemuck::Zeroable;
use memmap2::{MmapMut, MmapOptions};
use std::fs::File;
use std::path::{Path, PathBuf};
use std::sync::atomic::{fence, Ordering};

/// The data of one field for one frame. A 3-component field is either one
/// slice holding the three planes back to back (`x…x y…y z…z`) or three slices.
#[derive(Clone, Copy, Debug)]
pub enum FieldData<'a> {
    F32(&'a [f32]),
    U8(&'a [u8]),
    U32(&'a [u32]),
    F32x3([&'a [f32]; 3]),
}

impl FieldData<'_> {
    fn elem(&self) -> ElemType {
        match self {
            FieldData::F32(_) | FieldData::F32x3(_) => ElemType::F32,
            FieldData::U8(_) => ElemType::U8,
            FieldData::U32(_) => ElemType::U32,
        }
    }

    /// Elements per component, given the field's component count.
    ///
    /// # Errors
    /// [`DumpError::FieldMismatch`] (naming `name`) when the data is not a whole number of elements.
    pub fn count(&self, components: usize, name: &str) -> Result<u64, DumpError> {
        let mismatch = |reason: String| DumpError::FieldMismatch {
            field: name.to_string(),
            reason,
        };
        let len = match self {
            FieldData::F32(s) => s.len(),
            FieldData::U8(s) => s.len(),
            FieldData::U32(s) => s.len(),
            FieldData::F32x3(p) => {
                if components != 3 {
                    return Err(mismatch(format!(
                        "given as 3 planes but the field has {components} component"
                    )));
                }
                if p[1].len() != p[0].len() || p[2].len() != p[0].len() {
                    return Err(mismatch(format!(
                        "the 3 planes have different lengths {}, {}, {}",
                        p[0].len(),
                        p[1].len(),
                        p[2].len()
                    )));
                }
                return Ok(p[0].len() as u64);
            }
        };
        if len % components != 0 {
            return Err(mismatch(format!(
                "{len} values are not a whole number of {components}-component elements"
            )));
        }
        Ok((len / components) as u64)
    }

    /// Plane `c` of a field of `count` elements per component, as bytes.
    ///
    /// # Panics
    /// When the data holds fewer than `(c + 1) · count` elements.
    pub fn plane(&self, c: usize, count: usize) -> &[u8] {
        match self {
            FieldData::F32(s) => bytemuck::cast_slice(&s[c * count..(c + 1) * count]),
            FieldData::U8(s) => &s[c * count..(c + 1) * count],
            FieldData::U32(s) => bytemuck::cast_slice(&s[c * count..(c + 1) * count]),
            FieldData::F32x3(p) => bytemuck::cast_slice(p[c]),
        }
    }
}

/// Where a frame went.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct FrameInfo {
    pub index: u64,
    /// Byte offset of the frame header.
    pub offset: u64,
    /// Header + payload bytes.
    pub len: u64,
}

/// Default growth of the file (it is sparse until written, so this costs no disk).
pub const DEFAULT_GROW: u64 = 256 << 20;
/// Bytes copied and hashed per step, small enough to stay in L1/L2 between the two.
const COPY_BLOCK: usize = 32 << 10;

/// Map `len` bytes of `file` from `offset` (any multiple of 64) for writing.
///
/// # Safety
/// While the map lives, nobody may truncate the file below `offset + len`
/// (an access past the end raises SIGBUS) and nobody else may write the mapped
/// range. [`FrameWriter`] creates the file itself and is its only writer; the
/// format's contract is that nothing else modifies a dump being written.
unsafe fn map_mut(file: &File, offset: u64, len: usize) -> std::io::Result<MmapMut> {
    MmapOptions::new().offset(offset).len(len).map_mut(file)
}

/// Appends frames to one dump file. Create with [`create`](Self::create), end
/// with [`finish`](Self::finish) (dropping the writer also trims the file, without syncing).
pub struct FrameWriter {
    path: PathBuf,
    file: File,
    spec: DumpSpec,
    /// Header and field table, mapped for the life of the writer (only `frames_hint` changes).
    head: MmapMut,
    /// The chunk being filled: file bytes `[win_start, win_start + len)`.
    win: Option<MmapMut>,
    win_start: u64,
    /// End of the last finished frame.
    end: u64,
    file_len: u64,
    frames: u64,
    grow: u64,
    /// A frame was opened and dropped: its bytes must be cleared before reuse.
    abandoned: bool,
    closed: bool,
}

impl FrameWriter {
    /// Create the dump at `path` with the given layout; an existing file there is unlinked first.
    ///
    /// # Errors
    /// [`DumpError::BadSpec`] for an invalid field table, [`DumpError::Io`] when the file cannot be made.
    pub fn create(path: impl AsRef<Path>, spec: DumpSpec) -> Result<Self, DumpError> {
        let path = path.as_ref().to_path_buf();
        spec.check().map_err(DumpError::BadSpec)?;
        let table: Vec<_> = spec.fields.iter().map(|f| f.to_desc()).collect();
        let header_len = spec.header_len();
        let mut header = FileHeader::zeroed();
        header.magic = FILE_MAGIC;
        header.version = VERSION;
        header.header_len = header_len as u32;
        header.scene_hash = spec.scene_hash;
        header.solver = spec.solver.code();
        header.field_count = spec.fields.len() as u32;
        header.dims = spec.dims;
        header.origin = spec.origin;
        header.lattice = spec.lattice;
        header.particles = spec.particles;
        header.header_checksum = format::header_checksum(&header, &table);

        // An old dump is unlinked, not truncated: a reader that still maps it keeps its bytes.
        match std::fs::remove_file(&path) {
            Err(e) if e.kind() != std::io::ErrorKind::NotFound => {
                return Err(DumpError::io(&path, "replace the old dump", e));
            }
            _ => {}
        }
        let file = File::options()
            .read(true)
            .write(true)
            .create_new(true)
            .open(&path)
            .map_err(|e| DumpError::io(&path, "create the dump", e))?;
        file.set_len(header_len as u64)
            .map_err(|e| DumpError::io(&path, "size the dump", e))?;
        // SAFETY: we just created the file and are its only writer.
        let mut head =
            unsafe { map_mut(&file, 0, header_len) }.map_err(|e| DumpError::io(&path, "map the dump header", e))?;
        head[..format::FILE_HEADER_LEN].copy_from_slice(bytemuck::bytes_of(&header));
        head[format::FILE_HEADER_LEN..].copy_from_slice(bytemuck::cast_slice(&table));
        Ok(Self {
            path,
            file,
            spec,
            head,
            win: None,
            win_start: header_len as u64,
            end: header_len as u64,
            file_len: header_len as u64,
            frames: 0,
            grow: DEFAULT_GROW,
            abandoned: false,
            closed: false,
        })
    }

    /// Reopen the dump at `path` to append after its first `keep` frames, which end at byte
    /// `end` (as a [`FrameReader`](super::FrameReader) found them); everything after `end` is
    /// cut off. The file's header must be the one `spec` describes. This is the one place a
    /// dump is shortened: no reader may have it open (see the reader's `# Safety` contract).
    ///
    /// # Errors
    /// [`DumpError::BadHeader`] when the header is not `spec`'s or `end` lies past the file,
    /// [`DumpError::Io`] when the file cannot be opened, cut or mapped.
    pub fn reopen(path: impl AsRef<Path>, spec: DumpSpec, keep: u64, end: u64) -> Result<Self, DumpError> {
        let path = path.as_ref().to_path_buf();
        spec.check().map_err(DumpError::BadSpec)?;
        let table: Vec<_> = spec.fields.iter().map(|f| f.to_desc()).collect();
        let header_len = spec.header_len();
        let bad = |reason: String| DumpError::BadHeader {
            path: path.clone(),
            reason,
        };
        let file = File::options()
            .read(true)
            .write(true)
            .open(&path)
            .map_err(|e| DumpError::io(&path, "open the dump for appending", e))?;
        let len = file
            .metadata()
            .map_err(|e| DumpError::io(&path, "read the dump's size", e))?
            .len();
        if end < header_len as u64 || end > len {
            return Err(bad(format!(
                "frames to keep end at byte {end}, the file has {len} bytes and a {header_len}-byte header"
            )));
        }
        // SAFETY: the caller's contract: nobody else writes or maps the dump now.
        let mut head =
            unsafe { map_mut(&file, 0, header_len) }.map_err(|e| DumpError::io(&path, "map the dump header", e))?;
        let header: FileHeader = bytemuck::pod_read_unaligned(&head[..format::FILE_HEADER_LEN]);
        let stored_table = &head[format::FILE_HEADER_LEN..header_len];
        if header.magic == FILE_MAGIC && header.version != VERSION {
            return Err(bad(format!(
                "written in format version {} (this build appends to version {VERSION}): run the scene from the start",
                header.version
            )));
        }
        if header.magic != FILE_MAGIC
            || header.scene_hash != spec.scene_hash
            || header.dims != spec.dims
            || header.origin != spec.origin
            || header.lattice != spec.lattice
            || header.field_count as usize != spec.fields.len()
            || stored_table != bytemuck::cast_slice::<_, u8>(&table)
        {
            return Err(bad("the header and field table are not those of this run".into()));
        }
        drop(head);
        file.set_len(end)
            .map_err(|e| DumpError::io(&path, "cut the dump after the kept frames", e))?;
        // SAFETY: as above; the file is at least `end ≥ header_len` bytes long.
        head = unsafe { map_mut(&file, 0, header_len) }.map_err(|e| DumpError::io(&path, "map the dump header", e))?;
        head[FRAMES_HINT_OFFSET..FRAMES_HINT_OFFSET + 8].copy_from_slice(&keep.to_le_bytes());
        Ok(Self {
            path,
            file,
            spec,
            head,
            win: None,
            win_start: end,
            end,
            file_len: end,
            frames: keep,
            grow: DEFAULT_GROW,
            abandoned: false,
            closed: false,
        })
    }

    /// Grow the file by at least `bytes` (at least 1 MiB) whenever a frame does not fit
    /// (default [`DEFAULT_GROW`]); each growth maps a new chunk.
    pub fn set_grow_chunk(&mut self, bytes: u64) {
        self.grow = bytes.max(1 << 20);
    }

    /// The file being written.
    pub fn path(&self) -> &Path {
        &self.path
    }

    /// The layout given at creation.
    pub fn spec(&self) -> &DumpSpec {
        &self.spec
    }

    /// Frames written so far.
    pub fn frames(&self) -> u64 {
        self.frames
    }

    /// Bytes of finished data (header + frames).
    pub fn bytes(&self) -> u64 {
        self.end
    }

    /// Open the next frame for writing in place: the caller fills its planes in the map (the
    /// solver's moments pass can write there directly, saving a copy), then
    /// [`commit`](FrameSlot::commit)s it. `counts` are the elements per component of each field.
    /// Dropping the slot uncommitted publishes nothing.
    ///
    /// # Errors
    /// [`DumpError::FieldMismatch`] for counts that disagree with the table, [`DumpError::Io`]
    /// when the file cannot grow.
    pub fn begin_frame(&mut self, time: f64, step: u64, counts: &[u64]) -> Result<FrameSlot<'_>, DumpError> {
        FrameSlot::open(self, time, step, counts)
    }

    /// Append one frame; `fields` follow the field table's order.
    ///
    /// # Errors
    /// [`DumpError::FieldMismatch`] when a field's type or length does not match the table
    /// (nothing is written then), [`DumpError::Io`] when the file cannot grow.
    pub fn append(&mut self, time: f64, step: u64, fields: &[FieldData]) -> Result<FrameInfo, DumpError> {
        self.append_flagged(time, step, 0, fields)
    }

    /// Append a checkpoint frame and [`sync`](Self::sync): it and every frame before it survive a power loss.
    pub fn append_checkpoint(&mut self, time: f64, step: u64, fields: &[FieldData]) -> Result<FrameInfo, DumpError> {
        let info = self.append_flagged(time, step, FLAG_CHECKPOINT, fields)?;
        self.sync()?;
        Ok(info)
    }

    /// Flush every finished frame and the frame-count hint to disk: `msync` of the
    /// mapped chunk and the header, then `fdatasync` for chunks already unmapped.
    pub fn sync(&mut self) -> Result<(), DumpError> {
        if let Some(w) = &self.win {
            let len = (self.end - self.win_start) as usize;
            w.flush_range(0, len)
                .map_err(|e| DumpError::io(&self.path, "flush frames to disk", e))?;
        }
        self.head
            .flush()
            .map_err(|e| DumpError::io(&self.path, "flush the dump header to disk", e))?;
        self.file
            .sync_data()
            .map_err(|e| DumpError::io(&self.path, "sync the dump", e))
    }

    /// Sync, trim the file to its data and close it. Returns the number of frames.
    pub fn finish(mut self) -> Result<u64, DumpError> {
        self.sync()?;
        self.close()?;
        self.file
            .sync_all()
            .map_err(|e| DumpError::io(&self.path, "sync the trimmed dump", e))?;
        Ok(self.frames)
    }

    fn close(&mut self) -> Result<(), DumpError> {
        if self.closed {
            return Ok(());
        }
        self.closed = true;
        self.win = None;
        self.file
            .set_len(self.end)
            .map_err(|e| DumpError::io(&self.path, "trim the dump", e))
    }

    fn append_flagged(
        &mut self,
        time: f64,
        step: u64,
        flags: u32,
        fields: &[FieldData],
    ) -> Result<FrameInfo, DumpError> {
        let n = self.spec.fields.len();
        if fields.len() != n {
            return Err(DumpError::FieldMismatch {
                field: "*".into(),
                reason: format!("{} fields given, the dump has {n}", fields.len()),
            });
        }
        let mut counts = [0u64; MAX_FIELDS];
        for (i, (spec, data)) in self.spec.fields.iter().zip(fields).enumerate() {
            if data.elem() != spec.elem {
                return Err(DumpError::FieldMismatch {
                    field: spec.name.clone(),
                    reason: format!(
                        "given {} data, the field holds {}",
                        data.elem().name(),
                        spec.elem.name()
                    ),
                });
            }
            counts[i] = data.count(spec.components as usize, &spec.name)?;
        }
        let counts = &counts[..n];
        let (off, mut header) = self.open_frame(time, step, flags, counts)?;
        let frame_len = FRAME_HEADER_LEN + header.payload_len as usize;
        let win = self.win.as_mut().expect("open_frame maps a window");
        let body = &mut win[off + FRAME_HEADER_LEN..off + frame_len];
        let mut hash = Xxh64::new();
        hash.update(bytemuck::bytes_of(&header));
        let ct = count_table_len(n) as usize;
        hash.update(&body[..ct]);
        let mut pos = ct;
        for ((spec, data), &count) in self.spec.fields.iter().zip(fields).zip(counts) {
            let (raw, padded) = format::plane_len(spec.elem, count).expect("checked by open_frame");
            for c in 0..spec.components as usize {
                let src = data.plane(c, count as usize);
                debug_assert_eq!(src.len() as u64, raw);
                let (d, pad) = body[pos..pos + padded as usize].split_at_mut(raw as usize);
                copy_hashed(src, d, &mut hash);
                pad.fill(0);
                hash.update(pad);
                pos += padded as usize;
            }
        }
        debug_assert_eq!(pos as u64, header.payload_len);
        header.checksum = hash.finish();
        Ok(self.publish(off, &header))
    }

    /// Check `counts` against the table, map room for the frame, zero it if an abandoned
    /// frame left bytes there, and write its count table. Returns the frame's offset in the
    /// window and its header (checksum still zero).
    pub(super) fn open_frame(
        &mut self,
        time: f64,
        step: u64,
        flags: u32,
        counts: &[u64],
    ) -> Result<(usize, FrameHeader), DumpError> {
        let n = self.spec.fields.len();
        if self.closed {
            return Err(DumpError::BadSpec("append after finish".into()));
        }
        if !time.is_finite() {
            return Err(DumpError::BadSpec(format!(
                "frame time {time} s is not a finite number"
            )));
        }
        if counts.len() != n {
            return Err(DumpError::FieldMismatch {
                field: "*".into(),
                reason: format!("{} counts given, the dump has {n} fields", counts.len()),
            });
        }
        for (spec, &c) in self.spec.fields.iter().zip(counts) {
            if let FieldCount::Fixed(fc) = spec.count {
                if c != fc {
                    return Err(DumpError::FieldMismatch {
                        field: spec.name.clone(),
                        reason: format!("{c} elements given, the field holds {fc} per frame"),
                    });
                }
            }
        }
        let payload = format::payload_len(&self.spec.fields, counts).ok_or_else(|| DumpError::TooLarge {
            path: self.path.clone(),
            len: u64::MAX,
        })?;
        let frame_len = FRAME_HEADER_LEN as u64 + payload;
        self.reserve(self.end + frame_len)?;
        let off = (self.end - self.win_start) as usize;
        let win = self.win.as_mut().expect("reserve maps a window");
        let frame = &mut win[off..off + frame_len as usize];
        if self.abandoned {
            // A frame begun and dropped left bytes here: unpublished, so they may be cleared.
            frame.fill(0);
            self.abandoned = false;
        }
        let body = &mut frame[FRAME_HEADER_LEN..];
        for (i, c) in counts.iter().enumerate() {
            body[8 * i..8 * i + 8].copy_from_slice(&c.to_le_bytes());
        }
        let mut header = FrameHeader::zeroed();
        header.magic = FRAME_MAGIC;
        header.index = self.frames;
        header.time = time;
        header.step = step;
        header.payload_len = payload;
        header.flags = flags;
        header.field_count = n as u32;
        Ok((off, header))
    }

    /// Publish the frame at window offset `off`: its header without the magic, then the magic,
    /// then the frame-count hint. Everything before this call is part of the frame.
    pub(super) fn publish(&mut self, off: usize, header: &FrameHeader) -> FrameInfo {
        let win = self.win.as_mut().expect("a frame is open");
        let hdr = &mut win[off..off + FRAME_HEADER_LEN];
        hdr[8..].copy_from_slice(&bytemuck::bytes_of(header)[8..]);
        fence(Ordering::SeqCst);
        hdr[..8].copy_from_slice(&header.magic);
        fence(Ordering::SeqCst);
        let len = FRAME_HEADER_LEN as u64 + header.payload_len;
        let info = FrameInfo {
            index: self.frames,
            offset: self.end,
            len,
        };
        self.end += len;
        self.frames += 1;
        self.head[FRAMES_HINT_OFFSET..FRAMES_HINT_OFFSET + 8].copy_from_slice(&self.frames.to_le_bytes());
        info
    }

    /// The mapped bytes of the open frame at window offset `off`.
    pub(super) fn frame_bytes(&mut self, off: usize, len: usize) -> &mut [u8] {
        &mut self.win.as_mut().expect("a frame is open")[off..off + len]
    }

    /// Note that an opened frame was dropped unpublished.
    pub(super) fn abandon(&mut self) {
        self.abandoned = true;
    }

    /// Make sure file bytes `[end, need)` are mapped, growing the file in large chunks.
    fn reserve(&mut self, need: u64) -> Result<(), DumpError> {
        if let Some(w) = &self.win {
            if need <= self.win_start + w.len() as u64 {
                return Ok(());
            }
        }
        let frame_len = need - self.end;
        if need > self.file_len {
            let grow = self.grow.max(2 * frame_len);
            let new_len = need
                .checked_add(grow)
                .and_then(|n| n.checked_next_multiple_of(1 << 20))
                .ok_or(DumpError::TooLarge {
                    path: self.path.clone(),
                    len: frame_len,
                })?;
            self.file
                .set_len(new_len)
                .map_err(|e| DumpError::io(&self.path, "grow the dump", e))?;
            self.file_len = new_len;
        }
        // Frames already written stay in the page cache when their window is unmapped.
        self.win = None;
        let len = usize::try_from(self.file_len - self.end).map_err(|_| DumpError::TooLarge {
            path: self.path.clone(),
            len: frame_len,
        })?;
        // SAFETY: the writer is the dump's only writer and never truncates below `file_len` while mapped.
        let win = unsafe { map_mut(&self.file, self.end, len) }
            .map_err(|e| DumpError::io(&self.path, "map the dump for writing", e))?;
        self.win = Some(win);
        self.win_start = self.end;
        Ok(())
    }
}

impl Drop for FrameWriter {
    fn drop(&mut self) {
        // Trim the unwritten tail; a caller who needs durability calls `finish`.
        let _ = self.close();
    }
}

/// Copy `src` into `dst` block by block, hashing each block while it is in cache.
fn copy_hashed(src: &[u8], dst: &mut [u8], hash: &mut Xxh64) {
    for (s, d) in src.chunks(COPY_BLOCK).zip(dst.chunks_mut(COPY_BLOCK)) {
        d.copy_from_slice(s);
        hash.update(s);
    }
}
