//! Experiments (`experiments/*.toml`) that test the paper's claims in physics, into
//! `results/<name>/` (issue 4, part 5: "What we learn").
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
//!   friction): the same files whatever the thread count) and [`grasp_trial`] (the CLI's
//!   `grasp`).
//! - [`output`]: the result files ([`write_results`]), each written through a temporary
//!   file and a rename.
//! - [`stats`]: Wilson interval and Spearman ρ, by hand.

pub mod config;
pub mod output;
pub mod runner;
pub mod stats;

use std::path::PathBuf;

pub use config::{Experiment, RawExperiment, RigKind, ViewpointSampler};
pub use output::write_results;
pub use runner::{
    ExperimentResults, ScanPlan, TrialRecord, TrialTiming, grasp_trial, look_target,
    run_experiment, run_experiment_on, scan_and_plan, trial_seed, viewpoint_for,
};

/// Why an experiment could not be run or written. Outcomes (no grasp, dropped, unreachable)
/// are records, never errors.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum ExperimentError {
    /// A file could not be read or written.
    #[error("{file}: {source}")]
    Io {
        /// The file.
        file: PathBuf,
        /// The OS error.
        #[source]
        source: std::io::Error,
    },
    /// The experiment file is not valid TOML for [`RawExperiment`] (a misspelt key is an
    /// unknown field): toml's message names the line and the key.
    #[error("{file}: {message}")]
    Parse {
        /// The experiment file.
        file: PathBuf,
        /// The parser's message.
        message: String,
    },
    /// A field of the experiment file has a value out of range.
    #[error("{file}: field `{field}`: {reason}")]
    Invalid {
        /// The experiment file.
        file: PathBuf,
        /// The field, as a TOML path (`viewpoints.min_distance_m`, `objects[2]`).
        field: String,
        /// What is wrong.
        reason: String,
    },
    /// An object file does not load.
    #[error(transparent)]
    Object(#[from] crate::objects::ObjectError),
    /// The gripper URDF does not load.
    #[error(transparent)]
    Gripper(#[from] crate::sim::GripperLoadError),
    /// The simulated sensor refused its input.
    #[error("object {object}, viewpoint {viewpoint}: sensor: {source}")]
    Sensor {
        /// Object name.
        object: String,
        /// Viewpoint index.
        viewpoint: usize,
        /// The sensor's error.
        #[source]
        source: crate::sensor::SensorError,
    },
    /// The planner refused its input (not "no grasp", which is a result).
    #[error("object {object}, viewpoint {viewpoint}: planner: {source}")]
    Plan {
        /// Object name.
        object: String,
        /// Viewpoint index.
        viewpoint: usize,
        /// The planner's error.
        #[source]
        source: crate::planner::PlanError,
    },
    /// The physics trial could not run (bad grasp fields, NaN).
    #[error("object {object}, viewpoint {viewpoint}: physics: {source}")]
    Sim {
        /// Object name.
        object: String,
        /// Viewpoint index.
        viewpoint: usize,
        /// The simulator's error.
        #[source]
        source: crate::sim::SimError,
    },
    /// The worker threads could not start.
    #[error("worker threads: {0}")]
    Threads(String),
    /// A CSV could not be formatted.
    #[error("writing CSV: {0}")]
    Csv(String),
}
