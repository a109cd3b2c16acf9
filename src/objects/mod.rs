//! Objects (`objects/*.toml`): the paper's objects generated procedurally at
//! real-world sizes, and mesh objects (OBJ/STL), turned into an
//! [`ObjectModel`] standing on the table (scene.md).
//!
//! - [`ObjectSpec`] is the file; [`ObjectSpec::build`] / [`load_object`] give the
//!   [`ObjectModel`]; [`load_objects_dir`] loads a folder into [`ObjectEntry`]s (file, kind,
//!   model: each file read once; `pcagrasp objects` lists them); [`write_obj`] exports.
//! - Ray casting: revolutions and meshes are closed outward triangle meshes,
//!   tessellated so that the mesh is within 0.5 mm of the analytic surface
//!   ([`segment_count`], [`area_preserving_scale`]); boxes and cylinders are
//!   exact [`SurfacePart::Cuboid`] / [`SurfacePart::Cylinder`] parts.
//! - Physics ([`ObjectModel::convex_parts`]): a convex decomposition whose
//!   outer surface is the ray-casting surface. Revolutions: one frustum per
//!   run of profile segments whose slope dr/dz does not increase (a convex
//!   revolution is one piece); a hollow wall in a few thick pieces (several
//!   angular steps and profile segments each, a flat inner face, each with
//!   the real wall's volume), plus the solid base below the cavity floor.
//!   Boxes and cylinders: themselves.
//!   Meshes: with `collision_path`, the convex hulls of the V-HACD STL shipped
//!   with the YCB scan, split by file order ([`mesh::split_closed_runs`]:
//!   V-HACD writes each hull's triangles one after the other; connected
//!   components would glue hulls that touch along shared edges). Running
//!   parry's `transformation::vhacd` on the 16k-triangle scan at load time
//!   was the alternative; it takes seconds per object and gives a different
//!   decomposition for each parameter set, while the shipped one is fixed
//!   and reviewed with the dataset. Without `collision_path`, one piece:
//!   the convex hull of all surface vertices (right for the cracker box and
//!   the soup can, which are convex).

use std::path::{Path, PathBuf};

use crate::geom::{Isometry3, Point3, Vector3};

mod error;
pub mod mesh;
mod model;
pub mod revolution;
mod spec;
mod validate;

pub use error::ObjectError;
pub use model::{MassProperties, write_obj};
pub use revolution::{MAX_TESSELLATION_ERROR_M, area_preserving_scale, segment_count};
pub use spec::{MAX_FRICTION, ObjectKind, ObjectSpec, PartShape, PartSpec};

/// One ray-casting surface piece of an object, in the object's body frame.
///
/// The body frame is the world frame of the object at rest on the table at
/// the origin (scene.md): lowest point at z = 0, footprint box centred on x = y = 0.
#[derive(Debug, Clone, PartialEq)]
pub enum SurfacePart {
    /// A closed triangle mesh, vertices in metres (body frame).
    Mesh {
        /// Vertices, metres.
        vertices: Vec<Point3>,
        /// Counter-clockwise (outward normal) triangles, indices into `vertices`.
        triangles: Vec<[u32; 3]>,
    },
    /// A box, ray-cast exactly.
    Cuboid {
        /// Pose of the box centre.
        body_from_part: Isometry3,
        /// Half extents along the part's local axes, metres.
        half_extents: Vector3,
    },
    /// A solid cylinder whose axis is the part's local Z, ray-cast exactly.
    Cylinder {
        /// Pose of the cylinder centre.
        body_from_part: Isometry3,
        /// Radius, metres.
        radius: f64,
        /// Half of the length along local Z, metres.
        half_height: f64,
    },
}

/// An object ready for the sensor (ray casting) and for physics.
#[derive(Debug, Clone, PartialEq)]
pub struct ObjectModel {
    /// Object name (the TOML file stem unless the file says otherwise).
    pub name: String,
    /// Surface pieces for ray casting, body frame.
    pub surface: Vec<SurfacePart>,
    /// Convex pieces for the physics collider, body frame: each is a point set
    /// whose convex hull is one piece.
    pub convex_parts: Vec<Vec<Point3>>,
    /// Mass, kilograms.
    pub mass_kg: f64,
    /// Coulomb friction coefficient against the fingers and the table.
    pub friction: f64,
}

/// Read `path` (an `objects/*.toml` file) and build its [`ObjectModel`],
/// standing on the table at the origin (scene.md). Mesh paths are relative to
/// the file's folder.
///
/// ```
/// # fn main() -> Result<(), pcagrasp::objects::ObjectError> {
/// let dir = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("objects");
/// let bottle = pcagrasp::objects::load_object(&dir.join("water_bottle.toml"))?;
/// let size_m = bottle.extents_m();
/// assert!((size_m.z - 0.21).abs() < 1e-9); // 21 cm tall, standing on z = 0
/// assert!(bottle.bounding_box().0.z.abs() < 1e-9);
/// # Ok(())
/// # }
/// ```
pub fn load_object(path: &Path) -> Result<ObjectModel, ObjectError> {
    ObjectEntry::load(path).map(|entry| entry.model)
}

/// One object file of a folder, loaded once: its file, its kind and its model.
#[derive(Debug, Clone, PartialEq)]
pub struct ObjectEntry {
    /// The `objects/*.toml` file.
    pub file: PathBuf,
    /// The file's `kind`.
    pub kind: ObjectKind,
    /// The built model, standing on the table at the origin.
    pub model: ObjectModel,
}

impl ObjectEntry {
    /// Reads `file` and builds its model, as [`load_object`].
    pub fn load(file: &Path) -> Result<ObjectEntry, ObjectError> {
        let spec = ObjectSpec::load(file)?;
        let base_dir = file.parent().unwrap_or_else(|| Path::new("."));
        Ok(ObjectEntry {
            file: file.to_path_buf(),
            kind: spec.kind,
            model: spec.build(base_dir)?,
        })
    }

    /// The header of the `pcagrasp objects` table (see [`ObjectEntry::table_row`]).
    pub fn table_header() -> String {
        format!(
            "{:<22} {:<11} {:>22} {:>8} {:>8} {:>7} {:>9}",
            "name", "kind", "size x × y × z (mm)", "mass_kg", "friction", "convex", "triangles"
        )
    }

    /// One row of the `pcagrasp objects` table: name, kind, size (millimetres), mass,
    /// friction, convex pieces and ray-casting triangles.
    pub fn table_row(&self) -> String {
        let model = &self.model;
        let e = model.extents_m() * 1000.0;
        let size = format!("{:.1} × {:.1} × {:.1}", e.x, e.y, e.z);
        format!(
            "{:<22} {:<11} {:>22} {:>8.3} {:>8.2} {:>7} {:>9}",
            model.name,
            format!("{:?}", self.kind).to_lowercase(),
            size,
            model.mass_kg,
            model.friction,
            model.convex_parts.len(),
            model.num_triangles()
        )
    }
}

/// Load every `*.toml` file directly in `dir`, sorted by file name
/// (deterministic). The first bad file stops the load with its error.
pub fn load_objects_dir(dir: &Path) -> Result<Vec<ObjectEntry>, ObjectError> {
    let entries = std::fs::read_dir(dir).map_err(|source| ObjectError::Io {
        file: dir.to_path_buf(),
        source,
    })?;
    let mut files = Vec::new();
    for entry in entries {
        let entry = entry.map_err(|source| ObjectError::Io {
            file: dir.to_path_buf(),
            source,
        })?;
        let path = entry.path();
        if path.is_file() && path.extension().is_some_and(|e| e == "toml") {
            files.push(path);
        }
    }
    files.sort_by(|a, b| a.file_name().cmp(&b.file_name()));
    files.iter().map(|f| ObjectEntry::load(f)).collect()
}
