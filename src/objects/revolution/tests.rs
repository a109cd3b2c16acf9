use super::collider::concave_runs;
use super::*;

fn cup() -> Revolution {
    Revolution {
        profile: vec![[0.0, 0.03], [0.05, 0.036], [0.1, 0.0425]],
        cavity: Some(Cavity {
            wall_thickness_m: 0.003,
            floor_z_m: 0.005,
            collision_min_wall_m: 0.001,
        }),
    }
}

fn bottle() -> Revolution {
    Revolution {
        profile: vec![
            [0.0, 0.03],
            [0.003, 0.0325],
            [0.15, 0.0325],
            [0.18, 0.014],
            [0.21, 0.014],
        ],
        cavity: None,
    }
}

#[test]
fn bad_edges_found_in_open_and_flipped_meshes() {
    let (_, t) = bottle().mesh(16);
    assert_eq!(count_bad_edges(&t), 0);
    let mut open = t.clone();
    open.pop();
    assert_eq!(count_bad_edges(&open), 3);
    let mut flipped = t.clone();
    flipped[0].swap(1, 2);
    assert!(count_bad_edges(&flipped) > 0);
}

#[test]
fn segment_count_meets_sagitta_bound_and_is_minimal() {
    for r in [0.002, 0.01, 0.0325, 0.08, 0.3] {
        let n = segment_count(r, MAX_TESSELLATION_ERROR_M);
        let sagitta = |n: usize| r * (1.0 - (PI / n as f64).cos());
        assert!(
            sagitta(n) <= MAX_TESSELLATION_ERROR_M + 1e-15,
            "r {r} n {n}"
        );
        assert_eq!(n % 2, 0);
        if n > MIN_SEGMENTS {
            assert!(
                sagitta(n - 2) > MAX_TESSELLATION_ERROR_M,
                "r {r}: {n} is not the smallest even count"
            );
        }
    }
    // A 500 ml bottle, r = 32.5 mm: 18 sides.
    assert_eq!(segment_count(0.0325, 0.0005), 18);
}

#[test]
fn area_preserving_polygon_has_circle_area_and_small_error() {
    for n in [12, 18, 20, 64] {
        let k = area_preserving_scale(n);
        let area = 0.5 * n as f64 * k * k * (2.0 * PI / n as f64).sin();
        assert!((area - PI).abs() < 1e-12);
        let worst = (k - 1.0).max(1.0 - k * (PI / n as f64).cos());
        assert!(worst <= 1.0 - (PI / n as f64).cos(), "n {n}");
    }
}

/// Checks the mesh of `shape`; returns its worst tessellation error, metres.
fn check_mesh(shape: &Revolution) -> f64 {
    let n = segment_count(shape.max_radius_m(), MAX_TESSELLATION_ERROR_M);
    let (v, t) = shape.mesh(n);
    assert_eq!(count_bad_edges(&t), 0);
    let vol = signed_volume(&v, &t);
    let analytic = shape.volume_m3();
    assert!(vol > 0.0);
    assert!(
        (vol - analytic).abs() / analytic < 1e-9,
        "{vol} vs {analytic}"
    );
    // Tessellation error: vertices, edge midpoints and face centres.
    let boundary = shape.boundary_rz();
    let mut worst: f64 = 0.0;
    let mut measure = |p: Point3| {
        let d = distance_to_polyline(&boundary, p.x.hypot(p.y), p.z);
        worst = worst.max(d);
    };
    for tri in &t {
        let [a, b, c] = tri.map(|i| v[i as usize]);
        for p in [
            a,
            nalgebra::center(&a, &b),
            nalgebra::center(&b, &c),
            nalgebra::center(&c, &a),
        ] {
            measure(p);
        }
        measure(Point3::from((a.coords + b.coords + c.coords) / 3.0));
    }
    assert!(worst <= MAX_TESSELLATION_ERROR_M, "worst {worst}");
    worst
}

#[test]
fn solid_bottle_mesh_closed_exact_volume_within_tolerance() {
    let worst = check_mesh(&bottle());
    // The measurement sees the faceting: a bottle-sized radius needs the
    // segment count that brings the error close to the bound. (Random
    // profiles with small radii can sit far below it: their count is
    // set by the minimum, so no lower bound is checked there.)
    assert!(
        worst > 0.3 * MAX_TESSELLATION_ERROR_M,
        "error suspiciously small: {worst}"
    );
}

#[test]
fn hollow_cup_mesh_closed_exact_volume_within_tolerance() {
    let c = cup();
    check_mesh(&c);
    // Cavity volume: frustum from floor to top with inner radii.
    let inner = c.inner_profile().expect("hollow");
    assert_eq!(inner[0][0], 0.005);
    assert!((inner[0][1] - (0.03 + 0.1 * 0.006 - 0.003)).abs() < 1e-12);
}

#[test]
fn the_base_stands_on_a_quadrilateral_spanning_the_rim() {
    // parry keeps 4 vertices of a support face: the pieces that meet the table must
    // put 4 of them around the rim, and no n-gon face may reach the table.
    for shape in [bottle(), cup()] {
        let n = 30;
        let parts = shape.convex_parts(n);
        let z0 = shape.profile[0][0];
        let on_table = |p: &Vec<Point3>| -> Vec<Point3> {
            p.iter()
                .copied()
                .filter(|q| (q.z - z0).abs() < 1e-12)
                .collect()
        };
        let footprints: Vec<Vec<Point3>> = parts
            .iter()
            .map(on_table)
            .filter(|f| !f.is_empty())
            .collect();
        assert_eq!(
            footprints.len(),
            5,
            "the 5 feet and nothing else meet the table"
        );
        let square = footprints
            .iter()
            .find(|f| f.len() == 4)
            .expect("a quadrilateral foot");
        let mut quadrants: Vec<usize> = square
            .iter()
            .map(|q| ((q.y.atan2(q.x) + 2.0 * PI + 0.25 * PI) % (2.0 * PI) / (0.5 * PI)) as usize)
            .collect();
        quadrants.sort();
        assert_eq!(quadrants, vec![0, 1, 2, 3], "{square:?}");
        let r0 = area_preserving_scale(n) * shape.profile[0][1];
        assert!(square.iter().all(|q| (q.x.hypot(q.y) - r0).abs() < 1e-12));
    }
}

#[test]
fn convex_runs_split_at_concave_kinks() {
    // Bottle: flare out (slope +), straight (0), shoulder (−), neck (0):
    // the slope rises at the neck, so two pieces.
    let runs = concave_runs(&bottle().profile);
    assert_eq!(runs, vec![(0, 3), (3, 4)]);
    // A cone is one piece.
    assert_eq!(concave_runs(&[[0.0, 0.02], [0.1, 0.01]]), vec![(0, 1)]);
}

#[test]
fn cup_wall_pieces_are_few_keep_the_outer_surface_and_the_wall_volume() {
    let c = cup();
    let n = segment_count(c.max_radius_m(), MAX_TESSELLATION_ERROR_M);
    let k = area_preserving_scale(n);
    let parts = c.convex_parts(n);
    // Base (one frustum below the floor, then its 5 feet) + the wall in fewer sectors
    // than steps.
    let wall = &parts[6..];
    assert!(
        wall.len() >= 3 && wall.len() < n,
        "{} wall pieces, {n} steps",
        wall.len()
    );
    let t = 0.003;
    for piece in wall {
        // 4 inner corner points between 1 mm (the minimum) and 3 mm in; all the
        // other points on the outer polygon.
        let depth: Vec<f64> = piece
            .iter()
            .map(|p| k * c.radius_at(p.z) - p.x.hypot(p.y))
            .collect();
        let inner = depth.iter().filter(|&&d| d > 1e-9).count();
        assert_eq!(inner, 4, "{depth:?}");
        assert!(
            depth
                .iter()
                .all(|&d| d < 1e-12 || (d > k * 0.001 - 1e-9 && d <= k * t + 1e-9))
        );
    }
    // Together the pieces have the hollow cup's volume (the mass is split by volume).
    let total: f64 = parts.iter().map(|p| hull_volume(p)).sum();
    assert!(
        (total - c.volume_m3()).abs() / c.volume_m3() < 2e-3,
        "{total} vs {}",
        c.volume_m3()
    );
    // The cavity's axis is free.
    for z in [0.02, 0.06, 0.099] {
        let centre = Point3::new(0.0, 0.0, z);
        let covered = parts.iter().any(|p| {
            let mut q = p.clone();
            q.push(centre);
            (hull_volume(&q) - hull_volume(p)).abs() < 1e-12
        });
        assert!(!covered, "cavity axis at z = {z} inside a piece");
    }
    // A thinner minimum wall gives fewer, wider pieces.
    let thin = Revolution {
        cavity: Some(Cavity {
            collision_min_wall_m: 0.0005,
            ..c.cavity.expect("hollow")
        }),
        ..c.clone()
    };
    assert!(thin.convex_parts(n).len() < parts.len());
}

proptest::proptest! {
    #![proptest_config(proptest::prelude::ProptestConfig::with_cases(24))]

    /// Any valid profile, solid or hollow: closed mesh, exact volume,
    /// tessellation within the bound.
    #[test]
    fn random_profiles_closed_exact_and_within_bound(
        radii in proptest::collection::vec(0.006f64..0.09, 2..8),
        steps in proptest::collection::vec(0.002f64..0.05, 8),
        hollow in proptest::bool::ANY,
    ) {
        let mut z = 0.0;
        let profile: Vec<[f64; 2]> = radii.iter().zip(&steps).map(|(&r, &dz)| { z += dz; [z, r] }).collect();
        let t = 0.002;
        let floor = profile[0][0] + t;
        let shape = Revolution {
            cavity: (hollow && floor < profile[profile.len() - 1][0]).then_some(Cavity { wall_thickness_m: t, floor_z_m: floor, collision_min_wall_m: t }),
            profile,
        };
        // Hollow shapes whose wall is thicker than the radius are rejected by validation.
        let valid = shape.inner_profile().is_none_or(|inner| inner.iter().all(|p| p[1] > 0.0));
        proptest::prop_assume!(valid);
        check_mesh(&shape);
    }
}
