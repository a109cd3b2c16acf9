//! Unit tests of the trial internals: the profile helpers, the NaN check, input errors,
//! multi-part objects and the f32 ↔ f64 pose conversion.

use rapier3d::prelude::Vector;

use crate::geom::{Isometry3, Point3, UnitQuaternion, Vector3};
use crate::planner::{Grasp, GraspError};
use crate::sim::fixtures::{box_object, cup_object};
use crate::sim::trial::{settle, smoothstep, steps_for};
use crate::sim::world::{Sim, from_pose, to_pose};
use crate::sim::{Gripper, Phase, SimError, TrialParams, run_trial};

#[test]
fn smoothstep_ends_and_steps() {
    assert_eq!(smoothstep(0.0), 0.0);
    assert_eq!(smoothstep(1.0), 1.0);
    assert!((smoothstep(0.5) - 0.5).abs() < 1e-12);
    assert_eq!(steps_for(0.5, 1.0 / 240.0), 120);
}

#[test]
fn a_nan_state_is_an_error_naming_the_step() {
    let object = box_object([0.06, 0.06, 0.12], 0.3, 0.8);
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
    let object = box_object([0.06, 0.06, 0.12], 0.3, 0.8);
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
    let cup = cup_object(0.04, 0.09, 0.004, 16, 0.15, 0.6);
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

/// A contract grasp in the world frame (status ok).
fn grasp_at(position: [f64; 3], approach: [f64; 3], closing: [f64; 3], width: f64) -> Grasp {
    serde_json::from_value(serde_json::json!({
        "schema": "pcagrasp.grasp/1", "status": "ok", "failure": null, "frame": "world",
        "position": position, "approach": approach, "closing": closing,
        "width": width, "xoy_angle": 0.0, "xoz_dz": 0.0, "object_frame": null,
        "camera": [0.6, 0.0, 0.3], "points": 10, "millis": 1.0
    }))
    .expect("valid grasp JSON")
}

#[test]
fn a_finger_closing_on_a_3_mm_wall_does_not_tunnel() {
    // A cup of 16 wedge pieces with a 3 mm wall, grasped across its rim from above: one
    // finger outside the wall, one inside the cup, closing on the wall from both sides.
    let gripper = Gripper::from_urdf(Gripper::default_urdf_path()).expect("loads");
    let (radius, height, wall) = (0.04, 0.09, 0.003);
    let cup = cup_object(radius, height, wall, 16, 0.15, 0.6);
    // The mid-wall radius of the wedge at angle 0 (area-preserving scale not used by the
    // fixture: its polygon corners lie on the circle).
    let mid = radius - wall / 2.0;
    let g = grasp_at(
        [mid, 0.0, height - 0.012],
        [0.0, 0.0, -1.0],
        [1.0, 0.0, 0.0],
        wall,
    );
    // Approach, close, lift and a short hold: the closing on the wall is what is tested (in
    // the default 2 s shake this rim grasp drops the cup).
    let p = TrialParams {
        hold_time_s: 0.5,
        shake_time_s: 0.0,
        ..Default::default()
    };
    let out = run_trial(&cup, &Isometry3::identity(), &g, &gripper, &p).expect("trial runs");
    let pen = out.max_penetration_m.expect("simulated");
    assert!(pen < 0.002, "penetration {pen} m; {out:?}");
    assert_ne!(
        out.status,
        crate::sim::TrialStatus::Invalid,
        "{}",
        out.reason
    );
    // Had a finger passed the wall, the fingers would have shut (gap 0) or closed on a
    // fraction of it; they stop on the 3 mm wall instead. The pads are 20 mm deep across a
    // corner of the 16-gon: the outer pad rests on the corner (r = 40 mm), the inner one on
    // the inner sides 10 mm to either side of it (at 35.0 mm), so the gap is 5.0 mm, less
    // the contacts' sinking.
    let gap = out.closed_gap_m.expect("closed");
    assert!(
        gap > 0.002 && gap < 0.0055,
        "gap at the end of closing {gap} m"
    );
}

#[test]
fn the_grip_force_stays_within_the_urdf_effort() {
    // 20 N asked with a 40 N URDF effort: the largest windowed grip force stays within the
    // effort + 10 % and the mean squeeze is the asked force. 100 N asked: the squeeze is
    // capped at the effort; the motors then have no headroom for the shake's sideways load.
    // Whichever way the windowed grip force comes out, the verdict must follow it: within
    // the bound a success, over it `invalid`, never a success.
    let gripper = Gripper::from_urdf(Gripper::default_urdf_path()).expect("loads");
    let effort = gripper.fingers[0].effort_n.min(gripper.fingers[1].effort_n);
    let object = box_object([0.06, 0.06, 0.12], 0.3, 0.8);
    let g = grasp_at([0.0, 0.0, 0.06], [0.0, 1.0, 0.0], [-1.0, 0.0, 0.0], 0.06);
    for force in [20.0, 100.0] {
        let p = TrialParams {
            grip_force_n: force,
            ..Default::default()
        };
        let out = run_trial(&object, &Isometry3::identity(), &g, &gripper, &p).expect("runs");
        let max = out.max_grip_force_n.expect("simulated");
        // The mean squeeze of the two fingers over the hold is the asked force capped at
        // the effort (the gear carries sideways loads, so one finger may push a few newtons
        // more).
        let hold = out.hold_grip_force_n.expect("held");
        let want = force.min(effort);
        let mean = (hold[0] + hold[1]) / 2.0;
        assert!(
            (mean - want).abs() < 0.1 * want,
            "{force} N asked: hold {hold:?}"
        );
        if max <= 1.1 * effort {
            assert_eq!(
                out.status,
                crate::sim::TrialStatus::Success,
                "{}",
                out.reason
            );
        } else {
            assert_eq!(
                out.status,
                crate::sim::TrialStatus::Invalid,
                "{force} N: {out:?}"
            );
            assert!(out.reason.contains("finger force"), "{}", out.reason);
        }
        if force == 20.0 {
            assert!(max <= 1.1 * effort, "20 N asked: max {max} N; {out:?}");
        }
    }
}

#[test]
fn every_object_settles_on_the_table() {
    // Every object file of objects/, standing at its rest pose, comes to rest (every point
    // slower than 1 cm/s for the settle window) within the settle cap.
    let dir = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("objects");
    let mut files: Vec<_> = std::fs::read_dir(&dir)
        .expect("objects/ exists")
        .filter_map(|e| e.ok().map(|e| e.path()))
        .filter(|p| p.extension().is_some_and(|x| x == "toml"))
        .collect();
    files.sort();
    assert!(files.len() >= 14, "{files:?}");
    let p = TrialParams::default();
    let mut unsettled = Vec::new();
    for f in &files {
        let object = crate::objects::load_object(f).expect("object loads");
        let mut sim = Sim::new(&object, &Isometry3::identity(), &p).expect("valid object");
        let rest = settle(&mut sim, &object, &p).expect("no NaN");
        let at_rest = rest.settled && rest.speed_m_s < p.settle_speed_m_s;
        if !at_rest {
            unsettled.push(format!(
                "{} (settled {}, {:.4} m/s)",
                object.name, rest.settled, rest.speed_m_s
            ));
        }
    }
    // The scanned hulls (cracker box, soup can) stand on their quadrilateral feet
    // (`objects::mesh::with_standing_base`); without them the cracker box rocked at 0.09 m/s
    // at the 1 s cap on the one small triangle of its bottom parry took as its support face.
    assert!(
        unsettled.is_empty(),
        "not at rest after {} s: {unsettled:?}",
        p.max_settle_time_s
    );
}

/// The wine-glass wall piece of `sim::depth::tests` as the whole object, at its recorded body
/// pose, and the finger pad beside it as a fixed box: rapier's own contact generation must
/// see no contact deeper than 0.1 mm. With the hull built about the body origin (its points
/// 0.17–0.19 m away) the narrow phase reported a 17.4 mm deep contact there, and the solver
/// pushed on it.
#[test]
fn a_pad_beside_a_high_wall_piece_gets_no_phantom_contact() {
    use rapier3d::prelude::{ColliderBuilder, RigidBodyBuilder};
    let (piece, body, pad, finger) = crate::sim::depth::tests::wall_piece_and_finger();
    let object = crate::objects::ObjectModel {
        name: "wine_glass wall piece".into(),
        surface: Vec::new(),
        convex_parts: vec![
            piece
                .points()
                .iter()
                .map(|v| Point3::new(v.x as f64, v.y as f64, v.z as f64))
                .collect(),
        ],
        mass_kg: 0.19,
        friction: 0.6,
    };
    let mut sim =
        Sim::new(&object, &from_pose(&body), &TrialParams::default()).expect("valid object");
    let (_, pad) = sim.world.insert(
        RigidBodyBuilder::fixed().pose(finger),
        ColliderBuilder::cuboid(pad.half_extents.x, pad.half_extents.y, pad.half_extents.z),
    );
    // A zero step only runs the collision detection.
    sim.world.integration_parameters.dt = 0.0;
    sim.world.step();
    let pair = sim
        .world
        .narrow_phase
        .contact_pair(sim.object_colliders[0], pad)
        .expect("the pad is within the prediction distance of the piece");
    let deepest = pair
        .manifolds()
        .iter()
        .flat_map(|m| m.points.iter())
        .map(|p| -p.dist)
        .fold(0.0f32, f32::max);
    assert!(deepest < 1e-4, "contact {deepest} m deep");
}

#[test]
fn a_light_object_squeezed_at_the_effort_stays_within_a_millimetre() {
    // The contact spring is m_eff (2π f)² on the pair's reduced mass: a 50 g box between two
    // 0.1 kg fingers squeezed at the 40 N effort sinks F / k deep. At the defaults (240 Hz,
    // 8 substeps) that is 0.6 mm through close, lift and a 0.5 s hold; at the old 120 Hz with
    // 4 substeps the same grasp sinks 2.3 mm, over the validity limit (README, "Physics
    // verdicts": contact stiffness with the substep rate). Both without the finger normal
    // check, which also lowers the old setting's depth (to 1.6 mm: some of it was flipped
    // normals), so that the test measures the spring alone.
    let gripper = Gripper::from_urdf(Gripper::default_urdf_path()).expect("loads");
    let object = box_object([0.06, 0.06, 0.12], 0.05, 0.8);
    let g = grasp_at([0.0, 0.0, 0.06], [0.0, 1.0, 0.0], [-1.0, 0.0, 0.0], 0.06);
    let short = TrialParams {
        grip_force_n: 40.0,
        hold_time_s: 0.5,
        shake_time_s: 0.0,
        finger_normal_check: false,
        ..Default::default()
    };
    let depth = |p: &TrialParams| {
        let out = run_trial(&object, &Isometry3::identity(), &g, &gripper, p).expect("runs");
        let hold = out.hold_grip_force_n.expect("held");
        assert!(hold[0] > 30.0 && hold[1] > 30.0, "squeezed: {hold:?}");
        out.max_finger_penetration_m.expect("simulated")
    };
    let now = depth(&short);
    assert!(now < 0.001, "defaults: {now} m");
    let checked = depth(&TrialParams {
        finger_normal_check: true,
        ..short.clone()
    });
    assert!(
        checked < 0.001,
        "defaults with the normal check: {checked} m"
    );
    let old = depth(&TrialParams {
        contact_natural_frequency_hz: 120.0,
        substeps: 4,
        ..short.clone()
    });
    assert!(old > 0.002, "120 Hz x 4: {old} m");
}

/// A grasp whose fingers close on nothing (beside a box) ends in the lift as `dropped`, once
/// the palm has risen `max_slip_m` without the object: it cannot be held after that. Before,
/// such a trial lifted, held and shook the empty hand to the end, and in `pcagrasp soak`
/// (trials 8212 and 8697) a wine glass knocked over by the open fingers rolled meanwhile
/// 1 m to the edge of the 2 × 2 m table and fell off it.
#[test]
fn fingers_closed_on_nothing_end_the_trial_in_the_lift() {
    let gripper = Gripper::from_urdf(Gripper::default_urdf_path()).expect("loads");
    let object = box_object([0.06, 0.06, 0.12], 0.3, 0.8);
    // A top grasp 12 cm beside the box, 10 cm above the table.
    let g = grasp_at([0.12, 0.0, 0.1], [0.0, 0.0, -1.0], [1.0, 0.0, 0.0], 0.04);
    let p = TrialParams::default();
    let out = run_trial(&object, &Isometry3::identity(), &g, &gripper, &p).expect("runs");
    assert_eq!(
        out.status,
        crate::sim::TrialStatus::Dropped,
        "{}",
        out.reason
    );
    assert!(
        out.reason.contains("no finger touched the object"),
        "{}",
        out.reason
    );
    // Settle, approach, close, and at most the lift: never the hold or the shake.
    let lift_end_s = out.settle_time_s
        + p.pregrasp_distance_m / p.approach_speed_m_s
        + out.close_time_s.expect("closed")
        + p.lift_height_m / p.lift_speed_m_s;
    assert!(
        out.simulated_time_s < lift_end_s,
        "simulated {:.3} s, the lift ends at {lift_end_s:.3} s",
        out.simulated_time_s
    );
}

/// The grip force of the validity bound is what the fingers push the object with: step by
/// step, the two fingers' forces along the closing direction and the object's weight add up
/// to the object's momentum change along it (within 2 N), through the trial's shake (±3 cm
/// along each world axis and ±20° about the approach at 2 Hz) of a 0.52 kg box the size of
/// the oatmeal box held 10 cm up. The contact impulses of the finger–object pairs, the grip
/// force before, miss that balance by over 10 N there (README, "Physics verdicts").
#[test]
fn the_grip_forces_account_for_the_objects_motion() {
    use crate::sim::grasp_pose::GraspPose;
    use crate::sim::hand::Grip;
    use crate::sim::trial::shake_target;
    use crate::sim::world::to_vec;
    let gripper = Gripper::from_urdf(Gripper::default_urdf_path()).expect("loads");
    let effort = gripper.fingers[0].effort_n.min(gripper.fingers[1].effort_n);
    let object = box_object([0.065, 0.14, 0.19], 0.52, 0.5);
    let p = TrialParams::default();
    let approach = Vector3::new(0.0, 1.0, 0.0);
    let g = grasp_at([0.0, 0.0, 0.095], [0.0, 1.0, 0.0], [-1.0, 0.0, 0.0], 0.065);
    let world_from_palm = GraspPose::try_from(&g)
        .expect("valid grasp")
        .world_from_palm(&gripper);
    let mut sim = Sim::new(&object, &Isometry3::identity(), &p).expect("valid object");
    settle(&mut sim, &object, &p).expect("settles");
    let hand = sim.insert_gripper(&gripper, &world_from_palm, &Grip::open(0.0425, effort), &p);
    let mut grip = Grip::closing(0.0425, p.closing_speed_m_s, p.grip_force_n, effort);
    for _ in 0..240 {
        sim.tick(&hand, Phase::Close, Some(&world_from_palm), Some(&mut grip))
            .expect("finite");
    }
    let lifted = Isometry3::translation(0.0, 0.0, 0.1) * world_from_palm;
    for i in 0..240 {
        let s = smoothstep(((i + 1) as f64 / 240.0).min(1.0));
        let target = Isometry3::translation(0.0, 0.0, 0.1 * s) * world_from_palm;
        sim.tick(&hand, Phase::Lift, Some(&target), Some(&mut grip))
            .expect("finite");
    }
    let tcp = lifted * Point3::from(Vector3::from(gripper.tcp_in_palm));
    let mass = object.mass_kg;
    let mut worst = 0.0f64;
    for i in 1..=steps_for(p.shake_time_s, p.dt_s) {
        let target = shake_target(&p, &approach, &lifted, &tcp, i);
        let before = to_vec(sim.world.bodies[sim.object].linvel());
        sim.tick(&hand, Phase::Shake, Some(&target), Some(&mut grip))
            .expect("finite");
        let f = sim.finger_forces();
        assert!(f[0] > 5.0 && f[1] > 5.0, "held at shake step {i}: {f:?}");
        // Finger 0 pushes along `closing`, finger 1 against it.
        let closing = sim.closing_directions(&hand)[0];
        let after = to_vec(sim.world.bodies[sim.object].linvel());
        let weight = -9.81 * mass * closing.z;
        let balance = f[0] - f[1] + weight - mass * (after - before).dot(&closing) / p.dt_s;
        worst = worst.max(balance.abs());
    }
    assert!(
        worst < 2.0,
        "grip forces off the momentum balance by {worst} N"
    );
}

/// The penetration measure reads the shapes, not rapier's contact manifold. A pair whose
/// two colliders moved less than rapier's contact-recycle distance since the narrow phase
/// last updated it (5 mm at `length_unit` 0.1) keeps its old manifold: here a fixed probe
/// box that overlaps a box object by 0.3 mm and is then moved 2.5 mm deeper still has a
/// manifold 0.3 mm deep, while the shapes overlap by 2.8 mm. Gated on the manifold, the
/// measure read 0.3 mm and judged such trials valid (README, "Physics verdicts").
#[test]
fn the_penetration_of_a_pair_with_a_recycled_manifold_is_measured() {
    use crate::sim::hand::Grip;
    use rapier3d::prelude::{ColliderBuilder, RigidBodyBuilder};
    let p = TrialParams::default();
    let object = box_object([0.06, 0.06, 0.12], 0.3, 0.8);
    let mut sim = Sim::new(&object, &Isometry3::identity(), &p).expect("valid object");
    let gripper = Gripper::from_urdf(Gripper::default_urdf_path()).expect("loads");
    // The gripper half a metre above the box, touching nothing.
    let far = Isometry3::translation(0.0, 0.0, 0.6);
    let hand = sim.insert_gripper(&gripper, &far, &Grip::open(0.04, 40.0), &p);
    // A 2 cm probe cube whose -x face is 0.3 mm inside the box's +x face (x = 0.03).
    let probe_at = |overlap: f64| Isometry3::translation(0.03 + 0.01 - overlap, 0.0, 0.06);
    let (probe_body, probe) = sim.world.insert(
        RigidBodyBuilder::fixed().pose(to_pose(&probe_at(0.0003))),
        ColliderBuilder::cuboid(0.01, 0.01, 0.01),
    );
    // Zero steps run the collision detection and move nothing.
    sim.world.integration_parameters.dt = 0.0;
    let manifold_depth = |sim: &Sim| {
        sim.world
            .narrow_phase
            .contact_pair(sim.object_colliders[0], probe)
            .expect("the probe overlaps the box")
            .manifolds()
            .iter()
            .flat_map(|m| m.points.iter())
            .map(|pt| -(pt.dist as f64))
            .fold(0.0, f64::max)
    };
    sim.step(Phase::Hold).expect("finite");
    sim.observe(&hand, Phase::Hold);
    assert!((manifold_depth(&sim) - 0.0003).abs() < 5e-5);
    assert!(
        (sim.max_penetration_m - 0.0003).abs() < 5e-5,
        "{}",
        sim.max_penetration_m
    );

    sim.world.bodies[probe_body].set_position(to_pose(&probe_at(0.0028)), true);
    sim.step(Phase::Hold).expect("finite");
    sim.observe(&hand, Phase::Hold);
    // The premise: rapier kept the old manifold (if it stops recycling, this test no longer
    // exercises the stale case and says so).
    assert!(
        manifold_depth(&sim) < 0.001,
        "the manifold was updated: {} m",
        manifold_depth(&sim)
    );
    assert!(
        (sim.max_penetration_m - 0.0028).abs() < 5e-5,
        "measured {} m",
        sim.max_penetration_m
    );
}
