//! The leaves of the ray-casting BVHs and their exact ray tests: triangles (Möller–Trumbore,
//! `f32`), boxes (slab test) and cylinders (quadratic plus caps) in `f64`, written by hand
//! because parry's cylinder ray cast (GJK) is wrong near the cap rim
//! (`../shared/notes/rapier-0.36.md`, pitfall 5).

use parry3d::bounding_volume::Aabb;
use parry3d::math::Vector as V3;

use crate::geom::{Isometry3, Matrix3, Point3, Vector3};

/// A triangle in the world frame, stored for Möller–Trumbore.
#[derive(Debug, Clone, Copy)]
pub(super) struct Tri {
    pub(super) a: V3,
    pub(super) e1: V3,
    pub(super) e2: V3,
}

/// A rigid frame stored for fast ray transforms: `p_world = rot * p_local + centre`.
#[derive(Debug, Clone, Copy)]
pub(super) struct LocalFrame {
    centre: Vector3,
    /// Columns: the local axes in the world frame.
    rot: Matrix3,
    /// `rot` is the identity (the table, unrotated parts): skip the products.
    identity_rot: bool,
}

impl LocalFrame {
    pub(super) fn new(world_from_local: Isometry3) -> Self {
        let rot = world_from_local.rotation.to_rotation_matrix().into_inner();
        LocalFrame {
            centre: world_from_local.translation.vector,
            rot,
            identity_rot: rot == Matrix3::identity(),
        }
    }

    pub(super) fn point_to_world(&self, p: &Point3) -> Point3 {
        Point3::from(self.rot * p.coords + self.centre)
    }

    pub(super) fn point_to_local(&self, p: &Point3) -> Point3 {
        if self.identity_rot {
            Point3::from(p.coords - self.centre)
        } else {
            Point3::from(self.rot.tr_mul(&(p.coords - self.centre)))
        }
    }

    pub(super) fn vector_to_local(&self, v: &Vector3) -> Vector3 {
        if self.identity_rot {
            *v
        } else {
            self.rot.tr_mul(v)
        }
    }

    pub(super) fn vector_to_world(&self, v: &Vector3) -> Vector3 {
        if self.identity_rot { *v } else { self.rot * v }
    }
}

/// An analytic primitive, world frame.
#[derive(Debug, Clone, Copy)]
pub(super) enum Prim {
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

pub(super) fn v3(p: &Vector3) -> V3 {
    V3::new(p.x as f32, p.y as f32, p.z as f32)
}

pub(super) fn vec64(v: V3) -> Vector3 {
    Vector3::new(f64::from(v.x), f64::from(v.y), f64::from(v.z))
}

pub(super) fn aabb_of_points(points: impl IntoIterator<Item = Point3>) -> Aabb {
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
    pub(super) fn aabb(&self) -> Aabb {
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
    pub(super) fn cast(&self, o: &Point3, d: &Vector3, max_toi: f64) -> Option<(f64, Vector3)> {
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
pub(super) fn cast_box(o: &Point3, d: &Vector3, h: &Vector3) -> Option<(f64, Vector3)> {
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
pub(super) fn cast_cylinder(o: &Point3, d: &Vector3, r: f64, h: f64) -> Option<(f64, Vector3)> {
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
pub(super) fn cast_tri(tri: &Tri, o: V3, d: V3, max_toi: f32) -> Option<f32> {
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

pub(super) fn check_point(p: &Point3) -> bool {
    p.coords.iter().all(|c| c.is_finite())
}

/// Whether the ray `o + t d` meets the box `[mins, maxs]` for some `t` in `[0, max_toi)`
/// (`f32` slab test; conservative: the box is padded, see `aabb_of_points`).
#[inline]
pub(super) fn ray_enters_box(mins: V3, maxs: V3, o: V3, d: V3, max_toi: f32) -> bool {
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
pub(super) fn tri_toi_f64(
    tri: &Tri,
    n: &Vector3,
    origin: &Point3,
    direction: &Vector3,
    toi32: f32,
) -> f64 {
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
}
