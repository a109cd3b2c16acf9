//! Paper step 1, first stage: the distance filter ("remove those points that
//! are out of the reach of the robot arm").

use crate::geom::Point3;

/// Range gate around the camera's optical centre (paper step 1, distance filtering).
///
/// A point is kept when `min_range_m ≤ |p − camera| ≤ max_range_m` (Euclidean
/// distance in the world frame, not depth along the optical axis, so the gate
/// does not depend on where the camera looks).
///
/// Defaults suit a Kinect/Xtion-class sensor used at 0.5–2 m, the paper's
/// setting: such sensors return nothing closer than about 0.35–0.5 m
/// (`scene.md`: usable depth 0.35–3.5 m), so `min_range_m = 0.2` only drops
/// spurious returns (dust, the gripper itself in an eye-in-hand rig) and
/// never a real object; `max_range_m = 2.0` is the far end of the paper's
/// working range. Beyond 2 m the axial noise of a structured-light sensor
/// exceeds about 6 mm (σ_z ≈ 1.2 mm + 1.9 mm·(z − 0.4 m)²/m², Nguyen et al.
/// 2012), larger than the plane-removal margin, and the points are far
/// beyond the reach of a UR5-sized arm (0.85 m) carrying the camera.
#[derive(Debug, Clone, PartialEq, serde::Deserialize, serde::Serialize)]
#[serde(default, deny_unknown_fields)]
pub struct DistanceFilterParams {
    /// Nearest kept distance from the camera centre, metres (default 0.2).
    pub min_range_m: f64,
    /// Farthest kept distance from the camera centre, metres (default 2.0).
    /// `f64::INFINITY` disables the far gate.
    pub max_range_m: f64,
}

impl Default for DistanceFilterParams {
    fn default() -> Self {
        DistanceFilterParams {
            min_range_m: 0.2,
            max_range_m: 2.0,
        }
    }
}

/// Keeps the points whose distance from `camera_in_world` lies in
/// `[min_range_m, max_range_m]` (paper step 1, distance filtering).
///
/// Points and camera are in the same frame (world), metres. Non-finite
/// points are always dropped. Input order is preserved. A NaN bound keeps
/// nothing (every comparison with NaN is false).
pub fn distance_filter(
    points: &[Point3],
    camera_in_world: &Point3,
    params: &DistanceFilterParams,
) -> Vec<Point3> {
    let keep = in_range(camera_in_world, params);
    let mut out = Vec::with_capacity(points.len());
    out.extend(points.iter().filter(|p| keep(p)).copied());
    out
}

/// The test of [`distance_filter`] for one point (false for non-finite ones).
pub(crate) fn in_range(
    camera_in_world: &Point3,
    params: &DistanceFilterParams,
) -> impl Fn(&Point3) -> bool + Copy {
    let min_sq = params.min_range_m.max(0.0).powi(2);
    let max_sq = params.max_range_m.powi(2);
    let c = camera_in_world.coords;
    move |p: &Point3| {
        let d_sq = (p.coords - c).norm_squared();
        // A finite d_sq comes only from finite coordinates (of point and
        // camera), so the point's are looked at only when it is not (an
        // infinite coordinate, or an overflow with the far gate off); a NaN
        // fails both comparisons. Same verdict as testing them first.
        d_sq >= min_sq
            && d_sq <= max_sq
            && (d_sq.is_finite() || p.coords.iter().all(|v| v.is_finite()))
    }
}

/// The range gate's count and the bounding box of the points it keeps (`None`
/// when it keeps none), in one read of `points`: the first pass of
/// [`super::filter_scene`], whose voxel grid then reads the kept points in place.
pub(crate) fn gate_and_bounds(
    points: &[Point3],
    camera_in_world: &Point3,
    params: &DistanceFilterParams,
) -> (usize, Option<(Point3, Point3)>) {
    let keep = in_range(camera_in_world, params);
    let mut count = 0usize;
    let mut lo = [f64::INFINITY; 3];
    let mut hi = [f64::NEG_INFINITY; 3];
    for p in points {
        let kept = keep(p);
        count += usize::from(kept);
        // Kept points are finite, so plain comparisons (one instruction
        // each, unlike `f64::min`'s NaN rule) give the same box.
        for a in 0..3 {
            let v = p[a];
            lo[a] = if kept && v < lo[a] { v } else { lo[a] };
            hi[a] = if kept && v > hi[a] { v } else { hi[a] };
        }
    }
    let bounds = (count > 0).then(|| (Point3::from(lo), Point3::from(hi)));
    (count, bounds)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn keeps_only_points_inside_the_range_shell() {
        let camera = Point3::new(1.0, 0.0, 0.0);
        let points = [
            Point3::new(1.0, 0.0, 0.1),   // 0.1 m: too near
            Point3::new(1.0, 0.5, 0.0),   // 0.5 m: kept
            Point3::new(1.0, 0.0, -1.99), // 1.99 m: kept
            Point3::new(3.5, 0.0, 0.0),   // 2.5 m: too far
            Point3::new(f64::NAN, 0.0, 0.0),
            Point3::new(f64::INFINITY, 0.0, 0.0),
        ];
        let kept = distance_filter(&points, &camera, &DistanceFilterParams::default());
        assert_eq!(kept, vec![points[1], points[2]]);
    }

    #[test]
    fn infinite_max_range_disables_the_far_gate_but_not_finiteness() {
        let params = DistanceFilterParams {
            min_range_m: 0.0,
            max_range_m: f64::INFINITY,
        };
        let points = [
            Point3::new(1e9, -1e9, 1e9),
            Point3::new(f64::INFINITY, 0.0, 0.0),
        ];
        let kept = distance_filter(&points, &Point3::origin(), &params);
        assert_eq!(kept, vec![points[0]]);
    }
}
