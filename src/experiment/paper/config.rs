//! A reproduction config (`experiments/{table1,table2,table3,table4,fig6,fig27}.toml`): a raw
//! serde struct ([`RawPaperConfig`], every table `deny_unknown_fields`) turned by `TryFrom`
//! into a validated [`PaperConfig`] (degrees to radians, paths resolved, planner overrides
//! applied through [`PlannerParams::set`], so a misspelt planner key is an error too).
//!
//! ```toml
//! reproduces = "Table I"           # marks a reproduction config (vs. experiments/physics_validation.toml)
//! title = "Simulation, single view"
//! kind = "single_view"             # or "virtual_views" (Sec. V) or "timing" (Table IV)
//! seed = 2017
//! seeded_views = 10                # seeded views per object, besides its fixed paper views
//! rig = "single"                   # or "dual"
//! noise = false
//! physics = true
//! timing_repeats = 0               # plans repeated per view for timing.csv (median)
//! plot = "none"                    # or "xoy_vs_candidate" (Fig. 6), "dz_vs_virtual_view" (Fig. 27)
//! [planner]                        # any `--param` key; `selection = "paper"`
//! selection = "paper"
//! [viewpoints]                     # the seeded views' sampler (as physics_validation.toml)
//! [trial]                          # `sim::TrialParams` overrides
//! [[objects]]
//! file = "../objects/spray_bottle.toml"
//! label = "Spray bottle"
//! paper_xoy_rad = 0.108467
//! paper_xoz_mm = 2.185
//! views = [{ name = "paper", azimuth_deg = 0, elevation_deg = 35, distance_m = 0.6 }]
//! ```

use std::path::{Path, PathBuf};

use serde::{Deserialize, Serialize};

use crate::experiment::ExperimentError;
use crate::experiment::config::{RawViewpoints, gripper_urdf, relative_to};
use crate::planner::PlannerParams;
use crate::sensor::{RigKind, ViewpointSampler};
use crate::sim::TrialParams;

use super::error::PaperError;

/// What a config reproduces, and so which planner route and table layout it takes.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum PaperKind {
    /// One cloud per view, the planner of Sec. II (Tables I, II; Fig. 6).
    SingleView,
    /// The two-camera "big" cloud searched from virtual viewpoints (Sec. V: Table III,
    /// Fig. 27).
    VirtualViews,
    /// Table IV: points of the fused cloud and planning time.
    Timing,
}

/// Which figure a config draws.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum PlotKind {
    /// No figure.
    #[default]
    None,
    /// Fig. 6: XOY force balance (step 6, eq. 5) against the candidate search index.
    XoyVsCandidate,
    /// Fig. 27: ΔZ (eq. 10) of each virtual viewpoint's best candidate against the
    /// viewpoint index i of θ_i (Sec. V.E).
    DzVsVirtualView,
}

/// How an object's grasp is found: the planner route a row records.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Strategy {
    /// The single-view planner (Sec. II.B, steps 1–7) on one cloud.
    #[default]
    SingleView,
    /// The single view, then the viewpoint change of Sec. II.C (eq. 6) when it gives no
    /// grasp (Table I's oatmeal box, last row of Fig. 13).
    ViewpointChange,
    /// The virtual viewpoints of Sec. V on the fused two-camera cloud.
    VirtualViews,
}

/// A fixed view as written: the (hand) camera on a sphere around the object's
/// bounding-box centre (degrees, metres).
#[derive(Debug, Clone, PartialEq, Deserialize, Serialize)]
#[serde(deny_unknown_fields)]
pub struct RawView {
    /// Name in the table and the CSV (`paper`, `front`, `back`).
    pub name: String,
    /// Azimuth about world +Z from world +X toward +Y, degrees.
    pub azimuth_deg: f64,
    /// Elevation above the horizontal, degrees, in (0, 90].
    pub elevation_deg: f64,
    /// Distance from the bounding-box centre, metres.
    pub distance_m: f64,
}

/// One object of the table as written.
#[derive(Debug, Clone, PartialEq, Deserialize, Serialize)]
#[serde(deny_unknown_fields)]
pub struct RawPaperObject {
    /// Object file, relative to the config.
    pub file: PathBuf,
    /// Column heading, as the paper prints it.
    pub label: String,
    /// Planner route (default `single_view`; the config's kind sets `virtual_views`).
    #[serde(default)]
    pub strategy: Option<Strategy>,
    /// The fixed "paper views" (at least one).
    pub views: Vec<RawView>,
    /// The paper's XOY force balance, radians.
    #[serde(default)]
    pub paper_xoy_rad: Option<f64>,
    /// The paper's XOZ ΔZ, millimetres.
    #[serde(default)]
    pub paper_xoz_mm: Option<f64>,
    /// The paper's point count (Table IV).
    #[serde(default)]
    pub paper_points: Option<usize>,
    /// The paper's planning time, seconds (Table IV).
    #[serde(default)]
    pub paper_time_s: Option<f64>,
    /// Index of the paper's minimum in the figure (Fig. 6: search index 33; Fig. 27: θ_4).
    #[serde(default)]
    pub paper_min_index: Option<usize>,
    /// Step 1 voxel edge for this object only, metres (Table IV: to keep about the paper's
    /// point count); default the config's planner value.
    #[serde(default)]
    pub voxel_size_m: Option<f64>,
}

/// The config file as written. Unknown keys are errors (`deny_unknown_fields`).
#[derive(Debug, Clone, PartialEq, Deserialize, Serialize)]
#[serde(deny_unknown_fields)]
pub struct RawPaperConfig {
    /// The paper's table or figure ("Table I", "Fig. 6"); its presence marks the file as a
    /// reproduction config.
    pub reproduces: String,
    /// Name (default: the file stem): the output folder `results/<name>`.
    #[serde(default)]
    pub name: Option<String>,
    /// One line saying what the paper's table shows.
    pub title: String,
    /// Planner route and table layout.
    pub kind: PaperKind,
    /// Base seed: view `v` of object `o` draws from `trial_seed(seed, o, v)`.
    pub seed: u64,
    /// Seeded views per object, besides its fixed views (at least 1; the paper
    /// reproductions use at least 10).
    pub seeded_views: usize,
    /// Camera rig.
    pub rig: RigKind,
    /// Depth noise on.
    pub noise: bool,
    /// Execute every grasp in physics.
    pub physics: bool,
    /// Plans repeated per view for `timing.csv` (0: one plan, its time).
    #[serde(default)]
    pub timing_repeats: usize,
    /// The figure to draw.
    #[serde(default)]
    pub plot: PlotKind,
    /// A note printed under the table (a reading of the paper, a caveat).
    #[serde(default)]
    pub note: Option<String>,
    /// Gripper URDF, relative to this file (default the crate's parallel jaw).
    #[serde(default)]
    pub gripper_urdf: Option<PathBuf>,
    /// Planner overrides by `--param` key (nested `[planner.filter.voxel]` tables allowed),
    /// plus `selection`.
    #[serde(default)]
    pub planner: toml::Table,
    /// The seeded views' sampler.
    #[serde(default)]
    pub viewpoints: RawViewpoints,
    /// Trial parameter overrides.
    #[serde(default)]
    pub trial: TrialParams,
    /// The table's objects, in the paper's column order.
    pub objects: Vec<RawPaperObject>,
}

/// A fixed view, validated: radians.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct FixedView {
    /// Name.
    pub name: String,
    /// Azimuth, radians.
    pub azimuth_rad: f64,
    /// Elevation, radians.
    pub elevation_rad: f64,
    /// Distance, metres.
    pub distance_m: f64,
}

/// One object of the table, validated.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct PaperObject {
    /// Object file.
    pub file: PathBuf,
    /// Column heading.
    pub label: String,
    /// Planner route.
    pub strategy: Strategy,
    /// Fixed views (view indices 0..views.len()); seeded views follow.
    pub views: Vec<FixedView>,
    /// The paper's XOY, radians.
    pub paper_xoy_rad: Option<f64>,
    /// The paper's ΔZ, millimetres.
    pub paper_xoz_mm: Option<f64>,
    /// The paper's point count.
    pub paper_points: Option<usize>,
    /// The paper's time, seconds.
    pub paper_time_s: Option<f64>,
    /// The paper's figure minimum.
    pub paper_min_index: Option<usize>,
    /// The planner for this object (the config's, with its voxel override).
    pub planner: PlannerParams,
}

/// A validated reproduction config.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct PaperConfig {
    /// Output folder name.
    pub name: String,
    /// The config file.
    pub file: PathBuf,
    /// Its text (echoed into `metadata.json`, and into each shard's `shard.json`).
    pub text: String,
    /// "Table I", ...
    pub reproduces: String,
    /// Title.
    pub title: String,
    /// Kind.
    pub kind: PaperKind,
    /// Base seed.
    pub seed: u64,
    /// Seeded views per object.
    pub seeded_views: usize,
    /// Rig.
    pub rig: RigKind,
    /// Depth noise.
    pub noise: bool,
    /// Physics on.
    pub physics: bool,
    /// Plans per view for timing.
    pub timing_repeats: usize,
    /// Figure.
    pub plot: PlotKind,
    /// Note under the table.
    pub note: Option<String>,
    /// Gripper URDF.
    pub gripper_urdf: PathBuf,
    /// `selection` as written (`paper` or `robust`).
    pub selection: String,
    /// The seeded views' sampler.
    pub viewpoints: ViewpointSampler,
    /// Trial parameters.
    pub trial: TrialParams,
    /// Objects, in column order.
    pub objects: Vec<PaperObject>,
}

impl PaperConfig {
    /// Reads, parses and validates a config file.
    ///
    /// # Errors
    /// [`PaperError::Run`] with [`ExperimentError::Io`], [`ExperimentError::Parse`] or
    /// [`ExperimentError::Invalid`], naming the
    /// file (and the field).
    pub fn load(file: &Path) -> Result<Self, PaperError> {
        let text = std::fs::read_to_string(file).map_err(|source| ExperimentError::Io {
            file: file.to_path_buf(),
            source,
        })?;
        Self::from_toml_str(&text, file)
    }

    /// Parses and validates `text` as the config `file` (used in errors and to resolve
    /// paths).
    ///
    /// # Errors
    /// As [`PaperConfig::load`], without the IO.
    pub fn from_toml_str(text: &str, file: &Path) -> Result<Self, PaperError> {
        let raw: RawPaperConfig = toml::from_str(text).map_err(|e| ExperimentError::Parse {
            file: file.to_path_buf(),
            message: e.to_string(),
        })?;
        validate(raw, text, file)
    }

    /// Whether `text` is a reproduction config (it has a top-level `reproduces` key) rather
    /// than an `experiment::Experiment` file. Text that is not TOML is neither: `false`.
    pub fn is_paper_config(text: &str) -> bool {
        text.parse::<toml::Table>()
            .is_ok_and(|t| t.contains_key("reproduces"))
    }

    /// Views per object: the fixed ones, then `seeded_views`.
    pub fn num_views(&self, object: usize) -> usize {
        self.objects[object].views.len() + self.seeded_views
    }
}

/// Flattens `[planner]` into `--param` keys: nested tables join with dots.
fn flatten(prefix: &str, table: &toml::Table, out: &mut Vec<(String, toml::Value)>) {
    for (k, v) in table {
        let key = if prefix.is_empty() {
            k.clone()
        } else {
            format!("{prefix}.{k}")
        };
        match v {
            toml::Value::Table(t) => flatten(&key, t, out),
            other => out.push((key, other.clone())),
        }
    }
}

fn validate(raw: RawPaperConfig, text: &str, file: &Path) -> Result<PaperConfig, PaperError> {
    let invalid = |field: &str, reason: String| {
        PaperError::from(ExperimentError::Invalid {
            file: file.to_path_buf(),
            field: field.to_string(),
            reason,
        })
    };
    let resolve = relative_to(file);
    if raw.seeded_views == 0 {
        return Err(invalid("seeded_views", "must be at least 1".into()));
    }
    if raw.objects.is_empty() {
        return Err(invalid("objects", "the list is empty".into()));
    }
    if raw.kind == PaperKind::Timing && raw.timing_repeats == 0 {
        return Err(invalid(
            "timing_repeats",
            "a timing table needs at least 1 repeat".into(),
        ));
    }
    if raw.timing_repeats > 1000 {
        return Err(invalid(
            "timing_repeats",
            format!("at most 1000, got {}", raw.timing_repeats),
        ));
    }
    let gripper_urdf = gripper_urdf(raw.gripper_urdf.as_deref(), resolve)
        .map_err(|reason| invalid("gripper_urdf", reason))?;
    // The planner starts from the gripper's figures (G_r, pad height), as the experiments do.
    let gripper = crate::sim::Gripper::from_urdf(&gripper_urdf)
        .map_err(|e| invalid("gripper_urdf", format!("{}: {e}", gripper_urdf.display())))?;
    let mut planner = gripper.planner_params();
    let mut selection = "paper".to_string();
    let mut entries = Vec::new();
    flatten("", &raw.planner, &mut entries);
    for (key, value) in entries {
        let field = format!("planner.{key}");
        let value_text = match &value {
            toml::Value::String(s) => s.clone(),
            toml::Value::Integer(i) => i.to_string(),
            toml::Value::Float(f) => f.to_string(),
            toml::Value::Boolean(b) => b.to_string(),
            other => return Err(invalid(&field, format!("not a scalar: {other}"))),
        };
        match planner.set(&key, &value_text) {
            Ok(()) => {
                if key == "selection" {
                    selection = value_text;
                }
            }
            Err(e) => return Err(invalid(&field, e.to_string())),
        }
    }

    let v = &raw.viewpoints;
    if !(v.min_distance_m.is_finite()
        && v.min_distance_m > 0.0
        && v.max_distance_m.is_finite()
        && v.max_distance_m >= v.min_distance_m)
    {
        return Err(invalid(
            "viewpoints.max_distance_m",
            format!(
                "need 0 < min_distance_m ≤ max_distance_m, got {} and {}",
                v.min_distance_m, v.max_distance_m
            ),
        ));
    }
    if !(v.min_elevation_deg > 0.0
        && v.min_elevation_deg <= v.max_elevation_deg
        && v.max_elevation_deg <= 90.0)
    {
        return Err(invalid(
            "viewpoints.max_elevation_deg",
            format!(
                "need 0 < min_elevation_deg ≤ max_elevation_deg ≤ 90, got {} and {}",
                v.min_elevation_deg, v.max_elevation_deg
            ),
        ));
    }
    let viewpoints = ViewpointSampler {
        min_distance_m: v.min_distance_m,
        max_distance_m: v.max_distance_m,
        min_elevation_rad: v.min_elevation_deg.to_radians(),
        max_elevation_rad: v.max_elevation_deg.to_radians(),
    };
    raw.trial
        .validate()
        .map_err(|e| invalid("trial", e.to_string()))?;

    let mut objects = Vec::with_capacity(raw.objects.len());
    for (i, o) in raw.objects.iter().enumerate() {
        let at = |f: &str| format!("objects[{i}].{f}");
        let path = resolve(&o.file);
        if !path.is_file() {
            return Err(invalid(
                &at("file"),
                format!("{} is not a file", path.display()),
            ));
        }
        if o.label.trim().is_empty() || o.label.contains(['|', '\n', ',']) {
            return Err(invalid(
                &at("label"),
                format!(
                    "{:?}: must be non-empty, without '|', ',' or a newline",
                    o.label
                ),
            ));
        }
        if objects.iter().any(|p: &PaperObject| p.label == o.label) {
            return Err(invalid(
                &at("label"),
                format!("{:?} appears twice", o.label),
            ));
        }
        if o.views.is_empty() {
            return Err(invalid(
                &at("views"),
                "at least one fixed paper view".into(),
            ));
        }
        let mut views = Vec::with_capacity(o.views.len());
        for (j, view) in o.views.iter().enumerate() {
            let vat = |f: &str| format!("objects[{i}].views[{j}].{f}");
            if view.name.is_empty()
                || !view
                    .name
                    .chars()
                    .all(|c| c.is_ascii_alphanumeric() || c == '_')
                || view.name.starts_with("seeded")
            {
                return Err(invalid(
                    &vat("name"),
                    format!("{:?}: letters, digits and '_', not \"seeded…\"", view.name),
                ));
            }
            if views.iter().any(|w: &FixedView| w.name == view.name) {
                return Err(invalid(
                    &vat("name"),
                    format!("{:?} appears twice", view.name),
                ));
            }
            if !(view.elevation_deg > 0.0 && view.elevation_deg <= 90.0) {
                return Err(invalid(
                    &vat("elevation_deg"),
                    format!("must be in (0, 90], got {}", view.elevation_deg),
                ));
            }
            if !view.azimuth_deg.is_finite() {
                return Err(invalid(&vat("azimuth_deg"), "must be finite".into()));
            }
            if !(view.distance_m.is_finite() && view.distance_m > 0.0 && view.distance_m <= 3.5) {
                return Err(invalid(
                    &vat("distance_m"),
                    format!(
                        "must be in (0, 3.5] (the camera's range), got {}",
                        view.distance_m
                    ),
                ));
            }
            views.push(FixedView {
                name: view.name.clone(),
                azimuth_rad: view.azimuth_deg.to_radians(),
                elevation_rad: view.elevation_deg.to_radians(),
                distance_m: view.distance_m,
            });
        }
        for (f, value) in [
            ("paper_xoy_rad", o.paper_xoy_rad),
            ("paper_xoz_mm", o.paper_xoz_mm),
            ("paper_time_s", o.paper_time_s),
        ] {
            if let Some(x) = value
                && !(x.is_finite() && x >= 0.0)
            {
                return Err(invalid(&at(f), format!("must be finite and ≥ 0, got {x}")));
            }
        }
        let mut object_planner = planner.clone();
        if let Some(voxel) = o.voxel_size_m {
            object_planner
                .set("filter.voxel.voxel_size_m", &voxel.to_string())
                .map_err(|e| invalid(&at("voxel_size_m"), e.to_string()))?;
        }
        let strategy = match (raw.kind, o.strategy) {
            (PaperKind::VirtualViews, None | Some(Strategy::VirtualViews)) => {
                Strategy::VirtualViews
            }
            (PaperKind::VirtualViews, Some(s)) => {
                return Err(invalid(
                    &at("strategy"),
                    format!("{s:?}: a virtual_views table plans every object by virtual_views"),
                ));
            }
            (_, Some(Strategy::VirtualViews)) if raw.rig != RigKind::Dual => {
                return Err(invalid(
                    &at("strategy"),
                    "virtual_views needs rig = \"dual\" (paper Sec. V)".into(),
                ));
            }
            (_, s) => s.unwrap_or_default(),
        };
        objects.push(PaperObject {
            file: path,
            label: o.label.clone(),
            strategy,
            views,
            paper_xoy_rad: o.paper_xoy_rad,
            paper_xoz_mm: o.paper_xoz_mm,
            paper_points: o.paper_points,
            paper_time_s: o.paper_time_s,
            paper_min_index: o.paper_min_index,
            planner: object_planner,
        });
    }
    if raw.kind == PaperKind::VirtualViews && raw.rig != RigKind::Dual {
        return Err(invalid(
            "rig",
            "a virtual_views table needs rig = \"dual\" (paper Sec. V)".into(),
        ));
    }
    if raw.plot == PlotKind::DzVsVirtualView && raw.kind != PaperKind::VirtualViews {
        return Err(invalid(
            "plot",
            "dz_vs_virtual_view needs kind = \"virtual_views\"".into(),
        ));
    }
    let name = crate::experiment::config::output_name(raw.name.as_deref(), file, "reproduction")
        .map_err(|reason| invalid("name", reason))?;
    Ok(PaperConfig {
        name,
        file: file.to_path_buf(),
        text: text.to_string(),
        reproduces: raw.reproduces,
        title: raw.title,
        kind: raw.kind,
        seed: raw.seed,
        seeded_views: raw.seeded_views,
        rig: raw.rig,
        noise: raw.noise,
        physics: raw.physics,
        timing_repeats: raw.timing_repeats,
        plot: raw.plot,
        note: raw.note,
        gripper_urdf,
        selection,
        viewpoints,
        trial: raw.trial,
        objects,
    })
}
