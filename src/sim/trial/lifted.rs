//! Phases 5–6 of the trial (module docs of [`super`]): the object in the hand from the
//! lift on (lift, hold, shake, each ending the trial once the object has left the slip
//! limits), and the verdict from the figures at the end.

use super::*;

/// The object in the hand from the lift on: the grip squeezing it, when it lost its last
/// finger contact, and whether its verdict is decided.
pub(super) struct Carry<'a> {
    pub(super) grip: Grip,
    /// Simulated time at the start of the lift, seconds.
    pub(super) lift_start_s: f64,
    /// The hand at the end of closing, the reference of the slip limits.
    pub(super) closed: &'a Closed,
    /// Seconds after `lift_start_s`, and phase, of the first step without finger contact
    /// since the last step with one.
    pub(super) lost_at: Option<(f64, Phase)>,
    /// Seconds after `lift_start_s`, and phase, of the step at which the object left the
    /// slip limits (README, "Physics trial protocol", step 5): the trial ends there.
    pub(super) left_limits_at: Option<(f64, Phase)>,
}

impl Carry<'_> {
    /// One step of lift, hold or shake: the mocap toward `world_from_palm`, the grip
    /// squeezing, the contact watched. The verdict is decided at the first step after which
    /// the object's centre of mass is at least `max_slip_m` from where it was at the end of
    /// closing (palm frame), or the object has turned at least `max_slip_angle_rad` in the
    /// hand since then: it can no longer end as a success (the slip limits hold over the
    /// whole carry), so the trial ends there, `slipped` if both fingers still hold it,
    /// `dropped` if not. What it meets on its way out of the pads or down to the table is
    /// no part of the grasp, and no part of the measurement: before this rule, 44 of the
    /// 79 `invalid` trials of `physics_validation` were objects that had left the pads'
    /// grip and met a pad edge or the table 2–8 mm deep on their way out (README, "Physics
    /// verdicts"). A contact flicker of a held object keeps it within the limits and does
    /// not count. An object no finger touched at the end of closing stays where it was
    /// while the palm rises, so its trial ends once the palm has risen `max_slip_m`.
    fn step(
        &mut self,
        sim: &mut Sim,
        hand: &Hand,
        p: &TrialParams,
        phase: Phase,
        world_from_palm: &Isometry3,
    ) -> Result<(), SimError> {
        sim.tick(hand, phase, Some(world_from_palm), Some(&mut self.grip))?;
        let t = sim.touching(hand);
        let since_lift = sim.time_s - self.lift_start_s;
        if t[0] || t[1] {
            self.lost_at = None;
        } else if self.lost_at.is_none() {
            self.lost_at = Some((since_lift, phase));
        }
        if self.closed.slip_m(sim, hand) >= p.max_slip_m
            || self.closed.turn(sim, hand).angle() >= p.max_slip_angle_rad
        {
            self.left_limits_at = Some((since_lift, phase));
        }
        Ok(())
    }

    /// Whether the verdict is decided and the trial ends at this step.
    pub(super) fn ended(&self) -> bool {
        self.left_limits_at.is_some()
    }
}

/// Phase 5a: the palm rises `lift_height_m` along world +Z (smooth-step).
pub(super) fn lift(
    sim: &mut Sim,
    hand: &Hand,
    carry: &mut Carry<'_>,
    s: &Setup,
) -> Result<(), SimError> {
    let n = steps_for(s.p.lift_height_m / s.p.lift_speed_m_s, s.p.dt_s).max(1);
    for i in 1..=n {
        let target = s.world_from_palm_lifted(smoothstep(i as f64 / n as f64));
        carry.step(sim, hand, s.p, Phase::Lift, &target)?;
        if carry.ended() {
            break;
        }
    }
    Ok(())
}

/// What the hold measured.
pub(super) struct Held {
    /// Slip of the centre of mass relative to the palm since the end of closing, metres.
    pub(super) slip_m: f64,
    /// Mean grip force of each finger over the hold, newtons (`None` for no hold).
    pub(super) grip_force_n: Option<[f64; 2]>,
    /// RMS speed of the object relative to the palm, m/s (`None` for no hold).
    pub(super) jitter_m_s: Option<f64>,
}

/// Phase 5b: the palm stays at the lifted pose for `hold_time_s`.
pub(super) fn hold(
    sim: &mut Sim,
    hand: &Hand,
    carry: &mut Carry<'_>,
    s: &Setup,
) -> Result<Held, SimError> {
    let lifted = s.world_from_palm_lifted(1.0);
    let n = steps_for(s.p.hold_time_s, s.p.dt_s);
    let mut jitter_sq = 0.0;
    let mut forces = Vec::with_capacity(n as usize);
    for _ in 0..n {
        carry.step(sim, hand, s.p, Phase::Hold, &lifted)?;
        jitter_sq += sim.relative_speed(hand).powi(2);
        forces.push(sim.finger_forces());
        if carry.ended() {
            break;
        }
    }
    let some_steps = !forces.is_empty();
    Ok(Held {
        slip_m: carry.closed.slip_m(sim, hand),
        grip_force_n: some_steps.then(|| mean_forces(forces.iter())),
        jitter_m_s: some_steps.then(|| (jitter_sq / forces.len() as f64).sqrt()),
    })
}

/// Phase 5c: for `shake_time_s` the lifted palm moves along each world axis (phases 0°,
/// 120°, 240°) and turns about `approach` through the TCP, at `shake_frequency_hz`, the
/// amplitude ramped in and out over a quarter period.
pub(super) fn shake(
    sim: &mut Sim,
    hand: &Hand,
    carry: &mut Carry<'_>,
    s: &Setup,
) -> Result<(), SimError> {
    let p = s.p;
    let lifted = s.world_from_palm_lifted(1.0);
    let tcp_lifted = lifted * Point3::from(Vector3::from(s.gripper.tcp_in_palm));
    for i in 1..=steps_for(p.shake_time_s, p.dt_s) {
        let target = shake_target(p, &s.approach, &lifted, &tcp_lifted, i);
        carry.step(sim, hand, s.p, Phase::Shake, &target)?;
        if carry.ended() {
            break;
        }
    }
    Ok(())
}

/// The palm's target at step `i` (1-based) of the shake: from `world_from_palm_lifted` (the
/// pose at the top of the lift), ±`shake_amplitude_m` along each world axis (phases 0°,
/// 120°, 240°) and ±`shake_angle_rad` about `approach` through the lifted TCP, at
/// `shake_frequency_hz`, ramped in and out over a quarter period. Shared with the replay
/// export ([`super::replay`]) so that both follow the same schedule.
pub(in crate::sim) fn shake_target(
    p: &TrialParams,
    approach: &Vector3,
    world_from_palm_lifted: &Isometry3,
    tcp_lifted: &Point3,
    i: u64,
) -> Isometry3 {
    let omega = 2.0 * PI * p.shake_frequency_hz;
    let ramp_s = 0.25 / p.shake_frequency_hz;
    let t = i as f64 * p.dt_s;
    let env = smoothstep((t / ramp_s).min(1.0))
        * smoothstep(((p.shake_time_s - t) / ramp_s).clamp(0.0, 1.0));
    let a = p.shake_amplitude_m * env;
    let offset = Vector3::new(
        a * (omega * t).sin(),
        a * (omega * t + 2.0 * PI / 3.0).sin(),
        a * (omega * t + 4.0 * PI / 3.0).sin(),
    );
    let angle = p.shake_angle_rad * env * (omega * t).sin();
    let turn = UnitQuaternion::from_scaled_axis(approach * angle);
    // Turn about the approach axis through the lifted TCP, then translate.
    let about_tcp = Isometry3::from_parts((tcp_lifted.coords + offset).into(), turn)
        * Isometry3::from_parts((-tcp_lifted.coords).into(), Default::default());
    about_tcp * world_from_palm_lifted
}

/// Phase 6: the figures at the end of the shake (or at the step that left the slip
/// limits), relative to the hand at the end of closing, and the verdict ([`TrialOutcome::judge`]).
pub(super) fn judge(
    sim: &Sim,
    hand: &Hand,
    s: &Setup,
    rest: &Rest,
    carry: &Carry<'_>,
    out: &mut TrialOutcome,
) {
    let gripper = s.gripper;
    let closed = carry.closed;
    let touching = sim.touching(hand);
    // Rotation of the body relative to the palm, expressed in the palm frame.
    let delta = closed.turn(sim, hand);
    let closing_in_palm = Vector3::from(gripper.closing_in_palm);
    let a_p = Vector3::from(gripper.approach_in_palm);
    let axis = delta.scaled_axis();
    out.slip_rotation_in_gripper_rad = Some([
        axis.dot(&closing_in_palm.cross(&a_p)),
        axis.dot(&closing_in_palm),
        axis.dot(&a_p),
    ]);
    out.rotation_about_closing_rad = Some(twist_about(&delta, &closing_in_palm));
    out.max_penetration_m = Some(sim.max_penetration_m);
    out.max_finger_penetration_m = Some(sim.max_finger_penetration_m);
    out.max_penetration_phase = sim.max_penetration_phase;
    out.max_contact_depth_m = Some(sim.max_contact_depth_m);
    out.max_grip_force_n = Some(sim.max_finger_force_n);
    out.peak_finger_force_n = Some(sim.peak_finger_force_n);
    let end = EndOfShake {
        touching,
        gap_m: sim.gap(hand),
        rise_m: sim.world.bodies[sim.object].center_of_mass().z as f64 - rest.com_z_m,
        slip_m: closed.slip_m(sim, hand),
        slip_angle_rad: delta.angle(),
        fall_off: if closed.touched && !(touching[0] || touching[1]) {
            carry.lost_at
        } else {
            None
        },
        left_limits_at: carry.left_limits_at,
        untouched_at_close: !closed.touched,
    };
    out.judge(&end, s.p);
    out.check_validity(
        &Validity {
            max_penetration_m: sim.max_penetration_m,
            max_finger_force_n: sim.max_finger_force_n,
            effort_n: min_effort(gripper),
        },
        s.p,
    );
}

/// Signed angle of the twist of `delta` about the unit `axis` (swing-twist split), radians
/// in [−π, π].
fn twist_about(delta: &UnitQuaternion, axis: &Vector3) -> f64 {
    let q = delta.quaternion();
    let along = q.imag().dot(axis);
    let mut a = 2.0 * along.atan2(q.w);
    if a > PI {
        a -= 2.0 * PI;
    } else if a < -PI {
        a += 2.0 * PI;
    }
    a
}
