//! The runner: for each (object, viewpoint) a seeded scan → plan → physics trial.
//!
//! Each trial is a pure function of the experiment and its indices: its seed is
//! [`trial_seed`]`(base seed, object index, viewpoint index)`, from which the camera position
//! ([`viewpoint_for`]) and the sensor noise are drawn. Trials run under rayon and are sorted by
//! (object, viewpoint, friction) afterwards, so the records (and the CSV) do not depend on the
//! thread count. Only [`TrialTiming`] is wall time.

use std::time::Instant;

use rayon::prelude::*;

use crate::cloud::Cloud;
use crate::geom::{Isometry3, Point3};
use crate::objects::ObjectModel;
use crate::planner::{Grasp, PlannerParams};
use crate::sensor::{
    DepthCamera, DualRig, HeadCameraParams, Intrinsics, NoiseModel, RayScene, Scene, SingleRig,
    ViewpointParams, random_viewpoints,
};
use crate::sim::{Gripper, TrialOutcome, TrialParams, run_trial};

use super::{Experiment, ExperimentError, RigKind, ViewpointSampler};

/// SplitMix64 finaliser (Steele, Lea & Flood 2014), a bijective 64-bit mixer.
fn mix64(mut z: u64) -> u64 {
    z = z.wrapping_add(0x9e37_79b9_7f4a_7c15);
    z = (z ^ (z >> 30)).wrapping_mul(0xbf58_476d_1ce4_e5b9);
    z = (z ^ (z >> 27)).wrapping_mul(0x94d0_49bb_1331_11eb);
    z ^ (z >> 31)
}

/// The seed of trial (`object_index`, `viewpoint`) under `base_seed`: a SplitMix64 hash of
/// the three, so trials are independent of each other and of the run order.
pub fn trial_seed(base_seed: u64, object_index: usize, viewpoint: usize) -> u64 {
    mix64(mix64(mix64(base_seed) ^ object_index as u64) ^ viewpoint as u64)
}

/// The noise seed of a scan, derived from its trial seed (the viewpoint uses the seed itself).
fn noise_seed(seed: u64) -> u64 {
    mix64(seed ^ 0x6e6f_6973_655f_7365)
}

/// The point cameras look at: the centre of the object's bounding box, world frame (the
/// object stands at the origin, `world_from_body` = identity), metres.
pub fn look_target(object: &ObjectModel) -> Point3 {
    let (lo, hi) = object.bounding_box();
    nalgebra::center(&lo, &hi)
}

/// The camera position of trial `seed` around `target`: one draw of
/// [`random_viewpoints`] (azimuth uniform in [0, 2π), elevation and distance uniform in the
/// sampler's ranges), world frame, metres.
///
/// # Errors
/// [`ExperimentError::Sensor`] when the sampler's ranges are invalid.
pub fn viewpoint_for(
    seed: u64,
    target: Point3,
    sampler: &ViewpointSampler,
) -> Result<Point3, ExperimentError> {
    let params = ViewpointParams {
        target_in_world: target,
        min_distance_m: sampler.min_distance_m,
        max_distance_m: sampler.max_distance_m,
        min_elevation_rad: sampler.min_elevation_rad,
        max_elevation_rad: sampler.max_elevation_rad,
    };
    let eye = random_viewpoints(seed, 1, &params)
        .map_err(|source| ExperimentError::Sensor {
            object: String::new(),
            viewpoint: 0,
            source,
        })?
        .pop()
        .expect("random_viewpoints returns n = 1 points");
    Ok(eye)
}

/// The default viewpoint sampler of the `grasp` command and the experiment files
/// (0.5–0.8 m, 20–60° elevation).
pub fn default_sampler() -> ViewpointSampler {
    let d = ViewpointParams::default();
    ViewpointSampler {
        min_distance_m: d.min_distance_m,
        max_distance_m: d.max_distance_m,
        min_elevation_rad: d.min_elevation_rad,
        max_elevation_rad: d.max_elevation_rad,
    }
}

/// What one scan and plan gave.
#[derive(Debug, Clone, PartialEq)]
pub struct ScanPlan {
    /// The (hand) camera's optical centre, world frame, metres.
    pub camera_in_world: Point3,
    /// The grasp (world frame, possibly `no_grasp`).
    pub grasp: Grasp,
    /// Points the sensor returned (all cameras), count.
    pub scanned_points: usize,
    /// Wall time of the render(s), milliseconds.
    pub scan_ms: f64,
    /// Wall time of the plan (filtering included), milliseconds.
    pub plan_ms: f64,
}

/// Scans `scene` (built from the object at the origin) from a camera at `eye` looking at
/// `target` with `rig`, then plans on the cloud.
///
/// Single rig: one camera at `eye`, its camera-frame cloud. Dual rig (paper Sec. V): the
/// default head camera plus a hand camera at `eye`, their clouds fused in the world frame.
///
/// # Errors
/// [`ExperimentError::Sensor`] or [`ExperimentError::Plan`] (bad input, never "no grasp").
#[allow(clippy::too_many_arguments)]
pub fn scan_and_plan(
    scene: &RayScene,
    object_name: &str,
    viewpoint: usize,
    eye: Point3,
    target: Point3,
    rig: RigKind,
    noise: &NoiseModel,
    seed: u64,
    planner: &PlannerParams,
) -> Result<ScanPlan, ExperimentError> {
    let sensor_err = |source| ExperimentError::Sensor {
        object: object_name.to_string(),
        viewpoint,
        source,
    };
    let t = Instant::now();
    let (cloud, scanned_points) = match rig {
        RigKind::Single => {
            let camera =
                DepthCamera::look_at(eye, target, Intrinsics::default()).map_err(sensor_err)?;
            let cloud = SingleRig { camera }
                .scan(scene, noise, noise_seed(seed))
                .map_err(sensor_err)?;
            let n = cloud.len();
            (cloud, n)
        }
        RigKind::Dual => {
            let rig = DualRig::looking_at(
                &HeadCameraParams::default(),
                eye,
                target,
                Intrinsics::default(),
            )
            .map_err(sensor_err)?;
            let scan = rig
                .scan(scene, noise, noise_seed(seed))
                .map_err(sensor_err)?;
            let n = scan.fused_in_world.len();
            (scan.fused_in_world, n)
        }
    };
    let scan_ms = t.elapsed().as_secs_f64() * 1e3;
    let t = Instant::now();
    let grasp = plan_cloud(&cloud, planner).map_err(|source| ExperimentError::Plan {
        object: object_name.to_string(),
        viewpoint,
        source,
    })?;
    let plan_ms = t.elapsed().as_secs_f64() * 1e3;
    Ok(ScanPlan {
        camera_in_world: cloud.camera_in_world(),
        grasp,
        scanned_points,
        scan_ms,
        plan_ms,
    })
}

/// Scene → plan on one cloud: [`crate::planner::plan`] (step 1 filtering, step 2 to the
/// world frame, steps 3–7).
fn plan_cloud(cloud: &Cloud, params: &PlannerParams) -> Result<Grasp, crate::planner::PlanError> {
    Ok(crate::planner::plan(cloud, params)?.grasp)
}

/// Wall times of one trial, milliseconds (not deterministic; kept out of `trials.csv`).
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct TrialTiming {
    /// Rendering.
    pub scan_ms: f64,
    /// Planning, filtering included.
    pub plan_ms: f64,
    /// The physics trial.
    pub trial_ms: f64,
}

/// One executed (or refused) trial.
#[derive(Debug, Clone, PartialEq)]
pub struct TrialRecord {
    /// Index of the object in [`Experiment::objects`].
    pub object_index: usize,
    /// Object name.
    pub object: String,
    /// Viewpoint index, 0-based.
    pub viewpoint: usize,
    /// Index into [`Experiment::frictions`].
    pub friction_index: usize,
    /// The friction between fingers and object in this trial: the sweep value, else the
    /// object's own (the finger pads' is higher, `Min` rule), unitless.
    pub friction: f64,
    /// Whether `friction` is a sweep value (`friction_override`).
    pub friction_swept: bool,
    /// The trial's seed ([`trial_seed`]).
    pub seed: u64,
    /// Camera position, world frame, metres.
    pub camera_in_world: [f64; 3],
    /// Points the sensor returned.
    pub scanned_points: usize,
    /// The planned grasp (world frame; `no_grasp` with its failure reason).
    pub grasp: Grasp,
    /// What physics made of it (`refused` for a `no_grasp`).
    pub outcome: TrialOutcome,
    /// Wall times.
    pub timing: TrialTiming,
}

/// Everything an experiment run produced, sorted by (object, viewpoint, friction).
#[derive(Debug, Clone, PartialEq)]
pub struct ExperimentResults {
    /// Object names, by object index.
    pub object_names: Vec<String>,
    /// The gripper used (its URDF name).
    pub gripper_name: String,
    /// The planner parameters used (gripper fields from the URDF).
    pub planner: PlannerParams,
    /// One record per (object, viewpoint, friction).
    pub records: Vec<TrialRecord>,
    /// Wall time of the whole run, seconds.
    pub wall_s: f64,
}

/// Runs the experiment on the current rayon pool (install a pool to choose the thread
/// count): loads the objects and the gripper, then every (object, viewpoint) scan → plan →
/// one trial per friction. The planner's gripper range and pad height come from
/// [`Gripper::planner_params`].
///
/// # Errors
/// The first [`ExperimentError`] in (object, viewpoint) order: an object or gripper that
/// does not load, a sensor or planner input error, or a simulation error (NaN). A grasp
/// that fails is a record, not an error.
pub fn run_experiment(exp: &Experiment) -> Result<ExperimentResults, ExperimentError> {
    let start = Instant::now();
    let gripper = Gripper::from_urdf(&exp.gripper_urdf)?;
    let planner = gripper.planner_params();
    let objects: Vec<ObjectModel> = exp
        .objects
        .iter()
        .map(|f| crate::objects::load_object(f))
        .collect::<Result<_, _>>()?;
    let scenes: Vec<RayScene> = objects
        .iter()
        .map(|o| {
            RayScene::new(&Scene::table_and_object(o.clone())).map_err(|source| {
                ExperimentError::Sensor {
                    object: o.name.clone(),
                    viewpoint: 0,
                    source,
                }
            })
        })
        .collect::<Result<_, _>>()?;
    let noise = if exp.noise {
        NoiseModel::kinect()
    } else {
        NoiseModel::None
    };
    let jobs: Vec<(usize, usize)> = (0..objects.len())
        .flat_map(|o| (0..exp.viewpoints_per_object).map(move |v| (o, v)))
        .collect();
    let results: Vec<Result<Vec<TrialRecord>, ExperimentError>> = jobs
        .par_iter()
        .map(|&(o, v)| {
            run_scan(
                exp,
                o,
                v,
                &objects[o],
                &scenes[o],
                &noise,
                &gripper,
                &planner,
            )
        })
        .collect();
    let mut records = Vec::with_capacity(jobs.len() * exp.frictions.len());
    for r in results {
        records.extend(r?);
    }
    records.sort_by_key(|r| (r.object_index, r.viewpoint, r.friction_index));
    Ok(ExperimentResults {
        object_names: objects.iter().map(|o| o.name.clone()).collect(),
        gripper_name: gripper.name.clone(),
        planner,
        records,
        wall_s: start.elapsed().as_secs_f64(),
    })
}

/// [`run_experiment`] on a rayon pool of `threads` workers (`None`: rayon's default, one per
/// core). The results do not depend on the count.
///
/// # Errors
/// [`ExperimentError::Threads`] if the pool cannot start, else as [`run_experiment`].
pub fn run_experiment_on(
    exp: &Experiment,
    threads: Option<usize>,
) -> Result<ExperimentResults, ExperimentError> {
    let mut pool = rayon::ThreadPoolBuilder::new();
    if let Some(n) = threads {
        if n == 0 {
            return Err(ExperimentError::Threads(
                "the thread count must be at least 1".into(),
            ));
        }
        pool = pool.num_threads(n);
    }
    let pool = pool
        .build()
        .map_err(|e| ExperimentError::Threads(e.to_string()))?;
    pool.install(|| run_experiment(exp))
}

#[allow(clippy::too_many_arguments)]
fn run_scan(
    exp: &Experiment,
    object_index: usize,
    viewpoint: usize,
    object: &ObjectModel,
    scene: &RayScene,
    noise: &NoiseModel,
    gripper: &Gripper,
    planner: &PlannerParams,
) -> Result<Vec<TrialRecord>, ExperimentError> {
    let seed = trial_seed(exp.seed, object_index, viewpoint);
    let target = look_target(object);
    let eye = viewpoint_for(seed, target, &exp.viewpoints)?;
    let sp = scan_and_plan(
        scene,
        &object.name,
        viewpoint,
        eye,
        target,
        exp.rig,
        noise,
        seed,
        planner,
    )?;
    exp.frictions
        .iter()
        .enumerate()
        .map(|(fi, friction)| {
            let params = TrialParams {
                friction_override: *friction,
                ..exp.trial.clone()
            };
            let (outcome, trial_ms) =
                execute(object, &sp.grasp, gripper, &params).map_err(|source| {
                    ExperimentError::Sim {
                        object: object.name.clone(),
                        viewpoint,
                        source,
                    }
                })?;
            Ok(TrialRecord {
                object_index,
                object: object.name.clone(),
                viewpoint,
                friction_index: fi,
                friction: friction.unwrap_or(object.friction),
                friction_swept: friction.is_some(),
                seed,
                camera_in_world: sp.camera_in_world.coords.into(),
                scanned_points: sp.scanned_points,
                grasp: sp.grasp.clone(),
                outcome,
                timing: TrialTiming {
                    scan_ms: sp.scan_ms,
                    plan_ms: sp.plan_ms,
                    trial_ms,
                },
            })
        })
        .collect()
}

/// Runs the physics trial of `grasp` on `object` standing at the origin; returns the outcome
/// and the wall time in milliseconds.
fn execute(
    object: &ObjectModel,
    grasp: &Grasp,
    gripper: &Gripper,
    params: &TrialParams,
) -> Result<(TrialOutcome, f64), crate::sim::SimError> {
    let t = Instant::now();
    let out = run_trial(object, &Isometry3::identity(), grasp, gripper, params)?;
    Ok((out, t.elapsed().as_secs_f64() * 1e3))
}

/// One `pcagrasp grasp` trial: scan `object` (standing at the origin) from `eye` (or, when
/// `None`, from the seeded viewpoint [`viewpoint_for`]`(trial_seed(seed, 0, index))` of the
/// default sampler), plan with the gripper's planner parameters, execute.
///
/// # Errors
/// As [`run_experiment`].
#[allow(clippy::too_many_arguments)]
pub fn grasp_trial(
    object: &ObjectModel,
    eye: Option<Point3>,
    rig: RigKind,
    noise: &NoiseModel,
    seed: u64,
    index: usize,
    gripper: &Gripper,
    params: &TrialParams,
) -> Result<TrialRecord, ExperimentError> {
    let scene = RayScene::new(&Scene::table_and_object(object.clone())).map_err(|source| {
        ExperimentError::Sensor {
            object: object.name.clone(),
            viewpoint: index,
            source,
        }
    })?;
    let planner = gripper.planner_params();
    let trial_seed = trial_seed(seed, 0, index);
    let target = look_target(object);
    let eye = match eye {
        Some(e) => e,
        None => viewpoint_for(trial_seed, target, &default_sampler())?,
    };
    let sp = scan_and_plan(
        &scene,
        &object.name,
        index,
        eye,
        target,
        rig,
        noise,
        trial_seed,
        &planner,
    )?;
    let (outcome, trial_ms) =
        execute(object, &sp.grasp, gripper, params).map_err(|source| ExperimentError::Sim {
            object: object.name.clone(),
            viewpoint: index,
            source,
        })?;
    Ok(TrialRecord {
        object_index: 0,
        object: object.name.clone(),
        viewpoint: index,
        friction_index: 0,
        friction: params.friction_override.unwrap_or(object.friction),
        friction_swept: params.friction_override.is_some(),
        seed: trial_seed,
        camera_in_world: sp.camera_in_world.coords.into(),
        scanned_points: sp.scanned_points,
        grasp: sp.grasp,
        outcome,
        timing: TrialTiming {
            scan_ms: sp.scan_ms,
            plan_ms: sp.plan_ms,
            trial_ms,
        },
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn trial_seeds_differ_and_repeat() {
        let mut seen = std::collections::HashSet::new();
        for o in 0..20 {
            for v in 0..20 {
                assert!(seen.insert(trial_seed(42, o, v)), "collision at ({o}, {v})");
                assert_eq!(trial_seed(42, o, v), trial_seed(42, o, v));
            }
        }
        assert_ne!(trial_seed(42, 0, 1), trial_seed(42, 1, 0));
        assert_ne!(trial_seed(42, 0, 0), trial_seed(43, 0, 0));
    }

    #[test]
    fn viewpoints_lie_in_the_sampler_ranges() {
        let s = default_sampler();
        let target = Point3::new(0.0, 0.0, 0.1);
        for v in 0..50 {
            let eye = viewpoint_for(trial_seed(1, 0, v), target, &s).expect("valid sampler");
            let d = (eye - target).norm();
            assert!(d >= s.min_distance_m - 1e-12 && d <= s.max_distance_m + 1e-12);
            let el = ((eye.z - target.z) / d).asin();
            assert!(el >= s.min_elevation_rad - 1e-9 && el <= s.max_elevation_rad + 1e-9);
        }
    }
}
