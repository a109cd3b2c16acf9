//! Paper step 1, third stage: RANSAC removal of the table plane ("Random
//! Sample Consensus (RANSAC) method is employed to remove the table plane").

use rand::SeedableRng;
use rand::seq::index;
use rand_chacha::ChaCha8Rng;

use crate::geom::{Matrix3, Point3, Vector3};

mod removal;
mod support;

pub use removal::remove_plane;
pub(crate) use removal::survivors_and_bounds;
pub(crate) use support::support_and_rest;
pub use support::{SideCounts, is_level, is_support_plane, side_counts};

/// A plane `normal · p + offset_m = 0` in the world frame.
///
/// `normal` is a unit vector oriented toward the camera, so the signed
/// distance `normal · p + offset_m` of a point (metres) is positive on the
/// camera's side of the plane (above a table the camera looks down on).
#[derive(Debug, Clone, Copy, PartialEq, serde::Deserialize, serde::Serialize)]
pub struct Plane {
    /// Unit normal, world frame, pointing to the camera's side.
    pub normal: Vector3,
    /// Offset `d` of `n · p + d = 0`, metres: minus the distance of the
    /// plane from the world origin along `normal`.
    pub offset_m: f64,
}

impl Plane {
    /// Signed distance of `p` from the plane, metres, positive on the camera side.
    pub fn signed_distance(&self, p: &Point3) -> f64 {
        self.normal.dot(&p.coords) + self.offset_m
    }
}

/// RANSAC plane fit and table removal (paper step 1).
///
/// Noise budget behind the defaults (Kinect/Xtion at 0.5–2 m): the raw axial
/// noise is σ_z ≈ 1.2 mm + 1.9 mm·(z − 0.4 m)²/m² (Nguyen et al. 2012), i.e.
/// 1.9 mm at 1 m and 6 mm at 2 m, plus 1–3 mm of depth quantisation at the far
/// end; the voxel grid averages 2–8 points per cube. RANSAC therefore counts
/// inliers within 1 cm (≈3σ at 1.5 m), which also absorbs a slightly warped
/// or carpeted support; the least-squares refit then finds the plane to well
/// under a millimetre, and only points within `removal_margin_m` = 5 mm of the
/// refined plane (≈3σ of a voxel centroid at 1–1.5 m) are removed, so the top
/// of an object as thin as 8 mm (a table-tennis blade lying flat) survives.
#[derive(Debug, Clone, PartialEq, serde::Deserialize, serde::Serialize)]
#[serde(default, deny_unknown_fields)]
pub struct PlaneParams {
    /// Turns the stage off when false (default true): nothing is removed.
    pub enabled: bool,
    /// RANSAC inlier band: largest |signed distance| of an inlier of a
    /// hypothesis and of the refit, metres (default 0.01).
    pub distance_threshold_m: f64,
    /// Upper bound on RANSAC hypotheses (default 500). The adaptive stopping
    /// rule usually ends far earlier (about 10 hypotheses when 80 % of the
    /// points are on the table).
    pub max_iterations: usize,
    /// Probability that at least one all-inlier sample was drawn, for the
    /// adaptive iteration count N = ln(1 − p) / ln(1 − w³) with w the best
    /// inlier ratio so far (Hartley & Zisserman, eq. 4.18), unitless
    /// (default 0.999).
    pub confidence: f64,
    /// Hypotheses are scored on a random subset of at most this many points
    /// (default 2000); the winner's inliers are then taken from all points.
    pub max_sample_points: usize,
    /// Least-squares refits of the inlier set (default 1, the paper's refit
    /// of the RANSAC inliers; each is a full pass over the cloud): each takes
    /// the inliers of the current plane among all points and replaces the
    /// plane by their centroid and smallest covariance eigenvector.
    pub refit_iterations: usize,
    /// Smallest share of the points the plane's inliers must have to be a
    /// support candidate, unitless 0–1 (default 0.15). In
    /// [`super::filter_scene`] the share is of all the points the planes are
    /// searched on (the voxels, or the plane-first order's one point per cube:
    /// per unit of surface either way), also for the second and later planes,
    /// so that a face of an object (a few % of a scene) is never taken for a
    /// support.
    pub min_inlier_fraction: f64,
    /// Most dominant planes [`super::filter_scene`] tries, one after the
    /// other, while each holds the inlier share (default 3: e.g. a
    /// bookshelf front, kept, then the table, removed). Supports are
    /// removed; the others stay but are left out of the next fits.
    pub max_planes: usize,
    /// Support test: of the points off the plane within `support_band_m`
    /// (camera side: beyond the removal margin; far side: deeper than
    /// `support_far_depth_m`), at most this share may lie on the far side
    /// (away from the camera) for the plane to be removed as the table,
    /// unitless 0–1 (default 0.5). See [`is_support_plane`].
    pub max_far_side_fraction: f64,
    /// Support test: only points at most this far from the plane count,
    /// metres (default 0.10). See [`is_support_plane`].
    pub support_band_m: f64,
    /// Support test: far-side points count only deeper than this behind the
    /// plane, metres (default 0.045: deeper than a table top is thick, so
    /// the table's own front edge, seen from a high head camera, and depth
    /// noise never vote; the body behind an object's face does). See
    /// [`is_support_plane`].
    pub support_far_depth_m: f64,
    /// Points at most this far above the refined plane (and all below it)
    /// are removed, metres (default 0.005). The margin used is the larger of
    /// this and `noise_margin_sigmas` × the plane's inlier RMS residual
    /// ([`PlaneFit::removal_margin_m`]), so a far, noisy table goes whole.
    pub removal_margin_m: f64,
    /// Noise-scaled removal margin, in RMS residuals of the plane's inliers,
    /// unitless (default 3). A table 1.5–2 m from a structured-light sensor
    /// has σ ≈ 4–7 mm (Nguyen et al. 2012), which a fixed 5 mm margin leaves
    /// as speckle above the table; near tables (σ ≈ 1 mm) keep the 5 mm floor.
    pub noise_margin_sigmas: f64,
    /// Largest angle between a support plane's normal and "up", when up is
    /// known ([`super::filter_scene`]'s `up_in_world`), radians (default
    /// π/3 = 60°). A wall, a shelf front or the face of a large object held
    /// up to the camera (90°) is no table, however many points it has. Not
    /// tighter: `table_scene_mug_stereo_textured.pcd` carries a VIEWPOINT of
    /// a plain 180° turn about x, so its world Z is the camera's −Z, 57° off
    /// the real table's normal.
    pub max_support_tilt_rad: f64,
    /// Seed of the `ChaCha8Rng` that draws the samples (default 0).
    pub seed: u64,
}

impl Default for PlaneParams {
    fn default() -> Self {
        PlaneParams {
            enabled: true,
            distance_threshold_m: 0.01,
            max_iterations: 500,
            confidence: 0.999,
            max_sample_points: 2000,
            refit_iterations: 1,
            min_inlier_fraction: 0.15,
            max_planes: 3,
            max_far_side_fraction: 0.5,
            support_band_m: 0.10,
            support_far_depth_m: 0.045,
            removal_margin_m: 0.005,
            noise_margin_sigmas: 3.0,
            max_support_tilt_rad: std::f64::consts::FRAC_PI_3,
            seed: 0,
        }
    }
}

/// The dominant plane found by [`fit_dominant_plane`].
#[derive(Debug, Clone, Copy, PartialEq, serde::Deserialize, serde::Serialize)]
pub struct PlaneFit {
    /// The least-squares refined plane, world frame.
    pub plane: Plane,
    /// Points of the input within `distance_threshold_m` of `plane`.
    pub num_inliers: usize,
    /// RMS distance to `plane` of the inliers on its far side, metres: the
    /// depth noise (objects on the table do not inflate it).
    pub rms_m: f64,
}

impl PlaneFit {
    /// The removal margin for this plane, metres: the larger of
    /// `params.removal_margin_m` and `params.noise_margin_sigmas` × the
    /// inliers' RMS residual (finite; NaN parameters fall back to the floor).
    pub fn removal_margin_m(&self, params: &PlaneParams) -> f64 {
        let scaled = params.noise_margin_sigmas * self.rms_m;
        if scaled.is_finite() {
            params.removal_margin_m.max(scaled)
        } else {
            params.removal_margin_m
        }
    }
}

/// Fits the dominant plane of `points` (world frame, metres) by RANSAC and a
/// least-squares refit (paper step 1).
///
/// Hypotheses are planes through three distinct random points of a seeded
/// subsample (`max_sample_points`), scored by their inlier count, with the
/// adaptive stopping rule of [`PlaneParams::confidence`]. The best one's
/// inliers among all points are refit `refit_iterations` times: centroid and
/// the eigenvector of the smallest eigenvalue of their covariance (1/n).
/// The normal is oriented toward `camera_in_world`.
///
/// Returns `None` with fewer than 3 points, when every sample is degenerate
/// (all points collinear or coincident), or when the refined plane's inliers
/// are less than `min_inlier_fraction` of the points. Same input and seed give
/// the same plane.
pub fn fit_dominant_plane(
    points: &[Point3],
    camera_in_world: &Point3,
    params: &PlaneParams,
) -> Option<PlaneFit> {
    let plane = dominant_plane(points, camera_in_world, params)?;
    let mut pass = InlierPass::new(params.distance_threshold_m);
    for p in points {
        pass.add(plane.signed_distance(p));
    }
    pass.fit(plane, points.len(), params)
}

/// The RANSAC hypothesis of [`fit_dominant_plane`], refit and oriented to the camera.
fn dominant_plane(
    points: &[Point3],
    camera_in_world: &Point3,
    params: &PlaneParams,
) -> Option<Plane> {
    let n = points.len();
    if n < 3 {
        return None;
    }
    let threshold = params.distance_threshold_m;
    let mut rng = ChaCha8Rng::seed_from_u64(params.seed);
    let sample: Vec<Point3> = if n > params.max_sample_points.max(3) {
        let mut picked = index::sample(&mut rng, n, params.max_sample_points.max(3)).into_vec();
        picked.sort_unstable();
        picked.into_iter().map(|i| points[i]).collect()
    } else {
        points.to_vec()
    };
    let m = sample.len();

    let mut best: Option<(Plane, usize)> = None;
    let mut needed = params.max_iterations;
    let mut iteration = 0;
    while iteration < needed.min(params.max_iterations) {
        iteration += 1;
        let picked = index::sample(&mut rng, m, 3);
        let Some(plane) = plane_through(
            &sample[picked.index(0)],
            &sample[picked.index(1)],
            &sample[picked.index(2)],
        ) else {
            continue;
        };
        let count = sample
            .iter()
            .filter(|p| plane.signed_distance(p).abs() <= threshold)
            .count();
        if best.is_none_or(|(_, c)| count > c) {
            best = Some((plane, count));
            let w = count as f64 / m as f64;
            needed = adaptive_iterations(w, params.confidence).unwrap_or(needed);
        }
    }
    let (mut plane, _) = best?;

    for _ in 0..params.refit_iterations {
        match refit(points, &plane, threshold) {
            Some(refined) => plane = refined,
            None => break,
        }
    }
    if plane.signed_distance(camera_in_world) < 0.0 {
        plane = Plane {
            normal: -plane.normal,
            offset_m: -plane.offset_m,
        };
    }
    Some(plane)
}

/// The inlier count and noise of [`fit_dominant_plane`], one signed distance at a time.
struct InlierPass {
    threshold: f64,
    num_inliers: usize,
    num_below: usize,
    sum_sq_below: f64,
}

impl InlierPass {
    fn new(threshold: f64) -> InlierPass {
        InlierPass {
            threshold,
            num_inliers: 0,
            num_below: 0,
            sum_sq_below: 0.0,
        }
    }

    #[inline(always)]
    fn add(&mut self, s: f64) {
        if s.abs() <= self.threshold {
            self.num_inliers += 1;
            // The noise estimate uses the inliers on the far side only:
            // nothing real lies under a table, so their spread is the depth
            // noise alone, not inflated by a thin object lying on the table
            // within the threshold.
            if s <= 0.0 {
                self.num_below += 1;
                self.sum_sq_below += s * s;
            }
        }
    }

    /// The fit, or `None` when the inliers are less than `min_inlier_fraction` of `n`.
    fn fit(&self, plane: Plane, n: usize, params: &PlaneParams) -> Option<PlaneFit> {
        let rms_m = if self.num_below > 0 {
            (self.sum_sq_below / self.num_below as f64).sqrt()
        } else {
            0.0
        };
        let fraction = self.num_inliers as f64 / n as f64;
        (fraction >= params.min_inlier_fraction).then_some(PlaneFit {
            plane,
            num_inliers: self.num_inliers,
            rms_m,
        })
    }
}

/// [`fit_dominant_plane`] with `fit_params`, then [`support_and_rest`] with
/// `params` on the same points, its pass folded into the fit's last one: the
/// margin is not known until that pass ends (it scales with the inliers'
/// noise), so the pass keeps the points above the margin's floor
/// (`removal_margin_m`, which the margin never undercuts) and the counts that
/// do not depend on it, and the few points above the floor settle the rest.
/// Same verdict, survivors and fit as the two calls; one read of the voxel
/// cloud fewer.
pub(crate) fn fit_with_support(
    points: &[Point3],
    camera_in_world: &Point3,
    fit_params: &PlaneParams,
    params: &PlaneParams,
) -> Option<(PlaneFit, bool, Vec<Point3>)> {
    let plane = dominant_plane(points, camera_in_world, fit_params)?;
    let floor = if params.removal_margin_m.is_nan() {
        f64::NEG_INFINITY
    } else {
        params.removal_margin_m
    };
    let (band, far_depth) = (params.support_band_m, params.support_far_depth_m);
    let mut pass = InlierPass::new(fit_params.distance_threshold_m);
    let mut far_or_deep = 0usize; // within the band and deeper than far_depth
    let mut above_floor = Vec::new();
    for p in points {
        let s = plane.signed_distance(p);
        pass.add(s);
        if s.abs() <= band && s < -far_depth {
            far_or_deep += 1;
        }
        if s > floor {
            above_floor.push(*p);
        }
    }
    let fit = pass.fit(plane, points.len(), fit_params)?;
    let margin = fit.removal_margin_m(params);
    // `SideCounts::add` on every point: the ones above the margin (all among
    // `above_floor`, as margin ≥ floor) are camera side when within the band,
    // and were counted as far side above when also deeper than far_depth
    // (a negative margin), which they are not.
    let mut counts = SideCounts {
        far_side: far_or_deep,
        ..SideCounts::default()
    };
    above_floor.retain(|p| {
        let s = plane.signed_distance(p);
        let above = s > margin;
        if above && s.abs() <= band {
            counts.camera_side += 1;
            if s < -far_depth {
                counts.far_side -= 1;
            }
        }
        above
    });
    Some((fit, counts.is_support(params), above_floor))
}

/// RANSAC's adaptive hypothesis count N = ln(1 − p) / ln(1 − w³) for a
/// three-point sample, inlier ratio `w` and confidence `p`; `None` when it is
/// undefined (w = 0 or p outside (0, 1)).
fn adaptive_iterations(w: f64, confidence: f64) -> Option<usize> {
    let defined = confidence > 0.0 && confidence < 1.0 && w > 0.0; // false for NaN
    if !defined {
        return None;
    }
    let all_inliers = w.powi(3);
    if all_inliers >= 1.0 {
        return Some(1);
    }
    let n = (1.0 - confidence).ln() / (1.0 - all_inliers).ln();
    // n is positive; `as` saturates a huge value.
    Some(n.ceil().max(1.0) as usize)
}

/// The plane through three points, `None` when they are (nearly) collinear.
fn plane_through(a: &Point3, b: &Point3, c: &Point3) -> Option<Plane> {
    let u = b - a;
    let v = c - a;
    let cross = u.cross(&v);
    let norm = cross.norm();
    // Collinear (or coincident) to within 1e-9 rad of the smaller angle.
    let spread = norm > 1e-9 * u.norm() * v.norm() && norm > 0.0; // false for NaN
    if !spread {
        return None;
    }
    let normal = cross / norm;
    Some(Plane {
        normal,
        offset_m: -normal.dot(&a.coords),
    })
}

/// Least-squares plane of the points within `threshold` of `plane`: their
/// centroid and smallest covariance eigenvector. `None` with < 3 inliers or a
/// degenerate (collinear) inlier set.
fn refit(points: &[Point3], plane: &Plane, threshold: f64) -> Option<Plane> {
    // Accumulate about a point of the current plane, for precision far
    // from the origin.
    let anchor = Point3::from(-plane.normal * plane.offset_m);
    // Scalar accumulators: the six distinct products of the symmetric
    // d·dᵀ, added in the same order as a full matrix sum would (so the same
    // bits), without the 3 × 3 accumulator spilling to the stack.
    let mut count = 0usize;
    let [mut sx, mut sy, mut sz] = [0.0f64; 3];
    let [mut xx, mut xy, mut xz, mut yy, mut yz, mut zz] = [0.0f64; 6];
    for p in points {
        if plane.signed_distance(p).abs() <= threshold {
            let d = p - anchor;
            count += 1;
            sx += d.x;
            sy += d.y;
            sz += d.z;
            xx += d.x * d.x;
            xy += d.x * d.y;
            xz += d.x * d.z;
            yy += d.y * d.y;
            yz += d.y * d.z;
            zz += d.z * d.z;
        }
    }
    if count < 3 {
        return None;
    }
    let sum = Vector3::new(sx, sy, sz);
    let sum_sq = Matrix3::new(xx, xy, xz, xy, yy, yz, xz, yz, zz);
    let n = count as f64;
    let mean = sum / n;
    let covariance = sum_sq / n - mean * mean.transpose();
    let eigen = covariance.symmetric_eigen();
    let (smallest, _) = eigen
        .eigenvalues
        .iter()
        .enumerate()
        .min_by(|a, b| a.1.total_cmp(b.1))?;
    let mut sorted: Vec<f64> = eigen.eigenvalues.iter().copied().collect();
    sorted.sort_by(f64::total_cmp);
    // Collinear inliers: the two smallest eigenvalues vanish together and the
    // normal is undetermined; keep the RANSAC plane.
    let planar = sorted[1] > 1e-12 * sorted[2]; // false for NaN
    if !planar {
        return None;
    }
    let normal = eigen.eigenvectors.column(smallest).normalize();
    if !normal.iter().all(|v| v.is_finite()) {
        return None;
    }
    let centroid = anchor + mean;
    Some(Plane {
        normal,
        offset_m: -normal.dot(&centroid.coords),
    })
}

#[cfg(test)]
mod tests;
