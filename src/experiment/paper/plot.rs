//! SVG line plots of Fig. 6 (XOY force balance against the candidate search index) and
//! Fig. 27 (ΔZ against the virtual viewpoint θ_i): ours at the paper view as a bold line,
//! the seeded views as thin grey lines, our minimum and the paper's marked by vertical
//! lines. Deterministic text (fixed decimals), a pure function of the config and the curve.

use std::fmt::Write as _;

use super::config::{PaperConfig, PlotKind};
use super::rows::CurvePoint;

/// One plotted line.
#[derive(Debug, Clone, PartialEq)]
pub struct Series {
    /// Legend text (only for `bold` series).
    pub name: String,
    /// (x, y) points in order.
    pub points: Vec<(f64, f64)>,
    /// Bold and coloured (ours at the paper view) or thin grey (a seeded view).
    pub bold: bool,
}

/// A vertical marker line at `x`.
#[derive(Debug, Clone, PartialEq)]
pub struct Marker {
    /// Where, in data units.
    pub x: f64,
    /// Its label.
    pub label: String,
    /// Colour (SVG).
    pub colour: &'static str,
}

/// Escapes text for SVG.
fn esc(s: &str) -> String {
    s.replace('&', "&amp;")
        .replace('<', "&lt;")
        .replace('>', "&gt;")
}

/// A line plot as an SVG document (640 × 400). `empty_note` is drawn when no series has a
/// point.
pub fn line_plot(
    title: &str,
    x_label: &str,
    y_label: &str,
    series: &[Series],
    markers: &[Marker],
    empty_note: &str,
) -> String {
    let (w, h) = (640.0, 400.0);
    let (left, right, top, bottom) = (70.0, 20.0, 40.0, 50.0);
    let mut svg = String::new();
    let _ = writeln!(
        svg,
        r#"<svg xmlns="http://www.w3.org/2000/svg" width="{w}" height="{h}" viewBox="0 0 {w} {h}" font-family="sans-serif" font-size="12">"#
    );
    let _ = writeln!(svg, r#"<rect width="{w}" height="{h}" fill="white"/>"#);
    let _ = writeln!(
        svg,
        r#"<text x="{}" y="20" text-anchor="middle" font-size="14">{}</text>"#,
        w / 2.0,
        esc(title)
    );
    let all: Vec<(f64, f64)> = series
        .iter()
        .flat_map(|s| s.points.iter().copied())
        .filter(|(x, y)| x.is_finite() && y.is_finite())
        .collect();
    if all.is_empty() {
        let _ = writeln!(
            svg,
            r#"<text x="{}" y="{}" text-anchor="middle" fill="darkred">{}</text>"#,
            w / 2.0,
            h / 2.0,
            esc(empty_note)
        );
        svg.push_str("</svg>\n");
        return svg;
    }
    let xs = all.iter().map(|p| p.0).chain(markers.iter().map(|m| m.x));
    let (mut x0, mut x1) = xs.fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), x| {
        (a.min(x), b.max(x))
    });
    let (mut y0, mut y1) = all
        .iter()
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), p| {
            (a.min(p.1), b.max(p.1))
        });
    y0 = y0.min(0.0);
    if x1 <= x0 {
        x0 -= 1.0;
        x1 += 1.0;
    }
    if y1 <= y0 {
        y1 = y0 + 1.0;
    }
    y1 += 0.05 * (y1 - y0);
    let (pw, ph) = (w - left - right, h - top - bottom);
    let px = |x: f64| left + (x - x0) / (x1 - x0) * pw;
    let py = |y: f64| top + ph - (y - y0) / (y1 - y0) * ph;
    // Axes and ticks.
    let _ = writeln!(
        svg,
        r#"<path d="M{left:.1},{top:.1} V{:.1} H{:.1}" fill="none" stroke="black"/>"#,
        top + ph,
        left + pw
    );
    for k in 0..=5 {
        let f = k as f64 / 5.0;
        let mut xv = x0 + f * (x1 - x0);
        if x1 - x0 >= 5.0 {
            // Whole indices on a wide axis, each label at its own position.
            xv = xv.round();
        }
        let yv = y0 + f * (y1 - y0);
        let _ = writeln!(
            svg,
            r#"<text x="{:.1}" y="{:.1}" text-anchor="middle">{}</text>"#,
            px(xv),
            top + ph + 16.0,
            super::table::sig(xv, 3)
        );
        let _ = writeln!(
            svg,
            r#"<text x="{:.1}" y="{:.1}" text-anchor="end">{}</text>"#,
            left - 6.0,
            py(yv) + 4.0,
            super::table::sig(yv, 3)
        );
    }
    let _ = writeln!(
        svg,
        r#"<text x="{:.1}" y="{:.1}" text-anchor="middle">{}</text>"#,
        left + pw / 2.0,
        h - 12.0,
        esc(x_label)
    );
    let _ = writeln!(
        svg,
        r#"<text x="16" y="{:.1}" text-anchor="middle" transform="rotate(-90 16 {:.1})">{}</text>"#,
        top + ph / 2.0,
        top + ph / 2.0,
        esc(y_label)
    );
    // Thin series first, bold on top.
    let mut legend_y = top + 14.0;
    for s in series
        .iter()
        .filter(|s| !s.bold)
        .chain(series.iter().filter(|s| s.bold))
    {
        let pts: Vec<String> = s
            .points
            .iter()
            .filter(|(x, y)| x.is_finite() && y.is_finite())
            .map(|&(x, y)| format!("{:.1},{:.1}", px(x), py(y)))
            .collect();
        if pts.is_empty() {
            continue;
        }
        let (stroke, width) = if s.bold {
            ("#1f77b4", 2.0)
        } else {
            ("#bbbbbb", 1.0)
        };
        let _ = writeln!(
            svg,
            r#"<polyline points="{}" fill="none" stroke="{stroke}" stroke-width="{width}"/>"#,
            pts.join(" ")
        );
        if s.bold {
            let _ = writeln!(
                svg,
                r#"<text x="{:.1}" y="{legend_y:.1}" text-anchor="end" fill="{stroke}">{}</text>"#,
                left + pw - 4.0,
                esc(&s.name)
            );
            legend_y += 16.0;
        }
    }
    for m in markers {
        let x = px(m.x);
        let _ = writeln!(
            svg,
            r#"<line x1="{x:.1}" y1="{top:.1}" x2="{x:.1}" y2="{:.1}" stroke="{}" stroke-dasharray="5,4"/>"#,
            top + ph,
            m.colour
        );
        let _ = writeln!(
            svg,
            r#"<text x="{:.1}" y="{legend_y:.1}" text-anchor="end" fill="{}">{}</text>"#,
            left + pw - 4.0,
            m.colour,
            esc(&m.label)
        );
        legend_y += 16.0;
    }
    svg.push_str("</svg>\n");
    svg
}

/// Which figure of a curve point a plot draws.
type CurveValue = fn(&CurvePoint) -> Option<f64>;

/// The figure of a run (`None` when the config draws none): its file name and SVG text.
/// Plots the first object's series.
pub fn figure_svg(cfg: &PaperConfig, curve: &[CurvePoint]) -> Option<(String, String)> {
    let (x_label, y_label, value): (&str, &str, CurveValue) = match cfg.plot {
        PlotKind::None => return None,
        PlotKind::XoyVsCandidate => (
            "search index (ours: 0 = lowest window, ascending along the principal axis)",
            "XOY force balance, eq. (5) (rad)",
            |c| c.xoy_rad,
        ),
        PlotKind::DzVsVirtualView => (
            "virtual viewpoint i of θ_i (0 = hand camera)",
            "XOZ ΔZ, eq. (10) (mm)",
            |c| c.xoz_mm,
        ),
    };
    let object = cfg.objects.first()?;
    let mine: Vec<&CurvePoint> = curve.iter().filter(|c| c.object_index == 0).collect();
    let mut views: Vec<(usize, String)> = mine
        .iter()
        .map(|c| (c.view_index, c.view.clone()))
        .collect();
    views.dedup();
    let series: Vec<Series> = views
        .iter()
        .map(|(v, name)| Series {
            name: format!("ours, {name} view"),
            points: mine
                .iter()
                .filter(|c| c.view_index == *v)
                .filter_map(|c| value(c).map(|y| (c.index as f64, y)))
                .collect(),
            bold: *v == 0,
        })
        .collect();
    let mut markers = Vec::new();
    if let Some(first) = series.iter().find(|s| s.bold)
        && let Some(&(x, y)) = first
            .points
            .iter()
            .min_by(|a, b| a.1.total_cmp(&b.1).then(a.0.total_cmp(&b.0)))
    {
        markers.push(Marker {
            x,
            label: format!("our minimum: index {x:.0} ({})", super::table::sig(y, 3)),
            colour: "#1f77b4",
        });
    }
    if let Some(i) = object.paper_min_index {
        markers.push(Marker {
            x: i as f64,
            label: format!("paper's minimum: index {i}"),
            colour: "#d62728",
        });
    }
    let title = format!(
        "{} ({}): ours, {} seeded views in grey",
        cfg.reproduces, object.label, cfg.seeded_views
    );
    let svg = line_plot(
        &title,
        x_label,
        y_label,
        &series,
        &markers,
        "no data: the planner gave no per-viewpoint figures (no view planned)",
    );
    Some((format!("{}.svg", cfg.name), svg))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn plot_marks_minima_and_is_deterministic() {
        let s = vec![Series {
            name: "ours".into(),
            points: vec![(0.0, 0.3), (1.0, 0.1), (2.0, 0.2)],
            bold: true,
        }];
        let m = vec![Marker {
            x: 1.0,
            label: "min".into(),
            colour: "red",
        }];
        let a = line_plot("t", "x", "y", &s, &m, "none");
        assert_eq!(a, line_plot("t", "x", "y", &s, &m, "none"));
        assert!(a.contains("<polyline"));
        assert_eq!(a.matches("stroke-dasharray").count(), 1);
        assert!(a.starts_with("<svg") && a.ends_with("</svg>\n"));
        let empty = line_plot("t", "x", "y", &[], &m, "nothing here");
        assert!(empty.contains("nothing here") && !empty.contains("<polyline"));
    }
}
