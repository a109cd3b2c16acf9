//! Planner steps 3–7 on isolated synthetic objects of the paper's Table IV
//! sizes (1 358 / 7 059 / 9 801 / 11 214 / 19 583 points). Run:
//! `cargo bench --bench plan_object`.

use std::hint::black_box;

use criterion::{Criterion, criterion_group, criterion_main};
use pcagrasp::cloud::synthetic::{bottle_profile, box_view, revolved_view};
use pcagrasp::geom::{Point3, Vector3};
use pcagrasp::planner::{PlannerParams, plan_object};
use rand::SeedableRng;
use rand::seq::SliceRandom;

/// A view with exactly `n` points: sample a little denser than needed, then
/// keep a seeded random subset.
fn exactly(n: usize, make: impl Fn(f64) -> Vec<Point3>) -> Vec<Point3> {
    let probe = make(0.004).len().max(1) as f64;
    let spacing = 0.004 * (probe / n as f64).sqrt() * 0.95;
    let mut pts = make(spacing);
    assert!(pts.len() >= n, "{} < {n}", pts.len());
    pts.shuffle(&mut rand_chacha::ChaCha8Rng::seed_from_u64(n as u64));
    pts.truncate(n);
    pts
}

/// (name, points, camera, view maker taking the sample spacing in metres).
type Object = (&'static str, usize, Point3, Box<dyn Fn(f64) -> Vec<Point3>>);

fn bench(c: &mut Criterion) {
    // The revolved objects are seen from the side and above; the boxes nearly
    // face-on (a box seen across a corner is honestly `unbalanced_xoz`).
    let camera = Point3::new(0.6, 0.1, 0.35);
    let front = Point3::new(0.03, -0.6, 0.3);
    let vase = [
        (0.0, 0.04),
        (0.08, 0.055),
        (0.18, 0.035),
        (0.26, 0.03),
        (0.30, 0.038),
    ];
    let objects: [Object; 5] = [
        (
            "table_tennis_bat_1358",
            1358,
            front,
            Box::new(move |s| box_view([0.02, 0.15, 0.26], &front, s, 0.0005, 1)),
        ),
        (
            "shampoo_bottle_7059",
            7059,
            front,
            Box::new(move |s| box_view([0.07, 0.04, 0.20], &front, s, 0.0005, 2)),
        ),
        (
            "spray_bottle_9801",
            9801,
            camera,
            Box::new(move |s| revolved_view(&bottle_profile(), &camera, s, 0.0005, 3)),
        ),
        (
            "oatmeal_box_11214",
            11214,
            front,
            Box::new(move |s| box_view([0.08, 0.05, 0.19], &front, s, 0.0005, 4)),
        ),
        (
            "vase_19583",
            19583,
            camera,
            Box::new(move |s| revolved_view(&vase, &camera, s, 0.0005, 5)),
        ),
    ];
    let params = PlannerParams::default();
    let mut group = c.benchmark_group("plan_object");
    for (name, n, camera, make) in &objects {
        let pts = exactly(*n, make);
        let out = plan_object(&pts, camera, &Vector3::z(), &params).expect("finite");
        eprintln!(
            "{name}: {} points, status {:?} {:?}",
            pts.len(),
            out.grasp.status,
            out.grasp.failure
        );
        group.bench_function(*name, |b| {
            b.iter(|| plan_object(black_box(&pts), camera, &Vector3::z(), &params).expect("finite"))
        });
    }
    group.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);
