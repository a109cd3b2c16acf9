//! Stage boundary objects → sensor → cloud: the depth-noise model, grazing dropout and range,
//! the dual rig's coverage, and seeded determinism across thread counts.

use std::collections::HashMap;

use pcagrasp::Cloud;
use pcagrasp::geom::{Isometry3, Point3, Vector3};
use pcagrasp::objects::SurfacePart;
use pcagrasp::sensor::{
    DepthCamera, DualRig, HeadCameraParams, Intrinsics, NoiseModel, NoiseParams, RayScene, Scene,
    SingleRig, render_depth, viewpoint_on_sphere,
};

mod sensor_scene;
use sensor_scene::*;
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

/// The two rigs compare on the same view and the same noise (README "What physics says"): a
/// dual scan's hand cloud is, bit for bit, the single eye-in-hand camera's cloud of the same
/// pose and seed, and the head camera's noise is another draw.
#[test]
fn the_dual_rigs_hand_cloud_is_the_single_rigs_cloud() -> Result<(), Box<dyn std::error::Error>> {
    let scene = RayScene::new(&two_object_scene())?;
    let target = Point3::new(0.0, 0.07, 0.1);
    let noise = NoiseModel::kinect();
    let intrinsics = Intrinsics::default();
    let single = SingleRig {
        camera: DepthCamera::look_at(viewpoints()[0], target, intrinsics)?,
    }
    .scan(&scene, &noise, 42)?;
    let head = HeadCameraParams {
        target_in_world: target,
        ..HeadCameraParams::default()
    };
    let dual = DualRig::looking_at(&head, viewpoints()[0], target, intrinsics)?
        .scan(&scene, &noise, 42)?;
    assert!(!single.is_empty());
    assert_eq!(dual.hand, single);
    // The head camera's image with the hand camera's seed is not the one the rig used.
    let head_cam = head.camera(intrinsics)?;
    let same_seed = scene
        .render_depth(&head_cam, &noise, 42)?
        .to_cloud(&head_cam)?;
    assert_ne!(dual.head, same_seed);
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
