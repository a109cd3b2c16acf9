//! The viewpoint change of paper Sec. II.C: the oatmeal-box story of Fig. 13 (too wide at
//! the first view, grasped at the second) in the closed loop with the simulated camera and
//! physics, on the command line, `plan`'s `next_view` on a recorded cloud, and the geometry
//! of the move as properties (README "Viewpoint change").

mod common;

use std::f64::consts::FRAC_PI_2;

use pcagrasp::cloud::synthetic::box_view;
use pcagrasp::experiment::ScanRequest;
use pcagrasp::experiment::closed_loop::{
    ClosedLoopParams, plan_with_viewpoint_changes, plan_with_viewpoint_changes_from,
};
use pcagrasp::geom::{Isometry3, Point3, Vector3};
use pcagrasp::planner::viewpoint_change::ViewMove;
use pcagrasp::planner::{FailureReason, GraspStatus, PlannerParams, next_viewpoint, plan_object};
use pcagrasp::sensor::{NoiseModel, RayScene, RigKind, Scene, look_target, viewpoint_on_sphere};
use pcagrasp::sim::{Gripper, TrialParams, run_trial};
use proptest::prelude::*;

/// The first camera of the story: 0.6 m from the box centre, 35° up, 30° round from the
/// 14 cm face's normal (world +X) toward +Y: the box is seen corner-on, 14 cm face first.
fn first_camera(target: Point3) -> Point3 {
    viewpoint_on_sphere(target, 0.6, 30f64.to_radians(), 35f64.to_radians())
}

/// Paper Fig. 13, last row: the oatmeal box is too wide at the first view; its main plane is
/// the 14 cm face (W_m ≥ G_r), so the camera moves along the face's tangent by β = α and the
/// second view plans a grasp across the 6.5 cm side, which physics then executes.
#[test]
fn oatmeal_box_too_wide_at_the_first_view_grasped_at_the_second() {
    let object =
        pcagrasp::objects::load_object(&common::object_file("oatmeal_box")).expect("loads");
    let scene = RayScene::new(&Scene::table_and_object(object.clone())).expect("scene");
    let gripper = Gripper::from_urdf(Gripper::default_urdf_path()).expect("gripper");
    // The paper's story, with the paper's own selection (the robust default may already
    // turn the closing direction at the first view and never need a second one).
    let mut planner = gripper.planner_params();
    planner.selection = pcagrasp::planner::Selection::Paper;
    let target = look_target(&object);
    let request = ScanRequest {
        object: &object,
        scene: &scene,
        viewpoint: 0,
        camera_in_world: first_camera(target),
        rig: RigKind::Single,
        noise: NoiseModel::kinect(),
        seed: 2017,
        planner: &planner,
        views: &pcagrasp::planner::VirtualViewParams::default(),
    };
    let run = plan_with_viewpoint_changes(&request, &ClosedLoopParams::default()).expect("runs");
    assert_eq!(run.views.len(), 2, "{:#?}", run.grasp.views);
    let (first, second) = (&run.views[0], &run.views[1]);
    // Fig. 13's "too wide" (step 5): the box is wider than the gripper at every height but
    // for a few lines at its contour's tip, which the planner names `short_graspable_zone`.
    assert!(
        matches!(
            first.grasp.failure,
            Some(FailureReason::TooWide | FailureReason::ShortGraspableZone)
        ),
        "{:?}",
        first.grasp.failure
    );
    let change = first.change.as_ref().expect("a move from the first view");
    assert_eq!(change.view_move, ViewMove::Tangent);
    assert!(
        (change.main_plane.width_m - 0.14).abs() < 0.01,
        "W_m {}",
        change.main_plane.width_m
    );
    assert!(
        change.main_plane.normal_in_world.x.abs() > 0.95,
        "the 14 cm face: {:?}",
        change.main_plane
    );
    assert!((change.beta_rad.abs() - change.alpha_rad).abs() < 1e-12);
    // The second camera is the first one rotated about the principal axis (eq. 6): same
    // distance from the axis, same height along it, looking at the centroid.
    let (axis, c) = (change.axis_in_world, change.centroid_in_world);
    let (a, b) = (first.camera_in_world - c, second.camera_in_world - c);
    assert!((a.dot(&axis) - b.dot(&axis)).abs() < 1e-9);
    assert!(((a - axis * a.dot(&axis)).norm() - (b - axis * b.dot(&axis)).norm()).abs() < 1e-9);
    assert!((second.look_at_in_world - c).norm() < 1e-12);
    // It looks along the 14 cm face, at the 6.5 cm one, and the grasp closes across it.
    let g = &second.grasp;
    assert_eq!(g.status, GraspStatus::Ok, "{:?}", g.failure);
    assert!(
        (g.width.expect("ok") - 0.065).abs() < 0.006,
        "width {:?}",
        g.width
    );
    assert!(
        g.closing.expect("ok")[0].abs() > 0.99,
        "closing along the box's x: {:?}",
        g.closing
    );
    // The final grasp lists both views with their poses and verdicts.
    let views = &run.grasp.views;
    assert_eq!(views.len(), 2);
    assert_eq!(views[0].status, GraspStatus::NoGrasp);
    assert_eq!(views[0].theta_rad, None);
    let next = views[0].next_view.expect("the move of view 0");
    assert_eq!(next.camera, views[1].camera);
    assert_eq!(Some(next.look_at), views[1].look_at);
    assert_eq!(views[1].status, GraspStatus::Ok);
    assert_eq!(run.grasp.status, GraspStatus::Ok);
    assert_eq!(run.grasp.camera, views[1].camera);
    // Physics executes it: a measurement, whatever the verdict (README "Viewpoint change"
    // says what it is and why).
    let outcome = run_trial(
        &object,
        &Isometry3::identity(),
        &run.grasp,
        &gripper,
        &TrialParams::default(),
    )
    .expect("a valid simulation");
    assert!(
        outcome.max_penetration_m.is_some_and(f64::is_finite) && outcome.steps > 0,
        "{outcome:?}"
    );
    eprintln!(
        "oatmeal box, second view: {:?} ({})",
        outcome.status, outcome.reason
    );
    // Same seed, same loop.
    let again = plan_with_viewpoint_changes(&request, &ClosedLoopParams::default()).expect("runs");
    let strip = |mut g: pcagrasp::Grasp| {
        g.millis = 0.0;
        g.stages.clear();
        g
    };
    assert_eq!(strip(again.grasp), strip(run.grasp.clone()));
    // Given a first scan (another noise seed), the loop plans on it instead of scanning
    // view 0 again.
    let given = pcagrasp::sensor::scan_object_in(
        &scene,
        &object,
        &pcagrasp::sensor::ScanParams {
            camera_in_world: Some(request.camera_in_world),
            noise: NoiseModel::kinect(),
            seed: 99,
            ..Default::default()
        },
    )
    .expect("scans");
    let from = plan_with_viewpoint_changes_from(&request, &ClosedLoopParams::default(), &given)
        .expect("runs");
    let own = pcagrasp::planner::plan(given.planning_cloud(), &planner).expect("plans");
    assert_eq!(from.views[0].scanned_points, given.planning_cloud().len());
    assert_eq!(from.views[0].scan_ms, 0.0);
    assert_eq!(
        strip(from.views[0].grasp.clone()).xoy_angle,
        own.grasp.xoy_angle
    );
    assert_eq!(from.views[0].grasp.points, own.grasp.points);
    assert_ne!(from.views[0].grasp.points, run.views[0].grasp.points);
}

/// `pcagrasp grasp --max-views K`: K = 1 is the single view (no grasp, with the suggested
/// `next_view`), K = 3 the closed loop whose `views` lists both views.
#[test]
fn grasp_command_max_views() {
    let object = common::object_file("oatmeal_box");
    let object = object.to_str().expect("utf-8 path");
    let cam = first_camera(Point3::new(0.0, 0.0, 0.095));
    let cam = format!("{},{},{}", cam.x, cam.y, cam.z);
    let one = common::run_pcagrasp([
        "grasp",
        object,
        "--camera",
        &cam,
        "--max-views",
        "1",
        "--param",
        "selection=paper",
    ]);
    assert_eq!(
        one.status.code(),
        Some(1),
        "{}",
        String::from_utf8_lossy(&one.stderr)
    );
    let json: serde_json::Value = serde_json::from_slice(&one.stdout).expect("JSON");
    assert_eq!(json["grasp"]["status"], "no_grasp");
    assert_eq!(json["grasp"]["views"].as_array().map(Vec::len), Some(1));
    assert!(json["grasp"]["next_view"]["camera"].is_array(), "{json}");
    assert_eq!(json["outcome"]["status"], "refused");

    let three = common::run_pcagrasp([
        "grasp",
        object,
        "--camera",
        &cam,
        "--max-views",
        "3",
        "--param",
        "selection=paper",
    ]);
    let stderr = String::from_utf8_lossy(&three.stderr);
    assert_ne!(three.status.code(), Some(2), "{stderr}");
    let json: serde_json::Value = serde_json::from_slice(&three.stdout).expect("JSON");
    let views = json["grasp"]["views"].as_array().expect("views");
    assert_eq!(views.len(), 2, "{json}");
    assert!(
        views[0]["failure"] == "too_wide" || views[0]["failure"] == "short_graspable_zone",
        "{json}"
    );
    assert_eq!(views[0]["next_view"]["view_move"], "tangent");
    assert!(views[0]["theta_rad"].is_null());
    assert_eq!(views[1]["status"], "ok");
    assert_eq!(json["grasp"]["status"], "ok");
    assert!(
        stderr.contains("view 0:") && stderr.contains("view 1:"),
        "{stderr}"
    );

    let zero = common::run_pcagrasp(["grasp", object, "--max-views", "0"]);
    assert_eq!(zero.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&zero.stderr).contains("--max-views"));
}

/// `pcagrasp plan` on a recorded cloud that gives no grasp prints the suggestion a real
/// robot can act on: `next_view` with a camera position and a look-at point.
#[test]
fn plan_on_a_recorded_cloud_suggests_the_next_view() {
    let dir = tempfile::tempdir().expect("temp dir");
    let pcd = dir.path().join("box.pcd");
    let object = common::object_file("oatmeal_box");
    let cam = first_camera(Point3::new(0.0, 0.0, 0.095));
    let cam = format!("{},{},{}", cam.x, cam.y, cam.z);
    let scan = common::run_pcagrasp([
        "scan",
        object.to_str().expect("utf-8"),
        "--camera",
        &cam,
        "-o",
        pcd.to_str().expect("utf-8"),
    ]);
    assert!(
        scan.status.success(),
        "{}",
        String::from_utf8_lossy(&scan.stderr)
    );
    let out = common::run_pcagrasp([
        "plan",
        pcd.to_str().expect("utf-8"),
        "--param",
        "selection=paper",
    ]);
    assert_eq!(out.status.code(), Some(1));
    let g: pcagrasp::Grasp = serde_json::from_slice(&out.stdout).expect("grasp JSON");
    assert!(
        matches!(
            g.failure,
            Some(FailureReason::TooWide | FailureReason::ShortGraspableZone)
        ),
        "{:?}",
        g.failure
    );
    let next = g.next_view.expect("a suggestion");
    let centroid = g.object_frame.expect("a frame").origin;
    assert_eq!(next.look_at, centroid);
    let (old, new) = (Vector3::from(g.camera), Vector3::from(next.camera));
    let c = Vector3::from(centroid);
    assert!(
        ((old - c).norm() - (new - c).norm()).abs() < 1e-9,
        "a rotation about the axis"
    );
    assert!((old - new).norm() > 0.1, "the camera moves");
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 48, ..ProptestConfig::default() })]

    /// For any box and any view that gives no grasp after steps 5–7, the move is a rotation
    /// about the principal axis through the centroid (distance to the axis and height along
    /// it kept), |β| is π/2 − α (normal move, W_m < G_r) or α (tangent move), and from the
    /// new camera the view direction is along the main plane's normal or along the plane,
    /// as the rule says.
    #[test]
    fn the_move_reaches_the_target_direction(
        sx in 0.04f64..0.16, sy in 0.04f64..0.16, sz in 0.12f64..0.25,
        azimuth in 0.0f64..std::f64::consts::TAU, height in 0.03f64..0.1, seed in 0u64..1000,
    ) {
        let camera = Point3::new(0.6 * azimuth.cos(), 0.6 * azimuth.sin(), height);
        let points = box_view([sx, sy, sz], &camera, 0.004, 0.0005, seed);
        let params = PlannerParams::default();
        let out = plan_object(&points, &camera, &Vector3::z(), &params).expect("valid input");
        let change = next_viewpoint(&out, &params);
        // Views with a grasp (or no move) are rejected; proptest fails on too many, so the
        // 48 cases are all moves.
        prop_assume!(change.is_ok());
        let change = change.expect("assumed");
        let (axis, c) = (change.axis_in_world, change.centroid_in_world);
        let (a, b) = (camera - c, change.new_camera_in_world - c);
        prop_assert!((a.dot(&axis) - b.dot(&axis)).abs() < 1e-9);
        let (a_perp, b_perp) = (a - axis * a.dot(&axis), b - axis * b.dot(&axis));
        prop_assert!((a_perp.norm() - b_perp.norm()).abs() < 1e-9);
        prop_assert!((a_perp.angle(&b_perp) - change.beta_rad.abs()).abs() < 1e-6);
        let plane = change.main_plane;
        prop_assert!(plane.normal_in_world.dot(&axis).abs() < 1e-9);
        prop_assert!((0.0..=FRAC_PI_2).contains(&change.alpha_rad));
        // The view direction from the new camera, across the axis.
        let view = -b_perp.normalize();
        let along_normal = view.dot(&plane.normal_in_world).abs();
        match change.view_move {
            ViewMove::Normal => {
                prop_assert!(plane.width_m < params.gripper_range_m);
                prop_assert!((change.beta_rad.abs() - (FRAC_PI_2 - change.alpha_rad)).abs() < 1e-12);
                prop_assert!((along_normal - 1.0).abs() < 1e-9, "view·n = {along_normal}");
            }
            ViewMove::Tangent => {
                prop_assert!(plane.width_m >= params.gripper_range_m);
                prop_assert!((change.beta_rad.abs() - change.alpha_rad).abs() < 1e-12);
                prop_assert!(along_normal < 1e-9, "view·n = {along_normal}");
            }
        }
    }
}
