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

/// `trials.csv` as text.
pub fn trials_csv(res: &ExperimentResults) -> Result<String, ExperimentError> {
    let mut w = csv::Writer::from_writer(Vec::new());
    let csv_err = |e: csv::Error| ExperimentError::Csv(e.to_string());
    w.write_record(TRIALS_COLUMNS).map_err(csv_err)?;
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
        w.write_record(&row).map_err(csv_err)?;
    }
    let bytes = w
        .into_inner()
        .map_err(|e| ExperimentError::Csv(e.to_string()))?;
    String::from_utf8(bytes).map_err(|e| ExperimentError::Csv(e.to_string()))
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
    let mut w = csv::Writer::from_writer(Vec::new());
    let csv_err = |e: csv::Error| ExperimentError::Csv(e.to_string());
    w.write_record([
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
    ])
    .map_err(csv_err)?;
    for g in groups {
        let (lo, hi) = g.wilson().map_or((None, None), |(a, b)| (Some(a), Some(b)));
        let (plo, phi) = g
            .planned_wilson()
            .map_or((None, None), |(a, b)| (Some(a), Some(b)));
        let planned_rate =
            (g.valid_planned() > 0).then(|| g.successes as f64 / g.valid_planned() as f64);
        w.write_record([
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
        ])
        .map_err(csv_err)?;
    }
    let bytes = w
        .into_inner()
        .map_err(|e| ExperimentError::Csv(e.to_string()))?;
    String::from_utf8(bytes).map_err(|e| ExperimentError::Csv(e.to_string()))
}

/// One correlation of `correlations.csv`.
#[derive(Debug, Clone, PartialEq)]
pub struct Correlation {
    /// The arm's rig.
    pub rig: String,
    /// The arm's grasp selection.
    pub selection: String,
    /// `object` or the swept coefficient.
    pub friction: String,
    /// The planner's figure (column of `trials.csv`).
    pub x: &'static str,
    /// The physics measure.
    pub y: &'static str,
    /// ρ, n and p.
    pub spearman: Spearman,
}

/// The planner figure → physics measure pairs, over executed trials: the paper's XOZ claim
/// (|ΔZ| rotates the object, eq. 10, "rotation of the object around the Y axis"), its XOY
/// claim (a larger angle is less stable, step 6), and both figures against success.
pub fn correlations(res: &ExperimentResults) -> Vec<Correlation> {
    type Getter = fn(&TrialRecord) -> Option<f64>;
    let pairs: [(&str, Getter, &str, Getter); 5] = [
        (
            "xoz_dz_m",
            |r| r.grasp.xoz_dz.map(f64::abs),
            "rotation_rad",
            |r| r.outcome.slip_angle_rad,
        ),
        (
            "xoz_dz_m",
            |r| r.grasp.xoz_dz.map(f64::abs),
            "abs_rotation_about_pad_axis_rad",
            |r| r.outcome.slip_rotation_in_gripper_rad.map(|v| v[0].abs()),
        ),
        (
            "xoy_angle_rad",
            |r| r.grasp.xoy_angle,
            "slip_m",
            |r| r.outcome.slip_m,
        ),
        (
            "xoz_dz_m",
            |r| r.grasp.xoz_dz.map(f64::abs),
            "success",
            |r| Some(if r.outcome.success { 1.0 } else { 0.0 }),
        ),
        (
            "xoy_angle_rad",
            |r| r.grasp.xoy_angle,
            "success",
            |r| Some(if r.outcome.success { 1.0 } else { 0.0 }),
        ),
    ];
    let groups: BTreeMap<(usize, usize), (String, String, String)> = res
        .records
        .iter()
        .map(|r| {
            let (arm, rig, selection) = arm_of(r);
            ((arm, r.friction_index), (rig, selection, friction_label(r)))
        })
        .collect();
    let mut out = Vec::new();
    for ((arm, fi), (rig, selection, label)) in groups {
        for (xn, xf, yn, yf) in pairs {
            let (xs, ys): (Vec<f64>, Vec<f64>) = res
                .records
                .iter()
                .filter(|r| r.arm_index == arm && r.friction_index == fi && executed(r))
                .filter_map(|r| Some((xf(r)?, yf(r)?)))
                .unzip();
            out.push(Correlation {
                rig: rig.clone(),
                selection: selection.clone(),
                friction: label.clone(),
                x: xn,
                y: yn,
                spearman: spearman(&xs, &ys),
            });
        }
    }
    out
}

/// The bins of `bins.csv`: (figure, column unit, bin edges). The last bin is open.
const BINS: [(&str, &[f64]); 3] = [
    ("xoz_dz_m", &[0.0, 0.002, 0.005, 0.01, 0.02]),
    ("xoy_angle_rad", &[0.0, 0.01, 0.05, 0.15, 0.4]),
    ("grasp_height_m", &[0.0, 0.03, 0.06, 0.1, 0.15]),
];

/// `bins.csv` as text: per arm, of the executed grasps ([`executed`]), how many succeeded, per bin of
/// |ΔZ| (eq. 10), of the XOY angle (eq. 5) and of the grasp centre's height above the
/// table, with the 95 % Wilson interval. A monotone fall with the figure is what the
/// paper's claim predicts; a correlation can hide it when most grasps sit in one bin.
pub fn bins_csv(res: &ExperimentResults) -> Result<String, ExperimentError> {
    let mut w = csv::Writer::from_writer(Vec::new());
    let csv_err = |e: csv::Error| ExperimentError::Csv(e.to_string());
    w.write_record([
        "rig",
        "selection",
        "figure",
        "bin_low",
        "bin_high",
        "executed",
        "successes",
        "success_rate",
        "wilson_low",
        "wilson_high",
    ])
    .map_err(csv_err)?;
    let arms: BTreeMap<usize, (String, String)> = res
        .records
        .iter()
        .map(|r| {
            let (arm, rig, selection) = arm_of(r);
            (arm, (rig, selection))
        })
        .collect();
    for ((arm, (rig, selection)), (figure, edges)) in
        arms.iter().flat_map(|a| BINS.iter().map(move |b| (a, b)))
    {
        let (figure, edges): (&str, &[f64]) = (figure, edges);
        let value = |r: &TrialRecord| -> Option<f64> {
            match figure {
                "xoz_dz_m" => r.grasp.xoz_dz.map(f64::abs),
                "xoy_angle_rad" => r.grasp.xoy_angle,
                _ => r.grasp.position.map(|p| p[2]),
            }
        };
        for (i, &low) in edges.iter().enumerate() {
            let high = edges.get(i + 1).copied().unwrap_or(f64::INFINITY);
            let (mut n, mut k) = (0usize, 0usize);
            for r in res
                .records
                .iter()
                .filter(|r| r.arm_index == *arm && executed(r))
            {
                if value(r).is_some_and(|v| v >= low && v < high) {
                    n += 1;
                    k += usize::from(r.outcome.success);
                }
            }
            let rate = (n > 0).then(|| k as f64 / n as f64);
            let wilson = wilson_interval(k, n, Z_95);
            w.write_record([
                rig.clone(),
                selection.clone(),
                figure.to_string(),
                f6(low),
                if high.is_finite() {
                    f6(high)
                } else {
                    "inf".into()
                },
                n.to_string(),
                k.to_string(),
                opt6(rate),
                opt6(wilson.map(|(lo, _)| lo)),
                opt6(wilson.map(|(_, hi)| hi)),
            ])
            .map_err(csv_err)?;
        }
    }
    let bytes = w
        .into_inner()
        .map_err(|e| ExperimentError::Csv(e.to_string()))?;
    String::from_utf8(bytes).map_err(|e| ExperimentError::Csv(e.to_string()))
}

/// `correlations.csv` as text.
pub fn correlations_csv(cs: &[Correlation]) -> Result<String, ExperimentError> {
    let mut w = csv::Writer::from_writer(Vec::new());
    let csv_err = |e: csv::Error| ExperimentError::Csv(e.to_string());
    w.write_record([
        "rig",
        "selection",
        "friction",
        "x",
        "y",
        "population",
        "n",
        "spearman_rho",
        "p_value",
    ])
    .map_err(csv_err)?;
    for c in cs {
        w.write_record([
            c.rig.clone(),
            c.selection.clone(),
            c.friction.clone(),
            c.x.to_string(),
            c.y.to_string(),
            "executed".to_string(),
            c.spearman.n.to_string(),
            opt6(c.spearman.rho),
            opt6(c.spearman.p_value),
        ])
        .map_err(csv_err)?;
    }
    let bytes = w
        .into_inner()
        .map_err(|e| ExperimentError::Csv(e.to_string()))?;
    String::from_utf8(bytes).map_err(|e| ExperimentError::Csv(e.to_string()))
}

/// `timing.csv` as text (wall times: not deterministic).
pub fn timing_csv(res: &ExperimentResults) -> Result<String, ExperimentError> {
    let mut w = csv::Writer::from_writer(Vec::new());
    let csv_err = |e: csv::Error| ExperimentError::Csv(e.to_string());
    w.write_record([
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
    ])
    .map_err(csv_err)?;
    for r in &res.records {
        w.write_record([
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
        ])
        .map_err(csv_err)?;
    }
    // The last row: the whole run's wall time, in the trial_ms column.
    w.write_record([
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
    ])
    .map_err(csv_err)?;
    let bytes = w
        .into_inner()
        .map_err(|e| ExperimentError::Csv(e.to_string()))?;
    String::from_utf8(bytes).map_err(|e| ExperimentError::Csv(e.to_string()))
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::experiment::TrialTiming;
    use crate::planner::PlannerParams;
    use serde_json::json;

    fn record(viewpoint: usize, planned: bool, status: &str, xoz: f64, rot: f64) -> TrialRecord {
        let grasp = if planned {
            json!({"schema": "pcagrasp.grasp/1", "status": "ok", "failure": null,
                   "frame": "world", "position": [0.0, 0.0, 0.1], "approach": [0.0, 1.0, 0.0],
                   "closing": [-1.0, 0.0, 0.0], "width": 0.05, "xoy_angle": 0.1,
                   "xoz_dz": xoz, "object_frame": null, "camera": [0.0, -0.6, 0.3],
                   "points": 500, "millis": 1.0})
        } else {
            json!({"schema": "pcagrasp.grasp/1", "status": "no_grasp", "failure": "too_wide",
                   "frame": "world", "position": null, "approach": null, "closing": null,
                   "width": null, "xoy_angle": null, "xoz_dz": null, "object_frame": null,
                   "camera": [0.0, -0.6, 0.3], "points": 500, "millis": 1.0})
        };
        let outcome = json!({"status": status, "success": status == "success",
            "reason": "", "slip_m": 0.01, "slip_angle_rad": rot, "fingers_touching": [true, true],
            "settled": true, "settle_time_s": 0.1, "simulated_time_s": 5.0, "steps": 1200,
            "wall_ms": 20.0});
        TrialRecord {
            object_index: 0,
            object: "thing".into(),
            viewpoint,
            arm_index: 0,
            rig: crate::sensor::RigKind::Single,
            selection: crate::planner::Selection::Robust,
            friction_index: 0,
            friction: 0.5,
            friction_swept: false,
            seed: viewpoint as u64,
            camera_in_world: [0.0, -0.6, 0.3],
            scanned_points: 1000,
            grasp: serde_json::from_value(grasp).expect("grasp JSON"),
            outcome: serde_json::from_value(outcome).expect("outcome JSON"),
            timing: TrialTiming::default(),
        }
    }

    fn results(records: Vec<TrialRecord>) -> ExperimentResults {
        ExperimentResults {
            object_names: vec!["thing".into()],
            gripper_name: "jaw".into(),
            planner: PlannerParams::default(),
            records,
            wall_s: 1.0,
        }
    }

    #[test]
    fn summary_counts_no_grasp_as_failure_and_correlates_executed_only() {
        let res = results(vec![
            record(0, false, "refused", 0.0, 0.0),
            record(1, true, "unreachable", 0.009, 9.0),
            record(2, true, "success", 0.001, 0.1),
            record(3, true, "slipped", 0.002, 0.2),
            record(4, true, "dropped", 0.003, 0.3),
        ]);
        let groups = summarize(&res);
        assert_eq!(groups.len(), 2);
        let all = &groups[1];
        assert_eq!(all.object, "all");
        assert_eq!(
            (
                all.trials,
                all.grasps_planned,
                all.executed,
                all.unreachable,
                all.successes
            ),
            (5, 4, 3, 1, 1)
        );
        assert_eq!(all.success_rate(), Some(0.2));
        assert_eq!(all.wilson(), wilson_interval(1, 5, Z_95));
        // ΔZ and rotation rise together over the three executed trials: ρ = 1, n = 3 (the
        // unreachable one, which would break the order, is left out).
        let c = correlations(&res);
        let dz_rot = c
            .iter()
            .find(|c| c.x == "xoz_dz_m" && c.y == "rotation_rad")
            .expect("row exists");
        assert_eq!(dz_rot.spearman.n, 3);
        assert_eq!(dz_rot.spearman.rho, Some(1.0));
        let csv = trials_csv(&res).expect("csv");
        let lines: Vec<&str> = csv.lines().collect();
        assert_eq!(lines.len(), 6);
        assert_eq!(lines[0], TRIALS_COLUMNS.join(","));
        assert!(lines[1].contains(",no_grasp,too_wide,"), "{}", lines[1]);
        assert!(lines[1].contains(",refused,false,"), "{}", lines[1]);
    }
}
