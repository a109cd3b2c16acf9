//! `pcagrasp grasp` (scan, plan, execute in physics) and `pcagrasp execute` (a given grasp).

use std::process::ExitCode;

use anyhow::Context as _;
use pcagrasp::sensor::NoiseModel;

use crate::args::{ExecuteArgs, GraspArgs};
use crate::shared::{exit_code, set_params, view_params};

pub fn cmd_grasp(args: GraspArgs) -> anyhow::Result<ExitCode> {
    use pcagrasp::experiment::{GraspTrials, run_grasp_trials};
    use pcagrasp::sim::{Gripper, TrialParams};
    anyhow::ensure!(args.trials >= 1, "--trials: must be at least 1");
    anyhow::ensure!(args.max_views >= 1, "--max-views: must be at least 1");
    let object = pcagrasp::objects::load_object(&args.object)?;
    let gripper = Gripper::from_urdf(Gripper::default_urdf_path())?;
    let mut planner = gripper.planner_params();
    set_params(&mut planner, &args.params)?;
    let report = run_grasp_trials(&GraspTrials {
        planner,
        object: &object,
        camera_in_world: args.camera,
        rig: args.rig,
        noise: NoiseModel::kinect(),
        seed: args.seed,
        num_trials: args.trials,
        gripper: &gripper,
        trial: TrialParams::default(),
        views: view_params(args.step_deg)?,
        max_views: args.max_views,
    })
    .with_context(|| args.object.display().to_string())?;
    for record in &report.records {
        for (index, view) in record.grasp.views.iter().enumerate() {
            eprintln!(
                "{}",
                pcagrasp::experiment::closed_loop::view_line(index, view)
            );
        }
    }
    println!("{}", serde_json::to_string_pretty(&report.to_json())?);
    if let Some(line) = report.summary_line() {
        eprintln!("{line}");
    }
    Ok(exit_code(report.all_succeeded()))
}

pub fn cmd_execute(args: ExecuteArgs) -> anyhow::Result<ExitCode> {
    use pcagrasp::sim::{Gripper, TrialParams, run_trial};
    let object = pcagrasp::objects::load_object(&args.object)?;
    let grasp = pcagrasp::planner::read_grasp(&args.grasp)?;
    let gripper = Gripper::from_urdf(Gripper::default_urdf_path())?;
    let world_from_body = pcagrasp::geom::Isometry3::identity();
    let outcome = run_trial(
        &object,
        &world_from_body,
        &grasp,
        &gripper,
        &TrialParams::default(),
    )?;
    println!("{}", serde_json::to_string_pretty(&outcome)?);
    Ok(exit_code(outcome.success))
}
