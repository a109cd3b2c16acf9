//! Synthetic single-view table scenes for `benches/plan_scene.rs` (README
//! "Speed"): a 1.2 × 0.8 m table top (z = 0, world frame, metres) with one object at the
//! origin, the whole cloud about 200 000 points, the object scaled so that
//! about 1 358 / 7 059 / 9 801 / 11 214 / 19 583 of its points survive
//! [`filter_scene`] (the sizes of the paper's Table IV).
//!
//! Table points hidden behind the object (their ray to the camera crosses the
//! object's bounding solid) are dropped, as a single view would.

#![allow(dead_code)]

use pcagrasp::cloud::Cloud;
use pcagrasp::cloud::filter::{FilterParams, filter_scene};
use pcagrasp::cloud::synthetic::{bottle_profile, box_view, revolved_view, table_patch};
use pcagrasp::geom::{Isometry3, Point3, Vector3};
use pcagrasp::planner::PlannerParams;

/// Raw points of the whole scene (table + object).
pub const SCENE_POINTS: usize = 200_000;
/// Raw sample spacing on the object, metres (a Kinect pixel at ~0.6 m).
const OBJECT_SPACING_M: f64 = 0.001;
/// Depth noise σ, metres.
const NOISE_M: f64 = 0.0005;
/// Voxel edge of the benches' filtering, metres.
///
/// Not the 5 mm default: at 5 mm a hand-sized object keeps only ~1 500
/// voxels, and 19 583 would need a half-square-metre object wider than the
/// gripper. The paper's Table IV objects are hand-sized Kinect views at about
/// 1–2 mm spacing, so the benches filter at 2 mm, which also makes the
/// filter's later stages work on ~5× more points than the default would.
pub const VOXEL_M: f64 = 0.002;

/// The filter parameters of the benches: the defaults with [`VOXEL_M`].
pub fn filter_params() -> FilterParams {
    let mut p = FilterParams::default();
    p.voxel.voxel_size_m = VOXEL_M;
    p
}

/// One benchmark scene.
pub struct Scene {
    /// Name with the target object size.
    pub name: &'static str,
    /// Target object points after filtering (Table IV).
    pub target: usize,
    /// World-frame points, table then object.
    pub points: Vec<Point3>,
    /// Camera centre, world frame.
    pub camera: Point3,
    /// Optical axis (camera → object centre).
    pub view_axis: Vector3,
    /// Uniform scale applied to the object's nominal size.
    pub scale: f64,
}

#[derive(Clone, Copy)]
enum Shape {
    Box([f64; 3]),
    Revolved(&'static [(f64, f64)]),
}

const VASE: [(f64, f64); 5] = [
    (0.0, 0.04),
    (0.08, 0.055),
    (0.18, 0.035),
    (0.26, 0.03),
    (0.30, 0.038),
];

fn bottle() -> &'static [(f64, f64)] {
    Box::leak(bottle_profile().into_boxed_slice())
}

fn object_points(shape: Shape, scale: f64, camera: &Point3, seed: u64) -> Vec<Point3> {
    match shape {
        Shape::Box(s) => box_view(
            s.map(|v| v * scale),
            camera,
            OBJECT_SPACING_M,
            NOISE_M,
            seed,
        ),
        Shape::Revolved(p) => {
            let scaled: Vec<(f64, f64)> = p.iter().map(|&(z, r)| (z * scale, r * scale)).collect();
            revolved_view(&scaled, camera, OBJECT_SPACING_M, NOISE_M, seed)
        }
    }
}

/// Does the segment from table point `p` to `camera` cross the object's
/// bounding solid (a box, or a cylinder of the profile's largest radius)?
fn hidden(shape: Shape, scale: f64, p: &Point3, camera: &Point3) -> bool {
    let (half, height, round) = match shape {
        Shape::Box(s) => (
            [s[0] * scale / 2.0, s[1] * scale / 2.0],
            s[2] * scale,
            false,
        ),
        Shape::Revolved(prof) => {
            let r = prof.iter().map(|&(_, r)| r).fold(0.0, f64::max) * scale;
            ([r, r], prof.last().expect("profile").0 * scale, true)
        }
    };
    // March the segment; 64 steps is plenty for a mm-level shadow edge.
    let d = camera - p;
    (0..=64).any(|i| {
        let q = p + d * (i as f64 / 64.0);
        if q.z > height {
            return false;
        }
        if round {
            q.x * q.x + q.y * q.y <= half[0] * half[0]
        } else {
            q.x.abs() <= half[0] && q.y.abs() <= half[1]
        }
    })
}

fn build(shape: Shape, scale: f64, camera: &Point3, seed: u64) -> Vec<Point3> {
    let object = object_points(shape, scale, camera, seed);
    let table_count = SCENE_POINTS.saturating_sub(object.len()).max(1000);
    // 1.2 × 0.8 m = 0.96 m² on a square grid, cut from a 1.2 m square patch.
    let spacing = (0.96 / table_count as f64).sqrt();
    let mut points: Vec<Point3> = table_patch(1.2, spacing, NOISE_M, seed + 100)
        .into_iter()
        .filter(|p| p.y.abs() <= 0.4 && !hidden(shape, scale, p, camera))
        .collect();
    points.extend(object);
    points
}

fn object_count(
    points: &[Point3],
    camera: &Point3,
    axis: &Vector3,
    params: &FilterParams,
) -> usize {
    filter_scene(points, camera, axis, Some(&Vector3::z()), params)
        .object
        .len()
}

impl Scene {
    /// The sensor pose: camera +Z along the view axis.
    pub fn world_from_camera(&self) -> Isometry3 {
        Isometry3::face_towards(
            &self.camera,
            &(self.camera + self.view_axis),
            &-Vector3::z(),
        )
    }

    /// The scene as a world-frame cloud seen from [`Scene::world_from_camera`].
    pub fn cloud(&self) -> Cloud {
        Cloud::in_world(self.points.clone(), self.world_from_camera())
    }
}

/// The planner parameters of the benches: the defaults with
/// [`filter_params`].
pub fn planner_params() -> PlannerParams {
    PlannerParams {
        filter: filter_params(),
        ..PlannerParams::default()
    }
}

/// The five scenes, each object scaled (bisection) to its Table IV size.
pub fn scenes(params: &FilterParams) -> Vec<Scene> {
    let side = Point3::new(0.6, 0.1, 0.45);
    let front = Point3::new(0.03, -0.65, 0.45);
    let specs: [(&'static str, usize, Shape, Point3); 5] = [
        (
            "table_tennis_bat_1358",
            1358,
            Shape::Box([0.02, 0.15, 0.26]),
            front,
        ),
        (
            "shampoo_bottle_7059",
            7059,
            Shape::Box([0.07, 0.04, 0.20]),
            front,
        ),
        ("spray_bottle_9801", 9801, Shape::Revolved(bottle()), side),
        (
            "oatmeal_box_11214",
            11214,
            Shape::Box([0.08, 0.05, 0.19]),
            front,
        ),
        ("vase_19583", 19583, Shape::Revolved(&VASE), side),
    ];
    specs
        .iter()
        .enumerate()
        .map(|(i, &(name, target, shape, camera))| {
            let seed = i as u64 + 1;
            let axis_for = |scale: f64| {
                let h = match shape {
                    Shape::Box(s) => s[2],
                    Shape::Revolved(p) => p.last().expect("profile").0,
                };
                Point3::new(0.0, 0.0, h * scale / 2.0) - camera
            };
            let count = |scale: f64| {
                let pts = build(shape, scale, &camera, seed);
                object_count(&pts, &camera, &axis_for(scale), params)
            };
            // Object points grow with scale²: bisect on the scale.
            let (mut lo, mut hi) = (0.2, 4.0);
            for _ in 0..18 {
                let mid = 0.5 * (lo + hi);
                if count(mid) < target {
                    lo = mid;
                } else {
                    hi = mid;
                }
            }
            let scale = 0.5 * (lo + hi);
            Scene {
                name,
                target,
                points: build(shape, scale, &camera, seed),
                camera,
                view_axis: axis_for(scale),
                scale,
            }
        })
        .collect()
}
