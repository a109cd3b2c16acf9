//! Why a paper reproduction could not be loaded, run, written or merged.

use std::path::PathBuf;

use crate::experiment::ExperimentError;

/// Why a reproduction config could not be run, or its outputs written or merged. A grasp
/// that fails (no grasp, dropped) is a row, never an error.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum PaperError {
    /// The config or a file could not be read, parsed or written ([`ExperimentError::Io`],
    /// [`ExperimentError::Parse`], [`ExperimentError::Invalid`], naming the file and the
    /// field), or scanning, planning or physics failed on bad input (never "no grasp").
    #[error(transparent)]
    Run(#[from] ExperimentError),
    /// A shard folder does not fit the others (`pcagrasp merge`).
    #[error("{dir}: {reason}")]
    Shard {
        /// The shard folder.
        dir: PathBuf,
        /// What does not fit.
        reason: String,
    },
    /// A CSV could not be written or read back.
    #[error("{file}: CSV: {message}")]
    Csv {
        /// The file (or the name of the table being written).
        file: PathBuf,
        /// The csv crate's message.
        message: String,
    },
}
