//! Physics validation in rapier3d: a two-finger gripper from URDF executes a
//! planned grasp; the outcome is measured (issue 4).
//!
//! - [`gripper`]: the gripper model loaded from URDF ([`Gripper`]).
//! - [`trial`]: the trial protocol ([`run_trial`], [`TrialParams`], [`TrialOutcome`]).
//!
//! rapier's glam `f32` types stay inside this module; the interface is nalgebra `f64`
//! ([`crate::geom`]) and the contract's [`Grasp`](crate::planner::Grasp).

pub mod gripper;

pub use gripper::{FingerJoint, Gripper, GripperLoadError};
#[cfg(any(test, feature = "fixtures"))]
pub mod fixtures;
pub mod trial;

pub use trial::{GraspPose, Phase, SimError, TrialOutcome, TrialParams, TrialStatus, run_trial};
