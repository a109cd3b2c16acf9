//! Camera rigs (paper Sec. V, eq. 7) and viewpoint helpers for experiments.

use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

use super::{DepthCamera, Intrinsics, NoiseModel, RayScene, Scene, SensorError};
use crate::cloud::Cloud;
use crate::geom::{Isometry3, Point3, Vector3};
use crate::objects::ObjectModel;

/// Default pose of the hand camera in the end-effector frame: 4 cm along the end-effector's
/// +X, axes aligned (no rotation).
///
/// End-effector (EE) frame convention used here: +Z is the tool axis (the direction the palm
/// travels), so the hand camera looks along the tool axis from beside the fingers.
pub const DEFAULT_EE_FROM_HAND_CAMERA: [f64; 3] = [0.04, 0.0, 0.0];

/// `ee_from_hand_camera` of [`DEFAULT_EE_FROM_HAND_CAMERA`] as an isometry.
pub fn default_ee_from_hand_camera() -> Isometry3 {
    let [x, y, z] = DEFAULT_EE_FROM_HAND_CAMERA;
    Isometry3::translation(x, y, z)
}

/// A single eye-in-hand camera (paper Secs. II–IV: one partial view).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SingleRig {
    /// The camera, pose `world_from_camera`.
    pub camera: DepthCamera,
}

impl SingleRig {
    /// An eye-in-hand camera at `world_from_ee * ee_from_hand_camera` (the hand row of eq. 7).
    pub fn eye_in_hand(
        world_from_ee: Isometry3,
        ee_from_hand_camera: Isometry3,
        intrinsics: Intrinsics,
    ) -> Self {
        SingleRig {
            camera: DepthCamera::new(intrinsics, world_from_ee * ee_from_hand_camera),
        }
    }

    /// Renders one frame and returns the camera-frame cloud (carrying `world_from_camera`).
    pub fn scan(
        &self,
        scene: &RayScene,
        noise: &NoiseModel,
        seed: u64,
    ) -> Result<Cloud, SensorError> {
        scene
            .render_depth(&self.camera, noise, seed)?
            .to_cloud(&self.camera)
    }
}

/// Where the fixed head camera of a PR2- or Baxter-like robot sits (paper Sec. V, Figs. 15
/// and 17): behind the table along world −X, high, looking down at the table.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct HeadCameraParams {
    /// Height of the camera above the table top, metres (default 1.35).
    pub height_m: f64,
    /// Distance of the camera behind the looked-at point along world −X, metres (default 0.7).
    pub back_m: f64,
    /// Point the head camera looks at, world frame, metres (default (0, 0, 0.1): just above
    /// the table centre, where objects stand).
    pub target_in_world: Point3,
}

impl Default for HeadCameraParams {
    fn default() -> Self {
        HeadCameraParams {
            height_m: 1.35,
            back_m: 0.7,
            target_in_world: Point3::new(0.0, 0.0, 0.1),
        }
    }
}

impl HeadCameraParams {
    /// The head camera: at `target + (−back_m, 0, ·)` with height `height_m` above the table,
    /// looking at `target_in_world` (pose `T_head` of eq. 7, here in the world = base frame).
    pub fn camera(&self, intrinsics: Intrinsics) -> Result<DepthCamera, SensorError> {
        let t = self.target_in_world;
        let eye = Point3::new(t.x - self.back_m, t.y, self.height_m);
        DepthCamera::look_at(eye, t, intrinsics)
    }
}

/// The dual-camera rig of paper Sec. V: a fixed head camera and a camera on the hand.
///
/// Paper eq. (7): `T_head = T_HESCS→BCS` and `T_hand = T_HASCS→ECS · T_ECS→BCS`, here
/// `world_from_head_camera` and `world_from_hand_camera = world_from_ee * ee_from_hand_camera`
/// (the robot base frame is taken as the world frame).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct DualRig {
    /// The fixed head camera.
    pub head: DepthCamera,
    /// The hand camera.
    pub hand: DepthCamera,
}

/// What the dual rig sees (paper Sec. V-A, Fig. 18).
#[derive(Debug, Clone, PartialEq)]
pub struct DualScan {
    /// The head camera's cloud, camera frame, carrying `world_from_head_camera`.
    pub head: Cloud,
    /// The hand camera's cloud, camera frame, carrying `world_from_hand_camera`.
    pub hand: Cloud,
    /// The fused "big" partial cloud (Fig. 18 g): both clouds moved to the world frame and
    /// concatenated (head points first). It carries the **hand** camera's pose as its
    /// viewpoint (the paper's first viewpoint q_θ0 is the hand camera); the head camera's is
    /// in `head.world_from_camera`.
    pub fused_in_world: Cloud,
}

impl DualRig {
    /// A head camera from `head` and a hand camera at `world_from_ee * ee_from_hand_camera`
    /// (eq. 7).
    pub fn new(
        head: &HeadCameraParams,
        world_from_ee: Isometry3,
        ee_from_hand_camera: Isometry3,
        intrinsics: Intrinsics,
    ) -> Result<Self, SensorError> {
        Ok(DualRig {
            head: head.camera(intrinsics)?,
            hand: DepthCamera::new(intrinsics, world_from_ee * ee_from_hand_camera),
        })
    }

    /// A head camera from `head` and a hand camera at `hand_eye_in_world` looking at
    /// `hand_target_in_world`; the end-effector pose that puts the hand camera there is
    /// [`DualRig::world_from_ee`].
    pub fn looking_at(
        head: &HeadCameraParams,
        hand_eye_in_world: Point3,
        hand_target_in_world: Point3,
        intrinsics: Intrinsics,
    ) -> Result<Self, SensorError> {
        Ok(DualRig {
            head: head.camera(intrinsics)?,
            hand: DepthCamera::look_at(hand_eye_in_world, hand_target_in_world, intrinsics)?,
        })
    }

    /// The end-effector pose for the hand camera mounted at `ee_from_hand_camera` (e.g.
    /// [`default_ee_from_hand_camera`]): `world_from_ee = world_from_hand_camera *
    /// ee_from_hand_camera⁻¹` (eq. 7 solved for the arm pose).
    pub fn world_from_ee(&self, ee_from_hand_camera: &Isometry3) -> Isometry3 {
        self.hand.world_from_camera * ee_from_hand_camera.inverse()
    }

    /// Renders both cameras and fuses their clouds in the world frame (paper Sec. V-A).
    /// The head camera uses `seed`, the hand camera a seed derived from it, so their noise is
    /// independent.
    pub fn scan(
        &self,
        scene: &RayScene,
        noise: &NoiseModel,
        seed: u64,
    ) -> Result<DualScan, SensorError> {
        let head = scene
            .render_depth(&self.head, noise, seed)?
            .to_cloud(&self.head)?;
        let hand_seed = seed ^ 0xd1b5_4a32_d192_ed03;
        let hand = scene
            .render_depth(&self.hand, noise, hand_seed)?
            .to_cloud(&self.hand)?;
        let mut points = head.points_in_world();
        points.extend(hand.points_in_world());
        let fused_in_world = Cloud::in_world(points, self.hand.world_from_camera);
        Ok(DualScan {
            head,
            hand,
            fused_in_world,
        })
    }
}

/// Renders both cameras of `rig` on `scene` (builds the BVH once for both) and fuses their
/// clouds: see [`DualRig::scan`].
pub fn scan_dual(
    rig: &DualRig,
    scene: &Scene,
    noise: &NoiseModel,
    seed: u64,
) -> Result<DualScan, SensorError> {
    rig.scan(&RayScene::new(scene)?, noise, seed)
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

/// Ranges of [`random_viewpoints`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ViewpointParams {
    /// Point the cameras look at, world frame, metres (default (0, 0, 0.1)).
    pub target_in_world: Point3,
    /// Nearest camera distance from the target, metres (default 0.5).
    pub min_distance_m: f64,
    /// Farthest camera distance from the target, metres (default 0.8).
    pub max_distance_m: f64,
    /// Lowest elevation above the horizontal, radians (default 20°).
    pub min_elevation_rad: f64,
    /// Highest elevation, radians (default 60°).
    pub max_elevation_rad: f64,
}

impl Default for ViewpointParams {
    fn default() -> Self {
        ViewpointParams {
            target_in_world: Point3::new(0.0, 0.0, 0.1),
            min_distance_m: 0.5,
            max_distance_m: 0.8,
            min_elevation_rad: 20.0_f64.to_radians(),
            max_elevation_rad: 60.0_f64.to_radians(),
        }
    }
}

/// `n` camera positions around `params.target_in_world` (world frame, metres): azimuth
/// uniform in [0, 2π), elevation and distance uniform in their ranges, drawn from
/// `ChaCha8Rng::seed_from_u64(seed)` (same seed, same viewpoints).
pub fn random_viewpoints(
    seed: u64,
    n: usize,
    params: &ViewpointParams,
) -> Result<Vec<Point3>, SensorError> {
    let bad = |field, value, reason| {
        Err(SensorError::InvalidViewpoint {
            field,
            value,
            reason,
        })
    };
    let p = params;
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
            viewpoint_on_sphere(p.target_in_world, d, az, el)
        })
        .collect())
}

/// Default distance of the `scan` camera from the looked-at point, metres: a hand camera at
/// grasp-planning range, beyond the sensor's 0.35 m minimum depth.
pub const DEFAULT_SCAN_DISTANCE_M: f64 = 0.6;

/// Default elevation of the `scan` camera above the horizontal, degrees: a hand camera looking
/// down at the object as a robot arm above a table would (the paper's views, Fig. 9).
pub const DEFAULT_SCAN_ELEVATION_DEG: f64 = 35.0;

/// Which rig [`scan_object`] renders.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum RigKind {
    /// One eye-in-hand camera ([`SingleRig`]).
    #[default]
    Single,
    /// A fixed head camera plus the hand camera ([`DualRig`], paper Sec. V).
    Dual,
}

/// What [`scan_object`] renders: camera placement, rig, noise and seed.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ScanParams {
    /// The (hand) camera's position, world frame, metres (default: `distance_m` from the
    /// looked-at point at `elevation_rad` above the horizontal, on the world +X side).
    pub camera_in_world: Option<Point3>,
    /// The point the (hand) camera looks at, world frame, metres (default: the centre of the
    /// object's bounding box). The dual rig's head camera looks at it too.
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

/// The (hand) camera's eye and target for `model` standing at the origin under `params`,
/// world frame, metres: see [`ScanParams::camera_in_world`] and
/// [`ScanParams::look_at_in_world`].
pub fn scan_view(model: &ObjectModel, params: &ScanParams) -> (Point3, Point3) {
    let target = params.look_at_in_world.unwrap_or_else(|| {
        let (lo, hi) = model.bounding_box();
        nalgebra::center(&lo, &hi)
    });
    let eye = params.camera_in_world.unwrap_or_else(|| {
        viewpoint_on_sphere(target, params.distance_m, 0.0, params.elevation_rad)
    });
    (eye, target)
}

/// Ray-casts `model` standing on the default table at the origin (scene.md) with the rig of
/// `params`: the command-line `pcagrasp scan`.
///
/// The single rig gives one camera-frame cloud; the dual rig ([`DualRig::looking_at`]) gives
/// the head and hand clouds and the fused world-frame cloud of [`DualRig::scan`].
///
/// Errors: [`SensorError::DegenerateLookAt`] when the camera sits on the looked-at point,
/// [`SensorError::InvalidSurface`] for an unusable object, and the camera and noise checks of
/// [`RayScene::render_depth`].
pub fn scan_object(model: &ObjectModel, params: &ScanParams) -> Result<ObjectScan, SensorError> {
    let (eye, target) = scan_view(model, params);
    let scene = RayScene::new(&Scene::table_and_object(model.clone()))?;
    match params.rig {
        RigKind::Single => {
            let camera = DepthCamera::look_at(eye, target, params.intrinsics)?;
            SingleRig { camera }
                .scan(&scene, &params.noise, params.seed)
                .map(ObjectScan::Single)
        }
        RigKind::Dual => {
            let head = HeadCameraParams {
                target_in_world: target,
                ..params.head
            };
            DualRig::looking_at(&head, eye, target, params.intrinsics)?
                .scan(&scene, &params.noise, params.seed)
                .map(|scan| ObjectScan::Dual(Box::new(scan)))
        }
    }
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
        let params = ViewpointParams::default();
        let a = random_viewpoints(3, 50, &params).unwrap();
        assert_eq!(a, random_viewpoints(3, 50, &params).unwrap());
        assert_ne!(a, random_viewpoints(4, 50, &params).unwrap());
        for p in &a {
            let d = p - params.target_in_world;
            let el = (d.z / d.norm()).asin();
            assert!((0.5 - 1e-9..=0.8 + 1e-9).contains(&d.norm()));
            assert!(el >= params.min_elevation_rad - 1e-9 && el <= params.max_elevation_rad + 1e-9);
        }
        let bad = ViewpointParams {
            max_distance_m: 0.1,
            ..params
        };
        assert!(matches!(
            random_viewpoints(0, 1, &bad),
            Err(SensorError::InvalidViewpoint {
                field: "max_distance_m",
                ..
            })
        ));
    }

    #[test]
    fn head_camera_is_high_behind_and_looks_down() {
        let cam = HeadCameraParams::default()
            .camera(Intrinsics::default())
            .unwrap();
        let eye = cam.eye_in_world();
        crate::sensor::assert_near!(eye, Point3::new(-0.7, 0.0, 1.35), epsilon = 1e-12);
        let forward = cam.world_from_camera.rotation * Vector3::z();
        assert!(forward.z < -0.5 && forward.x > 0.0);
    }

    #[test]
    fn eye_in_hand_composes_eq7() {
        let world_from_ee =
            Isometry3::new(Vector3::new(0.3, -0.2, 0.5), Vector3::new(0.1, 2.0, -0.3));
        let ee_from_cam =
            Isometry3::new(Vector3::new(0.04, 0.0, 0.01), Vector3::new(0.0, 0.0, 0.2));
        let rig = SingleRig::eye_in_hand(world_from_ee, ee_from_cam, Intrinsics::default());
        let p_cam = Point3::new(0.01, 0.02, 0.5);
        crate::sensor::assert_near!(
            rig.camera.world_from_camera * p_cam,
            world_from_ee * (ee_from_cam * p_cam),
            epsilon = 1e-12
        );
        let dual = DualRig::new(
            &HeadCameraParams::default(),
            world_from_ee,
            ee_from_cam,
            Intrinsics::default(),
        )
        .unwrap();
        assert_eq!(dual.hand.world_from_camera, rig.camera.world_from_camera);
        crate::sensor::assert_near!(
            dual.world_from_ee(&ee_from_cam).translation.vector,
            world_from_ee.translation.vector,
            epsilon = 1e-12
        );
    }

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
