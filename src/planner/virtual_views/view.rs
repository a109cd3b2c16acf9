//! One virtual viewpoint's plan (paper Sec. V.C–D, eq. 8, Figs. 21–24): its object frame
//! and its best XOY candidate g_i.

use super::columns::ViewColumns;
use super::viewpoints::VirtualViewpoint;
use crate::cloud::filter::Plane;
use crate::geom::{Point3, Vector3};
use crate::planner::concave_hull;
use crate::planner::graspable_zone;
use crate::planner::object_frame::ObjectFrame;
use crate::planner::pca::Pca;
use crate::planner::select::{self, Candidate, RobustContext, Selection, SupportInObject};
use crate::planner::{FailureReason, GraspStatus, PlannerParams, ViewReport};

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
    /// Under the robust selection, how many of its preferences g_i misses
    /// ([`select::missed_preferences`]; 0 is best); 0 under the paper's, count.
    pub missed_preferences: usize,
}

impl VirtualView {
    /// The grasp centre of g_i in the world (mid-window, mean contact depth plus the robust
    /// selection's depth offset, [`Candidate::grasp_centre`]), metres.
    pub fn position_in_world(&self) -> Option<Point3> {
        let (c, frame) = (self.candidate.as_ref()?, self.frame.as_ref()?);
        Some(frame.to_world(&c.grasp_centre()))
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

/// What every view shares (paper Sec. V, steps 1–3 done once): the points each view plans
/// on, the fused cloud's PCA and axis, up, the removed table and the planner's parameters.
pub(super) struct SharedViewInput<'a> {
    /// The view-invariant columns of the points every view moves into its frame: the fused
    /// cloud, or under [`Selection::Robust`] its 3-D thinning ([`super::thin::voxel_thin`]).
    pub columns: &'a ViewColumns,
    /// PCA of the whole fused cloud (eq. 1–2): the shared centroid O_c.
    pub pca: &'a Pca,
    /// The principal axis Y, signed toward up, world frame (unit).
    pub axis_in_world: &'a Vector3,
    /// Up, world frame.
    pub up_in_world: &'a Vector3,
    /// The removed support plane (table), world frame, if one was found.
    pub support_in_world: Option<&'a Plane>,
    /// Lowest and highest height of the fused points along up, relative to the centroid,
    /// metres ([`RobustContext::height_range_m`]; the same in every view's frame).
    pub height_range_m: [f64; 2],
    /// The planner's parameters.
    pub params: &'a PlannerParams,
    /// [`super::VirtualViewParams::max_narrowing_slope`] (dimensionless).
    pub max_narrowing_slope: f64,
}

impl SharedViewInput<'_> {
    /// The robust selection's context in `frame` (its axes share Y and the origin).
    pub(super) fn robust_context(&self, frame: &ObjectFrame) -> RobustContext {
        let to_object = |v: &Vector3| {
            Vector3::new(
                frame.x_in_world.dot(v),
                frame.y_in_world.dot(v),
                frame.z_in_world.dot(v),
            )
        };
        RobustContext {
            up_in_object: to_object(self.up_in_world).normalize(),
            height_range_m: self.height_range_m,
            support_in_object: self.support_in_world.map(|plane| SupportInObject {
                normal: to_object(&plane.normal),
                offset_m: plane.signed_distance(&frame.origin_in_world),
            }),
            gripper_range_m: self.params.gripper_range_m,
            finger_pad_height_m: self.params.finger_pad_height_m,
            max_narrowing_slope: Some(self.max_narrowing_slope),
        }
    }
}

/// Steps 4–6 at one virtual viewpoint: the eq. (8) frame, the points in it (Fig. 21), the
/// concave hull, the scanlines and the XOY balance.
///
/// g_i, the view's candidate, depends on [`PlannerParams::selection`]:
/// - `paper`: the candidate with the smallest XOY angle ([`select::select_best`] with no
///   limit, so its tie-breaks apply); the view fails when it misses the step 6 or step 7
///   limit (Sec. V.D–E);
/// - `robust`: the robust choice among the view's candidates ([`select::assign_robust_depths`],
///   [`select::select_robust`]: the limits of steps 6–7, no fingers or palm on the table,
///   the height, room and taper preferences); when there is none, the smallest-XOY candidate is
///   kept for the record and the view fails with the robust selection's reason.
pub(super) fn plan_view(input: &SharedViewInput<'_>, viewpoint: &VirtualViewpoint) -> VirtualView {
    let params = input.params;
    let mut view = VirtualView {
        viewpoint: *viewpoint,
        frame: None,
        candidate: None,
        num_candidates: 0,
        failure: None,
        missed_preferences: 0,
    };
    // Eq. (8): Y = the principal axis, X = O_cV_p × O_cR_p, Z = X × Y (right-handed).
    let Ok(frame) = ObjectFrame::new(
        input.pca.centroid,
        input.axis_in_world,
        &viewpoint.camera_in_world,
        input.up_in_world,
    ) else {
        view.failure = Some(FailureReason::NoPrincipalAxis);
        return view;
    };
    view.frame = Some(frame);
    // Every view's frame has the shared origin O_c and axis Y (eq. 8), so the y of every
    // point and p − O_c are the shared columns'; this view adds x, and z where it is needed.
    debug_assert_eq!(frame.y_in_world, *input.columns.y_in_world());
    let xs = input.columns.along(&frame.x_in_world);
    // Step 4 (`concave_hull::thin_projection` and `alpha_shape`): the alpha shape's
    // boundary edges of the thinned projection, which the thinning gives without the
    // interior points that cannot change them.
    let projected = input.columns.thin(&xs, params.hull_alpha_m);
    let Ok(edges) = concave_hull::alpha_edges(&projected, params.hull_alpha_m) else {
        view.failure = Some(FailureReason::NoContour);
        return view;
    };
    // Step 5, eq. (4).
    let Ok(zone) = graspable_zone::scan(&edges, params.scan_step_m, params.gripper_range_m) else {
        view.failure = Some(FailureReason::TooWide);
        return view;
    };
    // Step 6, eq. (5), with the contact sums of eq. (9) for step 7 (`ContactSums::new`).
    let window_len = select::window_len(params.finger_pad_height_m, params.scan_step_m);
    let sums = input
        .columns
        .contact_sums(&zone, &xs, &frame.z_in_world, params.contact_band_m);
    let mut candidates = select::candidates(&zone, &sums, window_len);
    view.num_candidates = candidates.len();
    if params.selection == Selection::Robust {
        let ctx = input.robust_context(&frame);
        select::assign_robust_depths(&mut candidates, &ctx, &params.robust);
        match select::select_robust(
            &candidates,
            params.max_xoy_angle_rad,
            params.max_xoz_dz_m,
            &ctx,
            &params.robust,
        ) {
            Ok(i) => {
                let c = candidates[i].clone();
                view.missed_preferences = select::missed_preferences(&c, &ctx, &params.robust);
                view.candidate = Some(c);
                return view;
            }
            Err(reason) => view.failure = Some(reason),
        }
    }
    match select::select_best(&candidates, f64::INFINITY, f64::INFINITY) {
        Ok(i) => {
            let c = candidates[i].clone();
            if view.failure.is_none() {
                view.failure = if !(c.xoy_angle <= params.max_xoy_angle_rad) {
                    Some(FailureReason::UnbalancedXoy)
                } else if !(c.xoz_dz < params.max_xoz_dz_m) {
                    Some(FailureReason::UnbalancedXoz)
                } else {
                    None
                };
            }
            view.candidate = Some(c);
        }
        // Every candidate lacks a contact on one side (ΔZ = ∞), or there is none.
        Err(reason) => view.failure = view.failure.or(Some(reason)),
    }
    view
}
