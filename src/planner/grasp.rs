//! The grasp JSON of `shared/contracts/grasp-json.md` (schema `pcagrasp.grasp/1`).
//!
//! Field names and meanings are fixed by the contract; we only add fields
//! (`stages`, `cluster`), never change one.

use serde::{Deserialize, Serialize};

/// The schema tag every grasp carries.
pub const GRASP_SCHEMA: &str = "pcagrasp.grasp/1";

/// `ok`, or `no_grasp` when no candidate passes.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum GraspStatus {
    /// A grasp was found.
    Ok,
    /// No candidate passed; `failure` says why.
    NoGrasp,
}

/// Why no grasp was found: the paper's four failure risks (Sec. II.B) plus an
/// empty cloud. These are outcomes, not errors.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum FailureReason {
    /// Nothing left after filtering.
    EmptyCloud,
    /// Risk 1: too few or degenerate points for a principal axis.
    NoPrincipalAxis,
    /// Risk 2: no scanline narrower than the gripper range (step 5).
    TooWide,
    /// Risk 3: every candidate's XOY angle above its limit (step 6).
    UnbalancedXoy,
    /// Risk 4: every candidate's ΔZ above Z_dif_max (step 7).
    UnbalancedXoz,
}

/// The eq. (3) object frame in the grasp's `frame`: origin = centroid,
/// `y` = principal axis, `x` per eq. (3), `z = x × y` (right-handed).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct ObjectFrameJson {
    /// Centroid of the object's points, metres.
    pub origin: [f64; 3],
    /// Unit X axis.
    pub x: [f64; 3],
    /// Unit Y axis: the principal axis, pointing up.
    pub y: [f64; 3],
    /// Unit Z axis, away from the camera.
    pub z: [f64; 3],
}

/// One grasp as the contract's JSON. Vectors are in `frame` (default
/// `world`), metres and radians. Fields that have no value for a
/// `no_grasp` result are `null`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Grasp {
    /// Always [`GRASP_SCHEMA`].
    pub schema: String,
    /// `ok` or `no_grasp`.
    pub status: GraspStatus,
    /// `null` when ok.
    pub failure: Option<FailureReason>,
    /// Frame of every vector here, `world` by default.
    pub frame: String,
    /// Centre of the grasp, metres.
    pub position: Option<[f64; 3]>,
    /// Unit direction the palm travels to reach `position` (object frame +Z).
    pub approach: Option<[f64; 3]>,
    /// Unit direction the fingers close along (object frame X), ⟂ approach.
    pub closing: Option<[f64; 3]>,
    /// Distance between the two contact sides along `closing`, metres.
    pub width: Option<f64>,
    /// XOY force balance: angle between the fitted side lines, eq. (5), radians.
    pub xoy_angle: Option<f64>,
    /// XOZ force balance ΔZ, eq. (10), metres.
    pub xoz_dz: Option<f64>,
    /// The object frame, when a principal axis was found.
    pub object_frame: Option<ObjectFrameJson>,
    /// The sensor position used to build the frame, metres.
    pub camera: [f64; 3],
    /// Points left after filtering, that the planner used.
    pub points: usize,
    /// Wall time of planning, filtering included, milliseconds.
    pub millis: f64,
    /// Extra: per-stage timings and figures, in pipeline order.
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub stages: Vec<StageReport>,
    /// Extra: the object cluster that step 1 isolated and the planner used.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub cluster: Option<ClusterJson>,
    /// Extra: the support plane (table) step 1 removed, if any.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub support_plane: Option<PlaneJson>,
}

/// Extra field `cluster`: the Euclidean cluster chosen as the object
/// (step 1), in the grasp's frame, metres.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct ClusterJson {
    /// Its index among the clusters found (largest first).
    pub index: usize,
    /// How many clusters were found.
    pub num_clusters: usize,
    /// Its number of points (after the voxel grid).
    pub points: usize,
    /// Mean of its points.
    pub centroid: [f64; 3],
    /// Minimum corner of its axis-aligned bounding box.
    pub min: [f64; 3],
    /// Maximum corner of its axis-aligned bounding box.
    pub max: [f64; 3],
}

/// Extra field `support_plane`: `normal · p + offset = 0`, unit normal
/// pointing to the camera's side, in the grasp's frame.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct PlaneJson {
    /// Unit normal.
    pub normal: [f64; 3],
    /// Offset, metres.
    pub offset: f64,
}

/// Extra field `stages`: what one pipeline stage did and how long it took.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct StageReport {
    /// Stage name (`distance_filter`, `voxel_grid`, `ransac_plane`, ...).
    pub name: String,
    /// Wall time, milliseconds.
    pub millis: f64,
    /// Points (or candidates) left after the stage.
    pub count: usize,
    /// One line of figures for people (`plane n=(0,0,1) d=0.000 inliers=81%`).
    #[serde(default)]
    pub detail: String,
}
