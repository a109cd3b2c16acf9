//! The robustness sweep (`experiments/robustness.toml`, `pcagrasp robustness`): every grasp
//! a base experiment plans is executed again under one change at a time — the friction
//! ladder, the object's mass scaled, the grasp position perturbed by N(0, σ_p) per axis and
//! the approach tilted by N(0, σ_a) about a random axis across it — and the success rate is
//! reported against each, with a plot, plus the rank correlation of each grasp's robustness
//! (its success fraction over all changes) with the paper's two force-balance figures, the
//! XOY angle (step 6, eq. 5) and the XOZ ΔZ (step 7, eq. 10), and the grasp height.
//!
//! ```toml
//! base = "physics_validation.toml"   # objects, viewpoints, seed, trial parameters
//! friction = [0.3, 0.4, 0.5, 0.6, 0.7, 0.8, 0.9, 1.0]
//! mass_scale = [0.5, 0.707, 1.0, 1.414, 2.0]
//! position_sigma_m = 0.005
//! approach_sigma_deg = 5.0
//! samples_per_perturbation = 5
//! ```

use std::fmt::Write as _;
use std::path::{Path, PathBuf};

use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use rand_distr::{Distribution, Normal};
use rayon::prelude::*;
use serde::Deserialize;

use super::config::Experiment;
use super::error::ExperimentError;
use super::runner::{ExperimentResults, run_experiment};
use super::stats::{Z_95, spearman, wilson_interval};
use crate::geom::{Isometry3, UnitQuaternion, Vector3};
use crate::objects::ObjectModel;
use crate::planner::{Grasp, GraspStatus};
use crate::sim::{Gripper, TrialParams, TrialStatus, run_trial};

/// `experiments/robustness.toml` as written.
#[derive(Debug, Clone, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RawRobustness {
    /// The base experiment file, relative to this file.
    pub base: PathBuf,
    /// The friction ladder: fingers and object at exactly each coefficient.
    pub friction: Vec<f64>,
    /// Factors applied to the object's mass.
    pub mass_scale: Vec<f64>,
    /// σ of the grasp position perturbation per world axis, metres (default 0.005).
    #[serde(default = "default_position_sigma")]
    pub position_sigma_m: f64,
    /// σ of the approach tilt, degrees (default 5).
    #[serde(default = "default_approach_sigma")]
    pub approach_sigma_deg: f64,
    /// Perturbed copies of each grasp per perturbation kind (default 5).
    #[serde(default = "default_samples")]
    pub samples_per_perturbation: usize,
}

fn default_position_sigma() -> f64 {
    0.005
}
fn default_approach_sigma() -> f64 {
    5.0
}
fn default_samples() -> usize {
    5
}

/// The validated sweep.
#[derive(Debug, Clone, PartialEq)]
pub struct Robustness {
    /// The sweep file.
    pub file: PathBuf,
    /// The base experiment.
    pub base: Experiment,
    /// Friction ladder.
    pub friction: Vec<f64>,
    /// Mass factors.
    pub mass_scale: Vec<f64>,
    /// Position σ per axis, metres.
    pub position_sigma_m: f64,
    /// Approach tilt σ, radians.
    pub approach_sigma_rad: f64,
    /// Samples per perturbation kind.
    pub samples_per_perturbation: usize,
}

impl Robustness {
    /// Reads and validates a sweep file and its base experiment.
    ///
    /// # Errors
    /// [`ExperimentError`] naming the file and the field.
    pub fn load(file: &Path) -> Result<Robustness, ExperimentError> {
        let text = std::fs::read_to_string(file).map_err(|source| ExperimentError::Io {
            file: file.to_path_buf(),
            source,
        })?;
        let raw: RawRobustness = toml::from_str(&text).map_err(|e| ExperimentError::Parse {
            file: file.to_path_buf(),
            message: e.to_string(),
        })?;
        let invalid = |field: &str, reason: String| ExperimentError::Invalid {
            file: file.to_path_buf(),
            field: field.into(),
            reason,
        };
        let check_list = |field: &str, list: &[f64], ok: fn(f64) -> bool, what: &str| {
            if list.is_empty() {
                return Err(invalid(field, "the list is empty".into()));
            }
            for (i, v) in list.iter().enumerate() {
                if !ok(*v) {
                    return Err(invalid(
                        &format!("{field}[{i}]"),
                        format!("{what}, got {v}"),
                    ));
                }
            }
            Ok(())
        };
        check_list(
            "friction",
            &raw.friction,
            |v| v.is_finite() && v >= 0.0,
            "must be finite and ≥ 0",
        )?;
        check_list(
            "mass_scale",
            &raw.mass_scale,
            |v| v.is_finite() && v > 0.0,
            "must be finite and > 0",
        )?;
        if !(raw.position_sigma_m.is_finite() && raw.position_sigma_m >= 0.0) {
            return Err(invalid(
                "position_sigma_m",
                format!("must be finite and ≥ 0, got {}", raw.position_sigma_m),
            ));
        }
        if !(raw.approach_sigma_deg.is_finite() && (0.0..=45.0).contains(&raw.approach_sigma_deg)) {
            return Err(invalid(
                "approach_sigma_deg",
                format!("must be in [0, 45], got {}", raw.approach_sigma_deg),
            ));
        }
        let base_file = file.parent().unwrap_or(Path::new(".")).join(&raw.base);
        let base = Experiment::load(&base_file)?;
        if base.frictions.len() != 1 {
            return Err(invalid(
                "base",
                "the base experiment must not sweep friction itself".into(),
            ));
        }
        Ok(Robustness {
            file: file.to_path_buf(),
            base,
            friction: raw.friction,
            mass_scale: raw.mass_scale,
            position_sigma_m: raw.position_sigma_m,
            approach_sigma_rad: raw.approach_sigma_deg.to_radians(),
            samples_per_perturbation: raw.samples_per_perturbation,
        })
    }
}

/// Which change a trial applies to its grasp.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Change {
    /// Fingers and object at exactly this friction.
    Friction(f64),
    /// The object's mass times this factor.
    MassScale(f64),
    /// Sample `k` of the position perturbation.
    Position(usize),
    /// Sample `k` of the approach tilt.
    Approach(usize),
}

impl Change {
    /// The factor's name in the CSV.
    pub fn factor(&self) -> &'static str {
        match self {
            Change::Friction(_) => "friction",
            Change::MassScale(_) => "mass_scale",
            Change::Position(_) => "position",
            Change::Approach(_) => "approach",
        }
    }
}

/// One trial of the sweep.
#[derive(Debug, Clone, PartialEq)]
pub struct RobustnessRecord {
    /// Index into the base results' records.
    pub base_index: usize,
    /// Object name.
    pub object: String,
    /// Viewpoint index.
    pub viewpoint: usize,
    /// The change.
    pub change: Change,
    /// The factor's value: friction, mass factor, position offset norm (m) or tilt (rad).
    pub level: f64,
    /// Outcome status.
    pub status: TrialStatus,
}

/// The sweep's results.
#[derive(Debug, Clone, PartialEq)]
pub struct RobustnessResults {
    /// The base run (its planned grasps, nominal outcomes).
    pub base: ExperimentResults,
    /// Every sweep trial, in (base record, change) order.
    pub records: Vec<RobustnessRecord>,
}

/// The grasp moved by `offset` (world, metres) and turned by `turn` about its position.
pub fn perturb_grasp(grasp: &Grasp, offset: &Vector3, turn: &UnitQuaternion) -> Grasp {
    let mut g = grasp.clone();
    if let Some(p) = &mut g.position {
        *p = (Vector3::from(*p) + offset).into();
    }
    if let Some(a) = &mut g.approach {
        *a = (turn * Vector3::from(*a)).into();
    }
    if let Some(c) = &mut g.closing {
        *c = (turn * Vector3::from(*c)).into();
    }
    g
}

/// The seeded perturbation of sample `k` of base trial `seed`: an offset with N(0, σ_p) per
/// axis, and a tilt by N(0, σ_a) about a uniformly random axis orthogonal to `approach`.
pub fn perturbation(
    seed: u64,
    k: usize,
    approach: &Vector3,
    position_sigma_m: f64,
    approach_sigma_rad: f64,
) -> (Vector3, UnitQuaternion) {
    let mut rng = ChaCha8Rng::seed_from_u64(seed ^ (0x726f_6275_7374_0000 + k as u64));
    let n = Normal::new(0.0, 1.0).expect("unit normal");
    let offset =
        Vector3::new(n.sample(&mut rng), n.sample(&mut rng), n.sample(&mut rng)) * position_sigma_m;
    let a = approach.normalize();
    let helper = if a.x.abs() < 0.9 {
        Vector3::x()
    } else {
        Vector3::y()
    };
    let u = a.cross(&helper).normalize();
    let v = a.cross(&u);
    let phi = rng.random::<f64>() * std::f64::consts::TAU;
    let axis = u * phi.cos() + v * phi.sin();
    let angle = n.sample(&mut rng) * approach_sigma_rad;
    (offset, UnitQuaternion::from_scaled_axis(axis * angle))
}

/// Runs the base experiment, then every change on every planned grasp, on the current
/// rayon pool. Deterministic: the records do not depend on the thread count.
///
/// # Errors
/// As [`run_experiment`]; a simulation error names the object and viewpoint.
pub fn run_robustness(r: &Robustness) -> Result<RobustnessResults, ExperimentError> {
    let base = run_experiment(&r.base)?;
    let gripper = Gripper::from_urdf(&r.base.gripper_urdf)?;
    let objects: Vec<ObjectModel> = r
        .base
        .objects
        .iter()
        .map(|f| crate::objects::load_object(f))
        .collect::<Result<_, _>>()?;
    let mut changes = Vec::new();
    changes.extend(r.friction.iter().map(|f| Change::Friction(*f)));
    changes.extend(r.mass_scale.iter().map(|m| Change::MassScale(*m)));
    changes.extend((0..r.samples_per_perturbation).map(Change::Position));
    changes.extend((0..r.samples_per_perturbation).map(Change::Approach));
    let jobs: Vec<(usize, Change)> = base
        .records
        .iter()
        .enumerate()
        .filter(|(_, rec)| rec.grasp.status == GraspStatus::Ok)
        .flat_map(|(i, _)| changes.iter().map(move |c| (i, *c)))
        .collect();
    let records: Vec<Result<RobustnessRecord, ExperimentError>> = jobs
        .par_iter()
        .map(|&(i, change)| {
            let rec = &base.records[i];
            let mut object = objects[rec.object_index].clone();
            let mut params = TrialParams {
                ..r.base.trial.clone()
            };
            let mut grasp = rec.grasp.clone();
            let approach = Vector3::from(rec.grasp.approach.unwrap_or([0.0, 0.0, 1.0]));
            let level = match change {
                Change::Friction(f) => {
                    params.friction_override = Some(f);
                    f
                }
                Change::MassScale(s) => {
                    object.mass_kg *= s;
                    s
                }
                Change::Position(k) | Change::Approach(k) => {
                    let (offset, turn) = perturbation(
                        rec.seed,
                        k,
                        &approach,
                        r.position_sigma_m,
                        r.approach_sigma_rad,
                    );
                    if matches!(change, Change::Position(_)) {
                        grasp = perturb_grasp(&grasp, &offset, &UnitQuaternion::identity());
                        offset.norm()
                    } else {
                        grasp = perturb_grasp(&grasp, &Vector3::zeros(), &turn);
                        turn.angle()
                    }
                }
            };
            let outcome = run_trial(&object, &Isometry3::identity(), &grasp, &gripper, &params)
                .map_err(|source| ExperimentError::Sim {
                    object: rec.object.clone(),
                    viewpoint: rec.viewpoint,
                    source,
                })?;
            Ok(RobustnessRecord {
                base_index: i,
                object: rec.object.clone(),
                viewpoint: rec.viewpoint,
                change,
                level,
                status: outcome.status,
            })
        })
        .collect();
    Ok(RobustnessResults {
        base,
        records: records.into_iter().collect::<Result<_, _>>()?,
    })
}

fn status_word(s: TrialStatus) -> String {
    serde_json::to_value(s)
        .ok()
        .and_then(|v| v.as_str().map(str::to_owned))
        .unwrap_or_default()
}

/// `robustness_trials.csv`: one row per sweep trial.
pub fn trials_csv(res: &RobustnessResults) -> String {
    let mut s = String::from("object,viewpoint,factor,sample,level,status,success\n");
    for r in &res.records {
        let sample = match r.change {
            Change::Position(k) | Change::Approach(k) => k.to_string(),
            _ => String::new(),
        };
        let _ = writeln!(
            s,
            "{},{},{},{},{},{},{}",
            r.object,
            r.viewpoint,
            r.change.factor(),
            sample,
            r.level,
            status_word(r.status),
            r.status == TrialStatus::Success
        );
    }
    s
}

/// One row of the success-rate table.
#[derive(Debug, Clone, PartialEq)]
pub struct RateRow {
    /// Factor name.
    pub factor: &'static str,
    /// Label of the level or bin (friction value, mass factor, offset bin in mm, tilt bin in
    /// degrees).
    pub level: String,
    /// Numeric x for the plot.
    pub x: f64,
    /// Trials.
    pub n: usize,
    /// Successes.
    pub successes: usize,
}

/// Position offset bins, millimetres, and approach tilt bins, degrees.
const POSITION_BINS_MM: [f64; 5] = [0.0, 5.0, 10.0, 15.0, f64::INFINITY];
const APPROACH_BINS_DEG: [f64; 5] = [0.0, 2.5, 5.0, 10.0, f64::INFINITY];

/// The success rate against each factor: the nominal grasps (the base run), each friction
/// and mass level, and the perturbations binned by size.
pub fn rates(res: &RobustnessResults) -> Vec<RateRow> {
    let planned: Vec<_> = res
        .base
        .records
        .iter()
        .filter(|r| r.grasp.status == GraspStatus::Ok)
        .collect();
    let mut rows = vec![RateRow {
        factor: "nominal",
        level: "planned grasps as run".into(),
        x: 0.0,
        n: planned.len(),
        successes: planned.iter().filter(|r| r.outcome.success).count(),
    }];
    let mut levels = |factor: &'static str, values: Vec<f64>, fmt: &dyn Fn(f64) -> String| {
        for v in values {
            let sel: Vec<_> = res
                .records
                .iter()
                .filter(|r| r.change.factor() == factor && r.level == v)
                .collect();
            rows.push(RateRow {
                factor,
                level: fmt(v),
                x: v,
                n: sel.len(),
                successes: sel
                    .iter()
                    .filter(|r| r.status == TrialStatus::Success)
                    .count(),
            });
        }
    };
    let distinct = |factor: &str| {
        let mut v: Vec<f64> = res
            .records
            .iter()
            .filter(|r| r.change.factor() == factor)
            .map(|r| r.level)
            .collect();
        v.sort_by(f64::total_cmp);
        v.dedup();
        v
    };
    let fr = distinct("friction");
    let ms = distinct("mass_scale");
    levels("friction", fr, &|v| format!("{v}"));
    levels("mass_scale", ms, &|v| format!("x{v}"));
    let mut binned = |factor: &'static str, edges: &[f64], scale: f64, unit: &str| {
        for w in edges.windows(2) {
            let sel: Vec<_> = res
                .records
                .iter()
                .filter(|r| r.change.factor() == factor)
                .filter(|r| r.level * scale >= w[0] && r.level * scale < w[1])
                .collect();
            let label = if w[1].is_finite() {
                format!("{}-{} {unit}", w[0], w[1])
            } else {
                format!(">{} {unit}", w[0])
            };
            rows.push(RateRow {
                factor,
                level: label,
                x: if w[1].is_finite() {
                    0.5 * (w[0] + w[1])
                } else {
                    w[0] * 1.25
                },
                n: sel.len(),
                successes: sel
                    .iter()
                    .filter(|r| r.status == TrialStatus::Success)
                    .count(),
            });
        }
    };
    binned("position", &POSITION_BINS_MM, 1000.0, "mm");
    binned(
        "approach",
        &APPROACH_BINS_DEG,
        180.0 / std::f64::consts::PI,
        "deg",
    );
    rows
}

/// `robustness_summary.csv`: the success rate with its 95 % Wilson interval per row.
pub fn rates_csv(rows: &[RateRow]) -> String {
    let mut s = String::from("factor,level,trials,successes,success_rate,wilson_low,wilson_high\n");
    for r in rows {
        let (lo, hi) = wilson_interval(r.successes, r.n, Z_95).unwrap_or((f64::NAN, f64::NAN));
        let rate = if r.n > 0 {
            r.successes as f64 / r.n as f64
        } else {
            f64::NAN
        };
        let _ = writeln!(
            s,
            "{},{},{},{},{:.4},{:.4},{:.4}",
            r.factor, r.level, r.n, r.successes, rate, lo, hi
        );
    }
    s
}

/// `robustness_correlations.csv`: Spearman ρ of each planned grasp's robustness (success
/// fraction over all its sweep trials) with the XOY angle (eq. 5), |ΔZ| (eq. 10), the
/// grasp centre's height, and the nominal success.
pub fn correlations_csv(res: &RobustnessResults) -> String {
    let mut robust = Vec::new();
    let mut xoy = Vec::new();
    let mut dz = Vec::new();
    let mut height = Vec::new();
    for (i, rec) in res.base.records.iter().enumerate() {
        let mine: Vec<_> = res.records.iter().filter(|r| r.base_index == i).collect();
        if mine.is_empty() {
            continue;
        }
        let ok = mine
            .iter()
            .filter(|r| r.status == TrialStatus::Success)
            .count();
        robust.push(ok as f64 / mine.len() as f64);
        xoy.push(rec.grasp.xoy_angle.unwrap_or(f64::NAN));
        dz.push(rec.grasp.xoz_dz.map(f64::abs).unwrap_or(f64::NAN));
        height.push(rec.grasp.position.map(|p| p[2]).unwrap_or(f64::NAN));
    }
    let mut s = String::from("figure,paper,n,spearman_rho,p_value\n");
    for (name, paper, x) in [
        ("xoy_angle_rad", "step 6 eq. (5)", &xoy),
        ("abs_xoz_dz_m", "step 7 eq. (10)", &dz),
        ("grasp_height_m", "(not a paper figure)", &height),
    ] {
        let c = spearman(x, &robust);
        let f = |v: Option<f64>| v.map_or("".to_string(), |v| format!("{v:.4}"));
        let _ = writeln!(s, "{name},{paper},{},{},{}", c.n, f(c.rho), f(c.p_value));
    }
    s
}

/// `robustness.svg`: four panels, success rate (with Wilson bars) against friction, mass
/// factor, position offset and approach tilt, the nominal rate as a dashed line.
pub fn plot_svg(rows: &[RateRow]) -> String {
    let (pw, ph, m) = (300.0, 220.0, 45.0);
    let width = 4.0 * (pw + m) + m;
    let height = ph + 2.0 * m + 20.0;
    let nominal = rows
        .iter()
        .find(|r| r.factor == "nominal")
        .map(|r| r.successes as f64 / r.n.max(1) as f64)
        .unwrap_or(f64::NAN);
    let mut s = format!(
        r#"<svg xmlns="http://www.w3.org/2000/svg" width="{width}" height="{height}" viewBox="0 0 {width} {height}" font-family="sans-serif" font-size="12">
<rect width="100%" height="100%" fill="white"/>
"#
    );
    let panels = [
        ("friction", "friction coefficient"),
        ("mass_scale", "mass factor"),
        ("position", "position offset |d| (mm)"),
        ("approach", "approach tilt (deg)"),
    ];
    for (k, (factor, label)) in panels.iter().enumerate() {
        let x0 = m + k as f64 * (pw + m);
        let y0 = m;
        let pts: Vec<&RateRow> = rows
            .iter()
            .filter(|r| r.factor == *factor && r.n > 0)
            .collect();
        let (xmin, xmax) = pts
            .iter()
            .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), r| {
                (a.min(r.x), b.max(r.x))
            });
        let (xmin, xmax) = if xmax > xmin {
            (xmin, xmax)
        } else {
            (xmin - 1.0, xmin + 1.0)
        };
        let pad = 0.08 * (xmax - xmin);
        let sx = |x: f64| x0 + (x - xmin + pad) / (xmax - xmin + 2.0 * pad) * pw;
        let sy = |y: f64| y0 + (1.0 - y) * ph;
        let _ = writeln!(
            s,
            r#"<rect x="{x0}" y="{y0}" width="{pw}" height="{ph}" fill="none" stroke="black"/>"#
        );
        for t in [0.0, 0.25, 0.5, 0.75, 1.0] {
            let _ = writeln!(
                s,
                r#"<line x1="{x0}" x2="{}" y1="{y}" y2="{y}" stroke="lightgray"/><text x="{}" y="{}" text-anchor="end">{:.0} %</text>"#,
                x0 + pw,
                x0 - 4.0,
                sy(t) + 4.0,
                100.0 * t,
                y = sy(t)
            );
        }
        if nominal.is_finite() {
            let _ = writeln!(
                s,
                r#"<line x1="{x0}" x2="{}" y1="{y}" y2="{y}" stroke="gray" stroke-dasharray="5,4"/>"#,
                x0 + pw,
                y = sy(nominal)
            );
        }
        let mut path = String::new();
        for (i, r) in pts.iter().enumerate() {
            let rate = r.successes as f64 / r.n as f64;
            let (lo, hi) = wilson_interval(r.successes, r.n, Z_95).unwrap_or((rate, rate));
            let (x, y) = (sx(r.x), sy(rate));
            let _ = write!(path, "{}{x:.1},{y:.1} ", if i == 0 { "M" } else { "L" });
            let _ = writeln!(
                s,
                r#"<line x1="{x:.1}" x2="{x:.1}" y1="{:.1}" y2="{:.1}" stroke="steelblue"/><circle cx="{x:.1}" cy="{y:.1}" r="3.5" fill="steelblue"/><text x="{x:.1}" y="{}" text-anchor="middle" font-size="10">{}</text>"#,
                sy(lo),
                sy(hi),
                y0 + ph + 14.0,
                r.level.split(' ').next().unwrap_or("")
            );
        }
        let _ = writeln!(s, r#"<path d="{path}" fill="none" stroke="steelblue"/>"#);
        let _ = writeln!(
            s,
            r#"<text x="{}" y="{}" text-anchor="middle">{label}</text>"#,
            x0 + pw / 2.0,
            y0 + ph + 32.0
        );
    }
    let _ = writeln!(
        s,
        r#"<text x="{m}" y="{}">success rate (95 % Wilson bars); dashed: the planned grasps as run</text>"#,
        m - 20.0
    );
    s.push_str("</svg>\n");
    s
}

/// Writes `robustness_trials.csv`, `robustness_summary.csv`, `robustness_correlations.csv`
/// and `robustness.svg` into `dir`; returns their paths.
///
/// # Errors
/// [`ExperimentError::Io`] naming the file.
pub fn write_robustness(
    res: &RobustnessResults,
    dir: &Path,
) -> Result<Vec<PathBuf>, ExperimentError> {
    std::fs::create_dir_all(dir).map_err(|source| ExperimentError::Io {
        file: dir.to_path_buf(),
        source,
    })?;
    let rows = rates(res);
    let files = [
        ("robustness_trials.csv", trials_csv(res)),
        ("robustness_summary.csv", rates_csv(&rows)),
        ("robustness_correlations.csv", correlations_csv(res)),
        ("robustness.svg", plot_svg(&rows)),
    ];
    let mut out = Vec::new();
    for (name, text) in files {
        let path = dir.join(name);
        crate::files::write_atomic(&path, text.as_bytes()).map_err(|source| {
            ExperimentError::Io {
                file: path.clone(),
                source,
            }
        })?;
        out.push(path);
    }
    Ok(out)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn perturbation_is_seeded_and_keeps_the_frame_orthonormal() {
        let approach = Vector3::new(0.3, -0.2, -0.9).normalize();
        let (o1, t1) = perturbation(7, 2, &approach, 0.005, 5f64.to_radians());
        let (o2, t2) = perturbation(7, 2, &approach, 0.005, 5f64.to_radians());
        assert_eq!((o1, t1), (o2, t2));
        let (o3, _) = perturbation(7, 3, &approach, 0.005, 5f64.to_radians());
        assert_ne!(o1, o3);
        // The tilt axis lies across the approach: the approach really turns by the angle.
        let turned = t1 * approach;
        assert!((turned.angle(&approach) - t1.angle()).abs() < 1e-9);
        // Over many samples, the spread matches the σ given (±15 %).
        let n = 2000;
        let (mut sum_sq, mut ang_sq) = (0.0, 0.0);
        for k in 0..n {
            let (o, t) = perturbation(11, k, &approach, 0.005, 5f64.to_radians());
            sum_sq += o.norm_squared() / 3.0;
            ang_sq += t.angle().powi(2);
        }
        let sigma = (sum_sq / n as f64).sqrt();
        let sigma_a = (ang_sq / n as f64).sqrt().to_degrees();
        assert!((sigma - 0.005).abs() < 0.00075, "σ_p = {sigma}");
        assert!((sigma_a - 5.0).abs() < 0.75, "σ_a = {sigma_a}°");
    }
}
