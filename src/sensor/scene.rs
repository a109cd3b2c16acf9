//! What the sensor can see: the table (scene.md) and the objects on it, world frame.

use crate::geom::Isometry3;
use crate::objects::ObjectModel;

/// Thickness of the simulated table top, metres: the table is a box whose top face is the
/// plane z = 0 (scene.md) and whose bottom is at z = −0.04. Nothing below it is modelled.
pub const TABLE_THICKNESS_M: f64 = 0.04;

/// The table (scene.md): a box with its top face at z = 0, centred on the world origin.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Table {
    /// Footprint along world X and Y, metres (default 1.2 × 0.8).
    pub size_m: [f64; 2],
}

impl Default for Table {
    fn default() -> Self {
        Table { size_m: [1.2, 0.8] }
    }
}

/// What the sensor can see, world frame.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct Scene {
    /// The table, if any.
    pub table: Option<Table>,
    /// Objects with their pose `world_from_body` (the body frame is the object's frame at
    /// rest on the table at the origin, see [`ObjectModel`]).
    pub objects: Vec<(Isometry3, ObjectModel)>,
}

impl Scene {
    /// The default table and one object standing at the origin (`world_from_body` = identity).
    pub fn table_and_object(object: ObjectModel) -> Self {
        Scene {
            table: Some(Table::default()),
            objects: vec![(Isometry3::identity(), object)],
        }
    }
}
