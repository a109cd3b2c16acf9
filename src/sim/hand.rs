//! The gripper in the trial's world: its URDF links placed at a palm pose with the fingers
//! open, the palm carried by a force-limited arm servo toward a kinematic "mocap" body the
//! trial drives (shared/notes/rapier-0.36.md, pitfall 3), the finger motors that emulate the
//! URDF `<mimic>` ([`Grip`]), and what the trial reads off the hand (finger coordinates and
//! closing directions, gap, object pose relative to the palm).

use rapier3d::parry::query::intersection_test;
use rapier3d::prelude::*;

use crate::geom::{Isometry3, Point3, Vector3};
use crate::sim::error::SimError;
use crate::sim::gripper::Gripper;
use crate::sim::params::TrialParams;
use crate::sim::world::{Sim, from_pose, to_pose, to_vec};

/// The gripper's handles in one world.
pub(super) struct Hand {
    /// The collider-less kinematic body the arm servo pulls the palm to; the trial drives it.
    mocap: RigidBodyHandle,
    palm: RigidBodyHandle,
    /// `[leader, follower]` finger bodies.
    fingers: [RigidBodyHandle; 2],
    joints: [ImpulseJointHandle; 2],
    /// Colliders of each finger.
    pub(super) finger_colliders: [Vec<ColliderHandle>; 2],
    /// Every gripper collider (palm and fingers).
    pub(super) colliders: Vec<ColliderHandle>,
    /// Opening axis of each finger, palm frame.
    axes_in_palm: [Vector3; 2],
    /// Position of each finger's link origin at q = 0, palm frame.
    finger_origin_in_palm: [Vector3; 2],
    /// The physics step, seconds.
    pub(super) dt_s: f64,
}

/// The emulated single-actuator parallel jaw (URDF `<mimic>`): both fingers track one
/// target coordinate `target_q` with stiff force-based position motors, and the target is
/// lowered at the closing speed but never below `q_mean − force / stiffness`, so that the
/// mean squeeze of the two fingers is at most `force` newtons while a load pushing both
/// fingers sideways is carried by the stiff motors (like the real gear), not by the squeeze.
pub(super) struct Grip {
    /// Common joint target, metres.
    target_q: f64,
    /// `Some((speed m/s, squeeze N))` while closing/holding an object; `None` = hold open.
    squeeze: Option<(f64, f64)>,
    /// Motor stiffness, N/m.
    stiffness: f64,
    /// Motor damping, N·s/m.
    damping: f64,
    /// Motor force cap per finger, N: the URDF effort (the actuator's strength; the squeeze
    /// is the smaller `force`).
    max_force: f64,
    /// Whether the target sits at the squeeze-force floor (the fingers push with F).
    pub(super) at_force_limit: bool,
}

impl Grip {
    /// Fingers held open at `q_m` each, metres, by motors capped at `effort_n` per finger
    /// (the URDF effort: no finger pushes harder than its actuator can).
    pub(super) fn open(q_m: f64, effort_n: f64) -> Grip {
        Grip {
            target_q: q_m,
            squeeze: None,
            stiffness: GRIP_STIFFNESS_N_M,
            damping: GRIP_DAMPING_N_S_M,
            max_force: effort_n,
            at_force_limit: false,
        }
    }

    /// Fingers closing from `q_m` each at `speed_m_s`, squeezing with at most `force_n` per
    /// finger, the motors capped at `effort_n`.
    pub(super) fn closing(q_m: f64, speed_m_s: f64, force_n: f64, effort_n: f64) -> Grip {
        Grip {
            squeeze: Some((speed_m_s, force_n)),
            ..Grip::open(q_m, effort_n)
        }
    }
}

/// A finger within this of a joint limit counts as at it ([`Sim::finger_loads`]), metres.
const AT_LIMIT_M: f64 = 1.0e-4;

/// Stiffness of the emulated gear, N/m: a 1.4 N sideways load shifts the fingers 0.07 mm.
pub(super) const GRIP_STIFFNESS_N_M: f64 = 5.0e3;
/// Damping of the finger motors, N·s/m (about critical for 0.1 kg fingers).
pub(super) const GRIP_DAMPING_N_S_M: f64 = 40.0;

/// Stiffness of the arm's translation servo, N/m: 0.3 mm lag for a 6 N load (the 0.6 kg
/// vase accelerated at 1 g).
pub(super) const ARM_STIFFNESS_N_M: f64 = 2.0e4;
/// Damping of the arm's translation servo, N·s/m (about critical for the 0.7 kg gripper
/// with a 0.6 kg object).
pub(super) const ARM_DAMPING_N_S_M: f64 = 300.0;
/// Stiffness of the arm's rotation servo, N·m/rad: 0.02° lag for the shake's 0.2 N·m.
pub(super) const ARM_STIFFNESS_N_M_RAD: f64 = 500.0;
/// Damping of the arm's rotation servo, N·m·s/rad (about critical for 3e-3 kg·m²).
pub(super) const ARM_DAMPING_N_M_S_RAD: f64 = 3.0;

/// The arm between the mocap and the palm: no locked axis, a force-based position servo on
/// each of the six axes of the mocap frame toward the mocap pose, each capped at
/// `arm_max_force_n` (translations) or `arm_max_torque_n_m` (rotations). A real arm has a
/// bounded wrench: whatever the scripted path runs into, the palm pushes with at most that,
/// instead of the unbounded force of a weld to a kinematic body (README, "Physics verdicts").
fn arm_joint(p: &TrialParams) -> GenericJoint {
    let mut b = GenericJointBuilder::new(JointAxesMask::empty()).contacts_enabled(false);
    for (axis, linear) in [
        (JointAxis::LinX, true),
        (JointAxis::LinY, true),
        (JointAxis::LinZ, true),
        (JointAxis::AngX, false),
        (JointAxis::AngY, false),
        (JointAxis::AngZ, false),
    ] {
        let (k, c, cap) = if linear {
            (ARM_STIFFNESS_N_M, ARM_DAMPING_N_S_M, p.arm_max_force_n)
        } else {
            (
                ARM_STIFFNESS_N_M_RAD,
                ARM_DAMPING_N_M_S_RAD,
                p.arm_max_torque_n_m,
            )
        };
        b = b
            .motor_model(axis, MotorModel::ForceBased)
            .motor_position(axis, 0.0, k as f32, c as f32)
            .motor_max_force(axis, cap as f32);
    }
    b.build()
}

// Per-finger loops index several parallel arrays (fingers, axes, origins) at once.
#[allow(clippy::needless_range_loop)]
impl Sim {
    /// Adds `gripper` with its palm at `world_from_palm` and the fingers held by `open`
    /// (each at `open.target_q`): links without gravity (an arm carries them), finger masses
    /// from `p.finger_mass_kg`, pad friction from `p`, the palm on the arm servo to the mocap.
    pub(super) fn insert_gripper(
        &mut self,
        gripper: &Gripper,
        world_from_palm: &Isometry3,
        open: &Grip,
        p: &TrialParams,
    ) -> Hand {
        let q_open = open.target_q;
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
                let col = &mut self.world.colliders[c.handle];
                if let Some(k) = finger_ids.iter().position(|&f| f == li) {
                    finger_colliders[k].push(c.handle);
                    if p.finger_normal_check {
                        col.set_active_hooks(ActiveHooks::MODIFY_SOLVER_CONTACTS);
                    }
                }
                col.set_friction(finger_friction);
                col.set_friction_combine_rule(CoefficientCombineRule::Min);
            }
        }
        let mocap = self.world.bodies.insert(
            RigidBodyBuilder::kinematic_position_based()
                .pose(to_pose(world_from_palm))
                .build(),
        );
        self.world.insert_impulse_joint(mocap, palm, arm_joint(p));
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
        self.drive_fingers(&hand, open);
        hand
    }

    /// What the gripper touches at its current pose: `Some("table")`, `Some("object")`, or
    /// `None`. Exact shape intersection tests, nothing is stepped.
    pub(super) fn pregrasp_collision(&self, hand: &Hand) -> Result<Option<&'static str>, SimError> {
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

    /// Sets both finger motors to the grip: force-based position motors toward its target.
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
    pub(super) fn squeeze(&mut self, hand: &Hand, grip: &mut Grip) {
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

    /// What each finger pushed with along its closing direction over the last step, newtons:
    /// the finger's momentum balance along its joint axis, which carries only the motor, the
    /// joint limit and what the finger touches (the links have no gravity):
    /// `load = −m (v − v_before)·c / dt − F_motor`, with `c` the closing direction, `m` the
    /// finger's mass and `F_motor` the force-based position motor's law at the step's end
    /// state along the opening axis (`stiffness (target − q) + damping (target_vel − q̇)`,
    /// capped at its `max_force`; negative while it squeezes). `None` for a finger at a joint
    /// limit, whose force the balance does not see. `Sim::finger_velocities` holds each
    /// finger body's velocity before the step and is left at its velocity after it.
    ///
    /// This is the grip force of the validity bound rather than the contact impulses of the
    /// finger–object pairs (`ContactPair::total_impulse`): in the shake those disagree with
    /// the object's own momentum change by 15–35 N a finger while this balance agrees with
    /// it to about 1 N (README, "Physics verdicts").
    pub(super) fn finger_loads(&mut self, hand: &Hand, closing: &[Vector3; 2]) -> [Option<f64>; 2] {
        let q = self.finger_q(hand);
        let palm = &self.world.bodies[hand.palm];
        let mut loads = [None; 2];
        for k in 0..2 {
            let finger = &self.world.bodies[hand.fingers[k]];
            let joint = self
                .world
                .impulse_joints
                .get(hand.joints[k])
                .expect("finger joint inserted with the gripper");
            let v = to_vec(finger.linvel());
            let before = std::mem::replace(&mut self.finger_velocities[k], v);
            if let Some(l) = joint.data.limits(JointAxis::LinX)
                && (q[k] <= l.min as f64 + AT_LIMIT_M || q[k] >= l.max as f64 - AT_LIMIT_M)
            {
                continue;
            }
            let opening = -closing[k];
            let q_dot = (v - to_vec(palm.velocity_at_point(finger.center_of_mass()))).dot(&opening);
            let motor = joint
                .data
                .motor(JointAxis::LinX)
                .copied()
                .unwrap_or_default();
            let cap = motor.max_force as f64;
            let f_motor = (motor.stiffness as f64 * (motor.target_pos as f64 - q[k])
                + motor.damping as f64 * (motor.target_vel as f64 - q_dot))
                .clamp(-cap, cap);
            let mass = finger.mass() as f64;
            loads[k] = Some(-mass * (v - before).dot(&closing[k]) / hand.dt_s - f_motor);
        }
        loads
    }

    /// Sends the mocap (and with it, through the arm servo, the palm) toward
    /// `world_from_palm` this step.
    pub(super) fn drive_mocap(&mut self, hand: &Hand, world_from_palm: &Isometry3) {
        self.world.bodies[hand.mocap].set_next_kinematic_position(to_pose(world_from_palm));
    }

    /// The palm's pose now.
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

    /// The closing direction of each finger (toward the other), world frame.
    pub(super) fn closing_directions(&self, hand: &Hand) -> [Vector3; 2] {
        let r = self.world_from_palm(hand).rotation;
        hand.axes_in_palm.map(|a| -(r * a))
    }

    /// Gap between the pads, metres.
    pub(super) fn gap(&self, hand: &Hand) -> f64 {
        let q = self.finger_q(hand);
        (q[0] + q[1]).max(0.0)
    }

    /// The object's body pose relative to the palm.
    pub(super) fn palm_from_body(&self, hand: &Hand) -> Isometry3 {
        self.world_from_palm(hand).inverse() * from_pose(self.world.bodies[self.object].position())
    }

    /// The object's centre of mass in the palm frame, metres.
    pub(super) fn com_in_palm(&self, hand: &Hand) -> Vector3 {
        let com = to_vec(self.world.bodies[self.object].center_of_mass());
        (self.world_from_palm(hand).inverse() * Point3::from(com)).coords
    }

    /// Speed of the object's centre of mass relative to the palm, m/s.
    pub(super) fn relative_speed(&self, hand: &Hand) -> f64 {
        let obj = &self.world.bodies[self.object];
        let palm = &self.world.bodies[hand.palm];
        to_vec(obj.linvel() - palm.velocity_at_point(obj.center_of_mass())).norm()
    }
}
