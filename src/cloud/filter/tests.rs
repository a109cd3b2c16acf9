//! Whole-pipeline tests of step 1 on synthetic scenes built here, plus
//! real-scan tests on the scans in `../shared/data/clouds`.

use proptest::prelude::*;
use rand::seq::SliceRandom;
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

use super::test_support::gaussian;
use super::*;

/// Raw density of the synthetic sensor: points per square metre of surface
/// (a Kinect at ~1 m sees ~3e5 points/m² facing it; we use less for speed).
const DENSITY: f64 = 60_000.0;

/// Points on the faces of the axis-aligned box `[lo, hi]` that face
/// `camera` (a convex box hides its other faces), with normal noise σ.
fn visible_box(
    rng: &mut ChaCha8Rng,
    lo: Point3,
    hi: Point3,
    camera: &Point3,
    sigma: f64,
) -> Vec<Point3> {
    let mut out = Vec::new();
    for axis in 0..3 {
        for (side, value) in [(-1.0, lo[axis]), (1.0, hi[axis])] {
            // The face is visible when the camera is outside it along `axis`.
            if (camera[axis] - value) * side <= 0.0 {
                continue;
            }
            let (u, v) = ((axis + 1) % 3, (axis + 2) % 3);
            let area = (hi[u] - lo[u]) * (hi[v] - lo[v]);
            for _ in 0..(area * DENSITY) as usize {
                let mut p = Point3::origin();
                p[axis] = value + gaussian(rng, sigma);
                p[u] = rng.random_range(lo[u]..hi[u]);
                p[v] = rng.random_range(lo[v]..hi[v]);
                out.push(p);
            }
        }
    }
    out
}

/// A table top z = 0 of `size_x × size_y` centred on the origin, noise σ in z,
/// without the points under `footprints` (hidden by objects standing there).
fn table(
    rng: &mut ChaCha8Rng,
    size_x: f64,
    size_y: f64,
    sigma: f64,
    footprints: &[(Point3, Point3)],
) -> Vec<Point3> {
    let n = (size_x * size_y * DENSITY) as usize;
    (0..n)
        .map(|_| {
            Point3::new(
                rng.random_range(-size_x / 2.0..size_x / 2.0),
                rng.random_range(-size_y / 2.0..size_y / 2.0),
                gaussian(rng, sigma),
            )
        })
        .filter(|p| {
            !footprints
                .iter()
                .any(|(lo, hi)| p.x > lo.x && p.x < hi.x && p.y > lo.y && p.y < hi.y)
        })
        .collect()
}

/// Camera 0.6 m above the table, 0.7 m in front, looking at `target`.
fn camera_looking_at(target: &Point3) -> (Point3, Vector3) {
    let camera = Point3::new(0.0, -0.7, 0.6);
    (camera, target - camera)
}

fn inside(p: &Point3, lo: &Point3, hi: &Point3, pad: f64) -> bool {
    (0..3).all(|a| p[a] >= lo[a] - pad && p[a] <= hi[a] + pad)
}

#[test]
fn box_on_a_big_table_loses_only_the_table() {
    let mut rng = ChaCha8Rng::seed_from_u64(1);
    let (lo, hi) = (Point3::new(-0.04, -0.06, 0.0), Point3::new(0.04, 0.06, 0.2));
    let (camera, axis) = camera_looking_at(&Point3::new(0.0, 0.0, 0.1));
    let mut points = table(&mut rng, 1.2, 0.8, 0.001, &[(lo, hi)]);
    let object = visible_box(&mut rng, lo, hi, &camera, 0.001);
    points.extend(&object);
    let out = filter_scene(&points, &camera, &axis, None, &FilterParams::default());

    let plane = out.plane.expect("the table is removed").plane;
    assert!(plane.normal.dot(&Vector3::z()) > 0.9999, "{plane:?}");
    assert!(plane.offset_m.abs() < 0.001, "{plane:?}");
    // The object: box points only, and nearly all of its voxels.
    assert!(out.object.iter().all(|p| inside(p, &lo, &hi, 0.005)));
    let expected = voxel_grid(&object, &VoxelGridParams::default())
        .iter()
        .filter(|p| p.z > 0.005)
        .count();
    assert!(
        out.object.len() as f64 > 0.97 * expected as f64,
        "{} of {expected}",
        out.object.len()
    );
    let names: Vec<&str> = out.stages.iter().map(|s| s.name.as_str()).collect();
    assert_eq!(
        names,
        [
            "distance_filter",
            "ransac_plane",
            "plane_removal",
            "voxel_grid",
            "clustering"
        ]
    );
    assert_eq!(out.stages[4].count, out.object.len());
    // The paper's order: the same table and object, stages in its order.
    let paper = FilterParams {
        order: FilterOrder::Paper,
        ..FilterParams::default()
    };
    let in_order = filter_scene(&points, &camera, &axis, None, &paper);
    let names: Vec<&str> = in_order.stages.iter().map(|s| s.name.as_str()).collect();
    assert_eq!(
        names,
        [
            "distance_filter",
            "voxel_grid",
            "ransac_plane",
            "plane_removal",
            "clustering"
        ]
    );
    let table = in_order.plane.expect("the table is removed").plane;
    assert!(
        table.normal.angle(&plane.normal) < 1e-3,
        "{table:?} vs {plane:?}"
    );
    assert!(
        (table.offset_m - plane.offset_m).abs() < 2e-4,
        "{table:?} vs {plane:?}"
    );
    let (n, m) = (in_order.object.len() as f64, out.object.len() as f64);
    assert!((n - m).abs() < 0.02 * n, "{n} vs {m} object voxels");
}

#[test]
fn a_box_alone_seen_obliquely_keeps_all_its_faces() {
    // milk.pcd's situation: no table, and the largest face is a plane with
    // more than `min_inlier_fraction` of the points.
    let mut rng = ChaCha8Rng::seed_from_u64(2);
    let (lo, hi) = (
        Point3::new(-0.07, -0.045, 0.0),
        Point3::new(0.07, 0.045, 0.25),
    );
    let camera = Point3::new(0.35, -0.6, 0.5);
    let axis = Point3::new(0.0, 0.0, 0.12) - camera;
    let object = visible_box(&mut rng, lo, hi, &camera, 0.001);
    let out = filter_scene(&object, &camera, &axis, None, &FilterParams::default());
    let face = out.rejected_planes[0];
    assert!(face.num_inliers as f64 > 0.2 * out.num_plane_search_points as f64);
    assert!(out.plane.is_none());
    let voxels = voxel_grid(&object, &VoxelGridParams::default()).len();
    assert!(out.object.len() as f64 > 0.99 * voxels as f64);
    // Points of all three visible faces: front (y = lo), top, and side.
    let count = |test: &dyn Fn(&Point3) -> bool| out.object.iter().filter(|p| test(p)).count();
    let front = count(&|p| (p.y - lo.y).abs() < 0.003 && p.z < hi.z - 0.01);
    let top = count(&|p| (p.z - hi.z).abs() < 0.003 && p.y > lo.y + 0.01);
    let side = count(&|p| (p.x.abs() - hi.x).abs() < 0.003 && p.y > lo.y + 0.01);
    assert!(
        front > 100 && top > 100 && side > 100,
        "front {front} top {top} side {side}"
    );
}

#[test]
fn a_thin_blade_lying_on_a_noisy_table_survives() {
    // A table-tennis blade: 9 mm thick, 15 × 25 cm, flat on a table with
    // σ = 1 mm noise on both.
    let mut rng = ChaCha8Rng::seed_from_u64(3);
    let (lo, hi) = (
        Point3::new(-0.075, -0.125, 0.0),
        Point3::new(0.075, 0.125, 0.009),
    );
    let (camera, axis) = camera_looking_at(&Point3::origin());
    let mut points = table(&mut rng, 1.2, 0.8, 0.001, &[(lo, hi)]);
    let blade = visible_box(&mut rng, lo, hi, &camera, 0.001);
    points.extend(&blade);
    let out = filter_scene(&points, &camera, &axis, None, &FilterParams::default());
    assert!(out.plane.is_some());
    let top: Vec<Point3> = blade.iter().filter(|p| p.z > 0.006).copied().collect();
    let top_voxels = voxel_grid(&top, &VoxelGridParams::default()).len();
    let kept_top = out
        .object
        .iter()
        .filter(|p| p.z > 0.006 && inside(p, &lo, &hi, 0.003))
        .count();
    assert!(
        kept_top as f64 > 0.9 * top_voxels as f64,
        "{kept_top} of {top_voxels} top voxels kept"
    );
}

#[test]
fn the_object_on_the_view_axis_is_chosen_not_the_wall_or_its_neighbour() {
    let mut rng = ChaCha8Rng::seed_from_u64(4);
    let a = (
        Point3::new(-0.03, -0.03, 0.0),
        Point3::new(0.03, 0.03, 0.18),
    );
    let b = (Point3::new(0.15, -0.05, 0.0), Point3::new(0.27, 0.05, 0.25));
    let (camera, axis) = camera_looking_at(&Point3::new(0.0, 0.0, 0.09));
    let mut points = table(&mut rng, 1.2, 0.8, 0.001, &[a, b]);
    let object = visible_box(&mut rng, a.0, a.1, &camera, 0.001);
    points.extend(&object);
    points.extend(visible_box(&mut rng, b.0, b.1, &camera, 0.001));
    // A wall 1 m wide, 0.6 m high at the back edge of the table.
    let wall = (Point3::new(-0.5, 0.4, 0.0), Point3::new(0.5, 0.41, 0.6));
    points.extend(visible_box(&mut rng, wall.0, wall.1, &camera, 0.001));
    // Default: the table and then the wall are removed as planes; the
    // table is reported as the object's support.
    let out = filter_scene(&points, &camera, &axis, None, &FilterParams::default());
    assert_eq!(out.removed_planes.len(), 2, "{:?}", out.stages);
    let support = out.plane.expect("a support").plane;
    assert!(
        support.normal.z > 0.999 && support.offset_m.abs() < 0.001,
        "{support:?}"
    );
    assert_eq!(out.clusters.len(), 2, "{:?}", out.stages);
    let chosen = &out.clusters[out.chosen_cluster.expect("a cluster")];
    assert!(
        chosen.centroid.x.abs() < 0.01 && chosen.centroid.y < 0.0,
        "{:?}",
        chosen.centroid
    );
    assert!(out.object.iter().all(|p| inside(p, &a.0, &a.1, 0.005)));

    // One plane only: the wall stays, as its own cluster, not merged with
    // the boxes; the view axis still picks box `a`, `Largest` the wall.
    let mut one_plane = FilterParams::default();
    one_plane.plane.max_planes = 1;
    let out = filter_scene(&points, &camera, &axis, None, &one_plane);
    assert_eq!(out.clusters.len(), 3, "{:?}", out.stages);
    assert!(out.object.iter().all(|p| inside(p, &a.0, &a.1, 0.005)));
    one_plane.cluster.selection = ClusterSelection::Largest;
    let out = filter_scene(&points, &camera, &axis, None, &one_plane);
    assert!(out.object.iter().all(|p| p.y > 0.395), "{:?}", out.stages);
}

#[test]
fn a_wall_without_a_table_is_kept_as_too_steep_in_both_orders() {
    // A wall 1 × 0.8 m (its front at y = 0.3) and a box standing 15 cm in front of it, no
    // table (the box's base is simply not seen): the wall is the dominant plane, but with
    // up known it is no support, so it stays, as its own cluster; the box is chosen.
    let mut rng = ChaCha8Rng::seed_from_u64(11);
    let (camera, axis) = camera_looking_at(&Point3::new(0.0, 0.0, 0.1));
    let wall = (Point3::new(-0.5, 0.3, -0.2), Point3::new(0.5, 0.31, 0.6));
    let mut points = visible_box(&mut rng, wall.0, wall.1, &camera, 0.001);
    let (lo, hi) = (Point3::new(-0.04, 0.1, 0.0), Point3::new(0.04, 0.15, 0.2));
    points.extend(visible_box(&mut rng, lo, hi, &camera, 0.001));
    for order in [FilterOrder::PlaneFirst, FilterOrder::Paper] {
        let params = FilterParams {
            order,
            ..FilterParams::default()
        };
        let out = filter_scene(&points, &camera, &axis, Some(&Vector3::z()), &params);
        assert!(out.removed_planes.is_empty(), "{order:?}: {:?}", out.stages);
        let kept = out.rejected_planes.first().expect("the wall is found");
        assert!(kept.plane.normal.y < -0.999, "{order:?}: {kept:?}");
        assert!(
            out.stages[if order == FilterOrder::Paper { 2 } else { 1 }]
                .detail
                .contains("too steep"),
            "{order:?}: {:?}",
            out.stages
        );
        assert!(out.plane.is_none());
        assert_eq!(out.clusters.len(), 2, "{order:?}: {:?}", out.stages);
        assert!(
            out.object.iter().all(|p| inside(p, &lo, &hi, 0.005)),
            "{order:?}: the box"
        );
        // Without up the wall passes the level test; it passes the support test too
        // (the box stands in front of it, nothing behind), so it is removed.
        let no_up = filter_scene(&points, &camera, &axis, None, &params);
        assert_eq!(
            no_up.removed_planes.len(),
            1,
            "{order:?}: {:?}",
            no_up.stages
        );
        assert!(no_up.object.iter().all(|p| inside(p, &lo, &hi, 0.005)));
    }
}

#[test]
fn the_fused_range_gate_and_voxel_grid_match_the_separate_stages() {
    let mut rng = ChaCha8Rng::seed_from_u64(9);
    let camera = Point3::new(0.0, -0.7, 0.6);
    let points: Vec<Point3> = (0..20_000)
        .map(|_| {
            Point3::new(
                rng.random_range(-2.0..2.0),
                rng.random_range(-2.0..2.0),
                rng.random_range(-0.5..1.5),
            )
        })
        .collect();
    let params = FilterParams {
        plane: PlaneParams {
            enabled: false,
            ..Default::default()
        },
        voxel: VoxelGridParams { voxel_size_m: 0.05 },
        ..Default::default()
    };
    let out = filter_scene(&points, &camera, &Vector3::z(), None, &params);
    let near = distance_filter(&points, &camera, &params.distance);
    assert!(near.len() > 1000 && near.len() < points.len());
    assert_eq!(out.stages[0].count, near.len());
    assert_eq!(out.remaining, voxel_grid(&near, &params.voxel));
}

#[test]
fn shuffled_input_gives_the_same_output() {
    let mut rng = ChaCha8Rng::seed_from_u64(5);
    let (lo, hi) = (
        Point3::new(-0.04, -0.04, 0.0),
        Point3::new(0.04, 0.04, 0.15),
    );
    let (camera, axis) = camera_looking_at(&Point3::new(0.0, 0.0, 0.07));
    let mut points = table(&mut rng, 0.8, 0.6, 0.001, &[(lo, hi)]);
    points.extend(visible_box(&mut rng, lo, hi, &camera, 0.001));
    let params = FilterParams::default();
    let reference = filter_scene(&points, &camera, &axis, None, &params);
    assert!(!reference.object.is_empty());
    points.shuffle(&mut rng);
    let shuffled = filter_scene(&points, &camera, &axis, None, &params);
    assert_eq!(shuffled.object, reference.object);
    assert_eq!(shuffled.plane, reference.plane);
    assert_eq!(shuffled.clusters, reference.clusters);
}

#[test]
fn degenerate_inputs_never_panic() {
    let camera = Point3::origin();
    let axis = Vector3::z();
    let params = FilterParams::default();
    let run = |points: &[Point3]| filter_scene(points, &camera, &axis, None, &params);
    assert!(run(&[]).object.is_empty());
    assert!(run(&[Point3::new(0.0, 0.0, 1.0)]).object.is_empty());
    assert!(
        run(&[Point3::new(0.0, 0.0, 1.0), Point3::new(0.0, 0.1, 1.0)])
            .object
            .is_empty()
    );
    // All collinear, 1 mm apart: no plane, one cluster (a line is an object).
    let line: Vec<Point3> = (0..500)
        .map(|i| Point3::new(-0.25 + i as f64 * 0.001, 0.0, 1.0))
        .collect();
    let out = run(&line);
    assert!(out.plane.is_none() && out.rejected_planes.is_empty());
    assert_eq!(out.object.len(), voxel_grid(&line, &params.voxel).len());
    // Only a plane: it is the table, nothing is left.
    let mut rng = ChaCha8Rng::seed_from_u64(6);
    let flat: Vec<Point3> = (0..20_000)
        .map(|_| {
            Point3::new(
                rng.random_range(-0.5..0.5),
                rng.random_range(-0.5..0.5),
                1.0 + gaussian(&mut rng, 0.001),
            )
        })
        .collect();
    let out = run(&flat);
    assert!(out.plane.is_some());
    assert!(out.object.is_empty() && out.chosen_cluster.is_none());
    // Duplicates: one voxel, below min_points.
    assert!(
        run(&vec![Point3::new(0.1, 0.1, 1.0); 10_000])
            .object
            .is_empty()
    );
    // Coordinates of 1e9 (outside the range gate, then with it off).
    let huge = [
        Point3::new(1e9, 1e9, 1e9),
        Point3::new(-1e9, 0.0, 1e9),
        Point3::new(0.0, 0.0, 1.0),
    ];
    assert!(run(&huge).object.is_empty());
    let open = FilterParams {
        distance: DistanceFilterParams {
            min_range_m: 0.0,
            max_range_m: f64::INFINITY,
        },
        plane: PlaneParams {
            enabled: false,
            ..Default::default()
        },
        cluster: ClusterParams {
            min_points: 1,
            ..Default::default()
        },
        ..Default::default()
    };
    let out = filter_scene(&huge, &camera, &axis, None, &open);
    assert_eq!(out.clusters.len(), 3);
    assert_eq!(out.object, vec![Point3::new(0.0, 0.0, 1.0)]);
}

#[test]
fn ten_million_points_filter_without_trouble() {
    // A dense scan of the box-on-table scene: 9.5 M table points, 0.5 M box.
    let mut rng = ChaCha8Rng::seed_from_u64(8);
    let (lo, hi) = (Point3::new(-0.04, -0.06, 0.0), Point3::new(0.04, 0.06, 0.2));
    let (camera, axis) = camera_looking_at(&Point3::new(0.0, 0.0, 0.1));
    let mut points = Vec::with_capacity(10_000_000);
    while points.len() < 9_500_000 {
        let p = Point3::new(
            rng.random_range(-0.6..0.6),
            rng.random_range(-0.4..0.4),
            gaussian(&mut rng, 0.001),
        );
        if !inside(&p, &lo, &hi, 0.0) {
            points.push(p);
        }
    }
    let object = visible_box(&mut rng, lo, hi, &camera, 0.001);
    while points.len() < 10_000_000 {
        points.extend(
            object
                .iter()
                .map(|p| p + Vector3::new(gaussian(&mut rng, 1e-4), 0.0, 0.0)),
        );
    }
    let out = filter_scene(&points, &camera, &axis, None, &FilterParams::default());
    // 5 mm voxels of a 1.2 × 0.8 m table: at most ~240 × 160 × 3 of them.
    assert!(out.stages[1].count < 120_000, "{:?}", out.stages);
    assert!(out.plane.is_some());
    assert!(!out.object.is_empty() && out.object.iter().all(|p| inside(p, &lo, &hi, 0.005)));
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 64, ..ProptestConfig::default() })]

    #[test]
    fn any_finite_input_stays_inside_its_bounding_box(
        raw in prop::collection::vec((-3.0..3.0f64, -3.0..3.0f64, -3.0..3.0f64), 0..400),
        scale in prop_oneof![Just(1.0), Just(0.01), Just(1e9)],
        voxel in prop_oneof![Just(0.0), Just(0.005), Just(0.2)],
        seed in 0u64..4,
        order in prop_oneof![Just(FilterOrder::Paper), Just(FilterOrder::PlaneFirst)],
    ) {
        let points: Vec<Point3> = raw.iter().map(|&(x, y, z)| Point3::new(x, y, z) * scale).collect();
        let params = FilterParams {
            order,
            distance: DistanceFilterParams { min_range_m: 0.0, max_range_m: f64::INFINITY },
            voxel: VoxelGridParams { voxel_size_m: voxel * scale },
            plane: PlaneParams { seed, ..Default::default() },
            cluster: ClusterParams { tolerance_m: 0.3 * scale, min_points: 1, ..Default::default() },
        };
        let out = filter_scene(&points, &Point3::origin(), &Vector3::z(), None, &params);
        if let Some((lo, hi)) = voxel::bounding_box(points.iter()) {
            for p in out.object.iter().chain(&out.remaining) {
                prop_assert!((0..3).all(|a| p[a] >= lo[a] && p[a] <= hi[a]), "{p:?} outside {lo:?}..{hi:?}");
            }
        } else {
            prop_assert!(out.object.is_empty());
        }
        prop_assert!(out.object.len() <= points.len());
    }
}

/// Step 1 on the real scans of `../shared/data/clouds`.
mod real;

#[test]
fn params_read_from_nested_tables_and_reject_unknown_keys() {
    let text = r#"
        [voxel]
        voxel_size_m = 0.004
        [plane]
        removal_margin_m = 0.003
        seed = 9
        [cluster]
        selection = "largest"
    "#;
    let params: FilterParams = toml::from_str(text).expect("valid config");
    assert_eq!(params.voxel.voxel_size_m, 0.004);
    assert_eq!(params.plane.removal_margin_m, 0.003);
    assert_eq!(params.plane.seed, 9);
    assert_eq!(
        params.plane.distance_threshold_m,
        PlaneParams::default().distance_threshold_m
    );
    assert_eq!(params.cluster.selection, ClusterSelection::Largest);
    assert_eq!(params.distance, DistanceFilterParams::default());
    let round_trip: FilterParams =
        toml::from_str(&toml::to_string(&params).expect("serialises")).expect("parses");
    assert_eq!(round_trip, params);
    assert!(toml::from_str::<FilterParams>("[plane]\nmargin_m = 0.003\n").is_err());
    assert!(toml::from_str::<FilterParams>("[cluster]\nselection = \"nearest\"\n").is_err());
    // The order: the default is not written out, the paper's is, and both read back.
    assert_eq!(params.order, FilterOrder::PlaneFirst);
    assert!(
        !toml::to_string(&params)
            .expect("serialises")
            .contains("order")
    );
    let paper: FilterParams = toml::from_str("order = \"paper\"\n").expect("valid config");
    assert_eq!(paper.order, FilterOrder::Paper);
    let text = toml::to_string(&paper).expect("serialises");
    assert_eq!(
        toml::from_str::<FilterParams>(&text).expect("parses"),
        paper
    );
    assert!(toml::from_str::<FilterParams>("order = \"voxel_last\"\n").is_err());
}
