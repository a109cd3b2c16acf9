//! Cloud IO at the file boundary: every real scan in `../shared/data/clouds`
//! reads with the counts and boxes of `shared/data/PROVENANCE.md`, writers
//! round-trip through real files, and bad files fail with the file's name.

mod common;

use std::path::Path;

use common::{shared_cloud as cloud_path, shared_data_dir as data_dir};
use pcagrasp::cloud::io::{
    CloudFormat, PcdEncoding, PlyEncoding, Scalar, parse_pcd, read_cloud, write_cloud, write_pcd,
    write_pcd_with, write_ply, write_ply_with,
};
use pcagrasp::cloud::{Cloud, CloudError, CloudFrame};
use pcagrasp::geom::{Isometry3, Point3, UnitQuaternion, Vector3};

/// Axis-aligned box of a cloud: (min, max), metres.
fn bounding_box(cloud: &Cloud) -> ([f64; 3], [f64; 3]) {
    let mut lo = [f64::INFINITY; 3];
    let mut hi = [f64::NEG_INFINITY; 3];
    for p in &cloud.points {
        for k in 0..3 {
            lo[k] = lo[k].min(p[k]);
            hi[k] = hi[k].max(p[k]);
        }
    }
    (lo, hi)
}

fn assert_close(what: &str, got: f64, want: f64, tol: f64) {
    assert!(
        (got - want).abs() <= tol,
        "{what}: got {got:.4}, PROVENANCE says {want} (tolerance {tol})"
    );
}

/// PROVENANCE.md gives box sizes to the millimetre: within 1 mm.
const MM: f64 = 1e-3;
/// ... and scene box bounds to the centimetre: within half a centimetre,
/// their rounding (each bound is also checked against the 1 mm sizes where
/// PROVENANCE gives them).
const HALF_CM: f64 = 5e-3;

#[test]
fn milk_pcd_matches_provenance() {
    let (cloud, report) = read_cloud(&cloud_path("milk.pcd")).expect("milk.pcd reads");
    assert_eq!(cloud.len(), 13_704);
    assert_eq!(report.num_points_in_file, 13_704);
    assert_eq!(report.num_non_finite, 0);
    assert_eq!(report.organized, None);
    assert_eq!(
        report.format,
        CloudFormat::Pcd(PcdEncoding::BinaryCompressed)
    );
    assert_eq!(cloud.frame, CloudFrame::Camera);
    assert_eq!(
        cloud.world_from_camera, None,
        "VIEWPOINT 0 0 0 1 0 0 0 = unknown"
    );
    let (lo, hi) = bounding_box(&cloud);
    for (k, size) in [0.154, 0.252, 0.177].into_iter().enumerate() {
        assert_close("milk box size", hi[k] - lo[k], size, MM);
    }
    assert_close("milk z min", lo[2], 0.71, HALF_CM);
    assert_close("milk z max", hi[2], 0.89, HALF_CM);
}

#[test]
fn milk_scene_matches_provenance() {
    let (cloud, report) =
        read_cloud(&cloud_path("milk_cartoon_all_small_clorox.pcd")).expect("scene reads");
    assert_eq!(report.num_points_in_file, 307_200);
    assert_eq!(cloud.len(), 241_407);
    assert_eq!(report.num_non_finite, 65_793);
    assert_eq!(report.organized, Some((640, 480)));
    assert_eq!(
        report.format,
        CloudFormat::Pcd(PcdEncoding::BinaryCompressed)
    );
    assert_eq!(cloud.world_from_camera, None);
    let (lo, hi) = bounding_box(&cloud);
    let want = [(-1.06, 1.15), (-0.87, 0.22), (0.50, 2.06)];
    for (k, (a, b)) in want.into_iter().enumerate() {
        assert_close("scene min", lo[k], a, HALF_CM);
        assert_close("scene max", hi[k], b, HALF_CM);
    }
}

#[test]
fn mug_scene_matches_provenance_and_viewpoint() {
    let (cloud, report) =
        read_cloud(&cloud_path("table_scene_mug_stereo_textured.pcd")).expect("mug scene reads");
    assert_eq!(report.num_points_in_file, 307_200);
    assert_eq!(cloud.len(), 209_280);
    assert_eq!(report.num_non_finite, 97_920);
    assert_eq!(report.organized, Some((640, 480)));
    let (lo, hi) = bounding_box(&cloud);
    let want = [(-0.46, 0.72), (-0.51, 0.18), (0.69, 2.59)];
    for (k, (a, b)) in want.into_iter().enumerate() {
        assert_close("mug scene min", lo[k], a, HALF_CM);
        assert_close("mug scene max", hi[k], b, HALF_CM);
    }
    // VIEWPOINT 0 0 0 0 1 0 0: w = 0, x = 1, a 180° turn about x.
    let pose = cloud
        .world_from_camera
        .expect("non-identity VIEWPOINT is a pose");
    let want = UnitQuaternion::from_axis_angle(&Vector3::x_axis(), std::f64::consts::PI);
    assert!(pose.rotation.angle_to(&want) < 1e-12);
    assert_eq!(pose.translation.vector, Vector3::zeros());
    let forward = pose * Vector3::z();
    assert!((forward - Vector3::new(0.0, 0.0, -1.0)).norm() < 1e-12);
}

#[test]
fn table_mug_ascii_matches_provenance() {
    let (cloud, report) = read_cloud(&cloud_path("table_mug.pcd")).expect("table_mug reads");
    assert_eq!(report.format, CloudFormat::Pcd(PcdEncoding::Ascii));
    assert_eq!(cloud.len(), 104_444);
    assert_eq!(report.num_non_finite, 0);
    let (lo, hi) = bounding_box(&cloud);
    for (k, size) in [0.466, 0.194, 0.298].into_iter().enumerate() {
        assert_close("table_mug box size", hi[k] - lo[k], size, MM);
    }
    assert_close("table_mug z min", lo[2], 0.69, HALF_CM);
    assert_close("table_mug z max", hi[2], 0.99, HALF_CM);
    assert!(cloud.world_from_camera.is_some(), "VIEWPOINT 0 0 0 0 1 0 0");
}

#[test]
fn every_shared_cloud_reads() {
    let mut num_files = 0;
    for entry in std::fs::read_dir(data_dir().join("clouds")).expect("clouds folder") {
        let path = entry.expect("dir entry").path();
        let (cloud, report) = read_cloud(&path).unwrap_or_else(|e| panic!("{e}"));
        assert!(!cloud.is_empty(), "{}", path.display());
        assert_eq!(
            cloud.len() + report.num_non_finite,
            report.num_points_in_file,
            "{}",
            path.display()
        );
        assert!(
            cloud
                .points
                .iter()
                .all(|p| p.coords.iter().all(|c| c.is_finite()))
        );
        num_files += 1;
    }
    assert_eq!(num_files, 4, "PROVENANCE lists four clouds");
}

fn pose() -> Isometry3 {
    Isometry3::from_parts(
        Vector3::new(0.1, 0.5, 1.2).into(),
        UnitQuaternion::from_euler_angles(-2.0, 0.4, 0.9),
    )
}

fn assert_round_trip(written: &Cloud, read: &Cloud, scalar: Scalar) {
    assert_eq!(written.len(), read.len());
    for (p, q) in written.points.iter().zip(&read.points) {
        for k in 0..3 {
            let want = match scalar {
                Scalar::F32 => p[k] as f32 as f64,
                Scalar::F64 => p[k],
            };
            assert_eq!(q[k].to_bits(), want.to_bits());
        }
    }
    assert_eq!(read.frame, written.frame);
    match (written.world_from_camera, read.world_from_camera) {
        (Some(a), Some(b)) => {
            assert_eq!(a.translation.vector, b.translation.vector);
            assert!(a.rotation.angle_to(&b.rotation) < 1e-7);
        }
        (a, b) => assert_eq!(a, b),
    }
}

#[test]
fn files_round_trip_for_every_encoding() {
    let dir = tempfile::tempdir().expect("tempdir");
    let (milk, _) = read_cloud(&cloud_path("milk.pcd")).expect("milk.pcd");
    let mut shifted = milk.points.clone();
    for p in &mut shifted {
        *p += Vector3::new(1.0 / 3.0, 0.0, 1e-9); // values an f32 cannot hold
    }
    let clouds = [
        milk.clone(),
        Cloud::in_world(shifted.clone(), pose()),
        Cloud::in_camera(shifted, Some(pose())),
    ];
    for (i, cloud) in clouds.iter().enumerate() {
        for scalar in [Scalar::F32, Scalar::F64] {
            for enc in [
                PcdEncoding::Ascii,
                PcdEncoding::Binary,
                PcdEncoding::BinaryCompressed,
            ] {
                let path = dir.path().join(format!("c{i}_{enc:?}_{scalar:?}.pcd"));
                write_pcd_with(&path, cloud, enc, scalar).expect("write");
                let (back, report) = read_cloud(&path).expect("read back");
                assert_eq!(report.format, CloudFormat::Pcd(enc));
                assert_round_trip(cloud, &back, scalar);
            }
            for enc in [
                PlyEncoding::Ascii,
                PlyEncoding::BinaryLittleEndian,
                PlyEncoding::BinaryBigEndian,
            ] {
                let path = dir.path().join(format!("c{i}_{enc:?}_{scalar:?}.PLY"));
                write_ply_with(&path, cloud, enc, scalar).expect("write");
                let (back, report) = read_cloud(&path).expect("read back");
                assert_eq!(report.format, CloudFormat::Ply(enc));
                assert_round_trip(cloud, &back, scalar);
            }
        }
    }
    // Only the files themselves: no temporary file left behind.
    let leftovers: Vec<_> = std::fs::read_dir(dir.path())
        .expect("dir")
        .filter_map(|e| e.ok())
        .filter(|e| e.file_name().to_string_lossy().contains(".tmp"))
        .collect();
    assert!(leftovers.is_empty(), "{leftovers:?}");
}

#[test]
fn write_cloud_picks_format_by_extension() {
    let dir = tempfile::tempdir().expect("tempdir");
    let cloud = Cloud::in_world(
        vec![Point3::new(0.1, 0.2, 0.3), Point3::new(-1.0, 2.0, 1e-3)],
        pose(),
    );
    for (name, format) in [
        ("a.pcd", CloudFormat::Pcd(PcdEncoding::Binary)),
        ("b.Ply", CloudFormat::Ply(PlyEncoding::BinaryLittleEndian)),
        ("c.xyz", CloudFormat::Xyz),
        ("d.TXT", CloudFormat::Xyz),
    ] {
        let path = dir.path().join(name);
        write_cloud(&path, &cloud).expect("write");
        let (back, report) = read_cloud(&path).expect("read");
        assert_eq!(report.format, format, "{name}");
        assert_eq!(back.len(), 2);
        if format == CloudFormat::Xyz {
            assert_eq!(back.points, cloud.points, "XYZ text keeps every f64 bit");
            assert_eq!(back.frame, CloudFrame::Camera, "XYZ carries no frame");
        } else {
            assert_round_trip(&cloud, &back, Scalar::F32);
        }
    }
    // Overwriting an existing file works (rename over it).
    write_ply(&dir.path().join("b.Ply"), &cloud, PlyEncoding::Ascii).expect("overwrite");
    write_pcd(&dir.path().join("a.pcd"), &cloud, PcdEncoding::Ascii).expect("overwrite");
    assert!(matches!(
        write_cloud(&dir.path().join("e.obj"), &cloud),
        Err(CloudError::UnknownFormat { .. })
    ));
    assert!(matches!(
        read_cloud(&dir.path().join("e.las")),
        Err(CloudError::UnknownFormat { .. })
    ));
    assert!(matches!(
        read_cloud(&dir.path().join("missing.pcd")),
        Err(CloudError::Io { .. })
    ));
}

fn expect_malformed(path: &Path) -> String {
    match read_cloud(path) {
        Err(e @ CloudError::Malformed { .. }) => {
            let shown = e.to_string();
            assert!(
                shown.contains(&path.display().to_string()),
                "{shown:?} does not name {}",
                path.display()
            );
            shown
        }
        other => panic!("{}: expected Malformed, got {other:?}", path.display()),
    }
}

#[test]
fn bad_files_name_the_file_and_the_problem() {
    let dir = tempfile::tempdir().expect("tempdir");
    let milk = std::fs::read(cloud_path("milk.pcd")).expect("milk.pcd");
    let data_at = milk
        .windows(23)
        .position(|w| w == b"DATA binary_compressed\n")
        .expect("milk.pcd is binary_compressed")
        + 23;
    let cases: Vec<(&str, Vec<u8>, &str)> = vec![
        ("empty.pcd", vec![], "empty file"),
        ("empty.ply", vec![], "empty file"),
        ("empty.xyz", vec![], "empty file"),
        (
            "half.pcd",
            milk[..milk.len() / 2].to_vec(),
            "larger than the rest of the file",
        ),
        (
            "header_only.pcd",
            milk[..data_at].to_vec(),
            "binary_compressed needs 8 bytes",
        ),
        ("wrong.ply", milk.clone(), "not a PLY file"),
    ];
    for (name, bytes, needle) in cases {
        let path = dir.path().join(name);
        std::fs::write(&path, &bytes).expect("write");
        let shown = expect_malformed(&path);
        assert!(shown.contains(needle), "{shown:?} lacks {needle:?}");
    }
    // A corrupt LZF stream inside an otherwise intact scan.
    let mut corrupt = milk.clone();
    for b in &mut corrupt[data_at + 8..data_at + 40] {
        *b = 0xff;
    }
    let path = dir.path().join("corrupt.pcd");
    std::fs::write(&path, &corrupt).expect("write");
    let shown = expect_malformed(&path);
    assert!(shown.contains("LZF stream corrupt"), "{shown}");
}

/// A 10-million-point binary PCD (120 MB, with one NaN point in ten) reads
/// with memory proportional to the file: the bytes, plus 24 bytes per
/// finite point.
#[test]
fn ten_million_point_binary_pcd_reads() {
    use std::io::Write;
    let n: usize = 10_000_000;
    let dir = tempfile::tempdir().expect("tempdir");
    let path = dir.path().join("big.pcd");
    {
        let file = std::fs::File::create(&path).expect("create");
        let mut w = std::io::BufWriter::new(file);
        write!(
            w,
            "VERSION 0.7\nFIELDS x y z\nSIZE 4 4 4\nTYPE F F F\nCOUNT 1 1 1\nWIDTH {n}\nHEIGHT 1\n\
             VIEWPOINT 0 0 0 1 0 0 0\nPOINTS {n}\nDATA binary\n"
        )
        .expect("header");
        for i in 0..n {
            let x = if i % 10 == 9 {
                f32::NAN
            } else {
                i as f32 * 1e-6
            };
            for c in [x, 0.5, 1.0 + (i % 1000) as f32 * 1e-3] {
                w.write_all(&c.to_le_bytes()).expect("body");
            }
        }
        w.flush().expect("flush");
    }
    let (cloud, report) = read_cloud(&path).expect("10M points read");
    assert_eq!(report.num_points_in_file, n);
    assert_eq!(report.num_non_finite, n / 10);
    assert_eq!(cloud.len(), n - n / 10);
    assert_eq!(
        cloud.points.capacity(),
        n,
        "one allocation, sized by POINTS"
    );
    assert_eq!(
        cloud.points[12_345],
        Point3::new(
            (13_716f32 * 1e-6) as f64,
            0.5,
            (1.0f32 + 716f32 * 1e-3) as f64
        )
    );
}

#[test]
fn absurd_header_counts_are_rejected_before_allocating() {
    let head = |n: &str| {
        format!(
            "VERSION 0.7\nFIELDS x y z\nSIZE 4 4 4\nTYPE F F F\nCOUNT 1 1 1\nWIDTH {n}\nHEIGHT 1\n\
             POINTS {n}\nDATA binary\n"
        )
    };
    let mut bytes = head("400000000000000").into_bytes();
    bytes.extend_from_slice(&[0u8; 48]);
    let err = parse_pcd(&bytes, Path::new("absurd.pcd")).expect_err("must fail");
    assert!(err.to_string().contains("absurd.pcd"), "{err}");
    assert!(err.to_string().contains("truncated body"), "{err}");
}

mod mutated_real_scans {
    use super::*;
    use proptest::prelude::*;

    proptest! {
        #![proptest_config(ProptestConfig { cases: 96, ..ProptestConfig::default() })]

        /// Byte edits in the header (and the LZF sizes just after it) of a
        /// real binary_compressed scan and of the ascii scan's first lines,
        /// then an optional truncation: a cloud or a `Malformed` error naming
        /// the file, never a panic.
        #[test]
        fn mutated_real_headers_never_panic(
            ascii in any::<bool>(),
            edits in proptest::collection::vec((0usize..240, any::<u8>()), 1..6),
            cut in any::<prop::sample::Index>(),
            truncate in any::<bool>(),
        ) {
            let name = if ascii { "table_mug.pcd" } else { "milk.pcd" };
            let full = std::fs::read(cloud_path(name)).expect("shared cloud");
            // Keep the ascii scan short: its header and 200 lines.
            let mut bytes = if ascii { full[..8_000].to_vec() } else { full };
            for (at, value) in edits {
                bytes[at] = value;
            }
            if truncate {
                bytes.truncate(cut.index(bytes.len()));
            }
            let path = Path::new("mutated.pcd");
            match parse_pcd(&bytes, path) {
                Ok((cloud, report)) => {
                    prop_assert_eq!(cloud.len() + report.num_non_finite, report.num_points_in_file);
                }
                Err(CloudError::Malformed { path: p, message }) => {
                    prop_assert_eq!(p.as_path(), path);
                    prop_assert!(!message.is_empty());
                }
                Err(other) => prop_assert!(false, "unexpected error {other:?}"),
            }
        }
    }
}
