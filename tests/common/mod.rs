//! Helpers shared by the integration tests (and by `benches/` through `#[path]`): where the
//! repository's files and the shared scans are, how to run the `pcagrasp` binary, and how
//! to write a grasp in the contract's JSON (`../shared/contracts/grasp-json.md`).

// Each test crate uses only some of these.
#![allow(dead_code)]

use std::ffi::OsStr;
use std::path::{Path, PathBuf};
use std::process::{Command, Output};

use pcagrasp::planner::Grasp;

/// The environment variable naming the shared data folder (`clouds/`, `meshes/`, ...) when
/// it is not `../shared/data` beside the repository (e.g. in a git worktree elsewhere).
pub const SHARED_DATA_ENV: &str = "PCAGRASP_DATA_DIR";

/// A path inside the repository.
pub fn repo_path(relative: &str) -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join(relative)
}

/// The `objects/` folder of the repository.
pub fn objects_dir() -> PathBuf {
    repo_path("objects")
}

/// Every object file of `objects/`, loaded, with its path.
pub fn all_objects() -> Vec<(PathBuf, pcagrasp::objects::ObjectModel)> {
    pcagrasp::objects::load_objects_dir(&objects_dir())
        .expect("every object file loads")
        .into_iter()
        .map(|e| (e.file, e.model))
        .collect()
}

/// `objects/NAME.toml`.
pub fn object_file(name: &str) -> PathBuf {
    objects_dir().join(format!("{name}.toml"))
}

/// The shared data folder: `$PCAGRASP_DATA_DIR` when set, else `shared/data` beside the
/// repository (as CI lays it out). Panics with what to do when it is missing.
pub fn shared_data_dir() -> PathBuf {
    let dir = match std::env::var_os(SHARED_DATA_ENV) {
        Some(dir) => PathBuf::from(dir),
        None => repo_path("../shared/data"),
    };
    assert!(
        dir.is_dir(),
        "{} not found: lay shared/ beside the repo or set {SHARED_DATA_ENV}",
        dir.display()
    );
    dir
}

/// A real scan in the shared data's `clouds/` folder (`""` gives the folder itself).
pub fn shared_cloud(name: &str) -> PathBuf {
    shared_data_dir().join("clouds").join(name)
}

/// The `pcagrasp` binary built for these tests, not yet run.
pub fn pcagrasp_command() -> Command {
    Command::new(env!("CARGO_BIN_EXE_pcagrasp"))
}

/// Runs `pcagrasp ARGS...` to completion and returns its exit status and output.
pub fn run_pcagrasp<I, S>(args: I) -> Output
where
    I: IntoIterator<Item = S>,
    S: AsRef<OsStr>,
{
    pcagrasp_command()
        .args(args)
        .output()
        .expect("the pcagrasp binary runs")
}

/// An `ok` grasp in the contract's JSON, world frame: `position` (m), unit `approach` and
/// `closing`, `width` (m); the planner's figures are zero and the camera sits at
/// (0, −0.6, 0.3) m, as for a grasp written by hand or by another planner.
pub fn contract_grasp_json(
    position: [f64; 3],
    approach: [f64; 3],
    closing: [f64; 3],
    width_m: f64,
) -> serde_json::Value {
    serde_json::json!({
        "schema": "pcagrasp.grasp/1",
        "status": "ok",
        "failure": null,
        "frame": "world",
        "position": position,
        "approach": approach,
        "closing": closing,
        "width": width_m,
        "xoy_angle": 0.0,
        "xoz_dz": 0.0,
        "object_frame": null,
        "camera": [0.0, -0.6, 0.3],
        "points": 1000,
        "millis": 1.0
    })
}

/// [`contract_grasp_json`] parsed like any other tool's output.
pub fn contract_grasp(
    position: [f64; 3],
    approach: [f64; 3],
    closing: [f64; 3],
    width_m: f64,
) -> Grasp {
    serde_json::from_value(contract_grasp_json(position, approach, closing, width_m))
        .expect("valid grasp JSON")
}
