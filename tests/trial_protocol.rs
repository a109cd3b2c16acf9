//! The physics trial protocol (README "Physics trial protocol"): grasps written by hand in
//! the contract's JSON (`../shared/contracts/grasp-json.md`) executed on hand-built objects
//! by [`run_trial`] and by `pcagrasp execute`: success, drops, refusals, unreachable
//! pre-grasps, determinism, and an outcome unchanged by moving the whole scene.

mod common;

use common::{contract_grasp as grasp, contract_grasp_json, object_file, repo_path};
use pcagrasp::geom::Isometry3;
use pcagrasp::planner::Grasp;
use pcagrasp::sim::fixtures::{box_object, cup_object, cylinder_object};
use pcagrasp::sim::{Gripper, TrialOutcome, TrialParams, TrialStatus, run_trial};

fn our_gripper() -> Gripper {
    Gripper::from_urdf(Gripper::default_urdf_path()).expect("our gripper loads")
}

fn franka() -> Gripper {
    Gripper::from_urdf(repo_path(
        "objects/grippers/franka_panda_hand/panda_hand.urdf",
    ))
    .expect("Franka hand loads")
}

/// Side grasp of the 6 x 6 x 12 cm box at mid-height, from the camera's side (-y).
fn centred_box_grasp() -> Grasp {
    grasp([0.0, 0.0, 0.06], [0.0, 1.0, 0.0], [-1.0, 0.0, 0.0], 0.06)
}

fn run(gripper: &Gripper, g: &Grasp, params: &TrialParams) -> TrialOutcome {
    let object = box_object([0.06, 0.06, 0.12], 0.3, 0.8);
    let out = run_trial(&object, &Isometry3::identity(), g, gripper, params).expect("trial runs");
    eprintln!(
        "{}",
        serde_json::to_string(&out).expect("outcome serialises")
    );
    out
}

#[test]
fn centred_grasp_on_the_box_succeeds() {
    let out = run(
        &our_gripper(),
        &centred_box_grasp(),
        &TrialParams::default(),
    );
    assert_eq!(out.status, TrialStatus::Success, "{}", out.reason);
    assert!(out.success);
    assert!(out.slip_m.expect("measured") < 0.02);
    assert!(out.rise_m.expect("measured") > 0.08);
    assert!(out.max_finger_penetration_m.expect("measured") < 0.003);
}

#[test]
fn grasp_above_the_top_fails() {
    // 5 cm above the 12 cm top: the fingers close on nothing.
    let g = grasp([0.0, 0.0, 0.17], [0.0, 1.0, 0.0], [-1.0, 0.0, 0.0], 0.06);
    let out = run(&our_gripper(), &g, &TrialParams::default());
    assert_eq!(out.status, TrialStatus::Dropped, "{}", out.reason);
    assert!(!out.success);
    assert!(out.rise_m.expect("measured") < 0.01);
}

#[test]
fn wider_than_the_stroke_is_refused_before_simulation() {
    let gripper = our_gripper();
    let g = grasp([0.0, 0.0, 0.06], [0.0, 1.0, 0.0], [-1.0, 0.0, 0.0], 0.09);
    let out = run(&gripper, &g, &TrialParams::default());
    assert_eq!(out.status, TrialStatus::Refused);
    assert_eq!(out.steps, 0);
    assert!(out.reason.contains("stroke"), "{}", out.reason);
    // A no_grasp result is refused too.
    let mut none = centred_box_grasp();
    none.status = pcagrasp::planner::GraspStatus::NoGrasp;
    none.failure = Some(pcagrasp::planner::FailureReason::TooWide);
    let out = run(&gripper, &none, &TrialParams::default());
    assert_eq!(out.status, TrialStatus::Refused);
    assert_eq!(out.steps, 0);
    assert!(out.reason.contains("too_wide"), "{}", out.reason);
}

#[test]
fn zero_friction_fails() {
    let params = TrialParams {
        friction_override: Some(0.0),
        hold_time_s: 0.5,
        shake_time_s: 0.5,
        ..Default::default()
    };
    let out = run(&our_gripper(), &centred_box_grasp(), &params);
    // The box stays on the table while the frictionless pads rise along its sides: it leaves
    // the slip limits in the lift, between the pads, and the trial ends there.
    assert_eq!(out.status, TrialStatus::Slipped, "{}", out.reason);
    assert!(out.reason.contains("in the lift"), "{}", out.reason);
    assert!(out.rise_m.expect("measured") < 0.08);
}

/// Equal inputs reached by different routes give a bit-identical outcome (README "Physics
/// trial protocol": only `wall_ms` differs): the second run uses a gripper loaded again
/// from its URDF, the grasp after a JSON round trip, on another thread, after the first
/// gripper has run a different trial.
#[test]
fn same_inputs_same_outcome() {
    let gripper = our_gripper();
    let mut a = run(&gripper, &centred_box_grasp(), &TrialParams::default());
    let above = grasp([0.0, 0.0, 0.17], [0.0, 1.0, 0.0], [-1.0, 0.0, 0.0], 0.06);
    assert_eq!(
        run(&gripper, &above, &TrialParams::default()).status,
        TrialStatus::Dropped
    );
    let json = serde_json::to_string(&centred_box_grasp()).expect("grasp serialises");
    let mut b = std::thread::spawn(move || {
        let round_tripped: Grasp = serde_json::from_str(&json).expect("grasp parses");
        run(&our_gripper(), &round_tripped, &TrialParams::default())
    })
    .join()
    .expect("the second trial runs");
    a.wall_ms = 0.0;
    b.wall_ms = 0.0;
    assert_eq!(a, b);
    assert_eq!(
        serde_json::to_string(&a).expect("json"),
        serde_json::to_string(&b).expect("json")
    );
}

#[test]
fn gripper_in_the_table_at_pregrasp_is_unreachable() {
    // Grasp centre 5 mm above the table: the 20 mm pads reach into it.
    let g = grasp([0.0, 0.0, 0.005], [0.0, 1.0, 0.0], [-1.0, 0.0, 0.0], 0.06);
    let out = run(&our_gripper(), &g, &TrialParams::default());
    assert_eq!(out.status, TrialStatus::Unreachable, "{}", out.reason);
    assert!(out.reason.contains("table"), "{}", out.reason);
    // Only the settle steps ran; nothing moved after the gripper appeared.
    assert!(out.simulated_time_s <= out.settle_time_s + 1e-9);
}

#[test]
fn top_grasp_on_a_cylinder_and_a_cup_run_without_nan() {
    // run_trial checks every body state each step and errors on NaN; both must return Ok.
    let gripper = our_gripper();
    let params = TrialParams {
        hold_time_s: 0.5,
        shake_time_s: 0.5,
        ..Default::default()
    };
    let cylinder = cylinder_object(0.03, 0.10, 24, 0.3, 0.8);
    let g = grasp([0.0, 0.0, 0.085], [0.0, 0.0, -1.0], [1.0, 0.0, 0.0], 0.06);
    let out = run_trial(&cylinder, &Isometry3::identity(), &g, &gripper, &params).expect("no NaN");
    eprintln!("cylinder {}", serde_json::to_string(&out).expect("json"));
    assert_eq!(out.status, TrialStatus::Success, "{}", out.reason);
    let cup = cup_object(0.04, 0.09, 0.004, 16, 0.15, 0.6);
    let g = grasp(
        [0.0, -0.036, 0.075],
        [0.0, 0.0, -1.0],
        [0.0, 1.0, 0.0],
        0.008,
    );
    let out = run_trial(&cup, &Isometry3::identity(), &g, &gripper, &params).expect("no NaN");
    eprintln!("cup rim {}", serde_json::to_string(&out).expect("json"));
    assert!(out.steps > 0);
}

#[test]
fn franka_hand_runs_the_trial() {
    let gripper = franka();
    assert!((gripper.max_opening_m - 0.08).abs() < 1e-9);
    let params = TrialParams {
        hold_time_s: 0.5,
        shake_time_s: 0.5,
        ..Default::default()
    };
    let out = run(&gripper, &centred_box_grasp(), &params);
    assert!(out.steps > 0);
    assert_ne!(out.status, TrialStatus::Refused);
    // Wider than the Franka's 8 cm is refused, though our 8.5 cm gripper would take it.
    let g = grasp([0.0, 0.0, 0.06], [0.0, 1.0, 0.0], [-1.0, 0.0, 0.0], 0.082);
    assert_eq!(run(&gripper, &g, &params).status, TrialStatus::Refused);
}

#[test]
fn fall_off_time_only_when_it_was_held() {
    let params = TrialParams {
        hold_time_s: 0.2,
        shake_time_s: 0.2,
        ..Default::default()
    };
    // Closing on nothing: never held, so it did not "fall".
    let g = grasp([0.0, 0.0, 0.17], [0.0, 1.0, 0.0], [-1.0, 0.0, 0.0], 0.06);
    assert_eq!(run(&our_gripper(), &g, &params).fall_off_time_s, None);
    // Frictionless: held at closing, lost during the lift. With the slip limit at 0.5 m
    // the trial goes on while the box slides out of the pads, so its last finger contact
    // is seen.
    let slippery = TrialParams {
        friction_override: Some(0.0),
        max_slip_m: 0.5,
        max_slip_angle_rad: 3.0,
        ..params
    };
    let out = run(&our_gripper(), &centred_box_grasp(), &slippery);
    let t = out.fall_off_time_s.expect("it fell");
    assert!((0.0..0.5 + 0.2 + 0.2 + 1e-9).contains(&t), "{t}");
}

/// A side grasp across the oatmeal box's 6.5 cm side, at mid-height (the box is
/// 6.5 × 14 × 19 cm, standing centred on the origin), in the contract's JSON.
fn oatmeal_box_grasp_json(approach: [f64; 3], closing: [f64; 3]) -> String {
    contract_grasp_json([0.0, 0.0, 0.095], approach, closing, 0.065).to_string()
}

/// `pcagrasp execute objects/oatmeal_box.toml GRASP.json`.
fn execute(grasp: &str) -> std::process::Output {
    let dir = tempfile::tempdir().expect("temp dir");
    let file = dir.path().join("grasp.json");
    std::fs::write(&file, grasp).expect("write");
    common::run_pcagrasp([
        std::path::Path::new("execute"),
        object_file("oatmeal_box").as_path(),
        file.as_path(),
    ])
}

#[test]
fn execute_centred_box_grasp_succeeds() {
    let out = execute(&oatmeal_box_grasp_json([0.0, 1.0, 0.0], [-1.0, 0.0, 0.0]));
    let stdout = String::from_utf8_lossy(&out.stdout);
    assert_eq!(
        out.status.code(),
        Some(0),
        "{stdout}\n{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let outcome: TrialOutcome = serde_json::from_str(&stdout).expect("stdout is a TrialOutcome");
    assert!(outcome.success, "{}", outcome.reason);
    assert!(outcome.rise_m.expect("measured") > 0.08);
}

#[test]
fn execute_non_unit_approach_exits_2() {
    let out = execute(&oatmeal_box_grasp_json([0.0, 1.5, 0.0], [-1.0, 0.0, 0.0]));
    assert_eq!(out.status.code(), Some(2));
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert!(
        stderr.contains("approach") && stderr.contains("unit"),
        "{stderr}"
    );
    assert!(out.stdout.is_empty());
    // Not orthogonal: `closing` is named.
    let tilted = oatmeal_box_grasp_json([0.0, 1.0, 0.0], [-0.8, 0.6, 0.0]);
    let out = execute(&tilted);
    assert_eq!(out.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&out.stderr).contains("closing"));
}

mod shift {
    use super::*;
    use proptest::prelude::*;

    proptest! {
        #![proptest_config(ProptestConfig { cases: 3, ..ProptestConfig::default() })]
        /// Moving the object and the grasp together across the table changes nothing but
        /// f32 rounding: same status, slip within 5 mm.
        #[test]
        fn shifting_the_scene_keeps_the_outcome(dx in -0.3f64..0.3, dy in -0.3f64..0.3) {
            let gripper = our_gripper();
            let params = TrialParams { hold_time_s: 0.3, shake_time_s: 0.5, ..Default::default() };
            let object = box_object([0.06, 0.06, 0.12], 0.3, 0.8);
            let base = run_trial(&object, &Isometry3::identity(), &centred_box_grasp(), &gripper, &params)
                .expect("trial runs");
            let moved = grasp([dx, dy, 0.06], [0.0, 1.0, 0.0], [-1.0, 0.0, 0.0], 0.06);
            let out = run_trial(&object, &Isometry3::translation(dx, dy, 0.0), &moved, &gripper, &params)
                .expect("trial runs");
            prop_assert_eq!(out.status, base.status);
            let (a, b) = (out.slip_m.expect("slip"), base.slip_m.expect("slip"));
            prop_assert!((a - b).abs() < 0.005, "slip {} vs {}", a, b);
        }
    }
}

/// A top-down grasp scripted 4 cm too deep: the palm lands on the top of the 12 cm box after
/// 1 cm of the approach and the path goes on pushing down. The arm servo caps that push
/// (`TrialParams::arm_max_force_n`, README "Physics trial protocol"), so the box is pressed
/// into the table and the fingers by less than the validity limit and the trial stays a
/// measurement. (With the caps at 10⁶ N and N·m, the old weld, the same trial reaches
/// 15.6 mm and is `invalid`.)
#[test]
fn a_path_into_the_object_pushes_with_the_bounded_arm_force() {
    let g = grasp([0.0, 0.0, 0.035], [0.0, 0.0, -1.0], [1.0, 0.0, 0.0], 0.06);
    let params = TrialParams {
        hold_time_s: 0.2,
        shake_time_s: 0.0,
        ..Default::default()
    };
    let out = run(&our_gripper(), &g, &params);
    assert_ne!(out.status, TrialStatus::Unreachable, "{}", out.reason);
    let pen = out.max_penetration_m.expect("simulated");
    assert!(
        pen < params.max_valid_penetration_m,
        "penetration {pen} m: {}",
        out.reason
    );
    assert!(
        !out.reason.contains("interpenetration"),
        "{:?}: {}",
        out.status,
        out.reason
    );
}

/// A weak grip (2.5 N per finger on the 0.3 kg box, friction 0.8) near the top of the box:
/// it holds through the lift and loses the box in the hold or the shake.
fn weak_top_grip() -> (Grasp, TrialParams) {
    let g = grasp([0.0, 0.0, 0.10], [0.0, 1.0, 0.0], [-1.0, 0.0, 0.0], 0.06);
    let params = TrialParams {
        grip_force_n: 2.5,
        hold_time_s: 0.5,
        shake_time_s: 0.5,
        ..Default::default()
    };
    (g, params)
}

/// README "Physics trial protocol", step 7: once the object has left the slip limits the
/// trial ends there, as `slipped` while both pads still touch it, the reason naming the
/// phase and time; its way out of the pads is not simulated, so it cannot make the trial
/// `invalid`.
#[test]
fn a_box_sliding_out_of_a_weak_grip_ends_when_it_leaves_the_slip_limits() {
    let (g, params) = weak_top_grip();
    let out = run(&our_gripper(), &g, &params);
    assert_eq!(out.status, TrialStatus::Slipped, "{}", out.reason);
    assert_eq!(out.status_if_valid, None);
    assert!(
        out.reason.contains("the trial ended there"),
        "{}",
        out.reason
    );
    let slip = out.slip_m.expect("measured");
    assert!(
        (params.max_slip_m..params.max_slip_m + 0.005).contains(&slip),
        "slip {slip} m at the end: the trial stops at the step that crossed the limit"
    );
    let full = out.settle_time_s
        + params.pregrasp_distance_m / params.approach_speed_m_s
        + out.close_time_s.expect("closed")
        + params.lift_height_m / params.lift_speed_m_s
        + params.hold_time_s
        + params.shake_time_s;
    assert!(
        out.simulated_time_s < full - 0.1,
        "{} s",
        out.simulated_time_s
    );
    assert!(
        out.max_penetration_m.expect("simulated") <= params.max_valid_penetration_m,
        "{:?}",
        out.max_penetration_m
    );
}

/// Validity is still judged over the simulated part: the same weak grip with a validity
/// limit below the fingers' contact depth while they still hold the box is `invalid`, its
/// verdict-if-valid `slipped`.
#[test]
fn a_finger_sunk_into_the_object_before_the_drop_is_still_invalid() {
    let (g, params) = weak_top_grip();
    let strict = TrialParams {
        max_valid_penetration_m: 1e-6,
        ..params
    };
    let out = run(&our_gripper(), &g, &strict);
    assert_eq!(out.status, TrialStatus::Invalid, "{}", out.reason);
    assert_eq!(out.status_if_valid, Some(TrialStatus::Slipped));
    assert!(out.reason.contains("interpenetration"), "{}", out.reason);
    assert!(out.max_finger_penetration_m.expect("simulated") > 1e-6);
}
