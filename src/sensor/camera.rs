//! Pinhole depth camera, its pose, and the depth image it produces.

use super::error::SensorError;
use crate::cloud::Cloud;
use crate::geom::{Isometry3, Matrix3, Point3, UnitQuaternion, Vector3};
use nalgebra::Rotation3;

/// Pinhole intrinsics of a depth camera, pixels (scene.md).
///
/// Pixel `(u, v)` (column, row; centre of the top-left pixel is `(0, 0)`) looks along the
/// camera-frame direction `((u − cx) / fx, (v − cy) / fy, 1)`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Intrinsics {
    /// Image width, pixels (default 640).
    pub width: u32,
    /// Image height, pixels (default 480).
    pub height: u32,
    /// Focal length along x (image columns), pixels (default 570.3, Xtion Pro Live).
    pub fx: f64,
    /// Focal length along y (image rows), pixels (default 570.3).
    pub fy: f64,
    /// Principal point, column, pixels (default 319.5).
    pub cx: f64,
    /// Principal point, row, pixels (default 239.5).
    pub cy: f64,
}

impl Default for Intrinsics {
    /// The contract's default sensor: a 640 × 480 Xtion Pro Live–like depth camera.
    fn default() -> Self {
        Intrinsics {
            width: 640,
            height: 480,
            fx: 570.3,
            fy: 570.3,
            cx: 319.5,
            cy: 239.5,
        }
    }
}

impl Intrinsics {
    /// Checks the sizes are positive and the focal lengths and principal point finite
    /// (focal lengths > 0).
    pub fn validate(&self) -> Result<(), SensorError> {
        let bad = |field, value: f64, reason| {
            Err(SensorError::InvalidIntrinsics {
                field,
                value,
                reason,
            })
        };
        if self.width == 0 {
            return bad("width", 0.0, "must be > 0");
        }
        if self.height == 0 {
            return bad("height", 0.0, "must be > 0");
        }
        for (field, value) in [("fx", self.fx), ("fy", self.fy)] {
            if !(value.is_finite() && value > 0.0) {
                return bad(field, value, "must be finite and > 0");
            }
        }
        for (field, value) in [("cx", self.cx), ("cy", self.cy)] {
            if !value.is_finite() {
                return bad(field, value, "must be finite");
            }
        }
        Ok(())
    }

    /// Number of pixels, `width × height`.
    pub fn num_pixels(&self) -> usize {
        self.width as usize * self.height as usize
    }

    /// Camera-frame ray direction of pixel `(u, v)` (fractional pixels allowed), scaled so
    /// that its z is 1: a point at depth `z` on this ray is `z * direction`.
    pub fn pixel_direction(&self, u: f64, v: f64) -> Vector3 {
        Vector3::new((u - self.cx) / self.fx, (v - self.cy) / self.fy, 1.0)
    }

    /// Projects a camera-frame point to fractional pixel coordinates `(u, v)`; `None` when
    /// the point is not in front of the camera (z ≤ 0). The result may lie outside the image.
    pub fn project(&self, p_camera: &Point3) -> Option<(f64, f64)> {
        (p_camera.z > 0.0).then(|| {
            (
                self.fx * p_camera.x / p_camera.z + self.cx,
                self.fy * p_camera.y / p_camera.z + self.cy,
            )
        })
    }
}

/// A simulated depth camera: intrinsics, pose and usable depth range.
///
/// The camera frame is the optical frame of scene.md: +Z forward (viewing direction), +X
/// right, +Y down in the image. Depth is the z coordinate in this frame (not the ray length),
/// as a Kinect / Xtion reports it.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct DepthCamera {
    /// Pinhole intrinsics, pixels.
    pub intrinsics: Intrinsics,
    /// Camera pose: `p_world = world_from_camera * p_camera`.
    pub world_from_camera: Isometry3,
    /// Nearest returned depth, metres (default 0.35; nearer surfaces give no return).
    pub min_depth_m: f64,
    /// Farthest returned depth, metres (default 3.5; farther surfaces give no return).
    pub max_depth_m: f64,
}

/// Default nearest depth of the contract's sensor, metres.
pub(crate) const DEFAULT_MIN_DEPTH_M: f64 = 0.35;
/// Default farthest depth of the contract's sensor, metres.
pub(crate) const DEFAULT_MAX_DEPTH_M: f64 = 3.5;

impl DepthCamera {
    /// A camera at `world_from_camera` with the default depth range (0.35–3.5 m).
    pub fn new(intrinsics: Intrinsics, world_from_camera: Isometry3) -> Self {
        DepthCamera {
            intrinsics,
            world_from_camera,
            min_depth_m: DEFAULT_MIN_DEPTH_M,
            max_depth_m: DEFAULT_MAX_DEPTH_M,
        }
    }

    /// A camera at `eye` looking at `target` (world frame, metres), default depth range.
    ///
    /// The optical +Z points from `eye` to `target`; image "down" (+Y) is world −Z projected
    /// on the image plane, so image up ≈ world +Z and the camera has no roll. When the view is
    /// straight vertical (looking straight down or up, so world Z gives no image direction)
    /// world +Y is taken as the image-down reference instead: looking straight down, the top
    /// of the image is toward world −Y and its right toward world −X.
    ///
    /// Errors: [`SensorError::DegenerateLookAt`] when `eye == target` or a coordinate is not
    /// finite; [`SensorError::InvalidIntrinsics`] for bad intrinsics.
    pub fn look_at(
        eye: Point3,
        target: Point3,
        intrinsics: Intrinsics,
    ) -> Result<Self, SensorError> {
        intrinsics.validate()?;
        let degenerate = || SensorError::DegenerateLookAt {
            eye: [eye.x, eye.y, eye.z],
            target: [target.x, target.y, target.z],
        };
        let offset = target - eye;
        let dist = offset.norm();
        if !(dist.is_finite() && dist > 1e-9) {
            return Err(degenerate());
        }
        let forward = offset / dist;
        let mut down_ref = -Vector3::z();
        if forward.cross(&down_ref).norm() < 1e-9 {
            down_ref = Vector3::y();
        }
        // x = down × forward and y = forward × x give a right-handed optical frame
        // (x × y = forward) with y as close to `down_ref` as the view allows.
        let right = down_ref.cross(&forward).normalize();
        let down = forward.cross(&right);
        // The columns are orthonormal by construction; `from_matrix` (iterative, starting at the
        // identity) is not used because it fails for half turns.
        let rotation = UnitQuaternion::from_rotation_matrix(&Rotation3::from_matrix_unchecked(
            Matrix3::from_columns(&[right, down, forward]),
        ));
        let world_from_camera = Isometry3::from_parts(eye.coords.into(), rotation);
        Ok(DepthCamera::new(intrinsics, world_from_camera))
    }

    /// The optical centre in the world frame, metres.
    pub fn eye_in_world(&self) -> Point3 {
        self.world_from_camera * Point3::origin()
    }

    /// Checks intrinsics, depth range and pose.
    pub fn validate(&self) -> Result<(), SensorError> {
        self.intrinsics.validate()?;
        let bad = |field, value, reason| {
            Err(SensorError::InvalidCamera {
                field,
                value,
                reason,
            })
        };
        if !(self.min_depth_m.is_finite() && self.min_depth_m >= 0.0) {
            return bad("min_depth_m", self.min_depth_m, "must be finite and >= 0");
        }
        if !(self.max_depth_m.is_finite() && self.max_depth_m > self.min_depth_m) {
            return bad(
                "max_depth_m",
                self.max_depth_m,
                "must be finite and > min_depth_m",
            );
        }
        let t = self.world_from_camera.translation.vector;
        let q = self.world_from_camera.rotation.coords;
        if !(t.iter().all(|c| c.is_finite()) && q.iter().all(|c| c.is_finite())) {
            return bad("world_from_camera", f64::NAN, "must be finite");
        }
        Ok(())
    }
}

/// A depth image: row-major, `depth_m[v * width + u]` is the depth (camera-frame z, metres) of
/// pixel `(u, v)`, NaN where the sensor gives no return (nothing hit, out of range, grazing
/// dropout).
#[derive(Debug, Clone, PartialEq)]
pub struct DepthImage {
    /// Width, pixels.
    pub width: u32,
    /// Height, pixels.
    pub height: u32,
    /// Depth per pixel, metres, row-major; NaN = no return.
    pub depth_m: Vec<f32>,
}

impl DepthImage {
    /// Number of pixels with a return.
    pub fn num_valid(&self) -> usize {
        self.depth_m.iter().filter(|d| d.is_finite()).count()
    }

    /// Depth of pixel `(u, v)`, metres (NaN = no return); `None` outside the image.
    pub fn get(&self, u: u32, v: u32) -> Option<f32> {
        (u < self.width && v < self.height)
            .then(|| self.depth_m[v as usize * self.width as usize + u as usize])
    }

    /// Back-projects every pixel with a return into a camera-frame cloud carrying
    /// `world_from_camera = Some(camera.world_from_camera)`; NaN pixels are dropped, points
    /// are in row-major pixel order. Point of pixel `(u, v)` with depth `z`:
    /// `z * ((u − cx) / fx, (v − cy) / fy, 1)`, metres.
    ///
    /// `camera` must be the one that rendered the image (same intrinsics); a size mismatch
    /// gives an error.
    pub fn to_cloud(&self, camera: &DepthCamera) -> Result<Cloud, SensorError> {
        let k = &camera.intrinsics;
        if k.width != self.width || k.height != self.height {
            return Err(SensorError::InvalidIntrinsics {
                field: "width/height",
                value: f64::from(k.width),
                reason: "camera intrinsics do not match the depth image size",
            });
        }
        let w = self.width as usize;
        let points = self
            .depth_m
            .iter()
            .enumerate()
            .filter(|(_, d)| d.is_finite())
            .map(|(i, &d)| {
                let (u, v) = ((i % w) as f64, (i / w) as f64);
                Point3::from(k.pixel_direction(u, v) * f64::from(d))
            })
            .collect();
        Ok(Cloud::in_camera(points, Some(camera.world_from_camera)))
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use approx::assert_relative_eq;

    #[test]
    fn look_at_points_z_at_target_and_image_up_is_world_up() {
        let eye = Point3::new(-0.6, 0.2, 0.5);
        let target = Point3::new(0.0, 0.0, 0.1);
        let cam = DepthCamera::look_at(eye, target, Intrinsics::default()).unwrap();
        let r = cam.world_from_camera.rotation;
        let z = r * Vector3::z();
        crate::sensor::assert_near!(z, (target - eye).normalize(), epsilon = 1e-12);
        // Image down (+Y) has a negative world z, image right (+X) is horizontal.
        assert!((r * Vector3::y()).z < 0.0);
        assert_relative_eq!((r * Vector3::x()).z, 0.0, epsilon = 1e-12);
        // Right-handed.
        crate::sensor::assert_near!(
            (r * Vector3::x()).cross(&(r * Vector3::y())),
            z,
            epsilon = 1e-12
        );
        // The target projects on the principal point.
        let p = cam.world_from_camera.inverse() * target;
        let (u, v) = cam.intrinsics.project(&p).unwrap();
        assert_relative_eq!(u, 319.5, epsilon = 1e-9);
        assert_relative_eq!(v, 239.5, epsilon = 1e-9);
    }

    #[test]
    fn look_at_straight_down_uses_world_y_as_image_down() {
        let cam = DepthCamera::look_at(
            Point3::new(0.0, 0.0, 1.0),
            Point3::origin(),
            Intrinsics::default(),
        )
        .unwrap();
        let r = cam.world_from_camera.rotation;
        crate::sensor::assert_near!(r * Vector3::z(), -Vector3::z(), epsilon = 1e-12);
        crate::sensor::assert_near!(r * Vector3::y(), Vector3::y(), epsilon = 1e-12);
        crate::sensor::assert_near!(r * Vector3::x(), -Vector3::x(), epsilon = 1e-12);
    }

    #[test]
    fn look_at_rejects_equal_eye_and_target() {
        let p = Point3::new(0.1, 0.2, 0.3);
        assert!(matches!(
            DepthCamera::look_at(p, p, Intrinsics::default()),
            Err(SensorError::DegenerateLookAt { .. })
        ));
        let bad = Intrinsics {
            fx: 0.0,
            ..Intrinsics::default()
        };
        assert!(matches!(
            DepthCamera::look_at(p, Point3::origin(), bad),
            Err(SensorError::InvalidIntrinsics { field: "fx", .. })
        ));
    }

    #[test]
    fn to_cloud_back_projects_pixels() {
        let k = Intrinsics {
            width: 3,
            height: 2,
            fx: 2.0,
            fy: 4.0,
            cx: 1.0,
            cy: 0.5,
        };
        let cam = DepthCamera::new(k, Isometry3::translation(1.0, 2.0, 3.0));
        let img = DepthImage {
            width: 3,
            height: 2,
            depth_m: vec![f32::NAN, 2.0, f32::NAN, 1.0, f32::NAN, 4.0],
        };
        let cloud = img.to_cloud(&cam).unwrap();
        assert_eq!(cloud.len(), 3);
        assert_eq!(cloud.world_from_camera, Some(cam.world_from_camera));
        crate::sensor::assert_near!(
            cloud.points[0],
            Point3::new(0.0, -0.25, 2.0),
            epsilon = 1e-12
        );
        crate::sensor::assert_near!(
            cloud.points[1],
            Point3::new(-0.5, 0.125, 1.0),
            epsilon = 1e-12
        );
        crate::sensor::assert_near!(cloud.points[2], Point3::new(2.0, 0.5, 4.0), epsilon = 1e-12);
        // Round trip through projection.
        let (u, v) = k.project(&cloud.points[2]).unwrap();
        assert_relative_eq!((u, v).0, 2.0, epsilon = 1e-12);
        assert_relative_eq!((u, v).1, 1.0, epsilon = 1e-12);
    }
}
