//! Physics validation in rapier3d: a two-finger gripper from URDF executes a planned grasp
//! and the outcome is measured (README, "Physics trial protocol").
//!
//! - [`gripper`]: the gripper model loaded from URDF ([`Gripper`]).
//! - [`params`]: the trial's tuning ([`TrialParams`]).
//! - [`trial`]: the trial protocol, one function per phase ([`run_trial`]).
//! - [`outcome`]: what a trial reports ([`TrialOutcome`], [`TrialStatus`], [`Phase`]).
//! - [`replay`]: what a second simulator needs to replay a trial (`crosscheck/`).
//! - [`error`]: the area's errors ([`SimError`], [`GripperLoadError`]).
//! - [`GraspPose`]: the pose fields of a contract grasp that physics executes.
//! - `world` and `hand` (private): the rapier world of one trial, and the gripper in it.
//!
//! rapier's glam `f32` types stay inside this module; the interface is nalgebra `f64`
//! ([`crate::geom`]) and the contract's [`Grasp`](crate::planner::Grasp).

mod contacts;
mod depth;
pub mod error;
#[cfg(any(test, feature = "fixtures"))]
pub mod fixtures;
mod grasp_pose;
pub mod gripper;
mod hand;
pub mod outcome;
pub mod params;
pub mod replay;
pub mod trial;
mod world;

#[cfg(test)]
mod tests;

pub use error::{GripperLoadError, SimError};
pub use grasp_pose::GraspPose;
pub use gripper::{FingerJoint, Gripper};
pub use outcome::{Phase, TrialOutcome, TrialStatus};
pub use params::TrialParams;
pub use trial::run_trial;
