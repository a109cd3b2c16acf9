//! README "Viewpoint change": the cost of the viewpoint change (paper Sec. II.C) on the
//! `plan_scene` benches' oatmeal box (too wide at its view, 11 214 object points after the
//! 2 mm voxel grid): `next_viewpoint` alone on the failed plan, against the whole `plan`
//! (filtering, steps 3–7 and the `next_view` it attaches) in the same run.
//!
//! Run: `cargo bench --bench viewpoint_change`.

#[path = "common/scene.rs"]
mod scene;

use std::hint::black_box;

use criterion::{Criterion, criterion_group, criterion_main};
use pcagrasp::planner::{next_viewpoint, plan};

fn bench(c: &mut Criterion) {
    let params = scene::planner_params();
    let scenes = scene::scenes(&params.filter);
    let s = scenes
        .iter()
        .find(|s| s.name.contains("oatmeal"))
        .expect("the oatmeal box scene");
    let cloud = s.cloud();
    let outcome = plan(&cloud, &params).expect("finite");
    let change = next_viewpoint(&outcome, &params);
    eprintln!(
        "{}: {:?}, {} object points; move: {:?}",
        s.name,
        outcome.grasp.failure,
        outcome.grasp.points,
        change
            .as_ref()
            .map(|c| (c.view_move, c.main_plane.width_m, c.beta_rad))
    );
    let mut group = c.benchmark_group("viewpoint_change");
    group.bench_function("plan_whole_scene", |b| {
        b.iter(|| plan(black_box(&cloud), &params).expect("finite"))
    });
    group.bench_function("next_viewpoint", |b| {
        b.iter(|| next_viewpoint(black_box(&outcome), &params))
    });
    group.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);
