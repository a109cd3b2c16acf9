//! Removing the table plane (paper step 1, "remove the table plane"): the points on the
//! camera's side of it beyond the margin.

use super::Plane;
use crate::geom::Point3;

/// Keeps only the points on the camera's side of `plane` farther than
/// `margin_m` from it (paper step 1: "remove the table plane"), which drops
/// the table and anything under it. World frame, metres; input order kept.
pub fn remove_plane(points: &[Point3], plane: &Plane, margin_m: f64) -> Vec<Point3> {
    points
        .iter()
        .filter(|p| plane.signed_distance(p) > margin_m)
        .copied()
        .collect()
}

/// The points of `points` that `keep` keeps and that lie on the camera's side of every
/// `(plane, margin_m)` farther than its margin ([`remove_plane`] of each, in one read),
/// written to `out` (cleared first) in input order, and their bounding box (`None` when
/// none). `keep` must reject non-finite points. [`super::FilterOrder::PlaneFirst`]'s
/// removal of the planes found on the sample from the raw points.
pub(crate) fn survivors_and_bounds(
    points: &[Point3],
    keep: impl Fn(&Point3) -> bool,
    planes: &[(Plane, f64)],
    out: &mut Vec<Point3>,
) -> Option<(Point3, Point3)> {
    out.clear();
    let mut lo = [f64::INFINITY; 3];
    let mut hi = [f64::NEG_INFINITY; 3];
    let mut visit = |p: &Point3| {
        out.push(*p);
        // Kept points are finite: plain comparisons give the box.
        for a in 0..3 {
            lo[a] = if p[a] < lo[a] { p[a] } else { lo[a] };
            hi[a] = if p[a] > hi[a] { p[a] } else { hi[a] };
        }
    };
    if let [(plane, margin)] = planes {
        // The usual one table: no loop over the planes per point.
        for p in points {
            if plane.signed_distance(p) > *margin && keep(p) {
                visit(p);
            }
        }
    } else {
        for p in points {
            if planes.iter().all(|(q, m)| q.signed_distance(p) > *m) && keep(p) {
                visit(p);
            }
        }
    }
    (!out.is_empty()).then(|| (Point3::from(lo), Point3::from(hi)))
}
