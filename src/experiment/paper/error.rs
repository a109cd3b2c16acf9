//! Why a paper reproduction could not be loaded, run, written or merged.

use std::path::PathBuf;

use crate::experiment::ExperimentError;

/// Why a reproduction config could not be run, or its outputs written or merged. A grasp
/// that fails (no grasp, dropped) is a row, never an error.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum PaperError {
    /// A file could not be read or written.
    #[error("{file}")]
    Io {
        /// The file.
        file: PathBuf,
        /// The OS error.
        #[source]
        source: std::io::Error,
    },
    /// The config is not valid TOML for [`RawPaperConfig`](super::RawPaperConfig): toml's
    /// message names the line and the key (a misspelt key is an unknown field).
    #[error("{file}: {message}")]
    Parse {
        /// The config file.
        file: PathBuf,
        /// The parser's message.
        message: String,
    },
    /// A field of the config has a value out of range.
    #[error("{file}: field `{field}`: {reason}")]
    Invalid {
        /// The config file.
        file: PathBuf,
        /// The field, as a TOML path (`objects[1].views[0].elevation_deg`).
        field: String,
        /// What is wrong.
        reason: String,
    },
    /// Scanning, planning or physics failed on bad input (never "no grasp").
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
