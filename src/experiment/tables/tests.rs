//! Unit tests of [`super`] (`tables`).

use super::*;
use crate::experiment::TrialTiming;
use crate::planner::PlannerParams;
use serde_json::json;

fn record(viewpoint: usize, planned: bool, status: &str, xoz: f64, rot: f64) -> TrialRecord {
    let grasp = if planned {
        json!({"schema": "pcagrasp.grasp/1", "status": "ok", "failure": null,
               "frame": "world", "position": [0.0, 0.0, 0.1], "approach": [0.0, 1.0, 0.0],
               "closing": [-1.0, 0.0, 0.0], "width": 0.05, "xoy_angle": 0.1,
               "xoz_dz": xoz, "object_frame": null, "camera": [0.0, -0.6, 0.3],
               "points": 500, "millis": 1.0})
    } else {
        json!({"schema": "pcagrasp.grasp/1", "status": "no_grasp", "failure": "too_wide",
               "frame": "world", "position": null, "approach": null, "closing": null,
               "width": null, "xoy_angle": null, "xoz_dz": null, "object_frame": null,
               "camera": [0.0, -0.6, 0.3], "points": 500, "millis": 1.0})
    };
    let outcome = json!({"status": status, "success": status == "success",
        "reason": "", "slip_m": 0.01, "slip_angle_rad": rot, "fingers_touching": [true, true],
        "settled": true, "settle_time_s": 0.1, "simulated_time_s": 5.0, "steps": 1200,
        "wall_ms": 20.0});
    TrialRecord {
        object_index: 0,
        object: "thing".into(),
        viewpoint,
        arm_index: 0,
        rig: crate::sensor::RigKind::Single,
        selection: crate::planner::Selection::Robust,
        friction_index: 0,
        friction: 0.5,
        friction_swept: false,
        seed: viewpoint as u64,
        camera_in_world: [0.0, -0.6, 0.3],
        scanned_points: 1000,
        grasp: serde_json::from_value(grasp).expect("grasp JSON"),
        outcome: serde_json::from_value(outcome).expect("outcome JSON"),
        timing: TrialTiming::default(),
    }
}

fn results(records: Vec<TrialRecord>) -> ExperimentResults {
    ExperimentResults {
        object_names: vec!["thing".into()],
        gripper_name: "jaw".into(),
        planner: PlannerParams::default(),
        records,
        wall_s: 1.0,
    }
}

#[test]
fn summary_counts_no_grasp_as_failure_and_correlates_executed_only() {
    let res = results(vec![
        record(0, false, "refused", 0.0, 0.0),
        record(1, true, "unreachable", 0.009, 9.0),
        record(2, true, "success", 0.001, 0.1),
        record(3, true, "slipped", 0.002, 0.2),
        record(4, true, "dropped", 0.003, 0.3),
    ]);
    let groups = summarize(&res);
    assert_eq!(groups.len(), 2);
    let all = &groups[1];
    assert_eq!(all.object, "all");
    assert_eq!(
        (
            all.trials,
            all.grasps_planned,
            all.executed,
            all.unreachable,
            all.successes
        ),
        (5, 4, 3, 1, 1)
    );
    assert_eq!(all.success_rate(), Some(0.2));
    assert_eq!(all.wilson(), wilson_interval(1, 5, Z_95));
    // ΔZ and rotation rise together over the three executed trials: ρ = 1, n = 3 (the
    // unreachable one, which would break the order, is left out).
    let c = correlations(&res);
    let dz_rot = c
        .iter()
        .find(|c| c.x == "xoz_dz_m" && c.y == "rotation_rad")
        .expect("row exists");
    assert_eq!(dz_rot.spearman.n, 3);
    assert_eq!(dz_rot.spearman.rho, Some(1.0));
    let csv = trials_csv(&res).expect("csv");
    let lines: Vec<&str> = csv.lines().collect();
    assert_eq!(lines.len(), 6);
    assert_eq!(lines[0], TRIALS_COLUMNS.join(","));
    assert!(lines[1].contains(",no_grasp,too_wide,"), "{}", lines[1]);
    assert!(lines[1].contains(",refused,false,"), "{}", lines[1]);
}
