//! Paper step 1: from the raw single-view cloud to the object's points.
//!
//! "Distance filtering is initially applied on the raw point cloud to remove
//! those points that are out of the reach of the robot arm [...]. Then down
//! sampling is used to reduce the density of the points. After that, Random
//! Sample Consensus (RANSAC) method is employed to remove the table plane."
//!
//! [`filter_scene`] runs, in the world frame:
//! 1. [`distance_filter`]: a range gate around the camera centre;
//! 2. [`voxel_grid`]: one centroid per occupied voxel, in key order;
//! 3. [`fit_dominant_plane`]: seeded RANSAC + least-squares refit, and the
//!    [`is_support_plane`] test (is it the table, or a face of the object?);
//! 4. [`remove_plane`]: drops the table (within a few mm) and all below it;
//!    stages 3–4 repeat for up to `max_planes` planes that each hold
//!    `min_inlier_fraction` of all points (a wall can outnumber the table);
//! 5. [`euclidean_clusters`] + [`select_object`]: keeps one object.
//!
//! That is [`FilterOrder::Paper`]. The default, [`FilterOrder::PlaneFirst`], runs
//! stages 3–4 before stage 2: the planes are found on one raw point in about one
//! voxel per square centimetre, their raw points removed, and only the rest voxelised (a deviation from the paper for speed, see [`FilterOrder`]).
//!
//! Deviation from paper: the paper's scenes hold one object on a table, so it
//! stops after the plane removal. Real scans hold several objects and walls,
//! so we add stage 5, and we only remove the plane when it passes the support
//! test, so that an object-only cloud keeps its largest face.
//!
//! ```
//! use pcagrasp::cloud::filter::{FilterParams, filter_scene};
//! use pcagrasp::geom::{Point3, Vector3};
//!
//! // A 40 × 40 cm table top (z = 0) with a 6 cm cube on it, sampled every 4 mm.
//! let mut points = Vec::new();
//! for i in 0..100 {
//!     for j in 0..100 {
//!         let (x, y) = (-0.2 + i as f64 * 0.004, -0.2 + j as f64 * 0.004);
//!         let on_cube = x.abs() <= 0.03 && y.abs() <= 0.03;
//!         points.push(Point3::new(x, y, if on_cube { 0.06 } else { 0.0 }));
//!     }
//! }
//! let camera = Point3::new(0.0, -0.5, 0.5);
//! let view_axis = Point3::origin() - camera;
//! let out = filter_scene(&points, &camera, &view_axis, None, &FilterParams::default());
//! assert!(out.plane.is_some_and(|fit| fit.plane.normal.z > 0.99));
//! assert!(!out.object.is_empty() && out.object.iter().all(|p| p.z > 0.05));
//! ```
//!
//! With the voxel grid on, the output depends only on the set of input
//! points, not on their order (the voxel grid and the plane-first sample are
//! order-invariant bit for bit and everything after them is deterministic).

mod cluster;
mod distance;
mod plane;
mod sample;
mod voxel;

use std::time::{Duration, Instant};

pub use cluster::{Cluster, ClusterParams, ClusterSelection, euclidean_clusters, select_object};
pub use distance::{DistanceFilterParams, distance_filter};
pub use plane::{
    Plane, PlaneFit, PlaneParams, SideCounts, fit_dominant_plane, is_support_plane, remove_plane,
    side_counts,
};
pub use voxel::{VoxelGridParams, voxel_grid};

use crate::geom::{Point3, Vector3};
use crate::report::StageReport;

/// Voxel buffers of more points than this (24 MB) are not kept for the next call.
const MAX_RETAINED_VOXELS: usize = 1 << 20;

thread_local! {
    /// [`filter_scene`]'s voxel-grid output, kept between calls on this thread.
    static VOXELS: std::cell::Cell<Vec<Point3>> = const { std::cell::Cell::new(Vec::new()) };
    /// [`FilterOrder::PlaneFirst`]'s raw points left by the plane removal, kept likewise.
    static SURVIVORS: std::cell::Cell<Vec<Point3>> = const { std::cell::Cell::new(Vec::new()) };
}

/// The order of step 1's stages (the TOML key `order`, `paper` or `plane_first`).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, serde::Deserialize, serde::Serialize)]
#[serde(rename_all = "snake_case")]
pub enum FilterOrder {
    /// The paper's order: range gate, voxel grid, then RANSAC and the plane removal on the
    /// voxel centroids. `selection = "paper"` always runs it
    /// (`PlannerParams::filter_params`).
    Paper,
    /// The support planes are found and removed before the voxel grid (the default):
    /// the range gate's pass also takes one gated raw point in each of a fixed
    /// pseudo-random share of the voxels (of the voxel size, on the world's lattice), (voxel size /
    /// `plane.distance_threshold_m`)², i.e. about one per square centimetre of surface
    /// (4 % of the voxels at 2 mm, 25 % at the default 5 mm); RANSAC, the refit, the
    /// support and level tests run on those points as they do on the voxels (shares of
    /// them, so in expectation the voxels' shares); one more pass drops the removed
    /// planes' raw points (within each one's removal margin, and all below it); and
    /// only the survivors are voxelised, on the paper order's grid (anchored at the
    /// gated points' box). With the voxel grid off the paper's order runs.
    /// Deviation from paper: on a table scene nine tenths of the raw points are table,
    /// which the paper's order voxelises only to throw away; the voxel grid is then most
    /// of the plan's time (README "Speed"). The removal margin's noise is then the raw
    /// points' (not the voxel centroids'), as raw points are removed.
    #[default]
    PlaneFirst,
}

impl FilterOrder {
    /// Whether this is [`FilterOrder::PlaneFirst`] (the default).
    pub fn is_plane_first(&self) -> bool {
        *self == FilterOrder::PlaneFirst
    }
}

impl std::str::FromStr for FilterOrder {
    type Err = String;

    /// The config / CLI word: `paper` or `plane_first`.
    fn from_str(s: &str) -> Result<Self, Self::Err> {
        match s.trim() {
            "paper" => Ok(FilterOrder::Paper),
            "plane_first" => Ok(FilterOrder::PlaneFirst),
            other => Err(format!(
                "unknown filter order {other:?} (paper or plane_first)"
            )),
        }
    }
}

/// Parameters of all step 1 stages; in config files `order` and the nested
/// tables `[distance]`, `[voxel]`, `[plane]`, `[cluster]`.
#[derive(Debug, Clone, PartialEq, Default, serde::Deserialize, serde::Serialize)]
#[serde(default, deny_unknown_fields)]
pub struct FilterParams {
    /// The stages' order (default `plane_first`; `paper` is the paper's). Written out
    /// (results' metadata) only when not the default, so that the records of runs made
    /// before it existed, all in the paper's order or under `selection = "paper"`, stay
    /// byte for byte what they were.
    #[serde(skip_serializing_if = "FilterOrder::is_plane_first")]
    pub order: FilterOrder,
    /// Range gate around the camera (stage 1).
    pub distance: DistanceFilterParams,
    /// Voxel-grid down-sampling (stage 2).
    pub voxel: VoxelGridParams,
    /// RANSAC table fit, support test and removal (stages 3–4).
    pub plane: PlaneParams,
    /// Euclidean clustering and choice of the object (stage 5).
    pub cluster: ClusterParams,
}

/// What [`filter_scene`] found. All points in the world frame, metres.
#[derive(Debug, Clone, PartialEq)]
pub struct FilterOutput {
    /// The object's points: the chosen cluster of `remaining`, in order.
    /// Empty when no cluster has `min_points` points.
    pub object: Vec<Point3>,
    /// The object's support (the table): of the removed planes, the one
    /// nearest the chosen cluster's centroid (the first removed when no
    /// cluster was chosen); `None` when no plane was removed.
    pub plane: Option<PlaneFit>,
    /// Every plane removed, in order (of at most `PlaneParams::max_planes`
    /// tried): usually just the table; a wall behind it can come first.
    pub removed_planes: Vec<PlaneFit>,
    /// Dominant planes found but kept because they failed the support test
    /// ([`is_support_plane`]: points lie right behind them, so they are a
    /// face of an object), in order.
    pub rejected_planes: Vec<PlaneFit>,
    /// The down-sampled points left after the plane removal; `clusters`
    /// index into it.
    pub remaining: Vec<Point3>,
    /// Clusters of `remaining`, largest first.
    pub clusters: Vec<Cluster>,
    /// Index into `clusters` of the object.
    pub chosen_cluster: Option<usize>,
    /// Points the range gate kept (finite ones within range).
    pub num_in_range: usize,
    /// Points the planes were searched on: the voxels ([`FilterOrder::Paper`]) or the
    /// sample ([`FilterOrder::PlaneFirst`]); the planes' `num_inliers` are among them.
    pub num_plane_search_points: usize,
    /// One report per stage, in the order run: `distance_filter`, `voxel_grid`,
    /// `ransac_plane`, `plane_removal`, `clustering` ([`FilterOrder::Paper`]), or
    /// `distance_filter`, `ransac_plane`, `plane_removal`, `voxel_grid`, `clustering`
    /// ([`FilterOrder::PlaneFirst`]; the plane counts are then of the plane search's
    /// sample, and `plane_removal` counts the raw points kept).
    pub stages: Vec<StageReport>,
}

/// Paper step 1: isolates the object in a world-frame scene cloud.
///
/// `camera_in_world` is the sensor's optical centre and `view_axis_in_world`
/// its optical axis (camera +Z, any length), both in the points' frame
/// (world), metres. Never panics; degenerate input gives an empty object.
/// The stages run in `params.order` ([`FilterOrder`]).
pub fn filter_scene(
    points_in_world: &[Point3],
    camera_in_world: &Point3,
    view_axis_in_world: &Vector3,
    up_in_world: Option<&Vector3>,
    params: &FilterParams,
) -> FilterOutput {
    let mut stages = Vec::with_capacity(5);
    let mut report = |name: &str, took: Duration, count: usize, detail: String| {
        stages.push(StageReport {
            name: name.to_owned(),
            millis: took.as_secs_f64() * 1e3,
            count,
            detail,
        });
    };
    // Stage 1, the box of the kept points (the voxel grid's anchor) and, in the
    // plane-first order, the plane search's sample, in one pass.
    let started = Instant::now();
    let keep = distance::in_range(camera_in_world, &params.distance);
    let voxel_m = params.voxel.voxel_size_m;
    // About one voxel per square of the RANSAC band's side (1 cm) on a surface.
    let share = (voxel_m / params.plane.distance_threshold_m)
        .powi(2)
        .min(1.0);
    let plane_first = params.order == FilterOrder::PlaneFirst
        && params.plane.enabled
        && params.plane.max_planes > 0;
    let fused = if plane_first {
        sample::gate_bounds_and_sample(
            points_in_world,
            camera_in_world,
            &params.distance,
            voxel_m,
            share,
        )
    } else {
        None
    };
    // `None`: the paper's order (also when the sample cannot be taken).
    let (num_near, bounds, sample) = match fused {
        Some(fused) => (fused.num_in_range, fused.bounds, Some(fused.sample)),
        None => {
            let (num_near, bounds) =
                distance::gate_and_bounds(points_in_world, camera_in_world, &params.distance);
            (num_near, bounds, None)
        }
    };
    let mut detail = format!(
        "kept {} of {} within {:.3}..{:.3} m",
        num_near,
        points_in_world.len(),
        params.distance.min_range_m,
        params.distance.max_range_m
    );
    if let Some(sample) = &sample {
        detail += &format!(
            "; {} for the plane search (one in {:.1} % of the voxels)",
            sample.len(),
            100.0 * share
        );
    }
    report("distance_filter", started.elapsed(), num_near, detail);

    let (search, remaining) = if let Some(sample) = sample {
        let started = Instant::now();
        let search = find_planes(&sample, camera_in_world, up_in_world, &params.plane);
        drop(sample);
        // On the sample, its own removals are part of the search.
        report(
            "ransac_plane",
            started.elapsed(),
            search.num_inliers(),
            search.detail.clone(),
        );

        // The removed planes' raw points go, in one more pass; the survivors are
        // voxelised on the grid of all the gated points.
        let started = Instant::now();
        let planes: Vec<(Plane, f64)> = search
            .removed_planes
            .iter()
            .map(|f| (f.plane, f.removal_margin_m(&params.plane)))
            .collect();
        let mut survivors = SURVIVORS.take();
        // Every point through the gate (so all finite): no second range test per point.
        let all = |_: &Point3| true;
        let survivor_bounds = if num_near == points_in_world.len() {
            plane::survivors_and_bounds(points_in_world, all, &planes, &mut survivors)
        } else {
            plane::survivors_and_bounds(points_in_world, keep, &planes, &mut survivors)
        };
        report(
            "plane_removal",
            started.elapsed(),
            survivors.len(),
            format!(
                "{} plane(s) removed, margin {}; kept {} of {} points",
                search.removed_planes.len(),
                describe_margins(&search.removed_planes, &params.plane),
                survivors.len(),
                num_near
            ),
        );
        let started = Instant::now();
        let anchored = match (bounds, survivor_bounds) {
            (Some((gate_lo, _)), Some((lo, hi))) => {
                Some((voxel::grid_anchor(&gate_lo, &lo, &params.voxel), hi))
            }
            _ => None,
        };
        let mut voxels = Vec::new();
        voxel::voxel_grid_where(
            &survivors,
            all,
            anchored,
            survivors.len(),
            &params.voxel,
            &mut voxels,
        );
        if survivors.capacity() <= MAX_RETAINED_VOXELS {
            SURVIVORS.set(survivors);
        }
        report(
            "voxel_grid",
            started.elapsed(),
            voxels.len(),
            format!("voxel {:.4} m", params.voxel.voxel_size_m),
        );
        (search, voxels)
    } else {
        // Stage 2: the voxel grid reads the kept points in place (no copy).
        let started = Instant::now();
        // The voxel centroids go to this thread's buffer of the last call: at
        // ~3.4 MB for a 200 000-point scene at 2 mm, fresh pages (page faults)
        // every call would cost more than the sort.
        let mut voxels = VOXELS.take();
        if num_near == points_in_world.len() {
            // All kept (and so all finite): skip the second range test.
            let all = |_: &Point3| true;
            voxel::voxel_grid_where(
                points_in_world,
                all,
                bounds,
                num_near,
                &params.voxel,
                &mut voxels,
            );
        } else {
            voxel::voxel_grid_where(
                points_in_world,
                keep,
                bounds,
                num_near,
                &params.voxel,
                &mut voxels,
            );
        }
        report(
            "voxel_grid",
            started.elapsed(),
            voxels.len(),
            format!("voxel {:.4} m", params.voxel.voxel_size_m),
        );
        let mut search = find_planes(&voxels, camera_in_world, up_in_world, &params.plane);
        // The voxel buffer goes back for the next call, unless it is what remains.
        let remaining = match search.remaining.take() {
            Some(rest) => {
                if voxels.capacity() <= MAX_RETAINED_VOXELS {
                    VOXELS.set(voxels);
                }
                rest
            }
            None => voxels,
        };
        report(
            "ransac_plane",
            search.fit_time,
            search.num_inliers(),
            search.detail.clone(),
        );
        report(
            "plane_removal",
            search.removal_time,
            remaining.len(),
            format!(
                "{} plane(s) removed, margin {}",
                search.removed_planes.len(),
                describe_margins(&search.removed_planes, &params.plane)
            ),
        );
        (search, remaining)
    };
    let PlaneSearch {
        num_points: num_plane_search_points,
        removed_planes,
        rejected_planes,
        ..
    } = search;

    let started = Instant::now();
    let clusters = euclidean_clusters(&remaining, &params.cluster);
    let chosen_cluster = select_object(
        &clusters,
        camera_in_world,
        view_axis_in_world,
        params.cluster.selection,
    );
    let object: Vec<Point3> = chosen_cluster
        .map(|c| clusters[c].indices.iter().map(|&i| remaining[i]).collect())
        .unwrap_or_default();
    let detail = match chosen_cluster {
        Some(c) => {
            let p = clusters[c].centroid;
            format!(
                "clusters={} chosen=#{c} n={} centroid=({:.3},{:.3},{:.3})",
                clusters.len(),
                clusters[c].len(),
                p.x,
                p.y,
                p.z
            )
        }
        None => format!("clusters={} chosen=none", clusters.len()),
    };
    report("clustering", started.elapsed(), object.len(), detail);

    // The object's support: the removed plane nearest its centroid.
    let plane = match chosen_cluster {
        Some(c) => removed_planes
            .iter()
            .min_by(|a, b| {
                let da = a.plane.signed_distance(&clusters[c].centroid).abs();
                let db = b.plane.signed_distance(&clusters[c].centroid).abs();
                da.total_cmp(&db)
            })
            .copied(),
        None => removed_planes.first().copied(),
    };
    FilterOutput {
        object,
        plane,
        removed_planes,
        rejected_planes,
        remaining,
        clusters,
        chosen_cluster,
        num_in_range: num_near,
        num_plane_search_points,
        stages,
    }
}

/// What [`find_planes`] found among the points it searched.
struct PlaneSearch {
    /// Points searched.
    num_points: usize,
    removed_planes: Vec<PlaneFit>,
    rejected_planes: Vec<PlaneFit>,
    /// The searched points left after the removals, in order; `None` when no
    /// plane was removed (all of them).
    remaining: Option<Vec<Point3>>,
    /// One line per plane tried (`describe_plane`), or why none was.
    detail: String,
    fit_time: Duration,
    removal_time: Duration,
}

impl PlaneSearch {
    /// Inliers of the removed planes, in all.
    fn num_inliers(&self) -> usize {
        self.removed_planes.iter().map(|f| f.num_inliers).sum()
    }
}

/// Stages 3–4, repeated (both orders; on the voxels or on the plane-first sample):
/// up to `max_planes` dominant planes are tried in turn. A support is removed (a wall
/// behind the table can come first); a plane that fails the support or level test (an
/// object's face, a bookshelf front) stays but its inliers are left out of the next
/// fits, so that the table can still be found after it. Every plane must hold
/// `min_inlier_fraction` of all of `points`, not only of those left: a face of an
/// object never qualifies.
fn find_planes(
    points: &[Point3],
    camera_in_world: &Point3,
    up_in_world: Option<&Vector3>,
    params: &PlaneParams,
) -> PlaneSearch {
    let total = points.len();
    // None: all of `points` (no plane removed yet).
    let mut removed: Option<Vec<Point3>> = None;
    let mut candidates: Option<Vec<Point3>> = None; // None: all of `remaining`, below
    let mut removed_planes: Vec<PlaneFit> = Vec::new();
    let mut rejected_planes: Vec<PlaneFit> = Vec::new();
    let (mut fit_time, mut removal_time) = (Duration::ZERO, Duration::ZERO);
    let mut fit_details = Vec::new();
    let max_planes = if params.enabled { params.max_planes } else { 0 };
    let min_inliers = params.min_inlier_fraction * total as f64;
    for _ in 0..max_planes {
        let started = Instant::now();
        let remaining = removed.as_deref().unwrap_or(points);
        let pool = candidates.as_deref().unwrap_or(remaining);
        if (pool.len() as f64) < min_inliers || pool.len() < 3 {
            break;
        }
        let adjusted = PlaneParams {
            min_inlier_fraction: min_inliers / pool.len() as f64,
            ..params.clone()
        };
        // The support test and the removal's survivors in one pass, folded
        // into the fit's last pass when the fit sees all remaining points.
        let fitted = if candidates.is_none() {
            plane::fit_with_support(pool, camera_in_world, &adjusted, params)
        } else {
            fit_dominant_plane(pool, camera_in_world, &adjusted).map(|fit| {
                let (support, rest) = plane::support_and_rest(remaining, &fit, params);
                (fit, support, rest)
            })
        };
        let Some((fit, support, rest)) = fitted else {
            fit_time += started.elapsed();
            break;
        };
        let level = plane::is_level(&fit.plane, up_in_world, params);
        if !(support && level) {
            let threshold = params.distance_threshold_m;
            let rest: Vec<Point3> = pool
                .iter()
                .filter(|p| fit.plane.signed_distance(p).abs() > threshold)
                .copied()
                .collect();
            candidates = Some(rest);
            let why = if level {
                "kept: points right behind it"
            } else {
                "kept: too steep for a table"
            };
            fit_details.push(describe_plane(&fit, total, why));
            rejected_planes.push(fit);
            fit_time += started.elapsed();
            continue;
        }
        fit_time += started.elapsed();
        fit_details.push(describe_plane(&fit, total, "removed"));
        let started = Instant::now();
        let margin = fit.removal_margin_m(params);
        removed = Some(rest);
        candidates = candidates.map(|c| remove_plane(&c, &fit.plane, margin));
        removal_time += started.elapsed();
        removed_planes.push(fit);
    }
    let detail = if !params.enabled {
        "disabled".to_owned()
    } else if fit_details.is_empty() {
        "no plane with enough inliers".to_owned()
    } else {
        fit_details.join("; ")
    };
    PlaneSearch {
        num_points: total,
        removed_planes,
        rejected_planes,
        remaining: removed,
        detail,
        fit_time,
        removal_time,
    }
}

/// The removed planes' margins, for a stage's detail.
fn describe_margins(removed_planes: &[PlaneFit], params: &PlaneParams) -> String {
    if removed_planes.is_empty() {
        return "-".to_owned();
    }
    removed_planes
        .iter()
        .map(|f| format!("{:.4} m (rms {:.4} m)", f.removal_margin_m(params), f.rms_m))
        .collect::<Vec<_>>()
        .join(", ")
}

fn describe_plane(fit: &PlaneFit, num_points: usize, verdict: &str) -> String {
    let n = fit.plane.normal;
    let share = 100.0 * fit.num_inliers as f64 / num_points.max(1) as f64;
    format!(
        "plane n=({:.3},{:.3},{:.3}) d={:.3} inliers={share:.0}% ({verdict})",
        n.x, n.y, n.z, fit.plane.offset_m
    )
}

#[cfg(test)]
pub(crate) mod test_support;

#[cfg(test)]
mod tests;
