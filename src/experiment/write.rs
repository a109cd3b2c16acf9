//! Writing an experiment's result folder (`results/<name>/`): every file of
//! [`super::tables`] and [`super::summary`], plus `metadata.json` (git revision, config
//! echo, seed, crate versions; no date, so deterministic), each through
//! [`crate::files::write_atomic`]. Same experiment and seed give byte-identical
//! deterministic files whatever the thread count.

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

use super::config::Experiment;
use super::error::ExperimentError;
use super::runner::ExperimentResults;
use super::summary::summary_md;
use super::tables::{
    bins_csv, correlations, correlations_csv, summarize, summary_csv, timing_csv, trials_csv,
};

/// The package versions this binary was built with, from the crate's `Cargo.lock`
/// (rapier changes numbers between releases).
pub fn crate_versions() -> BTreeMap<String, String> {
    let mut out = BTreeMap::new();
    out.insert("pcagrasp".into(), env!("CARGO_PKG_VERSION").into());
    let lock: toml::Table = match include_str!("../../Cargo.lock").parse() {
        Ok(t) => t,
        Err(_) => return out,
    };
    let wanted = ["rapier3d", "parry3d", "rapier3d-urdf", "nalgebra", "rayon"];
    if let Some(packages) = lock.get("package").and_then(|p| p.as_array()) {
        for p in packages {
            let name = p.get("name").and_then(|v| v.as_str());
            let version = p.get("version").and_then(|v| v.as_str());
            if let (Some(n), Some(v)) = (name, version)
                && wanted.contains(&n)
            {
                out.insert(n.to_string(), v.to_string());
            }
        }
    }
    out
}

/// `git rev-parse HEAD` in `dir`, or `"unknown"`; and whether tracked files differ from it.
pub(crate) fn git_revision(dir: &Path) -> (String, Option<bool>) {
    let run = |args: &[&str]| {
        std::process::Command::new("git")
            .args(args)
            .current_dir(dir)
            .output()
            .ok()
            .filter(|o| o.status.success())
            .map(|o| String::from_utf8_lossy(&o.stdout).trim().to_string())
    };
    match run(&["rev-parse", "HEAD"]) {
        Some(rev) if !rev.is_empty() => {
            let dirty = run(&["status", "--porcelain", "--untracked-files=no"]).map(|s| {
                // The results folder itself is being rewritten: ignore it.
                s.lines().any(|l| !l.contains("results/"))
            });
            (rev, dirty)
        }
        _ => ("unknown".into(), None),
    }
}

/// `metadata.json` as text: no date, no thread count, no wall time (deterministic).
pub fn metadata_json(exp: &Experiment, res: &ExperimentResults) -> String {
    let dir = exp
        .file
        .parent()
        .filter(|p| !p.as_os_str().is_empty())
        .unwrap_or(Path::new("."));
    let (rev, dirty) = git_revision(dir);
    let file_name = |p: &Path| {
        p.file_name()
            .map(|f| f.to_string_lossy().into_owned())
            .unwrap_or_default()
    };
    let v = serde_json::json!({
        "schema": "pcagrasp.experiment_metadata/1",
        "experiment": exp.name,
        "config_file": file_name(&exp.file),
        "config_toml": std::fs::read_to_string(&exp.file).ok(),
        "git_revision": rev,
        "git_dirty": dirty,
        "seed": exp.seed,
        "seed_derivation": "trial seed = splitmix64 hash of (seed, object index, viewpoint index); \
                            viewpoint drawn from it, sensor noise from a hash of it",
        "objects": res.object_names,
        "object_files": exp.objects.iter().map(|p| file_name(p)).collect::<Vec<_>>(),
        "viewpoints_per_object": exp.viewpoints_per_object,
        "viewpoint_sampler": exp.viewpoints,
        "rigs": exp.rigs,
        "selections": exp.selections,
        "noise": if exp.noise { "kinect (sensor::NoiseModel::kinect)" } else { "none" },
        "gripper_urdf": file_name(&exp.gripper_urdf),
        "gripper": res.gripper_name,
        "planner_params": res.planner,
        "trial_params": exp.trial,
        "frictions": exp.frictions,
        "num_trials": res.records.len(),
        "crate_versions": crate_versions(),
    });
    let mut text = serde_json::to_string_pretty(&v).expect("a json! value serialises");
    text.push('\n');
    text
}

/// Every result file of a run as text, in writing order: `trials.csv`, `summary.csv`,
/// `correlations.csv`, `bins.csv`, `summary.md`, `metadata.json`, `timing.csv`.
#[derive(Debug, Clone, PartialEq)]
pub struct ResultFiles {
    files: Vec<(&'static str, String)>,
}

impl ResultFiles {
    /// The texts of every result file of `res` (reads the experiment file and asks git for
    /// the revision, for `metadata.json`).
    ///
    /// # Errors
    /// [`ExperimentError::Csv`].
    pub fn new(exp: &Experiment, res: &ExperimentResults) -> Result<Self, ExperimentError> {
        let groups = summarize(res);
        let cs = correlations(res);
        Ok(ResultFiles {
            files: vec![
                ("trials.csv", trials_csv(res)?),
                ("summary.csv", summary_csv(&groups)?),
                ("correlations.csv", correlations_csv(&cs)?),
                ("bins.csv", bins_csv(res)?),
                ("summary.md", summary_md(exp, res, &groups, &cs)),
                ("metadata.json", metadata_json(exp, res)),
                ("timing.csv", timing_csv(res)?),
            ],
        })
    }

    /// The text of the file `name` (`summary.csv`, ...), if it is one of them.
    pub fn get(&self, name: &str) -> Option<&str> {
        self.files
            .iter()
            .find(|(n, _)| *n == name)
            .map(|(_, text)| text.as_str())
    }

    /// `summary.md`: the tables people read.
    pub fn summary_md(&self) -> &str {
        self.get("summary.md")
            .expect("ResultFiles::new makes summary.md")
    }

    /// Writes every file into `dir` (created if needed), each through
    /// [`crate::files::write_atomic`]; returns their paths.
    ///
    /// # Errors
    /// [`ExperimentError::Io`] naming the folder or the file.
    pub fn write_into(&self, dir: &Path) -> Result<Vec<PathBuf>, ExperimentError> {
        write_files(dir, &self.files)
    }
}

/// Writes each `(name, text)` into `dir` (created if needed) through
/// [`crate::files::write_atomic`]; returns their paths. The one writer of result folders
/// (experiments, the robustness sweep, the paper's reproduction).
///
/// # Errors
/// [`ExperimentError::Io`] naming the folder or the file.
pub(crate) fn write_files<N: AsRef<str>, T: AsRef<str>>(
    dir: &Path,
    files: &[(N, T)],
) -> Result<Vec<PathBuf>, ExperimentError> {
    std::fs::create_dir_all(dir).map_err(|source| ExperimentError::Io {
        file: dir.to_path_buf(),
        source,
    })?;
    files
        .iter()
        .map(|(name, text)| {
            let path = dir.join(name.as_ref());
            crate::files::write_atomic(&path, text.as_ref().as_bytes()).map_err(|source| {
                ExperimentError::Io {
                    file: path.clone(),
                    source,
                }
            })?;
            Ok(path)
        })
        .collect()
}

/// Writes every result file of `res` into `dir` (created if needed): [`ResultFiles::new`]
/// then [`ResultFiles::write_into`]; returns their paths.
///
/// # Errors
/// [`ExperimentError::Io`] or [`ExperimentError::Csv`].
pub fn write_results(
    dir: &Path,
    exp: &Experiment,
    res: &ExperimentResults,
) -> Result<Vec<PathBuf>, ExperimentError> {
    ResultFiles::new(exp, res)?.write_into(dir)
}
