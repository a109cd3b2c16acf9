//! README "Two cameras": the whole two-camera plan of paper Sec. V (`plan_dual`: step 1
//! filtering of both clouds, fusion, PCA once, every virtual viewpoint at Δθ = 5°, the
//! smallest-ΔZ grasp) on a synthetic vase scene whose fused object cloud holds about 19 600
//! points after filtering (the paper's largest Table IV case, 1.653 s there).
//!
//! Each camera sees a 1.2 × 0.8 m table top and the vase, about 200 000 points per camera
//! as in `benches/plan_scene.rs` (table points hidden behind the vase from that camera are
//! dropped); the filter runs with the 2 mm voxel grid of `benches/common/scene.rs`. The
//! hand camera sits where `plan_scene`'s side camera does, the head camera 1.35 m high and
//! 0.7 m behind (the dual rig's default): 170.5° apart about the vase's axis, 36 viewpoints.
//!
//! Groups, same run: `dual/whole` (the default, robust selection: the target is under 20 ms),
//! `dual/whole_paper` (the same with `selection = paper`: every view on the whole fused
//! cloud, Sec. V exactly), `dual/fused_only` (`plan_fused`, default selection: the
//! viewpoint-dependent part on the already fused cloud), `dual/single_view_hand` (the
//! single-view `plan` on the hand cloud alone: the baseline).
//!
//! Run: `cargo bench --bench plan_dual`. With `PLAN_DUAL_WRITE_PCD=DIR` it also writes the two
//! clouds as `DIR/head.pcd` and `DIR/hand.pcd` (binary, f64: the bench's points bit for bit), for
//! `pcagrasp plan --head DIR/head.pcd --hand DIR/hand.pcd --param filter.voxel.voxel_size_m=0.002`
//! (JSON before and after a change; `valgrind --tool=callgrind` instruction counts).

use std::hint::black_box;

use criterion::{Criterion, criterion_group, criterion_main};
use pcagrasp::cloud::Cloud;
use pcagrasp::cloud::filter::FilterParams;
use pcagrasp::cloud::io::{PcdEncoding, Scalar, write_pcd_with};
use pcagrasp::cloud::synthetic::{revolved_view, table_patch};
use pcagrasp::geom::{Isometry3, Point3, Vector3};
use pcagrasp::planner::{PlannerParams, Selection, VirtualViewParams, plan, plan_dual, plan_fused};

/// The vase of `benches/common/scene.rs`: (z, radius) metres before scaling.
const VASE: [(f64, f64); 5] = [
    (0.0, 0.04),
    (0.08, 0.055),
    (0.18, 0.035),
    (0.26, 0.03),
    (0.30, 0.038),
];
const SCENE_POINTS: usize = 200_000;
const NOISE_M: f64 = 0.0005;
const TARGET_POINTS: usize = 19_583;

fn params() -> PlannerParams {
    let mut filter = FilterParams::default();
    filter.voxel.voxel_size_m = 0.002;
    PlannerParams {
        filter,
        ..PlannerParams::default()
    }
}

/// One camera's world-frame cloud of the table and the vase scaled by `scale`, object spacing
/// `spacing_m`.
fn camera_cloud(camera: &Point3, scale: f64, spacing_m: f64, seed: u64) -> Cloud {
    let profile: Vec<(f64, f64)> = VASE.iter().map(|&(z, r)| (z * scale, r * scale)).collect();
    let object = revolved_view(&profile, camera, spacing_m, NOISE_M, seed);
    let r = profile.iter().map(|p| p.1).fold(0.0, f64::max);
    let h = profile.last().expect("profile").0;
    let hidden = |p: &Point3| {
        let d = camera - p;
        (0..=64).any(|i| {
            let q = p + d * (i as f64 / 64.0);
            q.z <= h && q.x * q.x + q.y * q.y <= r * r
        })
    };
    let table_count = SCENE_POINTS.saturating_sub(object.len()).max(1000);
    let spacing = (0.96 / table_count as f64).sqrt();
    let mut points: Vec<Point3> = table_patch(1.2, spacing, NOISE_M, seed + 100)
        .into_iter()
        .filter(|p| p.y.abs() <= 0.4 && !hidden(p))
        .collect();
    points.extend(object);
    let target = Point3::new(0.0, 0.0, h / 2.0);
    Cloud::in_world(
        points,
        Isometry3::face_towards(camera, &target, &-Vector3::z()),
    )
}

fn bench(c: &mut Criterion) {
    let params = params();
    let views = VirtualViewParams::default();
    let hand = Point3::new(0.6, 0.1, 0.45);
    let head = Point3::new(-0.7, 0.0, 1.35);
    let build = |scale: f64| {
        // The object spacing of a Kinect pixel at each camera's range (~1 mm at 0.6 m).
        let spacing = |cam: &Point3| ((cam - Point3::new(0.0, 0.0, 0.15)).norm() / 570.3).max(5e-4);
        (
            camera_cloud(&head, scale, spacing(&head), 1),
            camera_cloud(&hand, scale, spacing(&hand), 2),
        )
    };
    let fused_count = |scale: f64| {
        let (h, k) = build(scale);
        plan_dual(&h, &k, &params, &views)
            .expect("finite")
            .fused_in_world
            .len()
    };
    // Fused points grow with scale²: bisect on the scale.
    let (mut lo, mut hi) = (0.5, 4.0);
    for _ in 0..14 {
        let mid = 0.5 * (lo + hi);
        if fused_count(mid) < TARGET_POINTS {
            lo = mid;
        } else {
            hi = mid;
        }
    }
    let scale = 0.5 * (lo + hi);
    let (head_cloud, hand_cloud) = build(scale);
    if let Some(dir) = std::env::var_os("PLAN_DUAL_WRITE_PCD") {
        let dir = std::path::PathBuf::from(dir);
        std::fs::create_dir_all(&dir).expect("PLAN_DUAL_WRITE_PCD: a writable directory");
        for (name, cloud) in [("head", &head_cloud), ("hand", &hand_cloud)] {
            let file = dir.join(format!("{name}.pcd"));
            write_pcd_with(&file, cloud, PcdEncoding::Binary, Scalar::F64).expect("write");
            eprintln!("wrote {}", file.display());
        }
    }
    let out = plan_dual(&head_cloud, &hand_cloud, &params, &views).expect("finite");
    let plane = out
        .hand_filter
        .as_ref()
        .and_then(|f| f.plane)
        .expect("a table")
        .plane;
    let up = plane.normal;
    let single = plan(&hand_cloud, &params).expect("finite").grasp;
    eprintln!(
        "vase scale {scale:.3}: head {} + hand {} raw points; fused {} object points ({} head); \
         {} virtual viewpoints; dual {:?} {:?} width {:?} ΔZ {:?}; single view (hand) {:?} {:?}, {} points",
        head_cloud.len(),
        hand_cloud.len(),
        out.fused_in_world.len(),
        out.num_head_points,
        out.views.len(),
        out.grasp.status,
        out.grasp.failure,
        out.grasp.width,
        out.grasp.xoz_dz,
        single.status,
        single.failure,
        single.points
    );
    // The robust selection's 3-D thinning (`robust_cell_m`) against the whole fused cloud in
    // every view, and the paper's selection: the chosen grasp of each.
    let paper = PlannerParams {
        selection: Selection::Paper,
        ..params.clone()
    };
    for (name, p, cell) in [
        ("robust, whole cloud per view", &params, 0.0),
        ("robust, default cell", &params, views.robust_cell_m),
        ("robust, 5 mm cell", &params, 0.005),
        ("paper", &paper, 0.0),
    ] {
        let v = VirtualViewParams {
            robust_cell_m: cell,
            ..views
        };
        let o = plan_dual(&head_cloud, &hand_cloud, p, &v).expect("finite");
        let g = &o.grasp;
        let detail = g
            .stages
            .iter()
            .find(|s| s.name == "xoy_balance_views")
            .map_or(String::new(), |s| s.detail.clone());
        eprintln!(
            "{name} ({cell} m): {:?} view {:?} width {:?} ΔZ {:?} position {:?}; {detail}",
            g.status, o.chosen_view, g.width, g.xoz_dz, g.position
        );
    }
    let mut group = c.benchmark_group("dual");
    group.bench_function("whole", |b| {
        b.iter(|| {
            plan_dual(
                black_box(&head_cloud),
                black_box(&hand_cloud),
                &params,
                &views,
            )
            .expect("finite")
        })
    });
    group.bench_function("whole_paper", |b| {
        b.iter(|| {
            plan_dual(
                black_box(&head_cloud),
                black_box(&hand_cloud),
                &paper,
                &views,
            )
            .expect("finite")
        })
    });
    group.bench_function("fused_only", |b| {
        b.iter(|| {
            plan_fused(
                black_box(&out.fused_in_world),
                out.num_head_points,
                &hand,
                &head,
                &up,
                Some(&plane),
                &params,
                &views,
            )
            .expect("finite")
        })
    });
    group.bench_function("single_view_hand", |b| {
        b.iter(|| plan(black_box(&hand_cloud), &params).expect("finite"))
    });
    group.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);
