//! The grasp JSON of `shared/contracts/grasp-json.md` (schema `pcagrasp.grasp/1`).
//!
//! Field names and meanings are fixed by the contract; we only add fields
//! (`detail`, `up`, `up_source`, `stages`, `cluster`, `support_plane`, `views`,
//! `next_view`) and failure names, never change one. [`Grasp::validate`] is the one
//! rule a grasp must pass before anything executes it, whoever planned it.

use std::path::{Path, PathBuf};

use serde::{Deserialize, Serialize};

use super::viewpoint_change::{NoNextView, ViewMove};
use crate::cloud::UpSource;
use crate::report::StageReport;

/// The schema tag every grasp carries.
pub const GRASP_SCHEMA: &str = "pcagrasp.grasp/1";

/// `ok`, or `no_grasp` when no candidate passes.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum GraspStatus {
    /// A grasp was found.
    Ok,
    /// No candidate passed; `failure` says why.
    NoGrasp,
}

/// Why no grasp was found: the paper's four failure risks (Sec. II.B), an
/// empty cloud, and three failures that the contract's five would mislabel
/// (a hull that cannot be built, a graspable zone shorter than a finger pad,
/// a cloud entirely inside the range gate's minimum). These are outcomes, not
/// errors; the grasp's `detail` says in a sentence what to do about each.
/// README "Failures" lists them all.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum FailureReason {
    /// Nothing left after filtering.
    EmptyCloud,
    /// Risk 1: too few or degenerate points for a principal axis.
    NoPrincipalAxis,
    /// Risk 2: no scanline narrower than the gripper range (step 5).
    TooWide,
    /// Risk 3: every candidate's XOY angle above its limit (step 6).
    UnbalancedXoy,
    /// Risk 4: every candidate's ΔZ above Z_dif_max (step 7).
    UnbalancedXoz,
    /// Step 4: no concave hull could be built from the XOY projection (no
    /// Delaunay triangle within alpha: the points are too sparse for
    /// `hull_alpha_m`, or collinear). Not `no_principal_axis`: the axis was found.
    NoContour,
    /// Steps 5–6: some scanlines fit the gripper range, but never as many
    /// consecutive ones as a finger pad is tall, so no candidate window
    /// exists. Not `too_wide`: the object is narrow enough there, only too short.
    ShortGraspableZone,
    /// Step 1: every point lies nearer the camera than the range gate's
    /// minimum: an object-only cloud in its own frame (centroid near the
    /// origin) read with no camera pose. Pass `--camera X,Y,Z`.
    TooNearCamera,
    /// Robust selection only (not a paper risk): every candidate passing steps 6–7
    /// would bring a finger or the palm onto the removed support plane on the way in.
    TableCollision,
}

/// The frame every vector of a grasp is in (the contract's `frame` field, default `world`).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum GraspFrame {
    /// The world of `shared/contracts/scene.md`: right-handed, Z up, table top at z = 0.
    #[default]
    World,
    /// The camera's optical frame (+Z forward, +Y down in the image), for a cloud with no
    /// known pose.
    Camera,
}

/// Largest allowed |‖v‖ − 1| of `approach` and `closing`, and |approach · closing|, in
/// [`Grasp::validate`].
pub const UNIT_TOLERANCE: f64 = 1e-3;

/// A grasp field whose value the contract does not allow ([`Grasp::validate`]).
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[error("grasp field `{field}`: {reason}")]
#[non_exhaustive]
pub struct GraspError {
    /// The contract's field name.
    pub field: &'static str,
    /// What is wrong with its value.
    pub reason: String,
}

/// The eq. (3) object frame in the grasp's `frame`: origin = centroid,
/// `y` = principal axis, `x` per eq. (3), `z = x × y` (right-handed).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct ObjectFrameJson {
    /// Centroid of the object's points, metres.
    pub origin: [f64; 3],
    /// Unit X axis.
    pub x: [f64; 3],
    /// Unit Y axis: the principal axis, pointing up.
    pub y: [f64; 3],
    /// Unit Z axis, away from the camera.
    pub z: [f64; 3],
}

/// One grasp as the contract's JSON. Vectors are in `frame` (default
/// `world`), metres and radians. Fields that have no value for a
/// `no_grasp` result are `null`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Grasp {
    /// Always [`GRASP_SCHEMA`].
    pub schema: String,
    /// `ok` or `no_grasp`.
    pub status: GraspStatus,
    /// `null` when ok.
    pub failure: Option<FailureReason>,
    /// Frame of every vector here, `world` by default.
    pub frame: GraspFrame,
    /// Centre of the grasp, metres.
    pub position: Option<[f64; 3]>,
    /// Unit direction the palm travels to reach `position` (object frame +Z).
    pub approach: Option<[f64; 3]>,
    /// Unit direction the fingers close along (object frame X), ⟂ approach.
    pub closing: Option<[f64; 3]>,
    /// Distance between the two contact sides along `closing`, metres.
    pub width: Option<f64>,
    /// XOY force balance: angle between the fitted side lines, eq. (5), radians.
    pub xoy_angle: Option<f64>,
    /// XOZ force balance ΔZ, eq. (10), metres.
    pub xoz_dz: Option<f64>,
    /// The object frame, when a principal axis was found.
    pub object_frame: Option<ObjectFrameJson>,
    /// The sensor position used to build the frame, metres.
    pub camera: [f64; 3],
    /// Points left after filtering, that the planner used.
    pub points: usize,
    /// Wall time of planning, filtering included, milliseconds.
    pub millis: f64,
    /// Extra: for a `no_grasp`, one sentence saying what failed in figures and
    /// what a user can change (a parameter, `--camera`, `--up`, the gripper).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub detail: Option<String>,
    /// Extra: the unit "up" used (world frame): it fixes the principal axis's
    /// sign (scene.md) and is the axis of round objects
    /// (`PlannerParams::axis_fallback`).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub up: Option<[f64; 3]>,
    /// Extra: where `up` came from: `support_plane` (the removed table's
    /// normal), `world_z`, `camera_minus_y` (a cloud with no pose) or `given`
    /// (`plan --up`).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub up_source: Option<UpSource>,
    /// Extra: per-stage timings and figures, in pipeline order.
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub stages: Vec<StageReport>,
    /// Extra: the object cluster that step 1 isolated and the planner used.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub cluster: Option<ClusterJson>,
    /// Extra: the support plane (table) step 1 removed, if any.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub support_plane: Option<PlaneJson>,
    /// Extra: every view tried, in order: the real views of the viewpoint change (paper
    /// Sec. II.C) or the virtual viewpoints of the two-camera search (Sec. V). Empty for a
    /// single plain view.
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub views: Vec<ViewReport>,
    /// Extra: where to look next when this view gave no grasp (paper Sec. II.C), so that a
    /// robot can move its camera there and plan again.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub next_view: Option<NextView>,
}

/// Extra field `views`: one view the planner tried, in the grasp's frame. Field names and
/// units are the contract's (`camera`, `xoy_angle`, `xoz_dz`, `width`, `position`).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct ViewReport {
    /// Virtual viewpoint angle θ_i about the principal axis, measured from the hand camera
    /// θ_0 toward the head camera (paper Sec. V.B), radians; `null` for a real camera view.
    pub theta_rad: Option<f64>,
    /// The sensor position (real, or the virtual viewpoint), metres.
    pub camera: [f64; 3],
    /// `ok` when this view produced a grasp candidate that passed its checks.
    pub status: GraspStatus,
    /// Why this view gave no grasp, if so.
    pub failure: Option<FailureReason>,
    /// XOY force balance of this view's best candidate, eq. (5), radians.
    pub xoy_angle: Option<f64>,
    /// XOZ force balance ΔZ of this view's best candidate, eq. (10), metres.
    pub xoz_dz: Option<f64>,
    /// Width of this view's best candidate, metres.
    pub width: Option<f64>,
    /// Centre of this view's best candidate, metres.
    pub position: Option<[f64; 3]>,
    /// Points the planner used at this view.
    pub points: usize,
    /// Extra: the point the (real) camera looked at, metres; with `camera` its pose.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub look_at: Option<[f64; 3]>,
    /// Extra: the move this view suggested when it gave no grasp (paper Sec. II.C); the
    /// next view's `camera` is its `camera`.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub next_view: Option<NextView>,
    /// Extra: why this view suggested no move, for a `no_grasp` without `next_view`.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub no_next_view: Option<NoNextView>,
}

/// Extra field `next_view`: a camera pose to try next (paper Sec. II.C, eq. 6), in the
/// grasp's frame, metres.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct NextView {
    /// The new sensor position.
    pub camera: [f64; 3],
    /// The point the camera should look at (the object's centroid).
    pub look_at: [f64; 3],
    /// α: angle between the view direction and the main plane about the principal axis,
    /// radians in [0, π/2] (`planner::viewpoint_change`).
    pub alpha_rad: f64,
    /// β: the signed rotation about the principal axis (right-handed about the object
    /// frame's y) from the old sensor point to `camera`, eq. (6), radians.
    pub beta_rad: f64,
    /// `normal` (W_m < G_r, β = π/2 − α) or `tangent` (W_m ≥ G_r, β = α): paper Fig. 11.
    pub view_move: ViewMove,
    /// W_m: width of the main plane across the principal axis, metres.
    pub main_plane_width_m: f64,
    /// Unit normal of the main plane, toward the old camera's side.
    pub main_plane_normal: [f64; 3],
}

/// Extra field `cluster`: the Euclidean cluster chosen as the object
/// (step 1), in the grasp's frame, metres.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct ClusterJson {
    /// Its index among the clusters found (largest first).
    pub index: usize,
    /// How many clusters were found.
    pub num_clusters: usize,
    /// Its number of points (after the voxel grid).
    pub points: usize,
    /// Mean of its points.
    pub centroid: [f64; 3],
    /// Minimum corner of its axis-aligned bounding box.
    pub min: [f64; 3],
    /// Maximum corner of its axis-aligned bounding box.
    pub max: [f64; 3],
}

/// Extra field `support_plane`: `normal · p + offset = 0`, unit normal
/// pointing to the camera's side, in the grasp's frame.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct PlaneJson {
    /// Unit normal.
    pub normal: [f64; 3],
    /// Offset, metres.
    pub offset: f64,
}

impl Grasp {
    /// A world-frame `no_grasp` seen from `camera_in_world` on `num_points` points, with no
    /// failure, pose, figures or extras yet: the planners fill in what they know.
    pub fn no_grasp(camera_in_world: &crate::geom::Point3, num_points: usize) -> Grasp {
        Grasp {
            schema: GRASP_SCHEMA.to_string(),
            status: GraspStatus::NoGrasp,
            failure: None,
            detail: None,
            up: None,
            up_source: None,
            frame: GraspFrame::World,
            position: None,
            approach: None,
            closing: None,
            width: None,
            xoy_angle: None,
            xoz_dz: None,
            object_frame: None,
            camera: camera_in_world.coords.into(),
            points: num_points,
            millis: 0.0,
            stages: Vec::new(),
            cluster: None,
            support_plane: None,
            views: Vec::new(),
            next_view: None,
        }
    }

    /// Checks the grasp against the contract: `schema` is [`GRASP_SCHEMA`], and for an `ok`
    /// grasp `position` is finite, `approach` and `closing` are unit vectors (within
    /// [`UNIT_TOLERANCE`]) and orthogonal (|approach · closing| ≤ [`UNIT_TOLERANCE`]), and
    /// `width` is finite and > 0. A `no_grasp` needs no pose. Any frame is valid here; a
    /// consumer that needs `world` checks `frame` itself.
    ///
    /// # Errors
    /// [`GraspError`] naming the first bad field.
    pub fn validate(&self) -> Result<(), GraspError> {
        let bad = |field: &'static str, reason: String| GraspError { field, reason };
        if self.schema != GRASP_SCHEMA {
            return Err(bad(
                "schema",
                format!("expected {GRASP_SCHEMA:?}, got {:?}", self.schema),
            ));
        }
        if self.status == GraspStatus::NoGrasp {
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
        vector("position", self.position)?;
        let approach = vector("approach", self.approach)?;
        let closing = vector("closing", self.closing)?;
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
                format!(
                    "not orthogonal to approach: dot product {dot} (tolerance {UNIT_TOLERANCE})"
                ),
            ));
        }
        let width = self
            .width
            .ok_or_else(|| bad("width", "missing (null) on an `ok` grasp".into()))?;
        if !(width.is_finite() && width > 0.0) {
            return Err(bad("width", format!("must be finite and > 0, got {width}")));
        }
        Ok(())
    }
}

/// Why a grasp JSON file cannot be used; names the file. The OS error and the
/// field error are [`source`](std::error::Error::source)s, not repeated in the
/// message, so `{:#}` (anyhow's chain, as the binary prints errors) shows each once.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum GraspFileError {
    /// The file could not be read.
    #[error("{}: cannot read", file.display())]
    Io {
        /// The grasp file.
        file: PathBuf,
        /// The OS error.
        #[source]
        source: std::io::Error,
    },
    /// Not JSON, or not the contract's schema (a missing field or a wrong type): serde's
    /// message names the field, line and column.
    #[error("{}: {message}", file.display())]
    Json {
        /// The grasp file.
        file: PathBuf,
        /// serde_json's message.
        message: String,
    },
    /// A field has a value the contract does not allow.
    #[error("{}", file.display())]
    Invalid {
        /// The grasp file.
        file: PathBuf,
        /// The field and what is wrong with it.
        #[source]
        source: GraspError,
    },
}

/// Reads a grasp JSON file (from another planner, or written by hand) and
/// [`validate`](Grasp::validate)s it.
///
/// # Errors
/// [`GraspFileError`] naming the file (and the field, for a bad value).
pub fn read_grasp(file: &Path) -> Result<Grasp, GraspFileError> {
    let text = std::fs::read_to_string(file).map_err(|source| GraspFileError::Io {
        file: file.to_path_buf(),
        source,
    })?;
    let grasp: Grasp = serde_json::from_str(&text).map_err(|e| GraspFileError::Json {
        file: file.to_path_buf(),
        message: e.to_string(),
    })?;
    grasp.validate().map_err(|source| GraspFileError::Invalid {
        file: file.to_path_buf(),
        source,
    })?;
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

    fn bad_field(g: &Grasp) -> Option<&'static str> {
        g.validate().err().map(|e| e.field)
    }

    #[test]
    fn accepts_a_valid_grasp_and_names_bad_fields() {
        assert_eq!(
            bad_field(&grasp([0.0, 1.0, 0.0], [-1.0, 0.0, 0.0], 0.06)),
            None
        );
        // Within tolerance.
        assert_eq!(
            bad_field(&grasp([0.0, 1.0005, 0.0], [-1.0, 0.0, 0.0005], 0.06)),
            None
        );
        assert_eq!(
            bad_field(&grasp([0.0, 2.0, 0.0], [-1.0, 0.0, 0.0], 0.06)),
            Some("approach")
        );
        assert_eq!(
            bad_field(&grasp([0.0, 1.0, 0.0], [0.0, 0.0, 0.5], 0.06)),
            Some("closing")
        );
        assert_eq!(
            bad_field(&grasp([0.0, 1.0, 0.0], [0.0, 0.1, 0.995], 0.06)),
            Some("closing")
        );
        assert_eq!(
            bad_field(&grasp([0.0, 1.0, 0.0], [-1.0, 0.0, 0.0], 0.0)),
            Some("width")
        );
        let mut g = grasp([0.0, 1.0, 0.0], [-1.0, 0.0, 0.0], 0.06);
        g.schema = "other/2".into();
        assert_eq!(bad_field(&g), Some("schema"));
        let mut g = grasp([0.0, 1.0, 0.0], [-1.0, 0.0, 0.0], 0.06);
        g.position = None;
        assert_eq!(bad_field(&g), Some("position"));
        g.status = GraspStatus::NoGrasp;
        assert_eq!(bad_field(&g), None);
    }

    #[test]
    fn frame_is_the_contract_word() {
        let mut g = grasp([0.0, 1.0, 0.0], [-1.0, 0.0, 0.0], 0.06);
        assert_eq!(g.frame, GraspFrame::World);
        g.frame = GraspFrame::Camera;
        let text = serde_json::to_string(&g).expect("serialise");
        assert!(text.contains(r#""frame":"camera""#), "{text}");
        let err = serde_json::from_str::<Grasp>(&text.replace(r#""camera","#, r#""moon","#));
        assert!(err.is_err());
    }

    /// The binary prints errors as anyhow's `{:#}` chain (`pcagrasp execute
    /// missing.json`): the OS message must appear once.
    #[test]
    fn missing_grasp_file_names_the_os_error_once() {
        let dir = tempfile::tempdir().expect("temp dir");
        let path = dir.path().join("missing.json");
        let err = read_grasp(&path).expect_err("no such file");
        let shown = format!("{:#}", anyhow::Error::from(err));
        let os_message = std::fs::read(&path).expect_err("no such file").to_string();
        assert_eq!(shown.matches(&os_message).count(), 1, "{shown:?}");
    }
}
