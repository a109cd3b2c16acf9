//! Planner (paper steps 3–7) on synthetic views: hand-checkable cases and
//! property tests (proptest, modest case counts; seeds are printed by
//! proptest on failure).

use pcagrasp::cloud::synthetic::{bottle_profile, box_view, revolved_view};
use pcagrasp::geom::{Isometry3, Point3, UnitQuaternion, Vector3};
use pcagrasp::planner::{
    FailureReason, Grasp, GraspStatus, PlanError, PlannerParams, Selection, plan_object, plot,
};
use proptest::prelude::*;

fn v(a: [f64; 3]) -> Vector3 {
    Vector3::new(a[0], a[1], a[2])
}

fn bottle_camera() -> Point3 {
    Point3::new(0.6, 0.1, 0.35)
}

fn bottle_points(spacing_m: f64) -> Vec<Point3> {
    revolved_view(&bottle_profile(), &bottle_camera(), spacing_m, 0.0005, 11)
}

fn plan(points: &[Point3], camera: &Point3, up: &Vector3) -> Grasp {
    plan_with(points, camera, up, Selection::default())
}

/// [`plan`] with the given grasp selection (the proptests hold for both).
fn plan_with(points: &[Point3], camera: &Point3, up: &Vector3, selection: Selection) -> Grasp {
    let params = PlannerParams {
        selection,
        ..PlannerParams::default()
    };
    plan_object(points, camera, up, &params)
        .expect("finite input")
        .grasp
}

fn selections() -> impl Strategy<Value = Selection> {
    prop::sample::select(vec![Selection::Paper, Selection::Robust])
}

/// The contract's invariants of any `ok` grasp.
fn check_ok_invariants(g: &Grasp, camera: &Point3, params: &PlannerParams) {
    check_ok_invariants_with(g, camera, params, true);
}

/// As above; `camera_outside` adds the check that the approach points from
/// the camera toward the grasp, which holds for a real view (camera outside
/// the object) but not for a random cloud around the camera.
fn check_ok_invariants_with(
    g: &Grasp,
    camera: &Point3,
    params: &PlannerParams,
    camera_outside: bool,
) {
    assert_eq!(g.status, GraspStatus::Ok);
    assert_eq!(g.failure, None);
    let (approach, closing) = (v(g.approach.unwrap()), v(g.closing.unwrap()));
    let position = Point3::from(v(g.position.unwrap()));
    assert!((approach.norm() - 1.0).abs() < 1e-9 && (closing.norm() - 1.0).abs() < 1e-9);
    assert!(approach.dot(&closing).abs() < 1e-9, "approach ⟂ closing");
    assert!(g.width.unwrap() <= params.gripper_range_m + 1e-12);
    if camera_outside {
        assert!(
            (position - camera).dot(&approach) > 0.0,
            "approach from the camera"
        );
    }
    let f = g.object_frame.unwrap();
    let (x, y, z) = (v(f.x), v(f.y), v(f.z));
    assert!(x.dot(&y).abs() < 1e-9 && y.dot(&z).abs() < 1e-9 && x.dot(&z).abs() < 1e-9);
    assert!((x.cross(&y) - z).norm() < 1e-9, "right-handed");
    assert!(
        z.dot(&(camera - Point3::from(v(f.origin)))) < 0.0,
        "z away from camera"
    );
    assert_eq!(approach, z);
    assert_eq!(closing, x);
}

#[test]
fn bottle_gives_a_grasp_across_its_body_or_neck() {
    let points = bottle_points(0.003);
    let out = plan_object(
        &points,
        &bottle_camera(),
        &Vector3::z(),
        &PlannerParams::default(),
    )
    .expect("finite");
    for s in &out.grasp.stages {
        println!(
            "{:<15} {:>7.3} ms  {:>6}  {}",
            s.name, s.millis, s.count, s.detail
        );
    }
    let g = &out.grasp;
    check_ok_invariants(g, &bottle_camera(), &PlannerParams::default());
    // The visible width of a 65 mm body (or 28 mm neck), less sampling.
    let width = g.width.unwrap();
    assert!(
        (width - 0.065).abs() < 0.006 || (width - 0.028).abs() < 0.006,
        "width {width}"
    );
    assert!(g.xoy_angle.unwrap() < 0.05, "parallel sides");
    let p = g.position.unwrap();
    assert!(p[0].hypot(p[1]) < 0.02, "grasp near the axis: {p:?}");
    // The paper's selection: midway between the sides, at the contacts' mean depth, in
    // front of the axis toward the camera by less than the radius. The robust default
    // takes a window nearby, at most half a pad depth deeper.
    let paper = plan_with(&points, &bottle_camera(), &Vector3::z(), Selection::Paper);
    let q = paper.position.unwrap();
    assert!(q[0].hypot(q[1]) < 0.02, "grasp near the axis: {q:?}");
    assert!(q[0] > 0.0, "on the camera side of the axis: {q:?}");
    let deeper = (v(p) - v(q)).dot(&v(g.approach.unwrap()));
    let offset = PlannerParams::default().robust.depth_offset_m;
    assert!(
        (v(p) - v(q)).norm() < 0.05 && deeper > 0.0 && deeper <= offset + 1e-9,
        "robust {p:?} vs paper {q:?}"
    );
    let names: Vec<&str> = g.stages.iter().map(|s| s.name.as_str()).collect();
    assert_eq!(
        names,
        [
            "pca",
            "object_frame",
            "concave_hull",
            "graspable_zone",
            "xoy_balance",
            "xoz_balance",
            "select"
        ]
    );
    let json = serde_json::to_string(g).expect("serialises");
    let back: Grasp = serde_json::from_str(&json).expect("parses");
    assert_eq!(back.status, GraspStatus::Ok);
}

#[test]
fn box_face_on_gives_its_width_and_parallel_sides() {
    let camera = Point3::new(0.0, -0.6, 0.12);
    let points = box_view([0.06, 0.04, 0.15], &camera, 0.003, 0.0005, 3);
    let g = plan(&points, &camera, &Vector3::z());
    check_ok_invariants(&g, &camera, &PlannerParams::default());
    let width = g.width.unwrap();
    assert!((width - 0.06).abs() < 0.004, "width {width}");
    assert!(g.xoy_angle.unwrap() < 0.01);
    let closing = v(g.closing.unwrap());
    assert!(
        closing.x.abs() > 0.999,
        "closes along the box's x: {closing:?}"
    );
}

#[test]
fn cylinder_wider_than_the_gripper_is_too_wide() {
    let camera = Point3::new(0.7, 0.0, 0.3);
    let profile = [(0.0, 0.06), (0.25, 0.06)];
    let points = revolved_view(&profile, &camera, 0.004, 0.0005, 5);
    let g = plan(&points, &camera, &Vector3::z());
    assert_eq!(g.status, GraspStatus::NoGrasp);
    assert_eq!(g.failure, Some(FailureReason::TooWide));
    assert!(g.position.is_none() && g.width.is_none());
    assert!(g.object_frame.is_some());
    // A wider gripper grasps it.
    let params = PlannerParams {
        gripper_range_m: 0.16,
        ..Default::default()
    };
    let g = plan_object(&points, &camera, &Vector3::z(), &params)
        .unwrap()
        .grasp;
    check_ok_invariants(&g, &camera, &params);
    assert!((g.width.unwrap() - 0.12).abs() < 0.006, "{:?}", g.width);
}

#[test]
fn empty_few_and_degenerate_inputs_are_typed_no_grasps() {
    let camera = Point3::new(0.5, 0.0, 0.3);
    let up = Vector3::z();
    assert_eq!(
        plan(&[], &camera, &up).failure,
        Some(FailureReason::EmptyCloud)
    );
    for n in [1, 2] {
        let pts: Vec<Point3> = (0..n)
            .map(|i| Point3::new(0.0, 0.0, i as f64 * 0.01))
            .collect();
        assert_eq!(
            plan(&pts, &camera, &up).failure,
            Some(FailureReason::NoPrincipalAxis)
        );
    }
    let dup = vec![Point3::new(0.1, 0.2, 0.3); 500];
    assert_eq!(
        plan(&dup, &camera, &up).failure,
        Some(FailureReason::NoPrincipalAxis)
    );
    let line: Vec<Point3> = (0..500)
        .map(|i| Point3::new(0.0, 0.0, i as f64 * 1e-3))
        .collect();
    // A line has a principal axis but no area: no hull (step 4), not risk 1.
    assert_eq!(
        plan(&line, &camera, &up).failure,
        Some(FailureReason::NoContour)
    );
    // Camera on the principal axis.
    assert_eq!(
        plan(&line, &Point3::new(0.0, 0.0, 2.0), &up).failure,
        Some(FailureReason::NoPrincipalAxis)
    );
}

#[test]
fn coordinates_of_1e9_plan_like_the_origin() {
    // Far from the origin, the two-pass covariance and centred object frame
    // keep the grasp within a millimetre of the same grasp near the origin.
    let offset = Vector3::new(1e9, -1e9, 0.0);
    let points = bottle_points(0.004);
    let far: Vec<Point3> = points.iter().map(|p| p + offset).collect();
    let g0 = plan(&points, &bottle_camera(), &Vector3::z());
    let g1 = plan(&far, &(bottle_camera() + offset), &Vector3::z());
    assert_eq!(g1.status, GraspStatus::Ok);
    let d = v(g1.position.unwrap()) - offset - v(g0.position.unwrap());
    assert!(d.norm() < 1e-3, "moved by {}", d.norm());
}

#[test]
fn non_finite_input_is_an_error() {
    let mut pts = bottle_points(0.01);
    pts[7] = Point3::new(0.0, f64::NAN, 0.0);
    let r = plan_object(
        &pts,
        &bottle_camera(),
        &Vector3::z(),
        &PlannerParams::default(),
    );
    assert_eq!(r.unwrap_err(), PlanError::NonFinite { index: 7 });
    pts[3] = Point3::new(f64::INFINITY, 0.0, 0.0);
    let r = plan_object(
        &pts,
        &bottle_camera(),
        &Vector3::z(),
        &PlannerParams::default(),
    );
    assert_eq!(r.unwrap_err(), PlanError::NonFinite { index: 3 });
    let r = plan_object(
        &[],
        &Point3::new(f64::NAN, 0.0, 0.0),
        &Vector3::z(),
        &PlannerParams::default(),
    );
    assert!(matches!(
        r,
        Err(PlanError::BadVector {
            name: "camera_in_world"
        })
    ));
    let r = plan_object(
        &[],
        &Point3::origin(),
        &Vector3::zeros(),
        &PlannerParams::default(),
    );
    assert!(matches!(
        r,
        Err(PlanError::BadVector {
            name: "up_in_world"
        })
    ));
}

/// The pictures of `trace` written into `dir`, as `plan --plot` writes them.
fn write_svgs(
    dir: &std::path::Path,
    trace: &pcagrasp::planner::PlanTrace,
) -> Vec<std::path::PathBuf> {
    plot::trace_svgs(trace)
        .into_iter()
        .map(|svg| {
            let path = dir.join(svg.file_name);
            pcagrasp::files::write_atomic(&path, svg.text.as_bytes()).unwrap();
            path
        })
        .collect()
}

#[test]
fn plots_are_written() {
    let points = bottle_points(0.004);
    let out = plan_object(
        &points,
        &bottle_camera(),
        &Vector3::z(),
        &PlannerParams::default(),
    )
    .unwrap();
    let dir = tempfile::tempdir().unwrap();
    let files = write_svgs(dir.path(), &out.trace);
    assert_eq!(files.len(), 6);
    for f in &files {
        let text = std::fs::read_to_string(f).unwrap();
        assert!(
            text.starts_with("<svg") && text.trim_end().ends_with("</svg>"),
            "{f:?}"
        );
        assert!(text.len() > 500);
    }
    let names: Vec<_> = std::fs::read_dir(dir.path()).unwrap().collect();
    assert_eq!(names.len(), 6, "no temporary files left behind");
    // A failed plan still draws.
    let failed = plan_object(
        &[],
        &bottle_camera(),
        &Vector3::z(),
        &PlannerParams::default(),
    )
    .unwrap();
    assert_eq!(write_svgs(dir.path(), &failed.trace).len(), 6);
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

fn angle_between(a: Vector3, b: Vector3) -> f64 {
    (a.dot(&b) / (a.norm() * b.norm())).clamp(-1.0, 1.0).acos()
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 12, ..ProptestConfig::default() })]

    /// A rigid motion of cloud, camera and up moves the grasp by the same motion.
    #[test]
    fn rigid_motion_moves_the_grasp(
        motion in rigid_motion(),
        which in 0usize..2,
        selection in selections(),
    ) {
        let (points, camera) = if which == 0 {
            (bottle_points(0.004), bottle_camera())
        } else {
            let c = Point3::new(0.02, -0.6, 0.25);
            (box_view([0.05, 0.07, 0.14], &c, 0.004, 0.0005, 9), c)
        };
        let g0 = plan_with(&points, &camera, &Vector3::z(), selection);
        prop_assert_eq!(g0.status, GraspStatus::Ok);
        let moved: Vec<Point3> = points.iter().map(|p| motion * p).collect();
        let g1 = plan_with(&moved, &(motion * camera), &(motion * Vector3::z()), selection);
        prop_assert_eq!(g1.status, GraspStatus::Ok);
        let p0 = motion * Point3::from(v(g0.position.unwrap()));
        let p1 = Point3::from(v(g1.position.unwrap()));
        prop_assert!((p0 - p1).norm() < 1e-3, "position moved by {}", (p0 - p1).norm());
        for (a, b) in [(g0.approach, g1.approach), (g0.closing, g1.closing)] {
            let err = angle_between(motion * v(a.unwrap()), v(b.unwrap()));
            prop_assert!(err < 1f64.to_radians(), "direction off by {err} rad");
        }
        prop_assert!((g0.width.unwrap() - g1.width.unwrap()).abs() < 1e-3);
    }

    /// Shuffling the points does not change the grasp.
    #[test]
    fn point_order_does_not_matter(seed in any::<u64>(), selection in selections()) {
        use rand::seq::SliceRandom;
        use rand::SeedableRng;
        let points = bottle_points(0.004);
        let mut shuffled = points.clone();
        shuffled.shuffle(&mut rand_chacha::ChaCha8Rng::seed_from_u64(seed));
        let (g0, g1) = (
            plan_with(&points, &bottle_camera(), &Vector3::z(), selection),
            plan_with(&shuffled, &bottle_camera(), &Vector3::z(), selection),
        );
        prop_assert_eq!(g0.status, g1.status);
        let (p0, p1) = (v(g0.position.unwrap()), v(g1.position.unwrap()));
        prop_assert!((p0 - p1).norm() < 1e-6);
        prop_assert!((g0.width.unwrap() - g1.width.unwrap()).abs() < 1e-9);
        prop_assert!((g0.xoy_angle.unwrap() - g1.xoy_angle.unwrap()).abs() < 1e-9);
    }

    /// Any finite cloud gives a grasp or a typed no_grasp, never a panic, and
    /// every ok grasp keeps the contract's invariants.
    #[test]
    fn no_panic_on_finite_input(
        raw in prop::collection::vec(prop::array::uniform3(-1.0f64..1.0), 0..300),
        scale_exp in prop::sample::select(vec![-6i32, -2, -1, 0, 3, 9]),
        kind in 0usize..5,
        camera in prop::array::uniform3(-3.0f64..3.0),
        selection in selections(),
    ) {
        let s = 10f64.powi(scale_exp);
        let points: Vec<Point3> = raw.iter().map(|a| {
            let p = match kind {
                0 => *a,                         // random
                1 => [a[0], 2.0 * a[0], -a[0]],  // collinear
                2 => [a[0], a[1], 0.0],          // coplanar
                3 => [a[0].round(), a[1].round(), 0.0], // heavily duplicated
                _ => [a[0] * 0.03, a[1] * 0.1, a[2] * 0.02], // object-like blob
            };
            Point3::new(p[0] * s, p[1] * s, p[2] * s)
        }).collect();
        let camera = Point3::from(v(camera) * s.max(1.0));
        let params = PlannerParams { selection, ..PlannerParams::default() };
        let out = plan_object(&points, &camera, &Vector3::z(), &params).expect("finite input");
        let g = out.grasp;
        match g.status {
            GraspStatus::Ok => check_ok_invariants_with(&g, &camera, &params, false),
            GraspStatus::NoGrasp => prop_assert!(g.failure.is_some()),
        }
        prop_assert!(serde_json::to_string(&g).is_ok());
    }
}
