//! The result tables of an experiment as text: pure functions of [`ExperimentResults`]
//! (the folder is written by [`super::write`]).
//!
//! | file | what | deterministic |
//! |---|---|---|
//! | `trials.csv` | one row per (object, viewpoint, arm, friction) | yes |
//! | `summary.csv` | per arm, friction and object (and overall): trials, grasps planned, successes, rate, Wilson 95 % | yes |
//! | `correlations.csv` | per arm and friction: Spearman ρ of the paper's force-balance figures against physics | yes |
//! | `bins.csv` | per arm: success of the executed grasps by bins of ΔZ, XOY angle and grasp height | yes |
//!
//! An arm is one (rig, selection) pair of the experiment ([`super::Experiment::arms`]); every
//! arm sees the same objects, seeds and viewpoints.
//! | `timing.csv` | wall times per trial | no |
//!
//! `summary.md` is [`super::summary`], `metadata.json` [`super::write`].

use std::collections::BTreeMap;

use crate::planner::GraspStatus;
use crate::sim::TrialStatus;

use super::error::ExperimentError;
use super::runner::{ExperimentResults, TrialRecord};
use super::stats::{Spearman, Z_95, spearman, wilson_interval};

/// Column names of `trials.csv`, in order (snake_case, SI units in the suffix).
pub const TRIALS_COLUMNS: [&str; 37] = [
    "object",
    "viewpoint",
    "rig",
    "selection",
    "seed",
    "camera_x_m",
    "camera_y_m",
    "camera_z_m",
    "friction",
    "scanned_points",
    "plan_status",
    "failure",
    "points",
    "width_m",
    "xoy_angle_rad",
    "xoz_dz_m",
    "grasp_x_m",
    "grasp_y_m",
    "grasp_z_m",
    "approach_x",
    "approach_y",
    "approach_z",
    "status",
    "success",
    "reason",
    "slip_m",
    "rotation_rad",
    "rotation_about_closing_rad",
    "rotation_about_pad_axis_rad",
    "max_penetration_m",
    "fall_time_s",
    "rise_m",
    "grip_force_n",
    "steps",
    "max_penetration_phase",
    "max_grip_force_n",
    "status_if_valid",
];

pub(crate) fn f6(x: f64) -> String {
    format!("{x:.6}")
}

pub(crate) fn opt6(x: Option<f64>) -> String {
    x.map(f6).unwrap_or_default()
}

pub(crate) fn status_name(s: TrialStatus) -> &'static str {
    match s {
        TrialStatus::Success => "success",
        TrialStatus::Dropped => "dropped",
        TrialStatus::Slipped => "slipped",
        TrialStatus::Unreachable => "unreachable",
        TrialStatus::Refused => "refused",
        TrialStatus::Invalid => "invalid",
    }
}

/// A snake_case name of a serde enum value (`too_wide`, `no_grasp`).
pub(crate) fn serde_name<T: serde::Serialize>(v: &T) -> String {
    serde_json::to_value(v)
        .ok()
        .and_then(|v| v.as_str().map(str::to_string))
        .unwrap_or_default()
}

/// Whether the trial's grasp was planned and physics executed it (the gripper moved: not
/// refused, not unreachable).
pub fn executed(r: &TrialRecord) -> bool {
    matches!(
        r.outcome.status,
        TrialStatus::Success | TrialStatus::Dropped | TrialStatus::Slipped
    )
}

/// The arm of a record: (arm index, rig name, selection name).
pub(crate) fn arm_of(r: &TrialRecord) -> (usize, String, String) {
    (
        r.arm_index,
        serde_name(&r.rig),
        r.selection.as_str().to_string(),
    )
}

pub(crate) fn friction_label(r: &TrialRecord) -> String {
    if r.friction_swept {
        f6(r.friction)
    } else {
        "object".into()
    }
}

/// A CSV table written to text: the csv crate's writer over a buffer (it quotes a field only
/// when it must), its errors as [`ExperimentError::Csv`].
pub(crate) struct CsvText(csv::Writer<Vec<u8>>);

impl CsvText {
    /// A table with this header row.
    pub(crate) fn new<I, F>(header: I) -> Result<Self, ExperimentError>
    where
        I: IntoIterator<Item = F>,
        F: AsRef<[u8]>,
    {
        let mut t = CsvText(csv::Writer::from_writer(Vec::new()));
        t.row(header)?;
        Ok(t)
    }

    /// Appends one row.
    pub(crate) fn row<I, F>(&mut self, fields: I) -> Result<(), ExperimentError>
    where
        I: IntoIterator<Item = F>,
        F: AsRef<[u8]>,
    {
        self.0
            .write_record(fields)
            .map_err(|e| ExperimentError::Csv(e.to_string()))
    }

    /// The table's text.
    pub(crate) fn finish(self) -> Result<String, ExperimentError> {
        let bytes = self
            .0
            .into_inner()
            .map_err(|e| ExperimentError::Csv(e.to_string()))?;
        String::from_utf8(bytes).map_err(|e| ExperimentError::Csv(e.to_string()))
    }
}

/// `trials.csv` as text.
pub fn trials_csv(res: &ExperimentResults) -> Result<String, ExperimentError> {
    let mut w = CsvText::new(TRIALS_COLUMNS)?;
    for r in &res.records {
        let g = &r.grasp;
        let o = &r.outcome;
        let [px, py, pz] = g.position.map(|p| p.map(f6)).unwrap_or_default();
        let [ax, ay, az] = g.approach.map(|p| p.map(f6)).unwrap_or_default();
        let row = [
            r.object.clone(),
            r.viewpoint.to_string(),
            serde_name(&r.rig),
            r.selection.as_str().to_string(),
            r.seed.to_string(),
            f6(r.camera_in_world[0]),
            f6(r.camera_in_world[1]),
            f6(r.camera_in_world[2]),
            f6(r.friction),
            r.scanned_points.to_string(),
            serde_name(&g.status),
            g.failure.map(|f| serde_name(&f)).unwrap_or_default(),
            g.points.to_string(),
            opt6(g.width),
            opt6(g.xoy_angle),
            opt6(g.xoz_dz),
            px,
            py,
            pz,
            ax,
            ay,
            az,
            status_name(o.status).to_string(),
            o.success.to_string(),
            o.reason.clone(),
            opt6(o.slip_m),
            opt6(o.slip_angle_rad),
            opt6(o.rotation_about_closing_rad),
            opt6(o.slip_rotation_in_gripper_rad.map(|r| r[0])),
            opt6(o.max_penetration_m),
            opt6(o.fall_off_time_s),
            opt6(o.rise_m),
            opt6(o.hold_grip_force_n.map(|f| (f[0] + f[1]) / 2.0)),
            o.steps.to_string(),
            o.max_penetration_phase
                .map(|p| serde_name(&p))
                .unwrap_or_default(),
            opt6(o.max_grip_force_n),
            o.status_if_valid
                .map(|s| status_name(s).to_string())
                .unwrap_or_default(),
        ];
        w.row(&row)?;
    }
    w.finish()
}

/// Success counts of one group of trials.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct GroupSummary {
    /// The arm's rig (`single`, `dual`).
    pub rig: String,
    /// The arm's grasp selection (`paper`, `robust`).
    pub selection: String,
    /// `object` for the experiment's own friction, else the swept coefficient.
    pub friction: String,
    /// Object name, or `all`.
    pub object: String,
    /// Trials.
    pub trials: usize,
    /// Trials whose plan gave a grasp (`status: ok`).
    pub grasps_planned: usize,
    /// Planned grasps physics executed (not refused for width, not unreachable).
    pub executed: usize,
    /// Planned grasps unreachable at the pre-grasp pose.
    pub unreachable: usize,
    /// Successful trials.
    pub successes: usize,
    /// Trials whose simulation was not a measurement (`invalid`: interpenetration or
    /// finger force over its limit); excluded from the success rates.
    pub invalid: usize,
    /// The deepest interpenetration of each simulated trial (every trial that reached the
    /// approach), metres.
    pub penetrations_m: Vec<f64>,
}

impl GroupSummary {
    fn add(&mut self, r: &TrialRecord) {
        self.trials += 1;
        if r.grasp.status == GraspStatus::Ok {
            self.grasps_planned += 1;
        }
        if executed(r) {
            self.executed += 1;
        }
        if r.outcome.status == TrialStatus::Unreachable {
            self.unreachable += 1;
        }
        if r.outcome.success {
            self.successes += 1;
        }
        if r.outcome.status == TrialStatus::Invalid {
            self.invalid += 1;
        }
        if let Some(p) = r.outcome.max_penetration_m {
            self.penetrations_m.push(p);
        }
    }

    /// Trials with a verdict: all but the `invalid` ones.
    pub fn valid_trials(&self) -> usize {
        self.trials - self.invalid
    }

    /// Planned grasps with a verdict: all but the `invalid` ones.
    pub fn valid_planned(&self) -> usize {
        self.grasps_planned - self.invalid
    }

    /// Successes / valid trials (a `no_grasp` counts as a failed trial, an `invalid` one
    /// not at all).
    pub fn success_rate(&self) -> Option<f64> {
        (self.valid_trials() > 0).then(|| self.successes as f64 / self.valid_trials() as f64)
    }

    /// 95 % Wilson interval of [`GroupSummary::success_rate`].
    pub fn wilson(&self) -> Option<(f64, f64)> {
        wilson_interval(self.successes, self.valid_trials(), Z_95)
    }

    /// 95 % Wilson interval of successes / valid planned grasps.
    pub fn planned_wilson(&self) -> Option<(f64, f64)> {
        wilson_interval(self.successes, self.valid_planned(), Z_95)
    }

    /// The deepest interpenetration over the group's simulated trials, metres.
    pub fn max_penetration_m(&self) -> Option<f64> {
        self.penetrations_m.iter().copied().reduce(f64::max)
    }

    /// The 99th percentile of the trials' deepest interpenetrations (nearest rank), metres.
    pub fn p99_penetration_m(&self) -> Option<f64> {
        let mut v = self.penetrations_m.clone();
        if v.is_empty() {
            return None;
        }
        v.sort_by(f64::total_cmp);
        let rank = (0.99 * v.len() as f64).ceil() as usize;
        Some(v[rank.clamp(1, v.len()) - 1])
    }
}

/// Per-(arm, friction, object) and per-(arm, friction) overall summaries, in arm, friction
/// and object order (overall row last in each group).
pub fn summarize(res: &ExperimentResults) -> Vec<GroupSummary> {
    let mut groups: BTreeMap<(usize, usize, usize), GroupSummary> = BTreeMap::new();
    for r in &res.records {
        for o in [r.object_index, usize::MAX] {
            let g = groups
                .entry((r.arm_index, r.friction_index, o))
                .or_insert_with(|| GroupSummary {
                    rig: serde_name(&r.rig),
                    selection: r.selection.as_str().to_string(),
                    friction: friction_label(r),
                    object: if o == usize::MAX {
                        "all".into()
                    } else {
                        r.object.clone()
                    },
                    ..Default::default()
                });
            g.add(r);
        }
    }
    groups.into_values().collect()
}

/// `summary.csv` as text.
pub fn summary_csv(groups: &[GroupSummary]) -> Result<String, ExperimentError> {
    let mut w = CsvText::new([
        "rig",
        "selection",
        "friction",
        "object",
        "trials",
        "grasps_planned",
        "executed",
        "unreachable",
        "successes",
        "success_rate",
        "wilson_low",
        "wilson_high",
        "success_rate_of_planned",
        "planned_wilson_low",
        "planned_wilson_high",
        "invalid",
        "max_penetration_m",
        "p99_penetration_m",
    ])?;
    for g in groups {
        let (lo, hi) = g.wilson().map_or((None, None), |(a, b)| (Some(a), Some(b)));
        let (plo, phi) = g
            .planned_wilson()
            .map_or((None, None), |(a, b)| (Some(a), Some(b)));
        let planned_rate =
            (g.valid_planned() > 0).then(|| g.successes as f64 / g.valid_planned() as f64);
        w.row([
            g.rig.clone(),
            g.selection.clone(),
            g.friction.clone(),
            g.object.clone(),
            g.trials.to_string(),
            g.grasps_planned.to_string(),
            g.executed.to_string(),
            g.unreachable.to_string(),
            g.successes.to_string(),
            opt6(g.success_rate()),
            opt6(lo),
            opt6(hi),
            opt6(planned_rate),
            opt6(plo),
            opt6(phi),
            g.invalid.to_string(),
            opt6(g.max_penetration_m()),
            opt6(g.p99_penetration_m()),
        ])?;
    }
    w.finish()
}

/// `timing.csv` as text (wall times: not deterministic).
pub fn timing_csv(res: &ExperimentResults) -> Result<String, ExperimentError> {
    let mut w = CsvText::new([
        "object",
        "viewpoint",
        "rig",
        "selection",
        "friction",
        "scan_ms",
        "plan_ms",
        "planner_millis",
        "trial_ms",
        "simulated_time_s",
    ])?;
    for r in &res.records {
        w.row([
            r.object.clone(),
            r.viewpoint.to_string(),
            serde_name(&r.rig),
            r.selection.as_str().to_string(),
            f6(r.friction),
            format!("{:.3}", r.timing.scan_ms),
            format!("{:.3}", r.timing.plan_ms),
            format!("{:.3}", r.grasp.millis),
            format!("{:.3}", r.timing.trial_ms),
            f6(r.outcome.simulated_time_s),
        ])?;
    }
    // The last row: the whole run's wall time, in the trial_ms column.
    w.row([
        "all".to_string(),
        String::new(),
        String::new(),
        String::new(),
        String::new(),
        String::new(),
        String::new(),
        String::new(),
        format!("{:.3}", res.wall_s * 1e3),
        String::new(),
    ])?;
    w.finish()
}

mod figures;
pub use figures::{Correlation, bins_csv, correlations, correlations_csv};

#[cfg(test)]
mod tests;
