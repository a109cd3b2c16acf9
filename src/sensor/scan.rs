//! One object on the table seen by either rig: [`scan_object`] (the command-line
//! `pcagrasp scan`) and [`scan_object_in`] (the same on a prebuilt [`RayScene`], which the
//! experiment runner reuses across viewpoints).

use std::path::{Path, PathBuf};

use super::camera::{DepthCamera, Intrinsics};
use super::error::SensorError;
use super::noise::NoiseModel;
use super::raycast::RayScene;
use super::rig::{DualRig, DualScan, HeadCameraParams, SingleRig};
use super::scene::Scene;
use super::viewpoint::{look_target, viewpoint_on_sphere};
use crate::cloud::Cloud;
use crate::geom::Point3;
use crate::objects::ObjectModel;

/// Default distance of the `scan` camera from the looked-at point, metres: a hand camera at
/// grasp-planning range, beyond the sensor's 0.35 m minimum depth.
pub const DEFAULT_SCAN_DISTANCE_M: f64 = 0.6;

/// Default elevation of the `scan` camera above the horizontal, degrees: a hand camera looking
/// down at the object as a robot arm above a table would (the paper's views, Fig. 9).
pub const DEFAULT_SCAN_ELEVATION_DEG: f64 = 35.0;

/// Which camera rig scans the object (paper Secs. II–IV: single; Sec. V: dual). Written
/// `single` / `dual` in experiment files (serde) and on the command line (`--rig`).
#[derive(
    Debug,
    Clone,
    Copy,
    PartialEq,
    Eq,
    Default,
    serde::Serialize,
    serde::Deserialize,
    clap::ValueEnum,
)]
#[serde(rename_all = "snake_case")]
pub enum RigKind {
    /// One eye-in-hand camera at the viewpoint, looking at the object ([`SingleRig`]).
    #[default]
    Single,
    /// A fixed head camera plus the hand camera at the viewpoint, their clouds fused in the
    /// world frame ([`DualRig`], paper Sec. V).
    Dual,
}

/// What [`scan_object`] renders: camera placement, rig, noise and seed.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ScanParams {
    /// The (hand) camera's position, world frame, metres (default: `distance_m` from the
    /// looked-at point at `elevation_rad` above the horizontal, on the world +X side).
    pub camera_in_world: Option<Point3>,
    /// The point the (hand) camera looks at, world frame, metres (default: the centre of the
    /// object's bounding box, [`look_target`]). The dual rig's head camera looks at it too.
    pub look_at_in_world: Option<Point3>,
    /// Camera distance from the looked-at point when `camera_in_world` is `None`, metres
    /// (default [`DEFAULT_SCAN_DISTANCE_M`] = 0.6).
    pub distance_m: f64,
    /// Camera elevation above the horizontal when `camera_in_world` is `None`, radians
    /// (default [`DEFAULT_SCAN_ELEVATION_DEG`] = 35°).
    pub elevation_rad: f64,
    /// Single eye-in-hand camera or head + hand (default single).
    pub rig: RigKind,
    /// Depth noise (default the Nguyen et al. 2012 model, [`NoiseModel::kinect`]).
    pub noise: NoiseModel,
    /// Seed of the noise (default 0).
    pub seed: u64,
    /// Intrinsics of every camera (default: the contract's 640 × 480 Xtion).
    pub intrinsics: Intrinsics,
    /// The dual rig's head camera (its `target_in_world` is replaced by the looked-at point).
    pub head: HeadCameraParams,
}

impl Default for ScanParams {
    fn default() -> Self {
        ScanParams {
            camera_in_world: None,
            look_at_in_world: None,
            distance_m: DEFAULT_SCAN_DISTANCE_M,
            elevation_rad: DEFAULT_SCAN_ELEVATION_DEG.to_radians(),
            rig: RigKind::Single,
            noise: NoiseModel::kinect(),
            seed: 0,
            intrinsics: Intrinsics::default(),
            head: HeadCameraParams::default(),
        }
    }
}

/// The clouds of [`scan_object`].
#[derive(Debug, Clone, PartialEq)]
pub enum ObjectScan {
    /// The eye-in-hand camera's cloud, camera frame, carrying `world_from_camera`.
    Single(Cloud),
    /// Head and hand clouds (camera frames) and the fused world-frame cloud (boxed: three
    /// clouds).
    Dual(Box<DualScan>),
}

impl ObjectScan {
    /// The cloud the planner takes: the single camera's, or the dual rig's fused world-frame
    /// cloud (paper Sec. V-A).
    pub fn planning_cloud(&self) -> &Cloud {
        match self {
            ObjectScan::Single(cloud) => cloud,
            ObjectScan::Dual(dual) => &dual.fused_in_world,
        }
    }

    /// The clouds to write for the output path `output` (`dir/scene.pcd`): the single
    /// camera's cloud at `output`; the dual rig's head, hand and fused clouds at
    /// `dir/scene_head.pcd`, `dir/scene_hand.pcd` and `dir/scene_fused.pcd`.
    pub fn named_clouds(&self, output: &Path) -> Vec<(PathBuf, &Cloud)> {
        match self {
            ObjectScan::Single(cloud) => vec![(output.to_path_buf(), cloud)],
            ObjectScan::Dual(dual) => vec![
                (with_suffix(output, "head"), &dual.head),
                (with_suffix(output, "hand"), &dual.hand),
                (with_suffix(output, "fused"), &dual.fused_in_world),
            ],
        }
    }

    /// The first camera that returned no point (`"camera"` of the single rig, `"head"` or
    /// `"hand"`), e.g. a camera inside the object or facing away from everything.
    pub fn empty_camera(&self) -> Option<&'static str> {
        match self {
            ObjectScan::Single(cloud) => cloud.is_empty().then_some("camera"),
            ObjectScan::Dual(dual) => {
                if dual.head.is_empty() {
                    Some("head")
                } else {
                    dual.hand.is_empty().then_some("hand")
                }
            }
        }
    }
}

/// `dir/scene.pcd` + `head` -> `dir/scene_head.pcd` (the dual rig's output names).
fn with_suffix(path: &Path, suffix: &str) -> PathBuf {
    let stem = path
        .file_stem()
        .map(|s| s.to_string_lossy())
        .unwrap_or_default();
    let ext = path
        .extension()
        .map(|e| e.to_string_lossy())
        .unwrap_or_default();
    path.with_file_name(format!("{stem}_{suffix}.{ext}"))
}

/// The (hand) camera's eye and target for `model` standing at the origin under `params`,
/// world frame, metres: see [`ScanParams::camera_in_world`] and
/// [`ScanParams::look_at_in_world`].
pub fn scan_view(model: &ObjectModel, params: &ScanParams) -> (Point3, Point3) {
    let target = params
        .look_at_in_world
        .unwrap_or_else(|| look_target(model));
    let eye = params.camera_in_world.unwrap_or_else(|| {
        viewpoint_on_sphere(target, params.distance_m, 0.0, params.elevation_rad)
    });
    (eye, target)
}

/// Ray-casts `model` standing on the default table at the origin (scene.md) with the rig of
/// `params`: the command-line `pcagrasp scan`. Builds the [`RayScene`] and calls
/// [`scan_object_in`].
///
/// Errors: [`SensorError::InvalidSurface`] for an unusable object, else as
/// [`scan_object_in`].
pub fn scan_object(model: &ObjectModel, params: &ScanParams) -> Result<ObjectScan, SensorError> {
    let scene = RayScene::new(&Scene::table_and_object(model.clone()))?;
    scan_object_in(&scene, model, params)
}

/// Ray-casts `scene` (built from `model` standing at the origin, reused across scans) with
/// the rig of `params`, the camera placed by [`scan_view`].
///
/// The single rig gives one camera-frame cloud; the dual rig ([`DualRig::looking_at`], its
/// head camera aimed at the same point) gives the head and hand clouds and the fused
/// world-frame cloud of [`DualRig::scan`].
///
/// Errors: [`SensorError::DegenerateLookAt`] when the camera sits on the looked-at point, and
/// the camera and noise checks of [`RayScene::render_depth`].
pub fn scan_object_in(
    scene: &RayScene,
    model: &ObjectModel,
    params: &ScanParams,
) -> Result<ObjectScan, SensorError> {
    let (eye, target) = scan_view(model, params);
    match params.rig {
        RigKind::Single => {
            let camera = DepthCamera::look_at(eye, target, params.intrinsics)?;
            SingleRig { camera }
                .scan(scene, &params.noise, params.seed)
                .map(ObjectScan::Single)
        }
        RigKind::Dual => {
            let head = HeadCameraParams {
                target_in_world: target,
                ..params.head
            };
            DualRig::looking_at(&head, eye, target, params.intrinsics)?
                .scan(scene, &params.noise, params.seed)
                .map(|scan| ObjectScan::Dual(Box::new(scan)))
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::geom::{Isometry3, Vector3};

    #[test]
    fn scan_object_default_view_and_dual_head_target() {
        use crate::objects::SurfacePart;
        let can = ObjectModel {
            name: "can".into(),
            surface: vec![SurfacePart::Cylinder {
                body_from_part: Isometry3::translation(0.0, 0.0, 0.06),
                radius: 0.033,
                half_height: 0.06,
            }],
            convex_parts: vec![],
            mass_kg: 0.35,
            friction: 0.6,
        };
        let params = ScanParams {
            noise: NoiseModel::None,
            ..ScanParams::default()
        };
        let (eye, target) = scan_view(&can, &params);
        crate::sensor::assert_near!(target, Point3::new(0.0, 0.0, 0.06), epsilon = 1e-12);
        let offset = eye - target;
        assert!((offset.norm() - DEFAULT_SCAN_DISTANCE_M).abs() < 1e-12);
        let elevation = (offset.z / offset.norm()).asin();
        assert!((elevation - DEFAULT_SCAN_ELEVATION_DEG.to_radians()).abs() < 1e-12);
        assert!(offset.x > 0.0 && offset.y.abs() < 1e-12);

        let ObjectScan::Single(cloud) = scan_object(&can, &params).unwrap() else {
            panic!("single rig gives one cloud");
        };
        crate::sensor::assert_near!(cloud.camera_in_world(), eye, epsilon = 1e-12);
        assert!(!cloud.is_empty());

        let look_at = Point3::new(0.01, 0.02, 0.03);
        let dual = ScanParams {
            rig: RigKind::Dual,
            look_at_in_world: Some(look_at),
            ..params
        };
        let ObjectScan::Dual(scan) = scan_object(&can, &dual).unwrap() else {
            panic!("dual rig gives a DualScan");
        };
        let head_eye = scan.head.camera_in_world();
        crate::sensor::assert_near!(head_eye, Point3::new(-0.69, 0.02, 1.35), epsilon = 1e-12);
        let forward = scan.head.world_from_camera_or_identity().rotation * Vector3::z();
        crate::sensor::assert_near!(forward, (look_at - head_eye).normalize(), epsilon = 1e-9);
        assert_eq!(scan.fused_in_world.len(), scan.head.len() + scan.hand.len());

        let degenerate = ScanParams {
            camera_in_world: Some(look_at),
            ..dual
        };
        assert!(matches!(
            scan_object(&can, &degenerate),
            Err(SensorError::DegenerateLookAt { .. })
        ));
    }
}
