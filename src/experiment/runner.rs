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

/// `pcagrasp grasp`: `num_trials` scan → plan → execute runs of one object standing at the
/// origin, trial `k` with seed [`trial_seed`]`(seed, 0, k)`.
#[derive(Debug, Clone)]
pub struct GraspTrials<'a> {
    /// The object.
    pub object: &'a ObjectModel,
    /// The (hand) camera's position, world frame, metres (default: each trial's seeded
    /// viewpoint [`viewpoint_for`] with the default [`ViewpointSampler`]).
    pub camera_in_world: Option<Point3>,
    /// Camera rig.
    pub rig: RigKind,
    /// Depth noise.
    pub noise: NoiseModel,
    /// Base seed of the viewpoints and the sensor noise.
    pub seed: u64,
    /// Number of trials (at least 1 for a report).
    pub num_trials: usize,
    /// The gripper that executes the grasps.
    pub gripper: &'a Gripper,
    /// The planner's parameters (usually [`Gripper::planner_params`], with overrides).
    pub planner: PlannerParams,
    /// The physics trial's parameters.
    pub trial: TrialParams,
    /// The dual rig's virtual-viewpoint search (paper Sec. V.B).
    pub views: VirtualViewParams,
    /// Most views per trial, K (paper Sec. II.C: on a `no_grasp` the camera moves and the
    /// object is scanned and planned again; [`super::closed_loop`]); 1 is a single view.
    pub max_views: usize,
}

/// What [`run_grasp_trials`] gave: one record per trial, in trial order.
#[derive(Debug, Clone, PartialEq)]
pub struct GraspTrialsReport {
    /// Object name.
    pub object: String,
    /// One record per trial.
    pub records: Vec<TrialRecord>,
}

impl GraspTrialsReport {
    /// Successful trials.
    pub fn num_successes(&self) -> usize {
        self.records.iter().filter(|r| r.outcome.success).count()
    }

    /// Whether every trial succeeded (the command's exit 0).
    pub fn all_succeeded(&self) -> bool {
        self.num_successes() == self.records.len()
    }

    /// The command's stdout: `{"grasp": .., "outcome": ..}` for one trial, an array of them
    /// for several.
    pub fn to_json(&self) -> serde_json::Value {
        let mut trials: Vec<serde_json::Value> = self
            .records
            .iter()
            .map(|r| serde_json::json!({ "grasp": r.grasp, "outcome": r.outcome }))
            .collect();
        if trials.len() == 1 {
            trials.pop().expect("one trial")
        } else {
            serde_json::Value::Array(trials)
        }
    }

    /// For several trials, the success rate with its 95 % Wilson interval as one line
    /// (`cup: 7/10 trials succeeded (70.0 %, 95 % Wilson 39.7–89.2 %)`); `None` for one.
    pub fn summary_line(&self) -> Option<String> {
        let n = self.records.len();
        if n < 2 {
            return None;
        }
        let k = self.num_successes();
        let (lo, hi) = wilson_interval(k, n, Z_95).expect("n ≥ 2 trials, k ≤ n");
        Some(format!(
            "{}: {k}/{n} trials succeeded ({:.1} %, 95 % Wilson {:.1}–{:.1} %)",
            self.object,
            100.0 * k as f64 / n as f64,
            100.0 * lo,
            100.0 * hi
        ))
    }
}

/// Runs the trials of `req` (the scene is built once): each scans from its camera, plans
/// with the gripper's planner parameters and executes the final grasp in physics. With the
/// single rig a `no_grasp` moves the camera and plans again, up to `max_views` views
/// ([`plan_with_viewpoint_changes`], paper Sec. II.C); the dual rig plans once by its
/// virtual viewpoints ([`scan_and_plan`], Sec. V), so `max_views` does not apply to it.
///
/// # Errors
/// As [`run_experiment`]: a sensor, planner or simulation input error; a failed grasp is a
/// record.
pub fn run_grasp_trials(req: &GraspTrials<'_>) -> Result<GraspTrialsReport, ExperimentError> {
    let scene = scene_of(req.object)?;
    let planner = &req.planner;
    let target = look_target(req.object);
    let records = (0..req.num_trials)
        .map(|k| {
            let seed = trial_seed(req.seed, 0, k);
            let camera_in_world = match req.camera_in_world {
                Some(eye) => eye,
                None => viewpoint_for(seed, target, &ViewpointSampler::default())?,
            };
            let request = ScanRequest {
                object: req.object,
                scene: &scene,
                viewpoint: k,
                camera_in_world,
                rig: req.rig,
                noise: req.noise,
                seed,
                planner,
                views: &req.views,
            };
            // The dual rig answers occlusion with its virtual viewpoints between the two
            // cameras (paper Sec. V); the single camera moves to a new real view (Sec. II.C).
            let sp = match req.rig {
                RigKind::Dual => scan_and_plan(&request)?,
                RigKind::Single => {
                    let views = ClosedLoopParams {
                        max_views: req.max_views,
                        ..ClosedLoopParams::default()
                    };
                    plan_with_viewpoint_changes(&request, &views)?.scan_plan()
                }
            };
            Trial {
                object_index: 0,
                object: req.object,
                viewpoint: k,
                arm_index: 0,
                rig: req.rig,
                selection: planner.selection,
                seed,
                scan: &sp,
                gripper: req.gripper,
            }
            .execute(0, &req.trial)
        })
        .collect::<Result<_, _>>()?;
    Ok(GraspTrialsReport {
        object: req.object.name.clone(),
        records,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn trial_seeds_differ_and_are_pinned() {
        let mut seen = std::collections::HashSet::new();
        for o in 0..20 {
            for v in 0..20 {
                assert!(seen.insert(trial_seed(42, o, v)), "collision at ({o}, {v})");
            }
        }
        assert_ne!(trial_seed(42, 0, 1), trial_seed(42, 1, 0));
        assert_ne!(trial_seed(42, 0, 0), trial_seed(43, 0, 0));
        // The published SplitMix64 stream seeded with 0 starts 0xe220a8397b1dcdaf.
        assert_eq!(splitmix64(0), 0xe220_a839_7b1d_cdaf);
        // The seed column of results/physics_validation/trials.csv (base seed 2017, first
        // object, viewpoints 0 and 1).
        assert_eq!(trial_seed(2017, 0, 0), 14_283_996_435_495_092_403);
        assert_eq!(trial_seed(2017, 0, 1), 5_308_039_488_905_144_878);
    }

    #[test]
    fn viewpoints_lie_in_the_sampler_ranges() {
        let s = ViewpointSampler::default();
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
