//! The interpenetration depth of two colliders (README, "Physics verdicts"): for two convex
//! polytopes, the separating-axis computation of their least separating translation.
//!
//! Two convex polytopes overlap by the least, over all unit directions `d`, of the overlap
//! of their projections on `d`; translating one by that much along `d` separates them, and
//! the least is reached at a face normal of either shape or at the cross product of an edge
//! of each (the separating-axis theorem). Every candidate axis gives an upper bound, and
//! the least over them all is the exact depth, with no iteration and no tolerance. Of the
//! edge pairs only those whose arcs cross on the Gauss map can give the least
//! ([`is_minkowski_face`]); trying only those is what keeps the measure cheap. parry merges
//! nearly coplanar triangles of a hull into one face with one normal, so across such a face
//! the Gauss map is approximate and the pruned least can lie a little above the least over
//! every edge pair: on `experiments/physics_validation.toml` 5 of 560 trials read up to
//! 54 µm deeper than with every pair, no verdict changed, and the run took 37 s instead of
//! 58 s (the YCB soup can's hull on the table cost 2 s a trial with every pair).
//!
//! parry's `contact` query (GJK, then EPA) was the measure before, and it is not reliable on
//! our pieces: on a wine-glass wall piece whose points lie 0.17–0.19 m from its body's origin
//! it reports 17.7 mm of penetration for a finger that does not touch the piece (this
//! separating-axis depth is 0, a point sample of the finger finds no point inside the hull,
//! and the same query with the two shapes swapped says they are 1.5 mm apart;
//! `sim::tests::the_depth_of_a_finger_beside_a_wall_piece_is_zero`).

use rapier3d::parry::shape::Shape;
use rapier3d::prelude::*;

use crate::geom::{Point3, Vector3};
use crate::sim::world::{from_pose, to_vec};

/// An edge of a polytope, world frame: its direction and the outward normals of its two
/// faces (the arc it spans on the Gauss map).
#[derive(Clone, Copy)]
struct Edge {
    dir: Vector3,
    normals: [Vector3; 2],
}

/// A convex polytope in the world frame, `f64`: its vertices, face normals and edges.
struct Polytope {
    vertices: Vec<Point3>,
    normals: Vec<Vector3>,
    edges: Vec<Edge>,
}

impl Polytope {
    /// `shape` at `pose` when it is a convex polyhedron or a cuboid (every collider of a
    /// trial is one), else `None`.
    fn of(pose: &Pose, shape: &dyn Shape) -> Option<Polytope> {
        let iso = from_pose(pose);
        let world = |v: Vector| iso * Point3::from(to_vec(v));
        let turn = |v: Vector| iso.rotation * to_vec(v);
        if let Some(c) = shape.as_convex_polyhedron() {
            let normals: Vec<Vector3> = c.faces().iter().map(|f| turn(f.normal)).collect();
            // parry keeps the edges between coplanar triangles of one face (both sides name
            // that face): they are no edges of the solid, and their zero-length arc is
            // never a Minkowski face, so they are left out here.
            let edges = c
                .edges()
                .iter()
                .filter(|e| e.faces[0] != e.faces[1])
                .filter_map(|e| {
                    let n = |f: u32| normals.get(f as usize).copied();
                    Some(Edge {
                        dir: turn(e.dir).try_normalize(1e-12)?,
                        normals: [n(e.faces[0])?, n(e.faces[1])?],
                    })
                })
                .collect();
            return Some(Polytope {
                vertices: c.points().iter().map(|&v| world(v)).collect(),
                normals,
                edges,
            });
        }
        let b = shape.as_cuboid()?;
        let h = b.half_extents;
        let mut vertices = Vec::with_capacity(8);
        for sx in [-1.0, 1.0] {
            for sy in [-1.0, 1.0] {
                for sz in [-1.0, 1.0] {
                    vertices.push(world(Vector::new(sx * h.x, sy * h.y, sz * h.z)));
                }
            }
        }
        let axes = [Vector::X, Vector::Y, Vector::Z].map(turn);
        // The 12 edges: 4 along each axis, between the faces ±(next axis) and ±(last axis).
        let mut edges = Vec::with_capacity(12);
        for i in 0..3 {
            let (j, k) = ((i + 1) % 3, (i + 2) % 3);
            for sj in [-1.0, 1.0] {
                for sk in [-1.0, 1.0] {
                    edges.push(Edge {
                        dir: axes[i],
                        normals: [axes[j] * sj, axes[k] * sk],
                    });
                }
            }
        }
        Some(Polytope {
            vertices,
            normals: axes.to_vec(),
            edges,
        })
    }

    /// The interval of the vertices' projections on `d`.
    fn extent(&self, d: &Vector3) -> (f64, f64) {
        self.vertices
            .iter()
            .map(|v| v.coords.dot(d))
            .fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), x| {
                (lo.min(x), hi.max(x))
            })
    }
}

/// Whether the arcs `a`–`b` and `c`–`d` of the Gauss map cross: then the two edges' cross
/// product is the normal of a face of the Minkowski difference, and only those edge pairs
/// can give the least overlap (D. Gregorius, "The Separating Axis Test between Convex
/// Polyhedra", GDC 2013). `c`, `d` are the second edge's face normals already negated.
fn is_minkowski_face(a: &Vector3, b: &Vector3, c: &Vector3, d: &Vector3) -> bool {
    let bxa = b.cross(a);
    let dxc = d.cross(c);
    let cba = c.dot(&bxa);
    let dba = d.dot(&bxa);
    let adc = a.dot(&dxc);
    let bdc = b.dot(&dxc);
    cba * dba < 0.0 && adc * bdc < 0.0 && cba * bdc > 0.0
}

/// The least overlap of `a` and `b` over the candidate axes: the face normals of either,
/// and the cross products of the edge pairs `pair` accepts; 0 when some axis separates.
fn least_overlap(a: &Polytope, b: &Polytope, pair: impl Fn(&Edge, &Edge) -> bool) -> f64 {
    let mut least = f64::INFINITY;
    let mut try_axis = |d: Vector3| {
        let n = d.norm();
        if n < 1e-9 {
            // Parallel edges: no axis.
            return;
        }
        let d = d / n;
        let (a_lo, a_hi) = a.extent(&d);
        let (b_lo, b_hi) = b.extent(&d);
        least = least.min((a_hi - b_lo).min(b_hi - a_lo));
    };
    for &d in a.normals.iter().chain(&b.normals) {
        try_axis(d);
    }
    for ea in &a.edges {
        for eb in &b.edges {
            if pair(ea, eb) {
                try_axis(ea.dir.cross(&eb.dir));
            }
        }
    }
    least.max(0.0)
}

/// Interpenetration depth of two shapes at their poses, metres (0 when they are apart or
/// touch): the separating-axis depth (module docs) for two polytopes, `None` for any other
/// pair of shapes. Only the edge pairs that form a face of the Minkowski difference are
/// tried ([`is_minkowski_face`]): the others cannot give the least overlap, and trying
/// every pair costs a few hundred thousand axes a step for a YCB hull on the table.
pub(super) fn penetration_depth(
    pose_a: &Pose,
    shape_a: &dyn Shape,
    pose_b: &Pose,
    shape_b: &dyn Shape,
) -> Option<f64> {
    let a = Polytope::of(pose_a, shape_a)?;
    let b = Polytope::of(pose_b, shape_b)?;
    Some(least_overlap(&a, &b, |ea, eb| {
        is_minkowski_face(
            &ea.normals[0],
            &ea.normals[1],
            &-eb.normals[0],
            &-eb.normals[1],
        )
    }))
}

#[cfg(test)]
pub(super) mod tests {
    use rapier3d::parry::shape::{ConvexPolyhedron, Cuboid};
    use rapier3d::prelude::*;

    use super::{Polytope, least_overlap, penetration_depth};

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
                        let v = piece.points()[piece.vertices_adj_to_face()
                            [f.first_vertex_or_edge as usize]
                            as usize];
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

    /// The pruned edge pairs give the same depth as every edge pair, on random hulls
    /// (8–40 points) at random poses, overlapping or not, against a hull and a box.
    #[test]
    fn the_minkowski_pruning_keeps_the_least_overlap() {
        let mut state = 0x9e37_79b9_7f4a_7c15u64;
        let mut rnd = move || {
            state ^= state << 13;
            state ^= state >> 7;
            state ^= state << 17;
            (state >> 40) as f32 / (1u64 << 24) as f32
        };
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
}
