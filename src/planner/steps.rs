//! [`plan_object`]: steps 3–7 of the paper (Sec. II.B) on one isolated
//! object, one function per step (`per_step`). Each step fills its part of the
//! [`PlanTrace`] and returns its own [`StageReport`], with the failure risk
//! that stops the plan, if any; when the eq. (3) view fails, `view_turn`
//! turns it about the principal axis (Sec. V virtual viewpoints).

use std::time::Instant;

use super::error::PlanError;
use super::grasp::{FailureReason, Grasp, GraspStatus, ObjectFrameJson, ViewReport};
use super::params::PlannerParams;
use super::pca::Pca;
use super::per_step::{
    concave_hull_step, graspable_zone_step, object_frame_step, pca_step, select_step,
    xoy_balance_step, xoz_balance_step,
};
use super::trace::{PlanOutcome, PlanTrace};
use super::view_turn::turn_views;
use crate::cloud::UpSource;
use crate::cloud::filter::Plane;
use crate::geom::{Point3, Vector3};
use crate::report::{StageReport, millis_since};

/// Steps 3–7 on one object's points (world frame, metres).
///
/// `camera_in_world` is the sensor position P_s of eq. (3); `up_in_world`
/// fixes the sign of the principal axis (scene.md: world +Z, or the camera's
/// −Y for a camera-frame cloud) and, being given, is the axis when PCA's is
/// ambiguous ([`PlannerParams::axis_fallback`]). Returns `Err` only for non-finite input or
/// bad parameters; every planning failure is a `no_grasp` [`Grasp`].
/// `millis` is the wall time of this call (the caller adds filtering).
///
/// ```
/// use pcagrasp::cloud::synthetic::{bottle_profile, revolved_view};
/// use pcagrasp::geom::{Point3, Vector3};
/// use pcagrasp::planner::{GraspStatus, PlannerParams, plan_object};
///
/// let camera = Point3::new(0.6, 0.1, 0.35);
/// let points = revolved_view(&bottle_profile(), &camera, 0.004, 0.0005, 1);
/// let out = plan_object(&points, &camera, &Vector3::z(), &PlannerParams::default())?;
/// assert_eq!(out.grasp.status, GraspStatus::Ok);
/// assert!(out.grasp.width.unwrap() <= 0.085);
/// # Ok::<(), pcagrasp::planner::PlanError>(())
/// ```
pub fn plan_object(
    points_in_world: &[Point3],
    camera_in_world: &Point3,
    up_in_world: &Vector3,
    params: &PlannerParams,
) -> Result<PlanOutcome, PlanError> {
    let start = Instant::now();
    params.validate()?;
    check_points(points_in_world)?;
    check_camera(&camera_in_world.coords)?;
    check_up(up_in_world)?;
    // The caller's up is a witness (it is given), so it may stand in for an
    // ambiguous axis (`axis_fallback`).
    let mut outcome = plan_checked(
        points_in_world,
        camera_in_world,
        up_in_world,
        true,
        None,
        params,
        start,
    );
    outcome.grasp.up_source = Some(UpSource::Given);
    Ok(outcome)
}

/// [`PlanError::NonFinite`] naming the first point with a NaN or infinite coordinate.
pub(super) fn check_points(points: &[Point3]) -> Result<(), PlanError> {
    match points
        .iter()
        .position(|p| !p.coords.iter().all(|c| c.is_finite()))
    {
        Some(index) => Err(PlanError::NonFinite { index }),
        None => Ok(()),
    }
}

/// [`PlanError::BadVector`] unless the camera position is finite.
pub(super) fn check_camera(camera_in_world: &Vector3) -> Result<(), PlanError> {
    if camera_in_world.iter().all(|c| c.is_finite()) {
        Ok(())
    } else {
        Err(PlanError::BadVector {
            name: "camera_in_world",
        })
    }
}

/// [`PlanError::BadVector`] unless "up" is finite and non-zero.
pub(super) fn check_up(up_in_world: &Vector3) -> Result<(), PlanError> {
    if up_in_world.iter().all(|c| c.is_finite()) && up_in_world.norm() != 0.0 {
        Ok(())
    } else {
        Err(PlanError::BadVector {
            name: "up_in_world",
        })
    }
}

/// A failure risk that stops the plan, with the sentence for the grasp's `detail`.
#[derive(Debug, Clone, PartialEq)]
pub(super) struct Failure {
    /// The contract's failure name.
    pub reason: FailureReason,
    /// What failed, in figures, and what a user can change.
    pub detail: String,
}

impl Failure {
    pub(super) fn new(reason: FailureReason, detail: impl Into<String>) -> Failure {
        Failure {
            reason,
            detail: detail.into(),
        }
    }
}

/// [`plan_object`] on input already checked (valid `params`, finite points,
/// camera and up); `start` is when the caller's clock started, for `millis`.
/// `up_known`: `up_in_world` is a witness of up (a removed table, a known pose
/// or a given up), not the guess of a cloud with no pose; only then may it
/// stand in for an ambiguous principal axis ([`PlannerParams::axis_fallback`]).
/// `support_plane` is the table step 1 removed, world frame, if any (the robust
/// selection keeps the gripper off it).
pub(super) fn plan_checked(
    points_in_world: &[Point3],
    camera_in_world: &Point3,
    up_in_world: &Vector3,
    up_known: bool,
    support_plane: Option<&Plane>,
    params: &PlannerParams,
    start: Instant,
) -> PlanOutcome {
    let mut stages = Vec::new();
    let mut views = Vec::new();
    let (trace, camera_used) = run_steps(
        points_in_world,
        camera_in_world,
        up_in_world,
        up_known,
        support_plane,
        params,
        &mut stages,
        &mut views,
    );
    let mut grasp = grasp_of(&trace, &camera_used, points_in_world.len(), stages);
    grasp.views = views;
    grasp.up = Some((up_in_world / up_in_world.norm()).into());
    grasp.millis = millis_since(start);
    PlanOutcome {
        grasp,
        trace,
        filter: None,
    }
}

/// A fresh trace for one view.
pub(super) fn new_trace(params: &PlannerParams) -> PlanTrace {
    PlanTrace {
        limits: [params.max_xoy_angle_rad, params.max_xoz_dz_m],
        contact_band_m: params.contact_band_m,
        ..Default::default()
    }
}

/// A step's report, and what it found or the failure risk that stops the plan.
pub(super) type Step<T> = (StageReport, Result<T, Failure>);

/// Keeps the step's report and passes on its result.
fn record<T>(stages: &mut Vec<StageReport>, (report, result): Step<T>) -> Result<T, Failure> {
    stages.push(report);
    result
}

/// The steps in the paper's order, then (beyond the paper) the turned views.
/// Returns the trace of the view that gave the grasp (or of the camera's own
/// view when none did, its failure in `trace.failure`) and the camera (real
/// or virtual) its frame was built from.
#[allow(clippy::too_many_arguments)]
fn run_steps(
    points_in_world: &[Point3],
    camera_in_world: &Point3,
    up_in_world: &Vector3,
    up_known: bool,
    support_plane: Option<&Plane>,
    params: &PlannerParams,
    stages: &mut Vec<StageReport>,
    views: &mut Vec<ViewReport>,
) -> (PlanTrace, Point3) {
    let mut trace = new_trace(params);
    let pca = pca_step(points_in_world, up_in_world, up_known, params, &mut trace);
    let pca = match record(stages, pca) {
        Ok(p) => p, // eq. (1)–(2)
        Err(f) => {
            trace.failure = Some(f.reason);
            trace.failure_detail = Some(f.detail);
            return (trace, *camera_in_world);
        }
    };
    let axis = if trace.axis_from_up {
        *up_in_world
    } else {
        pca.eigenvectors[0]
    };
    let result = run_view(
        points_in_world,
        &pca,
        &axis,
        camera_in_world,
        up_in_world,
        support_plane,
        params,
        &mut trace,
        stages,
    );
    let Err(first) = result else {
        return (trace, *camera_in_world);
    };
    trace.failure = Some(first.reason);
    trace.failure_detail = Some(first.detail.clone());
    turn_views(
        points_in_world,
        &pca,
        &axis,
        camera_in_world,
        up_in_world,
        support_plane,
        params,
        first,
        trace,
        stages,
        views,
    )
}

/// Steps 3 (frame) to 7 for one (real or virtual) camera position.
#[allow(clippy::too_many_arguments)]
pub(super) fn run_view(
    points_in_world: &[Point3],
    pca: &Pca,
    axis_in_world: &Vector3,
    camera_in_world: &Point3,
    up_in_world: &Vector3,
    support_plane: Option<&Plane>,
    params: &PlannerParams,
    trace: &mut PlanTrace,
    stages: &mut Vec<StageReport>,
) -> Result<(), Failure> {
    let frame = object_frame_step(
        points_in_world,
        pca,
        axis_in_world,
        camera_in_world,
        up_in_world,
        trace,
    );
    record(stages, frame)?; // eq. (3)
    record(stages, concave_hull_step(params, trace))?; // step 4
    record(stages, graspable_zone_step(params, trace))?; // step 5, eq. (4)
    stages.push(xoy_balance_step(params, trace)); // step 6, eq. (5)
    stages.push(xoz_balance_step(params, trace)); // step 7, eq. (9)–(10)
    record(
        stages,
        select_step(params, up_in_world, support_plane, trace),
    )
}

/// The contract's grasp (world frame) from what the steps left in `trace`:
/// `ok` with the chosen candidate's pose when there is one, else `no_grasp`
/// with the trace's failure. `millis` is left for the caller.
fn grasp_of(
    trace: &PlanTrace,
    camera_in_world: &Point3,
    num_points: usize,
    stages: Vec<StageReport>,
) -> Grasp {
    let mut grasp = Grasp {
        failure: trace.failure,
        detail: trace.failure_detail.clone(),
        object_frame: trace.frame.map(|frame| ObjectFrameJson {
            origin: frame.origin_in_world.coords.into(),
            x: frame.x_in_world.into(),
            y: frame.y_in_world.into(),
            z: frame.z_in_world.into(),
        }),
        stages,
        ..Grasp::no_grasp(camera_in_world, num_points)
    };
    let chosen = trace.chosen.and_then(|i| trace.candidates.get(i));
    if let (None, Some(c), Some(frame)) = (trace.failure, chosen, trace.frame) {
        // The grasp centre in the object frame: mid-window, mean contact depth
        // (robust: its depth offset, select::assign_robust_depths).
        let position_in_object = c.grasp_centre();
        let position_in_world = frame.to_world(&position_in_object);
        grasp.status = GraspStatus::Ok;
        grasp.position = Some(position_in_world.coords.into());
        grasp.approach = Some(frame.z_in_world.into());
        grasp.closing = Some(frame.x_in_world.into());
        grasp.width = Some(c.width);
        grasp.xoy_angle = Some(c.xoy_angle);
        grasp.xoz_dz = Some(c.xoz_dz);
    }
    grasp
}
