//! README "Speed": filtering + planning (file reading excluded) on
//! synthetic single-view table scenes of ~200 000 points (a 1.2 × 0.8 m table
//! and one object), the object scaled so that about 1 358 / 7 059 / 9 801 /
//! 11 214 / 19 583 of its points survive filtering (the paper's Table IV
//! sizes; see `benches/common/scene.rs`, which also explains the 2 mm voxel).
//! Two groups: `whole_scene` (`planner::plan`: step 1 filtering + steps 3–7) and `isolated`
//! (steps 3–7 on the filtered object's points). The actual counts and each
//! plan's status are printed first.
//!
//! Run: `cargo bench --bench plan_scene`.

#[path = "common/scene.rs"]
mod scene;

use std::hint::black_box;

use criterion::{Criterion, criterion_group, criterion_main};
use pcagrasp::cloud::filter::{FilterOrder, FilterParams};
use pcagrasp::planner::{plan, plan_object};

fn bench(c: &mut Criterion) {
    let params = scene::planner_params();
    // The scenes are sized (object scale) under the paper's step 1 order, so that every
    // build, whatever its default order, plans the same clouds.
    let scenes = scene::scenes(&FilterParams {
        order: FilterOrder::Paper,
        ..params.filter.clone()
    });
    // The isolated object's points and the pipeline's "up" (the table normal).
    let objects: Vec<_> = scenes
        .iter()
        .map(|s| {
            let out = plan(&s.cloud(), &params).expect("finite");
            let filtered = out.filter.expect("plan filters");
            let up = filtered.plane.expect("a table").plane.normal;
            (filtered.object, up, out.grasp)
        })
        .collect();
    for (s, (object, _, plan)) in scenes.iter().zip(&objects) {
        eprintln!(
            "{}: {} scene points, object scale {:.2}, {} object points after filtering \
             (target {}), {:?} {:?} width {:?} m",
            s.name,
            s.points.len(),
            s.scale,
            object.len(),
            s.target,
            plan.status,
            plan.failure,
            plan.width,
        );
    }
    let mut group = c.benchmark_group("whole_scene");
    for s in &scenes {
        let cloud = s.cloud();
        group.bench_function(s.name, |b| {
            b.iter(|| plan(black_box(&cloud), &params).expect("finite"))
        });
    }
    group.finish();
    let mut group = c.benchmark_group("isolated");
    for (s, (object, up, _)) in scenes.iter().zip(&objects) {
        group.bench_function(s.name, |b| {
            b.iter(|| plan_object(black_box(object), &s.camera, up, &params).expect("finite"))
        });
    }
    group.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);
