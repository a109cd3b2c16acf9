//! Objects stage boundary (README "Objects (`objects/*.toml`)"): every file in
//! objects/ loads and stands on the table as scene.md says, tessellation within
//! 0.5 mm, volumes, convex pieces, errors that name the file and field, OBJ
//! export, determinism.

mod common;

use std::f64::consts::PI;
use std::path::{Path, PathBuf};

use common::{objects_dir, run_pcagrasp};
use pcagrasp::geom::Point3;
use pcagrasp::objects::revolution::{count_bad_edges, distance_to_polyline, signed_volume};
use pcagrasp::objects::{
    MAX_TESSELLATION_ERROR_M, ObjectKind, ObjectModel, ObjectSpec, PartShape, SurfacePart,
    load_object, load_objects_dir, write_obj,
};

fn all() -> Vec<(PathBuf, ObjectModel)> {
    load_objects_dir(&objects_dir())
        .expect("every object file loads")
        .into_iter()
        .map(|e| (e.file, e.model))
        .collect()
}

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
    let objects = all();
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
    for (file, m) in all() {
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
    let objects = all();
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
    for (file, m) in all() {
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
    for (file, m) in all() {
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

fn write(dir: &Path, name: &str, text: &str) -> PathBuf {
    let path = dir.join(name);
    std::fs::write(&path, text).expect("temp file");
    path
}

const HEAD: &str = "name = \"t\"\nmass_kg = 0.1\nfriction = 0.5\nsources = \"test\"\n";

fn err(dir: &Path, file: &str, text: &str) -> String {
    let path = write(dir, file, text);
    let message = load_object(&path).expect_err("bad file").to_string();
    assert!(
        message.contains(file),
        "message does not name the file: {message}"
    );
    message
}

#[test]
fn bad_object_files_give_errors_naming_file_and_field() {
    let tmp = tempfile::tempdir().expect("tempdir");
    let d = tmp.path();
    let m = err(
        d,
        "unknown_kind.toml",
        &format!("{HEAD}kind = \"sphere\"\nradius_m = 0.1\n"),
    );
    assert!(
        m.contains("kind") && m.contains("sphere") && m.contains("line 5"),
        "{m}"
    );
    let m = err(
        d,
        "negative_radius.toml",
        &format!("{HEAD}kind = \"revolution\"\nprofile_m = [[0.0, 0.03], [0.1, -0.03]]\n"),
    );
    assert!(m.contains("profile_m[1][1]") && m.contains("-0.03"), "{m}");
    let m = err(
        d,
        "thin_collider_wall.toml",
        &format!(
            "{HEAD}kind = \"revolution\"\nprofile_m = [[0.0, 0.03], [0.1, 0.03]]\nwall_thickness_m = 0.002\nopen_top = true\ncollision_min_wall_m = 0.003\n"
        ),
    );
    assert!(
        m.contains("collision_min_wall_m") && m.contains("0.003"),
        "{m}"
    );
    let m = err(
        d,
        "merge_without_pieces.toml",
        &format!(
            "{HEAD}kind = \"mesh\"\npath = \"{}\"\ncollision_merge_max_added_m3 = 1e-6\n",
            objects_dir().join("meshes/025_mug/textured.obj").display()
        ),
    );
    assert!(
        m.contains("collision_merge_max_added_m3") && m.contains("needs collision_path"),
        "{m}"
    );
    let m = err(
        d,
        "misspelt.toml",
        &format!("{HEAD}kind = \"box\"\nsize_mm = [0.1, 0.1, 0.1]\n"),
    );
    assert!(m.contains("size_mm") && m.contains("line 6"), "{m}");
    let m = err(
        d,
        "missing_mesh.toml",
        &format!("{HEAD}kind = \"mesh\"\npath = \"nowhere.obj\"\n"),
    );
    assert!(
        m.contains("`path`") && m.contains("nowhere.obj") && m.contains("not found"),
        "{m}"
    );
    write(d, "broken.obj", "v 0 0 0\nv 1 0\nv 0 1 0\nf 1 2 3\n");
    let m = err(
        d,
        "malformed_obj.toml",
        &format!("{HEAD}kind = \"mesh\"\npath = \"broken.obj\"\n"),
    );
    assert!(
        m.contains("`path`") && m.contains("broken.obj") && m.contains("malformed"),
        "{m}"
    );
    write(
        d,
        "broken.stl",
        "solid x\nfacet normal 0 0 1\nouter loop\nvertex 0 0\n",
    );
    let m = err(
        d,
        "malformed_stl.toml",
        &format!("{HEAD}kind = \"mesh\"\npath = \"broken.stl\"\n"),
    );
    assert!(m.contains("broken.stl") && m.contains("STL"), "{m}");
    // An open mesh (one triangle) is not a closed surface.
    write(d, "open.obj", "v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\n");
    let m = err(
        d,
        "open_obj.toml",
        &format!("{HEAD}kind = \"mesh\"\npath = \"open.obj\"\n"),
    );
    assert!(m.contains("not a closed"), "{m}");
    let m = err(
        d,
        "bad_up.toml",
        &format!("{HEAD}kind = \"mesh\"\npath = \"open.obj\"\nup = \"upwards\"\n"),
    );
    assert!(m.contains("`up`") && m.contains("upwards"), "{m}");
    let m = err(
        d,
        "zero_mass.toml",
        "name = \"t\"\nmass_kg = 0.0\nfriction = 0.5\nsources = \"\"\nkind = \"box\"\nsize_m = [0.1, 0.1, 0.1]\n",
    );
    assert!(m.contains("mass_kg"), "{m}");
    let m = err(
        d,
        "friction.toml",
        "name = \"t\"\nmass_kg = 1.0\nfriction = 7.0\nsources = \"\"\nkind = \"box\"\nsize_m = [0.1, 0.1, 0.1]\n",
    );
    assert!(m.contains("friction") && m.contains("[0, 5]"), "{m}");
    let m = err(
        d,
        "zero_size.toml",
        &format!("{HEAD}kind = \"box\"\nsize_m = [0.1, 0.0, 0.1]\n"),
    );
    assert!(m.contains("size_m[1]"), "{m}");
    let m = err(
        d,
        "not_increasing.toml",
        &format!(
            "{HEAD}kind = \"revolution\"\nprofile_m = [[0.0, 0.03], [0.1, 0.03], [0.1, 0.02]]\n"
        ),
    );
    assert!(m.contains("profile_m") && m.contains("point 2"), "{m}");
    let m = err(
        d,
        "wrong_field.toml",
        &format!(
            "{HEAD}kind = \"box\"\nsize_m = [0.1, 0.1, 0.1]\nprofile_m = [[0.0, 0.1], [0.1, 0.1]]\n"
        ),
    );
    assert!(m.contains("profile_m") && m.contains("box"), "{m}");
    let m = err(
        d,
        "thick_wall.toml",
        &format!(
            "{HEAD}kind = \"revolution\"\nprofile_m = [[0.0, 0.03], [0.1, 0.03]]\nwall_thickness_m = 0.04\nopen_top = true\n"
        ),
    );
    assert!(m.contains("wall_thickness_m"), "{m}");
    let m = err(
        d,
        "part_radius.toml",
        &format!(
            "{HEAD}kind = \"composite\"\n[[parts]]\nshape = \"cylinder\"\nradius_m = -1.0\nheight_m = 0.1\n"
        ),
    );
    assert!(m.contains("parts[0].radius_m"), "{m}");
    // The folder loader stops at the first bad file and names it.
    let m = load_objects_dir(d).expect_err("bad folder").to_string();
    assert!(m.contains(".toml"), "{m}");
}

#[test]
fn export_writes_an_obj_that_reads_back() {
    let tmp = tempfile::tempdir().expect("tempdir");
    for name in [
        "spray_bottle",
        "cup",
        "table_tennis_racket",
        "oatmeal_box",
        "mug",
    ] {
        let m = model(name);
        let path = tmp.path().join(format!("{name}.obj"));
        write_obj(&path, &m).expect("writes");
        let (vertices, triangles) = m.triangle_mesh();
        let (models, _) = tobj::load_obj(
            &path,
            &tobj::LoadOptions {
                triangulate: true,
                ..Default::default()
            },
        )
        .expect("reads back");
        assert_eq!(models.len(), 1, "{name}");
        let mesh = &models[0].mesh;
        assert_eq!(mesh.positions.len() / 3, vertices.len(), "{name}");
        assert_eq!(mesh.indices.len() / 3, triangles.len(), "{name}");
        assert_eq!(triangles.len(), m.num_triangles());
        let min_z = mesh
            .positions
            .chunks(3)
            .map(|p| p[2])
            .fold(f32::INFINITY, f32::min);
        assert!(min_z.abs() < 1e-6, "{name}: exported min z {min_z}");
        // The exported mesh is closed and has the model's volume.
        let v: Vec<Point3> = mesh
            .positions
            .chunks(3)
            .map(|p| Point3::new(p[0] as f64, p[1] as f64, p[2] as f64))
            .collect();
        let t: Vec<[u32; 3]> = mesh.indices.chunks(3).map(|t| [t[0], t[1], t[2]]).collect();
        let vol = signed_volume(&v, &t);
        assert!(
            (vol - m.volume_m3()).abs() / m.volume_m3() < 0.01,
            "{name}: {vol} vs {}",
            m.volume_m3()
        );
    }
    let leftovers: Vec<_> = std::fs::read_dir(tmp.path())
        .expect("dir")
        .filter_map(|e| e.ok())
        .filter(|e| e.file_name().to_string_lossy().ends_with(".tmp"))
        .collect();
    assert!(leftovers.is_empty());
}

/// The folder loader and the one-file loader give the same models whatever the order and
/// the thread, and equal models export to the same OBJ bytes.
#[test]
fn loading_and_export_are_deterministic() {
    let a = all();
    // The same files loaded one by one, last first, on another thread.
    let files: Vec<PathBuf> = a.iter().rev().map(|(file, _)| file.clone()).collect();
    let mut b: Vec<(PathBuf, ObjectModel)> = std::thread::spawn(move || {
        files
            .into_iter()
            .map(|file| {
                let model = load_object(&file).expect("loads");
                (file, model)
            })
            .collect()
    })
    .join()
    .expect("the loader thread finishes");
    b.reverse();
    assert_eq!(a, b);
    let tmp = tempfile::tempdir().expect("tempdir");
    let (p1, p2) = (tmp.path().join("a.obj"), tmp.path().join("b.obj"));
    write_obj(&p1, &a[0].1).expect("writes");
    write_obj(&p2, &b[0].1).expect("writes");
    assert_eq!(
        std::fs::read(&p1).expect("read"),
        std::fs::read(&p2).expect("read")
    );
}

#[test]
fn cli_lists_objects_and_exports() {
    let tmp = tempfile::tempdir().expect("tempdir");
    let out = run_pcagrasp([
        Path::new("objects"),
        Path::new("--dir"),
        objects_dir().as_path(),
        Path::new("--export"),
        tmp.path(),
    ]);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let table = String::from_utf8_lossy(&out.stdout);
    assert!(
        table.contains("water_bottle") && table.contains("revolution") && table.contains("× 210.0"),
        "{table}"
    );
    assert!(tmp.path().join("wine_glass.obj").is_file());
    let bad = tempfile::tempdir().expect("tempdir");
    write(bad.path(), "x.toml", "name = \"x\"\n");
    let out = run_pcagrasp([Path::new("objects"), Path::new("--dir"), bad.path()]);
    assert_eq!(out.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&out.stderr).contains("x.toml"));
}

/// The collider carries the real object's mass distribution: the physics body splits
/// `mass_kg` over the convex pieces by volume, so the pieces' centre of mass and inertia
/// must be the enclosed surface's (README "Objects": the wall pieces' flat inner faces
/// add a little wall; V-HACD pieces overlap and approximate the scan).
#[test]
fn colliders_keep_the_mass_distribution_of_the_surface() {
    for (_, m) in all() {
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
