//! Geometry aliases used by the planner and the cloud code: `f64` nalgebra types.
//!
//! parry3d 0.31 and rapier3d 0.36 use glam `f32` types (`Vec3`, `Quat`, `Pose`);
//! those stay inside [`crate::sensor`] and [`crate::sim`], converted at their
//! boundary with the helpers below.

/// A point, metres, in the frame its name says (`p_world`, `centroid_in_camera`).
pub type Point3 = nalgebra::Point3<f64>;
/// A free vector, metres or unitless direction.
pub type Vector3 = nalgebra::Vector3<f64>;
/// A rigid transform `a_from_b`: `p_a = a_from_b * p_b`.
pub type Isometry3 = nalgebra::Isometry3<f64>;
/// A rotation.
pub type UnitQuaternion = nalgebra::UnitQuaternion<f64>;
/// A 3 × 3 matrix (covariance, rotation matrices).
pub type Matrix3 = nalgebra::Matrix3<f64>;
