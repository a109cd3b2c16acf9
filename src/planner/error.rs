//! [`PlanError`]: bad input to the planner (never a planning failure, which
//! is a `no_grasp` grasp).

use super::params::PlannerParams;

/// Bad input to the planner. A grasp that cannot be found is not an error:
/// it is a [`Grasp`](super::Grasp) with `status: no_grasp`.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[non_exhaustive]
pub enum PlanError {
    /// A point has a NaN or infinite coordinate.
    #[error("point {index} is not finite")]
    NonFinite {
        /// Index of the first bad point.
        index: usize,
    },
    /// The camera position or up vector is not finite, or up is zero.
    #[error("{name} is not a finite{} vector", if *.name == "up_in_world" { " non-zero" } else { "" })]
    BadVector {
        /// `camera_in_world` or `up_in_world`.
        name: &'static str,
    },
    /// A parameter is out of range or does not parse.
    #[error("planner parameter {field}: {message}")]
    InvalidParams {
        /// The field.
        field: &'static str,
        /// What is wrong.
        message: String,
    },
    /// A `filter.*` parameter's value does not parse or is refused.
    #[error("planner parameter {key}: {message}")]
    InvalidParam {
        /// The key given.
        key: String,
        /// What is wrong.
        message: String,
    },
    /// A cloud of the two-camera planner (paper Sec. V) has no camera pose: both clouds must
    /// be placed in one world frame by eq. (7) (a PCD `VIEWPOINT` other than the identity).
    #[error(
        "the {camera} cloud has no camera pose (world_from_camera; a PCD VIEWPOINT other than the identity): the two-camera planner needs both cameras in one world frame"
    )]
    UnknownCameraPose {
        /// `head` or `hand`.
        camera: &'static str,
    },
    /// `--param` named a key that [`PlannerParams`] does not have.
    #[error("unknown planner parameter {key:?} (known: {}, selection, robust.<field>, filter.<distance|voxel|plane|cluster>.<field>, viewpoint.<field>)", PlannerParams::KEYS.join(", "))]
    UnknownParam {
        /// The key given.
        key: String,
    },
}
