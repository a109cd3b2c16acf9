//! Stage boundary experiment → results (README "Physics, dual against single"): over the 14
//! objects × 10 seeded viewpoints of `experiments/physics_validation.toml`, the head + hand
//! rig (paper Sec. V) holds at least the single eye-in-hand view's successes with the
//! paper's selection, both in count and as a rate of the valid planned grasps (`invalid`
//! simulations left out, as `summary.csv` does). The run is the committed one: the same
//! config, seed and code give the same trials.
//!
//! With the robust default the two rigs are level, not ordered: since the finger normal
//! check (`TrialParams::finger_normal_check`) the dual rig holds 91 against 94 on this seed
//! and 99 / 93 against 91 / 91 on seeds 2018 / 2019 (README), so no order is asserted for it.

mod common;

use common::repo_path as repo;

use pcagrasp::experiment::{Experiment, run_experiment};
use pcagrasp::planner::{GraspStatus, Selection};
use pcagrasp::sensor::RigKind;
use pcagrasp::sim::TrialStatus;

#[test]
fn the_two_cameras_hold_at_least_the_single_views_successes() {
    let exp = Experiment::load(&repo("experiments/physics_validation.toml"))
        .expect("the committed config loads");
    let res = run_experiment(&exp).expect("the experiment runs");
    let selection = Selection::Paper;
    // (successes, valid planned grasps) of one arm.
    let arm = |rig: RigKind| {
        let trials: Vec<_> = res
            .records
            .iter()
            .filter(|r| r.rig == rig && r.selection == selection)
            .collect();
        assert_eq!(
            trials.len(),
            140,
            "{rig:?}/{selection:?}: 14 objects × 10 views"
        );
        let successes = trials
            .iter()
            .filter(|r| r.outcome.status == TrialStatus::Success)
            .count();
        let valid_planned = trials
            .iter()
            .filter(|r| {
                r.grasp.status == GraspStatus::Ok && r.outcome.status != TrialStatus::Invalid
            })
            .count();
        (successes, valid_planned)
    };
    let (single, single_planned) = arm(RigKind::Single);
    let (dual, dual_planned) = arm(RigKind::Dual);
    assert!(
        dual >= single,
        "{selection:?}: the dual rig held {dual}, the single view {single}"
    );
    assert!(
        (dual * single_planned) >= (single * dual_planned),
        "{selection:?}: dual {dual}/{dual_planned} against single {single}/{single_planned}"
    );
}
