//! Paper step 4: the concave hull contour of the points projected onto the
//! object frame's XOY plane.
//!
//! We chose an alpha shape on a Delaunay triangulation (the closest thing to
//! PCL's `ConcaveHull`, which the paper's ROS pipeline most likely used): the
//! projected points are triangulated with `spade`, every triangle whose
//! circumradius is at most `alpha` is kept, and the hull contour is the set of
//! edges of kept triangles whose other side is not kept (or is outside the
//! triangulation). `alpha` is thus the radius of the largest empty circle that
//! still counts as "inside": gaps and notches narrower than about 2·alpha are
//! filled, wider concavities and holes show. Several loops (two objects, a
//! mug's handle hole) come out as several closed chains of edges; every edge
//! is used by the scanline step, so nothing assumes a single loop.
// `!(x > 0.0)` style tests are deliberate: they are also true for NaN.
#![allow(clippy::neg_cmp_op_on_partial_ord)]

use spade::{DelaunayTriangulation, Point2, Triangulation};

/// A point of the XOY projection: object-frame (x, y), metres.
pub type Xy = [f64; 2];

/// The alpha-shape contour of a projected cloud, object frame XOY, metres.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct ConcaveHull {
    /// Boundary edges (segments between projected points), unordered.
    pub edges: Vec<[Xy; 2]>,
    /// Number of closed boundary chains (loops) the edges form.
    pub num_loops: usize,
    /// Delaunay triangles in total.
    pub num_triangles: usize,
    /// Triangles kept (circumradius ≤ alpha).
    pub num_kept_triangles: usize,
    /// Distinct points triangulated (after thinning and merging duplicates).
    pub num_vertices: usize,
}

/// Why no contour could be made (reported as `no_principal_axis`: the
/// points give no usable surface, paper risk 1 "point data loss").
#[derive(Debug, Clone, PartialEq)]
pub enum HullFailure {
    /// The projection has no area at scale alpha: no triangle kept (all
    /// points collinear, fewer than three, or sparser than alpha).
    NoArea,
    /// spade refused a coordinate.
    Triangulation(String),
}

impl std::fmt::Display for HullFailure {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            HullFailure::NoArea => write!(f, "projection has no triangle within alpha"),
            HullFailure::Triangulation(e) => write!(f, "triangulation failed: {e}"),
        }
    }
}

/// Thin a projection on a square grid of `cell_m` (0 = no thinning): each
/// occupied cell keeps the one point nearest its centre (ties: smaller x, then
/// y), and each row of cells its leftmost and rightmost points, so the result
/// does not depend on the input order. The grid is only
/// used when it has at most 4·n + 4096 cells (a sparser cloud gains nothing),
/// which also bounds its memory. The contour moves inward by at most one
/// cell, which is why the default cell is well below the point spacing that
/// matters for the grasp width.
pub fn thin_projection(points: &[Xy], cell_m: f64) -> Vec<Xy> {
    if !(cell_m > 0.0) || points.len() < 64 {
        return points.to_vec();
    }
    let (mut min, mut max) = ([f64::INFINITY; 2], [f64::NEG_INFINITY; 2]);
    for p in points {
        for k in 0..2 {
            min[k] = min[k].min(p[k]);
            max[k] = max[k].max(p[k]);
        }
    }
    let nx = ((max[0] - min[0]) / cell_m).floor() + 1.0;
    let ny = ((max[1] - min[1]) / cell_m).floor() + 1.0;
    let cells = nx * ny;
    if !(cells <= (4 * points.len() + 4096) as f64) {
        return points.to_vec();
    }
    let (nx, ny) = (nx as usize, ny as usize);
    let mut best: Vec<u32> = vec![u32::MAX; nx * ny];
    let mut best_d2: Vec<f64> = vec![f64::INFINITY; nx * ny];
    // Each row of cells also keeps its leftmost and rightmost point (ties:
    // smaller y), so the silhouette in x, which sets the grasp width, is kept
    // exactly; only the contour's y extent can move inward, by under a cell.
    let mut row_min: Vec<u32> = vec![u32::MAX; ny];
    let mut row_max: Vec<u32> = vec![u32::MAX; ny];
    // The current row extremes' keys, (x, y) and (x, −y), copied beside the
    // indices so the comparisons need no load through `points`.
    let mut row_min_key: Vec<(f64, f64)> = vec![(0.0, 0.0); ny];
    let mut row_max_key: Vec<(f64, f64)> = vec![(0.0, 0.0); ny];
    let inv = 1.0 / cell_m;
    for (i, p) in points.iter().enumerate() {
        let fx = (p[0] - min[0]) * inv;
        let fy = (p[1] - min[1]) * inv;
        // fx, fy ≥ 0: truncation is floor. Through i64, one instruction each
        // way where usize ↔ f64 conversions are branchy; same values.
        let ix = (fx as i64).min(nx as i64 - 1);
        let iy = (fy as i64).min(ny as i64 - 1);
        let dx = fx - ix as f64 - 0.5;
        let dy = fy - iy as f64 - 0.5;
        let (ix, iy) = (ix as usize, iy as usize);
        let c = iy * nx + ix;
        let d2 = dx * dx + dy * dy;
        let better = match best[c] {
            u32::MAX => true,
            j => {
                let q = points[j as usize];
                d2 < best_d2[c] || (d2 == best_d2[c] && (p[0], p[1]) < (q[0], q[1]))
            }
        };
        if better {
            best[c] = i as u32;
            best_d2[c] = d2;
        }
        let key = (p[0], p[1]);
        if row_min[iy] == u32::MAX || key < row_min_key[iy] {
            row_min[iy] = i as u32;
            row_min_key[iy] = key;
        }
        let key = (p[0], -p[1]);
        if row_max[iy] == u32::MAX || key > row_max_key[iy] {
            row_max[iy] = i as u32;
            row_max_key[iy] = key;
        }
    }
    let mut keep = vec![false; points.len()];
    for &j in best.iter().chain(&row_min).chain(&row_max) {
        if j != u32::MAX {
            keep[j as usize] = true;
        }
    }
    // Output in grid order (rows, then x), independent of the input order.
    let mut out: Vec<Xy> = keep
        .iter()
        .zip(points)
        .filter(|(k, _)| **k)
        .map(|(_, p)| *p)
        .collect();
    out.sort_unstable_by(|a, b| a[1].total_cmp(&b[1]).then(a[0].total_cmp(&b[0])));
    out
}

/// Circumradius of a triangle, metres (∞ for a degenerate one).
pub fn circumradius(a: Xy, b: Xy, c: Xy) -> f64 {
    let ab = ((b[0] - a[0]).powi(2) + (b[1] - a[1]).powi(2)).sqrt();
    let bc = ((c[0] - b[0]).powi(2) + (c[1] - b[1]).powi(2)).sqrt();
    let ca = ((a[0] - c[0]).powi(2) + (a[1] - c[1]).powi(2)).sqrt();
    let cross = (b[0] - a[0]) * (c[1] - a[1]) - (b[1] - a[1]) * (c[0] - a[0]);
    let area2 = cross.abs();
    if area2 == 0.0 {
        return f64::INFINITY;
    }
    ab * bc * ca / (2.0 * area2)
}

/// Step 4: the alpha shape of `points` (object-frame XOY, metres) with
/// circumradius limit `alpha_m`.
pub fn alpha_shape(points: &[Xy], alpha_m: f64) -> Result<ConcaveHull, HullFailure> {
    // spade rejects |v| below 2^-142 unless exactly zero: flush such values.
    let flush = |v: f64| if v.abs() < 1e-30 { 0.0 } else { v };
    let vertices: Vec<Point2<f64>> = points
        .iter()
        .map(|p| Point2::new(flush(p[0]), flush(p[1])))
        .collect();
    let tri: DelaunayTriangulation<Point2<f64>> = DelaunayTriangulation::bulk_load(vertices)
        .map_err(|e| HullFailure::Triangulation(format!("{e:?}")))?;
    let num_faces = tri.num_all_faces();
    let mut kept = vec![false; num_faces];
    let mut num_kept = 0;
    for face in tri.inner_faces() {
        let [a, b, c] = face.positions();
        if circumradius([a.x, a.y], [b.x, b.y], [c.x, c.y]) <= alpha_m {
            kept[face.fix().index()] = true;
            num_kept += 1;
        }
    }
    if num_kept == 0 {
        return Err(HullFailure::NoArea);
    }
    // Boundary: directed edges of kept faces whose twin's face is not kept.
    let mut edges = Vec::new();
    let mut directed: Vec<(usize, usize)> = Vec::new();
    for face in tri.inner_faces() {
        if !kept[face.fix().index()] {
            continue;
        }
        for e in face.adjacent_edges() {
            let other_kept = e
                .rev()
                .face()
                .as_inner()
                .is_some_and(|f| kept[f.fix().index()]);
            if !other_kept {
                let (p, q) = (e.from().position(), e.to().position());
                edges.push([[p.x, p.y], [q.x, q.y]]);
                directed.push((e.from().fix().index(), e.to().fix().index()));
            }
        }
    }
    let num_loops = count_loops(&directed, tri.num_vertices());
    Ok(ConcaveHull {
        edges,
        num_loops,
        num_triangles: tri.num_inner_faces(),
        num_kept_triangles: num_kept,
        num_vertices: tri.num_vertices(),
    })
}

/// Number of closed chains in a set of directed boundary edges (kept region
/// on the left of each). At a vertex where two loops touch, any unused
/// outgoing edge continues the chain, so touching loops may count as one.
fn count_loops(directed: &[(usize, usize)], num_vertices: usize) -> usize {
    let mut out: Vec<Vec<usize>> = vec![Vec::new(); num_vertices];
    for (i, &(from, _)) in directed.iter().enumerate() {
        out[from].push(i);
    }
    let mut used = vec![false; directed.len()];
    let mut loops = 0;
    for start in 0..directed.len() {
        if used[start] {
            continue;
        }
        loops += 1;
        let mut e = start;
        loop {
            used[e] = true;
            let to = directed[e].1;
            match out[to].iter().copied().find(|&n| !used[n]) {
                Some(n) => e = n,
                None => break,
            }
        }
    }
    loops
}

#[cfg(test)]
mod tests {
    use super::*;

    fn grid(nx: usize, ny: usize, step: f64) -> Vec<Xy> {
        (0..nx * ny)
            .map(|i| [(i % nx) as f64 * step, (i / nx) as f64 * step])
            .collect()
    }

    #[test]
    fn circumradius_of_right_triangle() {
        // Hypotenuse 5 → circumradius 2.5.
        assert!((circumradius([0.0, 0.0], [3.0, 0.0], [0.0, 4.0]) - 2.5).abs() < 1e-12);
        assert!(circumradius([0.0, 0.0], [1.0, 1.0], [2.0, 2.0]).is_infinite());
    }

    #[test]
    fn square_grid_boundary_is_its_perimeter() {
        // 11 × 11 grid with 4 mm spacing: the boundary is the 40 mm square.
        let hull = alpha_shape(&grid(11, 11, 0.004), 0.01).expect("area");
        let perimeter: f64 = hull
            .edges
            .iter()
            .map(|[a, b]| ((b[0] - a[0]).powi(2) + (b[1] - a[1]).powi(2)).sqrt())
            .sum();
        assert!((perimeter - 0.16).abs() < 1e-9, "perimeter {perimeter}");
        assert_eq!(hull.num_loops, 1);
    }

    #[test]
    fn a_u_shape_keeps_its_notch_and_two_blobs_make_two_loops() {
        // U: a 40 × 40 mm square grid without the cells x in [12, 28], y > 12 mm.
        let u: Vec<Xy> = grid(11, 11, 0.004)
            .into_iter()
            .filter(|p| !(p[0] > 0.010 && p[0] < 0.030 && p[1] > 0.010))
            .collect();
        let hull = alpha_shape(&u, 0.004).expect("area");
        // A scanline at y = 30 mm meets the boundary 4 times (two arms).
        let y = 0.03;
        let crossings = hull
            .edges
            .iter()
            .filter(|[a, b]| (a[1] - y) * (b[1] - y) < 0.0)
            .count();
        assert_eq!(crossings, 4);
        let mut two = grid(5, 5, 0.004);
        two.extend(grid(5, 5, 0.004).iter().map(|p| [p[0] + 0.1, p[1]]));
        assert_eq!(alpha_shape(&two, 0.004).expect("area").num_loops, 2);
    }

    #[test]
    fn degenerate_projections_fail_cleanly() {
        let line: Vec<Xy> = (0..50).map(|i| [0.0, i as f64 * 0.01]).collect();
        assert_eq!(alpha_shape(&line, 0.01), Err(HullFailure::NoArea));
        assert_eq!(alpha_shape(&[], 0.01), Err(HullFailure::NoArea));
        assert_eq!(
            alpha_shape(&[[1e9, 1e9]; 5], 0.01),
            Err(HullFailure::NoArea)
        );
    }

    #[test]
    fn thinning_is_order_independent_and_bounded() {
        let pts: Vec<Xy> = (0..4000)
            .map(|i| {
                let t = i as f64 * 0.618;
                [t.fract() * 0.1, (t * 0.37).fract() * 0.05]
            })
            .collect();
        let a = thin_projection(&pts, 0.005);
        let mut rev = pts.clone();
        rev.reverse();
        let b = thin_projection(&rev, 0.005);
        assert_eq!(a, b);
        assert!(a.len() <= 21 * 11 + 2 * 11);
        // The x extremes survive.
        let xmax = pts.iter().map(|p| p[0]).fold(f64::MIN, f64::max);
        assert!(a.iter().any(|p| p[0] == xmax));
        assert!(a.len() < pts.len());
    }
}
