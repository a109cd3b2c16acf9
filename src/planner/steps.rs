//! [`plan_object`]: steps 3–7 of the paper (Sec. II.B) on one isolated
//! object, one function per step. Each step fills its part of the
//! [`PlanTrace`] and returns its own [`StageReport`], with the failure risk
//! that stops the plan, if any.

use std::time::Instant;

use super::concave_hull::{self, Xy};
use super::error::PlanError;
use super::grasp::{FailureReason, GRASP_SCHEMA, Grasp, GraspFrame, GraspStatus, ObjectFrameJson};
use super::object_frame::ObjectFrame;
use super::params::PlannerParams;
use super::pca::{self, Pca};
use super::select::{self, Candidate, RobustContext, Selection, SupportInObject};
use super::trace::{PlanOutcome, PlanTrace};
use super::{force_balance, graspable_zone};
use crate::cloud::filter::Plane;
use crate::geom::{Point3, Vector3};
use crate::report::{StageReport, millis_since};

/// Steps 3–7 on one object's points (world frame, metres).
///
/// `camera_in_world` is the sensor position P_s of eq. (3); `up_in_world`
/// fixes the sign of the principal axis (scene.md: world +Z, or the camera's
/// −Y for a camera-frame cloud). Returns `Err` only for non-finite input or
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
    Ok(plan_checked(
        points_in_world,
        camera_in_world,
        up_in_world,
        None,
        params,
        start,
    ))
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

/// [`plan_object`] on input already checked (valid `params`, finite points,
/// camera and up); `start` is when the caller's clock started, for `millis`.
/// `support_plane` is the table step 1 removed, world frame, if any (the robust
/// selection keeps the gripper off it).
pub(super) fn plan_checked(
    points_in_world: &[Point3],
    camera_in_world: &Point3,
    up_in_world: &Vector3,
    support_plane: Option<&Plane>,
    params: &PlannerParams,
    start: Instant,
) -> PlanOutcome {
    let mut trace = PlanTrace {
        limits: [params.max_xoy_angle_rad, params.max_xoz_dz_m],
        contact_band_m: params.contact_band_m,
        ..Default::default()
    };
    let mut stages = Vec::new();
    let result = run_steps(
        points_in_world,
        camera_in_world,
        up_in_world,
        support_plane,
        params,
        &mut trace,
        &mut stages,
    );
    trace.failure = result.err();
    let mut grasp = grasp_of(&trace, camera_in_world, points_in_world.len(), stages);
    grasp.millis = millis_since(start);
    PlanOutcome {
        grasp,
        trace,
        filter: None,
    }
}

/// A step's report, and what it found or the failure risk that stops the plan.
type Step<T> = (StageReport, Result<T, FailureReason>);

/// Keeps the step's report and passes on its result.
fn record<T>(stages: &mut Vec<StageReport>, (report, result): Step<T>) -> Result<T, FailureReason> {
    stages.push(report);
    result
}

/// The steps in the paper's order; `Err` carries the failure risk that stopped them.
fn run_steps(
    points_in_world: &[Point3],
    camera_in_world: &Point3,
    up_in_world: &Vector3,
    support_plane: Option<&Plane>,
    params: &PlannerParams,
    trace: &mut PlanTrace,
    stages: &mut Vec<StageReport>,
) -> Result<(), FailureReason> {
    let pca = record(stages, pca_step(points_in_world, params, trace))?; // eq. (1)–(2)
    let frame = object_frame_step(points_in_world, &pca, camera_in_world, up_in_world, trace);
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
fn pca_step(
    points_in_world: &[Point3],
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
        return (report, Err(FailureReason::EmptyCloud));
    }
    let t = Instant::now();
    let pca = match pca::principal_axis(points_in_world, params.min_points, params.min_eigen_ratio)
    {
        Ok(p) => p,
        Err(e) => {
            let detail = format!("no principal axis: {e}");
            let report = StageReport::since("pca", t, points_in_world.len(), detail);
            return (report, Err(FailureReason::NoPrincipalAxis));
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

/// Step 3: the object frame of eq. (3) from the principal axis, the camera
/// position P_s and "up", and the points in it (Fig. 2 d).
fn object_frame_step(
    points_in_world: &[Point3],
    pca: &Pca,
    camera_in_world: &Point3,
    up_in_world: &Vector3,
    trace: &mut PlanTrace,
) -> Step<()> {
    let t = Instant::now();
    let axis = &pca.eigenvectors[0];
    let Ok(frame) = ObjectFrame::new(pca.centroid, axis, camera_in_world, up_in_world) else {
        let detail = "camera lies on the principal axis".into();
        let report = StageReport::since("object_frame", t, points_in_world.len(), detail);
        return (report, Err(FailureReason::NoPrincipalAxis));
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
            let detail = format!("no contour: {e}");
            let report = StageReport::since("concave_hull", t, trace.projected.len(), detail);
            return (report, Err(FailureReason::NoPrincipalAxis));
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
            let detail = format!(
                "scan refused: {:.3e} crossings over the guard {:.3e}",
                e.crossings, e.limit
            );
            let report = StageReport::since("graspable_zone", t, 0, detail);
            return (report, Err(FailureReason::TooWide));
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
    (
        StageReport::since("graspable_zone", t, graspable, detail),
        Ok(()),
    )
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
            return (report, Err(reason));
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
