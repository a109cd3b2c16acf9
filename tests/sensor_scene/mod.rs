//! The two-object scene the sensor tests share (a table, a box at the origin and a cylinder
//! beside it) and the analytic surfaces the simulated cameras' points are checked against.

// Each test crate uses only some of these.
#![allow(dead_code)]

use pcagrasp::geom::{Isometry3, Point3, Vector3};
use pcagrasp::objects::{ObjectModel, SurfacePart};
use pcagrasp::sensor::{Scene, TABLE_THICKNESS_M, Table, viewpoint_on_sphere};

pub const BOX_HALF: [f64; 3] = [0.05, 0.03, 0.1];
pub const CYL_R: f64 = 0.0325;
pub const CYL_HH: f64 = 0.105;
/// Where the cylinder object stands in the two-object scene.
pub const CYL_AT: [f64; 3] = [0.0, 0.15, 0.0];

pub fn model(name: &str, part: SurfacePart) -> ObjectModel {
    ObjectModel {
        name: name.into(),
        surface: vec![part],
        convex_parts: vec![],
        mass_kg: 0.2,
        friction: 0.6,
    }
}

pub fn box_model() -> ObjectModel {
    model(
        "box",
        SurfacePart::Cuboid {
            body_from_part: Isometry3::translation(0.0, 0.0, BOX_HALF[2]),
            half_extents: Vector3::from(BOX_HALF),
        },
    )
}

pub fn cylinder_model() -> ObjectModel {
    model(
        "cylinder",
        SurfacePart::Cylinder {
            body_from_part: Isometry3::translation(0.0, 0.0, CYL_HH),
            radius: CYL_R,
            half_height: CYL_HH,
        },
    )
}

/// Table, a box at the origin and a cylinder at `CYL_AT`.
pub fn two_object_scene() -> Scene {
    Scene {
        table: Some(Table::default()),
        objects: vec![
            (Isometry3::identity(), box_model()),
            (
                Isometry3::translation(CYL_AT[0], CYL_AT[1], CYL_AT[2]),
                cylinder_model(),
            ),
        ],
    }
}

/// Box in world: centre and half extents (axis aligned).
pub fn box_local(p: &Point3) -> Vector3 {
    p.coords - Vector3::new(0.0, 0.0, BOX_HALF[2])
}

/// Unsigned distance to an axis-aligned box surface, and the outward normal of the nearest
/// face with a flag telling if that face is unambiguous (> 0.5 mm from any other face).
pub fn box_surface(q: &Vector3, h: &Vector3) -> (f64, Vector3, bool) {
    let gaps: Vec<f64> = (0..3).map(|i| q[i].abs() - h[i]).collect();
    let outside = Vector3::from_fn(|i, _| gaps[i].max(0.0));
    let dist = if outside.norm() > 0.0 {
        outside.norm()
    } else {
        -gaps.iter().cloned().fold(f64::NEG_INFINITY, f64::max)
    };
    let mut order = [0usize, 1, 2];
    order.sort_by(|&a, &b| gaps[b].total_cmp(&gaps[a]));
    let i = order[0];
    let mut n = Vector3::zeros();
    n[i] = q[i].signum();
    (dist, n, gaps[i] - gaps[order[1]] > 5e-4)
}

/// Same for a Z-axis cylinder centred at the origin.
pub fn cylinder_surface(q: &Vector3, r: f64, hh: f64) -> (f64, Vector3, bool) {
    let rho = (q.x * q.x + q.y * q.y).sqrt();
    let (gr, gz) = (rho - r, q.z.abs() - hh);
    let dist = if gr > 0.0 || gz > 0.0 {
        (gr.max(0.0).powi(2) + gz.max(0.0).powi(2)).sqrt()
    } else {
        -(gr.max(gz))
    };
    let n = if gz > gr {
        Vector3::new(0.0, 0.0, q.z.signum())
    } else {
        Vector3::new(q.x / rho, q.y / rho, 0.0)
    };
    (dist, n, (gz - gr).abs() > 5e-4)
}

/// The analytic surfaces of `two_object_scene` a world point lies on (within `tol`), each
/// with its outward normal there and whether that normal is unambiguous (away from edges).
pub fn surfaces_at(p: &Point3, tol: f64) -> Vec<(&'static str, Vector3, bool)> {
    let mut found = Vec::new();
    let (db, nb, ub) = box_surface(&box_local(p), &Vector3::from(BOX_HALF));
    if db < tol {
        found.push(("box", nb, ub));
    }
    let q = p.coords - Vector3::new(CYL_AT[0], CYL_AT[1], CYL_AT[2] + CYL_HH);
    let (dc, nc, uc) = cylinder_surface(&q, CYL_R, CYL_HH);
    if dc < tol {
        found.push(("cylinder", nc, uc));
    }
    // The table box: top at z = 0, footprint 1.2 × 0.8, TABLE_THICKNESS_M thick.
    let half_t = TABLE_THICKNESS_M / 2.0;
    let (dt, nt, ut) = box_surface(
        &(p.coords + Vector3::new(0.0, 0.0, half_t)),
        &Vector3::new(0.6, 0.4, half_t),
    );
    if dt < tol {
        found.push(("table", nt, ut));
    }
    found
}

/// Checks `p` lies on an analytic surface and, unless it sits on an edge, that the surface
/// faces `eye`; returns the surface names.
pub fn check_on_surface_facing(p: &Point3, eye: &Point3) -> Result<Vec<&'static str>, String> {
    let found = surfaces_at(p, 1e-4);
    if found.is_empty() {
        return Err(format!("{p:?} (camera at {eye:?}) is on no surface"));
    }
    let facing = found
        .iter()
        .any(|(_, n, unambiguous)| !unambiguous || n.dot(&(eye - p)) > 0.0);
    if !facing {
        return Err(format!(
            "{p:?} on {found:?} faces away from the camera at {eye:?}"
        ));
    }
    Ok(found.iter().map(|f| f.0).collect())
}

pub fn viewpoints() -> Vec<Point3> {
    let target = Point3::new(0.0, 0.07, 0.1);
    vec![
        viewpoint_on_sphere(target, 0.6, 0.3, 0.5),
        viewpoint_on_sphere(target, 0.8, 2.0, 0.9),
        viewpoint_on_sphere(target, 0.5, -1.2, 0.2),
        viewpoint_on_sphere(target, 1.2, 3.5, 1.2),
    ]
}
