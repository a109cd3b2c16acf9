//! Objects (`objects/*.toml`): the paper's objects generated procedurally at
//! real-world sizes, and mesh objects (OBJ/STL), turned into an
//! [`ObjectModel`] standing on the table (scene.md).

use crate::geom::{Isometry3, Point3, Vector3};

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
