//! The soak (`pcagrasp soak`, README "Soak"): many physics trials of the planned grasps of
//! an experiment under random friction and grip force, checking that the simulation stays
//! a measurement — no NaN (rapier's quarantine or ours: a `SimError::NonFinite`), no body
//! leaving the scene (the 2 × 2 m table), and each trial's cost bounded.
//!
//! Trial `k` takes planned grasp `k mod n` (the base experiment's `ok` grasps in record
//! order) with friction ~ U(friction range) on fingers and object and grip force ~ U(force
//! range), both drawn from `ChaCha8Rng::seed_from_u64(seed ^ k)`: the same arguments give
//! the same trials with any thread count. Wall and on-CPU times are measured per trial;
//! they are the only figures that vary between runs.

use std::fmt::Write as _;

use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use rayon::prelude::*;

use super::config::Experiment;
use super::error::ExperimentError;
use super::runner::{ExperimentResults, run_experiment};
use crate::geom::Isometry3;
use crate::objects::ObjectModel;
use crate::planner::GraspStatus;
use crate::sim::{Gripper, SimError, TrialParams, TrialStatus, run_trial};

/// Bodies must stay within this distance of the world origin, metres: the table's half
/// extent (`sim::world`: a 2 × 2 m top).
pub const SCENE_RADIUS_M: f64 = 1.0;
/// Bodies must stay above this world z, metres: the table's underside (top z = 0, 0.1 m
/// thick); below it a body fell through the table.
pub const SCENE_FLOOR_Z_M: f64 = -0.1;

/// What to soak.
#[derive(Debug, Clone, PartialEq)]
pub struct SoakParams {
    /// Trials to run.
    pub num_trials: usize,
    /// Seed of the friction and force draws.
    pub seed: u64,
    /// Friction range, unitless (default 0.2–1.0).
    pub friction: (f64, f64),
    /// Grip force range per finger, newtons (default 5–60; capped by the URDF effort).
    pub force_n: (f64, f64),
}

impl Default for SoakParams {
    fn default() -> Self {
        SoakParams {
            num_trials: 10_000,
            seed: 2017,
            friction: (0.2, 1.0),
            force_n: (5.0, 60.0),
        }
    }
}

/// One soak trial.
#[derive(Debug, Clone, PartialEq)]
pub struct SoakRecord {
    /// Trial index.
    pub trial: usize,
    /// Object name.
    pub object: String,
    /// Viewpoint of the planned grasp.
    pub viewpoint: usize,
    /// Friction of fingers and object.
    pub friction: f64,
    /// Requested grip force per finger, newtons.
    pub force_n: f64,
    /// Outcome status; `None` when the simulation failed (NaN).
    pub status: Option<TrialStatus>,
    /// The simulation error, if any.
    pub error: Option<String>,
    /// Farthest body from the origin, metres.
    pub max_body_distance_m: f64,
    /// Lowest body origin, world z, metres.
    pub min_body_z_m: Option<f64>,
    /// Steps simulated.
    pub steps: u64,
    /// Wall time, milliseconds (varies between runs).
    pub wall_ms: f64,
    /// On-CPU time of the worker thread, milliseconds (Linux; varies between runs).
    pub cpu_ms: Option<f64>,
}

impl SoakRecord {
    /// Whether a body left the scene ([`SCENE_RADIUS_M`], [`SCENE_FLOOR_Z_M`]).
    pub fn left_scene(&self) -> bool {
        self.max_body_distance_m > SCENE_RADIUS_M
            || self.min_body_z_m.is_some_and(|z| z < SCENE_FLOOR_Z_M)
    }
}

/// Nanoseconds this thread has spent on a CPU (`/proc/thread-self/schedstat`).
fn thread_cpu_ns() -> Option<u64> {
    let s = std::fs::read_to_string("/proc/thread-self/schedstat").ok()?;
    s.split_whitespace().next()?.parse().ok()
}

/// The base run's planned grasps: indices into its records.
fn planned(base: &ExperimentResults) -> Vec<usize> {
    base.records
        .iter()
        .enumerate()
        .filter(|(_, r)| r.grasp.status == GraspStatus::Ok)
        .map(|(i, _)| i)
        .collect()
}

/// Runs the soak on the current rayon pool: the base experiment (scan + plan), then
/// `p.num_trials` trials. A NaN is a record (with its error), not an abort.
///
/// # Errors
/// As [`run_experiment`]; [`ExperimentError::Invalid`]-style errors for empty ranges or no
/// planned grasp are reported against the experiment file.
pub fn run_soak(
    exp: &Experiment,
    p: &SoakParams,
) -> Result<(ExperimentResults, Vec<SoakRecord>), ExperimentError> {
    let invalid = |field: &str, reason: String| ExperimentError::Invalid {
        file: exp.file.clone(),
        field: field.into(),
        reason,
    };
    let ordered = |(a, b): (f64, f64)| a.is_finite() && b.is_finite() && a <= b;
    if !ordered(p.friction) || p.friction.0 < 0.0 {
        return Err(invalid(
            "soak friction",
            format!("bad range {:?}", p.friction),
        ));
    }
    if !ordered(p.force_n) || p.force_n.0 <= 0.0 {
        return Err(invalid("soak force", format!("bad range {:?}", p.force_n)));
    }
    let base = run_experiment(exp)?;
    let plans = planned(&base);
    if plans.is_empty() {
        return Err(invalid(
            "objects",
            "no viewpoint gave a planned grasp".into(),
        ));
    }
    let gripper = Gripper::from_urdf(&exp.gripper_urdf)?;
    let objects: Vec<ObjectModel> = exp
        .objects
        .iter()
        .map(|f| crate::objects::load_object(f))
        .collect::<Result<_, _>>()?;
    let records = (0..p.num_trials)
        .into_par_iter()
        .map(|k| {
            let rec = &base.records[plans[k % plans.len()]];
            let mut rng =
                ChaCha8Rng::seed_from_u64(p.seed ^ (k as u64).wrapping_mul(0x9e37_79b9_7f4a_7c15));
            let friction = p.friction.0 + (p.friction.1 - p.friction.0) * rng.random::<f64>();
            let force_n = p.force_n.0 + (p.force_n.1 - p.force_n.0) * rng.random::<f64>();
            let params = TrialParams {
                friction_override: Some(friction),
                grip_force_n: force_n,
                ..exp.trial.clone()
            };
            let cpu0 = thread_cpu_ns();
            let t0 = std::time::Instant::now();
            let result = run_trial(
                &objects[rec.object_index],
                &Isometry3::identity(),
                &rec.grasp,
                &gripper,
                &params,
            );
            let wall_ms = t0.elapsed().as_secs_f64() * 1e3;
            let cpu_ms = match (cpu0, thread_cpu_ns()) {
                (Some(a), Some(b)) => Some(b.saturating_sub(a) as f64 / 1e6),
                _ => None,
            };
            let mut r = SoakRecord {
                trial: k,
                object: rec.object.clone(),
                viewpoint: rec.viewpoint,
                friction,
                force_n,
                status: None,
                error: None,
                max_body_distance_m: 0.0,
                min_body_z_m: None,
                steps: 0,
                wall_ms,
                cpu_ms,
            };
            match result {
                Ok(o) => {
                    r.status = Some(o.status);
                    r.max_body_distance_m = o.max_body_distance_m;
                    r.min_body_z_m = o.min_body_z_m;
                    r.steps = o.steps;
                }
                Err(e @ SimError::NonFinite { .. }) => r.error = Some(e.to_string()),
                Err(source) => {
                    return Err(ExperimentError::Sim {
                        object: rec.object.clone(),
                        viewpoint: rec.viewpoint,
                        source,
                    });
                }
            }
            Ok(r)
        })
        .collect::<Result<Vec<_>, _>>()?;
    Ok((base, records))
}

/// Figures of a soak.
#[derive(Debug, Clone, PartialEq)]
pub struct SoakSummary {
    /// Trials run.
    pub trials: usize,
    /// Trials that ended in a NaN.
    pub non_finite: usize,
    /// Trials in which a body left the scene.
    pub left_scene: usize,
    /// Successes.
    pub successes: usize,
    /// Farthest any body got, metres.
    pub max_body_distance_m: f64,
    /// Wall time per trial: median, 99th percentile, maximum, milliseconds.
    pub wall_ms: [f64; 3],
    /// On-CPU time per trial: median, 99th percentile, maximum, milliseconds.
    pub cpu_ms: Option<[f64; 3]>,
    /// Trials over the 100 ms budget by wall time / by CPU time.
    pub over_budget: (usize, Option<usize>),
}

/// The trial budget of the soak, milliseconds.
pub const TRIAL_BUDGET_MS: f64 = 100.0;

fn quantiles(mut v: Vec<f64>) -> [f64; 3] {
    v.sort_by(f64::total_cmp);
    let q = |f: f64| v[((v.len() - 1) as f64 * f).round() as usize];
    [q(0.5), q(0.99), *v.last().expect("non-empty")]
}

/// Summarises `records` (non-empty).
pub fn summarize_soak(records: &[SoakRecord]) -> SoakSummary {
    let cpu: Option<Vec<f64>> = records.iter().map(|r| r.cpu_ms).collect();
    SoakSummary {
        trials: records.len(),
        non_finite: records.iter().filter(|r| r.error.is_some()).count(),
        left_scene: records.iter().filter(|r| r.left_scene()).count(),
        successes: records
            .iter()
            .filter(|r| r.status == Some(TrialStatus::Success))
            .count(),
        max_body_distance_m: records
            .iter()
            .map(|r| r.max_body_distance_m)
            .fold(0.0, f64::max),
        wall_ms: quantiles(records.iter().map(|r| r.wall_ms).collect()),
        cpu_ms: cpu.as_ref().map(|c| quantiles(c.clone())),
        over_budget: (
            records
                .iter()
                .filter(|r| r.wall_ms > TRIAL_BUDGET_MS)
                .count(),
            cpu.map(|c| c.iter().filter(|&&t| t > TRIAL_BUDGET_MS).count()),
        ),
    }
}

/// `soak.csv`: one row per trial (the time columns vary between runs; the rest does not).
pub fn soak_csv(records: &[SoakRecord]) -> String {
    let mut s = String::from(
        "trial,object,viewpoint,friction,force_n,status,error,max_body_distance_m,min_body_z_m,steps,wall_ms,cpu_ms\n",
    );
    for r in records {
        let status = r
            .status
            .and_then(|st| serde_json::to_value(st).ok())
            .and_then(|v| v.as_str().map(str::to_owned))
            .unwrap_or_default();
        let _ = writeln!(
            s,
            "{},{},{},{:.4},{:.3},{},{},{:.4},{},{},{:.2},{}",
            r.trial,
            r.object,
            r.viewpoint,
            r.friction,
            r.force_n,
            status,
            r.error.as_deref().unwrap_or("").replace(',', ";"),
            r.max_body_distance_m,
            r.min_body_z_m.map_or(String::new(), |z| format!("{z:.4}")),
            r.steps,
            r.wall_ms,
            r.cpu_ms.map_or(String::new(), |c| format!("{c:.2}")),
        );
    }
    s
}
