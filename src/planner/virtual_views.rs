//! Two cameras and virtual viewpoints (paper Sec. V, Figs. 16–27, eq. 7–10).
//!
//! [`plan_dual`] takes the head camera's and the hand camera's clouds (each carrying its
//! `world_from_camera`, the two rows of eq. 7) and:
//!
//! 1. filters each cloud on its own (step 1: range gate around its camera, voxel grid, table
//!    removal, object cluster; Fig. 18 b, e), both moved to the world frame (Fig. 18 c, f);
//! 2. fuses the two objects into the "big" partial cloud (Fig. 18 g), head points first;
//! 3. runs PCA once on the fused cloud (eq. 1–2): centroid O_c and principal axis Y;
//! 4. allocates virtual viewpoints about the axis from the hand camera q_θ0 to the head
//!    camera q_θ1, q_θi = q_θ0 + iΔθ (Sec. V.B, Fig. 19; [`virtual_viewpoints`]);
//! 5. at each viewpoint builds the virtual object frame of eq. (8) (the same construction as
//!    eq. 3 with the viewpoint in place of the camera: [`ObjectFrame::new`]), moves the fused
//!    cloud into it (Fig. 21) and runs steps 4–6 (hull, scanlines, XOY balance) for that
//!    view's best XOY candidate g_i: the grasp vector G = (g_1, …, g_n) (Fig. 24);
//! 6. takes ΔZ of eq. (9)–(10) of every g_i (Fig. 27) and returns the g_i with the **smallest**
//!    ΔZ as the final grasp (Sec. V.E.2), with one [`ViewReport`] per viewpoint in
//!    `Grasp::views`.
//!
//! Steps 1–3 do not depend on the viewpoint and run once; steps 4–6 run per viewpoint, in
//! parallel (rayon), each view a pure function of the fused cloud and its angle, so the result
//! does not depend on the thread count.
//!
//! What the paper leaves open, and what we chose:
//! - *Which way round.* The viewpoints go from the hand camera to the head camera the short
//!   way about the axis (|θ1| ≤ π); exactly opposite cameras (θ1 = π) go the positive way
//!   (counter-clockwise about +Y).
//! - *The last viewpoint.* q_θ0 + iΔθ rarely lands on the head camera; we add the head
//!   camera's own angle θ1 as the last viewpoint when the grid misses it by more than
//!   1e-9 rad, so that both real cameras are always among the viewpoints.
//! - *Where a viewpoint sits.* Eq. (8) only uses the viewpoint's direction from the axis, so
//!   any point on that half-plane gives the same frame. We report the point whose distance
//!   from the axis and height along it are interpolated linearly in θ between the hand
//!   camera's and the head camera's: q_θ0 is the hand camera, q_θ1 the head camera.
//! - *Limits.* A view's best XOY candidate joins G only when its angle passes the step 6
//!   limit (`max_xoy_angle_rad`, risk 3); the final grasp is the member of G with the
//!   smallest ΔZ, and it is `no_grasp` (`unbalanced_xoz`, risk 4) when even that ΔZ is not
//!   below `max_xoz_dz_m`. Ties in ΔZ go to the smaller XOY angle, then the lower view index.
//! - Deviation from paper: each cloud's object is its Euclidean cluster nearest that
//!   camera's optical axis (step 1's clustering, README); the paper's scenes hold one object.
// `!(x > 0.0)` style tests are deliberate: they are also true for NaN.
#![allow(clippy::neg_cmp_op_on_partial_ord)]

use std::time::Instant;

use rayon::prelude::*;

use super::concave_hull::{self, Xy};
use super::error::PlanError;
use super::force_balance::ContactSums;
use super::grasp::{
    FailureReason, GRASP_SCHEMA, Grasp, GraspFrame, GraspStatus, ObjectFrameJson, PlaneJson,
    ViewReport,
};
use super::graspable_zone;
use super::object_frame::ObjectFrame;
use super::params::PlannerParams;
use super::pca::{self, Pca};
use super::select::{self, Candidate};
use super::steps::{check_camera, check_points};
use crate::cloud::Cloud;
use crate::cloud::filter::{FilterOutput, filter_scene};
use crate::geom::{Point3, Vector3};
use crate::report::{StageReport, millis_since};

/// Default search step Δθ between virtual viewpoints (paper Sec. V.B), degrees.
pub const DEFAULT_STEP_DEG: f64 = 5.0;

/// Tuning of the virtual-viewpoint search (paper Sec. V.B).
#[derive(Debug, Clone, Copy, PartialEq, serde::Deserialize, serde::Serialize)]
#[serde(default, deny_unknown_fields)]
pub struct VirtualViewParams {
    /// Search step Δθ between consecutive virtual viewpoints about the principal axis,
    /// radians (default 5° = [`DEFAULT_STEP_DEG`]); at least 0.1° and at most 180°.
    pub step_rad: f64,
}

impl Default for VirtualViewParams {
    fn default() -> Self {
        VirtualViewParams {
            step_rad: DEFAULT_STEP_DEG.to_radians(),
        }
    }
}

impl VirtualViewParams {
    /// [`PlanError::InvalidParams`] (field `step_rad`) unless 0.1° ≤ Δθ ≤ 180°.
    pub fn validate(&self) -> Result<(), PlanError> {
        let lo = 0.1f64.to_radians();
        let hi = std::f64::consts::PI;
        if self.step_rad.is_finite() && self.step_rad >= lo && self.step_rad <= hi {
            Ok(())
        } else {
            Err(PlanError::InvalidParams {
                field: "step_rad",
                message: format!(
                    "{} rad is outside [{lo:.6}, {hi:.6}] (0.1° to 180°)",
                    self.step_rad
                ),
            })
        }
    }
}

/// One virtual viewpoint q_θi (paper Sec. V.B), world frame.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct VirtualViewpoint {
    /// θ_i: angle about the principal axis from the hand camera, radians; its sign is the
    /// direction toward the head camera (positive = counter-clockwise about +Y).
    pub theta_rad: f64,
    /// The viewpoint, metres.
    pub camera_in_world: Point3,
}

/// Why no virtual viewpoint can be placed: a camera lies on the principal axis, so its
/// angle about the axis is undefined (reported as `no_principal_axis`).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum ViewpointFailure {
    /// The hand camera lies on the principal axis.
    HandOnAxis,
    /// The head camera lies on the principal axis.
    HeadOnAxis,
}

/// The virtual viewpoints q_θi = q_θ0 + iΔθ about the axis through `centroid_in_world`
/// along `axis_in_world` (unit), from the hand camera (θ_0 = 0) to the head camera (θ_1),
/// the short way, `step_rad` apart, the head camera's own angle last (module docs).
///
/// Every viewpoint's angle lies between 0 and θ_1, and its distance from the axis and
/// height along it between the two cameras'.
pub fn virtual_viewpoints(
    centroid_in_world: &Point3,
    axis_in_world: &Vector3,
    hand_camera_in_world: &Point3,
    head_camera_in_world: &Point3,
    step_rad: f64,
) -> Result<Vec<VirtualViewpoint>, ViewpointFailure> {
    let y = axis_in_world.normalize();
    let split = |camera: &Point3| {
        let d = camera - centroid_in_world;
        let along = d.dot(&y);
        let across = d - y * along;
        (along, across, d.norm())
    };
    let (hand_along, hand_across, hand_dist) = split(hand_camera_in_world);
    let (head_along, head_across, head_dist) = split(head_camera_in_world);
    let on_axis = |across: &Vector3, dist: f64| !(across.norm() > 1e-9 * dist.max(1e-300));
    if on_axis(&hand_across, hand_dist) {
        return Err(ViewpointFailure::HandOnAxis);
    }
    if on_axis(&head_across, head_dist) {
        return Err(ViewpointFailure::HeadOnAxis);
    }
    let (hand_r, head_r) = (hand_across.norm(), head_across.norm());
    let u = hand_across / hand_r; // direction of q_θ0 from the axis
    let w = y.cross(&u); // u rotated by +90° about y
    // θ_1 in (−π, π]: the head camera's angle from the hand camera about +Y.
    let mut theta_head = head_across.dot(&w).atan2(head_across.dot(&u));
    if theta_head <= -std::f64::consts::PI + 1e-12 {
        theta_head = std::f64::consts::PI;
    }
    let span = theta_head.abs();
    let sign = if theta_head < 0.0 { -1.0 } else { 1.0 };
    let num_steps = (span / step_rad + 1e-9).floor() as usize;
    let mut thetas: Vec<f64> = (0..=num_steps)
        .map(|i| sign * i as f64 * step_rad)
        .collect();
    if span - num_steps as f64 * step_rad > 1e-9 {
        thetas.push(theta_head);
    }
    Ok(thetas
        .into_iter()
        .map(|theta| {
            let t = if span > 0.0 { theta / theta_head } else { 0.0 };
            let t = t.clamp(0.0, 1.0);
            let along = hand_along + t * (head_along - hand_along);
            let r = hand_r + t * (head_r - hand_r);
            let (s, c) = theta.sin_cos();
            let dir = u * c + w * s;
            VirtualViewpoint {
                theta_rad: theta,
                camera_in_world: centroid_in_world + y * along + dir * r,
            }
        })
        .collect())
}

/// What one virtual viewpoint gave (paper Sec. V.C–E): its eq. (8) frame and its best XOY
/// candidate g_i (object frame of this view).
#[derive(Debug, Clone, PartialEq)]
pub struct VirtualView {
    /// The viewpoint.
    pub viewpoint: VirtualViewpoint,
    /// The virtual object frame of eq. (8) (right-handed, scene.md), `None` if it could not
    /// be built.
    pub frame: Option<ObjectFrame>,
    /// The view's best XOY candidate g_i (steps 4–6), in this view's frame.
    pub candidate: Option<Candidate>,
    /// Every candidate's count (for the report), count.
    pub num_candidates: usize,
    /// Why this view gave no grasp, if so.
    pub failure: Option<FailureReason>,
}

impl VirtualView {
    /// The grasp centre of g_i in the world (mid-window, mean contact depth), metres.
    pub fn position_in_world(&self) -> Option<Point3> {
        let (c, frame) = (self.candidate.as_ref()?, self.frame.as_ref()?);
        Some(frame.to_world(&Point3::new(c.centre_x, c.centre_y(), c.depth())))
    }

    /// The two contact points of g_i in the world: the fitted side lines at the window's
    /// centre y, at each side's mean contact depth (left, right), metres.
    pub fn contacts_in_world(&self) -> Option<[Point3; 2]> {
        let (c, frame) = (self.candidate.as_ref()?, self.frame.as_ref()?);
        let y = c.centre_y();
        let depth = |z: f64| if z.is_finite() { z } else { c.depth() };
        Some([
            frame.to_world(&Point3::new(c.left_line.x_at(y), y, depth(c.mean_z[0]))),
            frame.to_world(&Point3::new(c.right_line.x_at(y), y, depth(c.mean_z[1]))),
        ])
    }

    /// This view as the grasp JSON's `views` entry.
    pub fn report(&self, num_points: usize) -> ViewReport {
        let c = self.candidate.as_ref();
        ViewReport {
            theta_rad: Some(self.viewpoint.theta_rad),
            camera: self.viewpoint.camera_in_world.coords.into(),
            status: if self.failure.is_none() {
                GraspStatus::Ok
            } else {
                GraspStatus::NoGrasp
            },
            failure: self.failure,
            xoy_angle: c.map(|c| c.xoy_angle),
            xoz_dz: c.map(|c| c.xoz_dz).filter(|dz| dz.is_finite()),
            width: c.map(|c| c.width),
            position: self.position_in_world().map(|p| p.coords.into()),
            points: num_points,
            look_at: None,
            next_view: None,
            no_next_view: None,
        }
    }
}

/// The result of [`plan_dual`] / [`plan_fused`]: the final grasp (with `views`) and what
/// every stage computed, for the pictures (`plot_virtual`) and tests.
#[derive(Debug, Clone, PartialEq)]
pub struct DualPlanOutcome {
    /// The contract's grasp, world frame; `views` holds one entry per virtual viewpoint.
    pub grasp: Grasp,
    /// The fused "big" partial cloud of the object (Fig. 18 g), world frame, metres.
    pub fused_in_world: Vec<Point3>,
    /// How many of `fused_in_world` came from the head camera (they come first).
    pub num_head_points: usize,
    /// PCA of the fused cloud (eq. 1–2), if it ran and found an axis.
    pub pca: Option<Pca>,
    /// The principal axis Y, signed to point up, world frame (unit), if found.
    pub axis_in_world: Option<Vector3>,
    /// Every virtual viewpoint, hand camera first.
    pub views: Vec<VirtualView>,
    /// Index into `views` of the final grasp's view.
    pub chosen_view: Option<usize>,
    /// The hand camera q_θ0 and the head camera q_θ1, world frame, metres.
    pub hand_camera_in_world: Point3,
    /// The head camera, world frame, metres.
    pub head_camera_in_world: Point3,
    /// Step 1 on the head camera's cloud ([`plan_dual`] only).
    pub head_filter: Option<FilterOutput>,
    /// Step 1 on the hand camera's cloud ([`plan_dual`] only).
    pub hand_filter: Option<FilterOutput>,
}

/// Paper Sec. V on the head and hand clouds: filter each, fuse, PCA once, the virtual
/// viewpoints, the final grasp with the smallest ΔZ (module docs).
///
/// Each cloud must carry its camera pose (`world_from_camera`, eq. 7): a PCD file's
/// `VIEWPOINT`, as `pcagrasp scan --rig dual` writes them. "Up" (the principal axis's sign)
/// is the normal of the table removed from the hand cloud, else from the head cloud, else
/// world +Z. `millis` covers all of it, both filters included.
///
/// # Errors
/// [`PlanError::UnknownCameraPose`] when a cloud has no pose, and the checks of
/// [`plan`](super::plan) (non-finite points or cameras, bad parameters).
pub fn plan_dual(
    head: &Cloud,
    hand: &Cloud,
    params: &PlannerParams,
    views: &VirtualViewParams,
) -> Result<DualPlanOutcome, PlanError> {
    let start = Instant::now();
    params.validate()?;
    views.validate()?;
    let mut poses = [None, None];
    for (i, (name, cloud)) in [("head", head), ("hand", hand)].into_iter().enumerate() {
        let pose = cloud
            .world_from_camera
            .ok_or(PlanError::UnknownCameraPose { camera: name })?;
        check_points(&cloud.points)?;
        check_camera(&pose.translation.vector)?;
        poses[i] = Some(pose);
    }
    // Step 1 on each cloud (Fig. 18 b, e), in the world frame (Fig. 18 c, f); the two
    // cameras are independent, so they run side by side.
    let filter_one = |cloud: &Cloud| {
        let world_from_camera = cloud.world_from_camera_or_identity();
        let points = cloud.points_in_world();
        filter_scene(
            &points,
            &cloud.camera_in_world(),
            &(world_from_camera * Vector3::z()),
            Some(&cloud.up_in_world),
            &params.filter,
        )
    };
    let (head_filter, hand_filter) = rayon::join(|| filter_one(head), || filter_one(hand));
    let up_in_world = hand_filter
        .plane
        .or(head_filter.plane)
        .map(|fit| fit.plane.normal)
        .unwrap_or(hand.up_in_world);
    let plane = hand_filter.plane.or(head_filter.plane);
    // Fig. 18 g: the "big" partial cloud, head points first.
    let t = Instant::now();
    let mut fused = Vec::with_capacity(head_filter.object.len() + hand_filter.object.len());
    fused.extend_from_slice(&head_filter.object);
    fused.extend_from_slice(&hand_filter.object);
    let fusion = StageReport::since(
        "fusion",
        t,
        fused.len(),
        format!(
            "{} head + {} hand object points",
            head_filter.object.len(),
            hand_filter.object.len()
        ),
    );
    let mut stages: Vec<StageReport> = Vec::new();
    for (prefix, f) in [("head", &head_filter), ("hand", &hand_filter)] {
        stages.extend(f.stages.iter().map(|s| StageReport {
            name: format!("{prefix}_{}", s.name),
            ..s.clone()
        }));
    }
    stages.push(fusion);
    let num_head = head_filter.object.len();
    let mut out = plan_fused_checked(
        fused,
        num_head,
        &hand.camera_in_world(),
        &head.camera_in_world(),
        &up_in_world,
        params,
        views,
    );
    stages.append(&mut out.grasp.stages);
    out.grasp.stages = stages;
    out.grasp.support_plane = plane.map(|fit| PlaneJson {
        normal: fit.plane.normal.into(),
        offset: fit.plane.offset_m,
    });
    out.grasp.millis = millis_since(start);
    out.head_filter = Some(head_filter);
    out.hand_filter = Some(hand_filter);
    Ok(out)
}

/// Paper Sec. V from the fused object cloud on (steps 3–7 of [`plan_dual`] without the
/// filtering): `fused_in_world` is the "big" partial cloud, world frame, metres, its first
/// `num_head_points` from the head camera; the two camera positions and "up" as in
/// [`plan_dual`].
///
/// # Errors
/// Non-finite points, cameras or up, or bad parameters.
pub fn plan_fused(
    fused_in_world: &[Point3],
    num_head_points: usize,
    hand_camera_in_world: &Point3,
    head_camera_in_world: &Point3,
    up_in_world: &Vector3,
    params: &PlannerParams,
    views: &VirtualViewParams,
) -> Result<DualPlanOutcome, PlanError> {
    let start = Instant::now();
    params.validate()?;
    views.validate()?;
    check_points(fused_in_world)?;
    check_camera(&hand_camera_in_world.coords)?;
    check_camera(&head_camera_in_world.coords)?;
    super::steps::check_up(up_in_world)?;
    let mut out = plan_fused_checked(
        fused_in_world.to_vec(),
        num_head_points.min(fused_in_world.len()),
        hand_camera_in_world,
        head_camera_in_world,
        up_in_world,
        params,
        views,
    );
    out.grasp.millis = millis_since(start);
    Ok(out)
}

/// Rank of a failure along the pipeline: the final `no_grasp` reports the failure of the
/// view that got furthest.
fn failure_rank(f: FailureReason) -> u8 {
    match f {
        FailureReason::EmptyCloud | FailureReason::TooNearCamera => 0,
        FailureReason::NoPrincipalAxis => 1,
        FailureReason::NoContour => 2,
        FailureReason::TooWide | FailureReason::ShortGraspableZone => 3,
        FailureReason::UnbalancedXoy => 4,
        FailureReason::UnbalancedXoz => 5,
        FailureReason::TableCollision => 6,
    }
}

fn plan_fused_checked(
    fused: Vec<Point3>,
    num_head_points: usize,
    hand_camera_in_world: &Point3,
    head_camera_in_world: &Point3,
    up_in_world: &Vector3,
    params: &PlannerParams,
    view_params: &VirtualViewParams,
) -> DualPlanOutcome {
    let mut stages = Vec::new();
    let mut out = DualPlanOutcome {
        grasp: empty_grasp(hand_camera_in_world, fused.len()),
        fused_in_world: Vec::new(),
        num_head_points,
        pca: None,
        axis_in_world: None,
        views: Vec::new(),
        chosen_view: None,
        hand_camera_in_world: *hand_camera_in_world,
        head_camera_in_world: *head_camera_in_world,
        head_filter: None,
        hand_filter: None,
    };
    let fail = |mut out: DualPlanOutcome, stages: Vec<StageReport>, f: FailureReason| {
        out.grasp.failure = Some(f);
        out.grasp.stages = stages;
        out
    };
    if fused.is_empty() {
        stages.push(StageReport {
            name: "pca".into(),
            millis: 0.0,
            count: 0,
            detail: "no points".into(),
        });
        out.fused_in_world = fused;
        return fail(out, stages, FailureReason::EmptyCloud);
    }
    // Step 3, once: eq. (1)–(2) on the fused cloud.
    let t = Instant::now();
    let pca = match pca::principal_axis(&fused, params.min_points, params.min_eigen_ratio) {
        Ok(p) => p,
        Err(e) => {
            stages.push(StageReport::since(
                "pca",
                t,
                fused.len(),
                format!("no principal axis: {e}"),
            ));
            out.fused_in_world = fused;
            return fail(out, stages, FailureReason::NoPrincipalAxis);
        }
    };
    let [l1, l2, l3] = pca.eigenvalues;
    stages.push(StageReport::since(
        "pca",
        t,
        fused.len(),
        format!(
            "λ = ({l1:.3e}, {l2:.3e}, {l3:.3e}) m², λ1/λ2 = {:.2}",
            l1 / l2.max(1e-300)
        ),
    ));
    // The axis's sign: the eq. (3) rule (toward up), shared by every view.
    let t = Instant::now();
    let Ok(hand_frame) = ObjectFrame::new(
        pca.centroid,
        &pca.eigenvectors[0],
        hand_camera_in_world,
        up_in_world,
    ) else {
        stages.push(StageReport::since(
            "virtual_viewpoints",
            t,
            0,
            "hand camera on the principal axis".into(),
        ));
        out.pca = Some(pca);
        out.fused_in_world = fused;
        return fail(out, stages, FailureReason::NoPrincipalAxis);
    };
    let axis = hand_frame.y_in_world;
    out.axis_in_world = Some(axis);
    let viewpoints = match virtual_viewpoints(
        &pca.centroid,
        &axis,
        hand_camera_in_world,
        head_camera_in_world,
        view_params.step_rad,
    ) {
        Ok(v) => v,
        Err(e) => {
            stages.push(StageReport::since(
                "virtual_viewpoints",
                t,
                0,
                format!("{e:?}"),
            ));
            out.pca = Some(pca);
            out.fused_in_world = fused;
            return fail(out, stages, FailureReason::NoPrincipalAxis);
        }
    };
    let theta_head = viewpoints.last().map_or(0.0, |v| v.theta_rad);
    stages.push(StageReport::since(
        "virtual_viewpoints",
        t,
        viewpoints.len(),
        format!(
            "{} viewpoints from the hand camera (θ0 = 0) to the head camera (θ1 = {:.2}°), Δθ = {:.2}°",
            viewpoints.len(),
            theta_head.to_degrees(),
            view_params.step_rad.to_degrees()
        ),
    ));
    // Steps 4–6 at every viewpoint (eq. 8, Figs. 21–24), in parallel, in order.
    let t = Instant::now();
    let views: Vec<VirtualView> = viewpoints
        .par_iter()
        .map(|vp| plan_view(&fused, &pca, &axis, up_in_world, vp, params))
        .collect();
    let in_g = views
        .iter()
        .filter(|v| {
            v.candidate
                .as_ref()
                .is_some_and(|c| c.xoy_angle <= params.max_xoy_angle_rad)
        })
        .count();
    stages.push(StageReport::since(
        "xoy_balance_views",
        t,
        in_g,
        format!(
            "{in_g} of {} views have a best XOY candidate within {:.3} rad (the vector G)",
            views.len(),
            params.max_xoy_angle_rad
        ),
    ));
    // Step 7 over G (eq. 9–10, Fig. 27): the smallest ΔZ.
    let t = Instant::now();
    let chosen = views
        .iter()
        .enumerate()
        .filter_map(|(i, v)| {
            let c = v.candidate.as_ref()?;
            (c.xoy_angle <= params.max_xoy_angle_rad).then_some((i, c))
        })
        .min_by(|(i, a), (j, b)| {
            a.xoz_dz
                .total_cmp(&b.xoz_dz)
                .then(a.xoy_angle.total_cmp(&b.xoy_angle))
                .then(i.cmp(j))
        })
        .map(|(i, c)| (i, c.xoz_dz));
    let num_points = fused.len();
    out.grasp.views = views.iter().map(|v| v.report(num_points)).collect();
    let failure = match chosen {
        Some((_, dz)) if dz < params.max_xoz_dz_m => None,
        Some(_) => Some(FailureReason::UnbalancedXoz),
        None => views
            .iter()
            .filter_map(|v| v.failure)
            .max_by_key(|f| failure_rank(*f))
            .or(Some(FailureReason::TooWide)),
    };
    let detail = match (chosen, failure) {
        (Some((i, dz)), None) => format!(
            "view {i} (θ = {:.2}°): smallest ΔZ {dz:.5} m of {in_g}",
            views[i].viewpoint.theta_rad.to_degrees()
        ),
        (Some((_, dz)), Some(_)) => format!(
            "no grasp: smallest ΔZ {dz:.5} m ≥ {} m",
            params.max_xoz_dz_m
        ),
        (None, f) => format!("no grasp: {f:?}"),
    };
    stages.push(StageReport::since(
        "xoz_balance_views",
        t,
        usize::from(failure.is_none()),
        detail,
    ));
    // The grasp: the chosen view's, else the hand view's frame for the record.
    let shown = chosen.map(|(i, _)| i).unwrap_or(0);
    let view = &views[shown];
    let grasp = &mut out.grasp;
    grasp.camera = view.viewpoint.camera_in_world.coords.into();
    grasp.object_frame = view.frame.map(|f| ObjectFrameJson {
        origin: f.origin_in_world.coords.into(),
        x: f.x_in_world.into(),
        y: f.y_in_world.into(),
        z: f.z_in_world.into(),
    });
    grasp.failure = failure;
    grasp.up = Some((*up_in_world).into());
    if failure.is_some() {
        grasp.detail = Some(dual_failure_detail(&views, chosen, params));
    }
    if let (None, Some(c), Some(frame)) = (failure, view.candidate.as_ref(), view.frame) {
        grasp.status = GraspStatus::Ok;
        grasp.position = view.position_in_world().map(|p| p.coords.into());
        grasp.approach = Some(frame.z_in_world.into());
        grasp.closing = Some(frame.x_in_world.into());
        grasp.width = Some(c.width);
        grasp.xoy_angle = Some(c.xoy_angle);
        grasp.xoz_dz = Some(c.xoz_dz);
        out.chosen_view = Some(shown);
    }
    grasp.stages = stages;
    out.pca = Some(pca);
    out.views = views;
    out.fused_in_world = fused;
    out
}

/// The `detail` sentence of a two-camera `no_grasp`: what the views found and what to change.
fn dual_failure_detail(
    views: &[VirtualView],
    chosen: Option<(usize, f64)>,
    params: &PlannerParams,
) -> String {
    match chosen {
        Some((_, dz)) => format!(
            "every virtual viewpoint's best XOY candidate has ΔZ of at least {:.1} mm, above \
             Z_dif_max {:.1} mm: raise max_xoz_dz_m, or look from between the cameras' sides \
             where the object's faces are seen whole",
            dz * 1e3,
            params.max_xoz_dz_m * 1e3
        ),
        None => format!(
            "none of the {} virtual viewpoints between the hand and head cameras has a \
             candidate within the gripper range {:.0} mm and the XOY limit {:.3} rad: a wider \
             gripper, or cameras that see a narrower side of the object",
            views.len(),
            params.gripper_range_m * 1e3,
            params.max_xoy_angle_rad
        ),
    }
}

/// A `no_grasp` grasp seen from the hand camera, to be filled in.
fn empty_grasp(hand_camera_in_world: &Point3, num_points: usize) -> Grasp {
    Grasp {
        schema: GRASP_SCHEMA.to_string(),
        status: GraspStatus::NoGrasp,
        failure: None,
        frame: GraspFrame::World,
        position: None,
        approach: None,
        closing: None,
        width: None,
        xoy_angle: None,
        xoz_dz: None,
        object_frame: None,
        camera: hand_camera_in_world.coords.into(),
        points: num_points,
        millis: 0.0,
        stages: Vec::new(),
        cluster: None,
        support_plane: None,
        views: Vec::new(),
        next_view: None,
        detail: None,
        up: None,
        up_source: None,
    }
}

/// Steps 4–6 at one virtual viewpoint: the eq. (8) frame, the fused cloud in it (Fig. 21),
/// the concave hull, the scanlines and the XOY balance; g_i is the candidate with the
/// smallest XOY angle ([`select::select_best`] with no limit, so its tie-breaks apply).
fn plan_view(
    fused: &[Point3],
    pca: &Pca,
    axis_in_world: &Vector3,
    up_in_world: &Vector3,
    viewpoint: &VirtualViewpoint,
    params: &PlannerParams,
) -> VirtualView {
    let mut view = VirtualView {
        viewpoint: *viewpoint,
        frame: None,
        candidate: None,
        num_candidates: 0,
        failure: None,
    };
    // Eq. (8): Y = the principal axis, X = O_cV_p × O_cR_p, Z = X × Y (right-handed).
    let Ok(frame) = ObjectFrame::new(
        pca.centroid,
        axis_in_world,
        &viewpoint.camera_in_world,
        up_in_world,
    ) else {
        view.failure = Some(FailureReason::NoPrincipalAxis);
        return view;
    };
    view.frame = Some(frame);
    let points_in_object: Vec<Point3> = fused.iter().map(|p| frame.to_object(p)).collect();
    // Step 4.
    let projection: Vec<Xy> = points_in_object.iter().map(|p| [p.x, p.y]).collect();
    let projected = concave_hull::thin_projection(&projection, params.hull_grid_m);
    let Ok(hull) = concave_hull::alpha_shape(&projected, params.hull_alpha_m) else {
        view.failure = Some(FailureReason::NoContour);
        return view;
    };
    // Step 5, eq. (4).
    let Ok(zone) = graspable_zone::scan(&hull.edges, params.scan_step_m, params.gripper_range_m)
    else {
        view.failure = Some(FailureReason::TooWide);
        return view;
    };
    // Step 6, eq. (5), with the contact sums of eq. (9) for step 7.
    let window_len = select::window_len(params.finger_pad_height_m, params.scan_step_m);
    let sums = ContactSums::new(&zone, &points_in_object, params.contact_band_m);
    let candidates = select::candidates(&zone, &sums, window_len);
    view.num_candidates = candidates.len();
    match select::select_best(&candidates, f64::INFINITY, f64::INFINITY) {
        Ok(i) => {
            let c = candidates[i].clone();
            view.failure = if !(c.xoy_angle <= params.max_xoy_angle_rad) {
                Some(FailureReason::UnbalancedXoy)
            } else if !(c.xoz_dz < params.max_xoz_dz_m) {
                Some(FailureReason::UnbalancedXoz)
            } else {
                None
            };
            view.candidate = Some(c);
        }
        // Every candidate lacks a contact on one side (ΔZ = ∞), or there is none.
        Err(reason) => view.failure = Some(reason),
    }
    view
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn viewpoints_quarter_turn_every_five_degrees() {
        // Axis +Z through the origin; hand camera on +X, head camera on +Y: θ1 = +90°.
        let c = Point3::origin();
        let hand = Point3::new(0.6, 0.0, 0.3);
        let head = Point3::new(0.0, 1.0, 1.0);
        let v = virtual_viewpoints(&c, &Vector3::z(), &hand, &head, 5f64.to_radians()).unwrap();
        assert_eq!(v.len(), 19);
        assert!((v[0].camera_in_world - hand).norm() < 1e-12);
        assert!((v[18].camera_in_world - head).norm() < 1e-12);
        assert!((v[18].theta_rad - std::f64::consts::FRAC_PI_2).abs() < 1e-12);
        // Halfway: 45°, radius and height halfway between the cameras'.
        let m = v[9].camera_in_world;
        assert!((v[9].theta_rad - 45f64.to_radians()).abs() < 1e-12);
        assert!((m.z - 0.65).abs() < 1e-12);
        assert!(((m.x * m.x + m.y * m.y).sqrt() - 0.8).abs() < 1e-12);
        assert!((m.x - m.y).abs() < 1e-12);
        // The other way round (head on −Y): negative angles.
        let head = Point3::new(0.0, -1.0, 1.0);
        let v = virtual_viewpoints(&c, &Vector3::z(), &hand, &head, 5f64.to_radians()).unwrap();
        assert!((v[18].theta_rad + std::f64::consts::FRAC_PI_2).abs() < 1e-12);
        // A step that misses the head camera: the head camera is added last.
        let v = virtual_viewpoints(&c, &Vector3::z(), &hand, &head, 7f64.to_radians()).unwrap();
        assert_eq!(v.len(), 14); // 0, 7, …, 84, then 90
        assert!((v[13].camera_in_world - head).norm() < 1e-12);
        // Same camera twice: one viewpoint.
        let v = virtual_viewpoints(&c, &Vector3::z(), &hand, &hand, 0.1).unwrap();
        assert_eq!(v.len(), 1);
        assert_eq!(
            virtual_viewpoints(&c, &Vector3::z(), &Point3::new(0.0, 0.0, 1.0), &head, 0.1),
            Err(ViewpointFailure::HandOnAxis)
        );
    }

    #[test]
    fn opposite_cameras_go_the_positive_way() {
        let c = Point3::new(0.1, 0.2, 0.0);
        let hand = Point3::new(0.7, 0.2, 0.3);
        let head = Point3::new(-0.6, 0.2, 1.35);
        let v = virtual_viewpoints(&c, &Vector3::z(), &hand, &head, 5f64.to_radians()).unwrap();
        assert_eq!(v.len(), 37);
        assert!((v[36].theta_rad - std::f64::consts::PI).abs() < 1e-12);
        assert!((v[36].camera_in_world - head).norm() < 1e-9);
        // Positive way about +Z from +X: through +Y.
        assert!(v[18].camera_in_world.y > c.y + 0.5);
    }

    #[test]
    fn step_is_validated() {
        for bad in [0.0, -1.0, f64::NAN, 4.0, 1e-5] {
            let p = VirtualViewParams { step_rad: bad };
            assert!(matches!(
                p.validate(),
                Err(PlanError::InvalidParams {
                    field: "step_rad",
                    ..
                })
            ));
        }
        VirtualViewParams::default().validate().unwrap();
    }
}
