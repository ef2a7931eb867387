//! Frame dumps: bit-exact round trips, truncation at every byte of the last
//! frame, a flipped byte anywhere, foreign and newer files, writer refusals
//! (the `inspect` command's JSON and CSV: `tests/io_inspect.rs`).

use detailflow::io::dump::demo::{demo_frame, demo_spec, demo_step, demo_time, write_demo};
use detailflow::io::dump::{
    DumpError, DumpSpec, ElemType, FieldData, FieldSpec, FrameReader, FrameWriter, Plane, SolverKind,
};
use std::path::{Path, PathBuf};
use std::time::Duration;

fn temp(name: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("detailflow-io-dump-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    dir.join(name)
}

/// f32 bit patterns a lossy path would change: NaN payloads, signed zero, subnormals, infinities.
fn odd_f32(n: usize, seed: u32) -> Vec<f32> {
    let special = [
        f32::from_bits(0x7FC0_0001),
        f32::from_bits(0xFFA0_1234),
        -0.0,
        f32::from_bits(1),
        f32::INFINITY,
        f32::NEG_INFINITY,
        f32::MAX,
        f32::MIN_POSITIVE,
    ];
    (0..n)
        .map(|i| {
            let h = (i as u32 ^ seed).wrapping_mul(0x9E37_79B9).rotate_left(13);
            if i % 5 == 0 {
                special[(h as usize) % special.len()]
            } else {
                f32::from_bits(h)
            }
        })
        .collect()
}

fn bits(s: &[f32]) -> Vec<u32> {
    s.iter().map(|x| x.to_bits()).collect()
}

#[test]
fn every_field_type_round_trips_bit_exact() {
    let path = temp("roundtrip.dfd");
    let cells = 37; // not a multiple of 16: planes need padding
    let spec = DumpSpec::lbm(0x0123_4567_89AB_CDEF, [37, 1, 1])
        .with(FieldSpec::fixed("density", ElemType::F32, 1, cells))
        .with(FieldSpec::fixed("velocity", ElemType::F32, 3, cells))
        .with(FieldSpec::fixed("flags", ElemType::U8, 1, cells))
        .with(FieldSpec::fixed("ids", ElemType::U32, 1, cells))
        .with(FieldSpec::per_frame("tracers", ElemType::F32, 3))
        .with(FieldSpec::per_frame("tracer_tags", ElemType::U8, 1));
    let mut w = FrameWriter::create(&path, spec.clone()).unwrap();
    w.set_grow_chunk(1); // the smallest chunk: frames cross chunk (and mapping) boundaries
    let n = cells as usize;
    let mut expect = Vec::new();
    for k in 0..6u32 {
        let rho = odd_f32(n, k);
        let u = odd_f32(3 * n, 100 + k);
        let flags: Vec<u8> = (0..n).map(|i| (i as u32 * 31 + k) as u8).collect();
        let ids: Vec<u32> = (0..n).map(|i| (i as u32).wrapping_mul(0x0101_0101) ^ k).collect();
        let m = [0usize, 1, 17, 64, 5, 0][k as usize];
        let tr = odd_f32(3 * m, 200 + k);
        let tags: Vec<u8> = (0..m).map(|i| i as u8 ^ 0xA5).collect();
        let planes = [&u[..n], &u[n..2 * n], &u[2 * n..]];
        let fields = [
            FieldData::F32(&rho),
            if k % 2 == 0 {
                FieldData::F32(&u)
            } else {
                FieldData::F32x3(planes)
            },
            FieldData::U8(&flags),
            FieldData::U32(&ids),
            FieldData::F32(&tr),
            FieldData::U8(&tags),
        ];
        let info = if k == 3 {
            w.append_checkpoint(0.04 * k as f64, 48 * k as u64, &fields).unwrap()
        } else {
            w.append(0.04 * k as f64, 48 * k as u64, &fields).unwrap()
        };
        assert_eq!(info.index, k as u64);
        assert_eq!(info.offset % 64, 0);
        expect.push((rho, u, flags, ids, tr, tags));
    }
    assert_eq!(w.finish().unwrap(), 6);

    let r = FrameReader::open(&path).unwrap();
    assert_eq!(r.spec(), &spec);
    assert_eq!(r.spec().solver, SolverKind::Lbm);
    assert_eq!(r.header().frames_hint, 6);
    assert_eq!(r.frames().len(), 6);
    for (k, (rho, u, flags, ids, tr, tags)) in expect.iter().enumerate() {
        let k64 = k as u64;
        let e = r.frame(k64).unwrap();
        assert_eq!((e.time, e.step), (0.04 * k as f64, 48 * k64));
        assert_eq!(e.is_checkpoint(), k == 3);
        assert_eq!(bits(r.f32(k64, "density", 0).unwrap()), bits(rho));
        for c in 0..3 {
            assert_eq!(bits(r.f32(k64, "velocity", c).unwrap()), bits(&u[c * n..(c + 1) * n]));
            let m = tr.len() / 3;
            assert_eq!(bits(r.f32(k64, "tracers", c).unwrap()), bits(&tr[c * m..(c + 1) * m]));
        }
        assert_eq!(r.plane(k64, 2, 0).unwrap(), Plane::U8(flags));
        assert_eq!(r.plane(k64, 3, 0).unwrap(), Plane::U32(ids));
        assert_eq!(r.plane(k64, 5, 0).unwrap(), Plane::U8(tags));
        // Zero-copy planes are 64-byte aligned in memory.
        assert_eq!(r.f32(k64, "velocity", 1).unwrap().as_ptr() as usize % 64, 0);
    }
    assert!(matches!(r.frame(6), Err(DumpError::NoSuchFrame { .. })));
    let e = r.f32(0, "nope", 0).unwrap_err().to_string();
    assert!(e.contains("no field `nope`") && e.contains("density, velocity"), "{e}");
    assert!(r.f32(0, "flags", 0).is_err());
}

#[test]
fn sph_dump_with_changing_particle_counts() {
    let path = temp("sph.dfd");
    let spec = DumpSpec::sph(7, 3)
        .with(FieldSpec::per_frame("position", ElemType::F32, 3))
        .with(FieldSpec::per_frame("id", ElemType::U32, 1));
    let mut w = FrameWriter::create(&path, spec).unwrap();
    for m in [3usize, 5, 0, 2] {
        let pos: Vec<f32> = (0..3 * m).map(|i| i as f32 * 0.5).collect();
        let id: Vec<u32> = (0..m as u32).collect();
        w.append(m as f64, m as u64, &[FieldData::F32(&pos), FieldData::U32(&id)])
            .unwrap();
    }
    drop(w); // dropping without finish trims the file and leaves it readable
    let r = FrameReader::open(&path).unwrap();
    assert_eq!(r.spec().solver, SolverKind::Sph);
    assert_eq!(r.spec().particles, 3);
    let counts: Vec<u64> = r.frames().iter().map(|e| e.counts[0]).collect();
    assert_eq!(counts, [3, 5, 0, 2]);
    // Component planes follow each other: z of particle i is element 2·5 + i.
    assert_eq!(r.f32(1, "position", 2).unwrap(), &[5.0, 5.5, 6.0, 6.5, 7.0]);
}

fn demo(path: &Path, frames: u64, cells: u32) -> Vec<u8> {
    write_demo(path, frames, cells, Duration::ZERO, None, &mut |_| {}).unwrap();
    std::fs::read(path).unwrap()
}

fn check_demo_frames(r: &FrameReader, frames: u64, cells: usize) {
    assert_eq!(r.frames().len() as u64, frames);
    for k in 0..frames {
        let f = demo_frame(k, cells);
        let e = r.frame(k).unwrap();
        assert_eq!((e.time, e.step), (demo_time(k), demo_step(k)));
        assert_eq!(r.f32(k, "density", 0).unwrap(), &f.density[..]);
        assert_eq!(r.f32(k, "velocity", 2).unwrap(), &f.velocity[2 * cells..]);
        assert_eq!(r.plane(k, 2, 0).unwrap(), Plane::U8(&f.flags));
        assert_eq!(r.plane(k, 3, 0).unwrap(), Plane::U32(&f.tracer_ids));
    }
}

#[test]
fn truncation_at_every_byte_of_the_last_frame_keeps_the_earlier_frames() {
    let path = temp("trunc-src.dfd");
    let cells = 5;
    let bytes = demo(&path, 3, cells);
    let full = FrameReader::open(&path).unwrap();
    let last = full.frame(2).unwrap().clone();
    assert_eq!(last.offset + last.len, bytes.len() as u64);
    let cut_path = temp("trunc.dfd");
    for cut in last.offset..last.offset + last.len {
        std::fs::write(&cut_path, &bytes[..cut as usize]).unwrap();
        let err = FrameReader::open(&cut_path)
            .err()
            .unwrap_or_else(|| panic!("cut at {cut} opened"));
        let msg = err.to_string();
        assert!(msg.contains("trunc.dfd"), "{msg}");
        assert!(msg.contains("frames 0–1 are intact"), "cut {cut}: {msg}");
        if cut == last.offset {
            // Nothing of frame 2 is left: only the header's frame count tells.
            assert!(
                matches!(err, DumpError::MissingFrames { hint: 3, found: 2, .. }),
                "{msg}"
            );
        } else {
            assert!(
                msg.contains(&format!("frame 2 is truncated (ends at byte {cut} of")),
                "cut {cut}: {msg}"
            );
            assert_eq!(err.intact_frames(), Some(2));
        }
        let r = FrameReader::recover(&cut_path).unwrap();
        assert!(r.damage().is_some());
        check_demo_frames(&r, 2, cells as usize);
    }
}

#[test]
fn a_flipped_byte_anywhere_in_a_frame_is_caught() {
    let path = temp("flip-src.dfd");
    let cells = 6;
    let bytes = demo(&path, 3, cells);
    let mid = FrameReader::open(&path).unwrap().frame(1).unwrap().clone();
    let bad = temp("flip.dfd");
    for at in mid.offset..mid.offset + mid.len {
        for mask in [0x01u8, 0x80, 0xFF] {
            let mut b = bytes.clone();
            b[at as usize] ^= mask;
            std::fs::write(&bad, &b).unwrap();
            let err = FrameReader::open(&bad)
                .err()
                .unwrap_or_else(|| panic!("flip at {at} ({mask:#x}) opened"));
            let msg = err.to_string();
            assert!(
                msg.contains("frame 1 ") && msg.contains("frame 0 is intact"),
                "flip at {at}: {msg}"
            );
            let r = FrameReader::recover(&bad).unwrap();
            check_demo_frames(&r, 1, cells as usize);
        }
    }
}

#[test]
fn a_flipped_byte_in_the_file_header_is_refused() {
    let path = temp("hflip-src.dfd");
    let bytes = demo(&path, 2, 4);
    let header_len = FrameReader::open(&path).unwrap().frame(0).unwrap().offset as usize;
    let bad = temp("hflip.dfd");
    for at in 0..header_len {
        let mut b = bytes.clone();
        b[at] ^= 0x10;
        std::fs::write(&bad, &b).unwrap();
        let res = FrameReader::open(&bad);
        if (56..64).contains(&at) {
            // The frame-count hint is outside the checksum: a larger hint is reported, a smaller one is harmless.
            match res {
                Ok(r) => assert_eq!(r.frames().len(), 2),
                Err(e) => assert!(matches!(e, DumpError::MissingFrames { found: 2, .. }), "{e}"),
            }
            continue;
        }
        let err = res.err().unwrap_or_else(|| panic!("header flip at {at} opened"));
        assert!(
            matches!(
                err,
                DumpError::Foreign { .. } | DumpError::UnsupportedVersion { .. } | DumpError::BadHeader { .. }
            ),
            "flip at {at}: {err}"
        );
        assert!(FrameReader::recover(&bad).is_err(), "a bad header cannot be recovered");
    }
}

/// A run directory given where its dump is expected is refused with the dump's path.
#[test]
fn a_run_directory_is_refused_naming_its_dump() {
    let dir = temp("run-dir");
    std::fs::create_dir_all(&dir).unwrap();
    let msg = FrameReader::open(&dir).err().unwrap().to_string();
    assert!(msg.contains("directory") && !msg.contains("run.dfd"), "{msg}");
    demo(&dir.join("run.dfd"), 1, 4);
    let msg = FrameReader::open(&dir).err().unwrap().to_string();
    assert!(msg.contains("directory") && msg.contains("run.dfd"), "{msg}");
}

#[test]
fn foreign_files_and_newer_versions_are_refused_with_clear_messages() {
    let f = temp("foreign.dfd");
    std::fs::write(&f, b"\x89PNG\r\n\x1a\n and then some more bytes of a picture").unwrap();
    let msg = FrameReader::open(&f).err().unwrap().to_string();
    assert!(
        msg.contains("foreign.dfd") && msg.contains("not a detailflow frame dump"),
        "{msg}"
    );
    std::fs::write(&f, b"").unwrap();
    let msg = FrameReader::open(&f).err().unwrap().to_string();
    assert!(msg.contains("not a detailflow frame dump"), "{msg}");
    let missing = FrameReader::open(temp("no-such.dfd")).err().unwrap().to_string();
    assert!(
        missing.contains("no-such.dfd") && missing.contains("cannot open"),
        "{missing}"
    );

    // A newer file: its header checksums as written, with its own version.
    use detailflow::io::dump::format::{header_checksum, FieldDesc, FileHeader, FIELD_DESC_LEN, FILE_HEADER_LEN};
    let path = temp("newer.dfd");
    let mut b = demo(&path, 1, 4);
    let mut h: FileHeader = bytemuck::pod_read_unaligned(&b[..FILE_HEADER_LEN]);
    let n = h.field_count as usize;
    let table: Vec<FieldDesc> = b[FILE_HEADER_LEN..FILE_HEADER_LEN + n * FIELD_DESC_LEN]
        .chunks_exact(FIELD_DESC_LEN)
        .map(bytemuck::pod_read_unaligned)
        .collect();
    h.version = 3;
    h.header_checksum = header_checksum(&h, &table);
    b[..FILE_HEADER_LEN].copy_from_slice(bytemuck::bytes_of(&h));
    std::fs::write(&path, &b).unwrap();
    let msg = FrameReader::open(&path).err().unwrap().to_string();
    assert!(
        msg.contains("newer.dfd") && msg.contains("version 3") && msg.contains("reads versions 1 to 2"),
        "{msg}"
    );
    // A version-2 file whose version field took a flipped bit is damaged, not newer: no
    // advice to find a newer build.
    let flipped = temp("version-flip.dfd");
    let mut b = demo(&flipped, 1, 4);
    b[10] ^= 0x10;
    std::fs::write(&flipped, &b).unwrap();
    let msg = FrameReader::open(&flipped).err().unwrap().to_string();
    assert!(
        msg.contains("bad file header: the version field reads 1048578")
            && msg.contains("matches format version 2: the header is damaged")
            && !msg.contains("newer"),
        "{msg}"
    );
    // A dump cut inside its header.
    std::fs::write(&path, &demo(&path, 1, 4)[..100]).unwrap();
    let msg = FrameReader::open(&path).err().unwrap().to_string();
    assert!(msg.contains("shorter than the 128-byte header"), "{msg}");
}

#[test]
fn the_writer_refuses_fields_that_do_not_match_the_table() {
    let path = temp("refuse.dfd");
    let bad_specs = [
        (DumpSpec::lbm(0, [1, 1, 1]), "at least one field"),
        (
            DumpSpec::lbm(0, [1, 1, 1]).with(FieldSpec::fixed(&"x".repeat(32), ElemType::F32, 1, 1)),
            "1 to 31 bytes",
        ),
        (
            DumpSpec::lbm(0, [1, 1, 1]).with(FieldSpec::fixed("v", ElemType::F32, 2, 1)),
            "2 components",
        ),
        (
            DumpSpec::lbm(0, [1, 1, 1])
                .with(FieldSpec::fixed("a", ElemType::U8, 1, 1))
                .with(FieldSpec::fixed("a", ElemType::U8, 1, 1)),
            "used twice",
        ),
    ];
    for (spec, msg) in bad_specs {
        let e = FrameWriter::create(&path, spec).err().unwrap().to_string();
        assert!(e.contains(msg), "{e}");
    }
    let mut w = FrameWriter::create(&path, demo_spec(4)).unwrap();
    let f = demo_frame(0, 4);
    let short = [0.0f32; 3];
    let cases: [([FieldData; 4], &str); 4] = [
        (
            [FieldData::U8(&f.flags), f.fields()[1], f.fields()[2], f.fields()[3]],
            "given u8 data, the field holds f32",
        ),
        (
            [FieldData::F32(&short), f.fields()[1], f.fields()[2], f.fields()[3]],
            "3 elements given, the field holds 4",
        ),
        (
            [
                f.fields()[0],
                FieldData::F32(&f.velocity[1..]),
                f.fields()[2],
                f.fields()[3],
            ],
            "not a whole number of 3-component",
        ),
        (
            [
                f.fields()[0],
                FieldData::F32x3([&f.velocity[..4], &f.velocity[4..8], &f.velocity[8..11]]),
                f.fields()[2],
                f.fields()[3],
            ],
            "different lengths",
        ),
    ];
    for (fields, msg) in cases {
        let e = w.append(0.0, 0, &fields).err().unwrap().to_string();
        assert!(e.contains(msg), "{e}");
    }
    assert!(w.append(0.0, 0, &f.fields()[..3]).is_err());
    assert_eq!(w.frames(), 0, "refused frames write nothing");
    w.append(0.0, 0, &f.fields()).unwrap();
    w.finish().unwrap();
    check_demo_frames(&FrameReader::open(&path).unwrap(), 1, 4);
}

#[test]
fn frames_filled_in_place_read_back_like_appended_ones() {
    let path = temp("slot.dfd");
    let cells = 40usize;
    let mut w = FrameWriter::create(&path, demo_spec(cells as u32)).unwrap();
    w.set_grow_chunk(1);
    for k in 0..5u64 {
        let f = demo_frame(k, cells);
        if k == 2 {
            // A frame begun and dropped publishes nothing and leaves no trace in the next one.
            let mut s = w
                .begin_frame(9.0, 9, &[cells as u64, cells as u64, cells as u64, 3])
                .unwrap();
            s.f32_mut(0, 0).unwrap().fill(f32::NAN);
            s.u32_mut(3, 0).unwrap().fill(7);
        }
        if k % 2 == 0 {
            let counts = [cells as u64, cells as u64, cells as u64, f.tracer_ids.len() as u64];
            let mut s = w.begin_frame(demo_time(k), demo_step(k), &counts).unwrap();
            assert!(s.u8_mut(0, 0).is_err(), "density is f32");
            assert!(s.f32_mut(1, 3).is_err(), "velocity has 3 components");
            s.f32_mut(0, 0).unwrap().copy_from_slice(&f.density);
            for c in 0..3 {
                s.f32_mut(1, c)
                    .unwrap()
                    .copy_from_slice(&f.velocity[c * cells..(c + 1) * cells]);
            }
            s.u8_mut(2, 0).unwrap().copy_from_slice(&f.flags);
            s.u32_mut(3, 0).unwrap().copy_from_slice(&f.tracer_ids);
            let info = if k == 4 { s.commit_checkpoint() } else { s.commit() }.unwrap();
            assert_eq!(info.index, k);
        } else {
            w.append(demo_time(k), demo_step(k), &f.fields()).unwrap();
        }
    }
    assert!(
        w.begin_frame(0.0, 0, &[1, 1, 1, 0]).is_err(),
        "fixed counts are checked"
    );
    w.finish().unwrap();
    let r = FrameReader::open(&path).unwrap();
    check_demo_frames(&r, 5, cells);
    assert!(r.frame(4).unwrap().is_checkpoint());
}

#[test]
fn planes_left_unwritten_after_an_abandoned_frame_read_as_zeros() {
    let path = temp("slot-zero.dfd");
    let mut w = FrameWriter::create(&path, demo_spec(8)).unwrap();
    let mut s = w.begin_frame(0.0, 0, &[8, 8, 8, 2]).unwrap();
    s.f32_mut(0, 0).unwrap().fill(5.0);
    s.u8_mut(2, 0).unwrap().fill(9);
    drop(s);
    let s = w.begin_frame(0.5, 1, &[8, 8, 8, 0]).unwrap();
    s.commit().unwrap();
    w.finish().unwrap();
    let r = FrameReader::open(&path).unwrap();
    assert_eq!(r.frames().len(), 1);
    assert_eq!(r.frame(0).unwrap().time, 0.5);
    assert_eq!(r.f32(0, "density", 0).unwrap(), &[0.0; 8]);
    assert_eq!(r.plane(0, 2, 0).unwrap(), Plane::U8(&[0; 8]));
}

#[test]
fn replacing_a_dump_leaves_an_open_reader_its_frames() {
    let path = temp("replace.dfd");
    demo(&path, 2, 16);
    let old = FrameReader::open(&path).unwrap();
    demo(&path, 1, 16); // replaced while `old` maps it: unlinked, not truncated
    check_demo_frames(&old, 2, 16);
    check_demo_frames(&FrameReader::open(&path).unwrap(), 1, 16);
}

/// A version-1 dump (no field window: its `origin` and `lattice` words are zero) is still read,
/// as covering the whole lattice, with the same frames.
#[test]
fn version_1_dumps_are_read_as_covering_the_whole_lattice() {
    use detailflow::io::dump::format::{header_checksum, FieldDesc, FileHeader, FIELD_DESC_LEN, FILE_HEADER_LEN};
    let path = temp("v1.dfd");
    let mut b = demo(&path, 3, 24);
    let mut h: FileHeader = bytemuck::pod_read_unaligned(&b[..FILE_HEADER_LEN]);
    assert_eq!((h.version, h.origin, h.lattice), (2, [0; 3], [24, 1, 1]));
    h.version = 1;
    h.lattice = [0; 3];
    let n = h.field_count as usize;
    let table: Vec<FieldDesc> = b[FILE_HEADER_LEN..FILE_HEADER_LEN + n * FIELD_DESC_LEN]
        .chunks_exact(FIELD_DESC_LEN)
        .map(bytemuck::pod_read_unaligned)
        .collect();
    h.header_checksum = header_checksum(&h, &table);
    b[..FILE_HEADER_LEN].copy_from_slice(bytemuck::bytes_of(&h));
    std::fs::write(&path, &b).unwrap();
    let r = FrameReader::open(&path).unwrap();
    assert_eq!(r.header().version, 1);
    assert_eq!(
        (r.spec().origin, r.spec().lattice, r.spec().dims),
        ([0; 3], [24, 1, 1], [24, 1, 1])
    );
    assert_eq!(r.frames().len(), 3);
    let f2 = demo_frame(2, 24);
    assert_eq!(r.f32(2, "density", 0).unwrap(), &f2.density[..]);
    // a window that leaves the lattice is refused
    h.version = 2;
    h.origin = [1, 0, 0];
    h.lattice = [24, 1, 1];
    h.header_checksum = header_checksum(&h, &table);
    b[..FILE_HEADER_LEN].copy_from_slice(bytemuck::bytes_of(&h));
    std::fs::write(&path, &b).unwrap();
    let msg = FrameReader::open(&path).err().unwrap().to_string();
    assert!(
        msg.contains("v1.dfd") && msg.contains("does not fit the lattice"),
        "{msg}"
    );
}
