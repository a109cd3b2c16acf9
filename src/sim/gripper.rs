//! A parallel-jaw two-finger gripper loaded from URDF (rapier3d-urdf, urdf-rs underneath).
//!
//! # Which links and axes are what
//! The loader finds, by structure rather than by name:
//! - the two **finger joints**: the URDF's only two `prismatic` joints; they must share a
//!   parent link and move along opposite axes;
//! - the **palm**: that common parent link (the URDF root);
//! - the **fingers**: the two child links; the *leader* is the joint without `<mimic>`.
//!
//! The gripper frame used by [`Grasp`](crate::planner::Grasp) is expressed in the palm
//! frame: `closing` = the leader joint's axis (the leader finger opens along it, both close
//! along it), `approach` = the direction from the palm origin to the finger pads, made
//! orthogonal to `closing`, and the pad-height axis = `closing × approach` (the object's
//! principal axis in a planned grasp). The **TCP** is the midpoint of the two pads' boxes at
//! q = 0; a grasp `position` is where the TCP goes.
//!
//! # Read from the URDF (one source of truth with the planner)
//! - `max_opening_m` = sum of the two joints' `limit upper`: URDF grippers (ours and the
//!   Franka hand) have the pads touching at q = 0, so opening = q_left + q_right.
//! - `finger_pad_height_m` = extent along the pad-height axis of the collision element named
//!   `pad` (ours), or, for a finger without one (the Franka hand), of all its colliders;
//!   the smaller of the two fingers.
//!
//! # URDF fields rapier ignores, and what we do with each
//! rapier3d-urdf 0.36.1 imports links, collision shapes, inertials, joint frames, axes and
//! position limits, and drops the rest:
//! - `<mimic>`: dropped (the follower would stay closed). We recreate the single actuator
//!   of a mimic pair in the trial: both finger joints get stiff force-based position motors
//!   toward **one common target** q*, and q* is lowered at the closing speed but never below
//!   mean(q) − F/k, so the squeeze on the object is bounded by F per finger while a sideways
//!   load on both fingers is carried by the stiff motors, as by the real gear
//!   (`sim::hand`, `Grip`). Only 1:1 mimics (multiplier 1, offset 0) are accepted.
//! - `limit effort`: not applied by rapier. We use it as the cap of the squeeze:
//!   grip force per finger = min(`TrialParams::grip_force_n`, effort).
//! - `limit velocity`: not applied by rapier. We use it as the cap of the closing speed.
//! - `<dynamics damping friction>`: ignored. The force-based velocity motor's own damping
//!   (1e4 N·s/m) dominates any joint damping; the values are kept in [`FingerJoint`] only for
//!   reporting.
//! - `<visual>` meshes: not loaded (no rendering). Collision meshes (Franka STL) are
//!   loaded as their **convex hulls** (`MeshConverter::ConvexHull`): robust contacts,
//!   fast; both Franka meshes are nearly convex.
//! - `<safety_controller>`, `<calibration>`, transmissions: ignored; no effect on a trial.
//! - Friction: URDF has no friction field; the simulator sets the pad friction
//!   (`TrialParams::finger_friction`, rubber).

use std::path::{Path, PathBuf};

use rapier3d::parry::bounding_volume::Aabb;
use rapier3d::prelude::*;
use rapier3d_urdf::urdf_rs;
use rapier3d_urdf::{UrdfLoaderOptions, UrdfRobot};

use crate::planner::PlannerParams;
use crate::planner::select::RobustParams;
use crate::sim::error::GripperLoadError;

/// One finger joint, as read from the URDF.
#[derive(Debug, Clone, PartialEq)]
pub struct FingerJoint {
    /// URDF joint name.
    pub joint_name: String,
    /// URDF child link name (the finger).
    pub link_name: String,
    /// Index of the finger link in the loaded robot.
    pub(crate) link_index: usize,
    /// Index of the joint in the loaded robot.
    pub(crate) joint_index: usize,
    /// Opening direction of this finger in the palm frame (unit; the URDF axis turned by
    /// the joint origin).
    pub axis_in_palm: [f64; 3],
    /// Stroke upper limit, metres (opening of this finger from the closed pose).
    pub upper_m: f64,
    /// URDF `limit effort`, newtons: used as the motor force cap.
    pub effort_n: f64,
    /// URDF `limit velocity`, m/s: used as the cap of the closing speed.
    pub velocity_m_s: f64,
    /// URDF `dynamics damping`, N·s/m (ignored by rapier, reported only).
    pub damping_n_s_m: f64,
    /// Mass from the URDF `<inertial>`, kilograms.
    pub mass_kg: f64,
    /// `Some(leader joint name)` when the URDF has `<mimic>` on this joint.
    pub mimics: Option<String>,
}

/// A loaded parallel-jaw gripper: the rapier template of its links and joints plus the
/// figures the planner and the trial need. Frames: see the module docs.
#[derive(Debug, Clone)]
pub struct Gripper {
    /// The URDF file it was loaded from.
    pub urdf: PathBuf,
    /// URDF robot name.
    pub name: String,
    /// URDF name of the palm link (the common parent of the finger joints).
    pub palm_link: String,
    /// Index of the palm link in the loaded robot.
    pub(crate) palm_index: usize,
    /// The two finger joints: `[leader, follower]`.
    pub fingers: [FingerJoint; 2],
    /// Widest opening between the pads, metres (sum of the joints' upper limits).
    pub max_opening_m: f64,
    /// Finger-pad height along the pad-height axis, metres.
    pub finger_pad_height_m: f64,
    /// `approach` of a grasp, as a unit vector in the palm frame.
    pub approach_in_palm: [f64; 3],
    /// `closing` of a grasp, as a unit vector in the palm frame (the leader's axis).
    pub closing_in_palm: [f64; 3],
    /// Tool centre point (midpoint between the pads) in the palm frame, metres.
    pub tcp_in_palm: [f64; 3],
    /// The rapier links/joints at q = 0 with the palm at the origin (cloned per trial).
    pub(crate) robot: UrdfRobot,
}

impl Gripper {
    /// Loads a parallel-jaw gripper from a URDF file (meshes relative to the file).
    ///
    /// # Errors
    /// [`GripperLoadError`] naming the file and the missing or malformed joint/link.
    pub fn from_urdf(path: impl AsRef<Path>) -> Result<Gripper, GripperLoadError> {
        let urdf = path.as_ref().to_path_buf();
        let options = UrdfLoaderOptions {
            collider_blueprint: ColliderBuilder::default().density(0.0),
            mesh_converter: Some(MeshConverter::ConvexHull),
            enable_joint_collisions: false,
            ..Default::default()
        };
        let (robot, raw) =
            UrdfRobot::from_file(&urdf, options, None).map_err(|e| GripperLoadError::Parse {
                urdf: urdf.clone(),
                message: format!("{e:#}"),
            })?;

        let prismatic: Vec<usize> = raw
            .joints
            .iter()
            .enumerate()
            .filter(|(_, j)| j.joint_type == urdf_rs::JointType::Prismatic)
            .map(|(i, _)| i)
            .collect();
        if prismatic.len() < 2 {
            return Err(GripperLoadError::MissingJoint {
                urdf,
                joint: format!(
                    "two prismatic finger joints (found {}: {:?})",
                    prismatic.len(),
                    prismatic
                        .iter()
                        .map(|&i| raw.joints[i].name.as_str())
                        .collect::<Vec<_>>()
                ),
            });
        }
        if prismatic.len() > 2 {
            return Err(GripperLoadError::NotParallelJaw {
                urdf,
                reason: format!("{} prismatic joints, expected 2", prismatic.len()),
            });
        }
        // Leader first: the joint without <mimic>.
        let (a, b) = (prismatic[0], prismatic[1]);
        let (lead, follow) = if raw.joints[a].mimic.is_some() && raw.joints[b].mimic.is_none() {
            (b, a)
        } else {
            (a, b)
        };

        let palm_name = raw.joints[lead].parent.link.clone();
        if raw.joints[follow].parent.link != palm_name {
            return Err(GripperLoadError::NotParallelJaw {
                urdf,
                reason: format!(
                    "finger joints `{}` and `{}` have different parents `{}` and `{}`",
                    raw.joints[lead].name,
                    raw.joints[follow].name,
                    palm_name,
                    raw.joints[follow].parent.link
                ),
            });
        }
        let link_index = |name: &str| -> Result<usize, GripperLoadError> {
            let raw_index = raw
                .links
                .iter()
                .position(|l| l.name == name)
                .ok_or_else(|| GripperLoadError::MissingLink {
                    urdf: urdf.clone(),
                    link: name.to_string(),
                })?;
            robot
                .links
                .iter()
                .position(|l| l.urdf_link_index == raw_index)
                .ok_or_else(|| GripperLoadError::MissingLink {
                    urdf: urdf.clone(),
                    link: name.to_string(),
                })
        };
        let palm_index = link_index(&palm_name)?;

        let mut fingers = Vec::with_capacity(2);
        let mut pad_boxes = Vec::with_capacity(2);
        for &ji in &[lead, follow] {
            let j = &raw.joints[ji];
            let li = link_index(&j.child.link)?;
            let joint_index = robot
                .joints
                .iter()
                .position(|rj| rj.urdf_joint_index == ji)
                .ok_or_else(|| GripperLoadError::MissingJoint {
                    urdf: urdf.clone(),
                    joint: format!("`{}` (dropped by the loader)", j.name),
                })?;
            if j.limit.upper <= j.limit.lower || j.limit.upper <= 0.0 {
                return Err(GripperLoadError::NotParallelJaw {
                    urdf,
                    reason: format!(
                        "joint `{}` has no positive stroke (limit {}..{})",
                        j.name, j.limit.lower, j.limit.upper
                    ),
                });
            }
            if let Some(m) = &j.mimic {
                let mult = m.multiplier.unwrap_or(1.0);
                let off = m.offset.unwrap_or(0.0);
                if (mult - 1.0).abs() > 1e-9 || off.abs() > 1e-9 {
                    return Err(GripperLoadError::NotParallelJaw {
                        urdf,
                        reason: format!(
                            "mimic on `{}` has multiplier {mult} offset {off}; only 1:1 is supported",
                            j.name
                        ),
                    });
                }
            }
            // Axis in the palm frame: the joint frame of link 1 has X along the URDF axis.
            let frame1 = robot.joints[joint_index].joint.local_frame1;
            let axis = frame1.rotation * Vector::X;
            let link = &robot.links[li];
            if link.colliders.is_empty() {
                return Err(GripperLoadError::NoCollider {
                    urdf,
                    link: j.child.link.clone(),
                });
            }
            let raw_link = &raw.links[link.urdf_link_index];
            // The named pad, when every collision element is a primitive (one collider each,
            // in order); else every collider of the finger.
            let all_primitive = raw_link
                .collision
                .iter()
                .all(|c| !matches!(c.geometry, urdf_rs::Geometry::Mesh { .. }));
            let pad_pos = raw_link
                .collision
                .iter()
                .position(|c| c.name.as_deref() == Some("pad"));
            let pad_colliders: Vec<&Collider> = match (all_primitive, pad_pos) {
                (true, Some(p)) if p < link.colliders.len() => vec![&link.colliders[p].collider],
                _ => link.colliders.iter().map(|c| &c.collider).collect(),
            };
            pad_boxes.push((*link.body.position(), pad_colliders));
            fingers.push(FingerJoint {
                joint_name: j.name.clone(),
                link_name: j.child.link.clone(),
                link_index: li,
                joint_index,
                axis_in_palm: [axis.x as f64, axis.y as f64, axis.z as f64],
                upper_m: j.limit.upper,
                effort_n: j.limit.effort,
                velocity_m_s: j.limit.velocity,
                damping_n_s_m: j.dynamics.as_ref().map_or(0.0, |d| d.damping),
                mass_kg: raw_link.inertial.mass.value,
                mimics: j.mimic.as_ref().map(|m| m.joint.clone()),
            });
        }

        let c = fingers[0].axis_in_palm;
        let f = fingers[1].axis_in_palm;
        let dot = c[0] * f[0] + c[1] * f[1] + c[2] * f[2];
        if dot > -0.999 {
            return Err(GripperLoadError::NotParallelJaw {
                urdf,
                reason: format!(
                    "finger axes {:?} and {:?} are not opposite (dot {dot:.3})",
                    c, f
                ),
            });
        }
        let closing = Vector::new(c[0] as f32, c[1] as f32, c[2] as f32).normalize();

        // Pad centres (palm frame, AABB of the pads in the palm frame's axes).
        let palm_pose = *robot.links[palm_index].body.position();
        let palm_from_world = palm_pose.inverse();
        let centres: Vec<Vector> = pad_boxes
            .iter()
            .map(|(body_pose, cols)| {
                aabb_in(&(palm_from_world * *body_pose), cols, &Pose::IDENTITY).center()
            })
            .collect();
        let tcp = (centres[0] + centres[1]) * 0.5;
        let along = tcp - closing * tcp.dot(closing);
        if along.length() < 1e-4 {
            return Err(GripperLoadError::NotParallelJaw {
                urdf,
                reason: "finger pads sit at the palm origin: no approach direction".into(),
            });
        }
        let approach = along.normalize();
        let height_axis = closing.cross(approach);
        // Gripper frame (x = height, y = closing, z = approach) from the palm frame.
        let gripper_from_palm = Pose::from_rotation(
            Rotation::from_mat3(&Mat3::from_cols(height_axis, closing, approach)).inverse(),
        );
        let pad_height = pad_boxes
            .iter()
            .map(|(body_pose, cols)| {
                let bb = aabb_in(&(palm_from_world * *body_pose), cols, &gripper_from_palm);
                (bb.maxs.x - bb.mins.x) as f64
            })
            .fold(f64::INFINITY, f64::min);

        let max_opening_m = fingers[0].upper_m + fingers[1].upper_m;
        let fingers: [FingerJoint; 2] = fingers.try_into().expect("exactly two fingers pushed");
        Ok(Gripper {
            urdf,
            name: raw.name.clone(),
            palm_link: palm_name,
            palm_index,
            fingers,
            max_opening_m,
            finger_pad_height_m: pad_height,
            approach_in_palm: [approach.x as f64, approach.y as f64, approach.z as f64],
            closing_in_palm: [closing.x as f64, closing.y as f64, closing.z as f64],
            tcp_in_palm: [tcp.x as f64, tcp.y as f64, tcp.z as f64],
            robot,
        })
    }

    /// Our own gripper, `objects/grippers/parallel_jaw.urdf` in this crate.
    pub fn default_urdf_path() -> PathBuf {
        Path::new(env!("CARGO_MANIFEST_DIR")).join("objects/grippers/parallel_jaw.urdf")
    }

    /// The planner's gripper figures from this URDF: G_r (step 5) = `max_opening_m`, the
    /// window height (step 6) = `finger_pad_height_m`, and the robust selection's finger and
    /// palm envelope ([`Gripper::robust_envelope`]); everything else at its default.
    // The planner's other fields (added by the planner work) keep their defaults.
    #[allow(clippy::needless_update)]
    pub fn planner_params(&self) -> PlannerParams {
        PlannerParams {
            gripper_range_m: self.max_opening_m,
            finger_pad_height_m: self.finger_pad_height_m,
            robust: self.robust_envelope(),
            ..Default::default()
        }
    }

    /// The robust selection's gripper envelope ([`RobustParams`]' `finger_*` and `palm_*`)
    /// from the colliders at q = 0, in the grasp frame (origin at the TCP; `approach`,
    /// `closing`, pad axis): the leader finger's box (all its colliders: thickness along
    /// `closing` from its inner face, tip ahead of and base behind the TCP along `approach`)
    /// and the palm's (its depth from its back to the finger base, its half-extents along
    /// `closing` and the pad axis), each rounded to a whole micrometre (the colliders are
    /// single precision). The other fields keep their defaults.
    pub fn robust_envelope(&self) -> RobustParams {
        let v = |a: [f64; 3]| Vector::new(a[0] as f32, a[1] as f32, a[2] as f32);
        let (closing, approach) = (v(self.closing_in_palm), v(self.approach_in_palm));
        let height_axis = closing.cross(approach);
        // Grasp frame (x = pad axis, y = closing, z = approach), origin at the TCP.
        let rotation =
            Rotation::from_mat3(&Mat3::from_cols(height_axis, closing, approach)).inverse();
        let grasp_from_palm = Pose::from_parts(-(rotation * v(self.tcp_in_palm)), rotation);
        let palm_from_world = self.robot.links[self.palm_index].body.position().inverse();
        let aabb_of = |link: usize| {
            let link = &self.robot.links[link];
            let colliders: Vec<&Collider> = link.colliders.iter().map(|c| &c.collider).collect();
            aabb_in(
                &(palm_from_world * *link.body.position()),
                &colliders,
                &grasp_from_palm,
            )
        };
        let finger = aabb_of(self.fingers[0].link_index);
        let palm = aabb_of(self.palm_index);
        let um = |m: f32| (m as f64 * 1e6).round() / 1e6;
        RobustParams {
            finger_thickness_m: um(finger.maxs.y - finger.mins.y),
            finger_tip_m: um(finger.maxs.z),
            finger_base_m: um(-finger.mins.z),
            palm_depth_m: um((finger.mins.z - palm.mins.z).max(0.0)),
            palm_half_width_m: um(palm.mins.y.abs().max(palm.maxs.y.abs())),
            palm_half_height_m: um(palm.mins.x.abs().max(palm.maxs.x.abs())),
            ..RobustParams::default()
        }
    }
}

/// AABB, in the frame `out_from_palm`, of colliders whose local poses are relative to a body
/// at `palm_from_body`.
fn aabb_in(palm_from_body: &Pose, colliders: &[&Collider], out_from_palm: &Pose) -> Aabb {
    let mut bb = Aabb::new_invalid();
    for c in colliders {
        // An unattached collider's `position()` is its pose relative to its future parent.
        let pose = *out_from_palm * *palm_from_body * *c.position();
        bb.merge(&c.shape().compute_aabb(&pose));
    }
    bb
}

#[cfg(test)]
mod tests {
    use super::*;
    use approx::assert_abs_diff_eq;

    fn franka() -> PathBuf {
        Path::new(env!("CARGO_MANIFEST_DIR"))
            .join("objects/grippers/franka_panda_hand/panda_hand.urdf")
    }

    #[test]
    fn our_urdf_gives_the_planner_defaults() {
        let g = Gripper::from_urdf(Gripper::default_urdf_path()).expect("our gripper loads");
        assert_eq!(g.palm_link, "palm");
        assert_eq!(g.fingers[0].joint_name, "left_finger_joint");
        assert_eq!(g.fingers[1].mimics.as_deref(), Some("left_finger_joint"));
        assert_abs_diff_eq!(g.max_opening_m, 0.085, epsilon = 1e-9);
        assert_abs_diff_eq!(g.finger_pad_height_m, 0.02, epsilon = 1e-6);
        let p = g.planner_params();
        let d = PlannerParams::default();
        assert_abs_diff_eq!(p.gripper_range_m, d.gripper_range_m, epsilon = 1e-9);
        assert_abs_diff_eq!(p.finger_pad_height_m, d.finger_pad_height_m, epsilon = 1e-6);
        // Frame: approach +Z, closing +Y, TCP at the pad centre 0.085 m ahead of the flange.
        for (got, want) in g.approach_in_palm.iter().zip([0.0, 0.0, 1.0]) {
            assert_abs_diff_eq!(*got, want, epsilon = 1e-6);
        }
        for (got, want) in g.closing_in_palm.iter().zip([0.0, 1.0, 0.0]) {
            assert_abs_diff_eq!(*got, want, epsilon = 1e-6);
        }
        for (got, want) in g.tcp_in_palm.iter().zip([0.0, 0.0, 0.085]) {
            assert_abs_diff_eq!(*got, want, epsilon = 1e-6);
        }
        assert_abs_diff_eq!(g.fingers[0].mass_kg, 0.1);
        assert_abs_diff_eq!(g.fingers[1].mass_kg, 0.1);
        // The robust selection's envelope: the URDF's finger (8 mm pad and 8 mm stem beside
        // it, 55 mm from the joint to the tip) and palm block (40 × 120 × 40 mm), which are
        // RobustParams' defaults.
        let e = g.robust_envelope();
        let d = RobustParams::default();
        assert_abs_diff_eq!(e.finger_thickness_m, 0.016, epsilon = 1e-6);
        assert_abs_diff_eq!(e.finger_tip_m, 0.01, epsilon = 1e-6);
        assert_abs_diff_eq!(e.finger_base_m, 0.045, epsilon = 1e-6);
        assert_abs_diff_eq!(e.palm_depth_m, 0.04, epsilon = 1e-6);
        assert_abs_diff_eq!(e.palm_half_width_m, 0.06, epsilon = 1e-6);
        assert_abs_diff_eq!(e.palm_half_height_m, 0.02, epsilon = 1e-6);
        // Rounded to micrometres, they are the defaults exactly.
        assert_eq!(e, d);
        assert_eq!(p.robust, e);
    }

    #[test]
    fn franka_hand_loads_with_its_quirks() {
        let g = Gripper::from_urdf(franka()).expect("Franka hand loads");
        assert_eq!(g.palm_link, "panda_hand");
        assert_eq!(g.fingers[0].joint_name, "panda_finger_joint1");
        assert_eq!(g.fingers[1].mimics.as_deref(), Some("panda_finger_joint1"));
        assert_abs_diff_eq!(g.max_opening_m, 0.08, epsilon = 1e-9);
        // Finger mesh box 0.021 x 0.026 x 0.054 m: height along x.
        assert!(
            (0.015..0.03).contains(&g.finger_pad_height_m),
            "pad height {}",
            g.finger_pad_height_m
        );
        assert_abs_diff_eq!(g.approach_in_palm[2], 1.0, epsilon = 1e-6);
        assert_abs_diff_eq!(g.closing_in_palm[1].abs(), 1.0, epsilon = 1e-6);
        // The upstream mass asymmetry (0.015 vs 0.15 kg) is read as is.
        assert_abs_diff_eq!(g.fingers[0].mass_kg, 0.015);
        assert_abs_diff_eq!(g.fingers[1].mass_kg, 0.15);
        assert_abs_diff_eq!(g.fingers[0].effort_n, 20.0);
    }

    #[test]
    fn errors_name_file_and_joint() {
        let dir = tempfile::tempdir().expect("temp dir");
        let path = dir.path().join("one_finger.urdf");
        std::fs::write(
            &path,
            r#"<robot name="x">
              <link name="palm"><collision><geometry><box size="0.1 0.1 0.1"/></geometry></collision></link>
              <link name="f"><collision><geometry><box size="0.01 0.01 0.01"/></geometry></collision></link>
              <joint name="j" type="prismatic"><parent link="palm"/><child link="f"/>
                <axis xyz="0 1 0"/><limit lower="0" upper="0.04" effort="10" velocity="0.1"/></joint>
            </robot>"#,
        )
        .expect("write");
        let err = Gripper::from_urdf(&path).expect_err("one finger is not a gripper");
        let msg = err.to_string();
        assert!(
            matches!(err, GripperLoadError::MissingJoint { .. }),
            "{msg}"
        );
        assert!(
            msg.contains("one_finger.urdf") && msg.contains("prismatic"),
            "{msg}"
        );

        let missing = dir.path().join("nope.urdf");
        let err = Gripper::from_urdf(&missing).expect_err("no file");
        assert!(err.to_string().contains("nope.urdf"));
    }
}
