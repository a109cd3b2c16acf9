//! The virtual viewpoints q_θi about the fused cloud's principal axis (paper Sec. V.B,
//! Fig. 19) and the search step Δθ that spaces them.

use crate::geom::{Point3, Vector3};
use crate::planner::PlanError;

/// Default search step Δθ between virtual viewpoints (paper Sec. V.B), degrees.
pub const DEFAULT_STEP_DEG: f64 = 5.0;

/// Tuning of the virtual-viewpoint search (paper Sec. V.B).
#[derive(Debug, Clone, Copy, PartialEq, serde::Deserialize, serde::Serialize)]
#[serde(default, deny_unknown_fields)]
pub struct VirtualViewParams {
    /// Search step Δθ between consecutive virtual viewpoints about the principal axis,
    /// radians (default 5° = [`DEFAULT_STEP_DEG`]); at least 0.1° and at most 180°.
    pub step_rad: f64,
    /// Under the robust selection only: the edge of the cubic grid (axes: the fused cloud's
    /// eigenvectors) on which the fused cloud is thinned once before the views
    /// ([`voxel_thin`](super::voxel_thin)), metres (default [`DEFAULT_ROBUST_CELL_M`]; 0 =
    /// every view gets the whole fused cloud, as the paper's selection always does). At
    /// most 0.05.
    pub robust_cell_m: f64,
    /// Under the robust selection only: each view's robust choice prefers windows whose
    /// sides converge upward by at most this slope, the width's decrease per unit height
    /// (dimensionless, default [`DEFAULT_MAX_NARROWING_SLOPE`];
    /// `select::RobustContext::max_narrowing_slope`). At least 0.
    pub max_narrowing_slope: f64,
}

/// Default [`VirtualViewParams::robust_cell_m`], metres: 0, off. A 5 mm cell (the default
/// `hull_grid_m`) cut the plan's instructions by 20 % on the `plan_dual` bench scene but
/// lost 6 physics successes of 140 (9 trials held only without it, 3 only with it;
/// README "Two cameras and virtual viewpoints"), so every view gets the whole fused cloud.
pub const DEFAULT_ROBUST_CELL_M: f64 = 0.0;

/// Default [`VirtualViewParams::max_narrowing_slope`]: 0.15, 3 mm narrower over a 2 cm
/// pad (side lines about 8.6° apart, within the step 6 limit of 2·atan 0.2 = 22.6°). With
/// it the dual/robust arm of `physics_validation` held 89 of 140 on seed 2017 (86 without)
/// and 93 on seed 2018 (89); a slope of 0.05 gave 82 and 94 on the code before the rigs
/// shared the hand camera's noise. The slope was chosen on these two seeds (README "Two
/// cameras and virtual viewpoints").
pub const DEFAULT_MAX_NARROWING_SLOPE: f64 = 0.15;

impl Default for VirtualViewParams {
    fn default() -> Self {
        VirtualViewParams {
            step_rad: DEFAULT_STEP_DEG.to_radians(),
            robust_cell_m: DEFAULT_ROBUST_CELL_M,
            max_narrowing_slope: DEFAULT_MAX_NARROWING_SLOPE,
        }
    }
}

impl VirtualViewParams {
    /// [`PlanError::InvalidParams`] (field `step_rad`) unless 0.1° ≤ Δθ ≤ 180°, (field
    /// `robust_cell_m`) unless 0 ≤ `robust_cell_m` ≤ 0.05 m, (field `max_narrowing_slope`)
    /// unless it is at least 0.
    pub fn validate(&self) -> Result<(), PlanError> {
        for (field, value, max, unit) in [
            ("robust_cell_m", self.robust_cell_m, 0.05, " m"),
            (
                "max_narrowing_slope",
                self.max_narrowing_slope,
                f64::INFINITY,
                "",
            ),
        ] {
            if !(value >= 0.0 && value <= max) {
                return Err(PlanError::InvalidParams {
                    field,
                    message: format!("{value}{unit} is outside [0, {max}]"),
                });
            }
        }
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
            let p = VirtualViewParams {
                step_rad: bad,
                ..VirtualViewParams::default()
            };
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

    #[test]
    fn robust_limits_are_validated() {
        let d = VirtualViewParams::default();
        for bad in [-0.1, f64::NAN] {
            let p = VirtualViewParams {
                max_narrowing_slope: bad,
                ..d
            };
            assert!(matches!(
                p.validate(),
                Err(PlanError::InvalidParams {
                    field: "max_narrowing_slope",
                    ..
                })
            ));
        }
    }
}
