//! The paper's single-view planner (Sec. II.B, steps 3–7) and the grasp it
//! returns in the contract's JSON (`shared/contracts/grasp-json.md`).

pub mod grasp;

pub use grasp::{FailureReason, GRASP_SCHEMA, Grasp, GraspStatus, ObjectFrameJson};

/// Tuning of the single-view planner (paper Sec. II, steps 1–7).
///
/// Filled in by the planner work; the gripper fields are the ones the
/// physics gripper also reads (one source of truth: `sim::gripper`).
#[derive(Debug, Clone, PartialEq, serde::Deserialize, serde::Serialize)]
#[serde(default, deny_unknown_fields)]
pub struct PlannerParams {
    /// Widest finger opening G_r (step 5), metres (default 0.085).
    pub gripper_range_m: f64,
    /// Finger-pad height along the principal axis: a candidate window spans
    /// this many metres of consecutive scanlines (step 6), metres (default 0.02).
    pub finger_pad_height_m: f64,
}

impl Default for PlannerParams {
    fn default() -> Self {
        PlannerParams {
            gripper_range_m: 0.085,
            finger_pad_height_m: 0.02,
        }
    }
}
