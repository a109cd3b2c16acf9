//! What a plan leaves behind besides the grasp: [`PlanOutcome`] and the
//! per-step [`PlanTrace`] the pictures ([`super::plot`]) and tests read.

use super::concave_hull::{ConcaveHull, Xy};
use super::grasp::{FailureReason, Grasp};
use super::graspable_zone::GraspableZone;
use super::object_frame::ObjectFrame;
use super::select::Candidate;
use crate::cloud::filter::FilterOutput;
use crate::geom::Point3;

/// The result of [`plan_object`](super::plan_object): the grasp (possibly `no_grasp`) and the
/// trace of every step, for the pictures and tests.
#[derive(Debug, Clone, PartialEq)]
pub struct PlanOutcome {
    /// The contract's grasp, world frame.
    pub grasp: Grasp,
    /// What each step computed, object frame unless said otherwise.
    pub trace: PlanTrace,
    /// What step 1 did, when the planner ran from a sensor cloud ([`plan`](super::plan)).
    pub filter: Option<FilterOutput>,
}

/// Everything the planner computed, object frame (metres, radians) unless a
/// field says otherwise. Steps that did not run leave their fields empty.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct PlanTrace {
    /// Eigenvalues λ1 ≥ λ2 ≥ λ3 of eq. (2), m² (zeros if PCA did not run).
    pub eigenvalues: [f64; 3],
    /// The eq. (3) frame, in the world.
    pub frame: Option<ObjectFrame>,
    /// The object's points in the object frame (step 3; Fig. 2 d), metres.
    pub points_in_object: Vec<Point3>,
    /// The XOY projection that was triangulated (after thinning; Fig. 2 e).
    pub projected: Vec<Xy>,
    /// The concave hull contour (step 4; Fig. 2 f).
    pub hull: ConcaveHull,
    /// The scanlines and their crossings (step 5; Fig. 2 g–h).
    pub zone: GraspableZone,
    /// Scanlines per candidate window.
    pub window_len: usize,
    /// Every candidate with its angle and ΔZ (steps 6–7; Fig. 6).
    pub candidates: Vec<Candidate>,
    /// Index into `candidates` of the chosen one.
    pub chosen: Option<usize>,
    /// Why there is no grasp, if so.
    pub failure: Option<FailureReason>,
    /// The sentence for the grasp's `detail` when there is no grasp.
    pub failure_detail: Option<String>,
    /// True when the principal axis is "up", not PCA's μ1 (PCA was ambiguous;
    /// `PlannerParams::axis_fallback`).
    pub axis_from_up: bool,
    /// The turn of this view's camera about the principal axis from the real
    /// camera (a Sec. V virtual viewpoint; 0 for the eq. 3 view), radians.
    pub view_theta_rad: f64,
    /// The limits used, for the pictures: [max_xoy_angle_rad, max_xoz_dz_m].
    pub limits: [f64; 2],
    /// The contact band of eq. (9) used, metres.
    pub contact_band_m: f64,
}
