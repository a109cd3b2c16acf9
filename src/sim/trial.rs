//! The physics trial (README, "Physics trial protocol"): a planned grasp executed by a
//! free-floating gripper on an object standing on a table, and its outcome measured.
//!
//! # Protocol (defaults in [`TrialParams`])
//! 0. **Refuse** before any simulation: a `no_grasp`, or a `width` the gripper cannot open
//!    wider than (`width ≥ max_opening_m`) → status `refused`.
//! 1. **Settle**: the object (one rigid body, one convex collider per part, the mass split by
//!    volume) is placed at `world_from_body` on a fixed table whose top is z = 0, and
//!    stepped until every point of it has moved less than 1 cm/s × 0.05 s over the last
//!    0.05 s (its mean speed; capped).
//! 2. **Pre-grasp**: the gripper appears with its TCP 5 cm back along `approach` from
//!    `position`, its `closing` axis along the grasp's `closing`, fingers opened to
//!    `width + opening_margin_m` (at most the stroke). If any gripper collider intersects the
//!    table or the object there, the outcome is `unreachable` and nothing is stepped.
//!    The trial drives a collider-less kinematic "mocap" body along the scripted path
//!    (shared/notes/rapier-0.36.md, pitfall 3); the palm follows it through the arm servo, a
//!    joint with a force-based position servo on each of its six axes capped at
//!    `arm_max_force_n` / `arm_max_torque_n_m` (a real arm's bounded wrench, `sim::hand`);
//!    the gripper links feel no gravity (the arm carries them).
//! 3. **Approach**: the mocap moves 5 cm along `approach` (smooth-step profile) while
//!    position motors hold the fingers open.
//! 4. **Close**: both fingers track one common joint target with stiff force-based
//!    position motors (the URDF `<mimic>` recreated as a single actuator, `sim::hand`); the
//!    target closes at the closing speed (capped by the URDF `velocity`) but never below
//!    mean(q) − F/k, so each finger squeezes with at most F = min(`grip_force_n`, URDF
//!    effort). Closing ends when both fingers have stalled for 0.05 s, are shut, or after
//!    `max_close_time_s`; the squeeze goes on through lift, hold and shake. The object pose
//!    relative to the palm is recorded here.
//! 5. **Lift** 10 cm up (world +Z), then **hold** 2 s, then **shake** 2 s at 2 Hz: ±3 cm
//!    along each world axis (phases 0, 120°, 240°) and ±20° about `approach` through the TCP,
//!    the amplitude ramped in and out over a quarter period at each end (a real arm cannot
//!    jump to full speed). The slip limits hold over the whole carry: the trial ends at
//!    the first step after which the object's centre of mass is at least `max_slip_m`
//!    (2 cm) from where it was at the end of closing (palm frame), or the object has
//!    turned at least `max_slip_angle_rad` (20°) in the hand since then. It can no longer
//!    succeed, and what it meets on its way out of the pads or down to the table is no
//!    part of the grasp. An object no finger touched at the end of closing (fingers
//!    closed on nothing) ends so once the palm has risen 2 cm.
//! 6. **Judge** at the end of the shake (or at the step that left the slip limits): held
//!    means both fingers touch the object and are not at their closed stop (gap over
//!    1 mm). Not held → `dropped`; held when it left the slip limits → `slipped`; held
//!    within them to the end of the shake → success if it rose ≥ 8 cm (`dropped` if
//!    not). Then validity, over the simulated part (up to the end): an interpenetration
//!    deeper than 2 mm, or a finger force (0.05 s mean) over the URDF effort + 10 %, turns
//!    any verdict into `invalid` (README, "Physics verdicts").
//!
//! Deterministic: rapier without its `parallel` feature, fixed steps, no RNG; the same inputs
//! give a bit-identical [`TrialOutcome`] except `wall_ms`.
//!
//! [`run_trial`] is this list, one function per phase; the private `sim::world` and
//! `sim::hand` hold the rapier side.

use std::collections::VecDeque;
use std::f64::consts::PI;
use std::time::Instant;

use crate::geom::{Isometry3, Point3, UnitQuaternion, Vector3};
use crate::objects::ObjectModel;
use crate::planner::{Grasp, GraspStatus};
use crate::report::millis_since;
use crate::sim::error::SimError;
use crate::sim::grasp_pose::GraspPose;
use crate::sim::gripper::Gripper;
use crate::sim::hand::{Grip, Hand};
use crate::sim::outcome::{EndOfShake, Phase, TrialOutcome, TrialStatus, Validity};
use crate::sim::params::TrialParams;
use crate::sim::world::{Sim, from_pose, to_vec};

mod lifted;

pub(super) use lifted::shake_target;
use lifted::{Carry, hold, judge, lift, shake};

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
    params.validate()?;
    let mut out = TrialOutcome::new(TrialStatus::Refused);

    // 0. Refuse before simulating.
    if grasp.status == GraspStatus::NoGrasp {
        out.reason = no_grasp_reason(grasp);
        return Ok(finished(out, None, start));
    }
    let g = GraspPose::try_from(grasp)?;
    if g.width >= gripper.max_opening_m {
        out.reason = format!(
            "width {:.4} m needs an opening wider than the stroke {:.4} m",
            g.width, gripper.max_opening_m
        );
        return Ok(finished(out, None, start));
    }
    let setup = Setup::new(&g, gripper, params);
    let mut sim = Sim::new(object, world_from_body, params)?;

    // 1. Settle.
    let rest = settle(&mut sim, object, params)?;
    out.settled = rest.settled;
    out.settle_time_s = sim.time_s;
    out.settle_speed_m_s = Some(rest.speed_m_s);

    // 2. Pre-grasp check.
    let hand = sim.insert_gripper(
        gripper,
        &setup.world_from_palm_pregrasp(),
        &Grip::open(setup.opening_m / 2.0, setup.motor_cap_n),
        params,
    );
    if let Some(what) = sim.pregrasp_collision(&hand)? {
        out.status = TrialStatus::Unreachable;
        out.reason = format!("at the pre-grasp pose the gripper touches the {what}");
        return Ok(finished(out, Some(&sim), start));
    }

    // 3. Approach.
    if let Some(stop) = approach(&mut sim, &hand, &setup)? {
        out.approach_short_m = Some(stop.short_m);
        out.approach_stopped_by = Some(stop.what.to_string());
    }

    // 4. Close.
    let (grip, closed) = close(&mut sim, &hand, &setup)?;
    out.closed_gap_m = Some(closed.gap_m);
    out.close_time_s = Some(closed.time_s);
    out.grip_force_n = Some(closed.grip_force_n);

    // 5. Lift, hold, shake; each ends the trial once the object has left the slip limits.
    let mut carry = Carry {
        grip,
        lift_start_s: sim.time_s,
        closed: &closed,
        lost_at: None,
        left_limits_at: None,
    };
    lift(&mut sim, &hand, &mut carry, &setup)?;
    if !carry.ended() {
        let held = hold(&mut sim, &hand, &mut carry, &setup)?;
        out.slip_after_hold_m = Some(held.slip_m);
        out.hold_grip_force_n = held.grip_force_n;
        out.hold_jitter_m_s = held.jitter_m_s;
    }
    if !carry.ended() {
        shake(&mut sim, &hand, &mut carry, &setup)?;
    }

    // 6. Judge.
    judge(&sim, &hand, &setup, &rest, &carry, &mut out);
    Ok(finished(out, Some(&sim), start))
}

/// What every phase reads: the parameters, the gripper, and the grasp as palm poses.
struct Setup<'a> {
    p: &'a TrialParams,
    gripper: &'a Gripper,
    /// The palm with the TCP at the grasp `position`, world frame.
    world_from_palm_grasp: Isometry3,
    /// The grasp's unit `approach`, world frame.
    approach: Vector3,
    /// Pre-grasp finger gap: `width` plus the margin, at most the stroke, metres.
    opening_m: f64,
    /// Squeeze per finger, newtons: `grip_force_n`, capped by the URDF effort.
    force_n: f64,
    /// Cap of each finger motor, newtons: the URDF effort (ten times the squeeze when the
    /// URDF leaves it unspecified).
    motor_cap_n: f64,
    /// Steps of the settle window, also the least number of closing steps.
    window: u64,
}

impl<'a> Setup<'a> {
    fn new(g: &GraspPose, gripper: &'a Gripper, p: &'a TrialParams) -> Setup<'a> {
        Setup {
            p,
            gripper,
            world_from_palm_grasp: g.world_from_palm(gripper),
            approach: g.approach,
            opening_m: (g.width + p.opening_margin_m).min(gripper.max_opening_m),
            force_n: p.grip_force_n.min(min_effort(gripper)),
            motor_cap_n: motor_cap_n(gripper, p),
            window: steps_for(p.settle_window_s, p.dt_s).max(1),
        }
    }

    /// The palm `pregrasp_distance_m` back along `approach` from the grasp pose.
    fn world_from_palm_pregrasp(&self) -> Isometry3 {
        Isometry3::from_parts(
            (-self.approach * self.p.pregrasp_distance_m).into(),
            Default::default(),
        ) * self.world_from_palm_grasp
    }

    /// The palm lifted by the fraction `s` of `lift_height_m` above the grasp pose.
    fn world_from_palm_lifted(&self, s: f64) -> Isometry3 {
        Isometry3::from_parts(
            Vector3::new(0.0, 0.0, self.p.lift_height_m * s).into(),
            Default::default(),
        ) * self.world_from_palm_grasp
    }
}

/// The object at rest on the table, before the gripper appears.
pub(super) struct Rest {
    /// Whether it came to rest before `max_settle_time_s`.
    pub(super) settled: bool,
    /// Height of its centre of mass, metres.
    pub(super) com_z_m: f64,
    /// Mean speed bound of the fastest point over the last settle window, m/s.
    pub(super) speed_m_s: f64,
}

/// Phase 1: step until every point of the object moves slower than `settle_speed_m_s` for
/// the settle window, or the time cap.
pub(super) fn settle(
    sim: &mut Sim,
    object: &ObjectModel,
    p: &TrialParams,
) -> Result<Rest, SimError> {
    let window = steps_for(p.settle_window_s, p.dt_s).max(1) as usize;
    // The farthest point of the object from its centre of mass bounds every point's
    // motion: |Δp| ≤ |Δcom| + θ r for a turn by θ.
    let com_in_body = {
        let b = &sim.world.bodies[sim.object];
        let world_from_body = from_pose(b.position());
        world_from_body.inverse() * Point3::from(to_vec(b.center_of_mass()))
    };
    let settle_radius = object
        .convex_parts
        .iter()
        .flatten()
        .map(|v| (v - com_in_body).norm())
        .fold(0.0, f64::max);
    let cap = steps_for(p.max_settle_time_s, p.dt_s).max(1);
    // The criterion is the mean speed over the settle window (how far the fastest point
    // moved in it, divided by its length), not the instantaneous velocity: an object at
    // rest on soft contacts keeps a velocity jitter of about 0.1–0.2 m/s point speed with
    // zero mean (measured on the bottles of objects/), which never drops below 1 cm/s for
    // a whole window although the object does not move.
    let mut poses: VecDeque<(Vector3, UnitQuaternion)> = VecDeque::with_capacity(window + 1);
    let mut settled = false;
    let mut last_speed = f64::INFINITY;
    for _ in 0..cap {
        sim.step(Phase::Settle)?;
        let b = &sim.world.bodies[sim.object];
        let now = (to_vec(b.center_of_mass()), from_pose(b.position()).rotation);
        poses.push_back(now);
        if poses.len() > window + 1 {
            poses.pop_front();
        }
        if poses.len() == window + 1 {
            let (com0, rot0) = poses[0];
            let moved = (now.0 - com0).norm() + now.1.angle_to(&rot0) * settle_radius;
            last_speed = moved / (window as f64 * p.dt_s);
            if last_speed < p.settle_speed_m_s {
                settled = true;
                break;
            }
        }
    }
    Ok(Rest {
        settled,
        com_z_m: sim.world.bodies[sim.object].center_of_mass().z as f64,
        speed_m_s: last_speed,
    })
}

/// Where a guarded approach stopped.
struct ApproachStop {
    /// Distance left to the grasp pose along `approach`, metres.
    short_m: f64,
    /// What the gripper touched: `"object"` or `"table"`.
    what: &'static str,
}

/// Phase 3: the mocap moves from the pre-grasp pose to the grasp pose (smooth-step) while
/// the motors hold the fingers open. Guarded (`guarded_approach`): at the
/// first step after which any gripper collider touches the object or the table, the
/// mocap stays where it is and the approach ends there, as a force-guarded arm motion
/// does (off by default, see `TrialParams::guarded_approach`); without the guard the palm
/// pushes on whatever it meets with at most the arm servo's force and torque caps.
fn approach(sim: &mut Sim, hand: &Hand, s: &Setup) -> Result<Option<ApproachStop>, SimError> {
    let p = s.p;
    let n = steps_for(p.pregrasp_distance_m / p.approach_speed_m_s, p.dt_s).max(1);
    for i in 1..=n {
        let f = smoothstep(i as f64 / n as f64);
        let short_m = p.pregrasp_distance_m * (1.0 - f);
        let target = Isometry3::from_parts((-s.approach * short_m).into(), Default::default())
            * s.world_from_palm_grasp;
        sim.tick(hand, Phase::Approach, Some(&target), None)?;
        if p.guarded_approach
            && i < n
            && let Some(what) = sim.gripper_contact(hand)
        {
            return Ok(Some(ApproachStop { short_m, what }));
        }
    }
    Ok(None)
}

/// The hand at the end of closing: the reference of every slip figure.
struct Closed {
    /// Object pose relative to the palm.
    palm_from_body: Isometry3,
    /// Object centre of mass, palm frame, metres.
    com_in_palm: Vector3,
    /// Finger gap, metres.
    gap_m: f64,
    /// Time spent closing, seconds.
    time_s: f64,
    /// Mean grip force of each finger over the last window of closing, newtons.
    grip_force_n: [f64; 2],
    /// Whether any finger touches the object.
    touched: bool,
}

impl Closed {
    /// How far the object's centre of mass has moved relative to the palm since the end
    /// of closing, metres (the slip of the slip limits, `TrialParams::max_slip_m`).
    fn slip_m(&self, sim: &Sim, hand: &Hand) -> f64 {
        (sim.com_in_palm(hand) - self.com_in_palm).norm()
    }

    /// The object's rotation relative to the palm since the end of closing, palm frame (its
    /// angle is the turn of the slip limits, `TrialParams::max_slip_angle_rad`).
    fn turn(&self, sim: &Sim, hand: &Hand) -> UnitQuaternion {
        sim.palm_from_body(hand).rotation * self.palm_from_body.rotation.inverse()
    }
}

/// Phase 4: squeeze until the fingers stall at the force limit (after at least a settle
/// window), shut, or `max_close_time_s`. The grip goes on squeezing in the later phases.
fn close(sim: &mut Sim, hand: &Hand, s: &Setup) -> Result<(Grip, Closed), SimError> {
    let p = s.p;
    let speed = p.closing_speed_m_s.min(
        s.gripper.fingers[0]
            .velocity_m_s
            .min(s.gripper.fingers[1].velocity_m_s),
    );
    let mut grip = Grip::closing(s.opening_m / 2.0, speed, s.force_n, s.motor_cap_n);
    let window = s.window;
    let cap = steps_for(p.max_close_time_s, p.dt_s).max(1);
    let mut gaps: VecDeque<f64> = Default::default();
    let close_start = sim.time_s;
    let mut recent: VecDeque<[f64; 2]> = Default::default();
    for i in 0..cap {
        sim.tick(hand, Phase::Close, None, Some(&mut grip))?;
        recent.push_back(sim.finger_forces());
        if recent.len() as u64 > window {
            recent.pop_front();
        }
        // Stalled: the squeeze is at its force limit and the gap changed less than
        // `stall_speed_m_s` on average over the last window (robust to contact jitter).
        let gap = sim.gap(hand);
        gaps.push_back(gap);
        if gaps.len() as u64 > window + 1 {
            gaps.pop_front();
        }
        let shut = gap < 1e-4;
        let still = gaps.len() as u64 == window + 1
            && (gaps[0] - gap).abs() < p.stall_speed_m_s * window as f64 * p.dt_s;
        if shut || (i >= window && still && grip.at_force_limit) {
            break;
        }
    }
    let touching = sim.touching(hand);
    let closed = Closed {
        palm_from_body: sim.palm_from_body(hand),
        com_in_palm: sim.com_in_palm(hand),
        gap_m: sim.gap(hand),
        time_s: sim.time_s - close_start,
        grip_force_n: mean_forces(recent.iter()),
        touched: touching[0] || touching[1],
    };
    Ok((grip, closed))
}

/// `out` with the step count and simulated time of `sim` (none before the world exists) and
/// the wall time since `start`.
fn finished(mut out: TrialOutcome, sim: Option<&Sim>, start: Instant) -> TrialOutcome {
    if let Some(sim) = sim {
        out.steps = sim.steps;
        out.corrected_finger_normals = sim.hooks.rebuilt();
        out.simulated_time_s = sim.time_s;
        out.max_body_distance_m = sim.max_body_distance_m;
        out.min_body_z_m = sim.min_body_z_m.is_finite().then_some(sim.min_body_z_m);
    }
    out.wall_ms = millis_since(start);
    out
}

/// The refusal reason of a `no_grasp`: its failure reason when it has one.
fn no_grasp_reason(grasp: &Grasp) -> String {
    match grasp.failure {
        Some(f) => format!(
            "no_grasp ({})",
            serde_json::to_string(&f).unwrap_or_default()
        ),
        None => "no_grasp".to_string(),
    }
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

/// Steps covering `time_s` (rounded to the nearest step).
pub(super) fn steps_for(time_s: f64, dt_s: f64) -> u64 {
    (time_s / dt_s).round().max(0.0) as u64
}

/// 3s² − 2s³: 0 → 1 with zero speed at both ends.
pub(super) fn smoothstep(s: f64) -> f64 {
    let s = s.clamp(0.0, 1.0);
    s * s * (3.0 - 2.0 * s)
}

/// The force cap of each finger motor, newtons: the URDF effort, or ten times the squeeze
/// when the URDF leaves it unspecified. Shared with the replay export.
pub(super) fn motor_cap_n(g: &Gripper, p: &TrialParams) -> f64 {
    let e = min_effort(g);
    if e.is_finite() {
        e
    } else {
        10.0 * p.grip_force_n
    }
}

/// The smaller URDF `effort` of the two fingers, newtons: the cap of the squeeze.
fn min_effort(g: &Gripper) -> f64 {
    let e = g.fingers[0].effort_n.min(g.fingers[1].effort_n);
    // URDF effort 0 means "unspecified" in many files: no cap then.
    if e > 0.0 { e } else { f64::INFINITY }
}
