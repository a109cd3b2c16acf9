//! What the sensor refuses: unusable cameras, surfaces, tables, noise or viewpoint ranges.

/// Errors building a ray-casting scene, a camera or a rig.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum SensorError {
    /// `look_at` was given the same point as eye and target (or a non-finite one).
    #[error("look_at: eye {eye:?} and target {target:?} do not define a viewing direction")]
    DegenerateLookAt {
        /// Camera position, world frame, metres.
        eye: [f64; 3],
        /// Looked-at point, world frame, metres.
        target: [f64; 3],
    },
    /// The intrinsics are unusable (zero size, non-positive or non-finite focal length...).
    #[error("invalid intrinsics: {field} = {value} ({reason})")]
    InvalidIntrinsics {
        /// The offending field of [`Intrinsics`](super::Intrinsics).
        field: &'static str,
        /// Its value.
        value: f64,
        /// What is wrong.
        reason: &'static str,
    },
    /// The camera's depth range or pose is unusable.
    #[error("invalid camera: {field} = {value} ({reason})")]
    InvalidCamera {
        /// The offending field of [`DepthCamera`](super::DepthCamera).
        field: &'static str,
        /// Its value.
        value: f64,
        /// What is wrong.
        reason: &'static str,
    },
    /// An object's surface cannot be ray-cast.
    #[error("object {object} ('{name}'), surface part {part}: {reason}")]
    InvalidSurface {
        /// Index of the object in [`Scene::objects`](super::Scene::objects).
        object: usize,
        /// The object's name.
        name: String,
        /// Index of the part in the object's `surface`.
        part: usize,
        /// What is wrong (index out of range, non-finite vertex, negative radius...).
        reason: String,
    },
    /// The table size is unusable.
    #[error("invalid table: size_m = {size_m:?} (both must be finite and > 0)")]
    InvalidTable {
        /// The given size, metres.
        size_m: [f64; 2],
    },
    /// Noise parameters are out of their valid range.
    #[error("invalid noise parameter {field} = {value} ({reason})")]
    InvalidNoise {
        /// The offending field of [`NoiseParams`](super::NoiseParams).
        field: &'static str,
        /// Its value.
        value: f64,
        /// What is wrong.
        reason: &'static str,
    },
    /// Viewpoint sampling parameters are out of range.
    #[error("invalid viewpoint parameter {field} = {value} ({reason})")]
    InvalidViewpoint {
        /// The offending field of [`ViewpointSampler`](super::ViewpointSampler).
        field: &'static str,
        /// Its value.
        value: f64,
        /// What is wrong.
        reason: &'static str,
    },
}
