//! The whole single-view pipeline on a sensor cloud: step 1 filtering
//! ([`crate::cloud::filter`]), step 2 (to the world frame) and steps 3–7
//! ([`plan_object`](super::plan_object)).

use std::borrow::Cow;
use std::time::Instant;

use super::error::PlanError;
use super::grasp::{ClusterJson, PlaneJson};
use super::params::PlannerParams;
use super::steps::{check_camera, check_points, check_up, plan_checked};
use super::trace::PlanOutcome;
use crate::cloud::filter::{FilterOutput, filter_scene};
use crate::cloud::{Cloud, CloudFrame};
use crate::geom::{Point3, Vector3};
use crate::report::millis_since;

/// Plan a grasp on a single-view cloud (paper Sec. II.B, steps 1–7).
///
/// The cloud's points go to the world frame with its `world_from_camera`
/// (step 2; identity when unknown), are filtered (step 1: range gate, voxel
/// grid, RANSAC table removal, object cluster) and the chosen object is
/// planned on. "Up", which fixes the principal axis's sign, is the removed
/// support plane's normal (it points to the camera's side) when a table was
/// found, else [`Cloud::up_in_world`] (world +Z, or the camera's −Y for a
/// cloud of unknown pose). Deviation from scene.md's "world +Z": for a real
/// scan of unknown pose the table is the better witness of up, and it moves
/// with the scene, so a rigid motion of the whole input moves the grasp
/// with it. The two agree whenever the world's Z is up and the table level.
///
/// The grasp's `millis` covers filtering and planning; `stages` lists the
/// filter stages then the planner's; `points` counts the object's points;
/// the extra fields `cluster` and `support_plane` say what was isolated.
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
    // and the steps after them check nothing again.
    params.validate()?;
    check_points(&cloud.points)?;
    let world_from_camera = cloud.world_from_camera_or_identity();
    check_camera(&world_from_camera.translation.vector)?;
    // Step 2; a world-frame cloud is used in place, not copied.
    let points_in_world: Cow<'_, [Point3]> = match cloud.frame {
        CloudFrame::World => Cow::Borrowed(&cloud.points),
        CloudFrame::Camera => Cow::Owned(cloud.points_in_world()),
    };
    let camera_in_world = cloud.camera_in_world();
    let view_axis_in_world = world_from_camera * Vector3::z();
    let filtered = filter_scene(
        &points_in_world,
        &camera_in_world,
        &view_axis_in_world,
        Some(&cloud.up_in_world()),
        &params.filter,
    );
    let up_in_world = match &filtered.plane {
        Some(fit) => fit.plane.normal,
        None => cloud.up_in_world(),
    };
    check_up(&up_in_world)?;
    let mut outcome = plan_checked(
        &filtered.object,
        &camera_in_world,
        &up_in_world,
        filtered.plane.as_ref().map(|fit| &fit.plane),
        params,
        start,
    );
    let grasp = &mut outcome.grasp;
    let mut stages = filtered.stages.clone();
    stages.append(&mut grasp.stages);
    grasp.stages = stages;
    grasp.cluster = cluster_json(&filtered);
    grasp.support_plane = filtered.plane.as_ref().map(|fit| PlaneJson {
        normal: fit.plane.normal.into(),
        offset: fit.plane.offset_m,
    });
    grasp.millis = millis_since(start);
    outcome.filter = Some(filtered);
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
