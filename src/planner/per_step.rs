//! One function per step of [`plan_object`](super::plan_object) (paper
//! Sec. II.B, steps 3–7): each fills its part of the [`PlanTrace`] and returns
//! its [`StageReport`] with what it found or the failure risk that stops the plan.

use std::time::Instant;

use super::concave_hull::{self, Xy};
use super::grasp::FailureReason;
use super::object_frame::ObjectFrame;
use super::params::PlannerParams;
use super::pca::{self, Pca};
use super::select::{self, Candidate, RobustContext, Selection, SupportInObject};
use super::steps::{Failure, Step};
use super::trace::PlanTrace;
use super::{force_balance, graspable_zone};
use crate::cloud::filter::Plane;
use crate::geom::{Point3, Vector3};
use crate::report::StageReport;

/// Step 3 input: the principal axis by PCA, eq. (1)–(2) (risk 1 when there is none).
///
/// Deviation from paper: when λ1 < min_eigen_ratio · λ2 (a mug with its
/// handle, a can or cup seen from above: round views) and `up_known`, the
/// axis is "up" (the removed table's normal, or the given up) instead of a
/// `no_principal_axis`, if [`PlannerParams::axis_fallback`]; the trace's
/// `axis_from_up` says so. A round object standing on a table is grasped
/// across its body, the same as the paper's bottles.
pub(super) fn pca_step(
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
pub(super) fn object_frame_step(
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
pub(super) fn concave_hull_step(params: &PlannerParams, trace: &mut PlanTrace) -> Step<()> {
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
pub(super) fn graspable_zone_step(params: &PlannerParams, trace: &mut PlanTrace) -> Step<()> {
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
pub(super) fn xoy_balance_step(params: &PlannerParams, trace: &mut PlanTrace) -> StageReport {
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
pub(super) fn xoz_balance_step(params: &PlannerParams, trace: &PlanTrace) -> StageReport {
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
pub(super) fn select_step(
    params: &PlannerParams,
    up_in_world: &Vector3,
    support_plane: Option<&Plane>,
    trace: &mut PlanTrace,
) -> Step<()> {
    let t = Instant::now();
    let chosen = match (params.selection, trace.frame) {
        // With no candidate `select_robust` fails as its first step, `select_best`, does:
        // the robust context (a pass over the points) is then not built.
        (Selection::Robust, Some(frame)) if !trace.candidates.is_empty() => {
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
