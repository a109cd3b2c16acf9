//! Object files at the stage boundary (README "Objects (`objects/*.toml`)"): errors that
//! name the file and field, OBJ export that reads back, deterministic loading and export,
//! and the `objects` command. The geometry of the loaded objects is in `tests/objects.rs`.

mod common;

use std::path::{Path, PathBuf};

use common::{all_objects, objects_dir, run_pcagrasp};
use pcagrasp::geom::Point3;
use pcagrasp::objects::revolution::signed_volume;
use pcagrasp::objects::{ObjectModel, load_object, load_objects_dir, write_obj};

fn model(name: &str) -> ObjectModel {
    load_object(&common::object_file(name)).expect("loads")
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
    let a = all_objects();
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
