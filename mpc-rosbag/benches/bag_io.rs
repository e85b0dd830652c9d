//! Throughput of the pieces a recording pays per cycle: CDR encoding alone, writing a bag with
//! each chunk compression, and reading + decoding it back. Compare variants within one run
//! (ratios), not absolute times across machines.
//!
//! `cargo bench -p mpc-rosbag --bench bag_io`

use std::hint::black_box;
use std::path::PathBuf;

use criterion::{criterion_group, criterion_main, Criterion, Throughput};
use mpc_rosbag::msgs::{Float64MultiArray, JointState};
use mpc_rosbag::{Bag, BagWriter, ChunkCompression, QosProfile, RosMessage, WriterOptions};

const CYCLES: u64 = 1000;

fn scratch(name: &str) -> PathBuf {
    std::env::temp_dir().join(format!("mpc_rosbag_bench_{name}_{}", std::process::id()))
}

fn diag(k: u64) -> Float64MultiArray {
    Float64MultiArray::from_slice(
        &(0..32)
            .map(|i| (i as f64 + k as f64).sin())
            .collect::<Vec<_>>(),
    )
}

fn joints(k: u64) -> JointState {
    JointState {
        name: vec!["joint1".into(), "joint2".into()],
        position: vec![(k as f64 * 0.01).sin(), (k as f64 * 0.01).cos()],
        velocity: vec![0.1, -0.1],
        effort: vec![1.0, -1.0],
        ..Default::default()
    }
}

/// One cycle of the demo recording: diagnostics + joint states.
fn record(dir: &PathBuf, compression: ChunkCompression) {
    let _ = std::fs::remove_dir_all(dir);
    let options = WriterOptions {
        compression,
        ..Default::default()
    };
    let mut w = BagWriter::create_with(dir, options).unwrap();
    let qos = QosProfile::default_publisher();
    let d = w
        .add_topic::<Float64MultiArray>("/mpc_controller/diagnostics", &qos)
        .unwrap();
    let j = w.add_topic::<JointState>("/joint_states", &qos).unwrap();
    let (dm, jm) = (diag(0), joints(0));
    for k in 0..CYCLES {
        w.write(d, k * 10_000_000, &dm).unwrap();
        w.write(j, k * 10_000_000, &jm).unwrap();
    }
    w.finish().unwrap();
}

fn bench(c: &mut Criterion) {
    let mut g = c.benchmark_group("per_cycle");
    g.throughput(Throughput::Elements(CYCLES));
    let (dm, jm) = (diag(1), joints(1));
    let mut buf = Vec::new();
    g.bench_function("encode_only", |b| {
        b.iter(|| {
            for _ in 0..CYCLES {
                dm.encode(&mut buf).unwrap();
                jm.encode(&mut buf).unwrap();
                black_box(&buf);
            }
        })
    });
    for (name, compression) in [
        ("write_uncompressed", ChunkCompression::None),
        ("write_zstd", ChunkCompression::Zstd),
        ("write_lz4", ChunkCompression::Lz4),
    ] {
        let dir = scratch(name);
        g.bench_function(name, |b| b.iter(|| record(&dir, compression)));
        let _ = std::fs::remove_dir_all(&dir);
    }
    let dir = scratch("read");
    record(&dir, ChunkCompression::Zstd);
    g.bench_function("open_read_decode_zstd", |b| {
        b.iter(|| {
            let bag = Bag::open(&dir).unwrap();
            let n = bag
                .messages::<Float64MultiArray>("/mpc_controller/diagnostics")
                .unwrap()
                .map(|m| m.unwrap().message.data[0])
                .sum::<f64>();
            black_box(n)
        })
    });
    g.finish();
    let _ = std::fs::remove_dir_all(&dir);
}

criterion_group!(benches, bench);
criterion_main!(benches);
