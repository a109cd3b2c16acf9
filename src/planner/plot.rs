//! SVG pictures of a plan, like the paper's Figure 2 (e)–(i) and Figure 6.
//!
//! Hand-written SVG (a few `<circle>`, `<line>` and `<polyline>` elements): it
//! is tiny and needs no font or backend crate. All pictures are of the
//! object frame's XOY plane, x to the right and y (the principal axis) up,
//! metres; the last one plots the XOY angle against the candidate index.

use std::fmt::Write as _;

use super::grasp::Grasp;
use super::trace::{PlanOutcome, PlanTrace};
use crate::cloud::filter::FilterOutput;
use crate::geom::{Isometry3, Point3};

const W: f64 = 480.0;
const H: f64 = 640.0;
const M: f64 = 40.0;

/// Maps object-frame XOY metres to SVG pixels, same scale on both axes.
struct Frame {
    x0: f64,
    y0: f64,
    scale: f64,
}

impl Frame {
    fn new(trace: &PlanTrace) -> Frame {
        let (mut lo, mut hi) = ([f64::INFINITY; 2], [f64::NEG_INFINITY; 2]);
        for p in &trace.points_in_object {
            lo = [lo[0].min(p.x), lo[1].min(p.y)];
            hi = [hi[0].max(p.x), hi[1].max(p.y)];
        }
        if !(lo[0] <= hi[0] && lo[1] <= hi[1]) {
            lo = [-0.1, -0.1];
            hi = [0.1, 0.1];
        }
        let span = ((hi[0] - lo[0]) / (W - 2.0 * M))
            .max((hi[1] - lo[1]) / (H - 2.0 * M))
            .max(1e-12);
        let scale = 1.0 / span;
        // Centre the drawing.
        let x0 = lo[0] - ((W - 2.0 * M) / scale - (hi[0] - lo[0])) / 2.0;
        let y0 = lo[1] - ((H - 2.0 * M) / scale - (hi[1] - lo[1])) / 2.0;
        Frame { x0, y0, scale }
    }
    fn px(&self, x: f64, y: f64) -> (f64, f64) {
        (
            M + (x - self.x0) * self.scale,
            H - M - (y - self.y0) * self.scale,
        )
    }
}

/// Opens an SVG of `w` × `h` px on white with `title` (escaped) centred on top.
pub(super) fn header(svg: &mut String, title: &str, w: f64, h: f64) {
    let _ = write!(
        svg,
        r#"<svg xmlns="http://www.w3.org/2000/svg" width="{w}" height="{h}" viewBox="0 0 {w} {h}" font-family="sans-serif" font-size="12">
<rect width="100%" height="100%" fill="white"/>
<text x="{}" y="20" text-anchor="middle" font-size="13">{}</text>
"#,
        w / 2.0,
        escape(title)
    );
}

fn escape(s: &str) -> String {
    s.replace('&', "&amp;")
        .replace('<', "&lt;")
        .replace('>', "&gt;")
}

fn scale_bar(svg: &mut String, f: &Frame) {
    // A 1 cm bar bottom-left, so sizes read off the picture.
    let len = 0.01 * f.scale;
    let _ = write!(
        svg,
        r#"<line x1="{M}" y1="{y}" x2="{x2}" y2="{y}" stroke="black" stroke-width="2"/><text x="{M}" y="{ty}">1 cm  (object frame: x right, y = principal axis up)</text>"#,
        y = H - 12.0,
        x2 = M + len,
        ty = H - 18.0
    );
}

fn points(svg: &mut String, f: &Frame, trace: &PlanTrace, colour: &str, r: f64) {
    // At most ~8000 dots: a stride keeps files small for dense clouds.
    let stride = (trace.points_in_object.len() / 8000).max(1);
    svg.push_str(&format!(r#"<g fill="{colour}">"#));
    for p in trace.points_in_object.iter().step_by(stride) {
        let (x, y) = f.px(p.x, p.y);
        let _ = write!(svg, r#"<circle cx="{x:.1}" cy="{y:.1}" r="{r}"/>"#);
    }
    svg.push_str("</g>\n");
}

fn hull(svg: &mut String, f: &Frame, trace: &PlanTrace, colour: &str) {
    svg.push_str(&format!(r#"<g stroke="{colour}" stroke-width="1.2">"#));
    for [a, b] in &trace.hull.edges {
        let (x1, y1) = f.px(a[0], a[1]);
        let (x2, y2) = f.px(b[0], b[1]);
        let _ = write!(
            svg,
            r#"<line x1="{x1:.1}" y1="{y1:.1}" x2="{x2:.1}" y2="{y2:.1}"/>"#
        );
    }
    svg.push_str("</g>\n");
}

fn crossings(svg: &mut String, f: &Frame, trace: &PlanTrace, graspable_only: bool) {
    for s in &trace.zone.scanlines {
        if graspable_only && !s.graspable {
            continue;
        }
        let colour = if s.graspable { "#1f4fd8" } else { "#d62728" };
        for x in [s.left, s.right] {
            let (px, py) = f.px(x, s.y);
            let _ = write!(
                svg,
                r#"<circle cx="{px:.1}" cy="{py:.1}" r="2.5" fill="{colour}"/>"#
            );
        }
    }
    svg.push('\n');
}

/// One picture: the file name it is meant for and its SVG text. The caller
/// writes it (e.g. with [`crate::files::write_atomic`]).
#[derive(Debug, Clone, PartialEq)]
pub struct Svg {
    /// File name, without a folder (`1_projected.svg`, ...).
    pub file_name: &'static str,
    /// The whole SVG document.
    pub text: String,
}

/// Closes `svg` and adds it to `out` under `file_name`.
fn finish(file_name: &'static str, mut svg: String, out: &mut Vec<Svg>) {
    svg.push_str("</svg>\n");
    out.push(Svg {
        file_name,
        text: svg,
    });
}

/// The pictures of `trace`, in this order:
/// `1_projected.svg` (Fig. 2 e), `2_concave_hull.svg` (f),
/// `3_crossings.svg` (g: leftmost/rightmost crossings, blue graspable, red
/// too wide), `4_graspable_zone.svg` (h), `5_grasp.svg` (i: chosen window,
/// fitted side lines, contact points) and `6_xoy_balance.svg` (Fig. 6: XOY
/// angle against the search index, with the limit).
pub fn trace_svgs(trace: &PlanTrace) -> Vec<Svg> {
    let f = Frame::new(trace);
    let mut out = Vec::new();
    let failure = trace
        .failure
        .map(|r| format!(" — no grasp: {r:?}"))
        .unwrap_or_default();

    let mut svg = String::new();
    header(
        &mut svg,
        &format!(
            "(e) projected cloud, {} points",
            trace.points_in_object.len()
        ),
        W,
        H,
    );
    points(&mut svg, &f, trace, "#444", 1.0);
    scale_bar(&mut svg, &f);
    finish("1_projected.svg", svg, &mut out);

    let mut svg = String::new();
    header(
        &mut svg,
        &format!(
            "(f) concave hull: {} edges, {} loop(s)",
            trace.hull.edges.len(),
            trace.hull.num_loops
        ),
        W,
        H,
    );
    points(&mut svg, &f, trace, "#bbb", 1.0);
    hull(&mut svg, &f, trace, "#d62728");
    scale_bar(&mut svg, &f);
    finish("2_concave_hull.svg", svg, &mut out);

    let mut svg = String::new();
    header(
        &mut svg,
        &format!("(g) crossings of {} scanlines", trace.zone.scanlines.len()),
        W,
        H,
    );
    hull(&mut svg, &f, trace, "#ccc");
    crossings(&mut svg, &f, trace, false);
    scale_bar(&mut svg, &f);
    finish("3_crossings.svg", svg, &mut out);

    let mut svg = String::new();
    header(
        &mut svg,
        &format!(
            "(h) graspable zone: {} scanlines{failure}",
            trace.zone.num_graspable()
        ),
        W,
        H,
    );
    points(&mut svg, &f, trace, "#ddd", 1.0);
    crossings(&mut svg, &f, trace, true);
    scale_bar(&mut svg, &f);
    finish("4_graspable_zone.svg", svg, &mut out);

    let mut svg = String::new();
    let title = match trace.chosen.and_then(|i| trace.candidates.get(i)) {
        Some(c) => format!(
            "(i) grasp #{}: angle {:.4} rad, ΔZ {:.2} mm, width {:.1} mm",
            c.index,
            c.xoy_angle,
            c.xoz_dz * 1e3,
            c.width * 1e3
        ),
        None => format!("(i) no grasp{failure}"),
    };
    header(&mut svg, &title, W, H);
    points(&mut svg, &f, trace, "#ccc", 1.0);
    hull(&mut svg, &f, trace, "#999");
    if let Some(c) = trace.chosen.and_then(|i| trace.candidates.get(i)) {
        let [y_lo, y_hi] = c.y_range;
        let (x1, y1) = f.px(c.centre_x - c.width / 2.0, y_hi);
        let (x2, y2) = f.px(c.centre_x + c.width / 2.0, y_lo);
        let _ = write!(
            svg,
            r##"<rect x="{x1:.1}" y="{y1:.1}" width="{:.1}" height="{:.1}" fill="#2ca02c" fill-opacity="0.25" stroke="#2ca02c"/>"##,
            x2 - x1,
            y2 - y1
        );
        for line in [c.left_line, c.right_line] {
            let (ax, ay) = f.px(line.x_at(y_lo), y_lo);
            let (bx, by) = f.px(line.x_at(y_hi), y_hi);
            let _ = write!(
                svg,
                r#"<line x1="{ax:.1}" y1="{ay:.1}" x2="{bx:.1}" y2="{by:.1}" stroke="red" stroke-width="2"/>"#
            );
        }
        let band = trace.contact_band_m;
        let slots = c.first_slot..c.first_slot + c.num_scanlines;
        for p in &trace.points_in_object {
            if let Some(slot) = trace.zone.slot_of_y(p.y).filter(|s| slots.contains(s)) {
                let s = &trace.zone.scanlines[slot];
                let colour = if (p.x - s.left).abs() <= band {
                    "#2ca02c"
                } else if (p.x - s.right).abs() <= band {
                    "#9467bd"
                } else {
                    continue;
                };
                let (x, y) = f.px(p.x, p.y);
                let _ = write!(
                    svg,
                    r#"<circle cx="{x:.1}" cy="{y:.1}" r="1.5" fill="{colour}"/>"#
                );
            }
        }
        let (cx, cy) = f.px(c.centre_x, c.centre_y());
        let _ = write!(
            svg,
            r#"<circle cx="{cx:.1}" cy="{cy:.1}" r="4" fill="black"/>"#
        );
    }
    scale_bar(&mut svg, &f);
    finish("5_grasp.svg", svg, &mut out);

    finish("6_xoy_balance.svg", balance_chart(trace), &mut out);
    out
}

/// Figure 6: XOY angle of every candidate against its search index.
fn balance_chart(trace: &PlanTrace) -> String {
    let (w, h, m) = (640.0, 360.0, 50.0);
    let mut svg = String::new();
    header(
        &mut svg,
        "XOY force balance: angle between side lines vs search index",
        w,
        h,
    );
    let n = trace.candidates.len();
    let limit = trace.limits[0];
    let max = trace
        .candidates
        .iter()
        .map(|c| c.xoy_angle)
        .fold(limit, f64::max)
        .max(1e-6)
        * 1.05;
    let px = |i: f64| m + i / (n.max(2) - 1) as f64 * (w - 2.0 * m);
    let py = |a: f64| h - m - a / max * (h - 2.0 * m);
    let _ = write!(
        svg,
        r#"<line x1="{m}" y1="{b}" x2="{r}" y2="{b}" stroke="black"/><line x1="{m}" y1="{m}" x2="{m}" y2="{b}" stroke="black"/>
<text x="{tx}" y="{ty}" text-anchor="middle">search index (0 = lowest window)</text>
<text x="{m}" y="{m2}">{max:.3} rad</text><text x="{m}" y="{b2}">0</text>
"#,
        b = h - m,
        r = w - m,
        tx = w / 2.0,
        ty = h - 15.0,
        m2 = m - 5.0,
        b2 = h - m + 15.0
    );
    let ly = py(limit);
    let _ = write!(
        svg,
        r##"<line x1="{m}" y1="{ly:.1}" x2="{r}" y2="{ly:.1}" stroke="#d62728" stroke-dasharray="6 4"/><text x="{r}" y="{t:.1}" text-anchor="end" fill="#d62728">limit {limit:.3} rad</text>"##,
        r = w - m,
        t = ly - 4.0
    );
    if n == 0 {
        let _ = write!(
            svg,
            r#"<text x="{}" y="{}" text-anchor="middle">no candidate window{}</text>"#,
            w / 2.0,
            h / 2.0,
            trace
                .failure
                .map(|r| format!(": {r:?}"))
                .unwrap_or_default()
        );
        return svg;
    }
    let pts: Vec<String> = trace
        .candidates
        .iter()
        .map(|c| format!("{:.1},{:.1}", px(c.index as f64), py(c.xoy_angle)))
        .collect();
    let _ = write!(
        svg,
        r##"<polyline points="{}" fill="none" stroke="#1f4fd8" stroke-width="1.5"/>"##,
        pts.join(" ")
    );
    for c in &trace.candidates {
        let fill = if c.xoz_dz < trace.limits[1] {
            "#1f4fd8"
        } else {
            "#aaa"
        };
        let _ = write!(
            svg,
            r#"<circle cx="{:.1}" cy="{:.1}" r="2.5" fill="{fill}"/>"#,
            px(c.index as f64),
            py(c.xoy_angle)
        );
    }
    if let Some(c) = trace.chosen.and_then(|i| trace.candidates.get(i)) {
        let (x, y) = (px(c.index as f64), py(c.xoy_angle));
        let _ = write!(
            svg,
            r#"<circle cx="{x:.1}" cy="{y:.1}" r="6" fill="none" stroke="black" stroke-width="2"/><text x="{x:.1}" y="{:.1}" text-anchor="middle">best: {}</text>"#,
            y - 10.0,
            c.index
        );
    }
    svg
}

/// Every picture of a [`plan`](super::plan) run: `0_scene.svg` (step 1: what
/// was left after the table removal, as the camera saw it, each Euclidean
/// cluster in its own colour, the chosen object outlined and the grasp
/// marked) when the run filtered a scene, then those of [`trace_svgs`].
pub fn plan_svgs(outcome: &PlanOutcome, world_from_camera: &Isometry3) -> Vec<Svg> {
    let mut out = Vec::new();
    if let Some(filter) = &outcome.filter {
        let svg = scene_svg(filter, &outcome.grasp, world_from_camera);
        finish("0_scene.svg", svg, &mut out);
    }
    out.extend(trace_svgs(&outcome.trace));
    out
}

/// The step 1 picture: points after the table removal, projected like the
/// camera image (x right, y down), coloured by cluster.
fn scene_svg(filter: &FilterOutput, grasp: &Grasp, world_from_camera: &Isometry3) -> String {
    const PALETTE: [&str; 6] = [
        "#1f77b4", "#2ca02c", "#9467bd", "#8c564b", "#e377c2", "#17becf",
    ];
    let camera_from_world = world_from_camera.inverse();
    let project = |p: &Point3| {
        let q = camera_from_world * p;
        (q.z > 1e-6).then(|| (q.x / q.z, q.y / q.z))
    };
    let mut label = vec![None; filter.remaining.len()];
    for (c, cluster) in filter.clusters.iter().enumerate() {
        for &i in &cluster.indices {
            if let Some(slot) = label.get_mut(i) {
                *slot = Some(c);
            }
        }
    }
    let projected: Vec<Option<(f64, f64)>> = filter.remaining.iter().map(project).collect();
    let (mut lo, mut hi) = ([f64::INFINITY; 2], [f64::NEG_INFINITY; 2]);
    for (u, v) in projected.iter().flatten() {
        lo = [lo[0].min(*u), lo[1].min(*v)];
        hi = [hi[0].max(*u), hi[1].max(*v)];
    }
    if !(lo[0] < hi[0] && lo[1] < hi[1]) {
        lo = [-0.5, -0.5];
        hi = [0.5, 0.5];
    }
    let (w, h) = (640.0, 520.0);
    let scale = ((w - 2.0 * M) / (hi[0] - lo[0])).min((h - 2.0 * M - 20.0) / (hi[1] - lo[1]));
    let px = |(u, v): (f64, f64)| (M + (u - lo[0]) * scale, M + 10.0 + (v - lo[1]) * scale);
    let chosen = filter.chosen_cluster;
    let mut svg = String::new();
    let title = match (chosen, filter.clusters.get(chosen.unwrap_or(usize::MAX))) {
        (Some(c), Some(cluster)) => format!(
            "step 1: {} points after table removal, {} clusters; object = cluster {c} ({} points, red)",
            filter.remaining.len(),
            filter.clusters.len(),
            cluster.len()
        ),
        _ => format!(
            "step 1: {} points after table removal, no object cluster",
            filter.remaining.len()
        ),
    };
    header(&mut svg, &title, w, h);
    // The outcome, with the figures of the stage that decided it.
    let verdict = match (grasp.failure, grasp.stages.last()) {
        (Some(reason), Some(stage)) => format!(
            "no grasp: {} (stage {}: {})",
            serde_json::to_string(&reason)
                .unwrap_or_default()
                .trim_matches('"'),
            stage.name,
            stage.detail
        ),
        (Some(reason), None) => format!("no grasp: {reason:?}"),
        (None, _) => format!(
            "grasp: width {:.1} mm, xoy {:.4} rad, xoz dZ {:.2} mm",
            grasp.width.unwrap_or(f64::NAN) * 1e3,
            grasp.xoy_angle.unwrap_or(f64::NAN),
            grasp.xoz_dz.unwrap_or(f64::NAN) * 1e3
        ),
    };
    let _ = writeln!(
        svg,
        r#"<text x="{}" y="38" text-anchor="middle" font-size="11">{}</text>"#,
        w / 2.0,
        escape(&verdict)
    );
    let stride = (filter.remaining.len() / 20000).max(1);
    for (i, uv) in projected.iter().enumerate().step_by(stride) {
        let Some(uv) = uv else { continue };
        let colour = match label[i] {
            Some(c) if Some(c) == chosen => "#d62728",
            Some(c) => PALETTE[c % PALETTE.len()],
            None => "#bbbbbb",
        };
        let (x, y) = px(*uv);
        let _ = write!(
            svg,
            r#"<circle cx="{x:.1}" cy="{y:.1}" r="1" fill="{colour}"/>"#
        );
    }
    svg.push('\n');
    if let Some(position) = grasp.position {
        let p = Point3::new(position[0], position[1], position[2]);
        if let Some(uv) = project(&p) {
            let (x, y) = px(uv);
            let _ = write!(
                svg,
                r#"<circle cx="{x:.1}" cy="{y:.1}" r="7" fill="none" stroke="black" stroke-width="2"/><text x="{tx:.1}" y="{y:.1}">grasp</text>"#,
                tx = x + 10.0
            );
        }
    }
    let _ = write!(
        svg,
        r#"<text x="{M}" y="{y}">camera view (image x right, y down); grey: unclustered points</text>"#,
        y = h - 12.0
    );
    svg
}
