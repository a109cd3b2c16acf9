//! Unit tests of the PCD reader: every encoding (ascii, binary, binary_compressed), mixed
//! types and counts, the VIEWPOINT as `world_from_camera`, legacy headers, and each malformed
//! case. The helpers are the parent module's.

use std::path::Path;

use super::*;
#[test]
fn pcd_binary_reads_points_and_drops_nan() {
    let body = f32_body(&[[1.0, 2.0, 3.0], [f32::NAN, 0.0, 0.0], [-0.5, 0.25, 4.0]]);
    let (cloud, report) =
        parse_pcd(&pcd_bytes(&xyz_header(3, "binary"), &body), Path::new(PCD)).expect("valid file");
    assert_eq!(
        cloud.points,
        vec![Point3::new(1.0, 2.0, 3.0), Point3::new(-0.5, 0.25, 4.0)]
    );
    assert_eq!(report.num_points_in_file, 3);
    assert_eq!(report.num_non_finite, 1);
    assert_eq!(report.organized, None);
    assert_eq!(report.format, CloudFormat::Pcd(PcdEncoding::Binary));
    assert_eq!(cloud.frame, CloudFrame::Camera);
    assert_eq!(
        cloud.world_from_camera, None,
        "identity viewpoint = unknown"
    );
}

#[test]
fn pcd_ascii_reads_nan_and_inf_as_non_finite() {
    let text = "0.1 0.2 0.3\nnan nan nan\n1 inf 2\n\n4 5 6\n";
    let (cloud, report) = parse_pcd(
        &pcd_bytes(&xyz_header(4, "ascii"), text.as_bytes()),
        Path::new(PCD),
    )
    .expect("valid file");
    assert_eq!(cloud.len(), 2);
    assert_eq!(
        cloud.points[0],
        Point3::new(0.1f32 as f64, 0.2f32 as f64, 0.3f32 as f64)
    );
    assert_eq!(report.num_non_finite, 2);
    assert_eq!(report.num_points_in_file, 4);
}

#[test]
fn pcd_mixed_types_and_counts() {
    // x F8, padding U1 ×3, y I2, rgba U4, z U4 (integers as coordinates).
    let header = "FIELDS x _ y rgba z\nSIZE 8 1 2 4 4\nTYPE F U I U U\nCOUNT 1 3 1 1 1\n\
                  WIDTH 2\nHEIGHT 1\nPOINTS 2\nDATA binary\n";
    let mut body = Vec::new();
    for (x, y, z) in [(0.123456789012345f64, -7i16, 9u32), (1e300, 300, 0)] {
        body.extend_from_slice(&x.to_le_bytes());
        body.extend_from_slice(&[1, 2, 3]);
        body.extend_from_slice(&y.to_le_bytes());
        body.extend_from_slice(&0xff00ff00u32.to_le_bytes());
        body.extend_from_slice(&z.to_le_bytes());
    }
    let (cloud, _) = parse_pcd(&pcd_bytes(header, &body), Path::new(PCD)).expect("valid");
    assert_eq!(
        cloud.points,
        vec![
            Point3::new(0.123456789012345, -7.0, 9.0),
            Point3::new(1e300, 300.0, 0.0)
        ]
    );
}

#[test]
fn pcd_compressed_with_rgba_and_organized() {
    // 2 × 2 organized, fields x y z rgba stored field after field.
    let pts = [
        [0.0f32, 0.0, 1.0],
        [f32::NAN; 3],
        [0.5, -0.5, 1.5],
        [1.0, 1.0, 2.0],
    ];
    let mut raw = Vec::new();
    for axis in 0..3 {
        for p in &pts {
            raw.extend_from_slice(&p[axis].to_le_bytes());
        }
    }
    for i in 0..4u32 {
        raw.extend_from_slice(&(i * 1000).to_le_bytes());
    }
    let stream = lzf::compress(&raw).unwrap_or_else(|_| lzf_literal_stream(&raw));
    let header = "FIELDS x y z rgba\nSIZE 4 4 4 4\nTYPE F F F U\nCOUNT 1 1 1 1\nWIDTH 2\n\
                  HEIGHT 2\nVIEWPOINT 0 0 0 1 0 0 0\nPOINTS 4\nDATA binary_compressed\n";
    let mut body = (stream.len() as u32).to_le_bytes().to_vec();
    body.extend_from_slice(&(raw.len() as u32).to_le_bytes());
    body.extend_from_slice(&stream);
    let (cloud, report) = parse_pcd(&pcd_bytes(header, &body), Path::new(PCD)).expect("valid");
    assert_eq!(cloud.len(), 3);
    assert_eq!(cloud.points[1], Point3::new(0.5, -0.5, 1.5));
    assert_eq!(report.organized, Some((2, 2)));
    assert_eq!(report.num_non_finite, 1);
    assert_eq!(
        report.format,
        CloudFormat::Pcd(PcdEncoding::BinaryCompressed)
    );
}

#[test]
fn pcd_viewpoint_is_world_from_camera() {
    let h = xyz_header(1, "ascii").replace("VIEWPOINT 0 0 0 1 0 0 0", "VIEWPOINT 1 2 3 0 1 0 0");
    let (cloud, _) = parse_pcd(&pcd_bytes(&h, b"0 0 1\n"), Path::new(PCD)).expect("valid");
    let pose = cloud.world_from_camera.expect("non-identity viewpoint");
    // 180° about x: camera +Z (forward) is world −Z, +Y is −Y.
    let p = pose * Point3::new(0.0, 1.0, 1.0);
    assert!((p - Point3::new(1.0, 1.0, 2.0)).norm() < 1e-12, "{p}");
    assert_eq!(cloud.camera_in_world(), Point3::new(1.0, 2.0, 3.0));
}

#[test]
fn pcd_viewpoint_quaternion_normalised_or_rejected() {
    let near =
        xyz_header(1, "ascii").replace("VIEWPOINT 0 0 0 1 0 0 0", "VIEWPOINT 0 0 0 0 1.0005 0 0");
    let (cloud, _) = parse_pcd(&pcd_bytes(&near, b"0 0 1\n"), Path::new(PCD)).expect("normalised");
    let q = cloud.world_from_camera.expect("rotation").rotation;
    approx::assert_abs_diff_eq!(q.quaternion().norm(), 1.0, epsilon = 1e-12);
    approx::assert_abs_diff_eq!(q.angle(), std::f64::consts::PI, epsilon = 1e-9);
    let far = xyz_header(1, "ascii").replace("VIEWPOINT 0 0 0 1 0 0 0", "VIEWPOINT 0 0 0 0 2 0 0");
    assert_malformed_pcd(&pcd_bytes(&far, b"0 0 1\n"), "norm 2");
}

#[test]
fn pcd_malformed_cases() {
    let body3 = f32_body(&[[1.0, 2.0, 3.0]; 3]);
    assert_malformed_pcd(b"", "empty file");
    // Truncated binary body: 3 points declared, 2.5 given.
    assert_malformed_pcd(
        &pcd_bytes(&xyz_header(3, "binary"), &body3[..30]),
        "truncated body",
    );
    // Truncated ascii body.
    assert_malformed_pcd(
        &pcd_bytes(&xyz_header(3, "ascii"), b"1 2 3\n4 5 6\n"),
        "only 2 data lines",
    );
    assert_malformed_pcd(
        &pcd_bytes(&xyz_header(1, "ascii"), b"1 2 3\n4 5 6\n"),
        "more data lines",
    );
    assert_malformed_pcd(
        &pcd_bytes(&xyz_header(1, "ascii"), b"1 2\n"),
        "line 11: 2 values, expected 3",
    );
    assert_malformed_pcd(
        &pcd_bytes(&xyz_header(1, "ascii"), b"1 abc 3\n"),
        "field \"y\"",
    );
    // Header/field mismatches.
    let h = xyz_header(3, "binary");
    assert_malformed_pcd(
        &pcd_bytes(&h.replace("SIZE 4 4 4", "SIZE 4 4"), &body3),
        "SIZE has 2 entries but FIELDS has 3",
    );
    assert_malformed_pcd(
        &pcd_bytes(&h.replace("TYPE F F F", "TYPE F F"), &body3),
        "TYPE has 2 entries",
    );
    assert_malformed_pcd(
        &pcd_bytes(&h.replace("COUNT 1 1 1", "COUNT 1 1 1 1"), &body3),
        "COUNT has 4 entries",
    );
    assert_malformed_pcd(
        &pcd_bytes(&h.replace("WIDTH 3", "WIDTH 2"), &body3),
        "WIDTH × HEIGHT = 2 × 1 = 2 but POINTS = 3",
    );
    assert_malformed_pcd(
        &pcd_bytes(&h.replace("TYPE F F F", "TYPE F Q F"), &body3),
        "unknown TYPE \"Q\"",
    );
    assert_malformed_pcd(
        &pcd_bytes(&h.replace("SIZE 4 4 4", "SIZE 4 2 4"), &body3),
        "TYPE F with SIZE 2",
    );
    assert_malformed_pcd(
        &pcd_bytes(&h.replace("DATA binary", "DATA lzma"), &body3),
        "unknown DATA \"lzma\"",
    );
    assert_malformed_pcd(
        &pcd_bytes(&h.replace("FIELDS x y z", "FIELDS x y w"), &body3),
        "no field \"z\"",
    );
    assert_malformed_pcd(
        &pcd_bytes(&h.replace("COUNT 1 1 1", "COUNT 3 1 1"), &body3),
        "field \"x\" has COUNT 3",
    );
    assert_malformed_pcd(
        &pcd_bytes(&h.replace("DATA binary\n", ""), &body3),
        "is the DATA line missing?",
    );
    assert_malformed_pcd(
        h.replace("DATA binary\n", "").as_bytes(),
        "without a DATA line",
    );
    assert_malformed_pcd(
        &pcd_bytes(&h.replace("VERSION", "VERSON"), &body3),
        "line 1: unknown header keyword",
    );
    assert_malformed_pcd(
        &pcd_bytes(&h.replace("POINTS 3", "POINTS three"), &body3),
        "line 9: POINTS \"three\"",
    );
}

#[test]
fn pcd_absurd_counts_fail_without_allocating() {
    // 10^15 points of 12 bytes in a 36-byte body: refused from the file length.
    let n = 1_000_000_000_000_000usize;
    let body = f32_body(&[[1.0, 2.0, 3.0]; 3]);
    assert_malformed_pcd(
        &pcd_bytes(&xyz_header(n, "binary"), &body),
        "truncated body",
    );
    // Overflow of POINTS × point size.
    assert_malformed_pcd(
        &pcd_bytes(&xyz_header(usize::MAX, "binary"), &body),
        "overflows",
    );
    // Ascii: a huge POINTS with three lines is a truncated body, not a huge buffer.
    assert_malformed_pcd(
        &pcd_bytes(&xyz_header(n, "ascii"), b"1 2 3\n"),
        "truncated body",
    );
    // Compressed: sizes that cannot come from the stream.
    let h = xyz_header(100_000_000, "binary_compressed");
    let mut b = 1200u32.to_le_bytes().to_vec();
    b.extend_from_slice(&1_200_000_000u32.to_le_bytes());
    b.extend_from_slice(&[0u8; 1200]);
    assert_malformed_pcd(&pcd_bytes(&h, &b), "cannot expand");
}

#[test]
fn pcd_compressed_malformed_cases() {
    let h = xyz_header(2, "binary_compressed");
    let raw = f32_body(&[[1.0, 2.0, 3.0], [4.0, 5.0, 6.0]]);
    let stream = lzf_literal_stream(&raw);
    let with = |c: u32, u: u32, s: &[u8]| {
        let mut b = c.to_le_bytes().to_vec();
        b.extend_from_slice(&u.to_le_bytes());
        b.extend_from_slice(s);
        pcd_bytes(&h, &b)
    };
    let ok = with(stream.len() as u32, 24, &stream);
    assert_eq!(parse_pcd(&ok, Path::new(PCD)).expect("valid").0.len(), 2);
    assert_malformed_pcd(&pcd_bytes(&h, &[1, 0, 0]), "needs 8 bytes of sizes");
    assert_malformed_pcd(
        &with(1000, 24, &stream),
        "compressed size 1000 bytes is larger than the rest of the file",
    );
    assert_malformed_pcd(
        &with(stream.len() as u32, 28, &stream),
        "does not match POINTS × point size",
    );
    // A back reference before the start of the output.
    assert_malformed_pcd(&with(3, 24, &[0xe0, 0x10, 0xff]), "LZF stream corrupt");
    // A stream that ends early.
    assert_malformed_pcd(&with(9, 24, &stream[..9]), "LZF stream corrupt");
}

#[test]
fn pcd_legacy_header_without_count_and_width_crlf() {
    let text = "# v0.5-style\r\nFIELDS x y z\r\nSIZE 4 4 4\r\nTYPE F F F\r\nPOINTS 2\r\n\
                DATA ascii\r\n1 2 3\r\n4 5 6\r\n";
    let (cloud, report) = parse_pcd(text.as_bytes(), Path::new(PCD)).expect("valid");
    assert_eq!(
        cloud.points,
        vec![Point3::new(1.0, 2.0, 3.0), Point3::new(4.0, 5.0, 6.0)]
    );
    assert_eq!(report.organized, None);
}

#[test]
fn pcd_frame_world_comment_is_honoured() {
    let h = format!("# pcagrasp frame world\n{}", xyz_header(1, "ascii"));
    let (cloud, _) = parse_pcd(&pcd_bytes(&h, b"0 0 0\n"), Path::new(PCD)).expect("valid");
    assert_eq!(cloud.frame, CloudFrame::World);
    assert_eq!(cloud.world_from_camera, Some(Isometry3::identity()));
}
