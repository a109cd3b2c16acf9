//! The ray-casting scene: one parry3d BVH over every triangle and primitive, first hit.

use std::cell::Cell;

use parry3d::bounding_volume::{Aabb, BoundingVolume};
use parry3d::math::Vector as V3;
use parry3d::partitioning::{Bvh, BvhBuildStrategy};
use parry3d::query::Ray;

use super::error::SensorError;
use super::primitives::{
    LocalFrame, Prim, Tri, aabb_of_points, cast_tri, check_point, ray_enters_box, tri_toi_f64, v3,
    vec64,
};
use super::scene::{Scene, TABLE_THICKNESS_M};
use crate::geom::{Isometry3, Point3, Vector3};
use crate::objects::SurfacePart;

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
    /// Index in `prims` of the table box, if there is a table.
    table: Option<usize>,
    /// Bounding box of every object part (triangles and primitives, not the table), padded
    /// by [`OBJECT_BOUNDS_PAD_M`], world frame, metres (`None` without objects).
    object_bounds: Option<(Point3, Point3)>,
}

/// Padding of [`RayScene`]'s object bounds, metres: far beyond the rounding of any ray test
/// (`f32` triangles at 1e-7 m, `f64` primitives at 1e-15 m), so that a ray missing the padded
/// box misses every object part whatever the rounding.
const OBJECT_BOUNDS_PAD_M: f64 = 0.01;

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
        let table = scene.table.map(|_| 0);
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
        let object_bounds = tri_aabbs
            .iter()
            .copied()
            .chain(
                prims
                    .iter()
                    .filter(|(_, id)| *id != SurfaceId::Table)
                    .map(|(p, _)| p.aabb()),
            )
            .reduce(|a, b| a.merged(&b))
            .map(|b| {
                let pad = Vector3::repeat(OBJECT_BOUNDS_PAD_M);
                (
                    Point3::from(vec64(b.mins) - pad),
                    Point3::from(vec64(b.maxs) + pad),
                )
            });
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
            table,
            object_bounds,
        })
    }

    /// The corners of the padded bounding box of every object part (`None` without
    /// objects), world frame, metres: a ray that misses this box hits no object, so
    /// [`RayScene::cast_table`] gives its hit.
    pub(super) fn object_bounds_corners(&self) -> Option<[Point3; 8]> {
        let (lo, hi) = self.object_bounds?;
        Some(std::array::from_fn(|i| {
            let pick = |bit: usize, a: f64, b: f64| if i & (1 << bit) == 0 { a } else { b };
            Point3::new(
                pick(0, lo.x, hi.x),
                pick(1, lo.y, hi.y),
                pick(2, lo.z, hi.z),
            )
        }))
    }

    /// [`RayScene::cast`] of a ray known to miss the padded object bounds
    /// ([`RayScene::object_bounds_corners`]): the table's hit, if any, bit for bit what `cast`
    /// returns for that ray (no object part can be hit, so `cast`'s winner is the table box,
    /// tested with the same bound), without the object tests.
    pub(super) fn cast_table(
        &self,
        origin: &Point3,
        direction: &Vector3,
        max_toi: f64,
    ) -> Option<RayHit> {
        let (prim, surface) = &self.prims[self.table?];
        let bound = max_toi as f32;
        let (toi, normal) = prim.cast(origin, direction, f64::from(bound))?;
        ((toi as f32) < bound).then(|| RayHit {
            toi,
            point_in_world: origin + direction * toi,
            normal_in_world: normal,
            surface: *surface,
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

#[cfg(test)]
mod tests {
    use super::*;
    use crate::objects::ObjectModel;
    use approx::assert_relative_eq;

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
