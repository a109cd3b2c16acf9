//! Errors of the object loaders and builders ([`ObjectError`]).

use std::path::PathBuf;

/// Why an object file (`objects/*.toml`) or one of its mesh files could not be
/// turned into an [`ObjectModel`](super::ObjectModel).
///
/// Every variant names the object file (`file`) and the TOML field (`field`,
/// a path such as `profile_m[3][0]` or `parts[1].size_m[2]`), or carries the
/// loader's own message, which names the line (TOML) or the problem (OBJ/STL).
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum ObjectError {
    /// The file could not be read.
    #[error("{file}: cannot read")]
    Io {
        /// The file that failed.
        file: PathBuf,
        /// The OS error.
        #[source]
        source: std::io::Error,
    },
    /// TOML syntax error, unknown `kind`, misspelt or missing key, wrong type:
    /// the message is serde's/toml's, with the line, column and key.
    #[error("{file}: {message}")]
    Toml {
        /// The object file.
        file: PathBuf,
        /// The parser's message (names the line and the key).
        message: String,
    },
    /// A field that this `kind` needs is absent.
    #[error("{file}: field `{field}` is required for kind `{kind}`")]
    MissingField {
        /// The object file.
        file: PathBuf,
        /// The missing field.
        field: String,
        /// The kind of object or part.
        kind: String,
    },
    /// A field that does not belong to this `kind` is present.
    #[error("{file}: field `{field}` is not used by kind `{kind}` (remove it)")]
    UnexpectedField {
        /// The object file.
        file: PathBuf,
        /// The field that does not belong.
        field: String,
        /// The kind of object or part.
        kind: String,
    },
    /// A value is out of its allowed range (negative or zero size, radius,
    /// mass or scale; friction outside [0, 5]; a wall thicker than the radius; ...).
    #[error("{file}: field `{field}` = {value}: {reason}")]
    InvalidValue {
        /// The object file.
        file: PathBuf,
        /// The offending field.
        field: String,
        /// Its value.
        value: f64,
        /// What is wrong with it.
        reason: String,
    },
    /// A radius profile whose z values do not strictly increase.
    #[error(
        "{file}: field `{field}`: z must strictly increase along the profile, but point {index} has z = {z_m} m after z = {previous_z_m} m"
    )]
    ProfileNotIncreasing {
        /// The object file.
        file: PathBuf,
        /// The profile field.
        field: String,
        /// Index of the offending point.
        index: usize,
        /// Its z, metres.
        z_m: f64,
        /// The z of the point before it, metres.
        previous_z_m: f64,
    },
    /// The `up` field is none of "x", "y", "z", "-x", "-y", "-z".
    #[error(
        "{file}: field `{field}` = {value:?}: expected one of \"x\", \"y\", \"z\", \"-x\", \"-y\", \"-z\""
    )]
    BadUpAxis {
        /// The object file.
        file: PathBuf,
        /// The field (`up`).
        field: String,
        /// What the file says.
        value: String,
    },
    /// A mesh file named by the object file does not exist.
    #[error("{file}: field `{field}`: mesh file {mesh:?} not found")]
    MissingMesh {
        /// The object file.
        file: PathBuf,
        /// The field naming the mesh (`path` or `collision_path`).
        field: String,
        /// The mesh path, resolved against the object file's folder.
        mesh: PathBuf,
    },
    /// A mesh file that the OBJ/STL loader rejects, or that is empty.
    #[error("{file}: field `{field}`: malformed mesh {mesh:?}: {message}")]
    MalformedMesh {
        /// The object file.
        file: PathBuf,
        /// The field naming the mesh.
        field: String,
        /// The mesh path.
        mesh: PathBuf,
        /// The loader's message.
        message: String,
    },
    /// A ray-casting mesh that is not closed and outward-oriented.
    #[error(
        "{file}: field `{field}`: mesh {mesh:?} is not a closed outward-oriented surface: {problem}"
    )]
    MeshNotClosed {
        /// The object file.
        file: PathBuf,
        /// The field naming the mesh.
        field: String,
        /// The mesh path.
        mesh: PathBuf,
        /// What is wrong (open edges, inside out).
        problem: String,
    },
    /// Writing an export file failed.
    #[error("{file}: cannot write")]
    Write {
        /// The output file.
        file: PathBuf,
        /// The OS error.
        #[source]
        source: std::io::Error,
    },
}
