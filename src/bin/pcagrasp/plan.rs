//! `pcagrasp plan`: one cloud (paper Sec. II), or a head and a hand cloud (Sec. V).

use std::process::ExitCode;

use anyhow::Context as _;
use pcagrasp::cloud::io::read_cloud;
use pcagrasp::planner::{self, GraspStatus, PlannerParams, plot, plot_virtual, plot3d};

use crate::args::PlanArgs;
use crate::shared::{exit_code, print_grasp, set_params, view_params, write_svgs};

pub fn cmd_plan(args: PlanArgs) -> anyhow::Result<ExitCode> {
    let params = planner_params(&args)?;
    let (Some(head), Some(hand)) = (&args.head, &args.hand) else {
        return cmd_plan_single(&args, &params);
    };
    let views = view_params(args.step_deg)?;
    let repeat = args.repeat.unwrap_or(1) as usize;
    let head_cloud = read_cloud_logged(head)?;
    let hand_cloud = read_cloud_logged(hand)?;
    let context = || format!("--head {} --hand {}", head.display(), hand.display());
    let mut millis = Vec::with_capacity(repeat);
    let mut outcome = None;
    for _ in 0..repeat {
        let out =
            planner::plan_dual(&head_cloud, &hand_cloud, &params, &views).with_context(context)?;
        millis.push(out.grasp.millis);
        outcome = Some(out);
    }
    let outcome = outcome.expect("--repeat ≥ 1");
    if repeat > 1 {
        millis.sort_by(f64::total_cmp);
        eprintln!(
            "{} plans: median {:.3} ms, min {:.3} ms, max {:.3} ms (filtering of both clouds included)",
            millis.len(),
            millis[millis.len() / 2],
            millis[0],
            millis[millis.len() - 1]
        );
    }
    if let Some(dir) = &args.plot {
        let svgs = plot_virtual::dual_svgs(&outcome);
        write_svgs(dir, &svgs).with_context(|| format!("--plot {}", dir.display()))?;
        eprintln!("wrote {} pictures into {}", svgs.len(), dir.display());
    }
    print_grasp(&outcome.grasp)
}

fn cmd_plan_single(args: &PlanArgs, params: &PlannerParams) -> anyhow::Result<ExitCode> {
    let path = args
        .cloud
        .as_ref()
        .context("a cloud file, or --head and --hand")?;
    let mut cloud = read_cloud_logged(path)?;
    if let Some(up) = args.up {
        cloud = cloud
            .with_up(up.coords)
            .with_context(|| format!("--up {up}: must be a non-zero vector"))?;
    }
    if let Some(camera) = args.camera {
        cloud = cloud.with_camera_at(camera);
    }
    let (outcome, timing) = match args.repeat {
        None => planner::plan(&cloud, params).map(|o| (o, None)),
        Some(n) => {
            planner::repeat::plan_repeated(&cloud, params, n as usize).map(|(o, t)| (o, Some(t)))
        }
    }
    .with_context(|| format!("{}", path.display()))?;
    if let Some(dir) = &args.plot {
        let svgs = plot::plan_svgs(&outcome, &cloud.world_from_camera_or_identity());
        write_svgs(dir, &svgs).with_context(|| format!("--plot {}", dir.display()))?;
        let ply = plot3d::scene_ply(&outcome, &cloud, params);
        pcagrasp::files::write_atomic(&dir.join("scene.ply"), &ply)
            .with_context(|| format!("--plot {}", dir.display()))?;
        let mut files = svgs.len() + 1;
        if let Some(obj) = plot3d::gripper_obj(&outcome.grasp, params) {
            pcagrasp::files::write_atomic(&dir.join("gripper.obj"), obj.as_bytes())
                .with_context(|| format!("--plot {}", dir.display()))?;
            files += 1;
        }
        eprintln!("wrote {files} files into {}", dir.display());
    }
    match timing {
        None => print_grasp(&outcome.grasp),
        Some(t) => {
            if !t.identical {
                eprintln!("warning: the repeated plans did not all give the same grasp");
            }
            eprintln!(
                "--repeat: cold {:.3} ms; {} warm runs: median {:.3} ms (min {:.3}, max {:.3})",
                t.millis_cold, t.num_warm, t.millis_median, t.millis_min, t.millis_max
            );
            println!(
                "{}",
                serde_json::to_string_pretty(&t.grasp_json(&outcome.grasp))?
            );
            Ok(exit_code(outcome.grasp.status == GraspStatus::Ok))
        }
    }
}

/// Reads a cloud file and says how many points it held.
fn read_cloud_logged(path: &std::path::Path) -> anyhow::Result<pcagrasp::cloud::Cloud> {
    let (cloud, report) = read_cloud(path)?;
    eprintln!(
        "{}: {} points read, {} non-finite dropped",
        path.display(),
        cloud.len(),
        report.num_non_finite
    );
    Ok(cloud)
}

/// The planner parameters of `plan`: defaults, `--gripper-range`, then every `--param`.
fn planner_params(args: &PlanArgs) -> anyhow::Result<PlannerParams> {
    let mut params = PlannerParams::default();
    if let Some(range) = args.gripper_range {
        params.set("gripper_range_m", &range.to_string())?;
    }
    set_params(&mut params, &args.params)?;
    Ok(params)
}
