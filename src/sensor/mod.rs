//! Simulated depth cameras that ray-cast the scene into point clouds.
//!
//! - [`Scene`] (table + objects, world frame) is turned once into a [`RayScene`]: one parry3d
//!   [`Bvh`](parry3d::partitioning::Bvh) over every triangle of every mesh part, every box and
//!   cylinder part and the table box, in the world frame. Boxes and cylinders are ray-cast
//!   exactly with our own slab and quadratic-plus-caps tests (parry's cylinder ray cast goes
//!   through GJK and is wrong near the cap rim: `../shared/notes/rapier-0.36.md`, pitfall 5).
//! - A [`DepthCamera`] (pinhole [`Intrinsics`], pose `world_from_camera` in the optical frame of
//!   scene.md, a depth range) renders a [`DepthImage`] (depth = z in the camera frame) with
//!   [`render_depth`] or [`RayScene::render_depth`], rayon over rows, optionally with the
//!   structured-light noise model of [`NoiseParams`] (Nguyen, Izadi & Lovell 2012), seeded per
//!   pixel so the image does not depend on the thread count.
//! - [`DepthImage::to_cloud`] gives a camera-frame [`Cloud`](crate::cloud::Cloud) carrying
//!   `world_from_camera`.
//! - Rigs (paper Sec. V, eq. 7): [`SingleRig`] (eye-in-hand) and [`DualRig`] (head + hand
//!   camera) with [`DualRig::scan`] giving each camera's cloud and the fused "big" cloud.
//! - [`scan_object`] ([`ScanParams`]): one object on the table seen by either rig, the
//!   command-line `pcagrasp scan`.
//! - [`viewpoint_on_sphere`] and [`random_viewpoints`] place cameras for experiments.
//!
//! ```
//! use pcagrasp::geom::{Isometry3, Point3, Vector3};
//! use pcagrasp::objects::{ObjectModel, SurfacePart};
//! use pcagrasp::sensor::{DepthCamera, Intrinsics, NoiseModel, RayScene, Scene};
//!
//! let can = ObjectModel {
//!     name: "can".into(),
//!     surface: vec![SurfacePart::Cylinder {
//!         body_from_part: Isometry3::translation(0.0, 0.0, 0.06),
//!         radius: 0.033,
//!         half_height: 0.06,
//!     }],
//!     convex_parts: vec![],
//!     mass_kg: 0.35,
//!     friction: 0.6,
//! };
//! let scene = RayScene::new(&Scene::table_and_object(can))?;
//! let camera = DepthCamera::look_at(
//!     Point3::new(0.5, 0.0, 0.4),
//!     Point3::new(0.0, 0.0, 0.06),
//!     Intrinsics::default(),
//! )?;
//! let image = scene.render_depth(&camera, &NoiseModel::kinect(), 42)?;
//! let cloud = image.to_cloud(&camera)?; // camera frame, carries world_from_camera
//! assert_eq!(cloud.len(), image.num_valid());
//! assert!(cloud.points_in_world().iter().all(|p| p.z > -0.01));
//! # Ok::<(), pcagrasp::sensor::SensorError>(())
//! ```
//!
//! parry3d's glam `f32` types stay inside this module; its public API uses
//! [`crate::geom`] (`f64` nalgebra) types.

mod camera;
mod noise;
mod raycast;
mod render;
mod rig;

pub use camera::{DepthCamera, DepthImage, Intrinsics};
pub use noise::{NoiseModel, NoiseParams};
pub use raycast::{RayHit, RayScene, Scene, SurfaceId, TABLE_THICKNESS_M, Table};
pub use render::render_depth;
pub use rig::{
    DEFAULT_EE_FROM_HAND_CAMERA, DEFAULT_SCAN_DISTANCE_M, DEFAULT_SCAN_ELEVATION_DEG, DualRig,
    DualScan, HeadCameraParams, ObjectScan, RigKind, ScanParams, SingleRig, ViewpointParams,
    default_ee_from_hand_camera, random_viewpoints, scan_dual, scan_object, scan_view,
    viewpoint_on_sphere,
};

/// Errors building a ray-casting scene, a camera or a rig.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum SensorError {
    /// `look_at` was given the same point as eye and target (or a non-finite one).
    #[error("look_at: eye {eye:?} and target {target:?} do not define a viewing direction")]
    DegenerateLookAt {
        /// Camera position, world frame, metres.
        eye: [f64; 3],
        /// Looked-at point, world frame, metres.
        target: [f64; 3],
    },
    /// The intrinsics are unusable (zero size, non-positive or non-finite focal length...).
    #[error("invalid intrinsics: {field} = {value} ({reason})")]
    InvalidIntrinsics {
        /// The offending field of [`Intrinsics`].
        field: &'static str,
        /// Its value.
        value: f64,
        /// What is wrong.
        reason: &'static str,
    },
    /// The camera's depth range or pose is unusable.
    #[error("invalid camera: {field} = {value} ({reason})")]
    InvalidCamera {
        /// The offending field of [`DepthCamera`].
        field: &'static str,
        /// Its value.
        value: f64,
        /// What is wrong.
        reason: &'static str,
    },
    /// An object's surface cannot be ray-cast.
    #[error("object {object} ('{name}'), surface part {part}: {reason}")]
    InvalidSurface {
        /// Index of the object in [`Scene::objects`].
        object: usize,
        /// The object's name.
        name: String,
        /// Index of the part in the object's `surface`.
        part: usize,
        /// What is wrong (index out of range, non-finite vertex, negative radius...).
        reason: String,
    },
    /// The table size is unusable.
    #[error("invalid table: size_m = {size_m:?} (both must be finite and > 0)")]
    InvalidTable {
        /// The given size, metres.
        size_m: [f64; 2],
    },
    /// Noise parameters are out of their valid range.
    #[error("invalid noise parameter {field} = {value} ({reason})")]
    InvalidNoise {
        /// The offending field of [`NoiseParams`].
        field: &'static str,
        /// Its value.
        value: f64,
        /// What is wrong.
        reason: &'static str,
    },
    /// Viewpoint sampling parameters are out of range.
    #[error("invalid viewpoint parameter {field} = {value} ({reason})")]
    InvalidViewpoint {
        /// The offending field of [`ViewpointParams`].
        field: &'static str,
        /// Its value.
        value: f64,
        /// What is wrong.
        reason: &'static str,
    },
}

/// Test helper: `assert!(|a − b| ≤ epsilon)` for nalgebra points and vectors (approx 0.7 of
/// our dev-dependencies does not match nalgebra's approx 0.5).
#[cfg(test)]
macro_rules! assert_near {
    ($a:expr, $b:expr, epsilon = $eps:expr) => {{
        let (a, b) = ($a, $b);
        let e = (a - b).norm();
        assert!(e <= $eps, "{:?} vs {:?}: distance {}", a, b, e);
    }};
}
#[cfg(test)]
pub(crate) use assert_near;
