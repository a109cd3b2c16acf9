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
//! - [`scan_object`] / [`scan_object_in`] ([`ScanParams`], [`RigKind`]): one object on the
//!   table seen by either rig, the command-line `pcagrasp scan` and the experiment runner.
//! - [`look_target`] (the object's bounding-box centre: where every camera looks),
//!   [`viewpoint_on_sphere`] and [`random_viewpoints`] ([`ViewpointSampler`]) place cameras.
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
mod error;
mod noise;
mod primitives;
mod raycast;
mod render;
mod rig;
mod scan;
mod scene;
mod viewpoint;

pub use camera::{DepthCamera, DepthImage, Intrinsics};
pub use error::SensorError;
pub(crate) use noise::splitmix64_finalize;
pub use noise::{NoiseModel, NoiseParams};
pub use raycast::{RayHit, RayScene, SurfaceId};
pub use render::render_depth;
pub use rig::{
    DEFAULT_EE_FROM_HAND_CAMERA, DualRig, DualScan, HeadCameraParams, SingleRig,
    default_ee_from_hand_camera,
};
pub use scan::{
    DEFAULT_SCAN_DISTANCE_M, DEFAULT_SCAN_ELEVATION_DEG, ObjectScan, RigKind, ScanParams,
    scan_object, scan_object_in, scan_view,
};
pub use scene::{Scene, TABLE_THICKNESS_M, Table};
pub use viewpoint::{
    DEFAULT_MAX_VIEW_DISTANCE_M, DEFAULT_MAX_VIEW_ELEVATION_DEG, DEFAULT_MIN_VIEW_DISTANCE_M,
    DEFAULT_MIN_VIEW_ELEVATION_DEG, ViewpointSampler, look_target, random_viewpoints,
    viewpoint_on_sphere,
};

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
