//! The two-camera planner (paper Sec. V, `planner::virtual_views`): virtual frames and
//! viewpoints over random rig poses, rigid motion of the whole scene, the final grasp's ΔZ
//! as the minimum of `views`, and `pcagrasp plan --head --hand` on the files
//! `pcagrasp scan --rig dual` writes.

mod common;

use nalgebra::UnitQuaternion;
use pcagrasp::cloud::Cloud;
use pcagrasp::cloud::synthetic::{bottle_profile, revolved_view, table_patch};
use pcagrasp::geom::{Isometry3, Point3, Vector3};
use pcagrasp::objects::load_object;
use pcagrasp::planner::virtual_views::{DualPlanOutcome, VirtualViewParams, plan_dual, plan_fused};
use pcagrasp::planner::{FailureReason, GraspStatus, PlanError, PlannerParams, Selection};
use pcagrasp::sensor::{ObjectScan, RigKind, ScanParams, scan_object};
use proptest::prelude::*;

fn v(a: [f64; 3]) -> Vector3 {
    Vector3::new(a[0], a[1], a[2])
}

/// A camera `distance` from (0, 0, 0.1) at `azimuth` and `elevation` (radians).
fn camera_at(distance: f64, azimuth: f64, elevation: f64) -> Point3 {
    Point3::new(
        distance * elevation.cos() * azimuth.cos(),
        distance * elevation.cos() * azimuth.sin(),
        0.1 + distance * elevation.sin(),
    )
}

/// A world-frame scene seen from `camera`: the revolved `profile` (sampled every `step_m`)
/// on a table patch with a hole under the object, the camera looking at (0, 0, `target_z`).
fn table_scene(
    profile: &[(f64, f64)],
    step_m: f64,
    target_z: f64,
    camera: &Point3,
    seed: u64,
) -> Cloud {
    let mut pts = revolved_view(profile, camera, step_m, 0.0005, seed);
    pts.extend(
        table_patch(0.8, 0.005, 0.0005, seed + 10)
            .into_iter()
            .filter(|p| p.x * p.x + p.y * p.y > 0.04 * 0.04),
    );
    let target = Point3::new(0.0, 0.0, target_z);
    Cloud::in_world(
        pts,
        Isometry3::face_towards(camera, &target, &-Vector3::z()),
    )
}

/// The paper's selection: Sec. V as written (the smallest ΔZ over G).
fn paper() -> PlannerParams {
    PlannerParams {
        selection: Selection::Paper,
        ..PlannerParams::default()
    }
}

/// The fused object cloud of the water bottle seen from both cameras (head points first),
/// 4 mm spacing, 0.5 mm depth noise.
fn fused_bottle(head: &Point3, hand: &Point3) -> (Vec<Point3>, usize) {
    let mut fused = revolved_view(&bottle_profile(), head, 0.004, 0.0005, 1);
    let num_head = fused.len();
    fused.extend(revolved_view(&bottle_profile(), hand, 0.004, 0.0005, 2));
    (fused, num_head)
}

/// Plans the fused bottle with the paper's selection.
fn plan_bottle(head: &Point3, hand: &Point3, step_deg: f64) -> DualPlanOutcome {
    let (fused, num_head) = fused_bottle(head, hand);
    let views = VirtualViewParams {
        step_rad: step_deg.to_radians(),
        ..VirtualViewParams::default()
    };
    plan_fused(
        &fused,
        num_head,
        hand,
        head,
        &Vector3::z(),
        None,
        &paper(),
        &views,
    )
    .expect("finite input")
}

/// The final grasp's ΔZ is the smallest of every view whose best XOY candidate passes the
/// step 6 limit (the vector G), and it is one of the `views` entries (paper selection).
fn check_final_is_min_dz(out: &DualPlanOutcome, params: &PlannerParams) {
    let g = &out.grasp;
    assert_eq!(g.views.len(), out.views.len());
    let in_g: Vec<f64> = g
        .views
        .iter()
        .filter(|r| r.xoy_angle.is_some_and(|a| a <= params.max_xoy_angle_rad))
        .filter_map(|r| r.xoz_dz)
        .collect();
    let min = in_g.iter().copied().fold(f64::INFINITY, f64::min);
    if g.status == GraspStatus::Ok {
        let dz = g.xoz_dz.expect("ok grasp has ΔZ");
        assert_eq!(dz, min, "final ΔZ {dz} vs min of G {min}");
        let i = out.chosen_view.expect("ok grasp has a view");
        assert_eq!(g.views[i].xoz_dz, Some(dz));
        assert_eq!(g.views[i].status, GraspStatus::Ok);
        assert_eq!(g.camera, g.views[i].camera);
        assert_eq!(g.position, g.views[i].position);
        let ok_min = g
            .views
            .iter()
            .filter(|r| r.status == GraspStatus::Ok)
            .filter_map(|r| r.xoz_dz)
            .fold(f64::INFINITY, f64::min);
        assert_eq!(dz, ok_min);
    } else if min.is_finite() {
        assert_eq!(g.failure, Some(FailureReason::UnbalancedXoz));
        assert!(min >= params.max_xoz_dz_m);
    }
}

fn angle_between(a: Vector3, b: Vector3) -> f64 {
    (a.dot(&b) / (a.norm() * b.norm())).clamp(-1.0, 1.0).acos()
}

#[test]
fn bottle_from_hand_and_head_gives_the_smallest_dz_grasp() {
    let hand = camera_at(0.6, 0.3, 35f64.to_radians());
    let head = Point3::new(-0.7, 0.0, 1.35);
    let out = plan_bottle(&head, &hand, 5.0);
    let g = &out.grasp;
    assert_eq!(g.status, GraspStatus::Ok, "{:?}", g.failure);
    g.validate().expect("contract grasp");
    // θ1: the head camera's azimuth (180°) from the hand camera's (17.2°), the short way.
    let theta1 = out.views.last().unwrap().viewpoint.theta_rad;
    assert!(
        (theta1.abs() - (180f64 - 0.3f64.to_degrees()).to_radians()).abs() < 0.05,
        "θ1 = {theta1}"
    );
    assert_eq!(out.views.len(), 34, "0, 5, …, 160°, then θ1 = 162.8°");
    assert!(g.width.unwrap() <= 0.085);
    check_final_is_min_dz(&out, &paper());
    // A coarser step searches a subset of the same circle (the views at 0 and θ1 agree).
    let coarse = plan_bottle(&head, &hand, 20.0);
    assert_eq!(coarse.views.len(), 10);
    assert_eq!(coarse.views[0].candidate, out.views[0].candidate);
    assert_eq!(coarse.views[1].candidate, out.views[4].candidate);
    assert!(coarse.grasp.xoz_dz.unwrap() >= g.xoz_dz.unwrap());
}

#[test]
fn bad_input_is_a_typed_error() {
    let hand = camera_at(0.6, 0.3, 0.6);
    let head = Point3::new(-0.7, 0.0, 1.35);
    let (mut fused, n) = fused_bottle(&head, &hand);
    let params = PlannerParams::default();
    let bad_step = VirtualViewParams {
        step_rad: 0.0,
        ..VirtualViewParams::default()
    };
    assert!(matches!(
        plan_fused(
            &fused,
            n,
            &hand,
            &head,
            &Vector3::z(),
            None,
            &params,
            &bad_step
        ),
        Err(PlanError::InvalidParams {
            field: "step_rad",
            ..
        })
    ));
    fused[7].x = f64::NAN;
    let views = VirtualViewParams::default();
    assert_eq!(
        plan_fused(
            &fused,
            n,
            &hand,
            &head,
            &Vector3::z(),
            None,
            &params,
            &views
        )
        .unwrap_err(),
        PlanError::NonFinite { index: 7 }
    );
    // An empty fused cloud is a no_grasp, not an error.
    let out = plan_fused(&[], 0, &hand, &head, &Vector3::z(), None, &params, &views).unwrap();
    assert_eq!(out.grasp.failure, Some(FailureReason::EmptyCloud));
    // A cloud without a pose cannot be placed by eq. (7).
    let posed = Cloud::in_world(
        vec![Point3::origin()],
        Isometry3::translation(0.5, 0.0, 0.4),
    );
    let unposed = Cloud::in_camera(vec![Point3::new(0.0, 0.0, 0.5)], None);
    assert_eq!(
        plan_dual(&posed, &unposed, &params, &views).unwrap_err(),
        PlanError::UnknownCameraPose { camera: "hand" }
    );
    assert_eq!(
        plan_dual(&unposed, &posed, &params, &views).unwrap_err(),
        PlanError::UnknownCameraPose { camera: "head" }
    );
}

/// Step 1 on each camera's own cloud: two world-frame scenes (table + bottle), each seen
/// from its camera, through `plan_dual`.
#[test]
fn plan_dual_filters_each_cloud_then_fuses() {
    let hand = camera_at(0.6, -0.8, 0.6);
    let head = Point3::new(-0.7, 0.0, 1.35);
    let scene =
        |camera: &Point3, seed: u64| table_scene(&bottle_profile(), 0.003, 0.1, camera, seed);
    let params = paper();
    let (head_cloud, hand_cloud) = (scene(&head, 1), scene(&hand, 2));
    let out = plan_dual(
        &head_cloud,
        &hand_cloud,
        &params,
        &VirtualViewParams::default(),
    )
    .expect("plans");
    let g = &out.grasp;
    assert_eq!(g.status, GraspStatus::Ok, "{:?}", g.failure);
    let (hf, nf) = (
        out.head_filter.as_ref().unwrap(),
        out.hand_filter.as_ref().unwrap(),
    );
    assert!(
        hf.plane.is_some() && nf.plane.is_some(),
        "both tables removed"
    );
    assert_eq!(out.fused_in_world.len(), hf.object.len() + nf.object.len());
    assert_eq!(out.num_head_points, hf.object.len());
    assert!(
        out.fused_in_world.iter().all(|p| p.z > 0.003),
        "no table left"
    );
    assert!(g.support_plane.as_ref().unwrap().normal[2] > 0.99);
    for name in [
        "head_voxel_grid",
        "hand_clustering",
        "fusion",
        "pca",
        "virtual_viewpoints",
    ] {
        assert!(g.stages.iter().any(|s| s.name == name), "stage {name}");
    }
    check_final_is_min_dz(&out, &params);
    let robust = plan_dual(
        &head_cloud,
        &hand_cloud,
        &PlannerParams::default(),
        &VirtualViewParams::default(),
    )
    .expect("plans");
    check_robust_final(&robust, &PlannerParams::default());
}

/// Under the robust selection the final grasp is the view whose robust choice passed with
/// the fewest missed preferences, then the smallest ΔZ; it clears the table, and its centre
/// is its candidate's robust grasp centre.
fn check_robust_final(out: &DualPlanOutcome, params: &PlannerParams) {
    let g = &out.grasp;
    assert_eq!(g.status, GraspStatus::Ok, "{:?} {:?}", g.failure, g.detail);
    let i = out.chosen_view.expect("ok grasp has a view");
    let chosen = &out.views[i];
    let c = chosen.candidate.as_ref().expect("chosen view has g_i");
    assert!(chosen.failure.is_none() && c.clears_support);
    assert!(c.xoy_angle <= params.max_xoy_angle_rad && c.xoz_dz < params.max_xoz_dz_m);
    assert!(
        c.depth_offset_m >= -params.robust.max_pull_back_m
            && c.depth_offset_m <= params.robust.depth_offset_m,
        "depth offset {}",
        c.depth_offset_m
    );
    let key = |v: &pcagrasp::planner::virtual_views::VirtualView| {
        (
            v.candidate.as_ref().map_or(f64::INFINITY, |c| c.xoz_dz),
            v.missed_preferences,
        )
    };
    for v in out.views.iter().filter(|v| v.failure.is_none()) {
        let (dz, m) = key(v);
        assert!(
            (dz, m) >= key(chosen),
            "view θ = {} beats the chosen one: {m} missed, ΔZ {dz}",
            v.viewpoint.theta_rad
        );
    }
    let p = Point3::from(v(g.position.expect("position")));
    let want = chosen.frame.unwrap().to_world(&c.grasp_centre());
    assert!((p - want).norm() < 1e-12);
    assert_eq!(Some(g.views[i].camera), Some(g.camera));
}

/// A simulated dual scan of the water bottle (ray-cast, noiseless), as the experiment
/// runner and `pcagrasp grasp --rig dual` plan it.
#[test]
fn simulated_dual_scan_plans_across_the_bottle() {
    let bottle = load_object(&common::object_file("water_bottle")).expect("loads");
    let params = ScanParams {
        rig: RigKind::Dual,
        noise: pcagrasp::sensor::NoiseModel::None,
        camera_in_world: Some(camera_at(0.6, 1.2, 0.6)),
        ..Default::default()
    };
    let ObjectScan::Dual(scan) = scan_object(&bottle, &params).expect("scans") else {
        panic!("dual rig");
    };
    let planner = paper();
    let out = plan_dual(
        &scan.head,
        &scan.hand,
        &planner,
        &VirtualViewParams::default(),
    )
    .expect("plans");
    let g = &out.grasp;
    assert_eq!(g.status, GraspStatus::Ok, "{:?}", g.failure);
    check_final_is_min_dz(&out, &planner);
    let robust = plan_dual(
        &scan.head,
        &scan.hand,
        &PlannerParams::default(),
        &VirtualViewParams::default(),
    )
    .expect("plans");
    check_robust_final(&robust, &PlannerParams::default());
    assert!(robust.grasp.width.unwrap() < 0.075);
    assert!(g.width.unwrap() < 0.075, "width {:?}", g.width);
    // The first viewpoint is the hand camera, the last the head camera.
    let first = out.views.first().unwrap().viewpoint.camera_in_world;
    let last = out.views.last().unwrap().viewpoint.camera_in_world;
    assert!((first - scan.hand.camera_in_world()).norm() < 1e-9);
    assert!((last - scan.head.camera_in_world()).norm() < 1e-9);
}

fn rig_pose() -> impl Strategy<Value = (Point3, Point3)> {
    (
        0.45f64..0.9,
        -std::f64::consts::PI..std::f64::consts::PI,
        0.2f64..1.1,
        0.8f64..1.5,
        -std::f64::consts::PI..std::f64::consts::PI,
        0.7f64..1.3,
    )
        .prop_map(|(d, az, el, hd, haz, hel)| (camera_at(d, az, el), camera_at(hd, haz, hel)))
}

fn rigid_motion() -> impl Strategy<Value = Isometry3> {
    (
        prop::array::uniform3(-1.0f64..1.0),
        -3.1f64..3.1,
        prop::array::uniform3(-2.0f64..2.0),
    )
        .prop_filter("axis", |(a, _, _)| v(*a).norm() > 0.1)
        .prop_map(|(axis, angle, t)| {
            let rotation =
                UnitQuaternion::from_axis_angle(&nalgebra::Unit::new_normalize(v(axis)), angle);
            Isometry3::from_parts(v(t).into(), rotation)
        })
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 12, ..ProptestConfig::default() })]

    /// Every virtual frame is orthonormal and right-handed with Y the shared principal axis,
    /// and every virtual viewpoint lies between the two cameras: its angle about the axis
    /// within [0, θ1] on the short arc, its distance from the axis and height along it
    /// between the cameras'.
    #[test]
    fn virtual_frames_and_viewpoints((hand, head) in rig_pose(), step_deg in 2.0f64..30.0) {
        let out = plan_bottle(&head, &hand, step_deg);
        let y = out.axis_in_world.expect("the bottle has an axis");
        let c = out.pca.as_ref().unwrap().centroid;
        let split = |p: &Point3| {
            let d = p - c;
            let along = d.dot(&y);
            (along, d - y * along)
        };
        let (hand_along, hand_across) = split(&hand);
        let (head_along, head_across) = split(&head);
        let theta1 = angle_between(hand_across, head_across);
        prop_assert!(!out.views.is_empty());
        let n_expected = (theta1 / step_deg.to_radians() + 1e-9).floor() as usize + 1;
        prop_assert!(out.views.len() == n_expected || out.views.len() == n_expected + 1);
        for view in &out.views {
            let f = view.frame.expect("frame");
            for (a, b) in [(f.x_in_world, f.y_in_world), (f.y_in_world, f.z_in_world), (f.x_in_world, f.z_in_world)] {
                prop_assert!(a.dot(&b).abs() < 1e-9);
            }
            for axis in [f.x_in_world, f.y_in_world, f.z_in_world] {
                prop_assert!((axis.norm() - 1.0).abs() < 1e-9);
            }
            prop_assert!((f.x_in_world.cross(&f.y_in_world) - f.z_in_world).norm() < 1e-9);
            prop_assert!((f.y_in_world - y).norm() < 1e-12, "Y is the shared axis");
            prop_assert!(f.y_in_world.z > 0.0, "axis points up");
            let (along, across) = split(&view.viewpoint.camera_in_world);
            // z points away from the viewpoint (eq. 8 with the scene.md handedness).
            prop_assert!(f.z_in_world.dot(&across) < 0.0);
            let from_hand = angle_between(hand_across, across);
            let to_head = angle_between(across, head_across);
            let theta = view.viewpoint.theta_rad.abs();
            prop_assert!(theta <= theta1 + 1e-9, "θ {theta} beyond θ1 {theta1}");
            prop_assert!((from_hand - theta).abs() < 1e-6, "{from_hand} vs {theta}");
            prop_assert!((from_hand + to_head - theta1).abs() < 1e-6, "on the short arc");
            let (r0, r1) = (hand_across.norm(), head_across.norm());
            prop_assert!(across.norm() >= r0.min(r1) - 1e-9 && across.norm() <= r0.max(r1) + 1e-9);
            prop_assert!(along >= hand_along.min(head_along) - 1e-9 && along <= hand_along.max(head_along) + 1e-9);
        }
        check_final_is_min_dz(&out, &paper());
    }

    /// A rigid motion of the whole scene (fused cloud, both cameras, up) moves the final
    /// grasp by the same motion.
    #[test]
    fn rigid_motion_moves_the_final_grasp(motion in rigid_motion(), (hand, head) in rig_pose()) {
        let (fused, num_head) = fused_bottle(&head, &hand);
        let views = VirtualViewParams::default();
        for params in [paper(), PlannerParams::default()] {
        let g0 = plan_fused(&fused, num_head, &hand, &head, &Vector3::z(), None, &params, &views).unwrap().grasp;
        let moved: Vec<Point3> = fused.iter().map(|p| motion * p).collect();
        let g1 = plan_fused(&moved, num_head, &(motion * hand), &(motion * head), &(motion * Vector3::z()), None, &params, &views)
            .unwrap()
            .grasp;
        prop_assert_eq!(g0.status, g1.status);
        prop_assert_eq!(g0.views.len(), g1.views.len());
        if g0.status == GraspStatus::Ok {
            let p0 = motion * Point3::from(v(g0.position.unwrap()));
            let p1 = Point3::from(v(g1.position.unwrap()));
            prop_assert!((p0 - p1).norm() < 1e-3, "position moved by {}", (p0 - p1).norm());
            for (a, b) in [(g0.approach, g1.approach), (g0.closing, g1.closing)] {
                let err = angle_between(motion * v(a.unwrap()), v(b.unwrap()));
                prop_assert!(err < 1f64.to_radians(), "direction off by {err} rad");
            }
            prop_assert!((g0.width.unwrap() - g1.width.unwrap()).abs() < 1e-3);
            prop_assert!((g0.xoz_dz.unwrap() - g1.xoz_dz.unwrap()).abs() < 1e-4);
        }
        }
    }
}

#[test]
fn cli_plans_the_dual_scan_files_and_draws_fig24_and_fig27() {
    let dir = tempfile::tempdir().expect("temp dir");
    let out = dir.path().join("scene.pcd");
    let bottle = common::object_file("water_bottle");
    let run = common::run_pcagrasp([
        "scan".as_ref(),
        bottle.as_os_str(),
        "--rig".as_ref(),
        "dual".as_ref(),
        "--noise".as_ref(),
        "none".as_ref(),
        "--camera".as_ref(),
        "0.3,0.5,0.45".as_ref(),
        "-o".as_ref(),
        out.as_os_str(),
    ]);
    assert!(
        run.status.success(),
        "{}",
        String::from_utf8_lossy(&run.stderr)
    );
    let head = dir.path().join("scene_head.pcd");
    let hand = dir.path().join("scene_hand.pcd");
    let plots = dir.path().join("plots");
    let run = common::run_pcagrasp([
        "plan".as_ref(),
        "--head".as_ref(),
        head.as_os_str(),
        "--hand".as_ref(),
        hand.as_os_str(),
        "--step-deg".as_ref(),
        "10".as_ref(),
        "--repeat".as_ref(),
        "2".as_ref(),
        "--plot".as_ref(),
        plots.as_os_str(),
    ]);
    let stderr = String::from_utf8_lossy(&run.stderr);
    assert_eq!(run.status.code(), Some(0), "{stderr}");
    assert!(stderr.contains("2 plans: median"), "{stderr}");
    let g: pcagrasp::planner::Grasp = serde_json::from_slice(&run.stdout).expect("grasp JSON");
    assert_eq!(g.status, GraspStatus::Ok);
    g.validate().expect("contract");
    assert!(g.views.len() >= 2);
    let steps: Vec<f64> = g
        .views
        .windows(2)
        .map(|w| (w[1].theta_rad.unwrap() - w[0].theta_rad.unwrap()).abs())
        .collect();
    assert!(
        steps[..steps.len() - 1]
            .iter()
            .all(|s| (s - 10f64.to_radians()).abs() < 1e-9)
    );
    let min_dz = g
        .views
        .iter()
        .filter(|r| r.status == GraspStatus::Ok)
        .filter_map(|r| r.xoz_dz)
        .fold(f64::INFINITY, f64::min);
    assert_eq!(g.xoz_dz, Some(min_dz));
    for name in ["fig24_virtual_views.svg", "fig27_dz.svg"] {
        let text = std::fs::read_to_string(plots.join(name)).expect(name);
        assert!(
            text.starts_with("<svg") && text.trim_end().ends_with("</svg>"),
            "{name}"
        );
    }
    let fig27 = std::fs::read_to_string(plots.join("fig27_dz.svg")).unwrap();
    assert!(
        fig27.contains(&format!("min ΔZ {:.2} mm", min_dz * 1e3)),
        "minimum marked"
    );

    // The fused file has no head pose of its own; a camera-frame cloud without VIEWPOINT
    // (identity) cannot be placed: exit 2, naming the camera.
    let xyz = dir.path().join("unposed.xyz");
    std::fs::write(&xyz, "0 0 0.5\n0.01 0 0.5\n").unwrap();
    let run = common::run_pcagrasp([
        "plan".as_ref(),
        "--head".as_ref(),
        head.as_os_str(),
        "--hand".as_ref(),
        xyz.as_os_str(),
    ]);
    assert_eq!(run.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&run.stderr).contains("hand cloud has no camera pose"));
    // --head without --hand, and a bad step: exit 2 naming the flag.
    let run = common::run_pcagrasp(["plan".as_ref(), "--head".as_ref(), head.as_os_str()]);
    assert_eq!(run.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&run.stderr).contains("--hand"));
    let run = common::run_pcagrasp([
        "plan".as_ref(),
        "--head".as_ref(),
        head.as_os_str(),
        "--hand".as_ref(),
        hand.as_os_str(),
        "--step-deg".as_ref(),
        "0".as_ref(),
    ]);
    assert_eq!(run.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&run.stderr).contains("--step-deg"));
}

/// A squat can (7.6 cm across, 5 cm tall) seen by both cameras: the fused cloud is round
/// (λ1/λ2 < 1.2), so Sec. V has no principal axis and the paper's selection gives no grasp;
/// the robust selection then plans the hand camera's own object points as the single-view
/// planner does (its axis fallback), the same grasp as `plan` on the hand cloud.
#[test]
fn robust_falls_back_to_the_hand_view_when_no_virtual_view_plans() {
    let can = [(0.0, 0.038), (0.05, 0.038)];
    let hand = camera_at(0.6, -0.8, 0.6);
    let head = Point3::new(-0.7, 0.0, 1.35);
    let scene = |camera: &Point3, seed: u64| table_scene(&can, 0.002, 0.025, camera, seed);
    let (head_cloud, hand_cloud) = (scene(&head, 1), scene(&hand, 2));
    let views = VirtualViewParams::default();
    let paper_out = plan_dual(&head_cloud, &hand_cloud, &paper(), &views).expect("plans");
    assert_eq!(
        paper_out.grasp.failure,
        Some(FailureReason::NoPrincipalAxis),
        "{:?}",
        paper_out.grasp.detail
    );
    assert!(!paper_out.from_hand_view);
    let robust = PlannerParams::default();
    let out = plan_dual(&head_cloud, &hand_cloud, &robust, &views).expect("plans");
    let g = &out.grasp;
    assert_eq!(g.status, GraspStatus::Ok, "{:?} {:?}", g.failure, g.detail);
    assert!(out.from_hand_view && out.chosen_view.is_none());
    assert!(
        g.stages
            .iter()
            .any(|s| s.name == "hand_view" && s.count == 1)
    );
    g.validate().expect("contract grasp");
    let single = pcagrasp::planner::plan(&hand_cloud, &robust)
        .expect("plans")
        .grasp;
    assert_eq!(single.status, GraspStatus::Ok);
    assert_eq!(g.position, single.position);
    assert_eq!(g.approach, single.approach);
    assert_eq!(g.width, single.width);
    assert_eq!(g.camera, single.camera);
}
