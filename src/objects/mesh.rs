//! Mesh files: OBJ through `tobj`, binary or ASCII STL through `stl_io`, the
//! `up` axis, and the split of a V-HACD STL into its convex pieces.

use std::collections::HashMap;
use std::path::Path;

use crate::geom::{Point3, UnitQuaternion, Vector3};

/// A triangle soup read from a file: vertices (file units) and triangles.
#[derive(Debug, Clone, PartialEq)]
pub struct RawMesh {
    /// Vertices, in the file's units and axes.
    pub vertices: Vec<Point3>,
    /// Triangles, indices into `vertices`, in file order.
    pub triangles: Vec<[u32; 3]>,
}

/// Read an OBJ (all its objects and groups merged, polygons triangulated)
/// or an STL, by extension (`.obj`, `.stl`, case-insensitive). Coincident
/// vertices (bitwise equal) are merged. Materials and textures are ignored.
/// The error string is the loader's message.
pub fn read_mesh(path: &Path) -> Result<RawMesh, String> {
    let ext = path
        .extension()
        .and_then(|e| e.to_str())
        .unwrap_or("")
        .to_ascii_lowercase();
    let raw = match ext.as_str() {
        "obj" => read_obj(path)?,
        "stl" => read_stl(path)?,
        other => {
            return Err(format!(
                "unknown mesh format {other:?} (expected .obj or .stl)"
            ));
        }
    };
    if raw.triangles.is_empty() {
        return Err("no triangles".to_string());
    }
    if raw
        .vertices
        .iter()
        .any(|p| !p.coords.iter().all(|c| c.is_finite()))
    {
        return Err("non-finite vertex coordinate".to_string());
    }
    Ok(weld(raw))
}

fn read_obj(path: &Path) -> Result<RawMesh, String> {
    // `..Default::default()` stays: tobj's optional features add fields.
    #[allow(clippy::needless_update)]
    let options = tobj::LoadOptions {
        triangulate: true,
        single_index: false,
        ignore_points: true,
        ignore_lines: true,
        ..Default::default()
    };
    // The material result is ignored: we copy no .mtl or textures.
    let (models, _materials) = tobj::load_obj(path, &options).map_err(|e| format!("OBJ: {e}"))?;
    let mut vertices = Vec::new();
    let mut triangles = Vec::new();
    for model in &models {
        let m = &model.mesh;
        let base = vertices.len() as u32;
        for p in m.positions.chunks_exact(3) {
            vertices.push(Point3::new(p[0] as f64, p[1] as f64, p[2] as f64));
        }
        for t in m.indices.chunks_exact(3) {
            triangles.push([base + t[0], base + t[1], base + t[2]]);
        }
    }
    Ok(RawMesh {
        vertices,
        triangles,
    })
}

fn read_stl(path: &Path) -> Result<RawMesh, String> {
    let mut file = std::fs::File::open(path).map_err(|e| format!("STL: {e}"))?;
    let mesh = stl_io::read_stl(&mut file).map_err(|e| format!("STL: {e}"))?;
    let vertices = mesh
        .vertices
        .iter()
        .map(|v| Point3::new(v[0] as f64, v[1] as f64, v[2] as f64))
        .collect();
    let mut triangles = Vec::with_capacity(mesh.faces.len());
    for f in &mesh.faces {
        let t = f.vertices;
        if t.iter().any(|&i| i >= mesh.vertices.len()) {
            return Err("STL: triangle index out of range".to_string());
        }
        triangles.push([t[0] as u32, t[1] as u32, t[2] as u32]);
    }
    Ok(RawMesh {
        vertices,
        triangles,
    })
}

/// Merge bitwise-equal vertices; drop triangles that become degenerate
/// (two equal indices). Keeps the first occurrence's order: deterministic.
fn weld(raw: RawMesh) -> RawMesh {
    let mut index: HashMap<[u64; 3], u32> = HashMap::new();
    let mut vertices = Vec::new();
    let remap: Vec<u32> = raw
        .vertices
        .iter()
        .map(|p| {
            let key = [p.x.to_bits(), p.y.to_bits(), p.z.to_bits()];
            *index.entry(key).or_insert_with(|| {
                vertices.push(*p);
                (vertices.len() - 1) as u32
            })
        })
        .collect();
    let triangles = raw
        .triangles
        .iter()
        .map(|t| t.map(|i| remap[i as usize]))
        .filter(|t| t[0] != t[1] && t[1] != t[2] && t[0] != t[2])
        .collect();
    RawMesh {
        vertices,
        triangles,
    }
}

/// Split a V-HACD STL (several convex hulls written one after the other in
/// one file) into its pieces: consecutive triangles are gathered until they
/// form a closed surface (every edge met twice), which ends a piece.
///
/// Why not connected components: once coincident vertices are merged the
/// hulls touch along shared (non-manifold) edges, so components glue
/// neighbouring hulls into non-convex lumps. V-HACD writes each hull's
/// triangles contiguously, so the file order separates them. Returns `None`
/// if the triangles after the last closed piece do not close.
pub fn split_closed_runs(mesh: &RawMesh) -> Option<Vec<Vec<Point3>>> {
    let mut pieces = Vec::new();
    let mut open: HashMap<(u32, u32), i32> = HashMap::new();
    let mut current: Vec<u32> = Vec::new();
    for t in &mesh.triangles {
        for (a, b) in [(t[0], t[1]), (t[1], t[2]), (t[2], t[0])] {
            let key = (a.min(b), a.max(b));
            let count = open.entry(key).or_insert(0);
            *count += 1;
            if *count == 2 {
                open.remove(&key);
            }
        }
        current.extend_from_slice(t);
        if open.is_empty() {
            current.sort_unstable();
            current.dedup();
            pieces.push(current.iter().map(|&i| mesh.vertices[i as usize]).collect());
            current.clear();
        }
    }
    if current.is_empty() && !pieces.is_empty() {
        Some(pieces)
    } else {
        None
    }
}

/// The rotation that turns the file's `up` axis ("x", "y", "z", "-x", "-y",
/// "-z") into body +Z (a right-handed quarter or half turn), or `None` for
/// any other string.
pub fn up_rotation(up: &str) -> Option<UnitQuaternion> {
    let half_pi = std::f64::consts::FRAC_PI_2;
    let rotation = match up {
        "z" => UnitQuaternion::identity(),
        "-z" => UnitQuaternion::from_axis_angle(&Vector3::x_axis(), std::f64::consts::PI),
        "x" => UnitQuaternion::from_axis_angle(&Vector3::y_axis(), -half_pi),
        "-x" => UnitQuaternion::from_axis_angle(&Vector3::y_axis(), half_pi),
        "y" => UnitQuaternion::from_axis_angle(&Vector3::x_axis(), half_pi),
        "-y" => UnitQuaternion::from_axis_angle(&Vector3::x_axis(), -half_pi),
        _ => return None,
    };
    Some(rotation)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn up_rotation_maps_axis_to_plus_z() {
        for (name, axis) in [
            ("x", Vector3::x()),
            ("y", Vector3::y()),
            ("z", Vector3::z()),
            ("-x", -Vector3::x()),
            ("-y", -Vector3::y()),
            ("-z", -Vector3::z()),
        ] {
            let r = up_rotation(name).expect("valid axis");
            assert!((r * axis - Vector3::z()).norm() < 1e-12, "{name}");
        }
        assert!(up_rotation("up").is_none());
        assert!(up_rotation("Z").is_none());
    }

    fn tetra(offset: f64) -> (Vec<Point3>, Vec<[u32; 3]>) {
        let v = vec![
            Point3::new(offset, 0.0, 0.0),
            Point3::new(offset + 1.0, 0.0, 0.0),
            Point3::new(offset, 1.0, 0.0),
            Point3::new(offset, 0.0, 1.0),
        ];
        (v, vec![[0, 2, 1], [0, 1, 3], [0, 3, 2], [1, 2, 3]])
    }

    #[test]
    fn split_separates_touching_hulls_by_file_order() {
        // Two tetrahedra sharing the vertex at x = 1 (the second one's corner
        // is the first one's): one connected component, two hulls.
        let (mut v, mut t) = tetra(0.0);
        let (v2, t2) = tetra(1.0);
        let base = v.len() as u32;
        v.extend(v2);
        t.extend(t2.iter().map(|tri| tri.map(|i| i + base)));
        let welded = weld(RawMesh {
            vertices: v,
            triangles: t,
        });
        assert_eq!(welded.vertices.len(), 7);
        let pieces = split_closed_runs(&welded).expect("closes");
        assert_eq!(pieces.len(), 2);
        assert!(pieces.iter().all(|p| p.len() == 4));
        // An open run does not split.
        let mut open = welded.clone();
        open.triangles.pop();
        assert!(split_closed_runs(&open).is_none());
    }
}
