//! The runner: for each (object, viewpoint, rig) a seeded scan, planned once per selection,
//! each plan executed in physics once per friction.
//!
//! Each trial is a pure function of the experiment and its indices: its seed is
//! [`trial_seed`]`(base seed, object index, viewpoint index)`, from which the camera position
//! ([`viewpoint_for`]) and the sensor noise are drawn, so every arm (rig, selection) sees the
//! same objects, seeds and viewpoints, and the selections of one rig plan on the very same
//! cloud. Scans run under rayon and the records are sorted by (object, viewpoint, arm,
//! friction) afterwards, so the records (and the CSV) do not depend on the thread count.
//! Only [`TrialTiming`] is wall time.
//!
//! Scanning is the sensor's [`scan_object_in`] (the same as `pcagrasp scan`): the cameras
//! look at the object's bounding-box centre ([`look_target`]), the dual rig's head camera too.

use std::time::Instant;

use rayon::prelude::*;

use crate::geom::{Isometry3, Point3};
use crate::objects::ObjectModel;
use crate::planner::{Grasp, PlannerParams, Selection, VirtualViewParams, plan_dual};
use crate::report::millis_since;
use crate::sensor::{
    NoiseModel, ObjectScan, RayScene, RigKind, ScanParams, Scene, ViewpointSampler, look_target,
    random_viewpoints, scan_object_in, splitmix64_finalize,
};
use crate::sim::{Gripper, TrialOutcome, TrialParams, run_trial};

use super::closed_loop::{ClosedLoopParams, plan_with_viewpoint_changes};
use super::config::Experiment;
use super::error::ExperimentError;
use super::stats::{Z_95, wilson_interval};

/// One SplitMix64 step (Steele, Lea & Flood 2014): add the golden-ratio increment, then
/// the finaliser.
fn splitmix64(z: u64) -> u64 {
    splitmix64_finalize(z.wrapping_add(0x9e37_79b9_7f4a_7c15))
}

/// The seed of trial (`object_index`, `viewpoint`) under `base_seed`: a SplitMix64 hash of
/// the three, so trials are independent of each other and of the run order.
pub fn trial_seed(base_seed: u64, object_index: usize, viewpoint: usize) -> u64 {
    splitmix64(splitmix64(splitmix64(base_seed) ^ object_index as u64) ^ viewpoint as u64)
}

/// The noise seed of a scan, derived from its trial seed (the viewpoint uses the seed itself).
pub(super) fn noise_seed(seed: u64) -> u64 {
    splitmix64(seed ^ 0x6e6f_6973_655f_7365)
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
    let eye = random_viewpoints(seed, 1, target, sampler)
        .map_err(|source| ExperimentError::Sensor {
            object: String::new(),
            viewpoint: 0,
            source,
        })?
        .pop()
        .expect("random_viewpoints returns n = 1 points");
    Ok(eye)
}

/// One scan and plan of an object standing at the origin.
#[derive(Debug, Clone, Copy)]
pub struct ScanRequest<'a> {
    /// The object (its name goes into errors; cameras look at its bounding-box centre).
    pub object: &'a ObjectModel,
    /// The object's ray-casting scene (table and object), built once per object.
    pub scene: &'a RayScene,
    /// Viewpoint index, for errors.
    pub viewpoint: usize,
    /// The (hand) camera's position, world frame, metres.
    pub camera_in_world: Point3,
    /// Single eye-in-hand camera or head + hand (paper Sec. V).
    pub rig: RigKind,
    /// Depth noise.
    pub noise: NoiseModel,
    /// The trial seed; the sensor noise is drawn from a hash of it.
    pub seed: u64,
    /// The planner's parameters (gripper fields from the URDF).
    pub planner: &'a PlannerParams,
    /// The dual rig's virtual-viewpoint search (paper Sec. V.B); unused by the single rig.
    pub views: &'a VirtualViewParams,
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

/// Scans `req.scene` with the sensor's [`scan_object_in`] (camera at `req.camera_in_world`
/// looking at the object's bounding-box centre), then plans on the cloud with
/// [`crate::planner::plan`] (step 1 filtering, step 2 to the world frame, steps 3–7).
///
/// Single rig: one camera, its camera-frame cloud, planned by [`crate::planner::plan`]. Dual
/// rig (paper Sec. V): the head camera plus the hand camera, planned by
/// [`plan_dual`] (each cloud filtered, fused, virtual viewpoints, smallest ΔZ).
///
/// # Errors
/// [`ExperimentError::Sensor`] or [`ExperimentError::Plan`] (bad input, never "no grasp").
pub fn scan_and_plan(req: &ScanRequest<'_>) -> Result<ScanPlan, ExperimentError> {
    let (scan, scan_ms) = scan_view(req)?;
    plan_view(req, &scan, scan_ms, req.planner)
}

/// The scan half of [`scan_and_plan`]: the sensor's scan and its wall time, milliseconds.
fn scan_view(req: &ScanRequest<'_>) -> Result<(ObjectScan, f64), ExperimentError> {
    let t = Instant::now();
    let params = ScanParams {
        camera_in_world: Some(req.camera_in_world),
        rig: req.rig,
        noise: req.noise,
        seed: noise_seed(req.seed),
        ..ScanParams::default()
    };
    let scan = scan_object_in(req.scene, req.object, &params).map_err(|source| {
        ExperimentError::Sensor {
            object: req.object.name.clone(),
            viewpoint: req.viewpoint,
            source,
        }
    })?;
    Ok((scan, millis_since(t)))
}

/// The plan half of [`scan_and_plan`], with `planner` (the request's, or one arm's).
fn plan_view(
    req: &ScanRequest<'_>,
    scan: &ObjectScan,
    scan_ms: f64,
    planner: &PlannerParams,
) -> Result<ScanPlan, ExperimentError> {
    let name = || req.object.name.clone();
    let t = Instant::now();
    let planned = match scan {
        ObjectScan::Single(cloud) => crate::planner::plan(cloud, planner).map(|o| o.grasp),
        // Paper Sec. V: both clouds filtered, fused, searched from virtual viewpoints.
        ObjectScan::Dual(dual) => {
            plan_dual(&dual.head, &dual.hand, planner, req.views).map(|o| o.grasp)
        }
    };
    let grasp = planned.map_err(|source| ExperimentError::Plan {
        object: name(),
        viewpoint: req.viewpoint,
        source,
    })?;
    let cloud = scan.planning_cloud();
    let plan_ms = millis_since(t);
    Ok(ScanPlan {
        camera_in_world: cloud.camera_in_world(),
        grasp,
        scanned_points: cloud.len(),
        scan_ms,
        plan_ms,
    })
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
    /// Index into [`Experiment::arms`].
    pub arm_index: usize,
    /// The arm's camera rig.
    pub rig: RigKind,
    /// The arm's grasp selection.
    pub selection: Selection,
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
    /// One record per (object, viewpoint, arm, friction).
    pub records: Vec<TrialRecord>,
    /// Wall time of the whole run, seconds.
    pub wall_s: f64,
}

/// The ray-casting scene of `object` standing on the default table at the origin.
fn scene_of(object: &ObjectModel) -> Result<RayScene, ExperimentError> {
    RayScene::new(&Scene::table_and_object(object.clone())).map_err(|source| {
        ExperimentError::Sensor {
            object: object.name.clone(),
            viewpoint: 0,
            source,
        }
    })
}

/// Runs the experiment on the current rayon pool (install a pool to choose the thread
/// count): loads the objects and the gripper, then every (object, viewpoint, rig) scan →
/// one plan per selection → one trial per friction. The planner's gripper range and pad
/// height come from [`Gripper::planner_params`]; `planner` in the results is the first
/// arm's (the arms differ only in `selection`).
///
/// # Errors
/// The first [`ExperimentError`] in (object, viewpoint) order: an object or gripper that
/// does not load, a sensor or planner input error, or a simulation error (NaN). A grasp
/// that fails is a record, not an error.
pub fn run_experiment(exp: &Experiment) -> Result<ExperimentResults, ExperimentError> {
    let start = Instant::now();
    let gripper = Gripper::from_urdf(&exp.gripper_urdf)?;
    let planner = gripper.planner_params();
    let planners: Vec<PlannerParams> = exp
        .selections
        .iter()
        .map(|&selection| PlannerParams {
            selection,
            ..planner.clone()
        })
        .collect();
    let objects: Vec<ObjectModel> = exp
        .objects
        .iter()
        .map(|f| crate::objects::load_object(f))
        .collect::<Result<_, _>>()?;
    let scenes: Vec<RayScene> = objects.iter().map(scene_of).collect::<Result<_, _>>()?;
    let noise = if exp.noise {
        NoiseModel::kinect()
    } else {
        NoiseModel::None
    };
    let jobs: Vec<(usize, usize, usize)> = (0..objects.len())
        .flat_map(|o| {
            (0..exp.viewpoints_per_object)
                .flat_map(move |v| (0..exp.rigs.len()).map(move |r| (o, v, r)))
        })
        .collect();
    let progress = Progress::new(jobs.len() * exp.frictions.len());
    let results: Vec<Result<Vec<TrialRecord>, ExperimentError>> = jobs
        .par_iter()
        .map(|&(object_index, viewpoint, rig_index)| {
            let object = &objects[object_index];
            let seed = trial_seed(exp.seed, object_index, viewpoint);
            let rig = exp.rigs[rig_index];
            let req = ScanRequest {
                object,
                scene: &scenes[object_index],
                viewpoint,
                camera_in_world: viewpoint_for(seed, look_target(object), &exp.viewpoints)?,
                rig,
                noise,
                seed,
                planner: &planner,
                views: &VirtualViewParams::default(),
            };
            // One scan per (object, viewpoint, rig); every selection plans on it.
            let (scan, scan_ms) = scan_view(&req)?;
            let mut records = Vec::new();
            for (selection_index, arm_planner) in planners.iter().enumerate() {
                let sp = plan_view(&req, &scan, scan_ms, arm_planner)?;
                let trial = Trial {
                    object_index,
                    object,
                    viewpoint,
                    arm_index: rig_index * planners.len() + selection_index,
                    rig,
                    selection: arm_planner.selection,
                    seed,
                    scan: &sp,
                    gripper: &gripper,
                };
                for (friction_index, friction) in exp.frictions.iter().enumerate() {
                    let params = TrialParams {
                        friction_override: *friction,
                        ..exp.trial.clone()
                    };
                    records.push(trial.execute(friction_index, &params)?);
                    progress.inc();
                }
            }
            Ok(records)
        })
        .collect();
    progress.finish();
    let mut records = Vec::with_capacity(jobs.len() * planners.len() * exp.frictions.len());
    for r in results {
        records.extend(r?);
    }
    records.sort_by_key(|r| (r.object_index, r.viewpoint, r.arm_index, r.friction_index));
    Ok(ExperimentResults {
        object_names: objects.iter().map(|o| o.name.clone()).collect(),
        gripper_name: gripper.name.clone(),
        planner: planners.into_iter().next().unwrap_or(planner),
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

/// The terminal progress bar of an experiment (trials done, rate, ETA): drawn on stderr
/// only when stderr is a terminal, and only once the run has lasted a second; nothing in
/// a pipe, a file or a test.
struct Progress {
    bar: indicatif::ProgressBar,
    start: Instant,
    terminal: bool,
    shown: std::sync::atomic::AtomicBool,
}

impl Progress {
    fn new(num_trials: usize) -> Progress {
        use std::io::IsTerminal;
        let bar = indicatif::ProgressBar::with_draw_target(
            Some(num_trials as u64),
            indicatif::ProgressDrawTarget::hidden(),
        );
        bar.set_style(
            indicatif::ProgressStyle::with_template(
                "{bar:30} {pos}/{len} trials, {per_sec}, ETA {eta}",
            )
            .expect("a valid indicatif template"),
        );
        Progress {
            bar,
            start: Instant::now(),
            terminal: std::io::stderr().is_terminal(),
            shown: false.into(),
        }
    }

    /// One trial done.
    fn inc(&self) {
        use std::sync::atomic::Ordering;
        if self.terminal
            && self.start.elapsed().as_secs_f64() > 1.0
            && !self.shown.swap(true, Ordering::Relaxed)
        {
            self.bar
                .set_draw_target(indicatif::ProgressDrawTarget::stderr());
        }
        self.bar.inc(1);
    }

    /// Clears the bar.
    fn finish(&self) {
        self.bar.finish_and_clear();
    }
}

/// A planned scan about to be executed in physics (once per friction).
struct Trial<'a> {
    object_index: usize,
    object: &'a ObjectModel,
    viewpoint: usize,
    arm_index: usize,
    rig: RigKind,
    selection: Selection,
    seed: u64,
    scan: &'a ScanPlan,
    gripper: &'a Gripper,
}

impl Trial<'_> {
    /// Runs the physics trial of the planned grasp on the object standing at the origin.
    fn execute(
        &self,
        friction_index: usize,
        params: &TrialParams,
    ) -> Result<TrialRecord, ExperimentError> {
        let t = Instant::now();
        let sp = self.scan;
        let outcome = run_trial(
            self.object,
            &Isometry3::identity(),
            &sp.grasp,
            self.gripper,
            params,
        )
        .map_err(|source| ExperimentError::Sim {
            object: self.object.name.clone(),
            viewpoint: self.viewpoint,
            source,
        })?;
        let trial_ms = millis_since(t);
        Ok(TrialRecord {
            object_index: self.object_index,
            object: self.object.name.clone(),
            viewpoint: self.viewpoint,
            arm_index: self.arm_index,
            rig: self.rig,
            selection: self.selection,
            friction_index,
            friction: params.friction_override.unwrap_or(self.object.friction),
            friction_swept: params.friction_override.is_some(),
            seed: self.seed,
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
    }
}

mod grasp_trials;
pub use grasp_trials::{GraspTrials, GraspTrialsReport, run_grasp_trials};

#[cfg(test)]
mod tests;
