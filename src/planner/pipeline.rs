//! The whole single-view pipeline on a sensor cloud: step 1 filtering
//! ([`crate::cloud::filter`]), step 2 (to the world frame) and steps 3–7
//! ([`plan_object`](super::plan_object)).

use std::time::Instant;

use super::error::PlanError;
use super::grasp::{ClusterJson, FailureReason, PlaneJson};
use super::params::PlannerParams;
use super::steps::{check_camera, check_points, check_up, plan_checked};
use super::trace::PlanOutcome;
use super::viewpoint_change::next_viewpoint;
use crate::cloud::filter::{FilterOutput, filter_scene};
use crate::cloud::{Cloud, UpSource};
use crate::geom::{Point3, Vector3};
use crate::report::millis_since;

/// Plan a grasp on a single-view cloud (paper Sec. II.B, steps 1–7).
///
/// The cloud's points go to the world frame with its `world_from_camera`
/// (step 2; identity when unknown), are filtered (step 1: range gate, voxel
/// grid, RANSAC table removal, object cluster) and the chosen object is
/// planned on. "Up", which fixes the principal axis's sign, is the removed
/// support plane's normal (it points to the camera's side) when a table was
/// found, else [`Cloud::up_in_world`] (world +Z, the camera's −Y for a
/// cloud of unknown pose, or as given by `--up`); the JSON's `up` and
/// `up_source` say which. The level test of the table uses the cloud's up. Deviation from scene.md's "world +Z": for a real
/// scan of unknown pose the table is the better witness of up, and it moves
/// with the scene, so a rigid motion of the whole input moves the grasp
/// with it. The two agree whenever the world's Z is up and the table level.
///
/// The grasp's `millis` covers filtering and planning; `stages` lists the
/// filter stages then the planner's; `points` counts the object's points;
/// the extra fields `cluster` and `support_plane` say what was isolated.
/// When step 1 leaves no object, the failure says why: `too_near_camera`
/// when every point lies within the range gate's minimum (an object-only
/// cloud in its own frame read with no pose: pass `--camera`), else
/// `empty_cloud` with the stage that emptied it in `detail`. A `no_grasp`
/// after steps 5–7 carries `next_view`, the viewpoint change of Sec. II.C
/// ([`next_viewpoint`] with [`PlannerParams::viewpoint`]).
///
/// ```
/// use pcagrasp::cloud::Cloud;
/// use pcagrasp::cloud::synthetic::{bottle_profile, revolved_view, table_patch};
/// use pcagrasp::geom::{Isometry3, Point3, Vector3};
/// use pcagrasp::planner::{GraspStatus, PlannerParams, plan};
///
/// let camera = Point3::new(0.6, 0.1, 0.35);
/// let mut points = revolved_view(&bottle_profile(), &camera, 0.003, 0.0005, 1);
/// points.extend(table_patch(0.6, 0.004, 0.0005, 2));
/// let world_from_camera = Isometry3::face_towards(&camera, &Point3::new(0.0, 0.0, 0.1), &-Vector3::z());
/// let cloud = Cloud::in_world(points, world_from_camera);
/// let out = plan(&cloud, &PlannerParams::default())?;
/// assert_eq!(out.grasp.status, GraspStatus::Ok);
/// assert!(out.grasp.position.unwrap()[2] > 0.01); // off the table
/// # Ok::<(), pcagrasp::planner::PlanError>(())
/// ```
pub fn plan(cloud: &Cloud, params: &PlannerParams) -> Result<PlanOutcome, PlanError> {
    let start = Instant::now();
    // The input is checked here, once; the filters keep only finite points
    // and the steps after them check nothing again. The errors come in the
    // order: parameters, a non-finite point, the camera, up.
    params.validate()?;
    let world_from_camera = cloud.world_from_camera_or_identity();
    let camera_ok = check_camera(&world_from_camera.translation.vector);
    let up_ok = check_up(&cloud.up_in_world);
    if camera_ok.is_err() || up_ok.is_err() {
        check_points(&cloud.points)?;
        camera_ok?;
        up_ok?;
    }
    // Step 2; a world-frame cloud is used in place, not copied.
    let points_in_world = cloud.world_points();
    let camera_in_world = cloud.camera_in_world();
    let view_axis_in_world = world_from_camera * Vector3::z();
    let filtered = filter_scene(
        &points_in_world,
        &camera_in_world,
        &view_axis_in_world,
        Some(&cloud.up_in_world),
        &params.filter_params(),
    );
    // The range gate keeps finite points only: when it kept them all, no
    // point is non-finite, and the 200 000 points need no second read.
    if filtered.num_in_range < cloud.points.len() {
        check_points(&cloud.points)?;
    }
    let (up_in_world, up_source) = match &filtered.plane {
        Some(fit) => (fit.plane.normal, UpSource::SupportPlane),
        None => (cloud.up_in_world, cloud.up_source),
    };
    check_up(&up_in_world)?;
    let up_known = up_source != UpSource::CameraMinusY;
    let mut outcome = plan_checked(
        &filtered.object,
        &camera_in_world,
        &up_in_world,
        up_known,
        filtered.plane.as_ref().map(|fit| &fit.plane),
        params,
        start,
    );
    if filtered.object.is_empty() {
        let (reason, detail) =
            empty_object_detail(&points_in_world, &camera_in_world, &filtered, params);
        outcome.grasp.failure = Some(reason);
        outcome.grasp.detail = Some(detail.clone());
        outcome.trace.failure = Some(reason);
        outcome.trace.failure_detail = Some(detail);
    }
    outcome.grasp.up_source = Some(up_source);
    let grasp = &mut outcome.grasp;
    let mut stages = filtered.stages.clone();
    stages.append(&mut grasp.stages);
    grasp.stages = stages;
    grasp.cluster = cluster_json(&filtered);
    grasp.support_plane = filtered.plane.as_ref().map(|fit| PlaneJson {
        normal: fit.plane.normal.into(),
        offset: fit.plane.offset_m,
    });
    outcome.filter = Some(filtered);
    // Paper Sec. II.C: where to look next when this view gave no grasp.
    let change = next_viewpoint(&outcome, params);
    outcome.grasp.next_view = change.ok().map(|c| c.next_view());
    outcome.grasp.millis = millis_since(start);
    Ok(outcome)
}

fn cluster_json(filtered: &FilterOutput) -> Option<ClusterJson> {
    let index = filtered.chosen_cluster?;
    let cluster = filtered.clusters.get(index)?;
    Some(ClusterJson {
        index,
        num_clusters: filtered.clusters.len(),
        points: cluster.len(),
        centroid: cluster.centroid.coords.into(),
        min: cluster.min.coords.into(),
        max: cluster.max.coords.into(),
    })
}

/// Why step 1 left no object: the failure and its `detail` sentence.
fn empty_object_detail(
    points_in_world: &[Point3],
    camera_in_world: &Point3,
    filtered: &FilterOutput,
    params: &PlannerParams,
) -> (FailureReason, String) {
    let gate = &params.filter.distance;
    let c = camera_in_world;
    if points_in_world.is_empty() {
        return (
            FailureReason::EmptyCloud,
            "The cloud has no finite point.".to_owned(),
        );
    }
    let min_sq = gate.min_range_m.max(0.0).powi(2);
    let num_near = points_in_world
        .iter()
        .filter(|p| (*p - c).norm_squared() < min_sq)
        .count();
    if num_near == points_in_world.len() {
        let detail = format!(
            "All {} points lie within {} m of the camera at ({:.3}, {:.3}, {:.3}) m (the range \
             gate's minimum): this is an object-only cloud in its own frame read with no camera \
             pose; pass --camera X,Y,Z, the sensor position in the cloud's frame (and --up X,Y,Z \
             if its up is not +Z).",
            points_in_world.len(),
            gate.min_range_m,
            c.x,
            c.y,
            c.z
        );
        return (FailureReason::TooNearCamera, detail);
    }
    let kept = filtered.stages.first().map(|s| s.count).unwrap_or_default();
    let detail = if kept == 0 {
        format!(
            "None of the {} points lies within {}..{} m of the camera at ({:.3}, {:.3}, {:.3}) m \
             (the range gate); pass --camera X,Y,Z, or widen --param filter.distance.max_range_m.",
            points_in_world.len(),
            gate.min_range_m,
            gate.max_range_m,
            c.x,
            c.y,
            c.z
        )
    } else if filtered.remaining.is_empty() {
        format!(
            "Of the {kept} points the range gate kept, the support plane removal took every one: \
             the cloud is only a table or floor; nothing stands on it."
        )
    } else {
        format!(
            "After the support plane removal {} points remained, but no cluster of at least {} \
             points (cluster tolerance {} m): the object is too sparse; use a finer voxel grid \
             (--param filter.voxel.voxel_size_m) or lower --param filter.cluster.min_points.",
            filtered.remaining.len(),
            params.filter.cluster.min_points,
            params.filter.cluster.tolerance_m
        )
    };
    (FailureReason::EmptyCloud, detail)
}
