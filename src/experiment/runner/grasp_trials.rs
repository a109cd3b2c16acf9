//! `pcagrasp grasp`: K scan → plan → execute trials of one object (the closed loop of
//! Sec. II.C for the single rig, the virtual viewpoints of Sec. V for the dual rig).

use super::*;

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
