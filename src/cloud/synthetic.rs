//! Synthetic single-view clouds built in code (world frame, metres), for the
//! demo, tests and benches.
//!
//! These are honest but simple: points are sampled uniformly on the surface
//! (not ray-cast per pixel), a point is kept when its outward normal faces
//! the camera (self-occlusion is ignored, which is exact for convex shapes),
//! and noise is Gaussian along the viewing ray, like a depth sensor's.
//! For ray-cast views use the `sensor` module.
//!
//! [`demo_scene`] and what it is built from are always compiled (`pcagrasp demo` uses
//! them); `box_view`, used only by tests and benches, needs the `fixtures` feature
//! (on for this crate's own tests, benches and doc tests, see Cargo.toml).
// `!(x > 0.0)` style tests are deliberate: they are also true for NaN.
#![allow(clippy::neg_cmp_op_on_partial_ord)]

use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

use crate::geom::{Point3, Vector3};

/// Focal length of the default 640 × 480 sensor (scene.md), pixels.
pub const DEFAULT_FX_PX: f64 = 570.3;

/// Size of one pixel's footprint at `distance_m` for the default sensor,
/// metres: distance / fx (about 1 mm at 0.6 m).
pub fn pixel_footprint_m(distance_m: f64) -> f64 {
    distance_m / DEFAULT_FX_PX
}

/// A standard normal sample (Box–Muller), so we need no extra crate.
fn gaussian(rng: &mut ChaCha8Rng) -> f64 {
    let u1: f64 = rng.random::<f64>().max(1e-300);
    let u2: f64 = rng.random::<f64>();
    (-2.0 * u1.ln()).sqrt() * (std::f64::consts::TAU * u2).cos()
}

/// Keep `p` (outward normal `n`) if it faces the camera, adding depth noise.
fn keep(
    out: &mut Vec<Point3>,
    p: Point3,
    n: Vector3,
    camera: &Point3,
    noise_m: f64,
    rng: &mut ChaCha8Rng,
) {
    let to_camera = camera - p;
    if n.dot(&to_camera) <= 0.0 {
        return;
    }
    if noise_m > 0.0 {
        let ray = -to_camera.normalize();
        out.push(p + ray * (noise_m * gaussian(rng)));
    } else {
        out.push(p);
    }
}

/// The visible side of a solid of revolution about the world Z axis,
/// standing on the table (z = 0), seen from `camera_in_world`.
///
/// `profile` lists (z, radius) pairs in metres, z ascending; the surface is
/// the revolved polyline, closed by flat caps where the first or last radius
/// is not zero. Points are spaced about `spacing_m` apart on the surface
/// (e.g. [`pixel_footprint_m`] of the distance), with Gaussian depth noise of
/// standard deviation `noise_m`, seeded by `seed` (same input, same output).
pub fn revolved_view(
    profile: &[(f64, f64)],
    camera_in_world: &Point3,
    spacing_m: f64,
    noise_m: f64,
    seed: u64,
) -> Vec<Point3> {
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let mut out = Vec::new();
    if !(spacing_m > 0.0) || profile.len() < 2 {
        return out;
    }
    let ring = |out: &mut Vec<Point3>, rng: &mut ChaCha8Rng, z: f64, r: f64, n_r: f64, n_z: f64| {
        let count = ((std::f64::consts::TAU * r / spacing_m).ceil() as usize).max(1);
        for j in 0..count {
            let phi = std::f64::consts::TAU * (j as f64 + 0.5) / count as f64;
            let (s, c) = phi.sin_cos();
            let p = Point3::new(r * c, r * s, z);
            keep(
                out,
                p,
                Vector3::new(n_r * c, n_r * s, n_z),
                camera_in_world,
                noise_m,
                rng,
            );
        }
    };
    for w in profile.windows(2) {
        let ((z0, r0), (z1, r1)) = (w[0], w[1]);
        let (dz, dr) = (z1 - z0, r1 - r0);
        let len = (dz * dz + dr * dr).sqrt();
        if len == 0.0 {
            continue;
        }
        // Outward normal in the (radial, z) half-plane.
        let (n_r, n_z) = (dz / len, -dr / len);
        let steps = ((len / spacing_m).ceil() as usize).max(1);
        for i in 0..steps {
            let t = (i as f64 + 0.5) / steps as f64;
            ring(&mut out, &mut rng, z0 + t * dz, r0 + t * dr, n_r, n_z);
        }
    }
    // Flat caps: concentric rings.
    for &((z, r), n_z) in &[(profile[0], -1.0), (profile[profile.len() - 1], 1.0)] {
        let rings = (r / spacing_m).floor() as usize;
        for i in 0..rings {
            let ri = r - (i as f64 + 0.5) * spacing_m;
            if ri > 0.0 {
                ring(&mut out, &mut rng, z, ri, 0.0, n_z);
            }
        }
    }
    out
}

/// The visible faces of a box of full size `size_m` = [x, y, z] metres,
/// standing on the table with its footprint centred on the world origin
/// (x, y in ±size/2, z in [0, size_z]), seen from `camera_in_world`; spacing,
/// noise and seed as in [`revolved_view`]. The bottom face is never seen.
#[cfg(any(test, feature = "fixtures"))]
pub fn box_view(
    size_m: [f64; 3],
    camera_in_world: &Point3,
    spacing_m: f64,
    noise_m: f64,
    seed: u64,
) -> Vec<Point3> {
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let mut out = Vec::new();
    if !(spacing_m > 0.0) {
        return out;
    }
    let half = [size_m[0] / 2.0, size_m[1] / 2.0];
    let lo = [-half[0], -half[1], 0.0];
    let hi = [half[0], half[1], size_m[2]];
    // For each axis a and side s, the face a = lo/hi spanned by the other two axes.
    for a in 0..3 {
        for (side, value) in [(-1.0, lo[a]), (1.0, hi[a])] {
            if a == 2 && side < 0.0 {
                continue; // on the table
            }
            let (b, c) = ((a + 1) % 3, (a + 2) % 3);
            let nb = ((hi[b] - lo[b]) / spacing_m).ceil().max(1.0) as usize;
            let nc = ((hi[c] - lo[c]) / spacing_m).ceil().max(1.0) as usize;
            let mut n = Vector3::zeros();
            n[a] = side;
            for i in 0..nb {
                for j in 0..nc {
                    let mut p = Point3::origin();
                    p[a] = value;
                    p[b] = lo[b] + (i as f64 + 0.5) / nb as f64 * (hi[b] - lo[b]);
                    p[c] = lo[c] + (j as f64 + 0.5) / nc as f64 * (hi[c] - lo[c]);
                    keep(&mut out, p, n, camera_in_world, noise_m, &mut rng);
                }
            }
        }
    }
    out
}

/// A square patch of the table top (z = 0) of side `side_m` centred on the
/// world origin, on a grid of `spacing_m`, with Gaussian z noise `noise_m`.
pub fn table_patch(side_m: f64, spacing_m: f64, noise_m: f64, seed: u64) -> Vec<Point3> {
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    if !(spacing_m > 0.0) || !(side_m > 0.0) {
        return Vec::new();
    }
    let n = (side_m / spacing_m).ceil() as usize;
    let mut out = Vec::with_capacity(n * n);
    for i in 0..n {
        for j in 0..n {
            let x = -side_m / 2.0 + (i as f64 + 0.5) * spacing_m;
            let y = -side_m / 2.0 + (j as f64 + 0.5) * spacing_m;
            let z = if noise_m > 0.0 {
                noise_m * gaussian(&mut rng)
            } else {
                0.0
            };
            out.push(Point3::new(x, y, z));
        }
    }
    out
}

/// The (z, radius) profile of a 500 ml water bottle, metres: 6.5 cm across,
/// 21 cm tall, a body to 15 cm, a shoulder, and a 2.8 cm neck with its cap.
pub fn bottle_profile() -> Vec<(f64, f64)> {
    vec![
        (0.0, 0.0325),
        (0.150, 0.0325),
        (0.185, 0.014),
        (0.210, 0.014),
    ]
}

/// The built-in scene of `pcagrasp demo`: a single view of a 500 ml water
/// bottle ([`bottle_profile`]) standing on a 0.8 m table patch, seen from a
/// camera 0.64 m away and 0.3 m above the table, with 1 mm Gaussian depth
/// noise, as a camera-frame cloud carrying `world_from_camera` (about
/// 170 000 points, like one 640 × 480 frame). Deterministic.
pub fn demo_scene() -> crate::cloud::Cloud {
    let camera_in_world = Point3::new(0.55, 0.15, 0.40);
    let target_in_world = Point3::new(0.0, 0.0, 0.10);
    // Optical frame (scene.md): +Z toward the target, +Y down the image.
    let world_from_camera =
        crate::geom::Isometry3::face_towards(&camera_in_world, &target_in_world, &-Vector3::z());
    let distance_m = (target_in_world - camera_in_world).norm();
    let mut points_in_world = revolved_view(
        &bottle_profile(),
        &camera_in_world,
        pixel_footprint_m(distance_m),
        0.001,
        1,
    );
    points_in_world.extend(table_patch(0.8, 0.002, 0.001, 2));
    let camera_from_world = world_from_camera.inverse();
    let points_in_camera = points_in_world
        .iter()
        .map(|p| camera_from_world * p)
        .collect();
    crate::cloud::Cloud::in_camera(points_in_camera, Some(world_from_camera))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn bottle_view_is_the_near_half_and_deterministic() {
        let camera = Point3::new(0.6, 0.0, 0.3);
        let a = revolved_view(&bottle_profile(), &camera, 0.003, 0.001, 7);
        let b = revolved_view(&bottle_profile(), &camera, 0.003, 0.001, 7);
        assert_eq!(a, b);
        assert!(a.len() > 1000, "{} points", a.len());
        // The camera is on +x: nearly every side point has x > −noise.
        let behind = a.iter().filter(|p| p.x < -0.005).count();
        assert!(behind * 20 < a.len(), "{behind} points behind");
        let zmax = a.iter().map(|p| p.z).fold(f64::MIN, f64::max);
        assert!(zmax > 0.205 && zmax < 0.215);
    }

    #[test]
    fn box_face_on_shows_one_face() {
        let camera = Point3::new(0.0, -0.6, 0.075);
        let pts = box_view([0.06, 0.04, 0.15], &camera, 0.005, 0.0, 1);
        assert_eq!(pts.len(), 12 * 30);
        assert!(pts.iter().all(|p| (p.y + 0.02).abs() < 1e-12));
        let table = table_patch(0.1, 0.01, 0.0, 0);
        assert_eq!(table.len(), 100);
        assert!(table.iter().all(|p| p.z == 0.0));
    }
}
