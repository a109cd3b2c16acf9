//! `results/README.md` of `pcagrasp reproduce`: every table and figure inline, the honest
//! comparison with the paper table by table, and the direct answer to the paper's claim
//! (are the final grasps stable in physics, and do small XOY and ΔZ predict it).

use std::fmt::Write as _;

use crate::experiment::stats::{Z_95, spearman, wilson_interval};
use crate::planner::GraspStatus;

use super::config::{PaperConfig, PaperKind, PlotKind};
use super::output::PaperFiles;
use super::rows::Row;
use super::run::{PaperRun, quantile_sorted};
use super::table::success_cell;

/// A figure of a row.
type RowValue = fn(&Row) -> Option<f64>;

/// How many of the paper's values fall inside our seeded interquartile range: (inside,
/// compared).
fn paper_inside_iqr(cfg: &PaperConfig, rows: &[Row]) -> (usize, usize) {
    let (mut inside, mut total) = (0, 0);
    for (i, o) in cfg.objects.iter().enumerate() {
        let figures: [(Option<f64>, RowValue); 2] = [
            (o.paper_xoy_rad, |r| r.xoy_rad),
            (o.paper_xoz_mm, |r| r.xoz_mm),
        ];
        for (paper, ours) in figures {
            let Some(p) = paper else { continue };
            let mut v: Vec<f64> = rows
                .iter()
                .filter(|r| {
                    r.object_index == i && r.view == "seeded" && r.status == GraspStatus::Ok
                })
                .filter_map(ours)
                .collect();
            if v.is_empty() {
                total += 1;
                continue;
            }
            v.sort_by(f64::total_cmp);
            total += 1;
            if p >= quantile_sorted(&v, 0.25) && p <= quantile_sorted(&v, 0.75) {
                inside += 1;
            }
        }
    }
    (inside, total)
}

fn rho_line(name: &str, x: &[f64], y: &[f64]) -> String {
    let s = spearman(x, y);
    match (s.rho, s.p_value) {
        (Some(r), Some(p)) => format!("| {name} | {r:+.3} | {} | {p:.3} |", s.n),
        _ => format!("| {name} | undefined | {} | – |", s.n),
    }
}

/// Why ours differ from the paper's, by kind (the reasons hold whatever the numbers).
fn reasons(cfg: &PaperConfig) -> &'static str {
    match cfg.kind {
        PaperKind::SingleView if cfg.noise => {
            "The paper's numbers are one real-robot trial per object (Xtion Pro Live, Lacquey \
             Fetch gripper, their own objects); ours are simulated scans of our object models \
             (objects/*.toml, YCB meshes or revolutions: same names, not the same objects) with \
             the Nguyen 2012 structured-light noise model, our concave hull (alpha 1 cm, the \
             paper gives no parameter) and 5 mm scanlines, so single values differ by the \
             object and the view; the spread over seeded views says how much one view decides."
        }
        PaperKind::SingleView => {
            "The paper's numbers are one Gazebo view per object of its own models; ours are our \
             object models (same names, not the same shapes or sizes) ray-cast without noise, \
             our concave hull (alpha 1 cm; the paper gives no parameter), 5 mm scanlines and a \
             camera pose the paper does not give (we take 0.6 m, 35° above the table), so a \
             single value can differ by orders of magnitude where the figure is near zero \
             (a symmetric object gives ΔZ ≈ 0 from any view); the seeded views show the spread."
        }
        PaperKind::VirtualViews => {
            "The paper's Table III comes from its virtual-viewpoint search on a head + hand \
             cloud of its Gazebo models; ours is the same search (Sec. V: both clouds filtered, \
             fused, virtual viewpoints every 5° from the hand to the head camera, the smallest \
             ΔZ of the best-XOY candidates) on our object models and our head-camera pose (the \
             paper gives neither), so the comparison is of the figures' size only."
        }
        PaperKind::Timing => {
            "Points: our head + hand clouds after step 1 (each filtered, then fused) of our \
             object models, with a voxel edge per object chosen to bring the count near the \
             paper's (the table gives the edge; the spray bottle's paper view stays far below, \
             its seeded views closer); times: our whole planning on this machine against the paper's whole \
             pipeline on its (unstated) hardware, so the ratio is of two systems."
        }
    }
}

/// `results/README.md` for the runs of `pcagrasp reproduce`, in the given order, with each
/// run's files (their folder is `results/<name>/`).
pub fn reproduce_readme(runs: &[(PaperConfig, PaperRun, PaperFiles)], revision: &str) -> String {
    let mut out = String::new();
    let _ = writeln!(
        out,
        "# Reproduction of Lei, Chen & Wisse 2017 (written by `pcagrasp reproduce`)\n\n\
         Every table and figure of the paper that has numbers, beside ours: `cargo run --release \
         -- reproduce` wrote this file and every folder here (git {revision}). Each folder \
         `NAME/` holds `rows.csv` (one row per object × view × seed), `table.md`, the figure's \
         `NAME.svg` and `curve.csv`, `metadata.json` (git revision, config, seeds, crate \
         versions) and the wall times `timing.csv` and `timing.md`. Every file except the \
         timing files and this README (which quotes `timing.md`) is byte-identical between \
         runs and thread counts. Nothing was tuned to the paper's numbers: the planner runs \
         with `selection = \"paper\"` and the configs in `experiments/` say every setting.\n"
    );

    // The paper's claim, over every executed grasp of the tables (the figures' configs
    // repeat rows of Tables I and III: same object, seed and view).
    let all: Vec<&Row> = runs
        .iter()
        .filter(|(c, _, _)| c.plot == PlotKind::None)
        .flat_map(|(_, r, _)| r.rows.iter())
        .filter(|r| r.has_verdict())
        .collect();
    let planned: Vec<&Row> = all
        .iter()
        .copied()
        .filter(|r| r.status == GraspStatus::Ok)
        .collect();
    let succ = |rows: &[&Row]| rows.iter().filter(|r| r.physics_success).count();
    let _ = writeln!(
        out,
        "## Are the final grasps stable in physics?\n\n\
         The paper reports every final grasp as stable. In rapier3d with the URDF parallel jaw \
         (trial protocol of `sim`: close, lift, hold, shake), over every view of Tables I–III \
         (the figures repeat rows of Tables I and III and are left out here):\n\n\
         | trials | success |\n|---|---|\n| every view with a verdict ({} trials; a no-grasp counts as a failure, an `invalid` trial is left out) | {} |\n\
         | views with a planned grasp ({}) | {} |\n",
        all.len(),
        success_cell(succ(&all), all.len()),
        planned.len(),
        success_cell(succ(&planned), planned.len()),
    );
    let xoy: Vec<f64> = planned
        .iter()
        .map(|r| r.xoy_rad.unwrap_or(f64::NAN))
        .collect();
    let dz: Vec<f64> = planned
        .iter()
        .map(|r| r.xoz_mm.map(f64::abs).unwrap_or(f64::NAN))
        .collect();
    let ok: Vec<f64> = planned
        .iter()
        .map(|r| if r.physics_success { 1.0 } else { 0.0 })
        .collect();
    let rate = wilson_interval(succ(&planned), planned.len(), Z_95);
    let (sx, sz) = (spearman(&xoy, &ok), spearman(&dz, &ok));
    let predicts = |s: &crate::experiment::stats::Spearman| match (s.rho, s.p_value) {
        (Some(r), Some(p)) if r < 0.0 && p < 0.05 => {
            format!("predicts success (ρ = {r:+.3}, p = {p:.3})")
        }
        (Some(r), Some(p)) => {
            format!("does not predict success significantly (ρ = {r:+.3}, p = {p:.3})")
        }
        _ => "cannot be tested (ρ undefined)".into(),
    };
    let _ = writeln!(
        out,
        "**Answer.** {} Of the figures, the XOY angle {} and |ΔZ| {}.\n",
        match rate {
            Some((_, hi)) if hi < 1.0 => format!(
                "Not every final grasp is stable in physics: {} of the planned grasps held \
                 (the 95 % interval excludes 100 %).",
                success_cell(succ(&planned), planned.len())
            ),
            Some(_) =>
                "Every planned grasp held within the interval's reach (it includes 100 %).".into(),
            None => "No grasp was executed.".into(),
        },
        predicts(&sx),
        predicts(&sz),
    );
    let _ = writeln!(
        out,
        "Do small figures predict success? Spearman ρ over the planned grasps (a negative ρ \
         means smaller figure, more success, as the paper implies; p two-sided, t \
         approximation):\n\n| figure vs success | ρ | n | p |\n|---|---|---|---|\n{}\n{}\n",
        rho_line("XOY angle (eq. 5)", &xoy, &ok),
        rho_line("\\|ΔZ\\| (eq. 10)", &dz, &ok),
    );

    for (cfg, run, files) in runs {
        let _ = writeln!(out, "## {}\n", cfg.reproduces);
        if let Some(t) = files.get("table.md") {
            // The table's own heading is one level below this section's.
            out.push_str(
                t.trim_start_matches("### ")
                    .split_once('\n')
                    .map_or(t, |(_, rest)| rest)
                    .trim_start(),
            );
            out.push('\n');
        }
        if cfg.plot != PlotKind::None {
            let _ = writeln!(
                out,
                "![{}]({}/{}.svg)\n",
                cfg.reproduces, cfg.name, cfg.name
            );
        }
        if cfg.kind == PaperKind::Timing
            && let Some(t) = files.get("timing.md")
        {
            out.push_str(&t.replacen("### ", "#### ", 1));
            out.push('\n');
        }
        let _ = writeln!(out, "**Comparison.** {}", reasons(cfg));
        if matches!(cfg.kind, PaperKind::SingleView | PaperKind::VirtualViews) {
            let (inside, total) = paper_inside_iqr(cfg, &run.rows);
            if total > 0 {
                let _ = writeln!(
                    out,
                    "The paper's value lies inside our interquartile range over the seeded views \
                     for {inside} of its {total} figures here."
                );
            }
        }
        if cfg.physics {
            let ran: Vec<&Row> = run.rows.iter().filter(|r| r.has_verdict()).collect();
            let _ = writeln!(
                out,
                "Physics over this table's views: {}.",
                success_cell(succ(&ran), ran.len())
            );
        }
        out.push('\n');
    }
    out
}
