//! The paper's solution for the exceptional case (Sec. II.C, Figs. 10–11, eq. 6): when no
//! grasp is found at one view, fit the *main plane* to the best grasp area of that view and
//! move the sensor to a new viewpoint by a rotation about the principal axis through the
//! centroid, then plan again from there (steps 1–7).
//!
//! [`next_viewpoint`] turns a failed [`PlanOutcome`] into a [`ViewpointChange`]:
//!
//! 1. **Best grasp area** ([`best_area`]): the best-XOY window of this view (Fig. 10 b/e),
//!    i.e. the candidate with the smallest XOY angle among those within the step 6 limit
//!    when there are any (the step 7 failure, `unbalanced_xoz`: the paper's case), else among
//!    all candidates (`unbalanced_xoy`), else, when no window of consecutive graspable
//!    scanlines exists (`too_wide`), among the windows of all scanlines with the gripper
//!    range ignored. Its points are those of the object whose y lies in the window's band.
//! 2. **Main plane** ([`main_plane`], Fig. 10 c/f): the plane holding the most of those
//!    points within [`ViewpointParams::plane_tolerance_m`], least-squares refit on them.
//!    *Choice (the paper does not say how the plane is fitted):* the plane contains the
//!    principal-axis direction Y, because the move of eq. (6) is a rotation about that axis;
//!    it is then a line in the object frame's XOZ cross-section, found by a deterministic
//!    consensus over point pairs, so a box seen corner-on gives its dominant face rather
//!    than a least-squares compromise between two faces. W_m, the *width of the main plane*,
//!    is the extent of its inlier points along its tangent across Y: the distance the
//!    fingers would have to span if they closed along that face.
//! 3. **The angle α** (drawn only in Fig. 11): the angle between the view direction and
//!    the main plane, measured about the principal axis, in [0, π/2]. The view direction is
//!    from the sensor point to the centroid (eq. 3's O_cP_s reversed) projected onto the
//!    plane ⟂ Y, which is the object frame's +Z (eq. 3 puts the camera in the Y–Z plane).
//!    α = π/2 when the camera faces the plane head-on, 0 when it sees it edge-on.
//! 4. **The move** (Fig. 11 a/b): W_m < G_r (the face fits the gripper) → toward the plane's
//!    normal by β = π/2 − α, so that the camera faces it and eq. (3)'s X, the closing
//!    direction, lies across it; W_m ≥ G_r → along its tangent by β = α, so that the camera
//!    sees it edge-on and the fingers close across the object's other extent. The sign of
//!    the rotation is the one that reaches that direction (the other one turns away from
//!    it); a tie (β = 0 or exactly π/2) takes +β.
//! 5. **The new sensor point** (eq. 6): the old one rotated by β about the principal axis
//!    through the centroid ([`rotation_matrix`], the paper's matrix, which is Rodrigues'
//!    formula); the camera looks at the centroid. Its distance to the axis and its height
//!    along the axis are kept. *Choice (the paper has no table):* when that point would lie
//!    less than [`ViewpointParams::min_height_above_support_m`] above the removed table, the
//!    rotation goes the other way round to the same line, β − π·sign β (the view direction
//!    then lies along the same normal or tangent, from the object's other side; −β itself
//!    would turn the view away from it); when both are under the table there is no move.
//!
//! Triggered after the failures of steps 5, 6 and 7 (`too_wide`, `unbalanced_xoy`,
//! `unbalanced_xoz`). *Deviation from paper:* the paper triggers it only after step 7; the
//! box of Fig. 13 is however too wide at its first view (a step 5 failure) and is grasped at
//! the second, so the same rule is applied to the earlier failures. No move is suggested for
//! risk 1 (no principal axis: nothing to rotate about) or an empty cloud ([`NoNextView`]).

// `!(x > 0.0)` style tests are deliberate: they are also true for NaN.
#![allow(clippy::neg_cmp_op_on_partial_ord)]

use serde::{Deserialize, Serialize};

use super::error::PlanError;
use super::force_balance::ContactSums;
use super::grasp::{FailureReason, GraspStatus, NextView};
use super::params::PlannerParams;
use super::select::{self, Candidate};
use super::trace::{PlanOutcome, PlanTrace};
use crate::geom::{Matrix3, Point3, Vector3};

/// Tuning of the viewpoint change (paper Sec. II.C). The gripper range G_r is the planner's
/// [`PlannerParams::gripper_range_m`].
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct ViewpointParams {
    /// Largest distance of a point from the main plane for it to count as on the plane,
    /// metres (default 0.005: one voxel of step 1, about twice the depth noise at 0.6 m).
    pub plane_tolerance_m: f64,
    /// Most points of the best area tried as plane hypotheses (every pair of them), count
    /// (default 48: 1 128 pairs; the points are taken evenly through the area).
    pub max_hypothesis_points: usize,
    /// A rotation β smaller than this is not suggested (the camera already sees the plane as
    /// the rule wants; looking again from there would repeat the same view), radians
    /// (default 5° = 0.0873).
    pub min_rotation_rad: f64,
    /// The new sensor point must lie at least this far above the support plane (the table
    /// step 1 removed), when one is known, metres (default 0.05).
    pub min_height_above_support_m: f64,
}

impl Default for ViewpointParams {
    fn default() -> Self {
        ViewpointParams {
            plane_tolerance_m: 0.005,
            max_hypothesis_points: 48,
            min_rotation_rad: 5f64.to_radians(),
            min_height_above_support_m: 0.05,
        }
    }
}

impl ViewpointParams {
    /// The keys [`ViewpointParams::set`] knows (on the command line
    /// `--param viewpoint.KEY=VALUE`, in a TOML file the planner's `[viewpoint]` table).
    pub const KEYS: [&'static str; 5] = [
        "plane_tolerance_m",
        "max_hypothesis_points",
        "min_rotation_rad",
        "min_rotation_deg",
        "min_height_above_support_m",
    ];

    /// Sets one field from text (`min_rotation_deg` sets `min_rotation_rad` in degrees),
    /// then checks the whole ([`ViewpointParams::validate`]): [`PlanError::InvalidParams`]
    /// naming the field when the key is unknown, the value is not a number, or it is out of
    /// range. Unchanged on error.
    pub fn set(&mut self, key: &str, value: &str) -> Result<(), PlanError> {
        let field = Self::KEYS
            .iter()
            .copied()
            .find(|k| *k == key)
            .ok_or_else(|| PlanError::InvalidParams {
                field: "viewpoint",
                message: format!("unknown key {key:?} (one of {})", Self::KEYS.join(", ")),
            })?;
        let bad = |message: String| PlanError::InvalidParams { field, message };
        let num = || {
            value
                .trim()
                .parse::<f64>()
                .map_err(|_| bad(format!("{value:?} is not a number")))
        };
        let mut next = self.clone();
        match field {
            "plane_tolerance_m" => next.plane_tolerance_m = num()?,
            "max_hypothesis_points" => {
                next.max_hypothesis_points = value
                    .trim()
                    .parse()
                    .map_err(|_| bad(format!("{value:?} is not a count")))?
            }
            "min_rotation_rad" => next.min_rotation_rad = num()?,
            "min_rotation_deg" => next.min_rotation_rad = num()?.to_radians(),
            _ => next.min_height_above_support_m = num()?,
        }
        next.validate()
            .map_err(|_| bad(format!("{value} is out of range")))?;
        *self = next;
        Ok(())
    }

    /// Checks every field's range: the tolerance and the rotation finite and ≥ 0, the
    /// rotation at most π/2, at least 2 hypothesis points, the height finite. The error
    /// names the first bad field (`viewpoint.FIELD`).
    pub fn validate(&self) -> Result<(), PlanError> {
        let bad = |field: &'static str, value: String| PlanError::InvalidParams {
            field,
            message: format!("{value} is out of range"),
        };
        if !(self.plane_tolerance_m.is_finite() && self.plane_tolerance_m >= 0.0) {
            return Err(bad(
                "viewpoint.plane_tolerance_m",
                self.plane_tolerance_m.to_string(),
            ));
        }
        if self.max_hypothesis_points < 2 {
            return Err(bad(
                "viewpoint.max_hypothesis_points",
                self.max_hypothesis_points.to_string(),
            ));
        }
        if !(self.min_rotation_rad >= 0.0 && self.min_rotation_rad <= std::f64::consts::FRAC_PI_2) {
            return Err(bad(
                "viewpoint.min_rotation_rad",
                self.min_rotation_rad.to_string(),
            ));
        }
        if !self.min_height_above_support_m.is_finite() {
            return Err(bad(
                "viewpoint.min_height_above_support_m",
                self.min_height_above_support_m.to_string(),
            ));
        }
        Ok(())
    }
}

/// Which way the sensor moves (paper Fig. 11).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum ViewMove {
    /// W_m < G_r: toward the main plane's normal, β = π/2 − α (Fig. 11 a).
    Normal,
    /// W_m ≥ G_r: along the main plane's tangent, β = α (Fig. 11 b).
    Tangent,
}

/// Why [`next_viewpoint`] suggests no new view. An outcome, not an error.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum NoNextView {
    /// The plan found a grasp: nothing to change.
    Planned,
    /// No object frame (empty cloud or risk 1): there is no principal axis to rotate about.
    NoObjectFrame,
    /// No scanline window at all, so no best grasp area.
    NoBestArea,
    /// Fewer than 3 points in the best area, or all on one spot: no plane.
    NoMainPlane,
    /// β is below [`ViewpointParams::min_rotation_rad`]: the camera is already where the
    /// rule would put it.
    AlreadyThere,
    /// The rotated sensor point would lie below [`ViewpointParams::min_height_above_support_m`]
    /// over the support plane both ways round (β and β − π·sign β; a lying object's axis is
    /// horizontal).
    BelowSupport,
}

impl std::fmt::Display for NoNextView {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(match self {
            NoNextView::Planned => "a grasp was found",
            NoNextView::NoObjectFrame => "no principal axis to rotate about",
            NoNextView::NoBestArea => "no scanline window, so no best grasp area",
            NoNextView::NoMainPlane => "too few points in the best grasp area for a plane",
            NoNextView::AlreadyThere => "the camera already sees the main plane as the rule wants",
            NoNextView::BelowSupport => "the new sensor point would lie below the table",
        })
    }
}

/// The main plane of a best grasp area (paper Fig. 10 c/f), world frame, metres. It contains
/// the principal-axis direction.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct MainPlane {
    /// A point on the plane: the mean of its inlier points across the axis, at the
    /// centroid's height along it.
    pub point_in_world: Point3,
    /// Unit normal, ⟂ the principal axis, pointing to the camera's side.
    pub normal_in_world: Vector3,
    /// Unit tangent across the principal axis (normal × axis would be its negative or itself).
    pub tangent_in_world: Vector3,
    /// The same tangent as (x, z) in the object frame (unit).
    pub tangent_xz: [f64; 2],
    /// W_m: extent of the inliers along the tangent, metres.
    pub width_m: f64,
    /// Points of the best area on the plane (within the tolerance), count.
    pub num_inliers: usize,
    /// Points of the best area, count.
    pub num_points: usize,
}

/// What [`next_viewpoint`] suggests, world frame (metres, radians).
#[derive(Debug, Clone, PartialEq)]
pub struct ViewpointChange {
    /// The best grasp area: its window of scanlines and figures, object frame.
    pub area: Candidate,
    /// The main plane.
    pub main_plane: MainPlane,
    /// α: angle between the view direction and the main plane about the principal axis,
    /// [0, π/2].
    pub alpha_rad: f64,
    /// The move chosen by W_m against G_r.
    pub view_move: ViewMove,
    /// The signed rotation about the principal axis (right-handed about the object frame's
    /// +Y); |β| = π/2 − α or α.
    pub beta_rad: f64,
    /// The principal axis (unit, object frame +Y) and its point (the centroid).
    pub axis_in_world: Vector3,
    /// The centroid, on the axis; the new camera looks at it.
    pub centroid_in_world: Point3,
    /// The sensor point before the move.
    pub old_camera_in_world: Point3,
    /// The sensor point after the move, eq. (6).
    pub new_camera_in_world: Point3,
    /// True when the rotation by the rule's β would have put the sensor under the table and
    /// `beta_rad` is the other way round to the same line, β − π·sign β (module docs, step 5).
    pub other_way_round: bool,
}

impl ViewpointChange {
    /// The grasp JSON's extra `next_view` field.
    pub fn next_view(&self) -> NextView {
        NextView {
            camera: self.new_camera_in_world.coords.into(),
            look_at: self.centroid_in_world.coords.into(),
            alpha_rad: self.alpha_rad,
            beta_rad: self.beta_rad,
            view_move: self.view_move,
            main_plane_width_m: self.main_plane.width_m,
            main_plane_normal: self.main_plane.normal_in_world.into(),
        }
    }
}

/// Paper eq. (6): the rotation by `angle_rad` about the unit axis (x, y, z), with
/// c = cos, s = sin (Rodrigues' formula written out).
pub fn rotation_matrix(axis: &Vector3, angle_rad: f64) -> Matrix3 {
    let a = axis.normalize();
    let (x, y, z) = (a.x, a.y, a.z);
    let (s, c) = angle_rad.sin_cos();
    let t = 1.0 - c;
    #[rustfmt::skip]
    let m = Matrix3::new(
        x * x * t + c,     x * y * t - z * s, x * z * t + y * s,
        y * x * t + z * s, y * y * t + c,     y * z * t - x * s,
        x * z * t - y * s, y * z * t + x * s, z * z * t + c,
    );
    m
}

/// `p` rotated by `angle_rad` about the line through `axis_point` along `axis` (eq. 6 applied
/// to p − axis_point).
pub fn rotate_about_axis(
    p: &Point3,
    axis_point: &Point3,
    axis: &Vector3,
    angle_rad: f64,
) -> Point3 {
    axis_point + rotation_matrix(axis, angle_rad) * (p - axis_point)
}

/// α of step 3 of the module docs from the main plane's tangent (x, z) in the object frame:
/// the angle between the view direction (+Z) and the plane's trace, radians in [0, π/2].
pub fn alpha_of_tangent(tangent_xz: [f64; 2]) -> f64 {
    tangent_xz[0].abs().atan2(tangent_xz[1].abs())
}

/// The signed β for `alpha_rad`, the move and the plane's tangent (x, z): |β| = π/2 − α
/// (normal) or α (tangent), the sign that turns the view direction (+Z, turned by φ about
/// +Y to (sin φ, cos φ) in (x, z)) onto the target direction.
pub fn signed_beta(alpha_rad: f64, view_move: ViewMove, tangent_xz: [f64; 2]) -> f64 {
    let [tx, tz] = tangent_xz;
    let (beta, target) = match view_move {
        ViewMove::Normal => (std::f64::consts::FRAC_PI_2 - alpha_rad, [-tz, tx]),
        ViewMove::Tangent => (alpha_rad, [tx, tz]),
    };
    let misalignment = |phi: f64| (phi.sin() * target[1] - phi.cos() * target[0]).abs();
    if misalignment(-beta) < misalignment(beta) - 1e-12 {
        -beta
    } else {
        beta
    }
}

/// The best grasp area of a view (step 1 of the module docs): a candidate window, object
/// frame. `None` when the view has no object frame or no window of scanlines.
pub fn best_area(trace: &PlanTrace, planner: &PlannerParams) -> Option<Candidate> {
    trace.frame?;
    let min_angle = |cands: &[Candidate], limit: f64| -> Option<Candidate> {
        cands
            .iter()
            .filter(|c| c.xoy_angle <= limit)
            .min_by(|a, b| a.xoy_angle.total_cmp(&b.xoy_angle))
            .cloned()
    };
    if !trace.candidates.is_empty() {
        return min_angle(&trace.candidates, planner.max_xoy_angle_rad)
            .or_else(|| min_angle(&trace.candidates, f64::INFINITY));
    }
    // Too wide (step 5): the windows of every scanline, the gripper range ignored.
    let mut zone = trace.zone.clone();
    for line in &mut zone.scanlines {
        line.graspable = true;
    }
    let sums = ContactSums::new(&zone, &trace.points_in_object, planner.contact_band_m);
    let len = if trace.window_len > 0 {
        trace.window_len
    } else {
        select::window_len(planner.finger_pad_height_m, planner.scan_step_m)
    };
    let cands = select::candidates(&zone, &sums, len);
    min_angle(&cands, f64::INFINITY)
}

/// Points counted between two checks of [`main_plane`]'s early stop.
const COUNT_BLOCK: usize = 64;

/// The main plane of the points (x, z) of a best area (object frame), step 2 of the module
/// docs; `frame` turns it into the world. `None` with fewer than 3 points or no two points
/// apart.
pub fn main_plane(
    points_xz: &[[f64; 2]],
    trace: &PlanTrace,
    params: &ViewpointParams,
) -> Option<MainPlane> {
    let frame = trace.frame?;
    let n = points_xz.len();
    if n < 3 {
        return None;
    }
    let tol = params.plane_tolerance_m;
    let stride = n.div_ceil(params.max_hypothesis_points.max(2));
    let sample: Vec<[f64; 2]> = points_xz.iter().step_by(stride).copied().collect();
    // Consensus over pairs: the line with the most points within the tolerance (the first
    // such pair on ties). The count runs over the coordinates as two columns with a
    // branch-free sum, which the compiler vectorises, a block of points at a time; it stops
    // once the points left could not lift it above the best count so far (such a pair
    // cannot win), so the winner and its count are those of the full count of every pair.
    let (xs, zs): (Vec<f64>, Vec<f64>) = points_xz.iter().map(|q| (q[0], q[1])).unzip();
    let count_above = |p: [f64; 2], normal: [f64; 2], floor: Option<usize>| -> Option<usize> {
        let mut c = 0;
        let mut left = n;
        for (xs, zs) in xs.chunks(COUNT_BLOCK).zip(zs.chunks(COUNT_BLOCK)) {
            c += xs
                .iter()
                .zip(zs)
                .map(|(x, z)| {
                    usize::from(((x - p[0]) * normal[0] + (z - p[1]) * normal[1]).abs() <= tol)
                })
                .sum::<usize>();
            left -= xs.len();
            if floor.is_some_and(|f| c + left <= f) {
                return None;
            }
        }
        Some(c)
    };
    let mut best: Option<(usize, [f64; 2], [f64; 2])> = None;
    for i in 0..sample.len() {
        for j in i + 1..sample.len() {
            let (a, b) = (sample[i], sample[j]);
            let d = [b[0] - a[0], b[1] - a[1]];
            let len = d[0].hypot(d[1]);
            if !(len > 2.0 * tol) {
                continue;
            }
            let normal = [-d[1] / len, d[0] / len];
            if let Some(c) = count_above(a, normal, best.map(|(bc, _, _)| bc)) {
                best = Some((c, a, normal));
            }
        }
    }
    let (_, mut p, mut normal) = best?;
    // Least-squares refit on the inliers, twice (the inlier set settles).
    let mut inliers: Vec<[f64; 2]> = Vec::new();
    for _ in 0..2 {
        inliers = points_xz
            .iter()
            .filter(|q| ((q[0] - p[0]) * normal[0] + (q[1] - p[1]) * normal[1]).abs() <= tol)
            .copied()
            .collect();
        if inliers.len() < 2 {
            return None;
        }
        let m = inliers.len() as f64;
        let mean = [
            inliers.iter().map(|q| q[0]).sum::<f64>() / m,
            inliers.iter().map(|q| q[1]).sum::<f64>() / m,
        ];
        let (mut sxx, mut sxz, mut szz) = (0.0, 0.0, 0.0);
        for q in &inliers {
            let (dx, dz) = (q[0] - mean[0], q[1] - mean[1]);
            sxx += dx * dx;
            sxz += dx * dz;
            szz += dz * dz;
        }
        // Major axis of the 2 × 2 scatter: angle θ with tan 2θ = 2 sxz / (sxx − szz).
        let theta = 0.5 * (2.0 * sxz).atan2(sxx - szz);
        let tangent = [theta.cos(), theta.sin()];
        p = mean;
        normal = [-tangent[1], tangent[0]];
    }
    let mut tangent = [normal[1], -normal[0]];
    // Normal to the camera's side: the camera is at −Z in the object frame.
    if normal[1] > 0.0 {
        normal = [-normal[0], -normal[1]];
        tangent = [-tangent[0], -tangent[1]];
    }
    let along: Vec<f64> = inliers
        .iter()
        .map(|q| (q[0] - p[0]) * tangent[0] + (q[1] - p[1]) * tangent[1])
        .collect();
    let lo = along.iter().copied().fold(f64::INFINITY, f64::min);
    let hi = along.iter().copied().fold(f64::NEG_INFINITY, f64::max);
    let to_world = |v: [f64; 2]| frame.x_in_world * v[0] + frame.z_in_world * v[1];
    Some(MainPlane {
        point_in_world: frame.to_world(&Point3::new(p[0], 0.0, p[1])),
        normal_in_world: to_world(normal),
        tangent_in_world: to_world(tangent),
        tangent_xz: tangent,
        width_m: hi - lo,
        num_inliers: inliers.len(),
        num_points: points_xz.len(),
    })
}

/// The viewpoint change of paper Sec. II.C from a failed plan (see the module docs): the
/// best grasp area, its main plane, α, the move and β, and the new sensor point of eq. (6).
/// `planner` must be the parameters the plan ran with (G_r, the XOY limit, the window);
/// the viewpoint change's own tuning is its [`PlannerParams::viewpoint`].
///
/// # Errors
/// [`NoNextView`] saying why no view is suggested (a grasp was found, no principal axis, no
/// area or plane, no worthwhile rotation, or a sensor point under the table).
pub fn next_viewpoint(
    outcome: &PlanOutcome,
    planner: &PlannerParams,
) -> Result<ViewpointChange, NoNextView> {
    let params = &planner.viewpoint;
    let grasp = &outcome.grasp;
    if grasp.status == GraspStatus::Ok {
        return Err(NoNextView::Planned);
    }
    if matches!(
        grasp.failure,
        None | Some(FailureReason::EmptyCloud | FailureReason::NoPrincipalAxis)
    ) {
        return Err(NoNextView::NoObjectFrame);
    }
    let trace = &outcome.trace;
    let frame = trace.frame.ok_or(NoNextView::NoObjectFrame)?;
    let area = best_area(trace, planner).ok_or(NoNextView::NoBestArea)?;
    let half = 0.5 * trace.zone.step;
    let (y0, y1) = (area.y_range[0] - half, area.y_range[1] + half);
    let points_xz: Vec<[f64; 2]> = trace
        .points_in_object
        .iter()
        .filter(|p| p.y >= y0 && p.y < y1)
        .map(|p| [p.x, p.z])
        .collect();
    let plane = main_plane(&points_xz, trace, params).ok_or(NoNextView::NoMainPlane)?;
    let alpha_rad = alpha_of_tangent(plane.tangent_xz);
    let view_move = if plane.width_m < planner.gripper_range_m {
        ViewMove::Normal
    } else {
        ViewMove::Tangent
    };
    let beta_rad = signed_beta(alpha_rad, view_move, plane.tangent_xz);
    if !(beta_rad.abs() >= params.min_rotation_rad) {
        return Err(NoNextView::AlreadyThere);
    }
    let old_camera_in_world = Point3::from(grasp.camera);
    let centroid_in_world = frame.origin_in_world;
    let axis_in_world = frame.y_in_world;
    let rotated = |beta: f64| {
        rotate_about_axis(
            &old_camera_in_world,
            &centroid_in_world,
            &axis_in_world,
            beta,
        )
    }; // eq. (6)
    let above_support = |camera: &Point3| {
        grasp.support_plane.as_ref().is_none_or(|support| {
            let height = Vector3::from(support.normal).dot(&camera.coords) + support.offset;
            height >= params.min_height_above_support_m
        })
    };
    // β first; when that camera would be under the table, the other way round to the same
    // line (β − π·sign β): the view direction then lies along the same target line (the
    // plane's normal or tangent), seen from the object's other side.
    let other_way = beta_rad - std::f64::consts::PI.copysign(beta_rad);
    let (beta_rad, new_camera_in_world, other_way_round) =
        match [(beta_rad, false), (other_way, true)]
            .into_iter()
            .map(|(beta, other)| (beta, rotated(beta), other))
            .find(|(_, camera, _)| above_support(camera))
        {
            Some(found) => found,
            None => return Err(NoNextView::BelowSupport),
        };
    Ok(ViewpointChange {
        area,
        main_plane: plane,
        alpha_rad,
        view_move,
        beta_rad,
        axis_in_world,
        centroid_in_world,
        old_camera_in_world,
        new_camera_in_world,
        other_way_round,
    })
}

#[cfg(test)]
mod tests;
