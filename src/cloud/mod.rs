//! Point clouds: the [`Cloud`] type that carries its frame and viewpoint,
//! file IO ([`io`]: PLY, PCD, XYZ) and the paper's step 1 filters ([`filter`]:
//! distance filter, voxel grid, RANSAC table removal, object clustering).

pub mod filter;
pub mod io;
pub mod synthetic;

pub use io::CloudError;

use std::borrow::Cow;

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

/// Where a [`Cloud`]'s "up" came from (printed in the grasp JSON as `up_source`).
#[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum UpSource {
    /// World +Z (scene.md): the cloud's pose is known (a non-identity PCD
    /// `VIEWPOINT`, a world-frame file, or `plan --camera`).
    WorldZ,
    /// The camera's −Y (image up): a camera-frame cloud with no pose at all,
    /// whose world frame is the camera frame.
    CameraMinusY,
    /// Given by the user (`plan --up X,Y,Z`, [`Cloud::with_up`]).
    Given,
    /// The normal of the support plane step 1 removed (set by the planner,
    /// never by a reader: the table is the better witness of up in a scan).
    SupportPlane,
}

/// A point cloud that knows its frame, the sensor pose it came from, and up.
///
/// Points are metres in [`Cloud::frame`]. `world_from_camera` is the sensor
/// pose (paper step 2: `p_world = world_from_camera * p_camera`); it is `None`
/// for a camera-frame cloud whose pose is unknown (a PCD file with the default
/// identity `VIEWPOINT`, or a PLY/XYZ file), in which case the world frame is
/// taken to be the camera frame and "up" is the camera's −Y (image up).
/// Up is one field, [`Cloud::up_in_world`], set by the constructors from that
/// rule and overridden by [`Cloud::with_up`] (`plan --up`).
#[derive(Debug, Clone, PartialEq)]
pub struct Cloud {
    /// The points, metres, in `frame`. Always finite (readers drop the rest).
    pub points: Vec<Point3>,
    /// The frame of `points`.
    pub frame: CloudFrame,
    /// Sensor pose in the world, if known.
    pub world_from_camera: Option<Isometry3>,
    /// "Up" in the world frame, unit: fixes the principal axis's sign
    /// (scene.md), the level test of the table (step 1), and the axis used
    /// when PCA's is ambiguous (`PlannerParams::axis_fallback`). World +Z when
    /// the pose is known, the camera's −Y when it is not, or as given.
    pub up_in_world: Vector3,
    /// Where `up_in_world` came from.
    pub up_source: UpSource,
}

/// Up by scene.md's rule: world +Z when the pose is known, else the camera's −Y.
pub(crate) fn default_up(world_from_camera: Option<&Isometry3>) -> (Vector3, UpSource) {
    match world_from_camera {
        Some(_) => (Vector3::z(), UpSource::WorldZ),
        None => (-Vector3::y(), UpSource::CameraMinusY),
    }
}

impl Cloud {
    /// A camera-frame cloud with a known or unknown sensor pose.
    pub fn in_camera(points: Vec<Point3>, world_from_camera: Option<Isometry3>) -> Self {
        let (up_in_world, up_source) = default_up(world_from_camera.as_ref());
        Cloud {
            points,
            frame: CloudFrame::Camera,
            world_from_camera,
            up_in_world,
            up_source,
        }
    }

    /// A world-frame cloud seen from a sensor at `world_from_camera`.
    pub fn in_world(points: Vec<Point3>, world_from_camera: Isometry3) -> Self {
        Cloud {
            points,
            frame: CloudFrame::World,
            world_from_camera: Some(world_from_camera),
            up_in_world: Vector3::z(),
            up_source: UpSource::WorldZ,
        }
    }

    /// The same cloud with up given (`plan --up X,Y,Z`), normalised; `None`
    /// when `up_in_world` is zero or not finite.
    pub fn with_up(mut self, up_in_world: Vector3) -> Option<Cloud> {
        let norm = up_in_world.norm();
        if !(norm.is_finite() && norm > 0.0) {
            return None;
        }
        self.up_in_world = up_in_world / norm;
        self.up_source = UpSource::Given;
        Some(self)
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

    /// The same points in the world frame, seen from a sensor moved to
    /// `camera_in_world` (metres). This is `plan --camera`: the points stay
    /// where they are, only P_s of eq. (3), the range gate's centre and the
    /// optical axis change. A cloud with a known pose keeps its sensor's
    /// orientation and its up. A cloud with none is declared a world-frame
    /// cloud (scene.md: world Z up), so up becomes world +Z, and the sensor
    /// is turned to look at the points' centroid (the optical axis picks the
    /// object among the clusters, step 1). Up given by [`Cloud::with_up`]
    /// is kept.
    pub fn with_camera_at(&self, camera_in_world: Point3) -> Cloud {
        let points = self.points_in_world();
        let (world_from_camera, up_in_world, up_source) = match self.world_from_camera {
            Some(pose) => (
                Isometry3::from_parts(camera_in_world.coords.into(), pose.rotation),
                self.up_in_world,
                self.up_source,
            ),
            None => {
                let (up, source) = match self.up_source {
                    UpSource::Given => (self.up_in_world, UpSource::Given),
                    _ => (Vector3::z(), UpSource::WorldZ),
                };
                (look_at_centroid(&points, camera_in_world, &up), up, source)
            }
        };
        Cloud {
            points,
            frame: CloudFrame::World,
            world_from_camera: Some(world_from_camera),
            up_in_world,
            up_source,
        }
    }

    /// The points in the world frame (paper step 2).
    pub fn points_in_world(&self) -> Vec<Point3> {
        self.world_points().into_owned()
    }

    /// The points in the world frame, metres, borrowed when they are already
    /// in it (no copy of a 200 000-point cloud), transformed otherwise.
    pub fn world_points(&self) -> Cow<'_, [Point3]> {
        match self.frame {
            CloudFrame::World => Cow::Borrowed(&self.points),
            CloudFrame::Camera => {
                let world_from_camera = self.world_from_camera_or_identity();
                Cow::Owned(self.points.iter().map(|p| world_from_camera * p).collect())
            }
        }
    }
}

/// A camera pose at `camera_in_world` looking at the centroid of `points`
/// (optical +Z toward it, image −Y as close to `up_in_world` as the view
/// allows); the camera's own orientation when there is nothing to look at.
fn look_at_centroid(
    points: &[Point3],
    camera_in_world: Point3,
    up_in_world: &Vector3,
) -> Isometry3 {
    let translation =
        Isometry3::translation(camera_in_world.x, camera_in_world.y, camera_in_world.z);
    if points.is_empty() {
        return translation;
    }
    let sum = points
        .iter()
        .fold(Vector3::zeros(), |acc, p| acc + p.coords);
    let centroid = Point3::from(sum / points.len() as f64);
    let view = centroid - camera_in_world;
    // Image −Y is up: the camera's +Y is −up, projected off the view axis.
    let down = -up_in_world;
    let ok = view.norm() > 1e-9 && view.cross(&down).norm() > 1e-9 * view.norm();
    if !ok || !view.iter().all(|c| c.is_finite()) {
        return translation;
    }
    // face_towards: +Z toward the target, +Y as close to `up` given.
    Isometry3::face_towards(&camera_in_world, &centroid, &down)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn up_follows_the_pose_rule_and_with_up_overrides_it() {
        let pts = vec![Point3::new(0.0, 0.0, 1.0), Point3::new(0.1, 0.0, 1.0)];
        let c = Cloud::in_camera(pts.clone(), None);
        assert_eq!(
            (c.up_in_world, c.up_source),
            (-Vector3::y(), UpSource::CameraMinusY)
        );
        let posed = Cloud::in_camera(pts.clone(), Some(Isometry3::translation(0.0, 0.0, 1.0)));
        assert_eq!(
            (posed.up_in_world, posed.up_source),
            (Vector3::z(), UpSource::WorldZ)
        );
        let given = c
            .clone()
            .with_up(Vector3::new(0.0, 0.0, 3.0))
            .expect("non-zero");
        assert_eq!(
            (given.up_in_world, given.up_source),
            (Vector3::z(), UpSource::Given)
        );
        assert!(c.clone().with_up(Vector3::zeros()).is_none());
        assert!(c.with_up(Vector3::new(f64::NAN, 0.0, 1.0)).is_none());
    }

    /// `plan --camera` on a cloud with no pose: a world-frame cloud, up +Z,
    /// the sensor at the given point looking at the centroid, image up = +Z.
    #[test]
    fn camera_on_a_poseless_cloud_makes_it_world_z_up_looking_at_the_centroid() {
        let pts = vec![Point3::new(0.0, 0.0, 0.1), Point3::new(0.0, 0.0, 0.3)];
        let moved = Cloud::in_camera(pts.clone(), None).with_camera_at(Point3::new(1.0, 0.0, 0.2));
        assert_eq!(moved.frame, CloudFrame::World);
        assert_eq!(moved.points, pts);
        assert_eq!(
            (moved.up_in_world, moved.up_source),
            (Vector3::z(), UpSource::WorldZ)
        );
        let pose = moved.world_from_camera.expect("a pose now");
        let forward = pose * Vector3::z();
        assert!((forward - -Vector3::x()).norm() < 1e-12, "{forward:?}");
        let image_down = pose * Vector3::y();
        assert!(
            (image_down - -Vector3::z()).norm() < 1e-12,
            "{image_down:?}"
        );
        assert!((moved.camera_in_world() - Point3::new(1.0, 0.0, 0.2)).norm() < 1e-12);
    }
}
