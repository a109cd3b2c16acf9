//! The separating-axis depth against its reference (every axis, everything projected) and
//! against known overlaps of boxes and hulls.

use rapier3d::parry::shape::{ConvexPolyhedron, Cuboid};
use rapier3d::prelude::*;

use super::{DepthCache, Polytope, least_overlap, penetration_depth};
use crate::geom::Vector3;

/// The depth as first written, the reference of the faster paths: every face normal
/// and every accepted edge pair's axis, both polytopes projected whole on each, and the
/// Gauss-map test with the second edge's normals negated and every product formed.
fn whole_depth(a: &Polytope, b: &Polytope) -> f64 {
    let crosses = |a: &Vector3, b: &Vector3, c: &Vector3, d: &Vector3| {
        let bxa = b.cross(a);
        let dxc = d.cross(c);
        let cba = c.dot(&bxa);
        let dba = d.dot(&bxa);
        let adc = a.dot(&dxc);
        let bdc = b.dot(&dxc);
        cba * dba < 0.0 && adc * bdc < 0.0 && cba * bdc > 0.0
    };
    let mut least = f64::INFINITY;
    let mut try_axis = |d: Vector3| {
        let n = d.norm();
        if n < 1e-9 {
            return;
        }
        least = least.min(a.overlap(b, &(d / n)));
    };
    for &d in a.normals.iter().chain(&b.normals) {
        try_axis(d);
    }
    for ea in &a.edges {
        for eb in &b.edges {
            let [m0, m1] = eb.normals;
            if crosses(&ea.normals[0], &ea.normals[1], &-m0, &-m1) {
                try_axis(ea.dir.cross(&eb.dir));
            }
        }
    }
    least.max(0.0)
}

/// A finger pad (the parallel jaw's 20 × 8 × 20 mm box) beside a wall piece of the wine
/// glass (10 points 0.17–0.19 m above the body origin), poses from step 150 of
/// `wine_glass` viewpoint 7, single rig, robust selection of
/// `experiments/physics_validation.toml`, where parry's `contact` reported 17.7 mm.
pub(in crate::sim) fn wall_piece_and_finger() -> (ConvexPolyhedron, Pose, Cuboid, Pose) {
    let pts = [
        [-0.026373576, -0.030436728, 0.17],
        [-0.016730243, -0.03663412, 0.17],
        [-0.005731526, -0.03986364, 0.17],
        [-0.023406548, -0.027012598, 0.19],
        [-0.014848091, -0.032512784, 0.19],
        [-0.0050867293, -0.035378978, 0.19],
        [-0.025547955, -0.029483913, 0.17],
        [-0.0055521014, -0.038615715, 0.17],
        [-0.022580927, -0.02605978, 0.19],
        [-0.004907305, -0.034131054, 0.19],
    ]
    .map(|[x, y, z]| Vector::new(x, y, z));
    let piece = ConvexPolyhedron::from_convex_hull(&pts).expect("a solid piece");
    let body = Pose::from_parts(
        Vector::new(-0.00047174166, -0.0006372925, 0.000800021),
        Rotation::from_xyzw(-0.0013070158, -0.006202416, -0.0063732457, 0.9999596),
    );
    let pad = Cuboid::new(Vector::new(0.01, 0.004, 0.01));
    let finger = Pose::from_parts(
        Vector::new(-0.010494165, -0.043367617, 0.18564558),
        Rotation::from_xyzw(0.9993383, 0.031854063, -0.013409431, -0.011334909),
    );
    (piece, body, pad, finger)
}

#[test]
fn the_depth_of_a_finger_beside_a_wall_piece_is_zero() {
    let (piece, body, pad, finger) = wall_piece_and_finger();
    // Independent check: no point of a 13³ grid over the pad lies inside the piece
    // (its face planes, world frame), so the two do not overlap by a measurable amount.
    let h = pad.half_extents;
    for i in 0..=12 {
        for j in 0..=12 {
            for k in 0..=12 {
                let s = |n: i32| n as f32 / 6.0 - 1.0;
                let p = finger * Vector::new(s(i) * h.x, s(j) * h.y, s(k) * h.z);
                let local = body.inverse_transform_point(p);
                let outside = piece.faces().iter().any(|f| {
                    let v = piece.points()
                        [piece.vertices_adj_to_face()[f.first_vertex_or_edge as usize] as usize];
                    f.normal.dot(local - v) > 0.0
                });
                assert!(outside, "pad point {p:?} inside the piece");
            }
        }
    }
    let d = penetration_depth(&body, &piece, &finger, &pad).expect("two polytopes");
    assert!(d < 1e-5, "depth {d} m");
    let d = penetration_depth(&finger, &pad, &body, &piece).expect("two polytopes");
    assert!(d < 1e-5, "swapped: depth {d} m");
}

#[test]
fn the_depth_of_overlapping_boxes_is_their_least_overlap() {
    let a = Cuboid::new(Vector::new(0.05, 0.05, 0.05));
    let b = Cuboid::new(Vector::new(0.01, 0.004, 0.01));
    // Side by side, 3 mm into each other along x.
    let pa = Pose::IDENTITY;
    let pb = Pose::from_translation(Vector::new(0.05 + 0.01 - 0.003, 0.01, 0.0));
    let d = penetration_depth(&pa, &a, &pb, &b).expect("two polytopes");
    assert!((d - 0.003).abs() < 1e-6, "depth {d} m");
    // The small box turned 45° about z, one vertical edge 2 mm into the big one's face:
    // its extent along x is (0.01 + 0.004) cos 45°.
    let turn = Rotation::from_rotation_z(std::f32::consts::FRAC_PI_4);
    let reach = 0.014 * std::f32::consts::FRAC_1_SQRT_2;
    let pb = Pose::from_parts(Vector::new(0.05 + reach - 0.002, 0.0, 0.0), turn);
    let d = penetration_depth(&pa, &a, &pb, &b).expect("two polytopes");
    assert!((d - 0.002).abs() < 1e-6, "turned: depth {d} m");
    // Apart: 0.
    let pb = Pose::from_translation(Vector::new(0.07, 0.0, 0.0));
    assert_eq!(penetration_depth(&pa, &a, &pb, &b), Some(0.0));
}

/// A seeded xorshift64 stream of uniform numbers in [0, 1) (24 bits), for the random hulls
/// and poses of these tests.
fn xorshift(seed: u64) -> impl FnMut() -> f32 {
    let mut state = seed;
    move || {
        state ^= state << 13;
        state ^= state >> 7;
        state ^= state << 17;
        (state >> 40) as f32 / (1u64 << 24) as f32
    }
}

/// The pruned edge pairs give the same depth as every edge pair, on random hulls
/// (8–40 points) at random poses, overlapping or not, against a hull and a box.
#[test]
fn the_minkowski_pruning_keeps_the_least_overlap() {
    let mut rnd = xorshift(0x9e37_79b9_7f4a_7c15);
    let hull = |n: usize, r: f32, rnd: &mut dyn FnMut() -> f32| {
        let pts: Vec<Vector> = (0..n)
            .map(|_| Vector::new(rnd() - 0.5, rnd() - 0.5, rnd() - 0.5) * r)
            .collect();
        ConvexPolyhedron::from_convex_hull(&pts).expect("a solid hull")
    };
    let pose = |rnd: &mut dyn FnMut() -> f32, spread: f32| {
        Pose::from_parts(
            Vector::new(rnd() - 0.5, rnd() - 0.5, rnd() - 0.5) * spread,
            Rotation::from_scaled_axis(Vector::new(rnd(), rnd(), rnd()) * 3.0),
        )
    };
    let mut overlapping = 0;
    for trial in 0..300 {
        let a = hull(8 + trial % 33, 0.06, &mut rnd);
        let b_hull = hull(8 + (trial * 7) % 33, 0.04, &mut rnd);
        let b_box = Cuboid::new(Vector::new(0.01, 0.004, 0.01 + 0.02 * rnd()));
        let pa = pose(&mut rnd, 0.05);
        let pb = pose(&mut rnd, 0.05);
        for shape_b in [&b_hull as &dyn rapier3d::parry::shape::Shape, &b_box] {
            let pruned = penetration_depth(&pa, &a, &pb, shape_b).expect("two polytopes");
            let every = least_overlap(
                &Polytope::of(&pa, &a).expect("hull"),
                &Polytope::of(&pb, shape_b).expect("polytope"),
                |_, _| true,
                f64::NEG_INFINITY,
            );
            assert!(
                (pruned - every).abs() < 1e-9,
                "trial {trial}: pruned {pruned} m, every pair {every} m"
            );
            if every > 1e-4 {
                overlapping += 1;
            }
        }
    }
    // The cases must include real overlaps, or the comparison proves little.
    assert!(overlapping > 100, "only {overlapping} overlapping cases");
}

/// [`DepthCache`] (each polytope placed once per pose, the early exit of
/// `Overlap::try_axis`, the precomputed arcs) gives the reference depth bit for bit: random
/// hulls, pads and a table-sized box moving over steps, some pairs overlapping by a
/// millimetre (the table's top through a hull's bottom), some apart, some deep; each
/// step queried twice (the first time only needing the depths above a random running
/// maximum: those bit for bit, the others at most it; the second time from the placed
/// polytopes).
#[test]
fn the_cached_depth_is_the_reference_depth_bit_for_bit() {
    let mut rnd = xorshift(0x2017_2018_dead_beef);
    let mut set = ColliderSet::new();
    let mut hulls = Vec::new();
    for i in 0..6 {
        let pts: Vec<Vector> = (0..(8 + 30 * i))
            .map(|_| Vector::new(rnd() - 0.5, rnd() - 0.5, rnd() - 0.5) * 0.08)
            .collect();
        hulls.push(set.insert(ColliderBuilder::convex_hull(&pts).expect("a solid hull")));
    }
    let pads: Vec<ColliderHandle> = (0..2)
        .map(|_| set.insert(ColliderBuilder::cuboid(0.01, 0.004, 0.01)))
        .collect();
    let table = set.insert(ColliderBuilder::cuboid(1.0, 1.0, 0.05));
    let mut cache = DepthCache::default();
    let (mut overlapping, mut apart) = (0, 0);
    for step in 0..40 {
        for &h in hulls.iter().chain(&pads) {
            let pose = Pose::from_parts(
                Vector::new(rnd() - 0.5, rnd() - 0.5, rnd() - 0.5) * 0.06,
                Rotation::from_scaled_axis(Vector::new(rnd(), rnd(), rnd()) * 3.0),
            );
            set[h].set_position(pose);
        }
        // The table's top 0–2 mm above the lowest point of hull 0, as under an object
        // that sinks into it.
        let bottom = set[hulls[0]].compute_aabb().mins.z;
        let top = bottom + 0.002 * rnd();
        set[table].set_position(Pose::from_translation(Vector::new(0.0, 0.0, top - 0.05)));
        let mut pairs: Vec<(ColliderHandle, ColliderHandle)> = Vec::new();
        for (i, &a) in hulls.iter().enumerate() {
            pairs.push((a, table));
            pairs.push((table, a));
            for &b in pads.iter().chain(&hulls[i + 1..]) {
                pairs.push((a, b));
                pairs.push((b, a));
            }
        }
        for pass in 0..2 {
            for &(a, b) in &pairs {
                let polytope = |h: ColliderHandle| {
                    Polytope::of(set[h].position(), set[h].shape()).expect("a polytope")
                };
                let reference = whole_depth(&polytope(a), &polytope(b));
                // The first pass only needs depths above a running maximum of 0–3 mm (many
                // settled by a face normal, the hull's edges not placed); the second needs
                // every depth (the edges placed then, at the same poses).
                let enough = if pass == 0 {
                    0.003 * f64::from(rnd())
                } else {
                    f64::NEG_INFINITY
                };
                // Every other query with a hint axis (the contact normal in a trial): one
                // more candidate, so the reference is the least of the two.
                let hint = (rnd() > 0.5)
                    .then(|| Vector3::new(rnd().into(), rnd().into(), 1.0).normalize());
                let reference = match hint {
                    Some(h) => reference.min(polytope(a).overlap(&polytope(b), &h).max(0.0)),
                    None => reference,
                };
                let (cached, _) = cache
                    .depth(&set, a, b, enough, hint)
                    .expect("two polytopes");
                if reference > enough {
                    assert_eq!(
                        cached.to_bits(),
                        reference.to_bits(),
                        "step {step}: cached {cached} m, reference {reference} m"
                    );
                } else {
                    assert!(
                        cached <= enough,
                        "step {step}: {cached} m above enough {enough} m (reference {reference} m)"
                    );
                }
                if reference > 1e-4 {
                    overlapping += 1;
                } else if reference == 0.0 {
                    apart += 1;
                }
            }
        }
    }
    assert!(
        overlapping > 500 && apart > 500,
        "{overlapping} overlapping, {apart} apart"
    );
}
