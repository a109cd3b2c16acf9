//! The robustness sweep (`experiments/robustness.toml`, `pcagrasp robustness`): every grasp
//! a base experiment plans is executed again under one change at a time — the friction
//! ladder, the object's mass scaled, the grasp position perturbed by N(0, σ_p) per axis and
//! the approach tilted by N(0, σ_a) about a random axis across it — and the success rate is
//! reported against each, with a plot, plus the rank correlation of each grasp's robustness
//! (its success fraction over all changes) with the paper's two force-balance figures, the
//! XOY angle (step 6, eq. 5) and the XOZ ΔZ (step 7, eq. 10), and the grasp height.
//!
//! ```toml
//! base = "physics_validation.toml"   # objects, viewpoints, seed, trial parameters
//! friction = [0.3, 0.4, 0.5, 0.6, 0.7, 0.8, 0.9, 1.0]
//! mass_scale = [0.5, 0.707, 1.0, 1.414, 2.0]
//! position_sigma_m = 0.005
//! approach_sigma_deg = 5.0
//! samples_per_perturbation = 5
//! ```

use std::fmt::Write as _;
use std::path::{Path, PathBuf};

use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use rand_distr::{Distribution, Normal};
use rayon::prelude::*;
use serde::Deserialize;

use super::config::Experiment;
use super::error::ExperimentError;
use super::runner::{ExperimentResults, run_experiment};
use super::stats::{Z_95, spearman, wilson_interval};
use crate::geom::{Isometry3, UnitQuaternion, Vector3};
use crate::objects::ObjectModel;
use crate::planner::{Grasp, GraspStatus};
use crate::sim::{Gripper, TrialParams, TrialStatus, run_trial};

/// `experiments/robustness.toml` as written.
#[derive(Debug, Clone, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RawRobustness {
    /// The base experiment file, relative to this file.
    pub base: PathBuf,
    /// The friction ladder: fingers and object at exactly each coefficient.
    pub friction: Vec<f64>,
    /// Factors applied to the object's mass.
    pub mass_scale: Vec<f64>,
    /// σ of the grasp position perturbation per world axis, metres (default 0.005).
    #[serde(default = "default_position_sigma")]
    pub position_sigma_m: f64,
    /// σ of the approach tilt, degrees (default 5).
    #[serde(default = "default_approach_sigma")]
    pub approach_sigma_deg: f64,
    /// Perturbed copies of each grasp per perturbation kind (default 5).
    #[serde(default = "default_samples")]
    pub samples_per_perturbation: usize,
}

fn default_position_sigma() -> f64 {
    0.005
}
fn default_approach_sigma() -> f64 {
    5.0
}
fn default_samples() -> usize {
    5
}

/// The validated sweep.
#[derive(Debug, Clone, PartialEq)]
pub struct Robustness {
    /// The sweep file.
    pub file: PathBuf,
    /// The base experiment.
    pub base: Experiment,
    /// Friction ladder.
    pub friction: Vec<f64>,
    /// Mass factors.
    pub mass_scale: Vec<f64>,
    /// Position σ per axis, metres.
    pub position_sigma_m: f64,
    /// Approach tilt σ, radians.
    pub approach_sigma_rad: f64,
    /// Samples per perturbation kind.
    pub samples_per_perturbation: usize,
}

impl Robustness {
    /// Reads and validates a sweep file and its base experiment.
    ///
    /// # Errors
    /// [`ExperimentError`] naming the file and the field.
    pub fn load(file: &Path) -> Result<Robustness, ExperimentError> {
        let text = std::fs::read_to_string(file).map_err(|source| ExperimentError::Io {
            file: file.to_path_buf(),
            source,
        })?;
        let raw: RawRobustness = toml::from_str(&text).map_err(|e| ExperimentError::Parse {
            file: file.to_path_buf(),
            message: e.to_string(),
        })?;
        let invalid = |field: &str, reason: String| ExperimentError::Invalid {
            file: file.to_path_buf(),
            field: field.into(),
            reason,
        };
        let check_list = |field: &str, list: &[f64], ok: fn(f64) -> bool, what: &str| {
            if list.is_empty() {
                return Err(invalid(field, "the list is empty".into()));
            }
            for (i, v) in list.iter().enumerate() {
                if !ok(*v) {
                    return Err(invalid(
                        &format!("{field}[{i}]"),
                        format!("{what}, got {v}"),
                    ));
                }
            }
            Ok(())
        };
        check_list(
            "friction",
            &raw.friction,
            |v| v.is_finite() && v >= 0.0,
            "must be finite and ≥ 0",
        )?;
        check_list(
            "mass_scale",
            &raw.mass_scale,
            |v| v.is_finite() && v > 0.0,
            "must be finite and > 0",
        )?;
        if !(raw.position_sigma_m.is_finite() && raw.position_sigma_m >= 0.0) {
            return Err(invalid(
                "position_sigma_m",
                format!("must be finite and ≥ 0, got {}", raw.position_sigma_m),
            ));
        }
        if !(raw.approach_sigma_deg.is_finite() && (0.0..=45.0).contains(&raw.approach_sigma_deg)) {
            return Err(invalid(
                "approach_sigma_deg",
                format!("must be in [0, 45], got {}", raw.approach_sigma_deg),
            ));
        }
        let base_file = file.parent().unwrap_or(Path::new(".")).join(&raw.base);
        let base = Experiment::load(&base_file)?;
        if base.frictions.len() != 1 {
            return Err(invalid(
                "base",
                "the base experiment must not sweep friction itself".into(),
            ));
        }
        Ok(Robustness {
            file: file.to_path_buf(),
            base,
            friction: raw.friction,
            mass_scale: raw.mass_scale,
            position_sigma_m: raw.position_sigma_m,
            approach_sigma_rad: raw.approach_sigma_deg.to_radians(),
            samples_per_perturbation: raw.samples_per_perturbation,
        })
    }
}

/// Which change a trial applies to its grasp.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Change {
    /// Fingers and object at exactly this friction.
    Friction(f64),
    /// The object's mass times this factor.
    MassScale(f64),
    /// Sample `k` of the position perturbation.
    Position(usize),
    /// Sample `k` of the approach tilt.
    Approach(usize),
}

impl Change {
    /// The factor's name in the CSV.
    pub fn factor(&self) -> &'static str {
        match self {
            Change::Friction(_) => "friction",
            Change::MassScale(_) => "mass_scale",
            Change::Position(_) => "position",
            Change::Approach(_) => "approach",
        }
    }
}

/// One trial of the sweep.
#[derive(Debug, Clone, PartialEq)]
pub struct RobustnessRecord {
    /// Index into the base results' records.
    pub base_index: usize,
    /// Object name.
    pub object: String,
    /// Viewpoint index.
    pub viewpoint: usize,
    /// The change.
    pub change: Change,
    /// The factor's value: friction, mass factor, position offset norm (m) or tilt (rad).
    pub level: f64,
    /// Outcome status.
    pub status: TrialStatus,
}

/// The sweep's results.
#[derive(Debug, Clone, PartialEq)]
pub struct RobustnessResults {
    /// The base run (its planned grasps, nominal outcomes).
    pub base: ExperimentResults,
    /// Every sweep trial, in (base record, change) order.
    pub records: Vec<RobustnessRecord>,
}

/// The grasp moved by `offset` (world, metres) and turned by `turn` about its position.
pub fn perturb_grasp(grasp: &Grasp, offset: &Vector3, turn: &UnitQuaternion) -> Grasp {
    let mut g = grasp.clone();
    if let Some(p) = &mut g.position {
        *p = (Vector3::from(*p) + offset).into();
    }
    if let Some(a) = &mut g.approach {
        *a = (turn * Vector3::from(*a)).into();
    }
    if let Some(c) = &mut g.closing {
        *c = (turn * Vector3::from(*c)).into();
    }
    g
}

/// The seeded perturbation of sample `k` of base trial `seed`: an offset with N(0, σ_p) per
/// axis, and a tilt by N(0, σ_a) about a uniformly random axis orthogonal to `approach`.
pub fn perturbation(
    seed: u64,
    k: usize,
    approach: &Vector3,
    position_sigma_m: f64,
    approach_sigma_rad: f64,
) -> (Vector3, UnitQuaternion) {
    let mut rng = ChaCha8Rng::seed_from_u64(seed ^ (0x726f_6275_7374_0000 + k as u64));
    let n = Normal::new(0.0, 1.0).expect("unit normal");
    let offset =
        Vector3::new(n.sample(&mut rng), n.sample(&mut rng), n.sample(&mut rng)) * position_sigma_m;
    let a = approach.normalize();
    let helper = if a.x.abs() < 0.9 {
        Vector3::x()
    } else {
        Vector3::y()
    };
    let u = a.cross(&helper).normalize();
    let v = a.cross(&u);
    let phi = rng.random::<f64>() * std::f64::consts::TAU;
    let axis = u * phi.cos() + v * phi.sin();
    let angle = n.sample(&mut rng) * approach_sigma_rad;
    (offset, UnitQuaternion::from_scaled_axis(axis * angle))
}

/// Runs the base experiment, then every change on every planned grasp, on the current
/// rayon pool. Deterministic: the records do not depend on the thread count.
///
/// # Errors
/// As [`run_experiment`]; a simulation error names the object and viewpoint.
pub fn run_robustness(r: &Robustness) -> Result<RobustnessResults, ExperimentError> {
    let base = run_experiment(&r.base)?;
    let gripper = Gripper::from_urdf(&r.base.gripper_urdf)?;
    let objects: Vec<ObjectModel> = r
        .base
        .objects
        .iter()
        .map(|f| crate::objects::load_object(f))
        .collect::<Result<_, _>>()?;
    let mut changes = Vec::new();
    changes.extend(r.friction.iter().map(|f| Change::Friction(*f)));
    changes.extend(r.mass_scale.iter().map(|m| Change::MassScale(*m)));
    changes.extend((0..r.samples_per_perturbation).map(Change::Position));
    changes.extend((0..r.samples_per_perturbation).map(Change::Approach));
    let jobs: Vec<(usize, Change)> = base
        .records
        .iter()
        .enumerate()
        .filter(|(_, rec)| rec.grasp.status == GraspStatus::Ok)
        .flat_map(|(i, _)| changes.iter().map(move |c| (i, *c)))
        .collect();
    let records: Vec<Result<RobustnessRecord, ExperimentError>> = jobs
        .par_iter()
        .map(|&(i, change)| {
            let rec = &base.records[i];
            let mut object = objects[rec.object_index].clone();
            let mut params = TrialParams {
                ..r.base.trial.clone()
            };
            let mut grasp = rec.grasp.clone();
            let approach = Vector3::from(rec.grasp.approach.unwrap_or([0.0, 0.0, 1.0]));
            let level = match change {
                Change::Friction(f) => {
                    params.friction_override = Some(f);
                    f
                }
                Change::MassScale(s) => {
                    object.mass_kg *= s;
                    s
                }
                Change::Position(k) | Change::Approach(k) => {
                    let (offset, turn) = perturbation(
                        rec.seed,
                        k,
                        &approach,
                        r.position_sigma_m,
                        r.approach_sigma_rad,
                    );
                    if matches!(change, Change::Position(_)) {
                        grasp = perturb_grasp(&grasp, &offset, &UnitQuaternion::identity());
                        offset.norm()
                    } else {
                        grasp = perturb_grasp(&grasp, &Vector3::zeros(), &turn);
                        turn.angle()
                    }
                }
            };
            let outcome = run_trial(&object, &Isometry3::identity(), &grasp, &gripper, &params)
                .map_err(|source| ExperimentError::Sim {
                    object: rec.object.clone(),
                    viewpoint: rec.viewpoint,
                    source,
                })?;
            Ok(RobustnessRecord {
                base_index: i,
                object: rec.object.clone(),
                viewpoint: rec.viewpoint,
                change,
                level,
                status: outcome.status,
            })
        })
        .collect();
    Ok(RobustnessResults {
        base,
        records: records.into_iter().collect::<Result<_, _>>()?,
    })
}

fn status_word(s: TrialStatus) -> String {
    serde_json::to_value(s)
        .ok()
        .and_then(|v| v.as_str().map(str::to_owned))
        .unwrap_or_default()
}

/// `robustness_trials.csv`: one row per sweep trial.
pub fn trials_csv(res: &RobustnessResults) -> String {
    let mut s = String::from("object,viewpoint,factor,sample,level,status,success\n");
    for r in &res.records {
        let sample = match r.change {
            Change::Position(k) | Change::Approach(k) => k.to_string(),
            _ => String::new(),
        };
        let _ = writeln!(
            s,
            "{},{},{},{},{},{},{}",
            r.object,
            r.viewpoint,
            r.change.factor(),
            sample,
            r.level,
            status_word(r.status),
            r.status == TrialStatus::Success
        );
    }
    s
}

/// Writes `robustness_trials.csv`, `robustness_summary.csv`, `robustness_correlations.csv`
/// and `robustness.svg` into `dir`; returns their paths.
///
/// # Errors
/// [`ExperimentError::Io`] naming the file.
pub fn write_robustness(
    res: &RobustnessResults,
    dir: &Path,
) -> Result<Vec<PathBuf>, ExperimentError> {
    let rows = rates(res);
    let files = [
        ("robustness_trials.csv", trials_csv(res)),
        ("robustness_summary.csv", rates_csv(&rows)),
        ("robustness_correlations.csv", correlations_csv(res)),
        ("robustness.svg", plot_svg(&rows)),
    ];
    crate::experiment::write::write_files(dir, &files)
}

mod tables;
pub use tables::{RateRow, correlations_csv, plot_svg, rates, rates_csv};

#[cfg(test)]
mod tests;
