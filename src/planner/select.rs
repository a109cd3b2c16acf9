//! Grasp candidates (paper steps 6–7): windows of consecutive graspable
//! scanlines as tall as the finger pad, their force-balance figures, and the
//! choice of the best one.

use super::force_balance::{ContactSums, SideLine, delta_z, fit_x_of_y, xoy_angle};
use super::graspable_zone::GraspableZone;
use crate::planner::FailureReason;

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
mod tests {
    use super::*;

    fn cand(index: usize, angle: f64, dz: f64, yc: f64) -> Candidate {
        Candidate {
            index,
            first_slot: index,
            num_scanlines: 5,
            y_range: [yc - 0.01, yc + 0.01],
            left_line: SideLine { k: 0.0, b: 0.0 },
            right_line: SideLine { k: 0.0, b: 0.05 },
            xoy_angle: angle,
            width: 0.05,
            centre_x: 0.025,
            num_contacts: [3, 3],
            mean_z: [0.0, dz],
            xoz_dz: dz,
        }
    }

    #[test]
    fn window_length_spans_the_pad() {
        assert_eq!(window_len(0.02, 0.005), 5);
        assert_eq!(window_len(0.02, 0.006), 4);
        assert_eq!(window_len(0.001, 0.005), 2);
    }

    #[test]
    fn selection_order_and_failures() {
        let c = vec![
            cand(0, 0.10, 0.001, 0.0),
            cand(1, 0.02, 0.004, 0.05),
            cand(2, 0.02 + 1e-12, 0.002, 0.06),
            cand(3, 0.02, 0.002, -0.03),
            cand(4, 0.001, 0.02, 0.0),
        ];
        // 4 has the smallest angle but fails ΔZ; 1, 2, 3 tie on angle; 2 and 3
        // tie on ΔZ; 3 is nearer the centroid.
        assert_eq!(select_best(&c, 0.39, 0.005), Ok(3));
        assert_eq!(
            select_best(&c, 0.0001, 0.005),
            Err(FailureReason::UnbalancedXoy)
        );
        assert_eq!(
            select_best(&c, 0.39, 0.0005),
            Err(FailureReason::UnbalancedXoz)
        );
        assert_eq!(select_best(&[], 0.39, 0.005), Err(FailureReason::TooWide));
        // Infinite ΔZ (a side without contact points) never passes.
        assert_eq!(
            select_best(&[cand(0, 0.0, f64::INFINITY, 0.0)], 0.39, 1e300),
            Err(FailureReason::UnbalancedXoz)
        );
    }
}
