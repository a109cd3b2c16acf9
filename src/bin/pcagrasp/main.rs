//! `pcagrasp`: command-line front end. clap + anyhow only: parse, call the library, print.

//!
//! `args` holds the clap structs; `plan`, `sim` and `experiment` the commands of those
//! library areas; `shared` the helpers several commands use; `progress` the progress bar.

mod args;
mod experiment;
mod plan;
mod progress;
mod shared;
mod sim;

use std::process::ExitCode;

use anyhow::Context as _;
use clap::Parser as _;
use pcagrasp::planner::{self, GraspStatus, PlannerParams};

use crate::args::{Cli, Command, ObjectsArgs, ScanArgs};
use crate::shared::{exit_code, print_grasp};

/// glibc's allocator keeps what the process frees for its next allocations:
/// by default it maps every block of 128 KB or more on its own and unmaps it
/// when freed, so the next one (the file's bytes, then a plan's voxel buffers,
/// 2–4 MB each) is fresh memory again, faulted in 4 KB page by page. With the
/// map threshold at its maximum, 32 MB (mallopt(3)), such blocks come from the
/// heap, and with the trim threshold at 1 GB the heap is not given back: the
/// plan reuses the pages reading the file touched, and a later plan the pages
/// of the one before.
fn keep_freed_memory() {
    // SAFETY: mallopt only sets allocator parameters; it is called before any
    // thread is started. A refused setting (return 0) leaves the default.
    unsafe {
        libc::mallopt(libc::M_MMAP_THRESHOLD, 32 << 20);
        libc::mallopt(libc::M_TRIM_THRESHOLD, 1 << 30);
    }
}

fn main() -> ExitCode {
    keep_freed_memory();
    let result = match Cli::parse().command {
        Command::Demo => cmd_demo(),
        Command::Plan(args) => plan::cmd_plan(args),
        Command::Objects(args) => cmd_objects(args),
        Command::Scan(args) => cmd_scan(args),
        Command::Grasp(args) => sim::cmd_grasp(args),
        Command::Execute(args) => sim::cmd_execute(args),
        Command::Experiment(args) => experiment::cmd_experiment(args),
        Command::Reproduce(args) => experiment::cmd_reproduce(args),
        Command::Merge(args) => experiment::cmd_merge(args),
        Command::Robustness(args) => experiment::cmd_robustness(args),
        Command::Soak(args) => experiment::cmd_soak(args),
    };
    result.unwrap_or_else(|err| {
        eprintln!("pcagrasp: {err:#}");
        ExitCode::from(2)
    })
}

fn cmd_demo() -> anyhow::Result<ExitCode> {
    let demo = pcagrasp::cloud::synthetic::demo_scene();
    let outcome = planner::plan(&demo, &PlannerParams::default())?;
    let grasp = &outcome.grasp;
    eprintln!(
        "demo: a synthetic single view of a 500 ml water bottle (6.5 cm x 21 cm) on a table, \
         {} points, camera at ({:.2}, {:.2}, {:.2}) m",
        demo.len(),
        grasp.camera[0],
        grasp.camera[1],
        grasp.camera[2]
    );
    for stage in &grasp.stages {
        eprintln!(
            "  {:<16} {:>8.3} ms {:>8}  {}",
            stage.name, stage.millis, stage.count, stage.detail
        );
    }
    match (grasp.status, grasp.width, grasp.position) {
        (GraspStatus::Ok, Some(width), Some(p)) => eprintln!(
            "  => grasp at ({:.3}, {:.3}, {:.3}) m, width {:.1} mm, xoy {:.4} rad, xoz dZ {:.2} mm, {:.2} ms in all",
            p[0],
            p[1],
            p[2],
            width * 1e3,
            grasp.xoy_angle.unwrap_or(f64::NAN),
            grasp.xoz_dz.unwrap_or(f64::NAN) * 1e3,
            grasp.millis
        ),
        _ => eprintln!("  => no grasp: {:?}", grasp.failure),
    }
    print_grasp(grasp)
}

fn cmd_objects(args: ObjectsArgs) -> anyhow::Result<ExitCode> {
    use pcagrasp::objects::{ObjectEntry, load_objects_dir, write_obj};
    let objects = load_objects_dir(&args.dir)?;
    println!("{}", ObjectEntry::table_header());
    for entry in &objects {
        println!("{}", entry.table_row());
    }
    if let Some(dir) = &args.export {
        std::fs::create_dir_all(dir).with_context(|| format!("creating {}", dir.display()))?;
        for entry in &objects {
            let path = dir.join(format!("{}.obj", entry.model.name));
            write_obj(&path, &entry.model)?;
            println!("wrote {}", path.display());
        }
    }
    Ok(ExitCode::SUCCESS)
}

fn cmd_scan(args: ScanArgs) -> anyhow::Result<ExitCode> {
    use pcagrasp::sensor::{ScanParams, scan_object, scan_view};
    let model = pcagrasp::objects::load_object(&args.object)?;
    let params = ScanParams {
        camera_in_world: args.camera,
        look_at_in_world: args.look_at,
        rig: args.rig,
        noise: args.noise.model(),
        seed: args.seed,
        ..ScanParams::default()
    };
    let (eye, target) = scan_view(&model, &params);
    let scan = scan_object(&model, &params)
        .with_context(|| format!("scanning {}", args.object.display()))?;
    eprintln!(
        "scan: {} ({:?} rig, camera at {:.3},{:.3},{:.3} looking at {:.3},{:.3},{:.3})",
        model.name, args.rig, eye.x, eye.y, eye.z, target.x, target.y, target.z
    );
    if let Some(camera) = scan.empty_camera() {
        eprintln!(
            "pcagrasp: scan: the {camera} camera returned no points (inside the object, or \
             seeing nothing within its depth range); nothing written"
        );
        return Ok(exit_code(false));
    }
    for (path, cloud) in scan.named_clouds(&args.output) {
        pcagrasp::cloud::io::write_cloud(&path, cloud)?;
        eprintln!("wrote {} ({} points)", path.display(), cloud.len());
    }
    Ok(ExitCode::SUCCESS)
}
