//! `pcagrasp scan` and `pcagrasp objects --export` from the command line (README "Running
//! `scan`" and "Rigs"): the binary is run on the real object files, its files read back
//! with `cloud::io`, and `scan` then `plan` is a full single-view run.

mod common;

use std::path::Path;
use std::process::Output;

use common::{object_file as object, objects_dir};

use parry3d::query::PointQuery;
use pcagrasp::cloud::CloudFrame;
use pcagrasp::cloud::io::read_cloud;
use pcagrasp::geom::Point3;
use pcagrasp::objects::{ObjectModel, load_object};

fn pcagrasp(args: &[&str]) -> Output {
    common::run_pcagrasp(args)
}

fn stderr(out: &Output) -> String {
    String::from_utf8_lossy(&out.stderr).into_owned()
}

fn path_str(p: &Path) -> &str {
    p.to_str().expect("temp paths are UTF-8")
}

/// The object's ray-casting surface as a parry mesh (body = world frame at rest, f32).
fn parry_mesh(model: &ObjectModel) -> parry3d::shape::TriMesh {
    let (vertices, triangles) = model.triangle_mesh();
    let vertices = vertices
        .iter()
        .map(|p| parry3d::math::Vector::new(p.x as f32, p.y as f32, p.z as f32))
        .collect();
    parry3d::shape::TriMesh::new(vertices, triangles).expect("valid mesh")
}

/// Distance of `p` (world frame) from the object's surface, metres.
fn distance_to_object(mesh: &parry3d::shape::TriMesh, p: &Point3) -> f64 {
    let q = parry3d::math::Vector::new(p.x as f32, p.y as f32, p.z as f32);
    f64::from(mesh.distance_to_local_point(q, false))
}

#[test]
fn noiseless_scan_lies_on_the_bottle_or_the_table() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("bottle.pcd");
    let run = pcagrasp(&[
        "scan",
        object("water_bottle").to_str().unwrap(),
        "--noise",
        "none",
        "-o",
        path_str(&out),
    ]);
    assert!(run.status.success(), "{}", stderr(&run));
    assert!(stderr(&run).contains(path_str(&out)), "{}", stderr(&run));
    let (cloud, _) = read_cloud(&out).unwrap();
    assert_eq!(cloud.frame, CloudFrame::Camera);
    let world_from_camera = cloud.world_from_camera.expect("VIEWPOINT is written");
    // Default view: 0.6 m from the bounding-box centre, 35° above the horizontal.
    let model = load_object(&object("water_bottle")).unwrap();
    let (lo, hi) = model.bounding_box();
    let centre = nalgebra::center(&lo, &hi);
    let eye = world_from_camera * Point3::origin();
    assert!(((eye - centre).norm() - 0.6).abs() < 1e-6, "eye {eye}");
    let elevation = ((eye.z - centre.z) / (eye - centre).norm())
        .asin()
        .to_degrees();
    assert!((elevation - 35.0).abs() < 1e-4, "elevation {elevation}");

    let mesh = parry_mesh(&model);
    let (mut on_bottle, mut on_table) = (0, 0);
    for p in cloud.points_in_world() {
        let d = distance_to_object(&mesh, &p);
        if d <= 1e-4 {
            on_bottle += 1;
        } else if p.z.abs() <= 1e-4 {
            on_table += 1;
        } else {
            panic!("{p} is {d} m from the bottle and {} m off the table", p.z);
        }
    }
    // The bottle (6.5 × 21 cm at 0.6 m) covers several thousand pixels; the table the rest.
    assert!(on_bottle > 5_000, "{on_bottle} bottle points");
    assert!(on_table > 100_000, "{on_table} table points");
}

#[test]
fn dual_rig_writes_head_hand_and_fused_clouds() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("scene.pcd");
    let run = pcagrasp(&[
        "scan",
        object("water_bottle").to_str().unwrap(),
        "--rig",
        "dual",
        "--seed",
        "3",
        "-o",
        path_str(&out),
    ]);
    assert!(run.status.success(), "{}", stderr(&run));
    assert!(!out.exists(), "the dual rig writes suffixed files only");
    let read = |suffix: &str| {
        let path = dir.path().join(format!("scene_{suffix}.pcd"));
        assert!(stderr(&run).contains(path_str(&path)), "{}", stderr(&run));
        read_cloud(&path).unwrap().0
    };
    let (head, hand, fused) = (read("head"), read("hand"), read("fused"));
    assert_eq!(head.frame, CloudFrame::Camera);
    assert_eq!(hand.frame, CloudFrame::Camera);
    assert_eq!(fused.frame, CloudFrame::World);
    assert!(!head.is_empty() && !hand.is_empty());
    assert_eq!(fused.len(), head.len() + hand.len());
    // Head points first, then hand points, each moved to the world (f32 files).
    let expected: Vec<Point3> = head
        .points_in_world()
        .into_iter()
        .chain(hand.points_in_world())
        .collect();
    let worst = fused
        .points
        .iter()
        .zip(&expected)
        .map(|(a, b)| (a - b).norm())
        .fold(0.0, f64::max);
    assert!(worst < 1e-5, "fused differs from head + hand by {worst} m");
    // The head camera is high behind the table, the hand camera on the +X side.
    let head_eye = head.camera_in_world();
    let hand_eye = hand.camera_in_world();
    assert!(head_eye.z > 1.3 && head_eye.x < -0.5, "head at {head_eye}");
    assert!(hand_eye.x > 0.3, "hand at {hand_eye}");
    // The fused file records the hand camera's pose.
    let v = fused.camera_in_world();
    assert!((v - hand_eye).norm() < 1e-5, "fused viewpoint {v}");
}

#[test]
fn same_seed_gives_byte_identical_files() {
    let dir = tempfile::tempdir().unwrap();
    // Each run is its own process; `threads` sets rayon's pool size (the renderer's rows).
    let run = |name: &str, seed: &str, threads: &str| {
        let out = dir.path().join(name);
        let r = common::pcagrasp_command()
            .env("RAYON_NUM_THREADS", threads)
            .args([
                "scan",
                object("water_bottle").to_str().unwrap(),
                "--camera",
                "0.45,0.2,0.4",
                "--seed",
                seed,
                "-o",
                path_str(&out),
            ])
            .output()
            .expect("the binary runs");
        assert!(r.status.success(), "{}", stderr(&r));
        std::fs::read(&out).unwrap()
    };
    let a = run("a.pcd", "7", "2");
    let b = run("b.pcd", "7", "1");
    let c = run("c.pcd", "8", "2");
    // A camera on the −X side (a negative first coordinate is a value, not a flag).
    let e = dir.path().join("e.pcd");
    let r = pcagrasp(&[
        "scan",
        object("water_bottle").to_str().unwrap(),
        "--camera",
        "-0.45,-0.2,0.4",
        "--look-at",
        "0,0,0.1",
        "-o",
        path_str(&e),
    ]);
    assert!(r.status.success(), "{}", stderr(&r));
    let eye = read_cloud(&e).unwrap().0.camera_in_world();
    assert!(
        (eye - Point3::new(-0.45, -0.2, 0.4)).norm() < 1e-6,
        "eye {eye}"
    );
    assert!(a == b, "same seed, different bytes (2 threads vs 1)");
    assert!(a != c, "different seeds gave the same noisy cloud");
    // PLY output works and carries the pose too.
    let ply = dir.path().join("d.ply");
    let r = pcagrasp(&[
        "scan",
        object("water_bottle").to_str().unwrap(),
        "--camera",
        "0.45,0.2,0.4",
        "--seed",
        "7",
        "-o",
        path_str(&ply),
    ]);
    assert!(r.status.success(), "{}", stderr(&r));
    let (from_ply, _) = read_cloud(&ply).unwrap();
    let (from_pcd, _) = read_cloud(&dir.path().join("a.pcd")).unwrap();
    assert_eq!(from_ply.points, from_pcd.points);
    let eye = from_ply.camera_in_world();
    assert!(
        (eye - Point3::new(0.45, 0.2, 0.4)).norm() < 1e-6,
        "eye {eye}"
    );
}

/// Runs `scan` with `args` after the object, expects exit 2 and a message containing `needle`.
fn expect_exit_2(object_path: &Path, args: &[&str], needle: &str) {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("x.pcd");
    let mut all = vec!["scan", path_str(object_path)];
    all.extend_from_slice(args);
    all.extend_from_slice(&["-o", path_str(&out)]);
    let run = pcagrasp(&all);
    assert_eq!(run.status.code(), Some(2), "{args:?}: {}", stderr(&run));
    assert!(
        stderr(&run).contains(needle),
        "{args:?}: message does not name {needle}: {}",
        stderr(&run)
    );
    assert!(!out.exists(), "{args:?}: wrote a file anyway");
}

#[test]
fn bad_flags_exit_2_naming_the_flag() {
    let bottle = object("water_bottle");
    expect_exit_2(&bottle, &["--camera", "1,2"], "--camera");
    expect_exit_2(&bottle, &["--camera", "1,2,x"], "--camera");
    expect_exit_2(&bottle, &["--camera", "1,2,3,4"], "--camera");
    expect_exit_2(&bottle, &["--look-at", "0,0,nan"], "--look-at");
    expect_exit_2(&bottle, &["--rig", "triple"], "--rig");
    expect_exit_2(&bottle, &["--noise", "loud"], "--noise");
    expect_exit_2(&bottle, &["--seed", "abc"], "--seed");
    expect_exit_2(&bottle, &["--camera", "-1,2"], "--camera");
    // The camera on the looked-at point: no viewing direction.
    expect_exit_2(
        &bottle,
        &["--camera", "0,0,0.1", "--look-at", "0,0,0.1"],
        "look_at",
    );
    // An output format scan does not write.
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("x.obj");
    let run = pcagrasp(&["scan", path_str(&bottle), "-o", path_str(&out)]);
    assert_eq!(run.status.code(), Some(2), "{}", stderr(&run));
    assert!(stderr(&run).contains("x.obj"), "{}", stderr(&run));
}

#[test]
fn a_camera_inside_the_object_exits_1_and_writes_nothing() {
    // Inside the 6.5 cm bottle every wall is nearer than the 0.35 m minimum depth.
    let bottle = object("water_bottle");
    for rig in ["single", "dual"] {
        let dir = tempfile::tempdir().unwrap();
        let out = dir.path().join("inside.pcd");
        let run = pcagrasp(&[
            "scan",
            path_str(&bottle),
            "--rig",
            rig,
            "--camera",
            "0,0,0.1",
            "--look-at",
            "0,0,0.2",
            "-o",
            path_str(&out),
        ]);
        assert_eq!(run.status.code(), Some(1), "{rig}: {}", stderr(&run));
        assert!(
            stderr(&run).contains("no points"),
            "{rig}: {}",
            stderr(&run)
        );
        let written: Vec<_> = std::fs::read_dir(dir.path()).unwrap().collect();
        assert!(written.is_empty(), "{rig}: wrote {written:?}");
    }
}

#[test]
fn bad_object_files_exit_2_naming_the_file_and_field() {
    let dir = tempfile::tempdir().unwrap();
    let good = std::fs::read_to_string(object("water_bottle")).unwrap();
    let misspelt = dir.path().join("misspelt.toml");
    std::fs::write(&misspelt, good.replace("mass_kg", "mass_kgg")).unwrap();
    expect_exit_2(&misspelt, &[], "misspelt.toml");
    expect_exit_2(&misspelt, &[], "mass_kgg");

    let no_mesh = dir.path().join("no_mesh.toml");
    let mug = std::fs::read_to_string(object("mug")).unwrap();
    assert!(mug.contains("meshes/025_mug/textured.obj"));
    std::fs::write(
        &no_mesh,
        mug.replace("meshes/025_mug/textured.obj", "meshes/ghost.obj"),
    )
    .unwrap();
    expect_exit_2(&no_mesh, &[], "no_mesh.toml");
    expect_exit_2(&no_mesh, &[], "ghost.obj");

    expect_exit_2(&dir.path().join("absent.toml"), &[], "absent.toml");
}

#[test]
fn objects_export_writes_one_obj_per_object() {
    let dir = tempfile::tempdir().unwrap();
    let objects_dir = objects_dir();
    let run = pcagrasp(&[
        "objects",
        "--dir",
        path_str(&objects_dir),
        "--export",
        path_str(dir.path()),
    ]);
    assert!(run.status.success(), "{}", stderr(&run));
    let models = pcagrasp::objects::load_objects_dir(&objects_dir).unwrap();
    assert!(models.len() >= 10);
    for model in models.iter().map(|e| &e.model) {
        let path = dir.path().join(format!("{}.obj", model.name));
        let text =
            std::fs::read_to_string(&path).unwrap_or_else(|e| panic!("{}: {e}", path.display()));
        let (vertices, triangles) = model.triangle_mesh();
        let v: Vec<[f64; 3]> = text
            .lines()
            .filter_map(|l| l.strip_prefix("v "))
            .map(|l| {
                let c: Vec<f64> = l.split_whitespace().map(|t| t.parse().unwrap()).collect();
                [c[0], c[1], c[2]]
            })
            .collect();
        let faces = text.lines().filter(|l| l.starts_with("f ")).count();
        assert_eq!(v.len(), vertices.len(), "{}", model.name);
        assert_eq!(faces, triangles.len(), "{}", model.name);
        // Metres, standing on the table: lowest vertex at z = 0.
        let z_min = v.iter().map(|p| p[2]).fold(f64::INFINITY, f64::min);
        assert!(z_min.abs() < 1e-6, "{}: lowest z {z_min}", model.name);
    }
}

/// `scan` then `plan` on `object` (camera `camera`, default noise): the grasp JSON.
fn scan_then_plan(object_name: &str, camera: Option<&str>) -> serde_json::Value {
    let dir = tempfile::tempdir().unwrap();
    let cloud = dir.path().join("view.pcd");
    let object_file = object(object_name);
    let mut args = vec!["scan", path_str(&object_file)];
    if let Some(c) = camera {
        args.extend_from_slice(&["--camera", c]);
    }
    args.extend_from_slice(&["--seed", "1", "-o", path_str(&cloud)]);
    let run = pcagrasp(&args);
    assert!(run.status.success(), "scan: {}", stderr(&run));
    let run = pcagrasp(&["plan", path_str(&cloud)]);
    let json: serde_json::Value = serde_json::from_slice(&run.stdout)
        .unwrap_or_else(|e| panic!("plan printed no JSON ({e}): {}", stderr(&run)));
    assert_eq!(run.status.code(), Some(0), "plan: {json}\n{}", stderr(&run));
    json
}

/// The grasp's width and whether its position lies in the object's box grown by `margin_m`.
fn check_grasp(json: &serde_json::Value, model: &ObjectModel, margin_m: f64) -> f64 {
    assert_eq!(json["status"], "ok", "{json}");
    assert_eq!(json["frame"], "world", "{json}");
    let width = json["width"].as_f64().expect("width");
    let p: Vec<f64> = json["position"]
        .as_array()
        .expect("position")
        .iter()
        .map(|v| v.as_f64().expect("number"))
        .collect();
    let (lo, hi) = model.bounding_box();
    for i in 0..3 {
        assert!(
            p[i] >= lo[i] - margin_m && p[i] <= hi[i] + margin_m,
            "{}: grasp position {p:?} outside the box {lo} .. {hi} grown by {margin_m} m",
            model.name
        );
    }
    width
}

#[test]
fn scan_then_plan_grasps_the_water_bottle_across_its_diameter() {
    let json = scan_then_plan("water_bottle", None);
    let model = load_object(&object("water_bottle")).unwrap();
    let width = check_grasp(&json, &model, 0.01);
    // Body diameter 65 mm (objects/water_bottle.toml); the grasp closes across it.
    let diameter = model.extents_m().x;
    assert!(
        (width - diameter).abs() < 0.01,
        "width {width} m vs diameter {diameter} m"
    );
}

#[test]
fn scan_then_plan_grasps_the_oatmeal_box_across_its_thin_side() {
    // Seen from the +Y side the fingers close along world X, across the 6.5 cm side (the
    // 14 cm side, seen from the default +X side, is wider than the 8 cm gripper).
    let json = scan_then_plan("oatmeal_box", Some("0,0.49,0.44"));
    let model = load_object(&object("oatmeal_box")).unwrap();
    let width = check_grasp(&json, &model, 0.01);
    assert!((width - 0.065).abs() < 0.01, "width {width} m");
}

#[test]
fn dual_rig_fused_cloud_plans_the_water_bottle() {
    // Noiseless here; the noisy dual rig (head camera's table 1.3–1.6 m away, σ_z ≈ 3–5 mm)
    // is tests/sensor_to_plan.rs (README "Rigs").
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("scene.pcd");
    let object_file = object("water_bottle");
    let run = pcagrasp(&[
        "scan",
        path_str(&object_file),
        "--rig",
        "dual",
        "--noise",
        "none",
        "-o",
        path_str(&out),
    ]);
    assert!(run.status.success(), "{}", stderr(&run));
    let fused = dir.path().join("scene_fused.pcd");
    let run = pcagrasp(&["plan", path_str(&fused)]);
    let json: serde_json::Value = serde_json::from_slice(&run.stdout)
        .unwrap_or_else(|e| panic!("plan printed no JSON ({e}): {}", stderr(&run)));
    assert_eq!(run.status.code(), Some(0), "plan: {json}");
    let model = load_object(&object_file).unwrap();
    let width = check_grasp(&json, &model, 0.01);
    assert!(
        (width - model.extents_m().x).abs() < 0.01,
        "width {width} m"
    );
}
