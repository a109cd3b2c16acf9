//! Point-cloud files: PCD (ascii, binary, binary_compressed), PLY (ascii,
//! binary little and big endian) and XYZ text.
//!
//! # Frames and viewpoint (scene.md)
//!
//! A cloud on disk is in the **camera frame** unless the file says otherwise.
//! Our writers mark a world-frame cloud ([`CloudFrame::World`]) with a header
//! comment, `# pcagrasp frame world` (PCD) or `comment pcagrasp frame world`
//! (PLY), and the readers honour it.
//!
//! * PCD `VIEWPOINT tx ty tz qw qx qy qz` is `world_from_camera` (translation
//!   in metres, then a unit quaternion w x y z). For a camera-frame cloud the
//!   identity viewpoint (PCL's default, written by every tool that does not
//!   know the pose) means "pose unknown" and is read as
//!   `world_from_camera = None`; any other viewpoint is read as `Some(pose)`.
//!   A world-frame cloud always gets `Some(pose)`, the identity included.
//!   So the one pose a PCD round trip does not keep is an explicit identity on
//!   a camera-frame cloud, which comes back as `None` (and a world-frame cloud
//!   with `None` comes back with `Some(identity)`).
//! * PLY has no viewpoint field: we carry it as
//!   `comment pcagrasp viewpoint tx ty tz qw qx qy qz` (written when the pose is
//!   known, read back as `Some(pose)`). A PLY or XYZ file without it gives `None`.
//! * A quaternion whose norm is within 1e-3 of 1 is normalised; any other
//!   quaternion is an error.
//!
//! # Precision
//!
//! [`Cloud`] stores `f64`, but files hold `f32` by default (as PCL does): a
//! write → read round trip gives back exactly `p as f32 as f64` for each
//! coordinate (bit-exact for binary and ascii encodings alike, since ascii
//! uses the shortest representation that parses back to the same `f32`).
//! [`write_pcd_with`] / [`write_ply_with`] with [`Scalar::F64`] keep all 64
//! bits. PCD `F 8` and PLY `double` fields are read as `f64`; integer fields
//! are converted to `f64`.
//!
//! # Non-finite points and bad input
//!
//! Points with any NaN or infinite coordinate (organized clouds carry NaN for
//! invalid pixels) are dropped and counted in [`ReadReport::num_non_finite`].
//! Malformed input is a [`CloudError::Malformed`] naming the file and the
//! problem (with the line, field or byte offset), never a panic, and memory
//! stays proportional to the input: no buffer is sized from a header count
//! before that count is checked against the file's length.
//!
//! # Why by hand
//!
//! The readers and writers are written here rather than taken from a crate
//! (evaluated December 2026): `pcd-rs` 0.13 reads binary_compressed, but hands
//! out one `DynRecord` (a `Vec` of `Vec`s) per point, which is a heap
//! allocation per point and far from the few milliseconds we need for a
//! 307 200-point scan; `ply-rs` (unmaintained since 2018) and its fork
//! `ply-rs-bw` build a hash map per vertex, the same problem. Neither lets
//! us bound memory by the file's length or name the byte offset of a fault.
//! The formats are a text header and a block of numbers. The LZF
//! decompression of PCD binary_compressed is the `lzf` crate (BSD-3-Clause,
//! pure Rust, bounds-checked). The hand-written parsers have a cargo-fuzz
//! target in `fuzz/` and a proptest over random and mutated bytes.

mod error;
mod pcd;
mod ply;
mod text;
mod xyz;

use std::path::Path;

use super::{Cloud, CloudFrame};
use crate::geom::{Isometry3, Point3, UnitQuaternion, Vector3};

pub use error::CloudError;
pub use pcd::{parse_pcd, write_pcd, write_pcd_with};
pub use ply::{parse_ply, write_ply, write_ply_with};
pub use xyz::{parse_xyz, write_xyz};

/// What a reader saw besides the points.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct ReadReport {
    /// Points the file declares and holds, finite or not (PCD `POINTS`, PLY
    /// `element vertex N`, XYZ data lines).
    pub num_points_in_file: usize,
    /// Points dropped because a coordinate was NaN or infinite.
    pub num_non_finite: usize,
    /// `(width, height)` in pixels when the file is an organized cloud (PCD
    /// with `HEIGHT` > 1); the returned [`Cloud`] is always unorganized, since
    /// non-finite points are dropped.
    pub organized: Option<(usize, usize)>,
    /// The format and encoding of the file.
    pub format: CloudFormat,
}

/// A point-cloud file format and its encoding.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
#[non_exhaustive]
pub enum CloudFormat {
    /// PCL's PCD.
    Pcd(PcdEncoding),
    /// Stanford PLY.
    Ply(PlyEncoding),
    /// Text, one `x y z` point per line.
    Xyz,
}

/// The `DATA` encoding of a PCD file.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum PcdEncoding {
    /// `DATA ascii`: one point per line.
    Ascii,
    /// `DATA binary`: the points' records back to back, little endian.
    Binary,
    /// `DATA binary_compressed`: compressed and uncompressed sizes (u32 LE),
    /// then an LZF stream of the fields stored one after another
    /// (all x, then all y, ...).
    BinaryCompressed,
}

/// The `format` of a PLY file.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum PlyEncoding {
    /// `format ascii 1.0`.
    Ascii,
    /// `format binary_little_endian 1.0`.
    BinaryLittleEndian,
    /// `format binary_big_endian 1.0`.
    BinaryBigEndian,
}

/// The scalar type a writer stores coordinates in.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum Scalar {
    /// 32-bit float (PCD `F 4`, PLY `float`): the default, as in PCL.
    #[default]
    F32,
    /// 64-bit float (PCD `F 8`, PLY `double`): keeps every bit of a [`Cloud`].
    F64,
}

/// Reads a point cloud, choosing the format by the file's extension
/// (`.pcd`, `.ply`, `.xyz` or `.txt`, case-insensitive).
///
/// Points are metres in the frame the file says (camera frame by default);
/// non-finite points are dropped and counted in the [`ReadReport`].
pub fn read_cloud(path: &Path) -> Result<(Cloud, ReadReport), CloudError> {
    let format = format_from_extension(path)?;
    let bytes = std::fs::read(path).map_err(|source| CloudError::Io {
        path: path.to_path_buf(),
        source,
    })?;
    match format {
        Ext::Pcd => parse_pcd(&bytes, path),
        Ext::Ply => parse_ply(&bytes, path),
        Ext::Xyz => parse_xyz(&bytes, path),
    }
}

/// Writes a point cloud, choosing the format by the file's extension: binary
/// PCD, binary little-endian PLY, or XYZ text (`.xyz`, `.txt`); coordinates
/// as `f32`. The file is written to a temporary name in the same folder and
/// then renamed.
pub fn write_cloud(path: &Path, cloud: &Cloud) -> Result<(), CloudError> {
    match format_from_extension(path)? {
        Ext::Pcd => write_pcd(path, cloud, PcdEncoding::Binary),
        Ext::Ply => write_ply(path, cloud, PlyEncoding::BinaryLittleEndian),
        Ext::Xyz => write_xyz(path, cloud),
    }
}

enum Ext {
    Pcd,
    Ply,
    Xyz,
}

fn format_from_extension(path: &Path) -> Result<Ext, CloudError> {
    let ext = path
        .extension()
        .and_then(|e| e.to_str())
        .map(str::to_ascii_lowercase);
    match ext.as_deref() {
        Some("pcd") => Ok(Ext::Pcd),
        Some("ply") => Ok(Ext::Ply),
        Some("xyz") | Some("txt") => Ok(Ext::Xyz),
        _ => Err(CloudError::UnknownFormat {
            path: path.to_path_buf(),
        }),
    }
}

/// Writes `bytes` to a temporary file beside `path`, then renames it to `path`.
pub(crate) fn write_atomically(path: &Path, bytes: &[u8]) -> Result<(), CloudError> {
    crate::files::write_atomic(path, bytes).map_err(|source| CloudError::Io {
        path: path.to_path_buf(),
        source,
    })
}

/// Tolerance on a quaternion's norm before it is normalised (else an error).
const QUATERNION_NORM_TOLERANCE: f64 = 1e-3;

/// Builds `world_from_camera` from a translation (metres) and a quaternion
/// `w x y z`, normalising it if its norm is within 1e-3 of 1.
pub(crate) fn pose_from_viewpoint(v: [f64; 7]) -> Result<Isometry3, String> {
    if v.iter().any(|c| !c.is_finite()) {
        return Err(format!("viewpoint {v:?} is not finite"));
    }
    let q = nalgebra::Quaternion::new(v[3], v[4], v[5], v[6]);
    let norm = q.norm();
    if (norm - 1.0).abs() > QUATERNION_NORM_TOLERANCE {
        return Err(format!(
            "viewpoint quaternion (w x y z) = ({} {} {} {}) has norm {norm}, not 1",
            v[3], v[4], v[5], v[6]
        ));
    }
    Ok(Isometry3::from_parts(
        Vector3::new(v[0], v[1], v[2]).into(),
        UnitQuaternion::new_normalize(q),
    ))
}

/// `tx ty tz qw qx qy qz` of a pose, as PCD `VIEWPOINT` writes it.
pub(crate) fn viewpoint_of(pose: &Isometry3) -> [f64; 7] {
    let t = pose.translation.vector;
    let q = pose.rotation.quaternion();
    [t.x, t.y, t.z, q.w, q.i, q.j, q.k]
}

/// True for the identity pose (PCL's default viewpoint, "pose unknown").
pub(crate) fn is_identity(pose: &Isometry3) -> bool {
    pose.translation.vector == Vector3::zeros() && pose.rotation.angle() == 0.0
}

/// Accumulates points, dropping and counting the non-finite ones.
pub(crate) struct PointSink {
    pub points: Vec<Point3>,
    pub num_non_finite: usize,
}

impl PointSink {
    /// A sink with room for `capacity` points (callers bound it by the input).
    pub fn with_capacity(capacity: usize) -> Self {
        PointSink {
            points: Vec::with_capacity(capacity),
            num_non_finite: 0,
        }
    }

    #[inline]
    pub fn push(&mut self, x: f64, y: f64, z: f64) {
        if x.is_finite() && y.is_finite() && z.is_finite() {
            self.points.push(Point3::new(x, y, z));
        } else {
            self.num_non_finite += 1;
        }
    }
}

/// Assembles the cloud from what a header said about frame and pose.
pub(crate) fn make_cloud(
    points: Vec<Point3>,
    frame: CloudFrame,
    world_from_camera: Option<Isometry3>,
) -> Cloud {
    let (up_in_world, up_source) = match frame {
        CloudFrame::World => (crate::geom::Vector3::z(), super::UpSource::WorldZ),
        CloudFrame::Camera => super::default_up(world_from_camera.as_ref()),
    };
    Cloud {
        points,
        frame,
        world_from_camera,
        up_in_world,
        up_source,
    }
}

/// A numeric type of a PCD field or PLY property.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(crate) enum Num {
    I8,
    U8,
    I16,
    U16,
    I32,
    U32,
    I64,
    U64,
    F32,
    F64,
}

impl Num {
    /// Bytes per value.
    pub fn size(self) -> usize {
        match self {
            Num::I8 | Num::U8 => 1,
            Num::I16 | Num::U16 => 2,
            Num::I32 | Num::U32 | Num::F32 => 4,
            Num::I64 | Num::U64 | Num::F64 => 8,
        }
    }

    /// Decodes one value from the first `self.size()` bytes of `b`
    /// (the caller guarantees the length).
    #[inline]
    pub fn read(self, b: &[u8], big_endian: bool) -> f64 {
        macro_rules! get {
            ($t:ty, $n:expr) => {{
                let mut a = [0u8; $n];
                a.copy_from_slice(&b[..$n]);
                if big_endian {
                    <$t>::from_be_bytes(a) as f64
                } else {
                    <$t>::from_le_bytes(a) as f64
                }
            }};
        }
        match self {
            Num::I8 => b[0] as i8 as f64,
            Num::U8 => b[0] as f64,
            Num::I16 => get!(i16, 2),
            Num::U16 => get!(u16, 2),
            Num::I32 => get!(i32, 4),
            Num::U32 => get!(u32, 4),
            Num::I64 => get!(i64, 8),
            Num::U64 => get!(u64, 8),
            Num::F32 => get!(f32, 4),
            Num::F64 => get!(f64, 8),
        }
    }

    /// Parses one ascii value; `f32` types parse as `f32` so that the value
    /// is bit-exact with what a binary file would hold.
    pub fn parse(self, token: &str) -> Option<f64> {
        match self {
            Num::F32 => token.parse::<f32>().ok().map(f64::from),
            Num::F64 => token.parse::<f64>().ok(),
            // Integers: PCL writes rgba as an integer, but some writers put
            // floats in integer columns; accept any number.
            _ => token.parse::<f64>().ok(),
        }
    }
}

#[cfg(test)]
mod tests;
