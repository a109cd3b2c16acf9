//! The turned views of [`plan_object`](super::plan_object) (beyond the paper's
//! single view, Sec. II): when the eq. (3) view fails, its closing direction
//! is turned about the principal axis, the virtual viewpoints of Sec. V (eq. 8),
//! nearest the real camera first, and the first turn that passes steps 4–7
//! gives the grasp.

use std::time::Instant;

use super::grasp::{FailureReason, GraspStatus, ViewReport};
use super::object_frame::ObjectFrame;
use super::params::PlannerParams;
use super::pca::Pca;
use super::steps::{Failure, new_trace, run_view};
use super::trace::PlanTrace;
use crate::cloud::filter::Plane;
use crate::geom::{Point3, Vector3};
use crate::report::StageReport;

/// The turn search after the eq. (3) view failed with `first` (already in
/// `trace.failure`): returns the trace of the first turned view that gave a
/// grasp and its virtual camera, else `trace` (its detail extended) and the
/// real camera. Its reports go to `stages` and `views`.
#[allow(clippy::too_many_arguments)]
pub(super) fn turn_views(
    points_in_world: &[Point3],
    pca: &Pca,
    axis: &Vector3,
    camera_in_world: &Point3,
    up_in_world: &Vector3,
    support_plane: Option<&Plane>,
    params: &PlannerParams,
    first: Failure,
    mut trace: PlanTrace,
    stages: &mut Vec<StageReport>,
    views: &mut Vec<ViewReport>,
) -> (PlanTrace, Point3) {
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
            pca,
            axis,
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
