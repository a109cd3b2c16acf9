//! The experiment file (`experiments/*.toml`): a raw serde struct ([`RawExperiment`], every
//! table `deny_unknown_fields`) turned by `TryFrom` into a validated [`Experiment`]
//! (degrees converted to radians, paths resolved, ranges checked).
//!
//! ```toml
//! objects = "all"                 # or ["../objects/cup.toml", ...]; relative to this file
//! objects_dir = "../objects"      # where "all" looks (default: the crate's objects/)
//! viewpoints_per_object = 10
//! seed = 2017
//! rigs = ["single"]               # and/or "dual" (head + hand camera, paper Sec. V)
//! selections = ["paper", "robust"] # grasp selection arms (default: the planner's, robust)
//! noise = true                    # structured-light depth noise on/off
//! gripper_urdf = "../objects/grippers/parallel_jaw.urdf"
//! friction_sweep = [0.3, 0.6, 1.0]  # optional: each plan is executed once per value
//!
//! [viewpoints]                    # cameras on a sphere around the object's box centre
//! min_distance_m = 0.5
//! max_distance_m = 0.8
//! min_elevation_deg = 20
//! max_elevation_deg = 60
//!
//! [trial]                         # any `sim::TrialParams` field
//! hold_time_s = 2.0
//! ```

use std::path::{Path, PathBuf};

use serde::{Deserialize, Serialize};

use crate::planner::Selection;
use crate::sensor::{
    DEFAULT_MAX_VIEW_DISTANCE_M, DEFAULT_MAX_VIEW_ELEVATION_DEG, DEFAULT_MIN_VIEW_DISTANCE_M,
    DEFAULT_MIN_VIEW_ELEVATION_DEG, RigKind, ViewpointSampler,
};
use crate::sim::TrialParams;

use super::error::ExperimentError;

/// `objects = "all"` or a list of object files.
#[derive(Debug, Clone, PartialEq, Deserialize, Serialize)]
#[serde(untagged)]
pub enum RawObjects {
    /// Must be `"all"`: every `*.toml` in `objects_dir`, sorted by file name.
    Keyword(String),
    /// Object files, relative to the experiment file's folder.
    List(Vec<PathBuf>),
}

/// The `[viewpoints]` table as written (degrees); validated into the sensor's
/// [`ViewpointSampler`] (radians), whose defaults these are.
#[derive(Debug, Clone, PartialEq, Deserialize, Serialize)]
#[serde(default, deny_unknown_fields)]
pub struct RawViewpoints {
    /// Nearest camera distance from the object's box centre, metres (default 0.5).
    pub min_distance_m: f64,
    /// Farthest camera distance, metres (default 0.8).
    pub max_distance_m: f64,
    /// Lowest elevation above the horizontal, degrees (default 20).
    pub min_elevation_deg: f64,
    /// Highest elevation, degrees (default 60).
    pub max_elevation_deg: f64,
}

impl Default for RawViewpoints {
    fn default() -> Self {
        RawViewpoints {
            min_distance_m: DEFAULT_MIN_VIEW_DISTANCE_M,
            max_distance_m: DEFAULT_MAX_VIEW_DISTANCE_M,
            min_elevation_deg: DEFAULT_MIN_VIEW_ELEVATION_DEG,
            max_elevation_deg: DEFAULT_MAX_VIEW_ELEVATION_DEG,
        }
    }
}

/// The experiment file as written. Unknown keys are errors (`deny_unknown_fields`).
#[derive(Debug, Clone, PartialEq, Deserialize, Serialize)]
#[serde(deny_unknown_fields)]
pub struct RawExperiment {
    /// Name of the experiment (default: the file stem); the default output folder is
    /// `results/<name>`.
    #[serde(default)]
    pub name: Option<String>,
    /// `"all"` or a list of object files.
    pub objects: RawObjects,
    /// Folder `"all"` lists, relative to this file (default: the crate's `objects/`).
    #[serde(default)]
    pub objects_dir: Option<PathBuf>,
    /// Seeded viewpoints per object (default 10).
    #[serde(default = "default_viewpoints_per_object")]
    pub viewpoints_per_object: usize,
    /// Base seed: each (object, viewpoint) trial derives its own (see
    /// [`trial_seed`](super::trial_seed)).
    pub seed: u64,
    /// One camera rig (`single` or `dual`): the same as `rigs = [rig]`; give one of the two.
    #[serde(default)]
    pub rig: Option<RigKind>,
    /// Camera rigs to run side by side on the same objects, seeds and viewpoints (default
    /// `["single"]`).
    #[serde(default)]
    pub rigs: Option<Vec<RigKind>>,
    /// Grasp selections to run side by side on each scan (default `["robust"]`, the
    /// planner's default): each scan is planned once per selection.
    #[serde(default)]
    pub selections: Option<Vec<Selection>>,
    /// Depth noise on (default true).
    #[serde(default = "default_true")]
    pub noise: bool,
    /// Gripper URDF, relative to this file (default `objects/grippers/parallel_jaw.urdf` of
    /// the crate). The planner's gripper range and pad height are read from it.
    #[serde(default)]
    pub gripper_urdf: Option<PathBuf>,
    /// Camera sampler.
    #[serde(default)]
    pub viewpoints: RawViewpoints,
    /// Trial parameter overrides.
    #[serde(default)]
    pub trial: TrialParams,
    /// Optional friction sweep: every plan is executed once per coefficient, with fingers
    /// and object at exactly that friction (`TrialParams::friction_override`).
    #[serde(default)]
    pub friction_sweep: Option<Vec<f64>>,
    /// The file it was read from (set by [`RawExperiment::load`], not by the file).
    #[serde(skip)]
    pub file: PathBuf,
}

fn default_viewpoints_per_object() -> usize {
    10
}

fn default_true() -> bool {
    true
}

impl RawExperiment {
    /// Parses `text` as the experiment file `file` (used in errors and to resolve paths).
    ///
    /// # Errors
    /// [`ExperimentError::Parse`] naming the file, with toml's message naming the line and
    /// the key (a misspelt key is an unknown field).
    pub fn from_toml_str(text: &str, file: &Path) -> Result<Self, ExperimentError> {
        let mut raw: RawExperiment = toml::from_str(text).map_err(|e| ExperimentError::Parse {
            file: file.to_path_buf(),
            message: e.to_string(),
        })?;
        raw.file = file.to_path_buf();
        Ok(raw)
    }

    /// Reads and parses an experiment file.
    ///
    /// # Errors
    /// [`ExperimentError::Io`] or [`ExperimentError::Parse`], naming the file.
    pub fn load(file: &Path) -> Result<Self, ExperimentError> {
        let text = std::fs::read_to_string(file).map_err(|source| ExperimentError::Io {
            file: file.to_path_buf(),
            source,
        })?;
        Self::from_toml_str(&text, file)
    }
}

/// A validated experiment: what to run, paths resolved.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Experiment {
    /// Name (the default output folder is `results/<name>`).
    pub name: String,
    /// The experiment file.
    pub file: PathBuf,
    /// Object files in run order (object index = position here).
    pub objects: Vec<PathBuf>,
    /// Viewpoints per object.
    pub viewpoints_per_object: usize,
    /// Base seed.
    pub seed: u64,
    /// Camera rigs, in arm order (at least one, no repeats).
    pub rigs: Vec<RigKind>,
    /// Grasp selections, in arm order (at least one, no repeats).
    pub selections: Vec<Selection>,
    /// Depth noise on.
    pub noise: bool,
    /// Gripper URDF.
    pub gripper_urdf: PathBuf,
    /// Camera sampler.
    pub viewpoints: ViewpointSampler,
    /// Trial parameters (defaults plus the file's overrides).
    pub trial: TrialParams,
    /// Frictions to execute each plan with: `[None]` (the object's own) without a sweep.
    pub frictions: Vec<Option<f64>>,
}

impl Experiment {
    /// Reads, parses and validates an experiment file.
    ///
    /// # Errors
    /// Any [`ExperimentError`] of [`RawExperiment::load`] or the validation, naming the
    /// file and the field.
    pub fn load(file: &Path) -> Result<Self, ExperimentError> {
        Experiment::try_from(RawExperiment::load(file)?)
    }

    /// Number of (object, viewpoint) scans.
    pub fn num_scans(&self) -> usize {
        self.objects.len() * self.viewpoints_per_object
    }

    /// The arms (rig, selection) in order: rig-major, arm index = rig index × number of
    /// selections + selection index.
    pub fn arms(&self) -> Vec<(RigKind, Selection)> {
        self.rigs
            .iter()
            .flat_map(|&r| self.selections.iter().map(move |&s| (r, s)))
            .collect()
    }
}

/// Resolves paths written in the config `file` against the file's folder (absolute paths as
/// they are), so a config runs from any working directory.
pub(crate) fn relative_to(file: &Path) -> impl Fn(&Path) -> PathBuf + Copy + '_ {
    let base = file.parent().unwrap_or_else(|| Path::new("."));
    move |p: &Path| {
        if p.is_absolute() {
            p.to_path_buf()
        } else {
            base.join(p)
        }
    }
}

/// The config's `gripper_urdf` resolved by `resolve` (default: the project's parallel jaw),
/// or why it is not a file.
pub(crate) fn gripper_urdf(
    given: Option<&Path>,
    resolve: impl Fn(&Path) -> PathBuf,
) -> Result<PathBuf, String> {
    let path = given
        .map(resolve)
        .unwrap_or_else(crate::sim::Gripper::default_urdf_path);
    if path.is_file() {
        Ok(path)
    } else {
        Err(format!("{} is not a file", path.display()))
    }
}

impl TryFrom<RawExperiment> for Experiment {
    type Error = ExperimentError;

    fn try_from(raw: RawExperiment) -> Result<Self, Self::Error> {
        let file = raw.file.clone();
        let invalid = |field: &str, reason: String| ExperimentError::Invalid {
            file: file.clone(),
            field: field.to_string(),
            reason,
        };
        let crate_dir = Path::new(env!("CARGO_MANIFEST_DIR"));
        let resolve = relative_to(&file);

        let objects = match &raw.objects {
            RawObjects::Keyword(k) if k == "all" => {
                let dir = raw
                    .objects_dir
                    .as_deref()
                    .map(resolve)
                    .unwrap_or_else(|| crate_dir.join("objects"));
                let entries = std::fs::read_dir(&dir).map_err(|e| {
                    invalid("objects_dir", format!("cannot list {}: {e}", dir.display()))
                })?;
                let mut files: Vec<PathBuf> = entries
                    .filter_map(|e| e.ok().map(|e| e.path()))
                    .filter(|p| p.is_file() && p.extension().is_some_and(|e| e == "toml"))
                    .collect();
                files.sort_by(|a, b| a.file_name().cmp(&b.file_name()));
                if files.is_empty() {
                    return Err(invalid(
                        "objects_dir",
                        format!("no *.toml object files in {}", dir.display()),
                    ));
                }
                files
            }
            RawObjects::Keyword(k) => {
                return Err(invalid(
                    "objects",
                    format!("expected \"all\" or a list of object files, got {k:?}"),
                ));
            }
            RawObjects::List(list) => {
                if raw.objects_dir.is_some() {
                    return Err(invalid(
                        "objects_dir",
                        "only used with objects = \"all\"".into(),
                    ));
                }
                if list.is_empty() {
                    return Err(invalid("objects", "the list is empty".into()));
                }
                list.iter().map(|p| resolve(p)).collect()
            }
        };
        for (i, o) in objects.iter().enumerate() {
            if !o.is_file() {
                return Err(invalid(
                    &format!("objects[{i}]"),
                    format!("{} is not a file", o.display()),
                ));
            }
        }
        if raw.viewpoints_per_object == 0 {
            return Err(invalid(
                "viewpoints_per_object",
                "must be at least 1".into(),
            ));
        }
        let gripper_urdf = gripper_urdf(raw.gripper_urdf.as_deref(), resolve)
            .map_err(|reason| invalid("gripper_urdf", reason))?;

        let v = &raw.viewpoints;
        if !(v.min_distance_m.is_finite() && v.min_distance_m > 0.0) {
            return Err(invalid(
                "viewpoints.min_distance_m",
                format!("must be finite and > 0, got {}", v.min_distance_m),
            ));
        }
        if !(v.max_distance_m.is_finite() && v.max_distance_m >= v.min_distance_m) {
            return Err(invalid(
                "viewpoints.max_distance_m",
                format!(
                    "must be finite and ≥ min_distance_m, got {}",
                    v.max_distance_m
                ),
            ));
        }
        // Elevations in (0°, 90°]: a camera at or below the table top sees nothing of it, and
        // look_at from straight above is allowed (it has its own image-up rule).
        if !(v.min_elevation_deg > 0.0 && v.min_elevation_deg <= 90.0) {
            return Err(invalid(
                "viewpoints.min_elevation_deg",
                format!("must be in (0, 90], got {}", v.min_elevation_deg),
            ));
        }
        if !(v.max_elevation_deg >= v.min_elevation_deg && v.max_elevation_deg <= 90.0) {
            return Err(invalid(
                "viewpoints.max_elevation_deg",
                format!(
                    "must be in [min_elevation_deg, 90], got {}",
                    v.max_elevation_deg
                ),
            ));
        }
        let viewpoints = ViewpointSampler {
            min_distance_m: v.min_distance_m,
            max_distance_m: v.max_distance_m,
            min_elevation_rad: v.min_elevation_deg.to_radians(),
            max_elevation_rad: v.max_elevation_deg.to_radians(),
        };

        let frictions = match &raw.friction_sweep {
            None => vec![raw.trial.friction_override],
            Some(list) if list.is_empty() => {
                return Err(invalid("friction_sweep", "the list is empty".into()));
            }
            Some(list) => {
                if raw.trial.friction_override.is_some() {
                    return Err(invalid(
                        "friction_sweep",
                        "give either friction_sweep or trial.friction_override, not both".into(),
                    ));
                }
                for (i, f) in list.iter().enumerate() {
                    if !(f.is_finite() && *f >= 0.0) {
                        return Err(invalid(
                            &format!("friction_sweep[{i}]"),
                            format!("must be finite and ≥ 0, got {f}"),
                        ));
                    }
                }
                list.iter().map(|f| Some(*f)).collect()
            }
        };

        let rigs = match (&raw.rig, &raw.rigs) {
            (Some(_), Some(_)) => {
                return Err(invalid("rigs", "give either rig or rigs, not both".into()));
            }
            (Some(r), None) => vec![*r],
            (None, Some(list)) => list.clone(),
            (None, None) => vec![RigKind::default()],
        };
        if rigs.is_empty() {
            return Err(invalid("rigs", "the list is empty".into()));
        }
        if let Some(i) = (1..rigs.len()).find(|&i| rigs[..i].contains(&rigs[i])) {
            return Err(invalid(
                &format!("rigs[{i}]"),
                "repeats an earlier rig".into(),
            ));
        }
        let selections = raw
            .selections
            .clone()
            .unwrap_or_else(|| vec![Selection::default()]);
        if selections.is_empty() {
            return Err(invalid("selections", "the list is empty".into()));
        }
        if let Some(i) = (1..selections.len()).find(|&i| selections[..i].contains(&selections[i])) {
            return Err(invalid(
                &format!("selections[{i}]"),
                "repeats an earlier selection".into(),
            ));
        }

        let name = output_name(raw.name.as_deref(), &file, "experiment")
            .map_err(|reason| invalid("name", reason))?;

        Ok(Experiment {
            name,
            file: file.clone(),
            objects,
            viewpoints_per_object: raw.viewpoints_per_object,
            seed: raw.seed,
            rigs,
            selections,
            noise: raw.noise,
            gripper_urdf,
            viewpoints,
            trial: raw.trial,
            frictions,
        })
    }
}

/// The output folder name `results/<name>` of an experiment or reproduction config: `name`
/// when given (one path component: not empty, no separator, not `..`), else the file's stem,
/// else `fallback`.
///
/// # Errors
/// The reason, for the caller to attach to the field `name`.
pub(crate) fn output_name(
    name: Option<&str>,
    file: &Path,
    fallback: &str,
) -> Result<String, String> {
    match name {
        Some(n) if n.is_empty() || n.contains(['/', '\\']) || n == ".." => {
            Err(format!("{n:?} is not a folder name"))
        }
        Some(n) => Ok(n.to_owned()),
        None => Ok(file
            .file_stem()
            .map(|s| s.to_string_lossy().into_owned())
            .unwrap_or_else(|| fallback.into())),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn parse(text: &str) -> Result<Experiment, ExperimentError> {
        let file = Path::new(env!("CARGO_MANIFEST_DIR")).join("experiments/test.toml");
        Experiment::try_from(RawExperiment::from_toml_str(text, &file)?)
    }

    #[test]
    fn minimal_file_gets_defaults_and_radians() {
        let e = parse("objects = \"all\"\nseed = 7\n").expect("valid");
        assert_eq!(e.name, "test");
        assert_eq!(e.viewpoints_per_object, 10);
        assert_eq!(e.rigs, vec![RigKind::Single]);
        assert_eq!(e.selections, vec![Selection::Robust]);
        assert!(e.noise);
        assert_eq!(e.frictions, vec![None]);
        assert!(e.objects.len() >= 2);
        assert!(
            e.objects
                .windows(2)
                .all(|w| w[0].file_name() < w[1].file_name())
        );
        assert!((e.viewpoints.min_elevation_rad - 20f64.to_radians()).abs() < 1e-15);
        assert!(
            e.gripper_urdf
                .ends_with("objects/grippers/parallel_jaw.urdf")
        );
    }

    #[test]
    fn list_sweep_and_overrides() {
        let e = parse(
            "objects = [\"../objects/cup.toml\"]\nseed = 1\nrig = \"dual\"\nnoise = false\n\
             friction_sweep = [0.2, 0.8]\n[viewpoints]\nmax_elevation_deg = 90\n\
             [trial]\nhold_time_s = 0.5\n",
        )
        .expect("valid");
        assert_eq!(e.objects.len(), 1);
        assert_eq!(e.rigs, vec![RigKind::Dual]);
        let arms = parse(
            "objects = \"all\"\nseed = 1\nrigs = [\"single\", \"dual\"]\n\
             selections = [\"paper\", \"robust\"]\n",
        )
        .expect("valid");
        assert_eq!(
            arms.arms(),
            vec![
                (RigKind::Single, Selection::Paper),
                (RigKind::Single, Selection::Robust),
                (RigKind::Dual, Selection::Paper),
                (RigKind::Dual, Selection::Robust),
            ]
        );
        assert!(!e.noise);
        assert_eq!(e.frictions, vec![Some(0.2), Some(0.8)]);
        assert_eq!(e.trial.hold_time_s, 0.5);
        assert!((e.viewpoints.max_elevation_rad - std::f64::consts::FRAC_PI_2).abs() < 1e-15);
    }

    #[test]
    fn misspelt_keys_name_file_and_field() {
        for (text, key) in [
            (
                "objects = \"all\"\nseed = 1\nviewpoint_per_object = 3\n",
                "viewpoint_per_object",
            ),
            (
                "objects = \"all\"\nseed = 1\n[viewpoints]\nmin_elevation_rad = 0.3\n",
                "min_elevation_rad",
            ),
            (
                "objects = \"all\"\nseed = 1\n[trial]\nhold_tme_s = 1.0\n",
                "hold_tme_s",
            ),
        ] {
            let err = parse(text).expect_err("unknown key").to_string();
            assert!(err.contains("experiments/test.toml"), "{err}");
            assert!(err.contains(key), "{err}");
        }
    }

    #[test]
    fn bad_values_name_the_field() {
        for (text, field) in [
            ("objects = \"some\"\nseed = 1\n", "objects"),
            (
                "objects = [\"../objects/nope.toml\"]\nseed = 1\n",
                "objects[0]",
            ),
            (
                "objects = \"all\"\nseed = 1\nviewpoints_per_object = 0\n",
                "viewpoints_per_object",
            ),
            (
                "objects = \"all\"\nseed = 1\n[viewpoints]\nmax_distance_m = 0.1\n",
                "viewpoints.max_distance_m",
            ),
            (
                "objects = \"all\"\nseed = 1\n[viewpoints]\nmin_elevation_deg = 0\n",
                "viewpoints.min_elevation_deg",
            ),
            (
                "objects = \"all\"\nseed = 1\nfriction_sweep = [0.5, -1]\n",
                "friction_sweep[1]",
            ),
            (
                "objects = \"all\"\nseed = 1\ngripper_urdf = \"none.urdf\"\n",
                "gripper_urdf",
            ),
            (
                "objects = \"all\"\nseed = 1\nrig = \"dual\"\nrigs = [\"dual\"]\n",
                "rigs",
            ),
            ("objects = \"all\"\nseed = 1\nrigs = []\n", "rigs"),
            (
                "objects = \"all\"\nseed = 1\nselections = [\"paper\", \"paper\"]\n",
                "selections[1]",
            ),
        ] {
            match parse(text) {
                Err(ExperimentError::Invalid { field: f, .. }) => assert_eq!(f, field, "{text}"),
                other => panic!("{text}: expected Invalid({field}), got {other:?}"),
            }
        }
        let err = parse("seed = 1\n")
            .expect_err("objects missing")
            .to_string();
        assert!(err.contains("objects"), "{err}");
    }
}
