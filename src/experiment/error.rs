//! Why an experiment could not be loaded, run or written.

use std::path::PathBuf;

/// Why an experiment could not be run or written. Outcomes (no grasp, dropped, unreachable)
/// are records, never errors.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum ExperimentError {
    /// A file could not be read or written.
    #[error("{file}")]
    Io {
        /// The file.
        file: PathBuf,
        /// The OS error.
        #[source]
        source: std::io::Error,
    },
    /// The experiment file is not valid TOML for [`RawExperiment`](super::RawExperiment) (a misspelt key is an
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
