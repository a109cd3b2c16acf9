//! Paper step 3, eq. (3): the object frame from the centroid, the principal
//! axis and the camera position (conventions of `shared/contracts/scene.md`).
// `!(x > 0.0)` style tests are deliberate: they are also true for NaN.
#![allow(clippy::neg_cmp_op_on_partial_ord)]

use crate::geom::{Isometry3, Matrix3, Point3, UnitQuaternion, Vector3};

/// The eq. (3) object frame, expressed in the world frame.
///
/// Origin = centroid, `y` = principal axis (pointing "up"), `x` =
/// normalise((camera − origin) × y), `z` = x × y. The basis is orthonormal and
/// right-handed, and `z` points away from the camera: z = x × y =
/// (c × y) × y / |c × y| = −c⊥ / |c⊥| with c = camera − origin.
///
/// Deviation from paper: eq. (3) writes Z = Y × X, which makes a left-handed
/// basis; we take Z = X × Y (scene.md). Flipping Z only flips the sign of every
/// z coordinate, so no force-balance figure changes (ΔZ is a difference of
/// means, eq. 10).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ObjectFrame {
    /// Centroid of the object's points, world frame, metres.
    pub origin_in_world: Point3,
    /// Unit X axis in the world (the closing direction of a grasp).
    pub x_in_world: Vector3,
    /// Unit Y axis in the world: the principal axis, dot(y, up) ≥ 0.
    pub y_in_world: Vector3,
    /// Unit Z axis in the world, away from the camera (the approach direction).
    pub z_in_world: Vector3,
}

/// Why the object frame cannot be built (reported as `no_principal_axis`).
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum FrameFailure {
    /// The camera lies on the principal axis (or at the centroid), so
    /// (camera − origin) × y has no direction.
    CameraOnAxis,
}

impl ObjectFrame {
    /// Eq. (3) with the scene.md conventions. `axis_in_world` is μ1 with any
    /// sign and length; it is flipped so that dot(y, up) > 0 (when the dot is
    /// exactly zero the sign making the first non-zero component positive is
    /// taken, so the result is still deterministic).
    pub fn new(
        origin_in_world: Point3,
        axis_in_world: &Vector3,
        camera_in_world: &Point3,
        up_in_world: &Vector3,
    ) -> Result<ObjectFrame, FrameFailure> {
        let mut y = axis_in_world.normalize();
        let d = y.dot(up_in_world);
        let flip = if d != 0.0 {
            d < 0.0
        } else {
            let first = y.iter().copied().find(|c| *c != 0.0).unwrap_or(1.0);
            first < 0.0
        };
        if flip {
            y = -y;
        }
        let to_camera = camera_in_world - origin_in_world;
        // eq. (3): X = O_cP_s × O_cP_p, with O_cP_p along y.
        let x_raw = to_camera.cross(&y);
        let norm = x_raw.norm();
        if !(norm > 1e-9 * to_camera.norm()) || !norm.is_finite() || norm == 0.0 {
            return Err(FrameFailure::CameraOnAxis);
        }
        let x = x_raw / norm;
        // Deviation from paper: Z = X × Y (right-handed), not Y × X.
        let z = x.cross(&y);
        Ok(ObjectFrame {
            origin_in_world,
            x_in_world: x,
            y_in_world: y,
            z_in_world: z,
        })
    }

    /// The frame as an isometry `world_from_object`.
    pub fn world_from_object(&self) -> Isometry3 {
        let m = Matrix3::from_columns(&[self.x_in_world, self.y_in_world, self.z_in_world]);
        let rotation =
            UnitQuaternion::from_rotation_matrix(&nalgebra::Rotation3::from_matrix_unchecked(m));
        Isometry3::from_parts(self.origin_in_world.coords.into(), rotation)
    }

    /// A world point in object coordinates (metres): (x·d, y·d, z·d) with
    /// d = p − origin.
    pub fn to_object(&self, p_world: &Point3) -> Point3 {
        let d = p_world - self.origin_in_world;
        Point3::new(
            self.x_in_world.dot(&d),
            self.y_in_world.dot(&d),
            self.z_in_world.dot(&d),
        )
    }

    /// An object-frame point in the world frame (metres).
    pub fn to_world(&self, p_object: &Point3) -> Point3 {
        self.origin_in_world
            + self.x_in_world * p_object.x
            + self.y_in_world * p_object.y
            + self.z_in_world * p_object.z
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn orthonormal_right_handed_away_from_camera() {
        let origin = Point3::new(0.1, 0.2, 0.1);
        let camera = Point3::new(0.7, -0.4, 0.5);
        let f = ObjectFrame::new(
            origin,
            &Vector3::new(0.1, 0.05, -1.0),
            &camera,
            &Vector3::z(),
        )
        .expect("camera off axis");
        for (a, b) in [
            (f.x_in_world, f.y_in_world),
            (f.y_in_world, f.z_in_world),
            (f.x_in_world, f.z_in_world),
        ] {
            assert!(a.dot(&b).abs() < 1e-12);
        }
        for v in [f.x_in_world, f.y_in_world, f.z_in_world] {
            assert!((v.norm() - 1.0).abs() < 1e-12);
        }
        assert!((f.x_in_world.cross(&f.y_in_world) - f.z_in_world).norm() < 1e-12);
        assert!(f.y_in_world.z > 0.0, "axis flipped to point up");
        assert!(
            f.z_in_world.dot(&(camera - origin)) < 0.0,
            "z away from camera"
        );
        let p = Point3::new(0.3, -0.1, 0.05);
        assert!((f.to_world(&f.to_object(&p)) - p).norm() < 1e-12);
        let iso = f.world_from_object();
        assert!((iso * f.to_object(&p) - p).norm() < 1e-12);
    }

    #[test]
    fn hand_computed_frame() {
        // Upright axis, camera straight in front along −y: X = −x, Z = +y.
        let f = ObjectFrame::new(
            Point3::origin(),
            &Vector3::z(),
            &Point3::new(0.0, -0.6, 0.0),
            &Vector3::z(),
        )
        .expect("camera off axis");
        assert!((f.x_in_world - -Vector3::x()).norm() < 1e-12);
        assert!((f.z_in_world - Vector3::y()).norm() < 1e-12);
    }

    #[test]
    fn camera_on_axis_is_a_failure() {
        let r = ObjectFrame::new(
            Point3::origin(),
            &Vector3::z(),
            &Point3::new(0.0, 0.0, 1.0),
            &Vector3::z(),
        );
        assert_eq!(r, Err(FrameFailure::CameraOnAxis));
    }
}
