//! Hand-built objects for tests and benches: a box, a cylinder and a cup-like hollow, as
//! [`ObjectModel`]s standing on the table in their body frame (lowest point z = 0, footprint
//! centred on x = y = 0, scene.md). Real objects come from `objects/*.toml`.
//!
//! Physics only: each has convex collider parts and no ray-casting surface. Compiled for
//! this crate's unit tests and with the `fixtures` feature (on for the integration tests and
//! benches through the dev-dependency on the crate itself in Cargo.toml).

use std::f64::consts::PI;

use crate::geom::Point3;
use crate::objects::ObjectModel;

/// A box of full size `size_m` (x, y, z), metres, as one convex part (its 8 corners).
pub fn box_object(size_m: [f64; 3], mass_kg: f64, friction: f64) -> ObjectModel {
    let [hx, hy] = [size_m[0] / 2.0, size_m[1] / 2.0];
    let mut corners = Vec::with_capacity(8);
    for &x in &[-hx, hx] {
        for &y in &[-hy, hy] {
            for &z in &[0.0, size_m[2]] {
                corners.push(Point3::new(x, y, z));
            }
        }
    }
    ObjectModel {
        name: "box".into(),
        surface: Vec::new(),
        convex_parts: vec![corners],
        mass_kg,
        friction,
    }
}

/// An upright cylinder (axis world Z) of `radius_m` and `height_m`, as one convex part: two
/// rings of `segments` points.
pub fn cylinder_object(
    radius_m: f64,
    height_m: f64,
    segments: usize,
    mass_kg: f64,
    friction: f64,
) -> ObjectModel {
    let mut pts = Vec::with_capacity(2 * segments);
    for i in 0..segments {
        let a = 2.0 * PI * i as f64 / segments as f64;
        let (x, y) = (radius_m * a.cos(), radius_m * a.sin());
        pts.push(Point3::new(x, y, 0.0));
        pts.push(Point3::new(x, y, height_m));
    }
    ObjectModel {
        name: "cylinder".into(),
        surface: Vec::new(),
        convex_parts: vec![pts],
        mass_kg,
        friction,
    }
}

/// A cup: a flat bottom disc of `wall_m` thickness plus `segments` wedge pieces of wall
/// (each a convex block between two angles), outer radius `radius_m`, height `height_m`.
pub fn cup_object(
    radius_m: f64,
    height_m: f64,
    wall_m: f64,
    segments: usize,
    mass_kg: f64,
    friction: f64,
) -> ObjectModel {
    let inner = radius_m - wall_m;
    let mut parts = Vec::with_capacity(segments + 1);
    let mut bottom = Vec::with_capacity(2 * segments);
    for i in 0..segments {
        let a = 2.0 * PI * i as f64 / segments as f64;
        bottom.push(Point3::new(radius_m * a.cos(), radius_m * a.sin(), 0.0));
        bottom.push(Point3::new(radius_m * a.cos(), radius_m * a.sin(), wall_m));
    }
    parts.push(bottom);
    for i in 0..segments {
        let a0 = 2.0 * PI * i as f64 / segments as f64;
        let a1 = 2.0 * PI * (i + 1) as f64 / segments as f64;
        let mut wedge = Vec::with_capacity(8);
        for &a in &[a0, a1] {
            for &r in &[inner, radius_m] {
                for &z in &[wall_m, height_m] {
                    wedge.push(Point3::new(r * a.cos(), r * a.sin(), z));
                }
            }
        }
        parts.push(wedge);
    }
    ObjectModel {
        name: "cup".into(),
        surface: Vec::new(),
        convex_parts: parts,
        mass_kg,
        friction,
    }
}
