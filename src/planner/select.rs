//! Grasp candidates (paper steps 6–7): windows of consecutive graspable
//! scanlines as tall as the finger pad, their force-balance figures, and the
//! choice of the best one.

use super::force_balance::{ContactSums, SideLine, delta_z, fit_x_of_y, xoy_angle};
use super::graspable_zone::GraspableZone;
use crate::geom::{Point3, Vector3};
use crate::planner::FailureReason;

/// How the best candidate is chosen among those that pass steps 6–7.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, serde::Deserialize, serde::Serialize)]
#[serde(rename_all = "snake_case")]
pub enum Selection {
    /// The paper's rule as written: the smallest XOY angle, ties by ΔZ
    /// ([`select_best`]). The paper's tables are reproduced with it.
    Paper,
    /// The default ([`select_robust`]): reject a candidate whose fingers or palm would
    /// meet the removed support plane on the way in, prefer windows away from the table
    /// and the top with room for the fingers, then the one nearest the centroid.
    ///
    /// Deviation from paper: the paper picks the smallest XOY angle; in physics
    /// (`results/physics_validation/bins.csv`, paper selection) where the grasp lies
    /// mattered more: 25 % success under 3 cm above the table, 13 % above 15 cm,
    /// 54–74 % between. README "Grasp selection" gives the measured effect.
    #[default]
    Robust,
}

impl Selection {
    /// The config / CLI word (`paper`, `robust`).
    pub fn as_str(self) -> &'static str {
        match self {
            Selection::Paper => "paper",
            Selection::Robust => "robust",
        }
    }
}

impl std::str::FromStr for Selection {
    type Err = String;

    fn from_str(s: &str) -> Result<Self, Self::Err> {
        match s.trim() {
            "paper" => Ok(Selection::Paper),
            "robust" => Ok(Selection::Robust),
            other => Err(format!("unknown selection {other:?} (paper or robust)")),
        }
    }
}

/// Tuning of [`Selection::Robust`]. Not in the paper.
///
/// The gripper envelope (`finger_*`, `palm_*`) comes from the gripper actually used
/// (`sim::Gripper::planner_params`, which the experiments and `pcagrasp grasp` take); its
/// defaults, used by `pcagrasp plan` (no gripper file), are what that function reads from
/// the simulated parallel jaw (`objects/grippers/parallel_jaw.urdf`). `open_margin_m` and
/// `pre_grasp_distance_m` are the trial protocol's pre-grasp (README "Physics trial
/// protocol").
#[derive(Debug, Clone, PartialEq, serde::Deserialize, serde::Serialize)]
#[serde(default, deny_unknown_fields)]
pub struct RobustParams {
    /// Preferred: the grasp centre at least this far above the object's lowest
    /// point along up, metres (default 0.03: the fingers then clear the table, and
    /// grasps lower than this held in 25 % of the paper selection's trials).
    pub min_height_m: f64,
    /// Preferred: the grasp centre at least this far below the object's highest
    /// point along up, metres (default 0.03: a neck or rim; grasps above 15 cm held
    /// in 13 %).
    pub min_below_top_m: f64,
    /// Preferred: the opening left on each side of the width at the pre-grasp,
    /// metres (default 0.005): a finger that grazes the object on the way in pushes
    /// it out of the hand.
    pub min_side_clearance_m: f64,
    /// Preferred: the width at least this, metres (default 0.015: set when the trial's
    /// success rule could not tell a held stem from nothing; README "Grasp selection").
    pub min_width_m: f64,
    /// Extra opening beyond `width` at the pre-grasp, total, metres (default 0.02;
    /// capped at the gripper range).
    pub open_margin_m: f64,
    /// Distance the palm travels along `approach` from the pre-grasp, metres
    /// (default 0.05).
    pub pre_grasp_distance_m: f64,
    /// Finger thickness along `closing`, from its inner face, metres (default 0.016: the
    /// parallel jaw's 8 mm pad and the 8 mm stem beside it).
    pub finger_thickness_m: f64,
    /// Finger tip ahead of the grasp centre (the pad centre) along `approach`,
    /// metres (default 0.01).
    pub finger_tip_m: f64,
    /// Finger base behind the grasp centre along `approach`, metres (default 0.045);
    /// the palm starts there.
    pub finger_base_m: f64,
    /// Palm extent along `approach` behind the finger base, metres (default 0.04).
    pub palm_depth_m: f64,
    /// Palm half-extent along `closing`, metres (default 0.06).
    pub palm_half_width_m: f64,
    /// Palm half-extent along the pad axis (object Y), metres (default 0.02).
    pub palm_half_height_m: f64,
    /// The grasp centre goes this far beyond the contacts' mean depth along
    /// `approach`, metres (default 0.01, half the pad depth): the contact points of a
    /// single view lie on its visible rim, so at their mean depth only the front
    /// half of each pad overlaps the object.
    pub depth_offset_m: f64,
    /// When the fingers would meet the support plane at `depth_offset_m`, the grasp
    /// centre may instead come back toward the camera, as far as the contacts' depth
    /// and beyond it by up to this, metres (default 0.01, half the pad depth, so the
    /// pads still cover the contacts); the deepest offset that clears is taken
    /// ([`assign_robust_depths`]).
    pub max_pull_back_m: f64,
    /// A candidate is rejected when any point of the fingers or palm, anywhere
    /// along the approach, comes closer than this to the removed support plane,
    /// metres (default 0.002).
    pub support_clearance_m: f64,
}

impl Default for RobustParams {
    fn default() -> Self {
        RobustParams {
            min_height_m: 0.03,
            min_below_top_m: 0.03,
            min_side_clearance_m: 0.005,
            min_width_m: 0.015,
            open_margin_m: 0.02,
            pre_grasp_distance_m: 0.05,
            finger_thickness_m: 0.016,
            finger_tip_m: 0.01,
            finger_base_m: 0.045,
            palm_depth_m: 0.04,
            palm_half_width_m: 0.06,
            palm_half_height_m: 0.02,
            support_clearance_m: 0.002,
            depth_offset_m: 0.01,
            max_pull_back_m: 0.01,
        }
    }
}

/// What [`select_robust`] knows of the scene, object frame (metres).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct RobustContext {
    /// Unit "up" in the object frame.
    pub up_in_object: Vector3,
    /// Lowest and highest height of the object's points along up, relative to
    /// the object-frame origin (the centroid), metres.
    pub height_range_m: [f64; 2],
    /// The removed support plane, object frame, if there was one.
    pub support_in_object: Option<SupportInObject>,
    /// The gripper range G_r, metres.
    pub gripper_range_m: f64,
    /// The finger-pad height along the principal axis, metres.
    pub finger_pad_height_m: f64,
    /// Preferred, when set: a window of an upright object (principal axis within 45° of
    /// up) whose sides do not converge upward faster than this, the width's decrease per
    /// unit height along the principal axis (dimensionless, the two fitted side lines'
    /// slopes of eq. 5). `None` for a single view; the two-camera views set it
    /// (`VirtualViewParams::max_narrowing_slope`).
    pub max_narrowing_slope: Option<f64>,
}

/// A plane `normal · p + offset_m = 0` in the object frame; positive above.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SupportInObject {
    /// Unit normal, object frame, pointing up (to the camera's side).
    pub normal: Vector3,
    /// Offset, metres.
    pub offset_m: f64,
}

impl RobustContext {
    /// The context of an object whose points (object frame) are `points_in_object`;
    /// `up_in_object` is normalised here.
    pub fn new(
        points_in_object: &[Point3],
        up_in_object: &Vector3,
        support_in_object: Option<SupportInObject>,
        gripper_range_m: f64,
        finger_pad_height_m: f64,
    ) -> RobustContext {
        let up = up_in_object.normalize();
        let mut range = [f64::INFINITY, f64::NEG_INFINITY];
        for p in points_in_object {
            let h = up.dot(&p.coords);
            range[0] = range[0].min(h);
            range[1] = range[1].max(h);
        }
        if range[0] > range[1] || range.iter().any(|h| h.is_nan()) {
            range = [0.0, 0.0];
        }
        RobustContext {
            up_in_object: up,
            height_range_m: range,
            support_in_object,
            gripper_range_m,
            finger_pad_height_m,
            max_narrowing_slope: None,
        }
    }
}

/// The smallest distance, metres, of the fingers and palm above the support plane
/// over the whole approach (from the pre-grasp to the grasp), the grasp centre at
/// `centre` (object frame), the gripper opened to `width` + `open_margin_m` (at most
/// G_r). Gripper axes in the object frame: approach = +Z, closing = +X, pad axis = Y.
/// The plane is linear, so each box's lowest point is one of its corners at one end
/// of the straight approach. +∞ without a support plane.
pub fn support_clearance(
    c: &Candidate,
    centre: &Point3,
    ctx: &RobustContext,
    robust: &RobustParams,
) -> f64 {
    let Some(plane) = ctx.support_in_object else {
        return f64::INFINITY;
    };
    let centre = *centre;
    let opening = (c.width + robust.open_margin_m).min(ctx.gripper_range_m);
    let half_pad = 0.5 * ctx.finger_pad_height_m;
    let f = robust.finger_thickness_m;
    // Boxes as (closing, pad axis, approach) intervals relative to the centre.
    let inner = 0.5 * opening;
    let boxes = [
        // the two fingers
        [
            [inner, inner + f],
            [-half_pad, half_pad],
            [-robust.finger_base_m, robust.finger_tip_m],
        ],
        [
            [-inner - f, -inner],
            [-half_pad, half_pad],
            [-robust.finger_base_m, robust.finger_tip_m],
        ],
        // the palm
        [
            [-robust.palm_half_width_m, robust.palm_half_width_m],
            [-robust.palm_half_height_m, robust.palm_half_height_m],
            [
                -robust.finger_base_m - robust.palm_depth_m,
                -robust.finger_base_m,
            ],
        ],
    ];
    let mut lowest = f64::INFINITY;
    for [bx, by, bz] in boxes {
        for x in bx {
            for y in by {
                for z in bz {
                    for back in [0.0, robust.pre_grasp_distance_m] {
                        let p = centre + Vector3::new(x, y, z - back);
                        lowest = lowest.min(plane.normal.dot(&p.coords) + plane.offset_m);
                    }
                }
            }
        }
    }
    lowest
}

/// How many of [`RobustParams`]' preferences a candidate misses (0 is best): the
/// height band, the side clearance, the minimum width, and with two cameras the taper
/// ([`RobustContext::max_narrowing_slope`]).
///
/// Deviation from paper (the taper): held on a part that narrows upward, an upright object
/// that slips a little meets narrower sections between the pads and falls out; on a
/// straight or widening part it wedges. Only the two-camera views use it: their side lines
/// are fitted on the contour of the fused cloud, which sees both flanks; a single view's
/// silhouette slopes with what that one camera misses (on the single view, at the same
/// slope, the single/robust arm of `physics_validation` held 84 instead of 87 on seed 2017
/// and 87 as without on seed 2018). README "Two cameras and virtual viewpoints".
pub fn missed_preferences(c: &Candidate, ctx: &RobustContext, robust: &RobustParams) -> usize {
    let h = ctx.up_in_object.dot(&c.grasp_centre().coords);
    let [low, high] = ctx.height_range_m;
    let in_band = h >= low + robust.min_height_m && h <= high - robust.min_below_top_m;
    let opening = (c.width + robust.open_margin_m).min(ctx.gripper_range_m);
    let roomy = 0.5 * (opening - c.width) >= robust.min_side_clearance_m;
    let wide = c.width >= robust.min_width_m;
    // d(width)/dy of the window's side lines; y is up when the axis is within 45° of up.
    let widening = c.right_line.k - c.left_line.k;
    let upright = ctx.up_in_object.y > std::f64::consts::FRAC_1_SQRT_2;
    let narrows = ctx
        .max_narrowing_slope
        .is_some_and(|max| upright && widening < -max);
    usize::from(!in_band) + usize::from(!roomy) + usize::from(!wide) + usize::from(narrows)
}

/// Robust selection, before [`select_robust`]: each candidate's grasp depth, the
/// deepest offset in [−`max_pull_back_m`, `depth_offset_m`] beyond the contacts' mean
/// depth at which the fingers and palm clear the support plane by
/// `support_clearance_m` ([`support_clearance`]); `clears_support` is false when none
/// does (the offset is then left at `depth_offset_m`).
///
/// The clearance is linear in the offset (every corner of the finger and palm boxes
/// moves by the offset along the approach, so each corner's height above the plane
/// changes by offset · (normal · approach)), so the deepest clearing offset is found
/// exactly from the two ends: a flat object lying on the table is then held with the
/// pads as low as the table allows, not pulled back by a whole step.
pub fn assign_robust_depths(
    candidates: &mut [Candidate],
    ctx: &RobustContext,
    robust: &RobustParams,
) {
    let need = robust.support_clearance_m;
    let (deep, shallow) = (robust.depth_offset_m, -robust.max_pull_back_m);
    for c in candidates.iter_mut() {
        let clearance = |offset: f64| {
            let centre = Point3::new(c.centre_x, c.centre_y(), c.depth() + offset);
            support_clearance(c, &centre, ctx, robust)
        };
        let at_deep = clearance(deep);
        let clear = if at_deep >= need {
            Some(deep)
        } else {
            let at_shallow = clearance(shallow);
            (at_shallow >= need && deep > shallow).then(|| {
                // at_deep < need ≤ at_shallow: the line crosses `need` in between.
                let slope = (at_deep - at_shallow) / (deep - shallow);
                let offset = (deep + (need - at_deep) / slope).clamp(shallow, deep);
                // Rounding may leave the crossing a hair short of `need`: a micrometre
                // back, else the shallow end (which clears).
                [offset, (offset - 1e-6).max(shallow)]
                    .into_iter()
                    .find(|&o| clearance(o) >= need)
                    .unwrap_or(shallow)
            })
        };
        c.depth_offset_m = clear.unwrap_or(deep);
        c.clears_support = clear.is_some();
    }
}

/// Steps 6–7 as [`select_best`] (same limits, same failures), then the robust
/// choice. Deviation from paper (see [`Selection::Robust`]):
///
/// 1. a candidate whose fingers or palm come within `support_clearance_m` of the
///    removed support plane anywhere on the approach at every depth tried
///    ([`assign_robust_depths`], which must run first) is rejected; all rejected →
///    [`FailureReason::TableCollision`];
/// 2. among the rest, the fewest missed preferences (centre at least
///    `min_height_m` above the object's lowest point and `min_below_top_m` below its
///    highest, `min_side_clearance_m` of opening each side, width at least
///    `min_width_m`);
/// 3. then the window centre nearest the centroid along the principal axis
///    (|centre y|: the centroid height for an upright object, its middle for a
///    lying one), then the paper's order (XOY angle, ΔZ, index).
///
/// Deterministic for a given candidate list.
pub fn select_robust(
    candidates: &[Candidate],
    max_xoy_angle_rad: f64,
    max_xoz_dz_m: f64,
    ctx: &RobustContext,
    robust: &RobustParams,
) -> Result<usize, FailureReason> {
    select_best(candidates, max_xoy_angle_rad, max_xoz_dz_m)?;
    let mut best: Option<(usize, &Candidate)> = None;
    for c in candidates
        .iter()
        .filter(|c| c.xoy_angle <= max_xoy_angle_rad && c.xoz_dz < max_xoz_dz_m)
        .filter(|c| c.clears_support)
    {
        let missed = missed_preferences(c, ctx, robust);
        best = Some(match best {
            None => (missed, c),
            Some((bm, b)) => {
                let take = missed < bm
                    || (missed == bm
                        && match c.centre_y().abs().partial_cmp(&b.centre_y().abs()) {
                            Some(std::cmp::Ordering::Less) => true,
                            Some(std::cmp::Ordering::Greater) => false,
                            _ => better(c, b),
                        });
                if take { (missed, c) } else { (bm, b) }
            }
        });
    }
    best.map(|(_, b)| b.index)
        .ok_or(FailureReason::TableCollision)
}

/// Two angles closer than this (radians) are a tie in [`select_best`].
pub const ANGLE_TIE_RAD: f64 = 1e-9;

/// One grasp candidate, object frame, metres and radians.
#[derive(Debug, Clone, PartialEq)]
pub struct Candidate {
    /// Search index (paper Fig. 6): 0 for the lowest window, ascending y.
    pub index: usize,
    /// Index into [`GraspableZone::scanlines`] of the window's lowest scanline.
    pub first_slot: usize,
    /// Scanlines in the window.
    pub num_scanlines: usize,
    /// y of the lowest and highest scanline of the window, metres.
    pub y_range: [f64; 2],
    /// Fitted left side, eq. (5) (x as a function of y).
    pub left_line: SideLine,
    /// Fitted right side.
    pub right_line: SideLine,
    /// Step 6: angle between the side lines, radians.
    pub xoy_angle: f64,
    /// Widest right − left of the window's scanlines, metres: the opening
    /// the fingers must clear.
    pub width: f64,
    /// x midway between the side lines at the window's centre y, metres.
    pub centre_x: f64,
    /// Left / right contact points (eq. 9).
    pub num_contacts: [usize; 2],
    /// Mean z of the left / right contact regions, metres (NaN if empty).
    pub mean_z: [f64; 2],
    /// Step 7, eq. (10): ΔZ, metres; +∞ when a side has no contact point.
    pub xoz_dz: f64,
    /// How far beyond [`Candidate::depth`] along `approach` the grasp centre goes,
    /// metres: 0 for the paper's selection; set by [`assign_robust_depths`].
    pub depth_offset_m: f64,
    /// Whether the fingers and palm clear the removed support plane on the way in
    /// (always true for the paper's selection, which does not check).
    pub clears_support: bool,
}

impl Candidate {
    /// The window's centre y, metres.
    pub fn centre_y(&self) -> f64 {
        0.5 * (self.y_range[0] + self.y_range[1])
    }

    /// Depth of the grasp: the mean of the two sides' mean z, metres.
    pub fn depth(&self) -> f64 {
        0.5 * (self.mean_z[0] + self.mean_z[1])
    }

    /// The grasp centre, object frame: mid-window, at the contacts' mean depth
    /// (eq. 9) plus [`Candidate::depth_offset_m`], metres.
    pub fn grasp_centre(&self) -> Point3 {
        Point3::new(
            self.centre_x,
            self.centre_y(),
            self.depth() + self.depth_offset_m,
        )
    }
}

/// Scanlines per window: the most that span no more than the finger pad,
/// floor(pad / Δy) + 1, at least 2 so that each side line is defined.
pub fn window_len(finger_pad_height_m: f64, scan_step_m: f64) -> usize {
    let k = (finger_pad_height_m / scan_step_m + 1e-9).floor();
    if k.is_finite() && k >= 1.0 {
        (k as usize).saturating_add(1).min(1 << 20)
    } else {
        2
    }
}

/// Every window of `len` consecutive (by n) graspable scanlines, with its
/// figures. Sliding windows: one per possible lowest scanline.
pub fn candidates(zone: &GraspableZone, sums: &ContactSums, len: usize) -> Vec<Candidate> {
    let lines = &zone.scanlines;
    let mut out = Vec::new();
    if len == 0 || lines.len() < len {
        return out;
    }
    // run[i] = graspable scanlines with consecutive n ending at slot i.
    let mut run = vec![0usize; lines.len()];
    for i in 0..lines.len() {
        if lines[i].graspable {
            run[i] = if i > 0 && lines[i - 1].graspable && lines[i - 1].n + 1 == lines[i].n {
                run[i - 1] + 1
            } else {
                1
            };
        }
    }
    let (mut ys, mut xl, mut xr) = (Vec::new(), Vec::new(), Vec::new());
    for last in 0..lines.len() {
        if run[last] < len {
            continue;
        }
        let first = last + 1 - len;
        let window = &lines[first..=last];
        ys.clear();
        xl.clear();
        xr.clear();
        for s in window {
            ys.push(s.y);
            xl.push(s.left);
            xr.push(s.right);
        }
        let (Some(left_line), Some(right_line)) = (fit_x_of_y(&ys, &xl), fit_x_of_y(&ys, &xr))
        else {
            continue;
        };
        let width = window
            .iter()
            .map(|s| s.right - s.left)
            .fold(0.0f64, f64::max);
        let (mut nl, mut nr, mut zl, mut zr) = (0usize, 0usize, 0.0, 0.0);
        for slot in first..=last {
            nl += sums.num_left[slot];
            nr += sums.num_right[slot];
            zl += sums.sum_z_left[slot];
            zr += sums.sum_z_right[slot];
        }
        let mean_z = [
            if nl > 0 { zl / nl as f64 } else { f64::NAN },
            if nr > 0 { zr / nr as f64 } else { f64::NAN },
        ];
        let xoz_dz = if nl > 0 && nr > 0 {
            delta_z(mean_z[0], mean_z[1]) // eq. (10)
        } else {
            f64::INFINITY
        };
        let y_range = [window[0].y, window[len - 1].y];
        let yc = 0.5 * (y_range[0] + y_range[1]);
        out.push(Candidate {
            index: out.len(),
            first_slot: first,
            num_scanlines: len,
            y_range,
            left_line,
            right_line,
            xoy_angle: xoy_angle(&left_line, &right_line), // step 6
            width,
            centre_x: 0.5 * (left_line.x_at(yc) + right_line.x_at(yc)),
            num_contacts: [nl, nr],
            mean_z,
            xoz_dz,
            depth_offset_m: 0.0,
            clears_support: true,
        });
    }
    out
}

/// Steps 6–7 selection. Keep candidates with angle ≤ `max_xoy_angle_rad`
/// (none → `unbalanced_xoy`), then those with ΔZ < `max_xoz_dz_m` (none →
/// `unbalanced_xoz`, the paper's strict `<`). The best has the smallest XOY
/// angle; angles within [`ANGLE_TIE_RAD`] tie and are broken by the smaller
/// ΔZ, then by the window centre nearer the centroid (smaller |centre y|),
/// then by the lower index. Deterministic for a given candidate list.
/// No candidate at all → `too_wide` (no window of graspable scanlines).
pub fn select_best(
    candidates: &[Candidate],
    max_xoy_angle_rad: f64,
    max_xoz_dz_m: f64,
) -> Result<usize, FailureReason> {
    if candidates.is_empty() {
        return Err(FailureReason::TooWide);
    }
    let balanced_xoy: Vec<&Candidate> = candidates
        .iter()
        .filter(|c| c.xoy_angle <= max_xoy_angle_rad)
        .collect();
    if balanced_xoy.is_empty() {
        return Err(FailureReason::UnbalancedXoy);
    }
    let mut best: Option<&Candidate> = None;
    for c in balanced_xoy.into_iter().filter(|c| c.xoz_dz < max_xoz_dz_m) {
        best = Some(match best {
            None => c,
            Some(b) => {
                if better(c, b) {
                    c
                } else {
                    b
                }
            }
        });
    }
    best.map(|b| b.index).ok_or(FailureReason::UnbalancedXoz)
}

fn better(c: &Candidate, b: &Candidate) -> bool {
    if c.xoy_angle < b.xoy_angle - ANGLE_TIE_RAD {
        return true;
    }
    if c.xoy_angle > b.xoy_angle + ANGLE_TIE_RAD {
        return false;
    }
    if c.xoz_dz != b.xoz_dz {
        return c.xoz_dz < b.xoz_dz;
    }
    let (cy, by) = (c.centre_y().abs(), b.centre_y().abs());
    if cy != by {
        return cy < by;
    }
    c.index < b.index
}

#[cfg(test)]
mod tests;
