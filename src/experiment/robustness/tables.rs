//! The robustness sweep's result tables: success rate per change (`robustness_summary.csv`),
//! correlations of the paper's figures with robustness, and the SVG plot.

use super::*;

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
