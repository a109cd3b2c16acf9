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

/// A convex piece while merging: its hull's vertices, volume and bounding box.
type Hull = (Vec<Point3>, f64, (Point3, Point3));

/// Merges convex pieces pairwise, cheapest first, while the hull of a pair
/// adds at most `max_added_m3` to the pair's volume (the hull's volume minus
/// both pieces'): neighbouring V-HACD hulls whose union is nearly convex
/// become one piece, a concavity (a mug's cavity, the gap at a handle) keeps
/// them apart. The added volume is also what the collider gains in mass
/// share (the body splits its mass by volume). Only pairs whose bounding boxes are at
/// most 1 mm apart are tried. Deterministic: ties go to the lower indices.
/// Each piece comes back as its hull's vertices.
pub fn merge_hulls(pieces: Vec<Vec<Point3>>, max_added_m3: f64) -> Vec<Vec<Point3>> {
    use super::revolution::hull_volume;
    let hull_points = |pts: &[Point3]| -> Vec<Point3> {
        let v: Vec<parry3d::math::Vector> = pts
            .iter()
            .map(|p| parry3d::math::Vector::new(p.x as f32, p.y as f32, p.z as f32))
            .collect();
        match parry3d::transformation::try_convex_hull(&v) {
            Ok((h, _)) => h
                .iter()
                .map(|p| Point3::new(p.x as f64, p.y as f64, p.z as f64))
                .collect(),
            Err(_) => pts.to_vec(),
        }
    };
    let bounds = |pts: &[Point3]| {
        pts.iter().fold(
            (
                Point3::from(Vector3::repeat(f64::INFINITY)),
                Point3::from(Vector3::repeat(f64::NEG_INFINITY)),
            ),
            |(lo, hi), p| (lo.inf(p), hi.sup(p)),
        )
    };
    let near = |a: &(Point3, Point3), b: &(Point3, Point3)| {
        (0..3).all(|i| a.0[i] <= b.1[i] + 1e-3 && b.0[i] <= a.1[i] + 1e-3)
    };
    let mut alive: Vec<Option<Hull>> = pieces
        .into_iter()
        .map(|p| {
            let h = hull_points(&p);
            let v = hull_volume(&h);
            let b = bounds(&h);
            Some((h, v, b))
        })
        .collect();
    // Cost of merging i and j, and the merged hull.
    let cost = |a: &(Vec<Point3>, f64, (Point3, Point3)),
                b: &(Vec<Point3>, f64, (Point3, Point3))| {
        if !near(&a.2, &b.2) {
            return None;
        }
        let mut pts = a.0.clone();
        pts.extend_from_slice(&b.0);
        let h = hull_points(&pts);
        let added = hull_volume(&h) - a.1 - b.1;
        Some((added, h))
    };
    let mut costs: HashMap<(usize, usize), f64> = HashMap::new();
    for i in 0..alive.len() {
        for j in i + 1..alive.len() {
            if let (Some(a), Some(b)) = (&alive[i], &alive[j])
                && let Some((c, _)) = cost(a, b)
            {
                costs.insert((i, j), c);
            }
        }
    }
    loop {
        let best = costs
            .iter()
            .filter(|&(_, &c)| c <= max_added_m3)
            .min_by(|a, b| a.1.total_cmp(b.1).then(a.0.cmp(b.0)))
            .map(|(&k, _)| k);
        let Some((i, j)) = best else { break };
        let (a, b) = (
            alive[i].take().expect("alive"),
            alive[j].take().expect("alive"),
        );
        let (_, h) = cost(&a, &b).expect("near");
        let v = hull_volume(&h);
        let bb = bounds(&h);
        alive[i] = Some((h, v, bb));
        costs.retain(|&(x, y), _| x != i && y != i && x != j && y != j);
        for other in 0..alive.len() {
            if other == i {
                continue;
            }
            if let (Some(a), Some(b)) = (&alive[i], &alive[other])
                && let Some((c, _)) = cost(a, b)
            {
                costs.insert((i.min(other), i.max(other)), c);
            }
        }
    }
    alive.into_iter().flatten().map(|(h, _, _)| h).collect()
}

/// A convex piece (its points, body frame, z up) with a standing base: the bottom
/// `foot_height_m` (at most half the piece's height) cut off and rebuilt as a flat
/// quadrilateral foot, as the revolutions have (`revolution::FOOT_HEIGHT_M`).
///
/// parry (0.31) gives a convex polyhedron's support face toward a contact with at most its
/// first 4 vertices, and on a scanned hull (the YCB cracker box: 424 vertices, no two
/// triangles exactly coplanar) that face is the one small triangle whose normal is nearest
/// the table's: the box stood on a sliver at one end of its bottom and rocked. Here the
/// piece above the cut is the hull of the points above it and of its cross-section polygon
/// there; below it come the prism on the 4 section vertices that span the largest
/// quadrilateral (its 4 contact points span the base) and, for each side of that quadrilateral,
/// the prism between it and the polygon, all from the lowest point of the piece to the cut.
/// The foot pieces tile the section's prism exactly, so the base is flat at the lowest
/// point (the scan's bottom within `foot_height_m` of it is squared off: its rounded
/// bottom edges filled, at most `foot_height_m` high).
///
/// Returns the piece unchanged when it has no section with at least 4 vertices (a sliver).
pub fn with_standing_base(piece: &[Point3], foot_height_m: f64) -> Vec<Vec<Point3>> {
    let unchanged = || vec![piece.to_vec()];
    let v: Vec<parry3d::math::Vector> = piece
        .iter()
        .map(|p| parry3d::math::Vector::new(p.x as f32, p.y as f32, p.z as f32))
        .collect();
    let Ok((hv, ht)) = parry3d::transformation::try_convex_hull(&v) else {
        return unchanged();
    };
    let hv: Vec<Point3> = hv
        .iter()
        .map(|p| Point3::new(p.x as f64, p.y as f64, p.z as f64))
        .collect();
    let z0 = hv.iter().map(|p| p.z).fold(f64::INFINITY, f64::min);
    let z1 = hv.iter().map(|p| p.z).fold(f64::NEG_INFINITY, f64::max);
    let top = z0 + foot_height_m.min(0.5 * (z1 - z0));
    // The cross-section at `top`: where the hull's edges cross it.
    let mut section: Vec<[f64; 2]> = Vec::new();
    let mut seen = std::collections::HashSet::new();
    for t in &ht {
        for (a, b) in [(t[0], t[1]), (t[1], t[2]), (t[2], t[0])] {
            if !seen.insert((a.min(b), a.max(b))) {
                continue;
            }
            let (pa, pb) = (hv[a as usize], hv[b as usize]);
            if (pa.z - top) * (pb.z - top) < 0.0 {
                let f = (top - pa.z) / (pb.z - pa.z);
                section.push([pa.x + f * (pb.x - pa.x), pa.y + f * (pb.y - pa.y)]);
            }
        }
    }
    let polygon = convex_polygon(section);
    if polygon.len() < 4 {
        return unchanged();
    }
    let corners = largest_quadrilateral(&polygon);
    let at = |i: usize, z: f64| Point3::new(polygon[i][0], polygon[i][1], z);
    let prism = |idx: &[usize]| -> Vec<Point3> {
        [z0, top]
            .iter()
            .flat_map(|&z| idx.iter().map(move |&i| at(i, z)))
            .collect()
    };
    let mut upper: Vec<Point3> = hv.iter().filter(|p| p.z > top).copied().collect();
    upper.extend((0..polygon.len()).map(|i| at(i, top)));
    let mut out = vec![upper, prism(&corners)];
    let n = polygon.len();
    for q in 0..4 {
        let (a, b) = (corners[q], corners[(q + 1) % 4]);
        let chain: Vec<usize> = (0..=(b + n - a) % n).map(|k| (a + k) % n).collect();
        if chain.len() >= 3 {
            out.push(prism(&chain));
        }
    }
    out
}

/// The convex hull of 2D points, counter-clockwise, without collinear or repeated points
/// (Andrew's monotone chain).
fn convex_polygon(mut pts: Vec<[f64; 2]>) -> Vec<[f64; 2]> {
    pts.sort_by(|a, b| a[0].total_cmp(&b[0]).then(a[1].total_cmp(&b[1])));
    pts.dedup();
    if pts.len() < 3 {
        return pts;
    }
    let cross = |o: [f64; 2], a: [f64; 2], b: [f64; 2]| {
        (a[0] - o[0]) * (b[1] - o[1]) - (a[1] - o[1]) * (b[0] - o[0])
    };
    // One half of the hull: the points in the iterator's order, turning left only.
    let half = |points: &mut dyn Iterator<Item = [f64; 2]>| {
        let mut h: Vec<[f64; 2]> = Vec::new();
        for p in points {
            while h.len() >= 2 && cross(h[h.len() - 2], h[h.len() - 1], p) <= 0.0 {
                h.pop();
            }
            h.push(p);
        }
        h.pop();
        h
    };
    let mut hull = half(&mut pts.iter().copied());
    hull.extend(half(&mut pts.iter().rev().copied()));
    hull
}

/// Indices (in the polygon's counter-clockwise order) of the 4 vertices of a convex polygon
/// that span the largest quadrilateral among its vertices extreme in 16 directions (every
/// 22.5°): a box's corners, a disc's inscribed square. Deterministic: ties go to the first.
fn largest_quadrilateral(polygon: &[[f64; 2]]) -> [usize; 4] {
    let mut cand: Vec<usize> = (0..16)
        .map(|k| {
            let a = std::f64::consts::PI * k as f64 / 8.0;
            let (c, s) = (a.cos(), a.sin());
            (0..polygon.len())
                .max_by(|&i, &j| {
                    let (pi, pj) = (polygon[i], polygon[j]);
                    (pi[0] * c + pi[1] * s)
                        .total_cmp(&(pj[0] * c + pj[1] * s))
                        .then(j.cmp(&i))
                })
                .expect("a polygon has vertices")
        })
        .collect();
    cand.sort_unstable();
    cand.dedup();
    if cand.len() < 4 {
        // Fewer distinct extremes (a thin polygon): any 4 vertices spread over it.
        let n = polygon.len();
        return [0, n / 4, n / 2, 3 * n / 4].map(|i| i.min(n - 1));
    }
    let area = |q: [usize; 4]| {
        (0..4)
            .map(|k| {
                let (a, b) = (polygon[q[k]], polygon[q[(k + 1) % 4]]);
                a[0] * b[1] - a[1] * b[0]
            })
            .sum::<f64>()
    };
    let m = cand.len();
    let mut best = [cand[0], cand[1], cand[2], cand[3]];
    let mut best_area = area(best);
    for a in 0..m {
        for b in a + 1..m {
            for c in b + 1..m {
                for d in c + 1..m {
                    let q = [cand[a], cand[b], cand[c], cand[d]];
                    let s = area(q);
                    if s > best_area {
                        best = q;
                        best_area = s;
                    }
                }
            }
        }
    }
    best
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
