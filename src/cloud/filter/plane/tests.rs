//! Unit tests of [`super`] (`plane`).

use super::*;
use crate::cloud::filter::test_support::gaussian;
use rand::Rng;

fn angle_deg(a: &Vector3, b: &Vector3) -> f64 {
    a.normalize()
        .dot(&b.normalize())
        .clamp(-1.0, 1.0)
        .acos()
        .to_degrees()
}

#[test]
fn recovers_a_known_plane_from_noisy_samples_with_outliers() {
    let mut rng = ChaCha8Rng::seed_from_u64(11);
    // Plane through (0.1, -0.2, 0.8) with a tilted normal.
    let normal = Vector3::new(0.2, -0.9, -0.4).normalize();
    let origin = Point3::new(0.1, -0.2, 0.8);
    let u = normal.cross(&Vector3::x()).normalize();
    let v = normal.cross(&u);
    let mut points = Vec::new();
    for _ in 0..7000 {
        let (a, b) = (rng.random_range(-0.5..0.5), rng.random_range(-0.4..0.4));
        points.push(origin + u * a + v * b + normal * gaussian(&mut rng, 0.001));
    }
    for _ in 0..3000 {
        // 30 % outliers in a box around the patch.
        points.push(Point3::new(
            rng.random_range(-0.5..0.7),
            rng.random_range(-0.7..0.3),
            rng.random_range(0.3..1.3),
        ));
    }
    let camera = Point3::origin();
    let fit = fit_dominant_plane(&points, &camera, &PlaneParams::default()).expect("plane");
    let truth = if normal.dot(&(camera - origin)) > 0.0 {
        normal
    } else {
        -normal
    };
    assert!(
        angle_deg(&fit.plane.normal, &truth) < 0.5,
        "{:?}",
        fit.plane
    );
    assert!(
        fit.plane.signed_distance(&origin).abs() < 0.001,
        "{:?}",
        fit.plane
    );
    assert!(fit.plane.signed_distance(&camera) > 0.0);
    assert!(
        fit.num_inliers >= 7000 && fit.num_inliers < 7700,
        "{}",
        fit.num_inliers
    );
}

#[test]
fn degenerate_inputs_give_none() {
    let camera = Point3::origin();
    let params = PlaneParams::default();
    assert!(fit_dominant_plane(&[], &camera, &params).is_none());
    let two = [Point3::new(0.0, 0.0, 1.0), Point3::new(0.1, 0.0, 1.0)];
    assert!(fit_dominant_plane(&two, &camera, &params).is_none());
    let line: Vec<Point3> = (0..100)
        .map(|i| Point3::new(i as f64 * 0.01, 0.0, 1.0))
        .collect();
    assert!(fit_dominant_plane(&line, &camera, &params).is_none());
    let same = vec![Point3::new(0.3, 0.2, 1.0); 50];
    assert!(fit_dominant_plane(&same, &camera, &params).is_none());
}

#[test]
fn same_seed_same_plane() {
    let mut rng = ChaCha8Rng::seed_from_u64(5);
    let points: Vec<Point3> = (0..5000)
        .map(|i| {
            if i % 3 == 0 {
                Point3::new(rng.random(), rng.random(), rng.random())
            } else {
                Point3::new(rng.random(), rng.random(), 0.01 * rng.random::<f64>())
            }
        })
        .collect();
    let camera = Point3::new(0.5, 0.5, 2.0);
    let a = fit_dominant_plane(&points, &camera, &PlaneParams::default());
    let b = fit_dominant_plane(&points, &camera, &PlaneParams::default());
    assert!(a.is_some());
    assert_eq!(a, b);
}

#[test]
fn remove_plane_keeps_only_the_camera_side_beyond_the_margin() {
    let plane = Plane {
        normal: Vector3::z(),
        offset_m: 0.0,
    };
    let points = [
        Point3::new(0.0, 0.0, 0.004),
        Point3::new(0.0, 0.0, 0.006),
        Point3::new(0.0, 0.0, -0.3),
        Point3::new(0.0, 0.0, 0.2),
    ];
    assert_eq!(
        remove_plane(&points, &plane, 0.005),
        vec![points[1], points[3]]
    );
    let counts = side_counts(&points, &plane, 0.005, 0.045, 0.1);
    assert_eq!(
        counts,
        SideCounts {
            on_plane: 1,
            camera_side: 1,
            far_side: 0,
            beyond_band: 2,
        }
    );
}

#[test]
fn adaptive_count_matches_the_formula() {
    // w = 0.5: N = ln(0.001) / ln(0.875) = 51.7 → 52.
    assert_eq!(adaptive_iterations(0.5, 0.999), Some(52));
    assert_eq!(adaptive_iterations(1.0, 0.999), Some(1));
    assert_eq!(adaptive_iterations(0.0, 0.999), None);
}

#[test]
fn only_level_planes_are_tables_when_up_is_known() {
    let params = PlaneParams::default();
    let table = Plane {
        normal: Vector3::z(),
        offset_m: 0.0,
    };
    let wall = Plane {
        normal: -Vector3::y(),
        offset_m: 0.5,
    };
    let up = Vector3::z();
    assert!(is_level(&table, Some(&up), &params));
    assert!(!is_level(&wall, Some(&up), &params));
    // Tilted 50°: still a table at the 60° default; up unknown: anything.
    let tilted = Plane {
        normal: Vector3::new(0.0, 50f64.to_radians().sin(), 50f64.to_radians().cos()),
        offset_m: 0.0,
    };
    assert!(is_level(&tilted, Some(&up), &params));
    assert!(is_level(&wall, None, &params));
    assert!(is_level(&wall, Some(&Vector3::zeros()), &params));
}

#[test]
fn the_folded_support_pass_matches_the_fit_then_the_support_test() {
    let mut rng = ChaCha8Rng::seed_from_u64(5);
    // A noisy table (z = 0), a box standing on it and a body 5–9 cm under it.
    let mut points = Vec::new();
    for _ in 0..6000 {
        let (x, y) = (rng.random_range(-0.4..0.4), rng.random_range(-0.3..0.3));
        points.push(Point3::new(x, y, gaussian(&mut rng, 0.002)));
    }
    for _ in 0..1500 {
        let (x, y) = (rng.random_range(-0.05..0.05), rng.random_range(-0.05..0.05));
        points.push(Point3::new(x, y, rng.random_range(0.0..0.12)));
    }
    for _ in 0..500 {
        let (x, y) = (rng.random_range(-0.1..0.1), rng.random_range(-0.1..0.1));
        points.push(Point3::new(x, y, rng.random_range(-0.09..-0.05)));
    }
    let camera = Point3::new(0.0, -0.6, 0.5);
    // The defaults, a negative margin floor (points deeper than far_depth
    // above the margin), a NaN floor, and a wide far depth.
    let variants = [
        PlaneParams::default(),
        PlaneParams {
            removal_margin_m: -0.07,
            noise_margin_sigmas: -100.0,
            ..PlaneParams::default()
        },
        PlaneParams {
            removal_margin_m: f64::NAN,
            ..PlaneParams::default()
        },
        PlaneParams {
            support_far_depth_m: 0.0,
            support_band_m: 0.06,
            ..PlaneParams::default()
        },
    ];
    for params in &variants {
        let fit = fit_dominant_plane(&points, &camera, params).expect("the table");
        let (support, rest) = support_and_rest(&points, &fit, params);
        let folded = fit_with_support(&points, &camera, params, params).expect("the table");
        assert_eq!(folded.0, fit, "{params:?}");
        assert_eq!(folded.1, support, "{params:?}");
        assert_eq!(folded.2, rest, "{params:?}");
    }
    // The negative floor does move points between the sides.
    let p = &variants[1];
    let fit = fit_dominant_plane(&points, &camera, p).expect("the table");
    let margin = fit.removal_margin_m(p);
    assert!(margin < -p.support_far_depth_m);
    assert!(points.iter().any(|q| {
        let s = fit.plane.signed_distance(q);
        s > margin && s < -p.support_far_depth_m
    }));
}
