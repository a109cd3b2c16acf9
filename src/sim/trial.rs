//! The physics trial of issue 4: a planned grasp executed by a free-floating gripper on an
//! object standing on a table, and its outcome measured.
//!
//! # Protocol (defaults in [`TrialParams`])
//! 0. **Refuse** before any simulation: a `no_grasp`, or a `width` the gripper cannot open
//!    wider than (`width ≥ max_opening_m`) → status `refused`.
//! 1. **Settle**: the object (one rigid body, one convex collider per part, the mass split by
//!    volume) is placed at `world_from_body` on a fixed table whose top is z = 0, and
//!    stepped until every point of it moves slower than 1 cm/s for 0.05 s (capped).
//! 2. **Pre-grasp**: the gripper appears with its TCP 5 cm back along `approach` from
//!    `position`, its `closing` axis along the grasp's `closing`, fingers opened to
//!    `width + opening_margin_m` (at most the stroke). If any gripper collider intersects the
//!    table or the object there, the outcome is `unreachable` and nothing is stepped.
//!    The palm is welded (fixed impulse joint) to a collider-less kinematic "mocap" body that
//!    the trial drives (shared/notes/rapier-0.36.md, pitfall 3); the gripper links feel no
//!    gravity (an arm carries them).
//! 3. **Approach**: the mocap moves 5 cm along `approach` (smooth-step profile) while
//!    position motors hold the fingers open.
//! 4. **Close**: both fingers track one common joint target with stiff force-based
//!    position motors (the URDF `<mimic>` recreated as a single actuator, see `Grip`); the
//!    target closes at the closing speed (capped by the URDF `velocity`) but never below
//!    mean(q) − F/k, so each finger squeezes with at most F = min(`grip_force_n`, URDF
//!    effort). Closing ends when both fingers have stalled for 0.05 s, are shut, or after
//!    `max_close_time_s`; the squeeze goes on through lift, hold and shake. The object pose
//!    relative to the palm is recorded here.
//! 5. **Lift** 10 cm up (world +Z), then **hold** 2 s, then **shake** 2 s at 2 Hz: ±3 cm
//!    along each world axis (phases 0, 120°, 240°) and ±20° about `approach` through the TCP,
//!    the amplitude ramped in and out over a quarter period at each end (a real arm cannot
//!    jump to full speed).
//! 6. **Judge** at the end of the shake: success if both fingers touch the object, the
//!    finger gap is over 10 % of the stroke, the object has risen ≥ 8 cm, and its slip
//!    relative to the palm since the end of closing is < 2 cm and < 20°. Not held → `dropped`;
//!    held but moved too much in the hand → `slipped`.
//!
//! Deterministic: rapier without its `parallel` feature, fixed steps, no RNG; the same inputs
//! give a bit-identical [`TrialOutcome`] except `wall_ms`.

use std::f64::consts::PI;
use std::time::Instant;

use rapier3d::parry::query::intersection_test;
use rapier3d::prelude::*;
use serde::Serialize;

use crate::geom::{Isometry3, Point3, UnitQuaternion, Vector3};
use crate::objects::ObjectModel;
use crate::planner::{Grasp, GraspError, GraspFrame, GraspStatus};
use crate::sim::gripper::Gripper;

/// Tuning of a physics trial. SI units; angles in radians.
#[derive(Debug, Clone, PartialEq, serde::Deserialize, serde::Serialize)]
#[serde(default, deny_unknown_fields)]
pub struct TrialParams {
    /// Physics time step, seconds (default 1/240). Measured on the benchmark box: 1/240 s
    /// with 4 substeps and 1/120 s with 8 give the same penetration (0.45 mm) and hold jitter
    /// (2.6 mm/s) and cost within ~10 % of each other (21 vs 19 ms on-CPU), but the slip
    /// halves (0.45 vs 1.04 cm) and fast shakes move 1.6 mm per step instead of 3.2: we keep
    /// the finer step. 1/120 s with 4 substeps let the box turn 29° in the shake and dropped
    /// a top grasp; 1/60 s dropped everything.
    pub dt_s: f64,
    /// Solver substeps (rapier `num_solver_iterations`) per step (default 4).
    pub substeps: usize,
    /// rapier `length_unit`, metres (default 0.1: tabletop scale, pitfall 7 of the note).
    pub length_unit_m: f64,
    /// Contact natural frequency, Hz (default 120; rapier's 30 Hz is too soft, pitfall 1).
    pub contact_natural_frequency_hz: f64,
    /// Settle: the object counts as at rest below this point speed, m/s (default 0.01).
    pub settle_speed_m_s: f64,
    /// Settle: it must stay at rest this long, seconds (default 0.05).
    pub settle_window_s: f64,
    /// Settle: give up waiting after this long and go on, seconds (default 1.0).
    pub max_settle_time_s: f64,
    /// Pre-grasp distance back along `approach` from `position`, metres (default 0.05).
    pub pregrasp_distance_m: f64,
    /// Pre-grasp opening beyond `width` (total, both sides), metres (default 0.02);
    /// the opening is capped at the stroke.
    pub opening_margin_m: f64,
    /// Mean approach speed, m/s (default 0.1).
    pub approach_speed_m_s: f64,
    /// Closing speed of each finger, m/s (default 0.05; capped by the URDF `velocity`).
    pub closing_speed_m_s: f64,
    /// Grip force per finger, newtons (default 20; capped by the URDF `effort`).
    pub grip_force_n: f64,
    /// Close: give up after this long, seconds (default 1.0).
    pub max_close_time_s: f64,
    /// Close: the fingers count as stalled when the gap changes slower than this on average
    /// over the settle window while the squeeze is at its force limit, m/s (default 0.001).
    pub stall_speed_m_s: f64,
    /// Lift height, metres (default 0.10).
    pub lift_height_m: f64,
    /// Mean lift speed, m/s (default 0.2).
    pub lift_speed_m_s: f64,
    /// Hold time after the lift, seconds (default 2.0).
    pub hold_time_s: f64,
    /// Shake amplitude along each world axis, metres (default 0.03).
    pub shake_amplitude_m: f64,
    /// Shake amplitude about `approach`, radians (default 20° = 0.349).
    pub shake_angle_rad: f64,
    /// Shake frequency, Hz (default 2).
    pub shake_frequency_hz: f64,
    /// Shake duration, seconds (default 2.0).
    pub shake_time_s: f64,
    /// Success: least rise of the object's centre of mass, metres (default 0.08).
    pub min_rise_m: f64,
    /// Success: largest slip of the centre of mass relative to the palm, metres (default 0.02).
    pub max_slip_m: f64,
    /// Success: largest rotation relative to the palm, radians (default 20° = 0.349).
    pub max_slip_angle_rad: f64,
    /// Success: least finger gap as a fraction of the stroke (default 0.10).
    pub min_gap_fraction: f64,
    /// Friction of the finger pads (rubber), unitless (default 1.0). Contacts use the
    /// `Min` combine rule, so the object's own friction governs unless it is higher.
    pub finger_friction: f64,
    /// Friction of the table top, unitless (default 1.0; `Min` rule as above).
    pub table_friction: f64,
    /// Friction sweep: when set, fingers and object both get exactly this coefficient (rule
    /// `Min`), so the finger–object contact has exactly this friction (default `None`).
    pub friction_override: Option<f64>,
    /// Mass given to each finger body, kilograms, replacing the URDF's (default `Some(0.1)`:
    /// the soft-contact pitfall; also evens out the Franka hand's 0.015/0.15 kg typo).
    /// `None` keeps the URDF inertials.
    pub finger_mass_kg: Option<f64>,
}

impl Default for TrialParams {
    fn default() -> Self {
        TrialParams {
            dt_s: 1.0 / 240.0,
            substeps: 4,
            length_unit_m: 0.1,
            contact_natural_frequency_hz: 120.0,
            settle_speed_m_s: 0.01,
            settle_window_s: 0.05,
            max_settle_time_s: 1.0,
            pregrasp_distance_m: 0.05,
            opening_margin_m: 0.02,
            approach_speed_m_s: 0.1,
            closing_speed_m_s: 0.05,
            grip_force_n: 20.0,
            max_close_time_s: 1.0,
            stall_speed_m_s: 0.001,
            lift_height_m: 0.10,
            lift_speed_m_s: 0.2,
            hold_time_s: 2.0,
            shake_amplitude_m: 0.03,
            shake_angle_rad: 20f64.to_radians(),
            shake_frequency_hz: 2.0,
            shake_time_s: 2.0,
            min_rise_m: 0.08,
            max_slip_m: 0.02,
            max_slip_angle_rad: 20f64.to_radians(),
            min_gap_fraction: 0.10,
            finger_friction: 1.0,
            table_friction: 1.0,
            friction_override: None,
            finger_mass_kg: Some(0.1),
        }
    }
}

/// How a trial ended.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize, serde::Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum TrialStatus {
    /// Held through lift, hold and shake within the slip limits.
    Success,
    /// Not held at the end (lost a finger contact, fingers shut, or not lifted).
    Dropped,
    /// Held, but it moved in the hand beyond the slip limits.
    Slipped,
    /// The gripper collides with the table or the object at the pre-grasp pose.
    Unreachable,
    /// Refused before simulation (`no_grasp`, or wider than the stroke).
    Refused,
}

/// A phase of the trial protocol.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize, serde::Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Phase {
    /// The object settles on the table.
    Settle,
    /// The gripper moves in along `approach`.
    Approach,
    /// The fingers close.
    Close,
    /// The gripper lifts.
    Lift,
    /// The gripper holds still.
    Hold,
    /// The gripper shakes.
    Shake,
}

/// What a trial measured. Figures are `None` when the trial stopped before they exist.
#[derive(Debug, Clone, PartialEq, Serialize, serde::Deserialize)]
pub struct TrialOutcome {
    /// How it ended.
    pub status: TrialStatus,
    /// `status == success`.
    pub success: bool,
    /// Why it is not a success, in words (empty on success).
    pub reason: String,
    /// Slip of the object's centre of mass relative to the palm from the end of closing to
    /// the end of the shake, metres.
    pub slip_m: Option<f64>,
    /// Total rotation of the object relative to the palm over the same span, radians.
    pub slip_angle_rad: Option<f64>,
    /// That rotation as a scaled axis in the gripper frame (x = pad height, y = closing,
    /// z = approach), radians.
    pub slip_rotation_in_gripper_rad: Option<[f64; 3]>,
    /// Slip of the centre of mass from the end of closing to the end of the hold, metres.
    pub slip_after_hold_m: Option<f64>,
    /// Signed rotation about the closing axis (the twist part of that rotation), radians.
    pub rotation_about_closing_rad: Option<f64>,
    /// Deepest interpenetration of the object with anything (fingers, palm, table) over the
    /// whole trial, metres.
    pub max_penetration_m: Option<f64>,
    /// Deepest interpenetration between a finger and the object, metres.
    pub max_finger_penetration_m: Option<f64>,
    /// When the object fell: seconds from the start of the lift to the first step without
    /// any finger contact that lasted to the end (`None` if it was never touched after
    /// closing, or is still touched).
    pub fall_off_time_s: Option<f64>,
    /// The phase in which it fell.
    pub fall_off_phase: Option<Phase>,
    /// Rise of the object's centre of mass from rest to the end of the shake, metres.
    pub rise_m: Option<f64>,
    /// Time spent closing, seconds.
    pub close_time_s: Option<f64>,
    /// Finger gap at the end of closing, metres.
    pub closed_gap_m: Option<f64>,
    /// Finger gap at the end of the shake, metres.
    pub final_gap_m: Option<f64>,
    /// Whether each finger touches the object at the end of the shake.
    pub fingers_touching: [bool; 2],
    /// Normal force of each finger on the object, mean over the last 0.05 s of closing,
    /// newtons.
    pub grip_force_n: Option<[f64; 2]>,
    /// Normal force of each finger on the object, mean over the hold, newtons.
    pub hold_grip_force_n: Option<[f64; 2]>,
    /// RMS speed of the object relative to the palm during the hold, m/s (contact jitter).
    pub hold_jitter_m_s: Option<f64>,
    /// Whether the object came to rest before the settle time cap.
    pub settled: bool,
    /// Simulated time spent settling, seconds.
    pub settle_time_s: f64,
    /// Simulated time in total, seconds.
    pub simulated_time_s: f64,
    /// Physics steps simulated.
    pub steps: u64,
    /// Wall time of the whole trial, milliseconds (the only non-deterministic field).
    pub wall_ms: f64,
}

/// A trial that could not be run: bad input or a numerical failure. Outcomes (refused,
/// unreachable, dropped) are never errors.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum SimError {
    /// The grasp breaks the contract ([`Grasp::validate`]), or is not in the world frame.
    #[error(transparent)]
    InvalidGrasp(#[from] GraspError),
    /// The object model cannot be simulated.
    #[error("object `{object}`: {reason}")]
    InvalidObject {
        /// Object name.
        object: String,
        /// What is wrong.
        reason: String,
    },
    /// A trial parameter is out of range.
    #[error("trial parameter `{field}`: {reason}")]
    InvalidParams {
        /// The field.
        field: &'static str,
        /// What is wrong.
        reason: String,
    },
    /// A body state became NaN or infinite.
    #[error("non-finite state of the {body} at step {step} ({phase:?})")]
    NonFinite {
        /// Step number (0-based, counted from the first settle step).
        step: u64,
        /// Phase of the trial.
        phase: Phase,
        /// Which body.
        body: &'static str,
    },
    /// parry cannot test two shapes for intersection.
    #[error("unsupported shape pair in the pre-grasp check: {0}")]
    Unsupported(String),
}

/// Runs one trial of `grasp` (world frame, the contract's JSON) on `object` placed at
/// `world_from_body`, with `gripper`, following the protocol of the module docs.
///
/// # Errors
/// [`SimError`] for a malformed grasp, object or parameters, or a NaN in the simulation.
/// A grasp that fails is an `Ok` outcome.
pub fn run_trial(
    object: &ObjectModel,
    world_from_body: &Isometry3,
    grasp: &Grasp,
    gripper: &Gripper,
    params: &TrialParams,
) -> Result<TrialOutcome, SimError> {
    let start = Instant::now();
    validate_params(params)?;
    let mut out = TrialOutcome::empty();

    // 0. Refuse before simulating.
    if grasp.status == GraspStatus::NoGrasp {
        out.status = TrialStatus::Refused;
        out.reason = match grasp.failure {
            Some(f) => format!(
                "no_grasp ({})",
                serde_json::to_string(&f).unwrap_or_default()
            ),
            None => "no_grasp".to_string(),
        };
        out.wall_ms = ms_since(start);
        return Ok(out);
    }
    let g = GraspPose::try_from(grasp)?;
    if g.width >= gripper.max_opening_m {
        out.status = TrialStatus::Refused;
        out.reason = format!(
            "width {:.4} m needs an opening wider than the stroke {:.4} m",
            g.width, gripper.max_opening_m
        );
        out.wall_ms = ms_since(start);
        return Ok(out);
    }

    let mut sim = Sim::new(object, world_from_body, params)?;

    // 1. Settle.
    let settle_radius = object
        .convex_parts
        .iter()
        .flatten()
        .map(|p| p.coords.norm())
        .fold(0.0, f64::max);
    let window = steps_for(params.settle_window_s, params.dt_s).max(1);
    let cap = steps_for(params.max_settle_time_s, params.dt_s).max(1);
    let mut calm = 0u64;
    out.settled = false;
    for _ in 0..cap {
        sim.step(Phase::Settle)?;
        let b = &sim.world.bodies[sim.object];
        let speed = b.linvel().length() as f64 + b.angvel().length() as f64 * settle_radius;
        calm = if speed < params.settle_speed_m_s {
            calm + 1
        } else {
            0
        };
        if calm >= window {
            out.settled = true;
            break;
        }
    }
    out.settle_time_s = sim.time_s;
    let rest_com_z = sim.world.bodies[sim.object].center_of_mass().z as f64;

    // 2. Pre-grasp pose.
    let opening = (g.width + params.opening_margin_m).min(gripper.max_opening_m);
    let world_from_palm_grasp = g.world_from_palm(gripper);
    let approach = g.approach;
    let world_from_palm_pre = Isometry3::from_parts(
        (-approach * params.pregrasp_distance_m).into(),
        Default::default(),
    ) * world_from_palm_grasp;
    let hand = sim.insert_gripper(gripper, &world_from_palm_pre, opening / 2.0, params);
    if let Some(what) = sim.pregrasp_collision(&hand)? {
        out.status = TrialStatus::Unreachable;
        out.reason = format!("at the pre-grasp pose the gripper touches the {what}");
        out.steps = sim.steps;
        out.simulated_time_s = sim.time_s;
        out.wall_ms = ms_since(start);
        return Ok(out);
    }

    // 3. Approach.
    let n = steps_for(
        params.pregrasp_distance_m / params.approach_speed_m_s,
        params.dt_s,
    )
    .max(1);
    for i in 1..=n {
        let s = smoothstep(i as f64 / n as f64);
        let target = Isometry3::from_parts(
            (-approach * params.pregrasp_distance_m * (1.0 - s)).into(),
            Default::default(),
        ) * world_from_palm_grasp;
        sim.drive_mocap(&hand, &target);
        sim.step(Phase::Approach)?;
        sim.observe(&hand);
    }

    // 4. Close.
    let force = params.grip_force_n.min(min_effort(gripper));
    let speed = params.closing_speed_m_s.min(
        gripper.fingers[0]
            .velocity_m_s
            .min(gripper.fingers[1].velocity_m_s),
    );
    let mut grip = Grip {
        target_q: opening / 2.0,
        squeeze: Some((speed, force)),
        stiffness: GRIP_STIFFNESS_N_M,
        damping: GRIP_DAMPING_N_S_M,
        max_force: 10.0 * force,
        at_force_limit: false,
    };
    let min_close = window;
    let cap = steps_for(params.max_close_time_s, params.dt_s).max(1);
    let mut gaps: std::collections::VecDeque<f64> = Default::default();
    let close_start = sim.time_s;
    let mut recent: std::collections::VecDeque<[f64; 2]> = Default::default();
    for i in 0..cap {
        sim.squeeze(&hand, &mut grip);
        sim.step(Phase::Close)?;
        sim.observe(&hand);
        recent.push_back(sim.finger_forces(&hand));
        if recent.len() as u64 > window {
            recent.pop_front();
        }
        // Stalled: the squeeze is at its force limit and the gap changed less than
        // `stall_speed_m_s` on average over the last window (robust to contact jitter).
        let gap = sim.gap(&hand);
        gaps.push_back(gap);
        if gaps.len() as u64 > window + 1 {
            gaps.pop_front();
        }
        let shut = gap < 1e-4;
        let still = gaps.len() as u64 == window + 1
            && (gaps[0] - gap).abs() < params.stall_speed_m_s * window as f64 * params.dt_s;
        if shut || (i >= min_close && still && grip.at_force_limit) {
            break;
        }
    }
    let close_palm_from_body = sim.palm_from_body(&hand);
    let close_com_in_palm = sim.com_in_palm(&hand);
    out.closed_gap_m = Some(sim.gap(&hand));
    out.close_time_s = Some(sim.time_s - close_start);
    out.grip_force_n = Some(mean_forces(recent.iter()));
    let held_after_close = {
        let t = sim.touching(&hand);
        t[0] || t[1]
    };

    // 5. Lift, hold, shake.
    let lift_start_time = sim.time_s;
    let n = steps_for(params.lift_height_m / params.lift_speed_m_s, params.dt_s).max(1);
    let lift = |s: f64| {
        Isometry3::from_parts(
            Vector3::new(0.0, 0.0, params.lift_height_m * s).into(),
            Default::default(),
        ) * world_from_palm_grasp
    };
    let mut lost_at: Option<(f64, Phase)> = None;
    let track = |sim: &Sim, phase: Phase, lost_at: &mut Option<(f64, Phase)>| {
        let t = sim.touching(&hand);
        if t[0] || t[1] {
            *lost_at = None;
        } else if lost_at.is_none() {
            *lost_at = Some((sim.time_s - lift_start_time, phase));
        }
    };
    for i in 1..=n {
        sim.drive_mocap(&hand, &lift(smoothstep(i as f64 / n as f64)));
        sim.squeeze(&hand, &mut grip);
        sim.step(Phase::Lift)?;
        sim.observe(&hand);
        track(&sim, Phase::Lift, &mut lost_at);
    }
    let lifted = lift(1.0);
    let n = steps_for(params.hold_time_s, params.dt_s);
    let mut jitter_sq = 0.0;
    let mut hold_forces = Vec::with_capacity(n as usize);
    for _ in 0..n {
        sim.drive_mocap(&hand, &lifted);
        sim.squeeze(&hand, &mut grip);
        sim.step(Phase::Hold)?;
        sim.observe(&hand);
        track(&sim, Phase::Hold, &mut lost_at);
        jitter_sq += sim.relative_speed(&hand).powi(2);
        hold_forces.push(sim.finger_forces(&hand));
    }
    out.slip_after_hold_m = Some((sim.com_in_palm(&hand) - close_com_in_palm).norm());
    if n > 0 {
        out.hold_grip_force_n = Some(mean_forces(hold_forces.iter()));
        out.hold_jitter_m_s = Some((jitter_sq / n as f64).sqrt());
    }
    let n = steps_for(params.shake_time_s, params.dt_s);
    let omega = 2.0 * PI * params.shake_frequency_hz;
    let ramp_s = 0.25 / params.shake_frequency_hz;
    let tcp_lifted = lifted * Point3::from(Vector3::from(gripper.tcp_in_palm));
    for i in 1..=n {
        let t = i as f64 * params.dt_s;
        let env = smoothstep((t / ramp_s).min(1.0))
            * smoothstep(((params.shake_time_s - t) / ramp_s).clamp(0.0, 1.0));
        let a = params.shake_amplitude_m * env;
        let offset = Vector3::new(
            a * (omega * t).sin(),
            a * (omega * t + 2.0 * PI / 3.0).sin(),
            a * (omega * t + 4.0 * PI / 3.0).sin(),
        );
        let angle = params.shake_angle_rad * env * (omega * t).sin();
        let turn = UnitQuaternion::from_scaled_axis(approach * angle);
        // Turn about the approach axis through the lifted TCP, then translate.
        let about_tcp = Isometry3::from_parts((tcp_lifted.coords + offset).into(), turn)
            * Isometry3::from_parts((-tcp_lifted.coords).into(), Default::default());
        sim.drive_mocap(&hand, &(about_tcp * lifted));
        sim.squeeze(&hand, &mut grip);
        sim.step(Phase::Shake)?;
        sim.observe(&hand);
        track(&sim, Phase::Shake, &mut lost_at);
    }

    // 6. Judge.
    let touching = sim.touching(&hand);
    let gap = sim.gap(&hand);
    let rise = sim.world.bodies[sim.object].center_of_mass().z as f64 - rest_com_z;
    let end_palm_from_body = sim.palm_from_body(&hand);
    let slip = (sim.com_in_palm(&hand) - close_com_in_palm).norm();
    // Rotation of the body relative to the palm, expressed in the palm frame.
    let delta = end_palm_from_body.rotation * close_palm_from_body.rotation.inverse();
    let slip_angle = delta.angle();
    let closing_in_palm = Vector3::from(gripper.closing_in_palm);
    let twist = {
        let q = delta.quaternion();
        let along = q.imag().dot(&closing_in_palm);
        let mut a = 2.0 * along.atan2(q.w);
        if a > PI {
            a -= 2.0 * PI;
        } else if a < -PI {
            a += 2.0 * PI;
        }
        a
    };
    let a_p = Vector3::from(gripper.approach_in_palm);
    let axis = delta.scaled_axis();
    out.slip_rotation_in_gripper_rad = Some([
        axis.dot(&closing_in_palm.cross(&a_p)),
        axis.dot(&closing_in_palm),
        axis.dot(&a_p),
    ]);
    out.fingers_touching = touching;
    out.final_gap_m = Some(gap);
    out.rise_m = Some(rise);
    out.slip_m = Some(slip);
    out.slip_angle_rad = Some(slip_angle);
    out.rotation_about_closing_rad = Some(twist);
    out.max_penetration_m = Some(sim.max_penetration_m);
    out.max_finger_penetration_m = Some(sim.max_finger_penetration_m);

    let mut why = Vec::new();
    if !(touching[0] && touching[1]) {
        why.push(format!("fingers touching {touching:?}"));
    }
    if gap <= params.min_gap_fraction * gripper.max_opening_m {
        why.push(format!("finger gap {gap:.4} m"));
    }
    if rise < params.min_rise_m {
        why.push(format!("rose {rise:.4} m"));
    }
    if why.is_empty() {
        let mut slips = Vec::new();
        if slip >= params.max_slip_m {
            slips.push(format!("slip {slip:.4} m"));
        }
        if slip_angle >= params.max_slip_angle_rad {
            slips.push(format!("turned {:.1}°", slip_angle.to_degrees()));
        }
        if slips.is_empty() {
            out.status = TrialStatus::Success;
            out.success = true;
        } else {
            out.status = TrialStatus::Slipped;
            out.reason = slips.join(", ");
        }
    } else {
        out.status = TrialStatus::Dropped;
        out.reason = why.join(", ");
        if held_after_close
            && !(touching[0] || touching[1])
            && let Some((t, phase)) = lost_at
        {
            out.fall_off_time_s = Some(t);
            out.fall_off_phase = Some(phase);
        }
    }
    out.steps = sim.steps;
    out.simulated_time_s = sim.time_s;
    out.wall_ms = ms_since(start);
    Ok(out)
}

impl TrialOutcome {
    fn empty() -> TrialOutcome {
        TrialOutcome {
            status: TrialStatus::Refused,
            success: false,
            reason: String::new(),
            slip_m: None,
            slip_angle_rad: None,
            rotation_about_closing_rad: None,
            slip_rotation_in_gripper_rad: None,
            slip_after_hold_m: None,
            max_penetration_m: None,
            max_finger_penetration_m: None,
            fall_off_time_s: None,
            fall_off_phase: None,
            rise_m: None,
            close_time_s: None,
            closed_gap_m: None,
            final_gap_m: None,
            fingers_touching: [false, false],
            grip_force_n: None,
            hold_grip_force_n: None,
            hold_jitter_m_s: None,
            settled: false,
            settle_time_s: 0.0,
            simulated_time_s: 0.0,
            steps: 0,
            wall_ms: 0.0,
        }
    }
}

fn validate_params(p: &TrialParams) -> Result<(), SimError> {
    let positive = [
        ("dt_s", p.dt_s),
        ("length_unit_m", p.length_unit_m),
        (
            "contact_natural_frequency_hz",
            p.contact_natural_frequency_hz,
        ),
        ("approach_speed_m_s", p.approach_speed_m_s),
        ("closing_speed_m_s", p.closing_speed_m_s),
        ("grip_force_n", p.grip_force_n),
        ("lift_speed_m_s", p.lift_speed_m_s),
        ("shake_frequency_hz", p.shake_frequency_hz),
    ];
    for (field, v) in positive {
        if !(v.is_finite() && v > 0.0) {
            return Err(SimError::InvalidParams {
                field,
                reason: format!("must be positive, got {v}"),
            });
        }
    }
    let non_negative = [
        ("settle_window_s", p.settle_window_s),
        ("max_settle_time_s", p.max_settle_time_s),
        ("pregrasp_distance_m", p.pregrasp_distance_m),
        ("opening_margin_m", p.opening_margin_m),
        ("max_close_time_s", p.max_close_time_s),
        ("lift_height_m", p.lift_height_m),
        ("hold_time_s", p.hold_time_s),
        ("shake_time_s", p.shake_time_s),
        ("shake_amplitude_m", p.shake_amplitude_m),
        ("shake_angle_rad", p.shake_angle_rad),
        ("finger_friction", p.finger_friction),
        ("table_friction", p.table_friction),
        ("friction_override", p.friction_override.unwrap_or(0.0)),
        ("finger_mass_kg", p.finger_mass_kg.unwrap_or(0.0)),
    ];
    for (field, v) in non_negative {
        if !(v.is_finite() && v >= 0.0) {
            return Err(SimError::InvalidParams {
                field,
                reason: format!("must be finite and ≥ 0, got {v}"),
            });
        }
    }
    if p.substeps == 0 {
        return Err(SimError::InvalidParams {
            field: "substeps",
            reason: "must be at least 1".into(),
        });
    }
    if p.finger_mass_kg == Some(0.0) {
        return Err(SimError::InvalidParams {
            field: "finger_mass_kg",
            reason: "must be positive".into(),
        });
    }
    Ok(())
}

/// Mean of per-step finger forces (zero when there are none).
fn mean_forces<'a>(forces: impl Iterator<Item = &'a [f64; 2]>) -> [f64; 2] {
    let (mut sum, mut n) = ([0.0; 2], 0usize);
    for f in forces {
        sum[0] += f[0];
        sum[1] += f[1];
        n += 1;
    }
    if n == 0 {
        sum
    } else {
        [sum[0] / n as f64, sum[1] / n as f64]
    }
}

fn ms_since(start: Instant) -> f64 {
    start.elapsed().as_secs_f64() * 1e3
}

/// Steps covering `time_s` (rounded to the nearest step).
fn steps_for(time_s: f64, dt_s: f64) -> u64 {
    (time_s / dt_s).round().max(0.0) as u64
}

/// 3s² − 2s³: 0 → 1 with zero speed at both ends.
fn smoothstep(s: f64) -> f64 {
    let s = s.clamp(0.0, 1.0);
    s * s * (3.0 - 2.0 * s)
}

fn min_effort(g: &Gripper) -> f64 {
    let e = g.fingers[0].effort_n.min(g.fingers[1].effort_n);
    // URDF effort 0 means "unspecified" in many files: no cap then.
    if e > 0.0 { e } else { f64::INFINITY }
}

/// The pose fields of a contract grasp, validated, in the world frame: what physics executes.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct GraspPose {
    /// Grasp centre, metres.
    pub position: Vector3,
    /// Unit direction the palm travels along.
    pub approach: Vector3,
    /// Unit direction the fingers close along, exactly orthogonal to `approach`.
    pub closing: Vector3,
    /// Distance between the contact sides, metres.
    pub width: f64,
}

impl TryFrom<&Grasp> for GraspPose {
    type Error = GraspError;

    /// The pose of an `ok` grasp that passes [`Grasp::validate`] and is in the world frame;
    /// `closing` is then made exactly orthogonal to `approach` (the contract allows 1e-3).
    fn try_from(g: &Grasp) -> Result<GraspPose, GraspError> {
        g.validate()?;
        let bad = |field: &'static str, reason: &str| GraspError {
            field,
            reason: reason.to_owned(),
        };
        if g.frame != GraspFrame::World {
            return Err(bad("frame", "physics executes world-frame grasps only"));
        }
        let pose = (g.position, g.approach, g.closing, g.width);
        let (Some(position), Some(approach), Some(closing), Some(width)) = pose else {
            return Err(bad("status", "a `no_grasp` has no pose to execute"));
        };
        let approach = Vector3::from(approach).normalize();
        let closing = Vector3::from(closing);
        let closing = (closing - approach * approach.dot(&closing)).normalize();
        Ok(GraspPose {
            position: Vector3::from(position),
            approach,
            closing,
            width,
        })
    }
}

impl GraspPose {
    /// `world_from_palm` with the TCP at `position`, gripper approach/closing on the grasp's.
    fn world_from_palm(&self, gripper: &Gripper) -> Isometry3 {
        let a_p = Vector3::from(gripper.approach_in_palm);
        let c_p = Vector3::from(gripper.closing_in_palm);
        let palm_basis = nalgebra::Matrix3::from_columns(&[c_p.cross(&a_p), c_p, a_p]);
        let world_basis = nalgebra::Matrix3::from_columns(&[
            self.closing.cross(&self.approach),
            self.closing,
            self.approach,
        ]);
        let rot = nalgebra::Rotation3::from_matrix_unchecked(world_basis * palm_basis.transpose());
        let rot = UnitQuaternion::from_rotation_matrix(&rot);
        let tcp = Vector3::from(gripper.tcp_in_palm);
        Isometry3::from_parts((self.position - rot * tcp).into(), rot)
    }
}

fn to_pose(iso: &Isometry3) -> Pose {
    let t = iso.translation.vector;
    let q = iso.rotation.quaternion();
    Pose::from_parts(
        Vector::new(t.x as f32, t.y as f32, t.z as f32),
        Rotation::from_xyzw(q.i as f32, q.j as f32, q.k as f32, q.w as f32).normalize(),
    )
}

fn from_pose(p: &Pose) -> Isometry3 {
    let t = p.translation;
    let q = p.rotation;
    Isometry3::from_parts(
        Vector3::new(t.x as f64, t.y as f64, t.z as f64).into(),
        UnitQuaternion::from_quaternion(nalgebra::Quaternion::new(
            q.w as f64, q.x as f64, q.y as f64, q.z as f64,
        )),
    )
}

fn to_vec(v: Vector) -> Vector3 {
    Vector3::new(v.x as f64, v.y as f64, v.z as f64)
}

/// The gripper's handles in one world.
struct Hand {
    mocap: RigidBodyHandle,
    palm: RigidBodyHandle,
    fingers: [RigidBodyHandle; 2],
    joints: [ImpulseJointHandle; 2],
    /// Colliders of each finger.
    finger_colliders: [Vec<ColliderHandle>; 2],
    /// Every gripper collider (palm and fingers).
    colliders: Vec<ColliderHandle>,
    /// Opening axis of each finger, palm frame.
    axes_in_palm: [Vector3; 2],
    /// Position of each finger's link origin at q = 0, palm frame.
    finger_origin_in_palm: [Vector3; 2],
    dt_s: f64,
}

/// The emulated single-actuator parallel jaw (URDF `<mimic>`): both fingers track one
/// target coordinate `target_q` with stiff force-based position motors, and the target is
/// lowered at the closing speed but never below `q_mean − force / stiffness`, so that the
/// mean squeeze of the two fingers is at most `force` newtons while a load pushing both
/// fingers sideways is carried by the stiff motors (like the real gear), not by the squeeze.
struct Grip {
    /// Common joint target, metres.
    target_q: f64,
    /// `Some((speed m/s, squeeze N))` while closing/holding an object; `None` = hold open.
    squeeze: Option<(f64, f64)>,
    /// Motor stiffness, N/m.
    stiffness: f64,
    /// Motor damping, N·s/m.
    damping: f64,
    /// Motor force cap per finger, N (the gear's strength, not the squeeze).
    max_force: f64,
    /// Whether the target sits at the squeeze-force floor (the fingers push with F).
    at_force_limit: bool,
}

/// Stiffness of the emulated gear, N/m: a 1.4 N sideways load shifts the fingers 0.07 mm.
const GRIP_STIFFNESS_N_M: f64 = 5.0e3;
/// Damping of the finger motors, N·s/m (about critical for 0.1 kg fingers).
const GRIP_DAMPING_N_S_M: f64 = 40.0;

struct Sim {
    world: PhysicsWorld,
    table_collider: ColliderHandle,
    object: RigidBodyHandle,
    object_colliders: Vec<ColliderHandle>,
    steps: u64,
    time_s: f64,
    max_penetration_m: f64,
    max_finger_penetration_m: f64,
    extra_bodies: Vec<(RigidBodyHandle, &'static str)>,
}

// Per-finger loops index several parallel arrays (fingers, axes, origins) at once.
#[allow(clippy::needless_range_loop)]
impl Sim {
    fn new(
        object: &ObjectModel,
        world_from_body: &Isometry3,
        p: &TrialParams,
    ) -> Result<Sim, SimError> {
        let bad = |reason: String| SimError::InvalidObject {
            object: object.name.clone(),
            reason,
        };
        if object.convex_parts.is_empty() {
            return Err(bad("no convex parts".into()));
        }
        if !(object.mass_kg.is_finite() && object.mass_kg > 0.0) {
            return Err(bad(format!(
                "mass_kg must be positive, got {}",
                object.mass_kg
            )));
        }
        let friction = p.friction_override.unwrap_or(object.friction);
        if !(friction.is_finite() && friction >= 0.0) {
            return Err(bad(format!(
                "friction must be finite and ≥ 0, got {friction}"
            )));
        }
        let mut world = PhysicsWorld::new();
        world.gravity = Vector::new(0.0, 0.0, -9.81);
        let ip = &mut world.integration_parameters;
        ip.dt = p.dt_s as f32;
        ip.num_solver_iterations = p.substeps;
        ip.length_unit = p.length_unit_m as f32;
        ip.contact_softness.natural_frequency = p.contact_natural_frequency_hz as f32;

        // Table: top at z = 0.
        let (_, table_collider) = world.insert(
            RigidBodyBuilder::fixed().translation(Vector::new(0.0, 0.0, -0.05)),
            ColliderBuilder::cuboid(1.0, 1.0, 0.05)
                .friction(p.table_friction as f32)
                .friction_combine_rule(CoefficientCombineRule::Min),
        );

        // Object: one body, one convex hull per part, mass split by volume.
        let mut shapes = Vec::with_capacity(object.convex_parts.len());
        for (i, part) in object.convex_parts.iter().enumerate() {
            let pts: Vec<Vector> = part
                .iter()
                .map(|q| Vector::new(q.x as f32, q.y as f32, q.z as f32))
                .collect();
            if pts.iter().any(|v| !v.is_finite()) {
                return Err(bad(format!("convex part {i} has a non-finite point")));
            }
            let shape = SharedShape::convex_hull(&pts).ok_or_else(|| {
                bad(format!(
                    "convex part {i} ({} points) is degenerate",
                    pts.len()
                ))
            })?;
            let volume = shape.mass_properties(1.0).mass();
            if volume.is_nan() || volume <= 0.0 {
                return Err(bad(format!("convex part {i} has no volume")));
            }
            shapes.push((shape, volume));
        }
        let total_volume: f32 = shapes.iter().map(|(_, v)| *v).sum();
        let density = object.mass_kg as f32 / total_volume;
        let body = RigidBodyBuilder::dynamic()
            .pose(to_pose(world_from_body))
            .can_sleep(false)
            .build();
        let object_h = world.bodies.insert(body);
        let mut object_colliders = Vec::new();
        for (shape, _) in shapes {
            let c = ColliderBuilder::new(shape)
                .density(density)
                .friction(friction as f32)
                .friction_combine_rule(CoefficientCombineRule::Min);
            object_colliders.push(world.insert_collider(c, Some(object_h)));
        }
        Ok(Sim {
            world,
            table_collider,
            object: object_h,
            object_colliders,
            steps: 0,
            time_s: 0.0,
            max_penetration_m: 0.0,
            max_finger_penetration_m: 0.0,
            extra_bodies: Vec::new(),
        })
    }

    /// One physics step, then the NaN check of every body state (ours, and rapier's
    /// quarantine report).
    fn step(&mut self, phase: Phase) -> Result<(), SimError> {
        self.world.step();
        // rapier 0.36 neutralises a non-finite body itself (resets and disables it, the
        // "quarantine"): that is a NaN for us too.
        let q = self.world.quarantine();
        if let Some(&h) = q.bodies().first() {
            let body = if h == self.object {
                "object"
            } else {
                self.extra_bodies
                    .iter()
                    .find(|(b, _)| *b == h)
                    .map_or("table", |(_, name)| *name)
            };
            return Err(SimError::NonFinite {
                step: self.steps,
                phase,
                body,
            });
        }
        if !q.colliders().is_empty() {
            return Err(SimError::NonFinite {
                step: self.steps,
                phase,
                body: "collider",
            });
        }
        let check = |b: &RigidBody| {
            b.position().translation.is_finite()
                && b.position().rotation.is_finite()
                && b.linvel().is_finite()
                && b.angvel().is_finite()
        };
        if !check(&self.world.bodies[self.object]) {
            return Err(SimError::NonFinite {
                step: self.steps,
                phase,
                body: "object",
            });
        }
        for &(h, name) in &self.extra_bodies {
            if !check(&self.world.bodies[h]) {
                return Err(SimError::NonFinite {
                    step: self.steps,
                    phase,
                    body: name,
                });
            }
        }
        self.steps += 1;
        self.time_s = self.steps as f64 * self.world.integration_parameters.dt as f64;
        Ok(())
    }

    fn insert_gripper(
        &mut self,
        gripper: &Gripper,
        world_from_palm: &Isometry3,
        q_open: f64,
        p: &TrialParams,
    ) -> Hand {
        let mut robot = gripper.robot.clone();
        let robot_from_palm = from_pose(robot.links[gripper.palm_index].body.position());
        let palm_from_robot = robot_from_palm.inverse();
        let finger_ids = [gripper.fingers[0].link_index, gripper.fingers[1].link_index];
        let axes_in_palm = [
            Vector3::from(gripper.fingers[0].axis_in_palm),
            Vector3::from(gripper.fingers[1].axis_in_palm),
        ];
        let mut finger_origin_in_palm = [Vector3::zeros(); 2];
        for (li, link) in robot.links.iter_mut().enumerate() {
            let palm_from_link0 = palm_from_robot * from_pose(link.body.position());
            let world_from_link = match finger_ids.iter().position(|&f| f == li) {
                Some(k) => {
                    finger_origin_in_palm[k] = palm_from_link0.translation.vector;
                    world_from_palm
                        * Isometry3::from_parts(
                            (axes_in_palm[k] * q_open).into(),
                            Default::default(),
                        )
                        * palm_from_link0
                }
                None => world_from_palm * palm_from_link0,
            };
            link.body.set_position(to_pose(&world_from_link), false);
            link.body.set_gravity_scale(0.0, false);
            *link.body.activation_mut() = RigidBodyActivation::cannot_sleep();
            if let (Some(k), Some(m)) = (finger_ids.iter().position(|&f| f == li), p.finger_mass_kg)
            {
                let urdf_mass = gripper.fingers[k].mass_kg;
                let inertial = link.body.mass_properties().local_mprops;
                let scale = if urdf_mass > 0.0 {
                    (m / urdf_mass) as f32
                } else {
                    1.0
                };
                let inertia = inertial.reconstruct_inertia_matrix() * scale;
                let props =
                    MassProperties::with_inertia_matrix(inertial.local_com, m as f32, inertia);
                link.body.set_additional_mass_properties(props, false);
            }
        }
        let handles = robot.insert_using_impulse_joints(
            &mut self.world.bodies,
            &mut self.world.colliders,
            &mut self.world.impulse_joints,
        );
        let palm = handles.links[gripper.palm_index].body;
        let fingers = [
            handles.links[finger_ids[0]].body,
            handles.links[finger_ids[1]].body,
        ];
        let joints = [
            handles.joints[gripper.fingers[0].joint_index].joint,
            handles.joints[gripper.fingers[1].joint_index].joint,
        ];
        let finger_friction = p.friction_override.unwrap_or(p.finger_friction) as f32;
        let mut colliders = Vec::new();
        let mut finger_colliders = [Vec::new(), Vec::new()];
        for (li, link) in handles.links.iter().enumerate() {
            for c in &link.colliders {
                colliders.push(c.handle);
                if let Some(k) = finger_ids.iter().position(|&f| f == li) {
                    finger_colliders[k].push(c.handle);
                }
                let col = &mut self.world.colliders[c.handle];
                col.set_friction(finger_friction);
                col.set_friction_combine_rule(CoefficientCombineRule::Min);
            }
        }
        let mocap = self.world.bodies.insert(
            RigidBodyBuilder::kinematic_position_based()
                .pose(to_pose(world_from_palm))
                .build(),
        );
        self.world.insert_impulse_joint(
            mocap,
            palm,
            FixedJointBuilder::new().contacts_enabled(false),
        );
        self.extra_bodies.push((palm, "palm"));
        self.extra_bodies.push((fingers[0], "leader finger"));
        self.extra_bodies.push((fingers[1], "follower finger"));
        self.extra_bodies.push((mocap, "mocap"));
        let hand = Hand {
            mocap,
            palm,
            fingers,
            joints,
            finger_colliders,
            colliders,
            axes_in_palm,
            finger_origin_in_palm,
            dt_s: p.dt_s,
        };
        let hold = Grip {
            target_q: q_open,
            squeeze: None,
            stiffness: GRIP_STIFFNESS_N_M,
            damping: GRIP_DAMPING_N_S_M,
            max_force: 10.0 * p.grip_force_n.min(min_effort(gripper)),
            at_force_limit: false,
        };
        self.drive_fingers(&hand, &hold);
        hand
    }

    /// What the gripper touches at its current pose: `Some("table")`, `Some("object")`, or
    /// `None`. Exact shape intersection tests, nothing is stepped.
    fn pregrasp_collision(&self, hand: &Hand) -> Result<Option<&'static str>, SimError> {
        let pose_of = |h: ColliderHandle| -> Pose {
            let c = &self.world.colliders[h];
            match (c.parent(), c.position_wrt_parent()) {
                (Some(b), Some(rel)) => *self.world.bodies[b].position() * *rel,
                _ => *c.position(),
            }
        };
        let mut others: Vec<(ColliderHandle, &'static str)> = vec![(self.table_collider, "table")];
        others.extend(self.object_colliders.iter().map(|&h| (h, "object")));
        for &g in &hand.colliders {
            let (pg, sg) = (pose_of(g), self.world.colliders[g].shape());
            for &(o, what) in &others {
                let hit = intersection_test(&pg, sg, &pose_of(o), self.world.colliders[o].shape())
                    .map_err(|e| SimError::Unsupported(format!("{e:?}")))?;
                if hit.intersecting {
                    return Ok(Some(what));
                }
            }
        }
        Ok(None)
    }

    /// Updates the grip target (see [`Grip`]) and sets both finger motors to it.
    fn drive_fingers(&mut self, hand: &Hand, grip: &Grip) {
        for &jh in &hand.joints {
            let j = self
                .world
                .impulse_joints
                .get_mut(jh, true)
                .expect("finger joint inserted with the gripper");
            let data = &mut j.data;
            data.set_motor_model(JointAxis::LinX, MotorModel::ForceBased);
            data.set_motor_position(
                JointAxis::LinX,
                grip.target_q as f32,
                grip.stiffness as f32,
                grip.damping as f32,
            );
            data.set_motor_max_force(JointAxis::LinX, grip.max_force as f32);
        }
    }

    /// One control tick of the grip: lower the target toward the force limit, then drive.
    fn squeeze(&mut self, hand: &Hand, grip: &mut Grip) {
        if let Some((speed, force)) = grip.squeeze {
            let q = self.finger_q(hand);
            let q_mean = 0.5 * (q[0] + q[1]);
            let floor = q_mean - force / grip.stiffness;
            let next = grip.target_q - speed * hand.dt_s;
            grip.at_force_limit = next <= floor;
            grip.target_q = next.max(floor);
        }
        self.drive_fingers(hand, grip);
    }

    fn drive_mocap(&mut self, hand: &Hand, world_from_palm: &Isometry3) {
        self.world.bodies[hand.mocap].set_next_kinematic_position(to_pose(world_from_palm));
    }

    fn world_from_palm(&self, hand: &Hand) -> Isometry3 {
        from_pose(self.world.bodies[hand.palm].position())
    }

    /// Joint coordinates of the two fingers, metres (0 = closed).
    fn finger_q(&self, hand: &Hand) -> [f64; 2] {
        let palm_from_world = self.world_from_palm(hand).inverse();
        let mut q = [0.0; 2];
        for k in 0..2 {
            let p = palm_from_world * from_pose(self.world.bodies[hand.fingers[k]].position());
            q[k] =
                (p.translation.vector - hand.finger_origin_in_palm[k]).dot(&hand.axes_in_palm[k]);
        }
        q
    }

    /// Gap between the pads, metres.
    fn gap(&self, hand: &Hand) -> f64 {
        let q = self.finger_q(hand);
        (q[0] + q[1]).max(0.0)
    }

    fn palm_from_body(&self, hand: &Hand) -> Isometry3 {
        self.world_from_palm(hand).inverse() * from_pose(self.world.bodies[self.object].position())
    }

    fn com_in_palm(&self, hand: &Hand) -> Vector3 {
        let com = to_vec(self.world.bodies[self.object].center_of_mass());
        (self.world_from_palm(hand).inverse() * Point3::from(com)).coords
    }

    /// Speed of the object's centre of mass relative to the palm, m/s.
    fn relative_speed(&self, hand: &Hand) -> f64 {
        let obj = &self.world.bodies[self.object];
        let palm = &self.world.bodies[hand.palm];
        to_vec(obj.linvel() - palm.velocity_at_point(obj.center_of_mass())).norm()
    }

    /// Whether each finger is in active contact with the object.
    fn touching(&self, hand: &Hand) -> [bool; 2] {
        let mut t = [false; 2];
        for &oc in &self.object_colliders {
            for pair in self.world.narrow_phase.contact_pairs_with(oc) {
                if !pair.has_any_active_contact() {
                    continue;
                }
                let other = if pair.collider1 == oc {
                    pair.collider2
                } else {
                    pair.collider1
                };
                for k in 0..2 {
                    if hand.finger_colliders[k].contains(&other) {
                        t[k] = true;
                    }
                }
            }
        }
        t
    }

    /// Normal force of each finger on the object over the last step, newtons.
    fn finger_forces(&self, hand: &Hand) -> [f64; 2] {
        let mut f = [0.0; 2];
        for &oc in &self.object_colliders {
            for pair in self.world.narrow_phase.contact_pairs_with(oc) {
                let other = if pair.collider1 == oc {
                    pair.collider2
                } else {
                    pair.collider1
                };
                for k in 0..2 {
                    if hand.finger_colliders[k].contains(&other) {
                        f[k] += pair.total_impulse_magnitude() as f64 / hand.dt_s;
                    }
                }
            }
        }
        f
    }

    /// Records the deepest penetration of this step.
    fn observe(&mut self, hand: &Hand) {
        for &oc in &self.object_colliders {
            for pair in self.world.narrow_phase.contact_pairs_with(oc) {
                let other = if pair.collider1 == oc {
                    pair.collider2
                } else {
                    pair.collider1
                };
                let is_finger = hand.finger_colliders.iter().any(|f| f.contains(&other));
                for m in pair.manifolds() {
                    for pt in &m.points {
                        let depth = -(pt.dist as f64);
                        if depth > self.max_penetration_m {
                            self.max_penetration_m = depth;
                        }
                        if is_finger && depth > self.max_finger_penetration_m {
                            self.max_finger_penetration_m = depth;
                        }
                    }
                }
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn smoothstep_ends_and_steps() {
        assert_eq!(smoothstep(0.0), 0.0);
        assert_eq!(smoothstep(1.0), 1.0);
        assert!((smoothstep(0.5) - 0.5).abs() < 1e-12);
        assert_eq!(steps_for(0.5, 1.0 / 240.0), 120);
    }

    #[test]
    fn a_nan_state_is_an_error_naming_the_step() {
        let object = crate::sim::fixtures::box_object([0.06, 0.06, 0.12], 0.3, 0.8);
        let params = TrialParams::default();
        let mut sim = Sim::new(&object, &Isometry3::identity(), &params).expect("valid object");
        for _ in 0..3 {
            sim.step(Phase::Settle).expect("finite while untouched");
        }
        sim.world.bodies[sim.object].set_linvel(Vector::new(f32::NAN, 0.0, 0.0), true);
        match sim.step(Phase::Settle) {
            Err(SimError::NonFinite { step, phase, body }) => {
                assert_eq!((step, phase, body), (3, Phase::Settle, "object"));
            }
            other => panic!("expected NonFinite, got {other:?}"),
        }
    }

    #[test]
    fn bad_inputs_are_errors_not_outcomes() {
        let gripper = Gripper::from_urdf(Gripper::default_urdf_path()).expect("loads");
        let object = crate::sim::fixtures::box_object([0.06, 0.06, 0.12], 0.3, 0.8);
        let mut g: Grasp = serde_json::from_value(serde_json::json!({
            "schema": "pcagrasp.grasp/1", "status": "ok", "failure": null, "frame": "world",
            "position": [0.0, 0.0, 0.06], "approach": [0.0, 1.0, 0.0], "closing": [0.0, 2.0, 0.0],
            "width": 0.06, "xoy_angle": 0.0, "xoz_dz": 0.0, "object_frame": null,
            "camera": [0.0, -0.6, 0.3], "points": 10, "millis": 1.0
        }))
        .expect("valid JSON");
        let p = TrialParams::default();
        let id = Isometry3::identity();
        let err = run_trial(&object, &id, &g, &gripper, &p).expect_err("closing ∥ approach");
        assert!(
            matches!(
                err,
                SimError::InvalidGrasp(GraspError {
                    field: "closing",
                    ..
                })
            ),
            "{err}"
        );
        g.closing = Some([1.0, 0.0, 0.0]);
        g.position = None;
        let err = run_trial(&object, &id, &g, &gripper, &p).expect_err("no position");
        assert!(
            matches!(
                err,
                SimError::InvalidGrasp(GraspError {
                    field: "position",
                    ..
                })
            ),
            "{err}"
        );
        g.position = Some([0.0, 0.0, 0.06]);
        let mut flat = object.clone();
        flat.convex_parts = vec![vec![Point3::origin(); 4]];
        let err = run_trial(&flat, &id, &g, &gripper, &p).expect_err("degenerate part");
        assert!(matches!(err, SimError::InvalidObject { .. }), "{err}");
        let bad = TrialParams {
            dt_s: 0.0,
            ..Default::default()
        };
        let err = run_trial(&object, &id, &g, &gripper, &bad).expect_err("dt 0");
        assert!(
            matches!(err, SimError::InvalidParams { field: "dt_s", .. }),
            "{err}"
        );
    }

    #[test]
    fn several_parts_make_one_body_of_the_given_mass() {
        let cup = crate::sim::fixtures::cup_object(0.04, 0.09, 0.004, 16, 0.15, 0.6);
        assert_eq!(cup.convex_parts.len(), 17);
        let sim = Sim::new(&cup, &Isometry3::identity(), &TrialParams::default()).expect("cup");
        assert_eq!(sim.object_colliders.len(), 17);
        let body = &sim.world.bodies[sim.object];
        assert!(
            (body.mass() as f64 - 0.15).abs() < 1e-4,
            "mass {}",
            body.mass()
        );
        // Hollow: the centre of mass is low (bottom disc plus walls), on the axis.
        let com = body.center_of_mass();
        assert!(com.x.abs() < 1e-4 && com.y.abs() < 1e-4, "{com:?}");
        assert!(com.z > 0.0 && com.z < 0.045, "{com:?}");
    }

    #[test]
    fn pose_conversion_round_trips() {
        let iso = Isometry3::from_parts(
            Vector3::new(0.1, -0.2, 0.3).into(),
            UnitQuaternion::from_euler_angles(0.3, -0.5, 1.1),
        );
        let back = from_pose(&to_pose(&iso));
        assert!((back.translation.vector - iso.translation.vector).norm() < 1e-6);
        assert!(back.rotation.angle_to(&iso.rotation) < 1e-6);
    }
}
