//! What another simulator needs to replay one trial of [`run_trial`](super::run_trial)
//! (README, "Cross-check in a second simulator"): the object's convex pieces as the closed
//! hulls rapier collides, its mass properties as rapier computes them, the gripper's frames
//! and its emulated single actuator, and the mocap poses of every scripted phase.
//!
//! Everything here is computed from the same [`TrialParams`], [`Gripper`] and grasp as the
//! trial itself, with the same formulas: the approach and lift smooth-steps and the shake of
//! `sim::trial` (phases 3 and 5). The reactive parts (settle, close, judge) cannot be a
//! schedule; their parameters are exported and `crosscheck/replay.py` implements them.

use rapier3d::parry::transformation::convex_hull;
use rapier3d::prelude::*;
use serde::{Deserialize, Serialize};

use crate::geom::{Isometry3, Point3, UnitQuaternion, Vector3};
use crate::objects::ObjectModel;
use crate::planner::Grasp;
use crate::sim::error::SimError;
use crate::sim::grasp_pose::GraspPose;
use crate::sim::gripper::Gripper;
use crate::sim::hand::{
    ARM_DAMPING_N_M_S_RAD, ARM_DAMPING_N_S_M, ARM_STIFFNESS_N_M, ARM_STIFFNESS_N_M_RAD,
    GRIP_DAMPING_N_S_M, GRIP_STIFFNESS_N_M,
};
use crate::sim::params::TrialParams;
use crate::sim::trial::{motor_cap_n, shake_target, smoothstep, steps_for};
use crate::sim::world::{from_vec, to_vec};

/// A pose as `[x, y, z, qx, qy, qz, qw]` (metres; unit quaternion, PyBullet's order).
pub type PoseXyzQuat = [f64; 7];

/// `iso` as [`PoseXyzQuat`].
pub fn pose_xyz_quat(iso: &Isometry3) -> PoseXyzQuat {
    let t = iso.translation.vector;
    let q = iso.rotation.quaternion();
    [t.x, t.y, t.z, q.i, q.j, q.k, q.w]
}

/// One convex piece of the object's collider as rapier builds it: the closed convex hull of
/// the piece's points, body frame, metres, outward triangles.
#[derive(Debug, Clone, PartialEq)]
pub struct ConvexPieceMesh {
    /// Hull vertices, body frame, metres.
    pub vertices: Vec<Point3>,
    /// Outward triangles (0-based indices).
    pub triangles: Vec<[u32; 3]>,
}

/// The object's mass properties as the trial's rapier body has them (mass split over the
/// convex pieces by volume).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct MassExport {
    /// Mass, kilograms.
    pub mass_kg: f64,
    /// Centre of mass, body frame, metres.
    pub com_in_body_m: [f64; 3],
    /// Principal moments of inertia, kg·m².
    pub principal_inertia_kg_m2: [f64; 3],
    /// Orientation of the principal axes in the body frame, quaternion `[qx, qy, qz, qw]`.
    pub principal_frame_in_body_xyzw: [f64; 4],
}

/// The convex pieces as closed hull meshes (body frame), in the order of
/// [`ObjectModel::convex_parts`].
///
/// # Errors
/// [`SimError::InvalidObject`] for a degenerate or non-finite piece.
pub fn convex_piece_meshes(object: &ObjectModel) -> Result<Vec<ConvexPieceMesh>, SimError> {
    object
        .convex_parts
        .iter()
        .enumerate()
        .map(|(i, part)| {
            let pts: Vec<Vector> = part.iter().map(|q| from_vec(&q.coords)).collect();
            if pts.len() < 4 || pts.iter().any(|v| !v.is_finite()) {
                return Err(SimError::InvalidObject {
                    object: object.name.clone(),
                    reason: format!("convex part {i} is degenerate or not finite"),
                });
            }
            let (v, t) = convex_hull(&pts);
            Ok(ConvexPieceMesh {
                vertices: v
                    .iter()
                    .map(|p| Point3::new(p.x as f64, p.y as f64, p.z as f64))
                    .collect(),
                triangles: t,
            })
        })
        .collect()
}

/// Mass properties of the object's rapier body: each convex hull at the common density
/// `mass / total volume`, summed (as `sim::world` builds it).
///
/// # Errors
/// [`SimError::InvalidObject`] for a degenerate piece or a non-positive mass.
pub fn mass_export(object: &ObjectModel) -> Result<MassExport, SimError> {
    let bad = |reason: String| SimError::InvalidObject {
        object: object.name.clone(),
        reason,
    };
    if !(object.mass_kg.is_finite() && object.mass_kg > 0.0) {
        return Err(bad(format!(
            "mass_kg must be positive, got {}",
            object.mass_kg
        )));
    }
    let mut shapes = Vec::new();
    for (i, part) in object.convex_parts.iter().enumerate() {
        let pts: Vec<Vector> = part.iter().map(|q| from_vec(&q.coords)).collect();
        let shape = SharedShape::convex_hull(&pts)
            .ok_or_else(|| bad(format!("convex part {i} is degenerate")))?;
        shapes.push(shape);
    }
    let volume: f32 = shapes.iter().map(|s| s.mass_properties(1.0).mass()).sum();
    if volume.is_nan() || volume <= 0.0 {
        return Err(bad("no volume".into()));
    }
    let density = object.mass_kg as f32 / volume;
    let props: MassProperties = shapes.iter().map(|s| s.mass_properties(density)).sum();
    let c = to_vec(props.local_com);
    let i = to_vec(props.principal_inertia());
    let r = props.principal_inertia_local_frame;
    Ok(MassExport {
        mass_kg: props.mass() as f64,
        com_in_body_m: [c.x, c.y, c.z],
        principal_inertia_kg_m2: [i.x, i.y, i.z],
        principal_frame_in_body_xyzw: [r.x as f64, r.y as f64, r.z as f64, r.w as f64],
    })
}

/// The gripper as the trial drives it: frames, stroke and the emulated single actuator
/// (`sim::hand`, `Grip`).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct GripperExport {
    /// URDF robot name.
    pub name: String,
    /// URDF palm link.
    pub palm_link: String,
    /// URDF joint names, `[leader, follower]`.
    pub finger_joints: [String; 2],
    /// URDF finger link names, `[leader, follower]`.
    pub finger_links: [String; 2],
    /// Opening axis of each finger, palm frame (unit).
    pub finger_axes_in_palm: [[f64; 3]; 2],
    /// Widest opening, metres.
    pub max_opening_m: f64,
    /// Finger-pad height along the pad-height axis, metres.
    pub finger_pad_height_m: f64,
    /// `approach` in the palm frame.
    pub approach_in_palm: [f64; 3],
    /// `closing` in the palm frame.
    pub closing_in_palm: [f64; 3],
    /// Tool centre point in the palm frame, metres.
    pub tcp_in_palm_m: [f64; 3],
    /// Mass of each finger in the trial (override of the URDF's, or the URDF's), kg.
    pub finger_mass_kg: [f64; 2],
    /// Squeeze per finger: `grip_force_n` capped by the URDF effort, newtons.
    pub squeeze_force_n: f64,
    /// Closing speed of the common target: `closing_speed_m_s` capped by the URDF velocity.
    pub closing_speed_m_s: f64,
    /// Stiffness of the finger position motors, N/m.
    pub motor_stiffness_n_m: f64,
    /// Damping of the finger position motors, N·s/m.
    pub motor_damping_n_s_m: f64,
    /// Force cap of each finger motor, newtons: the URDF effort (10 × the squeeze when the
    /// URDF leaves it unspecified), as in the trial.
    pub motor_max_force_n: f64,
    /// The palm follows the scripted (mocap) pose through the arm servo (`sim::hand`): on
    /// each translation axis of the mocap frame a force-based position servo of this
    /// stiffness, N/m ...
    pub arm_stiffness_n_m: f64,
    /// ... and damping, N·s/m ...
    pub arm_damping_n_s_m: f64,
    /// ... capped at this force per axis, newtons (`TrialParams::arm_max_force_n`).
    pub arm_max_force_n: f64,
    /// On each rotation axis of the mocap frame: stiffness, N·m/rad ...
    pub arm_stiffness_n_m_rad: f64,
    /// ... damping, N·m·s/rad ...
    pub arm_damping_n_m_s_rad: f64,
    /// ... and torque cap per axis, N·m (`TrialParams::arm_max_torque_n_m`).
    pub arm_max_torque_n_m: f64,
    /// The gripper links feel no gravity (the arm carries them).
    pub gravity_on_gripper: bool,
}

/// The scripted poses of the palm (the mocap target each step), world frame.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct PhaseSchedule {
    /// The palm at the pre-grasp pose (where the gripper appears), fingers at
    /// `pregrasp_opening_m`.
    pub world_from_palm_pregrasp: PoseXyzQuat,
    /// The palm with its TCP at the grasp `position`.
    pub world_from_palm_grasp: PoseXyzQuat,
    /// Finger gap at the pre-grasp pose (each finger at half), metres.
    pub pregrasp_opening_m: f64,
    /// Settle: at rest below this point speed, m/s.
    pub settle_speed_m_s: f64,
    /// Settle: the point speed is `|v| + |ω| · settle_radius_m`, metres (the farthest
    /// convex-piece point from the body origin).
    pub settle_radius_m: f64,
    /// Settle: steps at rest needed (also the least closing steps and the force window).
    pub settle_window_steps: u64,
    /// Settle: step cap.
    pub max_settle_steps: u64,
    /// Approach: one mocap target per step.
    pub approach: Vec<PoseXyzQuat>,
    /// Close: step cap.
    pub max_close_steps: u64,
    /// Close: stalled when the gap changed less than this over the window, metres.
    pub stall_gap_change_m: f64,
    /// Close: fingers shut below this gap, metres.
    pub shut_gap_m: f64,
    /// Lift: one mocap target per step.
    pub lift: Vec<PoseXyzQuat>,
    /// Hold: steps at the last lift pose.
    pub hold_steps: u64,
    /// Shake: one mocap target per step.
    pub shake: Vec<PoseXyzQuat>,
}

/// The gripper's part of a replay.
pub fn gripper_export(gripper: &Gripper, p: &TrialParams) -> GripperExport {
    let force = squeeze_force_n(gripper, p);
    let f = &gripper.fingers;
    GripperExport {
        name: gripper.name.clone(),
        palm_link: gripper.palm_link.clone(),
        finger_joints: [f[0].joint_name.clone(), f[1].joint_name.clone()],
        finger_links: [f[0].link_name.clone(), f[1].link_name.clone()],
        finger_axes_in_palm: [f[0].axis_in_palm, f[1].axis_in_palm],
        max_opening_m: gripper.max_opening_m,
        finger_pad_height_m: gripper.finger_pad_height_m,
        approach_in_palm: gripper.approach_in_palm,
        closing_in_palm: gripper.closing_in_palm,
        tcp_in_palm_m: gripper.tcp_in_palm,
        finger_mass_kg: [
            p.finger_mass_kg.unwrap_or(f[0].mass_kg),
            p.finger_mass_kg.unwrap_or(f[1].mass_kg),
        ],
        squeeze_force_n: force,
        closing_speed_m_s: p
            .closing_speed_m_s
            .min(f[0].velocity_m_s.min(f[1].velocity_m_s)),
        motor_stiffness_n_m: GRIP_STIFFNESS_N_M,
        motor_damping_n_s_m: GRIP_DAMPING_N_S_M,
        motor_max_force_n: motor_cap_n(gripper, p),
        arm_stiffness_n_m: ARM_STIFFNESS_N_M,
        arm_damping_n_s_m: ARM_DAMPING_N_S_M,
        arm_max_force_n: p.arm_max_force_n,
        arm_stiffness_n_m_rad: ARM_STIFFNESS_N_M_RAD,
        arm_damping_n_m_s_rad: ARM_DAMPING_N_M_S_RAD,
        arm_max_torque_n_m: p.arm_max_torque_n_m,
        gravity_on_gripper: false,
    }
}

/// The squeeze per finger: `grip_force_n` capped by the smaller URDF effort (0 = no cap).
fn squeeze_force_n(gripper: &Gripper, p: &TrialParams) -> f64 {
    let e = gripper.fingers[0].effort_n.min(gripper.fingers[1].effort_n);
    p.grip_force_n.min(if e > 0.0 { e } else { f64::INFINITY })
}

/// The schedule of a trial of `grasp` on `object`, or `None` when the trial refuses the
/// grasp before simulating (a `no_grasp`, or wider than the stroke).
///
/// # Errors
/// [`SimError`] for a malformed grasp or parameters.
pub fn phase_schedule(
    object: &ObjectModel,
    grasp: &Grasp,
    gripper: &Gripper,
    p: &TrialParams,
) -> Result<Option<PhaseSchedule>, SimError> {
    p.validate()?;
    if grasp.status == crate::planner::GraspStatus::NoGrasp {
        return Ok(None);
    }
    let g = GraspPose::try_from(grasp)?;
    if g.width >= gripper.max_opening_m {
        return Ok(None);
    }
    let grasp_pose = g.world_from_palm(gripper);
    let shift = |v: Vector3| Isometry3::from_parts(v.into(), UnitQuaternion::identity());
    let pregrasp = shift(-g.approach * p.pregrasp_distance_m) * grasp_pose;

    // Phase 3 of sim::trial: smooth-step from the pre-grasp pose.
    let n = steps_for(p.pregrasp_distance_m / p.approach_speed_m_s, p.dt_s).max(1);
    let approach = (1..=n)
        .map(|i| {
            let f = smoothstep(i as f64 / n as f64);
            pose_xyz_quat(&(shift(-g.approach * p.pregrasp_distance_m * (1.0 - f)) * grasp_pose))
        })
        .collect();
    // Phase 5a: lift along world +Z.
    let lifted = |s: f64| shift(Vector3::new(0.0, 0.0, p.lift_height_m * s)) * grasp_pose;
    let n = steps_for(p.lift_height_m / p.lift_speed_m_s, p.dt_s).max(1);
    let lift = (1..=n)
        .map(|i| pose_xyz_quat(&lifted(smoothstep(i as f64 / n as f64))))
        .collect();
    // Phase 5c: the shake about the lifted TCP.
    let top = lifted(1.0);
    let tcp_lifted = top * Point3::from(Vector3::from(gripper.tcp_in_palm));
    let shake = (1..=steps_for(p.shake_time_s, p.dt_s))
        .map(|i| pose_xyz_quat(&shake_target(p, &g.approach, &top, &tcp_lifted, i)))
        .collect();
    let window = steps_for(p.settle_window_s, p.dt_s).max(1);
    Ok(Some(PhaseSchedule {
        world_from_palm_pregrasp: pose_xyz_quat(&pregrasp),
        world_from_palm_grasp: pose_xyz_quat(&grasp_pose),
        pregrasp_opening_m: (g.width + p.opening_margin_m).min(gripper.max_opening_m),
        settle_speed_m_s: p.settle_speed_m_s,
        settle_radius_m: object
            .convex_parts
            .iter()
            .flatten()
            .map(|v| v.coords.norm())
            .fold(0.0, f64::max),
        settle_window_steps: window,
        max_settle_steps: steps_for(p.max_settle_time_s, p.dt_s).max(1),
        approach,
        max_close_steps: steps_for(p.max_close_time_s, p.dt_s).max(1),
        stall_gap_change_m: p.stall_speed_m_s * window as f64 * p.dt_s,
        shut_gap_m: 1e-4,
        lift,
        hold_steps: steps_for(p.hold_time_s, p.dt_s),
        shake,
    }))
}
