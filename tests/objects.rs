//! Objects stage boundary (README "Objects (`objects/*.toml`)"): every file in
//! objects/ loads and stands on the table as scene.md says, tessellation within
//! 0.5 mm, volumes, convex pieces and their mass distribution. Errors, OBJ export
//! and determinism are in `tests/object_files.rs`.

mod common;

use std::f64::consts::PI;
use std::path::Path;

use common::{all_objects, objects_dir};
use pcagrasp::geom::Point3;
use pcagrasp::objects::revolution::{count_bad_edges, distance_to_polyline, signed_volume};
use pcagrasp::objects::{
    MAX_TESSELLATION_ERROR_M, ObjectKind, ObjectModel, ObjectSpec, PartShape, SurfacePart,
    load_object,
};

/// Frustum-sum volume of a radius profile, m³ (written again here, apart
/// from the library, so that the check is independent).
fn profile_volume(profile: &[[f64; 2]]) -> f64 {
    profile
        .windows(2)
        .map(|w| {
            PI * (w[1][0] - w[0][0]) * (w[0][1].powi(2) + w[0][1] * w[1][1] + w[1][1].powi(2)) / 3.0
        })
        .sum()
}

fn radius_at(profile: &[[f64; 2]], z: f64) -> f64 {
    let w = profile
        .windows(2)
        .find(|w| z <= w[1][0])
        .expect("z inside the profile");
    w[0][1] + (z - w[0][0]) / (w[1][0] - w[0][0]) * (w[1][1] - w[0][1])
}

/// Inner profile of a hollow revolution: floor, then every point above it,
/// radius minus the wall.
fn inner_profile(spec: &ObjectSpec) -> Option<Vec<[f64; 2]>> {
    let t = spec.wall_thickness_m?;
    let profile = spec.profile_m.as_ref().expect("revolution");
    let floor = spec.cavity_floor_z_m.unwrap_or(profile[0][0] + t);
    let mut inner = vec![[floor, radius_at(profile, floor) - t]];
    inner.extend(
        profile
            .iter()
            .filter(|p| p[0] > floor)
            .map(|p| [p[0], p[1] - t]),
    );
    Some(inner)
}

/// Analytic volume of a revolution or box file, m³.
fn analytic_volume(spec: &ObjectSpec) -> f64 {
    match spec.kind {
        ObjectKind::Revolution => {
            let outer = profile_volume(spec.profile_m.as_ref().expect("profile"));
            outer
                - inner_profile(spec)
                    .map(|p| profile_volume(&p))
                    .unwrap_or(0.0)
        }
        ObjectKind::Box => spec.size_m.expect("size").iter().product(),
        ObjectKind::Composite => spec
            .parts
            .as_ref()
            .expect("parts")
            .iter()
            .map(|p| match p.shape {
                PartShape::Box => p.size_m.expect("size").iter().product(),
                PartShape::Cylinder => PI * p.radius_m.expect("r").powi(2) * p.height_m.expect("h"),
                PartShape::Revolution => profile_volume(p.profile_m.as_ref().expect("profile")),
            })
            .sum(),
        _ => f64::NAN,
    }
}

fn spec_of(file: &Path) -> ObjectSpec {
    ObjectSpec::load(file).expect("loads")
}

#[test]
fn every_object_file_loads_with_the_paper_objects_and_four_scans() {
    let objects = all_objects();
    let names: Vec<&str> = objects.iter().map(|(_, m)| m.name.as_str()).collect();
    for expected in [
        "spray_bottle",
        "cup",
        "water_bottle",
        "oatmeal_box",
        "wine_glass",
        "beer_bottle",
        "mayonnaise_bottle",
        "vase",
        "shampoo_bottle",
        "table_tennis_racket",
        "cracker_box",
        "tomato_soup_can",
        "mustard_bottle",
        "mug",
    ] {
        assert!(
            names.contains(&expected),
            "{expected} missing from {names:?}"
        );
    }
    // Sorted by file name.
    let files: Vec<_> = objects
        .iter()
        .map(|(f, _)| f.file_name().expect("name").to_owned())
        .collect();
    let mut sorted = files.clone();
    sorted.sort();
    assert_eq!(files, sorted);
    for (file, m) in &objects {
        assert!(
            m.mass_kg > 0.0 && (0.0..=5.0).contains(&m.friction),
            "{file:?}"
        );
        assert!(
            !m.surface.is_empty() && !m.convex_parts.is_empty(),
            "{file:?}"
        );
        assert!(
            !spec_of(file).sources.trim().is_empty(),
            "{file:?} cites no sources"
        );
    }
}

#[test]
fn objects_stand_on_the_table_centred_on_the_origin() {
    for (file, m) in all_objects() {
        let (lo, hi) = m.bounding_box();
        assert!(lo.z.abs() < 1e-9, "{file:?}: min z {}", lo.z);
        assert!(
            (lo.x + hi.x).abs() < 1e-9 && (lo.y + hi.y).abs() < 1e-9,
            "{file:?}: centre {lo} {hi}"
        );
        // The physics pieces stand where the surface stands (V-HACD hulls may
        // bulge a little past the scan).
        for piece in &m.convex_parts {
            for p in piece {
                assert!(
                    p.z > -2e-3 && p.z < hi.z + 2e-3,
                    "{file:?}: piece point {p}"
                );
                assert!(
                    p.x > lo.x - 2e-3
                        && p.x < hi.x + 2e-3
                        && p.y > lo.y - 2e-3
                        && p.y < hi.y + 2e-3
                );
            }
        }
    }
}

#[test]
fn paper_object_sizes_are_the_real_products() {
    let objects = all_objects();
    let size = |name: &str| {
        objects
            .iter()
            .find(|(_, m)| m.name == name)
            .map(|(_, m)| m.extents_m() * 1000.0)
            .expect("present")
    };
    // 500 ml water bottle: 6.5 cm × 21 cm (objects/water_bottle.toml), within the polygon's 1 mm.
    let w = size("water_bottle");
    assert!(
        (w.x - 65.0).abs() < 1.0 && (w.y - 65.0).abs() < 1.0 && (w.z - 210.0).abs() < 1e-6,
        "{w}"
    );
    let o = size("oatmeal_box");
    assert!(
        (o - nalgebra::Vector3::new(65.0, 140.0, 190.0)).norm() < 1e-6,
        "{o}"
    );
    let r = size("table_tennis_racket");
    assert!(r.z < 25.0 && r.x > 240.0, "racket lies flat: {r}");
}

/// Tessellation error: vertices, edge midpoints and face centres against
/// the analytic surface (profile turned about the axis, in the (ρ, z) plane).
#[test]
fn revolution_tessellation_within_half_a_millimetre() {
    let mut checked = 0;
    for (file, m) in all_objects() {
        let spec = spec_of(&file);
        if spec.kind != ObjectKind::Revolution {
            continue;
        }
        let profile = spec.profile_m.clone().expect("profile");
        let z0 = profile[0][0];
        let mut boundary = vec![[0.0, z0]];
        boundary.extend(profile.iter().map(|p| [p[1], p[0]]));
        match inner_profile(&spec) {
            Some(inner) => {
                boundary.extend(inner.iter().rev().map(|p| [p[1], p[0]]));
                boundary.push([0.0, inner[0][0]]);
            }
            None => boundary.push([0.0, profile[profile.len() - 1][0]]),
        }
        let SurfacePart::Mesh {
            vertices,
            triangles,
        } = &m.surface[0]
        else {
            panic!("{file:?}: a mesh")
        };
        let dist = |p: Point3| distance_to_polyline(&boundary, p.x.hypot(p.y), p.z + z0);
        let mut worst: f64 = 0.0;
        for t in triangles {
            let [a, b, c] = t.map(|i| vertices[i as usize]);
            for p in [
                a,
                nalgebra::center(&a, &b),
                nalgebra::center(&b, &c),
                nalgebra::center(&c, &a),
            ] {
                worst = worst.max(dist(p));
            }
            worst = worst.max(dist(Point3::from((a.coords + b.coords + c.coords) / 3.0)));
        }
        assert!(
            worst <= MAX_TESSELLATION_ERROR_M,
            "{file:?}: {:.3} mm",
            worst * 1e3
        );
        assert!(
            worst > 1e-5,
            "{file:?}: error {worst} m: is the axis where the test thinks?"
        );
        println!("{}: worst tessellation error {:.3} mm", m.name, worst * 1e3);
        checked += 1;
    }
    assert_eq!(checked, 7);
}

#[test]
fn surfaces_closed_outward_with_analytic_volume() {
    for (file, m) in all_objects() {
        let spec = spec_of(&file);
        for part in &m.surface {
            let (v, t) = part.triangle_mesh();
            assert_eq!(count_bad_edges(&t), 0, "{file:?}");
            assert!(signed_volume(&v, &t) > 0.0, "{file:?}");
        }
        let volume = m.volume_m3();
        assert!(volume > 0.0, "{file:?}");
        if spec.kind != ObjectKind::Mesh {
            let analytic = analytic_volume(&spec);
            assert!(
                (volume - analytic).abs() / analytic < 0.01,
                "{file:?}: {volume} vs {analytic}"
            );
        }
    }
}

fn hull(points: &[Point3]) -> (Vec<Point3>, Vec<[u32; 3]>) {
    let pts: Vec<_> = points
        .iter()
        .map(|p| parry3d::math::Vector::new(p.x as f32, p.y as f32, p.z as f32))
        .collect();
    let (v, t) = parry3d::transformation::convex_hull(&pts);
    (
        v.iter()
            .map(|p| Point3::new(p.x as f64, p.y as f64, p.z as f64))
            .collect(),
        t,
    )
}

fn inside_hull(h: &(Vec<Point3>, Vec<[u32; 3]>), p: &Point3) -> bool {
    h.1.iter().all(|t| {
        let [a, b, c] = t.map(|i| h.0[i as usize]);
        (b - a).cross(&(c - a)).dot(&(p - a)) <= 0.0
    })
}

fn model(name: &str) -> ObjectModel {
    load_object(&common::object_file(name)).expect("loads")
}

#[test]
fn concave_objects_keep_their_cavity_out_of_the_collider() {
    // Cup: cavity centre free, a point in the wall inside a piece.
    let cup = model("cup");
    let hulls: Vec<_> = cup.convex_parts.iter().map(|p| hull(p)).collect();
    assert!(
        hulls
            .iter()
            .all(|h| !inside_hull(h, &Point3::new(0.0, 0.0, 0.06)))
    );
    let r_mid = 0.030 + (0.06 / 0.112) * 0.015 - 0.00075; // mid-wall at z = 0.06
    assert!(
        hulls
            .iter()
            .any(|h| inside_hull(h, &Point3::new(r_mid, 0.001, 0.06)))
    );
    // Sum of piece volumes equals the solid's (pieces tile it exactly).
    let pieces: f64 = hulls.iter().map(|h| signed_volume(&h.0, &h.1)).sum();
    assert!(
        (pieces - cup.volume_m3()).abs() / cup.volume_m3() < 1e-3,
        "{pieces} vs {}",
        cup.volume_m3()
    );
    // Water bottle: solid, the pieces tile it too.
    let bottle = model("water_bottle");
    let pieces: f64 = bottle
        .convex_parts
        .iter()
        .map(|p| hull(p))
        .map(|h| signed_volume(&h.0, &h.1))
        .sum();
    assert!((pieces - bottle.volume_m3()).abs() / bottle.volume_m3() < 1e-3);
    // Mug (V-HACD): the inside of the mug, half-way up, is not in a piece.
    let mug = model("mug");
    let (lo, hi) = mug.bounding_box();
    let hulls: Vec<_> = mug.convex_parts.iter().map(|p| hull(p)).collect();
    assert!(hulls.len() > 1);
    // The mug body is the larger side of the box; find its cavity as the
    // centre of the surface points near mid-height on the body.
    let SurfacePart::Mesh { vertices, .. } = &mug.surface[0] else {
        panic!("mesh")
    };
    let z_mid = 0.5 * (lo.z + hi.z);
    let ring: Vec<_> = vertices
        .iter()
        .filter(|p| (p.z - z_mid).abs() < 0.003)
        .collect();
    // The handle sticks out on one side in x or y; take the median as the cavity centre.
    let mut xs: Vec<f64> = ring.iter().map(|p| p.x).collect();
    let mut ys: Vec<f64> = ring.iter().map(|p| p.y).collect();
    xs.sort_by(f64::total_cmp);
    ys.sort_by(f64::total_cmp);
    let centre = Point3::new(xs[xs.len() / 2], ys[ys.len() / 2], z_mid);
    assert!(
        hulls.iter().all(|h| !inside_hull(h, &centre)),
        "mug cavity {centre} is filled"
    );
}

#[test]
fn vhacd_pieces_cover_the_scan() {
    for name in ["mug", "mustard_bottle"] {
        let m = model(name);
        let hulls: Vec<_> = m.convex_parts.iter().map(|p| hull(p)).collect();
        assert!(
            hulls.len() > 1 && m.convex_parts.iter().all(|p| p.len() >= 4),
            "{name}"
        );
        // The split by file order gives convex pieces: every point of a
        // piece is a vertex of its hull (two hulls glued together would leave
        // points inside or make the union non-convex).
        for (piece, h) in m.convex_parts.iter().zip(&hulls) {
            let mut unique = piece.clone();
            unique.sort_by(|a, b| {
                a.x.total_cmp(&b.x)
                    .then(a.y.total_cmp(&b.y))
                    .then(a.z.total_cmp(&b.z))
            });
            unique.dedup();
            assert_eq!(unique.len(), h.0.len(), "{name}: a piece is not convex");
        }
        // Every 10th scan vertex lies inside a piece grown by 3 mm (V-HACD
        // approximates; its hulls overlap, so their volumes do not add up).
        let SurfacePart::Mesh { vertices, .. } = &m.surface[0] else {
            panic!("mesh")
        };
        let grown = |h: &(Vec<Point3>, Vec<[u32; 3]>), p: &Point3| {
            h.1.iter().all(|t| {
                let [a, b, c] = t.map(|i| h.0[i as usize]);
                let n = (b - a).cross(&(c - a)).normalize();
                n.dot(&(p - a)) <= 0.003
            })
        };
        let sample: Vec<_> = vertices.iter().step_by(10).collect();
        let covered = sample
            .iter()
            .filter(|p| hulls.iter().any(|h| grown(h, p)))
            .count();
        let fraction = covered as f64 / sample.len() as f64;
        println!(
            "{name}: {} pieces, {:.1} % of the scan within 3 mm of one",
            hulls.len(),
            fraction * 100.0
        );
        assert!(
            fraction > 0.97,
            "{name}: {:.1} % of the scan within 3 mm of a piece",
            fraction * 100.0
        );
    }
}

/// The collider carries the real object's mass distribution: the physics body splits
/// `mass_kg` over the convex pieces by volume, so the pieces' centre of mass and inertia
/// must be the enclosed surface's (README "Objects": the wall pieces' flat inner faces
/// add a little wall; V-HACD pieces overlap and approximate the scan).
#[test]
fn colliders_keep_the_mass_distribution_of_the_surface() {
    for (_, m) in all_objects() {
        let real = m.surface_mass_properties();
        let coll = m.collider_mass_properties();
        let dcom = (coll.com_m - real.com_m).norm();
        let di: Vec<f64> = (0..3)
            .map(|i| coll.inertia_per_kg_m2[(i, i)] / real.inertia_per_kg_m2[(i, i)] - 1.0)
            .collect();
        println!(
            "{:<20} pieces {:>3}  volume {:>7.1} / {:>7.1} cm³  com shift {:>5.2} mm (z {:+.2})  inertia {:+.1} {:+.1} {:+.1} %",
            m.name,
            m.convex_parts.len(),
            coll.volume_m3 * 1e6,
            real.volume_m3 * 1e6,
            dcom * 1e3,
            (coll.com_m.z - real.com_m.z) * 1e3,
            di[0] * 100.0,
            di[1] * 100.0,
            di[2] * 100.0
        );
        // Revolutions, boxes and composites: exact pieces, or wall pieces with the
        // wall's volume (README "Objects"). The scans' hulls approximate (V-HACD; the
        // convex hull of the cracker box and the soup can): looser, as measured.
        // Bounds (volume fraction, centre of mass mm, inertia fraction): the measured
        // figures with a margin. The mug's V-HACD pieces as shipped already have 49 %
        // more volume than its scan, 3.9 mm and 17 %.
        let (volume, com_mm, inertia) = match m.name.as_str() {
            "mug" => (0.7, 5.0, 0.2),
            "mustard_bottle" | "cracker_box" | "tomato_soup_can" => (0.15, 2.0, 0.15),
            _ => (2e-3, 1.5, 0.03),
        };
        assert!(
            (coll.volume_m3 / real.volume_m3 - 1.0).abs() < volume,
            "{}: collider volume {} vs {} m³",
            m.name,
            coll.volume_m3,
            real.volume_m3
        );
        assert!(
            dcom * 1e3 < com_mm,
            "{}: centre of mass {:.2} mm off",
            m.name,
            dcom * 1e3
        );
        assert!(
            di.iter().all(|d| d.abs() < inertia),
            "{}: inertia off by {di:?}",
            m.name
        );
    }
}

#[test]
fn scanned_hulls_stand_on_a_quadrilateral_foot() {
    // A mesh collider without V-HACD pieces is the scan's hull with a standing base
    // (`objects::mesh::with_standing_base`): a flat quadrilateral prism at the lowest point
    // whose 4 corners span the base, the prisms between its sides and the section polygon,
    // and the hull above the cut. parry's support face toward the table is then the
    // quadrilateral (4 contact points), not one small triangle of the scanned bottom.
    use pcagrasp::objects::revolution::FOOT_HEIGHT_M;
    for name in ["cracker_box", "tomato_soup_can"] {
        let m = load_object(&objects_dir().join(format!("{name}.toml"))).expect("loads");
        let z0 = m
            .convex_parts
            .iter()
            .flatten()
            .map(|p| p.z)
            .fold(f64::INFINITY, f64::min);
        let top = z0 + FOOT_HEIGHT_M;
        let (feet, upper): (Vec<_>, Vec<_>) = m
            .convex_parts
            .iter()
            .partition(|piece| piece.iter().all(|p| p.z <= top + 1e-9));
        assert_eq!(upper.len(), 1, "{name}: one piece above the foot");
        assert!(
            upper[0].iter().all(|p| p.z >= top - 1e-9),
            "{name}: the piece above starts at the cut"
        );
        let quad = feet
            .iter()
            .find(|piece| piece.len() == 8)
            .expect("the quadrilateral prism");
        let bottom: Vec<&Point3> = quad.iter().filter(|p| (p.z - z0).abs() < 1e-9).collect();
        assert_eq!(bottom.len(), 4, "{name}: 4 corners on the table");
        let quad_area = 0.5
            * (0..4)
                .map(|k| {
                    let (a, b) = (bottom[k], bottom[(k + 1) % 4]);
                    a.x * b.y - a.y * b.x
                })
                .sum::<f64>()
                .abs();
        let footprint: f64 = feet
            .iter()
            .map(|piece| {
                let h = hull(piece);
                signed_volume(&h.0, &h.1)
            })
            .sum::<f64>()
            / FOOT_HEIGHT_M;
        // A box's corners span nearly all of its base, a disc's inscribed square 2/π of it.
        assert!(
            quad_area > 0.6 * footprint,
            "{name}: the foot's corners span {quad_area:e} of {footprint:e} m²"
        );
        // The foot squares off the scan's bottom millimetre only.
        let whole = {
            let h = hull(&m.triangle_mesh().0);
            signed_volume(&h.0, &h.1)
        };
        let pieces: f64 = m
            .convex_parts
            .iter()
            .map(|piece| {
                let h = hull(piece);
                signed_volume(&h.0, &h.1)
            })
            .sum();
        assert!(
            pieces > whole * (1.0 - 1e-3) && pieces < whole * 1.02,
            "{name}: pieces {pieces:e} m³ against the hull's {whole:e}"
        );
    }
}
