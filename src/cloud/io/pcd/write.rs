//! Writing PCD v0.7: the header, then `ascii`, `binary` or `binary_compressed` data.

use std::path::Path;

use super::FRAME_WORLD_COMMENT;
use crate::cloud::io::error::CloudError;
use crate::cloud::io::{PcdEncoding, Scalar, viewpoint_of, write_atomically};
use crate::cloud::{Cloud, CloudFrame};

/// Writes `cloud` as PCD with `f32` coordinates (fields `x y z`, `HEIGHT 1`):
/// see [`write_pcd_with`].
pub fn write_pcd(path: &Path, cloud: &Cloud, encoding: PcdEncoding) -> Result<(), CloudError> {
    write_pcd_with(path, cloud, encoding, Scalar::F32)
}

/// Writes `cloud` as PCD v0.7 with fields `x y z` of type `scalar`,
/// unorganized (`HEIGHT 1`), `VIEWPOINT` = `world_from_camera` (identity when
/// unknown), and `# pcagrasp frame world` in the header for a world-frame
/// cloud. Written to a temporary file in the same folder, then renamed.
pub fn write_pcd_with(
    path: &Path,
    cloud: &Cloud,
    encoding: PcdEncoding,
    scalar: Scalar,
) -> Result<(), CloudError> {
    let value_bytes = match scalar {
        Scalar::F32 => 4,
        Scalar::F64 => 8,
    };
    if encoding == PcdEncoding::BinaryCompressed
        && cloud.points.len().saturating_mul(3 * value_bytes) > u32::MAX as usize
    {
        // The format stores its sizes as u32.
        return Err(CloudError::Io {
            path: path.to_path_buf(),
            source: std::io::Error::other(format!(
                "{} points are too many for PCD binary_compressed (4 GiB limit); use binary",
                cloud.points.len()
            )),
        });
    }
    let bytes = encode_pcd(cloud, encoding, scalar);
    write_atomically(path, &bytes)
}

/// The bytes of a PCD file (see [`write_pcd_with`]).
pub(crate) fn encode_pcd(cloud: &Cloud, encoding: PcdEncoding, scalar: Scalar) -> Vec<u8> {
    use std::fmt::Write as _;
    let n = cloud.points.len();
    let (size, value_bytes) = match scalar {
        Scalar::F32 => (4, 4),
        Scalar::F64 => (8, 8),
    };
    let mut head = String::from("# .PCD v0.7 - Point Cloud Data file format\n");
    if cloud.frame == CloudFrame::World {
        head.push_str("# ");
        head.push_str(FRAME_WORLD_COMMENT);
        head.push('\n');
    }
    let v = viewpoint_of(&cloud.world_from_camera_or_identity());
    let data = match encoding {
        PcdEncoding::Ascii => "ascii",
        PcdEncoding::Binary => "binary",
        PcdEncoding::BinaryCompressed => "binary_compressed",
    };
    // Writing to a String cannot fail.
    let _ = write!(
        head,
        "VERSION 0.7\nFIELDS x y z\nSIZE {size} {size} {size}\nTYPE F F F\nCOUNT 1 1 1\n\
         WIDTH {n}\nHEIGHT 1\nVIEWPOINT {} {} {} {} {} {} {}\nPOINTS {n}\nDATA {data}\n",
        v[0], v[1], v[2], v[3], v[4], v[5], v[6]
    );
    let mut out = head.into_bytes();
    let push = |out: &mut Vec<u8>, c: f64| match scalar {
        Scalar::F32 => out.extend_from_slice(&(c as f32).to_le_bytes()),
        Scalar::F64 => out.extend_from_slice(&c.to_le_bytes()),
    };
    match encoding {
        PcdEncoding::Ascii => {
            let mut line = String::new();
            for p in &cloud.points {
                line.clear();
                let _ = match scalar {
                    Scalar::F32 => writeln!(line, "{} {} {}", p.x as f32, p.y as f32, p.z as f32),
                    Scalar::F64 => writeln!(line, "{} {} {}", p.x, p.y, p.z),
                };
                out.extend_from_slice(line.as_bytes());
            }
        }
        PcdEncoding::Binary => {
            out.reserve(n * 3 * value_bytes);
            for p in &cloud.points {
                push(&mut out, p.x);
                push(&mut out, p.y);
                push(&mut out, p.z);
            }
        }
        PcdEncoding::BinaryCompressed => {
            let mut raw = Vec::with_capacity(n * 3 * value_bytes);
            for axis in 0..3 {
                for p in &cloud.points {
                    push(&mut raw, p[axis]);
                }
            }
            let stream = if raw.is_empty() {
                Vec::new()
            } else {
                lzf::compress(&raw).unwrap_or_else(|_| lzf_literal_stream(&raw))
            };
            out.extend_from_slice(&(stream.len() as u32).to_le_bytes());
            out.extend_from_slice(&(raw.len() as u32).to_le_bytes());
            out.extend_from_slice(&stream);
        }
    }
    out
}

/// An LZF stream of literal runs only, for data that `lzf::compress` will not
/// shrink (it refuses rather than expand): each run is a control byte
/// `len − 1` (< 32) followed by `len` bytes.
pub(crate) fn lzf_literal_stream(raw: &[u8]) -> Vec<u8> {
    let mut out = Vec::with_capacity(raw.len() + raw.len() / 32 + 1);
    for chunk in raw.chunks(32) {
        out.push((chunk.len() - 1) as u8);
        out.extend_from_slice(chunk);
    }
    out
}
