//! The planner on the real scans of `../shared/data/clouds` (PCL and GPD test
//! data; see that folder's PROVENANCE.md), through the library and through the
//! `pcagrasp plan` command: README "On the real scans" (its table is what these
//! tests print with `--nocapture`), plus `pcagrasp demo` (README "Quick start").

mod common;

use common::shared_cloud as scan;
use pcagrasp::cloud::io::read_cloud;
use pcagrasp::geom::{Point3, Vector3};
use pcagrasp::planner::{FailureReason, Grasp, GraspStatus, PlanOutcome, PlannerParams, plan};

fn plan_file(name: &str, params: &PlannerParams) -> PlanOutcome {
    let (cloud, _) = read_cloud(&scan(name)).expect("the shared scans read");
    plan(&cloud, params).expect("finite input plans without error")
}

fn v(a: [f64; 3]) -> Vector3 {
    Vector3::new(a[0], a[1], a[2])
}

/// The JSON of every shared cloud parses back to the same grasp, and the
/// status is a grasp or one of the contract's typed failures.
#[test]
fn every_shared_cloud_gives_a_grasp_or_a_typed_failure() {
    let mut names: Vec<String> = std::fs::read_dir(scan(""))
        .expect("the shared clouds folder reads")
        .filter_map(|e| e.ok())
        .map(|e| e.file_name().to_string_lossy().into_owned())
        .filter(|n| n.ends_with(".pcd"))
        .collect();
    names.sort();
    assert_eq!(names.len(), 4, "{names:?}");
    for name in &names {
        let out = plan_file(name, &PlannerParams::default());
        let json = serde_json::to_string(&out.grasp).unwrap();
        let back: Grasp = serde_json::from_str(&json).unwrap();
        assert_eq!(back.status, out.grasp.status, "{name}");
        assert_eq!(back.failure, out.grasp.failure, "{name}");
        let value: serde_json::Value = serde_json::from_str(&json).unwrap();
        assert_eq!(value["schema"], "pcagrasp.grasp/1");
        match out.grasp.status {
            GraspStatus::Ok => assert!(out.grasp.failure.is_none() && out.grasp.width.is_some()),
            GraspStatus::NoGrasp => {
                assert!(out.grasp.failure.is_some(), "{name}");
                let detail = out.grasp.detail.as_deref().unwrap_or_default();
                assert!(
                    detail.len() > 20,
                    "{name}: no actionable detail: {detail:?}"
                );
            }
        }
        eprintln!("{name}: {:?} {:?}", out.grasp.status, out.grasp.failure);
    }
}

/// README "On the real scans": the table's rows, printed with `--nocapture`,
/// for the default planner and the paper's (`axis_fallback = false`,
/// `view_turn_max_rad = 0`).
#[test]
fn print_the_real_scan_table() {
    let paper = PlannerParams {
        axis_fallback: false,
        view_turn_max_rad: 0.0,
        ..Default::default()
    };
    for name in [
        "milk.pcd",
        "milk_cartoon_all_small_clorox.pcd",
        "table_scene_mug_stereo_textured.pcd",
        "table_mug.pcd",
    ] {
        for (label, params) in [
            ("default", PlannerParams::default()),
            ("paper", paper.clone()),
        ] {
            let g = plan_file(name, &params).grasp;
            let turn = g
                .views
                .iter()
                .find(|v| v.status == GraspStatus::Ok)
                .and_then(|v| v.theta_rad)
                .map(|t| format!(", turned {:.0}°", t.to_degrees()))
                .unwrap_or_default();
            let pca = g
                .stages
                .iter()
                .find(|s| s.name == "pca")
                .map(|s| s.detail.clone());
            match g.status {
                GraspStatus::Ok => eprintln!(
                    "| `{name}` | {label} | grasp, width {:.1} mm, XOY {:.3} rad, ΔZ {:.1} mm{turn} | {} |",
                    g.width.unwrap() * 1e3,
                    g.xoy_angle.unwrap(),
                    g.xoz_dz.unwrap() * 1e3,
                    pca.unwrap_or_default()
                ),
                GraspStatus::NoGrasp => eprintln!(
                    "| `{name}` | {label} | `no_grasp: {}` | {} |",
                    serde_json::to_value(g.failure)
                        .unwrap()
                        .as_str()
                        .unwrap_or(""),
                    g.detail.unwrap_or_default()
                ),
            }
        }
    }
}

/// Both mug scans: PCA is ambiguous (body plus handle make the view round,
/// λ1/λ2 < 1.2), so the removed table's normal is the axis
/// (`axis_fallback`), and where eq. (3)'s closing direction crosses the
/// handle the view is turned about that axis (`view_turn_max_rad`): the grasp
/// closes across the mug's body (about 8 cm), within the 85 mm range, not on
/// the handle (1–2 cm thick) nor across body and handle (11–12 cm). The
/// paper's settings still give `no_principal_axis`, with a detail.
#[test]
fn both_mug_scans_are_grasped_across_the_body() {
    for name in ["table_scene_mug_stereo_textured.pcd", "table_mug.pcd"] {
        let out = plan_file(name, &PlannerParams::default());
        let g = &out.grasp;
        assert_eq!(
            g.status,
            GraspStatus::Ok,
            "{name}: {:?} {:?}",
            g.failure,
            g.detail
        );
        assert!(
            out.trace.axis_from_up,
            "{name}: the axis is the table normal"
        );
        let width = g.width.unwrap();
        assert!(
            (0.065..=0.085).contains(&width),
            "{name}: width {width} is not the body's"
        );
        let plane = g.support_plane.as_ref().unwrap();
        let p = v(g.position.unwrap());
        let height = v(plane.normal).dot(&p) + plane.offset;
        assert!(height > 0.01, "{name}: grasp {height:.3} m above the table");
        // The grasp's centre lies within the body's radius of the object's
        // vertical axis through the centroid (the handle lies 4–7.5 cm out).
        let frame = g.object_frame.unwrap();
        let d = p - v(frame.origin);
        let off_axis = (d - v(frame.y) * d.dot(&v(frame.y))).norm();
        assert!(
            off_axis < 0.04,
            "{name}: grasp {off_axis:.3} m off the axis"
        );
        let paper = PlannerParams {
            axis_fallback: false,
            view_turn_max_rad: 0.0,
            ..Default::default()
        };
        let g = plan_file(name, &paper).grasp;
        assert_eq!(g.failure, Some(FailureReason::NoPrincipalAxis), "{name}");
        assert!(g.detail.unwrap().contains("min_eigen_ratio"));
    }
}

/// `milk.pcd` is a carton seen about 14 cm across, corner-on. With the
/// default 85 mm range only the converging roof of its gable top fits the
/// gripper, so the answer is a grasp high on the carton (the default's
/// turned views find the top fin) or a typed no-grasp (`too_wide`, or
/// `unbalanced_xoy` when the fitting scanlines are the roof's slopes, whose
/// side lines are far from parallel: the paper's single view).
#[test]
fn milk_carton_is_too_wide_for_85_mm_but_for_its_gable_top() {
    let out = plan_file("milk.pcd", &PlannerParams::default());
    let g = &out.grasp;
    match g.status {
        GraspStatus::Ok => {
            let frame = g.object_frame.unwrap();
            let y = (v(g.position.unwrap()) - v(frame.origin)).dot(&v(frame.y));
            let top = out
                .trace
                .points_in_object
                .iter()
                .map(|p| p.y)
                .fold(f64::MIN, f64::max);
            assert!(
                top - y < 0.04,
                "grasp {y:.3} m, top {top:.3} m: not on the gable top"
            );
        }
        GraspStatus::NoGrasp => assert!(
            matches!(
                g.failure,
                Some(FailureReason::TooWide | FailureReason::UnbalancedXoy)
            ),
            "{:?}",
            g.failure
        ),
    }
}

/// With a 16 cm gripper the carton is graspable, and the grasp's width
/// matches the carton's visible width at the grasp's height within 1 cm.
#[test]
fn milk_carton_with_a_16_cm_gripper_matches_its_visible_width() {
    let params = PlannerParams {
        gripper_range_m: 0.16,
        ..Default::default()
    };
    let out = plan_file("milk.pcd", &params);
    let g = &out.grasp;
    assert_eq!(g.status, GraspStatus::Ok, "{:?}", g.failure);
    let width = g.width.unwrap();
    assert!(width <= 0.16);
    // The visible width: the extent along `closing` of the carton's raw
    // points within half a finger pad of the grasp's height.
    let (cloud, _) = read_cloud(&scan("milk.pcd")).unwrap();
    let frame = g.object_frame.unwrap();
    let (origin, x, y) = (v(frame.origin), v(frame.x), v(frame.y));
    let y_grasp = (v(g.position.unwrap()) - origin).dot(&y);
    let xs: Vec<f64> = cloud
        .points_in_world()
        .iter()
        .map(|p| p.coords - origin)
        .filter(|d| (d.dot(&y) - y_grasp).abs() <= params.finger_pad_height_m / 2.0)
        .map(|d| d.dot(&x))
        .collect();
    let visible =
        xs.iter().cloned().fold(f64::MIN, f64::max) - xs.iter().cloned().fold(f64::MAX, f64::min);
    eprintln!("milk.pcd at 0.16 m: width {width:.4} m, visible {visible:.4} m");
    assert!(
        (width - visible).abs() < 0.01,
        "width {width} vs visible {visible}"
    );
}

/// The scene scans (camera frame, up = camera −Y): one object is isolated
/// (its cluster is in the JSON), and a grasp, when there is one, lies on it,
/// more than 1 cm off the removed table or floor.
#[test]
fn scene_scans_isolate_one_object_and_never_grasp_the_table() {
    for name in [
        "milk_cartoon_all_small_clorox.pcd",
        "table_scene_mug_stereo_textured.pcd",
        "table_mug.pcd",
    ] {
        let (cloud, _) = read_cloud(&scan(name)).unwrap();
        let out = plan(&cloud, &PlannerParams::default()).unwrap();
        let g = &out.grasp;
        let cluster = g
            .cluster
            .as_ref()
            .unwrap_or_else(|| panic!("{name}: no cluster"));
        let size = v(cluster.max) - v(cluster.min);
        assert!(
            size.max() < 0.3,
            "{name}: cluster {size:?} is not one object"
        );
        assert_eq!(g.points, cluster.points, "{name}");
        let plane = g
            .support_plane
            .as_ref()
            .unwrap_or_else(|| panic!("{name}: no table"));
        // Up is the camera's −Y in these scans (the mug scans' VIEWPOINT is a
        // 180° turn about x, which we apply): the table normal agrees.
        let normal_in_camera = cloud.world_from_camera_or_identity().inverse() * v(plane.normal);
        assert!(normal_in_camera.y < -0.5, "{name}: {plane:?}");
        if let Some(p) = g.position {
            let off = v(plane.normal).dot(&v(p)) + plane.offset;
            assert!(off > 0.01, "{name}: grasp {off:.3} m off the plane");
            let inside =
                (0..3).all(|i| p[i] > cluster.min[i] - 0.01 && p[i] < cluster.max[i] + 0.01);
            assert!(inside, "{name}: grasp {p:?} is not on the chosen object");
        } else {
            assert!(g.failure.is_some());
        }
        eprintln!(
            "{name}: {:?} {:?}, cluster {cluster:?}",
            g.status, g.failure
        );
    }
}

/// The milk scene's chosen object is the milk carton (`milk.pcd` is the
/// carton cut out of that scene).
#[test]
fn milk_scene_chooses_the_milk_carton() {
    let scene = plan_file(
        "milk_cartoon_all_small_clorox.pcd",
        &PlannerParams::default(),
    );
    let carton = plan_file("milk.pcd", &PlannerParams::default());
    let a = v(scene.grasp.cluster.unwrap().centroid);
    let b = v(carton.grasp.cluster.unwrap().centroid);
    assert!(
        (a - b).norm() < 0.01,
        "scene object at {a:?}, carton at {b:?}"
    );
}

/// `pcagrasp ARGS...`: exit code, stdout, stderr.
fn pcagrasp(args: &[&str]) -> (i32, String, String) {
    let out = common::run_pcagrasp(args);
    (
        out.status.code().unwrap_or(-1),
        String::from_utf8_lossy(&out.stdout).into_owned(),
        String::from_utf8_lossy(&out.stderr).into_owned(),
    )
}

/// `pcagrasp plan`: exit 0 with a grasp, 1 with `no_grasp` (JSON still on
/// stdout), 2 on bad input with a message naming the file; `--plot` writes
/// the pictures, the chosen cluster among them.
#[test]
fn plan_command_exit_codes_and_pictures() {
    let milk = scan("milk.pcd");
    let milk = milk.to_str().unwrap();
    let (code, stdout, _) = pcagrasp(&["plan", milk, "--gripper-range", "0.16"]);
    assert_eq!(code, 0);
    let g: Grasp = serde_json::from_str(&stdout).unwrap();
    assert_eq!(g.status, GraspStatus::Ok);

    let dir = tempfile::tempdir().unwrap();
    let plots = dir.path().join("plots");
    let (code, stdout, _) = pcagrasp(&[
        "plan",
        milk,
        "--plot",
        plots.to_str().unwrap(),
        "--param",
        "view_turn_max_rad=0",
    ]);
    assert_eq!(code, 1);
    let g: Grasp = serde_json::from_str(&stdout).unwrap();
    assert_eq!(g.status, GraspStatus::NoGrasp);
    let scene = std::fs::read_to_string(plots.join("0_scene.svg")).unwrap();
    assert!(scene.contains("object = cluster 0") && scene.contains("no grasp: unbalanced_xoy"));
    for name in [
        "1_projected",
        "2_concave_hull",
        "3_crossings",
        "4_graspable_zone",
        "5_grasp",
        "6_xoy_balance",
    ] {
        assert!(plots.join(format!("{name}.svg")).is_file(), "{name}");
    }

    let missing = dir.path().join("nope.pcd");
    let (code, stdout, stderr) = pcagrasp(&["plan", missing.to_str().unwrap()]);
    assert_eq!(code, 2);
    assert!(stdout.is_empty());
    assert!(stderr.contains("nope.pcd"), "{stderr}");

    let bad = dir.path().join("bad.pcd");
    std::fs::write(&bad, "# .PCD v0.7\nVERSION 0.7\nFIELDS x y z\nSIZE 4 4 4\nTYPE F F F\nCOUNT 1 1 1\nWIDTH 5\nHEIGHT 1\nPOINTS 5\nDATA ascii\n0 0 0\n1 1 1\n").unwrap();
    let (code, _, stderr) = pcagrasp(&["plan", bad.to_str().unwrap()]);
    assert_eq!(code, 2);
    assert!(stderr.contains("bad.pcd"), "{stderr}");

    let (code, _, stderr) = pcagrasp(&["plan", milk, "--param", "no_such_key=1"]);
    assert_eq!(code, 2);
    assert!(stderr.contains("no_such_key"), "{stderr}");
    let (code, _, stderr) = pcagrasp(&["plan", milk, "--param", "filter.voxel.voxel_size_m=abc"]);
    assert_eq!(code, 2);
    assert!(stderr.contains("filter.voxel.voxel_size_m"), "{stderr}");
    let (code, _, stderr) = pcagrasp(&["plan", milk, "--camera", "1,2"]);
    assert_eq!(code, 2);
    assert!(stderr.contains("--camera"), "{stderr}");
}

/// `pcagrasp demo` runs on its built-in scene and finds a grasp on the bottle.
#[test]
fn demo_finds_a_grasp_on_the_bottle() {
    let (code, stdout, stderr) = pcagrasp(&["demo"]);
    assert_eq!(code, 0, "{stderr}");
    let g: Grasp = serde_json::from_str(&stdout).unwrap();
    let width = g.width.unwrap();
    assert!((width - 0.065).abs() < 0.008, "bottle width {width}");
    assert!(
        stderr.contains("ransac_plane") && stderr.contains("xoz_balance"),
        "{stderr}"
    );
    let p = g.position.unwrap();
    assert!(Point3::new(p[0], p[1], 0.0).coords.norm() < 0.04 && p[2] > 0.01 && p[2] < 0.21);
}
