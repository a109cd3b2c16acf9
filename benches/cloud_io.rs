//! Reading the real scans (`../shared/data/clouds`, or `$PCAGRASP_DATA_DIR/clouds`):
//! parsing from bytes already in memory, and `read_cloud` from the file.
//! `cargo bench --bench cloud_io`

#[path = "../tests/common/mod.rs"]
mod common;

use std::path::Path;

use criterion::{Criterion, criterion_group, criterion_main};
use pcagrasp::cloud::io::{parse_pcd, read_cloud};

fn bench_read(c: &mut Criterion) {
    for name in [
        "milk_cartoon_all_small_clorox.pcd",
        "table_scene_mug_stereo_textured.pcd",
        "milk.pcd",
        "table_mug.pcd",
    ] {
        let path = common::shared_cloud(name);
        let bytes = std::fs::read(&path).expect("shared/data/clouds");
        c.bench_function(&format!("parse_pcd/{name}"), |b| {
            b.iter(|| parse_pcd(std::hint::black_box(&bytes), Path::new(name)).expect("reads"))
        });
        c.bench_function(&format!("read_cloud/{name}"), |b| {
            b.iter(|| read_cloud(&path).expect("reads"))
        });
    }
}

criterion_group!(benches, bench_read);
criterion_main!(benches);
