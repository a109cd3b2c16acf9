//! SVG pictures of the two-camera search (paper Sec. V): Fig. 24 (the best grasping area of
//! every virtual viewpoint on the fused cloud) and Fig. 27 (ΔZ against the virtual
//! viewpoint, the minimum marked).
//!
//! Hand-written SVG like [`super::plot`]. Fig. 24 has two panels of the fused cloud: looking
//! down the principal axis (each view's grasp as the segment between its two contact points,
//! coloured by θ, and its viewpoint's direction), and from the hand camera's virtual frame
//! (x across, y = the principal axis up; each view's window as a band of its y range).

use std::fmt::Write as _;

use super::plot::{Svg, header};
use super::virtual_views::DualPlanOutcome;
use crate::geom::{Point3, Vector3};

const PANEL: f64 = 420.0;
const MARGIN: f64 = 40.0;

/// Colour of view `i` of `n`: hue from blue (hand camera) to red (head camera).
fn colour(i: usize, n: usize) -> String {
    let t = if n > 1 {
        i as f64 / (n - 1) as f64
    } else {
        0.0
    };
    format!("hsl({:.0},80%,45%)", 240.0 * (1.0 - t))
}

/// Maps 2-D metres into one square panel whose top-left corner is (`left`, `top`) pixels.
struct Panel {
    lo: [f64; 2],
    scale: f64,
    left: f64,
    top: f64,
    span: [f64; 2],
}

impl Panel {
    fn new(points: impl Iterator<Item = [f64; 2]>, left: f64, top: f64) -> Panel {
        let (mut lo, mut hi) = ([f64::INFINITY; 2], [f64::NEG_INFINITY; 2]);
        for p in points {
            lo = [lo[0].min(p[0]), lo[1].min(p[1])];
            hi = [hi[0].max(p[0]), hi[1].max(p[1])];
        }
        if !(lo[0] <= hi[0] && lo[1] <= hi[1]) {
            (lo, hi) = ([-0.1; 2], [0.1; 2]);
        }
        let size = PANEL - 2.0 * MARGIN;
        let scale = size / (hi[0] - lo[0]).max(hi[1] - lo[1]).max(1e-9);
        Panel {
            lo,
            scale,
            left,
            top,
            span: [hi[0] - lo[0], hi[1] - lo[1]],
        }
    }

    fn px(&self, p: [f64; 2]) -> (f64, f64) {
        let size = PANEL - 2.0 * MARGIN;
        let pad = [
            (size - self.span[0] * self.scale) / 2.0,
            (size - self.span[1] * self.scale) / 2.0,
        ];
        (
            self.left + MARGIN + pad[0] + (p[0] - self.lo[0]) * self.scale,
            self.top + PANEL - MARGIN - pad[1] - (p[1] - self.lo[1]) * self.scale,
        )
    }
}

fn dots(svg: &mut String, panel: &Panel, pts: &[[f64; 2]], fill: &str) {
    let stride = (pts.len() / 6000).max(1);
    let _ = write!(svg, r#"<g fill="{fill}">"#);
    for p in pts.iter().step_by(stride) {
        let (x, y) = panel.px(*p);
        let _ = write!(svg, r#"<circle cx="{x:.1}" cy="{y:.1}" r="1"/>"#);
    }
    svg.push_str("</g>\n");
}

/// Fig. 24: the best grasping area g_i of every virtual viewpoint on the fused cloud.
pub fn fig24_svg(out: &DualPlanOutcome) -> String {
    let mut svg = String::new();
    let w = 2.0 * PANEL;
    let h = PANEL + 60.0;
    header(
        &mut svg,
        &format!(
            "Fig. 24: best XOY grasping area of each of {} virtual viewpoints ({} fused points)",
            out.views.len(),
            out.fused_in_world.len()
        ),
        w,
        h,
    );
    let (Some(y), Some(pca)) = (out.axis_in_world, out.pca.as_ref()) else {
        let _ = write!(
            svg,
            r#"<text x="20" y="60">no principal axis: {:?}</text></svg>"#,
            out.grasp.failure
        );
        return svg;
    };
    let c = pca.centroid;
    // A basis across the axis: u toward the hand camera, v = y × u.
    let to_hand = out.hand_camera_in_world - c;
    let mut u = to_hand - y * to_hand.dot(&y);
    if u.norm() < 1e-12 {
        u = y.cross(&Vector3::x());
    }
    let u = u.normalize();
    let v = y.cross(&u);
    let down_axis = |p: &Point3| {
        let d = p - c;
        [d.dot(&u), d.dot(&v)]
    };
    // Panel 1: down the principal axis (u right, v up).
    let cloud_top: Vec<[f64; 2]> = out.fused_in_world.iter().map(down_axis).collect();
    let p1 = Panel::new(cloud_top.iter().copied(), 0.0, 40.0);
    let head_top: Vec<[f64; 2]> = cloud_top[..out.num_head_points].to_vec();
    let hand_top: Vec<[f64; 2]> = cloud_top[out.num_head_points..].to_vec();
    dots(&mut svg, &p1, &head_top, "#9ad09a");
    dots(&mut svg, &p1, &hand_top, "#9ab4e0");
    let n = out.views.len();
    let reach = 0.5 * p1.span[0].max(p1.span[1]).max(0.02);
    for (i, view) in out.views.iter().enumerate() {
        let col = colour(i, n);
        // The viewpoint's direction, drawn as a tick at the panel's edge.
        let d = down_axis(&view.viewpoint.camera_in_world);
        let norm = (d[0] * d[0] + d[1] * d[1]).sqrt().max(1e-12);
        let tip = [d[0] / norm * reach * 1.05, d[1] / norm * reach * 1.05];
        let (tx, ty) = p1.px(tip);
        let _ = write!(
            svg,
            r#"<circle cx="{tx:.1}" cy="{ty:.1}" r="2.5" fill="{col}"/>"#
        );
        if let Some([l, r]) = view.contacts_in_world() {
            let (x1, y1) = p1.px(down_axis(&l));
            let (x2, y2) = p1.px(down_axis(&r));
            let width = if Some(i) == out.chosen_view { 3.5 } else { 1.2 };
            let _ = write!(
                svg,
                r#"<line x1="{x1:.1}" y1="{y1:.1}" x2="{x2:.1}" y2="{y2:.1}" stroke="{col}" stroke-width="{width}"/>"#
            );
        }
    }
    let _ = write!(
        svg,
        r#"<text x="{}" y="{}" text-anchor="middle">down the principal axis: head (green) and hand (blue) points; contacts of each view's g_i</text>"#,
        PANEL / 2.0,
        PANEL + 45.0
    );
    // Panel 2: the hand view's frame (x across, y along the axis).
    if let Some(frame) = out.views.first().and_then(|v| v.frame) {
        let side = |p: &Point3| {
            let q = frame.to_object(p);
            [q.x, q.y]
        };
        let cloud_side: Vec<[f64; 2]> = out.fused_in_world.iter().map(side).collect();
        let p2 = Panel::new(cloud_side.iter().copied(), PANEL, 40.0);
        dots(&mut svg, &p2, &cloud_side, "#b0b0b0");
        for (i, view) in out.views.iter().enumerate() {
            let Some(cand) = view.candidate.as_ref() else {
                continue;
            };
            let col = colour(i, n);
            let (xa, ya) = p2.px([-p2.span[0], cand.y_range[1]]);
            let (xb, yb) = p2.px([p2.span[0], cand.y_range[0]]);
            let _ = write!(
                svg,
                r#"<rect x="{:.1}" y="{ya:.1}" width="{:.1}" height="{:.1}" fill="{col}" fill-opacity="0.12" stroke="{col}" stroke-width="{}"/>"#,
                xa.max(PANEL + MARGIN),
                (xb - xa).min(PANEL - 2.0 * MARGIN),
                (yb - ya).max(1.0),
                if Some(i) == out.chosen_view { 2.0 } else { 0.5 }
            );
        }
        let _ = write!(
            svg,
            r#"<text x="{}" y="{}" text-anchor="middle">hand view frame (x across, y = principal axis up): each g_i's window</text>"#,
            1.5 * PANEL,
            PANEL + 45.0
        );
    }
    svg.push_str("</svg>\n");
    svg
}

/// Fig. 27: ΔZ of every view's g_i against the virtual viewpoint θ_i, the minimum marked.
pub fn fig27_svg(out: &DualPlanOutcome) -> String {
    let (w, h) = (640.0, 400.0);
    let (l, r, t, b) = (70.0, 20.0, 40.0, 50.0);
    let mut svg = String::new();
    header(
        &mut svg,
        "Fig. 27: XOZ force balance ΔZ of each view's best XOY grasp",
        w,
        h,
    );
    let pts: Vec<(f64, f64, bool)> = out
        .views
        .iter()
        .filter_map(|v| {
            let c = v.candidate.as_ref()?;
            c.xoz_dz.is_finite().then_some((
                v.viewpoint.theta_rad.to_degrees(),
                c.xoz_dz * 1e3,
                v.failure.is_none() || v.failure == Some(super::FailureReason::UnbalancedXoz),
            ))
        })
        .collect();
    let (t0, t1) = out
        .views
        .iter()
        .map(|v| v.viewpoint.theta_rad.to_degrees())
        .fold((0.0f64, 0.0f64), |(a, b), x| (a.min(x), b.max(x)));
    let t1 = if t1 - t0 < 1e-9 { t0 + 1.0 } else { t1 };
    let zmax = pts.iter().map(|p| p.1).fold(0.0f64, f64::max).max(1e-3) * 1.1;
    let px = |theta: f64, dz: f64| {
        (
            l + (theta - t0) / (t1 - t0) * (w - l - r),
            h - b - dz / zmax * (h - t - b),
        )
    };
    let _ = write!(
        svg,
        r#"<line x1="{l}" y1="{}" x2="{}" y2="{}" stroke="black"/><line x1="{l}" y1="{t}" x2="{l}" y2="{}" stroke="black"/>"#,
        h - b,
        w - r,
        h - b,
        h - b
    );
    for k in 0..=4 {
        let theta = t0 + (t1 - t0) * k as f64 / 4.0;
        let (x, _) = px(theta, 0.0);
        let _ = write!(
            svg,
            r#"<text x="{x:.1}" y="{}" text-anchor="middle">{theta:.0}°</text>"#,
            h - b + 16.0
        );
        let dz = zmax * k as f64 / 4.0;
        let (_, y) = px(t0, dz);
        let _ = write!(
            svg,
            r#"<text x="{}" y="{y:.1}" text-anchor="end">{dz:.2}</text>"#,
            l - 6.0
        );
    }
    let _ = write!(
        svg,
        r#"<text x="{}" y="{}" text-anchor="middle">virtual viewpoint θ from the hand camera, degrees</text><text x="16" y="{}" transform="rotate(-90 16 {})" text-anchor="middle">ΔZ, mm</text>"#,
        (l + w - r) / 2.0,
        h - 12.0,
        h / 2.0,
        h / 2.0
    );
    let line: Vec<String> = pts
        .iter()
        .map(|&(theta, dz, _)| {
            let (x, y) = px(theta, dz);
            format!("{x:.1},{y:.1}")
        })
        .collect();
    let _ = write!(
        svg,
        r##"<polyline points="{}" fill="none" stroke="#1f4fd8" stroke-width="1.5"/>"##,
        line.join(" ")
    );
    for &(theta, dz, in_g) in &pts {
        let (x, y) = px(theta, dz);
        let fill = if in_g { "#1f4fd8" } else { "#bbbbbb" };
        let _ = write!(
            svg,
            r#"<circle cx="{x:.1}" cy="{y:.1}" r="3" fill="{fill}"/>"#
        );
    }
    if let Some(i) = out.chosen_view {
        let v = &out.views[i];
        if let Some(c) = v.candidate.as_ref() {
            let (x, y) = px(v.viewpoint.theta_rad.to_degrees(), c.xoz_dz * 1e3);
            let _ = write!(
                svg,
                r##"<circle cx="{x:.1}" cy="{y:.1}" r="7" fill="none" stroke="#d62728" stroke-width="2"/><text x="{x:.1}" y="{:.1}" text-anchor="middle" fill="#d62728">min ΔZ {:.2} mm at θ = {:.1}°</text>"##,
                y - 12.0,
                c.xoz_dz * 1e3,
                v.viewpoint.theta_rad.to_degrees()
            );
        }
    }
    svg.push_str("</svg>\n");
    svg
}

/// Both pictures: `fig24_virtual_views.svg` and `fig27_dz.svg`.
pub fn dual_svgs(out: &DualPlanOutcome) -> Vec<Svg> {
    vec![
        Svg {
            file_name: "fig24_virtual_views.svg",
            text: fig24_svg(out),
        },
        Svg {
            file_name: "fig27_dz.svg",
            text: fig27_svg(out),
        },
    ]
}
