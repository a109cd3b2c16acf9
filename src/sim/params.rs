//! [`TrialParams`]: the tuning of a physics trial, its defaults and their validation.

use crate::sim::error::SimError;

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
    /// Solver substeps (rapier `num_solver_iterations`) per step (default 8). Raised from 4
    /// together with `contact_natural_frequency_hz` (README, "Physics verdicts": contact
    /// stiffness and substep rate together).
    pub substeps: usize,
    /// rapier `length_unit`, metres (default 0.1: tabletop scale, pitfall 7 of the note).
    pub length_unit_m: f64,
    /// Contact natural frequency, Hz (default 240; rapier's 30 Hz is too soft, pitfall 1).
    /// A contact's stiffness is m_eff (2π f)² with m_eff the pair's reduced mass at the
    /// contact, so a 0.05 kg pair is 28 kN/m at 120 Hz and 114 kN/m at 240 Hz. The frequency
    /// only pays with the substep rate raised with it (f · dt / substeps kept at 1/8, as
    /// 120 Hz with 4 substeps of 1/240 s): 240 Hz with 4 substeps gave more invalid trials,
    /// 240 Hz with 8 fewer (README, "Physics verdicts"). Contacts with the fixed table keep
    /// rapier's own `static_contact_softness` (60 Hz): raised to this frequency too, the
    /// table's contacts gave more invalid trials on both seeds of `physics_validation`
    /// (56 → 58 and 53 → 61) and fewer successes (294 → 290, 299 → 295).
    pub contact_natural_frequency_hz: f64,
    /// Speculative contact distance, metres (default 0.005; rapier's own is 0.02 ×
    /// `length_unit`, 2 mm here): shape pairs closer than this at the start of a step get
    /// contact constraints for that step. A contact that appears inside a step (a pad
    /// sliding onto the next convex piece, an object turning in the grip in the shake,
    /// where points move up to 3 mm a step) is otherwise found only after it has sunk in.
    /// Measured on `experiments/physics_validation.toml` (README, "Physics verdicts"):
    /// 2 → 5 mm took invalid trials from 112 to 103 (seed 2017) and 131 to 113 (seed 2018),
    /// successes from 274 to 281 and 261 to 287; 10 and 20 mm gained little more and cost
    /// more narrow-phase work.
    pub prediction_distance_m: f64,
    /// Settle: the object counts as at rest when its fastest point's mean speed over the
    /// settle window is below this, m/s (default 0.01).
    pub settle_speed_m_s: f64,
    /// Settle: the window of that mean speed, seconds (default 0.05).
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
    /// Guarded approach: stop the approach at the first contact of the gripper with the
    /// object or the table and close from there (default false: drive the palm to the
    /// grasp pose whatever it meets). Measured on `experiments/physics_validation.toml`
    /// (README, "Physics verdicts"): with the guard 44 of 111 trials are invalid, without
    /// it 39, so it does not address the deep contacts and stays off.
    pub guarded_approach: bool,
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
    /// Success: largest slip of the centre of mass relative to the palm since the end of
    /// closing, at any step of lift, hold and shake, metres (default 0.02). The first step
    /// past it ends the trial (`sim::trial`, step 5).
    pub max_slip_m: f64,
    /// Success: largest rotation relative to the palm since the end of closing, at any step
    /// of lift, hold and shake, radians (default 20° = 0.349); the first step past it ends
    /// the trial too.
    pub max_slip_angle_rad: f64,
    /// Success: the fingers must not be at their closed stop, where they end when they close
    /// past the object or on nothing: the finger gap at the end must be over this, metres
    /// (default 0.001; the stop is at gap 0, and a pad sinks well under 1 mm into what it
    /// holds). Any gap above it is an object between the pads, however thin (a 7 mm stem).
    pub min_gap_m: f64,
    /// Friction of the finger pads (rubber), unitless (default 1.0). Contacts use the
    /// `Min` combine rule, so the object's own friction governs unless it is higher.
    pub finger_friction: f64,
    /// Friction of the table top, unitless (default 1.0; `Min` rule as above).
    pub table_friction: f64,
    /// Friction sweep: when set, fingers and object both get exactly this coefficient (rule
    /// `Min`), so the finger–object contact has exactly this friction (default `None`).
    pub friction_override: Option<f64>,
    /// Arm: largest force of the servo that carries the palm to its scripted pose, per
    /// translation axis of the palm's target frame, newtons (default 50: 4 × the 12 N the
    /// heaviest object of `objects/`, 0.6 kg, and the gripper need in the lift and shake).
    pub arm_max_force_n: f64,
    /// Arm: largest torque of that servo per rotation axis, newton metres (default 5).
    pub arm_max_torque_n_m: f64,
    /// Mass given to each finger body, kilograms, replacing the URDF's (default `Some(0.1)`:
    /// the soft-contact pitfall; also evens out the Franka hand's 0.015/0.15 kg typo).
    /// `None` keeps the URDF inertials.
    pub finger_mass_kg: Option<f64>,
    /// Validity: deepest interpenetration of the object with anything that still counts as
    /// a measurement, metres (default 0.002). A deeper one makes the trial `invalid`.
    pub max_valid_penetration_m: f64,
    /// Validity: how far one finger's normal force on the object may exceed the URDF
    /// effort, as a fraction (default 0.10); beyond it the trial is `invalid`.
    pub max_force_overshoot: f64,
    /// Check every finger contact's normal before the solver uses it: refuse a normal that
    /// flips from the step before, and correct one whose depth the shapes contradict, with
    /// the exact separating-axis overlap (`sim::contacts`; default true). Off, rapier's own
    /// manifolds go to the solver as they are: on `physics_validation` 68 / 63 / 81
    /// `invalid` trials (seeds 2017 / 2018 / 2019) instead of 23 / 22 / 25 (README,
    /// "Physics verdicts").
    pub finger_normal_check: bool,
}

impl Default for TrialParams {
    fn default() -> Self {
        TrialParams {
            dt_s: 1.0 / 240.0,
            substeps: 8,
            length_unit_m: 0.1,
            contact_natural_frequency_hz: 240.0,
            prediction_distance_m: 0.005,
            settle_speed_m_s: 0.01,
            settle_window_s: 0.05,
            max_settle_time_s: 1.0,
            pregrasp_distance_m: 0.05,
            opening_margin_m: 0.02,
            approach_speed_m_s: 0.1,
            guarded_approach: false,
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
            min_gap_m: 0.001,
            finger_friction: 1.0,
            table_friction: 1.0,
            friction_override: None,
            arm_max_force_n: 50.0,
            arm_max_torque_n_m: 5.0,
            finger_mass_kg: Some(0.1),
            max_valid_penetration_m: 0.002,
            max_force_overshoot: 0.10,
            finger_normal_check: true,
        }
    }
}

impl TrialParams {
    /// Checks that every field is in range: rates, speeds and forces positive, times,
    /// distances, angles and frictions finite and ≥ 0, at least one substep.
    ///
    /// # Errors
    /// [`SimError::InvalidParams`] naming the first field out of range.
    pub fn validate(&self) -> Result<(), SimError> {
        let positive = [
            ("dt_s", self.dt_s),
            ("length_unit_m", self.length_unit_m),
            (
                "contact_natural_frequency_hz",
                self.contact_natural_frequency_hz,
            ),
            ("prediction_distance_m", self.prediction_distance_m),
            ("approach_speed_m_s", self.approach_speed_m_s),
            ("closing_speed_m_s", self.closing_speed_m_s),
            ("grip_force_n", self.grip_force_n),
            ("lift_speed_m_s", self.lift_speed_m_s),
            ("shake_frequency_hz", self.shake_frequency_hz),
            ("arm_max_force_n", self.arm_max_force_n),
            ("arm_max_torque_n_m", self.arm_max_torque_n_m),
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
            ("settle_window_s", self.settle_window_s),
            ("max_settle_time_s", self.max_settle_time_s),
            ("pregrasp_distance_m", self.pregrasp_distance_m),
            ("opening_margin_m", self.opening_margin_m),
            ("max_close_time_s", self.max_close_time_s),
            ("lift_height_m", self.lift_height_m),
            ("hold_time_s", self.hold_time_s),
            ("shake_time_s", self.shake_time_s),
            ("shake_amplitude_m", self.shake_amplitude_m),
            ("shake_angle_rad", self.shake_angle_rad),
            ("finger_friction", self.finger_friction),
            ("table_friction", self.table_friction),
            ("friction_override", self.friction_override.unwrap_or(0.0)),
            ("finger_mass_kg", self.finger_mass_kg.unwrap_or(0.0)),
            ("max_valid_penetration_m", self.max_valid_penetration_m),
            ("max_force_overshoot", self.max_force_overshoot),
            ("min_gap_m", self.min_gap_m),
        ];
        for (field, v) in non_negative {
            if !(v.is_finite() && v >= 0.0) {
                return Err(SimError::InvalidParams {
                    field,
                    reason: format!("must be finite and ≥ 0, got {v}"),
                });
            }
        }
        if self.substeps == 0 {
            return Err(SimError::InvalidParams {
                field: "substeps",
                reason: "must be at least 1".into(),
            });
        }
        if self.finger_mass_kg == Some(0.0) {
            return Err(SimError::InvalidParams {
                field: "finger_mass_kg",
                reason: "must be positive".into(),
            });
        }
        Ok(())
    }
}
