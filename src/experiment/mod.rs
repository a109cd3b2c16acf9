//! Experiments (`experiments/*.toml`) that test the paper's claims in physics, into
//! `results/<name>/`.
//!
//! The paper (Lei, Chen & Wisse 2017) judges a grasp by its force-balance figures, the XOY
//! angle between the fitted side lines (step 6, eq. 5) and the XOZ ΔZ of the contact
//! regions (step 7, eq. 10), and reports every final grasp as stable (Tables I–III). Here
//! every (object, seeded viewpoint) is scanned by a simulated depth camera, planned, and
//! executed by the URDF gripper in rapier3d; the success rate gets a 95 % Wilson interval and
//! the figures are rank-correlated with what physics measured (rotation and slip in the
//! hand).
//!
//! - [`config`]: [`RawExperiment`] (the file, `deny_unknown_fields`) → `TryFrom` →
//!   [`Experiment`] (validated, radians, paths resolved).
//! - [`runner`]: [`run_experiment`] (rayon over scans, results sorted by (object, viewpoint,
//!   friction): the same files whatever the thread count) and [`run_grasp_trials`] (the
//!   CLI's `grasp`), both through [`scan_and_plan`] and the sensor's
//!   [`scan_object_in`](crate::sensor::scan_object_in).
//! - [`tables`] and [`summary`]: the result files as text (pure functions of the results).
//! - [`write`]: the result folder ([`write_results`]), each file written through a
//!   temporary file and a rename, with the git revision in `metadata.json`.
//! - [`closed_loop`]: the viewpoint change of paper Sec. II.C in simulation
//!   ([`plan_with_viewpoint_changes`], `pcagrasp grasp --max-views K`).
//! - [`paper`]: the reproduction of the paper's Tables I–IV and Figs. 6 and 27
//!   (`pcagrasp reproduce`).
//! - [`export`]: every trial written for a replay in another simulator (`--export-trials`).
//! - [`robustness`]: the robustness sweep (friction, mass, perturbed grasps; `pcagrasp robustness`).
//! - [`soak`]: many trials under random friction and force, checked for NaN and escapes.
//! - [`stats`]: Wilson interval and Spearman ρ (its p-value from `statrs`' Student t).

pub mod closed_loop;
pub mod config;
mod error;
pub mod export;
pub mod paper;
pub mod robustness;
pub mod runner;
pub mod soak;
pub mod stats;
pub mod summary;
pub mod tables;
pub mod write;

pub use closed_loop::{
    ClosedLoopParams, ClosedLoopPlan, ViewScan, plan_with_viewpoint_changes,
    plan_with_viewpoint_changes_from,
};
pub use config::{Experiment, RawExperiment};
pub use error::ExperimentError;
pub use runner::{
    ExperimentResults, GraspTrials, GraspTrialsReport, ScanPlan, ScanRequest, TrialRecord,
    TrialTiming, run_experiment, run_experiment_on, run_grasp_trials, scan_and_plan, trial_seed,
    viewpoint_for,
};
pub use tables::TRIALS_COLUMNS;
pub use write::{ResultFiles, write_results};
