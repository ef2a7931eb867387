//! Frame times must be finite: the writer refuses a frame at NaN or ±∞ s (nothing written),
//! and the reader takes such a frame in a file as damage, keeping the frames before it.

use detailflow::io::dump::{DumpSpec, ElemType, FieldData, FieldSpec, FrameReader, FrameWriter};
use std::path::PathBuf;

fn temp(name: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("detailflow-io-dump-times-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    dir.join(name)
}

/// A frame at a non-finite time is refused by the writer (nothing written), and one in a file
/// is damage to the reader, which keeps the frames before it.
#[test]
fn frames_at_non_finite_times_are_refused() {
    let path = temp("nan_time.dfd");
    let spec = DumpSpec::lbm(7, [4, 1, 1]).with(FieldSpec::fixed("density", ElemType::F32, 1, 4));
    let mut w = FrameWriter::create(&path, spec).unwrap();
    let rho = [1.0f32; 4];
    w.append(0.0, 0, &[FieldData::F32(&rho)]).unwrap();
    for t in [f64::NAN, f64::INFINITY] {
        let e = w.append(t, 1, &[FieldData::F32(&rho)]).unwrap_err().to_string();
        assert!(e.contains("not a finite number"), "{e}");
    }
    w.append(0.1, 1, &[FieldData::F32(&rho)]).unwrap();
    assert_eq!(w.finish().unwrap(), 2);
    // the second frame's time set to NaN in the file, its checksum recomputed
    let (off, len) = {
        let r = FrameReader::open(&path).unwrap();
        let e = r.frame(1).unwrap();
        (e.offset as usize, e.len as usize)
    };
    let mut b = std::fs::read(&path).unwrap();
    let mut h: detailflow::io::dump::format::FrameHeader = bytemuck::pod_read_unaligned(&b[off..off + 64]);
    h.time = f64::NAN;
    h.checksum = 0;
    let mut x = detailflow::io::dump::Xxh64::new();
    x.update(bytemuck::bytes_of(&h));
    x.update(&b[off + 64..off + len]);
    h.checksum = x.finish();
    b[off..off + 64].copy_from_slice(bytemuck::bytes_of(&h));
    std::fs::write(&path, b).unwrap();
    let e = FrameReader::open(&path).err().unwrap().to_string();
    assert!(e.contains("frame 1") && e.contains("not a finite number"), "{e}");
    assert_eq!(FrameReader::recover(&path).unwrap().frames().len(), 1);
}
