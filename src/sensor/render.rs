//! Rendering a depth image: one ray per pixel, rayon over rows.

use rayon::prelude::*;

use super::camera::{DepthCamera, DepthImage};
use super::error::SensorError;
use super::noise::NoiseModel;
use super::noise::PixelRng;
use super::raycast::RayScene;
use super::scene::Scene;
use crate::geom::{Point3, Vector3};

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
        let mut depth_m = vec![f32::NAN; w * h];
        depth_m
            .par_chunks_mut(w)
            .enumerate()
            .for_each(|(row, out)| {
                let v = row as f64;
                for (col, px) in out.iter_mut().enumerate() {
                    let u = col as f64;
                    let depth = match noise {
                        NoiseModel::None => {
                            self.cast(&origin, &dir(u, v), max_toi).map(|hit| hit.toi)
                        }
                        NoiseModel::Default(p) => {
                            let pixel = (row * w + col) as u64;
                            noisy_depth(self, &origin, &dir, u, v, max_toi, p, seed, pixel)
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
#[allow(clippy::too_many_arguments)]
fn noisy_depth(
    scene: &RayScene,
    origin: &Point3,
    dir: &impl Fn(f64, f64) -> Vector3,
    u: f64,
    v: f64,
    max_toi: f64,
    p: &super::NoiseParams,
    seed: u64,
    pixel: u64,
) -> Option<f64> {
    let d0 = dir(u, v);
    let hit = scene.cast(origin, &d0, max_toi)?;
    let theta = incidence(&d0, &hit.normal_in_world);
    if theta > p.max_incidence_angle_rad {
        return None; // grazing dropout
    }
    let mut rng = PixelRng::new(seed, pixel);
    let sigma_l = p.lateral_sigma_px(theta);
    let (d1, hit) = if sigma_l > 0.0 {
        let (nu, nv) = (rng.normal(), rng.normal());
        let d1 = dir(u + sigma_l * nu, v + sigma_l * nv);
        (d1, scene.cast(origin, &d1, max_toi)?)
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
