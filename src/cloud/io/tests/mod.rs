//! Unit tests of the cloud readers and writers: hand-built files for each
//! format, encoding and type, each malformed case, and round trips.

use std::path::Path;

use super::pcd::write::{encode_pcd, lzf_literal_stream};
use super::ply::encode_ply;
use super::*;
use crate::cloud::{Cloud, CloudError, CloudFrame};
use crate::geom::{Isometry3, Point3, UnitQuaternion, Vector3};

// The PCD reader's tests; the PLY and XYZ readers', the round trips and the fuzz-like cases
// below.
mod pcd_format;

const PCD: &str = "bad/scan.pcd";
const PLY: &str = "bad/mesh.ply";
const XYZ: &str = "bad/points.xyz";

/// The message of a `Malformed` error, after checking it names the file.
fn malformed_message<T: std::fmt::Debug>(r: Result<T, CloudError>, file: &str) -> String {
    match r {
        Err(e @ CloudError::Malformed { .. }) => {
            let shown = e.to_string();
            assert!(shown.contains(file), "error {shown:?} does not name {file}");
            let CloudError::Malformed { message, .. } = e else {
                unreachable!()
            };
            message
        }
        other => panic!("expected Malformed, got {other:?}"),
    }
}

fn assert_malformed_pcd(bytes: &[u8], needle: &str) {
    let m = malformed_message(parse_pcd(bytes, Path::new(PCD)), PCD);
    assert!(m.contains(needle), "message {m:?} lacks {needle:?}");
}

fn assert_malformed_ply(bytes: &[u8], needle: &str) {
    let m = malformed_message(parse_ply(bytes, Path::new(PLY)), PLY);
    assert!(m.contains(needle), "message {m:?} lacks {needle:?}");
}

fn pcd_bytes(header: &str, body: &[u8]) -> Vec<u8> {
    let mut b = header.as_bytes().to_vec();
    b.extend_from_slice(body);
    b
}

fn xyz_header(points: usize, data: &str) -> String {
    format!(
        "VERSION 0.7\nFIELDS x y z\nSIZE 4 4 4\nTYPE F F F\nCOUNT 1 1 1\nWIDTH {points}\n\
         HEIGHT 1\nVIEWPOINT 0 0 0 1 0 0 0\nPOINTS {points}\nDATA {data}\n"
    )
}

fn f32_body(points: &[[f32; 3]]) -> Vec<u8> {
    points
        .iter()
        .flat_map(|p| p.iter().flat_map(|c| c.to_le_bytes()))
        .collect()
}

fn sample_cloud() -> Cloud {
    let points = (0..50)
        .map(|i| {
            let t = i as f64 * 0.137;
            Point3::new(t.sin() * 0.3, t.cos() * 0.1 - 0.05, 0.7 + t * 0.01)
        })
        .collect();
    Cloud::in_camera(points, None)
}

fn pose() -> Isometry3 {
    Isometry3::from_parts(
        Vector3::new(0.4, -0.2, 1.1).into(),
        UnitQuaternion::from_euler_angles(0.3, -1.2, 2.0),
    )
}

// ---------------------------------------------------------------- PLY

fn ply_be_by_hand() -> Vec<u8> {
    // A face element before the vertices (skipped) and doubles for x.
    let mut b = b"ply\nformat binary_big_endian 1.0\ncomment by hand\n\
        element face 2\nproperty list uchar int vertex_indices\n\
        element vertex 3\nproperty double x\nproperty float y\nproperty uchar red\nproperty float z\n\
        end_header\n"
        .to_vec();
    for face in [[0i32, 1, 2], [2, 1, 0]] {
        b.push(3);
        for i in face {
            b.extend_from_slice(&i.to_be_bytes());
        }
    }
    for (x, y, z) in [
        (0.1f64, 0.2f32, 0.3f32),
        (f64::NAN, 1.0, 1.0),
        (-1.5, 2.5, 3.5),
    ] {
        b.extend_from_slice(&x.to_be_bytes());
        b.extend_from_slice(&y.to_be_bytes());
        b.push(200);
        b.extend_from_slice(&z.to_be_bytes());
    }
    b
}

#[test]
fn ply_big_endian_by_hand() {
    let (cloud, report) = parse_ply(&ply_be_by_hand(), Path::new(PLY)).expect("valid");
    assert_eq!(
        cloud.points,
        vec![
            Point3::new(0.1, 0.2f32 as f64, 0.3f32 as f64),
            Point3::new(-1.5, 2.5, 3.5)
        ]
    );
    assert_eq!(report.num_non_finite, 1);
    assert_eq!(report.num_points_in_file, 3);
    assert_eq!(
        report.format,
        CloudFormat::Ply(PlyEncoding::BinaryBigEndian)
    );
    assert_eq!(cloud.world_from_camera, None);
}

#[test]
fn ply_ascii_with_faces_after() {
    let text = "ply\r\nformat ascii 1.0\r\nelement vertex 2\r\nproperty float x\r\nproperty float y\r\n\
                property float z\r\nproperty uchar red\r\nelement face 1\r\n\
                property list uchar int vertex_indices\r\nend_header\r\n1 2 3 255\r\n4 5 6 0\r\n3 0 1 1\r\n";
    let (cloud, report) = parse_ply(text.as_bytes(), Path::new(PLY)).expect("valid");
    assert_eq!(
        cloud.points,
        vec![Point3::new(1.0, 2.0, 3.0), Point3::new(4.0, 5.0, 6.0)]
    );
    assert_eq!(report.format, CloudFormat::Ply(PlyEncoding::Ascii));
}

#[test]
fn ply_malformed_cases() {
    let head = |props: &str, n: usize, fmt: &str| {
        format!("ply\nformat {fmt} 1.0\nelement vertex {n}\n{props}end_header\n")
    };
    let xyz = "property float x\nproperty float y\nproperty float z\n";
    assert_malformed_ply(b"", "empty file");
    assert_malformed_ply(b"PCD\n", "not a PLY file");
    assert_malformed_ply(
        head(xyz, 1, "ascii")
            .replace("format ascii 1.0\n", "")
            .as_bytes(),
        "no format line",
    );
    assert_malformed_ply(
        head(xyz, 1, "binary_middle_endian").as_bytes(),
        "unknown format",
    );
    assert_malformed_ply(
        head("property float x\nproperty float y\n", 1, "ascii").as_bytes(),
        "vertex element has no property \"z\"",
    );
    assert_malformed_ply(
        head(&format!("{xyz}property list uchar float n\n"), 1, "ascii").as_bytes(),
        "list property \"n\" in the vertex element",
    );
    assert_malformed_ply(
        head("property quad x\n", 1, "ascii").as_bytes(),
        "unknown property type \"quad\"",
    );
    assert_malformed_ply(
        b"ply\nformat ascii 1.0\nelement face 1\nend_header\n",
        "no vertex element",
    );
    assert_malformed_ply(
        b"ply\nformat ascii 1.0\nelement vertex 1\n",
        "without end_header",
    );
    let mut trunc = head(xyz, 3, "binary_little_endian").into_bytes();
    trunc.extend_from_slice(&[0u8; 30]);
    assert_malformed_ply(&trunc, "truncated body: 3 vertices × 12 bytes");
    let mut huge = head(xyz, usize::MAX / 4, "binary_little_endian").into_bytes();
    huge.extend_from_slice(&[0u8; 30]);
    assert_malformed_ply(&huge, "truncated body");
    let mut s = head(xyz, 2, "ascii");
    s.push_str("1 2 3\n");
    assert_malformed_ply(
        s.as_bytes(),
        "2 vertices declared but the file ends after 1",
    );
    let mut s = head(xyz, 1, "ascii");
    s.push_str("1 2\n");
    assert_malformed_ply(s.as_bytes(), "line 8: vertex 0 has 2 values, expected 3");
    // A face list running past the end of the file.
    let mut f = b"ply\nformat binary_little_endian 1.0\nelement face 1\n\
        property list uchar int idx\nelement vertex 0\nproperty float x\nproperty float y\n\
        property float z\nend_header\n"
        .to_vec();
    f.extend_from_slice(&[200, 0, 0]);
    assert_malformed_ply(&f, "truncated body: element \"face\" item 0");
    let bad_vp = format!(
        "ply\nformat ascii 1.0\ncomment pcagrasp viewpoint 0 0 0 3 0 0 0\n{}",
        &head(xyz, 0, "ascii")["ply\nformat ascii 1.0\n".len()..]
    );
    assert_malformed_ply(bad_vp.as_bytes(), "line 3: viewpoint quaternion");
}

// ---------------------------------------------------------------- XYZ

#[test]
fn xyz_whitespace_commas_comments() {
    let text = "# header comment\n1 2 3\n4,5,6 # trailing\n  7 ,\t8, 9, 255\n\nnan 1 1\n";
    let (cloud, report) = parse_xyz(text.as_bytes(), Path::new(XYZ)).expect("valid");
    assert_eq!(
        cloud.points,
        vec![
            Point3::new(1.0, 2.0, 3.0),
            Point3::new(4.0, 5.0, 6.0),
            Point3::new(7.0, 8.0, 9.0)
        ]
    );
    assert_eq!(report.num_points_in_file, 4);
    assert_eq!(report.num_non_finite, 1);
    assert_eq!(report.format, CloudFormat::Xyz);
}

#[test]
fn xyz_malformed_cases() {
    let m = |t: &[u8]| malformed_message(parse_xyz(t, Path::new(XYZ)), XYZ);
    assert!(m(b"").contains("empty file"));
    assert!(m(b"1 2 3\n1 2\n").contains("line 2: 2 values"));
    assert!(m(b"1 2 3\n1 x 3\n").contains("line 2: column y \"x\""));
    assert!(m(b"1 2 3\n\xff\xfe 1 2\n").contains("line 2 (byte offset 6): not text"));
}

// ---------------------------------------------------------------- round trips

fn assert_same_points_f32(a: &Cloud, b: &Cloud) {
    assert_eq!(a.len(), b.len());
    for (p, q) in a.points.iter().zip(&b.points) {
        for k in 0..3 {
            assert_eq!((p[k] as f32).to_bits(), (q[k] as f32).to_bits());
            assert_eq!(q[k], p[k] as f32 as f64, "read value is the written f32");
        }
    }
}

#[test]
fn round_trip_every_encoding_in_memory() {
    let clouds = [
        sample_cloud(),
        Cloud::in_world(sample_cloud().points, pose()),
        Cloud::in_camera(sample_cloud().points, Some(pose())),
        Cloud::in_camera(vec![], Some(pose())),
    ];
    for cloud in &clouds {
        for enc in [
            PcdEncoding::Ascii,
            PcdEncoding::Binary,
            PcdEncoding::BinaryCompressed,
        ] {
            for scalar in [Scalar::F32, Scalar::F64] {
                let bytes = encode_pcd(cloud, enc, scalar);
                let (back, report) = parse_pcd(&bytes, Path::new(PCD)).expect("own output reads");
                assert_eq!(report.format, CloudFormat::Pcd(enc));
                check_round_trip(cloud, &back, scalar);
            }
        }
        for enc in [
            PlyEncoding::Ascii,
            PlyEncoding::BinaryLittleEndian,
            PlyEncoding::BinaryBigEndian,
        ] {
            for scalar in [Scalar::F32, Scalar::F64] {
                let bytes = encode_ply(cloud, enc, scalar);
                let (back, report) = parse_ply(&bytes, Path::new(PLY)).expect("own output reads");
                assert_eq!(report.format, CloudFormat::Ply(enc));
                check_round_trip(cloud, &back, scalar);
            }
        }
    }
}

fn check_round_trip(cloud: &Cloud, back: &Cloud, scalar: Scalar) {
    match scalar {
        Scalar::F32 => assert_same_points_f32(cloud, back),
        Scalar::F64 => assert_eq!(cloud.points, back.points),
    }
    assert_eq!(back.frame, cloud.frame);
    match (cloud.world_from_camera, back.world_from_camera) {
        (Some(a), Some(b)) => {
            assert_eq!(a.translation.vector, b.translation.vector);
            approx::assert_abs_diff_eq!(a.rotation.angle_to(&b.rotation), 0.0, epsilon = 1e-7);
        }
        (a, b) => assert_eq!(a, b),
    }
}

#[test]
fn lzf_literal_fallback_decodes() {
    // Random-looking bytes that lzf::compress refuses to shrink.
    let raw: Vec<u8> = (0..1000u32)
        .map(|i| (i.wrapping_mul(2654435761) >> 13) as u8)
        .collect();
    let stream = lzf_literal_stream(&raw);
    assert_eq!(
        lzf::decompress(&stream, raw.len()).expect("valid stream"),
        raw
    );
}

mod fuzz_like {
    use super::*;
    use proptest::prelude::*;

    fn parse_all(bytes: &[u8]) {
        let _ = parse_pcd(bytes, Path::new(PCD));
        let _ = parse_ply(bytes, Path::new(PLY));
        let _ = parse_xyz(bytes, Path::new(XYZ));
    }

    fn seeds() -> Vec<Vec<u8>> {
        let c = Cloud::in_world(sample_cloud().points, pose());
        let mut v = vec![ply_be_by_hand()];
        for enc in [
            PcdEncoding::Ascii,
            PcdEncoding::Binary,
            PcdEncoding::BinaryCompressed,
        ] {
            v.push(encode_pcd(&c, enc, Scalar::F32));
        }
        for enc in [PlyEncoding::Ascii, PlyEncoding::BinaryLittleEndian] {
            v.push(encode_ply(&c, enc, Scalar::F64));
        }
        v
    }

    proptest! {
        #![proptest_config(ProptestConfig { cases: 256, ..ProptestConfig::default() })]

        #[test]
        fn random_bytes_never_panic(bytes in proptest::collection::vec(any::<u8>(), 0..512)) {
            parse_all(&bytes);
        }

        #[test]
        fn random_header_lines_never_panic(
            lines in proptest::collection::vec(
                prop_oneof![
                    Just("ply".to_string()),
                    Just("format binary_little_endian 1.0".to_string()),
                    Just("element vertex 4".to_string()),
                    Just("property float x".to_string()),
                    Just("property list uchar int x".to_string()),
                    Just("end_header".to_string()),
                    Just("FIELDS x y z".to_string()),
                    Just("SIZE 4 4 4".to_string()),
                    Just("TYPE F F F".to_string()),
                    Just("DATA binary_compressed".to_string()),
                    "[A-Z]{3,6} [0-9 .]{0,12}",
                    "[0-9 ,#.e-]{0,20}",
                ],
                0..14),
            tail in proptest::collection::vec(any::<u8>(), 0..64),
        ) {
            let mut bytes = lines.join("\n").into_bytes();
            bytes.push(b'\n');
            bytes.extend_from_slice(&tail);
            parse_all(&bytes);
        }

        #[test]
        fn mutated_real_files_never_panic(
            which in 0usize..6,
            edits in proptest::collection::vec((any::<prop::sample::Index>(), any::<u8>()), 1..8),
            cut in any::<prop::sample::Index>(),
            truncate in any::<bool>(),
        ) {
            let mut bytes = seeds()[which].clone();
            for (at, value) in edits {
                let i = at.index(bytes.len());
                bytes[i] = value;
            }
            if truncate {
                bytes.truncate(cut.index(bytes.len()));
            }
            parse_all(&bytes);
        }
    }
}

/// The binary prints errors as anyhow's `{:#}` chain (`pcagrasp plan
/// missing.pcd`): the OS message must appear once, after the file name.
#[test]
fn missing_file_names_the_os_error_once() {
    let dir = tempfile::tempdir().expect("temp dir");
    let path = dir.path().join("missing.pcd");
    let err = read_cloud(&path).expect_err("no such file");
    let shown = format!("{:#}", anyhow::Error::from(err));
    let os_message = std::fs::read(&path).expect_err("no such file").to_string();
    assert_eq!(shown.matches(&os_message).count(), 1, "{shown:?}");
    assert!(shown.starts_with(&path.display().to_string()), "{shown:?}");
}
