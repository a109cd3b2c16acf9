//! Camera rigs (paper Sec. V, eq. 7): the single eye-in-hand camera and the head + hand pair.

use super::camera::{DepthCamera, Intrinsics};
use super::error::SensorError;
use super::noise::NoiseModel;
use super::raycast::RayScene;
use crate::cloud::Cloud;
use crate::geom::{Isometry3, Point3};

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
    /// The hand camera uses `seed`, as the single eye-in-hand camera does, so the hand cloud
    /// of a dual scan is the single rig's cloud of the same camera pose and seed, and the
    /// rigs compare on the same view and the same noise (README "What physics says": the
    /// two rigs differ only by the head camera); the head camera uses a seed derived from
    /// it, so the two cameras' noise is independent.
    pub fn scan(
        &self,
        scene: &RayScene,
        noise: &NoiseModel,
        seed: u64,
    ) -> Result<DualScan, SensorError> {
        let head_seed = seed ^ 0xd1b5_4a32_d192_ed03;
        let head = scene
            .render_depth(&self.head, noise, head_seed)?
            .to_cloud(&self.head)?;
        let hand = SingleRig { camera: self.hand }.scan(scene, noise, seed)?;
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

#[cfg(test)]
mod tests {
    use super::*;
    use crate::geom::Vector3;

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
}
