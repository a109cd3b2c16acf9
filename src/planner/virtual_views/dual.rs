//! The two-camera pipeline (paper Sec. V, Fig. 18): [`plan_dual`] filters and fuses the head
//! and hand clouds, [`plan_fused`] runs PCA once, the virtual viewpoints and the smallest-ΔZ
//! choice on the fused cloud.

use std::time::Instant;

use rayon::prelude::*;

use super::columns::ViewColumns;
use super::thin::voxel_thin;
use super::view::{SharedViewInput, VirtualView, plan_view};
use super::viewpoints::{VirtualViewParams, virtual_viewpoints};
use crate::cloud::filter::{FilterOutput, Plane, filter_scene};
use crate::cloud::{Cloud, UpSource};
use crate::geom::{Point3, Vector3};
use crate::planner::grasp::{FailureReason, Grasp, GraspStatus, ObjectFrameJson, PlaneJson};
use crate::planner::object_frame::ObjectFrame;
use crate::planner::pca::{self, Pca};
use crate::planner::select::Selection;
use crate::planner::steps::{check_camera, check_points, check_up, plan_checked};
use crate::planner::{PlanError, PlannerParams};
use crate::report::{StageReport, millis_since};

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
    /// True when no virtual viewpoint gave a grasp and the grasp is the robust single-view
    /// plan of the hand camera's own object points ([`plan_dual`], robust selection only).
    pub from_hand_view: bool,
}

/// Paper Sec. V on the head and hand clouds: filter each, fuse, PCA once, the virtual
/// viewpoints, the final grasp with the smallest ΔZ (module docs).
///
/// Each cloud must carry its camera pose (`world_from_camera`, eq. 7): a PCD file's
/// `VIEWPOINT`, as `pcagrasp scan --rig dual` writes them. "Up" (the principal axis's sign)
/// is the normal of the table removed from the hand cloud, else from the head cloud, else
/// world +Z. `millis` covers all of it, both filters included.
///
/// Deviation from paper (robust selection only): when no virtual viewpoint gives a grasp,
/// the hand camera's own object points are planned as the single-view planner does (steps
/// 3–7 with its axis fallback and turned views; [`crate::planner::plan`] on the hand cloud
/// gives the same grasp), so the two cameras plan at least where the hand camera alone
/// does; `from_hand_view` and the stage `hand_view` say so, `views` still lists the virtual
/// viewpoints (README "Two cameras and virtual viewpoints").
///
/// # Errors
/// [`PlanError::UnknownCameraPose`] when a cloud has no pose, and the checks of
/// [`plan`](crate::planner::plan) (non-finite points or cameras, bad parameters).
pub fn plan_dual(
    head: &Cloud,
    hand: &Cloud,
    params: &PlannerParams,
    views: &VirtualViewParams,
) -> Result<DualPlanOutcome, PlanError> {
    let start = Instant::now();
    params.validate()?;
    views.validate()?;
    // The errors come in the order: parameters, then for the head and then the hand cloud
    // its pose, a non-finite point, its camera. The range gate keeps finite points only, so
    // when both poses are good the points are checked after step 1, and only for a cloud
    // the gate dropped points of (two reads of 200 000 points saved).
    let clouds = [("head", head), ("hand", hand)];
    let poses_good = clouds.iter().all(|(_, cloud)| {
        cloud
            .world_from_camera
            .is_some_and(|pose| check_camera(&pose.translation.vector).is_ok())
    });
    if !poses_good {
        for (name, cloud) in clouds {
            let pose = cloud
                .world_from_camera
                .ok_or(PlanError::UnknownCameraPose { camera: name })?;
            check_points(&cloud.points)?;
            check_camera(&pose.translation.vector)?;
        }
    }
    // Step 1 on each cloud (Fig. 18 b, e), in the world frame (Fig. 18 c, f); the two
    // cameras are independent, so they run side by side.
    let filter_one = |cloud: &Cloud| {
        let world_from_camera = cloud.world_from_camera_or_identity();
        let points = cloud.world_points();
        filter_scene(
            &points,
            &cloud.camera_in_world(),
            &(world_from_camera * Vector3::z()),
            Some(&cloud.up_in_world),
            &params.filter_params(),
        )
    };
    let (head_filter, hand_filter) = rayon::join(|| filter_one(head), || filter_one(hand));
    for (cloud, filtered) in [(head, &head_filter), (hand, &hand_filter)] {
        if filtered.num_in_range < cloud.points.len() {
            check_points(&cloud.points)?;
        }
    }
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
    let support = plane.map(|fit| fit.plane);
    let mut out = plan_fused_checked(
        fused,
        num_head,
        &hand.camera_in_world(),
        &head.camera_in_world(),
        &up_in_world,
        support.as_ref(),
        params,
        views,
    );
    stages.append(&mut out.grasp.stages);
    if params.selection == Selection::Robust && out.grasp.status != GraspStatus::Ok {
        let t = Instant::now();
        let hand_up = hand_filter
            .plane
            .map(|fit| fit.plane.normal)
            .unwrap_or(hand.up_in_world);
        let up_known = hand_filter.plane.is_some() || hand.up_source != UpSource::CameraMinusY;
        let single = plan_checked(
            &hand_filter.object,
            &hand.camera_in_world(),
            &hand_up,
            up_known,
            hand_filter.plane.as_ref().map(|fit| &fit.plane),
            params,
            t,
        )
        .grasp;
        let detail = format!(
            "no virtual viewpoint gave a grasp ({:?}); the hand camera's own view: {:?} {:?}",
            out.grasp.failure, single.status, single.failure
        );
        stages.push(StageReport::since(
            "hand_view",
            t,
            usize::from(single.status == GraspStatus::Ok),
            detail.clone(),
        ));
        if single.status == GraspStatus::Ok {
            let g = &mut out.grasp;
            g.status = single.status;
            g.failure = None;
            g.position = single.position;
            g.approach = single.approach;
            g.closing = single.closing;
            g.width = single.width;
            g.xoy_angle = single.xoy_angle;
            g.xoz_dz = single.xoz_dz;
            g.object_frame = single.object_frame;
            g.camera = single.camera;
            g.up = single.up;
            g.detail = Some(detail);
            out.chosen_view = None;
            out.from_hand_view = true;
        }
    }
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
/// [`plan_dual`]; `support_in_world` is the removed table, if known (the robust selection
/// keeps the fingers and palm off it).
///
/// # Errors
/// Non-finite points, cameras or up, or bad parameters.
#[allow(clippy::too_many_arguments)]
pub fn plan_fused(
    fused_in_world: &[Point3],
    num_head_points: usize,
    hand_camera_in_world: &Point3,
    head_camera_in_world: &Point3,
    up_in_world: &Vector3,
    support_in_world: Option<&Plane>,
    params: &PlannerParams,
    views: &VirtualViewParams,
) -> Result<DualPlanOutcome, PlanError> {
    let start = Instant::now();
    params.validate()?;
    views.validate()?;
    check_points(fused_in_world)?;
    check_camera(&hand_camera_in_world.coords)?;
    check_camera(&head_camera_in_world.coords)?;
    check_up(up_in_world)?;
    let mut out = plan_fused_checked(
        fused_in_world.to_vec(),
        num_head_points.min(fused_in_world.len()),
        hand_camera_in_world,
        head_camera_in_world,
        up_in_world,
        support_in_world,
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

#[allow(clippy::too_many_arguments)]
fn plan_fused_checked(
    fused: Vec<Point3>,
    num_head_points: usize,
    hand_camera_in_world: &Point3,
    head_camera_in_world: &Point3,
    up_in_world: &Vector3,
    support_in_world: Option<&Plane>,
    params: &PlannerParams,
    view_params: &VirtualViewParams,
) -> DualPlanOutcome {
    let mut stages = Vec::new();
    let mut out = DualPlanOutcome {
        grasp: Grasp::no_grasp(hand_camera_in_world, fused.len()),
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
        from_hand_view: false,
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
    // Steps 4–6 at every viewpoint (eq. 8, Figs. 21–24), in parallel, in order. The paper's
    // selection moves the whole fused cloud into every frame; the robust one its 3-D
    // thinning (`VirtualViewParams::robust_cell_m`, README).
    let t = Instant::now();
    let robust = params.selection == Selection::Robust;
    let thinned;
    let view_points: &[Point3] = if robust && view_params.robust_cell_m > 0.0 {
        thinned = voxel_thin(
            &fused,
            &pca.centroid,
            &pca.eigenvectors,
            view_params.robust_cell_m,
        );
        &thinned
    } else {
        &fused
    };
    let up = up_in_world.normalize();
    let mut height_range_m = [f64::INFINITY, f64::NEG_INFINITY];
    for p in &fused {
        let h = up.dot(&(p - pca.centroid));
        height_range_m = [height_range_m[0].min(h), height_range_m[1].max(h)];
    }
    // The views' shared origin O_c and axis Y (eq. 8: the same in every view's frame, which
    // builds Y from the axis and up alone), and the columns of the points they share.
    let y_in_world = viewpoints
        .iter()
        .find_map(|vp| ObjectFrame::new(pca.centroid, &axis, &vp.camera_in_world, up_in_world).ok())
        .map_or(axis, |frame| frame.y_in_world);
    let columns = ViewColumns::new(view_points, &pca.centroid, &y_in_world, params.hull_grid_m);
    let input = SharedViewInput {
        columns: &columns,
        pca: &pca,
        axis_in_world: &axis,
        up_in_world,
        support_in_world,
        height_range_m,
        params,
        max_narrowing_slope: view_params.max_narrowing_slope,
    };
    let views: Vec<VirtualView> = viewpoints
        .par_iter()
        .map(|vp| plan_view(&input, vp))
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
            "{in_g} of {} views have a best XOY candidate within {:.3} rad (the vector G); \
             each view on {} points",
            views.len(),
            params.max_xoy_angle_rad,
            view_points.len()
        ),
    ));
    // Step 7 over G (eq. 9–10, Fig. 27): the smallest ΔZ. The robust selection takes the
    // views whose robust choice passed (limits, table, `plan_view`) and, among them, also
    // the smallest ΔZ, the fewest missed preferences breaking ties: the preferences already
    // chose each view's g_i, and across views ΔZ is what predicts a hold (README "Two
    // cameras": preferences first had held 2 of 13 grasps at ΔZ 10–20 mm).
    let t = Instant::now();
    let chosen = views
        .iter()
        .enumerate()
        .filter_map(|(i, v)| {
            let c = v.candidate.as_ref()?;
            let in_g = if robust {
                v.failure.is_none()
            } else {
                c.xoy_angle <= params.max_xoy_angle_rad
            };
            in_g.then_some((i, c, v.missed_preferences))
        })
        .min_by(|(i, a, ma), (j, b, mb)| {
            a.xoz_dz
                .total_cmp(&b.xoz_dz)
                .then(ma.cmp(mb))
                .then(a.xoy_angle.total_cmp(&b.xoy_angle))
                .then(i.cmp(j))
        })
        .map(|(i, c, _)| (i, c.xoz_dz));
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
