//! A reproduction's folder: the files of one whole run ([`PaperFiles`]), a shard's partial
//! folder ([`write_shard`]) and the merge of shard folders ([`merge_shards`]) into the same
//! bytes as one run.
//!
//! One run writes `rows.csv`, `curve.csv` (with a figure), `table.md`, `NAME.svg` (with a
//! figure), `metadata.json` (git revision, config, seeds, crate versions; no date), and the
//! wall times `timing.csv` and `timing.md`: every file but the last two is byte-identical
//! between runs and thread counts. A shard writes `rows.csv`, `curve.csv`, `timing.csv` and
//! `shard.json`; the merge rebuilds everything else from them. Each file goes through
//! [`crate::files::write_atomic`].

use std::path::{Path, PathBuf};

use serde::{Deserialize, Serialize};

use crate::experiment::ExperimentError;
use crate::experiment::write::{crate_versions, git_revision};

use super::config::{PaperConfig, PlotKind};
use super::error::PaperError;
use super::plot::figure_svg;
use super::rows::{
    CURVE_COLUMNS, CurvePoint, ROW_COLUMNS, Row, TIMING_COLUMNS, TimingRow, from_csv, to_csv,
};
use super::run::{PaperRun, Shard, jobs};
use super::table::{table_md, timing_md};

/// Files whose bytes change between runs (wall times); every other file must not.
pub const TIMING_FILES: [&str; 2] = ["timing.csv", "timing.md"];

/// The git state recorded in `metadata.json`: revision and whether tracked files differ.
#[derive(Debug, Clone, PartialEq, Eq, Serialize, Deserialize)]
pub struct GitState {
    /// `git rev-parse HEAD`, or `unknown`.
    pub revision: String,
    /// Tracked files (outside results/) differ from it; `None` when unknown.
    pub dirty: Option<bool>,
}

impl GitState {
    /// The state of the repository holding `cfg`'s file.
    pub fn of_config(cfg: &PaperConfig) -> GitState {
        let dir = cfg
            .file
            .parent()
            .filter(|p| !p.as_os_str().is_empty())
            .unwrap_or(Path::new("."));
        let (revision, dirty) = git_revision(dir);
        GitState { revision, dirty }
    }
}

/// `metadata.json` text.
pub fn metadata_json(cfg: &PaperConfig, run: &PaperRun, git: &GitState) -> String {
    let name = |p: &Path| {
        p.file_name()
            .map(|f| f.to_string_lossy().into_owned())
            .unwrap_or_default()
    };
    let v = serde_json::json!({
        "schema": "pcagrasp.reproduction_metadata/1",
        "experiment": cfg.name,
        "reproduces": cfg.reproduces,
        "config_file": name(&cfg.file),
        "config_toml": cfg.text,
        "git_revision": git.revision,
        "git_dirty": git.dirty,
        "seed": cfg.seed,
        "seed_derivation": "view v of object o: seed = trial_seed(seed, o, v) (splitmix64); \
                            fixed views first, then seeded views whose camera is drawn from it; \
                            depth noise from a hash of it",
        "view_seeds": run.rows.iter().map(|r| serde_json::json!([r.object, r.view_index, r.seed])).collect::<Vec<_>>(),
        "objects": cfg.objects.iter().map(|o| serde_json::json!({
            "label": o.label, "file": name(&o.file), "strategy": o.strategy,
            "planner_params": o.planner,
        })).collect::<Vec<_>>(),
        "selection": cfg.selection,
        "rig": cfg.rig,
        "noise": if cfg.noise { "kinect (sensor::NoiseModel::kinect)" } else { "none" },
        "gripper_urdf": name(&cfg.gripper_urdf),
        "trial_params": cfg.trial,
        "num_rows": run.rows.len(),
        "crate_versions": crate_versions(),
    });
    let mut text = serde_json::to_string_pretty(&v).expect("a json! value serialises");
    text.push('\n');
    text
}

/// Every file of one whole run, as text, in writing order.
#[derive(Debug, Clone, PartialEq)]
pub struct PaperFiles {
    /// (file name, text).
    pub files: Vec<(String, String)>,
}

impl PaperFiles {
    /// The files of `run`. The rows go through their CSV text and back first, so one run and
    /// a merge of shards (which reads the CSVs) render from identical numbers.
    ///
    /// # Errors
    /// [`PaperError::Csv`].
    pub fn new(cfg: &PaperConfig, run: &PaperRun, git: &GitState) -> Result<Self, PaperError> {
        let rows_csv = to_csv("rows.csv", &run.rows, &ROW_COLUMNS)?;
        let rows: Vec<Row> = from_csv(Path::new("rows.csv"), &rows_csv, &ROW_COLUMNS)?;
        let curve_csv = to_csv("curve.csv", &run.curve, &CURVE_COLUMNS)?;
        let curve: Vec<CurvePoint> = from_csv(Path::new("curve.csv"), &curve_csv, &CURVE_COLUMNS)?;
        let mut files = vec![("rows.csv".to_string(), rows_csv)];
        if cfg.plot != PlotKind::None {
            files.push(("curve.csv".into(), curve_csv));
        }
        files.push(("table.md".into(), table_md(cfg, &rows)));
        if let Some((name, svg)) = figure_svg(cfg, &curve) {
            files.push((name, svg));
        }
        files.push(("metadata.json".into(), metadata_json(cfg, run, git)));
        files.push((
            "timing.csv".into(),
            to_csv("timing.csv", &run.timing, &TIMING_COLUMNS)?,
        ));
        files.push(("timing.md".into(), timing_md(cfg, &run.timing)));
        Ok(PaperFiles { files })
    }

    /// The text of file `name`.
    pub fn get(&self, name: &str) -> Option<&str> {
        self.files
            .iter()
            .find(|(n, _)| n == name)
            .map(|(_, t)| t.as_str())
    }

    /// Writes every file into `dir` (created if needed); returns their paths.
    ///
    /// # Errors
    /// [`PaperError::Run`] with [`ExperimentError::Io`] naming the folder or file.
    pub fn write_into(&self, dir: &Path) -> Result<Vec<PathBuf>, PaperError> {
        write_all(dir, &self.files)
    }
}

fn write_all(dir: &Path, files: &[(String, String)]) -> Result<Vec<PathBuf>, PaperError> {
    Ok(crate::experiment::write::write_files(dir, files)?)
}

/// `shard.json`: which shard of which config a folder holds.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ShardInfo {
    /// Always `pcagrasp.reproduction_shard/1`.
    pub schema: String,
    /// The config file, absolute when it could be resolved.
    pub config_file: PathBuf,
    /// The config's text.
    pub config_toml: String,
    /// This shard.
    pub shard: Shard,
    /// Jobs in this shard.
    pub num_jobs: usize,
    /// The git state the shard ran at.
    pub git: GitState,
}

const SHARD_SCHEMA: &str = "pcagrasp.reproduction_shard/1";

/// Writes a shard's partial folder: its `rows.csv`, `curve.csv`, `timing.csv` and
/// `shard.json`.
///
/// # Errors
/// [`PaperError::Run`] with [`ExperimentError::Io`] or [`PaperError::Csv`].
pub fn write_shard(
    dir: &Path,
    cfg: &PaperConfig,
    shard: Shard,
    run: &PaperRun,
    git: &GitState,
) -> Result<Vec<PathBuf>, PaperError> {
    let info = ShardInfo {
        schema: SHARD_SCHEMA.into(),
        config_file: std::fs::canonicalize(&cfg.file).unwrap_or_else(|_| cfg.file.clone()),
        config_toml: cfg.text.clone(),
        shard,
        num_jobs: run.rows.len(),
        git: git.clone(),
    };
    let mut json = serde_json::to_string_pretty(&info).expect("plain data serialises");
    json.push('\n');
    let files = vec![
        (
            "rows.csv".to_string(),
            to_csv("rows.csv", &run.rows, &ROW_COLUMNS)?,
        ),
        (
            "curve.csv".into(),
            to_csv("curve.csv", &run.curve, &CURVE_COLUMNS)?,
        ),
        (
            "timing.csv".into(),
            to_csv("timing.csv", &run.timing, &TIMING_COLUMNS)?,
        ),
        ("shard.json".into(), json),
    ];
    write_all(dir, &files)
}

fn read(path: &Path) -> Result<String, PaperError> {
    std::fs::read_to_string(path).map_err(|source| {
        PaperError::from(ExperimentError::Io {
            file: path.to_path_buf(),
            source,
        })
    })
}

/// Joins shard folders (any order) into the config and the run one whole run would give.
///
/// # Errors
/// [`PaperError::Shard`] when the folders are not the shards of one config at one git
/// revision (different configs, counts or revisions; a shard missing or given twice; a job
/// missing), else IO, CSV or config errors naming the file.
pub fn merge_shards(dirs: &[PathBuf]) -> Result<(PaperConfig, PaperRun, GitState), PaperError> {
    let first = dirs.first().ok_or_else(|| PaperError::Shard {
        dir: PathBuf::from("."),
        reason: "no shard folder given".into(),
    })?;
    let mut infos = Vec::with_capacity(dirs.len());
    for dir in dirs {
        let path = dir.join("shard.json");
        let info: ShardInfo =
            serde_json::from_str(&read(&path)?).map_err(|e| PaperError::Shard {
                dir: dir.clone(),
                reason: format!("shard.json: {e}"),
            })?;
        if info.schema != SHARD_SCHEMA {
            return Err(PaperError::Shard {
                dir: dir.clone(),
                reason: format!(
                    "shard.json: schema {:?}, expected {SHARD_SCHEMA:?}",
                    info.schema
                ),
            });
        }
        infos.push(info);
    }
    let head = &infos[0];
    let count = head.shard.count;
    let mut seen = vec![false; count];
    for (dir, info) in dirs.iter().zip(&infos) {
        let bad = |reason: String| PaperError::Shard {
            dir: dir.clone(),
            reason,
        };
        if info.config_toml != head.config_toml || info.config_file != head.config_file {
            return Err(bad(format!(
                "config differs from the one in {}",
                first.display()
            )));
        }
        if info.git != head.git {
            return Err(bad(format!(
                "ran at git {} (dirty {:?}), {} at {}",
                info.git.revision,
                info.git.dirty,
                first.display(),
                head.git.revision
            )));
        }
        if info.shard.count != count {
            return Err(bad(format!(
                "shard {} but {} has N = {count}",
                info.shard,
                first.display()
            )));
        }
        if std::mem::replace(&mut seen[info.shard.index], true) {
            return Err(bad(format!("shard {} given twice", info.shard)));
        }
    }
    if let Some(missing) = seen.iter().position(|s| !s) {
        return Err(PaperError::Shard {
            dir: first.clone(),
            reason: format!("shard {missing}/{count} missing"),
        });
    }
    let cfg = PaperConfig::from_toml_str(&head.config_toml, &head.config_file)?;
    let mut run = PaperRun::default();
    for dir in dirs {
        let path = dir.join("rows.csv");
        run.rows
            .extend(from_csv::<Row>(&path, &read(&path)?, &ROW_COLUMNS)?);
        let path = dir.join("curve.csv");
        run.curve.extend(from_csv::<CurvePoint>(
            &path,
            &read(&path)?,
            &CURVE_COLUMNS,
        )?);
        let path = dir.join("timing.csv");
        run.timing.extend(from_csv::<TimingRow>(
            &path,
            &read(&path)?,
            &TIMING_COLUMNS,
        )?);
    }
    run.sort();
    let expected: Vec<(usize, usize)> = jobs(&cfg, None)
        .iter()
        .map(|j| (j.object_index, j.view_index))
        .collect();
    let got: Vec<(usize, usize)> = run
        .rows
        .iter()
        .map(|r| (r.object_index, r.view_index))
        .collect();
    if got != expected {
        return Err(PaperError::Shard {
            dir: first.clone(),
            reason: format!(
                "the shards hold {} rows, the config has {} jobs (or a job is missing or repeated)",
                got.len(),
                expected.len()
            ),
        });
    }
    Ok((cfg, run, head.git.clone()))
}
