//! Unit tests of [`super`] (`cluster`).

use super::*;
use crate::cloud::filter::test_support::assert_near;

/// A cubic lattice of `side³` points spaced `step` from `corner`.
fn blob(corner: Point3, side: usize, step: f64) -> Vec<Point3> {
    let mut out = Vec::new();
    for i in 0..side {
        for j in 0..side {
            for k in 0..side {
                out.push(corner + Vector3::new(i as f64, j as f64, k as f64) * step);
            }
        }
    }
    out
}

#[test]
fn two_separated_blobs_are_two_clusters_largest_first() {
    let mut points = blob(Point3::new(0.0, 0.0, 1.0), 4, 0.005); // 64 points
    points.extend(blob(Point3::new(0.1, 0.0, 1.0), 5, 0.005)); // 125 points
    points.push(Point3::new(0.5, 0.5, 0.5)); // lone speckle
    let params = ClusterParams {
        min_points: 10,
        ..Default::default()
    };
    let clusters = euclidean_clusters(&points, &params);
    assert_eq!(clusters.len(), 2);
    assert_eq!(clusters[0].indices, (64..189).collect::<Vec<_>>());
    assert_eq!(clusters[1].indices, (0..64).collect::<Vec<_>>());
    assert_near(
        &clusters[1].centroid,
        &Point3::new(0.0075, 0.0075, 1.0075),
        1e-12,
    );
    assert_near(&clusters[0].min, &Point3::new(0.1, 0.0, 1.0), 1e-12);
    assert_near(&clusters[0].max, &Point3::new(0.12, 0.02, 1.02), 1e-12);
}

#[test]
fn a_chain_within_tolerance_is_one_cluster_and_a_gap_splits_it() {
    // Points 9 mm apart along x chain up; a 12 mm gap splits.
    let mut points: Vec<Point3> = (0..60)
        .map(|i| Point3::new(i as f64 * 0.009, 0.0, 1.0))
        .collect();
    points.extend((0..60).map(|i| Point3::new(0.531 + 0.012 + i as f64 * 0.009, 0.0, 1.0)));
    let clusters = euclidean_clusters(&points, &ClusterParams::default());
    assert_eq!(clusters.len(), 2);
    assert_eq!(clusters[0].len(), 60);
    assert_eq!(clusters[0].indices[0], 0);
    assert_eq!(clusters[1].indices[0], 60);
}

#[test]
fn cell_union_find_matches_the_flood_fill() {
    use rand::{Rng, SeedableRng};
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(11);
    // Spreads: a dense grid of many points a cell (0.05, 0.2), a sparse dense grid (0.5:
    // ~700 000 cells for 3 000 points) and the hash map (1.0: over 4 million cells).
    for (round, spread) in [0.05, 0.2, 0.5, 1.0].into_iter().enumerate() {
        // Random blobs and speckle at about the tolerance's density, so
        // many pairs sit near the 1 cm threshold.
        let mut points: Vec<Point3> = (0..3000)
            .map(|_| {
                Point3::new(
                    rng.random_range(-spread..spread),
                    rng.random_range(-spread..spread),
                    rng.random_range(0.0..spread / 4.0),
                )
            })
            .collect();
        if round == 1 {
            points.push(Point3::new(f64::NAN, 0.0, 0.0));
        }
        for min_points in [1, 5, 50] {
            let params = ClusterParams {
                min_points,
                ..Default::default()
            };
            let fast = euclidean_clusters(&points, &params);
            assert_eq!(fast, euclidean_clusters_flood(&points, &params));
            assert!(!fast.is_empty() || min_points > 1);
        }
    }
    // Far from the origin: 1e9 m still takes the cell path, 1e10 m the
    // fallback; both find the one blob.
    for x in [1e9, 1e10] {
        let far: Vec<Point3> = blob(Point3::new(x, 0.0, 0.0), 4, 0.005);
        let got = euclidean_clusters(&far, &ClusterParams::default());
        assert_eq!(
            got,
            euclidean_clusters_flood(&far, &ClusterParams::default())
        );
        assert_eq!(got.len(), 1);
        assert_eq!(got[0].len(), 64);
    }
}

#[test]
fn selection_picks_the_cluster_on_the_view_axis() {
    let mut points = blob(Point3::new(0.3, 0.0, 1.0), 6, 0.005); // big, off-axis
    points.extend(blob(Point3::new(-0.01, -0.01, 1.2), 4, 0.005)); // small, on-axis
    let clusters = euclidean_clusters(
        &points,
        &ClusterParams {
            min_points: 10,
            ..Default::default()
        },
    );
    assert_eq!(clusters.len(), 2);
    let camera = Point3::origin();
    let axis = Vector3::z();
    assert_eq!(
        select_object(&clusters, &camera, &axis, ClusterSelection::Largest),
        Some(0)
    );
    assert_eq!(
        select_object(&clusters, &camera, &axis, ClusterSelection::NearestViewAxis),
        Some(1)
    );
    // Looking the other way, both are behind: the nearer to the camera wins.
    assert_eq!(
        select_object(
            &clusters,
            &camera,
            &-axis,
            ClusterSelection::NearestViewAxis
        ),
        Some(0)
    );
    // No usable axis: the largest.
    assert_eq!(
        select_object(
            &clusters,
            &camera,
            &Vector3::zeros(),
            ClusterSelection::NearestViewAxis
        ),
        Some(0)
    );
    assert_eq!(
        select_object(&[], &camera, &axis, ClusterSelection::Largest),
        None
    );
}

#[test]
fn ties_on_the_axis_go_to_the_larger_cluster() {
    // Two clusters whose centroids are the same distance from the axis.
    // Centroids (0.1075, 0, 1.0075) and (-0.1078, 0, 1.01): 0.3 mm apart
    // in axis distance, a tie at 1 mm resolution.
    let mut points = blob(Point3::new(0.1, -0.0075, 1.0), 4, 0.005);
    points.extend(blob(Point3::new(-0.1178, -0.01, 1.0), 5, 0.005));
    let clusters = euclidean_clusters(
        &points,
        &ClusterParams {
            min_points: 10,
            ..Default::default()
        },
    );
    assert_eq!(clusters.len(), 2);
    let d: Vec<f64> = clusters
        .iter()
        .map(|c| distance_from_ray(&c.centroid, &Point3::origin(), &Vector3::z()))
        .collect();
    assert!((d[0] - d[1]).abs() < 0.001 && d[0] > d[1], "{d:?}");
    let chosen = select_object(
        &clusters,
        &Point3::origin(),
        &Vector3::z(),
        ClusterSelection::NearestViewAxis,
    );
    assert_eq!(chosen, Some(0));
    assert_eq!(clusters[0].len(), 125);
}

#[test]
fn degenerate_inputs_do_not_panic() {
    let params = ClusterParams::default();
    assert!(euclidean_clusters(&[], &params).is_empty());
    let one = [Point3::new(1.0, 2.0, 3.0)];
    let single = ClusterParams {
        min_points: 1,
        ..Default::default()
    };
    assert_eq!(euclidean_clusters(&one, &single).len(), 1);
    let dup = vec![Point3::new(1.0, 2.0, 3.0); 100];
    assert_eq!(euclidean_clusters(&dup, &params)[0].len(), 100);
    let huge = [
        Point3::new(1e300, -1e300, 0.0),
        Point3::new(f64::MAX, f64::MAX, 1.0),
        Point3::new(f64::NAN, 0.0, 0.0),
    ];
    assert_eq!(euclidean_clusters(&huge, &single).len(), 2);
    let bad = ClusterParams {
        tolerance_m: 0.0,
        ..single
    };
    assert!(euclidean_clusters(&one, &bad).is_empty());
}
