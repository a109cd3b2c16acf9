//! Stage boundary objects → sensor → cloud: simulated depth cameras against analytic surfaces
//! (noise, rigs and determinism are in `tests/sensor_noise_and_rigs.rs`).

use std::collections::HashMap;

use pcagrasp::geom::{Isometry3, Point3, Vector3};
use pcagrasp::objects::SurfacePart;
use pcagrasp::sensor::{
    DepthCamera, Intrinsics, NoiseModel, RayScene, Scene, SurfaceId, render_depth,
    viewpoint_on_sphere,
};

mod sensor_scene;
use sensor_scene::*;

#[test]
fn noiseless_points_lie_on_surfaces_and_face_the_camera() -> Result<(), Box<dyn std::error::Error>>
{
    let scene = RayScene::new(&two_object_scene())?;
    for eye in viewpoints() {
        let cam = DepthCamera::look_at(eye, Point3::new(0.0, 0.07, 0.1), Intrinsics::default())?;
        let cloud = scene
            .render_depth(&cam, &NoiseModel::None, 0)?
            .to_cloud(&cam)?;
        let mut counts: HashMap<&str, usize> = HashMap::new();
        for p in cloud.points_in_world() {
            let what = check_on_surface_facing(&p, &eye)?;
            *counts.entry(what[0]).or_default() += 1;
        }
        eprintln!("camera at {eye:?}: {counts:?}");
        assert!(counts.get("box").copied().unwrap_or(0) > 1000);
        assert!(counts.get("cylinder").copied().unwrap_or(0) > 500);
        assert!(counts.get("table").copied().unwrap_or(0) > 1000);
    }
    Ok(())
}

/// Every ray hit reported by the scene has a normal facing the ray origin, and the hit point
/// is where the cloud puts it.
#[test]
fn ray_hits_face_the_camera() -> Result<(), Box<dyn std::error::Error>> {
    let scene = RayScene::new(&two_object_scene())?;
    let eye = viewpoints()[0];
    let cam = DepthCamera::look_at(eye, Point3::new(0.0, 0.07, 0.1), Intrinsics::default())?;
    let k = cam.intrinsics;
    let mut num_hits = 0;
    for v in (0..k.height).step_by(3) {
        for u in (0..k.width).step_by(3) {
            let d = cam.world_from_camera.rotation * k.pixel_direction(u as f64, v as f64);
            if let Some(hit) = scene.cast(&eye, &d, 10.0) {
                num_hits += 1;
                assert!(
                    hit.normal_in_world.dot(&(eye - hit.point_in_world)) > 0.0,
                    "{hit:?}"
                );
                let what = check_on_surface_facing(&hit.point_in_world, &eye)?;
                let expected = match hit.surface {
                    SurfaceId::Table => "table",
                    SurfaceId::Object { object: 0, .. } => "box",
                    SurfaceId::Object { .. } => "cylinder",
                };
                assert!(what.contains(&expected), "{hit:?} is on {what:?}");
            }
        }
    }
    assert!(num_hits > 10_000);
    Ok(())
}

/// A mesh object (icosphere) is hit on its triangles: each point lies in the plane of a
/// triangle, inside it, whose outward normal faces the camera.
#[test]
fn mesh_points_lie_on_front_triangles() -> Result<(), Box<dyn std::error::Error>> {
    let (vertices, triangles) = icosphere(0.05, 2);
    let centre = Vector3::new(0.0, 0.0, 0.05);
    let vertices: Vec<Point3> = vertices.iter().map(|v| v + centre).collect();
    let mesh = model(
        "icosphere",
        SurfacePart::Mesh {
            vertices: vertices.clone(),
            triangles: triangles.clone(),
        },
    );
    let scene = Scene {
        table: None,
        objects: vec![(Isometry3::translation(0.1, -0.05, 0.0), mesh)],
    };
    let eye = Point3::new(0.6, 0.3, 0.4);
    let cam = DepthCamera::look_at(eye, Point3::new(0.1, -0.05, 0.05), Intrinsics::default())?;
    let cloud = render_depth(&scene, &cam, &NoiseModel::None, 0)?.to_cloud(&cam)?;
    assert!(cloud.len() > 3000, "{} points", cloud.len());
    let world: Vec<Point3> = vertices
        .iter()
        .map(|v| Point3::new(v.x + 0.1, v.y - 0.05, v.z))
        .collect();
    for p in cloud.points_in_world() {
        let on_front_triangle = triangles.iter().any(|t| {
            let (a, b, c) = (
                world[t[0] as usize],
                world[t[1] as usize],
                world[t[2] as usize],
            );
            let n = (b - a).cross(&(c - a)).normalize();
            let dist = n.dot(&(p - a));
            if dist.abs() > 1e-4 || n.dot(&(eye - p)) <= 0.0 {
                return false;
            }
            let inside = |x: Point3, y: Point3| n.dot(&(y - x).cross(&(p - x))) >= -1e-7;
            inside(a, b) && inside(b, c) && inside(c, a)
        });
        assert!(on_front_triangle, "{p:?} lies on no front triangle");
    }
    Ok(())
}

/// Icosphere of `radius`, `levels` subdivisions, outward counter-clockwise triangles.
fn icosphere(radius: f64, levels: usize) -> (Vec<Point3>, Vec<[u32; 3]>) {
    let g = (1.0 + 5f64.sqrt()) / 2.0;
    let mut v: Vec<Vector3> = [
        [-1.0, g, 0.0],
        [1.0, g, 0.0],
        [-1.0, -g, 0.0],
        [1.0, -g, 0.0],
        [0.0, -1.0, g],
        [0.0, 1.0, g],
        [0.0, -1.0, -g],
        [0.0, 1.0, -g],
        [g, 0.0, -1.0],
        [g, 0.0, 1.0],
        [-g, 0.0, -1.0],
        [-g, 0.0, 1.0],
    ]
    .iter()
    .map(|c| Vector3::from(*c).normalize())
    .collect();
    let mut f: Vec<[u32; 3]> = vec![
        [0, 11, 5],
        [0, 5, 1],
        [0, 1, 7],
        [0, 7, 10],
        [0, 10, 11],
        [1, 5, 9],
        [5, 11, 4],
        [11, 10, 2],
        [10, 7, 6],
        [7, 1, 8],
        [3, 9, 4],
        [3, 4, 2],
        [3, 2, 6],
        [3, 6, 8],
        [3, 8, 9],
        [4, 9, 5],
        [2, 4, 11],
        [6, 2, 10],
        [8, 6, 7],
        [9, 8, 1],
    ];
    for _ in 0..levels {
        let mut mid: HashMap<(u32, u32), u32> = HashMap::new();
        let mut next = Vec::new();
        let mut midpoint = |a: u32, b: u32, v: &mut Vec<Vector3>| {
            *mid.entry((a.min(b), a.max(b))).or_insert_with(|| {
                v.push(((v[a as usize] + v[b as usize]) / 2.0).normalize());
                (v.len() - 1) as u32
            })
        };
        for [a, b, c] in f {
            let ab = midpoint(a, b, &mut v);
            let bc = midpoint(b, c, &mut v);
            let ca = midpoint(c, a, &mut v);
            next.extend([[a, ab, ca], [b, bc, ab], [c, ca, bc], [ab, bc, ca]]);
        }
        f = next;
    }
    (v.iter().map(|c| Point3::from(c * radius)).collect(), f)
}

/// A box face seen head-on covers the analytic number of pixels.
#[test]
fn box_face_head_on_pixel_count() -> Result<(), Box<dyn std::error::Error>> {
    // A box whose +X face is 0.3 m × 0.3 m (about 244 px square at 0.7 m, so that the
    // pixel-lattice count and the projected area agree within 1 %).
    const HALF: [f64; 3] = [0.05, 0.15, 0.15];
    let big_box = model(
        "big box",
        SurfacePart::Cuboid {
            body_from_part: Isometry3::translation(0.0, 0.0, HALF[2]),
            half_extents: Vector3::from(HALF),
        },
    );
    let scene = Scene {
        table: None,
        objects: vec![(Isometry3::identity(), big_box)],
    };
    let k = Intrinsics::default();
    // Camera on the +X side looking at the box's +X face (0.06 wide in y, 0.2 high in z).
    let face_depth_m = 0.7;
    let eye = Point3::new(HALF[0] + face_depth_m, 0.0, HALF[2]);
    let cam = DepthCamera::look_at(eye, Point3::new(0.0, 0.0, HALF[2]), k)?;
    let img = render_depth(&scene, &cam, &NoiseModel::None, 0)?;
    let on_face = img
        .depth_m
        .iter()
        .filter(|d| (f64::from(**d) - face_depth_m).abs() < 1e-4)
        .count();
    // Pixel centres inside the projected rectangle: |u − cx| ≤ fx W / 2D, |v − cy| ≤ fy H / 2D.
    let half_u = k.fx * HALF[1] / face_depth_m;
    let half_v = k.fy * HALF[2] / face_depth_m;
    let area = (2.0 * half_u) * (2.0 * half_v);
    let lattice =
        |c: f64, half: f64, n: u32| (0..n).filter(|&i| (f64::from(i) - c).abs() <= half).count();
    let exact = lattice(k.cx, half_u, k.width) * lattice(k.cy, half_v, k.height);
    eprintln!("box face: {on_face} pixels, lattice count {exact}, area {area:.1} px²");
    assert_eq!(on_face, exact);
    assert!((on_face as f64 - area).abs() / area < 0.01);
    // Nothing else is hit (no table): every return is on the face.
    assert_eq!(img.num_valid(), on_face);
    Ok(())
}

/// The cylinder rim is exact: on a close-up of the rim, each pixel hits or misses exactly as
/// an independent interval test says, at the same depth (parry's own cylinder ray cast gets
/// this wrong: notes/rapier-0.36.md, pitfall 5).
#[test]
fn cylinder_rim_is_exact() -> Result<(), Box<dyn std::error::Error>> {
    let scene = Scene {
        table: None,
        objects: vec![(Isometry3::identity(), cylinder_model())],
    };
    // Look at the far rim of the top cap, slightly from above, zoomed in.
    let rim = Point3::new(-CYL_R, 0.0, 2.0 * CYL_HH);
    let eye = Point3::new(0.5, 0.0, 2.0 * CYL_HH + 0.03);
    let k = Intrinsics {
        width: 160,
        height: 120,
        fx: 4000.0,
        fy: 4000.0,
        cx: 79.5,
        cy: 59.5,
    };
    let cam = DepthCamera::look_at(eye, rim, k)?;
    let img = render_depth(&scene, &cam, &NoiseModel::None, 0)?;
    let centre = Vector3::new(0.0, 0.0, CYL_HH);
    let (mut hits, mut misses, mut ambiguous) = (0, 0, 0);
    for v in 0..k.height {
        for u in 0..k.width {
            let d = cam.world_from_camera.rotation * k.pixel_direction(f64::from(u), f64::from(v));
            let o = eye - centre;
            // Interval where the ray is inside the infinite cylinder...
            let a = d.x * d.x + d.y * d.y;
            let b = o.x * d.x + o.y * d.y;
            let c = o.x * o.x + o.y * o.y - CYL_R * CYL_R;
            let disc = b * b - a * c;
            // ...and inside the slab |z| ≤ h.
            let (z0, z1) = ((-CYL_HH - o.z) / d.z, (CYL_HH - o.z) / d.z);
            let (s0, s1) = (z0.min(z1), z0.max(z1));
            let got = img.get(u, v).ok_or("pixel")?;
            if disc < 0.0 {
                assert!(got.is_nan(), "pixel ({u}, {v}) should miss");
                misses += 1;
                continue;
            }
            let (r0, r1) = ((-b - disc.sqrt()) / a, (-b + disc.sqrt()) / a);
            let (enter, exit) = (r0.max(s0), r1.min(s1));
            // Margin: how far (metres along the ray) the decision is from flipping.
            if (exit - enter).abs() < 1e-9 {
                ambiguous += 1;
                continue;
            }
            if enter < exit {
                hits += 1;
                assert!(
                    (f64::from(got) - enter).abs() < 1e-4,
                    "pixel ({u}, {v}): {got} vs {enter}"
                );
            } else {
                misses += 1;
                assert!(got.is_nan(), "pixel ({u}, {v}) should miss, got {got}");
            }
        }
    }
    eprintln!("rim close-up: {hits} hits, {misses} misses, {ambiguous} ambiguous");
    assert!(hits > 2000 && misses > 2000);
    Ok(())
}

mod moved_objects {
    use super::*;
    use proptest::prelude::*;

    proptest! {
        #![proptest_config(ProptestConfig { cases: 48, ..ProptestConfig::default() })]
        /// Ray hits on a box and a cylinder placed at a random pose lie on their moved
        /// surfaces (within 1 µm), with normals facing the ray origin.
        #[test]
        fn hits_lie_on_moved_surfaces(
            tx in -0.3..0.3f64, ty in -0.3..0.3f64, tz in 0.0..0.3f64,
            rx in -3.0..3.0f64, ry in -3.0..3.0f64, rz in -3.0..3.0f64,
            az in 0.0..std::f64::consts::TAU, el in -1.2..1.2f64,
        ) {
            let world_from_body = Isometry3::new(Vector3::new(tx, ty, tz), Vector3::new(rx, ry, rz));
            let scene = Scene {
                table: None,
                objects: vec![(world_from_body, box_model()), (world_from_body, cylinder_model())],
            };
            let rs = RayScene::new(&scene).map_err(|e| TestCaseError::fail(e.to_string()))?;
            let target = world_from_body * Point3::new(0.0, 0.0, 0.1);
            let eye = viewpoint_on_sphere(target, 0.7, az, el);
            let cam = DepthCamera::look_at(eye, target, Intrinsics { width: 64, height: 48, fx: 57.0, fy: 57.0, cx: 31.5, cy: 23.5 })
                .map_err(|e| TestCaseError::fail(e.to_string()))?;
            let k = cam.intrinsics;
            let mut hits = 0;
            for v in 0..k.height {
                for u in 0..k.width {
                    let d = cam.world_from_camera.rotation * k.pixel_direction(f64::from(u), f64::from(v));
                    let Some(hit) = rs.cast(&eye, &d, 10.0) else { continue };
                    hits += 1;
                    let p_body = world_from_body.inverse() * hit.point_in_world;
                    let dist = match hit.surface {
                        SurfaceId::Object { object: 0, .. } => box_surface(&box_local(&p_body), &Vector3::from(BOX_HALF)).0,
                        _ => cylinder_surface(&(p_body.coords - Vector3::new(0.0, 0.0, CYL_HH)), CYL_R, CYL_HH).0,
                    };
                    prop_assert!(dist < 1e-6, "{hit:?}: {dist} m off the surface");
                    prop_assert!(hit.normal_in_world.dot(&(eye - hit.point_in_world)) > 0.0);
                }
            }
            prop_assert!(hits > 0);
        }
    }
}
