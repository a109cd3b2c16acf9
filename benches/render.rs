//! Depth rendering speed: one 640 × 480 frame of a ~16k-triangle mesh bottle on the table,
//! camera 0.6 m away (README "Render speed": target ≥ 25 Mrays/s, 12 ms a frame, on the
//! 2-core machine).

use std::f64::consts::TAU;

use criterion::{Criterion, Throughput, criterion_group, criterion_main};
use pcagrasp::geom::Point3;
use pcagrasp::objects::{ObjectModel, SurfacePart};
use pcagrasp::sensor::{DepthCamera, Intrinsics, NoiseModel, RayScene, Scene, viewpoint_on_sphere};

/// Radius of a 500 ml water bottle (about 6.5 cm across, 21 cm tall) at height `z`, metres.
fn bottle_radius(z: f64) -> f64 {
    let (body_r, neck_r) = (0.0325, 0.0135);
    if z < 0.14 {
        body_r
    } else if z < 0.185 {
        // Shoulder: a smooth step from body to neck.
        let s = (z - 0.14) / 0.045;
        let s = s * s * (3.0 - 2.0 * s);
        body_r + (neck_r - body_r) * s
    } else {
        neck_r
    }
}

/// A closed mesh of revolution: `rings` rings of `segments` vertices from z = 0 to 0.21 m,
/// plus the two cap centres. 2 · segments · rings triangles.
fn bottle_mesh(segments: usize, rings: usize) -> ObjectModel {
    let height = 0.21;
    let mut vertices = Vec::new();
    for j in 0..rings {
        let z = height * j as f64 / (rings - 1) as f64;
        let r = bottle_radius(z);
        for i in 0..segments {
            let a = TAU * i as f64 / segments as f64;
            vertices.push(Point3::new(r * a.cos(), r * a.sin(), z));
        }
    }
    let bottom = vertices.len() as u32;
    vertices.push(Point3::new(0.0, 0.0, 0.0));
    let top = vertices.len() as u32;
    vertices.push(Point3::new(0.0, 0.0, height));
    let idx = |i: usize, j: usize| (j * segments + i % segments) as u32;
    let mut triangles = Vec::new();
    for j in 0..rings - 1 {
        for i in 0..segments {
            let (a, b, c, d) = (idx(i, j), idx(i + 1, j), idx(i + 1, j + 1), idx(i, j + 1));
            triangles.push([a, b, c]);
            triangles.push([a, c, d]);
        }
    }
    for i in 0..segments {
        triangles.push([bottom, idx(i + 1, 0), idx(i, 0)]);
        triangles.push([top, idx(i, rings - 1), idx(i + 1, rings - 1)]);
    }
    ObjectModel {
        name: "bottle".into(),
        surface: vec![SurfacePart::Mesh {
            vertices,
            triangles,
        }],
        convex_parts: vec![],
        mass_kg: 0.52,
        friction: 0.6,
    }
}

fn bench_render(c: &mut Criterion) {
    let bottle = bottle_mesh(128, 63);
    let scene = Scene::table_and_object(bottle);
    let target = Point3::new(0.0, 0.0, 0.105);
    let eye = viewpoint_on_sphere(target, 0.6, 0.0, 0.5);
    let cam = DepthCamera::look_at(eye, target, Intrinsics::default()).expect("valid view");
    let ray_scene = RayScene::new(&scene).expect("valid scene");
    let img = ray_scene
        .render_depth(&cam, &NoiseModel::None, 0)
        .expect("valid camera");
    eprintln!(
        "bench scene: {} triangles, {} primitives, {} of {} pixels hit, {} threads",
        ray_scene.num_triangles(),
        ray_scene.num_primitives(),
        img.num_valid(),
        img.depth_m.len(),
        rayon::current_num_threads()
    );

    // Contention-independent figure: process CPU time per frame (the machine is shared).
    let frames = 20;
    for (name, noise) in [
        ("noiseless", NoiseModel::None),
        ("kinect noise", NoiseModel::kinect()),
    ] {
        let (cpu0, wall0) = (process_cpu_s(), std::time::Instant::now());
        for _ in 0..frames {
            std::hint::black_box(ray_scene.render_depth(&cam, &noise, 0).expect("render"));
        }
        let (cpu, wall) = (process_cpu_s() - cpu0, wall0.elapsed().as_secs_f64());
        let rays = (frames * cam.intrinsics.num_pixels()) as f64;
        eprintln!(
            "{name}: {:.1} ms wall/frame, {:.1} ms CPU/frame, {:.1} Mpixels per CPU-second",
            1e3 * wall / frames as f64,
            1e3 * cpu / frames as f64,
            rays / cpu / 1e6
        );
    }

    let mut group = c.benchmark_group("render");
    group.throughput(Throughput::Elements(cam.intrinsics.num_pixels() as u64));
    group.bench_function("bottle_16k_640x480_noiseless", |b| {
        b.iter(|| {
            ray_scene
                .render_depth(&cam, &NoiseModel::None, 0)
                .expect("render")
        })
    });
    group.bench_function("bottle_16k_640x480_kinect_noise", |b| {
        b.iter(|| {
            ray_scene
                .render_depth(&cam, &NoiseModel::kinect(), 0)
                .expect("render")
        })
    });
    group.finish();

    // Design check (scene BVH): our flat triangle BVH + Möller–Trumbore against parry's
    // TriMesh (its own BVH and triangle test), the bottle alone, same rays, same threads.
    let mut group = c.benchmark_group("mesh_only");
    group.throughput(Throughput::Elements(cam.intrinsics.num_pixels() as u64));
    let bottle_only = Scene {
        table: None,
        objects: scene.objects.clone(),
    };
    let bottle_scene = RayScene::new(&bottle_only).expect("valid scene");
    group.bench_function("pcagrasp_flat_bvh", |b| {
        b.iter(|| {
            bottle_scene
                .render_depth(&cam, &NoiseModel::None, 0)
                .expect("render")
        })
    });
    let trimesh = parry_trimesh(&bottle_only);
    group.bench_function("parry_trimesh", |b| b.iter(|| parry_render(&trimesh, &cam)));
    let (ours, theirs) = (
        bottle_scene
            .render_depth(&cam, &NoiseModel::None, 0)
            .expect("render")
            .num_valid(),
        parry_render(&trimesh, &cam)
            .iter()
            .filter(|d| d.is_finite())
            .count(),
    );
    eprintln!("mesh-only hits: ours {ours}, parry TriMesh {theirs}");
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(1)
        .build()
        .expect("pool");
    for round in 0..3 {
        let (ours_s, parry_s) = pool.install(|| {
            let t0 = std::time::Instant::now();
            for _ in 0..frames {
                std::hint::black_box(
                    bottle_scene
                        .render_depth(&cam, &NoiseModel::None, 0)
                        .expect("render"),
                );
            }
            let t1 = std::time::Instant::now();
            for _ in 0..frames {
                std::hint::black_box(parry_render(&trimesh, &cam));
            }
            ((t1 - t0).as_secs_f64(), t1.elapsed().as_secs_f64())
        });
        eprintln!(
            "mesh-only 1 thread wall/frame (round {round}): ours {:.1} ms, parry TriMesh {:.1} ms",
            1e3 * ours_s / frames as f64,
            1e3 * parry_s / frames as f64
        );
    }
    for round in 0..2 {
        let cpu0 = process_cpu_s();
        for _ in 0..frames {
            std::hint::black_box(
                bottle_scene
                    .render_depth(&cam, &NoiseModel::None, 0)
                    .expect("render"),
            );
        }
        let cpu1 = process_cpu_s();
        for _ in 0..frames {
            std::hint::black_box(parry_render(&trimesh, &cam));
        }
        let cpu2 = process_cpu_s();
        eprintln!(
            "mesh-only CPU/frame (round {round}): ours {:.1} ms, parry TriMesh {:.1} ms",
            1e3 * (cpu1 - cpu0) / frames as f64,
            1e3 * (cpu2 - cpu1) / frames as f64
        );
    }
    group.finish();

    let mut group = c.benchmark_group("build");
    group.bench_function("bvh_bottle_16k", |b| {
        b.iter(|| RayScene::new(&scene).expect("valid scene"))
    });
    group.finish();
}

/// The bottle as one parry `TriMesh` (world frame, f32).
fn parry_trimesh(scene: &Scene) -> parry3d::shape::TriMesh {
    let (_, model) = &scene.objects[0];
    let SurfacePart::Mesh {
        vertices,
        triangles,
    } = &model.surface[0]
    else {
        panic!("bench bottle is a mesh");
    };
    let vertices = vertices
        .iter()
        .map(|p| parry3d::math::Vector::new(p.x as f32, p.y as f32, p.z as f32))
        .collect();
    parry3d::shape::TriMesh::new(vertices, triangles.clone()).expect("valid mesh")
}

/// Depth image of `mesh` by parry's `TriMesh::cast_local_ray`, rayon over rows.
fn parry_render(mesh: &parry3d::shape::TriMesh, cam: &DepthCamera) -> Vec<f32> {
    use parry3d::query::RayCast;
    use rayon::prelude::*;
    let k = cam.intrinsics;
    let eye = cam.eye_in_world();
    let o = parry3d::math::Vector::new(eye.x as f32, eye.y as f32, eye.z as f32);
    let rot = cam.world_from_camera.rotation.to_rotation_matrix();
    let mut depth = vec![f32::NAN; k.num_pixels()];
    depth
        .par_chunks_mut(k.width as usize)
        .enumerate()
        .for_each(|(v, row)| {
            for (u, px) in row.iter_mut().enumerate() {
                let d = rot * k.pixel_direction(u as f64, v as f64);
                let ray = parry3d::query::Ray::new(
                    o,
                    parry3d::math::Vector::new(d.x as f32, d.y as f32, d.z as f32),
                );
                if let Some(t) = mesh.cast_local_ray(&ray, cam.max_depth_m as f32, true) {
                    *px = t;
                }
            }
        });
    depth
}

/// User + system CPU time of this process (all threads), seconds, from /proc/self/stat
/// (NaN where unavailable).
fn process_cpu_s() -> f64 {
    let Ok(stat) = std::fs::read_to_string("/proc/self/stat") else {
        return f64::NAN;
    };
    // Fields after the parenthesised command name; utime and stime are fields 14 and 15.
    let rest = stat.rsplit(')').next().unwrap_or("");
    let fields: Vec<&str> = rest.split_whitespace().collect();
    let ticks = |i: usize| {
        fields
            .get(i)
            .and_then(|f| f.parse::<f64>().ok())
            .unwrap_or(f64::NAN)
    };
    // Clock ticks are 100 Hz on Linux (USER_HZ).
    (ticks(11) + ticks(12)) / 100.0
}

criterion_group!(benches, bench_render);
criterion_main!(benches);
