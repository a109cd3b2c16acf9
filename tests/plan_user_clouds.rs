//! `pcagrasp plan` on the clouds users typically have (README "Clouds users
//! have"): a world-frame PLY with no pose in it, given `--camera` (scene.md:
//! the world is Z up), and a segmented object-only cloud in its own frame.

mod common;

use pcagrasp::cloud::Cloud;
use pcagrasp::cloud::io::{PlyEncoding, write_ply, write_xyz};
use pcagrasp::cloud::synthetic::{bottle_profile, revolved_view, table_patch};
use pcagrasp::geom::{Point3, Vector3};
use pcagrasp::planner::{FailureReason, Grasp, GraspStatus};

/// `pcagrasp ARGS...`: exit code, the grasp on stdout, stderr.
fn plan(args: &[&str]) -> (i32, Grasp, String) {
    let out = common::run_pcagrasp(args);
    let stderr = String::from_utf8_lossy(&out.stderr).into_owned();
    let grasp: Grasp = serde_json::from_slice(&out.stdout)
        .unwrap_or_else(|e| panic!("{args:?}: no grasp JSON ({e}); stderr: {stderr}"));
    (out.status.code().unwrap_or(-1), grasp, stderr)
}

/// The bottle of `synthetic::bottle_profile` (6.6 cm across, 21 cm tall)
/// standing on a 60 cm table patch at z = 0, as seen from `camera`, in the
/// world frame, written as a plain PLY: no frame comment, no viewpoint, what
/// a user's own tool writes.
fn bottle_on_table_ply(dir: &std::path::Path, name: &str, camera: &Point3) -> std::path::PathBuf {
    let mut points = revolved_view(&bottle_profile(), camera, 0.003, 0.0005, 1);
    points.extend(table_patch(0.6, 0.004, 0.0005, 2));
    let path = dir.join(name);
    write_ply(
        &path,
        &Cloud::in_camera(points, None),
        PlyEncoding::BinaryLittleEndian,
    )
    .expect("temp dir writes");
    path
}

/// Seen from the side (5° above the horizontal) and from 45° above, both
/// 0.6 m from the bottle: with `--camera` the cloud is in the world frame,
/// up is +Z, the table is removed, and the bottle is grasped across its
/// 6.6 cm diameter, off the table. Before up was +Z for such a cloud, the
/// table (z = 0) was judged "too steep" against the PLY's camera −Y, kept,
/// and became the object (`too_wide`).
#[test]
fn world_frame_ply_of_a_bottle_on_a_table_from_the_side_and_from_45_deg() {
    let dir = tempfile::tempdir().unwrap();
    for (name, elevation_deg) in [("side.ply", 5.0f64), ("above45.ply", 45.0)] {
        let e = elevation_deg.to_radians();
        let camera = Point3::new(0.6 * e.cos(), 0.0, 0.1 + 0.6 * e.sin());
        let path = bottle_on_table_ply(dir.path(), name, &camera);
        let camera_arg = format!("{},{},{}", camera.x, camera.y, camera.z);
        let (code, g, stderr) = plan(&["plan", path.to_str().unwrap(), "--camera", &camera_arg]);
        assert_eq!(code, 0, "{name}: {:?} {:?}\n{stderr}", g.failure, g.detail);
        let plane = g.support_plane.as_ref().expect("the table is removed");
        assert!(plane.normal[2] > 0.99, "{name}: table normal {plane:?}");
        assert_eq!(
            serde_json::to_value(g.up_source).unwrap(),
            "support_plane",
            "{name}"
        );
        let up = g.up.expect("up is printed");
        assert!(up[2] > 0.99, "{name}: up {up:?}");
        let width = g.width.unwrap();
        assert!((width - 0.066).abs() < 0.01, "{name}: width {width}");
        let p = g.position.unwrap();
        assert!(p[2] > 0.01 && p[2] < 0.21, "{name}: grasp at {p:?}");
        assert!(
            p[0].hypot(p[1]) < 0.04,
            "{name}: grasp at {p:?} is off the bottle"
        );
        eprintln!(
            "{name}: width {:.1} mm at z = {:.3} m, xoy {:.4} rad, dZ {:.2} mm",
            width * 1e3,
            p[2],
            g.xoy_angle.unwrap(),
            g.xoz_dz.unwrap() * 1e3
        );
    }
}

/// `--up` is first-class: given with the same cloud, it is what the JSON
/// prints when no table is found (here the table is cut away), and a zero
/// `--up` is bad input (exit 2, naming the flag).
#[test]
fn up_flag_is_printed_and_checked() {
    let dir = tempfile::tempdir().unwrap();
    let camera = Point3::new(0.6, 0.0, 0.35);
    let points = revolved_view(&bottle_profile(), &camera, 0.003, 0.0005, 1);
    let path = dir.path().join("bottle.ply");
    write_ply(&path, &Cloud::in_camera(points, None), PlyEncoding::Ascii).unwrap();
    let path = path.to_str().unwrap();
    let (code, g, _) = plan(&["plan", path, "--camera", "0.6,0,0.35", "--up", "0,0,2"]);
    assert_eq!(code, 0, "{:?} {:?}", g.failure, g.detail);
    assert_eq!(g.up, Some([0.0, 0.0, 1.0]));
    assert_eq!(serde_json::to_value(g.up_source).unwrap(), "given");
    let (code, _, stderr) = {
        let out = common::run_pcagrasp(["plan", path, "--up", "0,0,0"]);
        (
            out.status.code().unwrap_or(-1),
            (),
            String::from_utf8_lossy(&out.stderr).into_owned(),
        )
    };
    assert_eq!(code, 2);
    assert!(stderr.contains("--up"), "{stderr}");
}

/// A segmented object-only cloud in its own frame (centroid at the origin,
/// no pose, as a fused multi-view object comes): every point lies within the
/// range gate's 0.2 m minimum of the camera assumed at the origin. The answer
/// is `too_near_camera` with a `detail` that says to pass `--camera`, never an
/// unexplained empty cloud; with `--camera` it plans.
#[test]
fn object_only_cloud_in_its_own_frame_says_pass_camera_then_plans_with_it() {
    let dir = tempfile::tempdir().unwrap();
    let camera = Point3::new(0.6, 0.0, 0.35);
    let mut points = revolved_view(&bottle_profile(), &camera, 0.003, 0.0005, 1);
    let n = points.len() as f64;
    let centroid = points.iter().fold(Vector3::zeros(), |a, p| a + p.coords) / n;
    for p in &mut points {
        *p -= centroid;
    }
    let path = dir.path().join("object.xyz");
    write_xyz(&path, &Cloud::in_camera(points, None)).unwrap();
    let path = path.to_str().unwrap();
    let (code, g, _) = plan(&["plan", path]);
    assert_eq!(code, 1);
    assert_eq!(g.failure, Some(FailureReason::TooNearCamera));
    let detail = g.detail.expect("a no_grasp carries a detail");
    assert!(detail.contains("pass --camera"), "{detail}");
    eprintln!("object.xyz: {detail}");
    // The camera where it was, in the object's frame; up is the bottle's +Z.
    let c = camera - centroid;
    let camera_arg = format!("{},{},{}", c.x, c.y, c.z);
    let (code, g, _) = plan(&["plan", path, "--camera", &camera_arg]);
    assert_eq!(code, 0, "{:?} {:?}", g.failure, g.detail);
    assert_eq!(g.status, GraspStatus::Ok);
    assert!((g.width.unwrap() - 0.066).abs() < 0.01, "{:?}", g.width);
}

/// Every `no_grasp` names what to do: a gripper far too small (`too_wide`);
/// a 3 cm gripper that fits only the 2.5 cm tall neck, with a 4 cm finger pad
/// (`short_graspable_zone`, not `too_wide`); and a
/// range gate that keeps nothing (`empty_cloud`).
#[test]
fn every_no_grasp_carries_an_actionable_detail() {
    let dir = tempfile::tempdir().unwrap();
    let camera = Point3::new(0.6, 0.0, 0.35);
    let path = bottle_on_table_ply(dir.path(), "scene.ply", &camera);
    let path = path.to_str().unwrap();
    let camera_arg = "0.6,0,0.35";
    let cases: [(&[&str], FailureReason, &str); 3] = [
        (
            &["--gripper-range", "0.001"],
            FailureReason::TooWide,
            "--gripper-range",
        ),
        (
            &[
                "--gripper-range",
                "0.03",
                "--param",
                "finger_pad_height_m=0.04",
            ],
            FailureReason::ShortGraspableZone,
            "finger_pad_height_m",
        ),
        (
            &["--param", "filter.distance.max_range_m=0.25"],
            FailureReason::EmptyCloud,
            "max_range_m",
        ),
    ];
    for (extra, failure, advice) in cases {
        let mut args = vec!["plan", path, "--camera", camera_arg];
        args.extend_from_slice(extra);
        let (code, g, _) = plan(&args);
        assert_eq!(code, 1, "{extra:?}");
        assert_eq!(g.failure, Some(failure), "{extra:?}: {:?}", g.detail);
        let detail = g.detail.unwrap_or_default();
        assert!(detail.contains(advice), "{extra:?}: {detail}");
        eprintln!("{extra:?}: {detail}");
    }
}
