//! [`ObjectSpec`]: the object file `objects/NAME.toml`, its validation, and
//! [`ObjectSpec::build`] into an [`ObjectModel`] standing on the table.

use std::path::{Path, PathBuf};

use serde::Deserialize;

use super::error::ObjectError;
use super::mesh::{merge_hulls, split_closed_runs, up_rotation, with_standing_base};
use super::revolution::{
    FOOT_HEIGHT_M, MAX_TESSELLATION_ERROR_M, Revolution, area_preserving_scale, count_bad_edges,
    segment_count, signed_volume,
};
use super::validate::Validator;
use super::{ObjectModel, SurfacePart};
use crate::geom::{Isometry3, Point3, Vector3};

/// Highest friction coefficient accepted (rubber on rubber is about 1–2;
/// anything above 5 is a typo).
pub const MAX_FRICTION: f64 = 5.0;

/// The kind of an object file.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum ObjectKind {
    /// A solid of revolution about Z from `profile_m`, optionally hollow
    /// (`wall_thickness_m`, `open_top = true`).
    Revolution,
    /// A box of full extents `size_m`.
    Box,
    /// Several `parts` (box, cylinder, revolution), each with an offset and rotation.
    Composite,
    /// A triangle mesh file (`path`, OBJ or STL) with `scale` and `up`.
    Mesh,
}

impl ObjectKind {
    fn name(self) -> &'static str {
        match self {
            ObjectKind::Revolution => "revolution",
            ObjectKind::Box => "box",
            ObjectKind::Composite => "composite",
            ObjectKind::Mesh => "mesh",
        }
    }
}

/// The shape of one part of a `composite` object.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum PartShape {
    /// A box of full extents `size_m`, centred on the part origin.
    Box,
    /// A solid cylinder of `radius_m` and `height_m` along the part's local
    /// Z, centred on the part origin.
    Cylinder,
    /// A solid of revolution about the part's local Z from `profile_m`
    /// (z measured from the part origin).
    Revolution,
}

impl PartShape {
    pub(super) fn name(self) -> &'static str {
        match self {
            PartShape::Box => "box",
            PartShape::Cylinder => "cylinder",
            PartShape::Revolution => "revolution",
        }
    }
}

/// One part of a `composite` object (a `[[parts]]` table).
#[derive(Debug, Clone, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct PartSpec {
    /// A label for the part ("body", "neck"), free text.
    #[serde(default)]
    pub label: Option<String>,
    /// The part's shape.
    pub shape: PartShape,
    /// Position of the part origin in the object's frame, metres (default 0).
    #[serde(default)]
    pub offset_m: Option<[f64; 3]>,
    /// Rotation of the part: roll, pitch, yaw about the object's X, Y, Z
    /// (applied in that order), degrees (default 0).
    #[serde(default)]
    pub rotation_deg: Option<[f64; 3]>,
    /// `box`: full extents x, y, z, metres.
    #[serde(default)]
    pub size_m: Option<[f64; 3]>,
    /// `cylinder`: radius, metres.
    #[serde(default)]
    pub radius_m: Option<f64>,
    /// `cylinder`: full length along local Z, metres.
    #[serde(default)]
    pub height_m: Option<f64>,
    /// `revolution`: radius profile `[z_m, radius_m]`, z strictly increasing.
    #[serde(default)]
    pub profile_m: Option<Vec<[f64; 2]>>,
}

/// An object file, `objects/NAME.toml` (serde, unknown keys rejected).
///
/// Units: metres (`_m`), kilograms, degrees (`_deg`). Which fields a kind
/// takes is checked by [`ObjectSpec::build`]: a field of another kind is an
/// error, not ignored. Placement (scene.md): the built model is scaled,
/// turned so that `up` is world +Z, and moved so that its lowest point is at
/// z = 0 and its axis-aligned bounding-box centre at x = y = 0.
#[derive(Debug, Clone, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ObjectSpec {
    /// Object name.
    pub name: String,
    /// Mass, kilograms (> 0).
    pub mass_kg: f64,
    /// Coulomb friction coefficient against the fingers and the table, in [0, 5].
    pub friction: f64,
    /// The kind of geometry.
    pub kind: ObjectKind,
    /// Where each size, the mass and the friction come from (free text).
    pub sources: String,
    /// `revolution`: radius profile `[z_m, radius_m]`, z strictly increasing, radius > 0.
    #[serde(default)]
    pub profile_m: Option<Vec<[f64; 2]>>,
    /// `revolution`: wall thickness of a hollow object, measured radially, metres.
    #[serde(default)]
    pub wall_thickness_m: Option<f64>,
    /// `revolution`: the hollow is open at the top; required to be `true`
    /// with `wall_thickness_m` (a closed hollow looks solid to camera and fingers).
    #[serde(default)]
    pub open_top: Option<bool>,
    /// `revolution` (hollow): height of the cavity floor in profile z,
    /// metres (default: the profile's lowest z plus `wall_thickness_m`).
    #[serde(default)]
    pub cavity_floor_z_m: Option<f64>,
    /// `revolution` (hollow), collider only: the thinnest a convex piece of
    /// the wall may be at its corners, metres, in (0, `wall_thickness_m`]
    /// (default half the wall; [`super::revolution::Cavity::collision_min_wall_m`]).
    #[serde(default)]
    pub collision_min_wall_m: Option<f64>,
    /// `box`: full extents x, y, z, metres.
    #[serde(default)]
    pub size_m: Option<[f64; 3]>,
    /// `composite`: the parts.
    #[serde(default)]
    pub parts: Option<Vec<PartSpec>>,
    /// `mesh`: the surface mesh (OBJ or STL), relative to the TOML file's folder.
    #[serde(default)]
    pub path: Option<String>,
    /// `mesh`: uniform scale from file units to metres (default 1).
    #[serde(default)]
    pub scale: Option<f64>,
    /// `mesh`: the file's axis that points up: "x", "y", "z", "-x", "-y", "-z" (default "z").
    #[serde(default)]
    pub up: Option<String>,
    /// `mesh`: an STL of convex pieces (V-HACD) for the physics collider,
    /// relative to the TOML file's folder; without it the collider is the
    /// convex hull of the surface mesh.
    #[serde(default)]
    pub collision_path: Option<String>,
    /// `mesh` with `collision_path`: neighbouring pieces are merged while
    /// the hull of a pair adds at most this volume to the pair's, m³
    /// ([`super::mesh::merge_hulls`]; default: the file's pieces as they are).
    #[serde(default)]
    pub collision_merge_max_added_m3: Option<f64>,
    /// The file this spec was read from (error messages); empty when parsed
    /// from a string without a name.
    #[serde(skip)]
    pub file: PathBuf,
}

impl ObjectSpec {
    /// Parse TOML text; `file` names the source in errors.
    pub fn from_toml_str(text: &str, file: &Path) -> Result<Self, ObjectError> {
        let mut spec: ObjectSpec = toml::from_str(text).map_err(|e| ObjectError::Toml {
            file: file.to_path_buf(),
            message: e.to_string(),
        })?;
        spec.file = file.to_path_buf();
        Ok(spec)
    }

    /// Read and parse an object file.
    pub fn load(file: &Path) -> Result<Self, ObjectError> {
        let text = std::fs::read_to_string(file).map_err(|source| ObjectError::Io {
            file: file.to_path_buf(),
            source,
        })?;
        Self::from_toml_str(&text, file)
    }

    /// Validate and build the geometry, placed as scene.md says. `base_dir`
    /// is the folder that mesh paths are relative to (the TOML file's).
    ///
    /// Tessellation: every circle becomes a regular N-gon with N from the
    /// sagitta bound r(1 − cos(π/N)) ≤ 0.5 mm ([`segment_count`]) at the
    /// largest radius, vertices at the area-preserving radius.
    pub fn build(&self, base_dir: &Path) -> Result<ObjectModel, ObjectError> {
        let v = Validator { file: &self.file };
        v.positive("mass_kg", self.mass_kg)?;
        if !(0.0..=MAX_FRICTION).contains(&self.friction) || !self.friction.is_finite() {
            return Err(v.invalid("friction", self.friction, "must be in [0, 5]"));
        }
        let kind = self.kind.name();
        let present = [
            ("profile_m", self.profile_m.is_some()),
            ("wall_thickness_m", self.wall_thickness_m.is_some()),
            ("open_top", self.open_top.is_some()),
            ("cavity_floor_z_m", self.cavity_floor_z_m.is_some()),
            ("collision_min_wall_m", self.collision_min_wall_m.is_some()),
            ("size_m", self.size_m.is_some()),
            ("parts", self.parts.is_some()),
            ("path", self.path.is_some()),
            ("scale", self.scale.is_some()),
            ("up", self.up.is_some()),
            ("collision_path", self.collision_path.is_some()),
            (
                "collision_merge_max_added_m3",
                self.collision_merge_max_added_m3.is_some(),
            ),
        ];
        let allowed: &[&str] = match self.kind {
            ObjectKind::Revolution => &[
                "profile_m",
                "wall_thickness_m",
                "open_top",
                "cavity_floor_z_m",
                "collision_min_wall_m",
            ],
            ObjectKind::Box => &["size_m"],
            ObjectKind::Composite => &["parts"],
            ObjectKind::Mesh => &[
                "path",
                "scale",
                "up",
                "collision_path",
                "collision_merge_max_added_m3",
            ],
        };
        for (field, is_present) in present {
            if is_present && !allowed.contains(&field) {
                return Err(v.unexpected(field, kind));
            }
        }
        let (surface, convex_parts) = match self.kind {
            ObjectKind::Revolution => {
                let profile = v.required("profile_m", kind, self.profile_m.as_ref())?;
                let shape = v.revolution(
                    "",
                    profile,
                    self.wall_thickness_m,
                    self.open_top,
                    self.cavity_floor_z_m,
                    self.collision_min_wall_m,
                )?;
                revolution_parts(&shape, &Isometry3::identity())
            }
            ObjectKind::Box => {
                let size = v.required("size_m", kind, self.size_m.as_ref())?;
                v.size("size_m", size)?;
                box_parts(size, &Isometry3::identity())
            }
            ObjectKind::Composite => {
                let parts = v.required("parts", kind, self.parts.as_ref())?;
                if parts.is_empty() {
                    return Err(v.invalid("parts", 0.0, "needs at least one part"));
                }
                let mut surface = Vec::new();
                let mut convex = Vec::new();
                for (i, part) in parts.iter().enumerate() {
                    let (s, c) = v.part(i, part)?;
                    surface.extend(s);
                    convex.extend(c);
                }
                (surface, convex)
            }
            ObjectKind::Mesh => self.mesh_parts(&v, base_dir)?,
        };
        let mut model = ObjectModel {
            name: self.name.clone(),
            surface,
            convex_parts,
            mass_kg: self.mass_kg,
            friction: self.friction,
        };
        model.place_on_table();
        Ok(model)
    }

    fn mesh_parts(
        &self,
        v: &Validator<'_>,
        base_dir: &Path,
    ) -> Result<(Vec<SurfacePart>, Vec<Vec<Point3>>), ObjectError> {
        let path = v.required("path", "mesh", self.path.as_ref())?;
        let scale = self.scale.unwrap_or(1.0);
        v.positive("scale", scale)?;
        let up = self.up.as_deref().unwrap_or("z");
        let rotation = up_rotation(up).ok_or_else(|| ObjectError::BadUpAxis {
            file: self.file.clone(),
            field: "up".into(),
            value: up.into(),
        })?;
        let transform = |p: &Point3| rotation * Point3::from(p.coords * scale);
        let surface_file = base_dir.join(path);
        let raw = v.mesh_file("path", &surface_file)?;
        let bad = count_bad_edges(&raw.triangles);
        if bad > 0 {
            return Err(ObjectError::MeshNotClosed {
                file: self.file.clone(),
                field: "path".into(),
                mesh: surface_file,
                problem: format!("{bad} edges are open, repeated or inconsistently oriented"),
            });
        }
        let vertices: Vec<Point3> = raw.vertices.iter().map(transform).collect();
        let volume = signed_volume(&vertices, &raw.triangles);
        if volume <= 0.0 {
            return Err(ObjectError::MeshNotClosed {
                file: self.file.clone(),
                field: "path".into(),
                mesh: surface_file,
                problem: format!("signed volume {volume:e} m³ ≤ 0: inside out"),
            });
        }
        let convex = match &self.collision_path {
            Some(collision) => {
                let collision_file = base_dir.join(collision);
                let raw = v.mesh_file("collision_path", &collision_file)?;
                let pieces = split_closed_runs(&raw).ok_or_else(|| ObjectError::MalformedMesh {
                    file: self.file.clone(),
                    field: "collision_path".into(),
                    mesh: collision_file.clone(),
                    message: "its triangles do not form consecutive closed hulls".into(),
                })?;
                let pieces = pieces
                    .iter()
                    .map(|piece| piece.iter().map(transform).collect())
                    .collect();
                match self.collision_merge_max_added_m3 {
                    None => pieces,
                    Some(f) => {
                        if !(f.is_finite() && f >= 0.0) {
                            return Err(v.invalid(
                                "collision_merge_max_added_m3",
                                f,
                                "must be finite and ≥ 0",
                            ));
                        }
                        merge_hulls(pieces, f)
                    }
                }
            }
            None if self.collision_merge_max_added_m3.is_some() => {
                return Err(v.invalid(
                    "collision_merge_max_added_m3",
                    self.collision_merge_max_added_m3.unwrap_or_default(),
                    "needs collision_path",
                ));
            }
            None => with_standing_base(&vertices, FOOT_HEIGHT_M),
        };
        Ok((
            vec![SurfacePart::Mesh {
                vertices,
                triangles: raw.triangles,
            }],
            convex,
        ))
    }
}

/// Surface and convex parts of a solid of revolution placed by `body_from_part`.
pub(super) fn revolution_parts(
    shape: &Revolution,
    body_from_part: &Isometry3,
) -> (Vec<SurfacePart>, Vec<Vec<Point3>>) {
    let n = segment_count(shape.max_radius_m(), MAX_TESSELLATION_ERROR_M);
    let (vertices, triangles) = shape.mesh(n);
    let vertices = vertices.iter().map(|p| body_from_part * p).collect();
    let convex = shape
        .convex_parts(n)
        .into_iter()
        .map(|piece| piece.iter().map(|p| body_from_part * p).collect())
        .collect();
    (
        vec![SurfacePart::Mesh {
            vertices,
            triangles,
        }],
        convex,
    )
}

pub(super) fn box_parts(
    size: &[f64; 3],
    body_from_part: &Isometry3,
) -> (Vec<SurfacePart>, Vec<Vec<Point3>>) {
    let half = Vector3::new(size[0], size[1], size[2]) / 2.0;
    let corners = super::model::cuboid_corners(&half)
        .iter()
        .map(|p| body_from_part * p)
        .collect();
    (
        vec![SurfacePart::Cuboid {
            body_from_part: *body_from_part,
            half_extents: half,
        }],
        vec![corners],
    )
}

pub(super) fn cylinder_parts(
    radius: f64,
    height: f64,
    body_from_part: &Isometry3,
) -> (Vec<SurfacePart>, Vec<Vec<Point3>>) {
    let n = segment_count(radius, MAX_TESSELLATION_ERROR_M);
    let k = area_preserving_scale(n);
    let mut points = Vec::with_capacity(2 * n);
    for z in [-height / 2.0, height / 2.0] {
        for j in 0..n {
            let a = 2.0 * std::f64::consts::PI * j as f64 / n as f64;
            points
                .push(body_from_part * Point3::new(k * radius * a.cos(), k * radius * a.sin(), z));
        }
    }
    (
        vec![SurfacePart::Cylinder {
            body_from_part: *body_from_part,
            radius,
            half_height: height / 2.0,
        }],
        vec![points],
    )
}
