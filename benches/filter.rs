//! Paper step 1 (filtering, README "The planner") on a synthetic table scene
//! of ~200 000 world points (README "Speed"): a 1.2 × 0.8 m table top (180 000 points, σ = 1 mm)
//! and a bottle-sized cylinder (20 000 points on its visible half), seen
//! from 0.6 m above and 0.7 m in front of the table.
//!
//! Run: `cargo bench --bench filter`.

use criterion::{Criterion, criterion_group, criterion_main};
use pcagrasp::cloud::filter::{FilterParams, filter_scene};
use pcagrasp::geom::{Point3, Vector3};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

fn gaussian(rng: &mut ChaCha8Rng, sigma: f64) -> f64 {
    let u1: f64 = rng.random::<f64>().max(1e-300);
    let u2: f64 = rng.random();
    sigma * (-2.0 * u1.ln()).sqrt() * (std::f64::consts::TAU * u2).cos()
}

/// The scene, its camera centre and its optical axis, world frame.
fn table_scene() -> (Vec<Point3>, Point3, Vector3) {
    let mut rng = ChaCha8Rng::seed_from_u64(2017);
    let camera = Point3::new(0.0, -0.7, 0.6);
    let (radius, height) = (0.035, 0.2);
    let mut points = Vec::with_capacity(200_000);
    while points.len() < 180_000 {
        let (x, y) = (rng.random_range(-0.6..0.6), rng.random_range(-0.4..0.4));
        if x * x + y * y > radius * radius {
            points.push(Point3::new(x, y, gaussian(&mut rng, 0.001)));
        }
    }
    // The half of the cylinder facing the camera (−y side).
    for _ in 0..20_000 {
        let angle = std::f64::consts::PI * (1.0 + rng.random::<f64>());
        let r = radius + gaussian(&mut rng, 0.001);
        points.push(Point3::new(
            r * angle.cos(),
            r * angle.sin(),
            rng.random_range(0.0..height),
        ));
    }
    let axis = Point3::new(0.0, 0.0, height / 2.0) - camera;
    (points, camera, axis)
}

fn bench_filter(c: &mut Criterion) {
    let (points, camera, axis) = table_scene();
    let params = FilterParams::default();
    let out = filter_scene(&points, &camera, &axis, Some(&Vector3::z()), &params);
    for s in &out.stages {
        eprintln!(
            "{:<16} {:>8.3} ms {:>7} {}",
            s.name, s.millis, s.count, s.detail
        );
    }
    assert!(out.plane.is_some() && !out.object.is_empty());
    c.bench_function("filter_scene_200k", |b| {
        b.iter(|| filter_scene(&points, &camera, &axis, Some(&Vector3::z()), &params))
    });
}

criterion_group!(benches, bench_filter);
criterion_main!(benches);
