//! Which plane is the table: the support test (the objects stand on the camera's side of
//! it) and the level test (its normal near up). Deviation from paper: the paper removes the
//! RANSAC plane unconditionally.

use super::{Plane, PlaneFit, PlaneParams};
use crate::geom::{Point3, Vector3};

/// How the points lie around a plane, for the support test.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub struct SideCounts {
    /// Points within the margin of the plane (or not finite).
    pub on_plane: usize,
    /// Points beyond the margin but within the band on the camera's side.
    pub camera_side: usize,
    /// Points beyond the margin but within the band on the other side.
    pub far_side: usize,
    /// Points farther than the band, either side.
    pub beyond_band: usize,
}

/// Counts the points near `plane` (at most `margin_m` above it or at most
/// `far_depth_m` below it), on the camera's side beyond the margin and on
/// the far side deeper than `far_depth_m`, both within `band_m`, and beyond
/// the band; metres.
pub fn side_counts(
    points: &[Point3],
    plane: &Plane,
    margin_m: f64,
    far_depth_m: f64,
    band_m: f64,
) -> SideCounts {
    let mut counts = SideCounts::default();
    for p in points {
        counts.add(plane.signed_distance(p), margin_m, far_depth_m, band_m);
    }
    counts
}

impl SideCounts {
    /// Counts one point at signed distance `s` from the plane ([`side_counts`]).
    pub(super) fn add(&mut self, s: f64, margin_m: f64, far_depth_m: f64, band_m: f64) {
        if s.abs() > band_m {
            self.beyond_band += 1;
        } else if s > margin_m {
            self.camera_side += 1;
        } else if s < -far_depth_m {
            self.far_side += 1;
        } else {
            self.on_plane += 1;
        }
    }

    /// The support verdict of [`is_support_plane`] on these counts.
    pub(super) fn is_support(&self, params: &PlaneParams) -> bool {
        let off = self.camera_side + self.far_side;
        self.far_side as f64 <= params.max_far_side_fraction * off as f64
    }
}

/// The support test: is `fit` the table (or floor) the objects stand on,
/// rather than a face of the object itself?
///
/// Rule: a support has the objects standing on it, on the camera's side and
/// starting right at its surface; a visible face of a (convex) object has
/// the rest of the object right behind it. So the plane is the support when,
/// of the points within `support_band_m` (10 cm) of it — on the camera side
/// beyond the removal margin, on the far side deeper than
/// `support_far_depth_m` (4.5 cm) — at most `max_far_side_fraction` lie on
/// the far side. The depth keeps the table's own front edge (a 4 cm thick
/// top seen from a high head camera) and the depth noise of a far table out
/// of the vote; the band keeps what lies well under a table (the floor,
/// chairs, a wall below its edge, 20–70 cm down in
/// `table_scene_mug_stereo_textured.pcd`) out of it.
/// Measured: the mug scene's table has 2 points behind and 347 in front
/// within the band; `milk.pcd`'s largest face (a carton alone, 50 % of its
/// points) has 869 behind and 10 in front, so it is kept. A plane with
/// nothing near it passes (the cloud is only a table: nothing is left, which
/// is the honest answer). [`fit_dominant_plane`](super::fit_dominant_plane) has already required
/// `min_inlier_fraction`.
///
/// Deviation from paper: the paper removes the RANSAC plane unconditionally;
/// it assumes a table is always in view.
pub fn is_support_plane(points: &[Point3], fit: &PlaneFit, params: &PlaneParams) -> bool {
    side_counts(
        points,
        &fit.plane,
        fit.removal_margin_m(params),
        params.support_far_depth_m,
        params.support_band_m,
    )
    .is_support(params)
}

/// Is `plane` level enough to be a table: its normal within
/// `max_support_tilt_rad` of `up_in_world`? True when up is unknown (`None`)
/// or not a usable direction.
pub fn is_level(plane: &Plane, up_in_world: Option<&Vector3>, params: &PlaneParams) -> bool {
    let Some(up) = up_in_world.and_then(|u| u.try_normalize(1e-12)) else {
        return true;
    };
    // The normal points to the camera's side, which is up for a table.
    plane.normal.dot(&up) >= params.max_support_tilt_rad.cos()
}

/// [`is_support_plane`] and, in the same pass over `points`, what
/// [`remove_plane`](super::remove_plane) with [`PlaneFit::removal_margin_m`] would keep (used only when
/// the plane is the support): one read of the voxel cloud instead of two.
pub(crate) fn support_and_rest(
    points: &[Point3],
    fit: &PlaneFit,
    params: &PlaneParams,
) -> (bool, Vec<Point3>) {
    let margin = fit.removal_margin_m(params);
    let mut counts = SideCounts::default();
    let mut rest = Vec::new();
    for p in points {
        // The same tests as `side_counts` and `remove_plane`.
        let s = fit.plane.signed_distance(p);
        counts.add(s, margin, params.support_far_depth_m, params.support_band_m);
        if s > margin {
            rest.push(*p);
        }
    }
    (counts.is_support(params), rest)
}
