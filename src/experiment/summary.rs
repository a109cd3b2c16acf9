//! `summary.md` as text: the headline table with the paper's claims beside ours (Figs. 13–14,
//! Tables I–III, steps 6–7), per-object rates and the outcome counts.

use std::collections::BTreeMap;
use std::fmt::Write as _;
use std::path::Path;

use super::config::Experiment;
use super::runner::ExperimentResults;
use super::stats::Spearman;
use super::tables::{Correlation, GroupSummary, arm_of, friction_label, serde_name, status_name};

fn pct(x: f64) -> String {
    format!("{:.1} %", 100.0 * x)
}

fn rho_text(s: &Spearman) -> String {
    match (s.rho, s.p_value) {
        (Some(r), Some(p)) => format!("ρ = {r:+.3} (n = {}, p = {p:.3})", s.n),
        _ => format!("undefined (n = {})", s.n),
    }
}

/// The experiment file as the regenerating command names it: `experiments/NAME.toml` when it
/// lies in a folder called `experiments` (the repository's), else its file name (so that the
/// text does not depend on where a temporary copy lives).
fn command_path(file: &Path) -> String {
    let name = file
        .file_name()
        .map(|f| f.to_string_lossy().into_owned())
        .unwrap_or_default();
    match file.parent().and_then(Path::file_name) {
        Some(dir) if dir == "experiments" => format!("experiments/{name}"),
        _ => name,
    }
}

/// `a`, `b` as "`a`, `b`".
fn names(items: impl Iterator<Item = String>) -> String {
    items
        .map(|n| format!("`{n}`"))
        .collect::<Vec<_>>()
        .join(", ")
}

/// `k/n = x.x %` (or `k/n` when n = 0).
fn short_rate(k: usize, n: usize) -> String {
    if n == 0 {
        format!("{k}/{n}")
    } else {
        format!("{k}/{n} = {}", pct(k as f64 / n as f64))
    }
}

/// `summary.md` as text: the headline table with the paper's claims, per-object rates and
/// the outcome counts.
pub fn summary_md(
    exp: &Experiment,
    res: &ExperimentResults,
    groups: &[GroupSummary],
    cs: &[Correlation],
) -> String {
    let mut s = String::new();
    let _ = writeln!(
        s,
        "# {}: what physics says about the paper's force-balance figures\n",
        exp.name
    );
    let _ = writeln!(
        s,
        "Written by `pcagrasp experiment {}`; do not edit. {} objects × {} seeded viewpoints, \
         base seed {}, rigs {}, grasp selections {}, depth noise {}, gripper `{}` (G_r = \
         {:.4} m, pad {:.4} m). Every arm (rig, selection) sees the same objects, seeds and \
         viewpoints; the selections of one rig plan on the same scan. A `no_grasp` counts as \
         a failed trial. Correlations are over the planned grasps physics executed (success, \
         dropped or slipped), with |ΔZ|.\n",
        command_path(&exp.file),
        res.object_names.len(),
        exp.viewpoints_per_object,
        exp.seed,
        names(exp.rigs.iter().map(serde_name)),
        names(exp.selections.iter().map(|s| s.as_str().to_string())),
        if exp.noise { "on" } else { "off" },
        res.gripper_name,
        res.planner.gripper_range_m,
        res.planner.finger_pad_height_m,
    );
    // One section per (arm, friction), in the order of `groups`.
    let mut sections: Vec<(&str, &str, &str)> = groups
        .iter()
        .map(|g| (g.rig.as_str(), g.selection.as_str(), g.friction.as_str()))
        .collect();
    sections.dedup();
    let headed = sections.len() > 1;
    if headed {
        let _ = writeln!(
            s,
            "| rig | selection | friction | grasps planned | invalid simulations | success, valid \
             planned grasps | success, valid trials |\n|---|---|---|---:|---:|---|---|"
        );
        for &(rig, selection, label) in &sections {
            let all = groups.iter().find(|g| {
                g.rig == rig && g.selection == selection && g.friction == label && g.object == "all"
            });
            let Some(all) = all else { continue };
            let _ = writeln!(
                s,
                "| {rig} | {selection} | {label} | {}/{} | {} | {} | {} |",
                all.grasps_planned,
                all.trials,
                all.invalid,
                short_rate(all.successes, all.valid_planned()),
                short_rate(all.successes, all.valid_trials()),
            );
        }
        let _ = writeln!(s);
    }
    for (rig, selection, label) in sections {
        let in_section =
            |g: &&GroupSummary| g.rig == rig && g.selection == selection && g.friction == label;
        let overall = groups.iter().filter(in_section).find(|g| g.object == "all");
        let Some(all) = overall else { continue };
        if headed {
            let friction = if label == "object" {
                String::new()
            } else {
                format!(", friction {label}")
            };
            let _ = writeln!(s, "## Rig {rig}, selection {selection}{friction}\n");
        }
        let find = |x: &str, y: &str| {
            cs.iter()
                .find(|c| {
                    c.rig == rig
                        && c.selection == selection
                        && c.friction == label
                        && c.x == x
                        && c.y == y
                })
                .map(|c| rho_text(&c.spearman))
                .unwrap_or_default()
        };
        let rate = |k: usize, n: usize, w: Option<(f64, f64)>| match w {
            Some((lo, hi)) => format!(
                "{k}/{n} = {} (95 % Wilson {}–{})",
                pct(k as f64 / n as f64),
                pct(lo),
                pct(hi)
            ),
            None => format!("{k}/{n}"),
        };
        let _ = writeln!(s, "| figure | the paper's claim | ours |\n|---|---|---|");
        let _ = writeln!(
            s,
            "| success rate, all trials | every final grasp executed succeeded (Figs. 13–14, \
             Tables I–III) | {} |",
            rate(all.successes, all.valid_trials(), all.wilson())
        );
        let _ = writeln!(
            s,
            "| success rate, planned grasps | (same) | {} |",
            rate(all.successes, all.valid_planned(), all.planned_wilson())
        );
        let mm = |x: Option<f64>| x.map_or("–".into(), |v| format!("{:.2} mm", 1e3 * v));
        let _ = writeln!(
            s,
            "| invalid simulations (interpenetration over {:.1} mm or finger force over the \
             URDF effort + {:.0} %), left out of both rates | (no physics) | {}/{} |",
            1e3 * exp.trial.max_valid_penetration_m,
            100.0 * exp.trial.max_force_overshoot,
            all.invalid,
            all.grasps_planned
        );
        let _ = writeln!(
            s,
            "| deepest interpenetration of the simulated trials: max, 99th percentile | (no \
             physics) | {}, {} (n = {}) |",
            mm(all.max_penetration_m()),
            mm(all.p99_penetration_m()),
            all.penetrations_m.len()
        );
        let _ = writeln!(
            s,
            "| grasps planned | a grasp for every object shown (Tables I–III); four failure \
             risks named (Sec. II.B) | {}/{} ({} unreachable at the pre-grasp pose) |",
            all.grasps_planned, all.trials, all.unreachable
        );
        let _ = writeln!(
            s,
            "| XOY angle vs slip | the bigger the angle, the less stable (step 6) | {} |",
            find("xoy_angle_rad", "slip_m")
        );
        let _ = writeln!(
            s,
            "| XOZ ΔZ vs rotation in the hand | large ΔZ rotates the object about Y (eq. 10) | {} |",
            find("xoz_dz_m", "rotation_rad")
        );
        let _ = writeln!(
            s,
            "| XOZ ΔZ vs rotation about the pad axis (object Y) | (same) | {} |",
            find("xoz_dz_m", "abs_rotation_about_pad_axis_rad")
        );
        let _ = writeln!(
            s,
            "| XOY angle vs success | smaller angle, stabler grasp | {} |",
            find("xoy_angle_rad", "success")
        );
        let _ = writeln!(
            s,
            "| XOZ ΔZ vs success | smaller ΔZ, stabler grasp | {} |\n",
            find("xoz_dz_m", "success")
        );
        let _ = writeln!(
            s,
            "| object | trials | planned | unreachable | invalid | successes | success rate of valid trials (95 % Wilson) |\n\
             |---|---:|---:|---:|---:|---:|---|"
        );
        for g in groups.iter().filter(in_section) {
            let _ = writeln!(
                s,
                "| {} | {} | {} | {} | {} | {} | {} |",
                g.object,
                g.trials,
                g.grasps_planned,
                g.unreachable,
                g.invalid,
                g.successes,
                match g.wilson() {
                    Some((lo, hi)) => format!(
                        "{} ({}–{})",
                        pct(g.success_rate().unwrap_or(0.0)),
                        pct(lo),
                        pct(hi)
                    ),
                    None => "–".into(),
                }
            );
        }
        // Outcome counts: trial status, and the planner's reasons for no grasp.
        let mut counts: BTreeMap<String, usize> = BTreeMap::new();
        for r in res.records.iter().filter(|r| {
            let (_, r_rig, r_selection) = arm_of(r);
            r_rig == rig && r_selection == selection && friction_label(r) == label
        }) {
            let key = match r.grasp.failure {
                Some(f) => format!("no_grasp: {}", serde_name(&f)),
                None => status_name(r.outcome.status).to_string(),
            };
            *counts.entry(key).or_default() += 1;
        }
        let _ = writeln!(s, "\nOutcomes: {}.\n", {
            let v: Vec<String> = counts.iter().map(|(k, n)| format!("{k} {n}")).collect();
            v.join(", ")
        });
    }
    s
}
