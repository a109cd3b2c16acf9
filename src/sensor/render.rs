//! Rendering a depth image: one ray per pixel, rayon over rows.

use rayon::prelude::*;

use super::camera::{DepthCamera, DepthImage};
use super::error::SensorError;
use super::noise::NoiseModel;
use super::noise::PixelRng;
use super::raycast::{RayHit, RayScene};
use super::scene::Scene;
use crate::geom::Vector3;

/// Renders `scene` seen by `camera`: builds a [`RayScene`] (BVH) and calls
/// [`RayScene::render_depth`]. Build the `RayScene` once yourself to render many frames.
pub fn render_depth(
    scene: &Scene,
    camera: &DepthCamera,
    noise: &NoiseModel,
    seed: u64,
) -> Result<DepthImage, SensorError> {
    RayScene::new(scene)?.render_depth(camera, noise, seed)
}

impl RayScene {
    /// Renders a depth image (camera-frame z, metres, NaN = no return), one ray per pixel
    /// through the pixel centre, first hit, rows in parallel with rayon.
    ///
    /// A pixel has no return when its ray hits nothing, when the (noisy) depth is outside
    /// `[min_depth_m, max_depth_m]`, and, with [`NoiseModel::Default`], at grazing incidence.
    /// The noise of pixel `i` (row-major) is drawn from a generator keyed by `(seed, i)`, so
    /// the image is the same for any number of threads.
    pub fn render_depth(
        &self,
        camera: &DepthCamera,
        noise: &NoiseModel,
        seed: u64,
    ) -> Result<DepthImage, SensorError> {
        camera.validate()?;
        self.render_in_window(camera, noise, seed, ObjectWindow::of(self, camera))
    }

    /// [`RayScene::render_depth`] of a validated camera, the rays outside `window` cast on
    /// the table only (`None`: every ray cast on the whole scene; the same image).
    fn render_in_window(
        &self,
        camera: &DepthCamera,
        noise: &NoiseModel,
        seed: u64,
        window: Option<ObjectWindow>,
    ) -> Result<DepthImage, SensorError> {
        if let NoiseModel::Default(p) = noise {
            p.validate()?;
        }
        let k = camera.intrinsics;
        let (w, h) = (k.width as usize, k.height as usize);
        let origin = camera.eye_in_world();
        let rot = camera.world_from_camera.rotation.to_rotation_matrix();
        let dir = |u: f64, v: f64| -> Vector3 { rot * k.pixel_direction(u, v) };
        // With noise, rays are cast a little past the range so that noise can bring a depth
        // back in.
        let max_toi = match noise {
            NoiseModel::None => camera.max_depth_m,
            NoiseModel::Default(_) => camera.max_depth_m * 1.1 + 0.05,
        };
        let (min_d, max_d) = (camera.min_depth_m, camera.max_depth_m);
        // Rays through pixels outside the objects' image window can only meet the table.
        let cast = |d: &Vector3, u: f64, v: f64| match window {
            Some(w) if !w.contains(u, v) => self.cast_table(&origin, d, max_toi),
            _ => self.cast(&origin, d, max_toi),
        };
        let mut depth_m = vec![f32::NAN; w * h];
        depth_m
            .par_chunks_mut(w)
            .enumerate()
            .for_each(|(row, out)| {
                let v = row as f64;
                for (col, px) in out.iter_mut().enumerate() {
                    let u = col as f64;
                    let depth = match noise {
                        NoiseModel::None => cast(&dir(u, v), u, v).map(|hit| hit.toi),
                        NoiseModel::Default(p) => {
                            let pixel = (row * w + col) as u64;
                            noisy_depth(&cast, &dir, u, v, p, seed, pixel)
                        }
                    };
                    if let Some(z) = depth.filter(|z| (min_d..=max_d).contains(z)) {
                        *px = z as f32;
                    }
                }
            });
        Ok(DepthImage {
            width: k.width,
            height: k.height,
            depth_m,
        })
    }
}

/// The part of the image where a ray can meet an object: the bounding rectangle of the
/// projected corners of the scene's padded object bounds
/// ([`RayScene::object_bounds_corners`]), widened by [`ObjectWindow::MARGIN_PX`], fractional
/// pixel coordinates. A ray through a pixel `(u, v)` outside it misses the box (a ray meeting
/// the box at `p` passes through the projection of `p`, which lies within the projected
/// corners' hull when the whole box is in front of the camera), so its hit is the table's
/// ([`RayScene::cast_table`], the same hit as [`RayScene::cast`]). Most pixels of a table-top
/// view lie outside.
#[derive(Debug, Clone, Copy)]
struct ObjectWindow {
    u: [f64; 2],
    v: [f64; 2],
}

impl ObjectWindow {
    /// Widening of the rectangle, pixels (the box is padded by 1 cm already; this covers the
    /// rounding of the projection).
    const MARGIN_PX: f64 = 1.0;

    /// The window of `scene`'s objects seen by `camera`; `None` (every ray tests the objects)
    /// without objects or when a corner of the box is not in front of the camera.
    fn of(scene: &RayScene, camera: &DepthCamera) -> Option<ObjectWindow> {
        let camera_from_world = camera.world_from_camera.inverse();
        let mut u = [f64::INFINITY, f64::NEG_INFINITY];
        let mut v = [f64::INFINITY, f64::NEG_INFINITY];
        for corner in scene.object_bounds_corners()? {
            let p = camera_from_world * corner;
            if p.z <= 1e-6 {
                return None;
            }
            let (pu, pv) = camera.intrinsics.project(&p)?;
            u = [u[0].min(pu), u[1].max(pu)];
            v = [v[0].min(pv), v[1].max(pv)];
        }
        let m = Self::MARGIN_PX;
        Some(ObjectWindow {
            u: [u[0] - m, u[1] + m],
            v: [v[0] - m, v[1] + m],
        })
    }

    fn contains(&self, u: f64, v: f64) -> bool {
        (self.u[0]..=self.u[1]).contains(&u) && (self.v[0]..=self.v[1]).contains(&v)
    }
}

/// Incidence angle between the ray `d` and the surface normal `n`, radians, in [0, π/2].
fn incidence(d: &Vector3, n: &Vector3) -> f64 {
    (d.dot(n).abs() / d.norm()).clamp(0.0, 1.0).acos()
}

/// One pixel with the Nguyen et al. (2012) model (see [`super::NoiseParams`]); its random
/// numbers come from `PixelRng::new(seed, pixel)`.
///
/// Speed (benches/render.rs): the generator is set up and drawn from only once the noiseless
/// ray has hit and passed the grazing test (misses and dropouts draw nothing), and the three
/// normal deviates come from rand_distr's ziggurat `StandardNormal` instead of Box–Muller (two
/// `ln`, two `sqrt` and a `sin_cos` + `cos` per pixel, which cost more than the ray cast).
/// The pixel's stream is still keyed by `(seed, pixel)`, so the image is the same for any
/// thread count.
///
/// `cast(d, u, v)` is the scene's first hit along the camera ray of direction `d` through
/// pixel `(u, v)`.
fn noisy_depth(
    cast: &impl Fn(&Vector3, f64, f64) -> Option<RayHit>,
    dir: &impl Fn(f64, f64) -> Vector3,
    u: f64,
    v: f64,
    p: &super::NoiseParams,
    seed: u64,
    pixel: u64,
) -> Option<f64> {
    let d0 = dir(u, v);
    let hit = cast(&d0, u, v)?;
    let theta = incidence(&d0, &hit.normal_in_world);
    if theta > p.max_incidence_angle_rad {
        return None; // grazing dropout
    }
    let mut rng = PixelRng::new(seed, pixel);
    let sigma_l = p.lateral_sigma_px(theta);
    let (d1, hit) = if sigma_l > 0.0 {
        let (nu, nv) = (rng.normal(), rng.normal());
        let (u1, v1) = (u + sigma_l * nu, v + sigma_l * nv);
        let d1 = dir(u1, v1);
        (d1, cast(&d1, u1, v1)?)
    } else {
        (d0, hit)
    };
    let theta = incidence(&d1, &hit.normal_in_world);
    if theta > p.max_incidence_angle_rad {
        return None;
    }
    let z = hit.toi;
    Some(z + p.axial_sigma_m(z, theta) * rng.normal())
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::geom::{Isometry3, Point3};
    use crate::objects::{ObjectModel, SurfacePart};
    use crate::sensor::{Intrinsics, viewpoint_on_sphere};

    /// A can (cylinder primitive) beside a box of triangles (a mesh part), on the table.
    fn can_and_mesh_box() -> RayScene {
        let (h, w) = (0.05, 0.03);
        let vertices: Vec<Point3> = (0..8)
            .map(|i| {
                let s = |bit: u32| if i & (1 << bit) == 0 { -w } else { w };
                Point3::new(0.08 + s(0), s(1), if i & 4 == 0 { 0.0 } else { 2.0 * h })
            })
            .collect();
        let triangles = vec![
            [0, 2, 1],
            [1, 2, 3],
            [4, 5, 6],
            [5, 7, 6],
            [0, 1, 4],
            [1, 5, 4],
            [2, 6, 3],
            [3, 6, 7],
            [0, 4, 2],
            [2, 4, 6],
            [1, 3, 5],
            [3, 7, 5],
        ];
        let model = ObjectModel {
            name: "can_and_box".into(),
            surface: vec![
                SurfacePart::Cylinder {
                    body_from_part: Isometry3::translation(-0.05, 0.0, 0.06),
                    radius: 0.033,
                    half_height: 0.06,
                },
                SurfacePart::Mesh {
                    vertices,
                    triangles,
                },
            ],
            convex_parts: vec![],
            mass_kg: 0.35,
            friction: 0.6,
        };
        RayScene::new(&Scene::table_and_object(model)).unwrap()
    }

    #[test]
    fn the_object_window_changes_no_pixel() {
        let scene = can_and_mesh_box();
        let k = Intrinsics::default();
        let target = Point3::new(0.0, 0.0, 0.06);
        let mut outside_share = Vec::new();
        for (i, (distance, azimuth, elevation)) in [
            (0.6, 0.0, 0.6),
            (0.5, 2.0, 0.35),
            (0.8, 4.0, 1.0),
            (0.5, 5.5, 0.8),
        ]
        .into_iter()
        .enumerate()
        {
            let eye = viewpoint_on_sphere(target, distance, azimuth, elevation);
            let camera = DepthCamera::look_at(eye, target, k).unwrap();
            let window = ObjectWindow::of(&scene, &camera).expect("the box is in front");
            let outside = (0..k.num_pixels())
                .filter(|&p| {
                    let (u, v) = ((p % k.width as usize) as f64, (p / k.width as usize) as f64);
                    !window.contains(u, v)
                })
                .count();
            outside_share.push(outside as f64 / k.num_pixels() as f64);
            for noise in [NoiseModel::None, NoiseModel::kinect()] {
                let seed = 11 + i as u64;
                let fast = scene.render_depth(&camera, &noise, seed).unwrap();
                let full = scene.render_in_window(&camera, &noise, seed, None).unwrap();
                let bits = |img: &DepthImage| -> Vec<u32> {
                    img.depth_m.iter().map(|d| d.to_bits()).collect()
                };
                assert_eq!(bits(&fast), bits(&full), "view {i}, {noise:?}");
                assert!(
                    full.num_valid() > k.num_pixels() / 2,
                    "view {i} sees the table"
                );
            }
        }
        // The window is a small part of the image (the point of it).
        assert!(
            outside_share.iter().all(|&s| s > 0.5),
            "share of pixels outside the window: {outside_share:?}"
        );
    }

    #[test]
    fn rays_outside_the_window_hit_what_the_whole_scene_gives() {
        let scene = can_and_mesh_box();
        let target = Point3::new(0.0, 0.0, 0.06);
        let eye = viewpoint_on_sphere(target, 0.6, 1.0, 0.5);
        let camera = DepthCamera::look_at(eye, target, Intrinsics::default()).unwrap();
        let window = ObjectWindow::of(&scene, &camera).unwrap();
        let k = camera.intrinsics;
        let rot = camera.world_from_camera.rotation;
        let mut tested = 0;
        for row in (0..k.height).step_by(7) {
            for col in (0..k.width).step_by(7) {
                let (u, v) = (f64::from(col) + 0.3, f64::from(row) - 0.2);
                if window.contains(u, v) {
                    continue;
                }
                let d = rot * k.pixel_direction(u, v);
                assert_eq!(scene.cast_table(&eye, &d, 4.0), scene.cast(&eye, &d, 4.0));
                tested += 1;
            }
        }
        assert!(tested > 3000, "{tested} rays outside the window");
    }

    #[test]
    fn no_window_when_the_box_is_not_in_front() {
        let scene = can_and_mesh_box();
        // The camera inside the objects' box, looking down.
        let camera = DepthCamera::look_at(
            Point3::new(-0.05, 0.0, 0.125),
            Point3::new(-0.05, 0.01, 0.0),
            Intrinsics::default(),
        )
        .unwrap();
        assert!(ObjectWindow::of(&scene, &camera).is_none());
    }
}
