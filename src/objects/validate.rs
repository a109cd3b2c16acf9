//! Field checks of an object file with the file name at hand, so that every error names the
//! file and the field ([`ObjectError`]), and the parts and meshes it reads as it checks them.

use std::path::Path;

use super::SurfacePart;
use super::error::ObjectError;
use super::mesh::read_mesh;
use super::revolution::{Cavity, Revolution};
use super::spec::{PartShape, PartSpec, box_parts, cylinder_parts, revolution_parts};
use crate::geom::{Isometry3, Point3, UnitQuaternion};
use nalgebra::Translation3;

/// Checks with the file name at hand.
pub(super) struct Validator<'a> {
    pub(super) file: &'a Path,
}

impl Validator<'_> {
    pub(super) fn invalid(&self, field: &str, value: f64, reason: &str) -> ObjectError {
        ObjectError::InvalidValue {
            file: self.file.to_path_buf(),
            field: field.into(),
            value,
            reason: reason.into(),
        }
    }

    pub(super) fn unexpected(&self, field: &str, kind: &str) -> ObjectError {
        ObjectError::UnexpectedField {
            file: self.file.to_path_buf(),
            field: field.into(),
            kind: kind.into(),
        }
    }

    pub(super) fn required<'b, T>(
        &self,
        field: &str,
        kind: &str,
        value: Option<&'b T>,
    ) -> Result<&'b T, ObjectError> {
        value.ok_or_else(|| ObjectError::MissingField {
            file: self.file.to_path_buf(),
            field: field.into(),
            kind: kind.into(),
        })
    }

    pub(super) fn positive(&self, field: &str, value: f64) -> Result<f64, ObjectError> {
        if value > 0.0 && value.is_finite() {
            Ok(value)
        } else {
            Err(self.invalid(field, value, "must be positive and finite"))
        }
    }

    pub(super) fn size(&self, field: &str, size: &[f64; 3]) -> Result<(), ObjectError> {
        for (i, s) in size.iter().enumerate() {
            self.positive(&format!("{field}[{i}]"), *s)?;
        }
        Ok(())
    }

    pub(super) fn finite3(&self, field: &str, values: &[f64; 3]) -> Result<(), ObjectError> {
        for (i, x) in values.iter().enumerate() {
            if !x.is_finite() {
                return Err(self.invalid(&format!("{field}[{i}]"), *x, "must be finite"));
            }
        }
        Ok(())
    }

    /// `prefix` is "" for the object, "parts[i]." for a part.
    pub(super) fn revolution(
        &self,
        prefix: &str,
        profile: &[[f64; 2]],
        wall_thickness_m: Option<f64>,
        open_top: Option<bool>,
        cavity_floor_z_m: Option<f64>,
        collision_min_wall_m: Option<f64>,
    ) -> Result<Revolution, ObjectError> {
        let field = format!("{prefix}profile_m");
        if profile.len() < 2 {
            return Err(self.invalid(
                &field,
                profile.len() as f64,
                "needs at least 2 points [z_m, radius_m]",
            ));
        }
        for (i, p) in profile.iter().enumerate() {
            if !p[0].is_finite() {
                return Err(self.invalid(&format!("{field}[{i}][0]"), p[0], "z must be finite"));
            }
            self.positive(&format!("{field}[{i}][1]"), p[1])
                .map_err(|_| {
                    self.invalid(
                        &format!("{field}[{i}][1]"),
                        p[1],
                        "radius must be positive and finite",
                    )
                })?;
            if i > 0 && p[0] <= profile[i - 1][0] {
                return Err(ObjectError::ProfileNotIncreasing {
                    file: self.file.to_path_buf(),
                    field: field.clone(),
                    index: i,
                    z_m: p[0],
                    previous_z_m: profile[i - 1][0],
                });
            }
        }
        let z0 = profile[0][0];
        let z_top = profile[profile.len() - 1][0];
        let cavity = match (wall_thickness_m, open_top) {
            (None, None) | (None, Some(false)) => {
                for (name, value) in [
                    ("cavity_floor_z_m", cavity_floor_z_m),
                    ("collision_min_wall_m", collision_min_wall_m),
                ] {
                    if let Some(value) = value {
                        return Err(self.invalid(
                            &format!("{prefix}{name}"),
                            value,
                            "needs wall_thickness_m and open_top = true",
                        ));
                    }
                }
                None
            }
            (None, Some(true)) => {
                return Err(ObjectError::MissingField {
                    file: self.file.to_path_buf(),
                    field: format!("{prefix}wall_thickness_m"),
                    kind: "revolution with open_top = true".into(),
                });
            }
            (Some(t), open) => {
                let t_field = format!("{prefix}wall_thickness_m");
                self.positive(&t_field, t)?;
                if open != Some(true) {
                    return Err(self.invalid(
                        &t_field,
                        t,
                        "a hollow revolution needs open_top = true (a closed hollow is a solid for camera and fingers)",
                    ));
                }
                let floor = cavity_floor_z_m.unwrap_or(z0 + t);
                let floor_field = format!("{prefix}cavity_floor_z_m");
                if !(floor > z0 && floor < z_top) {
                    return Err(self.invalid(
                        &floor_field,
                        floor,
                        "the cavity floor must lie strictly inside the profile's z range",
                    ));
                }
                let min_wall = collision_min_wall_m.unwrap_or(0.5 * t);
                let min_wall_field = format!("{prefix}collision_min_wall_m");
                if !(min_wall.is_finite() && min_wall > 0.0 && min_wall <= t) {
                    return Err(self.invalid(
                        &min_wall_field,
                        min_wall,
                        "must be positive and at most wall_thickness_m",
                    ));
                }
                let cavity = Cavity {
                    wall_thickness_m: t,
                    floor_z_m: floor,
                    collision_min_wall_m: min_wall,
                };
                let shape = Revolution {
                    profile: profile.to_vec(),
                    cavity: Some(cavity),
                };
                for p in shape.inner_profile().expect("hollow") {
                    if p[1] <= 0.0 {
                        return Err(self.invalid(
                            &t_field,
                            t,
                            &format!("the wall is thicker than the radius at z = {} m", p[0]),
                        ));
                    }
                }
                Some(cavity)
            }
        };
        Ok(Revolution {
            profile: profile.to_vec(),
            cavity,
        })
    }

    pub(super) fn part(
        &self,
        i: usize,
        part: &PartSpec,
    ) -> Result<(Vec<SurfacePart>, Vec<Vec<Point3>>), ObjectError> {
        let prefix = format!("parts[{i}].");
        let kind = format!("part {}", part.shape.name());
        let offset = part.offset_m.unwrap_or([0.0; 3]);
        self.finite3(&format!("{prefix}offset_m"), &offset)?;
        let rotation = part.rotation_deg.unwrap_or([0.0; 3]);
        self.finite3(&format!("{prefix}rotation_deg"), &rotation)?;
        let body_from_part = Isometry3::from_parts(
            Translation3::new(offset[0], offset[1], offset[2]),
            UnitQuaternion::from_euler_angles(
                rotation[0].to_radians(),
                rotation[1].to_radians(),
                rotation[2].to_radians(),
            ),
        );
        let present = [
            ("size_m", part.size_m.is_some()),
            ("radius_m", part.radius_m.is_some()),
            ("height_m", part.height_m.is_some()),
            ("profile_m", part.profile_m.is_some()),
        ];
        let allowed: &[&str] = match part.shape {
            PartShape::Box => &["size_m"],
            PartShape::Cylinder => &["radius_m", "height_m"],
            PartShape::Revolution => &["profile_m"],
        };
        for (field, is_present) in present {
            if is_present && !allowed.contains(&field) {
                return Err(self.unexpected(&format!("{prefix}{field}"), &kind));
            }
        }
        let need = |field: &str| format!("{prefix}{field}");
        Ok(match part.shape {
            PartShape::Box => {
                let size = self.required(&need("size_m"), &kind, part.size_m.as_ref())?;
                self.size(&need("size_m"), size)?;
                box_parts(size, &body_from_part)
            }
            PartShape::Cylinder => {
                let r = *self.required(&need("radius_m"), &kind, part.radius_m.as_ref())?;
                let h = *self.required(&need("height_m"), &kind, part.height_m.as_ref())?;
                self.positive(&need("radius_m"), r)?;
                self.positive(&need("height_m"), h)?;
                cylinder_parts(r, h, &body_from_part)
            }
            PartShape::Revolution => {
                let profile = self.required(&need("profile_m"), &kind, part.profile_m.as_ref())?;
                let shape = self.revolution(&prefix, profile, None, None, None, None)?;
                revolution_parts(&shape, &body_from_part)
            }
        })
    }

    pub(super) fn mesh_file(
        &self,
        field: &str,
        mesh: &Path,
    ) -> Result<super::mesh::RawMesh, ObjectError> {
        if !mesh.is_file() {
            return Err(ObjectError::MissingMesh {
                file: self.file.to_path_buf(),
                field: field.into(),
                mesh: mesh.to_path_buf(),
            });
        }
        read_mesh(mesh).map_err(|message| ObjectError::MalformedMesh {
            file: self.file.to_path_buf(),
            field: field.into(),
            mesh: mesh.to_path_buf(),
            message,
        })
    }
}
