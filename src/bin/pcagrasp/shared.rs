//! Helpers more than one command uses: exit codes, the grasp JSON on stdout, `--param`,
//! `--step-deg`, SVG writing and the worker pool.

use std::process::ExitCode;

use anyhow::Context as _;
use pcagrasp::planner::{GraspStatus, PlannerParams, VirtualViewParams, plot};

/// Exit 0 when `ok`, else 1 (no grasp, a failed trial, an empty scan).
pub fn exit_code(ok: bool) -> ExitCode {
    if ok {
        ExitCode::SUCCESS
    } else {
        ExitCode::from(1)
    }
}

/// Print the grasp JSON on stdout; exit 0 with a grasp, 1 without.
pub fn print_grasp(grasp: &pcagrasp::Grasp) -> anyhow::Result<ExitCode> {
    println!("{}", serde_json::to_string_pretty(grasp)?);
    Ok(exit_code(grasp.status == GraspStatus::Ok))
}

/// `--step-deg D` as the virtual-viewpoint parameters (checked by the planner).
pub fn view_params(step_deg: f64) -> anyhow::Result<VirtualViewParams> {
    let views = VirtualViewParams {
        step_rad: step_deg.to_radians(),
        ..VirtualViewParams::default()
    };
    views.validate().context("--step-deg")?;
    Ok(views)
}

/// Apply every `--param KEY=VALUE` to `params`, in order.
pub fn set_params(params: &mut PlannerParams, key_values: &[String]) -> anyhow::Result<()> {
    for kv in key_values {
        let (key, value) = kv
            .split_once('=')
            .with_context(|| format!("--param {kv:?}: expected KEY=VALUE"))?;
        params.set(key.trim(), value)?;
    }
    Ok(())
}

/// Write `svgs` into `dir` (created if missing), each whole or not at all.
pub fn write_svgs(dir: &std::path::Path, svgs: &[plot::Svg]) -> std::io::Result<()> {
    std::fs::create_dir_all(dir)?;
    for svg in svgs {
        pcagrasp::files::write_atomic(&dir.join(svg.file_name), svg.text.as_bytes())?;
    }
    Ok(())
}

/// A rayon pool of `threads` workers (`None`: one per core).
pub fn thread_pool(threads: Option<usize>) -> anyhow::Result<rayon::ThreadPool> {
    let mut pool = rayon::ThreadPoolBuilder::new();
    if let Some(n) = threads {
        anyhow::ensure!(n >= 1, "--threads: must be at least 1");
        pool = pool.num_threads(n);
    }
    Ok(pool.build()?)
}
