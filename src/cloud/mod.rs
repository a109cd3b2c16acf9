//! Point clouds: the [`Cloud`] type that carries its frame and viewpoint,
//! file IO ([`io`]: PLY, PCD, XYZ) and the paper's step 1 filters ([`filter`]:
//! distance filter, voxel grid, RANSAC table removal, object clustering).

pub mod filter;
pub mod io;
pub mod synthetic;

pub use io::CloudError;

use crate::geom::{Isometry3, Point3, Vector3};

/// The frame a [`Cloud`]'s points are expressed in.
#[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum CloudFrame {
    /// The sensor's optical frame (scene.md): +Z forward, +X right, +Y down.
    Camera,
    /// The world frame (scene.md): Z up, table top at z = 0.
    World,
}

/// A point cloud that knows its frame and the sensor pose it came from.
///
/// Points are metres in [`Cloud::frame`]. `world_from_camera` is the sensor
/// pose (paper step 2: `p_world = world_from_camera * p_camera`); it is `None`
/// for a camera-frame cloud whose pose is unknown (a PCD file with the default
/// identity `VIEWPOINT`, or a PLY/XYZ file), in which case the world frame is
/// taken to be the camera frame and "up" is the camera's −Y (image up).
#[derive(Debug, Clone, PartialEq)]
pub struct Cloud {
    /// The points, metres, in `frame`. Always finite (readers drop the rest).
    pub points: Vec<Point3>,
    /// The frame of `points`.
    pub frame: CloudFrame,
    /// Sensor pose in the world, if known.
    pub world_from_camera: Option<Isometry3>,
    /// "Up" in the world frame when it is known otherwise than by the rule of
    /// [`Cloud::up_in_world`] (set by [`Cloud::with_camera_at`]); usually `None`.
    pub up_hint_in_world: Option<Vector3>,
}

impl Cloud {
    /// A camera-frame cloud with a known or unknown sensor pose.
    pub fn in_camera(points: Vec<Point3>, world_from_camera: Option<Isometry3>) -> Self {
        Cloud {
            points,
            frame: CloudFrame::Camera,
            world_from_camera,
            up_hint_in_world: None,
        }
    }

    /// A world-frame cloud seen from a sensor at `world_from_camera`.
    pub fn in_world(points: Vec<Point3>, world_from_camera: Isometry3) -> Self {
        Cloud {
            points,
            frame: CloudFrame::World,
            world_from_camera: Some(world_from_camera),
            up_hint_in_world: None,
        }
    }

    /// Number of points.
    pub fn len(&self) -> usize {
        self.points.len()
    }

    /// True when the cloud has no points.
    pub fn is_empty(&self) -> bool {
        self.points.is_empty()
    }

    /// The sensor pose, identity when unknown (world = camera frame).
    pub fn world_from_camera_or_identity(&self) -> Isometry3 {
        self.world_from_camera.unwrap_or_else(Isometry3::identity)
    }

    /// The sensor's optical centre in the world frame, metres.
    pub fn camera_in_world(&self) -> Point3 {
        self.world_from_camera_or_identity() * Point3::origin()
    }

    /// "Up" in the world frame: world +Z when the pose is known, else the
    /// camera's −Y (scene.md: the sign convention of the principal axis).
    pub fn up_in_world(&self) -> Vector3 {
        if let Some(up) = self.up_hint_in_world {
            return up;
        }
        match self.world_from_camera {
            Some(_) => Vector3::z(),
            None => -Vector3::y(),
        }
    }

    /// The same points in the world frame, seen from a sensor moved to
    /// `camera_in_world` (metres; the sensor's orientation is kept). This is
    /// `plan --camera`: the points stay where they are, only P_s of eq. (3)
    /// and the range gate's centre change. Up stays what it was.
    pub fn with_camera_at(&self, camera_in_world: Point3) -> Cloud {
        let rotation = self.world_from_camera_or_identity().rotation;
        Cloud {
            points: self.points_in_world(),
            frame: CloudFrame::World,
            world_from_camera: Some(Isometry3::from_parts(
                camera_in_world.coords.into(),
                rotation,
            )),
            up_hint_in_world: Some(self.up_in_world()),
        }
    }

    /// The points in the world frame (paper step 2).
    pub fn points_in_world(&self) -> Vec<Point3> {
        match self.frame {
            CloudFrame::World => self.points.clone(),
            CloudFrame::Camera => {
                let world_from_camera = self.world_from_camera_or_identity();
                self.points.iter().map(|p| world_from_camera * p).collect()
            }
        }
    }
}
