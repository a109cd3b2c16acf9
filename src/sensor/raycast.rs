//! The ray-casting scene: one parry3d BVH over every triangle and primitive, first hit.

use std::cell::Cell;

use parry3d::bounding_volume::{Aabb, BoundingVolume};
use parry3d::math::Vector as V3;
use parry3d::partitioning::{Bvh, BvhBuildStrategy};
use parry3d::query::Ray;

use super::SensorError;
use crate::geom::{Isometry3, Matrix3, Point3, Vector3};
use crate::objects::{ObjectModel, SurfacePart};

/// Thickness of the simulated table top, metres: the table is a box whose top face is the
/// plane z = 0 (scene.md) and whose bottom is at z = −0.04. Nothing below it is modelled.
pub const TABLE_THICKNESS_M: f64 = 0.04;

/// The table (scene.md): a box with its top face at z = 0, centred on the world origin.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Table {
    /// Footprint along world X and Y, metres (default 1.2 × 0.8).
    pub size_m: [f64; 2],
}

impl Default for Table {
    fn default() -> Self {
        Table { size_m: [1.2, 0.8] }
    }
}

/// What the sensor can see, world frame.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct Scene {
    /// The table, if any.
    pub table: Option<Table>,
    /// Objects with their pose `world_from_body` (the body frame is the object's frame at
    /// rest on the table at the origin, see [`ObjectModel`]).
    pub objects: Vec<(Isometry3, ObjectModel)>,
}

impl Scene {
    /// The default table and one object standing at the origin (`world_from_body` = identity).
    pub fn table_and_object(object: ObjectModel) -> Self {
        Scene {
            table: Some(Table::default()),
            objects: vec![(Isometry3::identity(), object)],
        }
    }
}

/// What a ray hit.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum SurfaceId {
    /// The table.
    Table,
    /// Object `object` (index in [`Scene::objects`]), surface part `part`.
    Object {
        /// Index in [`Scene::objects`].
        object: usize,
        /// Index in the object's `surface`.
        part: usize,
    },
}

/// The first hit of a ray, world frame.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct RayHit {
    /// Ray parameter of the hit: the hit is `origin + toi * direction` (for a camera ray
    /// scaled to unit camera z, this is the depth, metres).
    pub toi: f64,
    /// The hit point, world frame, metres.
    pub point_in_world: Point3,
    /// Outward unit surface normal at the hit, world frame (a mesh's face normal, from the
    /// counter-clockwise winding).
    pub normal_in_world: Vector3,
    /// The surface hit.
    pub surface: SurfaceId,
}

/// Up to this many primitives are tested one by one instead of through their BVH.
const BRUTE_FORCE_MAX_PRIMS: usize = 8;

/// A triangle in the world frame, stored for Möller–Trumbore.
#[derive(Debug, Clone, Copy)]
struct Tri {
    a: V3,
    e1: V3,
    e2: V3,
}

/// A rigid frame stored for fast ray transforms: `p_world = rot * p_local + centre`.
#[derive(Debug, Clone, Copy)]
struct LocalFrame {
    centre: Vector3,
    /// Columns: the local axes in the world frame.
    rot: Matrix3,
    /// `rot` is the identity (the table, unrotated parts): skip the products.
    identity_rot: bool,
}

impl LocalFrame {
    fn new(world_from_local: Isometry3) -> Self {
        let rot = world_from_local.rotation.to_rotation_matrix().into_inner();
        LocalFrame {
            centre: world_from_local.translation.vector,
            rot,
            identity_rot: rot == Matrix3::identity(),
        }
    }

    fn point_to_world(&self, p: &Point3) -> Point3 {
        Point3::from(self.rot * p.coords + self.centre)
    }

    fn point_to_local(&self, p: &Point3) -> Point3 {
        if self.identity_rot {
            Point3::from(p.coords - self.centre)
        } else {
            Point3::from(self.rot.tr_mul(&(p.coords - self.centre)))
        }
    }

    fn vector_to_local(&self, v: &Vector3) -> Vector3 {
        if self.identity_rot {
            *v
        } else {
            self.rot.tr_mul(v)
        }
    }

    fn vector_to_world(&self, v: &Vector3) -> Vector3 {
        if self.identity_rot { *v } else { self.rot * v }
    }
}

/// An analytic primitive, world frame.
#[derive(Debug, Clone, Copy)]
enum Prim {
    /// A box: `local_from_world`, half extents (local axes).
    Cuboid {
        world_from_local: LocalFrame,
        half_extents: Vector3,
    },
    /// A cylinder with axis local Z.
    Cylinder {
        world_from_local: LocalFrame,
        radius: f64,
        half_height: f64,
    },
}

/// A [`Scene`] prepared for ray casting: every mesh triangle (transformed to the world, `f32`)
/// is a leaf of one parry3d [`Bvh`], every box and cylinder part and the table box a leaf of a
/// second one (both built with [`BvhBuildStrategy::Binned`]). A ray is cast on the primitives
/// first, then on the triangles up to the primitives' first hit.
///
/// Measured (benches/render.rs, 640 × 480, 16k-triangle bottle on the table, shared 2-core
/// machine): putting the table box in the same tree as the triangles made every node on its
/// path as large as the table, so rays hitting the table walked deep into the mesh (3.3×
/// slower than two trees); a scalar slab test on the triangles' bounding box, bounded by the
/// primitives' hit, skips the tree for most rays (−15 % CPU per frame). On the bottle alone
/// the flat tree with this early-out used 7.5 ms CPU per frame against 10.5–12.5 ms for
/// parry's `TriMesh::cast_local_ray` (its own BVH), same rays. Triangles are tested with Möller–Trumbore in `f32` (no back-face culling, so open
/// meshes are seen from both sides); boxes (slab test) and cylinders (quadratic plus caps) are
/// tested exactly in `f64`, written by hand because parry's cylinder ray cast (GJK) is wrong
/// near the cap rim (`../shared/notes/rapier-0.36.md`, pitfall 5). Primitives are solids seen
/// from outside: a ray starting inside a box or cylinder does not hit it.
#[derive(Debug, Clone)]
pub struct RayScene {
    /// BVH over `tris`.
    tri_bvh: Bvh,
    /// Bounding box of all triangles (`None` without triangles), world frame.
    tri_bounds: Option<(V3, V3)>,
    /// BVH over `prims` (kept apart so that the huge table box does not enlarge every node
    /// of the triangle tree).
    prim_bvh: Bvh,
    tris: Vec<Tri>,
    /// Surface of each triangle.
    tri_ids: Vec<SurfaceId>,
    prims: Vec<(Prim, SurfaceId)>,
}

fn v3(p: &Vector3) -> V3 {
    V3::new(p.x as f32, p.y as f32, p.z as f32)
}

fn vec64(v: V3) -> Vector3 {
    Vector3::new(f64::from(v.x), f64::from(v.y), f64::from(v.z))
}

fn aabb_of_points(points: impl IntoIterator<Item = Point3>) -> Aabb {
    let mut mins = Vector3::repeat(f64::INFINITY);
    let mut maxs = Vector3::repeat(f64::NEG_INFINITY);
    for p in points {
        mins = mins.inf(&p.coords);
        maxs = maxs.sup(&p.coords);
    }
    // Pad by a little more than the f32 rounding of the coordinates.
    let pad = Vector3::repeat(1e-6) + (mins.abs().sup(&maxs.abs())) * 1e-6;
    Aabb::new(v3(&(mins - pad)), v3(&(maxs + pad)))
}

impl Prim {
    fn aabb(&self) -> Aabb {
        match *self {
            Prim::Cuboid {
                world_from_local,
                half_extents: h,
            } => aabb_of_points((0..8).map(|i| {
                let s = |bit: u32| if i & (1 << bit) == 0 { -1.0 } else { 1.0 };
                world_from_local.point_to_world(&Point3::new(s(0) * h.x, s(1) * h.y, s(2) * h.z))
            })),
            Prim::Cylinder {
                world_from_local,
                radius,
                half_height,
            } => {
                let c = world_from_local.centre;
                let axis = world_from_local.rot.column(2).into_owned();
                // Tight box of a cylinder: extent along world axis i is
                // |a_i| h + r sqrt(1 − a_i²).
                let ext = Vector3::from_fn(|i, _| {
                    axis[i].abs() * half_height + radius * (1.0 - axis[i] * axis[i]).max(0.0).sqrt()
                });
                aabb_of_points([Point3::from(c - ext), Point3::from(c + ext)])
            }
        }
    }

    /// Exact first entry of the ray `o + t d` (world frame, `f64`) with `0 < t < max_toi`,
    /// with the outward world normal.
    fn cast(&self, o: &Point3, d: &Vector3, max_toi: f64) -> Option<(f64, Vector3)> {
        match *self {
            Prim::Cuboid {
                world_from_local,
                half_extents,
            } => {
                let lo = world_from_local.point_to_local(o);
                let ld = world_from_local.vector_to_local(d);
                let (t, n) = cast_box(&lo, &ld, &half_extents)?;
                (t < max_toi).then(|| (t, world_from_local.vector_to_world(&n)))
            }
            Prim::Cylinder {
                world_from_local,
                radius,
                half_height,
            } => {
                let lo = world_from_local.point_to_local(o);
                let ld = world_from_local.vector_to_local(d);
                let (t, n) = cast_cylinder(&lo, &ld, radius, half_height)?;
                (t < max_toi).then(|| (t, world_from_local.vector_to_world(&n)))
            }
        }
    }
}

/// Slab test: first entry `t > 0` of the ray `o + t d` into the box `|x_i| ≤ h_i` (local
/// frame), with the outward normal of the entry face. `None` when the ray misses or starts
/// inside.
fn cast_box(o: &Point3, d: &Vector3, h: &Vector3) -> Option<(f64, Vector3)> {
    let mut t_enter = f64::NEG_INFINITY;
    let mut t_exit = f64::INFINITY;
    let mut enter_axis = 0;
    for i in 0..3 {
        if d[i] == 0.0 {
            if o[i].abs() > h[i] {
                return None;
            }
            continue;
        }
        let inv = 1.0 / d[i];
        let (mut t0, mut t1) = ((-h[i] - o[i]) * inv, (h[i] - o[i]) * inv);
        if t0 > t1 {
            std::mem::swap(&mut t0, &mut t1);
        }
        if t0 > t_enter {
            t_enter = t0;
            enter_axis = i;
        }
        t_exit = t_exit.min(t1);
    }
    if t_enter > t_exit || t_enter <= 0.0 {
        return None;
    }
    let mut n = Vector3::zeros();
    n[enter_axis] = -d[enter_axis].signum();
    Some((t_enter, n))
}

/// Exact first entry `t > 0` of the ray `o + t d` into the solid cylinder `x² + y² ≤ r²`,
/// `|z| ≤ h` (local frame), with its outward normal: the side by the quadratic
/// `|o_xy + t d_xy|² = r²` (numerically stable root), the caps by the planes `z = ±h`.
/// `None` when the ray misses or starts inside.
fn cast_cylinder(o: &Point3, d: &Vector3, r: f64, h: f64) -> Option<(f64, Vector3)> {
    let inside_radial = o.x * o.x + o.y * o.y <= r * r;
    if inside_radial && o.z.abs() <= h {
        return None;
    }
    let mut best: Option<(f64, Vector3)> = None;
    // Side: a t² + 2 b t + c = 0.
    let a = d.x * d.x + d.y * d.y;
    let b = o.x * d.x + o.y * d.y;
    let c = o.x * o.x + o.y * o.y - r * r;
    if a > 0.0 && c > 0.0 {
        let disc = b * b - a * c;
        if disc >= 0.0 {
            // Entry root (smaller): q = −(b + sign(b) √disc); roots q / a and c / q.
            let q = -(b + b.signum() * disc.sqrt());
            let (t0, t1) = (q / a, if q != 0.0 { c / q } else { f64::INFINITY });
            let t = t0.min(t1);
            if t > 0.0 {
                let z = o.z + t * d.z;
                if z.abs() <= h {
                    let (x, y) = (o.x + t * d.x, o.y + t * d.y);
                    best = Some((t, Vector3::new(x, y, 0.0) / r));
                }
            }
        }
    }
    // The cap facing the origin.
    if o.z.abs() > h && d.z != 0.0 {
        let zc = h * o.z.signum();
        let t = (zc - o.z) / d.z;
        if t > 0.0 && best.is_none_or(|(bt, _)| t < bt) {
            let (x, y) = (o.x + t * d.x, o.y + t * d.y);
            if x * x + y * y <= r * r {
                best = Some((t, Vector3::new(0.0, 0.0, o.z.signum())));
            }
        }
    }
    best
}

/// Möller–Trumbore, `f32`, two-sided. Returns `t` in `(0, max_toi)`.
#[inline]
fn cast_tri(tri: &Tri, o: V3, d: V3, max_toi: f32) -> Option<f32> {
    // Tolerance on the barycentric tests so that rays through a shared edge cannot slip
    // between two triangles after rounding.
    const EDGE_EPS: f32 = 1e-6;
    let p = d.cross(tri.e2);
    let det = tri.e1.dot(p);
    if det.abs() < 1e-20 {
        return None;
    }
    let inv = 1.0 / det;
    let s = o - tri.a;
    let u = s.dot(p) * inv;
    if !(-EDGE_EPS..=1.0 + EDGE_EPS).contains(&u) {
        return None;
    }
    let q = s.cross(tri.e1);
    let v = d.dot(q) * inv;
    if v < -EDGE_EPS || u + v > 1.0 + EDGE_EPS {
        return None;
    }
    let t = tri.e2.dot(q) * inv;
    (t > 0.0 && t < max_toi).then_some(t)
}

fn check_point(p: &Point3) -> bool {
    p.coords.iter().all(|c| c.is_finite())
}

impl RayScene {
    /// Builds the BVH over the table and every object's surface parts, transformed by each
    /// object's `world_from_body`.
    ///
    /// Errors: [`SensorError::InvalidSurface`] for a triangle index out of range, a non-finite
    /// vertex or pose, a non-positive or non-finite radius, half height or half extent;
    /// [`SensorError::InvalidTable`] for a bad table size.
    pub fn new(scene: &Scene) -> Result<Self, SensorError> {
        let mut tris = Vec::new();
        let mut tri_ids = Vec::new();
        let mut prims = Vec::new();
        if let Some(table) = &scene.table {
            let [sx, sy] = table.size_m;
            if !(sx.is_finite() && sy.is_finite() && sx > 0.0 && sy > 0.0) {
                return Err(SensorError::InvalidTable {
                    size_m: table.size_m,
                });
            }
            prims.push((
                Prim::Cuboid {
                    world_from_local: LocalFrame::new(Isometry3::translation(
                        0.0,
                        0.0,
                        -TABLE_THICKNESS_M / 2.0,
                    )),
                    half_extents: Vector3::new(sx / 2.0, sy / 2.0, TABLE_THICKNESS_M / 2.0),
                },
                SurfaceId::Table,
            ));
        }
        for (oi, (world_from_body, model)) in scene.objects.iter().enumerate() {
            let err = |part: usize, reason: String| SensorError::InvalidSurface {
                object: oi,
                name: model.name.clone(),
                part,
                reason,
            };
            let pose_ok = world_from_body
                .translation
                .vector
                .iter()
                .chain(world_from_body.rotation.coords.iter())
                .all(|c| c.is_finite());
            if !pose_ok {
                return Err(err(0, "world_from_body is not finite".into()));
            }
            for (pi, part) in model.surface.iter().enumerate() {
                let id = SurfaceId::Object {
                    object: oi,
                    part: pi,
                };
                match part {
                    SurfacePart::Mesh {
                        vertices,
                        triangles,
                    } => {
                        if let Some(k) = vertices.iter().position(|p| !check_point(p)) {
                            return Err(err(pi, format!("vertex {k} is not finite")));
                        }
                        let world: Vec<V3> = vertices
                            .iter()
                            .map(|p| v3(&(world_from_body * p).coords))
                            .collect();
                        for (ti, t) in triangles.iter().enumerate() {
                            let get = |k: u32| {
                                world.get(k as usize).copied().ok_or_else(|| {
                                    err(
                                        pi,
                                        format!(
                                            "triangle {ti} uses vertex {k}, but there are {} vertices",
                                            world.len()
                                        ),
                                    )
                                })
                            };
                            let (a, b, c) = (get(t[0])?, get(t[1])?, get(t[2])?);
                            if (b - a).cross(c - a).length_squared() == 0.0 {
                                // A zero-area triangle can never be hit and has no normal.
                                continue;
                            }
                            tris.push(Tri {
                                a,
                                e1: b - a,
                                e2: c - a,
                            });
                            tri_ids.push(id);
                        }
                    }
                    SurfacePart::Cuboid {
                        body_from_part,
                        half_extents,
                    } => {
                        if !half_extents.iter().all(|h| h.is_finite() && *h > 0.0) {
                            return Err(err(
                                pi,
                                format!("half_extents {half_extents:?} must be finite and > 0"),
                            ));
                        }
                        prims.push((
                            Prim::Cuboid {
                                world_from_local: LocalFrame::new(world_from_body * body_from_part),
                                half_extents: *half_extents,
                            },
                            id,
                        ));
                    }
                    SurfacePart::Cylinder {
                        body_from_part,
                        radius,
                        half_height,
                    } => {
                        for (field, v) in [("radius", radius), ("half_height", half_height)] {
                            if !(v.is_finite() && *v > 0.0) {
                                return Err(err(
                                    pi,
                                    format!("{field} = {v} must be finite and > 0"),
                                ));
                            }
                        }
                        prims.push((
                            Prim::Cylinder {
                                world_from_local: LocalFrame::new(world_from_body * body_from_part),
                                radius: *radius,
                                half_height: *half_height,
                            },
                            id,
                        ));
                    }
                }
            }
        }
        let tri_leaves = tris.iter().map(|t| {
            let (a, b, c) = (t.a, t.a + t.e1, t.a + t.e2);
            aabb_of_points([a, b, c].map(|p| Point3::from(vec64(p))))
        });
        let tri_aabbs: Vec<Aabb> = tri_leaves.collect();
        let tri_bounds = tri_aabbs
            .iter()
            .copied()
            .reduce(|a, b| a.merged(&b))
            .map(|b| (b.mins, b.maxs));
        let tri_bvh = Bvh::from_leaves(BvhBuildStrategy::Binned, &tri_aabbs);
        let prim_bvh = Bvh::from_iter(
            BvhBuildStrategy::Binned,
            prims.iter().map(|(p, _)| p.aabb()).enumerate(),
        );
        Ok(RayScene {
            tri_bvh,
            tri_bounds,
            prim_bvh,
            tris,
            tri_ids,
            prims,
        })
    }

    /// Number of triangles (all mesh parts).
    pub fn num_triangles(&self) -> usize {
        self.tris.len()
    }

    /// Number of analytic primitives (boxes, cylinders, the table).
    pub fn num_primitives(&self) -> usize {
        self.prims.len()
    }

    /// First hit of the ray `origin + t * direction`, `0 < t < max_toi` (world frame, metres;
    /// `direction` need not be a unit vector, `t` is in its units).
    pub fn cast(&self, origin: &Point3, direction: &Vector3, max_toi: f64) -> Option<RayHit> {
        let (toi, normal, surface) = match self.first_hit(origin, direction, max_toi)? {
            Winner::Tri { leaf, toi } => {
                let tri = &self.tris[leaf as usize];
                let n = vec64(tri.e1.cross(tri.e2)).normalize();
                (
                    tri_toi_f64(tri, &n, origin, direction, toi),
                    n,
                    self.tri_ids[leaf as usize],
                )
            }
            Winner::Prim { leaf, toi, normal } => (toi, normal, self.prims[leaf as usize].1),
        };
        Some(RayHit {
            toi,
            point_in_world: origin + direction * toi,
            normal_in_world: normal,
            surface,
        })
    }

    /// Like [`RayScene::cast`], the ray parameter of the first hit only.
    pub fn cast_toi(&self, origin: &Point3, direction: &Vector3, max_toi: f64) -> Option<f64> {
        Some(match self.first_hit(origin, direction, max_toi)? {
            Winner::Tri { leaf, toi } => {
                let tri = &self.tris[leaf as usize];
                // The plane normal need not be unit for the plane intersection.
                let n = vec64(tri.e1.cross(tri.e2));
                tri_toi_f64(tri, &n, origin, direction, toi)
            }
            Winner::Prim { toi, .. } => toi,
        })
    }

    fn first_hit(&self, origin: &Point3, direction: &Vector3, max_toi: f64) -> Option<Winner> {
        let o = v3(&origin.coords);
        let d = v3(direction);
        let ray = Ray::new(o, d);
        // Primitives first (few, exact, f64): their first hit bounds the triangle search.
        // The last primitive hit found during traversal (leaf, f64 toi, normal) is the winner
        // (the BVH keeps only strictly better hits, and we return one only when better).
        let last_prim: Cell<Option<(u32, f64, Vector3)>> = Cell::new(None);
        let cast_prim = |i: u32, best: f32| {
            let (t, n) = self.prims[i as usize]
                .0
                .cast(origin, direction, f64::from(best))?;
            let t32 = t as f32;
            (t32 < best).then(|| {
                last_prim.set(Some((i, t, n)));
                t32
            })
        };
        let prim_hit = if self.prims.len() <= BRUTE_FORCE_MAX_PRIMS {
            // A few primitives: testing each is cheaper than walking a tree.
            let mut best = None;
            for i in 0..self.prims.len() as u32 {
                let bound = best.map_or(max_toi as f32, |(_, t)| t);
                if let Some(t) = cast_prim(i, bound) {
                    best = Some((i, t));
                }
            }
            best
        } else {
            self.prim_bvh.cast_ray(&ray, max_toi as f32, cast_prim)
        };
        let bound = prim_hit.map_or(max_toi as f32, |(_, t)| t);
        // Most rays of a tabletop scene miss the objects' box or hit the table before it:
        // one scalar slab test skips the BVH setup and root tests for them.
        let tri_hit = match &self.tri_bounds {
            Some((mins, maxs)) if ray_enters_box(*mins, *maxs, o, d, bound) => {
                self.tri_bvh.cast_ray(&ray, bound, |i, best| {
                    cast_tri(&self.tris[i as usize], o, d, best)
                })
            }
            _ => None,
        };
        match (tri_hit, prim_hit) {
            (Some((leaf, toi)), _) => Some(Winner::Tri { leaf, toi }),
            (None, Some((leaf, _))) => {
                let (toi, normal) = match last_prim.get() {
                    Some((i, t, n)) if i == leaf => (t, n),
                    _ => self.prims[leaf as usize]
                        .0
                        .cast(origin, direction, f64::INFINITY)?,
                };
                Some(Winner::Prim { leaf, toi, normal })
            }
            (None, None) => None,
        }
    }
}

/// The first hit found by [`RayScene::first_hit`].
enum Winner {
    /// Triangle `leaf`, with its `f32` ray parameter.
    Tri { leaf: u32, toi: f32 },
    /// Primitive `leaf`, exact `f64` ray parameter and outward normal.
    Prim {
        leaf: u32,
        toi: f64,
        normal: Vector3,
    },
}

/// Whether the ray `o + t d` meets the box `[mins, maxs]` for some `t` in `[0, max_toi)`
/// (`f32` slab test; conservative: the box is padded, see `aabb_of_points`).
#[inline]
fn ray_enters_box(mins: V3, maxs: V3, o: V3, d: V3, max_toi: f32) -> bool {
    let mut t0 = 0.0f32;
    let mut t1 = max_toi;
    for i in 0..3 {
        let (lo, hi, oi, di) = (mins[i], maxs[i], o[i], d[i]);
        if di == 0.0 {
            if oi < lo || oi > hi {
                return false;
            }
            continue;
        }
        let inv = 1.0 / di;
        let (a, b) = ((lo - oi) * inv, (hi - oi) * inv);
        let (a, b) = if a < b { (a, b) } else { (b, a) };
        t0 = t0.max(a);
        t1 = t1.min(b);
        if t0 > t1 {
            return false;
        }
    }
    true
}

/// The ray parameter of a triangle hit recomputed in `f64` from the triangle's plane
/// (`n` any non-zero normal of it); the `f32` `toi32` if that is not finite.
fn tri_toi_f64(tri: &Tri, n: &Vector3, origin: &Point3, direction: &Vector3, toi32: f32) -> f64 {
    let t = n.dot(&(vec64(tri.a) - origin.coords)) / n.dot(direction);
    if t.is_finite() { t } else { f64::from(toi32) }
}

#[cfg(test)]
mod tests {
    use super::*;
    use approx::assert_relative_eq;
    use proptest::prelude::*;

    #[test]
    fn box_slab_hits_entry_face() {
        let h = Vector3::new(0.1, 0.2, 0.3);
        let (t, n) = cast_box(&Point3::new(-1.0, 0.0, 0.0), &Vector3::x(), &h).unwrap();
        assert_relative_eq!(t, 0.9, epsilon = 1e-12);
        assert_eq!(n, -Vector3::x());
        assert!(cast_box(&Point3::new(-1.0, 0.5, 0.0), &Vector3::x(), &h).is_none());
        assert!(cast_box(&Point3::origin(), &Vector3::x(), &h).is_none());
        assert!(cast_box(&Point3::new(1.0, 0.0, 0.0), &Vector3::x(), &h).is_none());
    }

    #[test]
    fn cylinder_side_and_cap() {
        let (t, n) = cast_cylinder(&Point3::new(-1.0, 0.0, 0.0), &Vector3::x(), 0.1, 0.2).unwrap();
        assert_relative_eq!(t, 0.9, epsilon = 1e-12);
        crate::sensor::assert_near!(n, -Vector3::x(), epsilon = 1e-12);
        let (t, n) = cast_cylinder(&Point3::new(0.05, 0.0, 1.0), &-Vector3::z(), 0.1, 0.2).unwrap();
        assert_relative_eq!(t, 0.8, epsilon = 1e-12);
        assert_eq!(n, Vector3::z());
        // Just above the rim, heading along -x: passes over the top.
        assert!(cast_cylinder(&Point3::new(1.0, 0.0, 0.2001), &-Vector3::x(), 0.1, 0.2).is_none());
        // Just below: hits the side at the rim.
        let (t, _) =
            cast_cylinder(&Point3::new(1.0, 0.0, 0.1999), &-Vector3::x(), 0.1, 0.2).unwrap();
        assert_relative_eq!(t, 0.9, epsilon = 1e-12);
    }

    proptest! {
        #![proptest_config(ProptestConfig { cases: 256, ..ProptestConfig::default() })]
        /// Ray hits lie on the analytic surface, with an outward normal facing the ray.
        #[test]
        fn cylinder_hits_lie_on_surface(
            ox in -1.0..1.0f64, oy in -1.0..1.0f64, oz in -1.0..1.0f64,
            tx in -0.05..0.05f64, ty in -0.05..0.05f64, tz in -0.1..0.1f64,
        ) {
            let (r, h) = (0.04, 0.08);
            let o = Point3::new(ox, oy, oz);
            prop_assume!(o.coords.norm() > 0.3);
            let d = Point3::new(tx, ty, tz) - o;
            if let Some((t, n)) = cast_cylinder(&o, &d, r, h) {
                let p = o + d * t;
                let radial = (p.x * p.x + p.y * p.y).sqrt();
                let on_side = (radial - r).abs() < 1e-9 && p.z.abs() <= h + 1e-9;
                let on_cap = (p.z.abs() - h).abs() < 1e-9 && radial <= r + 1e-9;
                prop_assert!(on_side || on_cap, "p = {p:?}");
                prop_assert!(n.dot(&d) < 0.0);
            } else {
                // A miss: the segment from o through the target (inside) must hit, so a miss
                // only happens when the target is outside the cylinder.
                prop_assert!((tx * tx + ty * ty).sqrt() > r || tz.abs() > h);
            }
        }
    }

    #[test]
    fn scene_cast_finds_first_hit_and_surface() {
        let model = ObjectModel {
            name: "box".into(),
            surface: vec![SurfacePart::Cuboid {
                body_from_part: Isometry3::translation(0.0, 0.0, 0.1),
                half_extents: Vector3::new(0.05, 0.05, 0.1),
            }],
            convex_parts: vec![],
            mass_kg: 0.1,
            friction: 0.5,
        };
        let rs = RayScene::new(&Scene::table_and_object(model)).unwrap();
        let hit = rs
            .cast(&Point3::new(0.0, 0.0, 1.0), &-Vector3::z(), 10.0)
            .unwrap();
        assert_relative_eq!(hit.toi, 0.8, epsilon = 1e-9);
        assert_eq!(hit.surface, SurfaceId::Object { object: 0, part: 0 });
        let hit = rs
            .cast(&Point3::new(0.3, 0.0, 1.0), &-Vector3::z(), 10.0)
            .unwrap();
        assert_relative_eq!(hit.toi, 1.0, epsilon = 1e-9);
        assert_eq!(hit.surface, SurfaceId::Table);
        assert_eq!(hit.normal_in_world, Vector3::z());
        assert!(
            rs.cast(&Point3::new(0.3, 0.0, 1.0), &-Vector3::z(), 0.9)
                .is_none()
        );
    }

    #[test]
    fn bad_mesh_index_is_an_error() {
        let model = ObjectModel {
            name: "broken".into(),
            surface: vec![SurfacePart::Mesh {
                vertices: vec![Point3::origin(); 3],
                triangles: vec![[0, 1, 3]],
            }],
            convex_parts: vec![],
            mass_kg: 0.1,
            friction: 0.5,
        };
        let err = RayScene::new(&Scene::table_and_object(model)).unwrap_err();
        let msg = err.to_string();
        assert!(
            msg.contains("broken") && msg.contains("triangle 0"),
            "{msg}"
        );
    }
}
