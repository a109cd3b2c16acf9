//! The error of reading and writing point-cloud files.

use std::path::PathBuf;

/// Errors reading or writing point-cloud files (also `cloud::CloudError`).
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum CloudError {
    /// The file could not be opened, read or written. The message names the
    /// file; the OS error is the [`source`](std::error::Error::source), so
    /// `{:#}` (anyhow's chain, as the binary prints errors) shows it once.
    #[error("{path}")]
    Io {
        /// The file.
        path: PathBuf,
        /// The OS error.
        #[source]
        source: std::io::Error,
    },
    /// The file is not a well-formed cloud of its format.
    #[error("{path}: {message}")]
    Malformed {
        /// The file.
        path: PathBuf,
        /// What is wrong, with the line or field where known.
        message: String,
    },
    /// The file's extension names no format we read or write.
    #[error("{path}: unknown point-cloud format (expected .pcd, .ply or .xyz)")]
    UnknownFormat {
        /// The file.
        path: PathBuf,
    },
}
