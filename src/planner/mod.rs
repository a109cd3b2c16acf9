//! The paper's single-view planner (Sec. II.B, steps 3–7) and the grasp it
//! returns in the contract's JSON (`shared/contracts/grasp-json.md`).
//!
//! [`plan_object`] takes one object's points, already isolated (step 1) and in
//! the world frame (step 2), and runs the named steps:
//! [`pca`] (eq. 1–2) → [`object_frame`] (eq. 3) → [`concave_hull`] (step 4)
//! → [`graspable_zone`] (step 5, eq. 4) → [`force_balance`] (steps 6–7, eq.
//! 5, 9, 10) → [`select`] (the best candidate). The paper's four failure risks
//! come back as a [`Grasp`] with `status: no_grasp` and a [`FailureReason`],
//! never as an `Err`; `Err` is only for bad input ([`PlanError`]).

pub mod concave_hull;
pub mod force_balance;
pub mod grasp;
pub mod graspable_zone;
pub mod object_frame;
pub mod pca;
pub mod pipeline;
pub mod plot;
pub mod select;

use std::time::Instant;

pub use grasp::{
    FailureReason, GRASP_SCHEMA, Grasp, GraspError, GraspFileError, GraspFrame, GraspStatus,
    ObjectFrameJson, UNIT_TOLERANCE, read_grasp,
};

pub use grasp::{ClusterJson, PlaneJson};
pub use pipeline::plan;

use crate::cloud::filter::{FilterOutput, FilterParams};
use crate::geom::{Point3, Vector3};
use crate::report::{StageReport, millis_since};
use concave_hull::{ConcaveHull, Xy};
use graspable_zone::GraspableZone;
use object_frame::ObjectFrame;
use select::Candidate;

/// Tuning of the single-view planner (paper Sec. II, steps 3–7).
///
/// The gripper fields are the ones the physics gripper also reads (one
/// source of truth: `sim::gripper`). Defaults suit a 640 × 480 depth camera
/// 0.5–1 m from a hand-sized object after a 3–5 mm voxel grid.
#[derive(Debug, Clone, PartialEq, serde::Deserialize, serde::Serialize)]
#[serde(default, deny_unknown_fields)]
pub struct PlannerParams {
    /// Widest finger opening G_r (step 5), metres (default 0.085, the
    /// simulated parallel gripper's stroke).
    pub gripper_range_m: f64,
    /// Finger-pad height along the principal axis: a candidate window spans
    /// this many metres of consecutive scanlines (step 6), metres (default 0.02).
    pub finger_pad_height_m: f64,
    /// Scanline spacing Δy of eq. (4) (step 5), metres (default 0.005: about
    /// one point spacing after the voxel grid, so every scanline has its own
    /// contour crossings and a 2 cm pad window holds 5 scanlines).
    pub scan_step_m: f64,
    /// Alpha of the concave hull (step 4): the largest circumradius of a
    /// Delaunay triangle of the XOY projection that still counts as inside,
    /// metres (default 0.01: 2–3× a 3–5 mm point spacing, so the sampling gaps
    /// of one view are bridged, while notches wider than ~2 cm, such as the
    /// gap under a mug's handle, stay open).
    pub hull_alpha_m: f64,
    /// Grid cell for thinning the XOY projection before the triangulation
    /// (step 4), metres; 0 disables (default 0.005, the step 1 voxel size and
    /// the scanline step Δy; the triangulation is the
    /// planner's costliest step, ~1 µs per point). Only clouds denser than
    /// the grid are thinned (a voxel-filtered cloud hardly is); each
    /// row of cells keeps its leftmost and rightmost point, so the widths stay
    /// exact and the contour moves by under one cell elsewhere.
    /// Deviation from paper: the paper triangulates every point; thinning
    /// keeps step 4 within the speed target for 20 000-point objects.
    pub hull_grid_m: f64,
    /// Step 6 limit (paper risk 3, the angle δ): the largest angle between
    /// the two fitted side lines, radians (default 2·atan(0.2) ≈ 0.395). Each
    /// finger pushes along the closing direction; a side tilted by θ from Y
    /// squeezes the object out when θ exceeds the friction-cone half-angle
    /// atan μ. With the tilt shared by both sides, δ ≤ 2·atan μ; μ = 0.2 is a
    /// conservative plastic-on-rubber figure. It accepts every grasp of the
    /// paper's Tables I–II except the cup (0.797).
    pub max_xoy_angle_rad: f64,
    /// Step 7 threshold Z_dif_max (paper risk 4): a candidate is kept when
    /// ΔZ < this, metres (default 0.02). The paper leaves the value to the
    /// system; its accepted grasps show ΔZ up to 2.6 mm (Tables I–II), but
    /// those are the best candidates, not the limit. We take the finger-pad
    /// depth along `approach` (20 mm on our gripper): the palm goes to the
    /// mean depth of the two contact regions, so with ΔZ below one pad depth
    /// both contacts land on the pads; beyond it one finger closes on air or
    /// on an edge. A 5 mm limit rejected every grasp on a box seen corner-on
    /// (the real `milk.pcd` carton: ΔZ ≥ 14.8 mm), where a parallel gripper
    /// turns the box into a face grasp; whether ΔZ predicts the rotation is
    /// what the physics experiment measures (README).
    pub max_xoz_dz_m: f64,
    /// Half-width of the contact regions (step 7, eq. 9): points within this
    /// x distance of a scanline's left (right) crossing are left (right)
    /// contact points, metres (default 0.005, one point spacing: the strip a
    /// finger pad touches).
    pub contact_band_m: f64,
    /// Fewest points for a principal axis (risk 1), count (default 10).
    pub min_points: usize,
    /// Risk 1: λ1 must be at least this times λ2 for the principal axis to be
    /// trusted, unitless (default 1.2: the axis of a square face or a sphere,
    /// λ1 ≈ λ2, swings with every noisy point; a bottle seen side-on has ≈ 7).
    pub min_eigen_ratio: f64,
    /// Step 1 filtering ([`plan`] only; [`plan_object`] takes isolated
    /// points): range gate, voxel grid, table removal, object cluster. In a
    /// TOML file these are the tables `[filter.distance]`, `[filter.voxel]`,
    /// `[filter.plane]`, `[filter.cluster]`; on the command line
    /// `--param filter.voxel.voxel_size_m=0.004`.
    pub filter: FilterParams,
}

impl Default for PlannerParams {
    fn default() -> Self {
        PlannerParams {
            gripper_range_m: 0.085,
            finger_pad_height_m: 0.02,
            scan_step_m: 0.005,
            hull_alpha_m: 0.01,
            hull_grid_m: 0.005,
            max_xoy_angle_rad: 2.0 * 0.2f64.atan(),
            max_xoz_dz_m: 0.02,
            contact_band_m: 0.005,
            min_points: 10,
            min_eigen_ratio: 1.2,
            filter: FilterParams::default(),
        }
    }
}

impl PlannerParams {
    /// The keys [`PlannerParams::set`] accepts (the field names).
    pub const KEYS: [&'static str; 10] = [
        "gripper_range_m",
        "finger_pad_height_m",
        "scan_step_m",
        "hull_alpha_m",
        "hull_grid_m",
        "max_xoy_angle_rad",
        "max_xoz_dz_m",
        "contact_band_m",
        "min_points",
        "min_eigen_ratio",
    ];

    /// Set one field from text (the CLI's `--param KEY=VALUE`), then check it.
    /// An unknown key gives [`PlanError::UnknownParam`], a value that does not
    /// parse or is out of range [`PlanError::InvalidParams`] naming the key.
    pub fn set(&mut self, key: &str, value: &str) -> Result<(), PlanError> {
        fn num(field: &'static str, value: &str) -> Result<f64, PlanError> {
            value
                .trim()
                .parse::<f64>()
                .map_err(|e| PlanError::InvalidParams {
                    field,
                    message: format!("cannot parse {value:?} as a number: {e}"),
                })
        }
        let mut next = self.clone();
        match key {
            "gripper_range_m" => next.gripper_range_m = num("gripper_range_m", value)?,
            "finger_pad_height_m" => next.finger_pad_height_m = num("finger_pad_height_m", value)?,
            "scan_step_m" => next.scan_step_m = num("scan_step_m", value)?,
            "hull_alpha_m" => next.hull_alpha_m = num("hull_alpha_m", value)?,
            "hull_grid_m" => next.hull_grid_m = num("hull_grid_m", value)?,
            "max_xoy_angle_rad" => next.max_xoy_angle_rad = num("max_xoy_angle_rad", value)?,
            "max_xoz_dz_m" => next.max_xoz_dz_m = num("max_xoz_dz_m", value)?,
            "contact_band_m" => next.contact_band_m = num("contact_band_m", value)?,
            "min_eigen_ratio" => next.min_eigen_ratio = num("min_eigen_ratio", value)?,
            "min_points" => {
                next.min_points =
                    value
                        .trim()
                        .parse::<usize>()
                        .map_err(|e| PlanError::InvalidParams {
                            field: "min_points",
                            message: format!("cannot parse {value:?} as a count: {e}"),
                        })?
            }
            _ => match key.strip_prefix("filter.") {
                Some(path) => next.filter = set_by_path(&next.filter, key, path, value)?,
                None => {
                    return Err(PlanError::UnknownParam {
                        key: key.to_string(),
                    });
                }
            },
        }
        next.validate()?;
        *self = next;
        Ok(())
    }

    /// Check every field's range; the error names the first bad field.
    pub fn validate(&self) -> Result<(), PlanError> {
        let check = |field: &'static str, v: f64, lo: f64, hi: f64, allow_zero: bool| {
            let ok = v.is_finite() && ((v > lo && v <= hi) || (allow_zero && v == 0.0));
            if ok {
                Ok(())
            } else {
                Err(PlanError::InvalidParams {
                    field,
                    message: format!("{v} is outside ({lo}, {hi}]"),
                })
            }
        };
        check("gripper_range_m", self.gripper_range_m, 0.0, 10.0, false)?;
        check(
            "finger_pad_height_m",
            self.finger_pad_height_m,
            0.0,
            10.0,
            false,
        )?;
        check("scan_step_m", self.scan_step_m, 1e-5, 10.0, false)?;
        check("hull_alpha_m", self.hull_alpha_m, 0.0, 10.0, false)?;
        check("hull_grid_m", self.hull_grid_m, 1e-5, 10.0, true)?;
        check(
            "max_xoy_angle_rad",
            self.max_xoy_angle_rad,
            0.0,
            std::f64::consts::PI,
            true,
        )?;
        check("max_xoz_dz_m", self.max_xoz_dz_m, 0.0, 10.0, false)?;
        check("contact_band_m", self.contact_band_m, 0.0, 10.0, false)?;
        check("min_eigen_ratio", self.min_eigen_ratio, 0.0, 1e12, false)?;
        if self.finger_pad_height_m / self.scan_step_m > 1e5 {
            return Err(PlanError::InvalidParams {
                field: "scan_step_m",
                message: "more than 1e5 scanlines per finger pad".into(),
            });
        }
        if self.min_points > 1_000_000_000 {
            return Err(PlanError::InvalidParams {
                field: "min_points",
                message: format!("{} is absurdly large", self.min_points),
            });
        }
        Ok(())
    }
}

/// Set the field at dotted `path` of a serde struct from text, keeping the
/// field's type (number, integer, boolean or enum name), by a round trip
/// through a TOML value so that the struct's own validation
/// (`deny_unknown_fields`, enum names) applies. `key` is the full key, for
/// messages.
fn set_by_path<T>(current: &T, key: &str, path: &str, value: &str) -> Result<T, PlanError>
where
    T: serde::Serialize + serde::de::DeserializeOwned,
{
    let unknown = || PlanError::UnknownParam {
        key: key.to_string(),
    };
    let invalid = |message: String| PlanError::InvalidParam {
        key: key.to_string(),
        message,
    };
    let mut root = toml::Value::try_from(current).map_err(|e| invalid(e.to_string()))?;
    let mut slot = &mut root;
    for part in path.split('.') {
        slot = slot
            .as_table_mut()
            .and_then(|table| table.get_mut(part))
            .ok_or_else(unknown)?;
    }
    let text = value.trim();
    *slot = match slot {
        toml::Value::Float(_) => toml::Value::Float(
            text.parse()
                .map_err(|e| invalid(format!("cannot parse {text:?} as a number: {e}")))?,
        ),
        toml::Value::Integer(_) => toml::Value::Integer(
            text.parse()
                .map_err(|e| invalid(format!("cannot parse {text:?} as an integer: {e}")))?,
        ),
        toml::Value::Boolean(_) => toml::Value::Boolean(
            text.parse()
                .map_err(|e| invalid(format!("cannot parse {text:?} as true/false: {e}")))?,
        ),
        toml::Value::String(_) => toml::Value::String(text.to_string()),
        _ => return Err(unknown()),
    };
    root.try_into()
        .map_err(|e: toml::de::Error| invalid(e.message().to_string()))
}

/// Bad input to the planner. A grasp that cannot be found is not an error:
/// it is a [`Grasp`] with `status: no_grasp`.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[non_exhaustive]
pub enum PlanError {
    /// A point has a NaN or infinite coordinate.
    #[error("point {index} is not finite")]
    NonFinite {
        /// Index of the first bad point.
        index: usize,
    },
    /// The camera position or up vector is not finite, or up is zero.
    #[error("{name} is not a finite{} vector", if *.name == "up_in_world" { " non-zero" } else { "" })]
    BadVector {
        /// `camera_in_world` or `up_in_world`.
        name: &'static str,
    },
    /// A parameter is out of range or does not parse.
    #[error("planner parameter {field}: {message}")]
    InvalidParams {
        /// The field.
        field: &'static str,
        /// What is wrong.
        message: String,
    },
    /// A `filter.*` parameter's value does not parse or is refused.
    #[error("planner parameter {key}: {message}")]
    InvalidParam {
        /// The key given.
        key: String,
        /// What is wrong.
        message: String,
    },
    /// `--param` named a key that [`PlannerParams`] does not have.
    #[error("unknown planner parameter {key:?} (known: {}, and filter.<distance|voxel|plane|cluster>.<field>)", PlannerParams::KEYS.join(", "))]
    UnknownParam {
        /// The key given.
        key: String,
    },
}

/// The result of [`plan_object`]: the grasp (possibly `no_grasp`) and the
/// trace of every step, for the pictures and tests.
#[derive(Debug, Clone, PartialEq)]
pub struct PlanOutcome {
    /// The contract's grasp, world frame.
    pub grasp: Grasp,
    /// What each step computed, object frame unless said otherwise.
    pub trace: PlanTrace,
    /// What step 1 did, when the planner ran from a sensor cloud ([`plan`]).
    pub filter: Option<FilterOutput>,
}

/// Everything the planner computed, object frame (metres, radians) unless a
/// field says otherwise. Steps that did not run leave their fields empty.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct PlanTrace {
    /// Eigenvalues λ1 ≥ λ2 ≥ λ3 of eq. (2), m² (zeros if PCA did not run).
    pub eigenvalues: [f64; 3],
    /// The eq. (3) frame, in the world.
    pub frame: Option<ObjectFrame>,
    /// The object's points in the object frame (step 3; Fig. 2 d), metres.
    pub points_in_object: Vec<Point3>,
    /// The XOY projection that was triangulated (after thinning; Fig. 2 e).
    pub projected: Vec<Xy>,
    /// The concave hull contour (step 4; Fig. 2 f).
    pub hull: ConcaveHull,
    /// The scanlines and their crossings (step 5; Fig. 2 g–h).
    pub zone: GraspableZone,
    /// Scanlines per candidate window.
    pub window_len: usize,
    /// Every candidate with its angle and ΔZ (steps 6–7; Fig. 6).
    pub candidates: Vec<Candidate>,
    /// Index into `candidates` of the chosen one.
    pub chosen: Option<usize>,
    /// Why there is no grasp, if so.
    pub failure: Option<FailureReason>,
    /// The limits used, for the pictures: [max_xoy_angle_rad, max_xoz_dz_m].
    pub limits: [f64; 2],
    /// The contact band of eq. (9) used, metres.
    pub contact_band_m: f64,
}

/// Steps 3–7 on one object's points (world frame, metres).
///
/// `camera_in_world` is the sensor position P_s of eq. (3); `up_in_world`
/// fixes the sign of the principal axis (scene.md: world +Z, or the camera's
/// −Y for a camera-frame cloud). Returns `Err` only for non-finite input or
/// bad parameters; every planning failure is a `no_grasp` [`Grasp`].
/// `millis` is the wall time of this call (the caller adds filtering).
///
/// ```
/// use pcagrasp::cloud::synthetic::{bottle_profile, revolved_view};
/// use pcagrasp::geom::{Point3, Vector3};
/// use pcagrasp::planner::{GraspStatus, PlannerParams, plan_object};
///
/// let camera = Point3::new(0.6, 0.1, 0.35);
/// let points = revolved_view(&bottle_profile(), &camera, 0.004, 0.0005, 1);
/// let out = plan_object(&points, &camera, &Vector3::z(), &PlannerParams::default())?;
/// assert_eq!(out.grasp.status, GraspStatus::Ok);
/// assert!(out.grasp.width.unwrap() <= 0.085);
/// # Ok::<(), pcagrasp::planner::PlanError>(())
/// ```
pub fn plan_object(
    points_in_world: &[Point3],
    camera_in_world: &Point3,
    up_in_world: &Vector3,
    params: &PlannerParams,
) -> Result<PlanOutcome, PlanError> {
    let start = Instant::now();
    params.validate()?;
    if let Some(index) = points_in_world
        .iter()
        .position(|p| !p.coords.iter().all(|c| c.is_finite()))
    {
        return Err(PlanError::NonFinite { index });
    }
    if !camera_in_world.coords.iter().all(|c| c.is_finite()) {
        return Err(PlanError::BadVector {
            name: "camera_in_world",
        });
    }
    if !up_in_world.iter().all(|c| c.is_finite()) || up_in_world.norm() == 0.0 {
        return Err(PlanError::BadVector {
            name: "up_in_world",
        });
    }
    let mut trace = PlanTrace {
        limits: [params.max_xoy_angle_rad, params.max_xoz_dz_m],
        contact_band_m: params.contact_band_m,
        ..Default::default()
    };
    let mut grasp = Grasp {
        schema: GRASP_SCHEMA.to_string(),
        status: GraspStatus::NoGrasp,
        failure: None,
        frame: GraspFrame::World,
        position: None,
        approach: None,
        closing: None,
        width: None,
        xoy_angle: None,
        xoz_dz: None,
        object_frame: None,
        camera: camera_in_world.coords.into(),
        points: points_in_world.len(),
        millis: 0.0,
        stages: Vec::new(),
        cluster: None,
        support_plane: None,
    };
    let result = run_steps(
        points_in_world,
        camera_in_world,
        up_in_world,
        params,
        &mut trace,
        &mut grasp,
    );
    if let Err(reason) = result {
        trace.failure = Some(reason);
        grasp.failure = Some(reason);
        grasp.status = GraspStatus::NoGrasp;
    }
    grasp.millis = millis_since(start);
    Ok(PlanOutcome {
        grasp,
        trace,
        filter: None,
    })
}

/// The steps proper; `Err` carries the failure risk that stopped them.
fn run_steps(
    points_in_world: &[Point3],
    camera_in_world: &Point3,
    up_in_world: &Vector3,
    params: &PlannerParams,
    trace: &mut PlanTrace,
    grasp: &mut Grasp,
) -> Result<(), FailureReason> {
    if points_in_world.is_empty() {
        grasp.stages.push(StageReport {
            name: "pca".into(),
            millis: 0.0,
            count: 0,
            detail: "no points".into(),
        });
        return Err(FailureReason::EmptyCloud);
    }

    // Step 3 input: PCA, eq. (1)–(2).
    let t = Instant::now();
    let pca = pca::principal_axis(points_in_world, params.min_points, params.min_eigen_ratio);
    let pca = match pca {
        Ok(p) => p,
        Err(e) => {
            grasp.stages.push(StageReport::since(
                "pca",
                t,
                points_in_world.len(),
                format!("no principal axis: {e}"),
            ));
            return Err(FailureReason::NoPrincipalAxis);
        }
    };
    trace.eigenvalues = pca.eigenvalues;
    let [l1, l2, l3] = pca.eigenvalues;
    grasp.stages.push(StageReport::since(
        "pca",
        t,
        points_in_world.len(),
        format!(
            "λ = ({l1:.3e}, {l2:.3e}, {l3:.3e}) m², λ1/λ2 = {:.2}",
            l1 / l2.max(1e-300)
        ),
    ));

    // Step 3: object frame, eq. (3).
    let t = Instant::now();
    let frame = match ObjectFrame::new(
        pca.centroid,
        &pca.eigenvectors[0],
        camera_in_world,
        up_in_world,
    ) {
        Ok(f) => f,
        Err(_) => {
            grasp.stages.push(StageReport::since(
                "object_frame",
                t,
                points_in_world.len(),
                "camera lies on the principal axis".into(),
            ));
            return Err(FailureReason::NoPrincipalAxis);
        }
    };
    trace.frame = Some(frame);
    grasp.object_frame = Some(ObjectFrameJson {
        origin: frame.origin_in_world.coords.into(),
        x: frame.x_in_world.into(),
        y: frame.y_in_world.into(),
        z: frame.z_in_world.into(),
    });
    trace.points_in_object = points_in_world.iter().map(|p| frame.to_object(p)).collect();
    let o = frame.origin_in_world;
    let y = frame.y_in_world;
    grasp.stages.push(StageReport::since(
        "object_frame",
        t,
        points_in_world.len(),
        format!(
            "origin = ({:.4}, {:.4}, {:.4}) m, y = ({:.3}, {:.3}, {:.3})",
            o.x, o.y, o.z, y.x, y.y, y.z
        ),
    ));

    // Step 4: projection to XOY and concave hull.
    let t = Instant::now();
    let projection: Vec<Xy> = trace.points_in_object.iter().map(|p| [p.x, p.y]).collect();
    trace.projected = concave_hull::thin_projection(&projection, params.hull_grid_m);
    match concave_hull::alpha_shape(&trace.projected, params.hull_alpha_m) {
        Ok(h) => trace.hull = h,
        Err(e) => {
            grasp.stages.push(StageReport::since(
                "concave_hull",
                t,
                trace.projected.len(),
                format!("no contour: {e}"),
            ));
            return Err(FailureReason::NoPrincipalAxis);
        }
    }
    let h = &trace.hull;
    grasp.stages.push(StageReport::since(
        "concave_hull",
        t,
        h.edges.len(),
        format!(
            "{} projected points, {} of {} triangles kept (alpha {} m), {} boundary edges in {} loop(s)",
            trace.projected.len(),
            h.num_kept_triangles,
            h.num_triangles,
            params.hull_alpha_m,
            h.edges.len(),
            h.num_loops
        ),
    ));

    // Step 5: scanlines, eq. (4), and the graspable zone.
    let t = Instant::now();
    match graspable_zone::scan(
        &trace.hull.edges,
        params.scan_step_m,
        params.gripper_range_m,
    ) {
        Ok(z) => trace.zone = z,
        Err(e) => {
            grasp.stages.push(StageReport::since(
                "graspable_zone",
                t,
                0,
                format!(
                    "scan refused: {:.3e} crossings over the guard {:.3e}",
                    e.crossings, e.limit
                ),
            ));
            return Err(FailureReason::TooWide);
        }
    }
    let zone = &trace.zone;
    let graspable = zone.num_graspable();
    let narrowest = zone
        .scanlines
        .iter()
        .map(|s| s.right - s.left)
        .fold(f64::INFINITY, f64::min);
    grasp.stages.push(StageReport::since(
        "graspable_zone",
        t,
        graspable,
        format!(
            "{graspable} / {} scanlines graspable (Δy {} m, range {} m, narrowest {:.4} m)",
            zone.scanlines.len(),
            params.scan_step_m,
            params.gripper_range_m,
            narrowest
        ),
    ));

    // Step 6: candidates and the XOY balance, eq. (5).
    let t = Instant::now();
    trace.window_len = select::window_len(params.finger_pad_height_m, params.scan_step_m);
    let sums = force_balance::ContactSums::new(
        &trace.zone,
        &trace.points_in_object,
        params.contact_band_m,
    );
    trace.candidates = select::candidates(&trace.zone, &sums, trace.window_len);
    let cands = &trace.candidates;
    let within = cands
        .iter()
        .filter(|c| c.xoy_angle <= params.max_xoy_angle_rad)
        .count();
    let min_angle = cands
        .iter()
        .map(|c| c.xoy_angle)
        .fold(f64::INFINITY, f64::min);
    grasp.stages.push(StageReport::since(
        "xoy_balance",
        t,
        within,
        format!(
            "{} candidates of {} scanlines, {within} with angle ≤ {:.3} rad, smallest {:.4} rad",
            cands.len(),
            trace.window_len,
            params.max_xoy_angle_rad,
            min_angle
        ),
    ));

    // Step 7: XOZ balance, eq. (10).
    let t = Instant::now();
    let passing = cands
        .iter()
        .filter(|c| c.xoy_angle <= params.max_xoy_angle_rad && c.xoz_dz < params.max_xoz_dz_m)
        .count();
    let min_dz = cands
        .iter()
        .filter(|c| c.xoy_angle <= params.max_xoy_angle_rad)
        .map(|c| c.xoz_dz)
        .fold(f64::INFINITY, f64::min);
    grasp.stages.push(StageReport::since(
        "xoz_balance",
        t,
        passing,
        format!(
            "{passing} of {within} with ΔZ < {} m, smallest ΔZ {:.5} m",
            params.max_xoz_dz_m, min_dz
        ),
    ));

    // Selection.
    let t = Instant::now();
    let chosen = select::select_best(cands, params.max_xoy_angle_rad, params.max_xoz_dz_m);
    let chosen = match chosen {
        Ok(i) => i,
        Err(reason) => {
            grasp.stages.push(StageReport::since(
                "select",
                t,
                0,
                format!("no grasp: {reason:?}"),
            ));
            return Err(reason);
        }
    };
    trace.chosen = Some(chosen);
    let c = &trace.candidates[chosen];
    let position_in_object = Point3::new(c.centre_x, c.centre_y(), c.depth());
    let position = frame.to_world(&position_in_object);
    grasp.status = GraspStatus::Ok;
    grasp.failure = None;
    grasp.position = Some(position.coords.into());
    grasp.approach = Some(frame.z_in_world.into());
    grasp.closing = Some(frame.x_in_world.into());
    grasp.width = Some(c.width);
    grasp.xoy_angle = Some(c.xoy_angle);
    grasp.xoz_dz = Some(c.xoz_dz);
    grasp.stages.push(StageReport::since(
        "select",
        t,
        1,
        format!(
            "candidate {chosen} at y = {:.4} m: angle {:.4} rad, ΔZ {:.5} m, width {:.4} m",
            c.centre_y(),
            c.xoy_angle,
            c.xoz_dz,
            c.width
        ),
    ));
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn set_parses_checks_and_names_the_key() {
        let mut p = PlannerParams::default();
        p.set("scan_step_m", "0.004").expect("valid");
        assert_eq!(p.scan_step_m, 0.004);
        p.set("min_points", "25").expect("valid");
        assert_eq!(p.min_points, 25);
        assert_eq!(
            p.set("scan_stp_m", "1"),
            Err(PlanError::UnknownParam {
                key: "scan_stp_m".into()
            })
        );
        let e = p.set("hull_alpha_m", "abc").unwrap_err();
        assert!(matches!(
            e,
            PlanError::InvalidParams {
                field: "hull_alpha_m",
                ..
            }
        ));
        let e = p.set("gripper_range_m", "-1").unwrap_err();
        assert!(matches!(
            e,
            PlanError::InvalidParams {
                field: "gripper_range_m",
                ..
            }
        ));
        assert_eq!(
            p.gripper_range_m, 0.085,
            "a failed set leaves the params alone"
        );
        for key in PlannerParams::KEYS {
            let mut q = PlannerParams::default();
            q.set(key, "0.01").or_else(|_| q.set(key, "10")).expect(key);
        }
    }

    #[test]
    fn params_deserialize_with_defaults_and_reject_unknown_fields() {
        let p: PlannerParams = serde_json::from_str(r#"{"scan_step_m": 0.003}"#).expect("ok");
        assert_eq!(p.scan_step_m, 0.003);
        assert_eq!(p.gripper_range_m, 0.085);
        assert!(serde_json::from_str::<PlannerParams>(r#"{"bogus": 1}"#).is_err());
    }
}
