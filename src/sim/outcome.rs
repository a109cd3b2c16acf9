//! What a trial reports: [`TrialStatus`], the [`Phase`]s of the protocol and the measured
//! [`TrialOutcome`] (the JSON of `pcagrasp simulate` and the rows of the experiment CSVs).

use serde::Serialize;

use crate::sim::params::TrialParams;

/// How a trial ended.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize, serde::Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum TrialStatus {
    /// Held through lift, hold and shake within the slip limits.
    Success,
    /// Not held at the end (lost a finger contact, fingers shut, or not lifted).
    Dropped,
    /// Still held when it moved in the hand beyond the slip limits (the trial ends there).
    Slipped,
    /// The gripper collides with the table or the object at the pre-grasp pose.
    Unreachable,
    /// Refused before simulation (`no_grasp`, or wider than the stroke).
    Refused,
    /// The simulation is not a measurement: an interpenetration deeper than
    /// `TrialParams::max_valid_penetration_m` or a finger force over the URDF effort by
    /// more than `TrialParams::max_force_overshoot` (README, "Physics trial protocol").
    /// Never a success; excluded from success rates and counted on its own.
    Invalid,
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
    /// the end of the trial (the end of the shake, or the step that left the slip limits),
    /// metres.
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
    /// Deepest interpenetration of the object with anything (fingers, palm, table) from the
    /// approach to the end of the trial (the end of the shake, or the step that left the slip
    /// limits), metres: the exact depth of each touching pair after each step (`sim::world`,
    /// `Sim::observe`).
    pub max_penetration_m: Option<f64>,
    /// Deepest interpenetration between a finger and the object, metres.
    pub max_finger_penetration_m: Option<f64>,
    /// Deepest contact point the solver saw in its contact manifolds, metres: over-estimates
    /// the penetration of thin convex pieces met at an angle (`sim::world`).
    pub max_contact_depth_m: Option<f64>,
    /// The phase in which `max_penetration_m` was reached (`None`: no contact was seen).
    pub max_penetration_phase: Option<Phase>,
    /// Largest grip force of one finger on the object (its net normal contact force along
    /// its closing direction, `sim::world`, `Sim::observe`), as a mean over the settle
    /// window (0.05 s), from the approach to the end of the trial, newtons. The validity
    /// bound.
    pub max_grip_force_n: Option<f64>,
    /// Largest grip force of one finger on the object in a single step, newtons (an
    /// impulse over one step: knocks and contact changes make it large; reported only).
    pub peak_finger_force_n: Option<f64>,
    /// Guarded approach: how far short of the grasp pose the gripper stopped at its first
    /// contact, metres (`None`: it reached the grasp pose).
    pub approach_short_m: Option<f64>,
    /// What that first contact was with: `object` or `table`.
    pub approach_stopped_by: Option<String>,
    /// What the verdict would have been had the simulation been valid (`Some` only for
    /// `invalid`).
    pub status_if_valid: Option<TrialStatus>,
    /// When the object fell: seconds from the start of the lift to the first step without
    /// any finger contact that lasted to the end of the trial (`None` if it was never
    /// touched after closing, or is still touched). When the trial ended at the step that
    /// left the slip limits with no finger touching, the reason says the object fell out of
    /// the grip (`sim::trial`, step 5).
    pub fall_off_time_s: Option<f64>,
    /// The phase in which it fell.
    pub fall_off_phase: Option<Phase>,
    /// When the object left the slip limits and the trial ended there (`sim::trial`, step
    /// 5): seconds from the start of the lift (`None`: it stayed within them to the end of
    /// the shake, or the trial stopped before the lift).
    #[serde(default)]
    pub left_limits_time_s: Option<f64>,
    /// The phase in which it left them.
    #[serde(default)]
    pub left_limits_phase: Option<Phase>,
    /// Rise of the object's centre of mass from rest to the end of the trial, metres.
    pub rise_m: Option<f64>,
    /// Time spent closing, seconds.
    pub close_time_s: Option<f64>,
    /// Finger gap at the end of closing, metres.
    pub closed_gap_m: Option<f64>,
    /// Finger gap at the end of the trial, metres.
    pub final_gap_m: Option<f64>,
    /// Whether each finger touches the object at the end of the trial.
    pub fingers_touching: [bool; 2],
    /// Grip force of each finger on the object, mean over the last 0.05 s of closing,
    /// newtons.
    pub grip_force_n: Option<[f64; 2]>,
    /// Grip force of each finger on the object, mean over the hold, newtons.
    pub hold_grip_force_n: Option<[f64; 2]>,
    /// RMS speed of the object relative to the palm during the hold, m/s (contact jitter).
    pub hold_jitter_m_s: Option<f64>,
    /// Whether the object came to rest before the settle time cap.
    pub settled: bool,
    /// Simulated time spent settling, seconds.
    pub settle_time_s: f64,
    /// Mean speed bound of the object's fastest point over the last settle window
    /// (|Δcom| + θ r about the centre of mass, over 0.05 s) at the end of settling, m/s.
    pub settle_speed_m_s: Option<f64>,
    /// Simulated time in total, seconds.
    pub simulated_time_s: f64,
    /// Physics steps simulated.
    pub steps: u64,
    /// Finger contact manifolds the normal check gave another normal
    /// (`TrialParams::finger_normal_check`, `sim::contacts`), over the trial.
    #[serde(default)]
    pub corrected_finger_normals: u64,
    /// Farthest any body (object, gripper links, mocap) got from the world origin over the
    /// trial, metres (0 when nothing was simulated).
    #[serde(default)]
    pub max_body_distance_m: f64,
    /// Lowest world z any body's origin reached, metres (`None` when nothing was simulated).
    #[serde(default)]
    pub min_body_z_m: Option<f64>,
    /// Wall time of the whole trial, milliseconds (the only non-deterministic field).
    pub wall_ms: f64,
}

impl TrialOutcome {
    /// An outcome with `status` and no figures yet; the phases that run fill them in.
    pub(super) fn new(status: TrialStatus) -> TrialOutcome {
        TrialOutcome {
            status,
            success: false,
            reason: String::new(),
            slip_m: None,
            slip_angle_rad: None,
            rotation_about_closing_rad: None,
            slip_rotation_in_gripper_rad: None,
            slip_after_hold_m: None,
            max_penetration_m: None,
            max_finger_penetration_m: None,
            max_contact_depth_m: None,
            max_penetration_phase: None,
            max_grip_force_n: None,
            peak_finger_force_n: None,
            status_if_valid: None,
            approach_short_m: None,
            approach_stopped_by: None,
            fall_off_time_s: None,
            fall_off_phase: None,
            left_limits_time_s: None,
            left_limits_phase: None,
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
            settle_speed_m_s: None,
            simulated_time_s: 0.0,
            steps: 0,
            corrected_finger_normals: 0,
            max_body_distance_m: 0.0,
            min_body_z_m: None,
            wall_ms: 0.0,
        }
    }
}

/// The figures at the end of the shake (or at the step that left the slip limits) that
/// decide a trial.
pub(super) struct EndOfShake {
    /// Whether each finger touches the object.
    pub(super) touching: [bool; 2],
    /// Finger gap, metres.
    pub(super) gap_m: f64,
    /// Rise of the centre of mass from rest, metres.
    pub(super) rise_m: f64,
    /// No finger touched the object at the end of closing.
    pub(super) untouched_at_close: bool,
    /// Slip of the centre of mass relative to the palm since the end of closing, metres.
    pub(super) slip_m: f64,
    /// Rotation relative to the palm since the end of closing, radians.
    pub(super) slip_angle_rad: f64,
    /// Seconds after the start of the lift, and phase, of the last loss of finger contact,
    /// if the object was touched after closing and is untouched now.
    pub(super) fall_off: Option<(f64, Phase)>,
    /// Seconds after the start of the lift, and phase, of the step at which the object left
    /// the slip limits and the trial ended (`sim::trial`, step 5; the figures above are
    /// then those of that step).
    pub(super) left_limits_at: Option<(f64, Phase)>,
}

impl TrialOutcome {
    /// The verdict of phase 6 on `end`. Held means both fingers touch the object and are
    /// not at their closed stop (gap over `min_gap_m`: closed past the object, or on
    /// nothing). Not held is `dropped` (with the fall-off time); held when the object left
    /// the slip limits (`max_slip_m`, `max_slip_angle_rad` since the end of closing, at any
    /// step of the carry) is `slipped`; held within them to the end of the shake is a
    /// success if the object rose at least `min_rise_m`, `dropped` if not. Records the
    /// figures of `end` too.
    pub(super) fn judge(&mut self, end: &EndOfShake, p: &TrialParams) {
        let (touching, gap, rise) = (end.touching, end.gap_m, end.rise_m);
        let (slip, slip_angle) = (end.slip_m, end.slip_angle_rad);
        self.fingers_touching = touching;
        self.final_gap_m = Some(gap);
        self.rise_m = Some(rise);
        self.slip_m = Some(slip);
        self.slip_angle_rad = Some(slip_angle);
        self.left_limits_time_s = end.left_limits_at.map(|(t, _)| t);
        self.left_limits_phase = end.left_limits_at.map(|(_, phase)| phase);

        let mut why = Vec::new();
        if !(touching[0] && touching[1]) {
            why.push(format!("fingers touching {touching:?}"));
        }
        if gap <= p.min_gap_m {
            why.push(format!("fingers shut (gap {gap:.4} m)"));
        }
        let held = why.is_empty();
        if let (true, Some((t, phase))) = (held, end.left_limits_at) {
            let mut slips = Vec::new();
            if slip >= p.max_slip_m {
                slips.push(format!("slip {slip:.4} m"));
            }
            if slip_angle >= p.max_slip_angle_rad {
                slips.push(format!("turned {:.1}°", slip_angle.to_degrees()));
            }
            self.status = TrialStatus::Slipped;
            self.reason = format!(
                "{} in the {} at {t:.3} s after the start of the lift, the trial ended there",
                slips.join(", "),
                phase_name(phase)
            );
            return;
        }
        if rise < p.min_rise_m {
            why.push(format!("rose {rise:.4} m"));
        }
        if why.is_empty() {
            self.status = TrialStatus::Success;
            self.success = true;
            return;
        }
        self.status = TrialStatus::Dropped;
        self.reason = why.join(", ");
        let ended = end.left_limits_at.is_some();
        if ended && end.untouched_at_close {
            self.reason = format!(
                "no finger touched the object at the end of closing, the trial ended in \
                 the lift: {}",
                self.reason
            );
        }
        if let Some((t, phase)) = end.fall_off {
            self.fall_off_time_s = Some(t);
            self.fall_off_phase = Some(phase);
            if ended {
                self.reason = format!(
                    "fell out of the grip in the {} at {t:.3} s after the start of the \
                     lift: {}",
                    phase_name(phase),
                    self.reason
                );
            }
        }
    }
}

/// What makes a simulation a measurement, judged after the verdict.
pub(super) struct Validity {
    /// Deepest interpenetration of the object with anything, metres.
    pub(super) max_penetration_m: f64,
    /// Largest mean grip force of one finger on the object over the settle window,
    /// newtons.
    pub(super) max_finger_force_n: f64,
    /// The URDF effort of the weaker finger, newtons (infinite when unspecified).
    pub(super) effort_n: f64,
}

impl TrialOutcome {
    /// Turns the verdict into `invalid` when the simulation is not a measurement: the
    /// object interpenetrated something deeper than `max_valid_penetration_m`, or a finger
    /// pushed on it harder than (1 + `max_force_overshoot`) × the URDF effort. The verdict
    /// it replaces is kept in `status_if_valid`, the reason says what broke.
    pub(super) fn check_validity(&mut self, v: &Validity, p: &TrialParams) {
        let mut why = Vec::new();
        if v.max_penetration_m > p.max_valid_penetration_m {
            why.push(format!(
                "interpenetration {:.4} m over {:.4} m{}",
                v.max_penetration_m,
                p.max_valid_penetration_m,
                match self.max_penetration_phase {
                    Some(ph) => format!(" (in the {})", phase_name(ph)),
                    None => String::new(),
                }
            ));
        }
        let force_limit = v.effort_n * (1.0 + p.max_force_overshoot);
        if v.max_finger_force_n > force_limit {
            why.push(format!(
                "finger force {:.1} N over {:.1} N",
                v.max_finger_force_n, force_limit
            ));
        }
        if why.is_empty() {
            return;
        }
        self.status_if_valid = Some(self.status);
        self.status = TrialStatus::Invalid;
        self.success = false;
        self.reason = if self.reason.is_empty() {
            why.join(", ")
        } else {
            format!(
                "{}; the verdict would have been: {}",
                why.join(", "),
                self.reason
            )
        };
    }
}

/// The snake_case name of a phase (its serde name).
fn phase_name(p: Phase) -> &'static str {
    match p {
        Phase::Settle => "settle",
        Phase::Approach => "approach",
        Phase::Close => "close",
        Phase::Lift => "lift",
        Phase::Hold => "hold",
        Phase::Shake => "shake",
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn end(gap_m: f64, touching: [bool; 2]) -> EndOfShake {
        EndOfShake {
            touching,
            gap_m,
            rise_m: 0.1,
            untouched_at_close: false,
            slip_m: 0.005,
            slip_angle_rad: 0.05,
            fall_off: None,
            left_limits_at: None,
        }
    }

    #[test]
    fn a_thin_object_held_by_both_fingers_is_a_success_and_shut_fingers_are_not() {
        let p = TrialParams::default();
        // A 7 mm wine-glass stem between the pads, both touching: held.
        let mut out = TrialOutcome::new(TrialStatus::Dropped);
        out.judge(&end(0.007, [true, true]), &p);
        assert_eq!(out.status, TrialStatus::Success, "{}", out.reason);
        // Fingers at their closed stop, both pads touching the object's sides: not held.
        let mut out = TrialOutcome::new(TrialStatus::Dropped);
        out.judge(&end(0.0004, [true, true]), &p);
        assert_eq!(out.status, TrialStatus::Dropped);
        assert!(out.reason.contains("fingers shut"), "{}", out.reason);
        // A gap with one finger off the object: not held either.
        let mut out = TrialOutcome::new(TrialStatus::Dropped);
        out.judge(&end(0.007, [true, false]), &p);
        assert_eq!(out.status, TrialStatus::Dropped);
        assert!(out.reason.contains("fingers touching"), "{}", out.reason);
    }

    #[test]
    fn leaving_the_slip_limits_ends_as_slipped_when_held_and_dropped_when_not() {
        let p = TrialParams::default();
        // Held by both pads when the centre of mass reached 2.1 cm from where it was at the
        // end of closing, half-way up the lift (risen 5 cm only): slipped, not dropped.
        let mut left = end(0.05, [true, true]);
        left.slip_m = 0.021;
        left.rise_m = 0.05;
        left.left_limits_at = Some((0.25, Phase::Lift));
        let mut out = TrialOutcome::new(TrialStatus::Dropped);
        out.judge(&left, &p);
        assert_eq!(out.status, TrialStatus::Slipped, "{}", out.reason);
        assert!(
            out.reason.contains("slip 0.0210 m in the lift"),
            "{}",
            out.reason
        );
        // Turned past 20° in the hand in the shake, still held: slipped too.
        let mut turned = end(0.05, [true, true]);
        turned.slip_angle_rad = 21f64.to_radians();
        turned.left_limits_at = Some((3.1, Phase::Shake));
        let mut out = TrialOutcome::new(TrialStatus::Dropped);
        out.judge(&turned, &p);
        assert_eq!(out.status, TrialStatus::Slipped, "{}", out.reason);
        assert!(out.reason.contains("turned 21.0°"), "{}", out.reason);
        // Out of the pads when it left the limits: dropped, with its fall-off.
        let mut fell = end(0.0, [false, false]);
        fell.slip_m = 0.03;
        fell.fall_off = Some((0.2, Phase::Lift));
        fell.left_limits_at = Some((0.21, Phase::Lift));
        let mut out = TrialOutcome::new(TrialStatus::Dropped);
        out.judge(&fell, &p);
        assert_eq!(out.status, TrialStatus::Dropped);
        assert!(
            out.reason.starts_with("fell out of the grip in the lift"),
            "{}",
            out.reason
        );
        // Held within the limits to the end but never lifted 8 cm: dropped.
        let mut low = end(0.05, [true, true]);
        low.rise_m = 0.01;
        let mut out = TrialOutcome::new(TrialStatus::Success);
        out.judge(&low, &p);
        assert_eq!(out.status, TrialStatus::Dropped);
        assert!(out.reason.contains("rose 0.0100 m"), "{}", out.reason);
    }
}
