//! Step 1 on the real scans of `../shared/data/clouds` (PCD, read by the cloud reader), in
//! their camera frames.

use super::*;

/// The points of a real scan in `../shared/data/clouds`, in its camera
/// frame (the VIEWPOINT, if any, is not applied).
fn load(name: &str) -> Vec<Point3> {
    let path = std::path::Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("../shared/data/clouds")
        .join(format!("{name}.pcd"));
    let (cloud, _) = crate::cloud::io::read_cloud(&path).expect("the shared scans read");
    cloud.points
}

/// Camera-frame clouds: the camera at the origin looking along +Z.
fn run(name: &str) -> FilterOutput {
    run_with(name, &FilterParams::default())
}

fn run_with(name: &str, params: &FilterParams) -> FilterOutput {
    let points = load(name);
    let out = filter_scene(&points, &Point3::origin(), &Vector3::z(), None, params);
    for s in &out.stages {
        eprintln!(
            "{name}: {} {:.2} ms {} {}",
            s.name, s.millis, s.count, s.detail
        );
    }
    for (i, c) in out.clusters.iter().enumerate() {
        eprintln!(
            "  #{i}: n={} centroid={:.3?} min={:.3?} max={:.3?}",
            c.len(),
            c.centroid.coords.as_slice(),
            c.min.coords.as_slice(),
            c.max.coords.as_slice()
        );
    }
    out
}

#[test]
fn milk_scene_isolates_the_carton_on_the_axis() {
    let out = run("milk_cartoon_all_small_clorox");
    let plane = out.plane.expect("the floor is removed");
    // Up is the camera's −Y: the floor normal has a large −Y part.
    assert!(plane.plane.normal.y < -0.7, "{plane:?}");
    let c = &out.clusters[out.chosen_cluster.expect("an object")];
    // One object: narrower than 30 cm, well above the floor.
    let size = c.max - c.min;
    assert!(size.x < 0.3 && size.y < 0.35 && size.z < 0.3, "{size:?}");
    assert!(
        out.object
            .iter()
            .all(|p| plane.plane.signed_distance(p) > 0.005)
    );
    // It is the carton: milk.pcd is the carton cut out of this scene.
    let carton = load("milk");
    let (lo, hi) = voxel::bounding_box(carton.iter()).expect("milk.pcd has points");
    let carton_voxels = voxel_grid(&carton, &VoxelGridParams::default());
    let centroid = carton_voxels
        .iter()
        .fold(Vector3::zeros(), |s, p| s + p.coords)
        / carton_voxels.len() as f64;
    assert!(
        (c.centroid.coords - centroid).norm() < 0.005,
        "chosen centroid {:?}, carton {centroid:?}",
        c.centroid
    );
    assert!(out.object.iter().all(|p| inside(p, &lo, &hi, 0.01)));
}

#[test]
fn milk_carton_alone_keeps_its_faces() {
    let points = load("milk");
    let out = run("milk");
    assert!(out.plane.is_none(), "{:?}", out.plane);
    let voxels = voxel_grid(&points, &VoxelGridParams::default()).len();
    assert!(
        out.object.len() as f64 > 0.95 * voxels as f64,
        "{} of {voxels}",
        out.object.len()
    );
}

#[test]
fn mug_scenes_isolate_the_mug() {
    for name in ["table_scene_mug_stereo_textured", "table_mug"] {
        mug_cluster(&run(name), name);
    }
}

/// The table removed (its normal along the camera's −y) and the chosen cluster mug-sized:
/// about 12 × 9 × 10 cm with its handle, over 200 points. Returns that cluster.
#[track_caller]
fn mug_cluster<'a>(out: &'a FilterOutput, name: &str) -> &'a Cluster {
    let plane = out.plane.as_ref().expect("the table is removed");
    assert!(plane.plane.normal.y < -0.7, "{name}: {plane:?}");
    let c = &out.clusters[out.chosen_cluster.expect("an object")];
    let size = c.max - c.min;
    assert!(
        size.norm() < 0.25 && c.len() > 200,
        "{name}: {size:?} n={}",
        c.len()
    );
    c
}

#[test]
fn mug_scene_with_the_wall_in_range_still_isolates_the_mug() {
    // 3.5 m keeps the bookshelf/wall behind the table (z up to 2.6 m).
    let mut params = FilterParams::default();
    params.distance.max_range_m = 3.5;
    let out = run_with("table_scene_mug_stereo_textured", &params);
    let c = mug_cluster(&out, "table_scene_mug_stereo_textured, 3.5 m");
    assert!(
        (c.centroid - Point3::new(0.063, 0.066, 0.757)).norm() < 0.01,
        "{:?}",
        c.centroid
    );
}
