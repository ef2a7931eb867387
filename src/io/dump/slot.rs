//! [`FrameSlot`]: a frame written in place in the map, then committed.
//!
//! `append` copies caller buffers into the map; a slot instead hands out the
//! mapped planes themselves, so whatever computes a field (the LBM moments
//! pass) stores it straight into the page cache. Commit hashes the payload in
//! one pass and publishes the header exactly as `append` does.

use super::checksum::Xxh64;
use super::error::DumpError;
use super::format::{self, ElemType, FrameHeader, FLAG_CHECKPOINT, FRAME_HEADER_LEN};
use super::writer::{FrameInfo, FrameWriter};

/// An open, unpublished frame. See [`FrameWriter::begin_frame`].
pub struct FrameSlot<'w> {
    w: &'w mut FrameWriter,
    /// Offset of the frame header in the writer's window.
    off: usize,
    header: FrameHeader,
    counts: Vec<u64>,
    done: bool,
}

impl<'w> FrameSlot<'w> {
    pub(super) fn open(w: &'w mut FrameWriter, time: f64, step: u64, counts: &[u64]) -> Result<Self, DumpError> {
        let (off, header) = w.open_frame(time, step, 0, counts)?;
        Ok(Self {
            w,
            off,
            header,
            counts: counts.to_vec(),
            done: false,
        })
    }

    fn plane_bytes(&mut self, field: usize, component: usize, elem: ElemType) -> Result<&mut [u8], DumpError> {
        let spec = self
            .w
            .spec()
            .fields
            .get(field)
            .ok_or_else(|| DumpError::FieldMismatch {
                field: format!("#{field}"),
                reason: format!("the dump has {} fields", self.w.spec().fields.len()),
            })?;
        if spec.elem != elem || component >= spec.components as usize {
            return Err(DumpError::FieldMismatch {
                field: spec.name.clone(),
                reason: format!(
                    "asked for {} component {component}, the field holds {} × {}",
                    elem.name(),
                    spec.components,
                    spec.elem.name()
                ),
            });
        }
        let (rel, raw) =
            format::plane_offset(&self.w.spec().fields, &self.counts, field, component).expect("checked on open");
        let len = FRAME_HEADER_LEN + self.header.payload_len as usize;
        let start = FRAME_HEADER_LEN + rel as usize;
        Ok(&mut self.w.frame_bytes(self.off, len)[start..start + raw as usize])
    }

    /// Component `component` of the f32 field `field` (table index), to fill in place.
    pub fn f32_mut(&mut self, field: usize, component: usize) -> Result<&mut [f32], DumpError> {
        let b = self.plane_bytes(field, component, ElemType::F32)?;
        Ok(bytemuck::cast_slice_mut(b))
    }

    /// Component `component` of the u8 field `field`.
    pub fn u8_mut(&mut self, field: usize, component: usize) -> Result<&mut [u8], DumpError> {
        self.plane_bytes(field, component, ElemType::U8)
    }

    /// Component `component` of the u32 field `field`.
    pub fn u32_mut(&mut self, field: usize, component: usize) -> Result<&mut [u32], DumpError> {
        let b = self.plane_bytes(field, component, ElemType::U32)?;
        Ok(bytemuck::cast_slice_mut(b))
    }

    /// Every plane of the frame at once, in table order (field by field, component by
    /// component), as bytes to fill in place; each starts 64-byte aligned.
    pub fn planes_mut(&mut self) -> Vec<&mut [u8]> {
        let mut spans = Vec::new();
        let fields = &self.w.spec().fields;
        for (k, f) in fields.iter().enumerate() {
            for c in 0..f.components as usize {
                spans.push(format::plane_offset(fields, &self.counts, k, c).expect("checked on open"));
            }
        }
        let len = FRAME_HEADER_LEN + self.header.payload_len as usize;
        let mut rest = &mut self.w.frame_bytes(self.off, len)[FRAME_HEADER_LEN..];
        let mut at = 0u64;
        let mut planes = Vec::with_capacity(spans.len());
        for (start, raw) in spans {
            let (_, tail) = std::mem::take(&mut rest).split_at_mut((start - at) as usize);
            let (plane, tail) = tail.split_at_mut(raw as usize);
            planes.push(plane);
            rest = tail;
            at = start + raw;
        }
        planes
    }

    /// Hash and publish the frame. Planes not written hold zeros.
    pub fn commit(self) -> Result<FrameInfo, DumpError> {
        self.finish(false)
    }

    /// Commit as a checkpoint and sync (see [`FrameWriter::append_checkpoint`]).
    pub fn commit_checkpoint(self) -> Result<FrameInfo, DumpError> {
        self.finish(true)
    }

    fn finish(mut self, checkpoint: bool) -> Result<FrameInfo, DumpError> {
        self.done = true;
        let mut header = self.header;
        if checkpoint {
            header.flags |= FLAG_CHECKPOINT;
        }
        let len = FRAME_HEADER_LEN + header.payload_len as usize;
        let mut hash = Xxh64::new();
        hash.update(bytemuck::bytes_of(&header));
        hash.update(&self.w.frame_bytes(self.off, len)[FRAME_HEADER_LEN..]);
        header.checksum = hash.finish();
        let info = self.w.publish(self.off, &header);
        if checkpoint {
            self.w.sync()?;
        }
        Ok(info)
    }
}

impl Drop for FrameSlot<'_> {
    fn drop(&mut self) {
        if !self.done {
            self.w.abandon();
        }
    }
}
