//! `pcagrasp experiment CONFIG --export-trials DIR`: every trial of a run written so that
//! another simulator can replay it (README, "Cross-check in a second simulator";
//! `crosscheck/replay.py` is the PyBullet replay).
//!
//! ```text
//! DIR/manifest.csv                 one row per trial: its folder and our verdict
//! DIR/gripper.urdf                 the gripper URDF (mesh paths made absolute)
//! DIR/objects/NAME/surface.obj     the ray-casting surface, body frame, metres
//! DIR/objects/NAME/convex_NN.obj   each convex collider piece as its closed hull
//! DIR/trials/NAME_vVV_fF_RIG_SELECTION/trial.json  schema `pcagrasp.trial_export/2` ([`TrialExport`])
//! ```
//!
//! `trial.json` holds the object's files, mass, centre of mass and principal inertia, the
//! pair frictions, the world (gravity, step, table), the gripper's frames, stroke and
//! emulated actuator, the grasp (the contract's JSON), the phase schedule (mocap pose per
//! step of approach, lift and shake; the parameters of settle, close and hold), the success
//! rule, the trial parameters and our outcome. Every float is written by serde_json's
//! shortest round-trip form, so [`read_trial`] gives back exactly what was written.

use std::path::{Path, PathBuf};

use serde::{Deserialize, Serialize};

use super::config::Experiment;
use super::error::ExperimentError;
use super::runner::ExperimentResults;
use crate::objects::ObjectModel;
use crate::planner::Grasp;
use crate::sim::replay::{
    ConvexPieceMesh, GripperExport, MassExport, PhaseSchedule, PoseXyzQuat, convex_piece_meshes,
    gripper_export, mass_export, phase_schedule, pose_xyz_quat,
};
use crate::sim::{Gripper, TrialOutcome, TrialParams};

/// Schema name of `trial.json`.
pub const TRIAL_EXPORT_SCHEMA: &str = "pcagrasp.trial_export/2";

/// The object of one exported trial.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct ObjectExport {
    /// Object name.
    pub name: String,
    /// Surface mesh, relative to the export folder.
    pub surface_obj: PathBuf,
    /// Convex collider pieces (closed hulls), relative to the export folder.
    pub convex_objs: Vec<PathBuf>,
    /// Mass properties of the rapier body.
    pub mass: MassExport,
    /// The object's pose when placed, before settling (`[x, y, z, qx, qy, qz, qw]`).
    pub world_from_body: PoseXyzQuat,
}

/// Friction of each contact pair in the trial: rapier combines with `Min`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct FrictionExport {
    /// Coefficient of the object's colliders.
    pub object: f64,
    /// Coefficient of the finger (and palm) colliders.
    pub finger: f64,
    /// Coefficient of the table.
    pub table: f64,
    /// Effective finger–object friction (`min(object, finger)`).
    pub finger_object: f64,
    /// Effective table–object friction (`min(object, table)`).
    pub table_object: f64,
    /// The combine rule (`"min"`).
    pub combine_rule: String,
}

/// The world of the trial.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct WorldExport {
    /// Gravity, world frame, m/s².
    pub gravity_m_s2: [f64; 3],
    /// Time step, seconds.
    pub dt_s: f64,
    /// rapier solver substeps per step.
    pub substeps: usize,
    /// The table: a fixed box whose top is z = 0, half extents, metres.
    pub table_half_extents_m: [f64; 3],
    /// Centre of the table box, world frame, metres.
    pub table_centre_m: [f64; 3],
}

/// The success rule of phase 6 (README, "Physics trial protocol").
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct SuccessRule {
    /// Least rise of the centre of mass from rest, metres.
    pub min_rise_m: f64,
    /// Largest slip of the centre of mass relative to the palm since closing, metres.
    pub max_slip_m: f64,
    /// Largest rotation relative to the palm since closing, radians.
    pub max_slip_angle_rad: f64,
    /// Least finger gap, metres: at or below it the fingers are at their closed stop.
    pub min_gap_m: f64,
}

/// Which trial of the run.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct TrialId {
    /// Object name.
    pub object: String,
    /// Viewpoint index.
    pub viewpoint: usize,
    /// Index of the friction value in the run.
    pub friction_index: usize,
    /// The trial's seed.
    pub seed: u64,
}

/// `trial.json`: one trial, everything needed to replay it elsewhere.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct TrialExport {
    /// [`TRIAL_EXPORT_SCHEMA`].
    pub schema: String,
    /// Which trial.
    pub id: TrialId,
    /// The object.
    pub object: ObjectExport,
    /// Pair frictions.
    pub friction: FrictionExport,
    /// The world.
    pub world: WorldExport,
    /// The gripper URDF, relative to the export folder.
    pub gripper_urdf: PathBuf,
    /// The gripper as driven.
    pub gripper: GripperExport,
    /// The planned grasp (the contract's JSON, world frame).
    pub grasp: Grasp,
    /// The scripted phases; `None` when the trial refuses the grasp before simulating.
    pub schedule: Option<PhaseSchedule>,
    /// The success rule.
    pub success_rule: SuccessRule,
    /// The trial's parameters as run.
    pub trial_params: TrialParams,
    /// Our (rapier) outcome.
    pub rapier_outcome: TrialOutcome,
}

/// Builds the [`TrialExport`] of one trial (no files written).
///
/// # Errors
/// [`ExperimentError::Sim`] for a degenerate object or a malformed grasp.
#[allow(clippy::too_many_arguments)]
pub fn trial_export(
    id: TrialId,
    object: &ObjectModel,
    object_files: (&Path, &[PathBuf]),
    grasp: &Grasp,
    gripper: &Gripper,
    params: &TrialParams,
    outcome: &TrialOutcome,
    gripper_urdf: &Path,
) -> Result<TrialExport, ExperimentError> {
    let sim_err = |source| ExperimentError::Sim {
        object: id.object.clone(),
        viewpoint: id.viewpoint,
        source,
    };
    let object_friction = params.friction_override.unwrap_or(object.friction);
    let finger = params.friction_override.unwrap_or(params.finger_friction);
    let schedule = phase_schedule(object, grasp, gripper, params).map_err(sim_err)?;
    Ok(TrialExport {
        schema: TRIAL_EXPORT_SCHEMA.into(),
        object: ObjectExport {
            name: object.name.clone(),
            surface_obj: object_files.0.to_path_buf(),
            convex_objs: object_files.1.to_vec(),
            mass: mass_export(object).map_err(sim_err)?,
            world_from_body: pose_xyz_quat(&crate::geom::Isometry3::identity()),
        },
        friction: FrictionExport {
            object: object_friction,
            finger,
            table: params.table_friction,
            finger_object: object_friction.min(finger),
            table_object: object_friction.min(params.table_friction),
            combine_rule: "min".into(),
        },
        world: WorldExport {
            gravity_m_s2: [0.0, 0.0, -9.81],
            dt_s: params.dt_s,
            substeps: params.substeps,
            table_half_extents_m: [1.0, 1.0, 0.05],
            table_centre_m: [0.0, 0.0, -0.05],
        },
        gripper_urdf: gripper_urdf.to_path_buf(),
        gripper: gripper_export(gripper, params),
        grasp: grasp.clone(),
        schedule,
        success_rule: SuccessRule {
            min_rise_m: params.min_rise_m,
            max_slip_m: params.max_slip_m,
            max_slip_angle_rad: params.max_slip_angle_rad,
            min_gap_m: params.min_gap_m,
        },
        trial_params: params.clone(),
        rapier_outcome: outcome.clone(),
        id,
    })
}

/// The OBJ text of a closed mesh (1-based faces), metres, with a comment line.
pub fn obj_text(comment: &str, vertices: &[crate::geom::Point3], triangles: &[[u32; 3]]) -> String {
    let mut s = format!("# {comment}\n");
    for p in vertices {
        s.push_str(&format!("v {} {} {}\n", p.x, p.y, p.z));
    }
    for t in triangles {
        s.push_str(&format!("f {} {} {}\n", t[0] + 1, t[1] + 1, t[2] + 1));
    }
    s
}

/// Reads back an OBJ written by [`obj_text`]: its vertices and triangles.
///
/// # Errors
/// [`ExperimentError::Io`] when unreadable, [`ExperimentError::Parse`] naming the line.
pub fn read_obj(path: &Path) -> Result<ConvexPieceMesh, ExperimentError> {
    let text = std::fs::read_to_string(path).map_err(|source| ExperimentError::Io {
        file: path.to_path_buf(),
        source,
    })?;
    let bad = |line: usize, what: &str| ExperimentError::Parse {
        file: path.to_path_buf(),
        message: format!("line {}: {what}", line + 1),
    };
    let mut vertices = Vec::new();
    let mut triangles = Vec::new();
    for (i, line) in text.lines().enumerate() {
        let mut f = line.split_whitespace();
        match f.next() {
            Some("v") => {
                let c: Vec<f64> = f
                    .map(str::parse)
                    .collect::<Result<_, _>>()
                    .map_err(|_| bad(i, "bad vertex"))?;
                let [x, y, z] = c[..] else {
                    return Err(bad(i, "a vertex needs 3 coordinates"));
                };
                vertices.push(crate::geom::Point3::new(x, y, z));
            }
            Some("f") => {
                let c: Vec<u32> = f
                    .map(str::parse)
                    .collect::<Result<_, _>>()
                    .map_err(|_| bad(i, "bad face"))?;
                let [a, b, d] = c[..] else {
                    return Err(bad(i, "a face needs 3 indices"));
                };
                if a == 0 || b == 0 || d == 0 {
                    return Err(bad(i, "OBJ indices are 1-based"));
                }
                triangles.push([a - 1, b - 1, d - 1]);
            }
            _ => {}
        }
    }
    Ok(ConvexPieceMesh {
        vertices,
        triangles,
    })
}

/// Reads a `trial.json`.
///
/// # Errors
/// [`ExperimentError::Io`] or [`ExperimentError::Parse`] (serde's message names line and
/// column), or a wrong schema.
pub fn read_trial(path: &Path) -> Result<TrialExport, ExperimentError> {
    let text = std::fs::read_to_string(path).map_err(|source| ExperimentError::Io {
        file: path.to_path_buf(),
        source,
    })?;
    let t: TrialExport = serde_json::from_str(&text).map_err(|e| ExperimentError::Parse {
        file: path.to_path_buf(),
        message: e.to_string(),
    })?;
    if t.schema != TRIAL_EXPORT_SCHEMA {
        return Err(ExperimentError::Invalid {
            file: path.to_path_buf(),
            field: "schema".into(),
            reason: format!("expected {TRIAL_EXPORT_SCHEMA:?}, got {:?}", t.schema),
        });
    }
    Ok(t)
}

fn write(path: &Path, bytes: &[u8]) -> Result<(), ExperimentError> {
    if let Some(dir) = path.parent() {
        std::fs::create_dir_all(dir).map_err(|source| ExperimentError::Io {
            file: dir.to_path_buf(),
            source,
        })?;
    }
    crate::files::write_atomic(path, bytes).map_err(|source| ExperimentError::Io {
        file: path.to_path_buf(),
        source,
    })
}

/// A file-name-safe form of an object name.
fn slug(name: &str) -> String {
    name.chars()
        .map(|c| {
            if c.is_ascii_alphanumeric() || c == '-' {
                c
            } else {
                '_'
            }
        })
        .collect()
}

/// The URDF text with relative `filename="..."` paths made absolute (relative to `urdf`'s
/// folder), so the copy loads from anywhere.
fn urdf_with_absolute_meshes(urdf: &Path) -> Result<String, ExperimentError> {
    let text = std::fs::read_to_string(urdf).map_err(|source| ExperimentError::Io {
        file: urdf.to_path_buf(),
        source,
    })?;
    let dir = urdf.parent().unwrap_or(Path::new("."));
    let dir = std::fs::canonicalize(dir).unwrap_or_else(|_| dir.to_path_buf());
    let mut out = String::with_capacity(text.len());
    let mut rest = text.as_str();
    const KEY: &str = "filename=\"";
    while let Some(i) = rest.find(KEY) {
        out.push_str(&rest[..i + KEY.len()]);
        rest = &rest[i + KEY.len()..];
        let end = rest.find('"').unwrap_or(rest.len());
        let file = &rest[..end];
        if Path::new(file).is_absolute() || file.contains("://") {
            out.push_str(file);
        } else {
            out.push_str(&dir.join(file).to_string_lossy());
        }
        rest = &rest[end..];
    }
    out.push_str(rest);
    Ok(out)
}

/// Writes every trial of `results` (run from `exp`) into `dir` (layout in the module docs);
/// returns the number of trials written.
///
/// # Errors
/// [`ExperimentError`] for an object or gripper that does not load again, or a file that
/// cannot be written (naming it).
pub fn export_trials(
    exp: &Experiment,
    results: &ExperimentResults,
    dir: &Path,
) -> Result<usize, ExperimentError> {
    let gripper = Gripper::from_urdf(&exp.gripper_urdf)?;
    let urdf_rel = PathBuf::from("gripper.urdf");
    write(
        &dir.join(&urdf_rel),
        urdf_with_absolute_meshes(&exp.gripper_urdf)?.as_bytes(),
    )?;
    let mut objects = Vec::with_capacity(exp.objects.len());
    for file in &exp.objects {
        let model = crate::objects::load_object(file)?;
        let base = PathBuf::from("objects").join(slug(&model.name));
        let surface = base.join("surface.obj");
        let (v, t) = model.triangle_mesh();
        let note = format!(
            "pcagrasp object {:?} surface: metres, body frame, z up",
            model.name
        );
        write(&dir.join(&surface), obj_text(&note, &v, &t).as_bytes())?;
        let pieces = convex_piece_meshes(&model).map_err(|source| ExperimentError::Sim {
            object: model.name.clone(),
            viewpoint: 0,
            source,
        })?;
        let mut convex = Vec::with_capacity(pieces.len());
        for (i, piece) in pieces.iter().enumerate() {
            let rel = base.join(format!("convex_{i:03}.obj"));
            let note = format!(
                "pcagrasp object {:?} convex piece {i}: closed hull, metres, body frame",
                model.name
            );
            write(
                &dir.join(&rel),
                obj_text(&note, &piece.vertices, &piece.triangles).as_bytes(),
            )?;
            convex.push(rel);
        }
        objects.push((model, surface, convex));
    }
    let mut manifest = String::from(
        "trial_dir,object,viewpoint,rig,selection,friction_index,friction,seed,rapier_status\n",
    );
    for r in &results.records {
        let (model, surface, convex) = &objects[r.object_index];
        let params = TrialParams {
            friction_override: exp.frictions[r.friction_index],
            ..exp.trial.clone()
        };
        // One folder per trial: an experiment with several arms runs each viewpoint once
        // per rig and selection.
        let rig = serde_json::to_value(r.rig)
            .ok()
            .and_then(|v| v.as_str().map(str::to_owned))
            .unwrap_or_default();
        let rel = PathBuf::from("trials").join(format!(
            "{}_v{:02}_f{}_{}_{}",
            slug(&r.object),
            r.viewpoint,
            r.friction_index,
            rig,
            r.selection.as_str()
        ));
        let export = trial_export(
            TrialId {
                object: r.object.clone(),
                viewpoint: r.viewpoint,
                friction_index: r.friction_index,
                seed: r.seed,
            },
            model,
            (surface, convex),
            &r.grasp,
            &gripper,
            &params,
            &r.outcome,
            &urdf_rel,
        )?;
        let json = serde_json::to_string_pretty(&export)
            .map_err(|e| ExperimentError::Csv(e.to_string()))?;
        write(&dir.join(&rel).join("trial.json"), json.as_bytes())?;
        manifest.push_str(&format!(
            "{},{},{},{},{},{},{},{},{}\n",
            rel.display(),
            r.object,
            r.viewpoint,
            rig,
            r.selection.as_str(),
            r.friction_index,
            r.friction,
            r.seed,
            serde_json::to_value(r.outcome.status)
                .ok()
                .and_then(|v| v.as_str().map(str::to_owned))
                .unwrap_or_default()
        ));
    }
    write(&dir.join("manifest.csv"), manifest.as_bytes())?;
    Ok(results.records.len())
}
