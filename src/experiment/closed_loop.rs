//! The closed loop of paper Sec. II.C in simulation: scan, plan, and when the view gives no
//! grasp move the simulated camera to the viewpoint [`next_viewpoint`] suggests (a rotation
//! about the principal axis through the centroid, eq. 6), scan and plan again, up to
//! `max_views` views (`pcagrasp grasp --max-views K`, default 3). The last view's grasp is
//! the one executed; its `views` list holds every view tried, in order.
//!
//! Each view `k` is a seeded scan: view 0 is exactly [`scan_and_plan`]'s scan (same camera,
//! look-at point and noise seed), later views take the suggested camera and look at the
//! suggested point (the centroid) with a noise seed hashed from the trial seed and `k`. So
//! a trial is a pure function of its seed, and `max_views = 1` plans exactly what
//! [`scan_and_plan`] plans.
//!
//! [`scan_and_plan`]: super::runner::scan_and_plan

use std::time::Instant;

use crate::geom::Point3;
use crate::planner::{
    Grasp, GraspStatus, NoNextView, ViewReport, ViewpointChange, next_viewpoint, plan,
};
use crate::report::millis_since;
use crate::sensor::{ObjectScan, ScanParams, scan_object_in, splitmix64_finalize};

use super::error::ExperimentError;
use super::runner::{ScanPlan, ScanRequest, noise_seed};

/// Default number of views of the closed loop, K (the default).
pub const DEFAULT_MAX_VIEWS: usize = 3;

/// Tuning of the closed loop.
#[derive(Debug, Clone, PartialEq)]
pub struct ClosedLoopParams {
    /// Most views tried, K ≥ 1, count (default [`DEFAULT_MAX_VIEWS`] = 3). 1 is the plain
    /// single-view planner.
    pub max_views: usize,
}

impl Default for ClosedLoopParams {
    fn default() -> Self {
        ClosedLoopParams {
            max_views: DEFAULT_MAX_VIEWS,
        }
    }
}

/// One view of the loop: where the camera was, what the planner said, and the move it
/// suggested.
#[derive(Debug, Clone, PartialEq)]
pub struct ViewScan {
    /// The (hand) camera's optical centre, world frame, metres.
    pub camera_in_world: Point3,
    /// The point it looked at, world frame, metres.
    pub look_at_in_world: Point3,
    /// This view's grasp (world frame, possibly `no_grasp`).
    pub grasp: Grasp,
    /// The viewpoint change from this view, or why there is none.
    pub change: Result<ViewpointChange, NoNextView>,
    /// Points the sensor returned.
    pub scanned_points: usize,
    /// Wall time of the render, milliseconds.
    pub scan_ms: f64,
    /// Wall time of the plan and the viewpoint change, milliseconds.
    pub plan_ms: f64,
}

impl ViewScan {
    /// This view as the grasp JSON's `views` entry (`theta_rad` null: a real view). For a
    /// `no_grasp` view the figures (`xoy_angle`, `xoz_dz`, `width`) are those of the best
    /// grasp area the main plane was fitted to, when finite; `position` only for a grasp.
    pub fn report(&self) -> ViewReport {
        let g = &self.grasp;
        let area = self.change.as_ref().ok().map(|c| &c.area);
        let finite = |v: f64| v.is_finite().then_some(v);
        ViewReport {
            theta_rad: None,
            camera: self.camera_in_world.coords.into(),
            status: g.status,
            failure: g.failure,
            xoy_angle: g.xoy_angle.or(area.and_then(|a| finite(a.xoy_angle))),
            xoz_dz: g.xoz_dz.or(area.and_then(|a| finite(a.xoz_dz))),
            width: g.width.or(area.and_then(|a| finite(a.width))),
            position: g.position,
            points: g.points,
            look_at: Some(self.look_at_in_world.coords.into()),
            next_view: self.change.as_ref().ok().map(ViewpointChange::next_view),
            no_next_view: match self.change {
                Err(NoNextView::Planned) | Ok(_) => None,
                Err(why) => Some(why),
            },
        }
    }
}

/// One line for the terminal about `views` entry `index` of a grasp: the camera, the
/// verdict and the move it suggested (`view 1: camera (…) m, 812 points: no_grasp
/// (TooWide); main plane W_m 139.8 mm: tangent move, α 76.9°, β −76.9°`).
pub fn view_line(index: usize, view: &ViewReport) -> String {
    let c = view.camera;
    let mm = |v: Option<f64>| v.unwrap_or(f64::NAN) * 1e3;
    let verdict = match (view.status, view.failure) {
        (GraspStatus::Ok, _) => format!(
            "grasp, width {:.1} mm, XOY {:.4} rad, ΔZ {:.2} mm",
            mm(view.width),
            view.xoy_angle.unwrap_or(f64::NAN),
            mm(view.xoz_dz)
        ),
        (_, failure) => format!("no_grasp ({failure:?})"),
    };
    let next = match (&view.next_view, view.status) {
        (Some(n), _) => format!(
            "; main plane W_m {:.1} mm: {:?} move, α {:.1}°, β {:+.1}°",
            n.main_plane_width_m * 1e3,
            n.view_move,
            n.alpha_rad.to_degrees(),
            n.beta_rad.to_degrees()
        ),
        (None, GraspStatus::Ok) => String::new(),
        (None, GraspStatus::NoGrasp) => match view.no_next_view {
            Some(why) => format!("; no new view: {why}"),
            None => "; no new view".to_string(),
        },
    };
    format!(
        "view {index}: camera ({:.3}, {:.3}, {:.3}) m, {} points: {verdict}{next}",
        c[0], c[1], c[2], view.points
    )
}

/// What [`plan_with_viewpoint_changes`] gave.
#[derive(Debug, Clone, PartialEq)]
pub struct ClosedLoopPlan {
    /// Every view tried, in order (at least one).
    pub views: Vec<ViewScan>,
    /// The last view's grasp with `views` filled: the one to execute.
    pub grasp: Grasp,
}

impl ClosedLoopPlan {
    /// The loop as the runner's [`ScanPlan`]: the last camera and the final grasp, the
    /// points of the last scan, and the times summed over the views.
    pub fn scan_plan(&self) -> ScanPlan {
        let last = self.views.last().expect("the loop tries at least one view");
        ScanPlan {
            camera_in_world: last.camera_in_world,
            grasp: self.grasp.clone(),
            scanned_points: last.scanned_points,
            scan_ms: self.views.iter().map(|v| v.scan_ms).sum(),
            plan_ms: self.views.iter().map(|v| v.plan_ms).sum(),
        }
    }
}

/// The noise seed of view `k` of trial `seed`: view 0 is [`scan_and_plan`]'s.
///
/// [`scan_and_plan`]: super::runner::scan_and_plan
fn view_noise_seed(seed: u64, k: usize) -> u64 {
    if k == 0 {
        noise_seed(seed)
    } else {
        noise_seed(splitmix64_finalize(
            seed ^ (k as u64).wrapping_mul(0x9e37_79b9_7f4a_7c15),
        ))
    }
}

/// The closed loop (module docs): from `req`'s camera, up to `params.max_views` views of
/// scan → [`plan`] → [`next_viewpoint`]; stops at the first grasp, or when no new view is
/// suggested. `req.planner` gives G_r and the rest.
///
/// At least one view is tried (`max_views` 0 counts as 1).
///
/// # Errors
/// [`ExperimentError::Sensor`] or [`ExperimentError::Plan`] for bad input; a view that
/// gives no grasp is a view, not an error.
pub fn plan_with_viewpoint_changes(
    req: &ScanRequest<'_>,
    params: &ClosedLoopParams,
) -> Result<ClosedLoopPlan, ExperimentError> {
    run_loop(req, params, None)
}

/// [`plan_with_viewpoint_changes`] whose view 0 is `first`, a scan the caller already made
/// from `req`'s camera (the reproduction's own scan, with its own noise seed), instead of
/// scanning it again; views 1 and later are scanned as there. `first` must be a single
/// camera's scan (the closed loop moves one camera); its `scan_ms` counts as 0 here.
///
/// # Errors
/// As [`plan_with_viewpoint_changes`].
pub fn plan_with_viewpoint_changes_from(
    req: &ScanRequest<'_>,
    params: &ClosedLoopParams,
    first: &ObjectScan,
) -> Result<ClosedLoopPlan, ExperimentError> {
    run_loop(req, params, Some(first))
}

fn run_loop(
    req: &ScanRequest<'_>,
    params: &ClosedLoopParams,
    first: Option<&ObjectScan>,
) -> Result<ClosedLoopPlan, ExperimentError> {
    let name = || req.object.name.clone();
    let mut views: Vec<ViewScan> = Vec::new();
    let mut camera_in_world = req.camera_in_world;
    let mut look_at_in_world: Option<Point3> = None;
    for k in 0..params.max_views.max(1) {
        let t = Instant::now();
        let scan_params = ScanParams {
            camera_in_world: Some(camera_in_world),
            look_at_in_world,
            rig: req.rig,
            noise: req.noise,
            seed: view_noise_seed(req.seed, k),
            ..ScanParams::default()
        };
        let (_, target) = crate::sensor::scan_view(req.object, &scan_params);
        let scanned;
        let scan = match (k, first) {
            (0, Some(given)) => given,
            _ => {
                scanned =
                    scan_object_in(req.scene, req.object, &scan_params).map_err(|source| {
                        ExperimentError::Sensor {
                            object: name(),
                            viewpoint: req.viewpoint,
                            source,
                        }
                    })?;
                &scanned
            }
        };
        let cloud = scan.planning_cloud();
        let scan_ms = if k == 0 && first.is_some() {
            0.0
        } else {
            millis_since(t)
        };
        let t = Instant::now();
        let outcome = plan(cloud, req.planner).map_err(|source| ExperimentError::Plan {
            object: name(),
            viewpoint: req.viewpoint,
            source,
        })?;
        let change = next_viewpoint(&outcome, req.planner);
        let mut grasp = outcome.grasp;
        grasp.next_view = change.as_ref().ok().map(ViewpointChange::next_view);
        let view = ViewScan {
            camera_in_world: cloud.camera_in_world(),
            look_at_in_world: target,
            grasp,
            change,
            scanned_points: cloud.len(),
            scan_ms,
            plan_ms: millis_since(t),
        };
        let next = view
            .change
            .as_ref()
            .ok()
            .map(|c| (c.new_camera_in_world, c.centroid_in_world));
        views.push(view);
        match next {
            Some((eye, target)) => {
                camera_in_world = eye;
                look_at_in_world = Some(target);
            }
            None => break,
        }
    }
    let mut grasp = views.last().expect("max_views ≥ 1").grasp.clone();
    grasp.views = views.iter().map(ViewScan::report).collect();
    Ok(ClosedLoopPlan { views, grasp })
}
