//! Paper step 4: the concave hull contour of the points projected onto the
//! object frame's XOY plane.
//!
//! We chose an alpha shape on a Delaunay triangulation (the closest thing to
//! PCL's `ConcaveHull`, which the paper's ROS pipeline most likely used): the
//! projected points are Delaunay-triangulated (`delaunator`), every triangle whose
//! circumradius is at most `alpha` is kept, and the hull contour is the set of
//! edges of kept triangles whose other side is not kept (or is outside the
//! triangulation). `alpha` is thus the radius of the largest empty circle that
//! still counts as "inside": gaps and notches narrower than about 2·alpha are
//! filled, wider concavities and holes show. Several loops (two objects, a
//! mug's handle hole) come out as several closed chains of edges; every edge
//! is used by the scanline step, so nothing assumes a single loop.
// `!(x > 0.0)` style tests are deliberate: they are also true for NaN.
#![allow(clippy::neg_cmp_op_on_partial_ord)]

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
    /// A coordinate is not finite or too large to triangulate.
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
    // Plain comparisons (a NaN leaves the box as it is, as with `f64::min`): they may keep
    // the other signed zero than `f64::min` would, which changes no cell and no distance.
    let (mut min, mut max) = ([f64::INFINITY; 2], [f64::NEG_INFINITY; 2]);
    for p in points {
        for k in 0..2 {
            min[k] = if p[k] < min[k] { p[k] } else { min[k] };
            max[k] = if p[k] > max[k] { p[k] } else { max[k] };
        }
    }
    let nx = ((max[0] - min[0]) / cell_m).floor() + 1.0;
    let ny = ((max[1] - min[1]) / cell_m).floor() + 1.0;
    let cells = nx * ny;
    if !(cells <= (4 * points.len() + 4096) as f64) {
        return points.to_vec();
    }
    let (nx, ny) = (nx as usize, ny as usize);
    // Per cell: the index of the point nearest its centre and that distance², side by
    // side so that one look-up finds both.
    let mut best: Vec<(u32, f64)> = vec![(u32::MAX, f64::INFINITY); nx * ny];
    // Each row of cells also keeps its leftmost and rightmost point (ties:
    // smaller y), so the silhouette in x, which sets the grasp width, is kept
    // exactly; only the contour's y extent can move inward, by under a cell.
    let mut rows: Vec<RowExtremes> = vec![RowExtremes::default(); ny];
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
        let d2 = dx * dx + dy * dy;
        let cell = &mut best[iy * nx + ix];
        let better = match cell.0 {
            u32::MAX => true,
            j => {
                let q = points[j as usize];
                d2 < cell.1 || (d2 == cell.1 && lex_less((p[0], p[1]), (q[0], q[1])))
            }
        };
        if better {
            *cell = (i as u32, d2);
        }
        let row = &mut rows[iy];
        let key = (p[0], p[1]);
        if row.min == u32::MAX || lex_less(key, row.min_key) {
            row.min = i as u32;
            row.min_key = key;
        }
        let key = (p[0], -p[1]);
        if row.max == u32::MAX || lex_less(row.max_key, key) {
            row.max = i as u32;
            row.max_key = key;
        }
    }
    // Output in (y, x) order, independent of the input order, gathered row by row: a
    // row's index is monotonic in y (−0 and +0 share one), so sorting each row's points
    // alone gives the order of sorting them all.
    let mut keep = vec![false; points.len()];
    let mut out: Vec<Xy> = Vec::new();
    for (cells, row) in best.chunks_exact(nx).zip(&rows) {
        let row_start = out.len();
        for &j in cells.iter().map(|(j, _)| j).chain([&row.min, &row.max]) {
            if j != u32::MAX && !keep[j as usize] {
                keep[j as usize] = true;
                out.push(points[j as usize]);
            }
        }
        out[row_start..].sort_unstable_by(|a, b| a[1].total_cmp(&b[1]).then(a[0].total_cmp(&b[0])));
    }
    out
}

/// A row of [`thin_projection`]'s grid: its leftmost point by (x, y) and its rightmost by
/// (x, −y) (index, `u32::MAX` for none yet, and that key beside it, so the comparisons
/// need no load through the points).
#[derive(Clone, Copy)]
struct RowExtremes {
    min: u32,
    min_key: (f64, f64),
    max: u32,
    max_key: (f64, f64),
}

impl Default for RowExtremes {
    fn default() -> Self {
        RowExtremes {
            min: u32::MAX,
            min_key: (0.0, 0.0),
            max: u32::MAX,
            max_key: (0.0, 0.0),
        }
    }
}

/// `a < b` for pairs, lexicographic (the tuples' `<`, NaN included: false), spelled out.
#[inline(always)]
fn lex_less(a: (f64, f64), b: (f64, f64)) -> bool {
    a.0 < b.0 || (a.0 == b.0 && a.1 < b.1)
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

/// Largest coordinate magnitude accepted, metres (2^201, spade's limit): the
/// fourth powers of coordinate differences in the triangulation's in-circle
/// test stay finite.
const MAX_COORDINATE: f64 = 3.2138760885179806e60;

/// Step 4: the alpha shape of `points` (object-frame XOY, metres) with
/// circumradius limit `alpha_m`.
///
/// The triangulation is `delaunator`'s sweep-hull (exact orientation tests,
/// a floating-point in-circle test): about half the instructions of spade's
/// exact bulk load on the thinned projections (README "Two cameras and
/// virtual viewpoints", speed). The two triangulations can differ only where
/// four or more points are co-circular (to within rounding): every
/// triangulation of such a set of points has the same circumcircle for all its
/// triangles, so the kept triangles, their number and the boundary are the
/// same (the test `matches_spades_delaunay_alpha_shape` checks it against
/// spade on grids and on noisy clouds). Exact duplicates are merged first.
pub fn alpha_shape(points: &[Xy], alpha_m: f64) -> Result<ConcaveHull, HullFailure> {
    let shape = Boundary::new(points, alpha_m)?;
    // Every vertex delaunator kept is a corner of some triangle.
    let mut used = vec![false; shape.vertices.len()];
    for &v in &shape.tri.triangles {
        used[v] = true;
    }
    Ok(ConcaveHull {
        edges: shape.edges(),
        num_loops: count_loops(&shape.tri, &shape.boundary, shape.vertices.len()),
        num_triangles: shape.tri.len(),
        num_kept_triangles: shape.num_kept,
        num_vertices: used.iter().filter(|&&u| u).count(),
    })
}

/// The boundary edges of [`alpha_shape`] alone (the same edges in the same order), for
/// callers that need neither the counts nor the loops (the virtual views).
///
/// # Errors
/// As [`alpha_shape`].
pub fn alpha_edges(points: &[Xy], alpha_m: f64) -> Result<Vec<[Xy; 2]>, HullFailure> {
    Ok(Boundary::new(points, alpha_m)?.edges())
}

/// The triangulation of an alpha shape and which half-edges bound it.
struct Boundary {
    vertices: Vec<delaunator::Point>,
    tri: delaunator::Triangulation,
    /// Half-edges of kept triangles whose twin's triangle is not kept (or that lie on the
    /// convex hull). Half-edge e runs from vertex `triangles[e]` to the next corner of its
    /// triangle.
    boundary: Vec<bool>,
    /// Triangles kept (circumradius ≤ alpha).
    num_kept: usize,
}

impl Boundary {
    fn new(points: &[Xy], alpha_m: f64) -> Result<Boundary, HullFailure> {
        if let Some(v) = points
            .iter()
            .flatten()
            .find(|v| !(v.abs() <= MAX_COORDINATE))
        {
            return Err(HullFailure::Triangulation(format!(
                "coordinate {v} is not finite or beyond ±{MAX_COORDINATE:e} m"
            )));
        }
        let vertices = distinct(points);
        let tri = delaunator::triangulate(&vertices);
        let corner = |e: usize| {
            let p = &vertices[tri.triangles[e]];
            [p.x, p.y]
        };
        let kept: Vec<bool> = (0..tri.len())
            .map(|t| circumradius(corner(3 * t), corner(3 * t + 1), corner(3 * t + 2)) <= alpha_m)
            .collect();
        let num_kept = kept.iter().filter(|&&k| k).count();
        if num_kept == 0 {
            return Err(HullFailure::NoArea);
        }
        let boundary: Vec<bool> = (0..tri.halfedges.len())
            .map(|e| {
                let twin = tri.halfedges[e];
                kept[e / 3] && (twin == delaunator::EMPTY || !kept[twin / 3])
            })
            .collect();
        Ok(Boundary {
            vertices,
            tri,
            boundary,
            num_kept,
        })
    }

    /// The boundary half-edges as segments, in half-edge order.
    fn edges(&self) -> Vec<[Xy; 2]> {
        let corner = |e: usize| {
            let p = &self.vertices[self.tri.triangles[e]];
            [p.x, p.y]
        };
        (0..self.boundary.len())
            .filter(|&e| self.boundary[e])
            .map(|e| [corner(e), corner(delaunator::next_halfedge(e))])
            .collect()
    }
}

/// `points` without exact duplicates (−0 equal to +0), first occurrences in
/// input order, as delaunator's points.
fn distinct(points: &[Xy]) -> Vec<delaunator::Point> {
    let key = |p: &Xy| (p[1] + 0.0, p[0] + 0.0);
    let sorted = points
        .windows(2)
        .all(|w| key(&w[0]).partial_cmp(&key(&w[1])) == Some(std::cmp::Ordering::Less));
    if sorted {
        // Strictly ascending (the thinning's (y, x) order): no duplicates.
        return points.iter().map(|&p| p.into()).collect();
    }
    let mut order: Vec<usize> = (0..points.len()).collect();
    order.sort_unstable_by(|&i, &j| {
        let (a, b) = (key(&points[i]), key(&points[j]));
        a.0.total_cmp(&b.0)
            .then(a.1.total_cmp(&b.1))
            .then(i.cmp(&j))
    });
    let mut first = vec![false; points.len()];
    for (k, &i) in order.iter().enumerate() {
        first[i] = k == 0 || key(&points[order[k - 1]]) != key(&points[i]);
    }
    points
        .iter()
        .zip(&first)
        .filter(|(_, f)| **f)
        .map(|(&p, _)| p.into())
        .collect()
}

/// Number of closed chains the boundary half-edges form (`boundary[e]`: half-edge
/// e of `tri`, on `num_vertices` points, borders a kept triangle on its side and no kept one on the other).
/// A chain is followed outside the kept region: from a boundary half-edge u→v,
/// the next one is the first boundary half-edge leaving v met on turning about v
/// through the triangles that are not kept (and the outside of the convex hull).
/// So a hole or a notch that touches the outline at one vertex is a loop of its
/// own, and two blobs that touch at one vertex count as one loop, whatever the
/// order of the triangles.
fn count_loops(tri: &delaunator::Triangulation, boundary: &[bool], num_vertices: usize) -> usize {
    use delaunator::{EMPTY, next_halfedge, prev_halfedge};
    // The convex hull's half-edge leaving each hull vertex (no twin).
    let mut hull_out = vec![EMPTY; num_vertices];
    for (h, &twin) in tri.halfedges.iter().enumerate() {
        if twin == EMPTY {
            hull_out[tri.triangles[h]] = h;
        }
    }
    let next_boundary = |e: usize| {
        let v = tri.triangles[next_halfedge(e)];
        // t: the half-edges leaving v in turn (EMPTY: the outside), starting
        // on e's far side; each next one is the twin of the previous one's
        // triangle's edge into v.
        let mut t = tri.halfedges[e];
        loop {
            t = if t == EMPTY {
                hull_out[v]
            } else {
                tri.halfedges[prev_halfedge(t)]
            };
            if t != EMPTY && boundary[t] {
                return t;
            }
        }
    };
    let mut seen = vec![false; boundary.len()];
    let mut loops = 0;
    for start in 0..boundary.len() {
        if !boundary[start] || seen[start] {
            continue;
        }
        loops += 1;
        let mut e = start;
        while !seen[e] {
            seen[e] = true;
            e = next_boundary(e);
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

    /// The alpha shape as spade's exact Delaunay triangulation gives it (the
    /// reference for delaunator's): (undirected edges sorted, loops, triangles,
    /// kept triangles, vertices).
    fn spade_reference(points: &[Xy], alpha_m: f64) -> (Vec<[Xy; 2]>, usize, usize, usize, usize) {
        use spade::{DelaunayTriangulation, Point2, Triangulation};
        let vertices: Vec<Point2<f64>> = points.iter().map(|p| Point2::new(p[0], p[1])).collect();
        let tri: DelaunayTriangulation<Point2<f64>> =
            DelaunayTriangulation::bulk_load(vertices).expect("finite");
        let mut kept = vec![false; tri.num_all_faces()];
        for face in tri.inner_faces() {
            let [a, b, c] = face.positions();
            kept[face.fix().index()] = circumradius([a.x, a.y], [b.x, b.y], [c.x, c.y]) <= alpha_m;
        }
        let is_kept = |f: spade::handles::FaceHandle<'_, _, _, _, _, _>| {
            f.as_inner().is_some_and(|f| kept[f.fix().index()])
        };
        let boundary = |e: spade::handles::DirectedEdgeHandle<'_, Point2<f64>, (), (), ()>| {
            is_kept(e.face()) && !is_kept(e.rev().face())
        };
        let mut edges = Vec::new();
        let mut seen = std::collections::HashSet::new();
        let mut loops = 0;
        for e in tri.directed_edges().filter(|&e| boundary(e)) {
            let (p, q) = (e.from().position(), e.to().position());
            edges.push([[p.x, p.y], [q.x, q.y]]);
            if seen.contains(&e.fix()) {
                continue;
            }
            // The chain through e, turning about each head outside the kept region.
            loops += 1;
            let mut h = e;
            while seen.insert(h.fix()) {
                h = h.rev().prev().rev();
                while !boundary(h) {
                    h = h.prev().rev();
                }
            }
        }
        let num_kept = kept.iter().filter(|&&k| k).count();
        (
            undirected(&edges),
            loops,
            tri.num_inner_faces(),
            num_kept,
            tri.num_vertices(),
        )
    }

    fn undirected(edges: &[[Xy; 2]]) -> Vec<[Xy; 2]> {
        let mut out: Vec<[Xy; 2]> = edges
            .iter()
            .map(|&[a, b]| {
                if (a[1], a[0]) <= (b[1], b[0]) {
                    [a, b]
                } else {
                    [b, a]
                }
            })
            .collect();
        out.sort_by(|p, q| p.partial_cmp(q).expect("finite"));
        out
    }

    #[test]
    fn matches_spades_delaunay_alpha_shape() {
        use rand::{Rng, SeedableRng};
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(2017);
        let mut clouds: Vec<(Vec<Xy>, f64)> = Vec::new();
        // Exact grids: every cell's four corners co-circular, hull edges collinear.
        for (nx, ny, step) in [(11, 11, 0.004), (40, 7, 0.005), (3, 30, 0.001)] {
            for alpha in [0.004, 0.01, step * 0.75] {
                clouds.push((grid(nx, ny, step), alpha));
            }
        }
        // A grid with duplicates, in shuffled order, and one shifted half a cell.
        let mut dup = grid(9, 9, 0.005);
        dup.extend(grid(9, 9, 0.005).iter().step_by(4));
        dup.reverse();
        clouds.push((dup, 0.01));
        let mut mixed = grid(12, 12, 0.005);
        mixed.extend(
            grid(11, 11, 0.005)
                .iter()
                .map(|p| [p[0] + 0.0025, p[1] + 0.0025]),
        );
        clouds.push((mixed, 0.004));
        // Noisy blobs with holes and notches, raw and thinned as step 4 thins them.
        for k in 0..12 {
            let n = 300 + 400 * k;
            let pts: Vec<Xy> = (0..n)
                .map(|_| {
                    loop {
                        let p: Xy = [rng.random_range(-0.05..0.05), rng.random_range(-0.1..0.1)];
                        let hole = (p[0] - 0.01).powi(2) + p[1].powi(2) < 0.015f64.powi(2);
                        let notch = p[0] > 0.02 && p[1].abs() < 0.01;
                        if !hole && !notch {
                            break p;
                        }
                    }
                })
                .collect();
            let alpha = [0.004, 0.01, 0.02][k % 3];
            clouds.push((thin_projection(&pts, 0.005), alpha));
            clouds.push((pts, alpha));
        }
        for (i, (pts, alpha)) in clouds.iter().enumerate() {
            let (edges, loops, tris, kept, verts) = spade_reference(pts, *alpha);
            match alpha_shape(pts, *alpha) {
                Ok(h) => {
                    assert_eq!(undirected(&h.edges), edges, "cloud {i}");
                    assert_eq!(
                        (
                            h.num_loops,
                            h.num_triangles,
                            h.num_kept_triangles,
                            h.num_vertices
                        ),
                        (loops, tris, kept, verts),
                        "cloud {i}"
                    );
                }
                Err(e) => panic!("cloud {i}: {e} where spade keeps {kept} triangles"),
            }
        }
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
        for bad in [f64::NAN, f64::INFINITY, 1e61] {
            let pts = [[0.0, 0.0], [0.01, 0.0], [0.0, bad]];
            assert!(matches!(
                alpha_shape(&pts, 0.01),
                Err(HullFailure::Triangulation(_))
            ));
        }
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
