//! [`plan_object`]: steps 3–7 of the paper (Sec. II.B) on one isolated
//! object, one function per step. Each step fills its part of the
//! [`PlanTrace`] and returns its own [`StageReport`], with the failure risk
//! that stops the plan, if any.

use std::time::Instant;

use super::concave_hull::{self, Xy};
use super::error::PlanError;
use super::grasp::{
    FailureReason, GRASP_SCHEMA, Grasp, GraspFrame, GraspStatus, ObjectFrameJson, ViewReport,
};
use super::object_frame::ObjectFrame;
use super::params::PlannerParams;
use super::pca::{self, Pca};
use super::select::{self, Candidate, RobustContext, Selection, SupportInObject};
use super::trace::{PlanOutcome, PlanTrace};
use super::{force_balance, graspable_zone};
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
    fn new(reason: FailureReason, detail: impl Into<String>) -> Failure {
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
fn new_trace(params: &PlannerParams) -> PlanTrace {
    PlanTrace {
        limits: [params.max_xoy_angle_rad, params.max_xoz_dz_m],
        contact_band_m: params.contact_band_m,
        ..Default::default()
    }
}

/// A step's report, and what it found or the failure risk that stops the plan.
type Step<T> = (StageReport, Result<T, Failure>);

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
    // Deviation from paper: a single view gives up here. Where eq. (3)'s
    // closing direction crosses a mug's handle or a box's diagonal, we turn
    // it about the principal axis: the virtual viewpoints of Sec. V (eq. 8),
    // allocated within ±view_turn_max_rad of the real camera, the part of
    // the object this camera saw, nearest first. The first turn that passes
    // steps 4–7 gives the grasp.
    let turnable = !matches!(
        first.reason,
        FailureReason::EmptyCloud | FailureReason::NoPrincipalAxis | FailureReason::TooNearCamera
    );
    let thetas = turn_angles(params.view_turn_max_rad(), params.view_turn_step_rad);
    if !turnable || thetas.is_empty() {
        return (trace, *camera_in_world);
    }
    let t = Instant::now();
    let Some(frame) = trace.frame else {
        return (trace, *camera_in_world);
    };
    views.push(view_report(
        &trace,
        0.0,
        camera_in_world,
        points_in_world.len(),
    ));
    for theta in thetas {
        let camera = turned_camera(camera_in_world, &frame, theta);
        let mut turned = new_trace(params);
        turned.eigenvalues = trace.eigenvalues;
        turned.axis_from_up = trace.axis_from_up;
        turned.view_theta_rad = theta;
        let mut scratch = Vec::new();
        let result = run_view(
            points_in_world,
            &pca,
            &axis,
            &camera,
            up_in_world,
            support_plane,
            params,
            &mut turned,
            &mut scratch,
        );
        if let Err(f) = &result {
            turned.failure = Some(f.reason);
        }
        views.push(view_report(&turned, theta, &camera, points_in_world.len()));
        if result.is_ok() {
            let detail = format!(
                "eq. (3) view failed ({}); turned the closing direction by {:.1}° about the axis (Sec. V virtual viewpoint at ({:.3}, {:.3}, {:.3}) m)",
                serde_name(first.reason),
                theta.to_degrees(),
                camera.x,
                camera.y,
                camera.z
            );
            stages.push(StageReport::since("view_turn", t, views.len(), detail));
            // Then the turned view's own steps 3–7.
            stages.extend(scratch);
            return (turned, camera);
        }
    }
    let detail = format!(
        "no turn within ±{:.0}° gave a grasp ({} views tried)",
        params.view_turn_max_rad.to_degrees(),
        views.len()
    );
    stages.push(StageReport::since("view_turn", t, 0, detail));
    if let Some(d) = trace.failure_detail.as_mut() {
        d.push_str(&format!(
            " Turning the closing direction about the axis by up to ±{:.0}° (Sec. V virtual viewpoints) did not help either.",
            params.view_turn_max_rad.to_degrees()
        ));
    }
    (trace, *camera_in_world)
}

/// The contract's snake_case name of a failure.
fn serde_name(reason: FailureReason) -> String {
    serde_json::to_value(reason)
        .ok()
        .and_then(|v| v.as_str().map(str::to_owned))
        .unwrap_or_default()
}

/// The turns tried after the eq. (3) view, radians: +Δθ, −Δθ, +2Δθ, −2Δθ, …
/// up to ±`max_rad` (nearest the real camera first; empty when `max_rad` is 0).
pub(super) fn turn_angles(max_rad: f64, step_rad: f64) -> Vec<f64> {
    let mut out = Vec::new();
    if !(max_rad > 0.0 && step_rad > 0.0) {
        return out;
    }
    let n = ((max_rad / step_rad) + 1e-9).floor() as usize;
    for i in 1..=n.min(360) {
        let theta = i as f64 * step_rad;
        out.push(theta);
        out.push(-theta);
    }
    out
}

/// Eq. (8)'s virtual viewpoint V_p: the camera turned by `theta_rad` about
/// the frame's Y axis (the principal axis) through its origin (right-handed
/// about +Y).
fn turned_camera(camera_in_world: &Point3, frame: &ObjectFrame, theta_rad: f64) -> Point3 {
    let axis = nalgebra::Unit::new_normalize(frame.y_in_world);
    let rotation = nalgebra::Rotation3::from_axis_angle(&axis, theta_rad);
    frame.origin_in_world + rotation * (camera_in_world - frame.origin_in_world)
}

/// One entry of the grasp's `views`: a view of the turn search and its best candidate.
fn view_report(trace: &PlanTrace, theta_rad: f64, camera: &Point3, points: usize) -> ViewReport {
    let chosen = trace.chosen.and_then(|i| trace.candidates.get(i));
    let ok = trace.failure.is_none() && chosen.is_some();
    ViewReport {
        theta_rad: Some(theta_rad),
        camera: camera.coords.into(),
        status: if ok {
            GraspStatus::Ok
        } else {
            GraspStatus::NoGrasp
        },
        failure: trace.failure,
        xoy_angle: chosen.map(|c| c.xoy_angle),
        xoz_dz: chosen.map(|c| c.xoz_dz),
        width: chosen.map(|c| c.width),
        position: match (chosen, trace.frame) {
            (Some(c), Some(f)) => Some(
                f.to_world(&Point3::new(c.centre_x, c.centre_y(), c.depth()))
                    .coords
                    .into(),
            ),
            _ => None,
        },
        points,
        look_at: None,
        next_view: None,
        no_next_view: None,
    }
}

/// Steps 3 (frame) to 7 for one (real or virtual) camera position.
#[allow(clippy::too_many_arguments)]
fn run_view(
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

/// Step 3 input: the principal axis by PCA, eq. (1)–(2) (risk 1 when there is none).
///
/// Deviation from paper: when λ1 < min_eigen_ratio · λ2 (a mug with its
/// handle, a can or cup seen from above: round views) and `up_known`, the
/// axis is "up" (the removed table's normal, or the given up) instead of a
/// `no_principal_axis`, if [`PlannerParams::axis_fallback`]; the trace's
/// `axis_from_up` says so. A round object standing on a table is grasped
/// across its body, the same as the paper's bottles.
fn pca_step(
    points_in_world: &[Point3],
    up_in_world: &Vector3,
    up_known: bool,
    params: &PlannerParams,
    trace: &mut PlanTrace,
) -> Step<Pca> {
    if points_in_world.is_empty() {
        let report = StageReport {
            name: "pca".into(),
            millis: 0.0,
            count: 0,
            detail: "no points".into(),
        };
        let detail = "No points reached the planner: the object's point set is empty.";
        return (report, Err(Failure::new(FailureReason::EmptyCloud, detail)));
    }
    let t = Instant::now();
    let pca = match pca::principal_axis(points_in_world, params.min_points, params.min_eigen_ratio)
    {
        Ok(p) => p,
        Err(pca::PcaFailure::Ambiguous { ratio, min_ratio })
            if params.uses_axis_fallback() && up_known =>
        {
            let pca = pca::principal_components(points_in_world)
                .expect("principal_axis saw points, so there are some");
            trace.eigenvalues = pca.eigenvalues;
            trace.axis_from_up = true;
            let detail = format!(
                "λ1/λ2 = {ratio:.3} < min_eigen_ratio = {min_ratio}: axis = up ({:.3}, {:.3}, {:.3}) (axis_fallback)",
                up_in_world.x, up_in_world.y, up_in_world.z
            );
            let report = StageReport::since("pca", t, points_in_world.len(), detail);
            return (report, Ok(pca));
        }
        Err(e) => {
            let detail = format!("no principal axis: {e}");
            let report = StageReport::since("pca", t, points_in_world.len(), detail);
            let advice = match &e {
                pca::PcaFailure::TooFewPoints { .. } => {
                    "too few points for a principal axis: bring the camera closer, use a finer \
                     voxel grid (--param filter.voxel.voxel_size_m=0.003) or lower --param min_points"
                }
                pca::PcaFailure::Coincident => "all points coincide: there is no object to grasp",
                pca::PcaFailure::Ambiguous { .. } if !params.axis_fallback => {
                    "the view is round (no dominant direction): set --param axis_fallback=true to \
                     use up as the axis, or lower --param min_eigen_ratio"
                }
                pca::PcaFailure::Ambiguous { .. } => {
                    "the view is round (no dominant direction) and up is unknown (no table \
                     removed, no camera pose): pass --up X,Y,Z (or --camera for a world-frame \
                     cloud) so that up can serve as the axis, or lower --param min_eigen_ratio"
                }
            };
            let detail = format!("No principal axis ({e}): {advice}.");
            return (
                report,
                Err(Failure::new(FailureReason::NoPrincipalAxis, detail)),
            );
        }
    };
    trace.eigenvalues = pca.eigenvalues;
    let [l1, l2, l3] = pca.eigenvalues;
    let detail = format!(
        "λ = ({l1:.3e}, {l2:.3e}, {l3:.3e}) m², λ1/λ2 = {:.2}",
        l1 / l2.max(1e-300)
    );
    let report = StageReport::since("pca", t, points_in_world.len(), detail);
    (report, Ok(pca))
}

/// Step 3: the object frame of eq. (3) (eq. 8 for a virtual viewpoint) from
/// the principal axis, the camera position P_s and "up", and the points in it
/// (Fig. 2 d).
fn object_frame_step(
    points_in_world: &[Point3],
    pca: &Pca,
    axis_in_world: &Vector3,
    camera_in_world: &Point3,
    up_in_world: &Vector3,
    trace: &mut PlanTrace,
) -> Step<()> {
    let t = Instant::now();
    let Ok(frame) = ObjectFrame::new(pca.centroid, axis_in_world, camera_in_world, up_in_world)
    else {
        let report = StageReport::since(
            "object_frame",
            t,
            points_in_world.len(),
            "camera lies on the principal axis".into(),
        );
        let detail = "The camera lies on the principal axis, so eq. (3) defines no closing \
                      direction: view the object from its side (--camera).";
        return (
            report,
            Err(Failure::new(FailureReason::NoPrincipalAxis, detail)),
        );
    };
    trace.frame = Some(frame);
    trace.points_in_object = points_in_world.iter().map(|p| frame.to_object(p)).collect();
    let o = frame.origin_in_world;
    let y = frame.y_in_world;
    let detail = format!(
        "origin = ({:.4}, {:.4}, {:.4}) m, y = ({:.3}, {:.3}, {:.3})",
        o.x, o.y, o.z, y.x, y.y, y.z
    );
    let report = StageReport::since("object_frame", t, points_in_world.len(), detail);
    (report, Ok(()))
}

/// Step 4: projection to XOY, thinning, and the concave hull (Fig. 2 e–f).
fn concave_hull_step(params: &PlannerParams, trace: &mut PlanTrace) -> Step<()> {
    let t = Instant::now();
    let projection: Vec<Xy> = trace.points_in_object.iter().map(|p| [p.x, p.y]).collect();
    trace.projected = concave_hull::thin_projection(&projection, params.hull_grid_m);
    match concave_hull::alpha_shape(&trace.projected, params.hull_alpha_m) {
        Ok(h) => trace.hull = h,
        Err(e) => {
            let report = StageReport::since(
                "concave_hull",
                t,
                trace.projected.len(),
                format!("no contour: {e}"),
            );
            let detail = format!(
                "No concave hull of the {} projected points ({e}, hull_alpha_m = {} m): the \
                 points are sparser than alpha or collinear; raise --param hull_alpha_m or \
                 use a finer voxel grid.",
                trace.projected.len(),
                params.hull_alpha_m
            );
            return (report, Err(Failure::new(FailureReason::NoContour, detail)));
        }
    }
    let h = &trace.hull;
    let detail = format!(
        "{} projected points, {} of {} triangles kept (alpha {} m), {} boundary edges in {} loop(s)",
        trace.projected.len(),
        h.num_kept_triangles,
        h.num_triangles,
        params.hull_alpha_m,
        h.edges.len(),
        h.num_loops
    );
    (
        StageReport::since("concave_hull", t, h.edges.len(), detail),
        Ok(()),
    )
}

/// Step 5: scanlines Δy apart, eq. (4), and the graspable zone (Fig. 2 g–h).
fn graspable_zone_step(params: &PlannerParams, trace: &mut PlanTrace) -> Step<()> {
    let t = Instant::now();
    let scan = graspable_zone::scan(
        &trace.hull.edges,
        params.scan_step_m,
        params.gripper_range_m,
    );
    match scan {
        Ok(z) => trace.zone = z,
        Err(e) => {
            let report = StageReport::since(
                "graspable_zone",
                t,
                0,
                format!(
                    "scan refused: {:.3e} crossings over the guard {:.3e}",
                    e.crossings, e.limit
                ),
            );
            let detail = format!(
                "The scan of step 5 would need {:.3e} contour crossings (guard {:.3e}): \
                 hull_alpha_m = {} m is far too large for scan_step_m = {} m; lower it.",
                e.crossings, e.limit, params.hull_alpha_m, params.scan_step_m
            );
            return (report, Err(Failure::new(FailureReason::TooWide, detail)));
        }
    }
    let zone = &trace.zone;
    let graspable = zone.num_graspable();
    let narrowest = zone
        .scanlines
        .iter()
        .map(|s| s.right - s.left)
        .fold(f64::INFINITY, f64::min);
    let detail = format!(
        "{graspable} / {} scanlines graspable (Δy {} m, range {} m, narrowest {:.4} m)",
        zone.scanlines.len(),
        params.scan_step_m,
        params.gripper_range_m,
        narrowest
    );
    let report = StageReport::since("graspable_zone", t, graspable, detail);
    if graspable == 0 {
        let detail = format!(
            "No scanline fits the gripper: the narrowest of the {} is {:.1} mm across, the \
             gripper range {:.1} mm; use a wider gripper (--gripper-range) or view the object \
             across a narrower side.",
            zone.scanlines.len(),
            narrowest * 1e3,
            params.gripper_range_m * 1e3
        );
        return (report, Err(Failure::new(FailureReason::TooWide, detail)));
    }
    (report, Ok(()))
}

/// The longest run of graspable scanlines with consecutive n.
fn longest_graspable_run(zone: &graspable_zone::GraspableZone) -> usize {
    let (mut best, mut run, mut last_n) = (0usize, 0usize, None::<i64>);
    for s in &zone.scanlines {
        if s.graspable {
            run = if last_n == Some(s.n - 1) { run + 1 } else { 1 };
            last_n = Some(s.n);
            best = best.max(run);
        } else {
            run = 0;
            last_n = None;
        }
    }
    best
}

/// True when a candidate passes the step 6 limit on the side-line angle.
fn within_xoy(c: &Candidate, params: &PlannerParams) -> bool {
    c.xoy_angle <= params.max_xoy_angle_rad
}

/// Step 6: candidate windows and the XOY balance, eq. (5) (Fig. 6).
fn xoy_balance_step(params: &PlannerParams, trace: &mut PlanTrace) -> StageReport {
    let t = Instant::now();
    trace.window_len = select::window_len(params.finger_pad_height_m, params.scan_step_m);
    let sums = force_balance::ContactSums::new(
        &trace.zone,
        &trace.points_in_object,
        params.contact_band_m,
    );
    trace.candidates = select::candidates(&trace.zone, &sums, trace.window_len);
    let cands = &trace.candidates;
    let within = cands.iter().filter(|c| within_xoy(c, params)).count();
    let min_angle = cands
        .iter()
        .map(|c| c.xoy_angle)
        .fold(f64::INFINITY, f64::min);
    let detail = format!(
        "{} candidates of {} scanlines, {within} with angle ≤ {:.3} rad, smallest {:.4} rad",
        cands.len(),
        trace.window_len,
        params.max_xoy_angle_rad,
        min_angle
    );
    StageReport::since("xoy_balance", t, within, detail)
}

/// Step 7: the XOZ balance ΔZ of eq. (9)–(10) among the step 6 survivors.
fn xoz_balance_step(params: &PlannerParams, trace: &PlanTrace) -> StageReport {
    let t = Instant::now();
    let cands = &trace.candidates;
    let within = cands.iter().filter(|c| within_xoy(c, params)).count();
    let passing = cands
        .iter()
        .filter(|c| within_xoy(c, params) && c.xoz_dz < params.max_xoz_dz_m)
        .count();
    let min_dz = cands
        .iter()
        .filter(|c| within_xoy(c, params))
        .map(|c| c.xoz_dz)
        .fold(f64::INFINITY, f64::min);
    let detail = format!(
        "{passing} of {within} with ΔZ < {} m, smallest ΔZ {:.5} m",
        params.max_xoz_dz_m, min_dz
    );
    StageReport::since("xoz_balance", t, passing, detail)
}

/// The best candidate that passes steps 6 and 7: the paper's rule
/// ([`select::select_best`]) or the robust default ([`select::select_robust`]).
fn select_step(
    params: &PlannerParams,
    up_in_world: &Vector3,
    support_plane: Option<&Plane>,
    trace: &mut PlanTrace,
) -> Step<()> {
    let t = Instant::now();
    let chosen = match (params.selection, trace.frame) {
        (Selection::Robust, Some(frame)) => {
            let to_object = |v: &Vector3| {
                Vector3::new(
                    frame.x_in_world.dot(v),
                    frame.y_in_world.dot(v),
                    frame.z_in_world.dot(v),
                )
            };
            let support_in_object = support_plane.map(|plane| SupportInObject {
                normal: to_object(&plane.normal),
                offset_m: plane.signed_distance(&frame.origin_in_world),
            });
            let ctx = RobustContext::new(
                &trace.points_in_object,
                &to_object(up_in_world),
                support_in_object,
                params.gripper_range_m,
                params.finger_pad_height_m,
            );
            select::assign_robust_depths(&mut trace.candidates, &ctx, &params.robust);
            select::select_robust(
                &trace.candidates,
                params.max_xoy_angle_rad,
                params.max_xoz_dz_m,
                &ctx,
                &params.robust,
            )
        }
        _ => select::select_best(
            &trace.candidates,
            params.max_xoy_angle_rad,
            params.max_xoz_dz_m,
        ),
    };
    let chosen = match chosen {
        Ok(i) => i,
        Err(reason) => {
            let report = StageReport::since("select", t, 0, format!("no grasp: {reason:?}"));
            return (report, Err(selection_failure(reason, params, trace)));
        }
    };
    trace.chosen = Some(chosen);
    let c = &trace.candidates[chosen];
    let detail = format!(
        "{} selection: candidate {chosen} at y = {:.4} m: angle {:.4} rad, ΔZ {:.5} m, width {:.4} m",
        params.selection.as_str(),
        c.centre_y(),
        c.xoy_angle,
        c.xoz_dz,
        c.width
    );
    (StageReport::since("select", t, 1, detail), Ok(()))
}

/// The `detail` of a failure of [`select::select_best`], in figures. No
/// candidate at all (which `select_best` calls `too_wide`) is
/// `short_graspable_zone` here when graspable scanlines exist: they are only
/// fewer consecutive than a finger pad.
fn selection_failure(reason: FailureReason, params: &PlannerParams, trace: &PlanTrace) -> Failure {
    let cands = &trace.candidates;
    let graspable = trace.zone.num_graspable();
    let run = longest_graspable_run(&trace.zone);
    if cands.is_empty() && run < 2 {
        // Lone scanlines touching the contour's tip (width near 0) fit any
        // gripper but are no part to grasp: the object is too wide.
        let widest_fit = trace
            .zone
            .scanlines
            .iter()
            .map(|s| s.right - s.left)
            .filter(|w| *w > params.gripper_range_m)
            .fold(f64::INFINITY, f64::min);
        let detail = format!(
            "No part fits the gripper: apart from {graspable} isolated scanline(s) at the \
             contour's tips, the narrowest scanline is {:.1} mm across, the gripper range \
             {:.1} mm; use a wider gripper (--gripper-range) or view the object across a \
             narrower side.",
            widest_fit * 1e3,
            params.gripper_range_m * 1e3
        );
        return Failure::new(FailureReason::TooWide, detail);
    }
    if cands.is_empty() {
        let detail = format!(
            "{graspable} scanlines fit the {:.1} mm gripper, but at most {run} consecutive, fewer \
             than the {} a {:.0} mm finger pad spans (Δy {} m): the narrow part is too short; \
             lower --param finger_pad_height_m or view the object from elsewhere.",
            params.gripper_range_m * 1e3,
            trace.window_len,
            params.finger_pad_height_m * 1e3,
            params.scan_step_m
        );
        return Failure::new(FailureReason::ShortGraspableZone, detail);
    }
    let within: Vec<&Candidate> = cands.iter().filter(|c| within_xoy(c, params)).collect();
    let detail = match reason {
        FailureReason::UnbalancedXoy => {
            let min_angle = cands
                .iter()
                .map(|c| c.xoy_angle)
                .fold(f64::INFINITY, f64::min);
            format!(
                "Every one of the {} candidate windows has side lines {:.3} rad or more apart, \
                 above max_xoy_angle_rad = {:.3} (eq. 5): the sides converge (a cone, a box \
                 seen corner-on); view the object face-on, use a wider gripper to reach a \
                 parallel part, or raise --param max_xoy_angle_rad.",
                cands.len(),
                min_angle,
                params.max_xoy_angle_rad
            )
        }
        FailureReason::UnbalancedXoz => {
            let min_dz = within
                .iter()
                .map(|c| c.xoz_dz)
                .fold(f64::INFINITY, f64::min);
            if min_dz.is_finite() {
                format!(
                    "Of the {} windows within the XOY limit, the smallest ΔZ (eq. 10) is {:.1} mm, \
                     not below max_xoz_dz_m = {:.1} mm: the two contact sides lie at different \
                     depths; view the object from elsewhere or raise --param max_xoz_dz_m.",
                    within.len(),
                    min_dz * 1e3,
                    params.max_xoz_dz_m * 1e3
                )
            } else {
                format!(
                    "None of the {} windows within the XOY limit has points on both contact \
                     sides (eq. 9, contact_band_m = {} m): the cloud is too sparse at its \
                     edges; use a finer voxel grid or raise --param contact_band_m.",
                    within.len(),
                    params.contact_band_m
                )
            }
        }
        _ => format!(
            "No candidate window: no scanline fits the {:.1} mm gripper.",
            params.gripper_range_m * 1e3
        ),
    };
    Failure::new(reason, detail)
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
        schema: GRASP_SCHEMA.to_string(),
        status: GraspStatus::NoGrasp,
        failure: trace.failure,
        detail: trace.failure_detail.clone(),
        up: None,
        up_source: None,
        frame: GraspFrame::World,
        position: None,
        approach: None,
        closing: None,
        width: None,
        xoy_angle: None,
        xoz_dz: None,
        object_frame: trace.frame.map(|frame| ObjectFrameJson {
            origin: frame.origin_in_world.coords.into(),
            x: frame.x_in_world.into(),
            y: frame.y_in_world.into(),
            z: frame.z_in_world.into(),
        }),
        camera: camera_in_world.coords.into(),
        points: num_points,
        millis: 0.0,
        stages,
        cluster: None,
        support_plane: None,
        views: Vec::new(),
        next_view: None,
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

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn turns_alternate_nearest_first_and_zero_disables() {
        let t = turn_angles(0.6, 0.2);
        let want = [0.2, -0.2, 0.4, -0.4, 0.6, -0.6];
        assert_eq!(t.len(), want.len());
        for (a, b) in t.iter().zip(want) {
            assert!((a - b).abs() < 1e-12, "{t:?}");
        }
        assert!(turn_angles(0.0, 0.2).is_empty());
        assert!(turn_angles(0.1, 0.2).is_empty());
    }

    #[test]
    fn a_turned_camera_keeps_its_distance_and_height_along_the_axis() {
        let frame = ObjectFrame::new(
            Point3::new(0.0, 0.0, 0.1),
            &Vector3::z(),
            &Point3::new(0.6, 0.0, 0.4),
            &Vector3::z(),
        )
        .expect("camera off axis");
        let camera = Point3::new(0.6, 0.0, 0.4);
        let turned = turned_camera(&camera, &frame, std::f64::consts::FRAC_PI_2);
        assert!(
            (turned - Point3::new(0.0, 0.6, 0.4)).norm() < 1e-12,
            "{turned:?}"
        );
    }
}
