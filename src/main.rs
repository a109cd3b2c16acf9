//! `pcagrasp`: command-line front end. clap + anyhow only; the work is in the library.

use std::path::PathBuf;
use std::process::ExitCode;

use anyhow::Context as _;
use clap::{Parser, Subcommand};
use pcagrasp::cloud::io::read_cloud;
use pcagrasp::geom::Point3;
use pcagrasp::planner::{self, GraspStatus, PlannerParams, plot};

/// Fast two-finger grasp planning on partial point clouds (Lei, Chen & Wisse 2017).
#[derive(Parser, Debug)]
#[command(name = "pcagrasp", version, about)]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Subcommand, Debug)]
enum Command {
    /// Build a synthetic view of a bottle in code, plan, print the grasp and one line per step.
    Demo,
    /// Plan a grasp on a point cloud (PCD, PLY or XYZ); print the grasp JSON.
    ///
    /// Exit 0 with a grasp, 1 with `no_grasp` (JSON still printed), 2 on bad input.
    Plan(PlanArgs),
    /// List the objects in objects/ with their sizes, or export their meshes.
    Objects(ObjectsArgs),
    /// Ray-cast an object on the table with a simulated depth camera; write the cloud.
    Scan(ScanArgs),
    /// Scan, plan and execute in physics; print the grasp and the outcome.
    Grasp(GraspArgs),
    /// Execute a grasp given as the contract's JSON on an object, in physics.
    Execute(ExecuteArgs),
    /// Run an experiment file (experiments/*.toml): scan → plan → physics for every object
    /// and seeded viewpoint; write CSV, summary and metadata into results/.
    Experiment(ExperimentArgs),
}

#[derive(clap::Args, Debug)]
struct PlanArgs {
    /// The cloud file (.pcd, .ply, .xyz).
    cloud: PathBuf,
    /// Camera position X,Y,Z in the cloud's world frame, metres (default: the
    /// PCD VIEWPOINT, else the origin: a camera-frame cloud).
    #[arg(long, value_name = "X,Y,Z")]
    camera: Option<String>,
    /// Widest finger opening, metres.
    #[arg(long, value_name = "M")]
    gripper_range: Option<f64>,
    /// Write SVG pictures of the steps (paper Fig. 2 (e)–(i), Fig. 6) into DIR.
    #[arg(long, value_name = "DIR")]
    plot: Option<PathBuf>,
    /// Override a planner parameter, e.g. `--param voxel_size_m=0.004`.
    #[arg(long = "param", value_name = "KEY=VALUE")]
    params: Vec<String>,
}

#[derive(clap::Args, Debug)]
struct ObjectsArgs {
    /// Write each object's ray-casting mesh as OBJ (metres, standing on the table) into DIR.
    #[arg(long, value_name = "DIR")]
    export: Option<PathBuf>,
    /// Folder of object TOML files.
    #[arg(long, default_value = "objects")]
    dir: PathBuf,
}

#[derive(clap::Args, Debug)]
struct ScanArgs {
    /// The object file (objects/*.toml).
    object: PathBuf,
    /// Camera position X,Y,Z in the world, metres (default: 0.6 m from the looked-at point,
    /// 35° above the horizontal, on the world +X side: an eye-in-hand view).
    #[arg(long, value_name = "X,Y,Z", allow_hyphen_values = true)]
    camera: Option<String>,
    /// Point the camera looks at, X,Y,Z in the world, metres (default: the centre of the
    /// object's bounding box; the dual rig's head camera looks at it too).
    #[arg(long, value_name = "X,Y,Z", allow_hyphen_values = true)]
    look_at: Option<String>,
    /// Camera rig: `single` (one eye-in-hand camera) or `dual` (a fixed head camera 1.35 m
    /// high, 0.7 m behind along −X, plus the hand camera; paper Sec. V). `dual` writes
    /// OUT_head, OUT_hand (camera frames) and OUT_fused (world frame).
    #[arg(long, default_value = "single", value_name = "RIG")]
    rig: String,
    /// Depth noise: `default` (structured light, Nguyen, Izadi & Lovell 2012: axial σ growing
    /// with depth², lateral σ, grazing dropout) or `none` (exact depths).
    #[arg(long, default_value = "default", value_name = "MODEL")]
    noise: String,
    /// Seed of the noise (same seed, same files).
    #[arg(long, default_value_t = 0)]
    seed: u64,
    /// Output cloud, .ply or .pcd (camera frame; PCD VIEWPOINT / PLY comment = world_from_camera).
    #[arg(short = 'o', long = "output")]
    output: PathBuf,
}

#[derive(clap::Args, Debug)]
struct GraspArgs {
    /// The object file (objects/*.toml).
    object: PathBuf,
    /// Camera position X,Y,Z in the world, metres.
    #[arg(long, value_name = "X,Y,Z")]
    camera: Option<String>,
    /// Camera rig.
    #[arg(long, default_value = "single")]
    rig: String,
    /// Seed of the sensor noise (and of the viewpoints for --trials).
    #[arg(long, default_value_t = 0)]
    seed: u64,
    /// Number of trials from seeded viewpoints.
    #[arg(long, default_value_t = 1)]
    trials: usize,
}

#[derive(clap::Args, Debug)]
struct ExecuteArgs {
    /// The object file (objects/*.toml).
    object: PathBuf,
    /// The grasp, as the contract's JSON.
    grasp: PathBuf,
}

#[derive(clap::Args, Debug)]
struct ExperimentArgs {
    /// The experiment file (experiments/*.toml).
    config: PathBuf,
    /// Output folder (default: results/<experiment name>).
    #[arg(long, value_name = "DIR")]
    out: Option<PathBuf>,
    /// Worker threads (default: rayon's, one per core). The files do not depend on it.
    #[arg(long, value_name = "N")]
    threads: Option<usize>,
}

fn main() -> ExitCode {
    let cli = Cli::parse();
    let result = match cli.command {
        Command::Demo => cmd_demo(),
        Command::Plan(args) => cmd_plan(args),
        Command::Objects(args) => cmd_objects(args),
        Command::Scan(args) => cmd_scan(args),
        Command::Grasp(args) => cmd_grasp(args),
        Command::Execute(args) => cmd_execute(args),
        Command::Experiment(args) => cmd_experiment(args),
    };
    match result {
        Ok(code) => code,
        Err(err) => {
            eprintln!("pcagrasp: {err:#}");
            ExitCode::from(2)
        }
    }
}

/// `X,Y,Z` in metres, for the `flag` named in the error.
fn parse_xyz(flag: &str, text: &str) -> anyhow::Result<Point3> {
    let parts: Vec<&str> = text.split(',').map(str::trim).collect();
    let [x, y, z] = parts.as_slice() else {
        anyhow::bail!("{flag} {text:?}: expected X,Y,Z (three numbers, metres)");
    };
    let num = |s: &str| -> anyhow::Result<f64> {
        let v: f64 = s
            .parse()
            .with_context(|| format!("{flag} {text:?}: {s:?} is not a number"))?;
        anyhow::ensure!(v.is_finite(), "{flag} {text:?}: {s:?} is not finite");
        Ok(v)
    };
    Ok(Point3::new(num(x)?, num(y)?, num(z)?))
}

/// Print the grasp JSON on stdout; exit 0 with a grasp, 1 without.
fn print_grasp(grasp: &pcagrasp::Grasp) -> anyhow::Result<ExitCode> {
    println!("{}", serde_json::to_string_pretty(grasp)?);
    Ok(match grasp.status {
        GraspStatus::Ok => ExitCode::SUCCESS,
        GraspStatus::NoGrasp => ExitCode::from(1),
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

fn cmd_plan(args: PlanArgs) -> anyhow::Result<ExitCode> {
    let (mut cloud, report) = read_cloud(&args.cloud)?;
    eprintln!(
        "{}: {} points read, {} non-finite dropped",
        args.cloud.display(),
        cloud.len(),
        report.num_non_finite
    );
    if let Some(text) = &args.camera {
        cloud = cloud.with_camera_at(parse_xyz("--camera", text)?);
    }
    let mut params = PlannerParams::default();
    if let Some(range) = args.gripper_range {
        params.set("gripper_range_m", &range.to_string())?;
    }
    for kv in &args.params {
        let (key, value) = kv
            .split_once('=')
            .with_context(|| format!("--param {kv:?}: expected KEY=VALUE"))?;
        params.set(key.trim(), value)?;
    }
    let outcome =
        planner::plan(&cloud, &params).with_context(|| format!("{}", args.cloud.display()))?;
    if let Some(dir) = &args.plot {
        let svgs = plot::plan_svgs(&outcome, &cloud.world_from_camera_or_identity());
        write_svgs(dir, &svgs).with_context(|| format!("--plot {}", dir.display()))?;
        eprintln!("wrote {} pictures into {}", svgs.len(), dir.display());
    }
    print_grasp(&outcome.grasp)
}

/// Write `svgs` into `dir` (created if missing), each whole or not at all.
fn write_svgs(dir: &std::path::Path, svgs: &[plot::Svg]) -> std::io::Result<()> {
    std::fs::create_dir_all(dir)?;
    for svg in svgs {
        pcagrasp::files::write_atomic(&dir.join(svg.file_name), svg.text.as_bytes())?;
    }
    Ok(())
}

fn cmd_objects(args: ObjectsArgs) -> anyhow::Result<ExitCode> {
    use anyhow::Context;
    let objects = pcagrasp::objects::load_objects_dir(&args.dir)?;
    println!(
        "{:<22} {:<11} {:>22} {:>8} {:>8} {:>7} {:>9}",
        "name", "kind", "size x × y × z (mm)", "mass_kg", "friction", "convex", "triangles"
    );
    for (file, model) in &objects {
        let kind = pcagrasp::objects::ObjectSpec::load(file)?.kind;
        let e = model.extents_m() * 1000.0;
        let size = format!("{:.1} × {:.1} × {:.1}", e.x, e.y, e.z);
        println!(
            "{:<22} {:<11} {:>22} {:>8.3} {:>8.2} {:>7} {:>9}",
            model.name,
            format!("{kind:?}").to_lowercase(),
            size,
            model.mass_kg,
            model.friction,
            model.convex_parts.len(),
            model.num_triangles()
        );
    }
    if let Some(dir) = &args.export {
        std::fs::create_dir_all(dir).with_context(|| format!("creating {}", dir.display()))?;
        for (_, model) in &objects {
            let path = dir.join(format!("{}.obj", model.name));
            pcagrasp::objects::write_obj(&path, model)?;
            println!("wrote {}", path.display());
        }
    }
    Ok(ExitCode::SUCCESS)
}

fn cmd_scan(args: ScanArgs) -> anyhow::Result<ExitCode> {
    use pcagrasp::sensor::{NoiseModel, ObjectScan, ScanParams};
    let camera_in_world = args
        .camera
        .as_deref()
        .map(|t| parse_xyz("--camera", t))
        .transpose()?;
    let look_at_in_world = args
        .look_at
        .as_deref()
        .map(|t| parse_xyz("--look-at", t))
        .transpose()?;
    let rig = parse_rig(&args.rig)?;
    let noise = match args.noise.as_str() {
        "none" => NoiseModel::None,
        "default" => NoiseModel::kinect(),
        other => anyhow::bail!("--noise: expected `none` or `default`, got `{other}`"),
    };
    let ext = args
        .output
        .extension()
        .and_then(|e| e.to_str())
        .map(str::to_ascii_lowercase);
    if !matches!(ext.as_deref(), Some("pcd" | "ply")) {
        anyhow::bail!(
            "-o/--output: {} must end in .pcd or .ply",
            args.output.display()
        );
    }
    let model = pcagrasp::objects::load_object(&args.object)?;
    let params = ScanParams {
        camera_in_world,
        look_at_in_world,
        rig,
        noise,
        seed: args.seed,
        ..ScanParams::default()
    };
    let (eye, target) = pcagrasp::sensor::scan_view(&model, &params);
    let scan = pcagrasp::sensor::scan_object(&model, &params)
        .with_context(|| format!("scanning {}", args.object.display()))?;
    let clouds = match &scan {
        ObjectScan::Single(cloud) => vec![(args.output.clone(), cloud)],
        ObjectScan::Dual(dual) => vec![
            (with_suffix(&args.output, "head"), &dual.head),
            (with_suffix(&args.output, "hand"), &dual.hand),
            (with_suffix(&args.output, "fused"), &dual.fused_in_world),
        ],
    };
    eprintln!(
        "scan: {} ({rig:?} rig, camera at {:.3},{:.3},{:.3} looking at {:.3},{:.3},{:.3})",
        model.name, eye.x, eye.y, eye.z, target.x, target.y, target.z
    );
    for (path, cloud) in clouds {
        pcagrasp::cloud::io::write_cloud(&path, cloud)?;
        eprintln!("wrote {} ({} points)", path.display(), cloud.len());
    }
    Ok(ExitCode::SUCCESS)
}

/// `dir/scene.pcd` + `head` -> `dir/scene_head.pcd` (the dual rig's output names).
fn with_suffix(path: &std::path::Path, suffix: &str) -> PathBuf {
    let stem = path
        .file_stem()
        .map(|s| s.to_string_lossy())
        .unwrap_or_default();
    let ext = path
        .extension()
        .map(|e| e.to_string_lossy())
        .unwrap_or_default();
    path.with_file_name(format!("{stem}_{suffix}.{ext}"))
}

/// `--rig single|dual`.
fn parse_rig(text: &str) -> anyhow::Result<pcagrasp::sensor::RigKind> {
    match text {
        "single" => Ok(pcagrasp::sensor::RigKind::Single),
        "dual" => Ok(pcagrasp::sensor::RigKind::Dual),
        other => anyhow::bail!("--rig: expected `single` or `dual`, got `{other}`"),
    }
}

fn cmd_grasp(args: GraspArgs) -> anyhow::Result<ExitCode> {
    use anyhow::Context;
    use pcagrasp::experiment::{RigKind, grasp_trial, stats};
    let rig: RigKind = args
        .rig
        .parse()
        .map_err(|e: String| anyhow::anyhow!("--rig: {e}"))?;
    anyhow::ensure!(args.trials >= 1, "--trials: must be at least 1");
    let eye = args
        .camera
        .as_deref()
        .map(|c| parse_xyz("--camera", c))
        .transpose()?;
    let object = pcagrasp::objects::load_object(&args.object)?;
    let gripper = pcagrasp::sim::Gripper::from_urdf(pcagrasp::sim::Gripper::default_urdf_path())?;
    let noise = pcagrasp::sensor::NoiseModel::kinect();
    let params = pcagrasp::sim::TrialParams::default();
    let mut outputs = Vec::with_capacity(args.trials);
    let mut successes = 0;
    for k in 0..args.trials {
        let r = grasp_trial(&object, eye, rig, &noise, args.seed, k, &gripper, &params)
            .with_context(|| format!("{}: trial {k}", args.object.display()))?;
        successes += usize::from(r.outcome.success);
        outputs.push(serde_json::json!({ "grasp": r.grasp, "outcome": r.outcome }));
    }
    let json = if args.trials == 1 {
        outputs.pop().expect("one trial ran")
    } else {
        serde_json::Value::Array(outputs)
    };
    println!("{}", serde_json::to_string_pretty(&json)?);
    if args.trials > 1 {
        let (lo, hi) =
            stats::wilson_interval(successes, args.trials, stats::Z_95).expect("trials ≥ 1");
        eprintln!(
            "{}: {successes}/{} trials succeeded ({:.1} %, 95 % Wilson {:.1}–{:.1} %)",
            object.name,
            args.trials,
            100.0 * successes as f64 / args.trials as f64,
            100.0 * lo,
            100.0 * hi
        );
    }
    Ok(if successes == args.trials {
        ExitCode::SUCCESS
    } else {
        ExitCode::from(1)
    })
}

fn cmd_execute(args: ExecuteArgs) -> anyhow::Result<ExitCode> {
    let object = pcagrasp::objects::load_object(&args.object)?;
    let grasp = pcagrasp::planner::read_grasp(&args.grasp)?;
    let gripper = pcagrasp::sim::Gripper::from_urdf(pcagrasp::sim::Gripper::default_urdf_path())?;
    let outcome = pcagrasp::sim::run_trial(
        &object,
        &pcagrasp::geom::Isometry3::identity(),
        &grasp,
        &gripper,
        &pcagrasp::sim::TrialParams::default(),
    )?;
    println!("{}", serde_json::to_string_pretty(&outcome)?);
    Ok(if outcome.success {
        ExitCode::SUCCESS
    } else {
        ExitCode::from(1)
    })
}

fn cmd_experiment(args: ExperimentArgs) -> anyhow::Result<ExitCode> {
    use anyhow::Context;
    use pcagrasp::experiment::{Experiment, run_experiment_on, write_results};
    let exp = Experiment::load(&args.config)?;
    let out = args
        .out
        .unwrap_or_else(|| PathBuf::from("results").join(&exp.name));
    eprintln!(
        "{}: {} objects × {} viewpoints",
        exp.name,
        exp.objects.len(),
        exp.viewpoints_per_object
    );
    let results = run_experiment_on(&exp, args.threads)?;
    for path in write_results(&out, &exp, &results)? {
        eprintln!("wrote {}", path.display());
    }
    let summary = std::fs::read_to_string(out.join("summary.md"))
        .with_context(|| format!("reading back {}", out.join("summary.md").display()))?;
    print!("{summary}");
    eprintln!("{:.1} s", results.wall_s);
    Ok(ExitCode::SUCCESS)
}
