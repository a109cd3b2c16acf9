//! Stage boundary objects → sensor → cloud: simulated depth cameras against analytic surfaces.

use std::collections::HashMap;

use pcagrasp::Cloud;
use pcagrasp::geom::{Isometry3, Point3, Vector3};
use pcagrasp::objects::{ObjectModel, SurfacePart};
use pcagrasp::sensor::{
    DepthCamera, DualRig, HeadCameraParams, Intrinsics, NoiseModel, NoiseParams, RayScene, Scene,
    SurfaceId, TABLE_THICKNESS_M, Table, render_depth, viewpoint_on_sphere,
};

const BOX_HALF: [f64; 3] = [0.05, 0.03, 0.1];
const CYL_R: f64 = 0.0325;
const CYL_HH: f64 = 0.105;
/// Where the cylinder object stands in the two-object scene.
const CYL_AT: [f64; 3] = [0.0, 0.15, 0.0];

fn model(name: &str, part: SurfacePart) -> ObjectModel {
    ObjectModel {
        name: name.into(),
        surface: vec![part],
        convex_parts: vec![],
        mass_kg: 0.2,
        friction: 0.6,
    }
}

fn box_model() -> ObjectModel {
    model(
        "box",
        SurfacePart::Cuboid {
            body_from_part: Isometry3::translation(0.0, 0.0, BOX_HALF[2]),
            half_extents: Vector3::from(BOX_HALF),
        },
    )
}

fn cylinder_model() -> ObjectModel {
    model(
        "cylinder",
        SurfacePart::Cylinder {
            body_from_part: Isometry3::translation(0.0, 0.0, CYL_HH),
            radius: CYL_R,
            half_height: CYL_HH,
        },
    )
}

/// Table, a box at the origin and a cylinder at `CYL_AT`.
fn two_object_scene() -> Scene {
    Scene {
        table: Some(Table::default()),
        objects: vec![
            (Isometry3::identity(), box_model()),
            (
                Isometry3::translation(CYL_AT[0], CYL_AT[1], CYL_AT[2]),
                cylinder_model(),
            ),
        ],
    }
}

/// Box in world: centre and half extents (axis aligned).
fn box_local(p: &Point3) -> Vector3 {
    p.coords - Vector3::new(0.0, 0.0, BOX_HALF[2])
}

/// Unsigned distance to an axis-aligned box surface, and the outward normal of the nearest
/// face with a flag telling if that face is unambiguous (> 0.5 mm from any other face).
fn box_surface(q: &Vector3, h: &Vector3) -> (f64, Vector3, bool) {
    let gaps: Vec<f64> = (0..3).map(|i| q[i].abs() - h[i]).collect();
    let outside = Vector3::from_fn(|i, _| gaps[i].max(0.0));
    let dist = if outside.norm() > 0.0 {
        outside.norm()
    } else {
        -gaps.iter().cloned().fold(f64::NEG_INFINITY, f64::max)
    };
    let mut order = [0usize, 1, 2];
    order.sort_by(|&a, &b| gaps[b].total_cmp(&gaps[a]));
    let i = order[0];
    let mut n = Vector3::zeros();
    n[i] = q[i].signum();
    (dist, n, gaps[i] - gaps[order[1]] > 5e-4)
}

/// Same for a Z-axis cylinder centred at the origin.
fn cylinder_surface(q: &Vector3, r: f64, hh: f64) -> (f64, Vector3, bool) {
    let rho = (q.x * q.x + q.y * q.y).sqrt();
    let (gr, gz) = (rho - r, q.z.abs() - hh);
    let dist = if gr > 0.0 || gz > 0.0 {
        (gr.max(0.0).powi(2) + gz.max(0.0).powi(2)).sqrt()
    } else {
        -(gr.max(gz))
    };
    let n = if gz > gr {
        Vector3::new(0.0, 0.0, q.z.signum())
    } else {
        Vector3::new(q.x / rho, q.y / rho, 0.0)
    };
    (dist, n, (gz - gr).abs() > 5e-4)
}

/// The analytic surfaces of `two_object_scene` a world point lies on (within `tol`), each
/// with its outward normal there and whether that normal is unambiguous (away from edges).
fn surfaces_at(p: &Point3, tol: f64) -> Vec<(&'static str, Vector3, bool)> {
    let mut found = Vec::new();
    let (db, nb, ub) = box_surface(&box_local(p), &Vector3::from(BOX_HALF));
    if db < tol {
        found.push(("box", nb, ub));
    }
    let q = p.coords - Vector3::new(CYL_AT[0], CYL_AT[1], CYL_AT[2] + CYL_HH);
    let (dc, nc, uc) = cylinder_surface(&q, CYL_R, CYL_HH);
    if dc < tol {
        found.push(("cylinder", nc, uc));
    }
    // The table box: top at z = 0, footprint 1.2 × 0.8, TABLE_THICKNESS_M thick.
    let half_t = TABLE_THICKNESS_M / 2.0;
    let (dt, nt, ut) = box_surface(
        &(p.coords + Vector3::new(0.0, 0.0, half_t)),
        &Vector3::new(0.6, 0.4, half_t),
    );
    if dt < tol {
        found.push(("table", nt, ut));
    }
    found
}

/// Checks `p` lies on an analytic surface and, unless it sits on an edge, that the surface
/// faces `eye`; returns the surface names.
fn check_on_surface_facing(p: &Point3, eye: &Point3) -> Result<Vec<&'static str>, String> {
    let found = surfaces_at(p, 1e-4);
    if found.is_empty() {
        return Err(format!("{p:?} (camera at {eye:?}) is on no surface"));
    }
    let facing = found
        .iter()
        .any(|(_, n, unambiguous)| !unambiguous || n.dot(&(eye - p)) > 0.0);
    if !facing {
        return Err(format!(
            "{p:?} on {found:?} faces away from the camera at {eye:?}"
        ));
    }
    Ok(found.iter().map(|f| f.0).collect())
}

fn viewpoints() -> Vec<Point3> {
    let target = Point3::new(0.0, 0.07, 0.1);
    vec![
        viewpoint_on_sphere(target, 0.6, 0.3, 0.5),
        viewpoint_on_sphere(target, 0.8, 2.0, 0.9),
        viewpoint_on_sphere(target, 0.5, -1.2, 0.2),
        viewpoint_on_sphere(target, 1.2, 3.5, 1.2),
    ]
}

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

/// Fraction of `samples` within `radius_m` of some point of `points` (hash grid).
fn coverage(samples: &[Point3], points: &[Point3], radius_m: f64) -> f64 {
    let key = |p: &Point3| {
        (
            (p.x / radius_m).floor() as i64,
            (p.y / radius_m).floor() as i64,
            (p.z / radius_m).floor() as i64,
        )
    };
    let mut grid: HashMap<(i64, i64, i64), Vec<Point3>> = HashMap::new();
    for p in points {
        grid.entry(key(p)).or_default().push(*p);
    }
    let covered = samples
        .iter()
        .filter(|s| {
            let (i, j, k) = key(s);
            (-1..=1).any(|di| {
                (-1..=1).any(|dj| {
                    (-1..=1).any(|dk| {
                        grid.get(&(i + di, j + dj, k + dk))
                            .is_some_and(|c| c.iter().any(|p| (p - *s).norm() <= radius_m))
                    })
                })
            })
        })
        .count();
    covered as f64 / samples.len() as f64
}

/// The dual rig (paper Sec. V) sees more of the object than either camera alone.
#[test]
fn dual_rig_covers_more_than_each_camera() -> Result<(), Box<dyn std::error::Error>> {
    let scene = Scene::table_and_object(cylinder_model());
    let ray_scene = RayScene::new(&scene)?;
    let target = Point3::new(0.0, 0.0, CYL_HH);
    let hand_eye = viewpoint_on_sphere(target, 0.5, 0.6, 0.3);
    let rig = DualRig::looking_at(
        &HeadCameraParams::default(),
        hand_eye,
        target,
        Intrinsics::default(),
    )?;
    let scan = rig.scan(&ray_scene, &NoiseModel::None, 1)?;
    assert_eq!(scan.fused_in_world.len(), scan.head.len() + scan.hand.len());
    assert_eq!(
        scan.fused_in_world.world_from_camera,
        Some(rig.hand.world_from_camera)
    );
    // Fine sample of the visible-in-principle surface: side and top cap, 2 mm spacing.
    let step = 0.002;
    let mut samples = Vec::new();
    let n_around = (std::f64::consts::TAU * CYL_R / step).round() as usize;
    let n_up = (2.0 * CYL_HH / step).round() as usize;
    for i in 0..n_around {
        let a = i as f64 * std::f64::consts::TAU / n_around as f64;
        for j in 0..=n_up {
            samples.push(Point3::new(
                CYL_R * a.cos(),
                CYL_R * a.sin(),
                j as f64 * step,
            ));
        }
    }
    let n_cap = (CYL_R / step) as i64;
    for i in -n_cap..=n_cap {
        for j in -n_cap..=n_cap {
            let (x, y) = (i as f64 * step, j as f64 * step);
            if x * x + y * y < CYL_R * CYL_R {
                samples.push(Point3::new(x, y, 2.0 * CYL_HH));
            }
        }
    }
    let object_points = |c: &Cloud| -> Vec<Point3> {
        c.points_in_world()
            .into_iter()
            .filter(|p| {
                let q = p.coords - Vector3::new(0.0, 0.0, CYL_HH);
                cylinder_surface(&q, CYL_R, CYL_HH).0 < 1e-4
            })
            .collect()
    };
    let (head_pts, hand_pts) = (object_points(&scan.head), object_points(&scan.hand));
    let fused_pts = object_points(&scan.fused_in_world);
    assert_eq!(fused_pts.len(), head_pts.len() + hand_pts.len());
    eprintln!(
        "object points: head {}, hand {}, fused {}",
        head_pts.len(),
        hand_pts.len(),
        fused_pts.len()
    );
    let head = coverage(&samples, &head_pts, 0.003);
    let hand = coverage(&samples, &hand_pts, 0.003);
    let fused = coverage(&samples, &fused_pts, 0.003);
    eprintln!(
        "coverage (cylinder r 32.5 mm, h 210 mm, {} samples, 3 mm): head {:.1} %, hand {:.1} %, fused {:.1} %",
        samples.len(),
        100.0 * head,
        100.0 * hand,
        100.0 * fused
    );
    assert!(
        fused > head.max(hand) + 0.1,
        "head {head}, hand {hand}, fused {fused}"
    );
    assert!(head > 0.2 && hand > 0.2);
    Ok(())
}

/// The same seed gives the same noisy image whatever the thread count; another seed does not.
#[test]
fn same_seed_same_cloud_one_or_many_threads() -> Result<(), Box<dyn std::error::Error>> {
    let scene = RayScene::new(&two_object_scene())?;
    let cam = DepthCamera::look_at(
        viewpoints()[0],
        Point3::new(0.0, 0.07, 0.1),
        Intrinsics::default(),
    )?;
    let noise = NoiseModel::kinect();
    let render = |threads: usize, seed: u64| -> Result<Vec<u32>, Box<dyn std::error::Error>> {
        let pool = rayon::ThreadPoolBuilder::new()
            .num_threads(threads)
            .build()?;
        let img = pool.install(|| scene.render_depth(&cam, &noise, seed))?;
        Ok(img.depth_m.iter().map(|d| d.to_bits()).collect())
    };
    let one = render(1, 42)?;
    let many = render(4, 42)?;
    assert!(one == many, "1 thread and 4 threads differ");
    assert!(one != render(4, 43)?, "seeds 42 and 43 give the same image");
    // The cloud is the image back-projected: a scene built again from its parts (the
    // `render_depth` function builds its own BVH) gives the same cloud, with one point per
    // valid pixel at that pixel's depth (camera-frame z), in row-major order.
    let img = scene.render_depth(&cam, &noise, 42)?;
    let cloud = img.to_cloud(&cam)?;
    assert_eq!(
        cloud,
        render_depth(&two_object_scene(), &cam, &noise, 42)?.to_cloud(&cam)?
    );
    let depths: Vec<f64> = img
        .depth_m
        .iter()
        .filter(|d| d.is_finite())
        .map(|d| f64::from(*d))
        .collect();
    assert_eq!(cloud.len(), depths.len());
    assert!(cloud.points.iter().zip(&depths).all(|(p, d)| p.z == *d));
    Ok(())
}

/// Depth noise on a flat wall 1 m away, seen head-on, has the model's σ_z(1 m) (Nguyen et al.
/// 2012: 0.0012 + 0.0019 · 0.6² = 1.88 mm) within 15 %, and zero mean.
#[test]
fn noise_statistics_match_model_on_flat_wall() -> Result<(), Box<dyn std::error::Error>> {
    let wall = model(
        "wall",
        SurfacePart::Cuboid {
            body_from_part: Isometry3::identity(),
            half_extents: Vector3::new(0.05, 3.0, 3.0),
        },
    );
    let scene = Scene {
        table: None,
        objects: vec![(Isometry3::translation(1.05, 0.0, 0.0), wall)],
    };
    let cam = DepthCamera::look_at(
        Point3::origin(),
        Point3::new(1.0, 0.0, 0.0),
        Intrinsics::default(),
    )?;
    let params = NoiseParams::default();
    let img = render_depth(&scene, &cam, &NoiseModel::Default(params), 7)?;
    let errors: Vec<f64> = img
        .depth_m
        .iter()
        .filter(|d| d.is_finite())
        .map(|d| f64::from(*d) - 1.0)
        .collect();
    assert_eq!(errors.len(), cam.intrinsics.num_pixels());
    let n = errors.len() as f64;
    let mean = errors.iter().sum::<f64>() / n;
    let std = (errors.iter().map(|e| (e - mean).powi(2)).sum::<f64>() / (n - 1.0)).sqrt();
    let sigma = params.axial_sigma_m(1.0, 0.0);
    eprintln!("flat wall at 1 m: mean {mean:.2e} m, std {std:.5} m, model {sigma:.5} m");
    assert!(
        (std - sigma).abs() / sigma < 0.15,
        "std {std} vs sigma {sigma}"
    );
    assert!(mean.abs() < 2e-5, "mean {mean}");
    Ok(())
}

/// Grazing incidence drops pixels with the noise model, not without it; far and near
/// surfaces give no return either way.
#[test]
fn grazing_dropout_and_depth_range() -> Result<(), Box<dyn std::error::Error>> {
    let wall_at = |angle_deg: f64, distance: f64| {
        // A wall through (distance, 0, 0) whose normal makes `angle_deg` with the −X axis.
        let rot =
            nalgebra::UnitQuaternion::from_axis_angle(&Vector3::z_axis(), angle_deg.to_radians());
        let wall = model(
            "wall",
            SurfacePart::Cuboid {
                body_from_part: Isometry3::identity(),
                half_extents: Vector3::new(0.001, 1.0, 0.2),
            },
        );
        Scene {
            table: None,
            objects: vec![(
                Isometry3::from_parts(nalgebra::Translation3::new(distance + 0.001, 0.0, 0.0), rot),
                wall,
            )],
        }
    };
    let k = Intrinsics {
        width: 20,
        height: 20,
        fx: 570.3,
        fy: 570.3,
        cx: 9.5,
        cy: 9.5,
    };
    let cam = DepthCamera::look_at(Point3::origin(), Point3::new(1.0, 0.0, 0.0), k)?;
    let noisy = NoiseModel::kinect();
    let count = |scene: &Scene, noise: &NoiseModel| {
        render_depth(scene, &cam, noise, 3).map(|i| i.num_valid())
    };
    assert_eq!(count(&wall_at(85.0, 1.0), &NoiseModel::None)?, 400);
    assert_eq!(count(&wall_at(85.0, 1.0), &noisy)?, 0);
    assert!(count(&wall_at(60.0, 1.0), &noisy)? > 390);
    assert_eq!(count(&wall_at(0.0, 0.3), &NoiseModel::None)?, 0);
    assert_eq!(count(&wall_at(0.0, 3.6), &NoiseModel::None)?, 0);
    assert_eq!(count(&wall_at(0.0, 3.4), &NoiseModel::None)?, 400);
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
