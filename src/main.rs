//! `pcagrasp`: command-line front end. clap + anyhow only: parse, call the library, print.

use std::path::PathBuf;
use std::process::ExitCode;

use anyhow::Context as _;
use clap::{Parser, Subcommand};
use pcagrasp::cloud::io::read_cloud;
use pcagrasp::geom::Point3;
use pcagrasp::planner::{
    self, GraspStatus, PlannerParams, VirtualViewParams, plot, plot_virtual, plot3d,
};
use pcagrasp::sensor::{NoiseModel, RigKind};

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
    /// Plan a grasp on a point cloud (PCD, PLY or XYZ), or on a head and a hand cloud (paper
    /// Sec. V: `--head H.pcd --hand H.pcd`); print the grasp JSON.
    ///
    /// Exit 0 with a grasp, 1 with `no_grasp` (JSON still printed), 2 on bad input.
    Plan(PlanArgs),
    /// List the objects in objects/ with their sizes, or export their meshes.
    Objects(ObjectsArgs),
    /// Ray-cast an object on the table with a simulated depth camera; write the cloud.
    ///
    /// Exit 1, writing nothing, when a camera returns no point (e.g. inside the object).
    Scan(ScanArgs),
    /// Scan, plan and execute in physics; print the grasp and the outcome.
    Grasp(GraspArgs),
    /// Execute a grasp given as the contract's JSON on an object, in physics.
    Execute(ExecuteArgs),
    /// Run an experiment file (experiments/*.toml): scan → plan → physics for every object
    /// and seeded viewpoint; write CSV, summary and metadata into results/.
    Experiment(ExperimentArgs),
    /// Reproduce the paper: run experiments/{table1,table2,table3,table4,fig6,fig27}.toml,
    /// write results/NAME/ for each and results/README.md with every table and plot.
    Reproduce(ReproduceArgs),
    /// Join shard folders (`experiment CONFIG --shard I/N --out DIR`) into the files one
    /// whole run writes.
    Merge(MergeArgs),
    /// Robustness sweep (experiments/robustness.toml): every planned grasp of the base
    /// experiment again under each friction, mass factor and perturbed pose.
    Robustness(RobustnessArgs),
    /// Soak: many trials of the planned grasps under random friction and grip force; exit 1
    /// on a NaN, a body leaving the scene, or a trial over 100 ms on-CPU.
    Soak(SoakArgs),
}

#[derive(clap::Args, Debug)]
struct RobustnessArgs {
    /// The sweep file (experiments/robustness.toml).
    config: PathBuf,
    /// Output folder (default: results/robustness).
    #[arg(long, value_name = "DIR")]
    out: Option<PathBuf>,
    /// Worker threads (default: one per core). The files do not depend on it.
    #[arg(long, value_name = "N")]
    threads: Option<usize>,
}

#[derive(clap::Args, Debug)]
struct SoakArgs {
    /// The experiment whose planned grasps are soaked (experiments/physics_validation.toml).
    config: PathBuf,
    /// Number of trials.
    #[arg(long, default_value_t = 10_000)]
    trials: usize,
    /// Seed of the friction and force draws.
    #[arg(long, default_value_t = 2017)]
    seed: u64,
    /// Friction range MIN,MAX.
    #[arg(long, value_name = "MIN,MAX", default_value = "0.2,1.0")]
    friction: String,
    /// Grip force range MIN,MAX per finger, newtons.
    #[arg(long, value_name = "MIN,MAX", default_value = "5,60")]
    force: String,
    /// Write soak.csv here.
    #[arg(long, value_name = "FILE")]
    csv: Option<PathBuf>,
    /// Worker threads (default: one per core).
    #[arg(long, value_name = "N")]
    threads: Option<usize>,
}

#[derive(clap::Args, Debug)]
struct PlanArgs {
    /// The cloud file (.pcd, .ply, .xyz); or give --head and --hand.
    #[arg(required_unless_present_all = ["head", "hand"], conflicts_with_all = ["head", "hand"])]
    cloud: Option<PathBuf>,
    /// Two cameras (paper Sec. V): the head camera's cloud, its pose in the file (PCD
    /// VIEWPOINT), as `pcagrasp scan --rig dual` writes OUT_head.pcd.
    #[arg(long, value_name = "HEAD.pcd", requires = "hand")]
    head: Option<PathBuf>,
    /// Two cameras: the hand camera's cloud (OUT_hand.pcd), its pose in the file.
    #[arg(long, value_name = "HAND.pcd", requires = "head")]
    hand: Option<PathBuf>,
    /// Two cameras: the step Δθ between virtual viewpoints, degrees (paper Sec. V.B).
    #[arg(long, value_name = "D", default_value_t = pcagrasp::planner::virtual_views::DEFAULT_STEP_DEG, requires = "head")]
    step_deg: f64,
    /// Camera position X,Y,Z in the cloud's world frame, metres (default: the
    /// PCD VIEWPOINT, else the origin: a camera-frame cloud).
    #[arg(long, value_name = "X,Y,Z", value_parser = parse_xyz, conflicts_with = "head")]
    camera: Option<Point3>,
    /// Up X,Y,Z in the cloud's world frame (default: +Z when --camera is given or the cloud
    /// has a pose, the camera's -Y for a camera-frame cloud with no pose). Fixes the
    /// principal axis's sign and is the axis of round objects; the JSON's `up` prints it.
    #[arg(long, value_name = "X,Y,Z", value_parser = parse_xyz)]
    up: Option<Point3>,
    /// Widest finger opening, metres.
    #[arg(long, value_name = "M")]
    gripper_range: Option<f64>,
    /// Write SVG pictures of the steps (paper Fig. 2 (e)–(i), Fig. 6) into DIR, and
    /// `scene.ply` (clusters coloured, removed plane grey, object red) and `gripper.obj`
    /// (fingers and palm at the grasp) for a 3D viewer.
    #[arg(long, value_name = "DIR")]
    plot: Option<PathBuf>,
    /// Plan once cold, then N more times in this process: the JSON's `millis` is the median
    /// of the N warm runs, `millis_cold` the first run; `stages` carry per-stage medians
    /// with `millis_min` / `millis_max` (README "Speed"). With --head/--hand: N plans, their
    /// median, min and max on stderr.
    #[arg(long, value_name = "N", value_parser = clap::value_parser!(u32).range(1..=100_000))]
    repeat: Option<u32>,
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

/// `--noise`: which depth noise the simulated camera applies.
#[derive(Debug, Clone, Copy, clap::ValueEnum)]
enum NoiseArg {
    /// Structured light (Nguyen, Izadi & Lovell 2012): axial σ growing with depth², lateral
    /// σ, grazing dropout.
    Default,
    /// Exact depths.
    None,
}

impl NoiseArg {
    fn model(self) -> NoiseModel {
        match self {
            NoiseArg::Default => NoiseModel::kinect(),
            NoiseArg::None => NoiseModel::None,
        }
    }
}

#[derive(clap::Args, Debug)]
struct ScanArgs {
    /// The object file (objects/*.toml).
    object: PathBuf,
    /// Camera position X,Y,Z in the world, metres (default: 0.6 m from the looked-at point,
    /// 35° above the horizontal, on the world +X side: an eye-in-hand view).
    #[arg(long, value_name = "X,Y,Z", allow_hyphen_values = true, value_parser = parse_xyz)]
    camera: Option<Point3>,
    /// Point the camera looks at, X,Y,Z in the world, metres (default: the centre of the
    /// object's bounding box; the dual rig's head camera looks at it too).
    #[arg(long, value_name = "X,Y,Z", allow_hyphen_values = true, value_parser = parse_xyz)]
    look_at: Option<Point3>,
    /// Camera rig: `single` (one eye-in-hand camera) or `dual` (a fixed head camera 1.35 m
    /// high, 0.7 m behind along −X, plus the hand camera; paper Sec. V). `dual` writes
    /// OUT_head, OUT_hand (camera frames) and OUT_fused (world frame).
    #[arg(long, value_enum, default_value_t = RigKind::Single, value_name = "RIG")]
    rig: RigKind,
    /// Depth noise.
    #[arg(long, value_enum, default_value_t = NoiseArg::Default, value_name = "MODEL")]
    noise: NoiseArg,
    /// Seed of the noise (same seed, same files).
    #[arg(long, default_value_t = 0)]
    seed: u64,
    /// Output cloud, .ply or .pcd (camera frame; PCD VIEWPOINT / PLY comment = world_from_camera).
    #[arg(short = 'o', long = "output", value_parser = parse_cloud_output)]
    output: PathBuf,
}

#[derive(clap::Args, Debug)]
struct GraspArgs {
    /// The object file (objects/*.toml).
    object: PathBuf,
    /// Camera position X,Y,Z in the world, metres.
    #[arg(long, value_name = "X,Y,Z", allow_hyphen_values = true, value_parser = parse_xyz)]
    camera: Option<Point3>,
    /// Camera rig.
    #[arg(long, value_enum, default_value_t = RigKind::Single)]
    rig: RigKind,
    /// Seed of the sensor noise (and of the viewpoints for --trials).
    #[arg(long, default_value_t = 0)]
    seed: u64,
    /// Number of trials from seeded viewpoints.
    #[arg(long, default_value_t = 1)]
    trials: usize,
    /// `--rig dual`: the step Δθ between virtual viewpoints, degrees (paper Sec. V.B).
    #[arg(long, value_name = "D", default_value_t = pcagrasp::planner::virtual_views::DEFAULT_STEP_DEG)]
    step_deg: f64,
    /// Most views per trial (paper Sec. II.C): on a `no_grasp` the camera moves by the
    /// viewpoint change (eq. 6) and the object is scanned and planned again; the grasp's
    /// `views` lists every view tried. 1 = a single view.
    #[arg(long, value_name = "K", default_value_t = pcagrasp::experiment::closed_loop::DEFAULT_MAX_VIEWS)]
    max_views: usize,
    /// Override a planner parameter, as for `plan` (e.g. `--param selection=paper`).
    #[arg(long = "param", value_name = "KEY=VALUE")]
    params: Vec<String>,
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
    /// Also write every trial for a replay in another simulator (crosscheck/README.md).
    #[arg(long, value_name = "DIR")]
    export_trials: Option<PathBuf>,
    /// Run only shard I of N (a reproduction config; job j belongs to shard j mod N) into
    /// --out; join the shards with `pcagrasp merge`.
    #[arg(long, value_name = "I/N")]
    shard: Option<pcagrasp::experiment::paper::Shard>,
}

#[derive(clap::Args, Debug)]
struct ReproduceArgs {
    /// Folder of the reproduction configs.
    #[arg(long, value_name = "DIR", default_value = "experiments")]
    experiments: PathBuf,
    /// Output folder: NAME/ per config and README.md.
    #[arg(long, value_name = "DIR", default_value = "results")]
    out: PathBuf,
    /// Worker threads (default: one per core). The files do not depend on it.
    #[arg(long, value_name = "N")]
    threads: Option<usize>,
}

#[derive(clap::Args, Debug)]
struct MergeArgs {
    /// The shard folders, any order.
    #[arg(required = true)]
    shards: Vec<PathBuf>,
    /// Output folder.
    #[arg(long, value_name = "DIR")]
    out: PathBuf,
}

fn main() -> ExitCode {
    let result = match Cli::parse().command {
        Command::Demo => cmd_demo(),
        Command::Plan(args) => cmd_plan(args),
        Command::Objects(args) => cmd_objects(args),
        Command::Scan(args) => cmd_scan(args),
        Command::Grasp(args) => cmd_grasp(args),
        Command::Execute(args) => cmd_execute(args),
        Command::Experiment(args) => cmd_experiment(args),
        Command::Reproduce(args) => cmd_reproduce(args),
        Command::Merge(args) => cmd_merge(args),
        Command::Robustness(args) => cmd_robustness(args),
        Command::Soak(args) => cmd_soak(args),
    };
    result.unwrap_or_else(|err| {
        eprintln!("pcagrasp: {err:#}");
        ExitCode::from(2)
    })
}

/// `X,Y,Z` in metres (three finite numbers).
fn parse_xyz(text: &str) -> Result<Point3, String> {
    let parts: Vec<&str> = text.split(',').map(str::trim).collect();
    let [x, y, z] = parts.as_slice() else {
        return Err("expected X,Y,Z (three numbers, metres)".into());
    };
    let num = |s: &str| match s.parse::<f64>() {
        Ok(v) if v.is_finite() => Ok(v),
        Ok(_) => Err(format!("{s:?} is not finite")),
        Err(_) => Err(format!("{s:?} is not a number")),
    };
    Ok(Point3::new(num(x)?, num(y)?, num(z)?))
}

/// A `.pcd` or `.ply` path (the formats `scan` writes).
fn parse_cloud_output(text: &str) -> Result<PathBuf, String> {
    let path = PathBuf::from(text);
    let ext = path.extension().and_then(|e| e.to_str());
    match ext.map(str::to_ascii_lowercase).as_deref() {
        Some("pcd" | "ply") => Ok(path),
        _ => Err(format!("{text} must end in .pcd or .ply")),
    }
}

/// Exit 0 when `ok`, else 1 (no grasp, a failed trial, an empty scan).
fn exit_code(ok: bool) -> ExitCode {
    if ok {
        ExitCode::SUCCESS
    } else {
        ExitCode::from(1)
    }
}

/// Print the grasp JSON on stdout; exit 0 with a grasp, 1 without.
fn print_grasp(grasp: &pcagrasp::Grasp) -> anyhow::Result<ExitCode> {
    println!("{}", serde_json::to_string_pretty(grasp)?);
    Ok(exit_code(grasp.status == GraspStatus::Ok))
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

/// `--step-deg D` as the virtual-viewpoint parameters (checked by the planner).
fn view_params(step_deg: f64) -> anyhow::Result<VirtualViewParams> {
    let views = VirtualViewParams {
        step_rad: step_deg.to_radians(),
    };
    views.validate().context("--step-deg")?;
    Ok(views)
}

fn cmd_plan(args: PlanArgs) -> anyhow::Result<ExitCode> {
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

/// The planner parameters of `plan`: defaults, `--gripper-range`, then every `--param`.
fn planner_params(args: &PlanArgs) -> anyhow::Result<PlannerParams> {
    let mut params = PlannerParams::default();
    if let Some(range) = args.gripper_range {
        params.set("gripper_range_m", &range.to_string())?;
    }
    set_params(&mut params, &args.params)?;
    Ok(params)
}

/// Apply every `--param KEY=VALUE` to `params`, in order.
fn set_params(params: &mut PlannerParams, key_values: &[String]) -> anyhow::Result<()> {
    for kv in key_values {
        let (key, value) = kv
            .split_once('=')
            .with_context(|| format!("--param {kv:?}: expected KEY=VALUE"))?;
        params.set(key.trim(), value)?;
    }
    Ok(())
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

fn cmd_grasp(args: GraspArgs) -> anyhow::Result<ExitCode> {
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

fn cmd_execute(args: ExecuteArgs) -> anyhow::Result<ExitCode> {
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

fn cmd_experiment(args: ExperimentArgs) -> anyhow::Result<ExitCode> {
    use pcagrasp::experiment::{Experiment, ResultFiles, run_experiment_on};
    let text = std::fs::read_to_string(&args.config)
        .with_context(|| format!("reading {}", args.config.display()))?;
    if pcagrasp::experiment::paper::PaperConfig::is_paper_config(&text) {
        return cmd_paper_experiment(args);
    }
    anyhow::ensure!(
        args.shard.is_none(),
        "--shard: only for reproduction configs (experiments/table1.toml, ...)"
    );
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
    let files = ResultFiles::new(&exp, &results)?;
    for path in files.write_into(&out)? {
        eprintln!("wrote {}", path.display());
    }
    print!("{}", files.summary_md());
    if let Some(dir) = &args.export_trials {
        let n = pcagrasp::experiment::export::export_trials(&exp, &results, dir)?;
        eprintln!("exported {n} trials to {}", dir.display());
    }
    eprintln!("{:.1} s", results.wall_s);
    Ok(ExitCode::SUCCESS)
}

/// A rayon pool of `threads` workers (`None`: one per core).
fn thread_pool(threads: Option<usize>) -> anyhow::Result<rayon::ThreadPool> {
    let mut pool = rayon::ThreadPoolBuilder::new();
    if let Some(n) = threads {
        anyhow::ensure!(n >= 1, "--threads: must be at least 1");
        pool = pool.num_threads(n);
    }
    Ok(pool.build()?)
}

/// A progress bar on stderr when it is a terminal (nothing otherwise): `tick` once per job.
struct Progress {
    total: usize,
    done: std::sync::atomic::AtomicUsize,
    terminal: bool,
}

impl Progress {
    fn new(total: usize) -> Self {
        use std::io::IsTerminal as _;
        Progress {
            total,
            done: Default::default(),
            terminal: std::io::stderr().is_terminal(),
        }
    }

    fn tick(&self, label: &str) {
        let done = self.done.fetch_add(1, std::sync::atomic::Ordering::Relaxed) + 1;
        if self.terminal {
            let width = 40;
            let filled = width * done / self.total.max(1);
            eprint!(
                "\r[{}{}] {done}/{} {label:<8}",
                "#".repeat(filled),
                " ".repeat(width - filled),
                self.total
            );
            if done == self.total {
                eprintln!();
            }
        }
    }
}

fn cmd_paper_experiment(args: ExperimentArgs) -> anyhow::Result<ExitCode> {
    use pcagrasp::experiment::paper::{
        GitState, PaperConfig, PaperFiles, jobs, run_paper, write_shard,
    };
    let cfg = PaperConfig::load(&args.config)?;
    let num_jobs = jobs(&cfg, args.shard).len();
    eprintln!(
        "{} ({}): {} objects, {} jobs{}",
        cfg.name,
        cfg.reproduces,
        cfg.objects.len(),
        num_jobs,
        args.shard
            .map(|s| format!(" in shard {s}"))
            .unwrap_or_default()
    );
    let progress = Progress::new(num_jobs);
    let start = std::time::Instant::now();
    let run = thread_pool(args.threads)?
        .install(|| run_paper(&cfg, args.shard, &|| progress.tick(&cfg.name)))?;
    let git = GitState::of_config(&cfg);
    let paths = match args.shard {
        Some(shard) => {
            let out = args
                .out
                .context("--shard needs --out DIR (each shard writes its own folder)")?;
            write_shard(&out, &cfg, shard, &run, &git)?
        }
        None => {
            let out = args
                .out
                .unwrap_or_else(|| PathBuf::from("results").join(&cfg.name));
            let files = PaperFiles::new(&cfg, &run, &git)?;
            let paths = files.write_into(&out)?;
            if let Some(t) = files.get("table.md") {
                print!("{t}");
            }
            paths
        }
    };
    for path in paths {
        eprintln!("wrote {}", path.display());
    }
    eprintln!("{:.1} s", start.elapsed().as_secs_f64());
    Ok(ExitCode::SUCCESS)
}

fn cmd_reproduce(args: ReproduceArgs) -> anyhow::Result<ExitCode> {
    use pcagrasp::experiment::paper::{
        GitState, PaperConfig, PaperFiles, REPRODUCE_CONFIGS, jobs, reproduce_readme, run_paper,
    };
    let start = std::time::Instant::now();
    let configs: Vec<PaperConfig> = REPRODUCE_CONFIGS
        .iter()
        .map(|name| PaperConfig::load(&args.experiments.join(format!("{name}.toml"))))
        .collect::<Result<_, _>>()?;
    let total = configs.iter().map(|c| jobs(c, None).len()).sum();
    eprintln!("reproduce: {} configs, {total} jobs", configs.len());
    let progress = Progress::new(total);
    let pool = thread_pool(args.threads)?;
    let mut runs = Vec::with_capacity(configs.len());
    let mut revision = String::from("unknown");
    for cfg in configs {
        let run = pool.install(|| run_paper(&cfg, None, &|| progress.tick(&cfg.name)))?;
        let git = GitState::of_config(&cfg);
        revision = git.revision.clone();
        let files = PaperFiles::new(&cfg, &run, &git)?;
        files.write_into(&args.out.join(&cfg.name))?;
        runs.push((cfg, run, files));
    }
    let readme = reproduce_readme(&runs, &revision);
    let path = args.out.join("README.md");
    pcagrasp::files::write_atomic(&path, readme.as_bytes())
        .with_context(|| format!("writing {}", path.display()))?;
    for (cfg, _, _) in &runs {
        eprintln!("wrote {}", args.out.join(&cfg.name).display());
    }
    eprintln!(
        "wrote {}; {:.1} s",
        path.display(),
        start.elapsed().as_secs_f64()
    );
    Ok(ExitCode::SUCCESS)
}

fn cmd_merge(args: MergeArgs) -> anyhow::Result<ExitCode> {
    use pcagrasp::experiment::paper::{PaperFiles, merge_shards};
    let (cfg, run, git) = merge_shards(&args.shards)?;
    let files = PaperFiles::new(&cfg, &run, &git)?;
    for path in files.write_into(&args.out)? {
        eprintln!("wrote {}", path.display());
    }
    eprintln!(
        "merged {} shards of {}: {} rows",
        args.shards.len(),
        cfg.name,
        run.rows.len()
    );
    Ok(ExitCode::SUCCESS)
}

fn cmd_robustness(args: RobustnessArgs) -> anyhow::Result<ExitCode> {
    use pcagrasp::experiment::robustness::{Robustness, run_robustness, write_robustness};
    let r = Robustness::load(&args.config)?;
    let out = args
        .out
        .unwrap_or_else(|| PathBuf::from("results/robustness"));
    let t0 = std::time::Instant::now();
    let res = thread_pool(args.threads)?.install(|| run_robustness(&r))?;
    for path in write_robustness(&res, &out)? {
        eprintln!("wrote {}", path.display());
    }
    eprintln!(
        "{} sweep trials, {:.1} s",
        res.records.len(),
        t0.elapsed().as_secs_f64()
    );
    Ok(ExitCode::SUCCESS)
}

/// `MIN,MAX` as two numbers.
fn range(flag: &str, text: &str) -> anyhow::Result<(f64, f64)> {
    let parts: Vec<&str> = text.split(',').collect();
    let [a, b] = parts[..] else {
        anyhow::bail!("--{flag}: expected MIN,MAX, got {text:?}");
    };
    let num = |s: &str| {
        s.trim()
            .parse::<f64>()
            .with_context(|| format!("--{flag}: {s:?} is not a number"))
    };
    Ok((num(a)?, num(b)?))
}

fn cmd_soak(args: SoakArgs) -> anyhow::Result<ExitCode> {
    use pcagrasp::experiment::Experiment;
    use pcagrasp::experiment::soak::{
        SoakParams, TRIAL_BUDGET_MS, run_soak, soak_csv, summarize_soak,
    };
    let exp = Experiment::load(&args.config)?;
    let p = SoakParams {
        num_trials: args.trials,
        seed: args.seed,
        friction: range("friction", &args.friction)?,
        force_n: range("force", &args.force)?,
    };
    anyhow::ensure!(p.num_trials >= 1, "--trials must be at least 1");
    let t0 = std::time::Instant::now();
    let (_, records) = thread_pool(args.threads)?.install(|| run_soak(&exp, &p))?;
    let wall_s = t0.elapsed().as_secs_f64();
    if let Some(path) = &args.csv {
        pcagrasp::files::write_atomic(path, soak_csv(&records).as_bytes())
            .with_context(|| format!("writing {}", path.display()))?;
        eprintln!("wrote {}", path.display());
    }
    let s = summarize_soak(&records);
    println!(
        "soak: {} trials ({} s), {} successes, {} NaN, {} left the scene (farthest body {:.3} m)",
        s.trials,
        wall_s.round(),
        s.successes,
        s.non_finite,
        s.left_scene,
        s.max_body_distance_m
    );
    println!(
        "wall ms per trial: median {:.1}, p99 {:.1}, max {:.1}; over {TRIAL_BUDGET_MS} ms: {}",
        s.wall_ms[0], s.wall_ms[1], s.wall_ms[2], s.over_budget.0
    );
    if let (Some(c), Some(n)) = (s.cpu_ms, s.over_budget.1) {
        println!(
            "on-CPU ms per trial: median {:.1}, p99 {:.1}, max {:.1}; over {TRIAL_BUDGET_MS} ms: {n}",
            c[0], c[1], c[2]
        );
    }
    let cpu_over = s.over_budget.1.unwrap_or(s.over_budget.0);
    Ok(exit_code(
        s.non_finite == 0 && s.left_scene == 0 && cpu_over == 0,
    ))
}
