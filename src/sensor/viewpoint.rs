//! Where cameras go: points on a sphere around the looked-at point (the object's
//! bounding-box centre, [`look_target`]) and the seeded sampler of experiments and
//! `pcagrasp grasp --trials`.

use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

use super::error::SensorError;
use crate::geom::{Point3, Vector3};
use crate::objects::ObjectModel;

/// Default nearest camera distance of [`ViewpointSampler`], metres.
pub const DEFAULT_MIN_VIEW_DISTANCE_M: f64 = 0.5;
/// Default farthest camera distance of [`ViewpointSampler`], metres.
pub const DEFAULT_MAX_VIEW_DISTANCE_M: f64 = 0.8;
/// Default lowest camera elevation of [`ViewpointSampler`], degrees (the file's unit).
pub const DEFAULT_MIN_VIEW_ELEVATION_DEG: f64 = 20.0;
/// Default highest camera elevation of [`ViewpointSampler`], degrees (the file's unit).
pub const DEFAULT_MAX_VIEW_ELEVATION_DEG: f64 = 60.0;

/// The one look-target rule: cameras look at the centre of the object's bounding box, world
/// frame, metres (the object stands at the origin, `world_from_body` = identity).
pub fn look_target(object: &ObjectModel) -> Point3 {
    let (lo, hi) = object.bounding_box();
    nalgebra::center(&lo, &hi)
}

/// The point at `distance_m` from `target` in the direction given by `azimuth_rad` (about
/// world +Z, from world +X toward +Y) and `elevation_rad` (above the horizontal plane),
/// world frame, metres.
pub fn viewpoint_on_sphere(
    target: Point3,
    distance_m: f64,
    azimuth_rad: f64,
    elevation_rad: f64,
) -> Point3 {
    let (se, ce) = elevation_rad.sin_cos();
    let (sa, ca) = azimuth_rad.sin_cos();
    target + Vector3::new(ce * ca, ce * sa, se) * distance_m
}

/// Ranges of [`random_viewpoints`]: cameras on a shell around the looked-at point (the
/// paper's eye-in-hand views, Fig. 2 a). The experiment files' `[viewpoints]` table.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize)]
pub struct ViewpointSampler {
    /// Nearest camera distance from the looked-at point, metres (default 0.5).
    pub min_distance_m: f64,
    /// Farthest camera distance, metres (default 0.8).
    pub max_distance_m: f64,
    /// Lowest elevation above the horizontal, radians (default 20°).
    pub min_elevation_rad: f64,
    /// Highest elevation, radians (default 60°).
    pub max_elevation_rad: f64,
}

impl Default for ViewpointSampler {
    fn default() -> Self {
        ViewpointSampler {
            min_distance_m: DEFAULT_MIN_VIEW_DISTANCE_M,
            max_distance_m: DEFAULT_MAX_VIEW_DISTANCE_M,
            min_elevation_rad: DEFAULT_MIN_VIEW_ELEVATION_DEG.to_radians(),
            max_elevation_rad: DEFAULT_MAX_VIEW_ELEVATION_DEG.to_radians(),
        }
    }
}

/// `n` camera positions around `target_in_world` (world frame, metres): azimuth uniform in
/// [0, 2π), elevation and distance uniform in the sampler's ranges, drawn from
/// `ChaCha8Rng::seed_from_u64(seed)` (same seed, same viewpoints).
///
/// # Errors
/// [`SensorError::InvalidViewpoint`] naming the first range out of bounds.
pub fn random_viewpoints(
    seed: u64,
    n: usize,
    target_in_world: Point3,
    sampler: &ViewpointSampler,
) -> Result<Vec<Point3>, SensorError> {
    let bad = |field, value, reason| {
        Err(SensorError::InvalidViewpoint {
            field,
            value,
            reason,
        })
    };
    let p = sampler;
    if !(p.min_distance_m.is_finite() && p.min_distance_m > 0.0) {
        return bad("min_distance_m", p.min_distance_m, "must be finite and > 0");
    }
    if !(p.max_distance_m.is_finite() && p.max_distance_m >= p.min_distance_m) {
        return bad(
            "max_distance_m",
            p.max_distance_m,
            "must be finite and >= min_distance_m",
        );
    }
    let half_pi = std::f64::consts::FRAC_PI_2;
    if !(p.min_elevation_rad >= -half_pi && p.min_elevation_rad <= half_pi) {
        return bad(
            "min_elevation_rad",
            p.min_elevation_rad,
            "must be in [-pi/2, pi/2]",
        );
    }
    if !(p.max_elevation_rad >= p.min_elevation_rad && p.max_elevation_rad <= half_pi) {
        return bad(
            "max_elevation_rad",
            p.max_elevation_rad,
            "must be in [min_elevation_rad, pi/2]",
        );
    }
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    Ok((0..n)
        .map(|_| {
            let az = rng.random::<f64>() * std::f64::consts::TAU;
            let el = p.min_elevation_rad
                + rng.random::<f64>() * (p.max_elevation_rad - p.min_elevation_rad);
            let d = p.min_distance_m + rng.random::<f64>() * (p.max_distance_m - p.min_distance_m);
            viewpoint_on_sphere(target_in_world, d, az, el)
        })
        .collect())
}

#[cfg(test)]
mod tests {
    use super::*;
    use approx::assert_relative_eq;

    #[test]
    fn viewpoint_on_sphere_is_at_distance_and_elevation() {
        let t = Point3::new(0.1, 0.2, 0.3);
        let p = viewpoint_on_sphere(t, 0.7, 0.4, 0.5);
        assert_relative_eq!((p - t).norm(), 0.7, epsilon = 1e-12);
        assert_relative_eq!((p.z - t.z) / 0.7, 0.5f64.sin(), epsilon = 1e-12);
        assert_relative_eq!((p.y - t.y).atan2(p.x - t.x), 0.4, epsilon = 1e-12);
    }

    #[test]
    fn random_viewpoints_are_seeded_and_in_range() {
        let params = ViewpointSampler::default();
        let target = Point3::new(0.0, 0.0, 0.1);
        let a = random_viewpoints(3, 50, target, &params).unwrap();
        assert_eq!(a, random_viewpoints(3, 50, target, &params).unwrap());
        assert_ne!(a, random_viewpoints(4, 50, target, &params).unwrap());
        for p in &a {
            let d = p - target;
            let el = (d.z / d.norm()).asin();
            assert!((0.5 - 1e-9..=0.8 + 1e-9).contains(&d.norm()));
            assert!(el >= params.min_elevation_rad - 1e-9 && el <= params.max_elevation_rad + 1e-9);
        }
        let bad = ViewpointSampler {
            max_distance_m: 0.1,
            ..params
        };
        assert!(matches!(
            random_viewpoints(0, 1, target, &bad),
            Err(SensorError::InvalidViewpoint {
                field: "max_distance_m",
                ..
            })
        ));
    }
}
