//! `table.md` and `timing.md`: the paper's tables with ours beside them (pure functions of
//! the config and the rows).
//!
//! For each object (the paper's column): the paper's value, ours at each fixed "paper
//! view", our median and interquartile range (type-7 quartiles) over the seeded views that
//! gave a grasp, how many seeded views gave one, and the physics success over every view
//! with its 95 % Wilson interval.

use std::fmt::Write as _;

use crate::experiment::stats::{Z_95, wilson_interval};
use crate::planner::GraspStatus;

use super::config::{PaperConfig, PaperKind, PaperObject, Strategy};
use super::rows::{Row, TimingRow};
use super::run::{median_sorted, quantile_sorted};

/// `v` with `digits` significant digits, fixed notation ("0.0004" not "4e-4"; the paper
/// prints 0.000365332).
pub fn sig(v: f64, digits: i32) -> String {
    if !v.is_finite() {
        return "–".into();
    }
    if v == 0.0 {
        return "0".into();
    }
    let magnitude = v.abs().log10().floor() as i32;
    let decimals = (digits - 1 - magnitude).clamp(0, 12) as usize;
    format!("{v:.decimals$}")
}

/// `k/n = p % (95 % Wilson lo–hi %)`, or "–" for n = 0.
pub fn success_cell(k: usize, n: usize) -> String {
    match wilson_interval(k, n, Z_95) {
        Some((lo, hi)) => format!(
            "{k}/{n} = {:.0} % (95 % Wilson {:.0}–{:.0} %)",
            100.0 * k as f64 / n as f64,
            100.0 * lo,
            100.0 * hi
        ),
        None => "–".into(),
    }
}

/// `median [q1–q3] (n = k)` of `values` (sorted here), or "no grasp" when empty.
fn spread_cell(mut values: Vec<f64>, digits: i32) -> String {
    if values.is_empty() {
        return "no grasp".into();
    }
    values.sort_by(f64::total_cmp);
    format!(
        "{} [{}–{}] (n = {})",
        sig(median_sorted(&values), digits),
        sig(quantile_sorted(&values, 0.25), digits),
        sig(quantile_sorted(&values, 0.75), digits),
        values.len()
    )
}

fn rows_of(rows: &[Row], object: usize) -> impl Iterator<Item = &Row> {
    rows.iter().filter(move |r| r.object_index == object)
}

/// One cell for a grasp figure at one row: the value, or the no-grasp reason.
fn grasp_cell(row: Option<&Row>, value: impl Fn(&Row) -> Option<f64>, digits: i32) -> String {
    match row {
        None => "–".into(),
        Some(r) if r.status == GraspStatus::NoGrasp => format!("no grasp ({})", r.failure),
        Some(r) => value(r)
            .map(|v| sig(v, digits))
            .unwrap_or_else(|| "–".into()),
    }
}

fn route_cell(cfg: &PaperConfig, o: &PaperObject) -> String {
    match o.strategy {
        Strategy::SingleView => match cfg.rig {
            crate::sensor::RigKind::Single => "single view".into(),
            crate::sensor::RigKind::Dual => "single-view planner on the fused cloud".into(),
        },
        Strategy::ViewpointChange => "viewpoint change (Sec. II.C)".into(),
        Strategy::VirtualViews => "virtual viewpoints (Sec. V)".into(),
    }
}

/// A markdown table: header cells then rows of cells.
fn markdown(header: &[String], body: &[Vec<String>]) -> String {
    let mut out = String::new();
    let _ = writeln!(out, "| {} |", header.join(" | "));
    let _ = writeln!(out, "|{}", "---|".repeat(header.len()));
    for row in body {
        let _ = writeln!(out, "| {} |", row.join(" | "));
    }
    out
}

/// `table.md` of a run: deterministic (no wall time).
pub fn table_md(cfg: &PaperConfig, rows: &[Row]) -> String {
    let mut out = String::new();
    let _ = writeln!(
        out,
        "### {}: {} (reproduction)\n",
        cfg.reproduces, cfg.title
    );
    let mut header = vec![String::new()];
    header.extend(cfg.objects.iter().map(|o| o.label.clone()));
    let mut body: Vec<Vec<String>> = Vec::new();
    let each = |f: &dyn Fn(usize, &PaperObject) -> String| -> Vec<String> {
        cfg.objects
            .iter()
            .enumerate()
            .map(|(i, o)| f(i, o))
            .collect()
    };
    let line = |label: String, cells: Vec<String>| {
        let mut r = vec![label];
        r.extend(cells);
        r
    };
    let fixed_names: Vec<String> = {
        let mut names: Vec<String> = Vec::new();
        for o in &cfg.objects {
            for v in &o.views {
                if !names.contains(&v.name) {
                    names.push(v.name.clone());
                }
            }
        }
        names
    };
    let fixed_row = |i: usize, name: &str| rows_of(rows, i).find(|r| r.view == name);
    let seeded = |i: usize| rows_of(rows, i).filter(|r| r.view == "seeded");
    let ok_values = |i: usize, value: &dyn Fn(&Row) -> Option<f64>| -> Vec<f64> {
        seeded(i)
            .filter(|r| r.status == GraspStatus::Ok)
            .filter_map(value)
            .collect()
    };

    type Figure<'a> = (
        &'a str,
        &'a dyn Fn(&PaperObject) -> Option<f64>,
        &'a dyn Fn(&Row) -> Option<f64>,
        i32,
    );
    let figures: Vec<Figure> = match cfg.kind {
        PaperKind::SingleView | PaperKind::VirtualViews => vec![
            ("XOY (rad)", &|o| o.paper_xoy_rad, &|r| r.xoy_rad, 4),
            ("XOZ ΔZ (mm)", &|o| o.paper_xoz_mm, &|r| r.xoz_mm, 4),
        ],
        PaperKind::Timing => vec![(
            "points after filtering",
            &|o| o.paper_points.map(|p| p as f64),
            &|r| Some(r.points as f64),
            6,
        )],
    };
    for (name, paper, ours, digits) in &figures {
        body.push(line(
            format!("{name}, paper"),
            each(&|_, o| {
                paper(o)
                    .map(|v| format!("{v}"))
                    .unwrap_or_else(|| "–".into())
            }),
        ));
        for view in &fixed_names {
            body.push(line(
                format!("{name}, ours at the `{view}` view"),
                each(&|i, _| {
                    if cfg.kind == PaperKind::Timing {
                        // A count exists with or without a grasp.
                        fixed_row(i, view)
                            .and_then(ours)
                            .map(|v| format!("{v:.0}"))
                            .unwrap_or_else(|| "–".into())
                    } else {
                        grasp_cell(fixed_row(i, view), ours, *digits)
                    }
                }),
            ));
        }
        body.push(line(
            format!(
                "{name}, ours over {} seeded views: median [IQR]",
                cfg.seeded_views
            ),
            each(&|i, _| {
                if cfg.kind == PaperKind::Timing {
                    let mut v: Vec<f64> = seeded(i).filter_map(ours).collect();
                    v.sort_by(f64::total_cmp);
                    if v.is_empty() {
                        return "–".into();
                    }
                    format!(
                        "{:.0} [{:.0}–{:.0}] (n = {})",
                        median_sorted(&v),
                        quantile_sorted(&v, 0.25),
                        quantile_sorted(&v, 0.75),
                        v.len()
                    )
                } else {
                    spread_cell(ok_values(i, ours), *digits)
                }
            }),
        ));
    }
    if cfg.kind == PaperKind::Timing {
        body.push(line(
            "voxel edge, step 1 (mm)".into(),
            each(&|_, o| sig(o.planner.filter.voxel.voxel_size_m * 1e3, 3)),
        ));
    }
    body.push(line(
        "seeded views with a grasp".into(),
        each(&|i, _| {
            let n = seeded(i).count();
            let k = seeded(i).filter(|r| r.status == GraspStatus::Ok).count();
            format!("{k}/{n}")
        }),
    ));
    if cfg.physics {
        body.push(line(
            "physics success, every view".into(),
            each(&|i, _| {
                let ran: Vec<&Row> = rows_of(rows, i).filter(|r| r.has_verdict()).collect();
                let cell =
                    success_cell(ran.iter().filter(|r| r.physics_success).count(), ran.len());
                let invalid = rows_of(rows, i)
                    .filter(|r| r.physics_ran() && !r.has_verdict())
                    .count();
                if invalid > 0 {
                    format!("{cell}; {invalid} invalid trials left out")
                } else {
                    cell
                }
            }),
        ));
    }
    body.push(line("route".into(), each(&|_, o| route_cell(cfg, o))));
    out.push_str(&markdown(&header, &body));
    let _ = writeln!(
        out,
        "\nOurs: {} rig, {} depth noise, planner `selection = \"{}\"`, seed {}; \
         fixed views {}; seeded views on {:.2}–{:.2} m, {:.0}–{:.0}° elevation, any azimuth. \
         Medians and quartiles over the seeded views that gave a grasp.",
        match cfg.rig {
            crate::sensor::RigKind::Single => "single eye-in-hand",
            crate::sensor::RigKind::Dual => "head + hand (fused cloud)",
        },
        if cfg.noise { "Nguyen 2012" } else { "no" },
        cfg.selection,
        cfg.seed,
        fixed_names
            .iter()
            .map(|n| format!("`{n}`"))
            .collect::<Vec<_>>()
            .join(", "),
        cfg.viewpoints.min_distance_m,
        cfg.viewpoints.max_distance_m,
        cfg.viewpoints.min_elevation_rad.to_degrees(),
        cfg.viewpoints.max_elevation_rad.to_degrees(),
    );
    if let Some(note) = &cfg.note {
        let _ = writeln!(out, "\n{}", note.trim());
    }
    out
}

/// `timing.md`: wall times (not deterministic, like `timing.csv`): per object the paper's
/// time, ours at the first fixed view (median of the repeats), the median over the seeded
/// views, and the ratio paper / ours.
pub fn timing_md(cfg: &PaperConfig, timing: &[TimingRow]) -> String {
    let mut out = String::new();
    let _ = writeln!(
        out,
        "### {}: planning time (wall clock; this file and timing.csv change between runs)\n",
        cfg.reproduces
    );
    let header: Vec<String> = [
        "object",
        "points (ours, first view)",
        "paper time (s)",
        "ours, first view (ms)",
        "ours, seeded views: median (ms)",
        "paper / ours",
    ]
    .iter()
    .map(|s| s.to_string())
    .collect();
    let mut body = Vec::new();
    for (i, o) in cfg.objects.iter().enumerate() {
        let first = timing
            .iter()
            .find(|t| t.object_index == i && t.view_index == 0);
        let mut seeded: Vec<f64> = timing
            .iter()
            .filter(|t| t.object_index == i && t.view == "seeded")
            .map(|t| t.plan_ms)
            .collect();
        seeded.sort_by(f64::total_cmp);
        let ours = first.map(|t| t.plan_ms);
        body.push(vec![
            o.label.clone(),
            first
                .map(|t| t.points.to_string())
                .unwrap_or_else(|| "–".into()),
            o.paper_time_s
                .map(|v| sig(v, 4))
                .unwrap_or_else(|| "–".into()),
            ours.map(|v| sig(v, 3)).unwrap_or_else(|| "–".into()),
            sig(median_sorted(&seeded), 3),
            match (o.paper_time_s, ours) {
                (Some(p), Some(m)) if m > 0.0 => format!("{:.0}×", p * 1e3 / m),
                _ => "–".into(),
            },
        ]);
    }
    out.push_str(&markdown(&header, &body));
    let repeats = timing.first().map(|t| t.plan_repeats).unwrap_or(0);
    let _ = writeln!(
        out,
        "\nOurs: the object's route in memory (for `virtual_views`: `planner::plan_dual`, step 1 \
         on the head and hand clouds, fusion, PCA and every virtual viewpoint of Sec. V, as the \
         paper's Table IV times its two-camera search), median of {repeats} plans per view, \
         release build, this machine; points are those left after filtering both clouds; the \
         paper's times \
         include its whole pipeline on its hardware (not stated), so the ratio compares \
         different systems, not only the method."
    );
    out
}
