//! Bad input to the whole pipeline ([`plan`]) and to the cloud reader: each
//! case gives a clear typed error or a typed `no_grasp` (the failure reasons of
//! the paper's risks 1–4, README "The planner"), never a panic.

use pcagrasp::cloud::Cloud;
use pcagrasp::cloud::io::read_cloud;
use pcagrasp::geom::{Isometry3, Point3, Vector3};
use pcagrasp::planner::{
    FailureReason, GraspStatus, PlanError, PlannerParams, VirtualViewParams, plan, plan_dual,
};

fn camera() -> Isometry3 {
    Isometry3::face_towards(
        &Point3::new(0.6, 0.0, 0.4),
        &Point3::new(0.0, 0.0, 0.1),
        &-Vector3::z(),
    )
}

fn no_grasp(points: Vec<Point3>) -> FailureReason {
    let out = plan(
        &Cloud::in_world(points, camera()),
        &PlannerParams::default(),
    )
    .expect("finite input is no error");
    assert_eq!(out.grasp.status, GraspStatus::NoGrasp);
    out.grasp.failure.expect("a no_grasp names its failure")
}

#[test]
fn empty_one_and_two_points_are_empty_or_axisless() {
    assert_eq!(no_grasp(vec![]), FailureReason::EmptyCloud);
    for n in 1..=2 {
        let pts = (0..n)
            .map(|i| Point3::new(0.0, 0.0, 0.1 + 0.01 * i as f64))
            .collect();
        let f = no_grasp(pts);
        assert!(
            matches!(
                f,
                FailureReason::EmptyCloud | FailureReason::NoPrincipalAxis
            ),
            "{n}: {f:?}"
        );
    }
}

#[test]
fn collinear_duplicated_and_planar_clouds_give_typed_failures() {
    let line: Vec<Point3> = (0..500)
        .map(|i| Point3::new(0.0, 0.0, 0.05 + 0.0004 * i as f64))
        .collect();
    let f = no_grasp(line);
    assert!(
        matches!(
            f,
            FailureReason::NoPrincipalAxis | FailureReason::EmptyCloud
        ),
        "{f:?}"
    );
    let same = vec![Point3::new(0.01, 0.02, 0.1); 10_000];
    let f = no_grasp(same);
    assert!(
        matches!(
            f,
            FailureReason::NoPrincipalAxis | FailureReason::EmptyCloud
        ),
        "{f:?}"
    );
    // Only a plane (the table, nothing on it).
    let mut table = Vec::new();
    for i in 0..200 {
        for j in 0..200 {
            table.push(Point3::new(
                -0.3 + 0.003 * i as f64,
                -0.3 + 0.003 * j as f64,
                0.0,
            ));
        }
    }
    assert_eq!(no_grasp(table), FailureReason::EmptyCloud);
}

#[test]
fn huge_coordinates_do_not_panic() {
    let pts: Vec<Point3> = (0..1000)
        .map(|i| Point3::new(1e9 + i as f64, -1e9, 1e9 * (i % 7) as f64))
        .collect();
    let out = plan(&Cloud::in_world(pts, camera()), &PlannerParams::default()).unwrap();
    assert_eq!(out.grasp.status, GraspStatus::NoGrasp);
    // The camera itself far away.
    let far = Isometry3::translation(1e9, 1e9, 1e9);
    let pts = vec![Point3::new(0.0, 0.0, 0.1); 50];
    let out = plan(&Cloud::in_world(pts, far), &PlannerParams::default()).unwrap();
    assert_eq!(out.grasp.status, GraspStatus::NoGrasp);
}

#[test]
fn non_finite_points_are_a_typed_error() {
    for bad in [f64::NAN, f64::INFINITY, f64::NEG_INFINITY] {
        let mut pts = vec![Point3::new(0.0, 0.0, 0.1); 20];
        pts[7].y = bad;
        let err = plan(&Cloud::in_world(pts, camera()), &PlannerParams::default()).unwrap_err();
        assert_eq!(err, PlanError::NonFinite { index: 7 });
    }
}

/// The two-camera plan checks the same things, head cloud first: its pose, a non-finite
/// point, its camera, then the hand cloud's (the points of clouds with good poses are
/// checked after step 1, which must not change which error comes first).
#[test]
fn two_camera_errors_come_head_first_pose_points_camera() {
    let params = PlannerParams::default();
    let views = VirtualViewParams::default();
    let cloud = |bad_point: Option<usize>, camera_x: f64| {
        let mut pts = vec![Point3::new(0.0, 0.0, 0.1); 20];
        if let Some(i) = bad_point {
            pts[i].z = f64::NAN;
        }
        Cloud::in_world(pts, Isometry3::translation(camera_x, 0.0, 0.4))
    };
    let dual = |head: &Cloud, hand: &Cloud| plan_dual(head, hand, &params, &views).unwrap_err();
    let bad_camera = PlanError::BadVector {
        name: "camera_in_world",
    };
    assert_eq!(
        dual(&cloud(Some(3), 0.6), &cloud(Some(5), 0.6)),
        PlanError::NonFinite { index: 3 }
    );
    assert_eq!(
        dual(&cloud(None, 0.6), &cloud(Some(5), 0.6)),
        PlanError::NonFinite { index: 5 }
    );
    assert_eq!(
        dual(&cloud(Some(3), f64::NAN), &cloud(None, 0.6)),
        PlanError::NonFinite { index: 3 }
    );
    assert_eq!(
        dual(&cloud(None, f64::NAN), &cloud(Some(5), 0.6)),
        bad_camera
    );
    assert_eq!(
        dual(&cloud(None, 0.6), &cloud(Some(5), f64::NAN)),
        PlanError::NonFinite { index: 5 }
    );
    assert_eq!(dual(&cloud(None, 0.6), &cloud(None, f64::NAN)), bad_camera);
    let unposed = Cloud::in_camera(vec![Point3::new(0.0, 0.0, 0.5)], None);
    assert_eq!(
        dual(&cloud(Some(3), 0.6), &unposed),
        PlanError::NonFinite { index: 3 }
    );
    assert_eq!(
        dual(&cloud(None, 0.6), &unposed),
        PlanError::UnknownCameraPose { camera: "hand" }
    );
}

/// Files: an empty file, one with NaN for every point, and a PLY with a
/// truncated body all give an error naming the file (NaN pixels are dropped
/// by the reader, so an all-NaN file is an empty cloud, then `empty_cloud`).
#[test]
fn bad_files_name_themselves() {
    let dir = tempfile::tempdir().unwrap();
    let empty = dir.path().join("empty.pcd");
    std::fs::write(&empty, b"").unwrap();
    let err = read_cloud(&empty).unwrap_err().to_string();
    assert!(err.contains("empty.pcd"), "{err}");

    let nan = dir.path().join("nan.xyz");
    std::fs::write(&nan, "nan nan nan\ninf 0 0\n").unwrap();
    let (cloud, report) = read_cloud(&nan).unwrap();
    assert_eq!((cloud.len(), report.num_non_finite), (0, 2));
    let out = plan(&cloud, &PlannerParams::default()).unwrap();
    assert_eq!(out.grasp.failure, Some(FailureReason::EmptyCloud));

    let ply = dir.path().join("short.ply");
    std::fs::write(
        &ply,
        b"ply\nformat binary_little_endian 1.0\nelement vertex 100\nproperty float x\nproperty float y\nproperty float z\nend_header\n\x00\x00\x00\x00",
    )
    .unwrap();
    let err = read_cloud(&ply).unwrap_err().to_string();
    assert!(err.contains("short.ply"), "{err}");
}

/// Ten million points through the whole pipeline: no panic, and a grasp on
/// the object standing in them (memory stays a small multiple of the input).
#[test]
fn ten_million_points_plan() {
    let mut pts = Vec::with_capacity(10_000_000);
    // A dense 1 x 1 m table and a 6 x 6 x 12 cm box on it.
    let n = 3000;
    for i in 0..n {
        for j in 0..n {
            pts.push(Point3::new(
                -0.5 + i as f64 / n as f64,
                -0.5 + j as f64 / n as f64,
                0.0,
            ));
        }
    }
    while pts.len() < 10_000_000 {
        let k = pts.len() as f64;
        let (u, w) = ((k * 0.618_034) % 1.0, (k * 0.414_214) % 1.0);
        pts.push(Point3::new(0.03, -0.03 + 0.06 * u, 0.12 * w));
    }
    let out = plan(&Cloud::in_world(pts, camera()), &PlannerParams::default()).unwrap();
    assert_eq!(out.grasp.status, GraspStatus::Ok, "{:?}", out.grasp.failure);
}
