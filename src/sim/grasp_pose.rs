//! [`GraspPose`]: the pose fields of a contract grasp that physics executes, and where it
//! puts the palm of a given gripper.

use crate::geom::{Isometry3, UnitQuaternion, Vector3};
use crate::planner::{Grasp, GraspError, GraspFrame};
use crate::sim::gripper::Gripper;

/// The pose fields of a contract grasp, validated, in the world frame: what physics executes.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct GraspPose {
    /// Grasp centre, metres.
    pub position: Vector3,
    /// Unit direction the palm travels along.
    pub approach: Vector3,
    /// Unit direction the fingers close along, exactly orthogonal to `approach`.
    pub closing: Vector3,
    /// Distance between the contact sides, metres.
    pub width: f64,
}

impl TryFrom<&Grasp> for GraspPose {
    type Error = GraspError;

    /// The pose of an `ok` grasp that passes [`Grasp::validate`] and is in the world frame;
    /// `closing` is then made exactly orthogonal to `approach` (the contract allows 1e-3).
    fn try_from(g: &Grasp) -> Result<GraspPose, GraspError> {
        g.validate()?;
        let bad = |field: &'static str, reason: &str| GraspError {
            field,
            reason: reason.to_owned(),
        };
        if g.frame != GraspFrame::World {
            return Err(bad("frame", "physics executes world-frame grasps only"));
        }
        let pose = (g.position, g.approach, g.closing, g.width);
        let (Some(position), Some(approach), Some(closing), Some(width)) = pose else {
            return Err(bad("status", "a `no_grasp` has no pose to execute"));
        };
        let approach = Vector3::from(approach).normalize();
        let closing = Vector3::from(closing);
        let closing = (closing - approach * approach.dot(&closing)).normalize();
        Ok(GraspPose {
            position: Vector3::from(position),
            approach,
            closing,
            width,
        })
    }
}

impl GraspPose {
    /// `world_from_palm` with the TCP at `position`, gripper approach/closing on the grasp's.
    pub(super) fn world_from_palm(&self, gripper: &Gripper) -> Isometry3 {
        let a_p = Vector3::from(gripper.approach_in_palm);
        let c_p = Vector3::from(gripper.closing_in_palm);
        let palm_basis = nalgebra::Matrix3::from_columns(&[c_p.cross(&a_p), c_p, a_p]);
        let world_basis = nalgebra::Matrix3::from_columns(&[
            self.closing.cross(&self.approach),
            self.closing,
            self.approach,
        ]);
        let rot = nalgebra::Rotation3::from_matrix_unchecked(world_basis * palm_basis.transpose());
        let rot = UnitQuaternion::from_rotation_matrix(&rot);
        let tcp = Vector3::from(gripper.tcp_in_palm);
        Isometry3::from_parts((self.position - rot * tcp).into(), rot)
    }
}
