//! The paper's single-view planner (Sec. II.B, steps 3–7) and the grasp it
//! returns in the contract's JSON (`shared/contracts/grasp-json.md`).
//!
//! [`plan`] runs the whole pipeline on a sensor cloud: step 1 filtering
//! ([`crate::cloud::filter`]), step 2 (to the world frame), then
//! [`plan_object`], which takes one object's points, already isolated and in
//! the world frame, and runs the named steps:
//!
//! 1. [`pca`]: centroid and principal axis, eq. (1)–(2);
//! 2. [`object_frame`]: the object frame from the axis and the camera, eq. (3);
//! 3. [`concave_hull`]: XOY projection and its concave hull (step 4);
//! 4. [`graspable_zone`]: scanlines Δy apart and their widths (step 5, eq. 4);
//! 5. [`force_balance`]: side lines and the XOY angle (step 6, eq. 5), the XOZ
//!    depth difference ΔZ (step 7, eq. 9–10);
//! 6. [`select`]: candidate windows and the best one.
//!
//! [`plan_dual`] ([`virtual_views`]) is the paper's Sec. V: a head and a hand cloud, fused,
//! searched from virtual viewpoints about the fused cloud's principal axis.
//! When a view gives no grasp, [`next_viewpoint`] ([`viewpoint_change`], paper Sec. II.C)
//! suggests where to look next; [`plan`] puts it in the grasp's `next_view`.
//!
//! The paper's four failure risks come back as a [`Grasp`] with
//! `status: no_grasp` and a [`FailureReason`], never as an `Err`; `Err` is
//! only for bad input ([`PlanError`]). [`PlannerParams`] holds the tuning,
//! [`PlanTrace`] what each step computed (for [`plot`] and tests).

pub mod concave_hull;
mod error;
pub mod force_balance;
pub mod grasp;
pub mod graspable_zone;
pub mod object_frame;
mod params;
pub mod pca;
mod per_step;
mod pipeline;
pub mod plot;
pub mod plot3d;
pub mod plot_virtual;
pub mod repeat;
pub mod select;
mod steps;
mod trace;
mod view_turn;
pub mod viewpoint_change;
pub mod virtual_views;

pub use error::PlanError;
pub use grasp::{
    ClusterJson, FailureReason, GRASP_SCHEMA, Grasp, GraspError, GraspFileError, GraspFrame,
    GraspStatus, NextView, ObjectFrameJson, PlaneJson, UNIT_TOLERANCE, ViewReport, read_grasp,
};
pub use params::PlannerParams;
pub use pipeline::plan;
pub use select::{RobustParams, Selection};
pub use steps::plan_object;
pub use trace::{PlanOutcome, PlanTrace};
pub use viewpoint_change::{NoNextView, ViewpointChange, ViewpointParams, next_viewpoint};
pub use virtual_views::{DualPlanOutcome, VirtualViewParams, plan_dual, plan_fused};
