//! [`ObjectModel`] methods: bounding box, size, volume, placement on the
//! table, one triangle mesh of the whole surface, and OBJ export.

use std::path::Path;

use super::error::ObjectError;
use super::revolution::{MAX_TESSELLATION_ERROR_M, Revolution, segment_count, signed_volume};
use super::{ObjectModel, SurfacePart};
use crate::geom::{Point3, Vector3};

/// Volume, centre of mass and inertia of a uniform solid, in the body frame.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct MassProperties {
    /// Volume, m³.
    pub volume_m3: f64,
    /// Centre of mass (the volume's centroid), metres.
    pub com_m: Point3,
    /// Inertia tensor about the centre of mass per kilogram of mass, m²
    /// (multiply by the mass for kg·m²).
    pub inertia_per_kg_m2: nalgebra::Matrix3<f64>,
}

impl MassProperties {
    /// Of a closed, outward triangle mesh: the signed tetrahedra from the
    /// origin to each triangle, summed (exact for a polyhedron).
    pub fn of_mesh(vertices: &[Point3], triangles: &[[u32; 3]]) -> MassProperties {
        Self::of_meshes(std::iter::once((vertices, triangles)))
    }

    /// Of the union of several closed meshes taken as disjoint (overlaps count twice:
    /// as the physics body adds up its convex pieces).
    pub fn of_meshes<'a>(
        meshes: impl Iterator<Item = (&'a [Point3], &'a [[u32; 3]])>,
    ) -> MassProperties {
        let mut volume = 0.0;
        let mut first = Vector3::zeros();
        // Second moments ∫ x xᵀ dV.
        let mut second = nalgebra::Matrix3::<f64>::zeros();
        for (vertices, triangles) in meshes {
            for t in triangles {
                let [a, b, c] = t.map(|i| vertices[i as usize].coords);
                let v = a.dot(&b.cross(&c)) / 6.0;
                volume += v;
                first += v * (a + b + c) / 4.0;
                // ∫ over the tetrahedron (0, a, b, c) of x xᵀ:
                // v/20 (a aᵀ + b bᵀ + c cᵀ + (a + b + c)(a + b + c)ᵀ).
                let s = a + b + c;
                second += v / 20.0
                    * (a * a.transpose()
                        + b * b.transpose()
                        + c * c.transpose()
                        + s * s.transpose());
            }
        }
        let com = first / volume;
        let about_com = second / volume - com * com.transpose();
        let inertia = nalgebra::Matrix3::identity() * about_com.trace() - about_com;
        MassProperties {
            volume_m3: volume,
            com_m: Point3::from(com),
            inertia_per_kg_m2: inertia,
        }
    }
}

/// The 8 corners of a box of half extents `half`, centred on the origin.
pub(crate) fn cuboid_corners(half: &Vector3) -> [Point3; 8] {
    let mut corners = [Point3::origin(); 8];
    for (i, c) in corners.iter_mut().enumerate() {
        let sx = if i & 1 == 0 { -1.0 } else { 1.0 };
        let sy = if i & 2 == 0 { -1.0 } else { 1.0 };
        let sz = if i & 4 == 0 { -1.0 } else { 1.0 };
        *c = Point3::new(sx * half.x, sy * half.y, sz * half.z);
    }
    corners
}

/// Outward triangles of the corners of [`cuboid_corners`] (bit 0 = x, 1 = y, 2 = z).
const CUBOID_TRIANGLES: [[u32; 3]; 12] = [
    [0, 2, 3],
    [0, 3, 1], // −z
    [4, 5, 7],
    [4, 7, 6], // +z
    [0, 1, 5],
    [0, 5, 4], // −y
    [2, 6, 7],
    [2, 7, 3], // +y
    [0, 4, 6],
    [0, 6, 2], // −x
    [1, 3, 7],
    [1, 7, 5], // +x
];

impl SurfacePart {
    /// Axis-aligned bounding box `(min, max)` in the body frame, metres
    /// (exact for cylinders: extent h|aᵢ| + r√(1 − aᵢ²) along axis i).
    pub fn bounding_box(&self) -> (Point3, Point3) {
        match self {
            SurfacePart::Mesh { vertices, .. } => points_box(vertices.iter()),
            SurfacePart::Cuboid {
                body_from_part,
                half_extents,
            } => points_box(
                cuboid_corners(half_extents)
                    .iter()
                    .map(|p| body_from_part * p)
                    .collect::<Vec<_>>()
                    .iter(),
            ),
            SurfacePart::Cylinder {
                body_from_part,
                radius,
                half_height,
            } => {
                let axis = body_from_part.rotation * Vector3::z();
                let centre = Point3::from(body_from_part.translation.vector);
                let extent =
                    axis.map(|a| half_height * a.abs() + radius * (1.0 - a * a).max(0.0).sqrt());
                (centre - extent, centre + extent)
            }
        }
    }

    /// Enclosed volume, m³: exact for `Cuboid` and `Cylinder`, the signed
    /// volume for `Mesh`.
    pub fn volume_m3(&self) -> f64 {
        match self {
            SurfacePart::Mesh {
                vertices,
                triangles,
            } => signed_volume(vertices, triangles),
            SurfacePart::Cuboid { half_extents, .. } => {
                8.0 * half_extents.x * half_extents.y * half_extents.z
            }
            SurfacePart::Cylinder {
                radius,
                half_height,
                ..
            } => std::f64::consts::PI * radius * radius * 2.0 * half_height,
        }
    }

    /// This part as a closed outward triangle mesh, body frame, metres.
    /// Cylinders are tessellated like the revolutions (sagitta ≤ 0.5 mm,
    /// area-preserving vertex radius).
    pub fn triangle_mesh(&self) -> (Vec<Point3>, Vec<[u32; 3]>) {
        match self {
            SurfacePart::Mesh {
                vertices,
                triangles,
            } => (vertices.clone(), triangles.clone()),
            SurfacePart::Cuboid {
                body_from_part,
                half_extents,
            } => (
                cuboid_corners(half_extents)
                    .iter()
                    .map(|p| body_from_part * p)
                    .collect(),
                CUBOID_TRIANGLES.to_vec(),
            ),
            SurfacePart::Cylinder {
                body_from_part,
                radius,
                half_height,
            } => {
                let shape = Revolution {
                    profile: vec![[-half_height, *radius], [*half_height, *radius]],
                    cavity: None,
                };
                let (v, t) = shape.mesh(segment_count(*radius, MAX_TESSELLATION_ERROR_M));
                (v.iter().map(|p| body_from_part * p).collect(), t)
            }
        }
    }

    fn translate(&mut self, shift: &Vector3) {
        match self {
            SurfacePart::Mesh { vertices, .. } => vertices.iter_mut().for_each(|p| *p += shift),
            SurfacePart::Cuboid { body_from_part, .. }
            | SurfacePart::Cylinder { body_from_part, .. } => {
                body_from_part.translation.vector += shift
            }
        }
    }
}

fn points_box<'a>(points: impl Iterator<Item = &'a Point3>) -> (Point3, Point3) {
    let mut lo = Point3::from(Vector3::repeat(f64::INFINITY));
    let mut hi = Point3::from(Vector3::repeat(f64::NEG_INFINITY));
    for p in points {
        lo = lo.inf(p);
        hi = hi.sup(p);
    }
    (lo, hi)
}

impl ObjectModel {
    /// Axis-aligned bounding box `(min, max)` of the ray-casting surface,
    /// body frame (= world frame of the object at rest), metres.
    pub fn bounding_box(&self) -> (Point3, Point3) {
        let mut lo = Point3::from(Vector3::repeat(f64::INFINITY));
        let mut hi = Point3::from(Vector3::repeat(f64::NEG_INFINITY));
        for part in &self.surface {
            let (a, b) = part.bounding_box();
            lo = lo.inf(&a);
            hi = hi.sup(&b);
        }
        (lo, hi)
    }

    /// Full axis-aligned extents x, y, z (footprint and height), metres.
    pub fn extents_m(&self) -> Vector3 {
        let (lo, hi) = self.bounding_box();
        hi - lo
    }

    /// Volume of the surface, m³: the sum over the surface parts (parts of
    /// a composite are meant not to overlap; an overlap would count twice).
    pub fn volume_m3(&self) -> f64 {
        self.surface.iter().map(SurfacePart::volume_m3).sum()
    }

    /// Mass properties of the solid the surface encloses, at uniform density:
    /// what the real object's are.
    pub fn surface_mass_properties(&self) -> MassProperties {
        let (v, t) = self.triangle_mesh();
        MassProperties::of_mesh(&v, &t)
    }

    /// Mass properties of the physics collider at uniform density: the convex
    /// hull of each piece (parry3d, single precision, as the simulator builds
    /// them), summed (the physics body splits its mass over the pieces by volume).
    pub fn collider_mass_properties(&self) -> MassProperties {
        let hulls: Vec<(Vec<Point3>, Vec<[u32; 3]>)> = self
            .convex_parts
            .iter()
            .map(|piece| {
                let pts: Vec<parry3d::math::Vector> = piece
                    .iter()
                    .map(|p| parry3d::math::Vector::new(p.x as f32, p.y as f32, p.z as f32))
                    .collect();
                // A degenerate piece (the simulator refuses it) adds nothing here.
                let (v, t) = parry3d::transformation::try_convex_hull(&pts).unwrap_or_default();
                let v = v
                    .iter()
                    .map(|p| Point3::new(p.x as f64, p.y as f64, p.z as f64))
                    .collect();
                (v, t)
            })
            .collect();
        MassProperties::of_meshes(hulls.iter().map(|(v, t)| (v.as_slice(), t.as_slice())))
    }

    /// Number of triangles of the whole surface as [`ObjectModel::triangle_mesh`] exports it.
    pub fn num_triangles(&self) -> usize {
        self.surface
            .iter()
            .map(|p| match p {
                SurfacePart::Mesh { triangles, .. } => triangles.len(),
                _ => p.triangle_mesh().1.len(),
            })
            .sum()
    }

    /// All surface parts as one triangle mesh (parts concatenated, primitives
    /// tessellated), body frame, metres.
    pub fn triangle_mesh(&self) -> (Vec<Point3>, Vec<[u32; 3]>) {
        let mut vertices = Vec::new();
        let mut triangles = Vec::new();
        for part in &self.surface {
            let (v, t) = part.triangle_mesh();
            let base = vertices.len() as u32;
            vertices.extend(v);
            triangles.extend(t.iter().map(|tri| tri.map(|i| i + base)));
        }
        (vertices, triangles)
    }

    /// Move surface and convex parts so that the lowest surface point is at
    /// z = 0 and the bounding-box centre at x = y = 0 (scene.md).
    pub fn place_on_table(&mut self) {
        let (lo, hi) = self.bounding_box();
        let shift = Vector3::new(-(lo.x + hi.x) / 2.0, -(lo.y + hi.y) / 2.0, -lo.z);
        for part in &mut self.surface {
            part.translate(&shift);
        }
        for piece in &mut self.convex_parts {
            piece.iter_mut().for_each(|p| *p += shift);
        }
    }
}

/// Write all surface parts of `model` as one Wavefront OBJ, metres, placed as
/// the object stands (body frame = world frame at rest), one `o` object, `v`
/// lines then 1-based `f` lines with outward (counter-clockwise) winding.
/// Written to a temporary file in the same folder, then renamed.
pub fn write_obj(path: &Path, model: &ObjectModel) -> Result<(), ObjectError> {
    let (vertices, triangles) = model.triangle_mesh();
    let mut text = String::with_capacity(40 * (vertices.len() + triangles.len()) + 200);
    text.push_str(&format!(
        "# pcagrasp object {:?}: metres, z up, standing on the table z = 0 (scene.md)\n# {} vertices, {} triangles\no {}\n",
        model.name,
        vertices.len(),
        triangles.len(),
        model.name.replace(char::is_whitespace, "_")
    ));
    for p in &vertices {
        text.push_str(&format!("v {} {} {}\n", p.x, p.y, p.z));
    }
    for t in &triangles {
        text.push_str(&format!("f {} {} {}\n", t[0] + 1, t[1] + 1, t[2] + 1));
    }
    let write_err = |source| ObjectError::Write {
        file: path.to_path_buf(),
        source,
    };
    crate::files::write_atomic(path, text.as_bytes()).map_err(write_err)
}
