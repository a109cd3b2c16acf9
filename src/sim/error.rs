//! Errors of the physics area: loading a gripper ([`GripperLoadError`]) and running a trial
//! ([`SimError`]). A grasp that fails in physics is a [`TrialOutcome`](super::TrialOutcome),
//! never an error.

use std::path::PathBuf;

use crate::planner::GraspError;
use crate::sim::outcome::Phase;

/// Why a gripper URDF could not be loaded. Every variant names the file.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum GripperLoadError {
    /// The file could not be read or parsed as URDF.
    #[error("{urdf}: cannot load URDF: {message}")]
    Parse {
        /// The URDF file.
        urdf: PathBuf,
        /// The loader's message.
        message: String,
    },
    /// A required joint is missing (there must be exactly two prismatic finger joints).
    #[error("{urdf}: missing joint: {joint}")]
    MissingJoint {
        /// The URDF file.
        urdf: PathBuf,
        /// Which joint is missing, in words.
        joint: String,
    },
    /// A link a joint refers to is missing, or was dropped by the loader.
    #[error("{urdf}: missing link `{link}`")]
    MissingLink {
        /// The URDF file.
        urdf: PathBuf,
        /// The link name.
        link: String,
    },
    /// A finger link has no collision shape (a mesh that failed to load is dropped silently
    /// by rapier3d-urdf, so this catches it).
    #[error("{urdf}: link `{link}` has no collision shape (missing or unreadable mesh?)")]
    NoCollider {
        /// The URDF file.
        urdf: PathBuf,
        /// The link name.
        link: String,
    },
    /// The two finger joints are not a parallel jaw (same parent, opposite axes,
    /// positive stroke, mimic 1:1).
    #[error("{urdf}: not a parallel-jaw gripper: {reason}")]
    NotParallelJaw {
        /// The URDF file.
        urdf: PathBuf,
        /// What is wrong.
        reason: String,
    },
}

/// A trial that could not be run: bad input or a numerical failure. Outcomes (refused,
/// unreachable, dropped) are never errors.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum SimError {
    /// The grasp breaks the contract ([`Grasp::validate`](crate::planner::Grasp::validate)),
    /// or is not in the world frame.
    #[error(transparent)]
    InvalidGrasp(#[from] GraspError),
    /// The object model cannot be simulated.
    #[error("object `{object}`: {reason}")]
    InvalidObject {
        /// Object name.
        object: String,
        /// What is wrong.
        reason: String,
    },
    /// A trial parameter is out of range.
    #[error("trial parameter `{field}`: {reason}")]
    InvalidParams {
        /// The field.
        field: &'static str,
        /// What is wrong.
        reason: String,
    },
    /// A body state became NaN or infinite.
    #[error("non-finite state of the {body} at step {step} ({phase:?})")]
    NonFinite {
        /// Step number (0-based, counted from the first settle step).
        step: u64,
        /// Phase of the trial.
        phase: Phase,
        /// Which body.
        body: &'static str,
    },
    /// parry cannot test two shapes for intersection.
    #[error("unsupported shape pair in the pre-grasp check: {0}")]
    Unsupported(String),
}
