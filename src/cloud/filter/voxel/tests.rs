use super::*;
use crate::cloud::filter::test_support::assert_near;
use rand::seq::SliceRandom;
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

fn params(size: f64) -> VoxelGridParams {
    VoxelGridParams { voxel_size_m: size }
}

#[test]
fn centroids_of_a_known_set_in_key_order() {
    // Grid anchored at the box minimum (0, 0, 0), 1 m voxels.
    let points = [
        Point3::new(1.5, 0.2, 0.0), // voxel (1,0,0)
        Point3::new(0.0, 0.0, 0.0), // voxel (0,0,0)
        Point3::new(0.5, 0.5, 0.5), // voxel (0,0,0)
        Point3::new(1.9, 0.4, 0.2), // voxel (1,0,0)
        Point3::new(0.2, 1.2, 2.0), // voxel (0,1,2): the box max
    ];
    let out = voxel_grid(&points, &params(1.0));
    assert_eq!(out.len(), 3);
    // Key order: (0,0,0) < (0,1,2) < (1,0,0).
    // Fixed-point offsets: 2^-16 voxel = 1.5e-5 m here.
    assert_near(&out[0], &Point3::new(0.25, 0.25, 0.25), 3e-5);
    assert_near(&out[1], &Point3::new(0.2, 1.2, 2.0), 3e-5);
    assert_near(&out[2], &Point3::new(1.7, 0.3, 0.1), 3e-5);
}

#[test]
fn shuffled_input_gives_bit_identical_output() {
    let mut rng = ChaCha8Rng::seed_from_u64(7);
    let mut points: Vec<Point3> = (0..5000)
        .map(|_| {
            Point3::new(
                rng.random_range(-0.3..0.3),
                rng.random_range(-0.2..0.2),
                rng.random_range(0.5..0.6),
            )
        })
        .collect();
    let reference = voxel_grid(&points, &params(0.01));
    assert!(reference.len() > 100 && reference.len() < 5000);
    for _ in 0..3 {
        points.shuffle(&mut rng);
        assert_eq!(voxel_grid(&points, &params(0.01)), reference);
    }
}

#[test]
fn duplicates_collapse_and_disabled_size_passes_through() {
    let p = Point3::new(0.1, 0.2, 0.3);
    let points = vec![p; 1000];
    assert_eq!(voxel_grid(&points, &params(0.005)), vec![p]);
    let with_nan = [p, Point3::new(f64::NAN, 0.0, 0.0), p];
    assert_eq!(voxel_grid(&with_nan, &params(0.0)), vec![p, p]);
    assert_eq!(voxel_grid(&with_nan, &params(f64::NAN)), vec![p, p]);
    assert!(voxel_grid(&[], &params(0.005)).is_empty());
}

#[test]
fn huge_coordinates_use_the_wide_key_path_without_overflow() {
    // 2e9 m extent at 5 mm: 4e11 voxels per axis, 3 × 39 bits > 64.
    let points = [
        Point3::new(1e9, -1e9, 1e9),
        Point3::new(-1e9, 1e9, -1e9),
        Point3::new(1e9, -1e9, 1e9),
        Point3::new(0.0, 0.0, 0.0),
    ];
    let out = voxel_grid(&points, &params(0.005));
    assert_eq!(out.len(), 3);
    assert_eq!(out[0], Point3::new(-1e9, 1e9, -1e9));
    assert_near(&out[1], &Point3::new(0.0, 0.0, 0.0), 1e-3);
    assert_eq!(out[2], Point3::new(1e9, -1e9, 1e9));
    // An absurd voxel size (extent > 2^62 voxels) skips the stage.
    let skipped = voxel_grid(&points, &params(1e-300));
    assert_eq!(skipped.len(), 4);
    assert_eq!(skipped[0], Point3::new(-1e9, 1e9, -1e9));
}

#[test]
fn a_full_64_bit_key_with_an_empty_axis_does_not_overflow_its_shift() {
    // x is constant (0 bits), y and z span 3e9 voxels (32 bits each).
    let points = [
        Point3::new(0.5, 0.0, 3e9),
        Point3::new(0.5, 3e9, 0.0),
        Point3::new(0.5, 0.0, 0.0),
    ];
    let out = voxel_grid(&points, &params(1.0));
    assert_eq!(out, vec![points[2], points[0], points[1]]);
}

/// The centroids by a map from voxel index to point sums: the reference.
fn reference_centroids(points: &[Point3], size: f64) -> Vec<Point3> {
    let (min, _) = bounding_box(points.iter()).expect("points");
    let mut voxels = std::collections::BTreeMap::<[u64; 3], Vec<Point3>>::new();
    for p in points {
        let index = std::array::from_fn(|a| ((p[a] - min[a]) / size) as u64);
        voxels.entry(index).or_default().push(*p);
    }
    voxels
        .values()
        .map(|v| {
            Point3::from(v.iter().map(|p| p.coords).sum::<crate::geom::Vector3>() / v.len() as f64)
        })
        .collect()
}

#[test]
fn coarse_buckets_and_big_columns_keep_key_order() {
    let mut rng = ChaCha8Rng::seed_from_u64(11);
    // A sparse cloud in a wide box: 3 000 points over 10^4 × 10^4 columns
    // (more than points / 4 + 32 768), so the buckets are coarsened.
    let sparse: Vec<Point3> = (0..3000)
        .map(|_| {
            Point3::new(
                rng.random_range(0.0..10.0),
                rng.random_range(0.0..10.0),
                rng.random_range(0.0..0.01),
            )
        })
        .collect();
    // A vertical line: every point in one column, 4 000 voxels deep.
    let line: Vec<Point3> = (0..8000)
        .map(|_| Point3::new(0.0005, 0.0005, rng.random_range(0.0..4.0)))
        .collect();
    for points in [sparse, line] {
        let out = voxel_grid(&points, &params(0.001));
        let reference = reference_centroids(&points, 0.001);
        assert_eq!(out.len(), reference.len());
        for (a, b) in out.iter().zip(&reference) {
            assert_near(a, b, 1e-7);
        }
    }
}

#[test]
fn big_coarse_buckets_sorted_by_their_low_key_bits_keep_key_order() {
    let mut rng = ChaCha8Rng::seed_from_u64(5);
    // 60 vertical posts over a 10 × 10 m box at 1 cm voxels: 10^6 columns
    // for 36 000 points, so a bucket spans 2^5 columns of 2^7 voxels
    // (2^12 low key values), and each post's bucket holds its 600 points
    // in 100 voxels: ≥ 512 records, so counted by their low key bits.
    let mut points = Vec::new();
    for _ in 0..60 {
        let (x, y) = (rng.random_range(0.0..10.0), rng.random_range(0.0..10.0));
        for _ in 0..600 {
            points.push(Point3::new(x, y, rng.random_range(0.0..1.0)));
        }
    }
    points.shuffle(&mut rng);
    let out = voxel_grid(&points, &params(0.01));
    let reference = reference_centroids(&points, 0.01);
    assert_eq!(out.len(), reference.len());
    for (a, b) in out.iter().zip(&reference) {
        // 2^-16 voxel = 1.5e-7 m per axis: the fixed-point offsets' resolution.
        assert_near(a, b, 3e-7);
    }
}

#[test]
fn column_and_wide_paths_agree() {
    let mut rng = ChaCha8Rng::seed_from_u64(3);
    let mut points: Vec<Point3> = (0..2000)
        .map(|_| Point3::new(rng.random(), rng.random(), rng.random()))
        .collect();
    // Anchor the narrow grid at the origin, a whole number of voxels
    // from the wide grid's anchor.
    points.push(Point3::origin());
    let size = 0.05;
    let narrow = voxel_grid(&points, &params(size));
    // Same points plus two far outliers: wide keys; the grid anchor moves
    // by a whole number of voxels, so the unit-cube voxels are the same.
    let mut wide_input = points.clone();
    wide_input.push(Point3::new(-1e9 * size, -1e9 * size, -1e9 * size));
    wide_input.push(Point3::new(1e9 * size, 1e9 * size, 1e9 * size));
    let wide = voxel_grid(&wide_input, &params(size));
    assert_eq!(wide.len(), narrow.len() + 2);
    for (a, b) in wide[1..wide.len() - 1].iter().zip(&narrow) {
        assert_near(a, b, 3e-6);
    }
}
