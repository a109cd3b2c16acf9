//! Checks a grasp given as the contract's JSON (`shared/contracts/grasp-json.md`) before
//! executing it: from another planner, or written by hand (`pcagrasp execute`).

use std::path::{Path, PathBuf};

use crate::planner::{GRASP_SCHEMA, Grasp, GraspStatus};

/// Largest allowed |‖v‖ − 1| of `approach` and `closing`, and |approach · closing|.
pub const UNIT_TOLERANCE: f64 = 1e-3;

/// Why a grasp JSON cannot be executed. Names the file (when read from one) and the field.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum GraspCheckError {
    /// The file could not be read.
    #[error("{file}: cannot read: {source}")]
    Io {
        /// The grasp file.
        file: PathBuf,
        /// The OS error.
        #[source]
        source: std::io::Error,
    },
    /// Not JSON, or not the contract's schema (a missing field or a wrong type): serde's
    /// message names the field, line and column.
    #[error("{file}: {message}")]
    Json {
        /// The grasp file.
        file: PathBuf,
        /// serde_json's message.
        message: String,
    },
    /// A field has a value the contract does not allow.
    #[error("{file}: grasp field `{field}`: {reason}")]
    Field {
        /// The grasp file (empty for a grasp not read from a file).
        file: PathBuf,
        /// The field.
        field: &'static str,
        /// What is wrong.
        reason: String,
    },
}

/// Checks `grasp` against the contract: `schema` is `pcagrasp.grasp/1`, `frame` is `world`,
/// and for an `ok` grasp: `position` finite, `approach` and `closing` unit vectors (within
/// [`UNIT_TOLERANCE`]), orthogonal (|approach · closing| ≤ [`UNIT_TOLERANCE`]), and `width`
/// finite and > 0. A `no_grasp` needs no pose (physics refuses it).
///
/// # Errors
/// [`GraspCheckError::Field`] naming the first bad field; `file` is used in the message.
pub fn check_grasp(grasp: &Grasp, file: &Path) -> Result<(), GraspCheckError> {
    let bad = |field: &'static str, reason: String| GraspCheckError::Field {
        file: file.to_path_buf(),
        field,
        reason,
    };
    if grasp.schema != GRASP_SCHEMA {
        return Err(bad(
            "schema",
            format!("expected {GRASP_SCHEMA:?}, got {:?}", grasp.schema),
        ));
    }
    if grasp.frame != "world" {
        return Err(bad(
            "frame",
            format!("only `world` grasps can be executed, got {:?}", grasp.frame),
        ));
    }
    if grasp.status == GraspStatus::NoGrasp {
        return Ok(());
    }
    let vector = |field: &'static str, v: Option<[f64; 3]>| {
        let v = v.ok_or_else(|| bad(field, "missing (null) on an `ok` grasp".into()))?;
        if v.iter().all(|c| c.is_finite()) {
            Ok(nalgebra::Vector3::from(v))
        } else {
            Err(bad(field, format!("not finite: {v:?}")))
        }
    };
    vector("position", grasp.position)?;
    let approach = vector("approach", grasp.approach)?;
    let closing = vector("closing", grasp.closing)?;
    for (field, v) in [("approach", approach), ("closing", closing)] {
        let n = v.norm();
        if (n - 1.0).abs() > UNIT_TOLERANCE {
            return Err(bad(
                field,
                format!("not a unit vector: length {n} (tolerance {UNIT_TOLERANCE})"),
            ));
        }
    }
    let dot = approach.dot(&closing);
    if dot.abs() > UNIT_TOLERANCE {
        return Err(bad(
            "closing",
            format!("not orthogonal to approach: dot product {dot} (tolerance {UNIT_TOLERANCE})"),
        ));
    }
    let width = grasp
        .width
        .ok_or_else(|| bad("width", "missing (null) on an `ok` grasp".into()))?;
    if !(width.is_finite() && width > 0.0) {
        return Err(bad("width", format!("must be finite and > 0, got {width}")));
    }
    Ok(())
}

/// Reads a grasp JSON file and [`check_grasp`]s it.
///
/// # Errors
/// [`GraspCheckError`] naming the file and the field.
pub fn read_grasp(file: &Path) -> Result<Grasp, GraspCheckError> {
    let text = std::fs::read_to_string(file).map_err(|source| GraspCheckError::Io {
        file: file.to_path_buf(),
        source,
    })?;
    let grasp: Grasp = serde_json::from_str(&text).map_err(|e| GraspCheckError::Json {
        file: file.to_path_buf(),
        message: e.to_string(),
    })?;
    check_grasp(&grasp, file)?;
    Ok(grasp)
}

#[cfg(test)]
mod tests {
    use super::*;
    use serde_json::json;

    fn grasp(approach: [f64; 3], closing: [f64; 3], width: f64) -> Grasp {
        serde_json::from_value(json!({
            "schema": "pcagrasp.grasp/1", "status": "ok", "failure": null, "frame": "world",
            "position": [0.0, 0.0, 0.1], "approach": approach, "closing": closing,
            "width": width, "xoy_angle": 0.0, "xoz_dz": 0.0, "object_frame": null,
            "camera": [0.0, -0.6, 0.3], "points": 100, "millis": 1.0
        }))
        .expect("contract JSON")
    }

    fn field_of(g: &Grasp) -> Option<&'static str> {
        match check_grasp(g, Path::new("g.json")) {
            Ok(()) => None,
            Err(GraspCheckError::Field { field, .. }) => Some(field),
            Err(e) => panic!("unexpected {e}"),
        }
    }

    #[test]
    fn accepts_a_valid_grasp_and_names_bad_fields() {
        assert_eq!(
            field_of(&grasp([0.0, 1.0, 0.0], [-1.0, 0.0, 0.0], 0.06)),
            None
        );
        // Within tolerance.
        assert_eq!(
            field_of(&grasp([0.0, 1.0005, 0.0], [-1.0, 0.0, 0.0005], 0.06)),
            None
        );
        assert_eq!(
            field_of(&grasp([0.0, 2.0, 0.0], [-1.0, 0.0, 0.0], 0.06)),
            Some("approach")
        );
        assert_eq!(
            field_of(&grasp([0.0, 1.0, 0.0], [0.0, 0.0, 0.5], 0.06)),
            Some("closing")
        );
        assert_eq!(
            field_of(&grasp([0.0, 1.0, 0.0], [0.0, 0.1, 0.995], 0.06)),
            Some("closing")
        );
        assert_eq!(
            field_of(&grasp([0.0, 1.0, 0.0], [-1.0, 0.0, 0.0], 0.0)),
            Some("width")
        );
        let mut g = grasp([0.0, 1.0, 0.0], [-1.0, 0.0, 0.0], 0.06);
        g.schema = "other/2".into();
        assert_eq!(field_of(&g), Some("schema"));
        let mut g = grasp([0.0, 1.0, 0.0], [-1.0, 0.0, 0.0], 0.06);
        g.position = None;
        assert_eq!(field_of(&g), Some("position"));
        g.status = GraspStatus::NoGrasp;
        assert_eq!(field_of(&g), None);
    }
}
