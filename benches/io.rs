//! Criterion benchmarks of frame-dump writing.
//!
//! * `dump_append/lbm_240x120x120`: `FrameWriter::append` of one LBM frame of the
//!   paper-sized lattice — density (f32), velocity (3 × f32), flags (u8):
//!   3 456 000 cells, 58.75 MB per frame. Each sample writes a fresh file and
//!   deletes it afterwards, so the page cache holds at most one sample's frames
//!   and the figure is the writer's own cost, not the disk's.
//! * `dump_slot/lbm_240x120x120`: the same frame written in place through
//!   `FrameWriter::begin_frame` (planes filled with a constant where the solver's
//!   moments pass would store them) and committed (one checksum pass); compare with
//!   `dump_floor/fill_240x120x120`, the same stores into memory that is already
//!   mapped: the difference is what the dump costs a run that writes in place.
//! * `dump_floor`: the same bytes through `pwrite` into a fresh file (the kernel's
//!   page-cache copy without faults or zero-fill) and a `memcpy` into memory that
//!   is already mapped (the memory floor), to place the writer between them.
//! * `checksum/xxh64`: the frame checksum on an in-cache buffer.
//!
//! Throughput is in bytes, so criterion prints GB/s; time per iteration is ms per frame.

use criterion::{criterion_group, criterion_main, Criterion, Throughput};
use detailflow::io::dump::{xxh64, DumpSpec, FieldData, FrameWriter};
use std::hint::black_box;
use std::os::unix::fs::FileExt;
use std::path::PathBuf;
use std::time::{Duration, Instant};

const DIMS: [u32; 3] = [240, 120, 120];

fn dir() -> PathBuf {
    let d = PathBuf::from(env!("CARGO_TARGET_TMPDIR")).join("bench-io");
    std::fs::create_dir_all(&d).unwrap();
    d
}

struct Frame {
    rho: Vec<f32>,
    u: Vec<f32>,
    flags: Vec<u8>,
}

fn frame() -> Frame {
    let n = DIMS.iter().map(|&d| d as usize).product::<usize>();
    Frame {
        rho: (0..n).map(|i| 1.0 + (i % 977) as f32 * 1e-6).collect(),
        u: (0..3 * n).map(|i| ((i % 1999) as f32 - 999.0) * 1e-4).collect(),
        flags: (0..n).map(|i| (i % 3) as u8).collect(),
    }
}

fn append(c: &mut Criterion) {
    let f = frame();
    let path = dir().join("append.dfd");
    let spec = DumpSpec::lbm_standard(1, DIMS);
    let fields = [FieldData::F32(&f.rho), FieldData::F32(&f.u), FieldData::U8(&f.flags)];
    let bytes = {
        let mut w = FrameWriter::create(&path, spec.clone()).unwrap();
        let info = w.append(0.0, 0, &fields).unwrap();
        info.len
    };
    let mut g = c.benchmark_group("dump_append");
    g.throughput(Throughput::Bytes(bytes));
    g.sample_size(10);
    g.warm_up_time(Duration::from_secs(1));
    g.measurement_time(Duration::from_secs(8));
    g.bench_function("lbm_240x120x120", |b| {
        b.iter_custom(|iters| {
            let mut w = FrameWriter::create(&path, spec.clone()).unwrap();
            let t = Instant::now();
            for k in 0..iters {
                w.append(k as f64 * 0.04, 48 * k, &fields).unwrap();
            }
            let el = t.elapsed();
            drop(w);
            std::fs::remove_file(&path).unwrap();
            el
        })
    });
    g.finish();

    let cells = f.rho.len() as u64;
    let mut g = c.benchmark_group("dump_slot");
    g.throughput(Throughput::Bytes(bytes));
    g.sample_size(10);
    g.warm_up_time(Duration::from_secs(1));
    g.measurement_time(Duration::from_secs(8));
    g.bench_function("lbm_240x120x120", |b| {
        b.iter_custom(|iters| {
            let mut w = FrameWriter::create(&path, spec.clone()).unwrap();
            let t = Instant::now();
            for k in 0..iters {
                let mut s = w.begin_frame(k as f64 * 0.04, 48 * k, &[cells; 3]).unwrap();
                s.f32_mut(0, 0).unwrap().fill(1.0 + k as f32);
                for c in 0..3 {
                    s.f32_mut(1, c).unwrap().fill(c as f32);
                }
                s.u8_mut(2, 0).unwrap().fill(k as u8);
                s.commit().unwrap();
            }
            let el = t.elapsed();
            drop(w);
            std::fs::remove_file(&path).unwrap();
            el
        })
    });
    g.finish();

    let raw: Vec<u8> = [
        bytemuck::cast_slice::<f32, u8>(&f.rho),
        bytemuck::cast_slice(&f.u),
        &f.flags,
    ]
    .concat();
    let mut g = c.benchmark_group("dump_floor");
    g.throughput(Throughput::Bytes(raw.len() as u64));
    g.sample_size(10);
    g.warm_up_time(Duration::from_secs(1));
    g.measurement_time(Duration::from_secs(8));
    let floor_path = dir().join("floor.bin");
    g.bench_function("pwrite_240x120x120", |b| {
        b.iter_custom(|iters| {
            let file = std::fs::File::create(&floor_path).unwrap();
            let t = Instant::now();
            for k in 0..iters {
                file.write_all_at(&raw, k * raw.len() as u64).unwrap();
            }
            let el = t.elapsed();
            drop(file);
            std::fs::remove_file(&floor_path).unwrap();
            el
        })
    });
    let mut rho = vec![0f32; cells as usize];
    let mut u = vec![0f32; 3 * cells as usize];
    let mut flags = vec![0u8; cells as usize];
    let mut k = 0u32;
    g.bench_function("fill_240x120x120", |b| {
        b.iter(|| {
            k += 1;
            rho.fill(1.0 + k as f32);
            for (c, p) in u.chunks_mut(cells as usize).enumerate() {
                p.fill(c as f32);
            }
            flags.fill(k as u8);
            black_box((&rho, &u, &flags));
        })
    });
    let mut dst = vec![1u8; raw.len()];
    g.bench_function("memcpy_240x120x120", |b| {
        b.iter(|| {
            dst.copy_from_slice(black_box(&raw));
            black_box(&dst);
        })
    });
    g.finish();

    let buf: Vec<u8> = (0..1 << 20)
        .map(|i: u32| (i.wrapping_mul(2_654_435_761) >> 11) as u8)
        .collect();
    let mut g = c.benchmark_group("checksum");
    g.throughput(Throughput::Bytes(buf.len() as u64));
    g.bench_function("xxh64_1MiB", |b| b.iter(|| xxh64(black_box(&buf))));
    g.finish();
}

criterion_group!(benches, append);
criterion_main!(benches);
