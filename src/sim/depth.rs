//! The interpenetration depth of two colliders (README, "Physics verdicts"): for two convex
//! polytopes, the separating-axis computation of their least separating translation.
//!
//! Two convex polytopes overlap by the least, over all unit directions `d`, of the overlap
//! of their projections on `d`; translating one by that much along `d` separates them, and
//! the least is reached at a face normal of either shape or at the cross product of an edge
//! of each (the separating-axis theorem). Every candidate axis gives an upper bound, and
//! the least over them all is the exact depth, with no iteration and no tolerance. Of the
//! edge pairs only those whose arcs cross on the Gauss map can give the least
//! ([`minkowski_pair`]); trying only those is what keeps the measure cheap. parry merges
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
//!
//! Cost: a trial asks for the depth of every pair the narrow phase holds, each step (not only
//! those whose manifold is deep: `Sim::observe`), and a YCB scan's hull has hundreds of
//! vertices and faces. [`DepthCache`] converts each hull once and places its polytope once
//! per pose; [`Overlap::try_axis`] leaves an axis as soon as a few vertices prove it cannot
//! lower the least. Both give the bits of projecting everything (`tests::the_cached_depth_is_the_reference_depth_bit_for_bit`); on
//! the ten soup-can trials of `physics_validation.toml` (single rig, paper selection) they
//! cut the trials' instructions from 33.7 to 7.9 billion (callgrind, README "Speed"). The
//! trial keeps only the deepest penetration, so [`DepthCache::depth`] is told the running
//! maximum and stops at the first axis that overlaps by no more (most queries, after a face
//! normal or two), and places a hull's edges only for a query that reaches the edge axes:
//! on the slowest soak trial (README "Soak": the soup can, 1291 steps) the trial's
//! instructions fell from 1.88 to 0.55 billion, of which rapier's step is 0.46.

#[cfg(test)]
use rapier3d::parry::shape::Shape;
use rapier3d::prelude::*;

use crate::geom::{Isometry3, Point3, Vector3};
use crate::sim::world::{from_pose, to_vec};

/// An edge of a polytope, world frame: its direction and the outward normals of its two
/// faces (the arc it spans on the Gauss map).
#[derive(Clone, Copy)]
struct Edge {
    dir: Vector3,
    normals: [Vector3; 2],
    /// `normals[1] × normals[0]`, the normal of the arc's plane ([`minkowski_pair`]).
    arc: Vector3,
}

impl Edge {
    fn new(dir: Vector3, normals: [Vector3; 2]) -> Edge {
        Edge {
            dir,
            normals,
            arc: normals[1].cross(&normals[0]),
        }
    }
}

/// A convex polyhedron's own frame data as `f64`, built once per collider: its vertices
/// (the extreme ones first, [`spread_first`]), face normals, and the edges between two
/// different faces (direction, face indices). parry keeps the edges between coplanar triangles of one face
/// (both sides name that face): they are no edges of the solid, and their zero-length arc is
/// never a Minkowski face, so they are left out of `edges`; so is an edge naming a face that
/// does not exist. A cuboid has none of this (its polytope is built from its half extents).
#[derive(Default)]
struct LocalHull {
    vertices: Vec<Vector3>,
    normals: Vec<Vector3>,
    edges: Vec<(Vector3, [usize; 2])>,
}

impl LocalHull {
    fn of(c: &rapier3d::parry::shape::ConvexPolyhedron) -> LocalHull {
        let faces = c.faces().len();
        LocalHull {
            vertices: spread_first(c.points().iter().map(|&v| to_vec(v)).collect()),
            normals: c.faces().iter().map(|f| to_vec(f.normal)).collect(),
            edges: c
                .edges()
                .iter()
                .map(|e| (e.faces[0] as usize, e.faces[1] as usize, e.dir))
                .filter(|&(f0, f1, _)| f0 != f1 && f0 < faces && f1 < faces)
                .map(|(f0, f1, dir)| (to_vec(dir), [f0, f1]))
                .collect(),
        }
    }
}

/// `vertices` with the extreme ones along the 26 directions of a cube's faces, edges and
/// corners first (each once), then the others in their order. The early exit of
/// [`Overlap::try_axis`] needs a high and a low vertex along each axis among the first it
/// projects; a hull's vertices come in the mesh's order, often a patch at a time. The order
/// changes no extent (a minimum and a maximum are the same in any order).
fn spread_first(vertices: Vec<Vector3>) -> Vec<Vector3> {
    let mut first = Vec::new();
    for i in -1i8..=1 {
        for j in -1i8..=1 {
            for k in -1i8..=1 {
                let d = Vector3::new(i.into(), j.into(), k.into());
                if d == Vector3::zeros() {
                    continue;
                }
                let top = (0..vertices.len())
                    .max_by(|&a, &b| vertices[a].dot(&d).total_cmp(&vertices[b].dot(&d)));
                if let Some(top) = top
                    && !first.contains(&top)
                {
                    first.push(top);
                }
            }
        }
    }
    let rest = (0..vertices.len()).filter(|i| !first.contains(i));
    first
        .iter()
        .copied()
        .chain(rest)
        .map(|i| vertices[i])
        .collect()
}

/// A convex polytope in the world frame, `f64`: its vertices, face normals and edges.
#[derive(Default)]
struct Polytope {
    vertices: Vec<Point3>,
    normals: Vec<Vector3>,
    edges: Vec<Edge>,
}

impl Polytope {
    /// `shape` at `pose` when it is a convex polyhedron or a cuboid (every collider of a
    /// trial is one), else `None`.
    #[cfg(test)]
    fn of(pose: &Pose, shape: &dyn Shape) -> Option<Polytope> {
        let mut p = Polytope::default();
        if let Some(c) = shape.as_convex_polyhedron() {
            let (hull, iso) = (LocalHull::of(c), from_pose(pose));
            p.place_hull(&hull, &iso);
            p.place_hull_edges(&hull, &iso);
        } else {
            p.place_cuboid(shape.as_cuboid()?, &from_pose(pose));
        }
        Some(p)
    }

    /// Refills `self` with the vertices and face normals of `hull` placed at `iso` (reusing
    /// the allocations); its edges are [`place_hull_edges`](Polytope::place_hull_edges).
    fn place_hull(&mut self, hull: &LocalHull, iso: &Isometry3) {
        self.vertices.clear();
        self.vertices
            .extend(hull.vertices.iter().map(|&v| iso * Point3::from(v)));
        self.normals.clear();
        self.normals
            .extend(hull.normals.iter().map(|&n| iso.rotation * n));
    }

    /// Refills `self.edges` with those of `hull` placed at `iso`, after
    /// [`place_hull`](Polytope::place_hull) at the same pose.
    fn place_hull_edges(&mut self, hull: &LocalHull, iso: &Isometry3) {
        let normals = &self.normals;
        self.edges.clear();
        self.edges
            .extend(hull.edges.iter().filter_map(|&(dir, [f0, f1])| {
                Some(Edge::new(
                    (iso.rotation * dir).try_normalize(1e-12)?,
                    [normals[f0], normals[f1]],
                ))
            }));
    }

    /// Refills `self` with the box `b` placed at `iso`: 8 vertices, its 3 axes as the face
    /// normals (a box's extent along `-n` is that along `n`), its 12 edges.
    fn place_cuboid(&mut self, b: &Cuboid, iso: &Isometry3) {
        let h = b.half_extents;
        self.vertices.clear();
        for sx in [-1.0, 1.0] {
            for sy in [-1.0, 1.0] {
                for sz in [-1.0, 1.0] {
                    let v = to_vec(Vector::new(sx * h.x, sy * h.y, sz * h.z));
                    self.vertices.push(iso * Point3::from(v));
                }
            }
        }
        let axes = [Vector::X, Vector::Y, Vector::Z].map(|v| iso.rotation * to_vec(v));
        // The 12 edges: 4 along each axis, between the faces ±(next axis) and ±(last axis).
        self.edges.clear();
        for i in 0..3 {
            let (j, k) = ((i + 1) % 3, (i + 2) % 3);
            for sj in [-1.0, 1.0] {
                for sk in [-1.0, 1.0] {
                    self.edges
                        .push(Edge::new(axes[i], [axes[j] * sj, axes[k] * sk]));
                }
            }
        }
        self.normals.clear();
        self.normals.extend(axes);
    }

    /// The overlap of the projections of `self` and `other` on `d`,
    /// `(self_hi − other_lo).min(other_hi − self_lo)`: negative when `d` separates them, and
    /// on a unit `d` an upper bound of their least separating translation.
    fn overlap(&self, other: &Polytope, d: &Vector3) -> f64 {
        let (a_lo, a_hi) = self.extent(d);
        let (b_lo, b_hi) = other.extent(d);
        (a_hi - b_lo).min(b_hi - a_lo)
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

/// Whether the arc of edge `ea` and the arc of edge `eb` negated cross on the Gauss map:
/// then the two edges' cross product is the normal of a face of the Minkowski difference,
/// and only those edge pairs can give the least overlap (D. Gregorius, "The Separating Axis
/// Test between Convex Polyhedra", GDC 2013).
///
/// With `a`, `b` the normals of `ea`, and `c`, `d` those of `eb` negated, the arcs cross when
/// `(c·(b×a)) (d·(b×a)) < 0`, `(a·(d×c)) (b·(d×c)) < 0` and `(c·(b×a)) (b·(d×c)) > 0`. Here
/// `b×a` and `d×c` are the edges' `arc`s (`(−m₁)×(−m₀) = m₁×m₀` exactly), and the negations
/// of `c` and `d` are taken out of the products (exact in floating point), so each pair
/// costs four dot products.
fn minkowski_pair(ea: &Edge, eb: &Edge) -> bool {
    let [a, b] = &ea.normals;
    let [m0, m1] = &eb.normals;
    // c·(b×a) = −m0·(b×a), d·(b×a) = −m1·(b×a): their product is m0·(b×a) m1·(b×a).
    let m0a = m0.dot(&ea.arc);
    let m1a = m1.dot(&ea.arc);
    // The second edge's dot products only when the first test passes.
    m0a * m1a < 0.0 && {
        let adc = a.dot(&eb.arc);
        let bdc = b.dot(&eb.arc);
        // (c·(b×a)) (b·(d×c)) > 0 ⇔ (m0·(b×a)) (b·(d×c)) < 0.
        adc * bdc < 0.0 && m0a * bdc < 0.0
    }
}

/// Vertices of the larger polytope projected between two checks of the early exit of
/// [`Overlap::try_axis`].
const EXIT_CHECK_EVERY: usize = 8;

/// The least overlap over the axes tried so far (the state of [`least_overlap`]), of the
/// polytopes `a` and `b` its methods are given (always the same two).
struct Overlap {
    /// Whether `a` has fewer vertices than `b`: its extent is computed whole, and the
    /// other's vertices are projected with the early exit.
    a_small: bool,
    least: f64,
    /// The unit axis of `least`, pointing from `a` toward `b` (the way `b` leaves `a` by
    /// the least translation); zero before any axis lowered it.
    axis: Vector3,
    /// Below this the least is not needed ([`least_overlap`]).
    enough: f64,
}

impl Overlap {
    fn new(a: &Polytope, b: &Polytope, enough: f64) -> Overlap {
        Overlap {
            a_small: a.vertices.len() < b.vertices.len(),
            least: f64::INFINITY,
            axis: Vector3::zeros(),
            enough,
        }
    }

    /// Lowers `least` to the overlap of `a` and `b` along `d` when that is smaller.
    ///
    /// Exact, and cheaper than projecting both polytopes whole: the smaller one's extent is
    /// computed first, then the larger one's vertices are projected in turn, the extreme
    /// ones first ([`spread_first`]). Its interval so far lies inside its whole extent, so
    /// the overlap computed from it bounds the axis's overlap from below; once that bound
    /// reaches `least`, the axis cannot lower it and is left. An axis that does lower it is
    /// projected whole, so `least` is the same number, bit for bit, as with every axis
    /// projected whole.
    fn try_axis(&mut self, a: &Polytope, b: &Polytope, d: Vector3) {
        let n = d.norm();
        if n < 1e-9 {
            // Parallel edges: no axis.
            return;
        }
        let d = d / n;
        let (small, large) = if self.a_small { (a, b) } else { (b, a) };
        let (s_lo, s_hi) = small.extent(&d);
        // The overlap `(a_hi - b_lo).min(b_hi - a_lo)`, in that order.
        let overlap = |l_lo: f64, l_hi: f64| {
            if self.a_small {
                (s_hi - l_lo).min(l_hi - s_lo)
            } else {
                (l_hi - s_lo).min(s_hi - l_lo)
            }
        };
        let (mut lo, mut hi) = (f64::INFINITY, f64::NEG_INFINITY);
        for chunk in large.vertices.chunks(EXIT_CHECK_EVERY) {
            for v in chunk {
                let x = v.coords.dot(&d);
                lo = lo.min(x);
                hi = hi.max(x);
            }
            if overlap(lo, hi) >= self.least {
                return;
            }
        }
        let o = overlap(lo, hi);
        if o < self.least {
            self.least = o;
            // `a_hi − b_lo` is the smaller overlap when `a` lies on the `−d` side of `b`.
            let ((a_lo, a_hi), (b_lo, b_hi)) = if self.a_small {
                ((s_lo, s_hi), (lo, hi))
            } else {
                ((lo, hi), (s_lo, s_hi))
            };
            self.axis = if a_hi - b_lo <= b_hi - a_lo { d } else { -d };
        }
    }

    /// What [`least_overlap`] returns once the axes tried so far decide it: 0 when one
    /// separates the two (whatever the other axes give), the least so far when it is at
    /// most `enough`; `None` while the other axes are still needed.
    fn settled(&self) -> Option<f64> {
        if self.least < 0.0 {
            Some(0.0)
        } else if self.least <= self.enough {
            Some(self.least)
        } else {
            None
        }
    }

    /// Tries the face normals of `a` and `b`, the smaller polytope's first (a finger pad's
    /// or the table's normal is usually the least, which makes the early exit of
    /// [`Overlap::try_axis`] take most of the other axes); [`Overlap::settled`] after each.
    fn faces(&mut self, a: &Polytope, b: &Polytope) -> Option<f64> {
        let (first, second) = if self.a_small { (a, b) } else { (b, a) };
        for &d in first.normals.iter().chain(&second.normals) {
            self.try_axis(a, b, d);
            if let Some(r) = self.settled() {
                return Some(r);
            }
        }
        None
    }

    /// Tries the cross products of the edge pairs `pair` accepts, after
    /// [`faces`](Overlap::faces); the result of [`least_overlap`].
    fn edges(&mut self, a: &Polytope, b: &Polytope, pair: impl Fn(&Edge, &Edge) -> bool) -> f64 {
        for ea in &a.edges {
            for eb in &b.edges {
                if pair(ea, eb) {
                    self.try_axis(a, b, ea.dir.cross(&eb.dir));
                    if let Some(r) = self.settled() {
                        return r;
                    }
                }
            }
        }
        self.least.max(0.0)
    }
}

/// The least overlap of `a` and `b` over the candidate axes: the face normals of either,
/// and the cross products of the edge pairs `pair` accepts; 0 when some axis separates.
///
/// A caller that only needs the least when it exceeds `enough` (a running maximum) says so:
/// once an axis's overlap is at most `enough`, the least is too (it is a minimum over the
/// axes), and the rest are not tried; the number returned is then that overlap (or 0), not
/// the least. A least above `enough` is the same number, bit for bit, as with `enough` at
/// −∞: every axis is tried.
#[cfg(test)]
fn least_overlap(
    a: &Polytope,
    b: &Polytope,
    pair: impl Fn(&Edge, &Edge) -> bool,
    enough: f64,
) -> f64 {
    let mut o = Overlap::new(a, b, enough);
    o.faces(a, b).unwrap_or_else(|| o.edges(a, b, pair))
}

/// Interpenetration depth of two shapes at their poses, metres (0 when they are apart or
/// touch): the separating-axis depth (module docs) for two polytopes, `None` for any other
/// pair of shapes. Only the edge pairs that form a face of the Minkowski difference are tried
/// ([`minkowski_pair`]): the others cannot give the least overlap, and trying every pair
/// costs a few hundred thousand axes a step for a YCB hull on the table.
#[cfg(test)]
fn penetration_depth(
    pose_a: &Pose,
    shape_a: &dyn Shape,
    pose_b: &Pose,
    shape_b: &dyn Shape,
) -> Option<f64> {
    let a = Polytope::of(pose_a, shape_a)?;
    let b = Polytope::of(pose_b, shape_b)?;
    Some(least_overlap(&a, &b, minkowski_pair, f64::NEG_INFINITY))
}

/// One collider's polytope for [`DepthCache`]: its own frame data (hulls only), and the
/// world-frame polytope at the last pose it was placed at.
struct Placed {
    collider: ColliderHandle,
    local: LocalHull,
    /// The bits of the pose `world` is at ([`pose_bits`]).
    pose: Option<[u32; 7]>,
    /// That pose.
    iso: Isometry3,
    /// Whether `world.edges` are at that pose too. A hull's edges are placed only when a
    /// depth needs its edge axes: most queries are settled by the face normals
    /// ([`least_overlap`]), and placing the edges (a rotation and a normalisation each) cost
    /// more than placing the vertices.
    edges_placed: bool,
    world: Polytope,
}

impl Placed {
    /// Places the hull's edges at the pose, if they are not yet.
    fn place_edges(&mut self) {
        if !self.edges_placed {
            self.world.place_hull_edges(&self.local, &self.iso);
            self.edges_placed = true;
        }
    }
}

/// The bits of a pose's quaternion and translation: equal bits give the same `f64` polytope
/// (`==` on floats would take −0 for 0).
fn pose_bits(p: &Pose) -> [u32; 7] {
    let [qx, qy, qz, qw] = p.rotation.to_array();
    let [x, y, z] = p.translation.to_array();
    [qx, qy, qz, qw, x, y, z].map(f32::to_bits)
}

/// [`penetration_depth`] for the colliders of one world, the same numbers with less work:
/// each hull's own-frame data is converted once, and each collider's world-frame polytope
/// is placed once per pose (an object piece that touches the table and both fingers in a
/// step is placed once, not three times), into reused buffers.
#[derive(Default)]
pub(super) struct DepthCache {
    placed: Vec<Placed>,
}

impl DepthCache {
    /// [`penetration_depth`] of colliders `a` and `b` of `colliders` when it exceeds
    /// `enough`; at most `enough` (or 0) otherwise ([`least_overlap`]). A unit `hint` (the
    /// contact normal) is one more candidate axis, tried first: the overlap along any axis
    /// bounds the depth from above, and on a scanned hull the face normals and the pruned
    /// edge pairs can miss the least (parry merges nearly coplanar triangles, so the Gauss
    /// map is approximate): on the cracker box of `physics_validation` they read 2.05 mm
    /// where the contact normal showed at most 1.00 mm. With a hint the depth is the least
    /// over the candidates and the hint. Returned with the unit axis of the least overlap
    /// found, pointing from `a` toward `b` (zero when the hint settled it).
    pub(super) fn depth(
        &mut self,
        colliders: &ColliderSet,
        a: ColliderHandle,
        b: ColliderHandle,
        enough: f64,
        hint: Option<Vector3>,
    ) -> Option<(f64, Vector3)> {
        let ia = self.place(colliders, a)?;
        let ib = self.place(colliders, b)?;
        let (pa, pb) = (&self.placed[ia].world, &self.placed[ib].world);
        let mut o = Overlap::new(pa, pb, enough);
        if let Some(h) = hint {
            o.least = pa.overlap(pb, &h);
            if let Some(d) = o.settled() {
                return Some((d, o.axis));
            }
        }
        // `least_overlap`, placing the edges only if the face normals do not settle it.
        if let Some(d) = o.faces(pa, pb) {
            return Some((d, o.axis));
        }
        self.placed[ia].place_edges();
        self.placed[ib].place_edges();
        let (pa, pb) = (&self.placed[ia].world, &self.placed[ib].world);
        let d = o.edges(pa, pb, minkowski_pair);
        Some((d, o.axis))
    }

    /// The least separating translation of colliders `a` and `b` when they overlap: its
    /// length (the [`depth`](DepthCache::depth), every axis tried) and its unit direction,
    /// pointing from `a` toward `b`. `None` when they do not overlap, or when either is
    /// neither a convex polyhedron nor a cuboid.
    pub(super) fn least_translation(
        &mut self,
        colliders: &ColliderSet,
        a: ColliderHandle,
        b: ColliderHandle,
    ) -> Option<(f64, Vector3)> {
        // At `enough` 0 every axis is tried unless one separates the two.
        self.depth(colliders, a, b, 0.0, None)
            .filter(|&(d, _)| d > 0.0)
    }

    /// The overlap of the projections of colliders `a` and `b` on the unit axis `d`,
    /// metres (negative when `d` separates them); `None` as for
    /// [`least_translation`](DepthCache::least_translation).
    pub(super) fn overlap_along(
        &mut self,
        colliders: &ColliderSet,
        a: ColliderHandle,
        b: ColliderHandle,
        d: Vector3,
    ) -> Option<f64> {
        let ia = self.place(colliders, a)?;
        let ib = self.place(colliders, b)?;
        Some(self.placed[ia].world.overlap(&self.placed[ib].world, &d))
    }

    /// The index in `placed` of collider `h` placed at its current pose, `None` when it is
    /// neither a convex polyhedron nor a cuboid.
    fn place(&mut self, colliders: &ColliderSet, h: ColliderHandle) -> Option<usize> {
        let c = &colliders[h];
        let shape = c.shape();
        let hull = shape.as_convex_polyhedron();
        let cuboid = shape.as_cuboid();
        if hull.is_none() && cuboid.is_none() {
            return None;
        }
        let i = match self.placed.iter().position(|p| p.collider == h) {
            Some(i) => i,
            None => {
                self.placed.push(Placed {
                    collider: h,
                    local: hull.map(LocalHull::of).unwrap_or_default(),
                    pose: None,
                    iso: Isometry3::identity(),
                    edges_placed: false,
                    world: Polytope::default(),
                });
                self.placed.len() - 1
            }
        };
        let p = &mut self.placed[i];
        let bits = pose_bits(c.position());
        if p.pose != Some(bits) {
            p.iso = from_pose(c.position());
            match cuboid {
                Some(b) => p.world.place_cuboid(b, &p.iso),
                None => p.world.place_hull(&p.local, &p.iso),
            }
            // A box's 12 edges come with its placement.
            p.edges_placed = cuboid.is_some();
            p.pose = Some(bits);
        }
        Some(i)
    }
}

#[cfg(test)]
pub(super) mod tests;
