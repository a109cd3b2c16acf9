//! The clap structs: every subcommand, its flags, their help text and parsers.

use std::path::PathBuf;

use clap::{Parser, Subcommand};
use pcagrasp::geom::Point3;
use pcagrasp::sensor::{NoiseModel, RigKind};

/// Fast two-finger grasp planning on partial point clouds (Lei, Chen & Wisse 2017).
#[derive(Parser, Debug)]
#[command(name = "pcagrasp", version, about)]
pub struct Cli {
    #[command(subcommand)]
    pub command: Command,
}

#[derive(Subcommand, Debug)]
pub enum Command {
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
pub struct RobustnessArgs {
    /// The sweep file (experiments/robustness.toml).
    pub config: PathBuf,
    /// Output folder (default: results/robustness).
    #[arg(long, value_name = "DIR")]
    pub out: Option<PathBuf>,
    /// Worker threads (default: one per core). The files do not depend on it.
    #[arg(long, value_name = "N")]
    pub threads: Option<usize>,
}

#[derive(clap::Args, Debug)]
pub struct SoakArgs {
    /// The experiment whose planned grasps are soaked (experiments/physics_validation.toml).
    pub config: PathBuf,
    /// Number of trials.
    #[arg(long, default_value_t = 10_000)]
    pub trials: usize,
    /// Seed of the friction and force draws.
    #[arg(long, default_value_t = 2017)]
    pub seed: u64,
    /// Friction range MIN,MAX.
    #[arg(long, value_name = "MIN,MAX", default_value = "0.2,1.0")]
    pub friction: String,
    /// Grip force range MIN,MAX per finger, newtons.
    #[arg(long, value_name = "MIN,MAX", default_value = "5,60")]
    pub force: String,
    /// Write soak.csv here.
    #[arg(long, value_name = "FILE")]
    pub csv: Option<PathBuf>,
    /// Worker threads (default: one per core).
    #[arg(long, value_name = "N")]
    pub threads: Option<usize>,
}

#[derive(clap::Args, Debug)]
pub struct PlanArgs {
    /// The cloud file (.pcd, .ply, .xyz); or give --head and --hand.
    #[arg(required_unless_present_all = ["head", "hand"], conflicts_with_all = ["head", "hand"])]
    pub cloud: Option<PathBuf>,
    /// Two cameras (paper Sec. V): the head camera's cloud, its pose in the file (PCD
    /// VIEWPOINT), as `pcagrasp scan --rig dual` writes OUT_head.pcd.
    #[arg(long, value_name = "HEAD.pcd", requires = "hand")]
    pub head: Option<PathBuf>,
    /// Two cameras: the hand camera's cloud (OUT_hand.pcd), its pose in the file.
    #[arg(long, value_name = "HAND.pcd", requires = "head")]
    pub hand: Option<PathBuf>,
    /// Two cameras: the step Δθ between virtual viewpoints, degrees (paper Sec. V.B).
    #[arg(long, value_name = "D", default_value_t = pcagrasp::planner::virtual_views::DEFAULT_STEP_DEG, requires = "head")]
    pub step_deg: f64,
    /// Camera position X,Y,Z in the cloud's world frame, metres (default: the
    /// PCD VIEWPOINT, else the origin: a camera-frame cloud).
    #[arg(long, value_name = "X,Y,Z", value_parser = parse_xyz, conflicts_with = "head")]
    pub camera: Option<Point3>,
    /// Up X,Y,Z in the cloud's world frame (default: +Z when --camera is given or the cloud
    /// has a pose, the camera's -Y for a camera-frame cloud with no pose). Fixes the
    /// principal axis's sign and is the axis of round objects; the JSON's `up` prints it.
    #[arg(long, value_name = "X,Y,Z", value_parser = parse_xyz)]
    pub up: Option<Point3>,
    /// Widest finger opening, metres.
    #[arg(long, value_name = "M")]
    pub gripper_range: Option<f64>,
    /// Write SVG pictures of the steps (paper Fig. 2 (e)–(i), Fig. 6) into DIR, and
    /// `scene.ply` (clusters coloured, removed plane grey, object red) and `gripper.obj`
    /// (fingers and palm at the grasp) for a 3D viewer.
    #[arg(long, value_name = "DIR")]
    pub plot: Option<PathBuf>,
    /// Plan once cold, then N more times in this process: the JSON's `millis` is the median
    /// of the N warm runs, `millis_cold` the first run; `stages` carry per-stage medians
    /// with `millis_min` / `millis_max` (README "Speed"). With --head/--hand: N plans, their
    /// median, min and max on stderr.
    #[arg(long, value_name = "N", value_parser = clap::value_parser!(u32).range(1..=100_000))]
    pub repeat: Option<u32>,
    /// Override a planner parameter (README "Planner parameters"), e.g.
    /// `--param filter.voxel.voxel_size_m=0.004`, `--param viewpoint.min_rotation_deg=10`.
    #[arg(long = "param", value_name = "KEY=VALUE")]
    pub params: Vec<String>,
}

#[derive(clap::Args, Debug)]
pub struct ObjectsArgs {
    /// Write each object's ray-casting mesh as OBJ (metres, standing on the table) into DIR.
    #[arg(long, value_name = "DIR")]
    pub export: Option<PathBuf>,
    /// Folder of object TOML files.
    #[arg(long, default_value = "objects")]
    pub dir: PathBuf,
}

/// `--noise`: which depth noise the simulated camera applies.
#[derive(Debug, Clone, Copy, clap::ValueEnum)]
pub enum NoiseArg {
    /// Structured light (Nguyen, Izadi & Lovell 2012): axial σ growing with depth², lateral
    /// σ, grazing dropout.
    Default,
    /// Exact depths.
    None,
}

impl NoiseArg {
    pub fn model(self) -> NoiseModel {
        match self {
            NoiseArg::Default => NoiseModel::kinect(),
            NoiseArg::None => NoiseModel::None,
        }
    }
}

#[derive(clap::Args, Debug)]
pub struct ScanArgs {
    /// The object file (objects/*.toml).
    pub object: PathBuf,
    /// Camera position X,Y,Z in the world, metres (default: 0.6 m from the looked-at point,
    /// 35° above the horizontal, on the world +X side: an eye-in-hand view).
    #[arg(long, value_name = "X,Y,Z", allow_hyphen_values = true, value_parser = parse_xyz)]
    pub camera: Option<Point3>,
    /// Point the camera looks at, X,Y,Z in the world, metres (default: the centre of the
    /// object's bounding box; the dual rig's head camera looks at it too).
    #[arg(long, value_name = "X,Y,Z", allow_hyphen_values = true, value_parser = parse_xyz)]
    pub look_at: Option<Point3>,
    /// Camera rig: `single` (one eye-in-hand camera) or `dual` (a fixed head camera 1.35 m
    /// high, 0.7 m behind along −X, plus the hand camera; paper Sec. V). `dual` writes
    /// OUT_head, OUT_hand (camera frames) and OUT_fused (world frame).
    #[arg(long, value_enum, default_value_t = RigKind::Single, value_name = "RIG")]
    pub rig: RigKind,
    /// Depth noise.
    #[arg(long, value_enum, default_value_t = NoiseArg::Default, value_name = "MODEL")]
    pub noise: NoiseArg,
    /// Seed of the noise (same seed, same files).
    #[arg(long, default_value_t = 0)]
    pub seed: u64,
    /// Output cloud, .ply or .pcd (camera frame; PCD VIEWPOINT / PLY comment = world_from_camera).
    #[arg(short = 'o', long = "output", value_parser = parse_cloud_output)]
    pub output: PathBuf,
}

#[derive(clap::Args, Debug)]
pub struct GraspArgs {
    /// The object file (objects/*.toml).
    pub object: PathBuf,
    /// Camera position X,Y,Z in the world, metres.
    #[arg(long, value_name = "X,Y,Z", allow_hyphen_values = true, value_parser = parse_xyz)]
    pub camera: Option<Point3>,
    /// Camera rig.
    #[arg(long, value_enum, default_value_t = RigKind::Single)]
    pub rig: RigKind,
    /// Seed of the sensor noise (and of the viewpoints for --trials).
    #[arg(long, default_value_t = 0)]
    pub seed: u64,
    /// Number of trials from seeded viewpoints.
    #[arg(long, default_value_t = 1)]
    pub trials: usize,
    /// `--rig dual`: the step Δθ between virtual viewpoints, degrees (paper Sec. V.B).
    #[arg(long, value_name = "D", default_value_t = pcagrasp::planner::virtual_views::DEFAULT_STEP_DEG)]
    pub step_deg: f64,
    /// Most views per trial (paper Sec. II.C): on a `no_grasp` the camera moves by the
    /// viewpoint change (eq. 6) and the object is scanned and planned again; the grasp's
    /// `views` lists every view tried. 1 = a single view.
    #[arg(long, value_name = "K", default_value_t = pcagrasp::experiment::closed_loop::DEFAULT_MAX_VIEWS)]
    pub max_views: usize,
    /// Override a planner parameter, as for `plan` (e.g. `--param selection=paper`).
    #[arg(long = "param", value_name = "KEY=VALUE")]
    pub params: Vec<String>,
}

#[derive(clap::Args, Debug)]
pub struct ExecuteArgs {
    /// The object file (objects/*.toml).
    pub object: PathBuf,
    /// The grasp, as the contract's JSON.
    pub grasp: PathBuf,
}

#[derive(clap::Args, Debug)]
pub struct ExperimentArgs {
    /// The experiment file (experiments/*.toml).
    pub config: PathBuf,
    /// Output folder (default: results/<experiment name>).
    #[arg(long, value_name = "DIR")]
    pub out: Option<PathBuf>,
    /// Worker threads (default: rayon's, one per core). The files do not depend on it.
    #[arg(long, value_name = "N")]
    pub threads: Option<usize>,
    /// Also write every trial for a replay in another simulator (crosscheck/README.md).
    #[arg(long, value_name = "DIR")]
    pub export_trials: Option<PathBuf>,
    /// Run only shard I of N (a reproduction config; job j belongs to shard j mod N) into
    /// --out; join the shards with `pcagrasp merge`.
    #[arg(long, value_name = "I/N")]
    pub shard: Option<pcagrasp::experiment::paper::Shard>,
    /// Run only these camera rigs, in this arm order (comma-separated `single`, `dual`),
    /// instead of the config's `rigs`, e.g. `--rigs single --selections paper` for one arm.
    #[arg(long, value_name = "RIG,...", value_delimiter = ',')]
    pub rigs: Option<Vec<RigKind>>,
    /// Run only these grasp selections, in this arm order (comma-separated `paper`,
    /// `robust`), instead of the config's `selections`.
    #[arg(long, value_name = "SELECTION,...", value_delimiter = ',')]
    pub selections: Option<Vec<pcagrasp::planner::Selection>>,
}

#[derive(clap::Args, Debug)]
pub struct ReproduceArgs {
    /// Folder of the reproduction configs.
    #[arg(long, value_name = "DIR", default_value = "experiments")]
    pub experiments: PathBuf,
    /// Output folder: NAME/ per config and README.md.
    #[arg(long, value_name = "DIR", default_value = "results")]
    pub out: PathBuf,
    /// Worker threads (default: one per core). The files do not depend on it.
    #[arg(long, value_name = "N")]
    pub threads: Option<usize>,
}

#[derive(clap::Args, Debug)]
pub struct MergeArgs {
    /// The shard folders, any order.
    #[arg(required = true)]
    pub shards: Vec<PathBuf>,
    /// Output folder.
    #[arg(long, value_name = "DIR")]
    pub out: PathBuf,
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
