//! Issue 2, part 8 "Speed": filtering + planning (file reading excluded) on
//! synthetic single-view table scenes of ~200 000 points (a 1.2 × 0.8 m table
//! and one object), the object scaled so that about 1 358 / 7 059 / 9 801 /
//! 11 214 / 19 583 of its points survive filtering (the paper's Table IV
//! sizes; see `benches/common/scene.rs`, which also explains the 2 mm voxel).
//! Two groups: `whole_scene` (step 1 filtering + steps 3–7) and `isolated`
//! (steps 3–7 on the filtered object's points). The actual counts and each
//! plan's status are printed first.
//!
//! Run: `cargo bench --bench plan_scene`.

#[path = "common/scene.rs"]
mod scene;

use std::hint::black_box;

use criterion::{Criterion, criterion_group, criterion_main};
use pcagrasp::cloud::filter::filter_scene;
use pcagrasp::geom::Vector3;
use pcagrasp::planner::{PlannerParams, plan_object};

fn bench(c: &mut Criterion) {
    let filter = scene::filter_params();
    let planner = PlannerParams::default();
    let scenes = scene::scenes(&filter);
    let up = Vector3::z();
    for s in &scenes {
        let out = filter_scene(&s.points, &s.camera, &s.view_axis, &filter);
        let plan = plan_object(&out.object, &s.camera, &up, &planner).expect("finite");
        eprintln!(
            "{}: {} scene points, object scale {:.2}, {} object points after filtering \
             (target {}), {:?} {:?} width {:?} m",
            s.name,
            s.points.len(),
            s.scale,
            out.object.len(),
            s.target,
            plan.grasp.status,
            plan.grasp.failure,
            plan.grasp.width,
        );
    }
    let mut group = c.benchmark_group("whole_scene");
    for s in &scenes {
        group.bench_function(s.name, |b| {
            b.iter(|| {
                let out = filter_scene(black_box(&s.points), &s.camera, &s.view_axis, &filter);
                plan_object(&out.object, &s.camera, &up, &planner).expect("finite")
            })
        });
    }
    group.finish();
    let mut group = c.benchmark_group("isolated");
    for s in &scenes {
        let object = filter_scene(&s.points, &s.camera, &s.view_axis, &filter).object;
        group.bench_function(s.name, |b| {
            b.iter(|| plan_object(black_box(&object), &s.camera, &up, &planner).expect("finite"))
        });
    }
    group.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);
